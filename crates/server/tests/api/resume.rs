//! Resumability: planning runs survive a graceful restart and a `kill -9`.

use crate::helpers::*;
use clap::Parser;
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

#[tokio::test]
async fn graceful_shutdown_puts_solves_back_and_a_restart_takes_them_up() {
    let (_dir, db) = fresh_db().await;
    let app = spawn_on(&db, |_| {}).await;
    let (domain, problem) = holes();
    let id = app
        .submit(&domain, &problem, json!({"timeout_seconds": 120}))
        .await;
    app.wait_run(&id, Duration::from_secs(30), |r| r["status"] == "running")
        .await;
    app.stop().await;
    // Stopped gracefully: the run is back in the queue, not lost and not failed.
    let store = store::Store::connect(&db).await.unwrap();
    let run = store.get_run(id.parse().unwrap()).await.unwrap();
    assert_eq!(run.status, store::RunStatus::Queued);
    store.close().await;
    let app = spawn_on(&db, |_| {}).await;
    let run = app
        .wait_run(&id, Duration::from_secs(30), |r| {
            r["status"] == "running" && r["attempts"] == 2
        })
        .await;
    assert_eq!(run["attempts"], 2);
    assert_eq!(
        app.delete(&format!("/api/v1/plan/{id}")).await.status,
        StatusCode::ACCEPTED
    );
    let run = app.wait_finished(&id, Duration::from_secs(20)).await;
    assert_eq!(run["status"], "cancelled");
    app.stop().await;
}

/// What the child process parses: the arguments of `hpom serve`.
#[derive(Parser)]
struct ChildArgs {
    #[command(flatten)]
    serve: server::ServeArgs,
}

/// Not a test by itself: the server process that the kill test starts (this test binary,
/// run again with `--ignored --exact`), unless `HPOM_BIN` names a built `hpom` to use.
#[test]
#[ignore = "the child process of kill_9_while_solving_then_a_restart_finishes_the_run"]
fn serve_child() {
    let Ok(args) = std::env::var("HPOM_TEST_SERVE_ARGS") else {
        return;
    };
    let args: Vec<String> = serde_json::from_str(&args).unwrap();
    let parsed = ChildArgs::parse_from(std::iter::once("serve".to_string()).chain(args));
    server::run_blocking(&parsed.serve).unwrap();
}

/// Starts `hpom serve` as a process on `db`; returns it and its base URL.
fn start_server(db: &store::Location, log: &Path) -> (Child, String) {
    start_server_with(db, log, 1)
}

/// Starts `hpom serve` as a process on `db` with `solvers` solvers; returns it and its base
/// URL.
pub fn start_server_with(db: &store::Location, log: &Path, solvers: usize) -> (Child, String) {
    let args = vec![
        "--db".to_string(),
        db.to_arg(),
        // On a shared database a restarted server waits for its predecessor's leases.
        "--lease-seconds".to_string(),
        "2".to_string(),
        "--poll-ms".to_string(),
        "100".to_string(),
        "--listen".to_string(),
        "127.0.0.1:0".to_string(),
        "--solvers".to_string(),
        solvers.to_string(),
    ];
    let log_path = log.to_path_buf();
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .unwrap();
    let mut cmd = match std::env::var_os("HPOM_BIN") {
        Some(bin) => {
            let mut c = Command::new(bin);
            c.arg("serve").args(&args);
            c
        }
        None => {
            let mut c = Command::new(std::env::current_exe().unwrap());
            c.args(["--ignored", "--exact", "resume::serve_child", "--nocapture"])
                .env(
                    "HPOM_TEST_SERVE_ARGS",
                    serde_json::to_string(&args).unwrap(),
                );
            c
        }
    };
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(log)
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            // Anywhere in the line: with one test thread (a one-core machine) the child's
            // harness prints `test resume::serve_child ... ` on the same line first.
            if let Some((_, addr)) = line.split_once("listening on ") {
                let _ = tx.send(addr.trim().to_string());
            }
        }
    });
    let Ok(base) = rx.recv_timeout(Duration::from_secs(30)) else {
        let _ = child.kill();
        panic!(
            "the server did not say where it listens within 30 s; its log:\n{}",
            std::fs::read_to_string(&log_path).unwrap_or_default()
        );
    };
    (child, base)
}

