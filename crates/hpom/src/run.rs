//! A whole session without a person (`hpom run`): every wait is answered with `proceed`,
//! so each stage takes its defaults; the automatic stages run in turn until the session is
//! accepted or waits for revision. The result is rendered as SPEC §5's table or as JSON.

use crate::check::{
    Compiled, Issues, Limits, check_library_with, parse_library_with, parse_scenario_with,
};
use crate::expand::{Ctx, StageError, initial_state, job_of};
use crate::explain::Infeasibility;
use crate::procedure::{Job, Registry};
use crate::report::ReportItem;
use crate::scenario::Scenario;
use crate::session::{
    Effect, Event, Session, Stage, StageContext, TransitionError, run_stage, transition,
};
use crate::solve::{ExpansionBudget, FinePlan};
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
    /// The state machine refused an event (an hpom bug, or telemetry for a session that is
    /// not accepted).
    #[error("internal error: {0}")]
    Transition(#[from] TransitionError),
    /// The telemetry report does not fit the session.
    #[error("telemetry {0}")]
    Telemetry(#[from] crate::execution::TelemetryError),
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
    let sc = stage_context(lib, scenario, &job, registry);
    let (session, effects) = Session::new(lib, scenario)?;
    drive(lib, &sc, session, effects, observer)
}

fn stage_context<'a>(
    lib: &'a Compiled,
    scenario: &Scenario,
    job: &'a Job,
    registry: &'a Registry,
) -> StageContext<'a> {
    let mut options = planner::SolveOptions::default();
    options.search.first_only = true;
    StageContext {
        ctx: Ctx { lib, job, registry },
        initial: initial_state(job, scenario),
        name: scenario.name.clone(),
        solve_options: options,
        solver: None,
    }
}

/// Answers the effects of a transition until the session waits for revision or finishes.
fn drive(
    lib: &Compiled,
    sc: &StageContext,
    mut session: Session,
    mut effects: Vec<Effect>,
    observer: &mut dyn planner::Observer,
) -> Result<Session, RunError> {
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
            Effect::RunStage { .. } => run_stage(sc, &session, observer),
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

/// Applies a telemetry report to an accepted session ([`crate::execution::reconcile`]) and,
/// when it starts a new planning round, runs that round to its end as [`run`] does.
pub fn apply_telemetry(
    lib: &Compiled,
    scenario: &Scenario,
    registry: &Registry,
    session: &Session,
    report: &crate::execution::Telemetry,
    observer: &mut dyn planner::Observer,
) -> Result<Session, RunError> {
    let job = job_of(&lib.library, scenario);
    let sc = stage_context(lib, scenario, &job, registry);
    let event = telemetry_event(&sc.ctx, session, report)?;
    let (next, effects) = transition(lib, session, event)?;
    drive(lib, &sc, next, effects, observer)
}

/// Applies an operator's event to a session and runs it on as [`run`] does (every later
/// wait answered with `proceed`) until it is accepted or waits for revision.
pub fn continue_with(
    lib: &Compiled,
    scenario: &Scenario,
    registry: &Registry,
    session: &Session,
    event: Event,
    observer: &mut dyn planner::Observer,
) -> Result<Session, RunError> {
    let job = job_of(&lib.library, scenario);
    let sc = stage_context(lib, scenario, &job, registry);
    let (next, effects) = transition(lib, session, event)?;
    drive(lib, &sc, next, effects, observer)
}

/// The state machine's event for a telemetry report: the report reconciled with the
/// session's current fine plan (refused when it does not fit, or there is no plan).
pub fn telemetry_event(
    ctx: &Ctx,
    session: &Session,
    report: &crate::execution::Telemetry,
) -> Result<Event, RunError> {
    let fine = session.round.fine().ok_or_else(|| TransitionError {
        stage: session.stage,
        event: "telemetry".into(),
        reason: "there is no fine plan to reconcile with".into(),
    })?;
    let (reconciliation, execution) = crate::execution::reconcile(
        ctx,
        fine,
        session.history.len() as u32,
        session.execution.as_ref(),
        report,
    )?;
    Ok(Event::Telemetry {
        reconciliation: Box::new(reconciliation),
        execution: execution.map(Box::new),
    })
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
    /// The rover has done it (reported by telemetry): history, not commanded again.
    #[serde(default)]
    pub done: bool,
    /// The note.
    pub note: String,
    /// Where a move drives (a behavior whose instructions have a path).
    #[serde(flatten, default)]
    pub path: Option<PathFacts>,
}

/// Where a move behavior drives: its path over the terrain and what the rover meets on it
/// (over a DEM; on a graph or grid map the ground is taken as flat).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathFacts {
    /// The path in the site frame, start and end included: straight segments checked cell
    /// by cell over the DEM.
    pub path: Vec<PathPoint>,
    /// 3-D length, metres.
    pub path_length_m: f64,
    /// Sum of the elevation gains, metres.
    pub climb_m: f64,
    /// Steepest footprint slope along it, degrees.
    pub max_slope_deg: f64,
    /// `[min, max]` pitch along it, degrees (positive nose up).
    pub pitch_deg: [f64; 2],
    /// `[min, max]` roll along it, degrees (positive right side down).
    pub roll_deg: [f64; 2],
}

