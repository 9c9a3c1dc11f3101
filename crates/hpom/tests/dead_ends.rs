//! The loop never dead-ends: what the model refuses (a procedure that cannot compute, a
//! precondition a reported position breaks, a pin that blocks) ends the round waiting for
//! revision with a finding that names a behavior or an operation, never `failed`; a
//! revision then works as usual. And a property over the lunar day: the CE-4 traverse
//! shifted from before sunrise to after sunset, with random charges and daily work.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use common::{dir, library_json, rule_breaks, run_json, validates_every_iteration};
use hpom::explain::FindingKind;
use hpom::session::Event;
use hpom::solve::ExpansionBudget;
use hpom::{Registry, RunOutput, Session, Stage};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use serde_json::{Value as Json, json};
use std::collections::BTreeMap;

fn scenario(name: &str) -> Json {
    serde_json::from_str(&std::fs::read_to_string(dir().join(name)).unwrap()).unwrap()
}

fn load(sc: &Json) -> (hpom::Compiled, hpom::Scenario) {
    let lib_text = std::fs::read_to_string(dir().join("library.json")).unwrap();
    match hpom::load(&lib_text, &sc.to_string(), &Registry::builtin()) {
        Ok(x) => x,
        Err(e) => panic!("{e}"),
    }
}

/// Whether a session waiting for revision says why, naming a behavior or an operation.
fn names_a_behavior_or_operation(out: &RunOutput) -> bool {
    let reasons = out.infeasibility.iter().flat_map(|i| &i.reasons);
    reasons
        .clone()
        .any(|r| !r.behaviors.is_empty() || r.message.contains("operation"))
        || out.report.iter().any(|i| !i.behavior_id.is_empty())
}

#[test]
fn a_move_to_an_unreachable_waypoint_waits_for_revision_with_the_refusal() {
    let (out, session) = run_json(&scenario("unreachable-waypoint.json"));
    assert_eq!(session.stage, Stage::AwaitingRevision, "{:?}", out.failure);
    let inf = out.infeasibility.unwrap();
    let r = &inf.reasons[0];
    assert_eq!(r.kind, FindingKind::Refused);
    let at = r.refusal.as_ref().unwrap();
    assert_eq!(
        (at.behavior_id.as_str(), at.procedure.as_deref(), at.stage),
        ("b11", Some("path_planner"), 4)
    );
    assert!(
        at.at.as_deref().unwrap().starts_with("2019-12-24T23:"),
        "{at:?}"
    );
    assert!(
        r.suggestion.contains("operation 11 'move_to'"),
        "{}",
        r.suggestion
    );
}

#[test]
fn a_telemetry_round_off_the_waypoints_waits_for_revision_and_a_move_there_is_accepted() {
    let sc = scenario("scenario.json");
    let (lib, scn) = load(&sc);
    let registry = Registry::builtin();
    let accepted = hpom::run_with_budget(&lib, &scn, &registry).unwrap();
    assert_eq!(accepted.stage, Stage::Accepted);
    let report: hpom::execution::Telemetry = serde_json::from_str(
        &std::fs::read_to_string(dir().join("../../telemetry/ce4-b03-off-waypoint.json")).unwrap(),
    )
    .unwrap();
    let mut budget = ExpansionBudget::new(scn.settings.planner_expansions);
    let waiting =
        hpom::run::apply_telemetry(&lib, &scn, &registry, &accepted, &report, &mut budget).unwrap();
    assert_eq!(
        waiting.stage,
        Stage::AwaitingRevision,
        "{:?}",
        waiting.failure
    );
    let inf = waiting.infeasibility.as_ref().unwrap();
    let r = &inf.reasons[0];
    assert_eq!(r.kind, FindingKind::Refused);
    assert_eq!(r.behaviors, vec!["b04".to_string()]);
    assert!(
        r.message.contains("needs the rover at 'S2'")
            && r.suggestion
                .starts_with("put the rover at 'S2' first (a move there before it)"),
        "{}",
        r.suggestion
    );
    // The revision: a move to S2 before the perception there; the done behaviors stay first.
    let (back, _) = hpom::transition(
        &lib,
        &waiting,
        Event::Revise {
            to: Stage::OperationPlanning,
        },
    )
    .unwrap();
    let mut ops: Vec<hpom::scenario::PlannedOperation> =
        serde_json::from_value(sc["operations"].clone()).unwrap();
    ops.insert(
        3,
        serde_json::from_value(json!({"operation": "move_to", "params": {"to": "S2"}})).unwrap(),
    );
    let done = hpom::run::continue_with(
        &lib,
        &scn,
        &registry,
        &back,
        Event::SetOperations { operations: ops },
        &mut budget,
    )
    .unwrap();
    assert_eq!(done.stage, Stage::Accepted, "{:?}", done.infeasibility);
    let fine = done.round.fine().unwrap();
    let first: Vec<(&str, bool)> = fine
        .behaviors
        .iter()
        .take(4)
        .map(|b| (b.planned.behavior.as_str(), b.planned.executed))
        .collect();
    assert_eq!(
        first,
        [
            ("enter_ttc", true),
            ("perceive", true),
            ("blind_move", true),
            ("blind_move", false)
        ]
    );
}

