//! Starting servers and talking to them.

use reqwest::{Client, Method, StatusCode};
use serde_json::{Value, json};
use server::{Config, Server};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tempfile::TempDir;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file of the repository's test data, as text.
pub fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap()
}

/// The rover-comm domain.
pub fn rover_domain() -> String {
    read("tests/pddl/rover-comm/domain.pddl")
}

/// A problem of the rover-comm domain.
pub fn rover_problem(name: &str) -> String {
    read(&format!("tests/pddl/rover-comm/{name}.pddl"))
}

/// A problem the planner cannot finish quickly: ten pigeons, nine holes. Relaxed
/// reachability sees every goal as reachable, so only exhausting the search proves it
/// unsolvable, and that takes far longer than any test waits.
pub fn holes() -> (String, String) {
    (
        read("tests/pddl/holes/domain.pddl"),
        read("tests/pddl/holes/p10.pddl"),
    )
}

/// A running test server.
pub struct TestApp {
    /// `http://127.0.0.1:PORT`.
    pub base: String,
    /// The client.
    pub client: Client,
    /// The database.
    pub db: store::Location,
    /// The bearer key sent with every request, if any.
    pub key: Option<String>,
    dir: Option<TempDir>,
    stop: Option<oneshot::Sender<()>>,
    handle: Option<JoinHandle<()>>,
}

/// A fresh database for one test, on the suite's backend ([`crate::POSTGRES`]: a new
/// database on the `HPOM_TEST_POSTGRES` server, else a SQLite file), and a temporary folder
/// (holding the SQLite file, and free for the test's other files).
pub async fn fresh_db() -> (TempDir, store::Location) {
    let dir = tempfile::tempdir().unwrap();
    if crate::POSTGRES {
        let admin = store::testing::postgres_admin_url()
            .expect("the PostgreSQL suite is built only when HPOM_TEST_POSTGRES is set");
        let db = store::testing::fresh_postgres(&admin).await.unwrap();
        (dir, db)
    } else {
        let db = store::Location::Sqlite(dir.path().join("hpom.db"));
        (dir, db)
    }
}

/// The test configuration: port 0, one solver, quick progress, short leases and polls.
pub fn test_config(db: impl Into<store::Location>) -> Config {
    let mut config = Config::new(db);
    config.lease = Duration::from_secs(2);
    config.poll_interval = Duration::from_millis(100);
    config.listen = "127.0.0.1:0".parse().unwrap();
    config.solvers = 1;
    config.progress_interval = Duration::from_millis(200);
    config.shutdown_grace = Duration::from_secs(5);
    config
}

/// Starts a server on a fresh database.
pub async fn spawn_app() -> TestApp {
    spawn_with(|_| {}).await
}

/// Starts a server on a fresh database, with the configuration changed by `f`.
pub async fn spawn_with(f: impl FnOnce(&mut Config)) -> TestApp {
    let (dir, db) = fresh_db().await;
    let mut app = spawn_on(&db, f).await;
    app.dir = Some(dir);
    app
}

/// The viewer's key of [`spawn_with_roles`].
pub const VIEWER: &str = "viewer-key-0123456789";
/// The operator's key of [`spawn_with_roles`].
pub const OPERATOR: &str = "operator-key-0123456789";
/// The admin's key of [`spawn_with_roles`].
pub const ADMIN: &str = "admin-key-0123456789";

/// Starts a server whose API needs a key: one each for viewer, operator and admin.
pub async fn spawn_with_roles() -> TestApp {
    spawn_with(|c| {
        c.keys = server::config::ApiKeys::none()
            .with(VIEWER, server::config::Role::Viewer)
            .with(OPERATOR, server::config::Role::Operator)
            .with(ADMIN, server::config::Role::Admin);
    })
    .await
}

