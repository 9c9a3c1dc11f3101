//! Infeasibility as data (STYLE §8): which behaviors, which window, which energy budget,
//! and what the operator could change. Checked before the planner runs (necessary
//! conditions that are cheap to test and easy to explain), and used to explain a planner
//! that finds no plan.

use crate::expand::{
    BehaviorSequence, CoarsePlan, Ctx, EPSILON, FaultKind, OperationPlan, PlannedBehavior,
    PlannedOp, StageError, earliest_in_window, energy_needed, expand_behavior, option_behaviors,
    resolve_behavior, usable_span,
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
    /// A sub-planner cannot compute an instruction's value at that time and place.
    Procedure,
    /// A behavior cannot be planned as ordered (a precondition, a position, a work mode).
    Behavior,
    /// The operator's edit, or the library's rules for it, do not apply.
    Edit,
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
    /// What kind of finding: no plan meets the constraints, or the model refused a choice.
    #[serde(default)]
    pub kind: FindingKind,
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
    /// Where the model refused (a [`FindingKind::Refused`] or [`FindingKind::Unavailable`]
    /// finding): the instruction, the procedure, the time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refusal: Option<Refusal>,
}

/// What kind of finding a [`Reason`] is. Every one leaves the session waiting for revision;
/// a fault of hpom itself is no finding but a failed session ([`crate::expand::FaultKind`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FindingKind {
    /// No plan meets the windows, energy, order and bounds together.
    #[default]
    Infeasible,
    /// The model refuses something the operator or the planner chose: a procedure cannot
    /// compute at that time and place (no net power, no path), a precondition does not hold.
    Refused,
    /// A procedure did not answer (a remote sub-planner timed out or is unreachable).
    Unavailable,
}

/// Where the model refused a choice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Refusal {
    /// The behavior instance.
    pub behavior_id: String,
    /// Its kind.
    pub behavior: String,
    /// The instruction, when one was being computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instruction: Option<String>,
    /// The value being computed (`duration`, `energy`, `params/NAME`, `sets/FIELD`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// The procedure that refused, when one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub procedure: Option<String>,
    /// When, ISO 8601 UTC.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<String>,
    /// The stage that met it (1–7).
    pub stage: u8,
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
    let (lo, hi) = usable_span(ctx.job, index)?;
    Some(WindowRef {
        index,
        start: ctx.job.origin.plus(a).to_iso(),
        end: ctx.job.origin.plus(b).to_iso(),
        length_s: (hi - lo).max(0.0),
    })
}

/// The longest usable stretch of link from `from` on, in window `only` if given:
/// (window index, seconds).
fn longest_window(ctx: &Ctx, from: f64, only: Option<usize>) -> Option<(usize, f64)> {
    (0..ctx.job.windows.len())
        .filter(|k| only.is_none_or(|o| o == *k))
        .filter_map(|k| {
            let (lo, hi) = usable_span(ctx.job, k)?;
            Some((k, hi - lo.max(from)))
        })
        .filter(|(_, len)| *len > 0.0)
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// Another option of an operation, computed from the rover's state where the operation
/// starts.
struct Alternative {
    option: String,
    /// Its longest link-needing behavior, seconds.
    longest_link: f64,
    /// All its behaviors, seconds.
    total: f64,
}

/// The other options of operation `op_index`, expanded from `state` (those that cannot be
/// computed there are left out).
fn alternatives(
    ctx: &Ctx,
    plan: &OperationPlan,
    op_index: usize,
    state: &crate::expand::SimState,
) -> Vec<Alternative> {
    let Some(planned) = plan.operations.get(op_index) else {
        return vec![];
    };
    let Some(op) = ctx.lib.library.operation(&planned.operation) else {
        return vec![];
    };
    let mut out = Vec::new();
    'options: for opt in op.options.iter().filter(|o| o.name != planned.option) {
        let alt = PlannedOp {
            option: opt.name.clone(),
            ..planned.clone()
        };
        let Ok(behaviors) = option_behaviors(ctx.lib, op_index, &alt) else {
            continue;
        };
        let (mut longest_link, mut total) = (0.0f64, 0.0);
        let mut s = state.clone();
        for mut b in behaviors {
            b.id = format!("op{}~{}", op_index + 1, opt.name);
            let Ok(r) = resolve_behavior(ctx.lib, &b) else {
                continue 'options;
            };
            match expand_behavior(ctx, &b, &r, &mut s, None) {
                Ok(pb) => {
                    if pb.comm_window || pb.window.is_some() {
                        longest_link = longest_link.max(pb.duration);
                    }
                    total += pb.duration;
                }
                Err(_) => continue 'options,
            }
        }
        out.push(Alternative {
            option: opt.name.clone(),
            longest_link,
            total,
        });
    }
    out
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
    let Some(op_index) = seq.behaviors.get(b_index).and_then(|i| i.operation_index) else {
        return vec![];
    };
    let state = &coarse.behaviors[b_index].state_before;
    let mut out: Vec<(String, f64)> = alternatives(ctx, plan, op_index, state)
        .into_iter()
        .filter(|a| a.longest_link <= room)
        .map(|a| (a.option, a.longest_link))
        .collect();
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

/// One operation of the plan, for reports: `3 'perception_at'`.
fn op_label(plan: &OperationPlan, k: usize) -> String {
    plan.operations.get(k).map_or(format!("{}", k + 1), |o| {
        format!("{} '{}'", k + 1, o.operation)
    })
}

/// A list of operation numbers as ranges: `3–5, 8`.
fn op_ranges(ops: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < ops.len() {
        let mut j = i;
        while j + 1 < ops.len() && ops[j + 1] == ops[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            format!("{}", ops[i] + 1)
        } else {
            format!("{}–{}", ops[i] + 1, ops[j] + 1)
        });
        i = j + 1;
    }
    parts.join(", ")
}

