//! Running the service: open the store, take up the planning queue, listen, and shut down
//! gracefully on SIGTERM or SIGINT.

use crate::config::{Config, ConfigError, ServeArgs};
use crate::state::AppState;
use std::future::Future;
use std::net::SocketAddr;
use store::{Backend, Store, StoreError};
use tokio::net::TcpListener;

/// Why the service could not run.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The configuration is not acceptable.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The database cannot be opened or migrated.
    #[error("database {path}: {error}")]
    Store {
        /// The file or URL (without its password).
        path: String,
        /// Why.
        error: StoreError,
    },
    /// The address cannot be listened on.
    #[error("cannot listen on {addr}: {error}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        error: std::io::Error,
    },
    /// Another server holds the SQLite file.
    #[error(
        "database {path}: another hpom serve is using it (it holds {lock}); a SQLite file has \
         one server, several servers share a PostgreSQL database (--db postgres://...)"
    )]
    Locked {
        /// The database file.
        path: String,
        /// The lock file beside it.
        lock: String,
    },
    /// Serving failed.
    #[error("server: {0}")]
    Io(#[from] std::io::Error),
}

/// Takes the lock that makes this process the one server of a SQLite file: an exclusive
/// `flock` on `<file>.lock`, which the kernel drops when the process ends however it ends
/// (a `kill -9` leaves nothing to clean up). Being the only writer is what lets the store
/// answer session reads from its own commits ([`Store::with_summary_cache`]) and free every
/// lease at start.
fn lock_sqlite(path: &std::path::Path) -> Result<std::fs::File, ServeError> {
    let mut name = path.as_os_str().to_owned();
    name.push(".lock");
    let lock = std::path::PathBuf::from(name);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock)?;
    match rustix::fs::flock(&file, rustix::fs::FlockOperation::NonBlockingLockExclusive) {
        Ok(()) => Ok(file),
        Err(rustix::io::Errno::WOULDBLOCK) => Err(ServeError::Locked {
            path: path.display().to_string(),
            lock: lock.display().to_string(),
        }),
        Err(e) => Err(ServeError::Io(e.into())),
    }
}

/// A server that is listening but not yet serving.
pub struct Server {
    listener: TcpListener,
    state: AppState,
    addr: SocketAddr,
    /// The SQLite file's lock ([`lock_sqlite`]), held until the server stops.
    lock: Option<std::fs::File>,
}

impl Server {
    /// Opens the database, starts claiming the work queued there (what an earlier process
    /// left included), and binds the address.
    pub async fn start(config: Config) -> Result<Server, ServeError> {
        config.check()?;
        let lock = match &config.db {
            store::Location::Sqlite(path) => Some(lock_sqlite(path)?),
            store::Location::Postgres(_) => None,
        };
        let pools = store::Pools {
            connections: config.db_connections,
            writers: config.db_writers,
        };
        let mut store = Store::connect_with(&config.db, pools)
            .await
            .map_err(|error| ServeError::Store {
                path: config.db.to_string(),
                error,
            })?;
        if store.backend() == Backend::Sqlite {
            store = store.with_summary_cache(store::SUMMARY_CACHE_CAPACITY);
            // A SQLite file has one server: what an earlier process held is free at once.
            store
                .free_all_leases()
                .await
                .map_err(|error| ServeError::Store {
                    path: config.db.to_string(),
                    error,
                })?;
        }
        let listen = config.listen;
        if config.keys.is_empty() {
            tracing::warn!(
                "no API keys configured: authentication is off, so the server listens on \
                 loopback only ({listen})"
            );
        } else {
            tracing::info!(keys = config.keys.len(), "API keys configured");
        }
        let solvers = config.solvers;
        let state = AppState::new(store, config);
        state.start_work();
        let listener = TcpListener::bind(listen)
            .await
            .map_err(|error| ServeError::Bind {
                addr: listen,
                error,
            })?;
        let addr = listener.local_addr()?;
        tracing::info!(%addr, solvers, db = %state.config.db, owner = %state.claims.owner, "listening");
        Ok(Server {
            listener,
            state,
            addr,
            lock,
        })
    }

    /// The address actually bound (useful with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The application state.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// Serves until `signal` completes, then shuts down: stops accepting, lets open requests
    /// finish and solves stop (they go back in the queue), within the grace period.
    pub async fn run_until(
        self,
        signal: impl Future<Output = ()> + Send + 'static,
    ) -> Result<(), ServeError> {
        let state = self.state;
        // Held until the server has stopped: dropped when this returns.
        let _lock = self.lock;
        let shutdown = state.shutdown.clone();
        let grace = state.config.shutdown_grace;
        let trigger = shutdown.clone();
        tokio::spawn(async move {
            tokio::select! {
                _ = signal => {
                    tracing::info!("shutting down");
                    trigger.cancel();
                }
                _ = trigger.cancelled() => {}
            }
        });
        let app = crate::app(state.clone());
        let serve = axum::serve(self.listener, app)
            .with_graceful_shutdown(shutdown.clone().cancelled_owned())
            .into_future();
        let deadline = async {
            shutdown.cancelled().await;
            tokio::time::sleep(grace).await;
        };
        tokio::select! {
            r = serve => r?,
            _ = deadline => tracing::warn!("requests still open after the grace period; closing"),
        }
        state.planner.stop(grace).await;
        state.store.close().await;
        tracing::info!("stopped");
        Ok(())
    }
}

/// Completes on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let interrupt = async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = interrupt => {}
        _ = terminate => {}
    }
}

fn init_logs(json: bool) {
    use tracing_subscriber::EnvFilter;
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info,sqlx=warn"));
    use std::io::IsTerminal;
    // Colour codes only for a person at a terminal, never in files or pipes.
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr);
    // A second initialisation (tests) keeps the first subscriber.
    let _ = if json {
        builder.json().try_init()
    } else {
        builder.try_init()
    };
}

/// `hpom serve`: runs the service until SIGTERM or SIGINT. Prints
/// `listening on http://ADDR` on stdout once the address is bound.
pub fn run_blocking(args: &ServeArgs) -> Result<(), ServeError> {
    let config = Config::from_args(args)?;
    init_logs(config.json_logs);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let server = Server::start(config).await?;
        println!("listening on http://{}", server.local_addr());
        server.run_until(shutdown_signal()).await
    })
}
