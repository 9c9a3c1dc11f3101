//! Uplink packaging: the accepted commands split into packages, each sent inside one
//! communication window and on board before its first command executes.
//!
//! Contract of [`pack`]: commands come in time order; every package holds consecutive
//! commands, is sent inside one window (`start ≥ window start`, `end ≤ window end`), ends
//! at least `lead_s` before its first command's time, takes `bytes · 8 / bps` seconds
//! (`bytes` = its commands plus the per-package overhead), does not overlap the package
//! before it (one link), and is no larger than `max_package_bytes`. Packages are in time
//! order and every command is in at most one; a command that cannot be sent in time is
//! listed in [`Packing::unplaced`] with the reason, never dropped silently.
//!
//! Algorithm (greedy, one pass): each command's *home* is the latest window that could
//! still deliver it alone in time (not earlier than the previous command's window, so
//! packages stay in time order); a package grows while it still ends by its first
//! command's deadline, and the next package starts where it ends. Why, and why it is
//! optimal for a fixed window per command: docs/design/commanding.md.
//!
//! [`verify`] re-checks a packing against these rules with code of its own (stage 7 runs it
//! on every packing, the property test beside its own checker).

use serde::{Deserialize, Serialize};

/// One command to send: its number, when it executes (seconds from the origin) and its
/// encoded size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UplinkCommand {
    /// The command's `seq` (1-based, in time order).
    pub seq: usize,
    /// When it executes, seconds from the origin.
    pub time: f64,
    /// Encoded size, bytes.
    pub bytes: u64,
}

/// A communication window as the uplink sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UplinkWindow {
    /// First instant with a link, seconds from the origin.
    pub start: f64,
    /// Last instant with a link.
    pub end: f64,
    /// Uplink rate, bits per second (0: no uplink in this window).
    pub bps: f64,
}

/// The library's packaging figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UplinkRules {
    /// Bytes every package adds.
    pub overhead: u64,
    /// Largest package, bytes with the overhead.
    pub max_package: Option<u64>,
    /// Seconds a package must be on board before its first command.
    pub lead_s: f64,
}

/// One package.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Packed {
    /// The window it is sent in (0-based, the scenario's order).
    pub window: usize,
    /// Uplink start, seconds from the origin.
    pub start: f64,
    /// Uplink end.
    pub end: f64,
    /// Size with the overhead, bytes.
    pub bytes: u64,
    /// The commands' `seq`, in order.
    pub commands: Vec<usize>,
}

/// Why a command cannot be sent in time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Unplaced {
    /// No window opens early enough before it executes.
    NoWindow {
        /// The command.
        seq: usize,
    },
    /// Its window has no room left before it executes (earlier packages fill the link).
    NoRoom {
        /// The command.
        seq: usize,
        /// Its window.
        window: usize,
    },
    /// Alone with the overhead it is larger than a package may be.
    TooLarge {
        /// The command.
        seq: usize,
    },
}

impl Unplaced {
    /// The command concerned.
    pub fn seq(&self) -> usize {
        match *self {
            Unplaced::NoWindow { seq }
            | Unplaced::NoRoom { seq, .. }
            | Unplaced::TooLarge { seq } => seq,
        }
    }
}

/// The result of [`pack`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Packing {
    /// The packages, in time order.
    pub packages: Vec<Packed>,
    /// The commands that cannot be sent in time.
    pub unplaced: Vec<Unplaced>,
}

/// What a window can carry in all, bytes: its length times its rate over 8, rounded down
/// (0 for a window without uplink).
pub fn capacity_bytes(w: &UplinkWindow) -> u64 {
    if w.bps > 0.0 && w.end > w.start {
        ((w.end - w.start) * w.bps / 8.0) as u64
    } else {
        0
    }
}

