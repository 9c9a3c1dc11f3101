//! The operator console: the page at `/` and its assets are served with their content types
//! and cache headers; then, when Node, Chromium and `tests/console/node_modules/playwright-core`
//! are present, `tests/console/e2e.mjs` walks the CE-4 session in a real browser against a
//! real server, then the plan in time (timeline, energy plot, report, iteration diff, 1,000
//! behaviors drawn in under 200 ms) with full-page screenshots under `target/tmp/console-e2e/`.
//! Without them the browser test is skipped (with a line on stderr), unless
//! `HPOM_REQUIRE_BROWSER` is set: then it fails and says what is missing.

use crate::helpers::*;
use reqwest::StatusCode;
use server::config::{ApiKeys, Role};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long the browser walk may take before it is killed.
const BROWSER_LIMIT: Duration = Duration::from_secs(300);

/// The names after `prefix` up to the next quote, e.g. `/console/app.js"` gives `app.js`.
fn references(text: &str, prefix: &str) -> Vec<String> {
    text.match_indices(prefix)
        .filter_map(|(i, _)| {
            let rest = &text[i + prefix.len()..];
            rest.find(['"', '\'']).map(|end| rest[..end].to_string())
        })
        .collect()
}

#[tokio::test]
async fn console_page_and_assets_are_served() {
    let app = spawn_app().await;
    let r = app.get("/").await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.headers["content-type"], "text/html; charset=utf-8");
    assert_eq!(r.headers["cache-control"], "no-cache");
    assert_eq!(r.headers["x-content-type-options"], "nosniff");
    let csp = r.headers["content-security-policy"].to_str().unwrap();
    assert!(csp.contains("default-src 'self'"), "{csp}");
    assert!(r.text.contains("<h1>hpom"), "{}", r.text);
    assert!(
        r.text
            .contains(r#"<script type="module" src="/console/app.js"></script>"#)
    );
    assert!(r.text.contains("/api/v1/docs/"));
    // Nothing from outside: every script, style sheet and link is the server's own.
    assert!(!r.text.contains("http://") && !r.text.contains("https://"));

    // Every file the page and the modules refer to is served, with its type.
    let mut todo = references(&r.text, "/console/");
    let mut seen = Vec::new();
    while let Some(name) = todo.pop() {
        if seen.contains(&name) {
            continue;
        }
        let a = app.get(&format!("/console/{name}")).await;
        assert_eq!(a.status, StatusCode::OK, "/console/{name}: {}", a.text);
        let expected = if name.ends_with(".js") {
            "text/javascript; charset=utf-8"
        } else if name.ends_with(".css") {
            "text/css; charset=utf-8"
        } else {
            panic!("unexpected asset {name}")
        };
        assert_eq!(a.headers["content-type"], expected, "{name}");
        assert_eq!(a.headers["cache-control"], "no-cache", "{name}");
        assert!(!a.text.contains("https://"), "{name} loads from outside");
        if name.ends_with(".js") {
            todo.extend(references(&a.text, "from './"));
        }
        seen.push(name);
    }
    seen.sort();
    assert_eq!(
        seen,
        [
            "actions.js",
            "api.js",
            "app.js",
            "artifacts.js",
            "behaviors.js",
            "commands.js",
            "compare.js",
            "diff.js",
            "dom.js",
            "events.js",
            "forms.js",
            "iterations.js",
            "map.js",
            "margins.js",
            "operations.js",
            "report.js",
            "session.js",
            "signoff.js",
            "stages.js",
            "stepper.js",
            "style.css",
            "timeline.js"
        ],
        "the modules the page loads"
    );

    // Revalidation: the ETag answers 304 until the binary changes.
    let first = app.get("/console/app.js").await;
    let etag = first.headers["etag"].to_str().unwrap().to_string();
    let again = app
        .client
        .get(format!("{}/console/app.js", app.base))
        .header("if-none-match", &etag)
        .send()
        .await
        .unwrap();
    assert_eq!(again.status(), StatusCode::NOT_MODIFIED);
    assert_eq!(again.headers()["etag"].to_str().unwrap(), etag);
    assert_ne!(app.get("/").await.headers["etag"], etag.as_str());

    let r = app.get("/console/nope.js").await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    app.stop().await;
}

#[tokio::test]
async fn the_console_is_public_when_the_api_needs_keys() {
    let app = spawn_with(|c| {
        c.keys = ApiKeys::none().with("viewer-key-0123456789", Role::Viewer);
    })
    .await;
    for path in ["/", "/console/app.js", "/console/style.css"] {
        assert_eq!(app.get(path).await.status, StatusCode::OK, "{path}");
    }
    assert_eq!(
        app.get("/api/v1/jobs").await.status,
        StatusCode::UNAUTHORIZED
    );
    app.stop().await;
}

/// What the browser test needs that is not here.
fn browser_missing(chromium: &Path) -> Vec<String> {
    let mut missing = Vec::new();
    let node = Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !node {
        missing.push("node on PATH".to_string());
    }
    if !chromium.is_file() {
        missing.push(format!(
            "Chromium at {} (apt-get install chromium, or set CHROMIUM)",
            chromium.display()
        ));
    }
    let pw = root().join("tests/console/node_modules/playwright-core");
    if !pw.is_dir() {
        missing.push(format!("{} (npm ci --prefix tests/console)", pw.display()));
    }
    missing
}

/// Where the browser test saves its full-page screenshots: `console-e2e/` in the target's
/// temp folder (`target/tmp`), kept after the test.
fn screenshot_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("console-e2e")
}

/// Runs `node tests/console/e2e.mjs BASE`, killing it after [`BROWSER_LIMIT`]; returns
/// whether it passed and what it printed.
fn run_e2e(base: &str) -> (bool, String) {
    let log = tempfile::NamedTempFile::new().unwrap();
    let out = log.reopen().unwrap();
    let err = out.try_clone().unwrap();
    let mut child = Command::new("node")
        .arg(root().join("tests/console/e2e.mjs"))
        .arg(base)
        .env("HPOM_CONSOLE_OUT", screenshot_dir())
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn()
        .unwrap();
    let ended = finished_within(&mut child, BROWSER_LIMIT);
    let passed = ended == Some(true);
    let mut text = std::fs::read_to_string(log.path()).unwrap_or_default();
    if ended.is_none() {
        text.push_str(&format!("\nkilled after {BROWSER_LIMIT:?}\n"));
    }
    (passed, text)
}

#[tokio::test]
async fn browser_walks_the_ce4_session() {
    let chromium = std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    let missing = browser_missing(&chromium);
    if !missing.is_empty() {
        let what = missing.join("; ");
        if std::env::var_os("HPOM_REQUIRE_BROWSER").is_some() {
            panic!("HPOM_REQUIRE_BROWSER is set, but the console browser test lacks: {what}");
        }
        eprintln!("skipped: the console browser test needs {what}");
        return;
    }
    let app = spawn_app().await;
    let base = app.base.clone();
    let start = Instant::now();
    let (passed, output) = tokio::task::spawn_blocking(move || run_e2e(&base))
        .await
        .unwrap();
    eprintln!(
        "tests/console/e2e.mjs ({:.1} s):\n{output}",
        start.elapsed().as_secs_f64()
    );
    assert!(passed, "the console browser test failed:\n{output}");
    app.stop().await;
}