/// A point of a path: metres east, north and up in the site frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// East.
    pub x: f64,
    /// North.
    pub y: f64,
    /// Elevation (0 off a DEM).
    pub z: f64,
}

/// The path a behavior's instructions drive, measured over the job's terrain.
fn path_facts(job: &Job, instructions: &[crate::expand::PlannedInstruction]) -> Option<PathFacts> {
    let mut points: Vec<(f64, f64)> = Vec::new();
    for i in instructions {
        for v in i.params.values() {
            let Value::List(items) = v else { continue };
            let leg: Option<Vec<(f64, f64)>> = items
                .iter()
                .map(|p| match p {
                    Value::Point(p) => Some((p.x, p.y)),
                    _ => None,
                })
                .collect();
            for q in leg.into_iter().flatten() {
                if points.last() != Some(&q) {
                    points.push(q);
                }
            }
        }
    }
    if points.len() < 2 {
        return None;
    }
    let r = |v: f64| round3(v);
    Some(match job.map.terrain_model() {
        Some(model) => {
            let m = ::terrain::measure(model, &points);
            PathFacts {
                path: m
                    .points
                    .iter()
                    .map(|p| PathPoint {
                        x: r(p.x),
                        y: r(p.y),
                        z: r(p.z),
                    })
                    .collect(),
                path_length_m: r(m.length_m),
                climb_m: r(m.climb_m),
                max_slope_deg: r(m.max_slope_deg),
                pitch_deg: m.pitch_deg.map(r),
                roll_deg: m.roll_deg.map(r),
            }
        }
        None => PathFacts {
            path: points
                .iter()
                .map(|&(x, y)| PathPoint {
                    x: r(x),
                    y: r(y),
                    z: 0.0,
                })
                .collect(),
            path_length_m: r(points
                .windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum()),
            climb_m: 0.0,
            max_slope_deg: 0.0,
            pitch_deg: [0.0, 0.0],
            roll_deg: [0.0, 0.0],
        },
    })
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
    /// What the last report says of how its plan came about (solved again with the pins
    /// released), if anything.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report_note: Option<String>,
    /// Why there is no plan, if there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasibility: Option<Infeasibility>,
    /// The stage error, if the session failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// Whose fault the failure is: `system` (hpom itself) for every session that fails;
    /// what the model refuses waits for revision instead ([`crate::expand::FaultKind`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_kind: Option<crate::expand::FaultKind>,
    /// What changed between consecutive iterations, each change with its cause.
    #[serde(default)]
    pub diffs: Vec<crate::diff::IterationDiff>,
    /// SHA-256 (lower-case hex) of the command sequence as `commands.csv` ([`commands_csv`])
    /// when the session is accepted: what a flight director signs off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commands_sha256: Option<String>,
    /// The last telemetry reconciliation, if a report came.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reconciliation: Option<crate::execution::Reconciliation>,
    /// The command sequence ([`commands`]), when there is a fine plan.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub commands: Vec<CommandRow>,
    /// The uplink packages of the commands (with a dictionary): on an accepted plan every
    /// command is in exactly one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub uplink: Vec<UplinkPackage>,
    /// SHA-256 of the uplink manifest ([`uplink_csv`]: every package's window, times, size,
    /// commands and hash) when the session is accepted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uplink_sha256: Option<String>,
}

