//! hpom: the hierarchical plan object model and its human-in-the-loop planning loop
//! (SPEC §2–§5), after Gao, Shi, Cai and Zhang, "Research of a general teleoperation task
//! intelligent planning method", Journal of Deep Space Exploration 8(2), 2021 — the method
//! that planned Chang'E-4 Yutu-2's work on the lunar far side.
//!
//! Pure: no I/O, no clock. Time comes in as data (the scenario's start, forecasts), the
//! planner is stopped by an [`planner::Observer`] the caller owns (an expansion budget here,
//! [`solve::ExpansionBudget`]; a deadline in the service), and procedures come in as a
//! [`procedure::Registry`] of trait objects.
//!
//! # Layout, by stage
//!
//! | module | what |
//! |---|---|
//! | [`model`], [`scenario`] | the versioned JSON documents: the domain library (four layers, rover model, tolerances) and the job |
//! | [`check`] | validation with JSON-pointer paths, every fault at once; the compiled library |
//! | [`expr`] | the expression language of libraries |
//! | [`expand`] | stages 1–4: operations → behaviors → multi-branch sequences → computed virtual instructions (the coarse plan) |
//! | [`procedure`] | sub-planners: the trait, registry, remote adapter; A* path planner, sun, power, downlink, delay |
//! | [`construct`] | stage 5: PDDL 2.1 domain and problem, extended (`:processes`) and standard |
//! | [`solve`] | stage 6: the planner, mapping back, the fine plan |
//! | [`consistency`] | stage 7: fine versus coarse, constraint re-checks, feedback with pins |
//! | [`audit`] | stage 7's independent re-check: order, windows and TT&C brackets, energy |
//! | [`diff`] | what changed between two iterations, each change with its cause |
//! | [`execution`] | after acceptance: sign-off, telemetry reconciliation, the round planned from the reported state |
//! | [`explain`] | infeasibility as data: which behaviors, window, energy budget |
//! | [`session`] | the state machine `(session, event) -> (session, effects)` and the stage runner |
//! | [`run`](mod@run) | a whole session without a person (`hpom run`), and its table and JSON |
//!
//! # Choices, and why
//!
//! - **One durative action per behavior instance.** Each instance has its own computed
//!   duration and energy (they depend on its start time, position and heading), so the
//!   standard PDDL carries them as numbers in its own action and the plan maps back by
//!   name. Ordering uses the paper's `done_*` propositions literally. Behaviors the planner
//!   may insert (charge) are the only schema actions.
//! - **Windows are bound, not shared.** A behavior bound to window k (its `window`
//!   constraint, or the TT&C bracket the operator placed it in: [`expand::bind_windows`])
//!   holds its own fact `(in_window_k)`, set and cleared by timed literals at exactly the
//!   forecast's times, so the standard PDDL itself forbids moving it into another window or
//!   past the loss of signal; the mapping back keeps the plan's times, which end one ε before
//!   the window's end. One `(communication_accessible)` for all windows, as the paper writes
//!   it, let a plan exit window 0's TT&C zone a day late.
//! - **Iteration feeds fine values back and pins what is settled.** Each behavior's fine
//!   values (computed at its planned start) are the next iteration's coarse values; an
//!   inserted charge becomes an instance where the planner put it; and the longest prefix
//!   of the fine plan without an error finding is pinned at its planned starts, so the next
//!   iteration reproduces it exactly. The pinned prefix grows by at least one behavior per
//!   iteration unless its frontier has a hard fault, so a plan of n behaviors converges in at
//!   most n + 1 iterations (in practice 2–3 for 100 behaviors, 5 for 1,000):
//!   [`consistency::feed_back`] gives the argument. Moving every later behavior again at each
//!   iteration (which changes its sun, hence its values) was what kept long traverses from
//!   converging.
//! - **Stage 7 does not trust stage 6.** The windows, brackets, order and energy of every
//!   fine plan are re-checked by [`audit`], which reads the library and the operator's
//!   behaviors itself and shares no code with the PDDL encoding.
//! - **Expressions are strings** parsed once at check time ([`check::Compiled`]), so a
//!   library stays readable JSON and errors point at the string that is wrong.
//! - **The sun** is Meeus's selenographic subsolar point (ch. 47, 53), checked against JPL
//!   DE421 to 0.03° ([`procedure::sun`]); a forecast table in the job replaces it.
//! - **The loop is a state machine** whose transitions are pure and whose automatic stages
//!   are effects, so the service can persist each step and run stages in workers, and
//!   `hpom run` is the same machine answered by a loop.

pub mod audit;
pub mod check;
pub mod compare;
pub mod consistency;
pub mod construct;
pub mod diff;
pub mod execution;
pub mod expand;
pub mod explain;
pub mod expr;
pub mod margins;
pub mod model;
pub mod procedure;
pub mod report;
pub mod run;
pub mod scenario;
pub mod session;
pub mod solve;
pub mod time;
pub mod value;

pub use check::{
    Compiled, Issue, Issues, Limits, check_library, check_library_with, check_scenario,
    parse_library, parse_library_with, parse_scenario, parse_scenario_with,
};
pub use model::Library;
pub use procedure::Registry;
pub use run::{RunOutput, load, load_with, output, render_table, run, run_with_budget};
pub use scenario::Scenario;
pub use session::{Effect, Event, Session, Stage, StageContext, run_stage, transition};

/// The JSON Schema of the domain library (checked in as `api/hpom-library.schema.json`).
pub fn library_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(model::Library)).unwrap_or(serde_json::Value::Null)
}

/// The JSON Schema of the scenario document (the service's OpenAPI description embeds it
/// as the shape of a job's `scenario`).
pub fn scenario_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(scenario::Scenario))
        .unwrap_or(serde_json::Value::Null)
}
