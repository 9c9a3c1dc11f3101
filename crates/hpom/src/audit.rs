//! Stage 7's independent re-check of a fine plan: the operator's order, the communication
//! windows and TT&C brackets, the energy floor and each behavior's threshold.
//!
//! This module decides whether an operator is told "consistent", so it shares no logic with
//! what it checks: it does not read the windows the expansion bound, the PDDL encoding, or
//! the planner's verdict. It reads the library's constraints
//! ([`crate::model::Constraints`]) and the operator's behaviors itself.
//!
//! Design: docs/design/consistency.md (the rule it holds the plan to)

use crate::expand::{BehaviorInstance, Ctx, PlannedBehavior};
use crate::expr::{Expr, Scope};
use crate::model::Bracket;
use crate::report::{ReportItem, Severity};
use crate::solve::FinePlan;
use crate::value::Value;
use std::collections::BTreeMap;

/// Slack for comparing times computed by different paths, seconds (well below the plan's ε).
const TIME_SLACK: f64 = 1e-6;
/// Slack for comparing charges, percentage points.
const ENERGY_SLACK: f64 = 1e-6;

struct Vars<'a> {
    layers: [&'a BTreeMap<String, Value>; 2],
    duration: f64,
}

impl Scope for Vars<'_> {
    fn get(&self, name: &str) -> Option<Value> {
        if name == "duration" {
            return Some(Value::Float(self.duration));
        }
        self.layers.iter().find_map(|l| l.get(name).cloned())
    }
}

/// The window a behavior instance names by its own `window` constraint, if any.
fn own_window(ctx: &Ctx, inst: &BehaviorInstance, duration: f64) -> Result<Option<usize>, String> {
    let Some(kind) = ctx.lib.library.behavior(&inst.behavior) else {
        return Err(format!("no behavior '{}' in the library", inst.behavior));
    };
    let Some(text) = &kind.constraints.window else {
        return Ok(None);
    };
    let vars = Vars {
        layers: [&inst.params, &inst.branches],
        duration,
    };
    let k = Expr::parse(text)
        .and_then(|e| e.eval_f64(&vars))
        .map_err(|e| format!("constraints/window '{text}': {e}"))?;
    if k.fract() != 0.0 || k < 0.0 || k as usize >= ctx.job.windows.len() {
        return Err(format!(
            "constraints/window '{text}' gives {k}, not one of the job's {} window(s)",
            ctx.job.windows.len()
        ));
    }
    Ok(Some(k as usize))
}

fn finding(
    b: &PlannedBehavior,
    field: &str,
    coarse: Option<f64>,
    fine: Option<f64>,
    message: String,
    suggestion: &str,
    fixable: bool,
) -> ReportItem {
    ReportItem {
        severity: Severity::Error,
        behavior_id: b.id.clone(),
        behavior: b.behavior.clone(),
        instruction: None,
        instruction_index: None,
        field: field.into(),
        coarse: coarse.map(Value::Float),
        fine: fine.map(Value::Float),
        delta: coarse.zip(fine).map(|(c, f)| f - c),
        tolerance: None,
        message,
        suggestion: suggestion.into(),
        fixable,
    }
}

/// Re-checks `fine` against the rule above. `planned` is the operator's behaviors in the
/// operator's order (stage 2's sequence, or the fed-back one of a later iteration; behaviors
/// the planner inserted are skipped there and checked only for the link and energy).
pub fn audit(ctx: &Ctx, planned: &[BehaviorInstance], fine: &FinePlan) -> Vec<ReportItem> {
    let mut items = Vec::new();
    let bound = bracket_windows(ctx, planned, fine, &mut items);
    items.extend(operator_order(planned, fine));
    for fb in &fine.behaviors {
        let b = &fb.planned;
        // Bound to a window the job does not have: nothing more to check of it here.
        let Some(link) = link_findings(ctx, bound.get(b.id.as_str()).copied(), b) else {
            continue;
        };
        items.extend(link);
        items.extend(energy_findings(ctx, b));
    }
    items.extend(idle_intervals(ctx, fine));
    items
}

