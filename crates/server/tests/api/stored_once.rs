//! The machine state is stored once (`server::persist`, migrations `0006_slim_history` and
//! `0007_session_states`): the history records point to their iteration rows, and a session
//! stored the old way (its whole state in `sessions.state`, the history's plans and PDDL in
//! it) is converted when a server opens the file and is served exactly as before.

use crate::helpers::*;
use crate::sessions::{ce4_session, drive};
use reqwest::StatusCode;
use serde_json::{Value, json};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePool};
use std::path::Path;
use std::time::Duration;

async fn pool(db: &Path) -> SqlitePool {
    SqlitePool::connect_with(
        SqliteConnectOptions::new()
            .filename(db)
            .create_if_missing(true),
    )
    .await
    .unwrap()
}

async fn stored_state(db: &Path, id: &str) -> Value {
    let pool = pool(db).await;
    let text: String = sqlx::query_scalar("SELECT state FROM session_states WHERE session_id = ?")
        .bind(id)
        .fetch_one(&pool)
        .await
        .unwrap();
    pool.close().await;
    serde_json::from_str(&text).unwrap()
}

/// Whether every record of a stored history is slim (no plans in it).
fn all_slim(state: &Value) -> bool {
    state["history"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r.get("coarse").is_none() && r["artifacts"].is_object())
}

/// Makes `to` the database a server before migration 0006 would have left: migrations 0001 to
/// 0005, then the rows of `from` (a server's database now), the session `id` with `whole`,
/// its whole machine state, in `sessions.state` as that server stored it.
async fn as_before_0006(from: &Path, to: &Path, id: &str, whole: &Value) {
    let dir = tempfile::tempdir().unwrap();
    for f in std::fs::read_dir(root().join("migrations/sqlite")).unwrap() {
        let f = f.unwrap();
        let name = f.file_name().to_string_lossy().to_string();
        if name.as_str() < "0006" {
            std::fs::copy(f.path(), dir.path().join(&name)).unwrap();
        }
    }
    let pool = pool(to).await;
    sqlx::migrate::Migrator::new(dir.path())
        .await
        .unwrap()
        .run(&pool)
        .await
        .unwrap();
    let mut c = pool.acquire().await.unwrap();
    sqlx::query("ATTACH DATABASE ? AS a")
        .bind(from.display().to_string())
        .execute(&mut *c)
        .await
        .unwrap();
    for copy in [
        "INSERT INTO libraries SELECT * FROM a.libraries",
        "INSERT INTO jobs SELECT * FROM a.jobs",
    ] {
        sqlx::query(copy).execute(&mut *c).await.unwrap();
    }
    sqlx::query(
        "INSERT INTO sessions (id, job_id, stage, status, revision, iteration, state, last_error,
                               created_at, updated_at, summary)
         SELECT id, job_id, stage, status, revision, iteration, ?, last_error, created_at,
                updated_at, summary
         FROM a.sessions WHERE id = ?",
    )
    .bind(whole.to_string())
    .bind(id)
    .execute(&mut *c)
    .await
    .unwrap();
    for copy in [
        "INSERT INTO iterations SELECT * FROM a.iterations",
        "INSERT INTO events SELECT * FROM a.events",
        "INSERT INTO session_execution SELECT * FROM a.session_execution",
        "INSERT INTO session_comparisons SELECT * FROM a.session_comparisons",
    ] {
        sqlx::query(copy).execute(&mut *c).await.unwrap();
    }
    // A server before 0006 wrote every JSON artifact through a tree (keys in sorted
    // order), as it wrote the state; the server now writes the artifacts straight from
    // their types (keys in field order), which 0006, comparing text, never sees.
    type Artifacts = (i64, Option<String>, Option<String>, Option<String>);
    let rows: Vec<Artifacts> = sqlx::query_as(
        "SELECT number, coarse_plan, fine_plan, report FROM iterations WHERE session_id = ?",
    )
    .bind(id)
    .fetch_all(&mut *c)
    .await
    .unwrap();
    let sorted =
        |t: Option<String>| t.map(|t| serde_json::from_str::<Value>(&t).unwrap().to_string());
    for (n, coarse, fine, report) in rows {
        sqlx::query(
            "UPDATE iterations SET coarse_plan = ?, fine_plan = ?, report = ?
             WHERE session_id = ? AND number = ?",
        )
        .bind(sorted(coarse))
        .bind(sorted(fine))
        .bind(sorted(report))
        .bind(id)
        .bind(n)
        .execute(&mut *c)
        .await
        .unwrap();
    }
    drop(c);
    pool.close().await;
}

