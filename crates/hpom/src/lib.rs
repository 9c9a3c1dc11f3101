//! hpom: the hierarchical plan object model and its human-in-the-loop planning loop
//! (SPEC §2–§5), after Gao, Shi, Cai and Zhang, "Research of a general teleoperation task
//! intelligent planning method", Journal of Deep Space Exploration 8(2), 2021 — the method
//! that planned Chang'E-4 Yutu-2's work on the lunar far side.
//!
//! Pure: no I/O, no clock. Time comes in as data (the scenario's start, forecasts), the
//! planner is stopped by an [`planner::Observer`] the caller owns (an expansion budget here,
//! [`solve::ExpansionBudget`]; a deadline in the service), and procedures come in as a
//! [`procedure::Registry`] of trait objects. The loop is the state machine of [`session`];
//! [`run`](mod@run) drives it without a person (`hpom run`).
//!
//! Design: docs/design/hpom-core.md (the modules by stage, and the choices: one action per
//! behavior, windows bound, feedback with pins, stage 7 independent of stage 6)

pub mod audit;
pub mod check;
pub mod commanding;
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
pub mod seqjson;
pub mod session;
pub mod solve;
pub mod terrain;
pub mod time;
pub mod uplink;
pub mod value;

pub use check::{
    Compiled, Issue, Issues, Limits, check_library, check_library_with, check_scenario,
    parse_library, parse_library_with, parse_scenario, parse_scenario_with,
};
pub use model::Library;
pub use procedure::Registry;
pub use run::{RunOutput, load, load_with, output, render_table, run, run_with_budget};
pub use scenario::Scenario;
pub use session::{Effect, Event, Round, Session, Stage, StageContext, run_stage, transition};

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
