//! Stages 1–4 of SPEC §4: operations and their options → behavior instances with branch
//! settings → multi-branch instruction sequences with every branch point set → flat lists
//! of virtual instructions with every value computed (the coarse plan). The same
//! instruction expansion, run at the planner's start times, gives the fine plan (stage 6).
//!
//! The rover's state is simulated along the way ([`SimState`]): each instruction starts
//! where the previous one ended, sees the rover's time, position, heading, attitude, work
//! mode and energy, and changes them (`sets`, its energy). Between behaviors the rover waits
//! in the library's idle mode, charging or draining by the power model.

use crate::check::{Compiled, branch_value, choice_key};
use crate::expr::{Expr, Scope};
use crate::model::*;
use crate::procedure::{Job, Outputs, ProcedureRequest, Registry, RoverSnapshot};
use crate::scenario::{PlannedOperation, Scenario};
use crate::value::{ParamType, Point, Value};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A fault of a stage, naming what failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum StageError {
    /// The library or scenario is not valid.
    #[error("{0}")]
    Invalid(crate::check::Issues),
    /// A value of an instruction could not be computed.
    #[error(
        "behavior {behavior_id} ('{behavior}'), instruction '{instruction}', {field}: {message}"
    )]
    Compute {
        /// The behavior instance.
        behavior_id: String,
        /// Its kind.
        behavior: String,
        /// The instruction.
        instruction: String,
        /// `duration`, `energy`, `params/NAME` or `sets/FIELD`.
        field: String,
        /// Why.
        message: String,
        /// The procedure that refused, when a procedure did.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        procedure: Option<String>,
        /// Whether the procedure did not answer (a remote one timed out or could not be
        /// reached) rather than refusing the state it was given.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        unavailable: bool,
        /// When the instruction starts, seconds from the scenario's origin.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<f64>,
    },
    /// A behavior cannot be planned as ordered (a precondition, an ordering constraint, a
    /// parameter).
    #[error("behavior {behavior_id} ('{behavior}'): {message}")]
    Behavior {
        /// The behavior instance.
        behavior_id: String,
        /// Its kind.
        behavior: String,
        /// Why.
        message: String,
    },
    /// A behavior needs the rover at a waypoint where it is not (after a report off the
    /// waypoints, or an order that skips the move there).
    #[error(
        "behavior {behavior_id} ('{behavior}'): needs the rover at '{want}', but it is at '{here}'"
    )]
    Position {
        /// The behavior instance.
        behavior_id: String,
        /// Its kind.
        behavior: String,
        /// Where it must start.
        want: String,
        /// Where the rover is.
        here: String,
    },
    /// An operator's edit does not apply.
    #[error("{0}")]
    Edit(String),
    /// The generated PDDL was rejected (an hpom bug).
    #[error("internal error: the generated PDDL is not well formed: {0}")]
    Pddl(String),
    /// The planner failed (not "unsolvable", which is an answer).
    #[error("planner: {0}")]
    Planner(String),
    /// A fault of hpom itself: a stage ran without the data an earlier stage gives, or the
    /// service around it went wrong.
    #[error("internal error: {0}")]
    Internal(String),
}

/// Whose a stage's fault is: what the operator can act on, or what only a fix of hpom can.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// The model refuses something the operator or the planner chose (a procedure that
    /// cannot compute at that time and place, a precondition, an edit that does not apply):
    /// the session waits for revision with a finding.
    Refused,
    /// A procedure did not answer (a remote sub-planner timed out or is unreachable): the
    /// session waits for revision, and the same plan may succeed once it answers.
    Unavailable,
    /// A fault of the system itself (a bug, a malformed generated PDDL, a planner crash, a
    /// store error): the session fails.
    System,
}

impl StageError {
    /// Whose fault this is ([`FaultKind`]); only [`FaultKind::System`] fails a session.
    pub fn kind(&self) -> FaultKind {
        match self {
            StageError::Invalid(_)
            | StageError::Behavior { .. }
            | StageError::Position { .. }
            | StageError::Edit(_) => FaultKind::Refused,
            StageError::Compute { unavailable, .. } => {
                if *unavailable {
                    FaultKind::Unavailable
                } else {
                    FaultKind::Refused
                }
            }
            StageError::Pddl(_) | StageError::Planner(_) | StageError::Internal(_) => {
                FaultKind::System
            }
        }
    }
}

/// Why a value could not be computed, with the procedure that refused it when one did.
#[derive(Clone, Debug)]
struct ValueFault {
    message: String,
    procedure: Option<String>,
    unavailable: bool,
}

impl From<String> for ValueFault {
    fn from(message: String) -> Self {
        ValueFault {
            message,
            procedure: None,
            unavailable: false,
        }
    }
}

/// Stage 1: one operation of the plan with its option and parameters settled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedOp {
    /// The library operation.
    pub operation: String,
    /// The chosen (or default) option.
    pub option: String,
    /// Parameters, defaults filled in.
    pub params: BTreeMap<String, Value>,
}

/// Stage 1's result: the operations in logical order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperationPlan {
    /// The operations.
    pub operations: Vec<PlannedOp>,
}

/// A behavior instance: a behavior kind made concrete (stage 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BehaviorInstance {
    /// Unique id (`b01`, ...; `c01`, ... for behaviors the planner inserted).
    pub id: String,
    /// The behavior kind.
    pub behavior: String,
    /// Index of the operation it comes from (none when inserted by the planner).
    pub operation_index: Option<usize>,
    /// That operation's name.
    pub operation: String,
    /// The option chosen for it.
    pub option: String,
    /// Parameters, all set and typed.
    pub params: BTreeMap<String, Value>,
    /// Every branch point of its sequence, set.
    pub branches: BTreeMap<String, Value>,
    /// Inserted by the planner (a charge, a wait).
    pub inserted: bool,
}

/// Stage 2's result: the behaviors in the order the operator accepted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BehaviorSequence {
    /// The behaviors.
    pub behaviors: Vec<BehaviorInstance>,
}

/// One item of a multi-branch instruction sequence with its branch point set (stage 3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "item", rename_all = "snake_case")]
pub enum ResolvedItem {
    /// A virtual instruction with its arguments evaluated.
    Instruction {
        /// The instruction.
        name: String,
        /// Item arguments in scope for it.
        args: BTreeMap<String, Value>,
    },
    /// A sub-sequence.
    Sequence {
        /// Its name.
        name: String,
        /// Its items.
        items: Vec<ResolvedItem>,
    },
    /// A repeat, with each iteration's items.
    Repeat {
        /// The branch variable.
        name: String,
        /// How many times.
        count: u32,
        /// The items of each iteration.
        iterations: Vec<Vec<ResolvedItem>>,
    },
    /// A choice, with the chosen variant's items.
    Choice {
        /// The branch variable.
        name: String,
        /// The chosen value.
        value: Value,
        /// The variant's items.
        items: Vec<ResolvedItem>,
    },
    /// An optional part.
    Optional {
        /// The branch variable.
        name: String,
        /// Whether it is included.
        included: bool,
        /// Its items (empty when not included).
        items: Vec<ResolvedItem>,
    },
}

/// Stage 3's result for one behavior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstanceSequence {
    /// The behavior instance.
    pub behavior_id: String,
    /// The sequence's items with every branch point set.
    pub items: Vec<ResolvedItem>,
}

/// A virtual instruction with every value computed (stage 4, and the fine plan).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedInstruction {
    /// The instruction.
    pub name: String,
    /// Command, delay or computation.
    pub kind: InstructionKind,
    /// Start, seconds from the origin.
    pub start: f64,
    /// Duration, seconds.
    pub duration: f64,
    /// Net energy change, percent.
    pub energy: f64,
    /// The parameter table's values.
    pub params: BTreeMap<String, Value>,
    /// Which of `params`, `duration`, `energy` are dynamic.
    pub dynamic: Vec<String>,
}

