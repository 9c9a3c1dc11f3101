//! Planning runs with `planner` / `portfolio` in their limits: the fake outside planners of
//! `tests/planners/` (a broken plan, an invalid one, one that hangs) next to ours.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::sync::Arc;
use std::time::Duration;

/// `tests/planners/fake.toml` with its variables filled in (the test process cannot set
/// environment variables for the server it runs in-process).
fn fake_planners(pid_file: &std::path::Path) -> portfolio::PlannersFile {
    let dir = root().join("tests/planners");
    let text = read("tests/planners/fake.toml")
        .replace("${HPOM_FAKE_PLANNERS}", &dir.to_string_lossy())
        .replace("${HPOM_FAKE_PID_FILE}", &pid_file.to_string_lossy());
    portfolio::PlannersFile::parse(&dir.join("fake.toml"), &text).unwrap()
}

fn member<'a>(result: &'a Value, name: &str) -> &'a Value {
    result["planners"]
        .as_array()
        .and_then(|m| m.iter().find(|m| m["name"] == name))
        .unwrap_or_else(|| panic!("no member {name} in {result}"))
}

#[tokio::test]
async fn a_portfolio_run_keeps_the_validated_plan_and_blames_the_others() {
    let pid = std::env::temp_dir().join(format!("hpom-api-sleepy-{}.pid", std::process::id()));
    let file = fake_planners(&pid);
    let app = spawn_with(move |c| c.planners = Arc::new(file)).await;
    let id = app
        .submit(
            &rover_domain(),
            &rover_problem("p01"),
            json!({"timeout_seconds": 5, "first_only": true,
                   "portfolio": ["hpom", "invalid", "broken"]}),
        )
        .await;
    let run = app.wait_finished(&id, Duration::from_secs(30)).await;
    assert_eq!(run["status"], "solved", "{run}");
    let result = &run["result"];
    assert_eq!(result["planner"], "hpom", "{result}");
    assert_eq!(result["value"], 86.001);
    assert_eq!(member(result, "hpom")["outcome"], "valid");
    let invalid = member(result, "invalid");
    assert_eq!(invalid["outcome"], "invalid", "{invalid}");
    assert!(
        invalid["reason"]
            .as_str()
            .is_some_and(|r| r.contains("at 50.002: (downlink yutu2)")),
        "{invalid}"
    );
    assert_eq!(member(result, "broken")["outcome"], "malformed");
    assert!(
        !result["plan"]
            .as_str()
            .is_some_and(|p| p.contains("50.002")),
        "{result}"
    );

    // An outside planner alone with a broken plan: no plan, its fault on record.
    let id = app
        .submit(
            &rover_domain(),
            &rover_problem("p01"),
            json!({"timeout_seconds": 5, "planner": "invalid"}),
        )
        .await;
    let run = app.wait_finished(&id, Duration::from_secs(30)).await;
    assert_eq!(run["status"], "no_plan", "{run}");
    assert_eq!(member(&run["result"], "invalid")["outcome"], "invalid");

    // Names are checked when the run is submitted.
    for limits in [
        json!({"planner": "nope"}),
        json!({"planner": "good", "portfolio": ["hpom"]}),
        json!({"portfolio": []}),
    ] {
        let r = app
            .post(
                "/api/v1/plan",
                &json!({"domain": rover_domain(), "problem": rover_problem("p01"),
                        "limits": limits}),
            )
            .await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_limits");
    }
    app.stop().await;
}

#[tokio::test]
async fn cancelling_a_portfolio_run_kills_its_outside_planners() {
    let pid = std::env::temp_dir().join(format!("hpom-api-cancel-{}.pid", std::process::id()));
    let _ = std::fs::remove_file(&pid);
    let file = fake_planners(&pid);
    let app = spawn_with(move |c| c.planners = Arc::new(file)).await;
    let id = app
        .submit(
            &rover_domain(),
            &rover_problem("p01"),
            json!({"timeout_seconds": 120, "planner": "sleepy"}),
        )
        .await;
    app.wait_run(&id, Duration::from_secs(30), |r| r["status"] == "running")
        .await;
    // Wait for the planner's child to exist.
    let mut child = String::new();
    for _ in 0..200 {
        child = std::fs::read_to_string(&pid).unwrap_or_default();
        if !child.trim().is_empty() {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(!child.trim().is_empty(), "the fake planner did not start");
    let r = app.delete(&format!("/api/v1/plan/{id}")).await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
    let run = app.wait_finished(&id, Duration::from_secs(10)).await;
    assert_eq!(run["status"], "cancelled", "{run}");
    assert_eq!(member(&run["result"], "sleepy")["outcome"], "cancelled");
    let stat = std::path::PathBuf::from(format!("/proc/{}/stat", child.trim()));
    let mut gone = false;
    for _ in 0..50 {
        gone = std::fs::read_to_string(&stat).map_or(true, |s| s.contains(") Z "));
        if gone {
            break;
        }
        tokio::time::sleep(Duration::from_millis(40)).await;
    }
    assert!(
        gone,
        "the planner's child {} is still running",
        child.trim()
    );
    app.stop().await;
}

/// Waits until a session is in a stage where it stops (finished or failed), driving it
/// with the defaults.
async fn drive_to_end(app: &TestApp, id: &str) -> Value {
    let start = std::time::Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(240),
            "session {id} did not end"
        );
        let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
        match s["status"].as_str() {
            Some("finished") | Some("failed") => return s,
            Some("running") => tokio::time::sleep(Duration::from_millis(50)).await,
            _ => {
                let event = if s["stage"] == "awaiting_revision" {
                    json!({"type": "accept"})
                } else {
                    json!({"type": "advance"})
                };
                let r = app
                    .post(
                        &format!("/api/v1/sessions/{id}/actions"),
                        &json!({"revision": s["revision"], "event": event}),
                    )
                    .await;
                assert_eq!(r.status, StatusCode::OK, "{}", r.text);
            }
        }
    }
}

#[tokio::test]
async fn session_stage_6_plans_with_the_jobs_portfolio() {
    let pid = std::env::temp_dir().join(format!("hpom-api-stage6-{}.pid", std::process::id()));
    let file = fake_planners(&pid);
    let app = spawn_with(move |c| c.planners = Arc::new(file)).await;
    // Ours and a broken outside planner: the session plans with ours and is accepted.
    let id = crate::sessions::session_for(
        &app,
        ce4_scenario(),
        json!({"timeout_seconds": 60, "first_only": true, "portfolio": ["broken", "hpom"]}),
    )
    .await;
    let s = drive_to_end(&app, &id).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    app.stop().await;
    // An outside planner alone whose plan is invalid for the CE-4 task: stage 6 fails and
    // says whose fault it is.
    let file = fake_planners(&pid);
    let app = spawn_with(move |c| c.planners = Arc::new(file)).await;
    let id = crate::sessions::session_for(
        &app,
        ce4_scenario(),
        json!({"timeout_seconds": 10, "planner": "invalid"}),
    )
    .await;
    let s = drive_to_end(&app, &id).await;
    let error = s["last_error"].to_string();
    assert!(
        error.contains(
            "no planner of invalid found a valid plan: invalid: invalid plan (its fault)"
        ),
        "{s}"
    );
    // A job naming an unknown planner is refused.
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "yutu2", "version": "1"}, "name": "x",
                    "scenario": ce4_scenario(), "limits": {"planner": "nope"}}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_limits");
    app.stop().await;
}