/// What a client sees of a session: its reads that come from the machine state.
async fn reads(app: &TestApp, id: &str) -> Vec<(String, String)> {
    let mut paths = vec![
        format!("/api/v1/sessions/{id}?view=full"),
        format!("/api/v1/sessions/{id}"),
        format!("/api/v1/sessions/{id}/commands"),
        format!("/api/v1/sessions/{id}/commands.csv"),
        format!("/api/v1/sessions/{id}/iterations"),
    ];
    let its = app.get(&format!("/api/v1/sessions/{id}/iterations")).await;
    for it in its.body["items"].as_array().unwrap() {
        let n = &it["number"];
        paths.push(format!("/api/v1/sessions/{id}/iterations/{n}"));
        paths.push(format!("/api/v1/sessions/{id}/iterations/{n}/timeline"));
    }
    let mut out = Vec::new();
    for p in paths {
        let r = app.get(&p).await;
        assert_eq!(r.status, StatusCode::OK, "{p}: {}", r.text);
        out.push((p, r.text));
    }
    out
}

/// A CE-4 session run to acceptance on a server over `db`: its id, what the server serves of
/// it, and its whole machine state (`view=full`: what the service stored before 0006).
async fn accepted_session(db: &Path) -> (String, Vec<(String, String)>, Value) {
    let app = spawn_on(db, |_| {}).await;
    let id = ce4_session(&app).await;
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let before = reads(&app, &id).await;
    let whole = app.get(&format!("/api/v1/sessions/{id}?view=full")).await;
    let whole = whole.body["state"].clone();
    let history = whole["history"].as_array().unwrap();
    assert!(history.len() >= 2, "{whole}");
    assert!(history.iter().all(|r| r["coarse"].is_object()), "{whole}");
    app.stop().await;
    (id, before, whole)
}

#[tokio::test]
async fn a_session_stored_whole_before_0006_is_stored_once_and_served_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let (now_db, old_db) = (dir.path().join("now.db"), dir.path().join("old.db"));
    let (id, before, whole) = accepted_session(&now_db).await;
    // This server stored it once already, in far less.
    let slim = stored_state(&now_db, &id).await;
    assert!(all_slim(&slim), "{slim}");
    assert!(slim.to_string().len() * 2 < whole.to_string().len());

    // The same session as a server before 0006 stored it; a server opens that file.
    as_before_0006(&now_db, &old_db, &id, &whole).await;
    let app = spawn_on(&old_db, |_| {}).await;
    let converted = stored_state(&old_db, &id).await;
    assert!(all_slim(&converted), "0006 converts the row: {converted}");
    // 0006 stores the history as the server stores it. The current plans stay whole in the
    // converted row (a server now stores them as references to their iteration rows, at
    // the session's next transition); both forms read the same, as the reads below show.
    assert_eq!(
        converted["history"], slim["history"],
        "0006 stores what the server stores"
    );
    let without_plans = |v: &Value| {
        let mut v = v.clone();
        for k in ["coarse", "problem", "fine"] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    assert_eq!(without_plans(&converted), without_plans(&slim));
    assert!(slim["coarse"]["$iteration"].is_i64(), "{}", slim["coarse"]);
    assert!(converted["coarse"]["behaviors"].is_array());
    let after = reads(&app, &id).await;
    assert_eq!(before.len(), after.len());
    for ((p, a), (_, b)) in before.iter().zip(&after) {
        assert_eq!(a, b, "{p} changed");
    }
    // And it goes on from there (the first transition after the start reads the state).
    let rev = app.get(&format!("/api/v1/sessions/{id}")).await.body["revision"].clone();
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/signoff"),
            &json!({"revision": rev, "by": "flight director"}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let c = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    assert_eq!(c.body["signed"], true, "{}", c.text);
    let full = app.get(&format!("/api/v1/sessions/{id}?view=full")).await;
    assert_eq!(full.body["state"]["history"], whole["history"]);
    app.stop().await;
}

/// A record that does not match its iteration row (here: a row changed by hand) is left
/// whole by 0006 and read as it is; the others become slim.
#[tokio::test]
async fn a_record_unlike_its_row_stays_whole_and_reads_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let (now_db, old_db) = (dir.path().join("now.db"), dir.path().join("old.db"));
    let (id, _, whole) = accepted_session(&now_db).await;
    as_before_0006(&now_db, &old_db, &id, &whole).await;
    {
        let pool = pool(&old_db).await;
        sqlx::query(
            "UPDATE iterations SET report = '{\"edited\": true}' WHERE session_id = ? AND number = 1",
        )
        .bind(&id)
        .execute(&pool)
        .await
        .unwrap();
        pool.close().await;
    }
    let app = spawn_on(&old_db, |_| {}).await;
    let stored = stored_state(&old_db, &id).await;
    let h = stored["history"].as_array().unwrap();
    assert_eq!(h[0], whole["history"][0], "kept whole");
    assert!(h[1].get("coarse").is_none() && h[1]["artifacts"].is_object());
    let full = app.get(&format!("/api/v1/sessions/{id}?view=full")).await;
    assert_eq!(full.body["state"], whole);
    app.stop().await;
}