/// A behavior with its computed duration, energy and instructions (stage 4: a coarse
/// behavior; stage 6: a fine one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedBehavior {
    /// The instance id.
    pub id: String,
    /// The behavior kind.
    pub behavior: String,
    /// Start, seconds from the origin.
    pub start: f64,
    /// Duration (sum of its instructions), seconds.
    pub duration: f64,
    /// Battery charge at the start, percent.
    pub energy_start: f64,
    /// Battery charge at the end, percent.
    pub energy_end: f64,
    /// Largest drop below the starting charge during the behavior, percentage points.
    pub max_drop: f64,
    /// The waypoint the rover stands at when it starts.
    pub position_before: Option<String>,
    /// The waypoint it stands at when it ends.
    pub position_after: Option<String>,
    /// Needs the communication link over all.
    pub comm_window: bool,
    /// Not before (seconds from the origin).
    pub release: Option<f64>,
    /// Ends by (seconds from the origin).
    pub deadline: Option<f64>,
    /// Least duration allowed.
    pub min_duration: Option<f64>,
    /// Greatest duration allowed.
    pub max_duration: Option<f64>,
    /// Charge needed at the start, percent.
    pub min_energy_at_start: Option<f64>,
    /// The communication window it is bound to (its own `window` constraint, or the TT&C
    /// bracket the operator placed it in; see [`bind_windows`]): it starts at or after the
    /// window's start and ends at or before its end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<usize>,
    /// The side of a TT&C bracket it is, if it is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bracket: Option<Bracket>,
    /// The start the loop has fixed for this iteration (seconds from the origin): the
    /// behavior was settled at that time in the iteration before (see
    /// [`crate::consistency::feed_back`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pinned: Option<f64>,
    /// The rover has done it (a telemetry report said so): it is history, which a later
    /// planning round keeps as it was and does not plan again
    /// ([`crate::execution::replan_input`]).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub executed: bool,
    /// The instructions, in order.
    pub instructions: Vec<PlannedInstruction>,
    /// The plan table's note.
    pub note: String,
    /// The rover's state when the behavior starts.
    pub state_before: SimState,
    /// The charge gained (or, negative, drawn) while the rover idled before it, from the
    /// end of what came before (or the round's start), percentage points: part of
    /// `energy_start`, and what the PDDL adds at the end of the behavior before it.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub idle_energy: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl PlannedBehavior {
    /// End, seconds from the origin.
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// What the PDDL counts of the wait before it ([`PlannedBehavior::idle_energy`]): a
    /// drain in full, a gain not at all. How long the rover waits is the planner's choice (a
    /// charge it inserts shortens the wait), so a gain counted for this plan's wait would
    /// promise charge that a shorter one does not give; a drain is at most this plan's.
    pub fn idle_drain(&self) -> f64 {
        self.idle_energy.min(0.0)
    }

    /// The net energy change, percentage points.
    pub fn energy_delta(&self) -> f64 {
        self.energy_end - self.energy_start
    }

    /// The charge (percent) it needs at its start: its own threshold, and enough to stay
    /// above `floor` through its largest drop.
    pub fn energy_needed(&self, floor: f64) -> f64 {
        self.min_energy_at_start
            .unwrap_or(0.0)
            .max(if self.max_drop > 0.0 {
                floor + self.max_drop
            } else {
                0.0
            })
    }
}

/// The charge (percent) a behavior needs at its start ([`PlannedBehavior::energy_needed`]
/// with the rover's floor).
pub fn energy_needed(ctx: &Ctx, b: &PlannedBehavior) -> f64 {
    b.energy_needed(ctx.job.rover.energy_floor)
}

/// The rover's simulated state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimState {
    /// Seconds from the origin.
    pub time: f64,
    /// Where.
    pub position: Point,
    /// The waypoint, if at one.
    pub waypoint: Option<String>,
    /// Heading, degrees.
    pub heading: f64,
    /// Roll, degrees.
    pub roll: f64,
    /// Pitch, degrees.
    pub pitch: f64,
    /// Work mode.
    pub work_mode: String,
    /// Charge, percent.
    pub energy: f64,
}

/// What the stages need: the compiled library, the job data and the procedures.
#[derive(Clone, Copy)]
pub struct Ctx<'a> {
    /// The checked library.
    pub lib: &'a Compiled,
    /// Job data for procedures.
    pub job: &'a Job,
    /// The procedures.
    pub registry: &'a Registry,
}

/// The job data of a scenario.
pub fn job_of(lib: &Library, sc: &Scenario) -> Job {
    Job {
        origin: sc.start,
        site: sc.site.clone(),
        rover: lib.rover.clone(),
        map: sc.map.clone(),
        sun_forecast: sc.forecasts.sun.clone(),
        windows: sc
            .forecasts
            .communication
            .iter()
            .map(|w| (w.start.since(sc.start), w.end.since(sc.start)))
            .collect(),
        uplink_bps: sc
            .forecasts
            .communication
            .iter()
            .map(|w| w.uplink_bps.or(lib.rover.uplink_bps).unwrap_or(0.0))
            .collect(),
        dictionary: lib.dictionary.clone(),
        graph: Default::default(),
    }
}

/// The rover's state at the origin (on a DEM, its attitude is the ground's under it).
pub fn initial_state(job: &Job, sc: &Scenario) -> SimState {
    let wp = job.map.waypoint(&sc.rover.position);
    let mut s = SimState {
        time: 0.0,
        position: wp.map_or(Point { x: 0.0, y: 0.0 }, |w| w.point()),
        waypoint: wp.map(|w| w.name.clone()),
        heading: sc.rover.heading_deg.rem_euclid(360.0),
        roll: sc.rover.roll_deg,
        pitch: sc.rover.pitch_deg,
        work_mode: sc.rover.work_mode.clone(),
        energy: sc.rover.energy,
    };
    settle_attitude(job, &mut s);
    s
}

/// On a DEM, the rover's pitch and roll are those of the ground under its footprint for
/// its heading (elsewhere, what the scenario or telemetry said).
fn settle_attitude(job: &Job, state: &mut SimState) {
    let Some(model) = job.map.terrain_model() else {
        return;
    };
    let p = state.position;
    if let Some((pitch, roll)) = crate::terrain::attitude(model, p.x, p.y, state.heading) {
        (state.pitch, state.roll) = (pitch, roll);
    }
}

struct MapScope<'a> {
    layers: Vec<&'a BTreeMap<String, Value>>,
    extra: Option<(&'a SimState, &'a Job)>,
}

impl Scope for MapScope<'_> {
    fn get(&self, name: &str) -> Option<Value> {
        for l in &self.layers {
            if let Some(v) = l.get(name) {
                return Some(v.clone());
            }
        }
        let (s, _) = self.extra?;
        Some(match name {
            "energy" => Value::Float(s.energy),
            "heading" => Value::Float(s.heading),
            "roll" => Value::Float(s.roll),
            "pitch" => Value::Float(s.pitch),
            "time" => Value::Float(s.time),
            "work_mode" => Value::Str(s.work_mode.clone()),
            "position" => s
                .waypoint
                .clone()
                .map_or(Value::Point(s.position), Value::Str),
            _ => return None,
        })
    }

    fn call(&self, name: &str, args: &[Value]) -> Option<Result<Value, String>> {
        let (_, job) = self.extra?;
        let pick = |end: bool| -> Result<Value, String> {
            let i = args
                .first()
                .and_then(Value::as_f64)
                .filter(|i| i.fract() == 0.0 && *i >= 0.0)
                .ok_or_else(|| format!("{name} needs a window index (0, 1, ...)"))?;
            let w = job.windows.get(i as usize).ok_or_else(|| {
                format!(
                    "{name}({i}): the job has {} communication window(s)",
                    job.windows.len()
                )
            })?;
            Ok(Value::Float(if end { w.1 } else { w.0 }))
        };
        match name {
            "window_start" => Some(pick(false)),
            "window_end" => Some(pick(true)),
            _ => None,
        }
    }
}

fn eval(lib: &Compiled, text: &str, scope: &dyn Scope) -> Result<Value, String> {
    match lib.expr_ref(text) {
        Some(e) => e.eval(scope).map_err(|e| format!("'{text}': {e}")),
        None => Expr::parse(text)
            .and_then(|e| e.eval(scope))
            .map_err(|e| format!("'{text}': {e}")),
    }
}

fn eval_f64(lib: &Compiled, text: &str, scope: &dyn Scope) -> Result<f64, String> {
    let v = eval(lib, text, scope)?;
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("'{text}' gives '{v}', not a number"))
}

/// Stage 1 — operation planning: the scenario's operations with options and parameters
/// settled (defaults filled in).
pub fn operation_planning(lib: &Compiled, sc: &Scenario) -> Result<OperationPlan, StageError> {
    crate::check::check_scenario(sc, &lib.library).map_err(StageError::Invalid)?;
    plan_operations(lib, &sc.operations)
}

/// An operation plan from the operator's list (stage 1's edit `set_operations`, and the
/// scenario's list): every operation known, its option known (absent: the default), every
/// parameter set (absent: the default) and of its type.
pub fn plan_operations(
    lib: &Compiled,
    planned: &[PlannedOperation],
) -> Result<OperationPlan, StageError> {
    if planned.is_empty() {
        return Err(StageError::Edit(
            "nothing to plan: the list of operations is empty".into(),
        ));
    }
    let mut operations = Vec::with_capacity(planned.len());
    for (i, po) in planned.iter().enumerate() {
        let op = lib.library.operation(&po.operation).ok_or_else(|| {
            StageError::Edit(format!(
                "operation {}: the library has no operation '{}'",
                i + 1,
                po.operation
            ))
        })?;
        let option = po.option.as_ref().unwrap_or(&op.default_option);
        if !op.options.iter().any(|o| &o.name == option) {
            return Err(StageError::Edit(format!(
                "operation {} ('{}') has no option '{option}'",
                i + 1,
                op.name
            )));
        }
        if let Some(k) = po
            .params
            .keys()
            .find(|k| !op.params.iter().any(|p| &p.name == *k))
        {
            return Err(StageError::Edit(format!(
                "operation {} ('{}') has no parameter '{k}'",
                i + 1,
                op.name
            )));
        }
        let mut params = BTreeMap::new();
        for p in &op.params {
            let v = match (po.params.get(&p.name), &p.default) {
                (Some(v), _) => v.clone(),
                (None, Some(d)) => Value::from_json(d).unwrap_or(Value::Bool(false)),
                (None, None) => {
                    return Err(StageError::Edit(format!(
                        "operation '{}' needs parameter '{}'",
                        op.name, p.name
                    )));
                }
            };
            let v = p.ty.admit(&v, &p.values).map_err(|m| {
                StageError::Edit(format!(
                    "operation {} ('{}') parameter '{}': {m}",
                    i + 1,
                    op.name,
                    p.name
                ))
            })?;
            params.insert(p.name.clone(), v);
        }
        operations.push(PlannedOp {
            operation: op.name.clone(),
            option: option.clone(),
            params,
        });
    }
    Ok(OperationPlan { operations })
}

