//! Store tests, each on a fresh database file opened with [`Store::open`] (the server's
//! settings and migrations).

use crate::*;
use serde_json::{Value, json};
use std::time::Duration;
use tempfile::TempDir;

mod claims;
mod documents;
mod events;
mod open;
mod postgres;
mod runs;
mod sessions;
mod terrains;

async fn fresh() -> (TempDir, Store) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("t.db")).await.unwrap();
    (dir, store)
}

fn page(limit: u32, before: Option<uuid::Uuid>) -> PageRequest {
    PageRequest { limit, before }
}

async fn library(store: &Store, name: &str, version: &str) -> Library {
    store
        .create_library(NewLibrary {
            name: name.into(),
            version: version.into(),
            body: json!({"name": name, "version": version}),
        })
        .await
        .unwrap()
        .into_inner()
}

async fn job(store: &Store) -> Job {
    let lib = library(store, "ce4", "1").await;
    store
        .create_job(NewJob {
            library: lib.id,
            name: Some("j".into()),
            scenario: json!({"goals": []}),
            limits: json!({}),
        })
        .await
        .unwrap()
}

/// A new session of `job` at a placeholder stage, with an empty state and summary and no
/// events: what most tests start from.
fn new_session(job: &Job) -> NewSession {
    NewSession {
        job: job.id,
        stage: Stage::OperationPlanning,
        status: SessionStatus::WaitingOperator,
        state: json!({}).to_string(),
        iterand: None,
        summary: json!({}),
        events: vec![],
    }
}

fn new_run() -> NewRun {
    NewRun {
        domain: "(define (domain d))".into(),
        problem: "(define (problem p))".into(),
        limits: json!({"timeout_seconds": 1.0}),
        session: None,
    }
}

const LEASE: Duration = Duration::from_secs(30);
