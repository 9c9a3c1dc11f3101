//! Every option compared (`hpom compare`): for each operation of a scenario whose operation
//! type has more than one option, the whole loop (stages 1–7 with iterations, as
//! [`crate::run()`] runs it) once per option, the other operations as the scenario has them.
//!
//! Pure like the rest of the crate: [`cases`] lists the scenarios to run, [`run_case`] runs
//! one with the caller's planner observer (so the caller may run cases on threads, each with
//! its own budget or deadline), [`row`] reads a finished session into a [`Row`], and
//! [`mark_best`] marks the best accepted row of each operation. The case of an operation's
//! own option is the scenario itself, unchanged, so its row is exactly what `hpom run` gives.

use crate::check::Compiled;
use crate::expand::{StageError, operation_planning};
use crate::procedure::Registry;
use crate::run::{RunError, run};
use crate::scenario::Scenario;
use crate::session::{Session, Stage};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One run to make: the scenario with one operation's option replaced.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// The operation's index in the scenario, 0-based.
    pub operation: usize,
    /// The operation type.
    pub name: String,
    /// The option tried.
    pub option: String,
    /// Whether it is the operation's current choice (its option, or the default).
    pub current: bool,
    /// The scenario to run: the original itself for the current choice.
    pub scenario: Scenario,
}

/// The result of one (operation, option).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The operation's index in the scenario, 1-based.
    pub operation: usize,
    /// The operation type.
    pub name: String,
    /// The option.
    pub option: String,
    /// Whether it is the operation's current choice.
    pub current: bool,
    /// Whether it is the operation's best accepted row by makespan (ties: the first).
    pub best: bool,
    /// `accepted`, `awaiting_revision` or `failed`.
    pub outcome: Stage,
    /// The last behavior's end minus the scenario's start, seconds (null without a plan).
    pub makespan_s: Option<f64>,
    /// The lowest charge of the plan, percent: the least over behaviors of the charge at
    /// its start minus its largest drop.
    pub min_energy: Option<f64>,
    /// The charge at the end of the last behavior, percent.
    pub final_energy: Option<f64>,
    /// Time the plan uses the link: the durations of the behaviors that need it (a
    /// communication constraint, or bound to a window), seconds.
    pub link_s: Option<f64>,
    /// Iterations of stages 5–7 run.
    pub iterations: u32,
    /// Why it is not accepted, in operator terms (null when accepted).
    pub explanation: Option<String>,
}

/// A comparison as `hpom compare --format json` prints it and the service stores it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// One per (operation, option), in scenario order.
    pub rows: Vec<Row>,
}

/// The runs of a comparison, in scenario order, options in the library's order. Only
/// operations whose type has more than one option are compared. Fails when stage 1 refuses
/// the scenario itself.
pub fn cases(lib: &Compiled, scenario: &Scenario) -> Result<Vec<Case>, StageError> {
    let plan = operation_planning(lib, scenario)?;
    let mut out = Vec::new();
    for (i, op) in plan.operations.iter().enumerate() {
        let Some(def) = lib.library.operation(&op.operation) else {
            continue;
        };
        if def.options.len() < 2 {
            continue;
        }
        for option in &def.options {
            let current = option.name == op.option;
            let scenario = if current {
                scenario.clone()
            } else {
                let mut sc = scenario.clone();
                if let Some(po) = sc.operations.get_mut(i) {
                    po.option = Some(option.name.clone());
                }
                sc
            };
            out.push(Case {
                operation: i,
                name: op.operation.clone(),
                option: option.name.clone(),
                current,
                scenario,
            });
        }
    }
    Ok(out)
}

/// Runs one case to its end as [`crate::run()`] does, with `observer` stopping the planner,
/// and reads the result into its row ([`mark_best`] sets `best` later).
pub fn run_case(
    lib: &Compiled,
    case: &Case,
    registry: &Registry,
    observer: &mut dyn planner::Observer,
) -> Row {
    match run(lib, &case.scenario, registry, observer) {
        Ok(session) => row(case, &session),
        Err(e) => failed_row(case, &e),
    }
}

