//! Direct planning: submission to result, PDDL faults, cancellation, the queue.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::json;
use std::time::Duration;

#[tokio::test]
async fn a_small_problem_from_submission_to_validated_result() {
    let app = spawn_app().await;
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": rover_domain(), "problem": rover_problem("p01"),
                    "limits": {"timeout_seconds": 20}}),
        )
        .await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
    let id = r.body["id"].as_str().unwrap().to_string();
    assert_eq!(r.headers["location"], format!("/api/v1/plan/{id}").as_str());
    assert!(matches!(
        r.body["status"].as_str(),
        Some("queued" | "running")
    ));
    assert_eq!(
        r.body["links"]["events"],
        format!("/api/v1/plan/{id}/events")
    );
    let run = app.wait_finished(&id, Duration::from_secs(30)).await;
    assert_eq!(run["status"], "solved", "{run}");
    assert_eq!(run["attempts"], 1);
    assert!(run["started_at"].is_string() && run["finished_at"].is_string());
    let result = &run["result"];
    assert_eq!(result["value"], 86.001);
    assert_eq!(result["steps"], 3);
    let plan = result["plan"].as_str().unwrap();
    assert!(plan.contains("(downlink yutu2) [20.000]"), "{plan}");
    // The plan it returned validates.
    let v = app
        .post(
            "/api/v1/validate",
            &json!({"domain": rover_domain(), "problem": rover_problem("p01"), "plan": plan}),
        )
        .await;
    assert_eq!(v.body["valid"], true, "{}", v.text);
    // It is listed.
    let list = app.get("/api/v1/plan").await;
    assert_eq!(list.body["items"][0]["id"], id.as_str());
    assert_eq!(list.body["items"][0]["status"], "solved");
    // Finished runs cannot be cancelled.
    let r = app.delete(&format!("/api/v1/plan/{id}")).await;
    assert_problem(&r, StatusCode::CONFLICT, "run_finished");
    app.stop().await;
}

#[tokio::test]
async fn unsolvable_and_unreachable_problems() {
    let app = spawn_app().await;
    let a = app
        .submit(
            &rover_domain(),
            &rover_problem("p03-unreachable"),
            json!({}),
        )
        .await;
    let b = app
        .submit(&rover_domain(), &rover_problem("p04-low-energy"), json!({}))
        .await;
    for id in [a, b] {
        let run = app.wait_finished(&id, Duration::from_secs(30)).await;
        assert_eq!(run["status"], "unsolvable", "{run}");
        assert!(
            run["result"]["reason"]
                .as_str()
                .is_some_and(|r| !r.is_empty())
        );
    }
    app.stop().await;
}

#[tokio::test]
async fn pddl_faults_keep_file_line_and_column() {
    let app = spawn_app().await;
    let domain = rover_domain().replace("(at ?r ?from)))", "(at ?r ?frm)))");
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": domain, "problem": rover_problem("p01")}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pddl");
    let d = &r.body["details"]["diagnostics"][0];
    assert_eq!(d["file"], "domain.pddl");
    let line = d["line"].as_u64().unwrap();
    assert!(line > 1, "{d}");
    let text = d["text"].as_str().unwrap();
    assert!(
        text.starts_with(&format!("domain.pddl:{line}:{}: ", d["column"])),
        "{text}"
    );
    assert!(
        r.body["message"]
            .as_str()
            .unwrap()
            .starts_with("domain.pddl:")
    );
    // A syntax error in the problem.
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": rover_domain(), "problem": "(define (problem x)\n  (:domain rover-comm)\n  (:init (at yutu2 s1)"}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pddl");
    assert_eq!(r.body["details"]["diagnostics"][0]["file"], "problem.pddl");
    // A problem for another domain's objects: checked against the domain.
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": rover_domain(),
                    "problem": rover_problem("p01").replace("(at yutu2 s1)", "(at mars s1)")}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pddl");
    assert_eq!(r.body["details"]["diagnostics"][0]["file"], "problem.pddl");
    // Nothing was queued.
    assert_eq!(app.get("/api/v1/plan").await.body["items"], json!([]));
    // Limits are checked.
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": rover_domain(), "problem": rover_problem("p01"),
                    "limits": {"timeout_seconds": 601}}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_limits");
    app.stop().await;
}

#[tokio::test]
async fn cancelling_running_and_queued_runs() {
    let app = spawn_app().await; // one solver
    let (domain, problem) = holes();
    let long = app
        .submit(&domain, &problem, json!({"timeout_seconds": 120}))
        .await;
    app.wait_run(&long, Duration::from_secs(30), |r| r["status"] == "running")
        .await;
    // The only solver is busy: the next run waits in the queue.
    let waiting = app
        .submit(&rover_domain(), &rover_problem("p01"), json!({}))
        .await;
    let r = app.get(&format!("/api/v1/plan/{waiting}")).await;
    assert_eq!(r.body["status"], "queued");
    let r = app.get("/readyz").await;
    assert_eq!(
        (r.body["queued"].as_u64(), r.body["running"].as_u64()),
        (Some(1), Some(1))
    );
    // Cancelling a queued run is immediate.
    let r = app.delete(&format!("/api/v1/plan/{waiting}")).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["status"], "cancelled");
    // Progress is reported while solving.
    let run = app
        .wait_run(&long, Duration::from_secs(30), |r| {
            r["progress"].is_object()
        })
        .await;
    assert!(run["progress"]["expanded"].as_u64().is_some(), "{run}");
    // Cancelling a running run asks its solver to stop.
    let r = app.delete(&format!("/api/v1/plan/{long}")).await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
    assert_eq!(r.body["cancel_requested"], true);
    let run = app.wait_finished(&long, Duration::from_secs(20)).await;
    assert_eq!(run["status"], "cancelled", "{run}");
    assert_eq!(run["result"]["stopped"], "cancelled");
    // The skipped run was never started.
    let r = app.get(&format!("/api/v1/plan/{waiting}")).await;
    assert_eq!(
        (r.body["status"].as_str(), r.body["attempts"].as_i64()),
        (Some("cancelled"), Some(0))
    );
    app.stop().await;
}

#[tokio::test]
async fn a_full_queue_answers_503() {
    let app = spawn_with(|c| c.max_queued = 1).await;
    let (domain, problem) = holes();
    let first = app
        .submit(&domain, &problem, json!({"timeout_seconds": 60}))
        .await;
    app.wait_run(&first, Duration::from_secs(30), |r| {
        r["status"] == "running"
    })
    .await;
    let second = app
        .submit(&domain, &problem, json!({"timeout_seconds": 60}))
        .await;
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": domain, "problem": problem}),
        )
        .await;
    assert_problem(&r, StatusCode::SERVICE_UNAVAILABLE, "queue_full");
    assert!(r.headers.get("retry-after").is_some());
    for id in [&second, &first] {
        app.delete(&format!("/api/v1/plan/{id}")).await;
    }
    app.wait_finished(&first, Duration::from_secs(20)).await;
    app.stop().await;
}