/// The bracket rule, walked in the operator's order: the window each behavior belongs to
/// (its own, or the TT&C zone it lies in). Faults of the rule go to `items`.
fn bracket_windows<'p>(
    ctx: &Ctx,
    planned: &'p [BehaviorInstance],
    fine: &FinePlan,
    items: &mut Vec<ReportItem>,
) -> BTreeMap<&'p str, usize> {
    let by_id: BTreeMap<&str, &PlannedBehavior> = fine
        .behaviors
        .iter()
        .map(|f| (f.planned.id.as_str(), &f.planned))
        .collect();
    let mut zone: Option<usize> = None;
    let mut bound: BTreeMap<&str, usize> = BTreeMap::new();
    for inst in planned.iter().filter(|i| !i.inserted) {
        let Some(b) = by_id.get(inst.id.as_str()) else {
            continue;
        };
        let kind = ctx.lib.library.behavior(&inst.behavior);
        let own = match own_window(ctx, inst, b.duration) {
            Ok(w) => w,
            Err(m) => {
                items.push(finding(
                    b,
                    "window",
                    None,
                    None,
                    m,
                    "fix the library",
                    false,
                ));
                None
            }
        };
        let bracket = kind.and_then(|k| k.constraints.bracket);
        let window = match (bracket, own) {
            (Some(Bracket::Open), Some(k)) => {
                zone = Some(k);
                Some(k)
            }
            (Some(Bracket::Close), Some(k)) => {
                if zone != Some(k) {
                    items.push(finding(
                        b,
                        "bracket",
                        None,
                        None,
                        format!(
                            "{} '{}' exits the TT&C zone of window {k}, which is not the zone the rover is in",
                            b.id, b.behavior
                        ),
                        "enter and exit each window's TT&C zone once, in time order",
                        false,
                    ));
                }
                zone = None;
                Some(k)
            }
            (_, Some(k)) => Some(k),
            (_, None) => zone,
        };
        if let Some(k) = window {
            bound.insert(inst.id.as_str(), k);
        }
    }
    bound
}

/// The operator's behaviors run in the operator's order.
fn operator_order(planned: &[BehaviorInstance], fine: &FinePlan) -> Option<ReportItem> {
    let want: Vec<&str> = planned
        .iter()
        .filter(|i| !i.inserted)
        .map(|i| i.id.as_str())
        .collect();
    let mut got: Vec<&PlannedBehavior> = fine
        .behaviors
        .iter()
        .filter(|f| !f.instance.inserted)
        .map(|f| &f.planned)
        .collect();
    got.sort_by(|x, y| x.start.total_cmp(&y.start));
    let got_ids: Vec<&str> = got.iter().map(|b| b.id.as_str()).collect();
    if got_ids == want {
        return None;
    }
    let b = got
        .iter()
        .zip(&want)
        .find(|(b, w)| b.id != **w)
        .map(|(b, _)| *b)
        .or_else(|| got.first().copied())?;
    Some(finding(
        b,
        "order",
        None,
        Some(b.start),
        format!(
            "the fine plan runs the operator's behaviors in the order {} instead of {}",
            got_ids.join(", "),
            want.join(", ")
        ),
        "report this plan: the planner must keep the operator's order",
        false,
    ))
}

/// A behavior lies inside the window it is bound to (`bound`), or, if it needs the link,
/// inside some window. `None` if it is bound to a window the job does not have.
fn link_findings(ctx: &Ctx, bound: Option<usize>, b: &PlannedBehavior) -> Option<Vec<ReportItem>> {
    let job = ctx.job;
    let iso = |t: f64| job.origin.plus(t).to_iso();
    let needs_link =
        (ctx.lib.library.behavior(&b.behavior)).is_some_and(|k| k.constraints.comm_window);
    let mut items = Vec::new();
    match bound {
        Some(k) => {
            let &(a, e) = job.windows.get(k)?;
            if b.start < a - TIME_SLACK {
                items.push(finding(
                    b,
                    "window",
                    Some(a),
                    Some(b.start),
                    format!(
                        "{} '{}' belongs to window {k} ({} to {}) but starts at {}, before the window opens",
                        b.id, b.behavior, iso(a), iso(e), iso(b.start)
                    ),
                    "re-plan (automatic)",
                    true,
                ));
            }
            if b.end() > e + TIME_SLACK {
                items.push(finding(
                    b,
                    "window",
                    Some(e),
                    Some(b.end()),
                    format!(
                        "{} '{}' belongs to window {k} ({} to {}) but ends at {}, {:.3} s after the link is lost",
                        b.id, b.behavior, iso(a), iso(e), iso(b.end()), b.end() - e
                    ),
                    "re-plan with the fine duration (automatic); if it persists, move work to a later window or choose a quicker option",
                    true,
                ));
            }
        }
        None if needs_link => {
            let inside = job
                .windows
                .iter()
                .any(|&(a, e)| b.start >= a - TIME_SLACK && b.end() <= e + TIME_SLACK);
            if !inside {
                items.push(finding(
                    b,
                    "window",
                    None,
                    Some(b.end()),
                    format!(
                        "{} '{}' needs the link from {} to {}, which is not inside one window",
                        b.id,
                        b.behavior,
                        iso(b.start),
                        iso(b.end())
                    ),
                    "re-plan with the fine duration (automatic); if it persists, choose a shorter option",
                    true,
                ));
            }
        }
        None => {}
    }
    Some(items)
}

