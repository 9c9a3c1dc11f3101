//! Store tests, each on a fresh database file opened with [`Store::open`] (the server's
//! settings and migrations).

use crate::*;
use serde_json::{Value, json};
use std::time::Duration;
use tempfile::TempDir;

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

#[tokio::test]
async fn opens_with_wal_and_foreign_keys_and_reopens() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.db");
    let store = Store::open(&path).await.unwrap();
    let mode: String = sqlx::query_scalar("PRAGMA journal_mode")
        .fetch_one(&store.pool)
        .await
        .unwrap();
    assert_eq!(mode, "wal");
    for (pragma, value) in [("foreign_keys", 1), ("wal_autocheckpoint", 0)] {
        let v: i64 = sqlx::query_scalar(sqlx::AssertSqlSafe(format!("PRAGMA {pragma}")))
            .fetch_one(&store.writer)
            .await
            .unwrap();
        assert_eq!(v, value, "{pragma}");
    }
    let lib = library(&store, "a", "1").await;
    store.close().await;
    // Migrations are idempotent and data survives.
    let again = Store::open(&path).await.unwrap();
    assert_eq!(again.get_library(lib.id).await.unwrap(), lib);
    again.ping().await.unwrap();
}

/// With SQLite's automatic checkpoints off (above), the store's own keep the log bounded under
/// writes that never pause, and restart it (a checkpoint alone, beside the writes, never let
/// the log start again: it grew with everything written).
#[tokio::test]
async fn the_log_is_checkpointed_and_restarted_while_writes_go_on() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.db");
    let store = Store::open(&path).await.unwrap();
    let run = store.create_run(new_run()).await.unwrap();
    let pad = "x".repeat(64 * 1024);
    let log = path.with_extension("db-wal");
    let (mut written, mut largest) = (0, 0);
    for i in 0..250 {
        store
            .append_event(
                EventStream::Run(run.id),
                NewEvent::new(EventKind::Progress, json!({"i": i, "pad": pad})),
            )
            .await
            .unwrap();
        written += pad.len() as u64;
        largest = largest.max(std::fs::metadata(&log).map_or(0, |m| m.len()));
        tokio::time::sleep(Duration::from_millis(8)).await;
    }
    assert!(
        largest < written / 2,
        "the log reached {largest} bytes for {written} written"
    );
}

#[tokio::test]
async fn library_versions_are_immutable() {
    let (_d, store) = fresh().await;
    let new = NewLibrary {
        name: "ce4".into(),
        version: "1".into(),
        body: json!({"name": "ce4", "version": "1", "behaviors": [1, 2]}),
    };
    let first = store.create_library(new.clone()).await.unwrap();
    let Created::New(lib) = first else {
        panic!("expected a new row")
    };
    // The same content again is a no-op.
    assert_eq!(
        store.create_library(new.clone()).await.unwrap(),
        Created::Existing(lib.clone())
    );
    // Other content under the same version is refused.
    let mut other = new.clone();
    other.body = json!({"name": "ce4", "version": "1", "behaviors": []});
    match store.create_library(other).await {
        Err(StoreError::LibraryVersionExists { id, .. }) => assert_eq!(id, lib.id),
        r => panic!("expected a conflict, got {r:?}"),
    }
    // Even raw SQL cannot change a stored version.
    let r = sqlx::query("UPDATE libraries SET body = '{}' WHERE id = $1")
        .bind(lib.id.to_string())
        .execute(&store.pool)
        .await;
    assert!(r.is_err());
    assert_eq!(store.find_library("ce4", "1").await.unwrap(), lib);
    assert!(matches!(
        store.find_library("ce4", "2").await,
        Err(StoreError::NotFound { .. })
    ));
    assert!(matches!(
        store.get_library(LibraryId::new()).await,
        Err(StoreError::NotFound { .. })
    ));
}

#[tokio::test]
async fn lists_paginate_newest_first() {
    let (_d, store) = fresh().await;
    for v in 1..=5 {
        library(&store, "a", &v.to_string()).await;
    }
    library(&store, "b", "1").await;
    let p1 = store
        .list_libraries(Some("a"), page(2, None))
        .await
        .unwrap();
    let names: Vec<_> = p1.items.iter().map(|l| l.version.as_str()).collect();
    assert_eq!(names, ["5", "4"]);
    let p2 = store
        .list_libraries(Some("a"), page(2, p1.next))
        .await
        .unwrap();
    let p3 = store
        .list_libraries(Some("a"), page(2, p2.next))
        .await
        .unwrap();
    assert_eq!(p3.items.len(), 1);
    assert_eq!(p3.items[0].version, "1");
    assert_eq!(p3.next, None);
    let all = store.list_libraries(None, page(200, None)).await.unwrap();
    assert_eq!(all.items.len(), 6);
    assert_eq!(all.next, None);
}

#[tokio::test]
async fn jobs_need_their_library() {
    let (_d, store) = fresh().await;
    let r = store
        .create_job(NewJob {
            library: LibraryId::new(),
            name: None,
            scenario: json!({}),
            limits: json!({}),
        })
        .await;
    assert!(matches!(
        r,
        Err(StoreError::NotFound {
            what: "library",
            ..
        })
    ));
    let j = job(&store).await;
    assert_eq!(store.get_job(j.id).await.unwrap(), j);
    let list = store.list_jobs(page(10, None)).await.unwrap();
    assert_eq!(list.items.len(), 1);
    assert_eq!(list.items[0].id, j.id);
    assert!(matches!(
        store.get_job(JobId::new()).await,
        Err(StoreError::NotFound { what: "job", .. })
    ));
}

#[tokio::test]
async fn transitions_check_the_revision_and_write_everything_at_once() {
    let (_d, store) = fresh().await;
    transitions_on(store).await;
}