/// The windows as seen from `not_before` (a telemetry report's time): none starts before
/// it, as the link before a report is spent. A window that closed before it can carry
/// nothing.
pub fn not_before(windows: &[UplinkWindow], not_before: f64) -> Vec<UplinkWindow> {
    windows
        .iter()
        .map(|w| UplinkWindow {
            start: w.start.max(not_before),
            ..*w
        })
        .collect()
}

/// The first instant at which a package of `bytes` (without the overhead), sent from
/// `not_before` on, is on board with its lead: the end of its uplink in the first window
/// that can carry it whole, plus `lead_s`, rounded up to a millisecond with one to spare.
/// `None` when no window can, or the package is
/// larger than a package may be.
pub fn first_delivery(
    windows: &[UplinkWindow],
    rules: &UplinkRules,
    bytes: u64,
    not_before: f64,
) -> Option<f64> {
    let size = rules.overhead.saturating_add(bytes);
    if rules.max_package.is_some_and(|m| size > m) {
        return None;
    }
    // Up to the next whole millisecond, and one more: the planner's times are milliseconds,
    // and a command timed here must still pass the packer's `start + send ≤ time − lead`
    // after the rounding of both sides.
    windows.iter().filter(|w| w.bps > 0.0).find_map(|w| {
        let end = w.start.max(not_before) + seconds(size, w.bps);
        (end <= w.end).then(|| ((end + rules.lead_s) * 1000.0).ceil() / 1000.0 + 0.001)
    })
}

fn seconds(bytes: u64, bps: f64) -> f64 {
    bytes as f64 * 8.0 / bps
}

/// The package being filled.
struct Open {
    window: usize,
    start: f64,
    deadline: f64,
    bytes: u64,
    commands: Vec<usize>,
}

/// Splits `commands` (in time order) into packages over `windows` (in time order).
pub fn pack(commands: &[UplinkCommand], windows: &[UplinkWindow], rules: &UplinkRules) -> Packing {
    let mut out = Packing::default();
    let mut open: Option<Open> = None;
    let mut cursor = f64::NEG_INFINITY;
    let mut last_window = 0usize;
    for c in commands {
        let lone = rules.overhead.saturating_add(c.bytes);
        if rules.max_package.is_some_and(|m| lone > m) {
            out.unplaced.push(Unplaced::TooLarge { seq: c.seq });
            continue;
        }
        let deadline = |w: &UplinkWindow| w.end.min(c.time - rules.lead_s);
        let home = windows
            .iter()
            .enumerate()
            .rev()
            .find(|(_, w)| w.bps > 0.0 && w.start + seconds(lone, w.bps) <= deadline(w))
            .map(|(k, _)| k.max(last_window));
        let Some(k) = home else {
            out.unplaced.push(Unplaced::NoWindow { seq: c.seq });
            continue;
        };
        let w = &windows[k];
        if let Some(p) = open.as_mut()
            && p.window == k
        {
            let bytes = p.bytes.saturating_add(c.bytes);
            let fits_size = rules.max_package.is_none_or(|m| bytes <= m);
            if fits_size && p.start + seconds(bytes, w.bps) <= p.deadline {
                p.bytes = bytes;
                p.commands.push(c.seq);
                continue;
            }
        }
        if let Some(p) = open.take() {
            cursor = close(&mut out, p, windows);
        }
        let start = cursor.max(w.start);
        let d = deadline(w);
        if start + seconds(lone, w.bps) <= d {
            last_window = k;
            open = Some(Open {
                window: k,
                start,
                deadline: d,
                bytes: lone,
                commands: vec![c.seq],
            });
        } else {
            out.unplaced.push(Unplaced::NoRoom {
                seq: c.seq,
                window: k,
            });
        }
    }
    if let Some(p) = open.take() {
        close(&mut out, p, windows);
    }
    out
}

