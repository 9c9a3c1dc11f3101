//! SQLite's WAL checkpoints, taken off the commit path.
//!
//! The store turns automatic checkpoints off (`PRAGMA wal_autocheckpoint = 0` on every
//! connection) and takes them itself, every [`EVERY`], in two passes: a `PASSIVE`
//! checkpoint on a read connection, then, if the log was not empty, one on the write
//! connection in the writers' queue, so that the next write restarts the log. Durability is
//! unchanged: a checkpoint syncs the log before it copies, whoever runs it.
//!
//! Design: docs/design/storage.md (WAL checkpoints off the commit path, with measurements)

use sqlx::AnyPool;
use std::sync::Weak;
use std::time::Duration;

/// How often the store checkpoints its SQLite file.
pub(crate) const EVERY: Duration = Duration::from_millis(250);

/// Runs the checkpoints of the file that `pool` reads and `writer` writes, every
/// [`EVERY`], until the store is dropped (`alive` gone) or closed.
pub(crate) fn spawn(pool: AnyPool, writer: AnyPool, alive: Weak<()>) {
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(EVERY);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        tick.tick().await;
        // The log's length after the last second pass: while it stays so, nothing was
        // written since, and the next write restarts the log anyway.
        let mut settled = None;
        loop {
            tick.tick().await;
            if alive.strong_count() == 0 || pool.is_closed() || writer.is_closed() {
                return;
            }
            let log = match passive(&pool).await {
                Ok(log) => log,
                Err(e) => {
                    if !pool.is_closed() {
                        tracing::warn!(error = %e, "WAL checkpoint failed; trying again");
                    }
                    continue;
                }
            };
            if log <= 0 || settled == Some(log) {
                continue;
            }
            match passive(&writer).await {
                Ok(log) => settled = Some(log),
                Err(e) if !writer.is_closed() => {
                    tracing::warn!(error = %e, "WAL checkpoint on the writer failed; trying again");
                }
                Err(_) => return,
            }
        }
    });
}

/// One `PASSIVE` checkpoint on a connection of `pool`; returns the log's length in pages.
async fn passive(pool: &AnyPool) -> Result<i64, sqlx::Error> {
    // (busy, pages in the log, pages copied)
    let (_, log, _): (i64, i64, i64) = sqlx::query_as("PRAGMA wal_checkpoint(PASSIVE)")
        .fetch_one(pool)
        .await?;
    Ok(log)
}
