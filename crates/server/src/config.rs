//! Configuration: the `hpom serve` arguments (each also an environment variable) and the
//! runtime [`Config`] made from them, API keys and roles included.

use hpom::check::{Limits, MAX_SEQUENCE_DEPTH};
use hpom::expr::MAX_NESTING;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// The default body limit: 2 MiB.
pub const DEFAULT_BODY_LIMIT: usize = 2 * 1024 * 1024;

/// The default limit of a terrain upload's body (`--max-terrain-bytes`): 64 MiB.
pub const DEFAULT_MAX_TERRAIN_BYTES: usize = 64 * 1024 * 1024;

/// The default cap on a terrain raster's cells (`--max-terrain-cells`): 25 million, a
/// 5000 × 5000 DEM (100 MB of float32 once decoded).
pub const DEFAULT_MAX_TERRAIN_CELLS: u64 = 25_000_000;

const SERVE_NOTES: &str = "\
API keys: give each as ROLE:NAME:KEY, with the roles viewer (read, validate), operator (also
plan, create jobs, act on sessions, sign) and admin (also libraries, the audit trail); keys need
at least 16 characters, names are unique and every write is recorded under its key's name.
ROLE:NAME:sha256:HEX gives the key by its SHA-256 (the file then holds no secret); ROLE:KEY is
named key-XXXXXXXX, the first 8 hex digits of the key's SHA-256. Prefer a file
(--api-keys-file, one entry a line, # comments): keys on the command line show in the process
list. Clients send `Authorization: Bearer KEY`. Without any key, authentication
is off and the server refuses to listen on anything but a loopback address.

Prints `listening on http://ADDR` on stdout once bound. Logs go to stderr (level from RUST_LOG,
default info). Exit 0 after a clean shutdown, 2 for a bad configuration, 1 when the service
cannot start (database, address) or fails.";

/// The shortest API key accepted.
pub const MIN_KEY_LENGTH: usize = 16;

/// The arguments of `hpom serve`; every option can also be set by the environment variable
/// shown in `--help`.
#[derive(clap::Args, Clone, Debug)]
#[command(after_help = SERVE_NOTES)]
pub struct ServeArgs {
    /// The database: a SQLite file (created if missing; one server per file), or a
    /// `postgres://USER:PASSWORD@HOST:PORT/DATABASE` URL, which any number of servers may
    /// share.
    #[arg(
        long,
        env = "HPOM_DB",
        default_value = "./hpom.db",
        hide_env_values = true
    )]
    pub db: store::Location,
    /// Database connections this server keeps at most (default 8 on SQLite, which writes on
    /// one more, and 16 on PostgreSQL, which counts them against its `max_connections`).
    #[arg(long, env = "HPOM_DB_CONNECTIONS")]
    pub db_connections: Option<u32>,
    /// PostgreSQL connections this server writes on at most, beside the
    /// `--db-connections` that read (default 2; a SQLite file is written on one).
    #[arg(long, env = "HPOM_DB_WRITERS")]
    pub db_writers: Option<u32>,
    /// Seconds a server holds a claimed planning run or session stage without renewing it
    /// (it renews every second while it works); the work of a server that dies is taken up
    /// by another one this long after its last renewal. 2 to 30.
    #[arg(long, env = "HPOM_LEASE_SECONDS", default_value_t = 15.0)]
    pub lease_seconds: f64,
    /// How many different names must sign the same command sequence (the same SHA-256)
    /// before it counts as signed. 1 to 10.
    #[arg(long, env = "HPOM_SIGNOFF_QUORUM", default_value_t = 1)]
    pub signoff_quorum: u32,
    /// How often, in milliseconds, a PostgreSQL server looks for work and events that other
    /// servers queued or appended (its own are seen at once). 50 to 10000.
    #[arg(long, env = "HPOM_POLL_MS", default_value_t = 250)]
    pub poll_ms: u64,
    /// The address to listen on, IP:PORT (port 0: any free port).
    #[arg(long, env = "HPOM_LISTEN", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// A file of API keys, one ROLE:NAME:KEY (or ROLE:NAME:sha256:HEX, or ROLE:KEY) a line.
    #[arg(long, env = "HPOM_API_KEYS_FILE")]
    pub api_keys_file: Option<PathBuf>,
    /// API keys as ROLE:KEY, comma-separated in the environment variable.
    #[arg(
        long = "api-key",
        env = "HPOM_API_KEYS",
        value_delimiter = ',',
        hide_env_values = true
    )]
    pub api_keys: Vec<String>,
    /// Planner threads: solves that run at once (default: one per core); more wait in a queue.
    #[arg(long, env = "HPOM_SOLVERS")]
    pub solvers: Option<usize>,
    /// The nice value (0 to 19) of the threads that solve: higher lets the threads that
    /// answer requests run first when all cores are busy solving; 0 keeps the server's own
    /// priority.
    #[arg(long, env = "HPOM_SOLVER_NICE", default_value_t = crate::solver_thread::DEFAULT_NICE)]
    pub solver_nice: i32,
    /// How many planning runs may wait for a solver before new ones are refused with 503.
    #[arg(long, env = "HPOM_MAX_QUEUED", default_value_t = 256)]
    pub max_queued: usize,
    /// The largest time limit a planning run may ask for, in seconds.
    #[arg(long, env = "HPOM_MAX_PLAN_SECONDS", default_value_t = 600.0)]
    pub max_plan_seconds: f64,
    /// The planners file for the `planner` / `portfolio` limits (form: `config/planners.toml`);
    /// without it only `hpom` is known.
    #[arg(long, env = "HPOM_PLANNERS")]
    pub planners: Option<PathBuf>,
    /// The largest request body accepted, in bytes (larger ones get 413).
    #[arg(long, env = "HPOM_BODY_LIMIT", default_value_t = DEFAULT_BODY_LIMIT)]
    pub body_limit: usize,
    /// Log format: text or json.
    #[arg(long, env = "HPOM_LOG_FORMAT", default_value = "text", value_parser = ["text", "json"])]
    pub log_format: String,
    /// Seconds to wait at shutdown for requests and the planner to stop (solves still
    /// running are put back in the queue and resume at the next start).
    #[arg(long, env = "HPOM_SHUTDOWN_GRACE", default_value_t = 10.0)]
    pub shutdown_grace: f64,
    /// The largest GeoTIFF a terrain upload (`POST /api/v1/terrains`) may send, in bytes
    /// (larger ones get 413); this route's own limit instead of `--body-limit`.
    #[arg(long, env = "HPOM_MAX_TERRAIN_BYTES", default_value_t = DEFAULT_MAX_TERRAIN_BYTES)]
    pub max_terrain_bytes: usize,
    /// The most cells (width × height) an uploaded terrain raster may have (more: 422
    /// invalid_terrain).
    #[arg(long, env = "HPOM_MAX_TERRAIN_CELLS", default_value_t = DEFAULT_MAX_TERRAIN_CELLS)]
    pub max_terrain_cells: u64,
    /// The size limits of the libraries and scenarios the service takes.
    #[command(flatten)]
    pub documents: DocumentLimitArgs,
}

