//! The hpom service's storage: SQLite or PostgreSQL through sqlx, behind typed methods. No
//! SQL is written anywhere else in the workspace.
//!
//! It stores libraries (a `(name, version)` pair is immutable once stored), terrains
//! (uploaded GeoTIFF rasters, one per kind and SHA-256, immutable), jobs, sessions
//! (the HITL machine's persisted state), iterations (the artifacts of each HITL iteration),
//! planning runs (a durable queue claimed with leases: [`Store::claim_run`],
//! [`Store::claim_session`]) and events (numbered 1, 2, 3... per stream, gap-free, so an SSE
//! stream resumes from `Last-Event-ID`). The schema is in the top-level `migrations/sqlite/`
//! and `migrations/postgres/`, applied by [`Store::connect`]. A transition is written by
//! [`Store::commit_transition`] atomically and only if the caller's `revision` is still
//! current. Content is JSON text the store does not interpret; every read parses it again
//! ([`JsonText`]; a fault is [`StoreError::Corrupt`] naming the column).
//!
//! Design: docs/design/storage.md (two backends through `Any`, pools, WAL, one-statement
//! transitions, caches, and the measurements behind them)

mod audit;
mod batch;
mod checkpoint;
mod claims;
mod comparisons;
mod events;
mod execution;
mod ids;
mod jobs;
mod json;
mod libraries;
mod runs;
mod sessions;
mod stash;
mod summaries;
mod terrains;
#[cfg(test)]
mod tests;

pub use audit::{AuditEntry, AuditFilter, NewAudit};
pub use claims::Lease;
pub use comparisons::Comparison;
pub use events::{Event, EventKind, EventStream, NewEvent};
pub use execution::{ExecutionKind, ExecutionRecord, ExecutionWrite};
pub use hpom::Stage;
pub use ids::{JobId, LibraryId, RunId, SessionId, TerrainId, Timestamp};
pub use jobs::{Job, JobSummary, NewJob};
pub use json::JsonText;
pub use libraries::{Created, Library, LibrarySummary, NewLibrary};
pub use runs::{CancelOutcome, NewRun, PlanningRun, RunFinish, RunStatus, RunSummary};
pub use sessions::{
    Iteration, IterationWrite, NewSession, Session, SessionFilter, SessionStatus, SessionSummary,
    Transition,
};
pub use summaries::DEFAULT_CAPACITY as SUMMARY_CACHE_CAPACITY;
pub use terrains::{NewTerrain, Terrain, TerrainBounds, TerrainKind};

use sqlx::AnyPool;
use sqlx::ConnectOptions;
use sqlx::any::{AnyConnectOptions, AnyPoolOptions};
use sqlx::sqlite::SqliteConnectOptions;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;
use uuid::Uuid;

/// The SQLite migrations (`migrations/sqlite/` at the workspace root), embedded at build time.
pub static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations/sqlite");

/// The PostgreSQL migrations (`migrations/postgres/`), embedded at build time.
pub static MIGRATOR_POSTGRES: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations/postgres");

/// Which database engine a store runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// One SQLite file, used by one server (the embedded default).
    Sqlite,
    /// A PostgreSQL database, shared by any number of servers.
    Postgres,
}

/// Where the database is: what `hpom serve --db` takes. A `postgres://` or `postgresql://`
/// URL is PostgreSQL; anything else is the path of a SQLite file (a `sqlite:` prefix is
/// allowed and dropped).
#[derive(Clone, PartialEq, Eq)]
pub enum Location {
    /// A SQLite file (created if missing).
    Sqlite(PathBuf),
    /// A PostgreSQL connection URL.
    Postgres(String),
}

impl Location {
    /// The location as `hpom serve --db` takes it (a PostgreSQL password included).
    pub fn to_arg(&self) -> String {
        match self {
            Location::Sqlite(p) => p.display().to_string(),
            Location::Postgres(url) => url.clone(),
        }
    }

    /// The backend this location is on.
    pub fn backend(&self) -> Backend {
        match self {
            Location::Sqlite(_) => Backend::Sqlite,
            Location::Postgres(_) => Backend::Postgres,
        }
    }
}

impl FromStr for Location {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        if s.starts_with("postgres://") || s.starts_with("postgresql://") {
            return Ok(Location::Postgres(s.to_string()));
        }
        let path = s
            .strip_prefix("sqlite://")
            .or_else(|| s.strip_prefix("sqlite:"))
            .unwrap_or(s);
        Ok(Location::Sqlite(PathBuf::from(path)))
    }
}