/// Width of behavior ids for `n` behaviors (`b01`, `b001`, ...).
fn id_width(n: usize) -> usize {
    n.max(1).to_string().len().max(2)
}

/// The behaviors one operation's option makes, in the operation's default order, with
/// parameters and branch settings.
pub fn option_behaviors(
    lib: &Compiled,
    index: usize,
    planned: &PlannedOp,
) -> Result<Vec<BehaviorInstance>, StageError> {
    let library = &lib.library;
    let op = library
        .operation(&planned.operation)
        .ok_or_else(|| StageError::Edit(format!("no operation '{}'", planned.operation)))?;
    let opt = op
        .options
        .iter()
        .find(|o| o.name == planned.option)
        .ok_or_else(|| {
            StageError::Edit(format!(
                "operation '{}' has no option '{}'",
                op.name, planned.option
            ))
        })?;
    let scope = MapScope {
        layers: vec![&planned.params],
        extra: None,
    };
    let mut out = Vec::new();
    for ob in &opt.behaviors {
        let b = library
            .behavior(&ob.behavior)
            .ok_or_else(|| StageError::Edit(format!("no behavior '{}'", ob.behavior)))?;
        let fail = |message: String| StageError::Behavior {
            behavior_id: format!("operation {} ('{}')", index + 1, op.name),
            behavior: b.name.clone(),
            message,
        };
        let mut params = BTreeMap::new();
        for p in &b.params {
            let v = match (ob.params.get(&p.name), &p.default) {
                (Some(text), _) => eval(lib, text, &scope).map_err(&fail)?,
                (None, Some(d)) => Value::from_json(d)
                    .ok_or_else(|| fail(format!("bad default for '{}'", p.name)))?,
                (None, None) => return Err(fail(format!("parameter '{}' is not set", p.name))),
            };
            let v =
                p.ty.admit(&v, &p.values)
                    .map_err(|m| fail(format!("parameter '{}': {m}", p.name)))?;
            params.insert(p.name.clone(), v);
        }
        let mut branches = BTreeMap::new();
        if let Some(points) = lib.branch_points.get(&b.name) {
            for (name, bp) in points {
                let qualified = format!("{}.{name}", b.name);
                let raw = opt
                    .bindings
                    .get(&qualified)
                    .or_else(|| opt.bindings.get(name))
                    .unwrap_or(&bp.default);
                let v = branch_value(bp, raw)
                    .map_err(|m| fail(format!("branch point '{name}': {m}")))?;
                branches.insert(name.clone(), v);
            }
        }
        out.push(BehaviorInstance {
            id: String::new(),
            behavior: b.name.clone(),
            operation_index: Some(index),
            operation: op.name.clone(),
            option: opt.name.clone(),
            params,
            branches,
            inserted: false,
        });
    }
    if !op.default_order.is_empty() {
        let rank = |kind: &str| {
            op.default_order
                .iter()
                .position(|k| k == kind)
                .unwrap_or(usize::MAX)
        };
        out.sort_by_key(|b| rank(&b.behavior));
    }
    Ok(out)
}

/// Stage 2 — coarse behavior sequence: every operation's option made concrete as behavior
/// instances (parameters, branch settings), in the logical order.
pub fn coarse_behaviors(
    lib: &Compiled,
    plan: &OperationPlan,
) -> Result<BehaviorSequence, StageError> {
    let mut behaviors = Vec::new();
    for (i, op) in plan.operations.iter().enumerate() {
        behaviors.extend(option_behaviors(lib, i, op)?);
    }
    let w = id_width(behaviors.len());
    for (k, b) in behaviors.iter_mut().enumerate() {
        b.id = format!("b{:0w$}", k + 1);
    }
    let seq = BehaviorSequence { behaviors };
    check_order(lib, &seq)?;
    Ok(seq)
}

/// Checks the library's `after`/`before` constraints on an order: each constrained
/// behavior needs an instance of the named kind on the right side.
pub fn check_order(lib: &Compiled, seq: &BehaviorSequence) -> Result<(), StageError> {
    for (i, b) in seq.behaviors.iter().enumerate() {
        let Some(kind) = lib.library.behavior(&b.behavior) else {
            continue;
        };
        for a in &kind.constraints.after {
            if !seq.behaviors[..i].iter().any(|x| &x.behavior == a) {
                return Err(StageError::Behavior {
                    behavior_id: b.id.clone(),
                    behavior: b.behavior.clone(),
                    message: format!("must come after a '{a}', and none comes before it"),
                });
            }
        }
        for a in &kind.constraints.before {
            if !seq.behaviors[i + 1..].iter().any(|x| &x.behavior == a) {
                return Err(StageError::Behavior {
                    behavior_id: b.id.clone(),
                    behavior: b.behavior.clone(),
                    message: format!("must come before a '{a}', and none comes after it"),
                });
            }
        }
    }
    Ok(())
}

/// The operator's reordering at stage 2: `order` lists every behavior id once.
pub fn reorder(
    lib: &Compiled,
    seq: &BehaviorSequence,
    order: &[String],
) -> Result<BehaviorSequence, StageError> {
    if order.len() != seq.behaviors.len() {
        return Err(StageError::Edit(format!(
            "the new order lists {} behaviors; the sequence has {}",
            order.len(),
            seq.behaviors.len()
        )));
    }
    let mut out = Vec::with_capacity(order.len());
    for id in order {
        let b = seq
            .behaviors
            .iter()
            .find(|b| &b.id == id)
            .ok_or_else(|| StageError::Edit(format!("no behavior '{id}' in the sequence")))?;
        if out.iter().any(|x: &BehaviorInstance| &x.id == id) {
            return Err(StageError::Edit(format!("behavior '{id}' is listed twice")));
        }
        out.push(b.clone());
    }
    let seq = BehaviorSequence { behaviors: out };
    check_order(lib, &seq)?;
    Ok(seq)
}

/// What the operator changes in one behavior at stage 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BehaviorEdit {
    /// A parameter of the behavior (as the library's parameter types admit).
    Param {
        /// The parameter.
        name: String,
        /// Its new value.
        value: Value,
    },
    /// A branch point of its instruction sequence: a repeat count, an optional part on or
    /// off, or a choice's variant.
    Branch {
        /// The branch point.
        name: String,
        /// Its new setting.
        value: Value,
    },
}

/// The operator's adjustment of one behavior at stage 2 (`id` names the instance).
pub fn adjust_behavior(
    lib: &Compiled,
    seq: &BehaviorSequence,
    id: &str,
    edit: &BehaviorEdit,
) -> Result<BehaviorSequence, StageError> {
    let mut seq = seq.clone();
    let b = seq
        .behaviors
        .iter_mut()
        .find(|b| b.id == id)
        .ok_or_else(|| StageError::Edit(format!("no behavior '{id}' in the sequence")))?;
    let fail = |message: String| StageError::Behavior {
        behavior_id: id.to_string(),
        behavior: b.behavior.clone(),
        message,
    };
    match edit {
        BehaviorEdit::Param { name, value } => {
            let kind = lib
                .library
                .behavior(&b.behavior)
                .ok_or_else(|| fail("the library has no such behavior".into()))?;
            let p = kind
                .params
                .iter()
                .find(|p| &p.name == name)
                .ok_or_else(|| fail(format!("no parameter '{name}'")))?;
            let v =
                p.ty.admit(value, &p.values)
                    .map_err(|m| fail(format!("parameter '{name}': {m}")))?;
            b.params.insert(name.clone(), v);
        }
        BehaviorEdit::Branch { name, value } => {
            let bp = lib
                .branch_points
                .get(&b.behavior)
                .and_then(|points| points.get(name))
                .ok_or_else(|| fail(format!("no branch point '{name}'")))?;
            let v = branch_value(bp, &value.to_json())
                .map_err(|m| fail(format!("branch point '{name}': {m}")))?;
            b.branches.insert(name.clone(), v);
        }
    }
    Ok(seq)
}

/// Stage 3 — multi-branch instruction generation: each behavior's sequence with all its
/// branch points set and item arguments evaluated.
pub fn instruction_generation(
    lib: &Compiled,
    seq: &BehaviorSequence,
) -> Result<Vec<InstanceSequence>, StageError> {
    seq.behaviors
        .iter()
        .map(|b| resolve_behavior(lib, b))
        .collect()
}

/// The kind of behavior `inst` is an instance of, from the library.
fn behavior_kind<'l>(
    lib: &'l Compiled,
    inst: &BehaviorInstance,
) -> Result<&'l Behavior, StageError> {
    lib.library
        .behavior(&inst.behavior)
        .ok_or_else(|| StageError::Behavior {
            behavior_id: inst.id.clone(),
            behavior: inst.behavior.clone(),
            message: "no such behavior in the library".into(),
        })
}