/// The row of a case whose session could not even start.
pub fn failed_row(case: &Case, error: &RunError) -> Row {
    Row {
        operation: case.operation + 1,
        name: case.name.clone(),
        option: case.option.clone(),
        current: case.current,
        best: false,
        outcome: Stage::Failed,
        makespan_s: None,
        min_energy: None,
        final_energy: None,
        link_s: None,
        iterations: 0,
        explanation: Some(format!("stage 1 refuses this option: {error}")),
    }
}

/// The row of a case from its finished session.
pub fn row(case: &Case, session: &Session) -> Row {
    let fine = session.round.fine().filter(|f| !f.behaviors.is_empty());
    let planned = || {
        fine.into_iter()
            .flat_map(|f| f.behaviors.iter().map(|b| &b.planned))
    };
    let last = fine.and_then(|f| f.behaviors.last()).map(|b| &b.planned);
    let min_energy = planned()
        .map(|p| p.energy_start - p.max_drop)
        .min_by(f64::total_cmp);
    let link_s = fine.map(|_| {
        planned()
            .filter(|p| p.comm_window || p.window.is_some())
            .map(|p| p.duration)
            .sum::<f64>()
    });
    Row {
        operation: case.operation + 1,
        name: case.name.clone(),
        option: case.option.clone(),
        current: case.current,
        best: false,
        outcome: session.stage,
        makespan_s: last.map(|p| round3(p.end())),
        min_energy: min_energy.map(round3),
        final_energy: last.map(|p| round3(p.energy_end)),
        link_s: link_s.map(round3),
        iterations: session.iteration,
        explanation: (session.stage != Stage::Accepted).then(|| explanation(session)),
    }
}

/// Why a session is not accepted: its infeasibility (summary, each reason and suggestion),
/// else its consistency report's errors and warnings, else its failure.
pub fn explanation(session: &Session) -> String {
    let mut s = String::new();
    if let Some(inf) = &session.infeasibility {
        s.push_str(&inf.summary);
        for r in &inf.reasons {
            let _ = write!(s, "; {} (suggestion: {})", r.message, r.suggestion);
        }
        return s;
    }
    if let Some(f) = &session.failure {
        return format!("a stage failed: {f}");
    }
    if let Some(report) = session.round.report() {
        use crate::report::Severity;
        for item in report
            .items
            .iter()
            .filter(|i| matches!(i.severity, Severity::Error | Severity::Warning))
        {
            if !s.is_empty() {
                s.push_str("; ");
            }
            let _ = write!(s, "{}", item.message);
            if !item.suggestion.is_empty() {
                let _ = write!(s, " (suggestion: {})", item.suggestion);
            }
        }
        if s.is_empty() {
            s.push_str("the fine plan is not consistent with the coarse plan");
        }
        return s;
    }
    format!("the session stopped at {:?}", session.stage)
}

