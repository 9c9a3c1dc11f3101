//! Infeasibility as data (STYLE §8): which behaviors, which window, which energy budget,
//! and what the operator could change. Checked before the planner runs (necessary
//! conditions that are cheap to test and easy to explain), and used to explain a planner
//! that finds no plan.

use crate::construct::energy_needed;
use crate::expand::{
    BehaviorSequence, CoarsePlan, Ctx, OperationPlan, PlannedOp, expand_behavior, option_behaviors,
    resolve_behavior, window_close,
};
use crate::time::human_duration;
use serde::{Deserialize, Serialize};

/// Which kind of constraint cannot be met.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintKind {
    /// A behavior needs the link longer than any window offers.
    Window,
    /// The battery cannot supply what the behaviors need.
    Energy,
    /// A behavior cannot end by its deadline.
    Deadline,
    /// A behavior's duration is outside its bounds.
    Duration,
    /// The planner found no plan (for reasons not caught above) or ran out of budget.
    Planner,
}

/// A communication window, for reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowRef {
    /// Its index in the job's forecast.
    pub index: usize,
    /// Start, ISO 8601 UTC.
    pub start: String,
    /// End, ISO 8601 UTC.
    pub end: String,
    /// Usable length, seconds.
    pub length_s: f64,
}

/// An energy budget that does not close.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    /// Charge needed (percent).
    pub needed: f64,
    /// Charge available at best (percent).
    pub available: f64,
    /// The floor (percent).
    pub floor: f64,
}

/// One reason a problem has no solution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reason {
    /// Which kind of constraint.
    pub constraint: ConstraintKind,
    /// The behavior instances concerned.
    pub behaviors: Vec<String>,
    /// What cannot be met, in words.
    pub message: String,
    /// The window concerned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<WindowRef>,
    /// The energy budget concerned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergyBudget>,
    /// What the operator could revise.
    pub suggestion: String,
}

/// Why a problem cannot be solved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Infeasibility {
    /// One line.
    pub summary: String,
    /// The reasons found.
    pub reasons: Vec<Reason>,
}

fn window_ref(ctx: &Ctx, index: usize) -> Option<WindowRef> {
    let &(a, b) = ctx.job.windows.get(index)?;
    Some(WindowRef {
        index,
        start: ctx.job.origin.plus(a).to_iso(),
        end: ctx.job.origin.plus(b).to_iso(),
        length_s: window_close(ctx.job, b) - 0.001 - a,
    })
}

