//! HITL sessions over real HTTP: the CE-4 session from creation to `accepted`, optimistic
//! concurrency, stage checks, event replay, resume after a restart, and the curl script.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::time::{Duration, Instant};

/// Creates the CE-4 library, a job and a session; returns the session's id.
pub async fn ce4_session(app: &TestApp) -> String {
    session_for(
        app,
        ce4_scenario(),
        json!({"timeout_seconds": 60, "first_only": true}),
    )
    .await
}

/// Stores the CE-4 library, a job of `scenario` with `limits` and a session for it; returns
/// the session's id.
pub async fn session_for(app: &TestApp, scenario: Value, limits: Value) -> String {
    create_library(app, "yutu2", "1").await;
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({
                "library": {"name": "yutu2", "version": "1"},
                "name": scenario["name"],
                "scenario": scenario,
                "limits": limits,
            }),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let job = r.body["id"].as_str().unwrap().to_string();
    let r = app
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    assert_eq!(r.body["stage"], "operation_planning");
    assert_eq!(r.body["status"], "waiting_operator");
    assert_eq!(r.body["revision"], 0);
    r.body["id"].as_str().unwrap().to_string()
}

async fn act(app: &TestApp, id: &str, revision: &Value, event: Value) -> Reply {
    app.post(
        &format!("/api/v1/sessions/{id}/actions"),
        &json!({"revision": revision, "event": event}),
    )
    .await
}

/// One step of an operator taking the defaults: proceed at every operator stage, accept when
/// it waits for revision, wait a little while it runs. `Err` with the session once it is
/// finished. With `shared`, another client may have acted first (a 409 is fine).
pub async fn step(app: &TestApp, id: &str, shared: bool) -> Result<(), Value> {
    let s = app.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(s.status, StatusCode::OK, "{}", s.text);
    let s = s.body;
    match s["status"].as_str().unwrap() {
        "finished" => return Err(s),
        "running" => tokio::time::sleep(Duration::from_millis(50)).await,
        _ => {
            let event = if s["stage"] == "awaiting_revision" {
                json!({"type": "accept"})
            } else {
                json!({"type": "advance"})
            };
            let r = act(app, id, &s["revision"], event).await;
            let conflict = shared && r.status == StatusCode::CONFLICT;
            assert!(r.status == StatusCode::OK || conflict, "{}", r.text);
        }
    }
    Ok(())
}

/// Proceeds at every operator stage until the session waits for revision or finishes;
/// returns it then.
async fn until_revision(app: &TestApp, id: &str) -> Value {
    let start = Instant::now();
    loop {
        assert!(start.elapsed() < Duration::from_secs(120));
        let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
        match (s["status"].as_str().unwrap(), s["stage"].as_str().unwrap()) {
            ("running", _) => tokio::time::sleep(Duration::from_millis(50)).await,
            (_, "awaiting_revision") | ("finished", _) => return s,
            _ => {
                let r = act(app, id, &s["revision"], json!({"type": "proceed"})).await;
                assert_eq!(r.status, StatusCode::OK, "{}", r.text);
            }
        }
    }
}

/// Drives a session to its end taking the defaults ([`step`]). Returns the final session.
pub async fn drive(app: &TestApp, id: &str, limit: Duration) -> Value {
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < limit,
            "session {id} not finished in {limit:?}"
        );
        if let Err(finished) = step(app, id, false).await {
            return finished;
        }
    }
}

