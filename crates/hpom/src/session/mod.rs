//! The human-in-the-loop session as a pure state machine: `transition(session, event) ->
//! (session, effects)`.
//!
//! The session is in one [`Stage`]: the seven of SPEC §4, then `awaiting_revision`,
//! `accepted`, `cancelled` or `failed`. Stages 1 and 2 wait for the operator (edits, then
//! [`Event::Proceed`]); stages 3–7 are automatic: the transition that enters one returns
//! [`Effect::RunStage`], a worker calls [`run_stage`] and feeds its result back as
//! [`Event::StageCompleted`] (or [`Event::StageFailed`]). A refusal of the model ends a stage
//! waiting for revision with a finding; only faults of hpom itself (`FaultKind::System`) fail
//! the session. The transition table is [`TRANSITIONS`], and a test walks it.
//!
//! Design: docs/design/hitl-session.md (the table, execution after acceptance)

use crate::check::Compiled;
use crate::consistency::{ConsistencyReport, consistency_analysis_with, feed_back};
use crate::construct::{ProblemFiles, problem_construction};
use crate::execution::{Execution, Reconciliation, Signoff, replan_input};
use crate::expand::{
    BehaviorEdit, BehaviorSequence, CoarsePlan, Ctx, FaultKind, InstanceSequence, OperationPlan,
    SimState, StageError, adjust_behavior, coarse_behaviors, instruction_expansion,
    instruction_generation, operation_planning, plan_operations, reorder,
};
use crate::explain::{Infeasibility, precheck, refusal};
use crate::scenario::{PlannedOperation, Scenario};
use crate::solve::{FinePlan, Iterand, SolveOutcome, solving};
use crate::value::Value;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

mod round;
pub use round::{Round, SessionParts};

/// Where a session is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// 1. The operator designs the operations and picks options.
    OperationPlanning,
    /// 2. Behaviors made concrete; the operator may reorder them.
    CoarseBehaviors,
    /// 3. Each behavior's sequence with its branch points set.
    InstructionGeneration,
    /// 4. Virtual instructions computed: the coarse plan.
    InstructionExpansion,
    /// 5. Domain and problem generated.
    ProblemConstruction,
    /// 6. Planned, mapped back, recomputed: the fine plan.
    Solving,
    /// 7. Fine versus coarse.
    ConsistencyAnalysis,
    /// Waiting for the operator to revise the top-level plan (or accept as is).
    AwaitingRevision,
    /// Done: the fine plan is the result.
    Accepted,
    /// Stopped by the operator.
    Cancelled,
    /// A fault of hpom itself stopped the session (a bug, a malformed generated PDDL, a
    /// planner crash, a fault of the service): [`crate::expand::FaultKind::System`]. What the
    /// model refuses (a procedure that cannot compute, a precondition) is a finding and ends
    /// the round in `AwaitingRevision` instead.
    Failed,
}

impl Stage {
    /// Every stage: the seven of SPEC §4 in order, then the states between and after rounds.
    pub const ALL: [Stage; 11] = [
        Stage::OperationPlanning,
        Stage::CoarseBehaviors,
        Stage::InstructionGeneration,
        Stage::InstructionExpansion,
        Stage::ProblemConstruction,
        Stage::Solving,
        Stage::ConsistencyAnalysis,
        Stage::AwaitingRevision,
        Stage::Accepted,
        Stage::Cancelled,
        Stage::Failed,
    ];

    /// The snake_case name the JSON, the store and the API use.
    pub const fn name(self) -> &'static str {
        match self {
            Stage::OperationPlanning => "operation_planning",
            Stage::CoarseBehaviors => "coarse_behaviors",
            Stage::InstructionGeneration => "instruction_generation",
            Stage::InstructionExpansion => "instruction_expansion",
            Stage::ProblemConstruction => "problem_construction",
            Stage::Solving => "solving",
            Stage::ConsistencyAnalysis => "consistency_analysis",
            Stage::AwaitingRevision => "awaiting_revision",
            Stage::Accepted => "accepted",
            Stage::Cancelled => "cancelled",
            Stage::Failed => "failed",
        }
    }

    /// The stage named `name` ([`Stage::name`]), if any.
    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The stage's name for people, as SPEC §4 has it (`Operation planning`).
    pub fn label(self) -> &'static str {
        match self {
            Stage::OperationPlanning => "Operation planning",
            Stage::CoarseBehaviors => "Coarse behavior sequence",
            Stage::InstructionGeneration => "Multi-branch instruction generation",
            Stage::InstructionExpansion => "Virtual instruction expansion",
            Stage::ProblemConstruction => "Problem construction",
            Stage::Solving => "Solving",
            Stage::ConsistencyAnalysis => "Consistency analysis",
            Stage::AwaitingRevision => "Awaiting revision",
            Stage::Accepted => "Accepted",
            Stage::Cancelled => "Cancelled",
            Stage::Failed => "Failed",
        }
    }

    /// Whether the stage runs by itself (stages 3–7: a worker runs it and the next one
    /// follows), rather than waiting for the operator or having ended.
    pub fn is_automatic(self) -> bool {
        matches!(
            self,
            Stage::InstructionGeneration
                | Stage::InstructionExpansion
                | Stage::ProblemConstruction
                | Stage::Solving
                | Stage::ConsistencyAnalysis
        )
    }

    /// Whether nothing follows.
    pub fn is_terminal(self) -> bool {
        matches!(self, Stage::Accepted | Stage::Cancelled | Stage::Failed)
    }

    /// The stage's number in SPEC §4 (1–7), if it is one of the seven.
    pub fn number(self) -> Option<u8> {
        Some(match self {
            Stage::OperationPlanning => 1,
            Stage::CoarseBehaviors => 2,
            Stage::InstructionGeneration => 3,
            Stage::InstructionExpansion => 4,
            Stage::ProblemConstruction => 5,
            Stage::Solving => 6,
            Stage::ConsistencyAnalysis => 7,
            _ => return None,
        })
    }
}