/// The work bound to each window in the best case: the behaviors back to back in the
/// operator's order from the origin, each as early as its release, pin and window allow,
/// no charge inserted. A window whose bound work ends past its usable end cannot hold it in
/// any plan; the reason names the operations that overflow, by how much, and what the
/// operator could change.
///
/// With `charges` (the energy at the origin), a charge of the coarse estimate's length is
/// counted wherever the chain's energy would not meet a behavior's need: no longer a
/// necessary condition (a real charge may be shorter), so only for explaining a plan the
/// planner proved impossible.
pub fn window_overflow(
    ctx: &Ctx,
    plan: &OperationPlan,
    seq: &BehaviorSequence,
    coarse: &CoarsePlan,
    charges: Option<f64>,
) -> Vec<Reason> {
    let charge = coarse
        .insertable
        .iter()
        .find_map(|i| Some((i.estimate.as_ref()?.duration, i.target?)));
    let o = Overflow {
        ctx,
        plan,
        seq,
        coarse,
    };
    let (over, inserted) = o.earliest_chain(charges, charge);
    let assumed = match (charges, inserted) {
        (None, _) => "even with no waiting and no charge".to_string(),
        (Some(_), 0) => "even with no waiting".to_string(),
        (Some(_), n) => format!(
            "with the {n} charge{} the energy needs (about {} each) and no other waiting",
            if n == 1 { "" } else { "s" },
            human_duration(charge.map_or(0.0, |c| c.0))
        ),
    };
    over.into_iter()
        .filter_map(|(k, over)| o.reason(k, &over, &assumed))
        .collect()
}

/// The work placed in one window past its usable end.
struct Over {
    /// The behaviors (indices in the coarse plan) that end past it.
    behaviors: Vec<usize>,
    /// By how much the last of them ends past it, seconds.
    by: f64,
    /// When the last of them ends.
    end: f64,
}

/// What [`window_overflow`] reads: the operations, the sequence that maps behaviors to
/// them, and the coarse plan.
struct Overflow<'a> {
    ctx: &'a Ctx<'a>,
    plan: &'a OperationPlan,
    seq: &'a BehaviorSequence,
    coarse: &'a CoarsePlan,
}

