//! Connections kept out of their pool between uses on the hottest paths (a session row's
//! reads and writes), so that sqlx's ping on return is not paid at every use.
//!
//! Only a use that succeeded puts its connection back; one that saw an error goes back to the
//! pool, and one idle here for [`crate::PING_IF_IDLE_FOR`] goes back too. At most half of a
//! pool is kept.
//!
//! Design: docs/design/storage.md (connections kept out of the pool)

use crate::Result;
use sqlx::pool::PoolConnection;
use sqlx::{Any, AnyPool};
use std::sync::Mutex;
use std::time::Instant;

/// At most this many connections wait here; the rest go back to the pool.
const CAPACITY: usize = 4;

/// The kept connections, each with the time it was put back.
#[derive(Debug)]
pub(crate) struct Stash {
    kept: Mutex<Kept>,
    /// How many may be kept: at most half of the pool's connections, so that the store's
    /// other reads, which take theirs from the pool, always find some.
    capacity: usize,
}

#[derive(Debug, Default)]
struct Kept {
    conns: Vec<(PoolConnection<Any>, Instant)>,
    /// Set by [`Stash::clear`]: nothing is kept any more, so that closing the pool, which
    /// waits for every connection, is not kept waiting by a read that finishes after.
    closed: bool,
}

impl Stash {
    /// A stash beside a pool of `pool_size` connections.
    pub(crate) fn new(pool_size: u32) -> Self {
        Stash {
            kept: Mutex::default(),
            capacity: CAPACITY.min(pool_size as usize / 2),
        }
    }

    /// A kept connection that was in use recently, or one from `pool`.
    pub(crate) async fn take(&self, pool: &AnyPool) -> Result<PoolConnection<Any>> {
        let kept = {
            let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
            let mut found = None;
            while let Some((conn, since)) = kept.conns.pop() {
                if since.elapsed() < crate::PING_IF_IDLE_FOR {
                    found = Some(conn);
                    break;
                }
                // Dropped here: back to the pool, which checks it before it is used again.
            }
            found
        };
        match kept {
            Some(conn) => Ok(conn),
            None => Ok(pool.acquire().await?),
        }
    }

    /// Keeps `conn`, which has just answered a read, if there is room.
    pub(crate) fn put(&self, conn: PoolConnection<Any>) {
        let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        if !kept.closed && kept.conns.len() < self.capacity {
            kept.conns.push((conn, Instant::now()));
        }
    }

    /// Hands every kept connection back to the pool and keeps none from now on (before the
    /// pool is closed, which waits for all of its connections).
    pub(crate) fn clear(&self) {
        let drained: Vec<_> = {
            let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
            kept.closed = true;
            kept.conns.drain(..).collect()
        };
        drop(drained);
    }
}
