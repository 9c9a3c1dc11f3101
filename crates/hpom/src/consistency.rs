//! Stage 7 — fine-versus-coarse consistency analysis (SPEC §4): where the planner's timing
//! changed what the instructions compute, and whether the fine plan still meets every
//! constraint; then the next iteration's coarse plan, made of the fine values.
//!
//! Differences are judged with the library's tolerances; the order, windows, brackets and
//! energy are re-checked by [`crate::audit`]. Severity: `info`, `warning` (beyond tolerance;
//! the next iteration re-plans with the fine value), `error` (a constraint the fine plan
//! breaks); each item says whether re-planning can fix it (`fixable`). With a command
//! dictionary, every command is checked against it and the commands' uplink packing
//! ([`crate::commanding`]): each fault is an error that re-planning cannot fix.
//!
//! Design: docs/design/consistency.md

pub use crate::report::{ReportItem, Severity};

use crate::expand::{
    BehaviorInstance, BehaviorSequence, CoarsePlan, Ctx, EPSILON, PlannedBehavior,
};
use crate::solve::{FinePlan, Iterand};
use crate::time::human_duration;
use crate::value::{ParamType, Value};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};

/// Stage 7's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConsistencyReport {
    /// The findings.
    pub items: Vec<ReportItem>,
    /// No warnings and no errors.
    pub consistent: bool,
    /// Every warning and error can be fixed by another iteration.
    pub fixable: bool,
    /// How the fine plan came about when that is worth telling: the pinned prefix left the
    /// iteration without a plan, and it was solved again without the pins.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

struct Cmp {
    items: Vec<ReportItem>,
}

impl Cmp {
    #[allow(clippy::too_many_arguments)]
    fn number(
        &mut self,
        b: &PlannedBehavior,
        ins: Option<(usize, &str)>,
        field: &str,
        coarse: f64,
        fine: f64,
        tol: f64,
        unit: &str,
    ) {
        let delta = fine - coarse;
        if delta.abs() <= tol + 1e-9 {
            return;
        }
        let what = match ins {
            Some((_, n)) => format!("{field} of instruction '{n}' in {} '{}'", b.id, b.behavior),
            None => format!("{field} of {} '{}'", b.id, b.behavior),
        };
        let (c, f) = if unit == "s" {
            (human_duration(coarse), human_duration(fine))
        } else {
            (format!("{coarse:.3}{unit}"), format!("{fine:.3}{unit}"))
        };
        self.items.push(ReportItem {
            severity: Severity::Warning,
            behavior_id: b.id.clone(),
            behavior: b.behavior.clone(),
            instruction: ins.map(|(_, n)| n.to_string()),
            instruction_index: ins.map(|(k, _)| k),
            field: field.into(),
            coarse: Some(Value::Float(coarse)),
            fine: Some(Value::Float(fine)),
            delta: Some(delta),
            tolerance: Some(tol),
            message: format!("{what} changes from {c} (coarse) to {f} (fine) at the planned time"),
            suggestion: "re-plan with the fine value (automatic)".into(),
            fixable: true,
        });
    }

    #[allow(clippy::too_many_arguments)]
    fn error(
        &mut self,
        b: &PlannedBehavior,
        field: &str,
        coarse: Option<Value>,
        fine: Option<Value>,
        message: String,
        suggestion: String,
        fixable: bool,
    ) {
        self.items.push(ReportItem {
            severity: Severity::Error,
            behavior_id: b.id.clone(),
            behavior: b.behavior.clone(),
            instruction: None,
            instruction_index: None,
            field: field.into(),
            delta: match (&coarse, &fine) {
                (Some(c), Some(f)) => c.as_f64().zip(f.as_f64()).map(|(c, f)| f - c),
                _ => None,
            },
            coarse,
            fine,
            tolerance: None,
            message,
            suggestion,
            fixable,
        });
    }
}

fn duration_tol(ctx: &Ctx, coarse: f64) -> f64 {
    let t = &ctx.lib.library.tolerances;
    t.duration_s.max(t.duration_rel * coarse.abs())
}

/// Stage 7 — consistency analysis of a fine plan against the coarse plan it came from,
/// with the independent re-check of [`crate::audit`] (`planned`: the operator's behaviors
/// in order).
pub fn consistency_analysis(
    ctx: &Ctx,
    planned: &[BehaviorInstance],
    coarse: &CoarsePlan,
    fine: &FinePlan,
) -> ConsistencyReport {
    consistency_analysis_with(ctx, planned, coarse, fine, None)
}

