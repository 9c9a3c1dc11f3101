//! The execution loop on the Chang'E-4 case: sign-off, telemetry within and beyond the
//! library's tolerances, the round planned from the reported state, refused reports.

#![allow(clippy::unwrap_used)]

use hpom::execution::{ReportedPosition, Signoff, Telemetry};
use hpom::session::Event;
use hpom::{Compiled, Registry, Scenario, Session, Stage};
use std::path::Path;

fn load() -> (Compiled, Scenario) {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2");
    let sc_text = std::fs::read_to_string(d.join("scenario.json")).unwrap();
    let lib_text = std::fs::read_to_string(d.join("library.json")).unwrap();
    match hpom::load(&lib_text, &sc_text, &Registry::builtin()) {
        Ok(x) => x,
        Err(e) => panic!("{e}"),
    }
}

fn accepted(lib: &Compiled, sc: &Scenario) -> Session {
    let s = hpom::run_with_budget(lib, sc, &Registry::builtin()).unwrap();
    assert_eq!(s.stage, Stage::Accepted, "{:?}", s.failure);
    s
}

fn behavior<'a>(s: &'a Session, id: &str) -> &'a hpom::expand::PlannedBehavior {
    &s.round
        .fine()
        .unwrap()
        .behaviors
        .iter()
        .find(|b| b.planned.id == id)
        .unwrap()
        .planned
}

fn report(at: f64, origin: hpom::time::Utc, completed: &[&str], energy: f64) -> Telemetry {
    Telemetry {
        at: origin.plus(at),
        completed: completed.iter().map(|s| s.to_string()).collect(),
        energy,
        position: ReportedPosition::Waypoint("S2".into()),
        heading_deg: None,
    }
}

fn apply(lib: &Compiled, sc: &Scenario, s: &Session, t: &Telemetry) -> Session {
    let mut budget = hpom::solve::ExpansionBudget::new(sc.settings.planner_expansions);
    hpom::run::apply_telemetry(lib, sc, &Registry::builtin(), s, t, &mut budget).unwrap()
}

fn sign(lib: &Compiled, sc: &Scenario, s: &Session) -> (Session, String) {
    let job = hpom::expand::job_of(&lib.library, sc);
    let hash = hpom::output(&job, s).commands_sha256.unwrap();
    let (signed, _) = hpom::transition(
        lib,
        s,
        Event::SignOff {
            signoff: Signoff {
                iteration: s.history.len() as u32,
                sha256: hash.clone(),
                by: "flight director".into(),
                signed_at: "2019-12-23T20:00:00.000Z".into(),
                revision: 1,
            },
        },
    )
    .unwrap();
    assert!(signed.signoff(&hash).is_some());
    (signed, hash)
}

#[test]
fn ce4_low_charge_after_b04_replans_from_the_reported_state() {
    let (lib, sc) = load();
    let s = accepted(&lib, &sc);
    let (s, old_hash) = sign(&lib, &sc, &s);
    let b04 = behavior(&s, "b04").clone();
    let at = b04.end();
    let before = s.history.len();
    let t = report(at, sc.start, &["b01", "b02", "b03", "b04"], 50.0);
    let next = apply(&lib, &sc, &s, &t);
    let job = hpom::expand::job_of(&lib.library, &sc);
    check_low_charge_report(&next, before);
    check_replanned_round(&next, &s, before, &old_hash, at);
    let next = revised_if_infeasible(&lib, &sc, next);
    let charge = check_accepted_replan(&job, &next, &s, &old_hash, at);
    check_later_reports(&lib, &sc, &job, &next, at, &charge);
}