/// Closes a package; returns when the link is free again.
fn close(out: &mut Packing, p: Open, windows: &[UplinkWindow]) -> f64 {
    let bps = windows.get(p.window).map_or(1.0, |w| w.bps);
    let end = p.start + seconds(p.bytes, bps);
    out.packages.push(Packed {
        window: p.window,
        start: p.start,
        end,
        bytes: p.bytes,
        commands: p.commands,
    });
    end
}

/// A rule a packing breaks ([`verify`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Violation {
    /// The package (0-based), if the rule is about one.
    pub package: Option<usize>,
    /// What is wrong.
    pub message: String,
}

/// Re-checks a packing, with code of its own: each package inside its window, its
/// duration its bytes over the window's rate, its size the overhead plus its commands'
/// and within the limit, on board `lead_s` before its first command, after the package
/// before it; every command in at most one package and in time order; `unplaced` and the
/// packages together cover every command exactly once.
pub fn verify(
    commands: &[UplinkCommand],
    windows: &[UplinkWindow],
    rules: &UplinkRules,
    packing: &Packing,
) -> Vec<Violation> {
    const EPS: f64 = 1e-6;
    let mut v = Vec::new();
    let mut bad = |package: Option<usize>, message: String| v.push(Violation { package, message });
    let by_seq: std::collections::BTreeMap<usize, &UplinkCommand> =
        commands.iter().map(|c| (c.seq, c)).collect();
    let mut seen: std::collections::BTreeMap<usize, usize> = Default::default();
    let mut link_free = f64::NEG_INFINITY;
    let mut last_time = f64::NEG_INFINITY;
    for (k, p) in packing.packages.iter().enumerate() {
        let Some(w) = windows.get(p.window) else {
            bad(
                Some(k),
                format!("names window {}, which does not exist", p.window),
            );
            continue;
        };
        if p.start < w.start - EPS || p.end > w.end + EPS {
            bad(
                Some(k),
                format!(
                    "is sent over [{}, {}], outside its window [{}, {}]",
                    p.start, p.end, w.start, w.end
                ),
            );
        }
        if p.start < link_free - EPS {
            bad(Some(k), "starts before the package before it ends".into());
        }
        link_free = p.end;
        let mut sum = rules.overhead;
        for s in &p.commands {
            *seen.entry(*s).or_default() += 1;
            match by_seq.get(s) {
                Some(c) => {
                    sum += c.bytes;
                    if c.time < last_time {
                        bad(Some(k), format!("command {s} is out of time order"));
                    }
                    last_time = c.time;
                }
                None => bad(Some(k), format!("holds command {s}, which does not exist")),
            }
        }
        if sum != p.bytes {
            bad(
                Some(k),
                format!(
                    "says {} bytes, its commands and overhead make {sum}",
                    p.bytes
                ),
            );
        }
        if rules.max_package.is_some_and(|m| p.bytes > m) {
            bad(Some(k), format!("is {} bytes, over the limit", p.bytes));
        }
        let duration = p.bytes as f64 * 8.0 / w.bps;
        if (p.end - p.start - duration).abs() > EPS {
            bad(
                Some(k),
                format!("takes {} s, its bytes need {duration} s", p.end - p.start),
            );
        }
        let first = p
            .commands
            .iter()
            .filter_map(|s| by_seq.get(s))
            .map(|c| c.time)
            .fold(f64::INFINITY, f64::min);
        if p.end > first - rules.lead_s + EPS {
            bad(
                Some(k),
                format!(
                    "ends at {}, less than {} s before its first command at {first}",
                    p.end, rules.lead_s
                ),
            );
        }
        if p.commands.is_empty() {
            bad(Some(k), "is empty".into());
        }
    }
    for u in &packing.unplaced {
        *seen.entry(u.seq()).or_default() += 1;
    }
    for c in commands {
        match seen.get(&c.seq).copied().unwrap_or(0) {
            1 => {}
            0 => bad(
                None,
                format!("command {} is neither packaged nor reported", c.seq),
            ),
            n => bad(None, format!("command {} is listed {n} times", c.seq)),
        }
    }
    v
}