fn iso(job: &Job, t: f64) -> String {
    Utc(job.origin.0 + t).to_iso()
}

/// A fine plan's behaviors and instructions as the run output prints them.
pub fn plan_lines(job: &Job, fine: Option<&FinePlan>) -> (Vec<OutBehavior>, Vec<OutInstruction>) {
    let mut behaviors = Vec::new();
    let mut instructions = Vec::new();
    for fb in fine.iter().flat_map(|f| &f.behaviors) {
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
            done: p.executed,
            note: p.note.clone(),
            path: path_facts(job, &p.instructions),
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
    (behaviors, instructions)
}

/// The instant before which a session's commands cannot be sent: the time of the telemetry
/// report its plan starts from, else the scenario's start.
pub fn not_before(session: &Session) -> f64 {
    session.execution.as_ref().map_or(0.0, |e| e.at)
}

/// The printable result of a finished session.
pub fn output(job: &Job, session: &Session) -> RunOutput {
    let fine = session.round.fine().map(|f| &**f);
    let (behaviors, instructions) = plan_lines(job, fine);
    let mut out = RunOutput {
        iterations: session.iteration,
        consistent: session.round.report().is_some_and(|r| r.consistent),
        outcome: session.stage,
        behaviors,
        instructions,
        report: session
            .round
            .report()
            .map(|r| r.items.clone())
            .unwrap_or_default(),
        report_note: session.round.report().and_then(|r| r.note.clone()),
        infeasibility: session.infeasibility.clone(),
        failure: session.failure.as_ref().map(ToString::to_string),
        failure_kind: session.failure.as_ref().map(StageError::kind),
        diffs: crate::diff::history_diffs(job, &session.history),
        commands_sha256: None,
        reconciliation: session.reconciliations.last().cloned(),
        commands: Vec::new(),
        uplink: Vec::new(),
        uplink_sha256: None,
    };
    if let Some(fine) = fine {
        let (rows, packages) = command_plan(job, fine, not_before(session));
        out.commands = rows;
        out.uplink = packages;
    }
    if session.stage == Stage::Accepted && fine.is_some() {
        out.commands_sha256 = Some(sha256_hex(commands_csv(&out.commands).as_bytes()));
        if !out.uplink.is_empty() {
            out.uplink_sha256 = Some(sha256_hex(uplink_csv(&out.uplink).as_bytes()));
        }
    }
    out
}

/// One time-tagged command to uplink.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandRow {
    /// 1-based position.
    pub seq: usize,
    /// Start, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// End.
    pub end: String,
    /// The behavior instance it belongs to.
    pub behavior_id: String,
    /// That behavior's kind.
    pub behavior: String,
    /// The instruction.
    pub name: String,
    /// Its parameters: with a dictionary, its arguments as encoded (floats rounded to their
    /// decimal places, enums by name); without one, every computed parameter raw.
    pub params: BTreeMap<String, Value>,
    /// The command's stem (with a dictionary).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stem: Option<String>,
    /// The arguments in the dictionary's order, typed and encoded (with a dictionary).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<crate::commanding::CommandArg>,
    /// Encoded size, bytes (with a dictionary).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bytes: Option<u64>,
    /// The uplink package (1-based) that carries it, if it is packaged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub package: Option<usize>,
    /// The window (0-based) that package is sent in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<usize>,
    /// When it executes, seconds from the plan's origin (for packaging; not printed).
    #[serde(skip)]
    pub at: f64,
}

/// One uplink package of the accepted commands (SPEC §6: `uplink`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UplinkPackage {
    /// 1-based, in time order.
    pub package: usize,
    /// The communication window it is sent in (0-based).
    pub window: usize,
    /// Uplink start, ISO 8601 UTC with milliseconds.
    pub uplink_start: String,
    /// Uplink end: its bytes over the window's rate after the start.
    pub uplink_end: String,
    /// Size with the per-package overhead, bytes.
    pub bytes: u64,
    /// The commands it carries, by `seq`.
    pub commands: Vec<usize>,
    /// SHA-256 of its commands as `commands.csv` writes them (the header and its rows).
    pub sha256: String,
    /// What the window can carry in all, bytes (its length times its rate).
    pub window_capacity_bytes: u64,
    /// The window's uplink rate, bits per second.
    pub uplink_bps: f64,
}

