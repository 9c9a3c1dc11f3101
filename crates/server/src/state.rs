//! The application state shared by every handler.

use crate::claims::Claims;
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
    /// How this server claims automatic work.
    pub claims: Claims,
}

impl AppState {
    /// The state over an opened store. Starts nothing: [`AppState::start_work`] starts the
    /// claim loop.
    pub fn new(store: Store, config: Config) -> Self {
        let config = Arc::new(config);
        let hub = EventHub::new();
        let shutdown = CancellationToken::new();
        let claims = Claims::new(store.backend(), config.lease, config.poll_interval);
        let planner = Arc::new(Planner::new(
            store.clone(),
            hub.clone(),
            config.clone(),
            shutdown.clone(),
            claims.clone(),
        ));
        let mut sessions =
            SessionRunner::new(store.clone(), hub.clone(), shutdown.clone(), claims.clone());
        sessions.jobs = JobCache::new(
            config.stored_document_limits(),
            terrain::DecodeLimits {
                max_cells: config
                    .terrain_limits
                    .max_cells
                    .max(crate::config::DEFAULT_MAX_TERRAIN_CELLS),
            },
        );
        sessions.planners = config.planners.clone();
        sessions.solver_nice = config.solver_nice;
        sessions.signoff_quorum = config.signoff_quorum;
        let sessions = Arc::new(sessions);
        AppState {
            sessions,
            store,
            config,
            hub,
            planner,
            shutdown,
            claims,
        }
    }

    /// Starts claiming planning runs and session stages from the database (until shutdown).
    pub fn start_work(&self) {
        let (_, tracker) = self.planner.pool();
        tracker.spawn(crate::work::claim_loop(
            self.planner.clone(),
            self.sessions.clone(),
            self.claims.clone(),
        ));
    }

    /// How often an event stream that has caught up reads again without a wake-up: other
    /// servers sharing a PostgreSQL database append events this server hears nothing of.
    pub fn event_poll(&self) -> std::time::Duration {
        match self.store.backend() {
            store::Backend::Postgres => self.config.poll_interval,
            store::Backend::Sqlite => std::time::Duration::from_secs(15),
        }
    }
}