#[tokio::test]
async fn ce4_session_runs_to_accepted() {
    let app = spawn_app().await;
    let id = ce4_session(&app).await;
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    assert!(s["waiting_for"].is_null());
    let its = app.get(&format!("/api/v1/sessions/{id}/iterations")).await;
    assert_eq!(its.status, StatusCode::OK);
    let items = its.body["items"].as_array().unwrap();
    assert!(!items.is_empty());
    let last = items.last().unwrap()["number"].as_i64().unwrap();
    for name in [
        "coarse_plan",
        "domain.pddl",
        "problem.pddl",
        "fine_plan",
        "report",
    ] {
        assert!(
            items.last().unwrap()["artifacts"]
                .as_array()
                .unwrap()
                .contains(&json!(name)),
            "{name} missing: {}",
            its.text
        );
    }
    let base = format!("/api/v1/sessions/{id}/iterations/{last}");
    let d = app.get(&format!("{base}/domain.pddl")).await;
    assert_eq!(d.status, StatusCode::OK);
    assert!(d.text.contains("(define"), "{}", d.text);
    let x = app.get(&format!("{base}/domain.pddl?form=extended")).await;
    assert_eq!(x.status, StatusCode::OK);
    assert!(x.text.contains("(define"));
    let r = app.get(&format!("{base}/report")).await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(r.body.is_object());
    let p = app.get(&format!("{base}/planner_output")).await;
    assert_eq!(p.status, StatusCode::OK, "{}", p.text);
    assert!(p.body["plan"].is_string());
    let it = app.get(&base).await;
    assert_eq!(it.status, StatusCode::OK);
    assert!(it.body["fine_plan"].is_object());
    assert_eq!(
        app.get(&format!("{base}/nope")).await.status,
        StatusCode::NOT_FOUND
    );
    let c = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    assert_eq!(c.status, StatusCode::OK, "{}", c.text);
    let cmds = c.body["commands"].as_array().unwrap();
    assert!(!cmds.is_empty());
    let csv = app
        .get(&format!("/api/v1/sessions/{id}/commands.csv"))
        .await;
    assert_eq!(csv.status, StatusCode::OK);
    assert!(
        csv.text
            .starts_with("seq,start,end,behavior_id,name,params,stem,bytes,package,window\n")
    );
    assert_eq!(csv.text.lines().count(), cmds.len() + 1);
    // Ended: every action is refused with the stage's code.
    let r = act(&app, &id, &s["revision"], json!({"type": "cancel"})).await;
    assert_problem(&r, StatusCode::CONFLICT, "not_allowed_in_accepted");

    // The event stream replays from the start, and resumes after Last-Event-ID.
    let resp = app
        .client
        .get(format!("{}/api/v1/sessions/{id}/events", app.base))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    let all = read_events(resp, Duration::from_secs(10), |_| false).await;
    assert_eq!(all[0].0, 1);
    assert!(
        all.iter()
            .any(|e| e.1 == "stage" && e.2["stage"] == "accepted"),
        "{all:?}"
    );
    assert!(all.iter().any(|e| e.1 == "report_ready"), "{all:?}");
    let ids: Vec<i64> = all.iter().map(|e| e.0).collect();
    assert!(ids.windows(2).all(|w| w[1] == w[0] + 1), "{ids:?}");
    let k = all.len() as i64 / 2;
    let resp = app
        .client
        .get(format!("{}/api/v1/sessions/{id}/events", app.base))
        .header("last-event-id", k.to_string())
        .send()
        .await
        .unwrap();
    // The session is finished: the stream ends after its last event.
    let rest = read_events(resp, Duration::from_secs(10), |_| false).await;
    assert_eq!(rest[0].0, k + 1);
    assert_eq!(rest.len() as i64, all.len() as i64 - k);
    app.stop().await;
}

#[tokio::test]
async fn stale_revisions_and_wrong_stages_are_409() {
    let app = spawn_app().await;
    let id = ce4_session(&app).await;
    // A stale revision: nothing happens, the current one comes back.
    let r = act(&app, &id, &json!(7), json!({"type": "proceed"})).await;
    assert_problem(&r, StatusCode::CONFLICT, "stale_revision");
    assert_eq!(r.body["details"]["current"], 0);
    // Not allowed in stage 1.
    for event in [
        json!({"type": "accept"}),
        json!({"type": "reorder", "order": []}),
    ] {
        let r = act(&app, &id, &json!(0), event).await;
        assert_problem(
            &r,
            StatusCode::CONFLICT,
            "not_allowed_in_operation_planning",
        );
        assert_eq!(r.body["details"]["stage"], "operation_planning");
    }
    // A bad option is refused by the machine, with the stage's code and a reason.
    let r = act(
        &app,
        &id,
        &json!(0),
        json!({"type": "choose_option", "operation": 0, "option": "no-such-option"}),
    )
    .await;
    assert_problem(
        &r,
        StatusCode::CONFLICT,
        "not_allowed_in_operation_planning",
    );
    // Unknown action: 422.
    let r = act(&app, &id, &json!(0), json!({"type": "fly"})).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", r.text);
    // Two operators on revision 0: the first wins, the second gets 409.
    let r = act(&app, &id, &json!(0), json!({"type": "proceed"})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["revision"], 1);
    let r = act(&app, &id, &json!(0), json!({"type": "cancel"})).await;
    assert_problem(&r, StatusCode::CONFLICT, "stale_revision");
    // Unknown and malformed ids.
    let r = app
        .get("/api/v1/sessions/01a26c46-685a-76c1-a992-d2c63a9baa01")
        .await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    let r = app.get("/api/v1/sessions/xyz").await;
    assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_id");
    // The commands exist only once accepted.
    let r = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    assert_problem(&r, StatusCode::CONFLICT, "not_accepted");
    // Cancel while it may be running: ends it.
    let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
    let r = act(&app, &id, &s["revision"], json!({"type": "cancel"})).await;
    if r.status == StatusCode::OK {
        assert_eq!(r.body["stage"], "cancelled");
    } else {
        // The worker committed in between.
        assert_problem(&r, StatusCode::CONFLICT, "stale_revision");
    }
    app.stop().await;
}

