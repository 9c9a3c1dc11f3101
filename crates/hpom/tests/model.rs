//! The four layers: validation with JSON pointers, expansion with branch points (SPEC §2's
//! two examples), and the session state machine.

#![allow(clippy::unwrap_used)]

use hpom::expand::{self, BehaviorInstance, ResolvedItem};
use hpom::session::{Effect, Event, Stage, TRANSITIONS, transition};
use hpom::{Compiled, Registry};
use serde_json::{Value as Json, json};
use std::path::Path;

fn library_json() -> Json {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2/library.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn scenario_json() -> Json {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2/scenario.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn compile(j: &Json) -> Result<Compiled, hpom::Issues> {
    let lib = hpom::parse_library(&j.to_string())?;
    hpom::check_library(&lib, &Registry::builtin())
}

fn behaviors_of(lib: &Compiled, op: &str, option: &str, site: &str) -> Vec<BehaviorInstance> {
    let planned = expand::PlannedOp {
        operation: op.into(),
        option: option.into(),
        params: [("site".to_string(), hpom::value::Value::Str(site.into()))].into(),
    };
    expand::option_behaviors(lib, 0, &planned).unwrap()
}

fn names(lib: &Compiled, b: &BehaviorInstance) -> Vec<String> {
    let seq = expand::resolve_behavior(lib, b).unwrap();
    expand::flatten(&seq.items)
        .into_iter()
        .map(|(n, args)| match args.get("shot") {
            Some(s) => format!("{n}:{s}"),
            None => n.to_string(),
        })
        .collect()
}

#[test]
fn trial_shots_3_gives_three_trial_photos_before_the_downlink() {
    let lib = compile(&library_json()).unwrap();
    // The default: one trial photo.
    let b = &behaviors_of(&lib, "perception_at", "standard", "S1")[0];
    let n = names(&lib, b);
    assert_eq!(
        n[..4],
        [
            "sun_check",
            "mast_pointing",
            "nav_camera_photo:trial",
            "data_downlink"
        ]
    );
    // trial_shots = 3 (with a full panorama) by the option's binding.
    let b = &behaviors_of(&lib, "perception_at", "full_panorama", "S1")[0];
    assert_eq!(b.branches["trial_shots"], hpom::value::Value::Int(3));
    let n = names(&lib, b);
    assert_eq!(
        n[2..6],
        [
            "nav_camera_photo:trial",
            "nav_camera_photo:trial",
            "nav_camera_photo:trial",
            "data_downlink"
        ]
    );
    assert_eq!(
        n.iter().filter(|x| *x == "nav_camera_photo:formal").count(),
        12
    );
    // The resolved tree keeps the branch points with their settings.
    let seq = expand::resolve_behavior(&lib, b).unwrap();
    let ResolvedItem::Optional {
        included, items, ..
    } = &seq.items[2]
    else {
        panic!()
    };
    assert!(*included);
    assert!(matches!(&items[0], ResolvedItem::Repeat { count: 3, .. }));
}

#[test]
fn one_option_sets_trial_mode_in_perceive_and_rate_in_downlink() {
    let lib = compile(&library_json()).unwrap();
    let bs = behaviors_of(&lib, "perception_at", "high_rate_trial", "S2");
    assert_eq!(bs.len(), 2);
    assert_eq!(bs[0].behavior, "perceive");
    assert_eq!(
        bs[0].branches["trial_mode"],
        hpom::value::Value::Str("high_rate".into())
    );
    assert_eq!(bs[1].behavior, "downlink");
    assert_eq!(
        bs[1].branches["rate"],
        hpom::value::Value::Str("high".into())
    );
    // Both downlinks run at the high rate.
    let seq = expand::resolve_behavior(&lib, &bs[1]).unwrap();
    let flat = expand::flatten(&seq.items);
    assert_eq!(flat[0].1["rate"], hpom::value::Value::Str("high".into()));
    let seq = expand::resolve_behavior(&lib, &bs[0]).unwrap();
    let down = expand::flatten(&seq.items)
        .into_iter()
        .find(|(n, _)| *n == "data_downlink")
        .unwrap();
    assert_eq!(down.1["rate"], hpom::value::Value::Str("high".into()));
}

#[test]
fn validation_reports_every_fault_with_its_pointer() {
    let mut j = library_json();
    // An option binds a branch point its behavior does not have (the issue's example).
    j["operations"][1]["options"][1]["bindings"]["trial_shotz"] = json!(3);
    // A binding of the wrong type.
    j["operations"][1]["options"][3]["bindings"]["trial_shots"] = json!("many");
    // A sequence that includes itself.
    j["sequences"][2]["items"]
        .as_array_mut()
        .unwrap()
        .push(json!({"sequence": "formal_sector"}));
    // An unknown instruction, procedure output and behavior parameter.
    j["sequences"][0]["items"][0]["instruction"] = json!("sun_chek");
    j["instructions"][0]["params"][0]["value"]["output"] = json!("azimuth");
    j["operations"][2]["options"][0]["behaviors"][0]["params"]["speed"] = json!("2");
    // An expression reading a name nobody defines.
    j["instructions"][4]["duration"] = json!("120 + wind");
    let issues = compile(&j).unwrap_err().0;
    let text: Vec<String> = issues.iter().map(|i| i.to_string()).collect();
    let has = |s: &str| text.iter().any(|t| t.contains(s));
    assert!(
        has(
            "/operations/1/options/1/bindings/trial_shotz: behavior 'perceive' has no branch point 'trial_shotz'"
        ),
        "{text:#?}"
    );
    assert!(
        has(
            "/operations/1/options/3/bindings/trial_shots: branch point 'trial_shots' of behavior 'perceive': a repeat count is an int ≥ 0"
        ),
        "{text:#?}"
    );
    assert!(
        has(
            "/sequences/2/items/1/sequence: sequences nest in a cycle: formal_sector → formal_sector"
        ),
        "{text:#?}"
    );
    assert!(
        has("/sequences/0/items/0/instruction: no instruction 'sun_chek'"),
        "{text:#?}"
    );
    assert!(
        has("/instructions/0/params/0/value/output: procedure 'sun' has no output 'azimuth'"),
        "{text:#?}"
    );
    assert!(
        has(
            "/operations/2/options/0/behaviors/0/params/speed: behavior 'blind_move' has no parameter 'speed'"
        ),
        "{text:#?}"
    );
    assert!(
        has("/instructions/4/duration: reads 'wind', which behavior 'perceive' does not define"),
        "{text:#?}"
    );
    assert!(issues.len() >= 7);
}

#[test]
fn structural_faults_point_into_the_document() {
    let mut j = library_json();
    j["behaviors"][1]["constraints"]["comm_window"] = json!("yes");
    let e = hpom::parse_library(&j.to_string()).unwrap_err();
    assert_eq!(e.0[0].pointer, "/behaviors/1/constraints/comm_window");
    let e = hpom::parse_library("{\"format\": ").unwrap_err();
    assert!(e.0[0].message.contains("line 1"), "{}", e.0[0].message);
}

#[test]
fn scenarios_are_checked_against_the_library() {
    let lib = compile(&library_json()).unwrap();
    let mut s = scenario_json();
    s["operations"][1]["option"] = json!("fastest");
    s["operations"][2]["params"]["to"] = json!("S9");
    s["forecasts"]["communication"][1]["end"] = json!("2019-12-24T00:00:00Z");
    let sc = hpom::parse_scenario(&s.to_string()).unwrap();
    let issues = hpom::check_scenario(&sc, &lib.library).unwrap_err().0;
    let text: Vec<String> = issues.iter().map(|i| i.to_string()).collect();
    assert!(
        text.iter().any(|t| t.starts_with(
            "/operations/1/option: operation 'perception_at' has no option 'fastest'"
        )),
        "{text:#?}"
    );
    assert!(
        text.iter()
            .any(|t| t == "/operations/2/params/to: no waypoint 'S9'"),
        "{text:#?}"
    );
    assert!(text.iter().any(|t| t.starts_with("/forecasts/communication/1: a window must end after it starts")), "{text:#?}");
}

fn stage_name(s: Stage) -> String {
    serde_json::to_value(s)
        .unwrap()
        .as_str()
        .unwrap()
        .to_string()
}

#[test]
fn the_session_walks_its_transition_table() {
    let lib = compile(&library_json()).unwrap();
    let sc = hpom::parse_scenario(&scenario_json().to_string()).unwrap();
    let registry = Registry::builtin();
    let job = expand::job_of(&lib.library, &sc);
    let ctx = expand::Ctx {
        lib: &lib,
        job: &job,
        registry: &registry,
    };
    let mut opts = planner::SolveOptions::default();
    opts.search.first_only = true;
    let stage_ctx = hpom::StageContext {
        ctx,
        initial: expand::initial_state(&job, &sc),
        name: sc.name.clone(),
        solve_options: opts,
        solver: None,
    };
    let (mut s, eff) = hpom::Session::new(&lib, &sc).unwrap();
    assert_eq!(
        eff,
        [Effect::AwaitOperator {
            stage: Stage::OperationPlanning
        }]
    );
    // Edits at stage 1.
    assert!(
        transition(
            &lib,
            &s,
            Event::ChooseOption {
                operation: 1,
                option: "nope".into()
            }
        )
        .is_err()
    );
    let (s1, _) = transition(
        &lib,
        &s,
        Event::ChooseOption {
            operation: 1,
            option: "quick".into(),
        },
    )
    .unwrap();
    assert_eq!(s1.operations.operations[1].option, "quick");
    // Events that do not apply.
    assert!(transition(&lib, &s, Event::Accept).is_err());
    assert!(transition(&lib, &s, Event::Reorder { order: vec![] }).is_err());
    let mut seen = vec![];
    let mut budget = hpom::solve::ExpansionBudget::new(200_000);
    let (n, mut eff) = transition(&lib, &s, Event::Proceed).unwrap();
    seen.push((stage_name(s.stage), "proceed", stage_name(n.stage)));
    s = n;
    while let Some(e) = eff
        .iter()
        .find(|e| !matches!(e, Effect::IterationRecorded { .. }))
        .cloned()
    {
        let ev = match e {
            Effect::RunStage { .. } => hpom::run_stage(&stage_ctx, &s, &mut budget),
            Effect::AwaitOperator {
                stage: Stage::CoarseBehaviors,
            } if s.round.behaviors().is_some() => {
                // A reorder that breaks `perceive after enter_ttc` is refused.
                let b = s.round.behaviors().unwrap();
                let mut order: Vec<String> = b.behaviors.iter().map(|x| x.id.clone()).collect();
                order.swap(0, 1);
                assert!(transition(&lib, &s, Event::Reorder { order }).is_err());
                Event::Proceed
            }
            Effect::AwaitOperator { .. } => Event::Proceed,
            _ => break,
        };
        let name = match &ev {
            Event::Proceed => "proceed",
            Event::StageCompleted { .. } => "stage_completed",
            _ => "other",
        };
        let (n, e2) = transition(&lib, &s, ev).unwrap();
        seen.push((stage_name(s.stage), name, stage_name(n.stage)));
        s = n;
        eff = e2;
    }
    assert_eq!(s.stage, Stage::Accepted);
    assert!(transition(&lib, &s, Event::Cancel).is_err(), "terminal");
    for (from, ev, to) in &seen {
        assert!(
            TRANSITIONS
                .iter()
                .any(|(f, e, t)| (f == from || *f == "*") && e == ev && t == to),
            "({from}, {ev}, {to}) is not in the table"
        );
    }
    // Every one of the seven stages was passed through.
    for st in [
        "coarse_behaviors",
        "instruction_generation",
        "instruction_expansion",
        "problem_construction",
        "solving",
        "consistency_analysis",
    ] {
        assert!(seen.iter().any(|(f, _, _)| f == st), "{st}");
    }
    // Sessions serialise: the service persists exactly this.
    let text = serde_json::to_string(&s).unwrap();
    let back: hpom::Session = serde_json::from_str(&text).unwrap();
    assert_eq!(back.stage, s.stage);
    assert_eq!(back.history.len(), s.history.len());
    assert_eq!(
        back.round.fine().unwrap().plan,
        s.round.fine().unwrap().plan
    );
}

/// The stored form names each stage's result; reading it back takes them in stage order
/// and as far as the stage holds: a fine plan left over from the last iteration while the
/// next one constructs its problem is not the round's, and a stage without its input is
/// refused with the stage named.
#[test]
fn a_stored_session_reads_back_as_far_as_its_stage_holds() {
    let lib = compile(&library_json()).unwrap();
    let sc = hpom::parse_scenario(&scenario_json().to_string()).unwrap();
    let done = hpom::run_with_budget(&lib, &sc, &Registry::builtin()).unwrap();
    assert_eq!(done.round.level(), 6, "accepted after stage 7");
    let mut stored = serde_json::to_value(&done).unwrap();
    for key in [
        "behaviors",
        "iterand",
        "coarse",
        "problem",
        "fine",
        "report",
    ] {
        assert!(!stored[key].is_null(), "{key} is stored by its name");
    }

    stored["stage"] = json!("problem_construction");
    stored["running"] = json!(true);
    stored["problem"] = serde_json::Value::Null;
    let next: hpom::Session = serde_json::from_value(stored.clone()).unwrap();
    assert_eq!(next.round.level(), 3);
    assert!(next.round.fine().is_none() && next.round.report().is_none());
    assert!(next.round_fits_stage());
    // Written again, the left-over results are gone.
    let again = serde_json::to_value(&next).unwrap();
    assert!(again["fine"].is_null() && again["report"].is_null());

    stored["stage"] = json!("solving");
    let err = serde_json::from_value::<hpom::Session>(stored).unwrap_err();
    assert!(err.to_string().contains("'solving'"), "{err}");
}

#[test]
fn revision_and_cancellation() {
    let mut j = scenario_json();
    j["forecasts"]["communication"][0]["end"] = json!("2019-12-24T02:31:50Z");
    j["operations"][1]["option"] = json!("full_panorama");
    let lib = compile(&library_json()).unwrap();
    let sc = hpom::parse_scenario(&j.to_string()).unwrap();
    let s = hpom::run_with_budget(&lib, &sc, &Registry::builtin()).unwrap();
    assert_eq!(s.stage, Stage::AwaitingRevision);
    assert!(
        transition(&lib, &s, Event::Accept).is_err(),
        "no fine plan to accept"
    );
    let (back, eff) = transition(
        &lib,
        &s,
        Event::Revise {
            to: Stage::OperationPlanning,
        },
    )
    .unwrap();
    assert_eq!(back.stage, Stage::OperationPlanning);
    assert_eq!(
        eff,
        [Effect::AwaitOperator {
            stage: Stage::OperationPlanning
        }]
    );
    assert!(back.round.coarse().is_none() && back.round.behaviors().is_none());
    let (c, eff) = transition(&lib, &back, Event::Cancel).unwrap();
    assert_eq!(c.stage, Stage::Cancelled);
    assert_eq!(
        eff,
        [Effect::Finished {
            stage: Stage::Cancelled
        }]
    );
}

#[test]
fn operators_replace_operations_and_adjust_behaviors() {
    let lib = compile(&library_json()).unwrap();
    let sc = hpom::parse_scenario(&scenario_json().to_string()).unwrap();
    let (s, _) = hpom::Session::new(&lib, &sc).unwrap();
    let s1 = shorter_day(&lib, &s);
    // Stage 2: adjust one behavior's branch point and parameter, then check it sticks.
    let s2 = coarse_behaviors_of(&lib, &sc, &s1);
    adjust_perception(&lib, &s2);
}

/// An operation of the scenario to plan: `option` and the `site` parameter if given.
fn planned(
    name: &str,
    option: Option<&str>,
    site: Option<&str>,
) -> hpom::scenario::PlannedOperation {
    hpom::scenario::PlannedOperation {
        operation: name.into(),
        option: option.map(str::to_string),
        params: site
            .map(|s| [("site".to_string(), hpom::value::Value::Str(s.into()))].into())
            .unwrap_or_default(),
    }
}

/// Stage 1: a shorter day — enter, perceive at S1, exit — with defaults filled in; faults
/// of a new list are named with the operation's position.
fn shorter_day(lib: &Compiled, s: &hpom::Session) -> hpom::Session {
    let op = planned;
    let ops = vec![
        op("ttc_entry", None, None),
        op("perception_at", Some("standard"), Some("S1")),
        op("ttc_exit", None, None),
    ];
    let (s1, eff) = transition(
        lib,
        s,
        Event::SetOperations {
            operations: ops.clone(),
        },
    )
    .unwrap();
    assert_eq!(
        eff,
        [Effect::AwaitOperator {
            stage: Stage::OperationPlanning
        }]
    );
    let got: Vec<(&str, &str)> = s1
        .operations
        .operations
        .iter()
        .map(|o| (o.operation.as_str(), o.option.as_str()))
        .collect();
    assert_eq!(
        got,
        [
            ("ttc_entry", "standard"),
            ("perception_at", "standard"),
            ("ttc_exit", "standard")
        ]
    );
    // Defaults are filled in, faults are named with the operation's position.
    assert!(s1.operations.operations[0].params.contains_key("window"));
    for (bad, needle) in [
        (vec![], "empty"),
        (
            vec![op("dance", None, None)],
            "operation 1: the library has no operation 'dance'",
        ),
        (
            vec![
                op("ttc_entry", None, None),
                op("perception_at", Some("slow"), Some("S1")),
            ],
            "operation 2 ('perception_at') has no option 'slow'",
        ),
        (
            vec![op("perception_at", None, None)],
            "needs parameter 'site'",
        ),
    ] {
        let e = transition(lib, s, Event::SetOperations { operations: bad }).unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
    }
    s1
}

/// The session of `s1` (stage 1 done) run through stage 2.
fn coarse_behaviors_of(lib: &Compiled, sc: &hpom::Scenario, s1: &hpom::Session) -> hpom::Session {
    let mut budget = hpom::solve::ExpansionBudget::new(200_000);
    let registry = Registry::builtin();
    let job = expand::job_of(&lib.library, sc);
    let stage_ctx = hpom::StageContext {
        ctx: expand::Ctx {
            lib,
            job: &job,
            registry: &registry,
        },
        initial: expand::initial_state(&job, sc),
        name: sc.name.clone(),
        solve_options: planner::SolveOptions::default(),
        solver: None,
    };
    let (running, _) = transition(lib, s1, Event::Proceed).unwrap();
    let done = hpom::run_stage(&stage_ctx, &running, &mut budget);
    let (s2, _) = transition(lib, &running, done).unwrap();
    assert_eq!(s2.stage, Stage::CoarseBehaviors);
    s2
}

/// One behavior's branch point set (and refused when out of range or unknown), and an
/// edit of a behavior that does not exist refused.
fn adjust_perception(lib: &Compiled, s2: &hpom::Session) {
    use hpom::expand::BehaviorEdit;
    use hpom::value::Value;
    let perceive = s2
        .round
        .behaviors()
        .unwrap()
        .behaviors
        .iter()
        .find(|b| b.behavior == "perceive")
        .unwrap()
        .clone();
    let set_branch = |name: &str, value: Value| Event::AdjustBehavior {
        behavior: perceive.id.clone(),
        edit: BehaviorEdit::Branch {
            name: name.into(),
            value,
        },
    };
    let (s3, _) = transition(lib, s2, set_branch("trial_shots", Value::Int(3))).unwrap();
    let b3 = &s3.round.behaviors().unwrap().behaviors;
    let p3 = b3.iter().find(|b| b.id == perceive.id).unwrap();
    assert_eq!(p3.branches["trial_shots"], Value::Int(3));
    assert_eq!(
        names(lib, p3)
            .iter()
            .filter(|n| n.ends_with(":trial"))
            .count(),
        3
    );
    let e = transition(lib, s2, set_branch("trial_shots", Value::Int(-1))).unwrap_err();
    assert!(e.to_string().contains("trial_shots"), "{e}");
    let e = transition(lib, s2, set_branch("no_such_point", Value::Bool(true))).unwrap_err();
    assert!(
        e.to_string().contains("no branch point 'no_such_point'"),
        "{e}"
    );
    let param = perceive.params.keys().next().unwrap().clone();
    let e = transition(
        lib,
        s2,
        Event::AdjustBehavior {
            behavior: "b99".into(),
            edit: BehaviorEdit::Param {
                name: param,
                value: Value::Int(1),
            },
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("no behavior 'b99'"), "{e}");
}

#[test]
fn every_stage_is_listed_once_with_its_number_label_and_kind() {
    let names: Vec<String> = Stage::ALL
        .iter()
        .map(|s| {
            serde_json::to_value(s)
                .unwrap()
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    // Once each, the seven numbered in order, then the others.
    for (i, st) in Stage::ALL.iter().enumerate() {
        assert_eq!(Stage::ALL.iter().filter(|s| *s == st).count(), 1, "{st:?}");
        let number = st.number().map(usize::from);
        assert_eq!(number, (i < 7).then_some(i + 1), "{st:?}");
        assert!(!st.label().is_empty(), "{st:?}");
        assert_eq!(st.is_automatic(), (3..=7).contains(&(i + 1)), "{st:?}");
        // The name the store and the API use is the serde name, and reads back.
        assert_eq!(st.name(), names[i], "{st:?}");
        assert_eq!(Stage::from_name(st.name()), Some(*st));
    }
    assert_eq!(Stage::from_name("coarse_sequence"), None);
    // Every stage the transition table names is one of them.
    for (from, _, to) in TRANSITIONS {
        for name in [from, to] {
            assert!(*name == "*" || names.iter().any(|n| n == name), "{name}");
        }
    }
    assert_eq!(Stage::OperationPlanning.label(), "Operation planning");
}