/// Energy: every instruction's change from the behavior's start stays above the floor, and
/// the behavior starts with its threshold.
fn energy_findings(ctx: &Ctx, b: &PlannedBehavior) -> Vec<ReportItem> {
    let iso = |t: f64| ctx.job.origin.plus(t).to_iso();
    let mut items = Vec::new();
    let floor = ctx.lib.library.rover.energy_floor;
    let max = ctx.lib.library.rover.energy_max;
    let mut e = b.energy_start;
    let mut low = (e, b.start);
    for ins in &b.instructions {
        e = (e + ins.energy).min(max);
        if e < low.0 {
            low = (e, ins.start + ins.duration);
        }
    }
    if low.0 < floor - ENERGY_SLACK {
        items.push(finding(
            b,
            "energy_floor",
            Some(floor),
            Some(low.0),
            format!(
                "the charge falls to {:.2} % at {} during {} '{}', below the floor of {floor:.1} %",
                low.0,
                iso(low.1),
                b.id,
                b.behavior
            ),
            "re-plan with the fine energy (a charge before it, automatic); if it persists, choose options that consume less",
            true,
        ));
    }
    if let Some(t) = b.min_energy_at_start
        && b.energy_start < t - ENERGY_SLACK
    {
        items.push(finding(
            b,
            "energy_threshold",
            Some(t),
            Some(b.energy_start),
            format!(
                "{} '{}' starts with {:.2} % but needs {t:.1} %",
                b.id, b.behavior, b.energy_start
            ),
            "re-plan with the fine energy (a charge before it, automatic)",
            true,
        ));
    }
    items
}

/// How finely an idle interval is walked for its lowest charge, seconds.
const IDLE_STEP: f64 = 1800.0;