/// Starts a server on an existing (or new) database.
pub async fn spawn_on(db: impl Into<store::Location>, f: impl FnOnce(&mut Config)) -> TestApp {
    let db: store::Location = db.into();
    let mut config = test_config(db.clone());
    f(&mut config);
    let server = Server::start(config).await.unwrap();
    let addr = server.local_addr();
    let (tx, rx) = oneshot::channel::<()>();
    let handle = tokio::spawn(async move {
        server
            .run_until(async {
                let _ = rx.await;
            })
            .await
            .unwrap();
    });
    TestApp {
        base: format!("http://{addr}"),
        client: Client::new(),
        db: db.clone(),
        key: None,
        dir: None,
        stop: Some(tx),
        handle: Some(handle),
    }
}

/// A response: status, headers and the body as JSON (`Value::Null` if it is not JSON).
pub struct Reply {
    /// The status.
    pub status: StatusCode,
    /// The headers.
    pub headers: reqwest::header::HeaderMap,
    /// The body.
    pub body: Value,
    /// The body as text.
    pub text: String,
}

impl TestApp {
    /// A client of a server started elsewhere (another process).
    pub fn remote(base: &str) -> TestApp {
        TestApp {
            base: base.trim_end_matches('/').to_string(),
            client: Client::new(),
            db: store::Location::Sqlite(PathBuf::new()),
            key: None,
            dir: None,
            stop: None,
            handle: None,
        }
    }

    /// The same server with another key.
    pub fn with_key(&self, key: Option<&str>) -> TestApp {
        TestApp {
            base: self.base.clone(),
            client: self.client.clone(),
            db: self.db.clone(),
            key: key.map(String::from),
            dir: None,
            stop: None,
            handle: None,
        }
    }

    /// Sends a request with an optional JSON body.
    pub async fn call(&self, method: Method, path: &str, body: Option<&Value>) -> Reply {
        let mut req = self.client.request(method, format!("{}{path}", self.base));
        if let Some(k) = &self.key {
            req = req.bearer_auth(k);
        }
        if let Some(b) = body {
            req = req.json(b);
        }
        reply(req.send().await.unwrap()).await
    }

    /// `GET`.
    pub async fn get(&self, path: &str) -> Reply {
        self.call(Method::GET, path, None).await
    }

    /// `POST` with a JSON body.
    pub async fn post(&self, path: &str, body: &Value) -> Reply {
        self.call(Method::POST, path, Some(body)).await
    }

    /// `DELETE`.
    pub async fn delete(&self, path: &str) -> Reply {
        self.call(Method::DELETE, path, None).await
    }

    /// `POST` of raw bytes with a content type.
    pub async fn post_raw(&self, path: &str, content_type: &str, body: Vec<u8>) -> Reply {
        let mut req = self
            .client
            .post(format!("{}{path}", self.base))
            .header("content-type", content_type)
            .body(body);
        if let Some(k) = &self.key {
            req = req.bearer_auth(k);
        }
        reply(req.send().await.unwrap()).await
    }

    /// Submits a planning run and returns its id.
    pub async fn submit(&self, domain: &str, problem: &str, limits: Value) -> String {
        let r = self
            .post(
                "/api/v1/plan",
                &json!({"domain": domain, "problem": problem, "limits": limits}),
            )
            .await;
        assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
        r.body["id"].as_str().unwrap().to_string()
    }