#[tokio::test]
async fn invalid_library_and_scenario_are_422_with_every_path() {
    let app = spawn_app().await;
    let mut lib = ce4_library("bad");
    lib["format"] = json!("something-else");
    lib["rover"]["energy_floor"] = json!("low");
    let r = app.post("/api/v1/libraries", &lib).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_library");
    assert!(
        r.body["details"]["errors"][0]["path"].is_string(),
        "{}",
        r.text
    );
    create_library(&app, "yutu2", "1").await;
    let mut sc = ce4_scenario();
    sc["operations"] = json!([{"operation": "no_such_operation"}]);
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "yutu2", "version": "1"}, "scenario": sc}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_scenario");
    let path = r.body["details"]["errors"][0]["path"].as_str().unwrap();
    assert!(path.starts_with("/scenario/"), "{}", r.text);
    app.stop().await;
}

/// A session whose `proceed` was committed (stage 2 running) by a process that stopped
/// before its worker ran: a restart on the same file takes the stage up and finishes it.
/// (A graceful stop of the first server, then the state a crash leaves written directly.)
#[tokio::test]
async fn sessions_in_an_automatic_stage_resume_after_a_restart() {
    let (_dir, db) = fresh_db().await;
    let app = spawn_on(&db, |_| {}).await;
    let id = ce4_session(&app).await;
    app.stop().await;
    // What a crash right after committing `proceed` leaves: stage 2, running, no worker.
    let store = store::Store::connect(&db).await.unwrap();
    let sid: store::SessionId = id.parse().unwrap();
    let stored = store.get_session(sid).await.unwrap();
    let job = store.get_job(stored.job).await.unwrap();
    let lib = store.get_library(job.library).await.unwrap();
    let loaded = server::sessions::load(&lib.body, &job.scenario).unwrap();
    let machine =
        server::sessions::read_machine(stored.state.clone(), stored.iterand.clone(), &[]).unwrap();
    let (next, effects) =
        hpom::transition(&loaded.compiled, &machine, hpom::Event::Proceed).unwrap();
    let t = server::sessions::transition_write(sid, 0, Some(&machine), &next, &effects).unwrap();
    store.commit_transition(t).await.unwrap();
    store.close().await;
    let app = spawn_on(&db, |_| {}).await;
    let start = Instant::now();
    let s = loop {
        let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
        if s["status"] != "running" {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "not resumed: {s}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(s["stage"], "coarse_behaviors", "{s}");
    assert_eq!(s["status"], "waiting_operator");
    assert_eq!(s["revision"], 2);
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    app.stop().await;
}

#[tokio::test]
async fn the_curl_script_drives_ce4_to_accepted() {
    let have = |cmd: &str| {
        std::process::Command::new(cmd)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !have("curl") || !have("jq") {
        eprintln!("skipped: tests/curl/ce4-session.sh needs curl and jq on PATH");
        return;
    }
    let script = root().join("tests/curl/ce4-session.sh");
    let app = spawn_app().await;
    let base = app.base.clone();
    let out = tokio::task::spawn_blocking(move || {
        std::process::Command::new("bash")
            .arg(script)
            .arg(base)
            .output()
            .unwrap()
    })
    .await
    .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "script failed: {stdout}\n{stderr}");
    assert!(
        stdout.starts_with("seq,start,end,behavior_id,name,params,stem,bytes,package,window\n"),
        "{stdout}"
    );
    // The session id is the last line, and that session was accepted.
    let id = stdout.lines().last().unwrap();
    let s = app.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(s.status, StatusCode::OK, "{}", s.text);
    assert_eq!(s.body["stage"], "accepted");
    assert!(stdout.lines().count() > 2);
    // The operator's stage-2 edit is in the accepted behaviors.
    assert!(stderr.contains("trial_shots = 1"), "{stderr}");
    assert!(stderr.contains("consistent=true"), "{stderr}");
    // Signed, reported, planned again from the report: the last sequence is unsigned.
    assert!(stderr.contains("signed off by flight director"), "{stderr}");
    assert!(stderr.contains("uplink: 4 packages"), "{stderr}");
    assert!(stderr.contains("telemetry at "), "{stderr}");
    assert!(stderr.contains("state energy: the charge"), "{stderr}");
    assert!(stderr.contains("unsigned"), "{stderr}");
    let cmds = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    assert_eq!(cmds.body["signed"], false);
    let csv = stdout
        .lines()
        .take(stdout.lines().count() - 1)
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    assert_eq!(cmds.body["sha256"], hpom::run::sha256_hex(csv.as_bytes()));
    app.stop().await;
}

/// The short-window scenario: the chosen option does not fit the window, the session waits
/// for revision with the reason; accepting is refused (no fine plan); the operator revises
/// back to stage 1, takes the suggested option, and the session is accepted. Sessions made
/// with `POST /api/v1/sessions`.
#[tokio::test]
async fn revise_after_an_infeasible_option_then_accepted() {
    let app = spawn_app().await;
    create_library(&app, "yutu2", "1").await;
    let sc: Value =
        serde_json::from_str(&read("tests/scenarios/ce4-yutu2/short-window.json")).unwrap();
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "yutu2", "version": "1"}, "scenario": sc}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let job = r.body["id"].as_str().unwrap();
    let r = app.post("/api/v1/sessions", &json!({"job_id": job})).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let id = r.body["id"].as_str().unwrap().to_string();
    let s = until_revision(&app, &id).await;
    assert_eq!(s["stage"], "awaiting_revision", "{s}");
    // No fine plan: accept is not offered (and refused if sent anyway).
    assert_eq!(s["waiting_for"]["actions"], json!(["revise", "cancel"]));
    assert_eq!(s["state"]["has_fine_plan"], false);
    let suggestion = s["state"]["infeasibility"]["reasons"][0]["suggestion"]
        .as_str()
        .unwrap()
        .to_string();
    let option = suggestion.split('\'').nth(1).unwrap().to_string();
    let r = act(&app, &id, &s["revision"], json!({"type": "accept"})).await;
    assert_problem(&r, StatusCode::CONFLICT, "not_allowed_in_awaiting_revision");
    let r = act(
        &app,
        &id,
        &s["revision"],
        json!({"type": "revise", "to": "operation_planning"}),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["stage"], "operation_planning");
    let r = act(
        &app,
        &id,
        &r.body["revision"],
        json!({"type": "choose_option", "operation": 1, "option": option}),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    // The failed iteration kept its own number; the accepted one came after it.
    let its = app.get(&format!("/api/v1/sessions/{id}/iterations")).await;
    assert!(
        its.body["items"].as_array().unwrap().len() >= 2,
        "{}",
        its.text
    );
    app.stop().await;
}

#[tokio::test]
async fn operators_edit_operations_and_behaviors_with_checked_values() {
    let app = spawn_app().await;
    let id = ce4_session(&app).await;
    // Stage 1: a waypoint the scenario's map lacks is a 422 naming the field.
    let r = act(
        &app,
        &id,
        &json!(0),
        json!({"type": "set_operations", "operations": [
            {"operation": "ttc_entry"},
            {"operation": "perception_at", "params": {"site": "Atlantis"}},
        ]}),
    )
    .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_operations");
    assert_eq!(
        r.body["details"]["errors"][0]["path"], "/event/operations/1/params/site",
        "{}",
        r.text
    );
    // Nothing was committed: still revision 0.
    let s = app.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(s.body["revision"], 0);
    let r = act(
        &app,
        &id,
        &json!(0),
        json!({"type": "set_operations", "operations": [
            {"operation": "ttc_entry"},
            {"operation": "perception_at", "option": "standard", "params": {"site": "S1"}},
            {"operation": "ttc_exit"},
        ]}),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["revision"], 1);
    let ops = r.body["state"]["operations"]["operations"]
        .as_array()
        .unwrap();
    assert_eq!(ops.len(), 3);
    let r = act(&app, &id, &json!(1), json!({"type": "advance"})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    // Stage 2 once the behaviors are made.
    let start = Instant::now();
    let s = loop {
        let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
        if s["status"] == "waiting_operator" {
            break s;
        }
        assert!(start.elapsed() < Duration::from_secs(30), "{s}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(s["stage"], "coarse_behaviors");
    let actions = s["waiting_for"]["actions"].as_array().unwrap();
    assert!(actions.contains(&json!("set_branch")), "{actions:?}");
    let perceive = s["state"]["behaviors"]["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["behavior"] == "perceive")
        .unwrap()["id"]
        .clone();
    let r = act(
        &app,
        &id,
        &s["revision"],
        json!({"type": "set_branch", "behavior": perceive, "name": "trial_shots", "value": 2}),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let b = r.body["state"]["behaviors"]["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["id"] == perceive)
        .unwrap()
        .clone();
    assert_eq!(b["branches"]["trial_shots"], 2, "{b}");
    let r2 = act(
        &app,
        &id,
        &r.body["revision"],
        json!({"type": "set_behavior_parameter", "behavior": perceive, "name": "no_such", "value": 1}),
    )
    .await;
    assert_problem(&r2, StatusCode::CONFLICT, "not_allowed_in_coarse_behaviors");
    assert!(
        r2.body["message"]
            .as_str()
            .unwrap()
            .contains("no parameter 'no_such'"),
        "{}",
        r2.text
    );
    let s = drive(&app, &id, Duration::from_secs(120)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
}

#[tokio::test]
async fn a_jobs_sessions_are_listed_newest_first_in_pages() {
    let app = spawn_app().await;
    let first = ce4_session(&app).await;
    let job = app.get(&format!("/api/v1/sessions/{first}")).await.body["job_id"]
        .as_str()
        .unwrap()
        .to_string();
    let second = app
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await
        .body["id"]
        .as_str()
        .unwrap()
        .to_string();
    let r = app
        .get(&format!("/api/v1/jobs/{job}/sessions?limit=1"))
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["items"][0]["id"], second.as_str());
    assert_eq!(r.body["items"][0]["stage"], "operation_planning");
    let next = r.body["next"].as_str().unwrap().to_string();
    let r = app
        .get(&format!(
            "/api/v1/jobs/{job}/sessions?limit=1&before={next}"
        ))
        .await;
    assert_eq!(r.body["items"][0]["id"], first.as_str());
    assert!(r.body["next"].is_null(), "{}", r.text);
    let r = app
        .get("/api/v1/jobs/01a26c92-3e72-7607-8b14-d6631dffe05d/sessions")
        .await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
}

/// A session that used to end `failed` (the path planner finds no way to a waypoint) waits
/// for revision with a refused finding naming the move, its procedure and time; dropping
/// the drive in a revision leads to acceptance.
#[tokio::test]
async fn a_refused_stage_waits_for_revision_and_the_revision_is_accepted() {
    let app = spawn_app().await;
    let sc: Value =
        serde_json::from_str(&read("tests/scenarios/ce4-yutu2/unreachable-waypoint.json")).unwrap();
    let id = session_for(
        &app,
        sc.clone(),
        json!({"timeout_seconds": 60, "first_only": true}),
    )
    .await;
    let s = until_revision(&app, &id).await;
    assert_eq!(s["stage"], "awaiting_revision", "{s}");
    let reason = &s["state"]["infeasibility"]["reasons"][0];
    assert_eq!(reason["kind"], "refused", "{reason}");
    assert_eq!(reason["refusal"]["behavior_id"], "b11", "{reason}");
    assert_eq!(reason["refusal"]["procedure"], "path_planner", "{reason}");
    assert_eq!(reason["refusal"]["stage"], 4, "{reason}");
    let r = act(
        &app,
        &id,
        &s["revision"],
        json!({"type": "revise", "to": "operation_planning"}),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    // The revision: the drive to the crater rim and the perception there are dropped.
    let mut ops = sc["operations"].as_array().unwrap().clone();
    ops.retain(|o| !o.to_string().contains("crater_rim"));
    let r = act(
        &app,
        &id,
        &r.body["revision"],
        json!({"type": "set_operations", "operations": ops}),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    app.stop().await;
}