/// The size limits of HPOM documents (libraries, scenarios) and their expressions, as
/// `hpom serve` options. Each is named as in the 422 that refuses a document over it; the
/// defaults are the HPOM core's ([`Limits::DEFAULT`]).
#[derive(clap::Args, Clone, Debug)]
#[command(
    next_help_heading = "Document limits (a library or scenario over one is refused with 422 naming it)"
)]
pub struct DocumentLimitArgs {
    /// The longest expression, in bytes (max_expression_bytes).
    #[arg(long, env = "HPOM_MAX_EXPRESSION_BYTES", default_value_t = Limits::DEFAULT.expression.max_bytes)]
    pub max_expression_bytes: usize,
    /// The most terms of an expression: literals, names, calls, operators
    /// (max_expression_terms).
    #[arg(long, env = "HPOM_MAX_EXPRESSION_TERMS", default_value_t = Limits::DEFAULT.expression.max_terms)]
    pub max_expression_terms: usize,
    /// The deepest nesting of an expression, at most 256 (max_expression_depth).
    #[arg(long, env = "HPOM_MAX_EXPRESSION_DEPTH", default_value_t = Limits::DEFAULT.expression.max_depth)]
    pub max_expression_depth: usize,
    /// Instructions in a library (max_instructions).
    #[arg(long, env = "HPOM_MAX_INSTRUCTIONS", default_value_t = Limits::DEFAULT.max_instructions)]
    pub max_instructions: usize,
    /// Sequences in a library (max_sequences).
    #[arg(long, env = "HPOM_MAX_SEQUENCES", default_value_t = Limits::DEFAULT.max_sequences)]
    pub max_sequences: usize,
    /// Behaviors in a library (max_behaviors).
    #[arg(long, env = "HPOM_MAX_BEHAVIORS", default_value_t = Limits::DEFAULT.max_behaviors)]
    pub max_behaviors: usize,
    /// Operations in a library (max_operations).
    #[arg(long, env = "HPOM_MAX_OPERATIONS", default_value_t = Limits::DEFAULT.max_operations)]
    pub max_operations: usize,
    /// Items of all sequences of a library, branch items included (max_sequence_items).
    #[arg(long, env = "HPOM_MAX_SEQUENCE_ITEMS", default_value_t = Limits::DEFAULT.max_sequence_items)]
    pub max_sequence_items: usize,
    /// Nesting of sub-sequences and branch points, at most 128 (max_sequence_depth).
    #[arg(long, env = "HPOM_MAX_SEQUENCE_DEPTH", default_value_t = Limits::DEFAULT.max_sequence_depth)]
    pub max_sequence_depth: usize,
    /// Sequence items the check may visit in all, expanding sub-sequences where they are
    /// used: the expansion budget (max_expanded_items).
    #[arg(long, env = "HPOM_MAX_EXPANDED_ITEMS", default_value_t = Limits::DEFAULT.max_expanded_items)]
    pub max_expanded_items: usize,
    /// Operations a scenario plans (max_scenario_operations).
    #[arg(long, env = "HPOM_MAX_SCENARIO_OPERATIONS", default_value_t = Limits::DEFAULT.max_scenario_operations)]
    pub max_scenario_operations: usize,
}

