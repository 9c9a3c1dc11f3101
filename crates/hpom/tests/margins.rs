//! Margins (issue 13 part 2): deterministic for one seed, spread 0 is the fine plan itself.

#![allow(clippy::unwrap_used)]

use hpom::margins::{MarginsError, MarginsOptions, margins};
use hpom::{Registry, Stage};
use std::path::Path;

fn accepted(scenario: &str) -> (hpom::Compiled, hpom::procedure::Job, hpom::solve::FinePlan) {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2");
    let sc_text = std::fs::read_to_string(d.join(scenario)).unwrap();
    let sc = hpom::parse_scenario(&sc_text).unwrap();
    let lib_text = std::fs::read_to_string(d.join(&sc.library)).unwrap();
    let registry = Registry::builtin();
    let (lib, sc) = hpom::load(&lib_text, &sc_text, &registry).unwrap();
    let session = hpom::run_with_budget(&lib, &sc, &registry).unwrap();
    assert_eq!(session.stage, Stage::Accepted, "{scenario}");
    let job = hpom::expand::job_of(&lib.library, &sc);
    let fine = hpom::solve::FinePlan::clone(session.round.fine().unwrap());
    (lib, job, fine)
}

fn opts(samples: u32, seed: u64, spread: f64) -> MarginsOptions {
    MarginsOptions {
        samples,
        seed,
        spread,
    }
}

#[test]
fn one_seed_gives_one_result() {
    let (lib, job, fine) = accepted("scenario.json");
    let a = margins(&lib.library, &job, &fine, &opts(2000, 7, 1.0)).unwrap();
    let b = margins(&lib.library, &job, &fine, &opts(2000, 7, 1.0)).unwrap();
    assert_eq!(a, b);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(a.behaviors.len(), fine.behaviors.len());
    // Another seed draws other samples: the slack percentiles move.
    let c = margins(&lib.library, &job, &fine, &opts(2000, 8, 1.0)).unwrap();
    assert_ne!(a.behaviors, c.behaviors);
    // A larger spread does not make the plan safer.
    let wide = margins(&lib.library, &job, &fine, &opts(2000, 7, 10.0)).unwrap();
    assert!(wide.p_success <= a.p_success);
    assert!(wide.p_success < 1.0, "{wide:?}");
    for m in [&a, &c, &wide] {
        assert!((0.0..=1.0).contains(&m.p_success));
        for b in &m.behaviors {
            assert!((0.0..=1.0).contains(&b.p_window_miss));
            assert!((0.0..=1.0).contains(&b.p_energy_floor));
            if let Some(q) = b.slack_s {
                assert!(q.p5 <= q.p50 && q.p50 <= q.p95, "{b:?}");
            }
        }
    }
}

#[test]
fn spread_zero_is_the_fine_plan() {
    for scenario in ["scenario.json", "late-charge.json"] {
        let (lib, job, fine) = accepted(scenario);
        for seed in [0, 1, 42, u64::MAX] {
            let m = margins(&lib.library, &job, &fine, &opts(50, seed, 0.0)).unwrap();
            assert_eq!(m.p_success, 1.0, "{scenario} seed {seed}: {m:?}");
            for b in &m.behaviors {
                assert_eq!(b.p_window_miss, 0.0);
                assert_eq!(b.p_energy_floor, 0.0);
                if let Some(q) = b.slack_s {
                    // No spread: every sample is the plan, the percentiles coincide.
                    assert_eq!(q.p5, q.p95, "{b:?}");
                    assert!(q.p5 >= 0.0, "{scenario}: {b:?}");
                }
            }
        }
    }
}

#[test]
fn bad_options_are_refused() {
    let (lib, job, fine) = accepted("scenario.json");
    assert_eq!(
        margins(&lib.library, &job, &fine, &opts(0, 1, 1.0)),
        Err(MarginsError::Samples(0))
    );
    assert!(matches!(
        margins(&lib.library, &job, &fine, &opts(10, 1, -0.5)),
        Err(MarginsError::Spread(_))
    ));
    assert!(matches!(
        margins(&lib.library, &job, &fine, &opts(10, 1, f64::NAN)),
        Err(MarginsError::Spread(_))
    ));
}

#[test]
fn an_instruction_declares_its_spread() {
    let (mut lib, job, fine) = accepted("scenario.json");
    let base = margins(&lib.library, &job, &fine, &opts(500, 3, 1.0)).unwrap();
    for ins in &mut lib.library.instructions {
        ins.uncertainty = Some(hpom::model::Uncertainty {
            duration_rel: Some(0.0),
            energy_rel: Some(0.0),
        });
    }
    let none = margins(&lib.library, &job, &fine, &opts(500, 3, 1.0)).unwrap();
    assert_eq!(none.p_success, 1.0);
    assert_ne!(base.behaviors, none.behaviors);
    // Out of range in a library document: a fault with its pointer.
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2");
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("library.json")).unwrap()).unwrap();
    doc["instructions"][0]["uncertainty"] = serde_json::json!({"duration_rel": 1.5});
    let parsed = hpom::parse_library(&doc.to_string()).unwrap();
    let err = hpom::check_library(&parsed, &Registry::builtin()).unwrap_err();
    assert!(
        err.to_string()
            .contains("/instructions/0/uncertainty/duration_rel"),
        "{err}"
    );
    doc["instructions"][0]["uncertainty"] = serde_json::json!({"duration": 0.1});
    assert!(hpom::parse_library(&doc.to_string()).is_err());
}
