//! Events: gap-free numbers under concurrency.

use super::*;

#[tokio::test]
async fn event_numbers_are_gap_free_under_concurrency() {
    let (_d, store) = fresh().await;
    event_numbers_on(store).await;
}

pub(super) async fn event_numbers_on(store: Store) {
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
