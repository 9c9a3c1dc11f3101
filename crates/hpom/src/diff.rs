//! What changed between two iterations of a session, and why.
//!
//! The comparison covers the two fine plans: behaviors added or removed, and per behavior the
//! start, the duration and the net energy when they moved by more than ε (1 ms, 0.001 %).
//! Each change carries a `cause`, a sentence built from what the loop already records.
//! Pure: the input is two iteration records and the job; times are printed in UTC.
//!
//! Design: docs/design/hitl-session.md (what each cause names)

use crate::expand::{PlannedBehavior, usable_span};
use crate::procedure::Job;
use crate::session::IterationRecord;
use crate::solve::{FineBehavior, FinePlan};
use crate::time::human_duration;
use serde::{Deserialize, Serialize};
use serde_json::Value as Json;
use std::collections::BTreeMap;

/// Time differences at or below this are no change, seconds.
const TIME_EPS: f64 = 0.0015;
/// Energy differences at or below this are no change, percentage points.
const ENERGY_EPS: f64 = 0.001;

/// One change between two iterations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Change {
    /// The behavior instance (or `plan` for the plan as a whole).
    pub item: String,
    /// `behavior` (added or removed), `start`, `duration`, `energy` or `fine_plan`.
    pub field: String,
    /// The value in the earlier iteration (`null` when the item is new).
    pub from: Json,
    /// The value in the later iteration (`null` when the item is gone).
    pub to: Json,
    /// Why, in operator terms.
    pub cause: String,
}

/// The changes from iteration `from` to iteration `to`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationDiff {
    /// The earlier iteration (1-based).
    pub from: u32,
    /// The later iteration.
    pub to: u32,
    /// What changed, in the later plan's order.
    pub changes: Vec<Change>,
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn num(x: f64) -> Json {
    serde_json::json!(round3(x))
}

/// The instruction whose `field` (duration or energy) changed most between two computations
/// of one behavior: (name, before, after).
fn main_instruction(
    a: &PlannedBehavior,
    b: &PlannedBehavior,
    energy: bool,
) -> Option<(String, f64, f64)> {
    a.instructions
        .iter()
        .zip(&b.instructions)
        .filter(|(x, y)| x.name == y.name)
        .map(|(x, y)| {
            let (u, v) = if energy {
                (x.energy, y.energy)
            } else {
                (x.duration, y.duration)
            };
            (x.name.clone(), u, v)
        })
        .max_by(|p, q| (p.2 - p.1).abs().total_cmp(&(q.2 - q.1).abs()))
        .filter(|(_, u, v)| (v - u).abs() > 1e-9)
}

/// Where the later iteration's value of a behavior came from: the earlier fine value fed
/// back, or a new computation at its planned start.
fn provenance(
    job: &Job,
    from_n: u32,
    to: &IterationRecord,
    after: &PlannedBehavior,
    value: impl Fn(&PlannedBehavior) -> f64,
    before_fine: &PlannedBehavior,
) -> String {
    let at = job.origin.plus(after.start).to_iso();
    let fed = to
        .coarse
        .behaviors
        .iter()
        .find(|c| c.id == after.id)
        .is_some_and(|c| (value(c) - value(before_fine)).abs() <= 1e-6);
    if fed {
        format!(
            "the fine value of iteration {from_n} fed back as the coarse value, recomputed at its planned start {at}"
        )
    } else {
        format!("recomputed at its planned start {at}")
    }
}

