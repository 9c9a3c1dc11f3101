//! Outages answered honestly: PostgreSQL stopped for a few seconds under load and started
//! again. While it is away requests get 503 `database_unavailable` with `Retry-After` and
//! `/readyz` says so; never a 500; the server recovers by itself; nothing answered 2xx is
//! lost; the sessions that were running finish. On a cluster of its own (`.ci/postgres`
//! starts one), so that the other tests keep theirs.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::json;
use std::collections::BTreeMap;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// `.ci/postgres` with `args`; its stdout.
fn postgres(args: &[&str]) -> String {
    let out = Command::new(root().join(".ci/postgres"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// A private cluster: its folder and URL.
fn own_cluster() -> (String, String) {
    let env = postgres(&["start"]);
    let value = |name: &str| {
        env.lines()
            .find_map(|l| l.strip_prefix(&format!("export {name}='")))
            .and_then(|v| v.strip_suffix('\''))
            .unwrap()
            .to_string()
    };
    (value("HPOM_PG_DIR"), value("HPOM_TEST_POSTGRES"))
}

/// Creates jobs as fast as it can until `stop`: each reply's status, and the ids of the
/// jobs answered 201.
fn load(
    app: &TestApp,
    stop: Arc<AtomicBool>,
) -> tokio::task::JoinHandle<(BTreeMap<u16, usize>, Vec<String>)> {
    let app = app.with_key(None);
    tokio::spawn(async move {
        let job = json!({"library": {"name": "yutu2", "version": "1"}, "scenario": ce4_scenario(),
            "limits": {"timeout_seconds": 60, "first_only": true}});
        let mut counts = BTreeMap::new();
        let mut made = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            let r = app.post("/api/v1/jobs", &job).await;
            *counts.entry(r.status.as_u16()).or_default() += 1;
            match r.status {
                StatusCode::CREATED => made.push(r.body["id"].as_str().unwrap().to_string()),
                StatusCode::SERVICE_UNAVAILABLE => {
                    assert_problem(&r, StatusCode::SERVICE_UNAVAILABLE, "database_unavailable");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
                other => panic!("{other}: {}", r.text),
            }
            let s = app.get("/api/v1/sessions?limit=5").await;
            assert!(
                s.status == StatusCode::OK || s.status == StatusCode::SERVICE_UNAVAILABLE,
                "{}",
                s.text
            );
            *counts.entry(s.status.as_u16()).or_default() += 1;
        }
        (counts, made)
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_stopped_under_load_then_started_again() {
    let (dir, url) = own_cluster();
    let db: store::Location = url.parse().unwrap();
    let app = spawn_on(&db, |_| {}).await;
    create_library(&app, "yutu2", "1").await;
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "yutu2", "version": "1"},
            "scenario": ce4_scenario(), "limits": {"timeout_seconds": 60, "first_only": true}}),
        )
        .await;
    let job = r.body["id"].as_str().unwrap().to_string();
    let mut sessions = Vec::new();
    for _ in 0..3 {
        let s = app
            .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
            .await;
        sessions.push(s.body["id"].as_str().unwrap().to_string());
    }
    let drivers: Vec<_> = sessions
        .iter()
        .map(|id| {
            let (app, id) = (app.with_key(None), id.clone());
            tokio::spawn(async move { drive_through(&app, &id).await })
        })
        .collect();
    let stop = Arc::new(AtomicBool::new(false));
    let loader = load(&app, stop.clone());
    tokio::time::sleep(Duration::from_millis(500)).await;
    postgres(&["halt", &dir]);
    let away = Instant::now();
    tokio::time::sleep(Duration::from_secs(3)).await;
    let ready = app.get("/readyz").await;
    assert_problem(
        &ready,
        StatusCode::SERVICE_UNAVAILABLE,
        "database_unavailable",
    );
    let r = app.get(&format!("/api/v1/jobs/{job}")).await;
    assert_problem(&r, StatusCode::SERVICE_UNAVAILABLE, "database_unavailable");
    assert!(r.headers.contains_key("retry-after"), "{:?}", r.headers);
    postgres(&["resume", &dir]);
    let back = recovered(&app).await;
    eprintln!(
        "database away {:?}; ready again {back:?} after it was started",
        away.elapsed()
    );
    tokio::time::sleep(Duration::from_millis(500)).await;
    stop.store(true, Ordering::Relaxed);
    let (counts, made) = loader.await.unwrap();
    eprintln!("under load: {counts:?}, {} jobs answered 201", made.len());
    assert!(counts.get(&503).is_some_and(|n| *n > 0), "{counts:?}");
    assert!(
        counts.keys().all(|s| [200, 201, 503].contains(s)),
        "{counts:?}"
    );
    for id in &made {
        let r = app.get(&format!("/api/v1/jobs/{id}")).await;
        assert_eq!(
            r.status,
            StatusCode::OK,
            "job {id} answered 201 is lost: {}",
            r.text
        );
    }
    for d in drivers {
        let stage = d.await.unwrap();
        assert_eq!(stage, "accepted");
    }
    app.stop().await;
    postgres(&["stop", &dir]);
}

/// Drives a session to its end, waiting out the outage (a 503 is tried again).
async fn drive_through(app: &TestApp, id: &str) -> String {
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "session {id} not finished"
        );
        let s = app.get(&format!("/api/v1/sessions/{id}")).await;
        if s.status == StatusCode::SERVICE_UNAVAILABLE {
            tokio::time::sleep(Duration::from_millis(200)).await;
            continue;
        }
        assert_eq!(s.status, StatusCode::OK, "{}", s.text);
        if s.body["status"] == "finished" {
            return s.body["stage"].as_str().unwrap().to_string();
        }
        if s.body["status"] == "running" {
            tokio::time::sleep(Duration::from_millis(100)).await;
            continue;
        }
        let event = if s.body["stage"] == "awaiting_revision" {
            json!({"type": "accept"})
        } else {
            json!({"type": "proceed"})
        };
        let r = app
            .post(
                &format!("/api/v1/sessions/{id}/actions"),
                &json!({"revision": s.body["revision"], "event": event}),
            )
            .await;
        assert!(
            [
                StatusCode::OK,
                StatusCode::CONFLICT,
                StatusCode::SERVICE_UNAVAILABLE
            ]
            .contains(&r.status),
            "{}",
            r.text
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// Waits until `/readyz` answers 200 again; how long it took.
async fn recovered(app: &TestApp) -> Duration {
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "not ready 60 s after PostgreSQL started"
        );
        if app.get("/readyz").await.status == StatusCode::OK {
            return start.elapsed();
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}