async fn transitions_on(store: Store) {
    let j = job(&store).await;
    let (s, evs) = store
        .create_session(NewSession {
            job: j.id,
            stage: Stage::OperationPlanning,
            status: SessionStatus::WaitingOperator,
            state: json!({"ops": []}).to_string(),
            iterand: None,
            summary: json!({"ops": 0}),
            events: vec![NewEvent::new(
                EventKind::Stage,
                json!({"stage": "operation_planning"}),
            )],
        })
        .await
        .unwrap();
    assert_eq!((s.revision, s.iteration), (0, 0));
    assert_eq!(evs[0].seq, 1);
    let t = Transition {
        session: s.id,
        expected_revision: 0,
        stage: Stage::CoarseBehaviors,
        status: SessionStatus::Running,
        iteration: 1,
        state: json!({"ops": [1]}).to_string(),
        iterand: None,
        summary: json!({"ops": 1}),
        last_error: None,
        iterations: vec![IterationWrite {
            number: 1,
            coarse_plan: Some(JsonText::from_value(&json!({"behaviors": 3}))),
            ..Default::default()
        }],
        events: vec![
            NewEvent::new(EventKind::Stage, json!({"stage": "coarse_sequence"})),
            NewEvent::new(EventKind::ReportReady, json!({})),
        ],
        execution: vec![],
        lease: None,
    };
    let (s1, evs) = store.commit_transition(t.clone()).await.unwrap();
    assert_eq!(s1.revision, 1);
    assert_eq!(s1.stage, Stage::CoarseBehaviors);
    let sum = store.get_session_summary(s.id).await.unwrap();
    assert_eq!(sum, s1);
    assert_eq!(sum.summary.to_value(), json!({"ops": 1}));
    assert_eq!(evs.iter().map(|e| e.seq).collect::<Vec<_>>(), [2, 3]);
    // The same transition again is stale: nothing is written.
    match store.commit_transition(t.clone()).await {
        Err(StoreError::StaleRevision { expected, current }) => {
            assert_eq!((expected, current), (0, 1))
        }
        r => panic!("expected a stale revision, got {r:?}"),
    }
    assert_eq!(
        store
            .events_after(EventStream::Session(s.id), 0, 100)
            .await
            .unwrap()
            .len(),
        3
    );
    // Artifacts accumulate: a later write keeps what it does not set.
    let t2 = Transition {
        expected_revision: 1,
        iterations: vec![IterationWrite {
            number: 1,
            domain_standard: Some("(define (domain x))".into()),
            ..Default::default()
        }],
        events: vec![],
        execution: vec![ExecutionWrite {
            kind: ExecutionKind::Signoff,
            iteration: 1,
            sha256: Some("ab".repeat(32)),
            body: json!({"by": "fd"}),
        }],
        ..t
    };
    store.commit_transition(t2.clone()).await.unwrap();
    // The log keeps the record with the revision it made.
    let signed = store
        .list_execution(s.id, ExecutionKind::Signoff)
        .await
        .unwrap();
    assert_eq!(signed.len(), 1);
    assert_eq!((signed[0].revision, signed[0].record.iteration), (2, 1));
    assert_eq!(signed[0].record.body, json!({"by": "fd"}));
    assert!(
        store
            .list_execution(s.id, ExecutionKind::Telemetry)
            .await
            .unwrap()
            .is_empty()
    );
    let it = store.get_iteration(s.id, 1).await.unwrap();
    assert_eq!(
        it.artifacts.coarse_plan,
        Some(JsonText::from_value(&json!({"behaviors": 3})))
    );
    assert_eq!(
        it.artifacts.domain_standard.as_deref(),
        Some("(define (domain x))")
    );
    assert_eq!(store.list_iterations(s.id).await.unwrap().len(), 1);
    assert!(matches!(
        store.get_iteration(s.id, 2).await,
        Err(StoreError::NotFound { .. })
    ));
    // Two iterations at once (one finished, the next begun), and events numbered on.
    let t4 = Transition {
        expected_revision: 2,
        iterations: vec![
            IterationWrite {
                number: 1,
                report: Some(JsonText::from_value(&json!({"consistent": false}))),
                ..Default::default()
            },
            IterationWrite {
                number: 2,
                coarse_plan: Some(JsonText::from_value(&json!({"behaviors": 4}))),
                domain_standard: Some("(define (domain a))".into()),
                ..Default::default()
            },
            // A second write to one number in one transition: later fields over earlier.
            IterationWrite {
                number: 2,
                domain_standard: Some("(define (domain b))".into()),
                fine_plan: Some(JsonText::from_value(&json!({"steps": []}))),
                ..Default::default()
            },
        ],
        events: vec![NewEvent::new(EventKind::Stage, json!({"n": 4}))],
        execution: vec![],
        ..t2.clone()
    };
    let (s4, evs) = store.commit_transition(t4).await.unwrap();
    assert_eq!(s4.revision, 3);
    assert_eq!(evs.iter().map(|e| e.seq).collect::<Vec<_>>(), [4]);
    let its = store.list_iterations(s.id).await.unwrap();
    assert_eq!(its.len(), 2);
    assert_eq!(
        its[0].artifacts.report,
        Some(JsonText::from_value(&json!({"consistent": false})))
    );
    assert_eq!(
        its[0].artifacts.domain_standard.as_deref(),
        Some("(define (domain x))")
    );
    assert_eq!(
        its[1].artifacts.coarse_plan,
        Some(JsonText::from_value(&json!({"behaviors": 4})))
    );
    assert_eq!(
        its[1].artifacts.domain_standard.as_deref(),
        Some("(define (domain b))")
    );
    assert_eq!(
        its[1].artifacts.fine_plan,
        Some(JsonText::from_value(&json!({"steps": []})))
    );
    // An iteration numbered below 1 is refused, and nothing of its transition written.
    let t5 = Transition {
        expected_revision: 3,
        iterations: vec![IterationWrite {
            number: 0,
            ..Default::default()
        }],
        ..t2
    };
    assert!(matches!(
        store.commit_transition(t5).await,
        Err(StoreError::Constraint(_))
    ));
    assert_eq!(store.get_session_summary(s.id).await.unwrap().revision, 3);
    // A missing session is not found, not stale.
    let mut t3 = t2_for(SessionId::new());
    t3.expected_revision = 0;
    assert!(matches!(
        store.commit_transition(t3).await,
        Err(StoreError::NotFound { .. })
    ));
}

