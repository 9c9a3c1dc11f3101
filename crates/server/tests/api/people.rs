//! People, not just roles: named and hashed API keys, the actor of every write in the audit
//! trail and the session's events, the sign-off by the caller with a two-person quorum, and
//! where an operator finds their work (the sessions listing).

use crate::helpers::*;
use crate::sessions::drive;
use reqwest::StatusCode;
use serde_json::{Value, json};
use server::config::{ApiKeys, Role};
use std::time::Duration;

const ANA: &str = "ana-operator-key-0123";
const BEN: &str = "ben-operator-key-0123";
const ROOT: &str = "root-admin-key-012345";
const VERA: &str = "vera-viewer-key-01234";

/// A server whose keys file names four people, Ben's key given by its SHA-256 only.
async fn spawn_people(quorum: u32) -> TestApp {
    let ben = hpom::run::sha256_hex(BEN.as_bytes());
    let file = format!(
        "operator:Ana Li:{ANA}\noperator:Ben Wu:sha256:{ben}\nadmin:root:{ROOT}\nviewer:{VERA}\n"
    );
    let keys = ApiKeys::parse_file(&file, "keys").unwrap();
    assert_eq!(keys.role_of(BEN), Some(Role::Operator));
    spawn_with(move |c| {
        c.keys = keys;
        c.signoff_quorum = quorum;
    })
    .await
}

/// As Ana: a job and a session of CE-4 (the library stored by root), driven to acceptance.
async fn accepted_session(app: &TestApp) -> (String, String) {
    let root = app.with_key(Some(ROOT));
    create_library(&root, "yutu2", "1").await;
    let ana = app.with_key(Some(ANA));
    let r = ana
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "yutu2", "version": "1"}, "scenario": ce4_scenario(),
                "limits": {"timeout_seconds": 60, "first_only": true}}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let job = r.body["id"].as_str().unwrap().to_string();
    let r = ana
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let id = r.body["id"].as_str().unwrap().to_string();
    let s = drive(&ana, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    (job, id)
}

async fn sign(app: &TestApp, key: &str, id: &str, body: Value) -> Reply {
    let who = app.with_key(Some(key));
    let s = who.get(&format!("/api/v1/sessions/{id}")).await.body;
    let mut body = body;
    body["revision"] = s["revision"].clone();
    who.post(&format!("/api/v1/sessions/{id}/signoff"), &body)
        .await
}

#[tokio::test]
async fn two_people_sign_and_the_trail_says_who_did_what() {
    let app = spawn_people(2).await;
    let (job, id) = accepted_session(&app).await;
    quorum_of_two(&app, &id).await;
    trail(&app, &job, &id).await;
    listing(&app, &job, &id).await;
}

/// One signature is not enough, the same name twice is refused, two names are enough; a
/// viewer never signs and a body's `by` cannot name someone else.
async fn quorum_of_two(app: &TestApp, id: &str) {
    let r = sign(app, VERA, id, json!({})).await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    let r = sign(app, ANA, id, json!({"by": "Ben Wu"})).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_signoff");
    let r = sign(app, ANA, id, json!({"by": "Ana Li"})).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    assert_eq!(r.body["by"], "Ana Li");
    assert_eq!(r.body["signed"], false, "{}", r.text);
    assert_eq!(r.body["still_needed"], 1);
    assert_eq!(r.body["quorum"], 2);
    let commands = app
        .with_key(Some(VERA))
        .get(&format!("/api/v1/sessions/{id}/commands"))
        .await;
    assert_eq!(commands.body["signed"], false, "{}", commands.text);
    assert_eq!(commands.body["signers"][0]["by"], "Ana Li");
    let r = sign(app, ANA, id, json!({})).await;
    assert_problem(&r, StatusCode::CONFLICT, "not_allowed_in_accepted");
    let r = sign(app, BEN, id, json!({})).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    assert_eq!(r.body["by"], "Ben Wu");
    assert_eq!(r.body["signed"], true, "{}", r.text);
    assert_eq!(r.body["still_needed"], 0);
    let names: Vec<&str> = r.body["signers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["by"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Ana Li", "Ben Wu"]);
    let commands = app
        .with_key(Some(VERA))
        .get(&format!("/api/v1/sessions/{id}/commands"))
        .await;
    assert_eq!(commands.body["signed"], true);
    assert_eq!(commands.body["signed_by"], "Ben Wu");
}

