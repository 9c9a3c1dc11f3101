//! Planning runs: their life cycle and cancellation.

use super::*;

#[tokio::test]
async fn run_lifecycle() {
    let (_d, store) = fresh().await;
    run_lifecycle_on(store).await;
}

pub(super) async fn run_lifecycle_on(store: Store) {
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

pub(super) async fn cancelling_on(store: Store) {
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