impl Overflow<'_> {
    /// The chain at its earliest (no waiting; with `charges`, a charge of `charge`'s length
    /// wherever the energy would not meet a need): the windows it overflows, and how many
    /// charges it counted.
    fn earliest_chain(
        &self,
        charges: Option<f64>,
        charge: Option<(f64, f64)>,
    ) -> (Vec<(usize, Over)>, usize) {
        let job = self.ctx.job;
        let mut energy = charges;
        let mut inserted = 0usize;
        let mut over: Vec<(usize, Over)> = Vec::new();
        let mut t = 0.0f64;
        let mut last_window: Option<usize> = None;
        for (i, b) in self.coarse.behaviors.iter().enumerate() {
            if let (Some(e), Some((d, target))) = (energy.as_mut(), charge) {
                let need = energy_needed(self.ctx, b);
                if *e < need - 1e-9 && target + 1e-9 >= need && b.pinned.is_none() {
                    t += d + EPSILON;
                    *e = target;
                    inserted += 1;
                }
                *e = (*e + b.energy_delta()).clamp(0.0, job.rover.energy_max);
            }
            // Each window on its own: an overflow of the window before does not push this one.
            if let (Some(k), Some(prev)) = (b.window, last_window)
                && k != prev
                && let Some((_, hi)) = usable_span(job, prev)
            {
                t = t.min(hi + EPSILON);
            }
            let mut s = t.max(b.release.unwrap_or(0.0)).max(b.pinned.unwrap_or(0.0));
            match b.window {
                Some(k) => {
                    if let Some((lo, _)) = usable_span(job, k) {
                        s = s.max(lo);
                    }
                    last_window = Some(k);
                }
                None if b.comm_window => {
                    if let Some(x) = earliest_in_window(job, s, b.duration, None) {
                        s = x;
                    }
                }
                None => {}
            }
            let e = s + b.duration;
            if let Some(k) = b.window
                && let Some((_, hi)) = usable_span(job, k)
                && e > hi + 1e-6
            {
                match over.iter_mut().find(|(w, _)| *w == k) {
                    Some((_, o)) => {
                        o.behaviors.push(i);
                        o.by = o.by.max(e - hi);
                        o.end = o.end.max(e);
                    }
                    None => over.push((
                        k,
                        Over {
                            behaviors: vec![i],
                            by: e - hi,
                            end: e,
                        },
                    )),
                }
            }
            t = e + EPSILON;
        }
        (over, inserted)
    }

    fn op_of(&self, i: usize) -> Option<usize> {
        op_of_id(self.seq, &self.coarse.behaviors.get(i)?.id)
    }

    /// Why window `k` cannot hold its work, and what the operator could change.
    fn reason(&self, k: usize, o: &Over, assumed: &str) -> Option<Reason> {
        let w = window_ref(self.ctx, k)?;
        let in_zone = self.zone(k);
        let mut overflowing: Vec<usize> =
            o.behaviors.iter().filter_map(|&i| self.op_of(i)).collect();
        overflowing.dedup();
        let listed: Vec<String> = overflowing
            .iter()
            .map(|&k| op_label(self.plan, k))
            .collect();
        let mut suggestions: Vec<String> = [
            self.move_to_next(k, o.by, &in_zone),
            self.quicker_option(k, o.by, &in_zone),
        ]
        .into_iter()
        .flatten()
        .collect();
        if let Some(&(op, d)) = in_zone.iter().rev().find(|(_, d)| d + 1e-6 >= o.by) {
            suggestions.push(format!(
                "drop operation {} ({})",
                op_label(self.plan, op),
                human_duration(d)
            ));
        }
        if suggestions.is_empty() {
            suggestions.push(format!(
                "drop operations from the TT&C zone of window {k} or choose quicker options"
            ));
        }
        let ids: Vec<String> = o
            .behaviors
            .iter()
            .filter_map(|&i| self.coarse.behaviors.get(i).map(|b| b.id.clone()))
            .collect();
        Some(Reason {
            kind: FindingKind::Infeasible,
            refusal: None,
            constraint: ConstraintKind::Window,
            behaviors: ids,
            message: format!(
                "the work placed in window {k} ({} to {}) does not fit: {assumed} it ends at {}, {} after the window closes; operations past the end: {}",
                w.start,
                w.end,
                self.ctx.job.origin.plus(o.end).to_iso(),
                human_duration(o.by),
                listed.join(", ")
            ),
            window: Some(w),
            energy: None,
            suggestion: suggestions.join("; or "),
        })
    }

    /// The operations in window `k`'s bracket (not its entry or exit), in order, with their
    /// time.
    fn zone(&self, k: usize) -> Vec<(usize, f64)> {
        let mut in_zone: Vec<(usize, f64)> = Vec::new();
        for (i, b) in self.coarse.behaviors.iter().enumerate() {
            if b.window != Some(k) || b.bracket.is_some() {
                continue;
            }
            if let Some(op) = self.op_of(i) {
                match in_zone.last_mut() {
                    Some(last) if last.0 == op => last.1 += b.duration,
                    _ => in_zone.push((op, b.duration)),
                }
            }
        }
        in_zone
    }

    /// Move the last operations of the zone, enough to free `by` seconds, to the next window.
    fn move_to_next(&self, k: usize, by: f64, in_zone: &[(usize, f64)]) -> Option<String> {
        let mut moved = Vec::new();
        let mut freed = 0.0;
        for &(op, d) in in_zone.iter().rev() {
            moved.insert(0, op);
            freed += d;
            if freed + 1e-6 >= by {
                break;
            }
        }
        if freed + 1e-6 < by || moved.is_empty() {
            return None;
        }
        let next = (self.coarse.behaviors.iter().enumerate())
            .find(|(_, b)| {
                b.bracket == Some(crate::model::Bracket::Open) && b.window == Some(k + 1)
            })
            .and_then(|(i, _)| self.op_of(i));
        let target = match next {
            Some(n) => format!(
                "after the TT&C entry of window {} (operation {})",
                k + 1,
                op_label(self.plan, n)
            ),
            None if k + 1 < self.ctx.job.windows.len() => format!(
                "into window {} (after a TT&C entry of window {})",
                k + 1,
                k + 1
            ),
            None => "to a later plan (the forecast has no later window)".into(),
        };
        Some(format!(
            "move operation{} {} {target}",
            if moved.len() > 1 { "s" } else { "" },
            op_ranges(&moved)
        ))
    }

    /// A quicker option for one operation of the zone (the last that has one) that saves
    /// `by` seconds.
    fn quicker_option(&self, k: usize, by: f64, in_zone: &[(usize, f64)]) -> Option<String> {
        for &(op, d) in in_zone.iter().rev() {
            let Some(first) = self
                .coarse
                .behaviors
                .iter()
                .position(|b| b.window == Some(k) && op_of_id(self.seq, &b.id) == Some(op))
            else {
                continue;
            };
            let state = &self.coarse.behaviors[first].state_before;
            let mut alts = alternatives(self.ctx, self.plan, op, state);
            alts.sort_by(|a, b| a.total.total_cmp(&b.total));
            if let Some(a) = alts.first().filter(|a| d - a.total + 1e-6 >= by) {
                return Some(format!(
                    "choose option '{}' for operation {} (saves {})",
                    a.option,
                    op_label(self.plan, op),
                    human_duration(d - a.total)
                ));
            }
        }
        None
    }
}

