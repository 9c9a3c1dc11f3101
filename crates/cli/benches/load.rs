//! Load benchmark of `hpom serve` on loopback: `cargo bench -p cli --bench load`.
//!
//! Starts the real binary (`hpom serve`, release build, a fresh SQLite file, default solvers:
//! one per core) as its own process, then from this process:
//!
//! 1. creates the CE-4 library and job, and **N sessions (default 100) run to acceptance
//!    concurrently**, each as an operator would (advance at stage 1, advance at stage 2,
//!    accept when waiting for revision), polling its session every 100 ms; prints the total
//!    wall time and per-session times;
//! 2. **GET /api/v1/sessions/{id} at a fixed rate (default 500 requests/s) for 10 s**, open
//!    loop (each request is sent at its scheduled time whatever the others do, so a slow
//!    server shows as latency, not as a lower rate), twice: while another N sessions run
//!    (only the requests sent before the last of them is accepted: the rest would measure an
//!    idle server), and on the idle server; prints p50, p90, p99, p99.9 and max;
//! 3. the database size per session after a checkpoint (a PostgreSQL database is then
//!    dropped).
//!
//! Environment: `LOAD_SESSIONS` (N), `LOAD_RATE` (requests/s), `LOAD_SECONDS`;
//! `LOAD_POSTGRES` (the URL of a PostgreSQL role that may create databases, e.g. the
//! `HPOM_TEST_POSTGRES` of `.ci/postgres start`): the servers run on a new database there
//! instead of a SQLite file; `LOAD_SERVERS` (1): how many `hpom serve` processes share that
//! database, the client sending its requests to them in turn (as a load balancer would);
//! `LOAD_BIN`: another `hpom` binary to serve with (to compare two builds with one client);
//! `LOAD_SERVE_ARGS`: more `hpom serve` arguments, split at whitespace.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use futures_util::future::join_all;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn data(rel: &str) -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/scenarios/ce4-yutu2")
        .join(rel);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

struct Served {
    child: Child,
    base: String,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let _ = self.child.wait();
    }
}

fn serve(db: &str) -> Served {
    let bin = std::env::var("LOAD_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_hpom").into());
    let extra = std::env::var("LOAD_SERVE_ARGS").unwrap_or_default();
    let mut child = Command::new(bin)
        .args(["serve", "--listen", "127.0.0.1:0", "--db"])
        .arg(db)
        .args(extra.split_whitespace())
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("hpom serve starts");
    let out = child.stdout.take().unwrap();
    let mut line = String::new();
    BufReader::new(out).read_line(&mut line).unwrap();
    let base = line
        .trim()
        .strip_prefix("listening on ")
        .expect("hpom serve prints its address")
        .to_string();
    Served { child, base }
}

#[derive(Clone)]
struct Api {
    client: reqwest::Client,
    bases: Arc<Vec<String>>,
    turn: Arc<std::sync::atomic::AtomicUsize>,
}

impl Api {
    /// The next server's base URL (round robin).
    fn base(&self) -> &str {
        let k = self.turn.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        &self.bases[k % self.bases.len()]
    }

    async fn get(&self, path: &str) -> Value {
        let r = self
            .client
            .get(format!("{}{path}", self.base()))
            .send()
            .await
            .unwrap();
        assert!(r.status().is_success(), "GET {path}: {}", r.status());
        r.json().await.unwrap()
    }

    async fn post(&self, path: &str, body: &Value) -> Value {
        let r = self
            .client
            .post(format!("{}{path}", self.base()))
            .json(body)
            .send()
            .await
            .unwrap();
        let status = r.status();
        let v: Value = r.json().await.unwrap();
        assert!(status.is_success(), "POST {path}: {status} {v}");
        v
    }
}