fn t2_for(id: SessionId) -> Transition {
    Transition {
        session: id,
        expected_revision: 0,
        stage: Stage::OperationPlanning,
        status: SessionStatus::WaitingOperator,
        iteration: 0,
        state: json!({}).to_string(),
        iterand: None,
        summary: json!({}),
        last_error: None,
        iterations: vec![],
        events: vec![],
        execution: vec![],
        lease: None,
    }
}

/// A session's iterand is stored apart from the rest of its state: a transition without one
/// keeps the stored one, a transition with one replaces it, and a stale transition changes
/// nothing.
#[tokio::test]
async fn a_transition_writes_the_iterand_only_when_it_gives_one() {
    let (_d, store) = fresh().await;
    iterand_on(store).await;
}

async fn iterand_on(store: Store) {
    let j = job(&store).await;
    let new = NewSession {
        iterand: Some(json!({"b": [1, 2]}).to_string()),
        ..new_session(&j)
    };
    let (s, _) = store.create_session(new).await.unwrap();
    let read = store.get_session(s.id).await.unwrap();
    assert_eq!(
        (read.state, read.iterand),
        (json!({}), json!({"b": [1, 2]}))
    );
    let t = Transition {
        state: json!({"k": 1}).to_string(),
        ..t2_for(s.id)
    };
    store.commit_transition(t).await.unwrap();
    let read = store.get_session(s.id).await.unwrap();
    assert_eq!(
        (read.state, read.iterand),
        (json!({"k": 1}), json!({"b": [1, 2]}))
    );
    let t = Transition {
        expected_revision: 1,
        iterand: Some("null".into()),
        ..t2_for(s.id)
    };
    store.commit_transition(t).await.unwrap();
    assert_eq!(store.get_session(s.id).await.unwrap().iterand, Value::Null);
    let stale = Transition {
        expected_revision: 1,
        iterand: Some(json!({"stale": true}).to_string()),
        ..t2_for(s.id)
    };
    assert!(matches!(
        store.commit_transition(stale).await,
        Err(StoreError::StaleRevision { .. })
    ));
    assert_eq!(store.get_session(s.id).await.unwrap().iterand, Value::Null);
    // Not JSON: reported on read, with the column named.
    sqlx::query("UPDATE session_states SET iterand = '{' WHERE session_id = $1")
        .bind(s.id.to_string())
        .execute(&store.pool)
        .await
        .unwrap();
    match store.get_session(s.id).await {
        Err(StoreError::Corrupt(m)) => assert!(m.contains("session iterand"), "{m}"),
        other => panic!("expected a corrupt iterand, got {other:?}"),
    }
}

const LEASE: Duration = Duration::from_secs(30);

#[tokio::test]
async fn run_lifecycle() {
    let (_d, store) = fresh().await;
    run_lifecycle_on(store).await;
}

async fn run_lifecycle_on(store: Store) {
    let run = store.create_run(new_run()).await.unwrap();
    assert_eq!(run.status, RunStatus::Queued);
    let started = store.claim_run("a", LEASE).await.unwrap().unwrap();
    assert_eq!(started.id, run.id);
    assert_eq!((started.status, started.attempts), (RunStatus::Running, 1));
    // A claimed run is nobody else's.
    assert!(store.claim_run("b", LEASE).await.unwrap().is_none());
    let e = store
        .record_progress(run.id, "a", json!({"expanded": 10}))
        .await
        .unwrap()
        .unwrap();
    assert_eq!((e.seq, e.kind.as_str()), (3, "progress"));
    // Only the lease holder writes progress and outcomes.
    assert!(
        store
            .record_progress(run.id, "b", json!({"expanded": 11}))
            .await
            .unwrap()
            .is_none()
    );
    let solved = || RunFinish {
        status: RunStatus::Solved,
        result: Some(json!({"plan": "0.000: (a) [1.000]\n"})),
        error: None,
    };
    let ignored = store.finish_run(run.id, "b", solved()).await.unwrap();
    assert_eq!(ignored.status, RunStatus::Running);
    let done = store.finish_run(run.id, "a", solved()).await.unwrap();
    assert_eq!(done.status, RunStatus::Solved);
    assert!(done.finished_at.is_some());
    assert_eq!(done.progress, Some(json!({"expanded": 10})));
    let kinds: Vec<_> = store
        .events_after(EventStream::Run(run.id), 0, 100)
        .await
        .unwrap()
        .into_iter()
        .map(|e| (e.seq, e.kind, e.data["status"].as_str().map(String::from)))
        .collect();
    assert_eq!(
        kinds,
        vec![
            (1, EventKind::Status, Some("queued".into())),
            (2, EventKind::Status, Some("running".into())),
            (3, EventKind::Progress, None),
            (4, EventKind::Status, Some("solved".into())),
        ]
    );
    // Finished runs stay finished.
    assert!(matches!(
        store.request_cancel(run.id).await.unwrap(),
        CancelOutcome::AlreadyFinished(_)
    ));
    assert_eq!(store.renew_run(run.id, "a", LEASE).await.unwrap(), None);
    assert!(
        store
            .finish_run(
                run.id,
                "a",
                RunFinish {
                    status: RunStatus::Running,
                    result: None,
                    error: None
                }
            )
            .await
            .is_err()
    );
    assert!(matches!(
        store.get_run(RunId::new()).await,
        Err(StoreError::NotFound { .. })
    ));
}