impl DocumentLimitArgs {
    /// The limits, refusing a zero or a depth over its ceiling.
    pub fn limits(&self) -> Result<Limits, ConfigError> {
        let positive = |name: &str, v: usize| {
            if v == 0 {
                Err(ConfigError::OutOfRange(format!(
                    "--{name} must be at least 1"
                )))
            } else {
                Ok(v)
            }
        };
        let at_most = |name: &str, v: usize, max: usize| {
            if v > max {
                Err(ConfigError::OutOfRange(format!(
                    "--{name} must be at most {max}"
                )))
            } else {
                positive(name, v)
            }
        };
        Ok(Limits {
            expression: hpom::expr::ExprLimits {
                max_bytes: positive("max-expression-bytes", self.max_expression_bytes)?,
                max_terms: positive("max-expression-terms", self.max_expression_terms)?,
                max_depth: at_most(
                    "max-expression-depth",
                    self.max_expression_depth,
                    MAX_NESTING,
                )?,
            },
            max_instructions: positive("max-instructions", self.max_instructions)?,
            max_sequences: positive("max-sequences", self.max_sequences)?,
            max_behaviors: positive("max-behaviors", self.max_behaviors)?,
            max_operations: positive("max-operations", self.max_operations)?,
            max_sequence_items: positive("max-sequence-items", self.max_sequence_items)?,
            max_sequence_depth: at_most(
                "max-sequence-depth",
                self.max_sequence_depth,
                MAX_SEQUENCE_DEPTH,
            )?,
            max_expanded_items: positive("max-expanded-items", self.max_expanded_items)?,
            max_scenario_operations: positive(
                "max-scenario-operations",
                self.max_scenario_operations,
            )?,
        })
    }
}

/// What a key may do. Each role includes the ones before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Role {
    /// Read everything; validate plans.
    Viewer,
    /// Also act: submit and cancel planning runs, create jobs, act on sessions.
    Operator,
    /// Also manage libraries (and, later, keys).
    Admin,
}

impl Role {
    /// The role's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Viewer => "viewer",
            Role::Operator => "operator",
            Role::Admin => "admin",
        }
    }

    fn parse(s: &str) -> Option<Role> {
        match s.trim().to_ascii_lowercase().as_str() {
            "viewer" => Some(Role::Viewer),
            "operator" => Some(Role::Operator),
            "admin" => Some(Role::Admin),
            _ => None,
        }
    }
}

/// The configured API keys, each with its holder's name. Only their SHA-256 digests are
/// kept; a presented key is hashed and compared with every digest in constant time. Never
/// logged.
#[derive(Clone, Default)]
pub struct ApiKeys {
    keys: Vec<KeyEntry>,
}

#[derive(Clone)]
struct KeyEntry {
    digest: [u8; 32],
    role: Role,
    name: String,
}

/// Who holds a key: the name every write of theirs is recorded under, and the role.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Holder {
    /// The holder's name (unique in the keys file).
    pub name: String,
    /// The role.
    pub role: Role,
}

impl std::fmt::Debug for ApiKeys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ApiKeys({} keys)", self.keys.len())
    }
}

/// The longest holder's name.
pub const MAX_NAME_LENGTH: usize = 100;