/// The report after b04: the charge is beyond tolerance (the plan predicts about 75 %), so
/// a new round is planned.
fn check_low_charge_report(next: &Session, before: usize) {
    let rec = next.reconciliations.last().unwrap();
    let energy = rec
        .findings
        .iter()
        .find(|f| f.item == "state" && f.field == "energy")
        .unwrap();
    let predicted = energy.predicted.as_f64().unwrap();
    assert!((70.0..80.0).contains(&predicted), "{predicted}");
    assert!(energy.beyond_tolerance);
    assert!(rec.replanned);
    assert_eq!(rec.iteration as usize, before);
    assert_eq!(rec.new_iteration, Some(before as u32 + 1));
}

/// The new round plans from the report: history first, as it was; everything else once
/// its commands can be on board after the report, from the reported charge, with the old sign-off not holding.
fn check_replanned_round(next: &Session, s: &Session, before: usize, old_hash: &str, at: f64) {
    assert!(next.history.len() > before);
    assert!(next.signoff(old_hash).is_none());
    assert_eq!(next.signoffs.len(), 1);
    let round = &next.history[before];
    check_round(&round.coarse, s, at);
    // Its PDDL starts from the report: the reported charge, nothing before the report's
    // time, no action for the behaviors done.
    let problem = round.problem.as_ref().unwrap();
    // 50 % reported, and a little charge in the Sun while the new commands go up.
    assert!(problem.standard_problem.contains("(= (energy) 50."));
    assert!(problem.standard_problem.contains("(resumed)"));
    assert!(problem.standard_problem.contains("    (done_b04)"));
    assert!(!problem.standard_domain.contains("b04_perceive"));
    assert!(problem.standard_domain.contains("b05_blind_move"));
}

/// Charging 50 → 100 % takes about 1h40m, 50 minutes more than the plan's charge, and
/// window 0 had 40 minutes to spare: no plan can exist, the operator is told why (with
/// the charge counted). Choosing the quicker option the explanation suggests for the
/// perception at S3 (operation 6, not done yet) gives a plan.
fn revised_if_infeasible(lib: &Compiled, sc: &Scenario, next: Session) -> Session {
    if next.stage == Stage::AwaitingRevision {
        let inf = next.infeasibility.as_ref().unwrap();
        eprintln!("{}", inf.summary);
        assert!(
            inf.reasons.iter().any(|r| r.message.contains("charge")),
            "{inf:?}"
        );
        let mut budget = hpom::solve::ExpansionBudget::new(sc.settings.planner_expansions);
        let (revised, _) = hpom::transition(
            lib,
            &next,
            Event::Revise {
                to: Stage::OperationPlanning,
            },
        )
        .unwrap();
        let (chosen, _) = hpom::transition(
            lib,
            &revised,
            Event::ChooseOption {
                operation: 5,
                option: "quick".into(),
            },
        )
        .unwrap();
        hpom::run::continue_with(
            lib,
            sc,
            &Registry::builtin(),
            &chosen,
            Event::Proceed,
            &mut budget,
        )
        .unwrap()
    } else {
        next
    }
}

/// The accepted replan: a new plan to sign, history kept, the rest after the report and
/// from its charge, a charge first. Returns that charge.
fn check_accepted_replan(
    job: &hpom::procedure::Job,
    next: &Session,
    s: &Session,
    old_hash: &str,
    at: f64,
) -> hpom::expand::PlannedBehavior {
    let out = hpom::output(job, next);
    eprintln!("{}", hpom::render_table(&out));
    assert_eq!(
        next.stage,
        Stage::Accepted,
        "{:?} {:?}",
        next.failure,
        next.infeasibility
    );
    let new_hash = out.commands_sha256.clone().unwrap();
    assert_ne!(new_hash, old_hash);
    assert!(next.signoff(&new_hash).is_none());

    let fine = next.round.fine().unwrap();
    for id in ["b01", "b02", "b03", "b04"] {
        let b = behavior(next, id);
        assert!(b.executed, "{id}");
        assert_eq!(b.start, behavior(s, id).start, "{id}");
    }
    let rest: Vec<_> = fine
        .behaviors
        .iter()
        .filter(|f| !f.planned.executed)
        .collect();
    assert!(!rest.is_empty());
    for f in &rest {
        assert!(
            f.planned.start >= at - 1e-6,
            "{} at {}",
            f.planned.id,
            f.planned.start
        );
    }
    check_replan_uplink(job, &out, at);
    let first = &rest[0].planned;
    assert!(
        (first.energy_start - 50.0).abs() < 1.0,
        "{}",
        first.energy_start
    );
    // b05 (the move) needs 80 %: a charge comes first.
    assert_eq!(first.behavior, "charge", "{}", first.id);
    assert!(rest[0].instance.inserted);
    // The done behaviors are not commanded again.
    let rows = hpom::run::commands(&out);
    assert!(
        rows.iter()
            .all(|r| !["b01", "b02", "b03", "b04"].contains(&r.behavior_id.as_str()))
    );
    assert_eq!(out.behaviors.iter().filter(|b| b.done).count(), 4);
    rest[0].planned.clone()
}