fn op_of_id(seq: &BehaviorSequence, id: &str) -> Option<usize> {
    seq.behaviors.iter().find(|x| x.id == id)?.operation_index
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
    for (i, b) in coarse.behaviors.iter().enumerate() {
        reasons.extend(link_room(ctx, plan, seq, coarse, i));
        reasons.extend(energy_need(ctx, b));
        reasons.extend(duration_bounds(b));
    }
    // The operator's TT&C brackets, then whether each window holds the work bound to it.
    for f in &coarse.bracket_faults {
        reasons.push(Reason {
            kind: FindingKind::Infeasible,
            refusal: None,
            constraint: ConstraintKind::Window,
            behaviors: vec![f.behavior_id.clone()],
            message: f.message.clone(),
            window: window_ref(ctx, f.window),
            energy: None,
            suggestion: "enter and exit each window's TT&C zone once, in time order, with the window's work between them".into(),
        });
    }
    if !reasons
        .iter()
        .any(|r| r.constraint == ConstraintKind::Window)
    {
        reasons.extend(window_overflow(ctx, plan, seq, coarse, None));
    }
    reasons.extend(best_case_deadlines(ctx, coarse));
    reasons.extend(energy_budget(ctx, seq, coarse, initial_energy));
    if reasons.is_empty() {
        return None;
    }
    Some(no_plan_can_exist(reasons))
}

/// A link-needing behavior (coarse behavior `i`) fits the longest window open after its
/// release, or its own window.
fn link_room(
    ctx: &Ctx,
    plan: &OperationPlan,
    seq: &BehaviorSequence,
    coarse: &CoarsePlan,
    i: usize,
) -> Option<Reason> {
    let b = &coarse.behaviors[i];
    if !b.comm_window && b.window.is_none() {
        return None;
    }
    let from = b.release.unwrap_or(0.0).max(0.0);
    let best = longest_window(ctx, from, b.window);
    let room = best.map_or(0.0, |(_, l)| l);
    if b.duration <= room + 1e-6 {
        return None;
    }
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
        None if b.window.is_some() => "shorten the behavior (fewer shots, a higher downlink rate) or plan it in a longer window".into(),
        None => "shorten the behavior (fewer shots, a higher downlink rate) or split it across windows".into(),
    };
    let which = match b.window {
        Some(k) => format!("window {k}"),
        None => "the longest window".into(),
    };
    Some(Reason {
        kind: FindingKind::Infeasible,
        refusal: None,
        constraint: ConstraintKind::Window,
        behaviors: vec![b.id.clone()],
        message: format!(
            "behavior {} '{}'{op_label} needs the link for {}, but {which}{} offers {}",
            b.id,
            b.behavior,
            human_duration(b.duration),
            if from > 0.0 { " after its release" } else { "" },
            human_duration(room.max(0.0))
        ),
        window: best.and_then(|(k, _)| window_ref(ctx, k)),
        energy: None,
        suggestion,
    })
}