/// Stage 3 for one behavior.
pub fn resolve_behavior(
    lib: &Compiled,
    b: &BehaviorInstance,
) -> Result<InstanceSequence, StageError> {
    let kind = behavior_kind(lib, b)?;
    let seq = lib
        .library
        .sequence(&kind.sequence)
        .ok_or_else(|| StageError::Behavior {
            behavior_id: b.id.clone(),
            behavior: b.behavior.clone(),
            message: format!("no sequence '{}'", kind.sequence),
        })?;
    let mut resolver = Resolver {
        lib,
        b,
        depth: 0,
        budget: MAX_RESOLVED_ITEMS,
    };
    let items = resolver.items(&seq.items, &BTreeMap::new())?;
    Ok(InstanceSequence {
        behavior_id: b.id.clone(),
        items,
    })
}

/// The most items one behavior's sequence may resolve to (repeats multiply: a repeat of
/// 10,000 inside another is 10^8 items, which would exhaust memory, not merely time).
pub const MAX_RESOLVED_ITEMS: usize = 1_000_000;

/// One behavior's sequence being resolved ([`resolve_behavior`]): how deep the walk is in
/// nested sequences and branch points, and how many more items it may resolve to.
struct Resolver<'a> {
    lib: &'a Compiled,
    b: &'a BehaviorInstance,
    depth: usize,
    budget: usize,
}

impl Resolver<'_> {
    fn fail(&self, message: String) -> StageError {
        StageError::Behavior {
            behavior_id: self.b.id.clone(),
            behavior: self.b.behavior.clone(),
            message,
        }
    }

    /// `items` with `args` (the enclosing sequence's arguments) in scope.
    fn items(
        &mut self,
        items: &[SequenceItem],
        args: &BTreeMap<String, Value>,
    ) -> Result<Vec<ResolvedItem>, StageError> {
        self.depth += 1;
        if self.depth > 64 {
            return Err(self.fail("sequences nest more than 64 deep".into()));
        }
        let mut out = Vec::new();
        for item in items {
            self.budget = self.budget.checked_sub(1).ok_or_else(|| {
                self.fail(format!(
                    "the sequence resolves to more than {MAX_RESOLVED_ITEMS} items"
                ))
            })?;
            out.push(match item {
                SequenceItem::Instruction(ii) => ResolvedItem::Instruction {
                    name: ii.instruction.clone(),
                    args: self.args(args, &ii.args)?,
                },
                SequenceItem::Sequence(si) => {
                    let seq = (self.lib.library.sequence(&si.sequence))
                        .ok_or_else(|| self.fail(format!("no sequence '{}'", si.sequence)))?;
                    let inner = self.args(args, &si.args)?;
                    ResolvedItem::Sequence {
                        name: si.sequence.clone(),
                        items: self.items(&seq.items, &inner)?,
                    }
                }
                SequenceItem::Branch(br) => self.branch(&br.branch, args)?,
            });
        }
        self.depth -= 1;
        Ok(out)
    }

    /// The arguments an item is given (`given`, expressions), over the enclosing ones.
    fn args(
        &self,
        args: &BTreeMap<String, Value>,
        given: &BTreeMap<String, String>,
    ) -> Result<BTreeMap<String, Value>, StageError> {
        let b = self.b;
        let scope = MapScope {
            layers: vec![args, &b.branches, &b.params],
            extra: None,
        };
        let mut out = args.clone();
        for (k, text) in given {
            let v = eval(self.lib, text, &scope).map_err(|m| self.fail(m))?;
            out.insert(k.clone(), v);
        }
        Ok(out)
    }

    /// A branch point, resolved with the instance's value for it (or its default).
    fn branch(
        &mut self,
        bp: &BranchPoint,
        args: &BTreeMap<String, Value>,
    ) -> Result<ResolvedItem, StageError> {
        let value = (self.b.branches.get(&bp.name))
            .cloned()
            .map_or_else(|| branch_value(bp, &bp.default), Ok)
            .map_err(|m| self.fail(format!("branch point '{}': {m}", bp.name)))?;
        Ok(match bp.kind {
            BranchKind::Repeat => {
                let n = value
                    .as_f64()
                    .filter(|n| *n >= 0.0 && n.fract() == 0.0 && *n <= 10_000.0)
                    .ok_or_else(|| {
                        self.fail(format!(
                            "repeat '{}' needs a count 0..10000, found {value}",
                            bp.name
                        ))
                    })? as u32;
                let mut iterations = Vec::with_capacity(n as usize);
                for k in 0..n {
                    let mut a = args.clone();
                    a.insert("iteration".into(), Value::Int(i64::from(k)));
                    iterations.push(self.items(&bp.items, &a)?);
                }
                ResolvedItem::Repeat {
                    name: bp.name.clone(),
                    count: n,
                    iterations,
                }
            }
            BranchKind::Choice => {
                let key = choice_key(&value.to_json());
                let items = bp.variants.get(&key).ok_or_else(|| {
                    self.fail(format!("choice '{}' has no variant '{key}'", bp.name))
                })?;
                ResolvedItem::Choice {
                    name: bp.name.clone(),
                    value,
                    items: self.items(items, args)?,
                }
            }
            BranchKind::Optional => {
                let included = value.as_bool().unwrap_or(false);
                ResolvedItem::Optional {
                    name: bp.name.clone(),
                    included,
                    items: if included {
                        self.items(&bp.items, args)?
                    } else {
                        Vec::new()
                    },
                }
            }
        })
    }
}

/// The instructions of a resolved sequence, flattened in order, with their arguments.
pub fn flatten(items: &[ResolvedItem]) -> Vec<(&str, &BTreeMap<String, Value>)> {
    fn go<'a>(items: &'a [ResolvedItem], out: &mut Vec<(&'a str, &'a BTreeMap<String, Value>)>) {
        for it in items {
            match it {
                ResolvedItem::Instruction { name, args } => out.push((name, args)),
                ResolvedItem::Sequence { items, .. }
                | ResolvedItem::Choice { items, .. }
                | ResolvedItem::Optional { items, .. } => go(items, out),
                ResolvedItem::Repeat { iterations, .. } => {
                    iterations.iter().for_each(|i| go(i, out));
                }
            }
        }
    }
    let mut out = Vec::new();
    go(items, &mut out);
    out
}

fn snapshot(job: &Job, s: &SimState) -> RoverSnapshot {
    RoverSnapshot {
        time: job.origin.plus(s.time),
        position: s.position,
        waypoint: s.waypoint.clone(),
        heading_deg: s.heading,
        roll_deg: s.roll,
        pitch_deg: s.pitch,
        work_mode: s.work_mode.clone(),
        energy: s.energy,
    }
}

/// Lets the rover wait in the idle mode until `t` (seconds from the origin).
pub fn idle_until(ctx: &Ctx, state: &mut SimState, t: f64) -> Result<(), String> {
    if t <= state.time + 1e-9 {
        return Ok(());
    }
    let mode = ctx.job.rover.idle_mode.clone();
    // In steps of at most 30 min, each capped at a full battery: a full battery in the
    // morning Sun stays full, and what it cannot take is not there to draw at dusk.
    let gap = t - state.time;
    let steps = (gap / 1800.0).ceil().max(1.0) as usize;
    let h = gap / steps as f64;
    for _ in 0..steps {
        let de =
            crate::procedure::power::energy_balance(ctx.job, &snapshot(ctx.job, state), &mode, h)?;
        state.energy = (state.energy + de).min(ctx.job.rover.energy_max);
        state.time += h;
    }
    state.time = t;
    Ok(())
}

/// Computes one behavior's instructions from `state` (which it advances to the behavior's
/// end). With `previous` (the same behavior computed before), static values are taken from
/// it and only dynamic ones are recomputed (SPEC §2: dynamic parameters follow timing).
pub fn expand_behavior(
    ctx: &Ctx,
    inst: &BehaviorInstance,
    seq: &InstanceSequence,
    state: &mut SimState,
    previous: Option<&PlannedBehavior>,
) -> Result<PlannedBehavior, StageError> {
    expand(ctx, inst, seq, state, previous, Detail::Full)
}

/// How much of a behavior [`expand`] computes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Detail {
    /// Everything the plan shows.
    Full,
    /// All but the operator's note: a sampled start ([`insertion_slots`]) needs only the
    /// duration and whether it computes.
    Timing,
}

/// [`expand_behavior`], the note left empty when `detail` is [`Detail::Timing`].
fn expand(
    ctx: &Ctx,
    inst: &BehaviorInstance,
    seq: &InstanceSequence,
    state: &mut SimState,
    previous: Option<&PlannedBehavior>,
    detail: Detail,
) -> Result<PlannedBehavior, StageError> {
    let x = Expansion::new(ctx, inst)?;
    x.preconditions(state)?;
    let state_before = state.clone();
    let (start, energy_start) = (state.time, state.energy);
    let position_before = state.waypoint.clone();
    let mut min_energy = state.energy;
    let mut instructions = Vec::new();
    let mut all_params: BTreeMap<String, Value> = BTreeMap::new();
    for (k, (name, args)) in flatten(&seq.items).into_iter().enumerate() {
        let prev = previous
            .and_then(|p| p.instructions.get(k))
            .filter(|p| p.name == *name);
        let planned = x.instruction(name, args, prev, state)?;
        min_energy = min_energy.min(state.energy);
        if detail == Detail::Full {
            all_params.extend(planned.params.iter().map(|(k, v)| (k.clone(), v.clone())));
        }
        instructions.push(planned);
    }
    x.effects(state)?;
    let duration = state.time - start;
    let bounds = x.constraints(state, duration)?;
    let note = match detail {
        Detail::Full => x.note(all_params, state, start, energy_start),
        Detail::Timing => String::new(),
    };
    let c = &x.kind.constraints;
    Ok(PlannedBehavior {
        id: inst.id.clone(),
        behavior: inst.behavior.clone(),
        start,
        duration,
        energy_start,
        energy_end: state.energy,
        max_drop: (energy_start - min_energy).max(0.0),
        position_before,
        position_after: state.waypoint.clone(),
        comm_window: c.comm_window,
        release: bounds.release,
        deadline: bounds.deadline,
        min_duration: bounds.min_duration,
        max_duration: bounds.max_duration,
        min_energy_at_start: bounds.min_energy_at_start,
        window: bounds.window,
        bracket: c.bracket,
        pinned: None,
        executed: false,
        instructions,
        note,
        state_before,
        idle_energy: 0.0,
    })
}

