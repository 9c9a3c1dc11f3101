//! The execution loop after acceptance: the flight director's sign-off of the command
//! sequence, telemetry from the rover reconciled against the fine plan, and the input of
//! the planning round that starts from where the rover really is.
//!
//! Pure, like the rest of the crate: the caller parses the report, computes the hash of the
//! bytes it serves, and passes the results to the state machine
//! ([`crate::session::Event::SignOff`], [`crate::session::Event::Telemetry`]).
//! [`reconcile`] compares the report with the fine plan's prediction, each finding with the
//! library's tolerance; [`replan_input`] keeps the completed behaviors as history and
//! computes the others again from the reported state.
//!
//! Design: docs/design/hitl-session.md (the execution loop)

use crate::expand::{
    BehaviorInstance, BehaviorSequence, Brackets, CoarsePlan, Ctx, PlannedBehavior, SimState,
    StageError, instruction_expansion_from, resolve_behavior,
};
use crate::model::TelemetryTolerances;
use crate::procedure::Job;
use crate::solve::{FineBehavior, FinePlan, Iterand};
use crate::time::{Utc, human_duration};
use crate::value::Point;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};
use std::collections::BTreeMap;

/// Where the rover reports it is: a waypoint of the job's map, or a point of its frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ReportedPosition {
    /// A waypoint's name (`S2`).
    Waypoint(String),
    /// Metres east and north in the map's frame.
    Point {
        /// Metres east.
        x: f64,
        /// Metres north.
        y: f64,
    },
}

/// A telemetry report: the rover's state at `at` and the behaviors it has completed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Telemetry {
    /// When the state was measured, UTC.
    pub at: Utc,
    /// Every behavior completed so far, in plan order (ids of the fine plan).
    pub completed: Vec<String>,
    /// Battery charge, percent.
    pub energy: f64,
    /// Where the rover is.
    pub position: ReportedPosition,
    /// Heading, degrees from north through east, if measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f64>,
}

/// A report that does not fit the session: the field (a JSON pointer into the report) and
/// why. Nothing changes when a report is refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error, Serialize, Deserialize)]
#[error("{field}: {message}")]
pub struct TelemetryError {
    /// The JSON pointer of the field at fault (`/at`, `/completed/2`, ...).
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

fn refuse(field: impl Into<String>, message: impl Into<String>) -> TelemetryError {
    TelemetryError {
        field: field.into(),
        message: message.into(),
    }
}

/// One comparison of the report with the plan's prediction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// `state` (the rover's state at the report's time) or a behavior's id.
    pub item: String,
    /// `energy` (percent), `position` (metres), `heading` (degrees) or `end` (seconds).
    pub field: String,
    /// What the fine plan predicted (a number, a point `{x, y}`, or an ISO time).
    pub predicted: Json,
    /// What the report says (null: not reported done).
    pub actual: Json,
    /// Actual minus predicted (for a position, the distance), in the field's unit.
    pub delta: f64,
    /// The library's tolerance for the field.
    pub tolerance: f64,
    /// `|delta|` is beyond the tolerance.
    pub beyond_tolerance: bool,
    /// What was found, in operator terms.
    pub message: String,
}

/// The reconciliation of one telemetry report with the accepted fine plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reconciliation {
    /// The report's time, ISO 8601 UTC with milliseconds.
    pub at: String,
    /// The behaviors reported done.
    pub completed: Vec<String>,
    /// The comparisons.
    pub findings: Vec<Finding>,
    /// A finding was beyond tolerance and behaviors remain: a new planning round starts
    /// from the reported state.
    pub replanned: bool,
    /// The (session-global) iteration whose fine plan the report was compared with.
    pub iteration: u32,
    /// The first iteration of the new planning round, when `replanned`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub new_iteration: Option<u32>,
    /// The report as received.
    pub telemetry: Telemetry,
}