/// A traverse of `shares[w]` quick perception-and-move pairs in window `w`, windows in the
/// CE-4 rhythm (14 h 26 min of link every 25 h 10 min) from `start` (seconds from the CE-4
/// day's first window), the real Sun, `energy` percent at the start.
fn lunar_day(start: f64, energy: f64, shares: &[usize], standard: &[bool]) -> Json {
    let origin = hpom::time::Utc(1_577_140_310.0 + start);
    let (period, length) = (25.0 * 3600.0 + 600.0, 14.0 * 3600.0 + 25.0 * 60.0 + 54.0);
    let pairs: usize = shares.iter().sum();
    let waypoints: Vec<Json> = (0..=pairs)
        .map(|k| json!({"name": format!("W{k}"), "x": -6.0 * k as f64, "y": 0.0}))
        .collect();
    let edges: Vec<Json> = (1..=pairs)
        .map(|k| json!({"from": format!("W{}", k - 1), "to": format!("W{k}")}))
        .collect();
    let (mut ops, mut windows, mut k) = (Vec::new(), Vec::new(), 0);
    for (w, &share) in shares.iter().enumerate() {
        ops.push(json!({"operation": "ttc_entry", "params": {"window": w}}));
        for _ in 0..share {
            let option = if standard[k % standard.len()] {
                "standard"
            } else {
                "quick"
            };
            ops.push(json!({"operation": "perception_at", "option": option,
                "params": {"site": format!("W{k}")}}));
            ops.push(json!({"operation": "move_to", "params": {"to": format!("W{}", k + 1)}}));
            k += 1;
        }
        ops.push(json!({"operation": "ttc_exit", "params": {"window": w}}));
        let a = origin.plus(w as f64 * period);
        windows.push(json!({"start": a.to_iso(), "end": a.plus(length).to_iso()}));
    }
    json!({
        "format": "hpom-scenario", "version": 1,
        "name": "lunar-day", "library": "library.json",
        "start": origin.to_iso(),
        "site": {"longitude_deg": 177.59, "latitude_deg": -45.46},
        "rover": {"position": "W0", "heading_deg": 270, "energy": energy, "work_mode": "idle"},
        "forecasts": {"communication": windows},
        "map": {"waypoints": waypoints, "edges": edges},
        "operations": ops,
        "settings": {"max_iterations": 5, "planner_expansions": 200_000}
    })
}

/// What a finished run was, for the distribution.
fn outcome_label(out: &RunOutput, session: &Session) -> String {
    let unpinned = session
        .history
        .iter()
        .any(|r| r.fine.as_ref().is_some_and(|f| f.unpinned))
        || out
            .infeasibility
            .as_ref()
            .is_some_and(|i| i.summary.contains("pins released"));
    let label = outcome_stage_label(out, session);
    if unpinned {
        format!("{label} (a pin blocked)")
    } else {
        label
    }
}

fn outcome_stage_label(out: &RunOutput, session: &Session) -> String {
    match session.stage {
        Stage::Accepted => "accepted".into(),
        Stage::AwaitingRevision => {
            let kinds: Vec<String> = out
                .infeasibility
                .iter()
                .flat_map(|i| &i.reasons)
                .map(|r| format!("{:?}/{:?}", r.kind, r.constraint).to_lowercase())
                .collect();
            match kinds.first() {
                Some(k) => format!("awaiting_revision: {k}"),
                None => "awaiting_revision: report".into(),
            }
        }
        other => format!("{other:?}"),
    }
}