/// What happened to an iteration of stages 5–7, kept for the record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// 1-based, through the whole session (its position in `history` plus one).
    pub iteration: u32,
    /// The coarse plan it planned.
    pub coarse: Arc<CoarsePlan>,
    /// The PDDL files.
    pub problem: Option<Arc<ProblemFiles>>,
    /// The fine plan.
    pub fine: Option<Arc<FinePlan>>,
    /// The consistency report.
    pub report: Option<Arc<ConsistencyReport>>,
    /// Why no plan.
    pub infeasibility: Option<Infeasibility>,
}

/// A session's whole state (what the service persists). Its JSON keeps one optional key
/// per stage result, in stage order (see [`Round`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    /// Where it is.
    pub stage: Stage,
    /// A stage function is running for it (its result is awaited).
    pub running: bool,
    /// The current iteration of stages 5–7 (1-based; 0 before stage 5).
    pub iteration: u32,
    /// Iterations allowed before waiting for revision.
    pub max_iterations: u32,
    /// Stage 1's result.
    pub operations: OperationPlan,
    /// What stages 2–7 of the current round made.
    pub round: Round,
    /// Why there is no plan, when there is none.
    pub infeasibility: Option<Infeasibility>,
    /// Every iteration so far.
    pub history: Vec<IterationRecord>,
    /// The stage error that failed the session.
    pub failure: Option<StageError>,
    /// The state the current planning round started from, when it started from telemetry:
    /// the behaviors done are history ([`crate::execution`]).
    pub execution: Option<Execution>,
    /// Every sign-off, oldest first (a later plan never inherits one: see [`Session::signoff`]).
    pub signoffs: Vec<Signoff>,
    /// Every telemetry reconciliation, oldest first.
    pub reconciliations: Vec<Reconciliation>,
}

/// What a stage function produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "output", rename_all = "snake_case")]
pub enum StageOutput {
    /// Stage 2.
    Behaviors(BehaviorSequence),
    /// Stage 3.
    Sequences {
        /// One per behavior.
        sequences: Vec<InstanceSequence>,
    },
    /// Stage 4.
    Coarse(CoarsePlan),
    /// Stage 4 of a planning round from telemetry: the behaviors (history first) and their
    /// coarse plan.
    Replan(Box<(Iterand, CoarsePlan)>),
    /// Stage 5: the problem files.
    Problem(ProblemFiles),
    /// Stage 5 or 6: no plan can exist.
    Infeasible(Infeasibility),
    /// Stage 6: the fine plan.
    Fine(FinePlan),
    /// Stage 6 when the pinned problem had no plan: the coarse plan with the pins released,
    /// its problem files, and the fine plan solved from them.
    Unpinned(Box<(CoarsePlan, ProblemFiles, FinePlan)>),
    /// Stage 7: the report and, unless consistent, the next iteration's input.
    Analysis {
        /// The report.
        report: ConsistencyReport,
        /// The fed-back behaviors and coarse plan.
        next: Option<Box<(Iterand, CoarsePlan)>>,
    },
}

