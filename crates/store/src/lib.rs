//! The hpom service's storage: SQLite through sqlx, behind typed methods. No SQL is written
//! anywhere else in the workspace.
//!
//! What it stores (schema in the top-level `migrations/`, applied by [`Store::open`]):
//!
//! - **libraries**: HPOM domain libraries as JSON documents; a `(name, version)` pair is
//!   immutable once stored (a trigger refuses updates; storing the same pair again with the
//!   same body is a no-op, with another body a [`StoreError::LibraryVersionExists`]);
//! - **jobs**: a scenario (JSON) over one library version, with planner limits (JSON);
//! - **sessions**: the persisted state of a job's HITL state machine (`stage`, `status`,
//!   `revision`, iteration number, the machine's state as JSON, last error). A transition is
//!   written by [`Store::commit_transition`] in one transaction with its iteration artifacts
//!   and events, and only if the caller's `revision` is still current;
//! - **iterations**: per session and number, the artifacts of one HITL iteration (coarse plan,
//!   domain and problem in the extended and the standard form, planner output, fine plan,
//!   consistency report);
//! - **planning runs**: one solve of a PDDL domain and problem, with limits, status, progress
//!   and result; a durable queue for the server's worker pool ([`Store::recover_runs`] puts
//!   runs that were running at a crash back in the queue);
//! - **events**: per stream (a session or a planning run), numbered 1, 2, 3... so that a
//!   server-sent event stream resumes from `Last-Event-ID`.
//!
//! # Choices
//!
//! - **Runtime queries** (`query_as` + `bind`), never the compile-time `query!` macros, which
//!   need a database or an offline cache at build time. Every query is a `&'static str`.
//! - **One file, WAL, foreign keys on, `synchronous = NORMAL`**: a process crash (`kill -9`)
//!   loses nothing committed; a power cut may lose the last transactions since the previous
//!   WAL sync (the usual WAL trade-off, for far fewer fsyncs). A 5 s busy timeout. Write transactions that read first start with `BEGIN IMMEDIATE`, so two writers
//!   never deadlock on a lock upgrade.
//! - **Ids are UUIDv7** (time-ordered): lists are newest first and paginate by keyset on the
//!   id. Times are unix milliseconds ([`Timestamp`]).
//! - **Content is JSON text** (checked with `json_valid` in the schema) until the HPOM core
//!   defines its types; the store neither knows nor checks what is inside.
//! - **Event numbers** are assigned inside the inserting statement (`MAX(seq) + 1` for the
//!   stream), so they are gap-free and increasing per stream whatever the concurrency.
//! - Tests open real temporary database files through [`Store::open`] rather than
//!   `#[sqlx::test]`: that exercises the same connection settings and migrations as the
//!   server, and `#[sqlx::test]` would leave its databases in a `target/` folder inside the
//!   crate.

mod comparisons;
mod events;
mod execution;
mod ids;
mod jobs;
mod libraries;
mod runs;
mod sessions;
#[cfg(test)]
mod tests;

pub use comparisons::Comparison;
pub use events::{Event, EventStream, NewEvent};
pub use execution::{ExecutionKind, ExecutionRecord, ExecutionWrite};
pub use ids::{JobId, LibraryId, RunId, SessionId, Timestamp};
pub use jobs::{Job, JobSummary, NewJob};
pub use libraries::{Created, Library, LibrarySummary, NewLibrary};
pub use runs::{CancelOutcome, NewRun, PlanningRun, RunFinish, RunStatus, RunSummary};
pub use sessions::{Iteration, IterationWrite, NewSession, Session, SessionSummary, Transition};

use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::path::Path;
use std::str::FromStr;
use std::time::Duration;
use uuid::Uuid;

/// The migrations of `migrations/` at the workspace root, embedded at build time.
pub static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations");

/// Faults of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// No row has this id.
    #[error("{what} {id} not found")]
    NotFound {
        /// What was looked for (`library`, `job`, ...).
        what: &'static str,
        /// The id or key looked for.
        id: String,
    },
    /// The library version exists with a different body; versions are immutable.
    #[error("library {name} version {version} already exists with different content")]
    LibraryVersionExists {
        /// The library name.
        name: String,
        /// The version.
        version: String,
        /// The stored version's id.
        id: LibraryId,
    },
    /// The session changed since the revision the caller based its change on.
    #[error("stale revision {expected}: the session is at revision {current}")]
    StaleRevision {
        /// The revision the caller expected.
        expected: i64,
        /// The session's current revision.
        current: i64,
    },
    /// A constraint of the schema refused the write (a reference to a missing row, ...).
    #[error("constraint violated: {0}")]
    Constraint(String),
    /// A stored value does not read back (a bad id or JSON text): the file was changed outside.
    #[error("stored data is corrupt: {0}")]
    Corrupt(String),
    /// The migrations could not be applied.
    #[error("cannot migrate the database: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// Any other database fault (I/O, busy beyond the timeout, ...).
    #[error("database error: {0}")]
    Database(sqlx::Error),
}