/// 300 days over the lunar day: every run ends accepted (its plan passes the independent
/// check of windows, brackets, order, floor, thresholds and idle intervals, and every
/// iteration's PDDL plan validates) or waiting for revision with a finding that names a
/// behavior or an operation; never failed, never a panic.
#[test]
fn every_day_of_the_lunar_day_ends_accepted_or_with_a_reason() {
    let library = library_json();
    let cases = std::env::var("HPOM_LUNAR_DAY_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    );
    let strategy = (
        -7.0 * 86_400.0..12.0 * 86_400.0f64,
        35.0..100.0f64,
        proptest::collection::vec(1usize..=3, 1..=4),
        proptest::collection::vec(any::<bool>(), 1..=3),
    );
    let tally = std::cell::RefCell::new(BTreeMap::<String, usize>::new());
    let result = runner.run(&strategy, |(start, energy, shares, standard)| {
        let sc = lunar_day(
            start.round(),
            (energy * 10.0).round() / 10.0,
            &shares,
            &standard,
        );
        let (out, session) = run_json(&sc);
        *tally
            .borrow_mut()
            .entry(outcome_label(&out, &session))
            .or_default() += 1;
        match session.stage {
            Stage::Accepted => {
                let breaks = rule_breaks(&library, &sc, &out);
                prop_assert!(
                    breaks.is_empty(),
                    "{breaks:?}\n{}",
                    hpom::render_table(&out)
                );
                validates_every_iteration(&session);
            }
            Stage::AwaitingRevision => prop_assert!(
                names_a_behavior_or_operation(&out),
                "no finding names a behavior or an operation: {:?}",
                out.infeasibility
            ),
            other => prop_assert!(false, "{other:?}: {:?}", out.failure),
        }
        Ok(())
    });
    eprintln!("lunar day, {cases} cases: {:#?}", tally.borrow());
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// What `hpom run` gives the stage functions, for driving a session stage by stage.
fn stage_context<'a>(
    lib: &'a hpom::Compiled,
    scn: &hpom::Scenario,
    job: &'a hpom::procedure::Job,
    registry: &'a Registry,
) -> hpom::StageContext<'a> {
    let mut solve_options = planner::SolveOptions::default();
    solve_options.search.first_only = true;
    hpom::StageContext {
        ctx: hpom::expand::Ctx { lib, job, registry },
        initial: hpom::expand::initial_state(job, scn),
        name: scn.name.clone(),
        solve_options,
        solver: None,
    }
}

/// `session` put back at stage 6 with `files` to solve (and `coarse` to plan, if given).
fn solving(
    session: &Session,
    coarse: Option<hpom::expand::CoarsePlan>,
    files: hpom::construct::ProblemFiles,
) -> Session {
    let mut s = session.clone();
    s.stage = Stage::Solving;
    s.running = true;
    let r = &s.round;
    s.round = hpom::Round::Problem {
        behaviors: std::sync::Arc::new(r.behaviors().unwrap().clone()),
        iterand: r.iterand().unwrap().clone(),
        coarse: coarse.map_or_else(|| r.coarse().unwrap().clone(), std::sync::Arc::new),
        problem: std::sync::Arc::new(files),
    };
    s
}

/// A pin that blocks: the settled prefix pinned where the problem cannot hold it (the TT&C
/// entry of window 0 pinned after the window closed) is solved again with the pins
/// released, and the fine plan and stage 7's report say so.
#[test]
fn a_blocking_pin_is_released_once_and_the_report_says_so() {
    let sc = scenario("scenario.json");
    let (lib, scn) = load(&sc);
    let registry = Registry::builtin();
    let accepted = hpom::run_with_budget(&lib, &scn, &registry).unwrap();
    let job = hpom::expand::job_of(&lib.library, &scn);
    let stage_context = stage_context(&lib, &scn, &job, &registry);
    let mut coarse = (**accepted.round.coarse().unwrap()).clone();
    coarse.behaviors[0].pinned = Some(job.windows[0].1 + 600.0);
    let files = hpom::construct::problem_construction(
        &stage_context.ctx,
        &coarse,
        &stage_context.initial,
        "blocking-pin",
    )
    .unwrap();
    let solving = solving(&accepted, Some(coarse), files);
    let mut budget = ExpansionBudget::new(scn.settings.planner_expansions);
    let event = hpom::run_stage(&stage_context, &solving, &mut budget);
    let (analysing, _) = hpom::transition(&lib, &solving, event).unwrap();
    assert_eq!(analysing.stage, Stage::ConsistencyAnalysis);
    let fine = analysing.round.fine().unwrap();
    assert!(fine.unpinned);
    assert!(
        analysing.round.coarse().unwrap().behaviors[0]
            .pinned
            .is_none(),
        "the released coarse plan is the one planned"
    );
    let event = hpom::run_stage(&stage_context, &analysing, &mut budget);
    let (after, _) = hpom::transition(&lib, &analysing, event).unwrap();
    let note = after
        .history
        .last()
        .unwrap()
        .report
        .as_ref()
        .unwrap()
        .note
        .clone();
    assert_eq!(note.as_deref(), Some(hpom::consistency::UNPINNED_NOTE));
}

