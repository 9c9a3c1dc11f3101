//! Claiming automatic work: the loop that gives this server's solver permits to planning
//! runs and session stages taken from the database.
//!
//! The database is the queue. A submitted run or a session entering an automatic stage is a
//! row; every server runs one claim loop, which holds a solver permit, claims one piece of
//! work with a lease ([`store::Store::claim_run`], [`store::Store::claim_session`]: `SELECT
//! ... FOR UPDATE SKIP LOCKED` on PostgreSQL), and hands both to a task. The task renews the
//! lease every [`Claims::heartbeat`] while it works; a renewal that fails (the lease ran out
//! and another server took the work, the session moved on, a client cancelled the run) stops
//! it. A server that dies stops renewing, and another server's loop takes the work once the
//! lease runs out.
//!
//! Waking: work queued on this server wakes its loop at once ([`Claims::wake`]). Work queued
//! on another server sharing a PostgreSQL database is found by polling every
//! [`Claims::poll`] (250 ms by default): plain polling of two indexed queries rather than
//! `LISTEN/NOTIFY`, because sqlx's backend-neutral driver has no listener and a poll also
//! finds the lapsed leases, which no notification announces. A SQLite file has one server, so
//! its loop polls only as a safety net.
//!
//! Runs and sessions take turns at the head of the loop, so neither starves the other. A
//! session is claimed once per round: its worker keeps the lease through the round's later
//! automatic stages ([`crate::sessions`]), queueing for a permit like any other work.

use crate::claims::Claims;
use crate::planning::Planner;
use crate::sessions::SessionRunner;
use std::sync::Arc;
use std::time::Duration;

enum Work {
    Run(Box<store::PlanningRun>),
    Session(store::SessionId, i64),
}

async fn claim(
    store: &store::Store,
    claims: &Claims,
    sessions_first: bool,
) -> Result<Option<Work>, store::StoreError> {
    for turn in 0..2 {
        let found = if (turn == 0) == sessions_first {
            store
                .claim_session(store::SessionStatus::Running, &claims.owner, claims.lease)
                .await?
                .map(|(id, rev)| Work::Session(id, rev))
        } else {
            store
                .claim_run(&claims.owner, claims.lease)
                .await?
                .map(|r| Work::Run(Box::new(r)))
        };
        if found.is_some() {
            return Ok(found);
        }
    }
    Ok(None)
}

/// The claim loop of this server; ends at shutdown.
pub async fn claim_loop(planner: Arc<Planner>, sessions: Arc<SessionRunner>, claims: Claims) {
    let (permits, tracker) = planner.pool();
    let shutdown = planner.shutdown_token();
    let mut sessions_first = false;
    loop {
        let permit = tokio::select! {
            p = permits.clone().acquire_owned() => match p {
                Ok(p) => p,
                Err(_) => return,
            },
            _ = shutdown.cancelled() => return,
        };
        sessions_first = !sessions_first;
        match claim(planner.store(), &claims, sessions_first).await {
            Ok(Some(Work::Run(run))) => {
                let planner = planner.clone();
                tracker.spawn(async move {
                    let _permit = permit;
                    planner.solve(*run).await;
                });
            }
            Ok(Some(Work::Session(id, revision))) => {
                let sessions = sessions.clone();
                let permits = permits.clone();
                tracker.spawn(async move {
                    sessions.run_claimed(id, revision, permit, permits).await;
                });
            }
            Ok(None) => {
                drop(permit);
                tokio::select! {
                    _ = claims.wake.notified() => {}
                    _ = tokio::time::sleep(claims.poll) => {}
                    _ = shutdown.cancelled() => return,
                }
            }
            Err(e) => {
                drop(permit);
                tracing::warn!(error = %e, "cannot claim work; trying again");
                tokio::select! {
                    _ = tokio::time::sleep(claims.poll.max(Duration::from_millis(500))) => {}
                    _ = shutdown.cancelled() => return,
                }
            }
        }
    }
}
