//! The OpenAPI document is the contract: Schemathesis, driven from the served
//! `/api/v1/openapi.json` with an admin key, runs every check in every phase (examples,
//! coverage, fuzzing, stateful) against a real server on `127.0.0.1` (an OS-chosen port) and
//! must find nothing.
//!
//! The server is seeded first with what a fuzzer cannot make (a valid library, scenario or
//! PDDL is beyond random data): the CE-4 library, a job, one session run to `accepted` (with
//! iterations, artifacts, commands) and one waiting at stage 1, and a solved planning run.
//! The stateful phase reaches them through the document's links (list → read, create →
//! read, action → action with the session's revision).
//!
//! `HPOM_SCHEMATHESIS` is the path of the `schemathesis` program (`.ci/run` installs a
//! pinned version into `target/ci-venv`). Without it the test is skipped with a line on
//! stderr, unless `HPOM_REQUIRE_SCHEMATHESIS=1`: then it fails. `HPOM_SCHEMATHESIS_EXAMPLES`
//! (default 20) bounds the examples per operation, `HPOM_SCHEMATHESIS_SEED` (default 1) fixes
//! the data. Reports (JUnit) and Schemathesis' cache go to `target/tmp/schemathesis/`. The
//! only configuration beyond the command line is
//! `tests/schemathesis/schemathesis.toml`, which says why a few operations may also answer
//! 422 to schema-valid data, and `tests/schemathesis/hooks.py`, which sends `image/tiff`
//! bodies (a terrain upload) as raw bytes.

use crate::helpers::*;
use crate::sessions::{ce4_session, drive};
use reqwest::StatusCode;
use serde_json::json;
use server::config::{ApiKeys, Role};
use std::process::Command;
use std::time::{Duration, Instant};

const ADMIN: &str = "admin-key-schemathesis-0123456789";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_no_failure() {
    let required = std::env::var("HPOM_REQUIRE_SCHEMATHESIS").is_ok_and(|v| v == "1");
    let Some(program) = std::env::var_os("HPOM_SCHEMATHESIS") else {
        assert!(
            !required,
            "HPOM_REQUIRE_SCHEMATHESIS=1 but HPOM_SCHEMATHESIS (the schemathesis program) is not set"
        );
        eprintln!("skipped: set HPOM_SCHEMATHESIS to the schemathesis program to run it");
        return;
    };
    let examples = std::env::var("HPOM_SCHEMATHESIS_EXAMPLES").unwrap_or_else(|_| "20".into());
    let seed = std::env::var("HPOM_SCHEMATHESIS_SEED").unwrap_or_else(|_| "1".into());

    let server = spawn_with(|c| {
        c.keys = ApiKeys::none().with(ADMIN, Role::Admin);
        // As long as Schemathesis waits for the margins (schemathesis.toml): a loaded 2-core
        // machine runs 100,000 samples on the debug build in tens of seconds.
        c.request_timeout = std::time::Duration::from_secs(60);
    })
    .await;
    let app = server.with_key(Some(ADMIN));

    // What random data cannot make: an accepted session, one waiting at stage 1, a run.
    let accepted = ce4_session(&app).await;
    let s = drive(&app, &accepted, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let r = app
        .post(
            &format!("/api/v1/jobs/{}/sessions", s["job_id"].as_str().unwrap()),
            &json!({}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let run = app
        .submit(
            &rover_domain(),
            &rover_problem("p01"),
            json!({"timeout_seconds": 30, "first_only": true}),
        )
        .await;
    let done = app.wait_finished(&run, Duration::from_secs(60)).await;
    assert_eq!(done["status"], "solved", "{done}");

    let operations = app.get("/api/v1/openapi.json").await.body["paths"]
        .as_object()
        .unwrap()
        .values()
        .map(|p| p.as_object().unwrap().len())
        .sum::<usize>();
    let report = root().join("target/tmp/schemathesis");
    let report_dir = report.display().to_string();
    let config = root().join("tests/schemathesis/schemathesis.toml");
    let hooks = root().join("tests/schemathesis/hooks.py");
    let url = format!("{}/api/v1/openapi.json", server.base);
    let args: Vec<String> = vec![
        "--no-color".into(),
        "--config-file".into(),
        config.display().to_string(),
        "run".into(),
        url,
        "--header".into(),
        format!("Authorization: Bearer {ADMIN}"),
        "--checks".into(),
        "all".into(),
        // `--checks all` brings back what the config file turns off (ST301 on the one
        // DELETE, which cancels and keeps; see schemathesis.toml): the flag keeps it off.
        "--exclude-checks".into(),
        "use_after_free".into(),
        "--phases".into(),
        "examples,coverage,fuzzing,stateful".into(),
        "--max-examples".into(),
        examples,
        "--seed".into(),
        seed,
        // An event stream of a session still waiting never ends: read it this long.
        "--request-timeout".into(),
        "5".into(),
        "--report".into(),
        "junit".into(),
        "--report-dir".into(),
        report_dir,
    ];
    eprintln!("running {} {}", program.to_string_lossy(), args.join(" "));
    let start = Instant::now();
    // It keeps a cache (the failures it found, to try them first next time) in its working
    // directory: under target/, beside the reports, never in the source tree.
    std::fs::create_dir_all(&report).unwrap();
    let out = tokio::task::spawn_blocking(move || {
        Command::new(program)
            .args(&args)
            .env("SCHEMATHESIS_HOOKS", hooks)
            .current_dir(&report)
            .output()
    })
    .await
    .unwrap()
    .expect("the schemathesis program starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("schemathesis took {:.0?}", start.elapsed());
    // The summary (operations, phases, links covered, test cases) for the CI log.
    if let Some(at) = stdout.find("API Links:") {
        eprintln!("{}", stdout[at..].lines().next().unwrap_or(""));
    }
    if let Some(at) = stdout.find("== SUMMARY ==") {
        eprintln!("{}", &stdout[at..]);
    }
    assert!(
        out.status.success(),
        "schemathesis found failures ({}):\n{stdout}\n{stderr}",
        out.status
    );
    // It ran every operation (a document it could not read would test none).
    assert!(
        stdout.contains(&format!("Selected: {operations}/{operations}"))
            && stdout.contains(&format!("Tested: {operations}")),
        "not every one of the {operations} operations was tested:\n{stdout}"
    );
    for phase in ["Coverage", "Fuzzing", "Stateful"] {
        assert!(
            stdout.contains(&format!("✅ {phase}")),
            "the {phase} phase did not pass:\n{stdout}"
        );
    }
    server.stop().await;
}