/// Marks, per operation, the accepted row with the least makespan (the first of equals).
pub fn mark_best(rows: &mut [Row]) {
    for r in rows.iter_mut() {
        r.best = false;
    }
    let mut ops: Vec<usize> = rows.iter().map(|r| r.operation).collect();
    ops.dedup();
    for op in ops {
        let best = rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.operation == op && r.outcome == Stage::Accepted)
            .filter_map(|(i, r)| r.makespan_s.map(|m| (i, m)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        if let Some((i, _)) = best {
            rows[i].best = true;
        }
    }
}

/// Every row of a comparison, run one after another with the scenario's expansion budget
/// per solve (what [`crate::run_with_budget`] does); runs the current choice once for all
/// operations. Deterministic.
pub fn rows_with_budget(
    lib: &Compiled,
    scenario: &Scenario,
    registry: &Registry,
) -> Result<Vec<Row>, StageError> {
    let cases = cases(lib, scenario)?;
    let mut current: Option<Row> = None;
    let mut rows = Vec::with_capacity(cases.len());
    for case in &cases {
        let mut budget =
            crate::solve::ExpansionBudget::new(case.scenario.settings.planner_expansions);
        let r = match (&current, case.current) {
            (Some(c), true) => reuse(c, case),
            _ => run_case(lib, case, registry, &mut budget),
        };
        if case.current && current.is_none() {
            current = Some(r.clone());
        }
        rows.push(r);
    }
    mark_best(&mut rows);
    Ok(rows)
}

/// The row of the current choice computed for another operation, relabelled for `case`
/// (every current choice runs the same scenario).
pub fn reuse(row: &Row, case: &Case) -> Row {
    Row {
        operation: case.operation + 1,
        name: case.name.clone(),
        option: case.option.clone(),
        current: true,
        best: false,
        ..row.clone()
    }
}

/// The comparison as a table: one line per row, `*` on each operation's current choice and
/// `best` on its best accepted row by makespan.
pub fn render_table(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| op | name | option | | outcome | makespan | min energy | final energy | link | iterations | explanation |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    let num = |v: Option<f64>, unit: &str| v.map_or("-".into(), |x| format!("{x:.1}{unit}"));
    for r in rows {
        let mark = match (r.current, r.best) {
            (true, true) => "* best",
            (true, false) => "*",
            (false, true) => "best",
            _ => "",
        };
        let outcome = serde_json::to_value(r.outcome)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.operation,
            r.name,
            r.option,
            mark,
            outcome,
            r.makespan_s.map_or("-".into(), hms),
            num(r.min_energy, " %"),
            num(r.final_energy, " %"),
            r.link_s.map_or("-".into(), hms),
            r.iterations,
            r.explanation.as_deref().unwrap_or("")
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "*: the scenario's choice; best: the accepted option with the least makespan"
    );
    s
}

fn hms(t: f64) -> String {
    let t = t.max(0.0).round() as u64;
    format!("{}h{:02}m{:02}s", t / 3600, t / 60 % 60, t % 60)
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    const DIR: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/scenarios/ce4-yutu2"
    );

    fn load(name: &str) -> (Compiled, Scenario, Registry) {
        let lib = std::fs::read_to_string(format!("{DIR}/library.json")).unwrap();
        let sc = std::fs::read_to_string(format!("{DIR}/{name}")).unwrap();
        let registry = Registry::builtin();
        let (c, s) = crate::load(&lib, &sc, &registry).unwrap();
        (c, s, registry)
    }

    #[test]
    fn short_window_refuses_full_panorama_and_accepts_quick() {
        let (lib, sc, reg) = load("short-window.json");
        let rows = rows_with_budget(&lib, &sc, &reg).unwrap();
        let get = |o: &str| {
            rows.iter()
                .find(|r| r.operation == 2 && r.option == o)
                .unwrap()
        };
        let full = get("full_panorama");
        assert!(full.current);
        assert_ne!(full.outcome, Stage::Accepted);
        assert!(full.explanation.as_deref().is_some_and(|e| !e.is_empty()));
        let quick = get("quick");
        assert_eq!(quick.outcome, Stage::Accepted);
        assert!(quick.explanation.is_none());
        assert!(quick.makespan_s.is_some_and(|m| m > 0.0));
        assert_eq!(
            rows.iter().filter(|r| r.operation == 2 && r.best).count(),
            1
        );
    }

    #[test]
    fn current_rows_equal_hpom_run_on_ce4() {
        let (lib, sc, reg) = load("scenario.json");
        let rows = rows_with_budget(&lib, &sc, &reg).unwrap();
        // 4 perception operations × 4 options, 1 exploration × 2.
        assert_eq!(rows.len(), 18);
        let session = crate::run_with_budget(&lib, &sc, &reg).unwrap();
        let job = crate::expand::job_of(&lib.library, &sc);
        let out = crate::output(&job, &session);
        let fine = session.round.fine().unwrap();
        let last = &fine.behaviors.last().unwrap().planned;
        for r in rows.iter().filter(|r| r.current) {
            assert_eq!(r.outcome, out.outcome);
            assert_eq!(r.outcome, Stage::Accepted);
            assert_eq!(r.iterations, out.iterations);
            assert!((r.makespan_s.unwrap() - last.end()).abs() < 1e-3, "{r:?}");
            assert_eq!(r.final_energy, out.behaviors.last().map(|b| b.energy_end));
        }
        // Each compared operation has its current choice marked once.
        for op in [2, 4, 6, 8, 11] {
            assert_eq!(
                rows.iter()
                    .filter(|r| r.operation == op && r.current)
                    .count(),
                1
            );
        }
    }
}
