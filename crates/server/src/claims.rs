//! How this server claims and holds automatic work (planning runs, session stages): its
//! owner id in leases, the lease and heartbeat, the poll interval and the wake-up of the
//! claim loop ([`crate::work`]).

use std::sync::Arc;
use std::time::Duration;
use store::Backend;
use tokio::sync::Notify;

/// How a server claims and holds work.
#[derive(Clone, Debug)]
pub struct Claims {
    /// This server's id in the leases it holds: unique per process.
    pub owner: Arc<str>,
    /// How long a claim lasts without renewal.
    pub lease: Duration,
    /// How often a task renews its lease (and sees remote cancellations).
    pub heartbeat: Duration,
    /// How often an idle loop looks for work anyway.
    pub poll: Duration,
    /// Wakes the claim loop: something was queued here.
    pub wake: Arc<Notify>,
}

impl Claims {
    /// Claims for a server on `backend` with `lease` and `poll` (see [`crate::Config`]).
    pub fn new(backend: Backend, lease: Duration, poll: Duration) -> Self {
        let owner = format!("{}/{}", std::process::id(), uuid::Uuid::now_v7().simple());
        Claims {
            owner: owner.into(),
            lease,
            heartbeat: (lease / 3).min(Duration::from_secs(1)),
            poll: match backend {
                Backend::Postgres => poll,
                Backend::Sqlite => Duration::from_secs(5),
            },
            wake: Arc::new(Notify::new()),
        }
    }
}
