//! Margins: a Monte-Carlo estimate of how likely an accepted fine plan, executed as
//! scheduled, still keeps its windows and the energy floor when the real instructions do
//! not take exactly what was computed (issue 13).
//!
//! Each instruction's duration and energy change are the computed ones times `1 + s·u`, `u`
//! triangular on `[−1, 1]`, `s` its declared spread ([`crate::model::Uncertainty`], default
//! the library's tolerances) times [`MarginsOptions::spread`]. The PRNG is
//! [`rand_chacha::ChaCha8Rng`] from `seed_from_u64(seed)`: one seed, one result. With spread
//! 0 the simulation is the fine plan, so an accepted plan has `p_success` exactly 1. Pure: no
//! I/O, no clock, no threads.
//!
//! Per behavior and sample: a *window miss* (it ends after its window's loss of signal, or
//! one that needs the link leaves every window), an *energy-floor hit*, and the *slack*
//! (to its window's end if it is bound or needs the link, else to the next planned start;
//! `null` for a last behavior that needs neither).
//!
//! Design: docs/design/margins.md (the model, findings and slack)

use crate::expand::{EPSILON, PlannedBehavior};
use crate::model::Library;
use crate::procedure::Job;
use crate::solve::FinePlan;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fmt::Write;

/// Slack for times, seconds (as stage 7's audit).
const TIME_SLACK: f64 = 1e-6;
/// Slack for charges, percentage points (as stage 7's audit).
const ENERGY_SLACK: f64 = 1e-6;

/// Most samples one call draws.
pub const MAX_SAMPLES: u32 = 10_000_000;

/// What to draw.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MarginsOptions {
    /// Number of samples, 1 to [`MAX_SAMPLES`].
    pub samples: u32,
    /// The PRNG's seed.
    pub seed: u64,
    /// Scales every instruction's spread: 0 none, 1 the library's.
    pub spread: f64,
}

impl Default for MarginsOptions {
    fn default() -> Self {
        MarginsOptions {
            samples: 10_000,
            seed: 1,
            spread: 1.0,
        }
    }
}

/// Options out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MarginsError {
    /// `samples` is 0 or above [`MAX_SAMPLES`].
    #[error("samples must be from 1 to {MAX_SAMPLES}, found {0}")]
    Samples(u32),
    /// `spread` is negative or not a number.
    #[error("spread must be a finite number ≥ 0, found {0}")]
    Spread(f64),
}

/// Percentiles of a sampled quantity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
}

/// The margins of one behavior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BehaviorMargin {
    /// Instance id.
    pub id: String,
    /// Behavior kind.
    pub behavior: String,
    /// Probability that it ends after its window's end (or, unbound but needing the link,
    /// does not lie inside one window).
    pub p_window_miss: f64,
    /// Probability that the charge falls below the floor during it.
    pub p_energy_floor: f64,
    /// Slack in seconds (see the module docs); `null` when there is nothing to measure it to.
    pub slack_s: Option<Quantiles>,
}

/// The result: the options, the probability that nothing goes wrong anywhere, and each
/// behavior's margins in plan order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Margins {
    /// Samples drawn.
    pub samples: u32,
    /// The seed.
    pub seed: u64,
    /// The spread scale.
    pub spread: f64,
    /// Probability that no behavior misses its window or hits the floor.
    pub p_success: f64,
    /// Per behavior, in plan order.
    pub behaviors: Vec<BehaviorMargin>,
}

/// One instruction, prepared: computed duration and energy, and their scaled spreads.
struct Ins {
    duration: f64,
    energy: f64,
    s_duration: f64,
    s_energy: f64,
}

/// What a window check compares with.
enum Link {
    /// No check.
    None,
    /// Ends by this instant.
    Bound(f64),
    /// Lies inside one window.
    Any,
}

/// One behavior, prepared.
struct Beh {
    start: f64,
    /// Planned separation from the predecessor kept when it runs late (≤ ε).
    gap: f64,
    /// Energy change before it (planned idle), percentage points.
    idle: f64,
    energy_start: f64,
    ins: std::ops::Range<usize>,
    link: Link,
    slack_to: Option<f64>,
}