/// What a planning round from telemetry starts from (kept in the session while its plan
/// stands, so a later report is checked against the same history).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// The report's time, seconds from the scenario's start.
    pub at: f64,
    /// The rover's state when the new round's commands can first execute: the report's
    /// charge, position and heading at `at`, the rest as the plan had it, held in the idle
    /// mode until the new commands can be on board (uplink and lead; `at` without a
    /// dictionary).
    pub state: SimState,
    /// The behaviors done, in plan order.
    pub completed: Vec<String>,
    /// Those behaviors as the history keeps them ([`PlannedBehavior::executed`]), ending
    /// by `at`.
    pub executed: Vec<PlannedBehavior>,
    /// Their instances (aligned with `executed`; inserted charges the rover did included).
    pub instances: Vec<BehaviorInstance>,
}

/// A flight director's sign-off of the command sequence of one iteration.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Signoff {
    /// The (session-global) iteration whose commands were signed.
    pub iteration: u32,
    /// SHA-256 (lower-case hex) of the exact `commands.csv` bytes signed.
    pub sha256: String,
    /// Who signed.
    pub by: String,
    /// When, ISO 8601 UTC with milliseconds.
    pub signed_at: String,
    /// The session's revision the sign-off made.
    pub revision: i64,
}

/// The charge, position and heading the fine plan predicts at `t` (seconds from the
/// origin): within a behavior, its instructions' energy up to `t` and, for a move, the
/// straight line between its ends; between two behaviors, the charge going linearly to the
/// next one's start (which counts the idle time).
pub fn predicted_at(ctx: &Ctx, fine: &FinePlan, t: f64) -> (f64, Point, f64) {
    let max = ctx.job.rover.energy_max;
    let point_of = |w: &Option<String>| {
        w.as_ref()
            .and_then(|n| ctx.job.map.waypoint(n))
            .map(|w| w.point())
    };
    let mut order: Vec<&PlannedBehavior> = fine.behaviors.iter().map(|f| &f.planned).collect();
    order.sort_by(|a, b| a.start.total_cmp(&b.start));
    let Some(first) = order.first() else {
        return (0.0, Point { x: 0.0, y: 0.0 }, 0.0);
    };
    if t < first.start {
        let s = &first.state_before;
        return (s.energy, s.position, s.heading);
    }
    for (k, b) in order.iter().enumerate() {
        let next = order.get(k + 1);
        if t < b.end() {
            let mut e = b.energy_start;
            for ins in &b.instructions {
                if ins.start + ins.duration <= t {
                    e += ins.energy;
                } else if ins.start < t && ins.duration > 0.0 {
                    e += ins.energy * (t - ins.start) / ins.duration;
                }
                e = e.min(max);
            }
            let from = b.state_before.position;
            let to = point_of(&b.position_after).unwrap_or(from);
            let f = if b.duration > 0.0 {
                ((t - b.start) / b.duration).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let p = Point {
                x: from.x + (to.x - from.x) * f,
                y: from.y + (to.y - from.y) * f,
            };
            return (e, p, b.state_before.heading);
        }
        match next {
            Some(n) if t < n.start => {
                let span = n.start - b.end();
                let f = if span > 0.0 {
                    ((t - b.end()) / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let s = &n.state_before;
                let e = b.energy_end + (s.energy - b.energy_end) * f;
                return (e, s.position, s.heading);
            }
            Some(_) => continue,
            None => {
                let p = point_of(&b.position_after).unwrap_or(b.state_before.position);
                return (b.energy_end, p, b.state_before.heading);
            }
        }
    }
    let s = &first.state_before;
    (s.energy, s.position, s.heading)
}

fn angle_diff(a: f64, b: f64) -> f64 {
    (b - a + 540.0).rem_euclid(360.0) - 180.0
}

/// Checks a telemetry report against the session's accepted fine plan (`fine`, iteration
/// `iteration` of the session; `previous`: the execution its plan started from, if any) and
/// reconciles it: the findings, and the execution a new planning round starts from when one
/// is beyond tolerance. A report that does not fit (an unknown behavior, a time before the
/// session's start or the previous report, a list out of plan order, a charge out of range,
/// an unknown waypoint) is refused with the field at fault.
pub fn reconcile(
    ctx: &Ctx,
    fine: &FinePlan,
    iteration: u32,
    previous: Option<&Execution>,
    report: &Telemetry,
) -> Result<(Reconciliation, Option<Execution>), TelemetryError> {
    let job = ctx.job;
    let at = report_time(job, previous, report)?;
    check_state(job, report)?;
    let (actual_point, actual_waypoint) = reported_position(job, &report.position)?;
    // The plan in time order, and how much of it the report says is done.
    let mut order: Vec<&FineBehavior> = fine.behaviors.iter().collect();
    order.sort_by(|a, b| a.planned.start.total_cmp(&b.planned.start));
    let done = completed_prefix(&order, iteration, report)?;
    let mut findings = Findings {
        tolerances: &ctx.lib.library.tolerances.telemetry,
        origin: job.origin,
        at,
        items: Vec::new(),
    };
    findings.state(predicted_at(ctx, fine, at), report, actual_point);
    findings.fresh(&order[..done]);
    findings.behind(&order[done..]);
    let findings = findings.items;
    let beyond = findings.iter().any(|f| f.beyond_tolerance);
    let remaining = order[done..].iter().any(|f| !f.instance.inserted);
    let replanned = beyond && remaining;
    let execution = if replanned {
        let mut state = resumed_state(
            job,
            &order,
            done,
            report,
            at,
            (actual_point, actual_waypoint),
        );
        let from = commandable_from(job, &order[done..], at);
        crate::expand::idle_until(ctx, &mut state, from).map_err(|m| {
            refuse(
                "/at",
                format!(
                    "the rover's hold from the report until the new commands are on board ({}) cannot be computed: {m}",
                    job.origin.plus(from).to_iso()
                ),
            )
        })?;
        Some(Execution {
            at,
            state,
            completed: report.completed.clone(),
            executed: history(&order[..done], at),
            instances: order[..done].iter().map(|f| f.instance.clone()).collect(),
        })
    } else {
        None
    };
    Ok((
        Reconciliation {
            at: job.origin.plus(at).to_iso(),
            completed: report.completed.clone(),
            findings,
            replanned,
            iteration,
            new_iteration: None,
            telemetry: report.clone(),
        },
        execution,
    ))
}

/// The report's time, in seconds from the session's start: not before it, nor before the
/// previous report.
fn report_time(
    job: &Job,
    previous: Option<&Execution>,
    report: &Telemetry,
) -> Result<f64, TelemetryError> {
    let at = report.at.since(job.origin);
    if !at.is_finite() || at < 0.0 {
        return Err(refuse(
            "/at",
            format!(
                "{} is before the session's start {}",
                report.at.to_iso(),
                job.origin.to_iso()
            ),
        ));
    }
    if let Some(p) = previous
        && at < p.at
    {
        return Err(refuse(
            "/at",
            format!(
                "{} is before the previous report's time {}",
                report.at.to_iso(),
                job.origin.plus(p.at).to_iso()
            ),
        ));
    }
    Ok(at)
}

/// The reported charge and heading are numbers the rover can have.
fn check_state(job: &Job, report: &Telemetry) -> Result<(), TelemetryError> {
    let max = job.rover.energy_max;
    if !report.energy.is_finite() || report.energy < 0.0 || report.energy > max {
        return Err(refuse(
            "/energy",
            format!("{} is not a charge from 0 to {max} %", report.energy),
        ));
    }
    if let Some(h) = report.heading_deg
        && !h.is_finite()
    {
        return Err(refuse("/heading_deg", "must be a finite number of degrees"));
    }
    Ok(())
}

/// Where the rover is, and the waypoint it is at, if any.
fn reported_position(
    job: &Job,
    position: &ReportedPosition,
) -> Result<(Point, Option<String>), TelemetryError> {
    match position {
        ReportedPosition::Waypoint(name) => match job.map.waypoint(name) {
            Some(w) => Ok((w.point(), Some(w.name.clone()))),
            None => Err(refuse(
                "/position",
                format!("the job's map has no waypoint '{name}'"),
            )),
        },
        ReportedPosition::Point { x, y } => {
            if !x.is_finite() || !y.is_finite() {
                return Err(refuse("/position", "x and y must be finite numbers"));
            }
            let p = Point { x: *x, y: *y };
            // At a waypoint to the centimetre: the behaviors that need the rover there may run.
            let w = job
                .map
                .waypoints
                .iter()
                .find(|w| w.point().distance(p) <= 0.01)
                .map(|w| w.name.clone());
            Ok((p, w))
        }
    }
}

/// How many behaviors of the plan (in time order) the report says are done: its list must
/// be a prefix of the plan, in order, without repeats, including what earlier reports said.
fn completed_prefix(
    order: &[&FineBehavior],
    iteration: u32,
    report: &Telemetry,
) -> Result<usize, TelemetryError> {
    let index: BTreeMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, f)| (f.planned.id.as_str(), i))
        .collect();
    let mut last: Option<usize> = None;
    for (i, id) in report.completed.iter().enumerate() {
        let field = format!("/completed/{i}");
        let Some(&k) = index.get(id.as_str()) else {
            return Err(refuse(
                field,
                format!("the plan (iteration {iteration}) has no behavior '{id}'"),
            ));
        };
        if let Some(l) = last {
            if k == l {
                return Err(refuse(field, format!("'{id}' is listed twice")));
            }
            if k < l {
                return Err(refuse(
                    field,
                    format!(
                        "out of plan order: '{id}' comes before '{}' in the plan",
                        order[l].planned.id
                    ),
                ));
            }
        }
        last = Some(k);
    }
    let done = last.map_or(0, |l| l + 1);
    if let Some(missing) = order[..done]
        .iter()
        .find(|f| !report.completed.contains(&f.planned.id))
    {
        return Err(refuse(
            "/completed",
            format!(
                "'{}' comes before '{}' in the plan but is not listed as completed",
                missing.planned.id,
                order[done - 1].planned.id
            ),
        ));
    }
    if let Some(h) = order[done..].iter().find(|f| f.planned.executed) {
        return Err(refuse(
            "/completed",
            format!(
                "'{}' was reported completed earlier and must be listed",
                h.planned.id
            ),
        ));
    }
    Ok(done)
}

/// The findings of one report, as they are gathered: the state at the report's time, then
/// each behavior's end.
struct Findings<'a> {
    tolerances: &'a TelemetryTolerances,
    origin: Utc,
    /// The report's time, seconds from the origin.
    at: f64,
    items: Vec<Finding>,
}