/// One behavior instance being computed ([`expand_behavior`]): its kind in the library and
/// what its faults name.
struct Expansion<'a> {
    ctx: &'a Ctx<'a>,
    inst: &'a BehaviorInstance,
    kind: &'a Behavior,
}

/// A behavior's constraints, evaluated at its end.
struct Bounds {
    release: Option<f64>,
    deadline: Option<f64>,
    min_duration: Option<f64>,
    max_duration: Option<f64>,
    min_energy_at_start: Option<f64>,
    window: Option<usize>,
}

impl<'a> Expansion<'a> {
    fn new(ctx: &'a Ctx<'a>, inst: &'a BehaviorInstance) -> Result<Self, StageError> {
        let kind = behavior_kind(ctx.lib, inst)?;
        Ok(Expansion { ctx, inst, kind })
    }

    fn fail(&self, message: String) -> StageError {
        StageError::Behavior {
            behavior_id: self.inst.id.clone(),
            behavior: self.inst.behavior.clone(),
            message,
        }
    }

    /// The behavior's parameters and branches over the rover's state.
    fn scope<'s>(&'s self, state: &'s SimState) -> MapScope<'s> {
        MapScope {
            layers: vec![&self.inst.branches, &self.inst.params],
            extra: Some((state, self.ctx.job)),
        }
    }

    /// The rover is where the behavior starts, in a work mode it accepts.
    fn preconditions(&self, state: &SimState) -> Result<(), StageError> {
        let pre = &self.kind.preconditions;
        if let Some(text) = &pre.position {
            let scope = self.scope(state);
            let want = eval(self.ctx.lib, text, &scope).map_err(|m| self.fail(m))?;
            let here = scope.get("position");
            if here.as_ref() != Some(&want) {
                return Err(StageError::Position {
                    behavior_id: self.inst.id.clone(),
                    behavior: self.inst.behavior.clone(),
                    want: want.to_string(),
                    here: here.map_or("?".into(), |h| h.to_string()),
                });
            }
        }
        if !pre.work_mode.is_empty() && !pre.work_mode.contains(&state.work_mode) {
            return Err(self.fail(format!(
                "needs work mode {}, but the rover is in '{}'",
                pre.work_mode.join(" or "),
                state.work_mode
            )));
        }
        Ok(())
    }

    /// One instruction: its parameters, duration and energy (static ones taken from
    /// `prev`, the same instruction computed before), and the state it leaves.
    fn instruction(
        &self,
        name: &str,
        args: &BTreeMap<String, Value>,
        prev: Option<&PlannedInstruction>,
        state: &mut SimState,
    ) -> Result<PlannedInstruction, StageError> {
        let ins = (self.ctx.lib.library.instruction(name))
            .ok_or_else(|| self.fail(format!("no instruction '{name}'")))?;
        let start = state.time;
        let fault = |field: &str, fault: ValueFault| StageError::Compute {
            behavior_id: self.inst.id.clone(),
            behavior: self.inst.behavior.clone(),
            instruction: name.to_string(),
            field: field.to_string(),
            message: fault.message,
            procedure: fault.procedure,
            unavailable: fault.unavailable,
            at: Some(start),
        };
        let mut src = Source {
            ctx: self.ctx,
            inst: self.inst,
            instruction: name,
            args,
            state: &*state,
            cache: Vec::new(),
        };
        let Values {
            mut locals,
            dynamic,
            duration,
            energy,
        } = values(ins, prev, &mut src).map_err(|(f, m)| fault(&f, m))?;
        let sets = self
            .sets(ins, &locals, args, state)
            .map_err(|(f, m)| fault(&f, m))?;
        // State changes at the end of the instruction.
        state.time += duration;
        state.energy = (state.energy + energy).min(self.ctx.job.rover.energy_max);
        let moved = sets
            .iter()
            .any(|(f, _)| matches!(*f, "position" | "heading"));
        for (field, v) in sets {
            apply_set(self.ctx.job, state, field, v)
                .map_err(|m| fault(&format!("sets/{field}"), m.into()))?;
        }
        if moved {
            settle_attitude(self.ctx.job, state);
        }
        locals.remove("duration");
        Ok(PlannedInstruction {
            name: name.to_string(),
            kind: ins.kind,
            start,
            duration,
            energy,
            params: locals,
            dynamic,
        })
    }

    /// What an instruction sets at its end, evaluated at its start (with its own values);
    /// a fault names its field.
    fn sets(
        &self,
        ins: &VirtualInstruction,
        locals: &BTreeMap<String, Value>,
        args: &BTreeMap<String, Value>,
        state: &SimState,
    ) -> Result<Vec<(&'static str, Value)>, (String, ValueFault)> {
        let scope = MapScope {
            layers: vec![locals, args, &self.inst.branches, &self.inst.params],
            extra: Some((state, self.ctx.job)),
        };
        let mut v = Vec::new();
        for (field, text) in [
            ("position", &ins.sets.position),
            ("heading", &ins.sets.heading),
            ("work_mode", &ins.sets.work_mode),
        ] {
            if let Some(t) = text {
                let value = eval(self.ctx.lib, t, &scope)
                    .map_err(|m| (format!("sets/{field}"), m.into()))?;
                v.push((field, value));
            }
        }
        Ok(v)
    }

    /// The behavior's own effects at its end: where it leaves the rover, in what mode.
    fn effects(&self, state: &mut SimState) -> Result<(), StageError> {
        let pos = match &self.kind.effects.position {
            Some(text) => {
                Some(eval(self.ctx.lib, text, &self.scope(state)).map_err(|m| self.fail(m))?)
            }
            None => None,
        };
        if let Some(p) = pos {
            apply_set(self.ctx.job, state, "position", p).map_err(|m| self.fail(m))?;
        }
        if let Some(m) = &self.kind.effects.work_mode {
            state.work_mode = m.clone();
        }
        Ok(())
    }

    /// The constraints, evaluated with the behavior's `duration` at its end.
    fn constraints(&self, state: &SimState, duration: f64) -> Result<Bounds, StageError> {
        let mut cvars = BTreeMap::new();
        cvars.insert("duration".to_string(), Value::Float(duration));
        let scope = MapScope {
            layers: vec![&cvars, &self.inst.branches, &self.inst.params],
            extra: Some((state, self.ctx.job)),
        };
        let c = &self.kind.constraints;
        let opt = |t: &Option<String>| -> Result<Option<f64>, StageError> {
            t.as_ref()
                .map(|t| eval_f64(self.ctx.lib, t, &scope).map_err(|m| self.fail(m)))
                .transpose()
        };
        let windows = self.ctx.job.windows.len();
        let window = match opt(&c.window)? {
            None => None,
            Some(k) if k.fract() == 0.0 && k >= 0.0 && (k as usize) < windows => Some(k as usize),
            Some(k) => {
                return Err(self.fail(format!(
                    "constraints/window: window {k} does not exist (the job has {windows} communication window(s), numbered from 0)",
                )));
            }
        };
        Ok(Bounds {
            release: opt(&c.release)?,
            deadline: opt(&c.deadline)?,
            min_duration: opt(&c.min_duration)?,
            max_duration: opt(&c.max_duration)?,
            min_energy_at_start: opt(&c.min_energy_at_start)?,
            window,
        })
    }

    /// The behavior's note, with its parameters and its start and end; a fault in it is
    /// shown in the note rather than refusing the behavior.
    fn note(
        &self,
        mut vars: BTreeMap<String, Value>,
        state: &SimState,
        start: f64,
        energy_start: f64,
    ) -> String {
        let Some(text) = &self.kind.note else {
            return String::new();
        };
        vars.insert("energy_start".into(), Value::Float(energy_start));
        vars.insert("energy_end".into(), Value::Float(state.energy));
        vars.insert("start".into(), Value::Float(start));
        vars.insert("end".into(), Value::Float(state.time));
        vars.insert("duration".into(), Value::Float(state.time - start));
        let empty = BTreeMap::new();
        let scope = MapScope {
            layers: vec![&vars, &self.inst.branches, &self.inst.params, &empty],
            extra: Some((state, self.ctx.job)),
        };
        match eval(self.ctx.lib, text, &scope) {
            Ok(v) => v.to_string(),
            Err(m) => format!("(note: {m})"),
        }
    }
}