/// A behavior's energy need fits a full battery.
fn energy_need(ctx: &Ctx, b: &PlannedBehavior) -> Option<Reason> {
    let rover = &ctx.job.rover;
    let need = energy_needed(ctx, b);
    (need > rover.energy_max + 1e-9).then(|| Reason {
        kind: FindingKind::Infeasible,
        refusal: None,
        constraint: ConstraintKind::Energy,
        behaviors: vec![b.id.clone()],
        message: format!(
            "behavior {} '{}' needs {need:.1} % at its start (it draws {:.1} % and must stay above the floor of {:.1} %{}), more than a full battery ({:.1} %)",
            b.id,
            b.behavior,
            b.max_drop,
            rover.energy_floor,
            b.min_energy_at_start.map_or(String::new(), |t| format!("; its own threshold is {t:.1} %")),
            rover.energy_max
        ),
        window: None,
        energy: Some(EnergyBudget { needed: need, available: rover.energy_max, floor: rover.energy_floor }),
        suggestion: format!("split {} or choose an option that consumes less", b.id),
    })
}

/// A behavior's duration is within its own bounds.
fn duration_bounds(b: &PlannedBehavior) -> Vec<Reason> {
    let label = format!("{} '{}'", b.id, b.behavior);
    let reason = |message: String, suggestion: &str| Reason {
        kind: FindingKind::Infeasible,
        refusal: None,
        constraint: ConstraintKind::Duration,
        behaviors: vec![b.id.clone()],
        message,
        window: None,
        energy: None,
        suggestion: suggestion.into(),
    };
    let mut reasons = Vec::new();
    if let Some(lo) = b.min_duration.filter(|m| b.duration < m - 1e-6) {
        reasons.push(reason(
            format!(
                "behavior {label} takes {} but must last at least {}",
                human_duration(b.duration),
                human_duration(lo)
            ),
            "change its branch settings or parameters",
        ));
    }
    if let Some(hi) = b.max_duration.filter(|m| b.duration > m + 1e-6) {
        reasons.push(reason(
            format!(
                "behavior {label} takes {} but may last at most {}",
                human_duration(b.duration),
                human_duration(hi)
            ),
            "choose an option with fewer instructions",
        ));
    }
    reasons
}