/// Charges sized to what the day needs (the CE-4 library's `sized`): after the report of
/// 50 % at the end of b04 (the plan predicted 74.8 %), the round from the report is accepted
/// with charges to levels under 100 %, and every later check reads the chosen target.
#[test]
fn the_low_telemetry_round_is_accepted_with_sized_charges() {
    let (lib, scn) = load(&scenario("scenario.json"));
    let registry = Registry::builtin();
    let accepted = hpom::run_with_budget(&lib, &scn, &registry).unwrap();
    let report: hpom::execution::Telemetry = serde_json::from_str(
        &std::fs::read_to_string(dir().join("../../telemetry/ce4-b04-low.json")).unwrap(),
    )
    .unwrap();
    let mut budget = ExpansionBudget::new(scn.settings.planner_expansions);
    let after =
        hpom::run::apply_telemetry(&lib, &scn, &registry, &accepted, &report, &mut budget).unwrap();
    assert_eq!(after.stage, Stage::Accepted, "{:?}", after.infeasibility);
    let fine = after.round.fine().unwrap();
    let targets: Vec<f64> = fine
        .behaviors
        .iter()
        .filter(|b| b.planned.behavior == "charge" && !b.planned.executed)
        .map(|b| b.instance.params["target"].as_f64().unwrap())
        .collect();
    assert!(!targets.is_empty());
    assert!(targets.iter().any(|t| *t < 100.0), "{targets:?}");
    for b in fine
        .behaviors
        .iter()
        .filter(|b| b.planned.behavior == "charge")
    {
        let t = b.instance.params["target"].as_f64().unwrap();
        let commanded = b
            .planned
            .instructions
            .iter()
            .find(|i| i.name == "charge_to_target")
            .unwrap();
        assert_eq!(commanded.params["target"].as_f64(), Some(t));
        assert!(
            (b.planned.energy_end - t).abs() < 1e-6,
            "{} ends at {}",
            b.planned.id,
            b.planned.energy_end
        );
    }
}

#[test]
fn sized_levels_are_the_needs_plus_the_margin_and_the_default() {
    let sizing: hpom::model::Sizing =
        serde_json::from_value(json!({"param": "target", "margin": 5, "levels": 3})).unwrap();
    let levels = hpom::expand::sized_levels(&[80.0, 44.2, 80.0, 0.0, 97.0], &sizing, 100.0, 30.0);
    // 85 and 50 (44.2 + 5, rounded up) remain under 100; 102 is over, 5 under the floor;
    // three levels with the default keep the highest two.
    assert_eq!(levels, [50.0, 85.0, 100.0]);
    let one: hpom::model::Sizing =
        serde_json::from_value(json!({"param": "target", "levels": 1})).unwrap();
    assert_eq!(
        hpom::expand::sized_levels(&[80.0], &one, 100.0, 30.0),
        [100.0]
    );
}

#[test]
fn only_an_insertable_behavior_with_a_numeric_parameter_is_sized() {
    let mut lib: Json = library_json();
    let behaviors = lib["behaviors"].as_array_mut().unwrap();
    let k = behaviors
        .iter()
        .position(|b| b["name"] == "perceive")
        .unwrap();
    behaviors[k]["sized"] = json!({"param": "site"});
    let Err(err) = hpom::load(
        &lib.to_string(),
        &scenario("scenario.json").to_string(),
        &Registry::builtin(),
    ) else {
        panic!("a sized perception is refused");
    };
    assert!(
        err.to_string()
            .contains(&format!("/behaviors/{k}/sized/param")),
        "{err}"
    );
}

/// A fault of hpom itself (here, PDDL its parser refuses) fails the session, and says whose
/// fault it is.
#[test]
fn only_a_fault_of_hpom_fails_a_session_and_it_says_so() {
    let (lib, scn) = load(&scenario("scenario.json"));
    let registry = Registry::builtin();
    let accepted = hpom::run_with_budget(&lib, &scn, &registry).unwrap();
    let job = hpom::expand::job_of(&lib.library, &scn);
    let stage_context = stage_context(&lib, &scn, &job, &registry);
    let mut files = (**accepted.round.problem().unwrap()).clone();
    files.standard_domain = "(define (domain".into();
    let solving = solving(&accepted, None, files);
    let mut budget = ExpansionBudget::new(1000);
    let event = hpom::run_stage(&stage_context, &solving, &mut budget);
    let (failed, _) = hpom::transition(&lib, &solving, event).unwrap();
    assert_eq!(failed.stage, Stage::Failed);
    let out = hpom::output(&job, &failed);
    assert_eq!(out.failure_kind, Some(hpom::expand::FaultKind::System));
    assert!(
        hpom::render_table(&out).contains("failed (a fault of hpom itself, not of the plan)"),
        "{}",
        hpom::render_table(&out)
    );
}

/// The blocking-pin scenario: an iteration's pinned prefix leaves it without a plan, the
/// pins are released, and the accepted plan's report says so.
#[test]
fn the_blocking_pin_scenario_is_accepted_with_the_pins_released() {
    let (out, session) = run_json(&scenario("blocking-pin.json"));
    assert_eq!(session.stage, Stage::Accepted, "{:?}", out.infeasibility);
    assert_eq!(
        out.report_note.as_deref(),
        Some(hpom::consistency::UNPINNED_NOTE)
    );
    assert!(session.round.fine().unwrap().unpinned);
}