fn apply_set(job: &Job, state: &mut SimState, field: &str, v: Value) -> Result<(), String> {
    match (field, v) {
        ("position", Value::Str(name)) => {
            let w = job
                .map
                .waypoint(&name)
                .ok_or_else(|| format!("no waypoint '{name}' on the map"))?;
            state.position = w.point();
            state.waypoint = Some(name);
        }
        ("position", Value::Point(p)) => {
            state.position = p;
            state.waypoint = job
                .map
                .waypoints
                .iter()
                .find(|w| w.point().distance(p) < 1e-6)
                .map(|w| w.name.clone());
        }
        ("heading", v) => {
            state.heading = v
                .as_f64()
                .filter(|h| h.is_finite())
                .ok_or_else(|| format!("a heading is a number of degrees, found '{v}'"))?
                .rem_euclid(360.0);
        }
        ("work_mode", Value::Str(m)) => {
            if !job.rover.modes.contains_key(&m) {
                return Err(format!("the rover model has no work mode '{m}'"));
            }
            state.work_mode = m;
        }
        (f, v) => return Err(format!("cannot set {f} to '{v}'")),
    }
    Ok(())
}

/// An instruction's values: its parameters (with `duration` among them while the others
/// are computed), which of them are dynamic, its duration and its energy.
struct Values {
    locals: BTreeMap<String, Value>,
    dynamic: Vec<String>,
    duration: f64,
    energy: f64,
}

/// An instruction's values, static ones taken from `prev` (the same instruction computed
/// before); a fault names its field.
fn values(
    ins: &VirtualInstruction,
    prev: Option<&PlannedInstruction>,
    src: &mut Source,
) -> Result<Values, (String, ValueFault)> {
    let mut locals: BTreeMap<String, Value> = BTreeMap::new();
    let mut dynamic = Vec::new();
    for p in &ins.params {
        let field = || format!("params/{}", p.name);
        let reuse = prev
            .filter(|_| !p.value.is_dynamic())
            .and_then(|pp| pp.params.get(&p.name));
        let v = match reuse {
            Some(v) => v.clone(),
            None => {
                let v = src.value(&p.value, &locals).map_err(|m| (field(), m))?;
                (p.ty.admit(&v, &p.values)).map_err(|m| (field(), m.into()))?
            }
        };
        if p.value.is_dynamic() {
            dynamic.push(p.name.clone());
        }
        locals.insert(p.name.clone(), v);
    }
    let duration = match prev.filter(|_| !ins.duration.is_dynamic()) {
        Some(pp) => pp.duration,
        None => (src.value(&ins.duration, &locals))
            .map_err(|m| ("duration".to_string(), m))?
            .as_f64()
            .filter(|d| d.is_finite() && *d >= 0.0)
            .ok_or_else(|| {
                let m = "must be a number of seconds ≥ 0".to_string();
                ("duration".to_string(), m.into())
            })?,
    };
    if ins.duration.is_dynamic() {
        dynamic.push("duration".into());
    }
    locals.insert("duration".into(), Value::Float(duration));
    let energy = match (&ins.energy, prev) {
        (None, _) => 0.0,
        (Some(s), Some(pp)) if !s.is_dynamic() => pp.energy,
        (Some(s), _) => (src.value(s, &locals))
            .map_err(|m| ("energy".to_string(), m))?
            .as_f64()
            .filter(|e| e.is_finite())
            .ok_or_else(|| {
                let m = "must be a number (percent)".to_string();
                ("energy".to_string(), m.into())
            })?,
    };
    if ins.energy.as_ref().is_some_and(ValueSource::is_dynamic) {
        dynamic.push("energy".into());
    }
    Ok(Values {
        locals,
        dynamic,
        duration,
        energy,
    })
}

/// What an instruction's values are computed from: the behavior instance, the instruction
/// and its arguments, the rover's state at its start, and the procedure outputs already
/// computed for it (by procedure and inputs: one call serves every value that asks).
struct Source<'a> {
    ctx: &'a Ctx<'a>,
    inst: &'a BehaviorInstance,
    instruction: &'a str,
    args: &'a BTreeMap<String, Value>,
    state: &'a SimState,
    /// Outputs by procedure and inputs (an instruction calls a few procedures at most).
    cache: Vec<(String, BTreeMap<String, Value>, Outputs)>,
}

impl Source<'_> {
    /// One value of the instruction, with its values so far (`locals`) in scope.
    fn value(
        &mut self,
        src: &ValueSource,
        locals: &BTreeMap<String, Value>,
    ) -> Result<Value, ValueFault> {
        let (ctx, inst, instruction, args, state) =
            (self.ctx, self.inst, self.instruction, self.args, self.state);
        let cache = &mut self.cache;
        let scope = MapScope {
            layers: vec![locals, args, &inst.branches, &inst.params],
            extra: Some((state, ctx.job)),
        };
        match src {
            ValueSource::Number(x) => Ok(Value::Float(*x)),
            ValueSource::Text(t) => Ok(eval(ctx.lib, t, &scope)?),
            ValueSource::Expr(e) => Ok(eval(ctx.lib, &e.expr, &scope)?),
            ValueSource::Const(c) => Ok(Value::from_json(&c.value)
                .ok_or_else(|| format!("'{}' is not a value", c.value))?),
            ValueSource::Procedure(p) => {
                let mut inputs = BTreeMap::new();
                for (k, text) in &p.inputs {
                    inputs.insert(k.clone(), eval(ctx.lib, text, &scope)?);
                }
                let known = (cache.iter())
                    .position(|(name, given, _)| *name == p.procedure && *given == inputs);
                let k = match known {
                    Some(k) => k,
                    None => {
                        let req = ProcedureRequest {
                            procedure: p.procedure.clone(),
                            behavior_id: inst.id.clone(),
                            behavior: inst.behavior.clone(),
                            instruction: instruction.to_string(),
                            state: snapshot(ctx.job, state),
                            params: inst.params.clone(),
                            branches: inst.branches.clone(),
                            inputs,
                        };
                        let out = ctx.registry.call(ctx.job, &req).map_err(|e| ValueFault {
                            message: e.to_string(),
                            procedure: Some(p.procedure.clone()),
                            unavailable: matches!(
                                e,
                                crate::procedure::ProcedureError::Timeout { .. }
                                    | crate::procedure::ProcedureError::Transport { .. }
                            ),
                        })?;
                        cache.push((req.procedure, req.inputs, out));
                        cache.len() - 1
                    }
                };
                cache[k]
                    .2
                    .get(&p.output)
                    .cloned()
                    .ok_or_else(|| ValueFault {
                        message: format!("procedure '{}' returned no '{}'", p.procedure, p.output),
                        procedure: Some(p.procedure.clone()),
                        unavailable: false,
                    })
            }
        }
    }
}

/// One ε: the least separation of interfering happenings in PDDL 2.1 plans (VAL `-t 0.001`).
pub const EPSILON: f64 = 0.001;

/// Rounds seconds to the millisecond.
pub fn round_ms(t: f64) -> f64 {
    (t * 1000.0).round() / 1000.0
}

/// Where work that needs window `k`'s link can lie in a plan: from its start (one ε later
/// when the window opens after the origin, as its timed literal must come first) to one ε
/// before its end, the instant the link is lost (a behavior's end and the literal that
/// closes the window are separate happenings). `None` when there is no such window.
pub fn usable_span(job: &Job, k: usize) -> Option<(f64, f64)> {
    let &(a, b) = job.windows.get(k)?;
    let lo = if a <= 0.0 { 0.0 } else { round_ms(a) + EPSILON };
    Some((lo, round_ms(b) - EPSILON))
}

/// The earliest start `s ≥ from` at which `[s, s + d]` fits inside a window's usable span
/// ([`usable_span`]): window `only` if given, any window otherwise.
pub fn earliest_in_window(job: &Job, from: f64, d: f64, only: Option<usize>) -> Option<f64> {
    (0..job.windows.len())
        .filter(|k| only.is_none_or(|o| o == *k))
        .find_map(|k| {
            let (lo, hi) = usable_span(job, k)?;
            let s = from.max(lo);
            (s + d <= hi + 1e-9).then_some(s)
        })
}

/// A TT&C bracket that does not close as the operator wrote it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BracketFault {
    /// The behavior instance where the fault shows.
    pub behavior_id: String,
    /// The window concerned.
    pub window: usize,
    /// What is wrong, in operator terms.
    pub message: String,
}

/// The TT&C bracket rule: walking the behaviors in the operator's order, an `open` bracket
/// of window k binds every behavior after it to window k, up to and including the `close`
/// of window k (or up to the next `open`); a behavior's own `window` constraint binds it
/// regardless. Behaviors the planner inserted are bound to nothing (they lie wherever the
/// planner put them; between two bound behaviors that is inside the window anyway).
///
/// `inserted[i]` says whether `planned[i]` was inserted. Sets each behavior's
/// [`PlannedBehavior::window`] and returns the faults: a `close` of a window no bracket
/// opened, a bracket for an earlier window than one already opened, a behavior bound to
/// another window than the bracket it lies in.
pub fn bind_windows(planned: &mut [PlannedBehavior], inserted: &[bool]) -> Vec<BracketFault> {
    let mut brackets = Brackets::default();
    planned
        .iter_mut()
        .enumerate()
        .filter_map(|(i, b)| brackets.bind(b, inserted.get(i).copied().unwrap_or(false)))
        .collect()
}