#[tokio::test]
async fn cancelling_queued_and_running_runs() {
    let (_d, store) = fresh().await;
    cancelling_on(store).await;
}

async fn cancelling_on(store: Store) {
    let queued = store.create_run(new_run()).await.unwrap();
    let CancelOutcome::Cancelled(c) = store.request_cancel(queued.id).await.unwrap() else {
        panic!("a queued run is cancelled at once")
    };
    assert_eq!(c.status, RunStatus::Cancelled);
    assert!(store.claim_run("a", LEASE).await.unwrap().is_none());
    let running = store.create_run(new_run()).await.unwrap();
    store.claim_run("a", LEASE).await.unwrap().unwrap();
    assert_eq!(
        store.renew_run(running.id, "a", LEASE).await.unwrap(),
        Some(false)
    );
    let CancelOutcome::Requested(r) = store.request_cancel(running.id).await.unwrap() else {
        panic!("a running run gets a request")
    };
    assert!(r.cancel_requested);
    assert_eq!(r.status, RunStatus::Running);
    // The solver hears of it at its next renewal, whichever server it is on.
    assert_eq!(
        store.renew_run(running.id, "a", LEASE).await.unwrap(),
        Some(true)
    );
    // A second request adds no event.
    store.request_cancel(running.id).await.unwrap();
    let n = store
        .events_after(EventStream::Run(running.id), 0, 100)
        .await
        .unwrap()
        .len();
    assert_eq!(n, 3);
}

#[tokio::test]
async fn lapsed_leases_pass_to_another_server() {
    let (_d, store) = fresh().await;
    lapsed_leases_on(store).await;
}

async fn lapsed_leases_on(store: Store) {
    let a = store.create_run(new_run()).await.unwrap();
    let b = store.create_run(new_run()).await.unwrap();
    let c = store.create_run(new_run()).await.unwrap();
    // Server 1 takes a and b with a short lease, and "dies".
    let short = Duration::from_millis(300);
    assert_eq!(
        store.claim_run("s1", short).await.unwrap().unwrap().id,
        a.id
    );
    assert_eq!(
        store.claim_run("s1", short).await.unwrap().unwrap().id,
        b.id
    );
    store.request_cancel(b.id).await.unwrap();
    tokio::time::sleep(short + Duration::from_millis(20)).await;
    // Server 2 takes a over (second attempt), cancels b as asked, then takes c.
    let again = store.claim_run("s2", LEASE).await.unwrap().unwrap();
    assert_eq!((again.id, again.attempts), (a.id, 2));
    assert_eq!(
        store.claim_run("s2", LEASE).await.unwrap().unwrap().id,
        c.id
    );
    assert_eq!(
        store.get_run(b.id).await.unwrap().status,
        RunStatus::Cancelled
    );
    assert!(store.claim_run("s2", LEASE).await.unwrap().is_none());
    // Server 1's late writes change nothing; its renewal tells it the run is gone.
    assert_eq!(store.renew_run(a.id, "s1", LEASE).await.unwrap(), None);
    let unchanged = store
        .finish_run(
            a.id,
            "s1",
            RunFinish {
                status: RunStatus::Solved,
                result: None,
                error: None,
            },
        )
        .await
        .unwrap();
    assert_eq!(unchanged.status, RunStatus::Running);
    let statuses: Vec<_> = store
        .events_after(EventStream::Run(a.id), 0, 100)
        .await
        .unwrap()
        .into_iter()
        .map(|e| e.data["status"].as_str().unwrap_or("").to_string())
        .collect();
    assert_eq!(statuses, ["queued", "running", "queued", "running"]);
    // Server 2 stops and puts c back; a new server takes it at once.
    store.requeue_run(c.id, "s2", "stopping").await.unwrap();
    assert_eq!(
        store.claim_run("s3", LEASE).await.unwrap().unwrap().id,
        c.id
    );
    // A lone SQLite server frees what its dead predecessor held.
    store.free_all_leases().await.unwrap();
    let taken = store.claim_run("s4", LEASE).await.unwrap().unwrap();
    assert!([a.id, c.id].contains(&taken.id));
    assert_eq!(store.queued_runs().await.unwrap(), 0);
    let page = store.list_runs(page(2, None)).await.unwrap();
    assert_eq!(
        page.items.iter().map(|r| r.id).collect::<Vec<_>>(),
        [c.id, b.id]
    );
}

#[tokio::test]
async fn session_stages_are_claimed_once() {
    let (_d, store) = fresh().await;
    session_claims_on(store).await;
}

/// Sessions are claimed in the order they have waited (`updated_at`), whether their lease is
/// free or has lapsed (the two halves of the claim query, each from its own index), and a
/// held lease is never taken.
#[tokio::test]
async fn sessions_are_claimed_oldest_first_free_or_lapsed() {
    let (_d, store) = fresh().await;
    claim_order_on(store).await;
}

async fn claim_order_on(store: Store) {
    let j = job(&store).await;
    let mut ids = Vec::new();
    for _ in 0..4 {
        let (s, _) = store.create_session(new_session(&j)).await.unwrap();
        ids.push(s.id);
    }
    // Waiting since 10, 20, 30, 40: the second's lease has lapsed, the third's is held.
    for (k, id) in ids.iter().enumerate() {
        sqlx::query("UPDATE sessions SET status = 'running', updated_at = $1 WHERE id = $2")
            .bind(10 * (k as i64 + 1))
            .bind(id.to_string())
            .execute(&store.pool)
            .await
            .unwrap();
    }
    let lease = |id: SessionId, until: i64| {
        sqlx::query("UPDATE sessions SET lease_owner = 'gone', lease_until = $1 WHERE id = $2")
            .bind(until)
            .bind(id.to_string())
    };
    lease(ids[1], 1).execute(&store.pool).await.unwrap();
    lease(ids[2], i64::MAX).execute(&store.pool).await.unwrap();
    let mut taken = Vec::new();
    while let Some((id, _)) = store
        .claim_session(SessionStatus::Running, "a", LEASE)
        .await
        .unwrap()
    {
        taken.push(id);
        assert!(taken.len() <= 3, "claimed {taken:?}");
    }
    assert_eq!(taken, [ids[0], ids[1], ids[3]]);
}