/// One session from creation to `accepted`, as an operator; returns its id and how long.
async fn one_session(api: Api, job: String) -> (String, Duration) {
    let t = Instant::now();
    let s = api
        .post(&format!("/api/v1/jobs/{job}/sessions"), &json!({}))
        .await;
    let id = s["id"].as_str().unwrap().to_string();
    loop {
        let s = api.get(&format!("/api/v1/sessions/{id}")).await;
        let event = match (s["stage"].as_str().unwrap(), s["status"].as_str().unwrap()) {
            ("accepted", _) => return (id, t.elapsed()),
            (stage, "finished") => panic!("session {id} ended in {stage}: {s}"),
            (_, "running") => {
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            }
            ("awaiting_revision", _) => "accept",
            _ => "advance",
        };
        api.post(
            &format!("/api/v1/sessions/{id}/actions"),
            &json!({"revision": s["revision"], "event": {"type": event}}),
        )
        .await;
    }
}

async fn sessions(api: &Api, job: &str, n: usize) -> (Vec<String>, Duration, Vec<Duration>) {
    let t = Instant::now();
    let runs = (0..n).map(|_| tokio::spawn(one_session(api.clone(), job.to_string())));
    let done: Vec<(String, Duration)> = join_all(runs)
        .await
        .into_iter()
        .map(Result::unwrap)
        .collect();
    let total = t.elapsed();
    let (ids, mut times): (Vec<String>, Vec<Duration>) = done.into_iter().unzip();
    times.sort();
    (ids, total, times)
}

/// GETs of sessions at `rate` per second for `seconds` (or until `while_busy` turns false),
/// open loop; sorted latencies.
async fn fixed_rate(
    api: &Api,
    ids: &[String],
    rate: f64,
    seconds: f64,
    while_busy: Option<&AtomicBool>,
) -> Vec<Duration> {
    let n = (rate * seconds) as usize;
    let period = Duration::from_secs_f64(1.0 / rate);
    let start = tokio::time::Instant::now();
    let mut tasks = Vec::with_capacity(n);
    for k in 0..n {
        tokio::time::sleep_until(start + period * k as u32).await;
        if while_busy.is_some_and(|b| !b.load(Ordering::SeqCst)) {
            break;
        }
        let api = api.clone();
        let path = format!("/api/v1/sessions/{}", ids[k % ids.len()]);
        tasks.push(tokio::spawn(async move {
            let t = Instant::now();
            let r = api
                .client
                .get(format!("{}{path}", api.base()))
                .send()
                .await
                .unwrap();
            assert!(r.status().is_success());
            r.bytes().await.unwrap();
            t.elapsed()
        }));
    }
    let mut lat: Vec<Duration> = join_all(tasks)
        .await
        .into_iter()
        .map(Result::unwrap)
        .collect();
    lat.sort();
    lat
}

fn pct(sorted: &[Duration], p: f64) -> String {
    let i = ((sorted.len() as f64 * p).ceil() as usize).clamp(1, sorted.len()) - 1;
    format!("{:.2} ms", sorted[i].as_secs_f64() * 1e3)
}

fn report(name: &str, lat: &[Duration], elapsed: Duration) {
    println!(
        "{name}: {} requests in {:.1} s ({:.0}/s): p50 {}, p90 {}, p99 {}, p99.9 {}, max {}",
        lat.len(),
        elapsed.as_secs_f64(),
        lat.len() as f64 / elapsed.as_secs_f64(),
        pct(lat, 0.50),
        pct(lat, 0.90),
        pct(lat, 0.99),
        pct(lat, 0.999),
        pct(lat, 1.0),
    );
}

/// The size of a PostgreSQL database, through `psql` (0 if it is not there).
fn postgres_size(url: &str) -> u64 {
    Command::new("psql")
        .args([url, "-tAc", "SELECT pg_database_size(current_database())"])
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(0)
}

/// Drops the benchmark's database `url` through the role of `admin`, so that runs on a
/// long-lived development server do not pile up databases (autovacuum visits each of them).
fn drop_postgres(admin: &str, url: &str) {
    let name = url.split('?').next().and_then(|b| b.rsplit('/').next());
    if let Some(name) = name.filter(|n| n.starts_with("hpom_test_")) {
        let _ = Command::new("psql")
            .args([admin, "-qc", &format!("DROP DATABASE {name}")])
            .status();
    }
}