fn digest(key: &str) -> [u8; 32] {
    use sha2::Digest;
    sha2::Sha256::digest(key.as_bytes()).into()
}

/// The name a `ROLE:KEY` entry (without a name) is recorded under: `key-` and the first 8
/// hex digits of the key's SHA-256, so that it names the key without revealing it.
pub fn derived_name(key: &str) -> String {
    let d = digest(key);
    format!("key-{}", hex(&d[..4]))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl ApiKeys {
    /// No keys: authentication off.
    pub fn none() -> Self {
        ApiKeys::default()
    }

    /// Adds a key with a role, under the name [`derived_name`] gives it.
    pub fn with(self, key: &str, role: Role) -> Self {
        let name = derived_name(key);
        self.named(&name, key, role)
    }

    /// Adds a key with a role and its holder's name.
    pub fn named(mut self, name: &str, key: &str, role: Role) -> Self {
        self.keys.push(KeyEntry {
            digest: digest(key),
            role,
            name: name.to_string(),
        });
        self
    }

    /// Whether authentication is off.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// How many keys there are.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// The role of `key`, if it is one of the keys.
    pub fn role_of(&self, key: &str) -> Option<Role> {
        self.holder_of(key).map(|h| h.role)
    }

    /// Who holds `key`, if it is one of the keys. Every digest is compared, in constant
    /// time.
    pub fn holder_of(&self, key: &str) -> Option<Holder> {
        let given = digest(key);
        let mut found = None;
        for k in &self.keys {
            let diff = k
                .digest
                .iter()
                .zip(&given)
                .fold(0u8, |acc, (a, b)| acc | (a ^ b));
            if diff == 0 {
                found = Some(Holder {
                    name: k.name.clone(),
                    role: k.role,
                });
            }
        }
        found
    }

    /// The keys of a keys file's text (one entry a line, `#` comments); `source` names the
    /// file in messages.
    pub fn parse_file(text: &str, source: &str) -> Result<ApiKeys, ConfigError> {
        let mut keys = ApiKeys::none();
        keys.add_entries(text.lines().enumerate().filter_map(|(i, l)| {
            let l = l.trim();
            (!l.is_empty() && !l.starts_with('#')).then(|| (format!("{source}:{}", i + 1), l))
        }))?;
        Ok(keys)
    }

    /// Parses `ROLE:KEY`, `ROLE:NAME:KEY` and `ROLE:NAME:sha256:HEX` entries (`source`
    /// names where they came from, for messages). Names are unique.
    fn add_entries<'a>(
        &mut self,
        entries: impl Iterator<Item = (String, &'a str)>,
    ) -> Result<(), ConfigError> {
        for (source, entry) in entries {
            let k = parse_entry(&source, entry.trim())?;
            if self.keys.iter().any(|o| o.name == k.name) {
                return Err(ConfigError::BadKey(format!(
                    "{source}: the name {:?} is given to another key already",
                    k.name
                )));
            }
            if self.keys.iter().any(|o| o.digest == k.digest) {
                return Err(ConfigError::BadKey(format!(
                    "{source}: the same key is listed twice"
                )));
            }
            self.keys.push(k);
        }
        Ok(())
    }
}

/// One entry of the keys file or `--api-key`.
fn parse_entry(source: &str, entry: &str) -> Result<KeyEntry, ConfigError> {
    let bad = |m: String| ConfigError::BadKey(format!("{source}: {m}"));
    let Some((role, rest)) = entry.split_once(':') else {
        return Err(bad(
            "expected ROLE:NAME:KEY, ROLE:NAME:sha256:HEX or ROLE:KEY (roles viewer, operator, admin)"
                .into(),
        ));
    };
    let role = Role::parse(role).ok_or_else(|| {
        bad(format!(
            "unknown role {:?} (roles viewer, operator, admin)",
            role.trim()
        ))
    })?;
    let parts: Vec<&str> = rest.split(':').map(str::trim).collect();
    let (name, secret) = match parts.as_slice() {
        [key] => (derived_name(key), Secret::Plain(key)),
        [name, key] => ((*name).to_string(), Secret::Plain(key)),
        [name, "sha256", hex] => ((*name).to_string(), Secret::Hashed(hex)),
        _ => {
            return Err(bad(
                "expected ROLE:NAME:KEY or ROLE:NAME:sha256:HEX (a key holds no ':')".into(),
            ));
        }
    };
    let name_ok = !name.is_empty()
        && name.chars().count() <= MAX_NAME_LENGTH
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || " .-_@".contains(c));
    if !name_ok {
        return Err(bad(format!(
            "a name has 1 to {MAX_NAME_LENGTH} letters, digits, spaces or . - _ @"
        )));
    }
    let digest = match secret {
        Secret::Plain(key) => {
            if key.chars().count() < MIN_KEY_LENGTH || key.chars().any(char::is_whitespace) {
                return Err(bad(format!(
                    "a key needs at least {MIN_KEY_LENGTH} characters and no spaces"
                )));
            }
            digest(key)
        }
        Secret::Hashed(h) => parse_digest(h)
            .ok_or_else(|| bad("sha256: needs the key's SHA-256 as 64 hex digits".into()))?,
    };
    Ok(KeyEntry { digest, role, name })
}