async fn session_claims_on(store: Store) {
    let j = job(&store).await;
    let (s, _) = store
        .create_session(NewSession {
            job: j.id,
            stage: Stage::Solving,
            status: SessionStatus::Running,
            state: json!({"n": 0}).to_string(),
            iterand: None,
            summary: json!({}),
            events: vec![],
        })
        .await
        .unwrap();
    assert!(
        store
            .claim_session(SessionStatus::Finished, "a", LEASE)
            .await
            .unwrap()
            .is_none()
    );
    assert_eq!(
        store
            .claim_session(SessionStatus::Running, "a", LEASE)
            .await
            .unwrap(),
        Some((s.id, 0))
    );
    assert!(
        store
            .claim_session(SessionStatus::Running, "b", LEASE)
            .await
            .unwrap()
            .is_none()
    );
    assert!(store.renew_session(s.id, "a", 0, LEASE).await.unwrap());
    assert!(!store.renew_session(s.id, "b", 0, LEASE).await.unwrap());
    // A commit (anyone's) moves the session on and frees the lease.
    let mut t = t2_for(s.id);
    t.status = SessionStatus::Running;
    store.commit_transition(t).await.unwrap();
    assert!(!store.renew_session(s.id, "a", 0, LEASE).await.unwrap());
    assert_eq!(
        store
            .claim_session(SessionStatus::Running, "b", LEASE)
            .await
            .unwrap(),
        Some((s.id, 1))
    );
    store.release_session(s.id, "b").await.unwrap();
    assert_eq!(
        store
            .claim_session(SessionStatus::Running, "c", LEASE)
            .await
            .unwrap(),
        Some((s.id, 1))
    );
    // A commit that keeps the lease (its worker goes on with the next stage): nobody else
    // claims the session, and the holder renews it at the new revision.
    let mut t = t2_for(s.id);
    t.expected_revision = 1;
    t.status = SessionStatus::Running;
    t.lease = Some(Lease {
        owner: "c".into(),
        duration: LEASE,
    });
    store.commit_transition(t).await.unwrap();
    assert!(
        store
            .claim_session(SessionStatus::Running, "d", LEASE)
            .await
            .unwrap()
            .is_none()
    );
    assert!(store.renew_session(s.id, "c", 2, LEASE).await.unwrap());
    // Kept for no time at all, the lease has run out at once: the stage is free again.
    let mut t = t2_for(s.id);
    t.expected_revision = 2;
    t.status = SessionStatus::Running;
    t.lease = Some(Lease {
        owner: "c".into(),
        duration: Duration::ZERO,
    });
    store.commit_transition(t).await.unwrap();
    tokio::time::sleep(Duration::from_millis(5)).await;
    assert_eq!(
        store
            .claim_session(SessionStatus::Running, "d", LEASE)
            .await
            .unwrap(),
        Some((s.id, 3))
    );
}

#[tokio::test]
async fn event_numbers_are_gap_free_under_concurrency() {
    let (_d, store) = fresh().await;
    event_numbers_on(store).await;
}

async fn event_numbers_on(store: Store) {
    let run = store.create_run(new_run()).await.unwrap();
    let mut tasks = Vec::new();
    for i in 0..40 {
        let s = store.clone();
        tasks.push(tokio::spawn(async move {
            s.append_event(
                EventStream::Run(run.id),
                NewEvent::new(EventKind::Progress, json!({"i": i})),
            )
            .await
            .unwrap()
            .seq
        }));
    }
    let mut seqs = Vec::new();
    for t in tasks {
        seqs.push(t.await.unwrap());
    }
    seqs.sort();
    assert_eq!(seqs, (2..=41).collect::<Vec<i64>>());
    let after = store
        .events_after(EventStream::Run(run.id), 39, 100)
        .await
        .unwrap();
    assert_eq!(after.iter().map(|e| e.seq).collect::<Vec<_>>(), [40, 41]);
    // An event for a stream without an owner is refused.
    assert!(matches!(
        store
            .append_event(
                EventStream::Run(RunId::new()),
                NewEvent::new(EventKind::Progress, json!({}))
            )
            .await,
        Err(StoreError::Constraint(_))
    ));
}