impl From<&Path> for Location {
    fn from(p: &Path) -> Self {
        Location::Sqlite(p.to_path_buf())
    }
}

impl From<&Location> for Location {
    fn from(l: &Location) -> Self {
        l.clone()
    }
}

impl From<&PathBuf> for Location {
    fn from(p: &PathBuf) -> Self {
        Location::Sqlite(p.clone())
    }
}

impl From<&str> for Location {
    fn from(s: &str) -> Self {
        match s.parse() {
            Ok(l) => l,
            Err(never) => match never {},
        }
    }
}

impl From<PathBuf> for Location {
    fn from(p: PathBuf) -> Self {
        Location::Sqlite(p)
    }
}

/// Shown without the password of a PostgreSQL URL (locations go to logs).
impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Sqlite(p) => write!(f, "{}", p.display()),
            Location::Postgres(url) => f.write_str(&redact(url)),
        }
    }
}

impl fmt::Debug for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// A PostgreSQL URL with any password replaced by `***`.
fn redact(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    let (auth, host) = match rest.split_once('@') {
        Some((auth, host)) => (auth, host),
        None => return url.to_string(),
    };
    match auth.split_once(':') {
        Some((user, _)) => format!("{scheme}://{user}:***@{host}"),
        None => url.to_string(),
    }
}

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

impl StoreError {
    /// Whether the database is away (down, restarting, unreachable, out of connections, or
    /// locked past the busy timeout) rather than the request or the service at fault: the
    /// same request may succeed when tried again.
    pub fn database_away(&self) -> bool {
        let StoreError::Database(e) = self else {
            return false;
        };
        match e {
            sqlx::Error::Io(_)
            | sqlx::Error::Tls(_)
            | sqlx::Error::PoolTimedOut
            | sqlx::Error::PoolClosed
            | sqlx::Error::WorkerCrashed
            | sqlx::Error::Protocol(_) => true,
            sqlx::Error::Database(d) => d.code().is_some_and(|c| {
                // PostgreSQL: connection exceptions (08…), operator intervention (57P…:
                // shutdown, crash, cannot connect now), too many connections (53300).
                // SQLite: busy or locked (5, 6) and their extended codes.
                c.starts_with("08")
                    || c.starts_with("57P")
                    || c == "53300"
                    || matches!(c.as_ref(), "5" | "6" | "261" | "262" | "517")
            }),
            _ => false,
        }
    }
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

/// How many connections a PostgreSQL store writes on by default ([`Pools::writers`]).
pub const POSTGRES_WRITERS: u32 = 2;

/// How many connections a store keeps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Pools {
    /// Connections for reads at most. `None`: 8 on SQLite, 16 on PostgreSQL.
    pub connections: Option<u32>,
    /// Connections for write transactions at most, on PostgreSQL (`None`:
    /// [`POSTGRES_WRITERS`]); SQLite writes on one, whatever this says.
    pub writers: Option<u32>,
}

/// The store: a pool of connections to one database. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Store {
    pool: AnyPool,
    /// What write transactions run on: on SQLite a pool of one connection, so that writers
    /// queue here, in order, rather than in SQLite's busy handler, which polls the lock with
    /// sleeps of 1 to 100 ms (under load most of a transition's time was spent asleep there)
    /// and meanwhile holds a connection that a read needs. On PostgreSQL a pool of a few
    /// ([`Pools::writers`]): sixteen transactions at once, each a handful of round trips,
    /// kept as many backends busy on a small machine, and reads waited behind them.
    writer: AnyPool,
    /// On SQLite, held by every clone of the store: its checkpoints ([`checkpoint`]) end
    /// once the last clone is gone. A PostgreSQL store has no background work.
    _alive: Option<std::sync::Arc<()>>,
    backend: Backend,
    /// The sessions' rows as last committed, when this store is its database's only writer
    /// ([`Store::with_summary_cache`]).
    summaries: Option<std::sync::Arc<summaries::Summaries>>,
    /// Read connections kept between reads of a session's row ([`stash`]).
    reads: std::sync::Arc<stash::Stash>,
    /// Write connections kept between transitions, claims and lease renewals of sessions
    /// ([`stash`]; at most half of [`Store::writer`], so none on SQLite's single writer).
    writes: std::sync::Arc<stash::Stash>,
}

