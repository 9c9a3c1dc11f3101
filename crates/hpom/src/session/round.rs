//! What the current planning round has made, typed by how far it got, and the session's
//! stored (flat) form.
//!
//! A [`Round`] holds every result up to its variant's stage and nothing later, so a stage
//! that runs takes its inputs by matching the variant it needs. The session's JSON keeps
//! one optional key per result (`behaviors`, `iterand`, `coarse`, `problem`, `fine`,
//! `report`), as it always has; reading takes the longest run of results in stage order and
//! cuts it to what the session's stage can hold ([`Round::level_bounds`]), so a result left
//! over from an earlier iteration is not mistaken for the current one's.
//!
//! Design: docs/design/session-shape.md

use super::{IterationRecord, Session, Stage};
use crate::consistency::ConsistencyReport;
use crate::construct::ProblemFiles;
use crate::execution::{Execution, Reconciliation, Signoff};
use crate::expand::{BehaviorSequence, CoarsePlan, InstanceSequence, OperationPlan, StageError};
use crate::explain::Infeasibility;
use crate::solve::{FinePlan, Iterand};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::sync::Arc;

/// The results of the current round, in stage order: each variant holds what the stages
/// before it made.
#[derive(Clone, Debug, PartialEq)]
pub enum Round {
    /// Nothing beyond the operations (stage 1).
    Operations,
    /// Stage 2's behaviors.
    Behaviors {
        /// The operator's behaviors.
        behaviors: Arc<BehaviorSequence>,
    },
    /// Stage 3's sequences.
    Sequences {
        /// The operator's behaviors.
        behaviors: Arc<BehaviorSequence>,
        /// What the iteration plans (the fed-back behaviors in later iterations).
        iterand: Arc<Iterand>,
    },
    /// Stage 4's coarse plan.
    Coarse {
        /// The operator's behaviors.
        behaviors: Arc<BehaviorSequence>,
        /// What the iteration plans.
        iterand: Arc<Iterand>,
        /// The coarse plan (the fed-back one in later iterations).
        coarse: Arc<CoarsePlan>,
    },
    /// Stage 5's problem files.
    Problem {
        /// The operator's behaviors.
        behaviors: Arc<BehaviorSequence>,
        /// What the iteration plans.
        iterand: Arc<Iterand>,
        /// The coarse plan.
        coarse: Arc<CoarsePlan>,
        /// The PDDL files.
        problem: Arc<ProblemFiles>,
    },
    /// Stage 6's fine plan.
    Fine {
        /// The operator's behaviors.
        behaviors: Arc<BehaviorSequence>,
        /// What the iteration plans.
        iterand: Arc<Iterand>,
        /// The coarse plan (with the pins released, when it was solved so).
        coarse: Arc<CoarsePlan>,
        /// The PDDL files it was solved from.
        problem: Arc<ProblemFiles>,
        /// The fine plan.
        fine: Arc<FinePlan>,
    },
    /// Stage 7's report.
    Analysed {
        /// The operator's behaviors.
        behaviors: Arc<BehaviorSequence>,
        /// What the iteration planned.
        iterand: Arc<Iterand>,
        /// The coarse plan.
        coarse: Arc<CoarsePlan>,
        /// The PDDL files.
        problem: Arc<ProblemFiles>,
        /// The fine plan.
        fine: Arc<FinePlan>,
        /// Fine versus coarse.
        report: Arc<ConsistencyReport>,
    },
}

/// A round's results as optional parts, in stage order (as stored).
#[derive(Default)]
struct Parts {
    behaviors: Option<Arc<BehaviorSequence>>,
    iterand: Option<Arc<Iterand>>,
    coarse: Option<Arc<CoarsePlan>>,
    problem: Option<Arc<ProblemFiles>>,
    fine: Option<Arc<FinePlan>>,
    report: Option<Arc<ConsistencyReport>>,
}

impl Round {
    /// How far the round got: 0 (operations) to 6 (analysed).
    pub fn level(&self) -> u8 {
        match self {
            Round::Operations => 0,
            Round::Behaviors { .. } => 1,
            Round::Sequences { .. } => 2,
            Round::Coarse { .. } => 3,
            Round::Problem { .. } => 4,
            Round::Fine { .. } => 5,
            Round::Analysed { .. } => 6,
        }
    }

