//! Claims and leases: lapsed leases pass on, session stages are claimed once, oldest first.

use super::sessions::t2_for;
use super::*;

#[tokio::test]
async fn lapsed_leases_pass_to_another_server() {
    let (_d, store) = fresh().await;
    lapsed_leases_on(store).await;
}

pub(super) async fn lapsed_leases_on(store: Store) {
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

pub(super) async fn claim_order_on(store: Store) {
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

pub(super) async fn session_claims_on(store: Store) {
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