/// The state of the bracket rule along the operator's order ([`bind_windows`], one
/// behavior at a time).
#[derive(Clone, Copy, Debug, Default)]
pub struct Brackets {
    open: Option<usize>,
    last_opened: Option<usize>,
}

impl Brackets {
    /// Binds the next behavior in the operator's order; a fault if it breaks the rule.
    pub fn bind(&mut self, b: &mut PlannedBehavior, inserted: bool) -> Option<BracketFault> {
        if inserted {
            return None;
        }
        let fault = |k: usize, message: String| BracketFault {
            behavior_id: b.id.clone(),
            window: k,
            message,
        };
        match (b.bracket, b.window) {
            (Some(Bracket::Open), Some(k)) => {
                let prev = self.last_opened.filter(|p| *p >= k);
                self.open = Some(k);
                self.last_opened = Some(k);
                prev.map(|p| fault(k, format!(
                    "{} '{}' enters the TT&C zone of window {k} after window {p} was entered: windows come in time order",
                    b.id, b.behavior
                )))
            }
            (Some(Bracket::Close), Some(k)) => {
                let open = self.open.take();
                match open {
                    Some(o) if o == k => None,
                    Some(o) => Some(fault(k, format!(
                        "{} '{}' exits the TT&C zone of window {k}, but the zone entered last is window {o}",
                        b.id, b.behavior
                    ))),
                    None => Some(fault(k, format!(
                        "{} '{}' exits the TT&C zone of window {k}, which no earlier behavior entered",
                        b.id, b.behavior
                    ))),
                }
            }
            (_, Some(k)) => self.open.filter(|o| *o != k).map(|o| fault(k, format!(
                "{} '{}' is bound to window {k}, but the operator placed it in the TT&C zone of window {o}",
                b.id, b.behavior
            ))),
            (_, None) => {
                b.window = self.open;
                None
            }
        }
    }
}

/// Stage 4 — virtual instruction expansion: each behavior's instructions computed in order
/// by their sub-planners, from the rover's simulated state, with a list schedule that waits
/// for releases and windows. The result is the coarse plan: each behavior's suggested
/// duration and energy, plus the estimates for behaviors the planner may insert.
pub fn instruction_expansion(
    ctx: &Ctx,
    initial: &SimState,
    seq: &BehaviorSequence,
    sequences: &[InstanceSequence],
) -> Result<CoarsePlan, StageError> {
    instruction_expansion_from(ctx, initial, seq, sequences, Brackets::default())
}

/// [`instruction_expansion`] from any state, with the bracket rule already walked over the
/// behaviors before `seq` (a planning round that starts from telemetry: the executed
/// behaviors opened a TT&C zone the rest still lies in).
pub fn instruction_expansion_from(
    ctx: &Ctx,
    initial: &SimState,
    seq: &BehaviorSequence,
    sequences: &[InstanceSequence],
    mut brackets: Brackets,
) -> Result<CoarsePlan, StageError> {
    let mut state = initial.clone();
    let mut behaviors = Vec::with_capacity(seq.behaviors.len());
    let mut faults = Vec::new();
    // Where a charge would first be needed (the planner inserts it there): the state before
    // the first behavior whose energy need is not met; else the lowest charge.
    let mut short: Option<SimState> = None;
    let mut lowest: SimState = initial.clone();
    for (inst, s) in seq.behaviors.iter().zip(sequences) {
        let mut before = state.clone();
        let mut trial = state.clone();
        let mut planned = expand_behavior(ctx, inst, s, &mut trial, None)?;
        faults.extend(brackets.bind(&mut planned, inst.inserted));
        let window = planned.window;
        let mut at = before.time;
        if let Some(r) = planned.release {
            at = at.max(r);
        }
        if (planned.comm_window || window.is_some())
            && let Some(s2) = earliest_in_window(ctx.job, at, planned.duration, window)
        {
            at = s2;
        }
        if at > before.time + 1e-9 {
            idle_until(ctx, &mut before, at).map_err(|m| StageError::Behavior {
                behavior_id: inst.id.clone(),
                behavior: inst.behavior.clone(),
                message: m,
            })?;
            trial = before.clone();
            planned = expand_behavior(ctx, inst, s, &mut trial, None)?;
            planned.window = window;
            planned.idle_energy = before.energy - state.energy;
        }
        if short.is_none() && before.energy < energy_needed(ctx, &planned) - 1e-9 {
            short = Some(before.clone());
        }
        if before.energy < lowest.energy {
            lowest = before;
        }
        state = trial;
        behaviors.push(planned);
    }
    // Insertions are sampled from the round's start to past the last window and the last
    // behavior (the planner's charges push work later, never earlier).
    let last = behaviors.last().map_or(initial.time, PlannedBehavior::end);
    let windows_end = ctx.job.windows.iter().map(|w| w.1).fold(last, f64::max);
    let span = (initial.time, windows_end.max(last) + SLOT_HORIZON_MARGIN);
    let needs: Vec<f64> = behaviors.iter().map(|b| energy_needed(ctx, b)).collect();
    let insertable = insertable_estimates(ctx, short.as_ref().unwrap_or(&lowest), span, &needs);
    Ok(CoarsePlan {
        behaviors,
        insertable,
        bracket_faults: faults,
    })
}

/// The coarse plan (stage 4's result).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoarsePlan {
    /// The behaviors, in order, with suggested durations and energies.
    pub behaviors: Vec<PlannedBehavior>,
    /// For each insertable behavior kind: its estimate, or why it cannot be inserted.
    pub insertable: Vec<Insertable>,
    /// Where the operator's TT&C brackets do not close ([`bind_windows`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bracket_faults: Vec<BracketFault>,
}

/// A behavior kind the planner may insert, with its coarse estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Insertable {
    /// The behavior kind.
    pub behavior: String,
    /// The instance used for the estimate (default parameters and branches).
    pub instance: BehaviorInstance,
    /// The estimate at the coarse plan's lowest charge; `None` when it cannot be computed.
    pub estimate: Option<PlannedBehavior>,
    /// Why there is no estimate.
    pub unavailable: Option<String>,
    /// The charge (percent) it brings the battery to, if it charges to a target
    /// (parameter `target`).
    pub target: Option<f64>,
    /// When it can be inserted, and how long it takes then ([`insertion_slots`]); `None`
    /// (a plan stored before slots existed): anywhere, with the estimate's duration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slots: Option<Vec<InsertSlot>>,
    /// A sized charge's levels ([`sized_levels`]), the default `target` last; empty: only
    /// the default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub levels: Vec<f64>,
}

/// A stretch of time in which an insertable behavior can start and be computed to its end
/// (for a charge: the Sun gives enough net power to reach the target), with what it takes
/// when started in it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InsertSlot {
    /// Earliest start, seconds from the origin.
    pub from: f64,
    /// Latest start, seconds from the origin.
    pub to: f64,
    /// The longest duration of a start in the slot, seconds (from the estimate's charge, and
    /// for a charge also from the floor).
    pub duration: f64,
    /// For a charge to a target: the most seconds a percentage point of charge takes in the
    /// slot (beyond [`MIN_INSERTED_DURATION`]), so that the planner's duration follows the
    /// charge it starts from: `MIN_INSERTED_DURATION + (target − energy) · per_percent`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_percent: Option<f64>,
}

/// Least duration of an inserted behavior, seconds.
pub const MIN_INSERTED_DURATION: f64 = 60.0;

/// How often [`insertion_slots`] samples its span, seconds: the Sun moves about 0.25° in
/// that time, so a charge's duration changes little between samples.
pub const SLOT_STEP: f64 = 1800.0;
/// Most samples of one span ([`insertion_slots`]): 60 days at [`SLOT_STEP`]; a longer
/// span is sampled more coarsely.
pub const MAX_SLOT_SAMPLES: usize = 2880;
/// The slots' span ends this long after the last window or behavior, seconds.
pub const SLOT_HORIZON_MARGIN: f64 = 2.0 * 86_400.0;
/// Most slots per insertable behavior: each is one PDDL action.
pub const MAX_SLOTS: usize = 32;
/// A slot is split where its cost (a charge's seconds per point, another behavior's
/// duration) would differ by more than this fraction of the least (each slot's action takes
/// its greatest).
pub const SLOT_SPREAD: f64 = 0.15;
/// Slot boundaries are found to within this many seconds.
const SLOT_RESOLUTION: f64 = 60.0;

/// What a start at one instant costs: the value slots are split by, and the duration.
type SlotCost = Option<(f64, f64)>;

