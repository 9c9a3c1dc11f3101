//! An independent validator of PDDL 2.1 temporal plans (with PDDL 2.2 timed initial
//! literals) that decides validity exactly as VAL's `Validate -t 0.001` does
//! (KCL-Planning/VAL, after Fox & Long, JAIR 20, 2003), and explains the first failure.
//!
//! ```no_run
//! # let (domain_text, problem_text, plan_text) = ("", "", "");
//! let domain = pddl::parse_domain(domain_text).unwrap();
//! let problem = pddl::parse_problem(problem_text).unwrap();
//! let plan = pddl::parse_plan(plan_text).unwrap();
//! let report = validate::validate(&domain, &problem, &plan, &validate::Options::default());
//! match &report.failure {
//!     None => println!("valid, value {:?}", report.value),
//!     Some(f) => println!("invalid: {f}"),
//! }
//! ```
//!
//! Pure: no I/O, no panics on any input, linear in the plan's length (each step's formulas
//! are grounded once, over interned atoms and fluents).
//!
//! Many plans of one problem ([`Validator`]): a planner validates every plan it finds and
//! every variant it tries (action elimination drops one step at a time, compression moves
//! them), and grounding was most of each validation. A `Validator` grounds the problem's
//! parts once and each distinct step (action, arguments, duration) the first time a plan
//! has it; then each plan is simulation alone. Its reports are exactly the fresh ones (the
//! corpus test validates all 1,164 corpus plans both ways).
//!
//! # Semantics, and where VAL says so
//!
//! File names refer to `libraries/VAL/` and `applications/Validate/` in KCL-Planning/VAL.
//!
//! **Plan steps** (`Plan.cpp`, `planBuilder`). A step must name a domain action with the right
//! number of arguments, each a declared object or constant of the parameter's type (VAL
//! type-checks the plan before running it, `typecheck.cpp`; it leaves arity unchecked, which is
//! undefined behaviour there and a failure here). A durative step needs `[d]`; it becomes a
//! start event at `t` and an end event at `t + d`. Untimed steps are timed `1, 2, 3, ...` as
//! VAL's `defaultTime` does. A duration given to an instantaneous action is ignored, as VAL
//! does. Steps are checked in file order before anything runs, so a bad step fails the plan
//! whatever its time.
//!
//! **Timed initial literals** (`getTimedInitialLiteralActions`, Validate `main.cpp`). Each
//! `(at t lit)` becomes an action of its own with no condition, after the plan's steps; it
//! takes part in happenings and mutex checks like any action.
//!
//! **Happenings** (`Plan.h`, `struct after`). Events are sorted by time (ties in creation
//! order, which is what VAL's sort by object address amounts to); a happening is the first
//! remaining event and every event within `tolerance / 10` of it (0.0001 for `-t 0.001`).
//! Events 0.0005 apart are therefore *different* happenings, executed one after the other
//! with no mutex check: VAL has no other test of closeness.
//!
//! **One happening** (`Happening::canHappen`, `applyTo`). First every event's conditions are
//! checked in the state before the happening, in order: for a start, the `at start` parts of
//! spanning conditional effects (recorded, never failing), the `at start` duration constraints,
//! then the `at start` condition; for an end, the `at end` duration constraints then the
//! `at end` condition. Then ownership is taken (`Ownership.cpp`, next paragraph), all
//! deletes are applied, then all adds, then the numeric updates, every right-hand side having
//! been evaluated in the state before (`EffectsRecord::enact`).
//!
//! **Mutex** (`Ownership.cpp`). If the happening has more than one event, each event first
//! claims every atom and fluent its conditions (and duration bounds) mention. Then effects
//! claim what they change: adding or deleting an atom another event claimed as a condition, or
//! that another event deletes (resp. adds), is a mutex violation; so is updating a fluent
//! another event reads, or assigning one another event updates; `increase`/`decrease` by
//! several events commute and are allowed; two adds or two deletes are allowed. Effects are
//! claimed even in a single-event happening, so an event that assigns a fluent twice, or
//! assigns and increases it, conflicts with itself (VAL does the same). A conditional effect's
//! condition is claimed only when it holds.
//!
//! **Invariants** (`Plan.h`, `Plan::const_iterator`; `Action.cpp`, `InvariantAction`). After
//! each happening that is followed by another, the `over all` condition of every action that
//! has started (at this or an earlier happening) and not yet ended (its end is at the next
//! happening or later) is checked in the state after the happening: the open interval, closed
//! at neither end. So another action's effect, or a TIL, inside the interval breaks it, while
//! one in the same happening as the start or the end does not (but that is then a mutex if it
//! touches a start or end condition). Comparisons inside invariants are exact doubles
//! (`Polynomial::checkInvariant` on degree-0 polynomials calls `evaluateAtPoint`), except under
//! a quantifier, where VAL rebuilds the comparison and uses the slack below.
//!
//! **Numeric comparisons elsewhere are not exact** (`Comparison::evaluate` calls
//! `evaluateAtPointError`, `Proposition.cpp`): in preconditions, `at start`/`at end` conditions,
//! conditions of conditional effects and goals, `a > b` holds when `a - b > -0.0001`,
//! `a >= b` when `a - b >= -0.0001`, `a < b` when `a - b < 0.0001`, `a <= b` when
//! `a - b <= 0.0001`, and `a = b` when `|a - b| < 0.0001`. The 0.0001 is fixed and does not
//! follow `-t` ([`COMPARISON_SLACK`]).
//!
//! **Durations** (`DurativeActionElement::confirmPrecondition`, `Action.cpp`). Constraints
//! without a time, or `at start`, are checked at the start in the state before the start;
//! `at end` ones at the end. With tolerance `t`: `=` passes if `|d - e| < t`, `<=` if
//! `d - e <= t`, `>=` if `e - d <= t`, and strict `<`/`>` with no slack. `?duration` anywhere
//! in the action (bounds, conditions, effects) is the plan's duration.
//!
//! **Conditional effects.** `(when c e)` in an instantaneous action, or inside one `at start`
//! / `at end` effect, is decided in the state before its happening. A timed `when` in a
//! durative action is split as VAL's `handleDAConditionalEffects` (`Plan.cpp`) does: a
//! condition only `at start` with effects only `at start` (or only `at end` with `at end`
//! effects) is an ordinary conditional effect of that end; `at start` effects under an
//! `over all` or `at end` condition are refused ("conditional effects cannot depend on future
//! events"); otherwise the effect *spans* the action: its `at start` part is evaluated at the
//! start, its `over all` part in every invariant check, and its `at end` effects are applied at
//! the end if both held. VAL never evaluates the `at end` part of such a spanning condition
//! (`CondCommunicationAction::constructFinalEffects` checks only its status); this validator
//! copies that, so verdicts agree.
//!
//! **Undefined fluents** (`State::evaluateFE`). Reading a fluent that has no value is an error
//! in VAL ("Attempt to access undefined numeric expression"), so the plan is not valid.
//! Updating one treats the old value as 0, as VAL's `State::update` does.
//!
//! **Goals and value** (`Validator.cpp`, `checkGoal`, `finalValue`). The goal is checked after
//! every happening, including TIL-only happenings after the last plan step. The value is the
//! metric evaluated in the state right after the last happening holding a plan step
//! (`finalInterestingState`), where `total-time` is that happening's time; with no metric it is
//! VAL's step count, the number of plan steps plus TILs. In a domain without
//! `:durative-actions`, `total-time` is also that step count (`State::evaluate`).
//!
//! **Nothing else.** VAL does not check that a durative action does not overlap itself, and no
//! action can still be running at the end (every step has its end event), so neither is a
//! failure here.
//!
//! # Where this validator deliberately differs from VAL
//!
//! - Division by zero (and `scale-down` by zero) is a failure; VAL computes infinities.
//! - Arity mismatches and unknown objects are failures in untyped domains too; VAL's behaviour
//!   there is undefined or silently invents objects.
//! - A plan with no steps but with TILs: VAL reads outside its array to find the plan's end;
//!   here every TIL is after the plan, so the value is taken in the initial state.
//! - Nested `and` in durative conditions, `forall` over timed conditions, and `when` inside an
//!   `at start`/`at end` effect are accepted (VAL's grammar has none of them).

mod eval;
mod ground;
mod own;
mod report;
mod sim;

pub use eval::COMPARISON_SLACK;
pub use report::{EventKind, Failure, FailureKind, Report};
pub use sim::Validator;

/// How to validate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// VAL's `-t`: the slack of duration constraints and ten times the width of a happening.
    pub tolerance: f64,
}

impl Default for Options {
    /// VAL's setting in the IPC: `-t 0.001`.
    fn default() -> Self {
        Options { tolerance: 0.001 }
    }
}

/// Validates `plan` for `problem` in `domain`, with VAL's semantics (see the crate docs).
///
/// The inputs are expected to be parsed (and ideally checked with `pddl::check_domain` and
/// `pddl::check_problem`); anything still wrong with them is reported as a failure, never a
/// panic.
pub fn validate(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    plan: &pddl::Plan,
    options: &Options,
) -> Report {
    Validator::new(domain, problem, options).validate(plan)
}