/// The charge while the rover idles between two behaviors, walked with the power model from
/// the end of the one to the start of the next (where the Sun rises or sets, the lowest
/// charge can lie inside the wait): never below the floor, and arriving at the charge the
/// next behavior starts with. A behavior done (telemetry) starts from its report, so the
/// waits around history are left out.
fn idle_intervals(ctx: &Ctx, fine: &FinePlan) -> Vec<ReportItem> {
    let rover = &ctx.lib.library.rover;
    let iso = |t: f64| ctx.job.origin.plus(t).to_iso();
    let mut items = Vec::new();
    for pair in fine.behaviors.windows(2) {
        let (a, b) = (&pair[0].planned, &pair[1].planned);
        let gap = b.start - a.end();
        if a.executed || b.executed || gap <= TIME_SLACK {
            continue;
        }
        // Idle where `a` left the rover: its place and attitude are `b`'s at its start.
        let mut snap = crate::procedure::RoverSnapshot {
            time: ctx.job.origin.plus(a.end()),
            position: b.state_before.position,
            waypoint: b.state_before.waypoint.clone(),
            heading_deg: b.state_before.heading,
            roll_deg: b.state_before.roll,
            pitch_deg: b.state_before.pitch,
            work_mode: rover.idle_mode.clone(),
            energy: a.energy_end,
        };
        let steps = (gap / IDLE_STEP).ceil().max(1.0) as usize;
        let h = gap / steps as f64;
        let mut low = (a.energy_end, a.end());
        for k in 1..=steps {
            let de = match crate::procedure::power::energy_balance(
                ctx.job,
                &snap,
                &rover.idle_mode,
                h,
            ) {
                Ok(de) => de,
                Err(m) => {
                    items.push(finding(
                        b,
                        "idle_energy",
                        None,
                        None,
                        format!(
                            "the idle before {} '{}' cannot be computed: {m}",
                            b.id, b.behavior
                        ),
                        "revise the plan around this wait",
                        false,
                    ));
                    break;
                }
            };
            snap.energy = (snap.energy + de).min(rover.energy_max);
            snap.time = snap.time.plus(h);
            if snap.energy < low.0 {
                low = (snap.energy, a.end() + k as f64 * h);
            }
        }
        if low.0 < rover.energy_floor - ENERGY_SLACK {
            items.push(finding(
                b,
                "energy_floor",
                Some(rover.energy_floor),
                Some(low.0),
                format!(
                    "the charge falls to {:.2} % at {} while the rover idles between {} and {}, below the floor of {:.1} %",
                    low.0,
                    iso(low.1),
                    a.id,
                    b.id,
                    rover.energy_floor
                ),
                "re-plan with the fine energy (a charge before the wait, automatic); if it persists, shorten the wait or move the work",
                true,
            ));
        }
        // Half a point: the walk's steps and the expansion's need not fall on the same
        // instants, and the Sun's power is smooth.
        if (snap.energy - b.energy_start).abs() > 0.5 {
            items.push(finding(
                b,
                "idle_energy",
                Some(snap.energy),
                Some(b.energy_start),
                format!(
                    "{} '{}' starts with {:.2} %, but idling from {}'s end ({:.2} %) gives {:.2} %",
                    b.id, b.behavior, b.energy_start, a.id, a.energy_end, snap.energy
                ),
                "re-plan (automatic)",
                true,
            ));
        }
    }
    items
}

/// Re-checks a fine plan of a planning round that started from telemetry, from the
/// execution it started from and nothing the round computed: every behavior done is in the
/// plan exactly as the history keeps it (start, duration, charge), before everything else;
/// and nothing else starts before the report's time (that is the past).
pub fn audit_execution(
    ctx: &Ctx,
    execution: &crate::execution::Execution,
    fine: &FinePlan,
) -> Vec<ReportItem> {
    let iso = |t: f64| ctx.job.origin.plus(t).to_iso();
    let mut items = Vec::new();
    let by_id: BTreeMap<&str, &PlannedBehavior> = fine
        .behaviors
        .iter()
        .map(|f| (f.planned.id.as_str(), &f.planned))
        .collect();
    for h in &execution.executed {
        match by_id.get(h.id.as_str()) {
            None => items.push(finding(
                h,
                "history",
                None,
                None,
                format!(
                    "{} '{}' was done but is missing from the plan",
                    h.id, h.behavior
                ),
                "report this plan: the history must stay",
                false,
            )),
            Some(b) => {
                let same = (b.start - h.start).abs() <= TIME_SLACK
                    && (b.duration - h.duration).abs() <= TIME_SLACK
                    && (b.energy_end - h.energy_end).abs() <= ENERGY_SLACK;
                if !same {
                    items.push(finding(
                        b,
                        "history",
                        Some(h.start),
                        Some(b.start),
                        format!(
                            "{} '{}' was done from {} to {}, but the plan has it from {} to {}",
                            h.id,
                            h.behavior,
                            iso(h.start),
                            iso(h.end()),
                            iso(b.start),
                            iso(b.end())
                        ),
                        "report this plan: the history must stay",
                        false,
                    ));
                }
            }
        }
    }
    let done: Vec<&str> = execution.completed.iter().map(String::as_str).collect();
    for fb in fine
        .behaviors
        .iter()
        .filter(|f| !done.contains(&f.planned.id.as_str()))
    {
        let b = &fb.planned;
        if b.start < execution.at - TIME_SLACK {
            items.push(finding(
                b,
                "past",
                Some(execution.at),
                Some(b.start),
                format!(
                    "{} '{}' starts at {}, before the telemetry time {}",
                    b.id,
                    b.behavior,
                    iso(b.start),
                    iso(execution.at)
                ),
                "report this plan: nothing can be planned in the past",
                false,
            ));
        }
    }
    items
}
