//! A whole session without a person (`hpom run`): every wait is answered with `proceed`,
//! so each stage takes its defaults; the automatic stages run in turn until the session is
//! accepted or waits for revision. The result is rendered as SPEC §5's table or as JSON.

use crate::check::{
    Compiled, Issues, Limits, check_library_with, parse_library_with, parse_scenario_with,
};
use crate::consistency::ReportItem;
use crate::expand::{Ctx, StageError, initial_state, job_of};
use crate::explain::Infeasibility;
use crate::procedure::{Job, Registry};
use crate::scenario::Scenario;
use crate::session::{
    Effect, Event, Session, Stage, StageContext, TransitionError, run_stage, transition,
};
use crate::solve::ExpansionBudget;
use crate::time::Utc;
use crate::value::Value;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Why a run could not even start or went wrong.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The library or scenario is invalid.
    #[error("{0}")]
    Invalid(#[from] Issues),
    /// Stage 1 rejected the scenario.
    #[error("{0}")]
    Stage(#[from] StageError),
    /// The state machine refused an event (an hpom bug).
    #[error("internal error: {0}")]
    Transition(#[from] TransitionError),
}

/// Parses and checks a library and a scenario given as JSON text (default [`Limits`]).
pub fn load(
    library: &str,
    scenario: &str,
    registry: &Registry,
) -> Result<(Compiled, Scenario), Issues> {
    load_with(library, scenario, registry, &Limits::DEFAULT)
}

/// Parses and checks a library and a scenario given as JSON text, within `limits`.
pub fn load_with(
    library: &str,
    scenario: &str,
    registry: &Registry,
    limits: &Limits,
) -> Result<(Compiled, Scenario), Issues> {
    let lib = parse_library_with(library, limits)?;
    let compiled = check_library_with(&lib, registry, limits)?;
    let sc = parse_scenario_with(scenario, limits)?;
    crate::check::check_scenario(&sc, &compiled.library)?;
    Ok((compiled, sc))
}

/// Runs a session to its end, taking every stage's defaults; `observer` stops the planner
/// (a budget or a deadline owned by the caller).
pub fn run(
    lib: &Compiled,
    scenario: &Scenario,
    registry: &Registry,
    observer: &mut dyn planner::Observer,
) -> Result<Session, RunError> {
    let job = job_of(&lib.library, scenario);
    let ctx = Ctx {
        lib,
        job: &job,
        registry,
    };
    let mut options = planner::SolveOptions::default();
    options.search.first_only = true;
    let sc = StageContext {
        ctx,
        initial: initial_state(&job, scenario),
        name: scenario.name.clone(),
        solve_options: options,
        solver: None,
    };
    let (mut session, mut effects) = Session::new(lib, scenario)?;
    // Bounded: each transition either advances a stage or starts another iteration.
    for _ in 0..(20 + 8 * session.max_iterations as usize) {
        let Some(effect) = effects
            .iter()
            .find(|e| !matches!(e, Effect::IterationRecorded { .. }))
            .cloned()
        else {
            break;
        };
        let event = match effect {
            Effect::RunStage { .. } => run_stage(&sc, &session, observer),
            Effect::AwaitOperator {
                stage: Stage::AwaitingRevision,
            }
            | Effect::Finished { .. } => break,
            Effect::AwaitOperator { .. } => Event::Proceed,
            Effect::IterationRecorded { .. } => continue,
        };
        let (next, eff) = transition(lib, &session, event)?;
        session = next;
        effects = eff;
    }
    Ok(session)
}

/// [`run`] with the scenario's planner budget (expanded states per solve).
pub fn run_with_budget(
    lib: &Compiled,
    scenario: &Scenario,
    registry: &Registry,
) -> Result<Session, RunError> {
    let mut budget = ExpansionBudget::new(scenario.settings.planner_expansions);
    run(lib, scenario, registry, &mut budget)
}

/// One behavior of the printed plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutBehavior {
    /// Instance id.
    pub id: String,
    /// Behavior kind.
    pub behavior: String,
    /// Start, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// End.
    pub end: String,
    /// Charge at the start, percent.
    pub energy_start: f64,
    /// Charge at the end, percent.
    pub energy_end: f64,
    /// Parameters and branch settings.
    pub params: BTreeMap<String, Value>,
    /// Inserted by the planner.
    pub inserted: bool,
    /// The note.
    pub note: String,
}

/// One instruction of the printed plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutInstruction {
    /// The behavior it belongs to.
    pub behavior_id: String,
    /// The instruction.
    pub name: String,
    /// Start.
    pub start: String,
    /// End.
    pub end: String,
    /// Its parameter table.
    pub params: BTreeMap<String, Value>,
}