/// A later report is checked against the history: what was done stays done, and time does
/// not go back; the next behavior done, within tolerance, leaves the plan.
fn check_later_reports(
    lib: &Compiled,
    sc: &Scenario,
    job: &hpom::procedure::Job,
    next: &Session,
    at: f64,
    charge: &hpom::expand::PlannedBehavior,
) {
    let registry = Registry::builtin();
    let ctx = hpom::expand::Ctx {
        lib,
        job,
        registry: &registry,
    };
    let forgetful = report(at + 60.0, sc.start, &["b01", "b02"], 50.0);
    match hpom::run::telemetry_event(&ctx, next, &forgetful) {
        Err(hpom::run::RunError::Telemetry(e)) => assert_eq!(e.field, "/completed", "{e}"),
        other => panic!("{other:?}"),
    }
    let back = report(at - 60.0, sc.start, &["b01", "b02", "b03", "b04"], 50.0);
    match hpom::run::telemetry_event(&ctx, next, &back) {
        Err(hpom::run::RunError::Telemetry(e)) => assert_eq!(e.field, "/at", "{e}"),
        other => panic!("{other:?}"),
    }
    let mut t = report(
        charge.end(),
        sc.start,
        &["b01", "b02", "b03", "b04", charge.id.as_str()],
        charge.energy_end,
    );
    t.position = ReportedPosition::Waypoint("S2".into());
    let later = apply(lib, sc, next, &t);
    let rec = later.reconciliations.last().unwrap();
    assert!(!rec.replanned, "{:?}", rec.findings);
    // Only the newly done behavior is compared for its end.
    let ends: Vec<&str> = rec
        .findings
        .iter()
        .filter(|f| f.field == "end")
        .map(|f| f.item.as_str())
        .collect();
    assert_eq!(ends, [charge.id.as_str()]);
    assert_eq!(later.round.fine(), next.round.fine());
}

/// The re-plan's commands go up after the report, each package on board a lead before
/// its first command, and none of the history is sent again.
fn check_replan_uplink(job: &hpom::procedure::Job, out: &hpom::run::RunOutput, at: f64) {
    let report = job.origin.plus(at).to_iso();
    assert!(!out.uplink.is_empty());
    for p in &out.uplink {
        assert!(p.uplink_start >= report, "{p:?} before {report}");
        let first = out
            .commands
            .iter()
            .find(|c| c.seq == p.commands[0])
            .unwrap();
        let on_board = hpom::time::Utc::parse(&p.uplink_end)
            .unwrap()
            .since(job.origin);
        assert!(on_board + 60.0 <= first.at + 1e-6, "{p:?}");
    }
    let sent: usize = out.uplink.iter().map(|p| p.commands.len()).sum();
    assert_eq!(sent, out.commands.len());
    assert!(out.commands.iter().all(|c| c.at >= at));
}