/// One finding before its verdict: what was compared, and how far apart.
struct Comparison<'a> {
    item: &'a str,
    field: &'a str,
    predicted: Json,
    actual: Json,
    delta: f64,
    tolerance: f64,
}

impl Findings<'_> {
    fn iso(&self, t: f64) -> String {
        self.origin.plus(t).to_iso()
    }

    fn add(&mut self, c: Comparison, what: String) {
        let beyond = c.delta.abs() > c.tolerance + 1e-9;
        self.items.push(Finding {
            item: c.item.into(),
            field: c.field.into(),
            predicted: c.predicted,
            actual: c.actual,
            delta: c.delta,
            tolerance: c.tolerance,
            beyond_tolerance: beyond,
            message: format!(
                "{what}: {} tolerance",
                if beyond { "beyond" } else { "within" }
            ),
        });
    }

    /// The rover's charge, position and heading against what the plan predicted
    /// (`predicted`: [`predicted_at`] the report's time).
    fn state(&mut self, predicted: (f64, Point, f64), report: &Telemetry, actual: Point) {
        let (e, p, h) = predicted;
        let round = |x: f64| (x * 1000.0).round() / 1000.0;
        let at = self.iso(self.at);
        let comparison = Comparison {
            item: "state",
            field: "energy",
            predicted: json!(round(e)),
            actual: json!(report.energy),
            delta: report.energy - e,
            tolerance: self.tolerances.energy,
        };
        self.add(
            comparison,
            format!(
                "the charge at {at} is {:.1} %, the plan predicted {e:.1} % ({:+.1} points)",
                report.energy,
                report.energy - e
            ),
        );
        let dist = p.distance(actual);
        let comparison = Comparison {
            item: "state",
            field: "position",
            predicted: json!({"x": round(p.x), "y": round(p.y)}),
            actual: json!({"x": actual.x, "y": actual.y}),
            delta: dist,
            tolerance: self.tolerances.position_m,
        };
        self.add(
            comparison,
            format!("the rover is {dist:.2} m from where the plan put it at {at}"),
        );
        if let Some(rh) = report.heading_deg {
            let d = angle_diff(h, rh);
            let comparison = Comparison {
                item: "state",
                field: "heading",
                predicted: json!(round(h)),
                actual: json!(rh),
                delta: d,
                tolerance: self.tolerances.heading_deg,
            };
            self.add(
                comparison,
                format!("the heading is {rh:.1}°, the plan predicted {h:.1}° ({d:+.1}°)"),
            );
        }
    }

    /// Each behavior newly done: its planned end against the report's time (the report
    /// comes at the end of the last one; the others ended by then).
    fn fresh(&mut self, done: &[&FineBehavior]) {
        let fresh: Vec<&FineBehavior> = done
            .iter()
            .filter(|f| !f.planned.executed)
            .copied()
            .collect();
        for (k, f) in fresh.iter().enumerate() {
            let b = &f.planned;
            let is_last = k + 1 == fresh.len();
            let delta = if is_last {
                self.at - b.end()
            } else {
                (self.at - b.end()).min(0.0)
            };
            let (end, at) = (self.iso(b.end()), self.iso(self.at));
            let what = if is_last {
                format!(
                    "{} '{}' was planned to end at {end}, reported done at {at} ({})",
                    b.id,
                    b.behavior,
                    signed_duration(delta)
                )
            } else {
                format!(
                    "{} '{}' was planned to end at {end} and was done by {at}",
                    b.id, b.behavior
                )
            };
            let comparison = Comparison {
                item: &b.id,
                field: "end",
                predicted: json!(end),
                actual: json!(at),
                delta,
                tolerance: self.tolerances.time_s,
            };
            self.add(comparison, what);
        }
    }

    /// Behind schedule: planned to be over by the report's time, not reported done.
    fn behind(&mut self, rest: &[&FineBehavior]) {
        let at = self.at;
        for f in rest.iter().filter(|f| f.planned.end() < at) {
            let b = &f.planned;
            let (end, at) = (self.iso(b.end()), self.iso(self.at));
            let comparison = Comparison {
                item: &b.id,
                field: "end",
                predicted: json!(end),
                actual: Json::Null,
                delta: self.at - b.end(),
                tolerance: self.tolerances.time_s,
            };
            self.add(
                comparison,
                format!(
                    "{} '{}' was planned to end at {end}, but is not reported done at {at}",
                    b.id, b.behavior
                ),
            );
        }
    }
}

