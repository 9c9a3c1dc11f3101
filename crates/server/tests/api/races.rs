//! No races between servers: the same create or update sent 32 times at once through two
//! servers on one PostgreSQL database. Exactly one request wins where the write is unique
//! (a library version, an action, a sign-off, a telemetry report at one revision), every
//! request wins where it is not (jobs, sessions, comparisons), and nothing answers 5xx.

use crate::helpers::*;
use crate::sessions::drive;
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::time::Duration;

const N: usize = 32;

/// Sends `body` to `path` `n` times at once, alternating between the servers; the count of
/// each status, and every reply.
async fn race(
    servers: &[&TestApp; 2],
    path: &str,
    bodies: Vec<Value>,
) -> (BTreeMap<u16, usize>, Vec<Reply>) {
    let mut tasks = tokio::task::JoinSet::new();
    for (k, body) in bodies.into_iter().enumerate() {
        let app = servers[k % 2].with_key(None);
        let path = path.to_string();
        tasks.spawn(async move { app.post(&path, &body).await });
    }
    let mut counts = BTreeMap::new();
    let mut replies = Vec::new();
    while let Some(r) = tasks.join_next().await {
        let r = r.unwrap();
        assert!(r.status.as_u16() < 500, "{} {}", r.status, r.text);
        *counts.entry(r.status.as_u16()).or_default() += 1;
        replies.push(r);
    }
    eprintln!("{path}: {counts:?}");
    (counts, replies)
}

fn counts(pairs: &[(u16, usize)]) -> BTreeMap<u16, usize> {
    pairs.iter().copied().collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_same_request_through_two_servers_at_once() {
    let (_dir, db) = fresh_db().await;
    // Comparisons plan every option of the session: 32 at once on two cores take a while.
    let slow = |c: &mut server::Config| c.request_timeout = Duration::from_secs(300);
    let a = spawn_on(&db, slow).await;
    let b = spawn_on(&db, slow).await;
    let both = [&a, &b];
    libraries(&both).await;
    let job = jobs_and_sessions(&both).await;
    actions(&both, &job).await;
    execution(&both, &job).await;
}

async fn libraries(both: &[&TestApp; 2]) {
    let lib = ce4_library("yutu2");
    let (c, replies) = race(both, "/api/v1/libraries?version=1", vec![lib.clone(); N]).await;
    assert_eq!(c, counts(&[(201, 1), (200, N - 1)]));
    let ids: std::collections::BTreeSet<&str> = replies
        .iter()
        .map(|r| r.body["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids.len(), 1, "{ids:?}");
    // Different bodies for one name and version: one is stored, the others are refused.
    let bodies = (0..N)
        .map(|k| {
            let mut l = lib.clone();
            l["description"] = json!(format!("variant {k}"));
            l
        })
        .collect();
    let (c, replies) = race(both, "/api/v1/libraries?version=2", bodies).await;
    assert_eq!(c, counts(&[(201, 1), (409, N - 1)]));
    for r in replies.iter().filter(|r| r.status == StatusCode::CONFLICT) {
        assert_problem(r, StatusCode::CONFLICT, "library_version_exists");
    }
}

/// Jobs and sessions are not unique: every request makes its own.
async fn jobs_and_sessions(both: &[&TestApp; 2]) -> String {
    let job = json!({"library": {"name": "yutu2", "version": "1"}, "scenario": ce4_scenario(),
        "limits": {"timeout_seconds": 60, "first_only": true}});
    let (c, replies) = race(both, "/api/v1/jobs", vec![job; N]).await;
    assert_eq!(c, counts(&[(201, N)]));
    let id = replies[0].body["id"].as_str().unwrap().to_string();
    let (c, replies) = race(both, "/api/v1/sessions", vec![json!({"job_id": id}); N]).await;
    assert_eq!(c, counts(&[(201, N)]));
    let ids: std::collections::BTreeSet<&str> = replies
        .iter()
        .map(|r| r.body["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids.len(), N);
    id
}

/// One action per revision; comparisons at one revision are each computed and stored.
async fn actions(both: &[&TestApp; 2], job: &str) {
    let s = both[0]
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    let id = s.body["id"].as_str().unwrap().to_string();
    let path = format!("/api/v1/sessions/{id}/actions");
    let proceed = json!({"revision": 0, "event": {"type": "proceed"}});
    let (c, replies) = race(both, &path, vec![proceed; N]).await;
    assert_eq!(c, counts(&[(200, 1), (409, N - 1)]));
    for r in replies.iter().filter(|r| r.status == StatusCode::CONFLICT) {
        assert_problem(r, StatusCode::CONFLICT, "stale_revision");
    }
    // Every comparison is computed and stored as its own row.
    let other = both[1]
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    let other = other.body["id"].as_str().unwrap().to_string();
    let (c, _) = race(
        both,
        &format!("/api/v1/sessions/{other}/compare"),
        vec![json!({"revision": 0}); N],
    )
    .await;
    assert_eq!(c, counts(&[(200, N)]));
}

/// One sign-off and one telemetry report per revision.
async fn execution(both: &[&TestApp; 2], job: &str) {
    let s = both[0]
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    let id = s.body["id"].as_str().unwrap().to_string();
    let s = drive(both[0], &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let rev = s["revision"].as_i64().unwrap();
    let bodies = (0..N)
        .map(|k| json!({"revision": rev, "by": format!("FD {}", k % 4)}))
        .collect();
    let (c, _) = race(both, &format!("/api/v1/sessions/{id}/signoff"), bodies).await;
    assert_eq!(c, counts(&[(201, 1), (409, N - 1)]));
    let report: Value =
        serde_json::from_str(&read("tests/telemetry/ce4-b04-nominal.json")).unwrap();
    let mut report = report;
    report["revision"] = json!(rev + 1);
    let (c, _) = race(
        both,
        &format!("/api/v1/sessions/{id}/telemetry"),
        vec![report; N],
    )
    .await;
    assert_eq!(c, counts(&[(202, 1), (409, N - 1)]));
    let full = both[1]
        .get(&format!("/api/v1/sessions/{id}?view=full"))
        .await
        .body;
    assert_eq!(full["state"]["signoffs"].as_array().unwrap().len(), 1);
    assert_eq!(
        full["state"]["reconciliations"].as_array().unwrap().len(),
        1
    );
}
