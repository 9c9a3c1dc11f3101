//! `POST /api/v1/sessions/{id}/compare`: every option compared for the session's operations,
//! stored with the session, refused on a stale revision or at a stage that is not 1 or
//! awaiting revision; a row's option is then chosen with `choose_option`.

use crate::helpers::*;
use crate::sessions::session_for;
use reqwest::StatusCode;
use serde_json::{Value, json};

fn short_window() -> Value {
    serde_json::from_str(&read("tests/scenarios/ce4-yutu2/short-window.json")).unwrap()
}

#[tokio::test]
async fn compare_short_window_refuses_full_panorama_accepts_quick_and_is_stored() {
    let app = spawn_app().await;
    let id = session_for(
        &app,
        short_window(),
        json!({"timeout_seconds": 60, "first_only": true}),
    )
    .await;
    let path = format!("/api/v1/sessions/{id}/compare");

    // Nothing compared yet.
    let r = app.get(&path).await;
    assert_problem(&r, StatusCode::CONFLICT, "no_comparison");

    // A stale revision is refused like an action.
    let r = app.post(&path, &json!({"revision": 7})).await;
    assert_problem(&r, StatusCode::CONFLICT, "stale_revision");

    let r = app.post(&path, &json!({"revision": 0})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["revision"], 0);
    let rows = r.body["rows"].as_array().unwrap().clone();
    assert_eq!(rows.len(), 4, "{}", r.text);
    let get = |o: &str| {
        rows.iter()
            .find(|row| row["operation"] == 2 && row["option"] == o)
            .unwrap()
            .clone()
    };
    let full = get("full_panorama");
    assert_eq!(full["current"], true);
    assert_eq!(full["outcome"], "awaiting_revision");
    assert!(full["explanation"].as_str().unwrap().contains("window 0"));
    let quick = get("quick");
    assert_eq!(quick["outcome"], "accepted");
    assert!(quick["explanation"].is_null());
    assert!(quick["makespan_s"].as_f64().unwrap() > 0.0);

    // Stored with the session.
    let r = app.get(&path).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["rows"].as_array().unwrap().len(), 4);
    assert_eq!(r.body["revision"], 0);

    // Picking the row is `choose_option` with the shown revision (0-based operation).
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/actions"),
            &json!({"revision": 0, "event": {"type": "choose_option",
                "operation": quick["operation"].as_u64().unwrap() - 1, "option": "quick"}}),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["revision"], 1);

    // The comparison now runs the session's operations: quick is the current choice.
    let r = app.post(&path, &json!({"revision": 1})).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let cur: Vec<&Value> = r.body["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|row| row["current"] == true)
        .collect();
    assert_eq!(cur.len(), 1);
    assert_eq!(cur[0]["option"], "quick");
    assert_eq!(cur[0]["outcome"], "accepted");

    // Not at stage 2.
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/actions"),
            &json!({"revision": 1, "event": {"type": "proceed"}}),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    // Wait for stage 2 to be computed, then compare at its revision.
    let start = std::time::Instant::now();
    let rev = loop {
        let s = app.get(&format!("/api/v1/sessions/{id}")).await;
        if s.body["stage"] == "coarse_behaviors" && s.body["status"] == "waiting_operator" {
            break s.body["revision"].clone();
        }
        assert!(start.elapsed().as_secs() < 30, "{}", s.text);
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    };
    let r = app.post(&path, &json!({"revision": rev})).await;
    assert_problem(&r, StatusCode::CONFLICT, "compare_not_allowed");
    app.stop().await;
}