fn file_size(p: &PathBuf) -> u64 {
    std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs this too, so keep that short.
    let quick = !std::env::args().any(|a| a == "--bench");
    let n: usize = env_or("LOAD_SESSIONS", if quick { 3 } else { 100 });
    let rate: f64 = env_or("LOAD_RATE", 500.0);
    let seconds: f64 = env_or("LOAD_SECONDS", if quick { 0.5 } else { 10.0 });
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("load.db");
    let postgres = std::env::var("LOAD_POSTGRES")
        .ok()
        .filter(|u| !u.is_empty());
    let db = match &postgres {
        Some(admin) => store::testing::fresh_postgres(admin)
            .await
            .unwrap()
            .to_arg(),
        None => file.display().to_string(),
    };
    let count: usize = env_or("LOAD_SERVERS", 1);
    assert!(
        count == 1 || postgres.is_some(),
        "LOAD_SERVERS > 1 needs LOAD_POSTGRES (a SQLite file has one server)"
    );
    let servers: Vec<Served> = (0..count.max(1)).map(|_| serve(&db)).collect();
    let api = Api {
        client: reqwest::Client::new(),
        bases: Arc::new(servers.iter().map(|s| s.base.clone()).collect()),
        turn: Default::default(),
    };
    api.post("/api/v1/libraries?version=1", &data("library.json"))
        .await;
    let job = api
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "yutu2", "version": "1"}, "name": "ce4",
                    "scenario": data("scenario.json"),
                    "limits": {"timeout_seconds": 60, "first_only": true}}),
        )
        .await;
    let job = job["id"].as_str().unwrap().to_string();
    let backend = if postgres.is_some() {
        "PostgreSQL"
    } else {
        "SQLite"
    };
    println!(
        "{} hpom serve process(es) at {} on {backend}",
        servers.len(),
        api.bases.join(", ")
    );

    let (ids, total, times) = sessions(&api, &job, n).await;
    println!(
        "{n} CE-4 sessions created and run to accepted concurrently: {:.2} s total; \
         per session median {:.2} s, max {:.2} s",
        total.as_secs_f64(),
        times[times.len() / 2].as_secs_f64(),
        times[times.len() - 1].as_secs_f64(),
    );

    let running = Arc::new(AtomicBool::new(true));
    let busy = {
        let (api2, job2, running) = (api.clone(), job.clone(), running.clone());
        tokio::spawn(async move {
            let done = sessions(&api2, &job2, n).await;
            running.store(false, Ordering::SeqCst);
            done
        })
    };
    let t = Instant::now();
    let lat = fixed_rate(&api, &ids, rate, seconds, Some(&running)).await;
    report(
        &format!("GET session at {rate}/s while {n} more sessions run (sent while they ran)"),
        &lat,
        t.elapsed(),
    );
    let (_, total2, _) = busy.await.unwrap();
    println!(
        "  (those {n} sessions took {:.2} s in all)",
        total2.as_secs_f64()
    );
    let t = Instant::now();
    let lat = fixed_rate(&api, &ids, rate, seconds, None).await;
    report(
        &format!("GET session at {rate}/s, idle server"),
        &lat,
        t.elapsed(),
    );

    drop(servers);
    let bytes = match &postgres {
        Some(admin) => {
            let size = postgres_size(&db);
            drop_postgres(admin, &db);
            size
        }
        None => file_size(&file) + file_size(&file.with_extension("db-wal")),
    };
    println!(
        "database: {:.1} MiB for {} sessions ({:.0} KiB per session, with its iterations, \
         artifacts and events)",
        bytes as f64 / 1048576.0,
        2 * n,
        bytes as f64 / 1024.0 / (2 * n) as f64,
    );
}