    /// Polls a run until `done` holds for it (or fails after `limit`).
    pub async fn wait_run(
        &self,
        id: &str,
        limit: Duration,
        done: impl Fn(&Value) -> bool,
    ) -> Value {
        let start = Instant::now();
        loop {
            let r = self.get(&format!("/api/v1/plan/{id}")).await;
            assert_eq!(r.status, StatusCode::OK, "{}", r.text);
            if done(&r.body) {
                return r.body;
            }
            assert!(
                start.elapsed() < limit,
                "run {id} not there after {limit:?}: {}",
                r.text
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Polls a run until it is finished.
    pub async fn wait_finished(&self, id: &str, limit: Duration) -> Value {
        self.wait_run(id, limit, |r| {
            !matches!(r["status"].as_str(), Some("queued" | "running"))
        })
        .await
    }

    /// Stops the server gracefully and waits for it.
    pub async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(h) = self.handle.take() {
            h.await.unwrap();
        }
    }
}

/// Reads a response.
pub async fn reply(r: reqwest::Response) -> Reply {
    let status = r.status();
    let headers = r.headers().clone();
    let text = r.text().await.unwrap();
    let body = serde_json::from_str(&text).unwrap_or(Value::Null);
    Reply {
        status,
        headers,
        body,
        text,
    }
}

/// Asserts that a reply is an error of the one shape, with this status and code.
pub fn assert_problem(r: &Reply, status: StatusCode, code: &str) {
    assert_eq!(r.status, status, "{}", r.text);
    assert_eq!(
        r.headers.get("content-type").and_then(|v| v.to_str().ok()),
        Some("application/json"),
        "{}",
        r.text
    );
    let obj = r
        .body
        .as_object()
        .unwrap_or_else(|| panic!("not JSON: {}", r.text));
    assert_eq!(obj.len(), 3, "{}", r.text);
    assert_eq!(r.body["code"], code, "{}", r.text);
    assert!(r.body["message"].as_str().is_some_and(|m| !m.is_empty()));
    assert!(obj.contains_key("details"));
}

/// The CE-4 library document under another name.
pub fn ce4_library(name: &str) -> Value {
    let mut lib: Value =
        serde_json::from_str(&read("tests/scenarios/ce4-yutu2/library.json")).unwrap();
    lib["name"] = json!(name);
    lib
}

/// The CE-4 scenario document.
pub fn ce4_scenario() -> Value {
    serde_json::from_str(&read("tests/scenarios/ce4-yutu2/scenario.json")).unwrap()
}

/// Creates a library version (the CE-4 library under `name`) and returns its id.
pub async fn create_library(app: &TestApp, name: &str, version: &str) -> String {
    let r = app
        .post(
            &format!("/api/v1/libraries?version={version}"),
            &ce4_library(name),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    r.body["id"].as_str().unwrap().to_string()
}

/// Reads server-sent events from a response until the stream ends or `until` holds for an
/// event: `(id, event, data)`.
pub async fn read_events(
    mut r: reqwest::Response,
    limit: Duration,
    until: impl Fn(&(i64, String, Value)) -> bool,
) -> Vec<(i64, String, Value)> {
    let start = Instant::now();
    let mut buf = String::new();
    let mut out = Vec::new();
    loop {
        let left = limit.saturating_sub(start.elapsed());
        let chunk = tokio::time::timeout(left, r.chunk())
            .await
            .unwrap_or_else(|_| panic!("no end of stream after {limit:?}; got {out:?}"))
            .unwrap();
        let Some(chunk) = chunk else { return out };
        buf.push_str(&String::from_utf8_lossy(&chunk));
        while let Some(end) = buf.find("\n\n") {
            let block: String = buf.drain(..end + 2).collect();
            let (mut id, mut event, mut data) = (None, String::from("message"), String::new());
            for line in block.lines() {
                if let Some(v) = line.strip_prefix("id: ") {
                    id = v.parse().ok();
                } else if let Some(v) = line.strip_prefix("event: ") {
                    event = v.to_string();
                } else if let Some(v) = line.strip_prefix("data: ") {
                    data.push_str(v);
                }
            }
            if let Some(id) = id {
                let e = (
                    id,
                    event,
                    serde_json::from_str(&data).unwrap_or(Value::Null),
                );
                let stop = until(&e);
                out.push(e);
                if stop {
                    return out;
                }
            }
        }
    }
}

/// Waits for `child` to exit, killing it past `limit`: whether it exited with success, or
/// `None` when it was killed (an outside tool that hangs fails its test instead of
/// stalling the suite).
pub fn finished_within(
    child: &mut std::process::Child,
    limit: std::time::Duration,
) -> Option<bool> {
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status.success());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}