/// Something that happens to a session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// The operator accepts the current stage's state and goes on.
    Proceed,
    /// Stage 1: choose an option for the operation at `operation` (0-based).
    ChooseOption {
        /// Index in the plan.
        operation: usize,
        /// The option.
        option: String,
    },
    /// Stage 1: set a parameter of an operation.
    SetOperationParam {
        /// Index in the plan.
        operation: usize,
        /// The parameter.
        name: String,
        /// Its value.
        value: Value,
    },
    /// Stage 1: the whole list of operations, replaced (add, remove, reorder; options and
    /// parameters as in a scenario, defaults filled in).
    SetOperations {
        /// The new list.
        operations: Vec<PlannedOperation>,
    },
    /// Stage 2: a new order of the behaviors (every id once).
    Reorder {
        /// Behavior ids.
        order: Vec<String>,
    },
    /// Stage 2: adjust one behavior's parameter or branch setting.
    AdjustBehavior {
        /// The behavior instance's id.
        behavior: String,
        /// What changes.
        edit: BehaviorEdit,
    },
    /// A stage function finished.
    StageCompleted {
        /// Which stage ran.
        stage: Stage,
        /// What it produced.
        output: Box<StageOutput>,
    },
    /// A stage function failed.
    StageFailed {
        /// Which stage ran.
        stage: Stage,
        /// Why.
        error: StageError,
    },
    /// From awaiting revision: back to stage 1 or 2.
    Revise {
        /// `operation_planning` or `coarse_behaviors`.
        to: Stage,
    },
    /// From awaiting revision: take the fine plan as it is.
    Accept,
    /// Stop the session.
    Cancel,
    /// Accepted: a flight director signs the current iteration's command sequence off.
    SignOff {
        /// The sign-off (its `iteration` must be the current one).
        signoff: Signoff,
    },
    /// Accepted: a telemetry report, reconciled by [`crate::execution::reconcile`] with the
    /// current fine plan; with an execution, a new planning round starts from it.
    Telemetry {
        /// The reconciliation.
        reconciliation: Box<Reconciliation>,
        /// Where the new round starts from (beyond tolerance).
        execution: Option<Box<Execution>>,
    },
}

/// What the caller must do after a transition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "effect", rename_all = "snake_case")]
pub enum Effect {
    /// Run this stage's function ([`run_stage`]) and send back its result.
    RunStage {
        /// The stage.
        stage: Stage,
        /// The iteration it belongs to.
        iteration: u32,
    },
    /// Show the stage's state to the operator and wait for an edit or `proceed`.
    AwaitOperator {
        /// The stage.
        stage: Stage,
    },
    /// An iteration of stages 5–7 ended; its record is the last of `history`.
    IterationRecorded {
        /// Which.
        iteration: u32,
    },
    /// The session reached a terminal stage.
    Finished {
        /// Accepted, cancelled or failed.
        stage: Stage,
    },
}

/// An event that does not apply in the session's state.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error, Serialize, Deserialize)]
#[error("event '{event}' does not apply in stage '{stage:?}'{}", if .reason.is_empty() { String::new() } else { format!(": {}", .reason) })]
pub struct TransitionError {
    /// The session's stage.
    pub stage: Stage,
    /// The event's name.
    pub event: String,
    /// Why, when there is more to say.
    pub reason: String,
}

/// The transition table: (from, event, to). `*` stands for "any non-terminal stage".
pub const TRANSITIONS: &[(&str, &str, &str)] = &[
    ("operation_planning", "choose_option", "operation_planning"),
    (
        "operation_planning",
        "set_operation_param",
        "operation_planning",
    ),
    ("operation_planning", "set_operations", "operation_planning"),
    ("operation_planning", "proceed", "coarse_behaviors"),
    ("coarse_behaviors", "stage_completed", "coarse_behaviors"),
    ("coarse_behaviors", "reorder", "coarse_behaviors"),
    ("coarse_behaviors", "adjust_behavior", "coarse_behaviors"),
    ("coarse_behaviors", "proceed", "instruction_generation"),
    (
        "instruction_generation",
        "stage_completed",
        "instruction_expansion",
    ),
    (
        "instruction_expansion",
        "stage_completed",
        "problem_construction",
    ),
    ("coarse_behaviors", "stage_completed", "awaiting_revision"),
    (
        "instruction_generation",
        "stage_completed",
        "awaiting_revision",
    ),
    (
        "instruction_expansion",
        "stage_completed",
        "awaiting_revision",
    ),
    ("problem_construction", "stage_completed", "solving"),
    (
        "problem_construction",
        "stage_completed",
        "awaiting_revision",
    ),
    ("solving", "stage_completed", "consistency_analysis"),
    ("solving", "stage_completed", "awaiting_revision"),
    ("consistency_analysis", "stage_completed", "accepted"),
    (
        "consistency_analysis",
        "stage_completed",
        "problem_construction",
    ),
    (
        "consistency_analysis",
        "stage_completed",
        "awaiting_revision",
    ),
    ("awaiting_revision", "revise", "operation_planning"),
    ("awaiting_revision", "revise", "coarse_behaviors"),
    ("awaiting_revision", "accept", "accepted"),
    ("accepted", "sign_off", "accepted"),
    ("accepted", "telemetry", "accepted"),
    ("accepted", "telemetry", "instruction_expansion"),
    ("*", "cancel", "cancelled"),
    ("*", "stage_failed", "failed"),
];