/// When the new round's first command can execute: the report's time, plus (with a
/// dictionary) the uplink of the largest behavior's commands in the first window that can
/// carry them after the report, and the lead a package needs on board. Largest, as the
/// planner may put any remaining behavior first; the rover holds until then. With no
/// window that can, the report's time: stage 7 then says which commands cannot be sent.
fn commandable_from(job: &Job, remaining: &[&FineBehavior], at: f64) -> f64 {
    use crate::commanding::{Commanding, commanding};
    let Some(dict) = job.dictionary.as_ref() else {
        return at;
    };
    let bytes = remaining
        .iter()
        .map(|f| {
            f.planned
                .instructions
                .iter()
                .filter_map(|i| match commanding(Some(dict), &i.name, i.kind) {
                    Commanding::Command(def) => Some(def.size()),
                    _ => None,
                })
                .sum::<u64>()
        })
        .max()
        .unwrap_or(0);
    let rules = crate::run::uplink_rules(dict);
    // A package holds no more than the limit allows; the rest follows in the next one.
    let bytes = rules
        .max_package
        .map_or(bytes, |m| bytes.min(m.saturating_sub(rules.overhead)));
    if bytes == 0 {
        return at;
    }
    crate::uplink::first_delivery(&crate::run::job_windows(job), &rules, bytes, at)
        .map_or(at, |t| t.max(at))
}

