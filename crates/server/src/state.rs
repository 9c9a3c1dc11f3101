//! The application state shared by every handler.

use crate::config::Config;
use crate::events::EventHub;
use crate::planning::Planner;
use crate::sessions::{JobCache, SessionRunner};
use std::sync::Arc;
use store::Store;
use tokio_util::sync::CancellationToken;

/// Everything a handler can reach. Cheap to clone.
#[derive(Clone)]
pub struct AppState {
    /// The database.
    pub store: Store,
    /// The configuration.
    pub config: Arc<Config>,
    /// Wakes event streams when something is appended.
    pub hub: EventHub,
    /// The planning worker pool.
    pub planner: Arc<Planner>,
    /// Runs the automatic stages of sessions (on the planner's pool).
    pub sessions: Arc<SessionRunner>,
    /// Cancelled when the server is shutting down (ends event streams, interrupts solves).
    pub shutdown: CancellationToken,
}

impl AppState {
    /// The state over an opened store. Starts nothing: [`Planner::recover`] takes up the
    /// queue left by an earlier process.
    pub fn new(store: Store, config: Config) -> Self {
        let config = Arc::new(config);
        let hub = EventHub::new();
        let shutdown = CancellationToken::new();
        let planner = Arc::new(Planner::new(
            store.clone(),
            hub.clone(),
            config.clone(),
            shutdown.clone(),
        ));
        let (permits, tracker) = planner.pool();
        let mut sessions = SessionRunner::new(
            store.clone(),
            hub.clone(),
            shutdown.clone(),
            permits,
            tracker,
        );
        sessions.jobs = JobCache::new(config.stored_document_limits());
        sessions.planners = config.planners.clone();
        let sessions = Arc::new(sessions);
        AppState {
            sessions,
            store,
            config,
            hub,
            planner,
            shutdown,
        }
    }
}