/// The longest usable stretch of link from `from` on: (window index, seconds).
fn longest_window(ctx: &Ctx, from: f64) -> Option<(usize, f64)> {
    ctx.job
        .windows
        .iter()
        .enumerate()
        .map(|(i, &(a, b))| (i, window_close(ctx.job, b) - 0.001 - a.max(from)))
        .filter(|(_, len)| *len > 0.0)
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// Options of the same operation whose link-needing behaviors would fit `room` seconds,
/// with their longest link time, shortest first.
fn fitting_options(
    ctx: &Ctx,
    plan: &OperationPlan,
    coarse: &CoarsePlan,
    b_index: usize,
    seq: &BehaviorSequence,
    room: f64,
) -> Vec<(String, f64)> {
    let Some(inst) = seq.behaviors.get(b_index) else {
        return vec![];
    };
    let Some(op_index) = inst.operation_index else {
        return vec![];
    };
    let Some(planned) = plan.operations.get(op_index) else {
        return vec![];
    };
    let Some(op) = ctx.lib.library.operation(&planned.operation) else {
        return vec![];
    };
    let state = coarse.behaviors[b_index].state_before.clone();
    let mut out = Vec::new();
    for opt in op.options.iter().filter(|o| o.name != planned.option) {
        let alt = PlannedOp {
            option: opt.name.clone(),
            ..planned.clone()
        };
        let Ok(behaviors) = option_behaviors(ctx.lib, op_index, &alt) else {
            continue;
        };
        let mut longest: f64 = 0.0;
        let mut ok = true;
        let mut s = state.clone();
        for mut b in behaviors {
            b.id = format!("{}~{}", inst.id, opt.name);
            let Ok(r) = resolve_behavior(ctx.lib, &b) else {
                ok = false;
                break;
            };
            match expand_behavior(ctx, &b, &r, &mut s, None) {
                Ok(pb) if pb.comm_window => longest = longest.max(pb.duration),
                Ok(_) => {}
                Err(_) => ok = false,
            }
        }
        if ok && longest <= room {
            out.push((opt.name.clone(), longest));
        }
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

/// Necessary conditions checked before solving: every link-needing behavior fits some
/// window; every behavior's energy need fits the battery; without a charge the chain's
/// energy lasts; deadlines can be met in the best case; durations are within bounds.
pub fn precheck(
    ctx: &Ctx,
    plan: &OperationPlan,
    seq: &BehaviorSequence,
    coarse: &CoarsePlan,
    initial_energy: f64,
) -> Option<Infeasibility> {
    let mut reasons = Vec::new();
    let rover = &ctx.job.rover;
    for (i, b) in coarse.behaviors.iter().enumerate() {
        let label = format!("{} '{}'", b.id, b.behavior);
        if b.comm_window {
            let from = b.release.unwrap_or(0.0).max(0.0);
            let best = longest_window(ctx, from);
            let room = best.map_or(0.0, |(_, l)| l);
            if b.duration > room + 1e-6 {
                let inst = &seq.behaviors[i];
                let alts = fitting_options(ctx, plan, coarse, i, seq, room);
                let op_label = inst.operation_index.map_or(String::new(), |k| {
                    format!(
                        " of operation {} '{}' (option '{}')",
                        k + 1,
                        inst.operation,
                        inst.option
                    )
                });
                let suggestion = match alts.first() {
                    Some((name, d)) => format!(
                        "choose option '{name}' for operation {} '{}': its link-needing work takes {}, which fits",
                        inst.operation_index.map_or(0, |k| k + 1),
                        inst.operation,
                        human_duration(*d)
                    ),
                    None => "shorten the behavior (fewer shots, a higher downlink rate) or split it across windows".into(),
                };
                reasons.push(Reason {
                    constraint: ConstraintKind::Window,
                    behaviors: vec![b.id.clone()],
                    message: format!(
                        "behavior {label}{op_label} needs the link for {}, but the longest window{} offers {}",
                        human_duration(b.duration),
                        if from > 0.0 { " after its release" } else { "" },
                        human_duration(room.max(0.0))
                    ),
                    window: best.and_then(|(k, _)| window_ref(ctx, k)),
                    energy: None,
                    suggestion,
                });
            }
        }
        let need = energy_needed(ctx, b);
        if need > rover.energy_max + 1e-9 {
            reasons.push(Reason {
                constraint: ConstraintKind::Energy,
                behaviors: vec![b.id.clone()],
                message: format!(
                    "behavior {label} needs {need:.1} % at its start (it draws {:.1} % and must stay above the floor of {:.1} %{}), more than a full battery ({:.1} %)",
                    b.max_drop,
                    rover.energy_floor,
                    b.min_energy_at_start.map_or(String::new(), |t| format!("; its own threshold is {t:.1} %")),
                    rover.energy_max
                ),
                window: None,
                energy: Some(EnergyBudget { needed: need, available: rover.energy_max, floor: rover.energy_floor }),
                suggestion: format!("split {} or choose an option that consumes less", b.id),
            });
        }
        if let (Some(lo), true) = (
            b.min_duration,
            b.min_duration.is_some_and(|m| b.duration < m - 1e-6),
        ) {
            reasons.push(Reason {
                constraint: ConstraintKind::Duration,
                behaviors: vec![b.id.clone()],
                message: format!(
                    "behavior {label} takes {} but must last at least {}",
                    human_duration(b.duration),
                    human_duration(lo)
                ),
                window: None,
                energy: None,
                suggestion: "change its branch settings or parameters".into(),
            });
        }
        if let (Some(hi), true) = (
            b.max_duration,
            b.max_duration.is_some_and(|m| b.duration > m + 1e-6),
        ) {
            reasons.push(Reason {
                constraint: ConstraintKind::Duration,
                behaviors: vec![b.id.clone()],
                message: format!(
                    "behavior {label} takes {} but may last at most {}",
                    human_duration(b.duration),
                    human_duration(hi)
                ),
                window: None,
                energy: None,
                suggestion: "choose an option with fewer instructions".into(),
            });
        }
    }
    // Deadlines in the best case: the chain back to back from the origin.
    let mut t = 0.0f64;
    for b in &coarse.behaviors {
        t = t.max(b.release.unwrap_or(0.0)) + b.duration;
        if let Some(d) = b.deadline
            && t > d + 0.001
        {
            reasons.push(Reason {
                    constraint: ConstraintKind::Deadline,
                    behaviors: vec![b.id.clone()],
                    message: format!(
                        "behavior {} '{}' cannot end before {} even with no waiting, after its deadline {}",
                        b.id,
                        b.behavior,
                        ctx.job.origin.plus(t).to_iso(),
                        ctx.job.origin.plus(d).to_iso()
                    ),
                    window: None,
                    energy: None,
                    suggestion: "move the deadline or plan fewer behaviors before it".into(),
                });
        }
    }
    // The energy budget without charging, and whether a charge can help.
    let charge = coarse
        .insertable
        .iter()
        .find(|i| i.estimate.is_some() && i.target.is_some());
    let mut e = initial_energy;
    let mut used: Vec<String> = Vec::new();
    for b in &coarse.behaviors {
        let need = energy_needed(ctx, b);
        if need <= rover.energy_max + 1e-9 && e < need - 1e-9 {
            match charge {
                Some(c) if c.target.unwrap_or(0.0) + 1e-9 >= need => {
                    e = c.target.unwrap_or(e);
                }
                _ => {
                    let why = match (
                        charge,
                        coarse.insertable.iter().find_map(|i| i.unavailable.clone()),
                    ) {
                        (Some(c), _) => {
                            format!("a charge reaches only {:.1} %", c.target.unwrap_or(0.0))
                        }
                        (None, Some(u)) => format!("no charge can be inserted ({u})"),
                        (None, None) => "the library has no behavior that charges".into(),
                    };
                    let mut names = used.clone();
                    names.push(b.id.clone());
                    reasons.push(Reason {
                        constraint: ConstraintKind::Energy,
                        behaviors: names,
                        message: format!(
                            "energy budget: from {initial_energy:.1} % the behaviors before {} leave {e:.1} %, but {} '{}' needs {need:.1} % at its start; {why}",
                            b.id, b.id, b.behavior
                        ),
                        window: None,
                        energy: Some(EnergyBudget { needed: need, available: e, floor: rover.energy_floor }),
                        suggestion: format!(
                            "start with more charge, choose options that consume less before {}, or allow a charge",
                            b.id
                        ),
                    });
                    break;
                }
            }
        }
        e = (e + b.energy_delta()).clamp(0.0, rover.energy_max);
        used.push(b.id.clone());
    }
    if reasons.is_empty() {
        return None;
    }
    let summary = format!(
        "no plan can exist: {}",
        reasons
            .iter()
            .map(|r| match r.constraint {
                ConstraintKind::Window => "a window is too short",
                ConstraintKind::Energy => "the energy budget does not close",
                ConstraintKind::Deadline => "a deadline cannot be met",
                ConstraintKind::Duration => "a duration is out of bounds",
                ConstraintKind::Planner => "the planner found none",
            })
            .collect::<Vec<_>>()
            .join("; ")
    );
    Some(Infeasibility { summary, reasons })
}

/// Explains a planner's "no plan" when the prechecks pass: the constraints in play.
pub fn planner_failure(ctx: &Ctx, coarse: &CoarsePlan, why: &str) -> Infeasibility {
    let comm: Vec<String> = coarse
        .behaviors
        .iter()
        .filter(|b| b.comm_window)
        .map(|b| b.id.clone())
        .collect();
    let windows: Vec<String> = (0..ctx.job.windows.len())
        .filter_map(|i| window_ref(ctx, i))
        .map(|w| format!("[{}, {}]", w.start, w.end))
        .collect();
    let total: f64 = coarse.behaviors.iter().map(|b| b.duration).sum();
    Infeasibility {
        summary: format!("the planner found no plan: {why}"),
        reasons: vec![Reason {
            constraint: ConstraintKind::Planner,
            behaviors: comm.clone(),
            message: format!(
                "{} behaviors need the link ({}) within the windows {}; all {} behaviors take {} in sequence",
                comm.len(),
                comm.join(", "),
                windows.join(", "),
                coarse.behaviors.len(),
                human_duration(total)
            ),
            window: None,
            energy: None,
            suggestion: "reorder behaviors so link-needing work falls in windows, drop or shorten operations, or raise the planner budget".into(),
        }],
    }
}
