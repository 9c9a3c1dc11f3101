//! The execution loop over HTTP: sign-off with the hash of the served bytes, telemetry
//! within and beyond tolerance, refused reports, roles, and a `kill -9` between a report
//! and the end of its planning round.

use crate::helpers::*;
use crate::sessions::{ce4_session, drive};
use reqwest::StatusCode;
use serde_json::{Value, json};

use std::time::Duration;

fn sha256_hex(bytes: &[u8]) -> String {
    hpom::run::sha256_hex(bytes)
}

/// The fine plan's behavior `id` of the session's current iteration, from its timeline.
async fn planned(app: &TestApp, id: &str, behavior: &str) -> Value {
    let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
    let n = s["iteration"].as_i64().unwrap();
    let t = app
        .get(&format!("/api/v1/sessions/{id}/iterations/{n}/timeline"))
        .await;
    assert_eq!(t.status, StatusCode::OK, "{}", t.text);
    t.body["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["id"] == behavior)
        .cloned()
        .unwrap()
}

async fn revision(app: &TestApp, id: &str) -> i64 {
    app.get(&format!("/api/v1/sessions/{id}")).await.body["revision"]
        .as_i64()
        .unwrap()
}

#[tokio::test]
async fn sign_off_then_telemetry_beyond_tolerance_replans_and_unsigns() {
    let app = spawn_app().await;
    let id = ce4_session(&app).await;
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let hash = served_hash(&app, &id).await;
    sign_off_at(&app, &id, &s, &hash).await;
    let at = telemetry_beyond_tolerance(&app, &id).await;
    let s = replan_with_the_quick_option(&app, &id).await;
    new_plan_is_unsigned(&app, &id, &hash).await;
    timeline_after_the_report(&app, &id, &s, &at).await;
    // The history keeps the first sign-off, and the log has the report.
    let full = app
        .get(&format!("/api/v1/sessions/{id}?view=full"))
        .await
        .body;
    assert_eq!(full["state"]["signoffs"].as_array().unwrap().len(), 1);
    assert_eq!(
        full["state"]["reconciliations"].as_array().unwrap().len(),
        1
    );
    app.stop().await;
}

/// The served bytes, their hash in both views, and the same hash from `hpom run`.
async fn served_hash(app: &TestApp, id: &str) -> String {
    // The served bytes and their hash.
    let csv = app
        .get(&format!("/api/v1/sessions/{id}/commands.csv"))
        .await;
    assert_eq!(csv.status, StatusCode::OK);
    let hash = sha256_hex(csv.text.as_bytes());
    assert_eq!(csv.headers["x-plan-sha256"].to_str().unwrap(), hash);
    let cmds = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    assert_eq!(cmds.headers["x-plan-sha256"].to_str().unwrap(), hash);
    assert_eq!(cmds.body["sha256"], hash);
    assert_eq!(cmds.body["signed"], false);
    // `hpom run` of the same scenario prints the same hash (the same plan, the same bytes).
    let (lib, sc) = hpom::load(
        &read("tests/scenarios/ce4-yutu2/library.json"),
        &read("tests/scenarios/ce4-yutu2/scenario.json"),
        &hpom::Registry::builtin(),
    )
    .unwrap();
    let local = hpom::run_with_budget(&lib, &sc, &hpom::Registry::builtin()).unwrap();
    let job = hpom::expand::job_of(&lib.library, &sc);
    assert_eq!(
        hpom::output(&job, &local).commands_sha256.as_deref(),
        Some(hash.as_str())
    );
    hash
}

/// A stale revision and an empty name are refused, then the sign-off is recorded.
async fn sign_off_at(app: &TestApp, id: &str, s: &Value, hash: &str) {
    // A stale revision is refused, then the sign-off is recorded.
    let rev = s["revision"].as_i64().unwrap();
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/signoff"),
            &json!({"revision": rev - 1, "by": "FD Wu"}),
        )
        .await;
    assert_problem(&r, StatusCode::CONFLICT, "stale_revision");
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/signoff"),
            &json!({"revision": rev, "by": "  "}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_signoff");
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/signoff"),
            &json!({"revision": rev, "by": "FD Wu"}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    assert_eq!(r.body["sha256"], hash);
    assert_eq!(r.body["by"], "FD Wu");
    assert_eq!(r.body["revision"], rev + 1);
    assert_eq!(r.body["iteration"], s["iteration"]);
    assert!(r.body["signed_at"].as_str().unwrap().ends_with('Z'));
    let cmds = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    assert_eq!(cmds.body["signed"], true);
    assert_eq!(cmds.body["signed_by"], "FD Wu");
    assert_eq!(cmds.body["signed_at"], r.body["signed_at"]);
    // No telemetry yet.
    let none = app
        .get(&format!("/api/v1/sessions/{id}/reconciliation"))
        .await;
    assert_problem(&none, StatusCode::CONFLICT, "no_telemetry");
}

/// Telemetry at the end of b04 with 35 % replans; returns the report's time.
async fn telemetry_beyond_tolerance(app: &TestApp, id: &str) -> String {
    // Telemetry at the end of b04 with 35 % (the plan predicts about 75 %): no charge sized
    // to what the rest needs fits window 0 from there.
    let b04 = planned(app, id, "b04").await;
    let at = b04["end"].as_str().unwrap().to_string();
    let rev = revision(app, id).await;
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/telemetry"),
            &json!({"revision": rev, "at": at, "completed": ["b01", "b02", "b03", "b04"],
                    "energy": 35, "position": "S2"}),
        )
        .await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
    let rec = &r.body["reconciliation"];
    assert_eq!(rec["replanned"], true);
    let energy = rec["findings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["item"] == "state" && f["field"] == "energy")
        .unwrap();
    assert_eq!(energy["beyond_tolerance"], true);
    let predicted = energy["predicted"].as_f64().unwrap();
    assert!((70.0..80.0).contains(&predicted), "{predicted}");
    assert_eq!(energy["actual"], 35.0);
    let got = app
        .get(&format!("/api/v1/sessions/{id}/reconciliation"))
        .await;
    assert_eq!(got.status, StatusCode::OK);
    at
}

/// The round from the report waits for revision; the quicker option at S3 is accepted.
async fn replan_with_the_quick_option(app: &TestApp, id: &str) -> Value {
    // The round from the report: window 0 cannot hold the longer charge, so it waits for
    // revision (the explanation counts the charge); the quicker option at S3 fits.
    let s = drive_until_waiting(app, id).await;
    assert_eq!(s["stage"], "awaiting_revision", "{s}");
    let rev = s["revision"].as_i64().unwrap();
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/actions"),
            &json!({"revision": rev, "event": {"type": "revise", "to": "operation_planning"}}),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/actions"),
            &json!({"revision": rev + 1, "event": {"type": "choose_option", "operation": 5, "option": "quick"}}),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let s = drive(app, id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    s
}

/// The old hash no longer matches what is served; the new plan is unsigned.
async fn new_plan_is_unsigned(app: &TestApp, id: &str, hash: &str) {
    let csv = app
        .get(&format!("/api/v1/sessions/{id}/commands.csv"))
        .await;
    let new_hash = sha256_hex(csv.text.as_bytes());
    assert_ne!(new_hash, hash);
    assert_eq!(csv.headers["x-plan-sha256"].to_str().unwrap(), new_hash);
    assert!(
        !csv.text.contains(",b04,"),
        "done behaviors are not commanded again"
    );
    let cmds = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    assert_eq!(cmds.body["signed"], false);
    assert!(cmds.body["signed_by"].is_null());
}

/// The timeline shows the done behaviors as done, the rest at or after the report.
async fn timeline_after_the_report(app: &TestApp, id: &str, s: &Value, at: &str) {
    let n = s["iteration"].as_i64().unwrap();
    let t = app
        .get(&format!("/api/v1/sessions/{id}/iterations/{n}/timeline"))
        .await
        .body;
    let behaviors = t["behaviors"].as_array().unwrap();
    let at_s = hpom::time::Utc::parse(at).unwrap().0;
    let mut first_rest = None;
    for b in behaviors {
        let done = ["b01", "b02", "b03", "b04"].contains(&b["id"].as_str().unwrap());
        assert_eq!(b["done"], done, "{b}");
        if !done {
            let start = hpom::time::Utc::parse(b["start"].as_str().unwrap())
                .unwrap()
                .0;
            assert!(start >= at_s - 1e-6, "{b}");
            first_rest.get_or_insert(b.clone());
        }
    }
    let first = first_rest.unwrap();
    assert_eq!(first["behavior"], "charge", "{first}");
    assert_eq!(first["inserted"], true);
    assert!(
        (first["energy_start"].as_f64().unwrap() - 35.0).abs() < 1.0,
        "{first}"
    );
}

/// Polls until the session waits for the operator or finishes.
async fn drive_until_waiting(app: &TestApp, id: &str) -> Value {
    let start = std::time::Instant::now();
    loop {
        assert!(start.elapsed() < Duration::from_secs(240), "still running");
        let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
        if s["status"] != "running" {
            return s;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test]
async fn telemetry_within_tolerance_and_refused_reports_change_nothing() {
    let app = spawn_with_roles().await;
    let op = app.with_key(Some(OPERATOR));
    let viewer = app.with_key(Some(VIEWER));
    let admin = app.with_key(Some(ADMIN));
    let id = ce4_session(&admin).await;
    let s = drive(&op, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let rev = s["revision"].as_i64().unwrap();
    let b04 = planned(&op, &id, "b04").await;
    let at = b04["end"].as_str().unwrap();
    let e = b04["energy_end"].as_f64().unwrap();

    // A viewer may not sign or report.
    let r = viewer
        .post(
            &format!("/api/v1/sessions/{id}/signoff"),
            &json!({"revision": rev, "by": "someone"}),
        )
        .await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    let good = json!({"revision": rev, "at": at, "completed": ["b01", "b02", "b03", "b04"],
                      "energy": e - 1.0, "position": "S2"});
    let r = viewer
        .post(&format!("/api/v1/sessions/{id}/telemetry"), &good)
        .await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");

    // Refused reports name the field, and change nothing.
    let mut unknown = good.clone();
    unknown["completed"] = json!(["b01", "b77"]);
    let mut early = good.clone();
    early["at"] = json!("2019-12-23T00:00:00.000Z");
    let mut order = good.clone();
    order["completed"] = json!(["b02", "b01"]);
    let mut bad_time = good.clone();
    bad_time["at"] = json!("yesterday");
    for (body, path) in [
        (unknown, "/completed/1"),
        (early, "/at"),
        (order, "/completed/1"),
        (bad_time, "/at"),
    ] {
        let r = op
            .post(&format!("/api/v1/sessions/{id}/telemetry"), &body)
            .await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_telemetry");
        assert_eq!(r.body["details"]["errors"][0]["path"], path, "{}", r.text);
        assert_eq!(revision(&op, &id).await, rev, "nothing changed");
    }
    let none = op
        .get(&format!("/api/v1/sessions/{id}/reconciliation"))
        .await;
    assert_problem(&none, StatusCode::CONFLICT, "no_telemetry");

    // Within tolerance: the plan stands and the report says so.
    let before = op.get(&format!("/api/v1/sessions/{id}/commands.csv")).await;
    let r = op
        .post(&format!("/api/v1/sessions/{id}/telemetry"), &good)
        .await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
    assert_eq!(r.body["reconciliation"]["replanned"], false);
    assert_eq!(r.body["stage"], "accepted");
    assert!(
        r.body["reconciliation"]["findings"]
            .as_array()
            .unwrap()
            .iter()
            .all(|f| f["beyond_tolerance"] == false)
    );
    let s = op.get(&format!("/api/v1/sessions/{id}")).await.body;
    assert_eq!(s["stage"], "accepted");
    assert_eq!(s["revision"], rev + 1);
    let after = op.get(&format!("/api/v1/sessions/{id}/commands.csv")).await;
    assert_eq!(before.text, after.text);

    // A session not accepted takes no sign-off.
    let job = s["job_id"].as_str().unwrap();
    let other = op
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    assert_eq!(other.status, StatusCode::CREATED, "{}", other.text);
    let other = other.body["id"].as_str().unwrap();
    let r = op
        .post(
            &format!("/api/v1/sessions/{other}/signoff"),
            &json!({"revision": 0}),
        )
        .await;
    assert_problem(
        &r,
        StatusCode::CONFLICT,
        "not_allowed_in_operation_planning",
    );
    app.stop().await;
}