    /// The levels a session at `stage` can hold (`running`: its stage function runs):
    /// a running stage has exactly its inputs; a stage waiting for the operator, or the end,
    /// has what the round got to.
    pub fn level_bounds(stage: Stage, running: bool) -> (u8, u8) {
        match (stage, running) {
            (Stage::OperationPlanning, _) | (Stage::CoarseBehaviors, true) => (0, 0),
            (Stage::CoarseBehaviors, false) | (Stage::InstructionGeneration, _) => (1, 1),
            (Stage::InstructionExpansion, _) => (2, 2),
            (Stage::ProblemConstruction, _) => (3, 3),
            (Stage::Solving, _) => (4, 4),
            (Stage::ConsistencyAnalysis, _) => (5, 5),
            (Stage::Accepted, _) => (5, 6),
            (Stage::AwaitingRevision | Stage::Cancelled | Stage::Failed, _) => (0, 6),
        }
    }

    /// Stage 2's behaviors, from stage 2 on.
    pub fn behaviors(&self) -> Option<&BehaviorSequence> {
        match self {
            Round::Operations => None,
            Round::Behaviors { behaviors }
            | Round::Sequences { behaviors, .. }
            | Round::Coarse { behaviors, .. }
            | Round::Problem { behaviors, .. }
            | Round::Fine { behaviors, .. }
            | Round::Analysed { behaviors, .. } => Some(behaviors),
        }
    }

    /// What the iteration plans, from stage 3 on.
    pub fn iterand(&self) -> Option<&Arc<Iterand>> {
        match self {
            Round::Operations | Round::Behaviors { .. } => None,
            Round::Sequences { iterand, .. }
            | Round::Coarse { iterand, .. }
            | Round::Problem { iterand, .. }
            | Round::Fine { iterand, .. }
            | Round::Analysed { iterand, .. } => Some(iterand),
        }
    }

    /// The coarse plan, from stage 4 on.
    pub fn coarse(&self) -> Option<&Arc<CoarsePlan>> {
        match self {
            Round::Coarse { coarse, .. }
            | Round::Problem { coarse, .. }
            | Round::Fine { coarse, .. }
            | Round::Analysed { coarse, .. } => Some(coarse),
            _ => None,
        }
    }

    /// The problem files, from stage 5 on.
    pub fn problem(&self) -> Option<&Arc<ProblemFiles>> {
        match self {
            Round::Problem { problem, .. }
            | Round::Fine { problem, .. }
            | Round::Analysed { problem, .. } => Some(problem),
            _ => None,
        }
    }

    /// The fine plan, from stage 6 on.
    pub fn fine(&self) -> Option<&Arc<FinePlan>> {
        match self {
            Round::Fine { fine, .. } | Round::Analysed { fine, .. } => Some(fine),
            _ => None,
        }
    }

    /// Stage 7's report.
    pub fn report(&self) -> Option<&ConsistencyReport> {
        self.report_arc().map(|r| &**r)
    }

    /// Stage 7's report as shared (an iteration's record keeps it without a copy).
    pub fn report_arc(&self) -> Option<&Arc<ConsistencyReport>> {
        match self {
            Round::Analysed { report, .. } => Some(report),
            _ => None,
        }
    }

    /// The round cut back to `level` (the later results dropped).
    pub fn cut(self, level: u8) -> Round {
        if self.level() <= level {
            return self;
        }
        // The prefix ends at the first missing part: dropping the one at `level` is enough.
        let mut parts = self.into_parts();
        match level {
            0 => parts.behaviors = None,
            1 => parts.iterand = None,
            2 => parts.coarse = None,
            3 => parts.problem = None,
            4 => parts.fine = None,
            _ => parts.report = None,
        }
        Round::from_prefix(parts)
    }

    /// Stage 3's sequences taken, by a round with behaviors.
    pub fn with_sequences(self, sequences: Vec<InstanceSequence>) -> Option<Round> {
        let Round::Behaviors { behaviors } = self else {
            return None;
        };
        let iterand = Arc::new(Iterand {
            behaviors: BehaviorSequence::clone(&behaviors),
            sequences,
        });
        Some(Round::Sequences { behaviors, iterand })
    }

    /// Stage 4's coarse plan taken, by a round with sequences; `iterand` is what it plans
    /// when that is new (a round from telemetry puts the history first).
    pub fn with_coarse(self, iterand: Option<Iterand>, coarse: CoarsePlan) -> Option<Round> {
        let Round::Sequences {
            behaviors,
            iterand: planned,
        } = self
        else {
            return None;
        };
        Some(Round::Coarse {
            behaviors,
            iterand: iterand.map_or(planned, Arc::new),
            coarse: Arc::new(coarse),
        })
    }