/// The command sequence to uplink: the fine plan's instructions in time order, without
/// those of behaviors the rover has done (history is not commanded again) and, with a
/// dictionary, without ground-only ones; each encoded by the dictionary and placed in its
/// uplink package.
pub fn commands(out: &RunOutput) -> Vec<CommandRow> {
    out.commands.clone()
}

/// The command rows of a fine plan and their uplink packages ([`crate::uplink::pack`]),
/// none sent before `not_before` (the time of the telemetry report the plan starts from,
/// 0 for a plan from the scenario's start). Without a dictionary: every instruction, raw,
/// and no packages.
pub fn command_plan(
    job: &Job,
    fine: &FinePlan,
    not_before: f64,
) -> (Vec<CommandRow>, Vec<UplinkPackage>) {
    let mut rows = command_rows(job, fine);
    let Some(dict) = job.dictionary.as_ref() else {
        return (rows, Vec::new());
    };
    let (cmds, windows, rules) = uplink_inputs(job, dict, &rows, not_before);
    let packing = crate::uplink::pack(&cmds, &windows, &rules);
    let packages = packaged(job, &mut rows, &windows, &packing);
    (rows, packages)
}

/// A fine plan's commands in time order, numbered, formatted by the dictionary (without
/// packages: [`command_plan`] adds them).
pub fn command_rows(job: &Job, fine: &FinePlan) -> Vec<CommandRow> {
    use crate::commanding::{Commanding, commanding, format_args};
    let dict = job.dictionary.as_ref();
    let mut rows = Vec::new();
    for fb in fine.behaviors.iter().filter(|b| !b.planned.executed) {
        let p = &fb.planned;
        for i in &p.instructions {
            let mut row = CommandRow {
                seq: 0,
                start: iso(job, i.start),
                end: iso(job, i.start + i.duration),
                behavior_id: p.id.clone(),
                behavior: p.behavior.clone(),
                name: i.name.clone(),
                params: i.params.clone(),
                stem: None,
                args: Vec::new(),
                bytes: None,
                package: None,
                window: None,
                at: i.start,
            };
            match commanding(dict, &i.name, i.kind) {
                Commanding::GroundOnly => continue,
                Commanding::Raw | Commanding::Missing => {}
                Commanding::Command(def) => {
                    row.args = format_args(def, &i.params);
                    row.params = row
                        .args
                        .iter()
                        .map(|a| (a.name.clone(), a.value.clone()))
                        .collect();
                    row.stem = Some(def.stem.clone());
                    row.bytes = Some(def.size());
                }
            }
            rows.push(row);
        }
    }
    // Stable: instructions that start together keep the plan's order.
    rows.sort_by(|a, b| a.start.cmp(&b.start));
    for (k, r) in rows.iter_mut().enumerate() {
        r.seq = k + 1;
    }
    rows
}

/// The packages of `packing` as the output lists them, each row told its package and
/// window, each package hashed as `commands.csv` writes its rows.
fn packaged(
    job: &Job,
    rows: &mut [CommandRow],
    windows: &[crate::uplink::UplinkWindow],
    packing: &crate::uplink::Packing,
) -> Vec<UplinkPackage> {
    let mut packages = Vec::with_capacity(packing.packages.len());
    for (k, p) in packing.packages.iter().enumerate() {
        for s in &p.commands {
            if let Some(r) = rows.get_mut(s - 1) {
                r.package = Some(k + 1);
                r.window = Some(p.window);
            }
        }
        let w = windows.get(p.window).copied();
        packages.push(UplinkPackage {
            package: k + 1,
            window: p.window,
            uplink_start: iso(job, p.start),
            uplink_end: iso(job, p.end),
            bytes: p.bytes,
            commands: p.commands.clone(),
            sha256: String::new(),
            window_capacity_bytes: w.as_ref().map_or(0, crate::uplink::capacity_bytes),
            uplink_bps: w.map_or(0.0, |w| w.bps),
        });
    }
    // Hashed once every row knows its package, as commands.csv writes it.
    for pkg in &mut packages {
        let own: Vec<CommandRow> = pkg
            .commands
            .iter()
            .filter_map(|s| rows.get(s - 1).cloned())
            .collect();
        pkg.sha256 = sha256_hex(commands_csv(&own).as_bytes());
    }
    packages
}