/// The changes between two iterations' fine plans.
pub fn diff(job: &Job, from: &IterationRecord, to: &IterationRecord) -> IterationDiff {
    let (Some(fa), Some(fb)) = (&from.fine, &to.fine) else {
        return IterationDiff {
            from: from.iteration,
            to: to.iteration,
            changes: plan_presence(from, to).into_iter().collect(),
        };
    };
    let d = Diffing {
        job,
        from,
        to,
        before: (fa.behaviors.iter())
            .map(|f| (f.planned.id.as_str(), &f.planned))
            .collect(),
        scheduled: (fa.behaviors.iter())
            .map(|f| (f.planned.id.as_str(), f.scheduled_duration))
            .collect(),
    };
    let mut changes = Vec::new();
    coarse_changes(job, from, to, &mut changes);
    for (k, fbh) in fb.behaviors.iter().enumerate() {
        let b = &fbh.planned;
        let Some(a) = d.before.get(b.id.as_str()) else {
            changes.push(added(job, fb, k));
            continue;
        };
        let prev = k.checked_sub(1).map(|j| &fb.behaviors[j].planned);
        changes.extend(d.duration(a, b));
        changes.extend(d.energy(a, b));
        changes.extend(d.start(a, b, prev));
    }
    let after_ids: Vec<&str> = fb.behaviors.iter().map(|f| f.planned.id.as_str()).collect();
    for f in fa
        .behaviors
        .iter()
        .filter(|f| !after_ids.contains(&f.planned.id.as_str()))
    {
        changes.push(d.removed(f));
    }
    IterationDiff {
        from: from.iteration,
        to: to.iteration,
        changes,
    }
}

/// A move in time by `by` seconds: `1h 5m later`, `30s earlier`.
fn shift(by: f64) -> String {
    let when = if by > 0.0 { "later" } else { "earlier" };
    format!("{} {when}", human_duration(by.abs()))
}

/// Whether there is a fine plan: the one change when either iteration has none.
fn plan_presence(from: &IterationRecord, to: &IterationRecord) -> Option<Change> {
    let state = |r: &IterationRecord| match (&r.fine, &r.infeasibility) {
        (Some(f), _) => Json::String(format!("{} behaviors", f.behaviors.len())),
        (None, Some(i)) => Json::String(i.summary.clone()),
        (None, None) => Json::Null,
    };
    let cause = match (&from.fine, &to.infeasibility) {
        (Some(_), Some(i)) => format!("iteration {} has no plan: {}", to.iteration, i.summary),
        (None, _) => format!(
            "iteration {} had no plan; iteration {} planned again",
            from.iteration, to.iteration
        ),
        _ => format!("iteration {} has no plan", to.iteration),
    };
    (state(from) != state(to)).then(|| Change {
        item: "plan".into(),
        field: "fine_plan".into(),
        from: state(from),
        to: state(to),
        cause,
    })
}

/// Two iterations with fine plans being compared: the earlier one's behaviors by id.
struct Diffing<'a> {
    job: &'a Job,
    from: &'a IterationRecord,
    to: &'a IterationRecord,
    before: BTreeMap<&'a str, &'a PlannedBehavior>,
    /// The earlier plan's durations as the planner scheduled them, by id.
    scheduled: BTreeMap<&'a str, f64>,
}