/// A session stored before migration 0002 gets its summary from its state when the store
/// opens the file: the state without the history and plans, with `has_fine_plan`.
#[tokio::test]
async fn migration_0002_fills_the_summary_of_older_sessions() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("old.db");
    let only_first = d.path().join("migrations");
    std::fs::create_dir(&only_first).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../migrations/sqlite");
    std::fs::copy(
        root.join("0001_initial.sql"),
        only_first.join("0001_initial.sql"),
    )
    .unwrap();
    {
        let opts = sqlx::sqlite::SqliteConnectOptions::new()
            .filename(&path)
            .create_if_missing(true);
        let pool = sqlx::SqlitePool::connect_with(opts).await.unwrap();
        sqlx::migrate::Migrator::new(only_first.as_path())
            .await
            .unwrap()
            .run(&pool)
            .await
            .unwrap();
        let state = json!({"stage": "accepted", "operations": {"operations": [1, 2]},
            "history": [{"big": "x"}], "coarse": {}, "fine": {"plan": []}, "problem": {},
            "iterand": {}, "report": {"consistent": true}});
        sqlx::query("INSERT INTO libraries (id, name, version, body, created_at) VALUES ('l', 'n', '1', '{}', 0)")
            .execute(&pool)
            .await
            .unwrap();
        sqlx::query("INSERT INTO jobs (id, library_id, name, scenario, limits, created_at) VALUES ('00000000-0000-7000-8000-000000000001', 'l', 'j', '{}', '{}', 0)")
            .execute(&pool)
            .await
            .unwrap();
        sqlx::query("INSERT INTO sessions (id, job_id, stage, status, revision, iteration, state, created_at, updated_at) VALUES ('00000000-0000-7000-8000-000000000002', '00000000-0000-7000-8000-000000000001', 'accepted', 'finished', 7, 2, $1, 0, 0)")
            .bind(state.to_string())
            .execute(&pool)
            .await
            .unwrap();
        pool.close().await;
    }
    let store = Store::open(&path).await.unwrap();
    let id: SessionId = "00000000-0000-7000-8000-000000000002".parse().unwrap();
    let s = store.get_session_summary(id).await.unwrap();
    assert_eq!(s.revision, 7);
    assert_eq!(
        s.summary.to_value(),
        json!({"stage": "accepted", "operations": {"operations": [1, 2]},
               "report": {"consistent": true}, "has_fine_plan": true})
    );
    // The state itself is untouched but for its iterand, which migration 0010 moves to its
    // own column.
    let full = store.get_session(id).await.unwrap();
    assert_eq!(full.state["history"], json!([{"big": "x"}]));
    assert_eq!(full.state.get("iterand"), None);
    assert_eq!(full.iterand, json!({}));
    store.close().await;
}

/// The schema's own rules hold whoever writes to the database, not only the store's methods.
#[tokio::test]
async fn the_schema_keeps_versions_immutable_and_references_whole() {
    let (_d, store) = fresh().await;
    schema_rules_on(store).await;
}

async fn schema_rules_on(store: Store) {
    let pool = store.pool.clone();
    let lib = library(&store, "ce4", "1").await;
    // Library versions are immutable (a trigger), even to a direct UPDATE.
    let r = sqlx::query("UPDATE libraries SET body = '{}' WHERE id = $1")
        .bind(lib.id.to_string())
        .execute(&pool)
        .await;
    assert!(r.is_err(), "{r:?}");
    // A job must name a stored library.
    let r = sqlx::query(
        "INSERT INTO jobs (id, library_id, name, scenario, limits, created_at)
         VALUES ('j', 'no-such-library', 'x', '{}', '{}', 0)",
    )
    .execute(&pool)
    .await;
    assert!(r.is_err(), "foreign keys are on: {r:?}");
    // Whether session states must be JSON depends on the backend: see
    // `session_json_that_is_not_json_is_refused_or_reported`.
}

/// An iteration's JSON that is not JSON never reaches a reader as JSON: SQLite's schema refuses
/// it; on PostgreSQL, which checks those columns where they are read (migration 0004), the
/// read reports the column as corrupt.
#[tokio::test]
async fn iteration_json_that_is_not_json_is_refused_or_reported() {
    let (_d, store) = fresh().await;
    iteration_json_on(store).await;
}

async fn iteration_json_on(store: Store) {
    let j = job(&store).await;
    let (s, _) = store.create_session(new_session(&j)).await.unwrap();
    let r = sqlx::query(
        "INSERT INTO iterations (session_id, number, fine_plan, created_at, updated_at)
         VALUES ($1, 1, '{\"steps\": [', 0, 0)",
    )
    .bind(s.id.to_string())
    .execute(&store.pool)
    .await;
    match store.backend() {
        Backend::Sqlite => assert!(r.is_err(), "{r:?}"),
        Backend::Postgres => {
            r.unwrap();
            match store.get_iteration(s.id, 1).await {
                Err(StoreError::Corrupt(m)) => assert!(m.contains("fine plan"), "{m}"),
                other => panic!("expected a corrupt fine plan, got {other:?}"),
            }
            assert!(matches!(
                store.list_iterations(s.id).await,
                Err(StoreError::Corrupt(_))
            ));
        }
    }
}

/// A session's state or summary that is not JSON: SQLite refuses it; PostgreSQL, which
/// checks these columns where they are read (migration 0007), reports it as corrupt with the
/// column named.
#[tokio::test]
async fn session_json_that_is_not_json_is_refused_or_reported() {
    let (_d, store) = fresh().await;
    session_json_on(store).await;
}

async fn session_json_on(store: Store) {
    let j = job(&store).await;
    let (s, _) = store.create_session(new_session(&j)).await.unwrap();
    let state =
        sqlx::query("UPDATE session_states SET state = '{\"stage\": ' WHERE session_id = $1")
            .bind(s.id.to_string())
            .execute(&store.pool)
            .await;
    let summary = sqlx::query("UPDATE sessions SET summary = '[1,' WHERE id = $1")
        .bind(s.id.to_string())
        .execute(&store.pool)
        .await;
    match store.backend() {
        Backend::Sqlite => {
            assert!(state.is_err(), "{state:?}");
            assert!(summary.is_err(), "{summary:?}");
            store.get_session(s.id).await.unwrap();
        }
        Backend::Postgres => {
            state.unwrap();
            summary.unwrap();
            match store.get_session(s.id).await {
                Err(StoreError::Corrupt(m)) => assert!(m.contains("session state"), "{m}"),
                other => panic!("expected a corrupt state, got {other:?}"),
            }
            match store.get_session_summary(s.id).await {
                Err(StoreError::Corrupt(m)) => assert!(m.contains("session summary"), "{m}"),
                other => panic!("expected a corrupt summary, got {other:?}"),
            }
        }
    }
}

/// Reads of a session's row keep their connections out of the pool between reads
/// (`stash`): they go on answering, an unknown session included, and closing the store is not
/// held up by them.
#[tokio::test]
async fn kept_read_connections_answer_and_let_the_store_close() {
    let (_d, store) = fresh().await;
    kept_reads_on(store).await;
}