/// What the packer is given for a command list: each dictionary command (its size), the
/// job's windows with their rates from `not_before` on ([`crate::uplink::not_before`]),
/// and the dictionary's rules. Rows without a size (a command the dictionary lacks) are
/// not packaged; stage 7 reports them.
pub fn uplink_inputs(
    job: &Job,
    dict: &crate::model::CommandDictionary,
    rows: &[CommandRow],
    not_before: f64,
) -> (
    Vec<crate::uplink::UplinkCommand>,
    Vec<crate::uplink::UplinkWindow>,
    crate::uplink::UplinkRules,
) {
    let cmds = rows
        .iter()
        .filter_map(|r| {
            r.bytes.map(|bytes| crate::uplink::UplinkCommand {
                seq: r.seq,
                time: r.at,
                bytes,
            })
        })
        .collect();
    let windows = crate::uplink::not_before(&job_windows(job), not_before);
    (cmds, windows, uplink_rules(dict))
}

/// The job's communication windows with their uplink rates, in the scenario's order.
pub fn job_windows(job: &Job) -> Vec<crate::uplink::UplinkWindow> {
    job.windows
        .iter()
        .enumerate()
        .map(|(k, &(start, end))| crate::uplink::UplinkWindow {
            start,
            end,
            bps: job.uplink_bps.get(k).copied().unwrap_or(0.0),
        })
        .collect()
}

/// The dictionary's packaging figures.
pub fn uplink_rules(dict: &crate::model::CommandDictionary) -> crate::uplink::UplinkRules {
    crate::uplink::UplinkRules {
        overhead: dict.package_overhead_bytes,
        max_package: dict.max_package_bytes,
        lead_s: dict.lead_s,
    }
}

/// One communication window as the uplink uses it ([`uplink_windows`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UplinkWindowUse {
    /// The window (0-based, the scenario's order).
    pub window: usize,
    /// Its start, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// Its end.
    pub end: String,
    /// Its uplink rate, bits per second (0: no uplink).
    pub uplink_bps: f64,
    /// What it can carry in all, bytes ([`crate::uplink::capacity_bytes`]).
    pub capacity_bytes: u64,
    /// The bytes of the packages sent in it (with their overhead).
    pub used_bytes: u64,
}

/// Every window of `job` with its capacity from `not_before` on (as [`command_plan`]) and
/// the bytes `packages` use of it.
pub fn uplink_windows(
    job: &Job,
    packages: &[UplinkPackage],
    not_before: f64,
) -> Vec<UplinkWindowUse> {
    job_windows(job)
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let usable = crate::uplink::UplinkWindow {
                start: w.start.max(not_before),
                ..*w
            };
            UplinkWindowUse {
                window: k,
                start: iso(job, w.start),
                end: iso(job, w.end),
                uplink_bps: w.bps,
                capacity_bytes: crate::uplink::capacity_bytes(&usable),
                used_bytes: packages
                    .iter()
                    .filter(|p| p.window == k)
                    .map(|p| p.bytes)
                    .sum(),
            }
        })
        .collect()
}