enum Secret<'a> {
    Plain(&'a str),
    Hashed(&'a str),
}

fn parse_digest(h: &str) -> Option<[u8; 32]> {
    if h.len() != 64 || !h.is_ascii() {
        return None;
    }
    let mut out = [0u8; 32];
    for (i, b) in out.iter_mut().enumerate() {
        *b = u8::from_str_radix(h.get(2 * i..2 * i + 2)?, 16).ok()?;
    }
    Some(out)
}

/// Faults of the configuration (exit code 2 from `hpom serve`).
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// An API key entry is malformed.
    #[error("bad API key: {0}")]
    BadKey(String),
    /// The keys file cannot be read.
    #[error("cannot read the API keys file {path}: {error}")]
    KeysFile {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// No keys, and an address that is not loopback.
    #[error(
        "no API keys are configured, so authentication is off; refusing to listen on {0}, \
         which is not a loopback address (configure keys or listen on 127.0.0.1)"
    )]
    OpenWithoutKeys(SocketAddr),
    /// A number out of range.
    #[error("{0}")]
    OutOfRange(String),
    /// The planners file (`--planners`) cannot be used.
    #[error("{0}")]
    Planners(String),
}

/// The service's configuration.
#[derive(Clone, Debug)]
pub struct Config {
    /// The database.
    pub db: store::Location,
    /// Database connections at most (`None`: the store's default for the backend).
    pub db_connections: Option<u32>,
    /// PostgreSQL connections for writes at most (`None`: the store's default).
    pub db_writers: Option<u32>,
    /// How long a claim on automatic work lasts without renewal.
    pub lease: Duration,
    /// Different signers a command sequence needs (`--signoff-quorum`).
    pub signoff_quorum: u32,
    /// How often a server sharing its database looks for others' work and events.
    pub poll_interval: Duration,
    /// The address to listen on.
    pub listen: SocketAddr,
    /// The API keys (none: authentication off, loopback only).
    pub keys: ApiKeys,
    /// Solves that run at once.
    pub solvers: usize,
    /// The nice value of solver threads ([`crate::solver_thread`]).
    pub solver_nice: i32,
    /// Planning runs that may wait for a solver.
    pub max_queued: usize,
    /// The largest time limit of a planning run.
    pub max_plan_seconds: f64,
    /// The largest request body, in bytes.
    pub body_limit: usize,
    /// The largest body of a terrain upload, in bytes.
    pub max_terrain_bytes: usize,
    /// What a terrain upload's GeoTIFF may hold (its cells at most).
    pub terrain_limits: terrain::DecodeLimits,
    /// How often a running solve reports progress.
    pub progress_interval: Duration,
    /// How long to wait at shutdown.
    pub shutdown_grace: Duration,
    /// How long a request (up to its response headers) may take.
    pub request_timeout: Duration,
    /// Log as JSON lines instead of text.
    pub json_logs: bool,
    /// The outside planners the `planner` / `portfolio` limits may name.
    pub planners: std::sync::Arc<portfolio::PlannersFile>,
    /// The size limits of the libraries and scenarios the service takes (new ones: library
    /// and job creation).
    pub document_limits: Limits,
}