/// [`consistency_analysis`] of a planning round that started from telemetry: the audit
/// also re-checks the history and the report's time ([`crate::audit::audit_execution`]).
pub fn consistency_analysis_with(
    ctx: &Ctx,
    planned: &[BehaviorInstance],
    coarse: &CoarsePlan,
    fine: &FinePlan,
    execution: Option<&crate::execution::Execution>,
) -> ConsistencyReport {
    let mut cmp = Cmp { items: Vec::new() };
    let by_id: BTreeMap<&str, &PlannedBehavior> = coarse
        .behaviors
        .iter()
        .map(|b| (b.id.as_str(), b))
        .collect();
    for (k, fb) in fine.behaviors.iter().enumerate() {
        let f = &fb.planned;
        let c = by_id.get(f.id.as_str()).copied().or_else(|| {
            coarse
                .insertable
                .iter()
                .find(|i| i.behavior == f.behavior)
                .and_then(|i| i.estimate.as_ref())
        });
        // Against what the planner scheduled.
        cmp.number(
            f,
            None,
            "duration",
            fb.scheduled_duration,
            f.duration,
            duration_tol(ctx, fb.scheduled_duration),
            "s",
        );
        if let Some(c) = c {
            cmp.estimate(ctx, c, f);
        }
        cmp.constraints(ctx, f, fine.behaviors.get(k + 1).map(|n| &n.planned));
    }
    let mut items = cmp.items;
    items.extend(crate::audit::audit(ctx, planned, fine));
    if let Some(e) = execution {
        items.extend(crate::audit::audit_execution(ctx, e, fine));
    }
    if let Some(d) = &ctx.job.dictionary {
        items.extend(crate::commanding::audit_dictionary(d, fine));
        let not_before = execution.map_or(0.0, |e| e.at);
        items.extend(crate::commanding::audit_uplink(ctx.job, fine, not_before));
    }
    let consistent = !items.iter().any(|i| i.severity >= Severity::Warning);
    let fixable = items
        .iter()
        .filter(|i| i.severity >= Severity::Warning)
        .all(|i| i.fixable);
    ConsistencyReport {
        items,
        consistent,
        fixable,
        note: fine.unpinned.then(|| UNPINNED_NOTE.to_string()),
    }
}

impl Cmp {
    /// The fine behavior against the coarse estimate `c`: its energy, and each instruction's
    /// duration, energy and parameters.
    fn estimate(&mut self, ctx: &Ctx, c: &PlannedBehavior, f: &PlannedBehavior) {
        let lib = &ctx.lib.library;
        let tol = &lib.tolerances;
        self.number(
            f,
            None,
            "energy",
            c.energy_delta(),
            f.energy_delta(),
            tol.energy,
            " %",
        );
        for (i, (ci, fi)) in c.instructions.iter().zip(&f.instructions).enumerate() {
            if ci.name != fi.name {
                continue;
            }
            let at = Some((i, fi.name.as_str()));
            self.number(
                f,
                at,
                "duration",
                ci.duration,
                fi.duration,
                duration_tol(ctx, ci.duration),
                "s",
            );
            self.number(f, at, "energy", ci.energy, fi.energy, tol.energy, " %");
            let defs = lib.instruction(&fi.name);
            for (name, fv) in &fi.params {
                let Some(cv) = ci.params.get(name) else {
                    continue;
                };
                let def = defs.and_then(|d| d.params.iter().find(|p| &p.name == name));
                let ty = def.map_or(ParamType::Float, |d| d.ty);
                match (cv.as_f64(), fv.as_f64()) {
                    (Some(a), Some(b)) => {
                        let t = def.and_then(|d| d.tolerance).unwrap_or(match ty {
                            ParamType::Angle => tol.angle_deg,
                            ParamType::Duration => duration_tol(ctx, a),
                            _ => tol.numeric_rel * a.abs().max(1e-9),
                        });
                        let (a, b) = if ty == ParamType::Angle {
                            (a, a + ((b - a + 540.0).rem_euclid(360.0) - 180.0))
                        } else {
                            (a, b)
                        };
                        let unit = if ty == ParamType::Angle { "°" } else { "" };
                        self.number(f, at, name, a, b, t, unit);
                    }
                    _ if cv != fv => self.items.push(ReportItem {
                        severity: Severity::Warning,
                        behavior_id: f.id.clone(),
                        behavior: f.behavior.clone(),
                        instruction: Some(fi.name.clone()),
                        instruction_index: Some(i),
                        field: name.clone(),
                        coarse: Some(cv.clone()),
                        fine: Some(fv.clone()),
                        delta: None,
                        tolerance: None,
                        message: format!(
                            "{name} of instruction '{}' in {} changes from '{cv}' to '{fv}'",
                            fi.name, f.id
                        ),
                        suggestion: "re-plan with the fine value (automatic)".into(),
                        fixable: true,
                    }),
                    _ => {}
                }
            }
        }
    }