    /// Stage 5's problem files taken, by a round with a coarse plan.
    pub fn with_problem(self, problem: ProblemFiles) -> Option<Round> {
        let Round::Coarse {
            behaviors,
            iterand,
            coarse,
        } = self
        else {
            return None;
        };
        Some(Round::Problem {
            behaviors,
            iterand,
            coarse,
            problem: Arc::new(problem),
        })
    }

    /// Stage 6's fine plan taken, by a round with problem files; `unpinned` is the coarse
    /// plan and problem it was solved from when those are not the round's (the pins
    /// released).
    pub fn with_fine(
        self,
        unpinned: Option<(CoarsePlan, ProblemFiles)>,
        fine: FinePlan,
    ) -> Option<Round> {
        let Round::Problem {
            behaviors,
            iterand,
            coarse,
            problem,
        } = self
        else {
            return None;
        };
        let (coarse, problem) = match unpinned {
            Some((c, p)) => (Arc::new(c), Arc::new(p)),
            None => (coarse, problem),
        };
        Some(Round::Fine {
            behaviors,
            iterand,
            coarse,
            problem,
            fine: Arc::new(fine),
        })
    }

    /// Stage 7's report taken, by a round with a fine plan.
    pub fn with_report(self, report: ConsistencyReport) -> Option<Round> {
        let Round::Fine {
            behaviors,
            iterand,
            coarse,
            problem,
            fine,
        } = self
        else {
            return None;
        };
        Some(Round::Analysed {
            behaviors,
            iterand,
            coarse,
            problem,
            fine,
            report: Arc::new(report),
        })
    }

    /// The next iteration's input (the fed-back behaviors and coarse plan) for the
    /// operator's behaviors; a round without behaviors (stage 1's) stays at the operations.
    pub fn next_iteration(self, iterand: Iterand, coarse: CoarsePlan) -> Round {
        match self.into_parts().behaviors {
            Some(behaviors) => Round::Coarse {
                behaviors,
                iterand: Arc::new(iterand),
                coarse: Arc::new(coarse),
            },
            None => Round::Operations,
        }
    }

    fn into_parts(self) -> Parts {
        let mut p = Parts::default();
        match self {
            Round::Operations => {}
            Round::Behaviors { behaviors } => p.behaviors = Some(behaviors),
            Round::Sequences { behaviors, iterand } => {
                (p.behaviors, p.iterand) = (Some(behaviors), Some(iterand));
            }
            Round::Coarse {
                behaviors,
                iterand,
                coarse,
            } => {
                (p.behaviors, p.iterand, p.coarse) = (Some(behaviors), Some(iterand), Some(coarse))
            }
            Round::Problem {
                behaviors,
                iterand,
                coarse,
                problem,
            } => {
                (p.behaviors, p.iterand, p.coarse) = (Some(behaviors), Some(iterand), Some(coarse));
                p.problem = Some(problem);
            }
            Round::Fine {
                behaviors,
                iterand,
                coarse,
                problem,
                fine,
            } => {
                (p.behaviors, p.iterand, p.coarse) = (Some(behaviors), Some(iterand), Some(coarse));
                (p.problem, p.fine) = (Some(problem), Some(fine));
            }
            Round::Analysed {
                behaviors,
                iterand,
                coarse,
                problem,
                fine,
                report,
            } => {
                (p.behaviors, p.iterand, p.coarse) = (Some(behaviors), Some(iterand), Some(coarse));
                (p.problem, p.fine, p.report) = (Some(problem), Some(fine), Some(report));
            }
        }
        p
    }

    /// The longest run of parts in stage order: a part whose predecessor is missing was
    /// left over from an earlier iteration and is dropped.
    fn from_prefix(p: Parts) -> Round {
        let Some(behaviors) = p.behaviors else {
            return Round::Operations;
        };
        let Some(iterand) = p.iterand else {
            return Round::Behaviors { behaviors };
        };
        let Some(coarse) = p.coarse else {
            return Round::Sequences { behaviors, iterand };
        };
        let Some(problem) = p.problem else {
            return Round::Coarse {
                behaviors,
                iterand,
                coarse,
            };
        };
        let Some(fine) = p.fine else {
            return Round::Problem {
                behaviors,
                iterand,
                coarse,
                problem,
            };
        };
        let Some(report) = p.report else {
            return Round::Fine {
                behaviors,
                iterand,
                coarse,
                problem,
                fine,
            };
        };
        Round::Analysed {
            behaviors,
            iterand,
            coarse,
            problem,
            fine,
            report,
        }
    }
}