/// One solver per core.
pub fn default_solvers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Config {
    /// The defaults for a database (a SQLite path or a [`store::Location`]), on
    /// 127.0.0.1:8080, without keys.
    pub fn new(db: impl Into<store::Location>) -> Self {
        Config {
            db: db.into(),
            db_connections: None,
            db_writers: None,
            lease: Duration::from_secs(15),
            signoff_quorum: 1,
            poll_interval: Duration::from_millis(250),
            listen: SocketAddr::from(([127, 0, 0, 1], 8080)),
            keys: ApiKeys::none(),
            solvers: default_solvers(),
            solver_nice: crate::solver_thread::DEFAULT_NICE,
            max_queued: 256,
            max_plan_seconds: 600.0,
            body_limit: DEFAULT_BODY_LIMIT,
            max_terrain_bytes: DEFAULT_MAX_TERRAIN_BYTES,
            terrain_limits: terrain::DecodeLimits {
                max_cells: DEFAULT_MAX_TERRAIN_CELLS,
            },
            progress_interval: Duration::from_secs(1),
            shutdown_grace: Duration::from_secs(10),
            request_timeout: Duration::from_secs(30),
            json_logs: false,
            document_limits: Limits::DEFAULT,
            planners: std::sync::Arc::default(),
        }
    }

    /// The limits a stored library or scenario is read again with (every job and session
    /// reads its library and scenario from the database): the configured ones, but never
    /// stricter than the defaults, so that lowering a limit refuses new documents without
    /// stranding the jobs and sessions of documents stored under the defaults.
    pub fn stored_document_limits(&self) -> Limits {
        let c = &self.document_limits;
        let d = &Limits::DEFAULT;
        Limits {
            expression: hpom::expr::ExprLimits {
                max_bytes: c.expression.max_bytes.max(d.expression.max_bytes),
                max_terms: c.expression.max_terms.max(d.expression.max_terms),
                max_depth: c.expression.max_depth.max(d.expression.max_depth),
            },
            max_instructions: c.max_instructions.max(d.max_instructions),
            max_sequences: c.max_sequences.max(d.max_sequences),
            max_behaviors: c.max_behaviors.max(d.max_behaviors),
            max_operations: c.max_operations.max(d.max_operations),
            max_sequence_items: c.max_sequence_items.max(d.max_sequence_items),
            max_sequence_depth: c.max_sequence_depth.max(d.max_sequence_depth),
            max_expanded_items: c.max_expanded_items.max(d.max_expanded_items),
            max_scenario_operations: c.max_scenario_operations.max(d.max_scenario_operations),
        }
    }

    /// The configuration `hpom serve` runs with.
    pub fn from_args(args: &ServeArgs) -> Result<Config, ConfigError> {
        let mut keys = ApiKeys::none();
        if let Some(path) = &args.api_keys_file {
            let text = std::fs::read_to_string(path).map_err(|error| ConfigError::KeysFile {
                path: path.clone(),
                error,
            })?;
            keys = ApiKeys::parse_file(&text, &path.display().to_string())?;
        }
        keys.add_entries(
            args.api_keys
                .iter()
                .filter(|k| !k.trim().is_empty())
                .enumerate()
                .map(|(i, k)| (format!("--api-key #{}", i + 1), k.as_str())),
        )?;
        let mut config = Config::new(args.db.clone());
        if !(args.lease_seconds.is_finite() && (2.0..=30.0).contains(&args.lease_seconds)) {
            return Err(ConfigError::OutOfRange(
                "--lease-seconds must be between 2 and 30".into(),
            ));
        }
        config.lease = Duration::from_secs_f64(args.lease_seconds);
        if !(1..=10).contains(&args.signoff_quorum) {
            return Err(ConfigError::OutOfRange(
                "--signoff-quorum must be between 1 and 10".into(),
            ));
        }
        config.signoff_quorum = args.signoff_quorum;
        if let Some(n) = args.db_connections
            && !(1..=1000).contains(&n)
        {
            return Err(ConfigError::OutOfRange(
                "--db-connections must be between 1 and 1000".into(),
            ));
        }
        config.db_connections = args.db_connections;
        if let Some(n) = args.db_writers {
            if args.db.backend() != store::Backend::Postgres {
                return Err(ConfigError::OutOfRange(
                    "--db-writers applies to a PostgreSQL database (a SQLite file has one writer)"
                        .into(),
                ));
            }
            if !(1..=100).contains(&n) {
                return Err(ConfigError::OutOfRange(
                    "--db-writers must be between 1 and 100".into(),
                ));
            }
        }
        config.db_writers = args.db_writers;
        if !(50..=10_000).contains(&args.poll_ms) {
            return Err(ConfigError::OutOfRange(
                "--poll-ms must be between 50 and 10000".into(),
            ));
        }
        config.poll_interval = Duration::from_millis(args.poll_ms);
        config.listen = args.listen;
        config.keys = keys;
        config.solvers = match args.solvers {
            Some(0) => {
                return Err(ConfigError::OutOfRange(
                    "--solvers must be at least 1".into(),
                ));
            }
            Some(n) => n,
            None => default_solvers(),
        };
        if !(0..=19).contains(&args.solver_nice) {
            return Err(ConfigError::OutOfRange(
                "--solver-nice must be between 0 and 19".into(),
            ));
        }
        config.solver_nice = args.solver_nice;
        config.max_queued = args.max_queued;
        if !(args.max_plan_seconds.is_finite() && args.max_plan_seconds > 0.0) {
            return Err(ConfigError::OutOfRange(
                "--max-plan-seconds must be a positive number".into(),
            ));
        }
        config.max_plan_seconds = args.max_plan_seconds;
        if args.body_limit < 1024 {
            return Err(ConfigError::OutOfRange(
                "--body-limit must be at least 1024 bytes".into(),
            ));
        }
        config.body_limit = args.body_limit;
        if args.max_terrain_bytes < 1024 {
            return Err(ConfigError::OutOfRange(
                "--max-terrain-bytes must be at least 1024 bytes".into(),
            ));
        }
        config.max_terrain_bytes = args.max_terrain_bytes;
        if args.max_terrain_cells == 0 {
            return Err(ConfigError::OutOfRange(
                "--max-terrain-cells must be at least 1".into(),
            ));
        }
        config.terrain_limits = terrain::DecodeLimits {
            max_cells: args.max_terrain_cells,
        };
        if !(args.shutdown_grace.is_finite() && args.shutdown_grace >= 0.0) {
            return Err(ConfigError::OutOfRange(
                "--shutdown-grace must be a number of seconds".into(),
            ));
        }
        config.shutdown_grace = Duration::from_secs_f64(args.shutdown_grace.min(3600.0));
        config.json_logs = args.log_format == "json";
        if let Some(path) = &args.planners {
            let file = portfolio::PlannersFile::load(path)
                .map_err(|e| ConfigError::Planners(e.to_string()))?;
            config.planners = std::sync::Arc::new(file);
        }
        config.document_limits = args.documents.limits()?;
        config.check()?;
        Ok(config)
    }

    /// Refuses a configuration that would expose an unauthenticated service.
    pub fn check(&self) -> Result<(), ConfigError> {
        if self.keys.is_empty() && !self.listen.ip().is_loopback() {
            return Err(ConfigError::OpenWithoutKeys(self.listen));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The configuration of `hpom serve` with `args` (which clap must accept).
    fn parse(args: &[&str]) -> Result<Config, ConfigError> {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            serve: ServeArgs,
        }
        let cli = <Cli as clap::Parser>::try_parse_from(
            std::iter::once("serve").chain(args.iter().copied()),
        )
        .unwrap();
        Config::from_args(&cli.serve)
    }

    #[test]
    fn named_and_hashed_keys_name_their_holders() {
        let hash = "6e3a6d7c5e6d4a1b4c1c0a8f2f0a3b1f0e9d8c7b6a5f4e3d2c1b0a9f8e7d6c5b";
        let keys = ApiKeys::parse_file(
            &format!(
                "# operators\noperator:Ana Li:ana-key-0123456789\noperator:Ben:sha256:{}\nviewer:fedcba9876543210\n",
                hex(&digest("ben-key-0123456789"))
            ),
            "keys",
        )
        .unwrap();
        let h = keys.holder_of("ana-key-0123456789").unwrap();
        assert_eq!((h.name.as_str(), h.role), ("Ana Li", Role::Operator));
        assert_eq!(keys.holder_of("ben-key-0123456789").unwrap().name, "Ben");
        assert_eq!(
            keys.holder_of("fedcba9876543210").unwrap().name,
            derived_name("fedcba9876543210")
        );
        assert!(derived_name("fedcba9876543210").starts_with("key-"));
        assert_eq!(keys.holder_of(hash), None);
        let twice = "operator:Ana:0123456789abcdef\nadmin:Ana:fedcba9876543210";
        let e = ApiKeys::parse_file(twice, "keys").unwrap_err().to_string();
        assert!(e.contains("keys:2") && e.contains("Ana"), "{e}");
        for bad in [
            "operator:Ana:sha256:abc",
            "operator::0123456789abcdef",
            "operator:Ana:short",
            "operator:a:b:c:d",
        ] {
            assert!(ApiKeys::parse_file(bad, "keys").is_err(), "{bad}");
        }
    }

    #[test]
    fn keys_parse_and_match() {
        let mut keys = ApiKeys::none();
        keys.add_entries(
            [
                ("a".to_string(), "admin:0123456789abcdef"),
                ("b".to_string(), " viewer : fedcba9876543210 "),
            ]
            .into_iter(),
        )
        .unwrap();
        assert_eq!(keys.role_of("0123456789abcdef"), Some(Role::Admin));
        assert_eq!(keys.role_of("fedcba9876543210"), Some(Role::Viewer));
        assert_eq!(keys.role_of("0123456789abcde"), None);
        assert_eq!(keys.role_of(""), None);
        assert!(
            keys.clone()
                .add_entries([("c".to_string(), "root:0123456789abcdef")].into_iter())
                .is_err()
        );
        assert!(
            keys.add_entries([("d".to_string(), "viewer:short")].into_iter())
                .is_err()
        );
    }

    /// `--db-writers` sizes a PostgreSQL store's write pool; on a SQLite file (one writer)
    /// and out of range it is refused, naming the flag.
    #[test]
    fn db_writers_are_for_postgres() {
        let pg = ["--db", "postgres://hpom@127.0.0.1:5432/hpom"];
        assert_eq!(parse(&pg).unwrap().db_writers, None);
        let c = parse(&[pg[0], pg[1], "--db-writers", "3"]).unwrap();
        assert_eq!(c.db_writers, Some(3));
        let e = parse(&[pg[0], pg[1], "--db-writers", "0"]).unwrap_err();
        assert!(e.to_string().contains("--db-writers"), "{e}");
        let e = parse(&["--db", "x.db", "--db-writers", "2"]).unwrap_err();
        assert!(e.to_string().contains("SQLite"), "{e}");
    }

    /// `hpom serve`'s document limits: the defaults are the HPOM core's, each flag sets
    /// its limit, and a zero or a depth over its ceiling is refused.
    #[test]
    fn document_limits_are_options() {
        assert_eq!(parse(&[]).unwrap().document_limits, Limits::DEFAULT);
        let c = parse(&["--max-expression-bytes", "64", "--max-sequence-depth", "8"]).unwrap();
        assert_eq!(c.document_limits.expression.max_bytes, 64);
        assert_eq!(c.document_limits.max_sequence_depth, 8);
        // Stored documents are read within limits no stricter than the defaults.
        assert_eq!(c.stored_document_limits(), Limits::DEFAULT);
        assert!(matches!(
            parse(&["--max-instructions", "0"]),
            Err(ConfigError::OutOfRange(m)) if m.contains("--max-instructions")
        ));
        assert!(matches!(
            parse(&["--max-sequence-depth", "129"]),
            Err(ConfigError::OutOfRange(m)) if m.contains("at most 128")
        ));
        // The database, the lease and the poll interval.
        let c = parse(&[
            "--db",
            "postgres://u@h/d",
            "--lease-seconds",
            "5",
            "--poll-ms",
            "50",
        ])
        .unwrap();
        assert_eq!(c.db.backend(), store::Backend::Postgres);
        assert_eq!(c.lease, Duration::from_secs(5));
        assert_eq!(c.poll_interval, Duration::from_millis(50));
        assert_eq!(
            parse(&[]).unwrap().db,
            store::Location::Sqlite("./hpom.db".into())
        );
        for bad in [
            ["--lease-seconds", "31"],
            ["--lease-seconds", "1"],
            ["--poll-ms", "20"],
        ] {
            assert!(
                matches!(parse(&bad), Err(ConfigError::OutOfRange(m)) if m.contains(bad[0])),
                "{bad:?}"
            );
        }
    }

    /// The terrain limits: defaults, flags, and their floors.
    #[test]
    fn terrain_limits_are_options() {
        let c = parse(&[]).unwrap();
        assert_eq!(c.max_terrain_bytes, 64 * 1024 * 1024);
        assert_eq!(c.terrain_limits.max_cells, 25_000_000);
        let c = parse(&["--max-terrain-bytes", "4096", "--max-terrain-cells", "100"]).unwrap();
        assert_eq!(c.max_terrain_bytes, 4096);
        assert_eq!(c.terrain_limits.max_cells, 100);
        for bad in [
            ["--max-terrain-bytes", "1000"],
            ["--max-terrain-cells", "0"],
        ] {
            assert!(
                matches!(parse(&bad), Err(ConfigError::OutOfRange(m)) if m.contains(bad[0])),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn no_keys_means_loopback_only() {
        let mut c = Config::new("x.db");
        assert!(c.check().is_ok());
        c.listen = "0.0.0.0:8080".parse().unwrap();
        assert!(matches!(c.check(), Err(ConfigError::OpenWithoutKeys(_))));
        c.keys = ApiKeys::none().with("0123456789abcdef", Role::Admin);
        assert!(c.check().is_ok());
    }
}