/// The result of `hpom run` (the JSON the issue specifies, plus the outcome).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunOutput {
    /// Iterations of stages 5–7 run.
    pub iterations: u32,
    /// Whether the last fine plan is consistent with its coarse plan.
    pub consistent: bool,
    /// `consistent`, `awaiting_revision`, `failed`, ...
    pub outcome: Stage,
    /// The fine plan's behaviors.
    pub behaviors: Vec<OutBehavior>,
    /// Their instructions.
    pub instructions: Vec<OutInstruction>,
    /// The last consistency report's items.
    pub report: Vec<ReportItem>,
    /// Why there is no plan, if there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasibility: Option<Infeasibility>,
    /// The stage error, if the session failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// What changed between consecutive iterations, each change with its cause.
    #[serde(default)]
    pub diffs: Vec<crate::diff::IterationDiff>,
}

fn iso(job: &Job, t: f64) -> String {
    Utc(job.origin.0 + t).to_iso()
}

/// The printable result of a finished session.
pub fn output(job: &Job, session: &Session) -> RunOutput {
    let mut behaviors = Vec::new();
    let mut instructions = Vec::new();
    if let Some(fine) = &session.fine {
        for fb in &fine.behaviors {
            let p = &fb.planned;
            let mut params = fb.instance.params.clone();
            for (k, v) in &fb.instance.branches {
                params.entry(k.clone()).or_insert_with(|| v.clone());
            }
            behaviors.push(OutBehavior {
                id: p.id.clone(),
                behavior: p.behavior.clone(),
                start: iso(job, p.start),
                end: iso(job, p.end()),
                energy_start: round3(p.energy_start),
                energy_end: round3(p.energy_end),
                params,
                inserted: fb.instance.inserted,
                note: p.note.clone(),
            });
            for i in &p.instructions {
                instructions.push(OutInstruction {
                    behavior_id: p.id.clone(),
                    name: i.name.clone(),
                    start: iso(job, i.start),
                    end: iso(job, i.start + i.duration),
                    params: i.params.clone(),
                });
            }
        }
    }
    RunOutput {
        iterations: session.iteration,
        consistent: session.report.as_ref().is_some_and(|r| r.consistent),
        outcome: session.stage,
        behaviors,
        instructions,
        report: session
            .report
            .as_ref()
            .map(|r| r.items.clone())
            .unwrap_or_default(),
        infeasibility: session.infeasibility.clone(),
        failure: session.failure.as_ref().map(ToString::to_string),
        diffs: crate::diff::history_diffs(job, &session.history),
    }
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// SPEC §5's table, then the number of iterations, the outcome and the report.
pub fn render_table(out: &RunOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| # | action | start | end | energy | note |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (i, b) in out.behaviors.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {}{} | {} | {} | {:.1} → {:.1} | {} |",
            i + 1,
            b.behavior,
            if b.inserted { " (inserted)" } else { "" },
            b.start,
            b.end,
            b.energy_start,
            b.energy_end,
            b.note
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "iterations: {}, consistent: {}, outcome: {}",
        out.iterations,
        if out.consistent { "yes" } else { "no" },
        serde_json::to_value(out.outcome)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
    );
    for d in &out.diffs {
        let _ = writeln!(
            s,
            "iteration {} → {}: {} change{}",
            d.from,
            d.to,
            d.changes.len(),
            if d.changes.len() == 1 { "" } else { "s" }
        );
        for c in &d.changes {
            let _ = writeln!(s, "  - {} {}: {}", c.item, c.field, c.cause);
        }
    }
    for item in &out.report {
        let sev = serde_json::to_value(item.severity)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let _ = writeln!(s, "{sev}: {} — {}", item.message, item.suggestion);
    }
    if let Some(inf) = &out.infeasibility {
        let _ = writeln!(s, "infeasible: {}", inf.summary);
        for r in &inf.reasons {
            let _ = writeln!(s, "  - {} (suggestion: {})", r.message, r.suggestion);
        }
    }
    if let Some(f) = &out.failure {
        let _ = writeln!(s, "failed: {f}");
    }
    s
}
