//! The temporal planner of hpom: PDDL 2.1 durative actions with numeric fluents, duration
//! inequalities and PDDL 2.2 timed initial literals. Pure: no I/O, no clock — time limits,
//! cancellation and progress reports go through [`Observer`].
//!
//! The pipeline is [`solve()`]: ground ([`ground()`]), search ([`search`]), remove slack
//! ([`schedule`]), then validate the printed plan with the independent validator (crate
//! `validate`) before it may leave. A plan that fails validation is a bug reported as
//! [`SolveError::InvalidPlan`], never an output. Deterministic with one thread
//! ([`SolveOptions::threads`]): the same input and options give the same plans.
//!
//! Design: docs/design/planner-search.md (search, heuristics, configurations, slack removal),
//! docs/design/grounding.md (the ground task and the grounder) and
//! docs/design/planner-round-three.md (threads that never lose what one thread finds, the
//! makespan lower bound of [`bound`], the plan-neighbourhood improvement of the anytime
//! phase).

pub mod bound;
pub mod ground;
mod improve;
pub mod relaxed;
pub mod schedule;
pub mod search;
pub mod solve;
pub mod task;
pub mod temporal;
mod timeline;

pub use bound::{MakespanBound, makespan_bound};
pub use ground::{GroundError, GroundLimits, ground};
pub use solve::{Found, Observer, SolveError, SolveOptions, Solved, solve};
pub use task::*;