/// Every write in order with its actor; admin only; filtered by actor and session; paged.
async fn trail(app: &TestApp, job: &str, id: &str) {
    let r = app.with_key(Some(ANA)).get("/api/v1/audit").await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    let root = app.with_key(Some(ROOT));
    let all = root.get("/api/v1/audit?limit=1000").await;
    assert_eq!(all.status, StatusCode::OK, "{}", all.text);
    let items = all.body["items"].as_array().unwrap();
    let first = &items[0];
    assert_eq!(first["actor"], "root");
    assert_eq!(first["what"], "stored library yutu2 version 1");
    assert_eq!(items[1]["actor"], "Ana Li");
    assert_eq!(items[1]["resource"], format!("/api/v1/jobs/{job}"));
    let seqs: Vec<i64> = items.iter().map(|i| i["seq"].as_i64().unwrap()).collect();
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "{seqs:?}");
    // Refused writes (the viewer's, the repeated signature) are not in the trail.
    assert!(items.iter().all(|i| i["status"].as_u64().unwrap() < 300));
    let ben = root.get("/api/v1/audit?actor=Ben%20Wu").await.body;
    let ben = ben["items"].as_array().unwrap();
    assert_eq!(ben.len(), 1, "{ben:?}");
    assert!(ben[0]["what"].as_str().unwrap().starts_with("signed off"));
    assert_eq!(ben[0]["session_id"], id);
    let now = app
        .with_key(Some(VERA))
        .get(&format!("/api/v1/sessions/{id}"))
        .await;
    assert_eq!(ben[0]["revision"], now.body["revision"]);
    let mine = root.get(&format!("/api/v1/audit?session={id}")).await.body;
    let mine = mine["items"].as_array().unwrap();
    assert!(mine.iter().all(|i| i["session_id"] == id));
    assert!(mine.iter().any(|i| i["what"] == "action proceed"));
    // Paged: two at a time, in order, to the end.
    let mut after = 0;
    let mut seen = Vec::new();
    loop {
        let page = root
            .get(&format!("/api/v1/audit?limit=2&after={after}"))
            .await
            .body;
        seen.extend(
            page["items"]
                .as_array()
                .unwrap()
                .iter()
                .map(|i| i["seq"].as_i64().unwrap()),
        );
        match page["next"].as_i64() {
            Some(n) => after = n,
            None => break,
        }
    }
    assert_eq!(seen, seqs);
    // The session's events name the operator of each action.
    let events = app
        .with_key(Some(VERA))
        .client
        .get(format!("{}/api/v1/sessions/{id}/events", app.base))
        .bearer_auth(VERA)
        .send()
        .await
        .unwrap();
    let events = read_events(events, Duration::from_secs(20), |_| false).await;
    assert!(
        events
            .iter()
            .any(|e| e.1 == "signed_off" && e.2["actor"] == "Ben Wu"),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|e| e.1 == "stage" && e.2["actor"] == "Ana Li")
    );
}

/// Sessions across jobs by status, stage, what they wait for and job.
async fn listing(app: &TestApp, job: &str, id: &str) {
    let ana = app.with_key(Some(ANA));
    let r = ana
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    let waiting = r.body["id"].as_str().unwrap().to_string();
    let ids = |v: &Value| -> Vec<String> {
        v["items"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["id"].as_str().unwrap().to_string())
            .collect()
    };
    let vera = app.with_key(Some(VERA));
    let all = vera.get("/api/v1/sessions").await;
    assert_eq!(all.status, StatusCode::OK, "{}", all.text);
    assert_eq!(ids(&all.body), [waiting.clone(), id.to_string()]);
    let accepted = vera.get("/api/v1/sessions?stage=accepted").await.body;
    assert_eq!(ids(&accepted), [id.to_string()]);
    let theirs = vera.get("/api/v1/sessions?waiting_for=operator").await.body;
    assert_eq!(ids(&theirs), std::slice::from_ref(&waiting));
    let none = vera
        .get("/api/v1/sessions?waiting_for=operator&status=finished")
        .await
        .body;
    assert!(ids(&none).is_empty());
    let of_job = vera
        .get(&format!("/api/v1/sessions?job={job}&limit=1"))
        .await
        .body;
    assert_eq!(ids(&of_job), [waiting]);
    let next = of_job["next"].as_str().unwrap();
    let page2 = vera
        .get(&format!("/api/v1/sessions?job={job}&limit=1&after={next}"))
        .await
        .body;
    assert_eq!(ids(&page2), [id.to_string()]);
    let bad = vera.get("/api/v1/sessions?status=sleeping").await;
    assert_problem(&bad, StatusCode::BAD_REQUEST, "invalid_query");
}