/// The state a replan starts from: the reported charge, place and heading, and the rest of
/// the rover's state as the plan had it when the report came.
fn resumed_state(
    job: &Job,
    order: &[&FineBehavior],
    done: usize,
    report: &Telemetry,
    at: f64,
    (point, waypoint): (Point, Option<String>),
) -> SimState {
    let base = order
        .get(done)
        .map(|f| f.planned.state_before.clone())
        .or_else(|| order.last().map(|f| f.planned.state_before.clone()))
        .unwrap_or_else(|| SimState {
            time: at,
            position: point,
            waypoint: None,
            heading: 0.0,
            roll: 0.0,
            pitch: 0.0,
            work_mode: job.rover.idle_mode.clone(),
            energy: report.energy,
        });
    SimState {
        time: at,
        position: point,
        waypoint,
        heading: report
            .heading_deg
            .map_or(base.heading, |h| h.rem_euclid(360.0)),
        energy: report.energy,
        ..base
    }
}

fn signed_duration(d: f64) -> String {
    if d >= 0.0 {
        format!("{} late", human_duration(d))
    } else {
        format!("{} early", human_duration(-d))
    }
}

/// The completed behaviors as history: marked executed and pinned, and moved earlier where
/// the plan had them end after the report's time (they were done by then), so nothing of
/// the past overlaps what is planned from `at`.
fn history(done: &[&FineBehavior], at: f64) -> Vec<PlannedBehavior> {
    let mut out: Vec<PlannedBehavior> = done.iter().map(|f| f.planned.clone()).collect();
    let mut limit = at;
    for b in out.iter_mut().rev() {
        if b.end() > limit {
            let shift = limit - b.end();
            b.start += shift;
            for i in &mut b.instructions {
                i.start += shift;
            }
            b.state_before.time += shift;
        }
        limit = b.start;
    }
    for b in &mut out {
        b.executed = true;
        b.pinned = Some(b.start);
    }
    out
}