async fn kept_reads_on(store: Store) {
    let j = job(&store).await;
    let (s, _) = store
        .create_session(NewSession {
            iterand: None,
            summary: json!({"n": 1}),
            ..new_session(&j)
        })
        .await
        .unwrap();
    // Concurrent reads, so that several connections are kept.
    let reads: Vec<_> = (0..20)
        .map(|_| {
            let store = store.clone();
            tokio::spawn(async move { store.get_session_summary(s.id).await })
        })
        .collect();
    for r in reads {
        assert_eq!(r.await.unwrap().unwrap().id, s.id);
    }
    assert!(matches!(
        store.get_session_summary(SessionId::new()).await,
        Err(StoreError::NotFound { .. })
    ));
    assert_eq!(store.get_session_summary(s.id).await.unwrap().revision, 0);
    tokio::time::timeout(Duration::from_secs(10), store.close())
        .await
        .expect("the store closes with read connections kept");
}

/// With one read connection nothing is kept (it would be the pool's last), so the other reads
/// still get it.
#[tokio::test]
async fn a_pool_of_one_keeps_no_read_connection() {
    let dir = tempfile::tempdir().unwrap();
    let location = Location::Sqlite(dir.path().join("t.db"));
    let pools = Pools {
        connections: Some(1),
        writers: None,
    };
    let store = Store::connect_with(&location, pools).await.unwrap();
    let j = job(&store).await;
    let (s, _) = store.create_session(new_session(&j)).await.unwrap();
    store.get_session_summary(s.id).await.unwrap();
    let listed = tokio::time::timeout(
        Duration::from_secs(10),
        store.list_sessions(j.id, page(10, None)),
    )
    .await
    .expect("the pool's one connection is free");
    assert_eq!(listed.unwrap().items.len(), 1);
}

#[tokio::test]
async fn a_stale_revision_writes_nothing() {
    let (_d, store) = fresh().await;
    stale_revision_on(store).await;
}

async fn stale_revision_on(store: Store) {
    let j = job(&store).await;
    let (s, _) = store
        .create_session(NewSession {
            job: j.id,
            stage: Stage::OperationPlanning,
            status: SessionStatus::WaitingOperator,
            state: json!({"n": 0}).to_string(),
            iterand: None,
            summary: json!({}),
            events: vec![],
        })
        .await
        .unwrap();
    let mut t = t2_for(s.id);
    t.state = json!({"n": 1}).to_string();
    store.commit_transition(t.clone()).await.unwrap();
    assert!(matches!(
        store.commit_transition(t).await,
        Err(StoreError::StaleRevision {
            expected: 0,
            current: 1
        })
    ));
    assert_eq!(
        store.get_session(s.id).await.unwrap().state,
        json!({"n": 1})
    );
}

/// A store that caches session rows answers reads with what its commits wrote: the same
/// rows a store without the cache reads from the file, at every revision, and a stale
/// commit changes neither.
#[tokio::test]
async fn cached_session_rows_are_the_stored_rows() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.db");
    let store = Store::open(&path).await.unwrap().with_summary_cache(2);
    let plain = Store::open(&path).await.unwrap();
    let j = job(&store).await;
    let mut ids = Vec::new();
    for n in 0..3 {
        let (s, _) = store
            .create_session(NewSession {
                job: j.id,
                stage: Stage::OperationPlanning,
                status: SessionStatus::WaitingOperator,
                state: json!({"n": n}).to_string(),
                iterand: None,
                summary: json!({"n": n}),
                events: vec![],
            })
            .await
            .unwrap();
        ids.push(s.id);
    }
    for round in 1..=3 {
        for id in &ids {
            let mut t = t2_for(*id);
            t.expected_revision = round - 1;
            t.summary = json!({"round": round});
            t.last_error = (round == 2).then(|| json!({"code": "x"}));
            let (committed, _) = store.commit_transition(t.clone()).await.unwrap();
            assert!(matches!(
                store.commit_transition(t).await,
                Err(StoreError::StaleRevision { .. })
            ));
            let cached = store.get_session_summary(*id).await.unwrap();
            assert_eq!(cached, committed);
            assert_eq!(cached, plain.get_session_summary(*id).await.unwrap());
            assert_eq!(cached.revision, round);
        }
    }
    // Two rows are kept: the first session's was read from the file again, and is right.
    for id in &ids {
        assert_eq!(
            store.get_session_summary(*id).await.unwrap(),
            plain.get_session_summary(*id).await.unwrap()
        );
    }
}

/// The same tests on PostgreSQL (a fresh database each), and what only several servers on
/// one database can show.
mod postgres {
    use super::*;

    async fn store() -> Option<Store> {
        let admin = testing::postgres_admin_url()?;
        let location = testing::fresh_postgres(&admin).await.unwrap();
        Some(Store::connect(&location).await.unwrap())
    }

    macro_rules! on_postgres {
        ($($name:ident => $f:path),* $(,)?) => {$(
            #[tokio::test]
            async fn $name() {
                let Some(store) = store().await else {
                    eprintln!("skipped: HPOM_TEST_POSTGRES is not set");
                    return;
                };
                assert_eq!(store.backend(), Backend::Postgres);
                $f(store).await;
            }
        )*};
    }

    on_postgres!(
        transitions_check_the_revision_and_write_everything_at_once => transitions_on,
        run_lifecycle => run_lifecycle_on,
        cancelling_queued_and_running_runs => cancelling_on,
        lapsed_leases_pass_to_another_server => lapsed_leases_on,
        session_stages_are_claimed_once => session_claims_on,
        sessions_are_claimed_oldest_first_free_or_lapsed => claim_order_on,
        event_numbers_are_gap_free_under_concurrency => event_numbers_on,
        the_schema_keeps_versions_immutable_and_references_whole => schema_rules_on,
        a_stale_revision_writes_nothing => stale_revision_on,
        iteration_json_that_is_not_json_is_refused_or_reported => iteration_json_on,
        session_json_that_is_not_json_is_refused_or_reported => session_json_on,
        kept_read_connections_answer_and_let_the_store_close => kept_reads_on,
        a_transition_writes_the_iterand_only_when_it_gives_one => iterand_on,
    );

