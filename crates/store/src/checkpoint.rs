//! SQLite's WAL checkpoints, taken off the commit path.
//!
//! In WAL mode a commit appends pages to the write-ahead log, and a *checkpoint* copies them
//! back into the database file (syncing both) so that the log can start again from its
//! beginning. By default SQLite checkpoints inside the commit that takes the log past 1,000
//! pages, on the committing connection. With one write connection that queues every
//! writer of the server ([`crate::Store`]), that commit held the queue for the whole copy:
//! under the load benchmark (about 23 log pages a millisecond) a commit took 0.15 ms at the
//! median and 15 ms at the 99th percentile, and checkpoints were about a third of the time
//! the write connection was busy.
//!
//! So the store turns automatic checkpoints off (`PRAGMA wal_autocheckpoint = 0` on every
//! connection) and takes them itself, every [`EVERY`], in two passes, as SQLite's
//! documentation suggests for applications that want commits free of checkpoint work
//! ("run checkpoints in a separate thread"):
//!
//! 1. a `PASSIVE` checkpoint on a read connection: it copies what the log holds now while
//!    writers go on appending (it never takes the write lock), which is most of the work;
//! 2. if the log was not empty, a `PASSIVE` checkpoint on the write connection, in the
//!    writers' queue: it copies only what was appended during the first pass, and since no
//!    write comes between it and the next one, the next write finds the log wholly copied
//!    and starts it again from its beginning. (With the first pass alone, writes never
//!    paused between a checkpoint's end and the next write, so the log was never restarted
//!    and grew to 190 MB over the benchmark.)
//!
//! Measured with the load benchmark on 2 cores (`cargo bench -p cli --bench load`): a
//! commit's mean time 0.49 → 0.21 ms, 100 sessions to acceptance 1.99 → 1.68 s (medians of 6
//! interleaved runs, 1.52–2.30 s against 1.49–1.94 s), the log's file at most 27 MB. SQLite
//! still checkpoints when the last connection closes. Durability is unchanged: a checkpoint
//! syncs the log before it copies, whoever runs it.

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