/// The session as written: the fields in the order they always had.
#[derive(Serialize)]
struct FlatRef<'a> {
    stage: Stage,
    running: bool,
    iteration: u32,
    max_iterations: u32,
    operations: &'a OperationPlan,
    behaviors: Option<&'a BehaviorSequence>,
    iterand: Option<&'a Arc<Iterand>>,
    coarse: Option<&'a Arc<CoarsePlan>>,
    problem: Option<&'a Arc<ProblemFiles>>,
    fine: Option<&'a Arc<FinePlan>>,
    report: Option<&'a ConsistencyReport>,
    infeasibility: &'a Option<Infeasibility>,
    history: &'a [IterationRecord],
    failure: &'a Option<StageError>,
    #[serde(skip_serializing_if = "Option::is_none")]
    execution: &'a Option<Execution>,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    signoffs: &'a [Signoff],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    reconciliations: &'a [Reconciliation],
}

/// A session as its JSON has it: one optional field per stage result. Reading it into a
/// [`Session`] ([`TryFrom`]) keeps the results the session's stage holds; the store builds
/// one from its own stored form.
#[derive(Deserialize)]
pub struct SessionParts {
    /// Where it is.
    pub stage: Stage,
    /// A stage function is running for it.
    pub running: bool,
    /// The current iteration of stages 5–7.
    pub iteration: u32,
    /// Iterations allowed before waiting for revision.
    pub max_iterations: u32,
    /// Stage 1's result.
    pub operations: OperationPlan,
    /// Stage 2's result.
    pub behaviors: Option<BehaviorSequence>,
    /// Stage 3's result (then the fed-back behaviors).
    pub iterand: Option<Arc<Iterand>>,
    /// Stage 4's result (then the fed-back coarse plan).
    pub coarse: Option<Arc<CoarsePlan>>,
    /// Stage 5's result.
    pub problem: Option<Arc<ProblemFiles>>,
    /// Stage 6's result.
    pub fine: Option<Arc<FinePlan>>,
    /// Stage 7's result.
    pub report: Option<ConsistencyReport>,
    /// Why there is no plan, when there is none.
    pub infeasibility: Option<Infeasibility>,
    /// Every iteration so far.
    pub history: Vec<IterationRecord>,
    /// The stage error that failed the session.
    pub failure: Option<StageError>,
    /// Where a round from telemetry started.
    #[serde(default)]
    pub execution: Option<Execution>,
    /// Every sign-off.
    #[serde(default)]
    pub signoffs: Vec<Signoff>,
    /// Every telemetry reconciliation.
    #[serde(default)]
    pub reconciliations: Vec<Reconciliation>,
}

impl Serialize for Session {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        FlatRef {
            stage: self.stage,
            running: self.running,
            iteration: self.iteration,
            max_iterations: self.max_iterations,
            operations: &self.operations,
            behaviors: self.round.behaviors(),
            iterand: self.round.iterand(),
            coarse: self.round.coarse(),
            problem: self.round.problem(),
            fine: self.round.fine(),
            report: self.round.report(),
            infeasibility: &self.infeasibility,
            history: &self.history,
            failure: &self.failure,
            execution: &self.execution,
            signoffs: &self.signoffs,
            reconciliations: &self.reconciliations,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Session {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let flat = SessionParts::deserialize(deserializer)?;
        Session::try_from(flat).map_err(serde::de::Error::custom)
    }
}

impl TryFrom<SessionParts> for Session {
    type Error = String;

    fn try_from(f: SessionParts) -> Result<Session, String> {
        let (least, most) = Round::level_bounds(f.stage, f.running);
        let parts = Parts {
            behaviors: f.behaviors.map(Arc::new),
            iterand: f.iterand,
            coarse: f.coarse,
            problem: f.problem,
            fine: f.fine,
            report: f.report.map(Arc::new),
        };
        let round = Round::from_prefix(parts).cut(most);
        if round.level() < least {
            return Err(format!(
                "a session at stage '{}' needs the results of the stages before it, \
                 but the stored round stops at level {}",
                f.stage.name(),
                round.level()
            ));
        }
        Ok(Session {
            stage: f.stage,
            running: f.running,
            iteration: f.iteration,
            max_iterations: f.max_iterations,
            operations: f.operations,
            round,
            infeasibility: f.infeasibility,
            history: f.history,
            failure: f.failure,
            execution: f.execution,
            signoffs: f.signoffs,
            reconciliations: f.reconciliations,
        })
    }
}