    /// A transition is one statement on PostgreSQL, whose snapshot is taken before it waits
    /// for the session's row lock: an event appended by the lock's holder meanwhile is not in
    /// that snapshot, so the transition's events first take its number. The statement then
    /// fails on the stream's unique numbering, writes nothing, and runs again: the
    /// transition's events follow the appended one, and nothing is written twice.
    #[tokio::test]
    async fn a_transition_numbers_its_events_after_one_appended_while_it_waited() {
        let Some(store) = store().await else {
            eprintln!("skipped: HPOM_TEST_POSTGRES is not set");
            return;
        };
        let j = job(&store).await;
        let (s, _) = store.create_session(new_session(&j)).await.unwrap();
        let stream = EventStream::Session(s.id);
        // Another writer holds the row lock and has numbered an event (1), not yet committed.
        let mut other = store.pool.begin().await.unwrap();
        let appended = crate::events::append(
            Backend::Postgres,
            &mut other,
            stream,
            &NewEvent::new(EventKind::PlannerProgress, json!({})),
            Timestamp::now(),
        )
        .await
        .unwrap();
        assert_eq!(appended.seq, 1);
        let t = Transition {
            session: s.id,
            expected_revision: 0,
            stage: Stage::OperationPlanning,
            status: SessionStatus::WaitingOperator,
            iteration: 1,
            state: json!({"n": 1}).to_string(),
            iterand: None,
            summary: json!({"n": 1}),
            last_error: None,
            iterations: vec![IterationWrite {
                number: 1,
                coarse_plan: Some(JsonText::from_value(&json!({"behaviors": 1}))),
                ..Default::default()
            }],
            events: vec![
                NewEvent::new(EventKind::Stage, json!({})),
                NewEvent::new(EventKind::ReportReady, json!({})),
            ],
            execution: vec![],
            lease: None,
        };
        let committing = tokio::spawn({
            let store = store.clone();
            async move { store.commit_transition(t).await }
        });
        // Long enough for the statement to start and wait for the lock.
        tokio::time::sleep(Duration::from_millis(300)).await;
        assert!(
            !committing.is_finished(),
            "the transition waits for the row lock"
        );
        other.commit().await.unwrap();
        let (summary, events) = committing.await.unwrap().unwrap();
        assert_eq!(summary.revision, 1);
        assert_eq!(events.iter().map(|e| e.seq).collect::<Vec<_>>(), [2, 3]);
        let stored = store.events_after(stream, 0, 100).await.unwrap();
        assert_eq!(
            stored
                .iter()
                .map(|e| (e.seq, e.kind.as_str()))
                .collect::<Vec<_>>(),
            [(1, "planner_progress"), (2, "stage"), (3, "report_ready")]
        );
        let it = store.get_iteration(s.id, 1).await.unwrap();
        assert!(it.artifacts.coarse_plan.is_some());
        assert_eq!(
            store.get_session(s.id).await.unwrap().state,
            json!({"n": 1})
        );
    }

    /// Four servers (four pools on one database) claiming at once: every run is taken by
    /// exactly one of them, and the migrations, run by all four at once, applied once.
    #[tokio::test]
    async fn concurrent_claims_take_each_run_once() {
        let Some(admin) = testing::postgres_admin_url() else {
            eprintln!("skipped: HPOM_TEST_POSTGRES is not set");
            return;
        };
        let location = testing::fresh_postgres(&admin).await.unwrap();
        let opened = futures_join_all((0..4).map(|_| Store::connect(&location))).await;
        let stores: Vec<Store> = opened.into_iter().map(|s| s.unwrap()).collect();
        let mut ids = Vec::new();
        for _ in 0..40 {
            ids.push(stores[0].create_run(new_run()).await.unwrap().id);
        }
        let mut tasks = Vec::new();
        for (i, s) in stores.iter().enumerate() {
            let s = s.clone();
            tasks.push(tokio::spawn(async move {
                let mut mine = Vec::new();
                while let Some(run) = s.claim_run(&format!("s{i}"), LEASE).await.unwrap() {
                    mine.push(run.id);
                }
                mine
            }));
        }
        let mut claimed = Vec::new();
        for t in tasks {
            claimed.extend(t.await.unwrap());
        }
        claimed.sort();
        ids.sort();
        assert_eq!(claimed, ids, "each run claimed exactly once");
        for id in ids {
            assert_eq!(stores[1].get_run(id).await.unwrap().attempts, 1);
        }
    }

    async fn futures_join_all<F: std::future::Future>(
        fs: impl Iterator<Item = F>,
    ) -> Vec<F::Output> {
        let handles: Vec<_> = fs.collect();
        let mut out = Vec::new();
        for f in handles {
            out.push(f.await);
        }
        out
    }
}

#[test]
fn locations_parse_and_hide_passwords() {
    let pg: Location = "postgres://hpom:s3cret@db:5432/hpom".parse().unwrap();
    assert_eq!(pg.backend(), Backend::Postgres);
    assert_eq!(pg.to_string(), "postgres://hpom:***@db:5432/hpom");
    assert_eq!(pg.to_arg(), "postgres://hpom:s3cret@db:5432/hpom");
    let no_password: Location = "postgresql://hpom@db/hpom".parse().unwrap();
    assert_eq!(no_password.to_string(), "postgresql://hpom@db/hpom");
    for (text, path) in [
        ("./hpom.db", "./hpom.db"),
        ("sqlite:///tmp/x.db", "/tmp/x.db"),
        ("sqlite:x.db", "x.db"),
    ] {
        let l: Location = text.parse().unwrap();
        assert_eq!(l, Location::Sqlite(path.into()), "{text}");
    }
}
