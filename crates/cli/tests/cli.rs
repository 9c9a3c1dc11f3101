//! The `hpom` binary as a user runs it: real files, real processes, exit codes and messages
//! as SPEC §6 fixes them.

#![allow(clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn hpom(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hpom"))
        .args(args)
        .current_dir(workspace())
        .output()
        .expect("run hpom")
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn scratch(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hpom-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, content).expect("write scratch file");
    path
}

const DOMAIN: &str = "tests/pddl/rover-comm/domain.pddl";
const PROBLEM: &str = "tests/pddl/rover-comm/p01.pddl";

#[test]
fn check_accepts_a_well_formed_domain_and_problem() {
    let out = hpom(&["pddl", "check", DOMAIN, PROBLEM]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("ok (problem rover-comm-p01)"));
}

#[test]
fn check_reports_every_fault_with_its_location_and_exits_2() {
    let bad = scratch(
        "bad-problem.pddl",
        "(define (problem p) (:domain rover-comm)\n  (:objects r - rover)\n  (:init (at r nowhere) (= (energy r) 1e999))\n  (:goal (done_downlink r)))\n",
    );
    let out = hpom(&["pddl", "check", DOMAIN, bad.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("bad-problem.pddl:3:39: number '1e999' is out of range"),
        "{err}"
    );

    let bad = scratch(
        "bad-types.pddl",
        "(define (problem p) (:domain rover-comm)\n  (:objects r - rover)\n  (:init (at r nowhere) (at 5 (done_perceive r r)))\n  (:goal (done_downlink r)))\n",
    );
    let out = hpom(&["pddl", "check", DOMAIN, bad.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("bad-types.pddl:3:16: undeclared constant or object 'nowhere'"),
        "{err}"
    );
    assert!(
        err.contains("bad-types.pddl:3:31: predicate 'done_perceive' takes 1 argument(s)"),
        "{err}"
    );
}

#[test]
fn check_rejects_missing_and_non_utf8_files() {
    let out = hpom(&["pddl", "check", "no/such/domain.pddl"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no/such/domain.pddl: cannot read"));
    let path = std::env::temp_dir().join(format!("hpom-cli-bin-{}.pddl", std::process::id()));
    std::fs::write(&path, b"(define\n  (domain \xff))").expect("write");
    let out = hpom(&["pddl", "check", path.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains(":2:11: expected UTF-8 text"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn fmt_prints_a_canonical_form_that_checks_the_same() {
    let out = hpom(&["pddl", "fmt", DOMAIN]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let printed = text(&out.stdout);
    assert!(
        printed.starts_with("(define (domain rover-comm)\n  (:requirements"),
        "{printed}"
    );
    let again = scratch("fmt-domain.pddl", &printed);
    let out = hpom(&[
        "pddl",
        "check",
        again.to_str().expect("utf-8 path"),
        PROBLEM,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let out = hpom(&["pddl", "fmt", again.to_str().expect("utf-8 path")]);
    assert_eq!(text(&out.stdout), printed, "fmt is idempotent");
}

#[test]
fn help_names_every_subcommand() {
    let out = hpom(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = text(&out.stdout);
    for cmd in ["pddl", "validate", "margins"] {
        assert!(help.contains(cmd), "{help}");
    }
    let out = hpom(&["pddl", "check", "--help"]);
    assert!(text(&out.stdout).contains("file:line:column"));
}

#[test]
fn validate_accepts_a_valid_plan_and_prints_its_value() {
    let out = hpom(&[
        "validate",
        DOMAIN,
        PROBLEM,
        "tests/pddl/rover-comm/p01.plan",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(text(&out.stdout), "Plan valid\nValue: 86.001\n");
}

#[test]
fn validate_names_the_failing_happening_and_exits_1() {
    let out = hpom(&[
        "validate",
        DOMAIN,
        PROBLEM,
        "tests/pddl/rover-comm/p01-before-window.plan",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let msg = text(&out.stdout);
    assert!(msg.starts_with("Plan invalid\n"), "{msg}");
    assert!(msg.contains("50.002"), "{msg}");
    assert!(msg.contains("(downlink yutu2)"), "{msg}");
    assert!(msg.contains("(communication_accessible)"), "{msg}");
}

#[test]
fn validate_rejects_a_malformed_plan_with_its_location_and_exits_2() {
    let plan = scratch(
        "bad.plan",
        "0.000: (perceive yutu2 s1) [30]\n1.0 (move yutu2 s1 s2) [20]\n",
    );
    let out = hpom(&[
        "validate",
        DOMAIN,
        PROBLEM,
        plan.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("bad.plan:2:5: expected ':' after the start time"),
        "{err}"
    );
    let out = hpom(&[
        "validate",
        DOMAIN,
        "no-such-problem.pddl",
        "tests/pddl/rover-comm/p01.plan",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn run_plans_the_chang_e_4_day_with_the_shape_of_table_1() {
    let out = hpom(&[
        "run",
        "tests/scenarios/ce4-yutu2/scenario.json",
        "--format",
        "json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(v["consistent"], serde_json::Value::Bool(true), "{v}");
    let behaviors = v["behaviors"].as_array().expect("behaviors");
    let kinds: Vec<&str> = behaviors
        .iter()
        .filter_map(|b| b["behavior"].as_str())
        .filter(|k| *k != "charge")
        .collect();
    assert_eq!(
        kinds,
        [
            "enter_ttc",
            "perceive",
            "blind_move",
            "perceive",
            "blind_move",
            "perceive",
            "blind_move",
            "perceive",
            "exit_ttc",
            "enter_ttc",
            "explore"
        ],
        "{v}"
    );
    let iso = |s: &str| s.len() == 24 && s.ends_with('Z') && s.as_bytes()[19] == b'.';
    let mut last_end = String::new();
    for b in behaviors {
        let (start, end) = (
            b["start"].as_str().unwrap_or(""),
            b["end"].as_str().unwrap_or(""),
        );
        assert!(iso(start) && iso(end), "{b}");
        assert!(start >= last_end.as_str(), "behaviors overlap: {b}");
        assert!(
            b["energy_start"].as_f64().unwrap_or(0.0) >= 80.0 || b["behavior"] != "blind_move",
            "{b}"
        );
        last_end = end.to_string();
    }
    let table = hpom(&["run", "tests/scenarios/ce4-yutu2/scenario.json"]);
    assert_eq!(table.status.code(), Some(0));
    let t = text(&table.stdout);
    assert!(
        t.starts_with("| # | action | start | end | energy | note |"),
        "{t}"
    );
    assert!(t.contains("consistent: yes"), "{t}");
}

#[test]
fn plan_prints_a_plan_that_validates_and_its_value_on_stderr() {
    for extra in [
        &["--first"][..],
        &["--timeout", "2"][..],
        &["--timeout", "2", "--threads", "2"][..],
        &["--timeout", "2", "--threads", "1"][..],
    ] {
        let mut args = vec!["plan", DOMAIN, "tests/pddl/rover-comm/p02-next-window.pddl"];
        args.extend_from_slice(extra);
        let out = hpom(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let plan = scratch("p02.plan", &text(&out.stdout));
        let plan = plan.to_str().expect("utf-8 path");
        let v = hpom(&[
            "validate",
            DOMAIN,
            "tests/pddl/rover-comm/p02-next-window.pddl",
            plan,
        ]);
        assert_eq!(v.status.code(), Some(0), "{}", text(&v.stdout));
        let value = text(&v.stdout)
            .lines()
            .find_map(|l| l.strip_prefix("Value: ").map(str::to_string))
            .expect("a value");
        // Each improvement and the best value go to stderr, the plan alone to stdout.
        let err = text(&out.stderr);
        assert!(err.contains("; plan with value"), "{err}");
        let best = err
            .lines()
            .find_map(|l| l.strip_prefix("; best value "))
            .and_then(|l| l.split(',').next())
            .expect("the best value on stderr");
        let (a, b): (f64, f64) = (
            best.parse().expect("number"),
            value.parse().expect("number"),
        );
        assert!((a - b).abs() < 1e-3, "{a} vs {b}");
    }
}

#[test]
fn plan_exits_1_naming_the_goal_that_cannot_be_reached() {
    let out = hpom(&["plan", DOMAIN, "tests/pddl/rover-comm/p03-unreachable.pddl"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty());
    let err = text(&out.stderr);
    assert!(err.contains("unsolvable: goal (at yutu2 s3)"), "{err}");
}

#[test]
fn plan_stops_cleanly_at_the_time_and_memory_limits_with_exit_3() {
    let (d, p) = ("tests/pddl/holes/domain.pddl", "tests/pddl/holes/p10.pddl");
    let out = hpom(&["plan", d, p, "--timeout", "0.5"]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty());
    assert!(
        text(&out.stderr).contains("no plan found within the time limit"),
        "{}",
        text(&out.stderr)
    );
    // The heap of the whole process is what counts: 24 MiB are reached within seconds on
    // this problem (the states of the search), long before the 60 s time limit.
    let out = hpom(&["plan", d, p, "--timeout", "60", "--memory", "24"]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(
        err.contains("no plan found within the memory limit"),
        "{err}"
    );
    assert!(err.contains("limit 24 MiB"), "{err}");
    let out = hpom(&["plan", d, p, "--timeout", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    let out = hpom(&["plan", d, p, "--threads", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("--threads"),
        "{}",
        text(&out.stderr)
    );
    // Two threads stop at the limit as one does.
    let out = hpom(&["plan", d, p, "--timeout", "0.5", "--threads", "2"]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
}

#[test]
fn bench_runs_each_problem_as_a_command_and_validates_its_plan() {
    let out = hpom(&["bench", "tests/pddl/rover-comm", "--timeout", "2"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    let row = |name: &str| {
        t.lines()
            .find(|l| l.starts_with(&format!("rover-comm/{name}")))
            .unwrap_or_else(|| panic!("no row for {name}: {t}"))
            .split_whitespace()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let p01 = row("p01.pddl");
    assert_eq!(
        (p01[1].as_str(), p01[3].as_str(), p01[8].as_str()),
        ("solved", "86.001", "yes")
    );
    // The makespan bound and the gap: the bound is below the plan's makespan.
    let bound: f64 = p01[4]
        .parse()
        .unwrap_or_else(|_| panic!("bound column: {t}"));
    assert!(bound > 0.0 && bound <= 86.001, "{t}");
    assert!(p01[5].parse::<f64>().is_ok(), "{t}");
    assert_eq!(row("p03-unreachable.pddl")[1], "unsolvable");
    assert!(t.contains("overall solved 2/4 valid 2/2"), "{t}");
    let out = hpom(&["bench", "no/such/folder"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bench_with_a_list_of_thread_counts_runs_each_and_compares_them() {
    let out = hpom(&[
        "bench",
        "tests/pddl/rover-comm",
        "--timeout",
        "2",
        "--threads",
        "1,2",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    for label in ["rover-comm/p01.pddl [1t]", "rover-comm/p01.pddl [2t]"] {
        let row = t
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("no row {label}: {t}"));
        assert!(row.contains("86.001") && row.ends_with("yes"), "{row}");
    }
    assert!(t.contains("overall solved 4/8 valid 4/4"), "{t}");
    // Both counts find the same plans here: no loss to report.
    assert!(t.contains("more threads worse on 0 of 4"), "{t}");
}

#[test]
fn run_refuses_a_library_with_an_800_kb_expression_naming_the_limit_and_exits_2() {
    let ws = workspace();
    let read = |f: &str| {
        std::fs::read_to_string(ws.join("tests/scenarios/ce4-yutu2").join(f)).expect("CE-4 file")
    };
    let mut lib: serde_json::Value = serde_json::from_str(&read("library.json")).expect("JSON");
    let mut chain = String::from("1");
    for _ in 1..200_000 {
        chain.push_str(" + 1");
    }
    lib["instructions"][0]["duration"] = serde_json::Value::String(chain);
    let mut sc: serde_json::Value = serde_json::from_str(&read("scenario.json")).expect("JSON");
    sc["library"] = "hostile-library.json".into();
    scratch("hostile-library.json", &lib.to_string());
    let scenario = scratch("hostile-scenario.json", &sc.to_string());
    let out = hpom(&["run", scenario.to_str().expect("UTF-8 path")]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("hostile-library.json"), "{err}");
    assert!(err.contains("/instructions/0/duration"), "{err}");
    assert!(
        err.contains("over the limit max_expression_bytes = 16384"),
        "{err}"
    );
    assert!(err.len() < 2000, "the message quotes only the start: {err}");
}

#[test]
fn margins_of_the_chang_e_4_day_are_deterministic_and_1_at_spread_0() {
    let sc = "tests/scenarios/ce4-yutu2/scenario.json";
    let args = [
        "margins",
        sc,
        "--samples",
        "2000",
        "--seed",
        "3",
        "--format",
        "json",
    ];
    let a = hpom(&args);
    assert_eq!(a.status.code(), Some(0), "{}", text(&a.stderr));
    let b = hpom(&args);
    assert_eq!(a.stdout, b.stdout);
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).expect("JSON on stdout");
    assert_eq!(v["samples"], 2000);
    assert_eq!(v["seed"], 3);
    assert!(
        v["p_success"]
            .as_f64()
            .is_some_and(|p| (0.0..=1.0).contains(&p))
    );
    for b in v["behaviors"].as_array().expect("behaviors") {
        for k in ["id", "p_window_miss", "p_energy_floor", "slack_s"] {
            assert!(b.get(k).is_some(), "{b}");
        }
    }
    let z = hpom(&["margins", sc, "--spread", "0", "--samples", "100"]);
    assert_eq!(z.status.code(), Some(0));
    assert!(
        text(&z.stdout).contains("p_success: 1.0000"),
        "{}",
        text(&z.stdout)
    );
    let bad = hpom(&["margins", sc, "--spread", "-1"]);
    assert_eq!(bad.status.code(), Some(2));
    let not_accepted = hpom(&["margins", "tests/scenarios/ce4-yutu2/extra-waypoint.json"]);
    assert_eq!(not_accepted.status.code(), Some(1));
    assert!(text(&not_accepted.stderr).contains("not accepted"));
}

#[test]
fn run_with_telemetry_prints_the_reconciliation_and_the_plan_from_it() {
    let plain = hpom(&[
        "run",
        "tests/scenarios/ce4-yutu2/scenario.json",
        "--format",
        "json",
    ]);
    assert_eq!(plain.status.code(), Some(0), "{}", text(&plain.stderr));
    let plain: serde_json::Value = serde_json::from_slice(&plain.stdout).expect("JSON");
    let hash = plain["commands_sha256"].as_str().expect("commands_sha256");
    assert_eq!(hash.len(), 64);

    // Within tolerance: the plan and its hash stand.
    let out = hpom(&[
        "run",
        "tests/scenarios/ce4-yutu2/scenario.json",
        "--telemetry",
        "tests/telemetry/ce4-b04-nominal.json",
        "--format",
        "json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["reconciliation"]["replanned"], false, "{v}");
    assert_eq!(v["commands_sha256"], hash);

    // 50 % at the end of b04: beyond tolerance, planned again from the report; the library
    // sizes its charges, so the new round charges to what the rest needs and is accepted.
    let out = hpom(&[
        "run",
        "tests/scenarios/ce4-yutu2/scenario.json",
        "--telemetry",
        "tests/telemetry/ce4-b04-low.json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    assert!(
        t.contains("1 beyond tolerance; planned again from the report"),
        "{t}"
    );
    assert!(
        t.contains("state energy: the charge at 2019-12-24T05:36:32.397Z is 50.0 %"),
        "{t}"
    );
    assert!(
        t.contains("charge (inserted)") && t.contains("to 85 %"),
        "{t}"
    );

    // A report for an unknown behavior is bad input, naming the field.
    let bad = scratch(
        "telemetry-unknown.json",
        r#"{"at": "2019-12-24T05:36:32.397Z", "completed": ["b01", "b99"], "energy": 50, "position": "S2"}"#,
    );
    let out = hpom(&[
        "run",
        "tests/scenarios/ce4-yutu2/scenario.json",
        "--telemetry",
        bad.to_str().expect("UTF-8 path"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("/completed/1"),
        "{}",
        text(&out.stderr)
    );
}

/// A reader that goes away (`hpom ... | head -1`) ends the output quietly with exit 141, as a
/// shell reports SIGPIPE, rather than a panic message.
#[test]
fn a_closed_stdout_ends_quietly() {
    let domain = workspace().join("tests/pddl/rover-comm/domain.pddl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hpom"))
        .args(["pddl", "fmt"])
        .arg(&domain)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(141), "{}", text(&out.stderr));
    assert!(
        !text(&out.stderr).contains("panicked"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn run_writes_the_uplink_packages_as_seqjson() {
    let dir = std::env::temp_dir().join(format!("hpom-seqjson-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = hpom(&[
        "run",
        "tests/scenarios/ce4-yutu2/scenario.json",
        "--format",
        "json",
        "--seqjson",
        dir.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let packages = v["uplink"].as_array().expect("uplink");
    assert!(!packages.is_empty());
    for p in packages {
        let k = p["package"].as_u64().expect("package");
        let file = dir.join(format!("package-{k}.seq.json"));
        let seq: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&file).expect("package file"))
                .expect("SeqJSON");
        assert_eq!(seq["metadata"]["sha256"], p["sha256"]);
        assert_eq!(
            seq["steps"].as_array().map(Vec::len),
            p["commands"].as_array().map(Vec::len)
        );
    }
    let day: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("day.seq.json")).expect("day"))
            .expect("SeqJSON");
    assert_eq!(day["metadata"]["commands_sha256"], v["commands_sha256"]);
    let _ = std::fs::remove_dir_all(&dir);
}