    /// Constraints re-checked on the fine plan (`next`: the behavior after `f`).
    fn constraints(&mut self, ctx: &Ctx, f: &PlannedBehavior, next: Option<&PlannedBehavior>) {
        if let Some(next) = next {
            let over = f.end() - next.start;
            if over > 0.0005 {
                self.error(
                    f,
                    "overlap",
                    Some(Value::Float(next.start)),
                    Some(Value::Float(f.end())),
                    format!(
                        "{} '{}' now ends at {}, {} after {} starts",
                        f.id,
                        f.behavior,
                        ctx.job.origin.plus(f.end()).to_iso(),
                        human_duration(over),
                        next.id
                    ),
                    "re-plan with the fine duration (automatic)".into(),
                    true,
                );
            }
        }
        if let Some(r) = f.release
            && f.start < r - 1e-6
        {
            self.error(
                f,
                "release",
                Some(Value::Float(r)),
                Some(Value::Float(f.start)),
                format!(
                    "{} starts before its release {}",
                    f.id,
                    ctx.job.origin.plus(r).to_iso()
                ),
                "re-plan (automatic)".into(),
                true,
            );
        }
        if let Some(d) = f.deadline
            && f.end() > d + 0.001
        {
            self.error(f, "deadline", Some(Value::Float(d)), Some(Value::Float(f.end())),
                format!("{} ends at {}, after its deadline {}", f.id,
                    ctx.job.origin.plus(f.end()).to_iso(), ctx.job.origin.plus(d).to_iso()),
                "re-plan with the fine duration; if it persists, move the deadline or shorten the behavior".into(), true);
        }
        if let Some(m) = f.max_duration.filter(|m| f.duration > m + 1e-6) {
            self.error(
                f,
                "max_duration",
                Some(Value::Float(m)),
                Some(Value::Float(f.duration)),
                format!(
                    "{} takes {} at its planned time, more than its maximum {}",
                    f.id,
                    human_duration(f.duration),
                    human_duration(m)
                ),
                "choose another option or move the behavior".into(),
                false,
            );
        }
        if let Some(m) = f.min_duration.filter(|m| f.duration < m - 1e-6) {
            self.error(
                f,
                "min_duration",
                Some(Value::Float(m)),
                Some(Value::Float(f.duration)),
                format!(
                    "{} takes {} at its planned time, less than its minimum {}",
                    f.id,
                    human_duration(f.duration),
                    human_duration(m)
                ),
                "choose another option or move the behavior".into(),
                false,
            );
        }
    }
}

/// What the report says of a fine plan found with the pins released.
pub const UNPINNED_NOTE: &str = "with the settled prefix pinned the iteration had no plan; it was solved again with the pins released, and this plan is that solve's";

/// The next iteration's input: the fine plan's behaviors (inserted ones pinned where the
/// planner put them) with their fine values as the coarse suggestion, and the settled
/// prefix pinned.
///
/// **Why the loop terminates.** Walking the fine plan in time order, a behavior is
/// *settled* when every behavior before it is settled and it has no error finding (its
/// window, brackets, energy and bounds hold at its planned start). A settled behavior is
/// pinned at its planned start with the values computed there; as everything before it is
/// pinned too, the next iteration computes it from the same state at the same time and gets
/// the same values, so it is consistent. The walk stops after the first settled behavior
/// whose fine end passes the next planned start (the behaviors after it must move). So each
/// iteration pins at least one behavior more than the one before — unless the first
/// unsettled behavior has an error finding, which the report shows — and a plan of n
/// behaviors needs at most n + 1 iterations; in practice the settled prefix reaches the
/// first behavior that grew past its successor, so two or three suffice.
pub fn feed_back(
    ctx: &Ctx,
    fine: &FinePlan,
    coarse: &CoarsePlan,
    report: &ConsistencyReport,
) -> Result<(Iterand, CoarsePlan), crate::expand::StageError> {
    let mut behaviors = Vec::with_capacity(fine.behaviors.len());
    let mut sequences = Vec::with_capacity(fine.behaviors.len());
    let mut planned = Vec::with_capacity(fine.behaviors.len());
    let mut settling = true;
    // An overlap with the next behavior is no fault of this one's: it is pinned, and the
    // walk stops after it.
    let faulty: HashSet<&str> = (report.items.iter())
        .filter(|i| i.severity == Severity::Error && i.field != "overlap")
        .map(|i| i.behavior_id.as_str())
        .collect();
    for (k, fb) in fine.behaviors.iter().enumerate() {
        sequences.push(crate::expand::resolve_behavior(ctx.lib, &fb.instance)?);
        behaviors.push(fb.instance.clone());
        let mut p = fb.planned.clone();
        p.pinned = None;
        if settling {
            if faulty.contains(p.id.as_str()) {
                settling = false;
            } else {
                p.pinned = Some(p.start);
                if let Some(next) = fine.behaviors.get(k + 1)
                    && p.end() + EPSILON > next.planned.start + 1e-6
                {
                    settling = false;
                }
            }
        }
        planned.push(p);
    }
    Ok((
        Iterand {
            behaviors: BehaviorSequence { behaviors },
            sequences,
        },
        CoarsePlan {
            behaviors: planned,
            insertable: coarse.insertable.clone(),
            bracket_faults: coarse.bracket_faults.clone(),
        },
    ))
}