/// The action's name as the API and the logs spell it (`accept`, `sign_off`, ...).
pub fn event_name(e: &Event) -> &'static str {
    match e {
        Event::Proceed => "proceed",
        Event::ChooseOption { .. } => "choose_option",
        Event::SetOperationParam { .. } => "set_operation_param",
        Event::SetOperations { .. } => "set_operations",
        Event::Reorder { .. } => "reorder",
        Event::AdjustBehavior { .. } => "adjust_behavior",
        Event::StageCompleted { .. } => "stage_completed",
        Event::StageFailed { .. } => "stage_failed",
        Event::Revise { .. } => "revise",
        Event::Accept => "accept",
        Event::Cancel => "cancel",
        Event::SignOff { .. } => "sign_off",
        Event::Telemetry { .. } => "telemetry",
    }
}

impl Session {
    /// A new session at stage 1, with the scenario's operations (stage 1's function,
    /// [`operation_planning`], has run: the plan is checked and defaults are filled in).
    pub fn new(lib: &Compiled, scenario: &Scenario) -> Result<(Session, Vec<Effect>), StageError> {
        let operations = operation_planning(lib, scenario)?;
        Ok((
            Session {
                stage: Stage::OperationPlanning,
                running: false,
                iteration: 0,
                max_iterations: scenario.settings.max_iterations.max(1),
                operations,
                round: Round::Operations,
                infeasibility: None,
                history: Vec::new(),
                failure: None,
                execution: None,
                signoffs: Vec::new(),
                reconciliations: Vec::new(),
            },
            vec![Effect::AwaitOperator {
                stage: Stage::OperationPlanning,
            }],
        ))
    }

    /// The sign-off of the current iteration's commands, if the session is accepted and
    /// the last sign-off is of this iteration with this hash (`sha256`: of the commands as
    /// served now). Any later iteration, or other bytes, are unsigned.
    pub fn signoff(&self, sha256: &str) -> Option<&Signoff> {
        self.signers(sha256).last().copied()
    }

    /// Every sign-off of the current iteration's commands with this hash, in order (one
    /// per signer: a second one by the same name is refused); empty unless accepted.
    /// Whether they are enough is the service's rule (its quorum).
    pub fn signers(&self, sha256: &str) -> Vec<&Signoff> {
        if self.stage != Stage::Accepted || self.running {
            return Vec::new();
        }
        self.signoffs
            .iter()
            .filter(|s| s.iteration as usize == self.history.len() && s.sha256 == sha256)
            .collect()
    }

    /// A new round from the operations: stage 2's behaviors are dropped too.
    fn clear_from_stage2(&mut self) {
        self.round = Round::Operations;
        self.clear_from_stage3();
    }

    /// A new round from the operator's behaviors (kept, if stage 2 has made them).
    fn clear_from_stage3(&mut self) {
        self.round = std::mem::replace(&mut self.round, Round::Operations).cut(1);
        self.infeasibility = None;
        self.iteration = 0;
    }

    fn run(mut self, stage: Stage) -> (Session, Vec<Effect>) {
        self.stage = stage;
        self.running = true;
        let iteration = self.iteration;
        (self, vec![Effect::RunStage { stage, iteration }])
    }

    fn wait(mut self, stage: Stage) -> (Session, Vec<Effect>) {
        self.stage = stage;
        self.running = false;
        (self, vec![Effect::AwaitOperator { stage }])
    }

    /// A stage-2 edit: the behaviors `f` makes of the current ones, and the wait again.
    fn edit_behaviors(
        mut self,
        f: impl FnOnce(&BehaviorSequence) -> Result<BehaviorSequence, StageError>,
    ) -> Result<(Session, Vec<Effect>), String> {
        let seq = self.round.behaviors().ok_or("no behaviors yet")?;
        let behaviors = f(seq).map_err(|e| e.to_string())?;
        self.round = Round::Behaviors {
            behaviors: Arc::new(behaviors),
        };
        self.clear_from_stage3();
        Ok(self.wait(Stage::CoarseBehaviors))
    }

    fn record(&mut self) -> Effect {
        if let Some(coarse) = self.round.coarse() {
            // Numbered through the whole session (a revision or a round from telemetry
            // starts `iteration` again), as the service numbers stored iterations.
            self.history.push(IterationRecord {
                iteration: self.history.len() as u32 + 1,
                coarse: coarse.clone(),
                problem: self.round.problem().cloned(),
                fine: self.round.fine().cloned(),
                report: self.round.report_arc().cloned(),
                infeasibility: self.infeasibility.clone(),
            });
        }
        Effect::IterationRecorded {
            iteration: self.iteration,
        }
    }
}

/// The pure transition function. Operator edits that need the library (choosing an option,
/// reordering) are checked against `lib`.
pub fn transition(
    lib: &Compiled,
    session: &Session,
    event: Event,
) -> Result<(Session, Vec<Effect>), TransitionError> {
    let next = step(lib, session, event);
    if let Ok((s, _)) = &next {
        debug_assert!(
            s.round_fits_stage(),
            "round at level {} in {:?}",
            s.round.level(),
            s.stage
        );
    }
    next
}