impl Diffing<'_> {
    /// Behavior `a` of the earlier plan takes another time as `b`.
    fn duration(&self, a: &PlannedBehavior, b: &PlannedBehavior) -> Option<Change> {
        if (b.duration - a.duration).abs() <= TIME_EPS {
            return None;
        }
        let what = match main_instruction(a, b, false) {
            Some((name, u, v)) => format!(
                "instruction '{name}' takes {} instead of {}",
                human_duration(v),
                human_duration(u)
            ),
            None => "its instructions were recomputed".into(),
        };
        let moved = if (b.start - a.start).abs() > TIME_EPS {
            format!(" (it starts {})", shift(b.start - a.start))
        } else {
            String::new()
        };
        Some(Change {
            item: b.id.clone(),
            field: "duration".into(),
            from: num(a.duration),
            to: num(b.duration),
            cause: format!(
                "{} '{}' {} → {}: {what}{moved}; {}",
                b.id,
                b.behavior,
                human_duration(a.duration),
                human_duration(b.duration),
                provenance(self.job, self.from.iteration, self.to, b, |x| x.duration, a)
            ),
        })
    }

    /// Its net energy changed.
    fn energy(&self, a: &PlannedBehavior, b: &PlannedBehavior) -> Option<Change> {
        let (ea, eb) = (a.energy_delta(), b.energy_delta());
        if (eb - ea).abs() <= ENERGY_EPS {
            return None;
        }
        let what = match main_instruction(a, b, true) {
            Some((name, u, v)) => {
                format!("instruction '{name}' changes the charge by {v:+.3} % instead of {u:+.3} %")
            }
            None if (b.duration - a.duration).abs() > TIME_EPS => "its duration changed".into(),
            None => "its start charge changed what it can take".into(),
        };
        let whence = provenance(
            self.job,
            self.from.iteration,
            self.to,
            b,
            PlannedBehavior::energy_delta,
            a,
        );
        Some(Change {
            item: b.id.clone(),
            field: "energy".into(),
            from: num(ea),
            to: num(eb),
            cause: format!(
                "{} net energy {ea:+.3} % → {eb:+.3} %: {what}; {whence}",
                b.id
            ),
        })
    }

    /// It starts at another time (`prev`: the behavior before it in the later plan).
    fn start(
        &self,
        a: &PlannedBehavior,
        b: &PlannedBehavior,
        prev: Option<&PlannedBehavior>,
    ) -> Option<Change> {
        if (b.start - a.start).abs() <= TIME_EPS {
            return None;
        }
        let reason = start_reason(self.job, &self.before, &self.scheduled, prev, b, self.to);
        Some(Change {
            item: b.id.clone(),
            field: "start".into(),
            from: Json::String(self.job.origin.plus(a.start).to_iso()),
            to: Json::String(self.job.origin.plus(b.start).to_iso()),
            cause: format!("{} starts {}: {reason}", b.id, shift(b.start - a.start)),
        })
    }

    /// A behavior of the earlier plan the later one does not have.
    fn removed(&self, f: &FineBehavior) -> Change {
        let a = &f.planned;
        Change {
            item: a.id.clone(),
            field: "behavior".into(),
            from: Json::String(format!("{} '{}'", a.id, a.behavior)),
            to: Json::Null,
            cause: if f.instance.inserted {
                format!(
                    "the planner no longer inserts {} '{}': with the values of iteration {} the charge suffices without it",
                    a.id, a.behavior, self.from.iteration
                )
            } else {
                format!(
                    "{} is not in iteration {}'s behaviors (a revision removed it)",
                    a.id, self.to.iteration
                )
            },
        }
    }
}

/// A behavior of the later plan that the earlier one does not have.
fn added(job: &Job, fb: &FinePlan, k: usize) -> Change {
    let b = &fb.behaviors[k];
    let p = &b.planned;
    let next = fb.behaviors.get(k + 1).map(|n| &n.planned);
    let cause = match (b.instance.inserted, next) {
        (true, Some(n)) => format!(
            "{} inserted by the planner before {} '{}', which needs {:.1} % at its start; the charge would be {:.1} % without it",
            p.id,
            n.id,
            n.behavior,
            n.energy_needed(job.rover.energy_floor),
            p.energy_start
        ),
        (true, None) => format!(
            "{} inserted by the planner at {}",
            p.id,
            job.origin.plus(p.start).to_iso()
        ),
        (false, _) => format!(
            "{} is new in this iteration's behaviors (a revision added it)",
            p.id
        ),
    };
    Change {
        item: p.id.clone(),
        field: "behavior".into(),
        from: Json::Null,
        to: Json::String(format!(
            "{} '{}' at {}, {}",
            p.id,
            p.behavior,
            job.origin.plus(p.start).to_iso(),
            human_duration(p.duration)
        )),
        cause,
    }
}