/// Whether `operator` (the operator's behaviors in order, inserted ones left out) begins
/// with the behaviors the rover has done, unchanged; the first that differs otherwise.
pub fn check_history(
    operator: &[BehaviorInstance],
    execution: &Execution,
) -> Result<(), StageError> {
    let done = execution.instances.iter().filter(|i| !i.inserted);
    let mut planned = operator.iter().filter(|i| !i.inserted);
    for h in done {
        let same = planned.next().is_some_and(|b| {
            b.id == h.id
                && b.behavior == h.behavior
                && b.params == h.params
                && b.branches == h.branches
        });
        if !same {
            return Err(StageError::Edit(format!(
                "the rover has done {} '{}' (telemetry at {:.3} s): the behaviors done must come first, unchanged",
                h.id, h.behavior, execution.at
            )));
        }
    }
    Ok(())
}

/// Stage 4 of a planning round from telemetry: the executed behaviors as history, then the
/// operator's other behaviors (`operator`, in order; inserted charges are dropped, the
/// planner inserts what the reported charge needs) computed again from the reported state.
pub fn replan_input(
    ctx: &Ctx,
    operator: &[BehaviorInstance],
    execution: &Execution,
) -> Result<(Iterand, CoarsePlan), StageError> {
    check_history(operator, execution)?;
    let mut behaviors = Vec::new();
    let mut sequences = Vec::new();
    let mut brackets = Brackets::default();
    for (p, inst) in execution.executed.iter().zip(&execution.instances) {
        let mut bound = p.clone();
        brackets.bind(&mut bound, inst.inserted);
        sequences.push(resolve_behavior(ctx.lib, inst)?);
        behaviors.push(inst.clone());
    }
    let rest: Vec<BehaviorInstance> = operator
        .iter()
        .filter(|b| !b.inserted && !execution.completed.contains(&b.id))
        .cloned()
        .collect();
    let rest_seqs = rest
        .iter()
        .map(|i| resolve_behavior(ctx.lib, i))
        .collect::<Result<Vec<_>, _>>()?;
    let rest = BehaviorSequence { behaviors: rest };
    let coarse = instruction_expansion_from(ctx, &execution.state, &rest, &rest_seqs, brackets)?;
    behaviors.extend(rest.behaviors);
    sequences.extend(rest_seqs);
    let mut planned = execution.executed.clone();
    planned.extend(coarse.behaviors);
    Ok((
        Iterand {
            behaviors: BehaviorSequence { behaviors },
            sequences,
        },
        CoarsePlan {
            behaviors: planned,
            insertable: coarse.insertable,
            bracket_faults: coarse.bracket_faults,
        },
    ))
}