/// Sends SIGTERM to a server process and expects a clean exit (0).
fn stop_with_sigterm(mut child: Child, logs: &str) {
    let status = Command::new("sh")
        .args(["-c", &format!("kill -TERM {}", child.id())])
        .status()
        .unwrap();
    assert!(status.success());
    let exit = child.wait().unwrap();
    assert!(exit.success(), "{exit:?}\n{logs}");
}

/// The long problem: satellite p25 with time windows from the IPC 2004 benchmarks when they
/// are beside the repository, else the pigeon-hole problem (which never finishes by itself).
fn long_problem() -> (String, String, &'static str) {
    let dir = std::env::var_os("HPOM_BENCHMARKS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/benchmarks"))
        .join("ipc-2004/satellite-time-time-windows-strips");
    match (
        std::fs::read_to_string(dir.join("domain.pddl")),
        std::fs::read_to_string(dir.join("p25.pddl")),
    ) {
        (Ok(d), Ok(p)) => (d, p, "satellite-time-time-windows p25"),
        _ => {
            let (d, p) = holes();
            (d, p, "pigeon holes (benchmarks absent)")
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_while_solving_then_a_restart_finishes_the_run() {
    let (dir, db) = fresh_db().await;
    let log = dir.path().join("server.log");
    let (domain, problem, which) = long_problem();
    eprintln!("kill -9 test on {which}");

    let (mut first, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let id = app
        .submit(&domain, &problem, json!({"timeout_seconds": 3}))
        .await;
    app.wait_run(&id, Duration::from_secs(60), |r| r["status"] == "running")
        .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    // kill -9 while it solves.
    first.kill().unwrap();
    first.wait().unwrap();
    {
        let store = store::Store::connect(&db).await.unwrap();
        let run = store.get_run(id.parse().unwrap()).await.unwrap();
        assert_eq!(run.status, store::RunStatus::Running, "killed mid-solve");
        store.close().await;
    }

    // A restart on the same file takes the run up again and finishes it.
    let (second, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let start = Instant::now();
    let run = app.wait_finished(&id, Duration::from_secs(90)).await;
    let logs = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        matches!(run["status"].as_str(), Some("solved" | "no_plan")),
        "{run}\n{logs}"
    );
    assert_eq!(run["attempts"], 2, "{run}");
    eprintln!(
        "resumed run finished as {} in {:.1} s",
        run["status"],
        start.elapsed().as_secs_f64()
    );
    // Its events tell the story, numbered without gaps across both processes.
    let r = app
        .client
        .get(format!("{base}/api/v1/plan/{id}/events"))
        .send()
        .await
        .unwrap();
    let events = read_events(r, Duration::from_secs(10), |_| false).await;
    let ids: Vec<i64> = events.iter().map(|e| e.0).collect();
    assert_eq!(ids, (1..=events.len() as i64).collect::<Vec<_>>());
    let statuses: Vec<&Value> = events
        .iter()
        .filter(|e| e.1 == "status")
        .map(|e| &e.2["status"])
        .collect();
    assert_eq!(
        statuses[..4],
        [
            &json!("queued"),
            &json!("running"),
            &json!("queued"),
            &json!("running")
        ]
    );
    assert!(
        events
            .iter()
            .any(|e| e.2["reason"] == "the server stopped while solving")
    );

    // SIGTERM stops it cleanly.
    stop_with_sigterm(second, &logs);
}

/// A session committed in an automatic stage survives `kill -9`: with the one solver busy on
/// a direct-planning run, the CE-4 session's `proceed` is committed (stage 2, `running`) and
/// its stage waits for the solver; the process is killed; a restart on the same file takes
/// the run and the session up again, and the session runs to `accepted`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_with_a_session_in_an_automatic_stage_then_a_restart_finishes_it() {
    let (dir, db) = fresh_db().await;
    let log = dir.path().join("server.log");
    let (mut first, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let (domain, problem) = holes();
    let run = app
        .submit(&domain, &problem, json!({"timeout_seconds": 3}))
        .await;
    app.wait_run(&run, Duration::from_secs(60), |r| r["status"] == "running")
        .await;
    let id = crate::sessions::ce4_session(&app).await;
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/actions"),
            &json!({"revision": 0, "event": {"type": "proceed"}}),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["status"], "running");
    first.kill().unwrap();
    first.wait().unwrap();
    {
        let store = store::Store::connect(&db).await.unwrap();
        let s = store.get_session(id.parse().unwrap()).await.unwrap();
        assert_eq!(
            (s.stage.name(), s.status.as_str(), s.revision),
            ("coarse_behaviors", "running", 1),
            "killed with the stage pending"
        );
        store.close().await;
    }
    let (second, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let s = crate::sessions::drive(&app, &id, Duration::from_secs(120)).await;
    let logs = std::fs::read_to_string(&log).unwrap_or_default();
    assert_eq!(s["stage"], "accepted", "{s}\n{logs}");
    // Its events are numbered without gaps across both processes.
    let r = app
        .client
        .get(format!("{base}/api/v1/sessions/{id}/events"))
        .send()
        .await
        .unwrap();
    let events = read_events(r, Duration::from_secs(10), |e| {
        e.1 == "stage" && e.2["stage"] == "accepted"
    })
    .await;
    let ids: Vec<i64> = events.iter().map(|e| e.0).collect();
    assert_eq!(ids, (1..=events.len() as i64).collect::<Vec<_>>());
    stop_with_sigterm(second, "");
}

/// `kill -9` while a session's stage 6 is solving: a generated 200-behavior traverse keeps the
/// planner busy for a while; the process is killed once the stored session says `solving`,
/// `running`; a restart on the same file solves the stage again from its last committed
/// state and the session runs to `accepted`, with its revision counting on from the stored one.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_while_a_session_solves_then_a_restart_finishes_it() {
    let (dir, db) = fresh_db().await;
    let log = dir.path().join("server.log");
    let (mut first, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let id = crate::sessions::session_for(
        &app,
        hpom::scenario::traverse(200),
        json!({"timeout_seconds": 120, "first_only": false}),
    )
    .await;
    let start = Instant::now();
    let killed_at = loop {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "never saw the session solving"
        );
        let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
        match (s["stage"].as_str().unwrap(), s["status"].as_str().unwrap()) {
            ("solving", "running") => {
                first.kill().unwrap();
                first.wait().unwrap();
                break s;
            }
            (_, "waiting_operator") => {
                let r = app
                    .post(
                        &format!("/api/v1/sessions/{id}/actions"),
                        &json!({"revision": s["revision"], "event": {"type": "advance"}}),
                    )
                    .await;
                assert_eq!(r.status, StatusCode::OK, "{}", r.text);
            }
            (_, "running") => tokio::time::sleep(Duration::from_millis(10)).await,
            other => panic!("the session ended before solving: {other:?} {s}"),
        }
    };
    {
        let store = store::Store::connect(&db).await.unwrap();
        let s = store.get_session(id.parse().unwrap()).await.unwrap();
        assert_eq!(
            (s.stage.name(), s.status.as_str()),
            ("solving", "running"),
            "killed mid-solve"
        );
        assert!(s.revision >= killed_at["revision"].as_i64().unwrap());
        store.close().await;
    }
    let (second, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let s = crate::sessions::drive(&app, &id, Duration::from_secs(300)).await;
    let logs = std::fs::read_to_string(&log).unwrap_or_default();
    assert_eq!(s["stage"], "accepted", "{s}\n{logs}");
    assert!(s["revision"].as_i64().unwrap() > killed_at["revision"].as_i64().unwrap());
    let its = app.get(&format!("/api/v1/sessions/{id}/iterations")).await;
    assert!(
        !its.body["items"].as_array().unwrap().is_empty(),
        "{}",
        its.text
    );
    stop_with_sigterm(second, "");
}

/// `kill -9` between a telemetry report and the end of the planning round it started: with
/// the one solver busy on a direct-planning run, the report of an accepted CE-4 session is
/// committed (stage 4 of the new round, `running`) and the round waits for the solver; the
/// process is killed; a restart on the same file runs the round to its end.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_after_telemetry_then_a_restart_finishes_the_replanning() {
    let (dir, db) = fresh_db().await;
    let log = dir.path().join("server.log");
    let (mut first, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let id = crate::sessions::ce4_session(&app).await;
    let s = crate::sessions::drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let iterations = s["iteration"].as_i64().unwrap();
    let t = app
        .get(&format!(
            "/api/v1/sessions/{id}/iterations/{iterations}/timeline"
        ))
        .await
        .body;
    let b04 = t["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["id"] == "b04")
        .cloned()
        .unwrap();
    // Keep the one solver busy, so the round cannot run before the kill.
    let (domain, problem) = holes();
    let run = app
        .submit(&domain, &problem, json!({"timeout_seconds": 3}))
        .await;
    app.wait_run(&run, Duration::from_secs(60), |r| r["status"] == "running")
        .await;
    let r = app
        .post(
            &format!("/api/v1/sessions/{id}/telemetry"),
            &json!({"revision": s["revision"], "at": b04["end"],
                    "completed": ["b01", "b02", "b03", "b04"], "energy": 50, "position": "S2"}),
        )
        .await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{}", r.text);
    assert_eq!(r.body["reconciliation"]["replanned"], true);
    first.kill().unwrap();
    first.wait().unwrap();
    {
        let store = store::Store::connect(&db).await.unwrap();
        let s = store.get_session(id.parse().unwrap()).await.unwrap();
        assert_eq!(
            (s.stage.name(), s.status.as_str()),
            ("instruction_expansion", "running"),
            "killed with the round pending"
        );
        store.close().await;
    }
    let (second, base) = start_server(&db, &log);
    let app = TestApp::remote(&base);
    let start = Instant::now();
    let s = loop {
        assert!(
            start.elapsed() < Duration::from_secs(240),
            "the round never ended"
        );
        let s = app.get(&format!("/api/v1/sessions/{id}")).await.body;
        if s["status"] != "running" {
            break s;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let logs = std::fs::read_to_string(&log).unwrap_or_default();
    // The round ran from the report: a new iteration exists, and (as without the kill) it
    // ends accepted with charges sized to what the rest needs, or waiting for revision.
    assert!(
        matches!(s["stage"].as_str(), Some("awaiting_revision" | "accepted")),
        "{s}\n{logs}"
    );
    assert!(s["iteration"].as_i64().unwrap() > iterations, "{s}");
    // The round's first iteration plans from the report (later ones feed its charges back).
    let n = iterations + 1;
    let coarse = app
        .get(&format!("/api/v1/sessions/{id}/iterations/{n}/coarse_plan"))
        .await
        .body;
    let first_rest = coarse["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["executed"] != true)
        .cloned()
        .unwrap();
    assert_eq!(first_rest["id"], "b05");
    // 50 % reported, and a little Sun while the rover holds for the new commands' uplink.
    let e = first_rest["energy_start"].as_f64().unwrap();
    assert!((50.0..51.0).contains(&e), "{first_rest}");
    let rec = app
        .get(&format!("/api/v1/sessions/{id}/reconciliation"))
        .await;
    assert_eq!(rec.body["replanned"], true);
    stop_with_sigterm(second, "");
}

/// A SQLite file has one server: a second start on it is refused, naming the file, before
/// it touches the database (it would free the first server's leases); once the first has
/// stopped, the file is free again. (PostgreSQL is shared: several servers on one database
/// is `two_servers_share_the_work_and_one_survives_the_other`.)
#[tokio::test]
async fn a_second_server_on_a_sqlite_file_is_refused() {
    if crate::POSTGRES {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("one.db");
    let app = spawn_on(&file, |_| {}).await;
    let id = crate::sessions::ce4_session(&app).await;
    match server::Server::start(test_config(file.clone())).await {
        Err(e @ server::serve::ServeError::Locked { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("one.db") && text.contains("another hpom serve"),
                "{text}"
            );
        }
        Err(e) => panic!("unexpected error: {e}"),
        Ok(_) => panic!("a second server started on the same SQLite file"),
    }
    // The first one still serves.
    let r = app.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    app.stop().await;
    let again = spawn_on(&file, |_| {}).await;
    let r = again.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    again.stop().await;
}