/// What a behavior's start now waits for.
fn start_reason(
    job: &Job,
    before: &BTreeMap<&str, &PlannedBehavior>,
    scheduled: &BTreeMap<&str, f64>,
    prev: Option<&PlannedBehavior>,
    b: &PlannedBehavior,
    to: &IterationRecord,
) -> String {
    let pinned = to
        .coarse
        .behaviors
        .iter()
        .find(|c| c.id == b.id)
        .and_then(|c| c.pinned);
    if let Some(p) = prev.filter(|p| b.start - p.end() <= 2.0 * TIME_EPS + 1e-9) {
        let how = match before.get(p.id.as_str()) {
            None => "which is new in this plan".to_string(),
            Some(q) if (p.end() - q.end()).abs() > TIME_EPS => {
                let mut parts = Vec::new();
                if (p.start - q.start).abs() > TIME_EPS {
                    parts.push(format!("starts {}", shift(p.start - q.start)));
                }
                if (p.duration - q.duration).abs() > TIME_EPS {
                    parts.push(format!(
                        "takes {} {}",
                        human_duration((p.duration - q.duration).abs()),
                        if p.duration > q.duration {
                            "longer"
                        } else {
                            "less"
                        }
                    ));
                }
                format!("which {}", parts.join(" and "))
            }
            Some(q) => match (before.get(b.id.as_str()), scheduled.get(p.id.as_str())) {
                // The predecessor ends as before, but in the earlier plan it already ran past
                // this behavior's start: its fine duration was longer than it was planned with.
                (Some(a), Some(&d)) if q.end() > a.start + TIME_EPS => format!(
                    "whose fine duration {} exceeded the {} it was planned with, so in the earlier plan it ran past {}'s start",
                    human_duration(q.duration),
                    human_duration(d),
                    b.id
                ),
                _ => "which ends as before".to_string(),
            },
        };
        return format!("right after {} '{}' ({how})", p.id, p.behavior);
    }
    if let Some(k) = b.window
        && let Some((lo, _)) = usable_span(job, k)
        && (b.start - lo).abs() <= 2.0 * TIME_EPS
    {
        return format!("at the opening of window {k}");
    }
    if let Some(r) = b.release.filter(|r| (b.start - r).abs() <= 2.0 * TIME_EPS) {
        return format!("at its release {}", job.origin.plus(r).to_iso());
    }
    if let Some(p) = pinned {
        return format!(
            "pinned at {} where the earlier iteration settled it",
            job.origin.plus(p).to_iso()
        );
    }
    match prev {
        Some(p) => format!(
            "the planner leaves {} after {} '{}' ends",
            human_duration(b.start - p.end()),
            p.id,
            p.behavior
        ),
        None => "the planner's schedule for the first behavior".into(),
    }
}

/// What the later iteration was planned with that the earlier one was not: coarse values fed
/// back, behaviors pinned, and the report's verdict.
fn coarse_changes(job: &Job, from: &IterationRecord, to: &IterationRecord, out: &mut Vec<Change>) {
    let earlier: BTreeMap<&str, &PlannedBehavior> = from
        .coarse
        .behaviors
        .iter()
        .map(|b| (b.id.as_str(), b))
        .collect();
    let fed = FedBack {
        iteration: from.iteration,
        fine: (from.fine.iter())
            .flat_map(|f| {
                f.behaviors
                    .iter()
                    .map(|b| (b.planned.id.as_str(), &b.planned))
            })
            .collect(),
    };
    for c in &to.coarse.behaviors {
        match earlier.get(c.id.as_str()) {
            None => out.extend(fed.instance_of_inserted(c)),
            Some(e) => out.extend(fed.changes(job, c, e)),
        }
    }
    out.extend(findings_change(from, to));
}

/// The earlier iteration's fine plan, whose values the later coarse plan may have been
/// given (fed back), by id.
struct FedBack<'a> {
    iteration: u32,
    fine: BTreeMap<&'a str, &'a PlannedBehavior>,
}