/// Deadlines in the best case: the chain back to back from the origin.
fn best_case_deadlines(ctx: &Ctx, coarse: &CoarsePlan) -> Vec<Reason> {
    let mut reasons = Vec::new();
    let mut t = 0.0f64;
    for b in &coarse.behaviors {
        t = t.max(b.release.unwrap_or(0.0)) + b.duration;
        if let Some(d) = b.deadline
            && t > d + 0.001
        {
            reasons.push(Reason {
                kind: FindingKind::Infeasible,
                refusal: None,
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
    reasons
}

/// The precheck's verdict: its reasons under a summary of their kinds.
fn no_plan_can_exist(reasons: Vec<Reason>) -> Infeasibility {
    let mut heads: Vec<&str> = Vec::new();
    for r in &reasons {
        let h = match r.constraint {
            ConstraintKind::Window => "the work does not fit the communication windows",
            ConstraintKind::Energy => "the energy budget does not close",
            ConstraintKind::Deadline => "a deadline cannot be met",
            ConstraintKind::Duration => "a duration is out of bounds",
            ConstraintKind::Planner => "the planner found none",
            ConstraintKind::Procedure | ConstraintKind::Behavior | ConstraintKind::Edit => {
                "the model refuses a choice"
            }
        };
        if !heads.contains(&h) {
            heads.push(h);
        }
    }
    let summary = format!(
        "no plan can exist: {} ({} finding{})",
        heads.join("; "),
        reasons.len(),
        if reasons.len() == 1 { "" } else { "s" }
    );
    Infeasibility { summary, reasons }
}

/// The energy budget of the operator's chain, with a charge wherever one can be inserted:
/// between two behaviors, in one of the charge's slots (a charge needs the Sun:
/// [`crate::expand::insertion_slots`]). A behavior that needs more than the chain can give
/// even after a charge at the latest point the slots allow is a reason.
fn energy_budget(
    ctx: &Ctx,
    seq: &BehaviorSequence,
    coarse: &CoarsePlan,
    initial_energy: f64,
) -> Option<Reason> {
    let rover = &ctx.job.rover;
    let charge = coarse
        .insertable
        .iter()
        .find(|i| i.estimate.is_some() && i.target.is_some());
    let target = charge.and_then(|c| c.target).unwrap_or(0.0);
    // The latest a charge can start (`None`: anywhere, a plan stored before slots).
    let last_start = charge
        .and_then(|c| c.slots.as_ref())
        .map(|slots| slots.iter().map(|s| s.to).fold(f64::NEG_INFINITY, f64::max));
    // A charge between behaviors j−1 and j starts after j−1's earliest end.
    let chargeable = |j: usize| -> bool {
        let after = j
            .checked_sub(1)
            .and_then(|p| coarse.behaviors.get(p))
            .map_or(0.0, PlannedBehavior::end);
        last_start.is_none_or(|l| after <= l + 1e-6)
    };
    let mut e = initial_energy;
    // The charge the chain would have after a charge at the latest point allowed so far.
    let mut after_charge: Option<f64> = None;
    let mut used: Vec<String> = Vec::new();
    for (j, b) in coarse.behaviors.iter().enumerate() {
        if charge.is_some() && chargeable(j) {
            after_charge = Some(target);
        }
        // The idle before it, as the PDDL counts it ([`crate::construct`]).
        e = (e + b.idle_drain()).clamp(0.0, rover.energy_max);
        after_charge = after_charge.map(|a| (a + b.idle_drain()).clamp(0.0, rover.energy_max));
        let need = energy_needed(ctx, b);
        if need <= rover.energy_max + 1e-9 && e < need - 1e-9 {
            match (charge, after_charge) {
                (Some(_), Some(best)) if target + 1e-9 >= need && chargeable(j) => {
                    e = target.max(best)
                }
                (Some(_), Some(best)) if best + 1e-9 >= need => e = best,
                _ => {
                    let sun = charge.is_some() && !chargeable(j);
                    let last = last_start.filter(|_| sun);
                    return Some(energy_reason(
                        ctx,
                        seq,
                        coarse,
                        j,
                        (e, need, initial_energy),
                        &used,
                        charge,
                        after_charge,
                        last,
                    ));
                }
            }
        }
        e = (e + b.energy_delta()).clamp(0.0, rover.energy_max);
        after_charge = after_charge.map(|a| (a + b.energy_delta()).clamp(0.0, rover.energy_max));
        used.push(b.id.clone());
    }
    None
}

/// Why behavior `j` of the chain cannot have the `need` it needs: what a charge reaches,
/// that none can be inserted, or that the Sun no longer allows one by then (`sun_limit`:
/// the latest start of a charge, which came before this behavior's earliest start).
#[allow(clippy::too_many_arguments)]
fn energy_reason(
    ctx: &Ctx,
    seq: &BehaviorSequence,
    coarse: &CoarsePlan,
    j: usize,
    (e, need, initial_energy): (f64, f64, f64),
    used: &[String],
    charge: Option<&crate::expand::Insertable>,
    after_charge: Option<f64>,
    sun_limit: Option<f64>,
) -> Reason {
    let rover = &ctx.job.rover;
    let b = &coarse.behaviors[j];
    let iso = |t: f64| ctx.job.origin.plus(t).to_iso();
    let mut names = used.to_vec();
    names.push(b.id.clone());
    // `sun_limit`: no charge can come right before this behavior, as the last slot ended.
    let sunset = charge.zip(sun_limit);
    if let Some((c, last)) = sunset {
        // The operations from this behavior on cannot be supplied.
        let mut ops: Vec<usize> = seq.behaviors[j.min(seq.behaviors.len())..]
            .iter()
            .filter_map(|x| x.operation_index)
            .collect();
        ops.dedup();
        let when = if last.is_finite() {
            format!(
                "a charge can start no later than {} (after that the Sun is too low for a charge to reach {:.0} % before the net power ends)",
                iso(last),
                c.target.unwrap_or(0.0)
            )
        } else {
            "no charge can be had in the plan's span (the Sun is too low)".to_string()
        };
        return Reason {
            kind: FindingKind::Infeasible,
            refusal: None,
            constraint: ConstraintKind::Energy,
            behaviors: names,
            message: format!(
                "energy budget: {when}; with the last charge then, the chain reaches {} '{}' (earliest start {}) with {:.1} %, but it needs {need:.1} % at its start; operations {} cannot be supplied",
                b.id,
                b.behavior,
                iso(b.start),
                after_charge.unwrap_or(e),
                op_ranges(&ops)
            ),
            window: None,
            energy: Some(EnergyBudget {
                needed: need,
                available: after_charge.unwrap_or(e),
                floor: rover.energy_floor,
            }),
            suggestion: format!(
                "drop operations {} or move them before {}, or choose options that consume less before {}",
                op_ranges(&ops),
                if last.is_finite() {
                    iso(last)
                } else {
                    "sunrise".into()
                },
                b.id
            ),
        };
    }
    let why = match (
        charge,
        coarse.insertable.iter().find_map(|i| i.unavailable.clone()),
    ) {
        (Some(c), _) => format!("a charge reaches only {:.1} %", c.target.unwrap_or(0.0)),
        (None, Some(u)) => format!("no charge can be inserted ({u})"),
        (None, None) => "the library has no behavior that charges".into(),
    };
    Reason {
        kind: FindingKind::Infeasible,
        refusal: None,
        constraint: ConstraintKind::Energy,
        behaviors: names,
        message: format!(
            "energy budget: from {initial_energy:.1} % the behaviors before {} leave {e:.1} %, but {} '{}' needs {need:.1} % at its start; {why}",
            b.id, b.id, b.behavior
        ),
        window: None,
        energy: Some(EnergyBudget {
            needed: need,
            available: e,
            floor: rover.energy_floor,
        }),
        suggestion: format!(
            "start with more charge, choose options that consume less before {}, or allow a charge",
            b.id
        ),
    }
}

/// Explains a planner's "no plan" when the prechecks pass: the constraints in play.
/// `proved` says whether the planner proved that no plan exists (its search space was
/// exhausted) rather than stopping at its budget.
pub fn planner_failure(
    ctx: &Ctx,
    plan: &OperationPlan,
    seq: &BehaviorSequence,
    coarse: &CoarsePlan,
    initial_energy: f64,
    why: &str,
    proved: bool,
) -> Infeasibility {
    let windows = window_overflow(ctx, plan, seq, coarse, Some(initial_energy));
    if proved && !windows.is_empty() {
        return Infeasibility {
            summary: format!(
                "proved: no plan exists — the work does not fit the communication windows ({why})"
            ),
            reasons: windows,
        };
    }
    let comm: Vec<String> = coarse
        .behaviors
        .iter()
        .filter(|b| b.comm_window || b.window.is_some())
        .map(|b| b.id.clone())
        .collect();
    let windows: Vec<String> = (0..ctx.job.windows.len())
        .filter_map(|i| window_ref(ctx, i))
        .map(|w| {
            let bound: Vec<&str> = coarse
                .behaviors
                .iter()
                .filter(|b| b.window == Some(w.index))
                .map(|b| b.id.as_str())
                .collect();
            let work: f64 = coarse
                .behaviors
                .iter()
                .filter(|b| b.window == Some(w.index))
                .map(|b| b.duration)
                .sum();
            if bound.is_empty() {
                format!("window {} [{}, {}]", w.index, w.start, w.end)
            } else {
                format!(
                    "window {} [{}, {}] holds {} of bound work ({}) in {}",
                    w.index,
                    w.start,
                    w.end,
                    human_duration(work),
                    bound.join(", "),
                    human_duration(w.length_s)
                )
            }
        })
        .collect();
    let total: f64 = coarse.behaviors.iter().map(|b| b.duration).sum();
    let (summary, suggestion) = if proved {
        (
            format!("proved: no plan exists ({why})"),
            "the planner searched every schedule and none meets the windows, the energy needs and the order together: move operations to a later window, choose quicker options, or drop operations (a larger planner budget cannot help)",
        )
    } else {
        (
            format!("the planner found no plan within its budget: {why}"),
            "reorder behaviors so link-needing work falls in windows, drop or shorten operations, or raise the planner budget (no plan was found, but none was proved impossible)",
        )
    };
    Infeasibility {
        summary,
        reasons: vec![Reason {
            kind: FindingKind::Infeasible,
            refusal: None,
            constraint: ConstraintKind::Planner,
            behaviors: comm.clone(),
            message: format!(
                "{} behaviors need the link ({}); {}; all {} behaviors take {} in sequence",
                comm.len(),
                comm.join(", "),
                windows.join("; "),
                coarse.behaviors.len(),
                human_duration(total)
            ),
            window: None,
            energy: None,
            suggestion: suggestion.into(),
        }],
    }
}

/// The finding for a stage that the model refused ([`crate::expand::FaultKind::Refused`] or
/// `Unavailable`): which behavior, instruction, procedure and time, why, and what the
/// operator could revise. `stage` is the stage that met it (1–7); `before` names the
/// operator's behavior that an inserted behavior (a charge the planner placed) came before.
pub fn refusal(
    ctx: &Ctx,
    plan: &OperationPlan,
    seq: Option<&BehaviorSequence>,
    error: &StageError,
    stage: u8,
    before: Option<&str>,
) -> Infeasibility {
    let kind = match error.kind() {
        FaultKind::Unavailable => FindingKind::Unavailable,
        _ => FindingKind::Refused,
    };
    let (constraint, refusal) = match error {
        StageError::Compute {
            behavior_id,
            behavior,
            instruction,
            field,
            procedure,
            at,
            ..
        } => (
            ConstraintKind::Procedure,
            Some(Refusal {
                behavior_id: behavior_id.clone(),
                behavior: behavior.clone(),
                instruction: Some(instruction.clone()),
                field: Some(field.clone()),
                procedure: procedure.clone(),
                at: at.map(|t| ctx.job.origin.plus(t).to_iso()),
                stage,
            }),
        ),
        StageError::Behavior {
            behavior_id,
            behavior,
            ..
        }
        | StageError::Position {
            behavior_id,
            behavior,
            ..
        } => (
            ConstraintKind::Behavior,
            Some(Refusal {
                behavior_id: behavior_id.clone(),
                behavior: behavior.clone(),
                instruction: None,
                field: None,
                procedure: None,
                at: None,
                stage,
            }),
        ),
        _ => (ConstraintKind::Edit, None),
    };
    let behaviors: Vec<String> = refusal
        .iter()
        .map(|r| r.behavior_id.clone())
        .chain(before.map(String::from))
        .collect();
    let mut suggestion = refusal_suggestion(ctx, plan, seq, refusal.as_ref(), kind, before);
    if let StageError::Position { want, .. } = error {
        suggestion =
            format!("put the rover at '{want}' first (a move there before it), or {suggestion}");
    }
    let mut message = error.to_string();
    if let Some(at) = refusal.as_ref().and_then(|r| r.at.as_ref()) {
        message = format!("{message} (the instruction starts at {at})");
    }
    if let (Some(b), Some(r)) = (before, &refusal)
        && r.behavior_id != b
    {
        message = format!(
            "{message}; the planner inserted {} before {b}",
            r.behavior_id
        );
    }
    let summary = match kind {
        FindingKind::Unavailable => format!("a procedure did not answer in stage {stage}: {error}"),
        _ => format!("the model refuses the plan in stage {stage}: {error}"),
    };
    Infeasibility {
        summary,
        reasons: vec![Reason {
            kind,
            constraint,
            behaviors,
            message,
            window: None,
            energy: None,
            suggestion,
            refusal,
        }],
    }
}

/// What the operator could change when the model refused `refusal`'s behavior: the
/// operation it belongs to (or, for an inserted one, the operation of the behavior it came
/// before) and that operation's other options.
fn refusal_suggestion(
    ctx: &Ctx,
    plan: &OperationPlan,
    seq: Option<&BehaviorSequence>,
    refusal: Option<&Refusal>,
    kind: FindingKind,
    before: Option<&str>,
) -> String {
    if kind == FindingKind::Unavailable {
        return "the procedure did not answer: once it is back, revise and proceed to plan again (nothing needs to change)".into();
    }
    let Some(r) = refusal else {
        return "revise the operations or the behaviors and proceed again".into();
    };
    let op_of = |id: &str| seq.and_then(|s| op_of_id(s, id));
    // Inserted unless the operator's sequence has it as a behavior of its own (a charge the
    // planner placed in stage 6 is in no sequence yet).
    let inserted = seq.is_some_and(|s| {
        !s.behaviors
            .iter()
            .any(|b| b.id == r.behavior_id && !b.inserted)
    });
    let others = |k: usize| -> String {
        let Some(planned) = plan.operations.get(k) else {
            return String::new();
        };
        let names: Vec<String> = ctx
            .lib
            .library
            .operation(&planned.operation)
            .map(|op| {
                op.options
                    .iter()
                    .filter(|o| o.name != planned.option)
                    .map(|o| format!("'{}'", o.name))
                    .collect()
            })
            .unwrap_or_default();
        if names.is_empty() {
            String::new()
        } else {
            format!(", or choose option {}", names.join(" or "))
        }
    };
    match (inserted, before.and_then(op_of), op_of(&r.behavior_id)) {
        (true, Some(k), _) => format!(
            "the planner's {} '{}' cannot be had where it put it: make it unnecessary or earlier — drop or move operation {} and the work after it (to a time the model allows), or choose options that consume less before it",
            r.behavior_id,
            r.behavior,
            op_label(plan, k)
        ),
        (true, None, _) => format!(
            "the planner's {} '{}' cannot be had where it put it: drop or move the operations after it, or choose options that consume less before it",
            r.behavior_id, r.behavior
        ),
        (false, _, Some(k)) => format!(
            "revise operation {}: move it to another time or place, drop it{}",
            op_label(plan, k),
            others(k)
        ),
        (false, _, None) => format!(
            "revise behavior {} '{}' (its parameters or its place in the order)",
            r.behavior_id, r.behavior
        ),
    }
}
