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
//! Pure: no I/O, no panics on any input, linear in the plan's length. A [`Validator`]
//! grounds a problem once for many plans; its reports are exactly the fresh ones. Numeric
//! comparisons outside invariants have VAL's fixed slack, [`COMPARISON_SLACK`].
//!
//! Design: docs/design/validator-semantics.md (VAL's semantics rule by rule, with the VAL
//! source each follows, and where this validator deliberately differs)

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