impl FedBack<'_> {
    /// Where the coarse value `v` (of `c`, read by `f`) comes from.
    fn origin(&self, c: &PlannedBehavior, v: f64, f: &dyn Fn(&PlannedBehavior) -> f64) -> String {
        let fed = (self.fine.get(c.id.as_str())).is_some_and(|fb| (f(fb) - v).abs() <= 1e-6);
        if fed {
            format!(
                "the fine value of iteration {} (computed at its planned start) fed back",
                self.iteration
            )
        } else {
            "recomputed for this iteration".to_string()
        }
    }

    /// A coarse behavior the earlier coarse plan did not have: an inserted one, now an
    /// instance.
    fn instance_of_inserted(&self, c: &PlannedBehavior) -> Option<Change> {
        if !self.fine.contains_key(c.id.as_str()) {
            return None;
        }
        Some(Change {
            item: c.id.clone(),
            field: "coarse_behavior".into(),
            from: Json::Null,
            to: Json::String(format!("{} '{}'", c.id, c.behavior)),
            cause: format!(
                "{} was inserted by the planner in iteration {} and is now planned as an instance where it was put, with its fine values",
                c.id, self.iteration
            ),
        })
    }

    /// A behavior both coarse plans have (`e` the earlier, `c` the later): its duration,
    /// energy and pin.
    fn changes(&self, job: &Job, c: &PlannedBehavior, e: &PlannedBehavior) -> Vec<Change> {
        let mut out = Vec::new();
        if (c.duration - e.duration).abs() > TIME_EPS {
            out.push(Change {
                item: c.id.clone(),
                field: "coarse_duration".into(),
                from: num(e.duration),
                to: num(c.duration),
                cause: format!(
                    "{} is planned with {} instead of {}: {}",
                    c.id,
                    human_duration(c.duration),
                    human_duration(e.duration),
                    self.origin(c, c.duration, &|b| b.duration)
                ),
            });
        }
        if (c.energy_delta() - e.energy_delta()).abs() > ENERGY_EPS {
            out.push(Change {
                item: c.id.clone(),
                field: "coarse_energy".into(),
                from: num(e.energy_delta()),
                to: num(c.energy_delta()),
                cause: format!(
                    "{} is planned with a net {:+.3} % instead of {:+.3} %: {}",
                    c.id,
                    c.energy_delta(),
                    e.energy_delta(),
                    self.origin(c, c.energy_delta(), &PlannedBehavior::energy_delta)
                ),
            });
        }
        if let (Some(p), None) = (c.pinned, e.pinned) {
            out.push(Change {
                item: c.id.clone(),
                field: "pinned".into(),
                from: Json::Null,
                to: Json::String(job.origin.plus(p).to_iso()),
                cause: format!(
                    "{} settled in iteration {}: no error finding and every behavior before it settled, so it keeps its start and values",
                    c.id, self.iteration
                ),
            });
        }
        out
    }
}

/// The number of findings changed.
fn findings_change(from: &IterationRecord, to: &IterationRecord) -> Option<Change> {
    let count = |r: &IterationRecord| r.report.as_ref().map(|r| r.items.len());
    let (Some(a), Some(b)) = (count(from), count(to)) else {
        return None;
    };
    if a == b {
        return None;
    }
    let consistent = to.report.as_ref().is_some_and(|r| r.consistent);
    Some(Change {
        item: "report".into(),
        field: "findings".into(),
        from: serde_json::json!(a),
        to: serde_json::json!(b),
        cause: if consistent {
            format!(
                "planned with the fine values of iteration {} and its settled behaviors pinned, the fine plan now agrees with the values it was planned with",
                from.iteration
            )
        } else {
            format!(
                "planned with the fine values of iteration {}, {b} finding(s) remain: the behaviors that moved were recomputed at their new times",
                from.iteration
            )
        },
    })
}

/// The diffs between consecutive iterations of a session's history.
pub fn history_diffs(job: &Job, history: &[IterationRecord]) -> Vec<IterationDiff> {
    history
        .windows(2)
        .map(|w| diff(job, &w[0], &w[1]))
        .collect()
}