/// The slots in `span` where `inst` (sequence `seq`) can start from `state` moved to that
/// time (same place and attitude): sampled every [`SLOT_STEP`], boundaries between a start
/// that computes and one that does not found by bisection, and runs of starts split where
/// the cost spreads beyond [`SLOT_SPREAD`]. A charge to `target` must compute both from the
/// estimate's charge and from the floor, and costs its seconds per point of charge.
pub fn insertion_slots(
    ctx: &Ctx,
    inst: &BehaviorInstance,
    seq: &InstanceSequence,
    state: &SimState,
    target: Option<f64>,
    span: (f64, f64),
) -> Vec<InsertSlot> {
    let duration_from = |t: f64, energy: f64| -> Option<f64> {
        let mut s = state.clone();
        s.time = t;
        s.energy = energy;
        expand(ctx, inst, seq, &mut s, None, Detail::Timing)
            .ok()
            .map(|p| p.duration.max(MIN_INSERTED_DURATION))
    };
    let floor = ctx.job.rover.energy_floor.min(state.energy);
    let cost_at = |t: f64| -> SlotCost {
        let d = duration_from(t, state.energy)?;
        let Some(target) = target else {
            return Some((d, d));
        };
        let d_floor = duration_from(t, floor)?;
        let per = |d: f64, from: f64| {
            let deficit = target - from;
            (deficit > 1e-6).then(|| (d - MIN_INSERTED_DURATION).max(0.0) / deficit)
        };
        let k = per(d, state.energy)
            .into_iter()
            .chain(per(d_floor, floor))
            .fold(0.0, f64::max);
        Some((k, d.max(d_floor)))
    };
    let (from, to) = (span.0, span.1.max(span.0));
    let n = (((to - from) / SLOT_STEP).ceil() as usize).clamp(1, MAX_SLOT_SAMPLES);
    let step = (to - from) / n as f64;
    let mut samples: Vec<(f64, SlotCost)> = Vec::with_capacity(n + 8);
    for k in 0..=n {
        let t = from + k as f64 * step;
        let c = cost_at(t);
        if let Some(&(t0, c0)) = samples.last()
            && c0.is_some() != c.is_some()
        {
            samples.push(boundary((t0, c0), (t, c), &cost_at));
        }
        samples.push((t, c));
    }
    let mut slots = group_slots(&samples);
    if target.is_some() {
        for s in &mut slots {
            s.slot.per_percent = Some(s.most);
        }
    }
    slots.into_iter().map(|s| s.slot).collect()
}

/// The sample next to the change between `a` and `b` (one computes, the other not) on the
/// side that computes, found by bisection to [`SLOT_RESOLUTION`].
fn boundary(
    mut a: (f64, SlotCost),
    mut b: (f64, SlotCost),
    cost_at: &dyn Fn(f64) -> SlotCost,
) -> (f64, SlotCost) {
    while b.0 - a.0 > SLOT_RESOLUTION {
        let m = (a.0 + b.0) / 2.0;
        let cm = cost_at(m);
        if cm.is_some() == a.1.is_some() {
            a = (m, cm);
        } else {
            b = (m, cm);
        }
    }
    if a.1.is_some() { a } else { b }
}

/// A slot being grouped, with its least and greatest cost.
struct Grouped {
    slot: InsertSlot,
    least: f64,
    most: f64,
}

/// Runs of computing samples as slots, split where the cost spreads, at most
/// [`MAX_SLOTS`] (the shortest neighbours merged first).
fn group_slots(samples: &[(f64, SlotCost)]) -> Vec<Grouped> {
    let mut slots: Vec<Grouped> = Vec::new();
    let mut open = false;
    for &(t, c) in samples {
        let Some((key, d)) = c else {
            open = false;
            continue;
        };
        let from = match slots.last_mut() {
            Some(g) if open && g.most.max(key) <= g.least.min(key) * (1.0 + SLOT_SPREAD) => {
                g.slot.to = t;
                g.slot.duration = g.slot.duration.max(d);
                g.least = g.least.min(key);
                g.most = g.most.max(key);
                continue;
            }
            // The new slot starts where the old one ends: no start is lost between them.
            Some(g) if open => g.slot.to,
            _ => t,
        };
        slots.push(Grouped {
            slot: InsertSlot {
                from,
                to: t,
                duration: d,
                per_percent: None,
            },
            least: key,
            most: key,
        });
        open = true;
    }
    while slots.len() > MAX_SLOTS {
        // Merge the adjacent pair whose merged slot is the shortest, taking the greater cost.
        let k = (0..slots.len() - 1)
            .min_by(|&i, &j| {
                let wi = slots[i + 1].slot.to - slots[i].slot.from;
                let wj = slots[j + 1].slot.to - slots[j].slot.from;
                wi.total_cmp(&wj)
            })
            .unwrap_or(0);
        let next = slots.remove(k + 1);
        let g = &mut slots[k];
        g.slot.to = next.slot.to;
        g.slot.duration = g.slot.duration.max(next.slot.duration);
        g.most = g.most.max(next.most);
        g.least = g.least.min(next.least);
    }
    slots
}

/// The levels a sized charge may be chosen at ([`crate::model::Sizing`]): each of `needs`
/// (the charge the plan's behaviors need at their starts) plus the margin, in whole points,
/// above the floor and under the default `target`, the highest kept, and `target` itself.
pub fn sized_levels(needs: &[f64], sizing: &Sizing, target: f64, floor: f64) -> Vec<f64> {
    let mut levels: Vec<f64> = needs
        .iter()
        .map(|n| (n + sizing.margin).ceil())
        .filter(|l| *l > floor && *l < target)
        .collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let keep = sizing.levels.saturating_sub(1);
    let levels = levels.split_off(levels.len().saturating_sub(keep));
    levels.into_iter().chain([target]).collect()
}

/// An inserted behavior's estimate: computed at `state` (where the coarse plan first needs
/// it), or else at the start of its first slot (not there, but maybe elsewhere); the error
/// is the one at `state`.
fn estimate_at(
    ctx: &Ctx,
    inst: &BehaviorInstance,
    seq: &InstanceSequence,
    state: &SimState,
    slots: &[InsertSlot],
) -> Result<PlannedBehavior, StageError> {
    let at = |time: f64| {
        let mut s = state.clone();
        s.time = time;
        expand_behavior(ctx, inst, seq, &mut s, None).map(|mut e| {
            e.duration = e.duration.max(MIN_INSERTED_DURATION);
            e
        })
    };
    at(state.time).or_else(|err| slots.first().and_then(|f| at(f.from).ok()).ok_or(err))
}

/// Estimates every insertable behavior kind at `state`, and when in `span` (seconds from
/// the origin) it can be inserted ([`insertion_slots`]); a sized one gets its levels from
/// `needs` ([`sized_levels`]).
pub fn insertable_estimates(
    ctx: &Ctx,
    state: &SimState,
    span: (f64, f64),
    needs: &[f64],
) -> Vec<Insertable> {
    let lib = ctx.lib;
    let mut out = Vec::new();
    for b in lib.library.behaviors.iter().filter(|b| b.insertable) {
        let mut params = BTreeMap::new();
        let mut bad = None;
        for p in &b.params {
            match p.default.as_ref().and_then(Value::from_json) {
                Some(v) => {
                    params.insert(p.name.clone(), v);
                }
                None => bad = Some(format!("parameter '{}' has no default", p.name)),
            }
        }
        let mut branches = BTreeMap::new();
        if let Some(points) = lib.branch_points.get(&b.name) {
            for (n, bp) in points {
                if let Ok(v) = branch_value(bp, &bp.default) {
                    branches.insert(n.clone(), v);
                }
            }
        }
        let target = params
            .get("target")
            .and_then(Value::as_f64)
            .map(|t| t.min(ctx.job.rover.energy_max));
        let instance = BehaviorInstance {
            id: b.name.clone(),
            behavior: b.name.clone(),
            operation_index: None,
            operation: String::new(),
            option: String::new(),
            params,
            branches,
            inserted: true,
        };
        let (estimate, unavailable, slots) = match bad {
            Some(m) => (None, Some(m), None),
            None => match resolve_behavior(lib, &instance) {
                Ok(seq) => {
                    let slots = insertion_slots(ctx, &instance, &seq, state, target, span);
                    match estimate_at(ctx, &instance, &seq, state, &slots) {
                        Ok(e) => (Some(e), None, Some(slots)),
                        Err(err) => (None, Some(err.to_string()), Some(slots)),
                    }
                }
                Err(err) => (None, Some(err.to_string()), None),
            },
        };
        let levels = match (&b.sized, target) {
            (Some(sizing), Some(t)) => sized_levels(needs, sizing, t, ctx.job.rover.energy_floor),
            _ => Vec::new(),
        };
        out.push(Insertable {
            behavior: b.name.clone(),
            instance,
            estimate,
            unavailable,
            target,
            slots,
            levels,
        });
    }
    out
}

/// The type of a behavior parameter, for operators' edits.
pub fn param_type(lib: &Library, behavior: &str, param: &str) -> Option<ParamType> {
    lib.behavior(behavior)?
        .params
        .iter()
        .find(|p| p.name == param)
        .map(|p| p.ty)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_ends_one_epsilon_before_the_window_closes() {
        let mut job = crate::procedure::tests::job();
        job.windows = vec![(0.0, 100.0), (200.0, 500.0)];
        // Open at the origin: from 0; opening later: one ε after its literal.
        assert_eq!(usable_span(&job, 0), Some((0.0, 99.999)));
        assert_eq!(usable_span(&job, 1), Some((200.001, 499.999)));
        assert_eq!(usable_span(&job, 2), None);
        assert_eq!(earliest_in_window(&job, 0.0, 99.999, None), Some(0.0));
        assert_eq!(earliest_in_window(&job, 0.0, 100.0, None), Some(200.001));
        assert_eq!(earliest_in_window(&job, 250.0, 400.0, None), None);
        // Bound to one window: never another.
        assert_eq!(earliest_in_window(&job, 0.0, 10.0, Some(1)), Some(200.001));
        assert_eq!(earliest_in_window(&job, 0.0, 150.0, Some(0)), None);
    }
}
