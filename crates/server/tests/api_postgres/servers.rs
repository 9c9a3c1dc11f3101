//! Several servers on one PostgreSQL database: sessions walked through two server processes
//! at once, a cancellation and an event stream across them, and one of them `kill -9`-ed
//! while it solves; the other finishes everything, and nothing is lost or done twice.

use crate::helpers::*;
use crate::resume::start_server_with;
use crate::sessions::{session_for, step};
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::collections::BTreeSet;
use std::process::Child;
use std::time::{Duration, Instant};

async fn running_here(app: &TestApp) -> i64 {
    let r = app.get("/readyz").await;
    r.body["running"].as_i64().unwrap_or(0)
}

/// Every event of a finished stream, from the start.
async fn all_events(app: &TestApp, path: &str) -> Vec<(i64, String, Value)> {
    let r = app
        .client
        .get(format!("{}{path}", app.base))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    read_events(r, Duration::from_secs(20), |_| false).await
}

fn kill_9(child: &mut Child) {
    let status = std::process::Command::new("kill")
        .args(["-9", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let _ = child.wait();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_servers_share_the_work_and_one_survives_the_other() {
    let (dir, db) = fresh_db().await;
    let log = dir.path().join("servers.log");
    let (mut first, base_a) = start_server_with(&db, &log, 2);
    let (mut second, base_b) = start_server_with(&db, &log, 2);
    let logs = || std::fs::read_to_string(&log).unwrap_or_default();
    let a = TestApp::remote(&base_a);
    let b = TestApp::remote(&base_b);
    let sessions = sessions_on_both(&a, &b).await;
    let watcher = follow(&base_b, &sessions[0]);
    let (domain, problem) = holes();
    cancel_through_the_other(&a, &b, &domain, &problem, &logs).await;
    let runs = solve_and_step_on_both(&a, &b, &sessions, &domain, &problem).await;
    wait_until_solving(&a, &logs).await;
    kill_9(&mut first);
    b_finishes_everything(&b, &sessions, &runs, &logs).await;
    runs_were_solved_once_or_taken_up(&b, &runs).await;
    sessions_have_one_transition_per_revision(&b, &sessions).await;
    // B's client saw the whole walk of a session A's clients started.
    let seen = watcher.await.unwrap();
    assert!(
        seen.iter()
            .any(|e| e.1 == "stage" && e.2["stage"] == "accepted"),
        "{seen:?}"
    );
    second.kill().ok();
    let _ = second.wait();
}

/// Sessions created on both servers, over one job.
async fn sessions_on_both(a: &TestApp, b: &TestApp) -> Vec<String> {
    // Sessions created on both servers, over one job.
    let limits = json!({"timeout_seconds": 60, "first_only": true});
    let mut sessions = vec![session_for(a, ce4_scenario(), limits.clone()).await];
    let job = a
        .get(&format!("/api/v1/sessions/{}", sessions[0]))
        .await
        .body["job_id"]
        .as_str()
        .unwrap()
        .to_string();
    for i in 0..3 {
        let at = if i % 2 == 0 { b } else { a };
        let r = at
            .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
            .await;
        assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
        sessions.push(r.body["id"].as_str().unwrap().to_string());
    }
    sessions
}

/// A client of B follows a session that A's clients drive.
fn follow(base_b: &str, watched: &str) -> tokio::task::JoinHandle<Vec<(i64, String, Value)>> {
    let b = TestApp::remote(base_b);
    let watched = watched.to_string();
    tokio::spawn(async move {
        let r = b
            .client
            .get(format!("{}/api/v1/sessions/{watched}/events", b.base))
            .send()
            .await
            .unwrap();
        read_events(r, Duration::from_secs(120), |_| false).await
    })
}

/// A cancellation sent to the server that is not solving the run reaches the solver.
async fn cancel_through_the_other(
    a: &TestApp,
    b: &TestApp,
    domain: &str,
    problem: &str,
    logs: &dyn Fn() -> String,
) {
    let long = b
        .submit(domain, problem, json!({"timeout_seconds": 60}))
        .await;
    b.wait_run(&long, Duration::from_secs(30), |r| r["status"] == "running")
        .await;
    let start = Instant::now();
    let solver = loop {
        match (running_here(a).await, running_here(b).await) {
            (1, _) => break a,
            (_, 1) => break b,
            _ => assert!(
                start.elapsed() < Duration::from_secs(10),
                "nobody solves it"
            ),
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let other = if std::ptr::eq(solver, a) { b } else { a };
    let r = other.delete(&format!("/api/v1/plan/{long}")).await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
    let run = other.wait_finished(&long, Duration::from_secs(10)).await;
    assert_eq!(run["status"], "cancelled", "{}", logs());
}

/// Three long solves, then the sessions' first steps through both servers at once.
async fn solve_and_step_on_both(
    a: &TestApp,
    b: &TestApp,
    sessions: &[String],
    domain: &str,
    problem: &str,
) -> [String; 3] {
    // Three long solves, then the sessions' first steps through both servers at once. Which
    // server claims a run is a race (B, woken by its own submission, may take A's as well);
    // with two solvers each, B cannot take all three, so A solves one.
    let runs = [
        a.submit(domain, problem, json!({"timeout_seconds": 6}))
            .await,
        b.submit(domain, problem, json!({"timeout_seconds": 6}))
            .await,
        a.submit(domain, problem, json!({"timeout_seconds": 6}))
            .await,
    ];
    for (i, id) in sessions.iter().enumerate() {
        let at = if i % 2 == 0 { a } else { b };
        // Another client (through the other server) may act on it too.
        let _ = step(at, id, true).await;
    }
    runs
}

/// Waits until A solves a run (it is killed then).
async fn wait_until_solving(a: &TestApp, logs: &dyn Fn() -> String) {
    let start = Instant::now();
    while running_here(a).await == 0 {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "A never solved: {}",
            logs()
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// B finishes everything: A's leases lapse (2 s) and B takes its work up.
async fn b_finishes_everything(
    b: &TestApp,
    sessions: &[String],
    runs: &[String],
    logs: &dyn Fn() -> String,
) {
    let start = Instant::now();
    let mut open: Vec<&String> = sessions.iter().collect();
    while !open.is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "sessions not finished: {open:?}\n{}",
            logs()
        );
        let mut still = Vec::new();
        for id in open {
            if step(b, id, true).await.is_ok() {
                still.push(id);
            }
        }
        open = still;
    }
    for id in runs {
        b.wait_finished(id, Duration::from_secs(60)).await;
    }
}

/// Nothing lost, nothing twice: each run solved once, or once more after the kill.
async fn runs_were_solved_once_or_taken_up(b: &TestApp, runs: &[String]) {
    let mut retried = 0;
    for id in runs {
        let run = b.get(&format!("/api/v1/plan/{id}")).await.body;
        assert_eq!(run["status"], "no_plan", "{run}");
        let statuses: Vec<String> = all_events(b, &format!("/api/v1/plan/{id}/events"))
            .await
            .into_iter()
            .filter(|e| e.1 == "status")
            .map(|e| e.2["status"].as_str().unwrap_or("").to_string())
            .collect();
        let attempts = run["attempts"].as_i64().unwrap();
        let expected: Vec<&str> = if attempts == 1 {
            vec!["queued", "running", "no_plan"]
        } else {
            retried += 1;
            vec!["queued", "running", "queued", "running", "no_plan"]
        };
        assert_eq!(statuses, expected, "run {id}");
    }
    assert!(retried >= 1, "the killed server's solve was taken up again");
}

/// Every session accepted, its events gap-free, each revision reached once.
async fn sessions_have_one_transition_per_revision(b: &TestApp, sessions: &[String]) {
    for id in sessions {
        let s = b.get(&format!("/api/v1/sessions/{id}")).await.body;
        assert_eq!(s["stage"], "accepted", "{s}");
        let events = all_events(b, &format!("/api/v1/sessions/{id}/events")).await;
        let seqs: Vec<i64> = events.iter().map(|e| e.0).collect();
        assert_eq!(
            seqs,
            (1..=seqs.len() as i64).collect::<Vec<_>>(),
            "gap-free"
        );
        // Every revision was reached by exactly one transition.
        let revisions: Vec<i64> = events
            .iter()
            .filter(|e| e.1 == "stage")
            .filter_map(|e| e.2["revision"].as_i64())
            .collect();
        let distinct: BTreeSet<i64> = revisions.iter().copied().collect();
        assert_eq!(
            revisions.len(),
            distinct.len(),
            "a revision twice: {revisions:?}"
        );
        assert_eq!(
            s["revision"].as_i64(),
            revisions.last().copied(),
            "{revisions:?}"
        );
    }
}