impl From<sqlx::Error> for StoreError {
    fn from(e: sqlx::Error) -> Self {
        if let sqlx::Error::Database(db) = &e
            && matches!(
                db.kind(),
                sqlx::error::ErrorKind::ForeignKeyViolation
                    | sqlx::error::ErrorKind::UniqueViolation
                    | sqlx::error::ErrorKind::CheckViolation
                    | sqlx::error::ErrorKind::NotNullViolation
            )
        {
            return StoreError::Constraint(db.message().to_string());
        }
        StoreError::Database(e)
    }
}

/// A result of the store.
pub type Result<T, E = StoreError> = std::result::Result<T, E>;

/// Which page of a list: newest first, at most `limit` items, all older than `before`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PageRequest {
    /// At most this many items (clamped to `1..=MAX_PAGE`).
    pub limit: u32,
    /// Only items created before the one with this id (the previous page's `next`).
    pub before: Option<Uuid>,
}

/// The largest page a list returns.
pub const MAX_PAGE: u32 = 200;

impl PageRequest {
    fn sql_limit(&self) -> i64 {
        i64::from(self.limit.clamp(1, MAX_PAGE))
    }

    fn sql_before(&self) -> Option<String> {
        self.before.map(|u| u.hyphenated().to_string())
    }
}

/// One page of a list.
#[derive(Clone, Debug, PartialEq)]
pub struct Page<T> {
    /// The items, newest first.
    pub items: Vec<T>,
    /// The cursor of the next (older) page, if there are more items.
    pub next: Option<Uuid>,
}

impl<T> Page<T> {
    /// Cuts `rows` (fetched with one more than the limit) into a page.
    fn from_rows(mut rows: Vec<T>, req: &PageRequest, id: impl Fn(&T) -> Uuid) -> Self {
        let limit = usize::try_from(req.sql_limit()).unwrap_or(usize::MAX);
        let next = if rows.len() > limit {
            rows.truncate(limit);
            rows.last().map(&id)
        } else {
            None
        };
        Page { items: rows, next }
    }
}

/// The store: a pool of connections to one SQLite file. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Store {
    pool: SqlitePool,
}

impl Store {
    /// Opens (creating it if missing) the database file at `path` and applies the migrations.
    #[tracing::instrument(skip_all, fields(path = %path.display()))]
    pub async fn open(path: &Path) -> Result<Store> {
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .foreign_keys(true)
            .busy_timeout(Duration::from_secs(5));
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .min_connections(1)
            .connect_with(options)
            .await?;
        MIGRATOR.run(&pool).await?;
        Ok(Store { pool })
    }

    /// A store over a pool someone else opened and migrated (`#[sqlx::test]` pools, tools
    /// that embed the store). [`Store::open`] is the way for a file.
    pub fn from_pool(pool: SqlitePool) -> Store {
        Store { pool }
    }

    /// Checks that the database answers.
    pub async fn ping(&self) -> Result<()> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    /// Closes every connection (waits for those in use to be returned).
    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// Starts a write transaction that holds the write lock from its first statement.
    async fn write_tx(&self) -> Result<sqlx::Transaction<'static, sqlx::Sqlite>> {
        Ok(self.pool.begin_with("BEGIN IMMEDIATE").await?)
    }
}

/// Parses a stored id.
fn parse_id<T: FromStr>(what: &str, text: &str) -> Result<T> {
    text.parse()
        .map_err(|_| StoreError::Corrupt(format!("{what} id {text:?} is not a UUID")))
}

/// Parses stored JSON text.
fn parse_json(what: &str, text: &str) -> Result<serde_json::Value> {
    serde_json::from_str(text).map_err(|e| StoreError::Corrupt(format!("{what}: {e}")))
}

/// Parses optional stored JSON text.
fn parse_json_opt(what: &str, text: Option<&str>) -> Result<Option<serde_json::Value>> {
    text.map(|t| parse_json(what, t)).transpose()
}
