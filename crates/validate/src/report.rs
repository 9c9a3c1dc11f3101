//! The verdict: [`Report`], [`Failure`] and [`FailureKind`].

use pddl::plan::format_number;
use std::fmt;

/// The outcome of validating one plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Whether VAL would print `Plan valid`.
    pub valid: bool,
    /// VAL's `Final value` when the plan is valid: the metric evaluated after the last
    /// happening that holds a plan step (`total-time` is that happening's time), or, with no
    /// metric, the number of plan steps plus timed initial literals (VAL's step count).
    pub value: Option<f64>,
    /// The first thing that went wrong, when not valid.
    pub failure: Option<Failure>,
    /// How many happenings (groups of simultaneous events, including those made only of
    /// timed initial literals) the plan has.
    pub happenings: usize,
    /// The time of the last happening that holds a plan step (0 for an empty plan).
    pub makespan: f64,
}

/// Which point of a plan step an event is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// An instantaneous action.
    Action,
    /// The start of a durative action.
    Start,
    /// The end of a durative action.
    End,
    /// A timed initial literal of the problem.
    TimedLiteral,
}

impl EventKind {
    /// The suffix VAL writes after an action's name (` - start`, ` - end`), or nothing.
    pub fn suffix(self) -> &'static str {
        match self {
            EventKind::Start => " - start",
            EventKind::End => " - end",
            EventKind::Action | EventKind::TimedLiteral => "",
        }
    }
}

/// Why a plan is not valid, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// The time of the failing happening (for goals: the time of the plan's last happening).
    pub time: f64,
    /// The index into `plan.steps` of the step at fault, if one is.
    pub step: Option<usize>,
    /// The ground action at fault, as `(navigate r w1 w2)`, or the timed initial literal, as
    /// `timed initial literal (at 20.000 (not (comm)))`.
    pub action: Option<String>,
    /// Which point of the step failed.
    pub event: Option<EventKind>,
    /// What went wrong.
    pub kind: FailureKind,
}

/// What went wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum FailureKind {
    /// The plan names an action the domain does not define.
    UnknownAction {
        /// The name as written.
        name: String,
    },
    /// Wrong number of arguments, an unknown object, or an object of the wrong type.
    BadArguments {
        /// Which argument and why.
        reason: String,
    },
    /// A durative action without `[duration]`.
    MissingDuration,
    /// A condition of an action, or the `at start`/`at end` condition of a durative action,
    /// is false in the state before the happening.
    UnsatisfiedPrecondition {
        /// Which point of the step.
        timing: EventKind,
        /// The first false part of the condition, with the values of any numbers compared.
        condition: String,
    },
    /// An `over all` condition is false in the state after a happening strictly inside the
    /// action's interval.
    InvariantViolated {
        /// The first false part of the invariant.
        condition: String,
        /// The events of that happening that changed what the invariant reads, if any (none:
        /// the invariant did not hold when the action started).
        broken_by: Option<String>,
    },
    /// The plan's duration is outside the action's duration constraint.
    BadDuration {
        /// The duration in the plan.
        actual: f64,
        /// The constraint, e.g. `(<= ?duration 5)`.
        constraint: String,
        /// The bound's value in the state where it is evaluated.
        bound: f64,
        /// The slack allowed (the tolerance for `=`, `<=`, `>=`; none for `<`, `>`).
        tolerance: f64,
    },
    /// Two events of one happening interfere: one adds, deletes or updates what the other
    /// reads or changes (VAL's "Mutex violation").
    Mutex {
        /// The other event (or a note that the step conflicts with itself or with several).
        other: String,
        /// The atom or fluent they fight over.
        on: String,
    },
    /// Goals false in the final state.
    GoalNotSatisfied {
        /// The top-level goal conjuncts that do not hold.
        goals: Vec<String>,
    },
    /// A fluent was read before it had a value (VAL: "Attempt to access undefined numeric
    /// expression").
    UndefinedFluent {
        /// The fluent.
        fluent: String,
        /// Where it was read.
        context: String,
    },
    /// A division by zero in a numeric expression (VAL would compute with infinities; this
    /// validator refuses).
    DivisionByZero {
        /// Where it happened.
        context: String,
    },
    /// A construct VAL refuses to validate (e.g. `at start` effects conditioned on `at end`
    /// conditions), or an HPOM procedure with no value.
    Unsupported {
        /// What it is.
        what: String,
    },
}

impl fmt::Display for FailureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FailureKind::UnknownAction { name } => {
                write!(f, "no action named '{name}' in the domain")
            }
            FailureKind::BadArguments { reason } => write!(f, "bad arguments: {reason}"),
            FailureKind::MissingDuration => {
                write!(f, "durative action without a duration '[d]'")
            }
            FailureKind::UnsatisfiedPrecondition { timing, condition } => {
                let when = match timing {
                    EventKind::Start => "at start condition",
                    EventKind::End => "at end condition",
                    EventKind::Action | EventKind::TimedLiteral => "precondition",
                };
                write!(f, "{when} not satisfied: {condition}")
            }
            FailureKind::InvariantViolated {
                condition,
                broken_by,
            } => {
                write!(f, "over all condition violated: {condition}")?;
                match broken_by {
                    Some(b) => write!(f, ", broken by {b}"),
                    None => write!(f, ", already false when the action started"),
                }
            }
            FailureKind::BadDuration {
                actual,
                constraint,
                bound,
                tolerance,
            } => write!(
                f,
                "duration {} violates {constraint} (bound {}, tolerance {})",
                format_number(*actual),
                bound,
                tolerance
            ),
            FailureKind::Mutex { other, on } => write!(
                f,
                "mutex violation with {other} over {on} (interfering events in one happening)"
            ),
            FailureKind::GoalNotSatisfied { goals } => {
                write!(f, "goal not satisfied: {}", goals.join(", "))
            }
            FailureKind::UndefinedFluent { fluent, context } => {
                write!(f, "{fluent} is read in {context} but has no value")
            }
            FailureKind::DivisionByZero { context } => write!(f, "division by zero in {context}"),
            FailureKind::Unsupported { what } => write!(f, "unsupported: {what}"),
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at {}: ", format_number(self.time))?;
        if let Some(a) = &self.action {
            let suffix = self.event.map_or("", EventKind::suffix);
            write!(f, "{a}{suffix}")?;
            if let Some(s) = self.step {
                write!(f, " (plan step {})", s + 1)?;
            }
            write!(f, ": ")?;
        }
        write!(f, "{}", self.kind)
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.failure, self.value) {
            (Some(fail), _) => write!(f, "Plan invalid: {fail}"),
            (None, Some(v)) => write!(f, "Plan valid, value {v}"),
            (None, None) => write!(f, "Plan valid"),
        }
    }
}
