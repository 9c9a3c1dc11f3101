//! The same tests on PostgreSQL (a fresh database each), and what only several servers on
//! one database can show.

use super::claims::*;
use super::documents::*;
use super::events::*;
use super::open::*;
use super::runs::*;
use super::sessions::*;
use super::terrains::*;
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
    terrains_are_stored_once_per_kind_and_hash => terrains_on,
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
        durable: false,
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

async fn futures_join_all<F: std::future::Future>(fs: impl Iterator<Item = F>) -> Vec<F::Output> {
    let handles: Vec<_> = fs.collect();
    let mut out = Vec::new();
    for f in handles {
        out.push(f.await);
    }
    out
}