/// A uniform on `[0, 1)`.
fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A triangular on `[−1, 1]`, mode 0.
fn triangular(rng: &mut ChaCha8Rng) -> f64 {
    uniform(rng) + uniform(rng) - 1.0
}

/// Nearest-rank percentile of sorted values.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let rank = ((p * n as f64).ceil() as usize).clamp(1, n);
    sorted[rank - 1]
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// The margins of `fine` (a fine plan of `job` under `library`): see the module docs.
pub fn margins(
    library: &Library,
    job: &Job,
    fine: &FinePlan,
    options: &MarginsOptions,
) -> Result<Margins, MarginsError> {
    if options.samples == 0 || options.samples > MAX_SAMPLES {
        return Err(MarginsError::Samples(options.samples));
    }
    if !(options.spread.is_finite() && options.spread >= 0.0) {
        return Err(MarginsError::Spread(options.spread));
    }
    let mut order: Vec<usize> = (0..fine.behaviors.len()).collect();
    order.sort_by(|&a, &b| {
        fine.behaviors[a]
            .planned
            .start
            .total_cmp(&fine.behaviors[b].planned.start)
    });
    let (behs, ins) = prepare(library, job, fine, &order, options.spread);
    let mut tally = Tally::new(&behs, options.samples);
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    for _ in 0..options.samples {
        tally.sample(job, &behs, &ins, &mut rng);
    }
    let samples = f64::from(options.samples);
    let behaviors = order
        .iter()
        .enumerate()
        .map(|(k, &i)| tally.margin(k, &fine.behaviors[i].planned, samples))
        .collect();
    Ok(Margins {
        samples: options.samples,
        seed: options.seed,
        spread: options.spread,
        p_success: f64::from(tally.successes) / samples,
        behaviors,
    })
}

/// The plan's behaviors in time order (`order`), each with its link check and the
/// instructions it draws from, with their spreads scaled by `spread`.
fn prepare(
    library: &Library,
    job: &Job,
    fine: &FinePlan,
    order: &[usize],
    spread: f64,
) -> (Vec<Beh>, Vec<Ins>) {
    let tol = &library.tolerances;
    let spreads: HashMap<&str, (f64, f64)> = library
        .instructions
        .iter()
        .map(|i| {
            let u = i.uncertainty.clone().unwrap_or_default();
            (
                i.name.as_str(),
                (
                    u.duration_rel.unwrap_or(tol.duration_rel),
                    u.energy_rel.unwrap_or(tol.numeric_rel),
                ),
            )
        })
        .collect();
    let window_of = |start: f64, end: f64| {
        job.windows
            .iter()
            .find(|&&(a, e)| start >= a - TIME_SLACK && end <= e + TIME_SLACK)
            .map(|&(_, e)| e)
    };
    let mut ins = Vec::new();
    let mut behs: Vec<Beh> = Vec::with_capacity(order.len());
    for (k, &i) in order.iter().enumerate() {
        let p = &fine.behaviors[i].planned;
        let first = ins.len();
        for pi in &p.instructions {
            let (sd, se) = spreads
                .get(pi.name.as_str())
                .copied()
                .unwrap_or((tol.duration_rel, tol.numeric_rel));
            ins.push(Ins {
                duration: pi.duration,
                energy: pi.energy,
                s_duration: sd * spread,
                s_energy: se * spread,
            });
        }
        let bound = p.window.and_then(|w| job.windows.get(w)).map(|&(_, e)| e);
        let link = match bound {
            Some(e) => Link::Bound(e),
            None if p.comm_window => Link::Any,
            None => Link::None,
        };
        let next_start = order.get(k + 1).map(|&j| fine.behaviors[j].planned.start);
        let slack_to = match link {
            Link::Bound(e) => Some(e),
            Link::Any => window_of(p.start, p.end()).or(next_start),
            Link::None => next_start,
        };
        let (gap, idle) = match k.checked_sub(1).map(|j| &fine.behaviors[order[j]].planned) {
            Some(prev) => (
                EPSILON.min(p.start - prev.end()),
                p.energy_start - prev.energy_end,
            ),
            None => (0.0, 0.0),
        };
        behs.push(Beh {
            start: p.start,
            gap,
            idle,
            energy_start: p.energy_start,
            ins: first..ins.len(),
            link,
            slack_to,
        });
    }
    (behs, ins)
}