impl Session {
    /// Whether the round holds what the stage can have ([`Round::level_bounds`]); every
    /// transition keeps it so.
    pub fn round_fits_stage(&self) -> bool {
        let (least, most) = Round::level_bounds(self.stage, self.running);
        (least..=most).contains(&self.round.level())
    }
}

/// One transition, before its result is checked.
fn step(
    lib: &Compiled,
    session: &Session,
    event: Event,
) -> Result<(Session, Vec<Effect>), TransitionError> {
    let reject = Reject {
        stage: session.stage,
        event: event_name(&event),
    };
    // Accepted is where the execution loop runs: sign-offs and telemetry.
    if session.stage == Stage::Accepted && !session.running {
        match event {
            Event::SignOff { signoff } => return sign_off(session, signoff, &reject),
            Event::Telemetry {
                reconciliation,
                execution,
            } => return telemetry(session, *reconciliation, execution, &reject),
            _ => {}
        }
    }
    if session.stage.is_terminal() {
        return Err(reject.because("the session has ended"));
    }
    let mut s = session.clone();
    let waiting = |stage: Stage| session.stage == stage && !session.running;
    match event {
        Event::Cancel => Ok(s.end(Stage::Cancelled)),
        Event::StageFailed { stage, error } => {
            if !session.running || stage != session.stage {
                return Err(reject.because("no such stage is running"));
            }
            s.failure = Some(error);
            Ok(s.end(Stage::Failed))
        }
        // Every stage-1 edit is a new list of operations, checked as a whole by the one
        // function that also checks the scenario's list.
        Event::ChooseOption { .. }
        | Event::SetOperationParam { .. }
        | Event::SetOperations { .. }
            if waiting(Stage::OperationPlanning) =>
        {
            let planned = edited_operations(&s.operations, event).map_err(|m| reject.because(m))?;
            s.operations =
                plan_operations(lib, &planned).map_err(|e| reject.because(&e.to_string()))?;
            s.clear_from_stage2();
            Ok(s.wait(Stage::OperationPlanning))
        }
        Event::Proceed if waiting(Stage::OperationPlanning) => {
            s.clear_from_stage2();
            Ok(s.run(Stage::CoarseBehaviors))
        }
        Event::Reorder { ref order } if waiting(Stage::CoarseBehaviors) => s
            .edit_behaviors(|seq| reorder(lib, seq, order))
            .map_err(|m| reject.because(&m)),
        Event::AdjustBehavior {
            ref behavior,
            ref edit,
        } if waiting(Stage::CoarseBehaviors) => s
            .edit_behaviors(|seq| adjust_behavior(lib, seq, behavior, edit))
            .map_err(|m| reject.because(&m)),
        Event::Proceed
            if waiting(Stage::CoarseBehaviors) && session.round.behaviors().is_some() =>
        {
            proceed_to_instructions(s, &reject)
        }
        Event::StageCompleted { stage, output } => {
            if !session.running || stage != session.stage {
                return Err(reject.because("no such stage is running"));
            }
            completed(s, *output).map_err(|m| reject.because(&m))
        }
        Event::Revise { to } if session.stage == Stage::AwaitingRevision => revise(s, to, &reject),
        Event::Accept if session.stage == Stage::AwaitingRevision => {
            if s.round.fine().is_none() {
                return Err(reject.because("there is no fine plan to accept"));
            }
            s.stage = Stage::Accepted;
            Ok((
                s,
                vec![Effect::Finished {
                    stage: Stage::Accepted,
                }],
            ))
        }
        _ => Err(reject.because("")),
    }
}

/// What a refused event is refused as: the session's stage and the event's name.
struct Reject {
    stage: Stage,
    event: &'static str,
}

impl Reject {
    fn because(&self, reason: &str) -> TransitionError {
        TransitionError {
            stage: self.stage,
            event: self.event.to_string(),
            reason: reason.to_string(),
        }
    }
}

impl Session {
    /// The session ends at `stage` (cancelled or failed).
    fn end(mut self, stage: Stage) -> (Session, Vec<Effect>) {
        self.stage = stage;
        self.running = false;
        (self, vec![Effect::Finished { stage }])
    }
}

/// An accepted plan's sign-off, for the current iteration.
fn sign_off(
    session: &Session,
    signoff: Signoff,
    reject: &Reject,
) -> Result<(Session, Vec<Effect>), TransitionError> {
    if session.round.fine().is_none() {
        return Err(reject.because("there is no fine plan to sign"));
    }
    if signoff.iteration as usize != session.history.len() {
        return Err(reject.because("the sign-off is not for the current iteration"));
    }
    if session
        .signers(&signoff.sha256)
        .iter()
        .any(|s| s.by == signoff.by)
    {
        return Err(reject.because(&format!("{} has signed these commands already", signoff.by)));
    }
    let mut s = session.clone();
    s.signoffs.push(signoff);
    Ok((s, vec![]))
}