impl Store {
    /// Opens (creating it if missing) the SQLite file at `path` and applies the migrations.
    pub async fn open(path: &Path) -> Result<Store> {
        Store::connect(&Location::Sqlite(path.to_path_buf())).await
    }

    /// Connects to the database at `location` (a SQLite file is created if missing) and
    /// applies the migrations. Several servers may connect to one PostgreSQL database at
    /// once: the migrations run under PostgreSQL's advisory lock, so concurrent starts apply
    /// each migration once.
    pub async fn connect(location: &Location) -> Result<Store> {
        Store::connect_with(location, Pools::default()).await
    }

    /// [`Store::connect`] with the pool sizes of `pools`.
    #[tracing::instrument(skip_all, fields(db = %location))]
    pub async fn connect_with(location: &Location, pools: Pools) -> Result<Store> {
        let connections = pools.connections;
        sqlx::any::install_default_drivers();
        let store = match location {
            Location::Sqlite(path) => {
                let url = SqliteConnectOptions::new()
                    .filename(path)
                    .create_if_missing(true)
                    .to_url_lossy();
                let options = AnyConnectOptions::from_url(&url)?;
                let pool_of = |n: u32| {
                    AnyPoolOptions::new()
                        .max_connections(n)
                        .min_connections(1)
                        // A file does not drop connections: no ping (a round trip to the
                        // connection's thread) before every query.
                        .test_before_acquire(false)
                        .after_connect(|conn, _| {
                            Box::pin(async move {
                                // WAL, `synchronous = NORMAL`, foreign keys on and a 5 s busy
                                // timeout on every connection (see the crate docs), and no
                                // checkpoints in commits ([`checkpoint`] takes them).
                                sqlx::raw_sql(
                                    "PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL;
                                     PRAGMA foreign_keys = ON; PRAGMA busy_timeout = 5000;
                                     PRAGMA wal_autocheckpoint = 0;",
                                )
                                .execute(conn)
                                .await?;
                                Ok(())
                            })
                        })
                };
                let size = connections.unwrap_or(8).max(1);
                let pool = pool_of(size).connect_with(options.clone()).await?;
                MIGRATOR.run(&pool).await?;
                let writer = pool_of(1).connect_with(options).await?;
                let alive = std::sync::Arc::new(());
                checkpoint::spawn(
                    pool.clone(),
                    writer.clone(),
                    std::sync::Arc::downgrade(&alive),
                );
                Store {
                    pool,
                    writer,
                    _alive: Some(alive),
                    backend: Backend::Sqlite,
                    summaries: None,
                    reads: std::sync::Arc::new(stash::Stash::new(size)),
                    writes: std::sync::Arc::new(stash::Stash::new(1)),
                }
            }
            Location::Postgres(url) => {
                let options = AnyConnectOptions::from_str(url)?;
                let size = connections.unwrap_or(16).max(1);
                let pool = postgres_pool(size).connect_with(options).await?;
                MIGRATOR_POSTGRES.run(&pool).await?;
                let writers = pools.writers.unwrap_or(POSTGRES_WRITERS).max(1);
                let writer = postgres_pool(writers)
                    .connect_with(AnyConnectOptions::from_str(url)?)
                    .await?;
                Store {
                    writer,
                    pool,
                    _alive: None,
                    backend: Backend::Postgres,
                    summaries: None,
                    reads: std::sync::Arc::new(stash::Stash::new(size)),
                    writes: std::sync::Arc::new(stash::Stash::new(writers)),
                }
            }
        };
        Ok(store)
    }

    /// This store, answering reads of a session's row ([`Store::get_session_summary`]) from
    /// the rows its own commits wrote (at most `capacity` of them) instead of reading the
    /// database. Only for a store that every write of the sessions table goes through: a
    /// SQLite file with one server, which holds the file's lock (the server's job). A
    /// PostgreSQL store is shared by several servers and ignores this.
    pub fn with_summary_cache(mut self, capacity: usize) -> Store {
        if self.backend == Backend::Sqlite {
            self.summaries = Some(std::sync::Arc::new(summaries::Summaries::new(capacity)));
        }
        self
    }

    /// Keeps a session's row just committed, when this store caches them.
    fn committed(&self, row: &SessionSummary) {
        if let Some(c) = &self.summaries {
            c.put(row);
        }
    }

    /// The engine this store runs on.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Checks that the database answers.
    pub async fn ping(&self) -> Result<()> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    /// Closes every connection (waits for those in use to be returned).
    pub async fn close(&self) {
        self.reads.clear();
        self.writes.clear();
        self.writer.close().await;
        self.pool.close().await;
    }

