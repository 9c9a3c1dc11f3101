//! Sessions: transitions (compare-and-swap on the revision), iterands, stored JSON, cached rows, migration 0002.

use super::*;

#[tokio::test]
async fn transitions_check_the_revision_and_write_everything_at_once() {
    let (_d, store) = fresh().await;
    transitions_on(store).await;
}

pub(super) async fn transitions_on(store: Store) {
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
    let t = first_transition(&store, s.id).await;
    let t2 = artifacts_accumulate(&store, s.id, t).await;
    two_iterations_at_once(&store, s.id, &t2).await;
    refused_writes_write_nothing(&store, s.id, t2).await;
}

/// The first transition commits, is stale the second time, and numbers its events on.
async fn first_transition(store: &Store, id: SessionId) -> Transition {
    let t = Transition {
        session: id,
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
        durable: false,
    };
    let (s1, evs) = store.commit_transition(t.clone()).await.unwrap();
    assert_eq!(s1.revision, 1);
    assert_eq!(s1.stage, Stage::CoarseBehaviors);
    let sum = store.get_session_summary(id).await.unwrap();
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
            .events_after(EventStream::Session(id), 0, 100)
            .await
            .unwrap()
            .len(),
        3
    );
    t
}

/// A later write keeps the artifacts it does not set; execution records are logged.
async fn artifacts_accumulate(store: &Store, id: SessionId, t: Transition) -> Transition {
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
        .list_execution(id, ExecutionKind::Signoff)
        .await
        .unwrap();
    assert_eq!(signed.len(), 1);
    assert_eq!((signed[0].revision, signed[0].record.iteration), (2, 1));
    assert_eq!(signed[0].record.body, json!({"by": "fd"}));
    assert!(
        store
            .list_execution(id, ExecutionKind::Telemetry)
            .await
            .unwrap()
            .is_empty()
    );
    let it = store.get_iteration(id, 1).await.unwrap();
    assert_eq!(
        it.artifacts.coarse_plan,
        Some(JsonText::from_value(&json!({"behaviors": 3})))
    );
    assert_eq!(
        it.artifacts.domain_standard.as_deref(),
        Some("(define (domain x))")
    );
    assert_eq!(store.list_iterations(id).await.unwrap().len(), 1);
    assert!(matches!(
        store.get_iteration(id, 2).await,
        Err(StoreError::NotFound { .. })
    ));
    t2
}

/// Two iterations written at once (one finished, the next begun), a number twice.
async fn two_iterations_at_once(store: &Store, id: SessionId, t2: &Transition) {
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
    let its = store.list_iterations(id).await.unwrap();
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
}

/// An iteration numbered below 1, or a missing session: nothing is written.
async fn refused_writes_write_nothing(store: &Store, id: SessionId, t2: Transition) {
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
    assert_eq!(store.get_session_summary(id).await.unwrap().revision, 3);
    // A missing session is not found, not stale.
    let mut t3 = t2_for(SessionId::new());
    t3.expected_revision = 0;
    assert!(matches!(
        store.commit_transition(t3).await,
        Err(StoreError::NotFound { .. })
    ));
}

pub(super) fn t2_for(id: SessionId) -> Transition {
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
        durable: false,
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

pub(super) async fn iterand_on(store: Store) {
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

/// An iteration's JSON that is not JSON never reaches a reader as JSON: SQLite's schema refuses
/// it; on PostgreSQL, which checks those columns where they are read (migration 0004), the
/// read reports the column as corrupt.
#[tokio::test]
async fn iteration_json_that_is_not_json_is_refused_or_reported() {
    let (_d, store) = fresh().await;
    iteration_json_on(store).await;
}

pub(super) async fn iteration_json_on(store: Store) {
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

pub(super) async fn session_json_on(store: Store) {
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

#[tokio::test]
async fn a_stale_revision_writes_nothing() {
    let (_d, store) = fresh().await;
    stale_revision_on(store).await;
}

pub(super) async fn stale_revision_on(store: Store) {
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
