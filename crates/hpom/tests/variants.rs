//! Every CE-4 scenario of `tests/scenarios/ce4-yutu2/` gives the outcome `expected.json`
//! names, every accepted plan keeps the TT&C bracket rule (checked by [`rule_breaks`], which
//! shares no code with the planner's encoding or with stage 7), and each iteration's
//! standard PDDL plan validates; and a property test over random window shifts and start
//! energies.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use common::{dir, library_json, rule_breaks, run_json, secs, validates_every_iteration};
use hpom::{Registry, Stage};
use proptest::prelude::*;
use serde_json::Value as Json;

#[test]
fn every_scenario_gives_its_expected_outcome() {
    let expected: Json =
        serde_json::from_str(&std::fs::read_to_string(dir().join("expected.json")).unwrap())
            .unwrap();
    let library = library_json();
    let cases = expected["scenarios"].as_object().unwrap();
    // Every scenario of the folder has an expectation.
    for entry in std::fs::read_dir(dir()).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".json") && name != "library.json" && name != "expected.json" {
            assert!(cases.contains_key(&name), "{name} has no expected outcome");
        }
    }
    for (file, want) in cases {
        let sc: Json =
            serde_json::from_str(&std::fs::read_to_string(dir().join(file)).unwrap()).unwrap();
        let (out, session) = run_json(&sc);
        let outcome = serde_json::to_value(session.stage).unwrap();
        assert_eq!(
            outcome,
            want["outcome"],
            "{file}: {}",
            hpom::render_table(&out)
        );
        if session.stage == Stage::Accepted {
            assert!(out.consistent, "{file}");
            let breaks = rule_breaks(&library, &sc, &out);
            assert!(breaks.is_empty(), "{file}: {breaks:?}");
            validates_every_iteration(&session);
            let range = |k: &str| {
                let r = want[k].as_array().unwrap();
                r[0].as_u64().unwrap()..=r[1].as_u64().unwrap()
            };
            assert!(
                range("iterations").contains(&u64::from(out.iterations)),
                "{file}: {} iterations",
                out.iterations
            );
            let charges = out.behaviors.iter().filter(|b| b.inserted).count() as u64;
            assert!(
                range("charges").contains(&charges),
                "{file}: {charges} charges"
            );
        } else {
            let text = serde_json::to_string(&out.infeasibility).unwrap();
            for phrase in want["explanation"].as_array().unwrap() {
                let p = phrase.as_str().unwrap();
                assert!(text.contains(p), "{file}: no '{p}' in {text}");
            }
            // No plan is offered, unless an earlier iteration had one (a later iteration
            // without a plan leaves it for the operator to accept as it is).
            assert!(
                out.behaviors.is_empty() || out.iterations > 1,
                "{file}: no plan is offered"
            );
        }
    }
}

#[test]
fn a_proved_impossibility_never_asks_for_a_larger_budget() {
    let sc: Json =
        serde_json::from_str(&std::fs::read_to_string(dir().join("low-battery.json")).unwrap())
            .unwrap();
    let (out, _) = run_json(&sc);
    let inf = out.infeasibility.unwrap();
    assert!(inf.summary.starts_with("proved"), "{}", inf.summary);
    let text = serde_json::to_string(&inf).unwrap();
    assert!(!text.contains("raise the planner budget"), "{text}");
}

#[test]
fn the_energy_budget_headline_says_it_once() {
    let sc: Json =
        serde_json::from_str(&std::fs::read_to_string(dir().join("energy-budget.json")).unwrap())
            .unwrap();
    let (out, _) = run_json(&sc);
    let inf = out.infeasibility.unwrap();
    assert_eq!(
        inf.summary
            .matches("the energy budget does not close")
            .count(),
        1,
        "{}",
        inf.summary
    );
    assert!(inf.reasons.len() > 1);
}

fn shift_iso(t: &str, seconds: f64) -> String {
    hpom::time::Utc(secs(t) + seconds).to_iso()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// For random shifts of the two windows and random start energies, every plan the loop
    /// accepts keeps the rule, and every refusal explains itself.
    #[test]
    fn accepted_plans_keep_the_bracket_rule(
        shift0 in -3600.0f64..3600.0,
        shift1 in -7200.0f64..7200.0,
        shrink1 in 0.0f64..36_000.0,
        energy in 45.0f64..100.0,
    ) {
        let library = library_json();
        let mut sc: Json = serde_json::from_str(
            &std::fs::read_to_string(dir().join("scenario.json")).unwrap(),
        )
        .unwrap();
        // The start moves with the first window, so the rover starts inside it.
        let start = sc["start"].as_str().unwrap().to_string();
        sc["start"] = Json::String(shift_iso(&start, shift0));
        let w = sc["forecasts"]["communication"].as_array_mut().unwrap();
        for key in ["start", "end"] {
            let t = w[0][key].as_str().unwrap().to_string();
            w[0][key] = Json::String(shift_iso(&t, shift0));
        }
        let s1 = w[1]["start"].as_str().unwrap().to_string();
        let e1 = w[1]["end"].as_str().unwrap().to_string();
        w[1]["start"] = Json::String(shift_iso(&s1, shift1));
        w[1]["end"] = Json::String(shift_iso(&e1, shift1 - shrink1));
        sc["rover"]["energy"] = serde_json::json!((energy * 10.0).round() / 10.0);
        let (out, session) = run_json(&sc);
        match session.stage {
            Stage::Accepted => {
                let breaks = rule_breaks(&library, &sc, &out);
                prop_assert!(breaks.is_empty(), "{breaks:?}\n{}", hpom::render_table(&out));
                validates_every_iteration(&session);
            }
            Stage::AwaitingRevision => {
                prop_assert!(
                    out.infeasibility.is_some() || !out.report.is_empty(),
                    "waiting for revision without a reason"
                );
            }
            other => prop_assert!(false, "{other:?}: {:?}", out.failure),
        }
    }
}