/// The first coarse plan of a round from telemetry at `at` after b04.
fn check_round(coarse: &hpom::expand::CoarsePlan, accepted: &Session, at: f64) {
    let done: Vec<_> = coarse.behaviors.iter().take_while(|b| b.executed).collect();
    assert_eq!(
        done.iter().map(|b| b.id.as_str()).collect::<Vec<_>>(),
        ["b01", "b02", "b03", "b04"]
    );
    for b in &done {
        assert_eq!(b.start, behavior(accepted, &b.id).start);
    }
    let rest = &coarse.behaviors[done.len()..];
    // The rover holds until the new commands are on board: at least the dictionary's
    // 60 s lead after the report, charging a little in the Sun meanwhile.
    assert!(rest.iter().all(|b| !b.executed && b.start >= at + 60.0));
    assert_eq!(rest[0].id, "b05");
    assert!(
        (50.0..51.0).contains(&rest[0].energy_start),
        "{}",
        rest[0].energy_start
    );
}

#[test]
fn ce4_telemetry_within_tolerance_leaves_the_plan() {
    let (lib, sc) = load();
    let s = accepted(&lib, &sc);
    let b04 = behavior(&s, "b04").clone();
    let t = report(
        b04.end(),
        sc.start,
        &["b01", "b02", "b03", "b04"],
        b04.energy_end - 1.0,
    );
    let next = apply(&lib, &sc, &s, &t);
    assert_eq!(next.stage, Stage::Accepted);
    assert_eq!(next.history.len(), s.history.len());
    assert_eq!(next.round.fine(), s.round.fine());
    let rec = next.reconciliations.last().unwrap();
    assert!(!rec.replanned);
    assert!(
        rec.findings.iter().all(|f| !f.beyond_tolerance),
        "{:?}",
        rec.findings
    );
    assert!(
        rec.findings
            .iter()
            .any(|f| f.item == "b04" && f.field == "end")
    );
}

#[test]
fn refused_reports_name_the_field() {
    let (lib, sc) = load();
    let s = accepted(&lib, &sc);
    let job = hpom::expand::job_of(&lib.library, &sc);
    let registry = Registry::builtin();
    let ctx = hpom::expand::Ctx {
        lib: &lib,
        job: &job,
        registry: &registry,
    };
    let at = behavior(&s, "b04").end();
    let cases: [(Telemetry, &str); 5] = [
        (report(at, sc.start, &["b01", "b99"], 50.0), "/completed/1"),
        (report(-60.0, sc.start, &["b01"], 50.0), "/at"),
        (report(at, sc.start, &["b02", "b01"], 50.0), "/completed/1"),
        (report(at, sc.start, &["b01", "b03"], 50.0), "/completed"),
        (report(at, sc.start, &["b01"], 150.0), "/energy"),
    ];
    for (t, field) in cases {
        match hpom::run::telemetry_event(&ctx, &s, &t) {
            Err(hpom::run::RunError::Telemetry(e)) => assert_eq!(e.field, field, "{e}"),
            other => panic!("{field}: {other:?}"),
        }
    }
    let mut t = report(at, sc.start, &["b01"], 50.0);
    t.position = ReportedPosition::Waypoint("nowhere".into());
    match hpom::run::telemetry_event(&ctx, &s, &t) {
        Err(hpom::run::RunError::Telemetry(e)) => assert_eq!(e.field, "/position"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn sign_off_is_for_the_current_iteration_only() {
    let (lib, sc) = load();
    let s = accepted(&lib, &sc);
    let stale = Event::SignOff {
        signoff: Signoff {
            iteration: s.history.len() as u32 - 1,
            sha256: "00".into(),
            by: "fd".into(),
            signed_at: "2019-12-23T20:00:00.000Z".into(),
            revision: 1,
        },
    };
    assert!(hpom::transition(&lib, &s, stale).is_err());
    let (signed, hash) = sign(&lib, &sc, &s);
    assert!(signed.signoff("other bytes").is_none());
    assert!(signed.signoff(&hash).is_some());
}