/// A telemetry report reconciled with the accepted plan: kept, and, beyond tolerance
/// (`execution`), a new planning round from the reported state.
fn telemetry(
    session: &Session,
    mut rec: Reconciliation,
    execution: Option<Box<Execution>>,
    reject: &Reject,
) -> Result<(Session, Vec<Effect>), TransitionError> {
    if session.round.fine().is_none() {
        return Err(reject.because("there is no fine plan to reconcile with"));
    }
    let mut s = session.clone();
    let Some(e) = execution else {
        rec.new_iteration = None;
        s.reconciliations.push(rec);
        return Ok((s, vec![]));
    };
    rec.new_iteration = Some(s.history.len() as u32 + 1);
    s.reconciliations.push(rec);
    s.execution = Some(*e);
    // The round plans the accepted round's behaviors again (its `iterand`); the old plans
    // are history now, kept in `history`.
    s.round = std::mem::replace(&mut s.round, Round::Operations).cut(2);
    s.infeasibility = None;
    Ok(s.run(Stage::InstructionExpansion))
}

/// The operator's behaviors go on to stage 3.
fn proceed_to_instructions(
    mut s: Session,
    reject: &Reject,
) -> Result<(Session, Vec<Effect>), TransitionError> {
    // What the rover has done is history: a revision keeps it first, unchanged.
    if let (Some(e), Some(b)) = (&s.execution, s.round.behaviors()) {
        crate::execution::check_history(&b.behaviors, e)
            .map_err(|m| reject.because(&m.to_string()))?;
    }
    s.clear_from_stage3();
    Ok(s.run(Stage::InstructionGeneration))
}

/// Back to stage 1 or 2 to revise.
fn revise(
    mut s: Session,
    to: Stage,
    reject: &Reject,
) -> Result<(Session, Vec<Effect>), TransitionError> {
    match to {
        Stage::OperationPlanning => {
            s.clear_from_stage2();
            Ok(s.wait(Stage::OperationPlanning))
        }
        Stage::CoarseBehaviors if s.round.behaviors().is_some() => {
            s.clear_from_stage3();
            Ok(s.wait(Stage::CoarseBehaviors))
        }
        _ => Err(reject.because("revise goes back to operation_planning or coarse_behaviors")),
    }
}

/// The list of operations a stage-1 edit asks for: the current plan with one option or
/// parameter changed, or the operator's whole new list.
fn edited_operations(
    current: &OperationPlan,
    event: Event,
) -> Result<Vec<PlannedOperation>, &'static str> {
    let mut list: Vec<PlannedOperation> = current
        .operations
        .iter()
        .map(|op| PlannedOperation {
            operation: op.operation.clone(),
            option: Some(op.option.clone()),
            params: op.params.clone(),
        })
        .collect();
    match event {
        Event::SetOperations { operations } => return Ok(operations),
        Event::ChooseOption { operation, option } => {
            list.get_mut(operation).ok_or("no such operation")?.option = Some(option);
        }
        Event::SetOperationParam {
            operation,
            name,
            value,
        } => {
            list.get_mut(operation)
                .ok_or("no such operation")?
                .params
                .insert(name, value);
        }
        _ => return Err("not a stage-1 edit"),
    }
    Ok(list)
}

/// A stage's output taken into the round: the round moves on by one stage, or ends waiting
/// for revision with a finding.
fn completed(mut s: Session, output: StageOutput) -> Result<(Session, Vec<Effect>), String> {
    let round = std::mem::replace(&mut s.round, Round::Operations);
    let level = round.level();
    let taken = |next: Option<Round>, what: &str| {
        next.ok_or_else(|| {
            format!(
                "stage {:?} cannot take {what} on a round at level {level}",
                s.stage
            )
        })
    };
    let replanning = s.execution.is_some();
    match (s.stage, output) {
        (Stage::CoarseBehaviors, StageOutput::Behaviors(behaviors)) if level == 0 => {
            s.round = Round::Behaviors {
                behaviors: Arc::new(behaviors),
            };
            Ok(s.wait(Stage::CoarseBehaviors))
        }
        (Stage::InstructionGeneration, StageOutput::Sequences { sequences }) => {
            s.round = taken(round.with_sequences(sequences), "sequences")?;
            Ok(s.run(Stage::InstructionExpansion))
        }
        (Stage::InstructionExpansion, StageOutput::Coarse(c)) if !replanning => {
            s.round = taken(round.with_coarse(None, c), "a coarse plan")?;
            s.iteration = 1;
            Ok(s.run(Stage::ProblemConstruction))
        }
        (Stage::InstructionExpansion, StageOutput::Replan(r)) if replanning => {
            let (iterand, coarse) = *r;
            s.round = taken(round.with_coarse(Some(iterand), coarse), "a re-plan")?;
            s.iteration = 1;
            Ok(s.run(Stage::ProblemConstruction))
        }
        (Stage::ProblemConstruction, StageOutput::Problem(p)) => {
            s.round = taken(round.with_problem(p), "problem files")?;
            Ok(s.run(Stage::Solving))
        }
        (stage, StageOutput::Infeasible(i))
            if stage.is_automatic() || stage == Stage::CoarseBehaviors =>
        {
            s.round = round;
            s.infeasibility = Some(i);
            let rec = s.record();
            let (s, mut eff) = s.wait(Stage::AwaitingRevision);
            eff.insert(0, rec);
            Ok((s, eff))
        }
        (Stage::Solving, StageOutput::Unpinned(u)) => {
            let (coarse, problem, fine) = *u;
            s.round = taken(
                round.with_fine(Some((coarse, problem)), fine),
                "a fine plan",
            )?;
            Ok(s.run(Stage::ConsistencyAnalysis))
        }
        (Stage::Solving, StageOutput::Fine(f)) => {
            s.round = taken(round.with_fine(None, f), "a fine plan")?;
            Ok(s.run(Stage::ConsistencyAnalysis))
        }
        (Stage::ConsistencyAnalysis, StageOutput::Analysis { report, next }) => {
            s.round = taken(round.with_report(report), "a report")?;
            Ok(analysed(s, next))
        }
        (stage, out) => Err(format!(
            "stage {stage:?} cannot take output {}",
            serde_json::to_value(&out)
                .ok()
                .and_then(|v| v.get("output").and_then(|o| o.as_str()).map(String::from))
                .unwrap_or_default()
        )),
    }
}