#[test]
fn stage_7_reports_a_fine_plan_that_breaks_the_rule() {
    let lib_text = std::fs::read_to_string(dir().join("library.json")).unwrap();
    let sc_text = std::fs::read_to_string(dir().join("scenario.json")).unwrap();
    let registry = Registry::builtin();
    let (lib, sc) = hpom::load(&lib_text, &sc_text, &registry).unwrap();
    let session = hpom::run_with_budget(&lib, &sc, &registry).unwrap();
    assert_eq!(session.stage, Stage::Accepted);
    let job = hpom::expand::job_of(&lib.library, &sc);
    let ctx = hpom::expand::Ctx {
        lib: &lib,
        job: &job,
        registry: &registry,
    };
    let planned = &session.round.iterand().unwrap().behaviors.behaviors;
    let coarse = session.round.coarse().unwrap();
    let fine: &hpom::solve::FinePlan = session.round.fine().unwrap();
    let report = hpom::consistency::consistency_analysis(&ctx, planned, coarse, fine);
    assert!(report.consistent, "{:?}", report.items);
    let shifted = |id: &str, by: f64| {
        let mut f = fine.clone();
        let b = f.behaviors.iter_mut().find(|b| b.planned.id == id).unwrap();
        b.planned.start += by;
        for i in &mut b.planned.instructions {
            i.start += by;
        }
        f
    };
    let findings = |f: &hpom::solve::FinePlan| {
        let r = hpom::consistency::consistency_analysis(&ctx, planned, coarse, f);
        assert!(!r.consistent);
        r.items
            .into_iter()
            .filter(|i| i.severity == hpom::consistency::Severity::Error)
            .map(|i| (i.behavior_id, i.field))
            .collect::<Vec<_>>()
    };
    // The exit of window 0 ending 2 ms after the link is lost.
    let exit = fine
        .behaviors
        .iter()
        .find(|b| b.planned.behavior == "exit_ttc")
        .unwrap();
    let over = job.windows[0].1 - exit.planned.end() + 0.002;
    let f = findings(&shifted(&exit.planned.id, over));
    assert!(
        f.contains(&(exit.planned.id.clone(), "window".into())),
        "{f:?}"
    );
    // The exploration of the second window's bracket moved before that window opens.
    let explore = fine.behaviors.last().unwrap();
    let f = findings(&shifted(
        &explore.planned.id,
        -explore.planned.start + 1000.0,
    ));
    assert!(
        f.iter()
            .any(|(id, field)| id == &explore.planned.id && (field == "window" || field == "order")),
        "{f:?}"
    );
    // A behavior with too little charge for its threshold.
    let mut low = fine.clone();
    let mv = low
        .behaviors
        .iter_mut()
        .find(|b| b.planned.behavior == "blind_move")
        .unwrap();
    mv.planned.energy_start = 70.0;
    let f = findings(&low);
    assert!(
        f.iter().any(|(_, field)| field == "energy_threshold"),
        "{f:?}"
    );
}

#[test]
fn late_charge_diffs_have_a_cause_for_every_change() {
    let sc: Json =
        serde_json::from_str(&std::fs::read_to_string(dir().join("late-charge.json")).unwrap())
            .unwrap();
    let (out, _) = run_json(&sc);
    assert_eq!(out.diffs.len() as u32, out.iterations - 1);
    let last = out.diffs.last().expect("a diff of the last two iterations");
    assert!(!last.changes.is_empty());
    for d in &out.diffs {
        for c in &d.changes {
            assert!(
                c.cause.len() > 10 && c.cause.contains(&c.item) || c.item == "report",
                "{c:?}"
            );
        }
    }
    // The charges the planner inserted are explained where they first appear.
    let d12 = &out.diffs[0];
    assert!(
        d12.changes
            .iter()
            .any(|c| c.field == "coarse_behavior" && c.cause.contains("inserted by the planner")),
        "{d12:?}"
    );
    // The table prints them after the iterations.
    let table = hpom::render_table(&out);
    assert!(
        table.contains(&format!("iteration {} → {}:", last.from, last.to)),
        "{table}"
    );
}