/// What the samples found, per behavior (in time order) and overall.
struct Tally {
    misses: Vec<u32>,
    lows: Vec<u32>,
    slacks: Vec<Vec<f64>>,
    successes: u32,
}

impl Tally {
    fn new(behs: &[Beh], samples: u32) -> Self {
        let n = behs.len();
        Tally {
            misses: vec![0u32; n],
            lows: vec![0u32; n],
            slacks: behs
                .iter()
                .map(|b| {
                    if b.slack_to.is_some() {
                        Vec::with_capacity(samples as usize)
                    } else {
                        Vec::new()
                    }
                })
                .collect(),
            successes: 0,
        }
    }

    /// One run of the chain with every instruction's duration and energy drawn.
    fn sample(&mut self, job: &Job, behs: &[Beh], ins: &[Ins], rng: &mut ChaCha8Rng) {
        let floor = job.rover.energy_floor - ENERGY_SLACK;
        let max = job.rover.energy_max;
        let mut ok = true;
        let mut end = f64::NEG_INFINITY;
        let mut energy = 0.0;
        for (k, b) in behs.iter().enumerate() {
            let start = if k == 0 {
                energy = b.energy_start;
                b.start
            } else {
                energy = (energy + b.idle).min(max);
                b.start.max(end + b.gap)
            };
            let mut low = energy < floor;
            let mut t = start;
            for i in &ins[b.ins.clone()] {
                let md = 1.0 + i.s_duration * triangular(rng);
                let me = 1.0 + i.s_energy * triangular(rng);
                t += (i.duration * md).max(0.0);
                energy = (energy + i.energy * me).min(max);
                low |= energy < floor;
            }
            end = t;
            let miss = match b.link {
                Link::None => false,
                Link::Bound(e) => t > e + TIME_SLACK,
                Link::Any => !job
                    .windows
                    .iter()
                    .any(|&(a, e)| start >= a - TIME_SLACK && t <= e + TIME_SLACK),
            };
            if let Some(to) = b.slack_to {
                self.slacks[k].push(to - t);
            }
            self.misses[k] += u32::from(miss);
            self.lows[k] += u32::from(low);
            ok &= !(miss || low);
        }
        self.successes += u32::from(ok);
    }

    /// The margin of the `k`th behavior in time order, `p`.
    fn margin(&mut self, k: usize, p: &PlannedBehavior, samples: f64) -> BehaviorMargin {
        let s = &mut self.slacks[k];
        let slack_s = (!s.is_empty()).then(|| {
            s.sort_by(f64::total_cmp);
            Quantiles {
                p5: round3(percentile(s, 0.05)),
                p50: round3(percentile(s, 0.50)),
                p95: round3(percentile(s, 0.95)),
            }
        });
        BehaviorMargin {
            id: p.id.clone(),
            behavior: p.behavior.clone(),
            p_window_miss: f64::from(self.misses[k]) / samples,
            p_energy_floor: f64::from(self.lows[k]) / samples,
            slack_s,
        }
    }
}

/// A table: one row per behavior, then `p_success`.
pub fn render_table(m: &Margins) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| id | behavior | p_window_miss | p_energy_floor | slack p5 | slack p50 | slack p95 |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for b in &m.behaviors {
        let q = |f: fn(&Quantiles) -> f64| {
            b.slack_s
                .as_ref()
                .map_or_else(|| "-".to_string(), |x| format!("{:.3} s", f(x)))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {} | {} | {} |",
            b.id,
            b.behavior,
            b.p_window_miss,
            b.p_energy_floor,
            q(|x| x.p5),
            q(|x| x.p50),
            q(|x| x.p95)
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "samples: {}, seed: {}, spread: {}, p_success: {:.4}",
        m.samples, m.seed, m.spread, m.p_success
    );
    s
}