/// Stage 7's report taken (the round is analysed): accepted when consistent, else the next
/// iteration when the loop can fix what it found, else the operator's turn.
fn analysed(mut s: Session, next: Option<Box<(Iterand, CoarsePlan)>>) -> (Session, Vec<Effect>) {
    let (consistent, fixable) = s
        .round
        .report()
        .map_or((false, false), |r| (r.consistent, r.fixable));
    let rec = s.record();
    if consistent {
        s.stage = Stage::Accepted;
        s.running = false;
        return (
            s,
            vec![
                rec,
                Effect::Finished {
                    stage: Stage::Accepted,
                },
            ],
        );
    }
    match next {
        Some(n) if fixable && s.iteration < s.max_iterations => {
            let (iterand, coarse) = *n;
            s.round =
                std::mem::replace(&mut s.round, Round::Operations).next_iteration(iterand, coarse);
            s.iteration += 1;
            let (s, mut eff) = s.run(Stage::ProblemConstruction);
            eff.insert(0, rec);
            (s, eff)
        }
        _ => {
            let (s, mut eff) = s.wait(Stage::AwaitingRevision);
            eff.insert(0, rec);
            (s, eff)
        }
    }
}

/// Everything the stage functions need besides the session.
pub struct StageContext<'a> {
    /// Library, job data, procedures.
    pub ctx: Ctx<'a>,
    /// The rover's state at the origin.
    pub initial: SimState,
    /// The scenario's name (for the PDDL problem's name).
    pub name: String,
    /// Planner options.
    pub solve_options: planner::SolveOptions,
    /// Stage 6's solver when not hpom's planner (the service's outside planners).
    pub solver: Option<&'a dyn crate::solve::TaskSolver>,
}

/// Stage 6, and once more with the pins released when the settled prefix pinned leaves the
/// iteration without a plan (a pin that blocks: the prefix was settled against a plan whose
/// later part no longer fits). What happened is told: the fine plan and its report say it
/// was solved unpinned, or the infeasibility says both tries failed.
fn solve_stage(
    sc: &StageContext,
    session: &Session,
    it: &Iterand,
    coarse: &CoarsePlan,
    files: &ProblemFiles,
    initial: &SimState,
    observer: &mut dyn planner::Observer,
) -> Result<StageOutput, StageError> {
    let solve =
        |coarse: &CoarsePlan, files: &ProblemFiles, observer: &mut dyn planner::Observer| {
            solving(
                &sc.ctx,
                &session.operations,
                it,
                coarse,
                files,
                initial,
                &sc.solve_options,
                sc.solver,
                observer,
            )
        };
    let pinned = |b: &crate::expand::PlannedBehavior| b.pinned.is_some() && !b.executed;
    let first = match solve(coarse, files, observer)? {
        SolveOutcome::Planned(f) => return Ok(StageOutput::Fine(f)),
        SolveOutcome::Infeasible(i) if !coarse.behaviors.iter().any(pinned) => {
            return Ok(StageOutput::Infeasible(i));
        }
        SolveOutcome::Infeasible(i) => i,
    };
    let mut free = coarse.clone();
    for b in free.behaviors.iter_mut().filter(|b| pinned(b)) {
        b.pinned = None;
    }
    let name = format!("{}-iteration-{}-unpinned", sc.name, session.iteration);
    let files = problem_construction(&sc.ctx, &free, initial, &name)?;
    Ok(match solve(&free, &files, observer)? {
        SolveOutcome::Planned(mut f) => {
            f.unpinned = true;
            StageOutput::Unpinned(Box::new((free, files, f)))
        }
        SolveOutcome::Infeasible(mut again) => {
            again.summary = format!(
                "with the settled prefix pinned and again with the pins released: {}",
                again.summary
            );
            if again.reasons.is_empty() {
                again.reasons = first.reasons;
            }
            StageOutput::Infeasible(again)
        }
    })
}