/// The uplink manifest, `package,window,uplink_start,uplink_end,bytes,commands,sha256`
/// (commands as `seq` joined by spaces): what the whole day's uplink hash covers.
pub fn uplink_csv(packages: &[UplinkPackage]) -> String {
    let mut out = String::from("package,window,uplink_start,uplink_end,bytes,commands,sha256\n");
    for p in packages {
        let seqs: Vec<String> = p.commands.iter().map(ToString::to_string).collect();
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            p.package,
            p.window,
            p.uplink_start,
            p.uplink_end,
            p.bytes,
            seqs.join(" "),
            p.sha256
        );
    }
    out
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The command sequence as CSV: exactly the bytes `GET /api/v1/sessions/{id}/commands.csv`
/// serves and a sign-off hashes. Without a dictionary, `seq,start,end,behavior_id,name,params`
/// (params as JSON, raw), as before; with one, `seq,start,end,behavior_id,name,params,stem,
/// bytes,package,window` with `params` the encoded arguments in the dictionary's order, so
/// the signed bytes cover every command's encoding and the package and window it is sent in.
pub fn commands_csv(rows: &[CommandRow]) -> String {
    let extended = rows.iter().any(|r| r.stem.is_some() || r.package.is_some());
    let mut out = String::from("seq,start,end,behavior_id,name,params");
    out.push_str(if extended {
        ",stem,bytes,package,window\n"
    } else {
        "\n"
    });
    for c in rows {
        let params = if c.stem.is_some() {
            crate::commanding::args_json(&c.args)
        } else {
            serde_json::to_string(&c.params).unwrap_or_default()
        };
        let _ = write!(
            out,
            "{},{},{},{},{},{}",
            c.seq,
            csv_field(&c.start),
            csv_field(&c.end),
            csv_field(&c.behavior_id),
            csv_field(&c.name),
            csv_field(&params),
        );
        if extended {
            let opt = |x: Option<u64>| x.map(|v| v.to_string()).unwrap_or_default();
            let _ = write!(
                out,
                ",{},{},{},{}",
                csv_field(c.stem.as_deref().unwrap_or("")),
                opt(c.bytes),
                opt(c.package.map(|p| p as u64)),
                opt(c.window.map(|w| w as u64)),
            );
        }
        out.push('\n');
    }
    out
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    let digest = sha2::Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in digest.iter() {
        let _ = write!(s, "{b:02x}");
    }
    s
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
    if let Some(n) = &out.report_note {
        let _ = writeln!(s, "note: {n}");
    }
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
        let _ = writeln!(s, "failed (a fault of hpom itself, not of the plan): {f}");
    }
    if let Some(r) = &out.reconciliation {
        let beyond = r.findings.iter().filter(|f| f.beyond_tolerance).count();
        let _ = writeln!(
            s,
            "telemetry at {} (done: {}) against iteration {}: {} finding{}, {beyond} beyond tolerance; {}",
            r.at,
            if r.completed.is_empty() {
                "nothing".to_string()
            } else {
                r.completed.join(", ")
            },
            r.iteration,
            r.findings.len(),
            if r.findings.len() == 1 { "" } else { "s" },
            match r.new_iteration {
                Some(n) => format!("planned again from the report (iteration {n} on)"),
                None => "the plan stands".to_string(),
            }
        );
        for f in &r.findings {
            let _ = writeln!(
                s,
                "  - {} {}: {} (delta {:.3}, tolerance {})",
                f.item, f.field, f.message, f.delta, f.tolerance
            );
        }
    }
    render_uplink(&mut s, out);
    if let Some(h) = &out.commands_sha256 {
        let _ = writeln!(s, "commands sha256: {h}");
    }
    s
}

/// The uplink packages by window: each one's bytes, when it is sent, its commands.
fn render_uplink(s: &mut String, out: &RunOutput) {
    if out.outcome != Stage::Accepted || out.uplink.is_empty() {
        return;
    }
    let _ = writeln!(s, "uplink: {} package(s)", out.uplink.len());
    let mut window = None;
    for p in &out.uplink {
        if window != Some(p.window) {
            window = Some(p.window);
            let used: u64 = out
                .uplink
                .iter()
                .filter(|q| q.window == p.window)
                .map(|q| q.bytes)
                .sum();
            let _ = writeln!(
                s,
                "  window {}: {used} B of {} B ({} bit/s)",
                p.window, p.window_capacity_bytes, p.uplink_bps
            );
        }
        let (first, last) = (
            p.commands.first().copied().unwrap_or(0),
            p.commands.last().copied().unwrap_or(0),
        );
        let _ = writeln!(
            s,
            "    package {}: {} B, sent {} to {}, commands {first}-{last}, sha256 {}",
            p.package, p.bytes, p.uplink_start, p.uplink_end, p.sha256
        );
    }
    if let Some(h) = &out.uplink_sha256 {
        let _ = writeln!(s, "uplink sha256: {h}");
    }
}