    /// Starts a write transaction. On SQLite it holds the write lock from its first statement
    /// (`BEGIN IMMEDIATE`), so two writers never deadlock on a lock upgrade; on PostgreSQL the
    /// statements that must serialise take row locks ([`Store::lock_clause`]).
    async fn write_tx(&self) -> Result<sqlx::Transaction<'static, sqlx::Any>> {
        Ok(match self.backend {
            Backend::Sqlite => self.writer.begin_with("BEGIN IMMEDIATE").await?,
            Backend::Postgres => self.writer.begin().await?,
        })
    }
}

/// How long a PostgreSQL connection may sit idle in its pool before it is pinged when handed
/// out (see [`postgres_pool`]).
pub(crate) const PING_IF_IDLE_FOR: Duration = Duration::from_secs(5);

/// The options of a PostgreSQL pool of at most `max` connections. A connection is pinged
/// before it is handed out only when it has been idle for [`PING_IF_IDLE_FOR`]: sqlx's
/// default pings before every acquire, a round trip to the server per query that, under
/// load, doubled the cross-process wake-ups of every read. A connection in steady use has
/// just answered; one that went quiet (the server restarted, a proxy dropped it) is the one
/// worth checking. (sqlx also pings every connection handed back; [`stash`] keeps the
/// hottest ones from being handed back.)
fn postgres_pool(max: u32) -> AnyPoolOptions {
    AnyPoolOptions::new()
        .max_connections(max.max(1))
        .min_connections(1)
        .acquire_timeout(Duration::from_secs(10))
        .test_before_acquire(false)
        .before_acquire(|conn, meta| {
            Box::pin(async move {
                if meta.idle_for >= PING_IF_IDLE_FOR {
                    sqlx::Connection::ping(conn).await?;
                }
                Ok(true)
            })
        })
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

/// Fresh databases for tests of the store and of the service (each test its own).
pub mod testing {
    use crate::{Location, Result};

    /// The PostgreSQL server tests use: the `HPOM_TEST_POSTGRES` URL of a role that may
    /// create databases (`.ci/run` starts such a server). `None` when it is not set, in
    /// which case PostgreSQL tests skip, unless `HPOM_REQUIRE_POSTGRES=1`, which makes them
    /// fail instead.
    pub fn postgres_admin_url() -> Option<String> {
        match std::env::var("HPOM_TEST_POSTGRES") {
            Ok(url) if !url.is_empty() => Some(url),
            _ => {
                if std::env::var("HPOM_REQUIRE_POSTGRES").is_ok_and(|v| v == "1") {
                    panic!("HPOM_REQUIRE_POSTGRES=1 but HPOM_TEST_POSTGRES is not set");
                }
                None
            }
        }
    }

    /// The name of every test database starts so, then the simple form of a UUIDv7 (which
    /// holds the time it was made).
    const TEST_PREFIX: &str = "hpom_test_";

    /// Test databases older than this are left over from earlier runs (no run of the suite
    /// takes this long: CI gives it 90 minutes).
    pub const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(3 * 3600);

    /// Whether this process has dropped the stale test databases already.
    static SWEPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

    /// Drops the test databases of earlier runs: tests do not drop their own (a test that
    /// fails leaves its database to look at), and on a developer's long-lived server they
    /// piled up, each visited by autovacuum. A database still in use is not dropped
    /// (`DROP DATABASE` without `FORCE` refuses it); any failure leaves it for the next run.
    async fn drop_stale(conn: &mut sqlx::AnyConnection) {
        let Ok(names) = sqlx::query_scalar::<_, String>(
            "SELECT datname::text FROM pg_database WHERE datname LIKE 'hpom\\_test\\_%'",
        )
        .fetch_all(&mut *conn)
        .await
        else {
            return;
        };
        let now = std::time::SystemTime::now();
        for name in names {
            if is_stale(&name, now) {
                // The name is one of ours (checked by `is_stale`: hex digits): safe to splice.
                let _ = sqlx::raw_sql(sqlx::AssertSqlSafe(format!("DROP DATABASE {name}")))
                    .execute(&mut *conn)
                    .await;
            }
        }
    }

    /// Whether `name` is a test database made longer than [`STALE_AFTER`] before `now`.
    fn is_stale(name: &str, now: std::time::SystemTime) -> bool {
        let Some(hex) = name.strip_prefix(TEST_PREFIX) else {
            return false;
        };
        let Ok(id) = uuid::Uuid::try_parse(hex) else {
            return false;
        };
        if id.simple().to_string() != hex {
            return false;
        }
        let Some((secs, nanos)) = id.get_timestamp().map(|t| t.to_unix()) else {
            return false;
        };
        let made = std::time::UNIX_EPOCH + std::time::Duration::new(secs, nanos);
        now.duration_since(made).is_ok_and(|age| age > STALE_AFTER)
    }

    /// Creates an empty database with a new name on the server of `admin_url` and returns its
    /// location (the same URL with the new database's name). The first call of a process
    /// also drops the test databases of earlier runs ([`STALE_AFTER`]).
    pub async fn fresh_postgres(admin_url: &str) -> Result<Location> {
        use sqlx::Connection;
        sqlx::any::install_default_drivers();
        let name = format!("{TEST_PREFIX}{}", uuid::Uuid::now_v7().simple());
        let mut conn = sqlx::AnyConnection::connect(admin_url).await?;
        if !SWEPT.swap(true, std::sync::atomic::Ordering::SeqCst) {
            drop_stale(&mut conn).await;
        }
        // The name is ours (hex digits), never a user's: safe to splice.
        sqlx::raw_sql(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
            .execute(&mut conn)
            .await?;
        conn.close().await?;
        let base = match admin_url.split_once('?') {
            Some((b, _)) => b,
            None => admin_url,
        };
        let (server, _) = base.rsplit_once('/').unwrap_or((base, ""));
        let query = admin_url
            .split_once('?')
            .map(|(_, q)| format!("?{q}"))
            .unwrap_or_default();
        Ok(Location::Postgres(format!("{server}/{name}{query}")))
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use std::time::{Duration, SystemTime};

        #[test]
        fn only_our_old_test_databases_are_stale() {
            let name = format!("{TEST_PREFIX}{}", uuid::Uuid::now_v7().simple());
            let now = SystemTime::now();
            assert!(!is_stale(&name, now), "a new one");
            assert!(is_stale(&name, now + STALE_AFTER + Duration::from_secs(1)));
            assert!(!is_stale(
                &name,
                now + STALE_AFTER - Duration::from_secs(60)
            ));
            let later = now + STALE_AFTER * 2;
            assert!(!is_stale("hpom", later), "not a test database");
            assert!(!is_stale("hpom_test_", later));
            assert!(!is_stale("hpom_test_x; DROP TABLE t", later));
            let upper = name.to_uppercase().replace("HPOM_TEST_", TEST_PREFIX);
            assert!(!is_stale(&upper, later), "not the form we make");
            let v4 = uuid::Builder::from_random_bytes([7; 16]).into_uuid();
            let v4 = format!("{TEST_PREFIX}{}", v4.simple());
            assert!(!is_stale(&v4, later), "no time in it");
        }

        #[tokio::test]
        async fn stale_test_databases_are_dropped_and_others_kept() {
            use sqlx::Connection;
            let Some(admin) = postgres_admin_url() else {
                eprintln!("skipped: HPOM_TEST_POSTGRES is not set");
                return;
            };
            sqlx::any::install_default_drivers();
            let made = SystemTime::now() - STALE_AFTER - Duration::from_secs(60);
            let since = made
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap_or_default();
            let ts = uuid::Timestamp::from_unix(uuid::NoContext, since.as_secs(), 0);
            let old = format!("{TEST_PREFIX}{}", uuid::Uuid::new_v7(ts).simple());
            let new = format!("{TEST_PREFIX}{}", uuid::Uuid::now_v7().simple());
            let mut conn = sqlx::AnyConnection::connect(&admin).await.expect("connect");
            for name in [&old, &new] {
                sqlx::raw_sql(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
                    .execute(&mut conn)
                    .await
                    .expect("create");
            }
            drop_stale(&mut conn).await;
            let left: Vec<String> = sqlx::query_scalar(
                "SELECT datname::text FROM pg_database WHERE datname = $1 OR datname = $2",
            )
            .bind(&old)
            .bind(&new)
            .fetch_all(&mut conn)
            .await
            .expect("list");
            assert_eq!(left, vec![new.clone()], "only the new one is left");
            let _ = sqlx::raw_sql(sqlx::AssertSqlSafe(format!("DROP DATABASE {new}")))
                .execute(&mut conn)
                .await;
        }
    }
}