/// Runs the stage the session is in (after an [`Effect::RunStage`]) and returns the event
/// to feed back: the stage's one named function does the work.
pub fn run_stage(
    sc: &StageContext,
    session: &Session,
    observer: &mut dyn planner::Observer,
) -> Event {
    let stage = session.stage;
    match stage_output(sc, session, observer) {
        Ok(output) => Event::StageCompleted {
            stage,
            output: Box::new(output),
        },
        // The model refused what the operator or the planner chose: the operator gets a
        // finding to act on, never a dead end.
        Err(error) if error.kind() != FaultKind::System => Event::StageCompleted {
            stage,
            output: Box::new(StageOutput::Infeasible(refusal(
                &sc.ctx,
                &session.operations,
                session.round.behaviors(),
                &error,
                stage.number().unwrap_or(0),
                None,
            ))),
        },
        Err(error) => Event::StageFailed { stage, error },
    }
}

/// The session's current stage, run on the round's results it needs.
fn stage_output(
    sc: &StageContext,
    session: &Session,
    observer: &mut dyn planner::Observer,
) -> Result<StageOutput, StageError> {
    // A round from telemetry plans from the reported state, not the scenario's start.
    let initial = session.execution.as_ref().map_or(&sc.initial, |e| &e.state);
    match (session.stage, &session.round) {
        (Stage::CoarseBehaviors, Round::Operations) => {
            coarse_behaviors(sc.ctx.lib, &session.operations).map(StageOutput::Behaviors)
        }
        (Stage::InstructionGeneration, Round::Behaviors { behaviors }) => {
            instruction_generation(sc.ctx.lib, behaviors)
                .map(|sequences| StageOutput::Sequences { sequences })
        }
        (Stage::InstructionExpansion, Round::Sequences { iterand, .. }) => {
            match &session.execution {
                Some(e) => replan_input(&sc.ctx, &iterand.behaviors.behaviors, e)
                    .map(|r| StageOutput::Replan(Box::new(r))),
                None => {
                    instruction_expansion(&sc.ctx, initial, &iterand.behaviors, &iterand.sequences)
                        .map(StageOutput::Coarse)
                }
            }
        }
        (
            Stage::ProblemConstruction,
            Round::Coarse {
                iterand, coarse, ..
            },
        ) => problem_stage(sc, session, iterand, coarse, initial),
        (
            Stage::Solving,
            Round::Problem {
                iterand,
                coarse,
                problem,
                ..
            },
        ) => solve_stage(sc, session, iterand, coarse, problem, initial, observer),
        (
            Stage::ConsistencyAnalysis,
            Round::Fine {
                iterand,
                coarse,
                fine,
                ..
            },
        ) => analysis_stage(sc, session, iterand, coarse, fine),
        // The transitions never make another pair (`Round::level_bounds`).
        (stage, round) => Err(StageError::Internal(format!(
            "stage {stage:?} has no function to run on a round at level {}",
            round.level()
        ))),
    }
}

/// Stage 5, after the precheck of a round from the scenario's start.
fn problem_stage(
    sc: &StageContext,
    session: &Session,
    it: &Iterand,
    coarse: &CoarsePlan,
    initial: &SimState,
) -> Result<StageOutput, StageError> {
    // The precheck's budgets count from the scenario's start; a round from telemetry
    // leaves the question to the planner (whose failure is explained all the same).
    if session.execution.is_none()
        && let Some(inf) = precheck(
            &sc.ctx,
            &session.operations,
            &it.behaviors,
            coarse,
            initial.energy,
        )
    {
        return Ok(StageOutput::Infeasible(inf));
    }
    let name = format!("{}-iteration-{}", sc.name, session.iteration);
    problem_construction(&sc.ctx, coarse, initial, &name).map(StageOutput::Problem)
}

/// Stage 7, and what it feeds back when the plans differ.
fn analysis_stage(
    sc: &StageContext,
    session: &Session,
    it: &Iterand,
    coarse: &CoarsePlan,
    fine: &FinePlan,
) -> Result<StageOutput, StageError> {
    let report = consistency_analysis_with(
        &sc.ctx,
        &it.behaviors.behaviors,
        coarse,
        fine,
        session.execution.as_ref(),
    );
    let next = if report.consistent {
        None
    } else {
        Some(Box::new(feed_back(&sc.ctx, fine, coarse, &report)?))
    };
    Ok(StageOutput::Analysis { report, next })
}
