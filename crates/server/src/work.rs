//! Claiming automatic work: the loop that gives this server's solver permits to planning
//! runs and session stages taken from the database.
//!
//! The database is the queue. Every server runs one claim loop, which holds a solver permit,
//! claims one piece of work with a lease ([`store::Store::claim_run`],
//! [`store::Store::claim_session`]), and hands both to a task that renews the lease every
//! [`Claims::heartbeat`]; a failed renewal stops it, and a dead server's work is taken up
//! once its lease runs out. Local work wakes the loop at once ([`Claims::wake`]); other
//! servers' work is found by polling every [`Claims::poll`]. Runs and sessions take turns at
//! the head of the loop.
//!
//! Design: docs/design/server.md (claiming automatic work)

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
