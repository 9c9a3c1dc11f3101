//! `hpom plan --planner NAME` and `--portfolio A,B`: outside planners as processes, every
//! plan validated before it is printed, each member's outcome on stderr.
//!
//! Fake planners (`tests/planners/*.sh`, `tests/planners/fake.toml`) print broken and
//! invalid plans, hang and crash; the real ones are LPG-td (`up-lpg`) and Kairos
//! (`kairos-planner`) from PyPI in the virtual environment `$HPOM_PLANNERS_VENV`, which
//! `.ci/run` creates. Without it the real-planner test says it skipped, unless
//! `HPOM_REQUIRE_PLANNERS=1`, where it fails.

#![allow(clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn hpom_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hpom"));
    c.args(args)
        .current_dir(workspace())
        .env("HPOM_FAKE_PLANNERS", workspace().join("tests/planners"))
        .env_remove("HPOM_PLANNERS");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run hpom")
}

fn hpom(args: &[&str]) -> Output {
    hpom_env(args, &[])
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

const DOMAIN: &str = "tests/pddl/rover-comm/domain.pddl";
const FIXED: &str = "tests/pddl/rover-comm/domain-fixed.pddl";
const PROBLEM: &str = "tests/pddl/rover-comm/p01.pddl";
const FAKE: &str = "tests/planners/fake.toml";

fn plan_with(extra: &[&str]) -> Output {
    let mut args = vec![
        "plan",
        DOMAIN,
        PROBLEM,
        "--planners",
        FAKE,
        "--timeout",
        "5",
        "--first",
    ];
    args.extend_from_slice(extra);
    hpom(&args)
}

/// Validates `plan` (a plan text) with `hpom validate` and returns its value.
fn validated_value(domain: &str, plan: &str) -> f64 {
    let path = std::env::temp_dir().join(format!(
        "hpom-portfolio-{}-{}.plan",
        std::process::id(),
        plan.len()
    ));
    std::fs::write(&path, plan).expect("write plan");
    let out = hpom(&["validate", domain, PROBLEM, path.to_str().expect("utf-8")]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "not valid:\n{plan}\n{stdout}");
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("Value: "))
        .and_then(|v| v.trim().parse().ok())
        .expect("a value")
}

#[test]
fn broken_and_invalid_plans_are_their_planners_fault_and_never_win() {
    let out = plan_with(&["--portfolio", "broken,invalid,good"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("; planner broken: malformed plan (its fault): plan:1:7: "),
        "{err}"
    );
    assert!(
        err.contains("; planner invalid: invalid plan (its fault): at 50.002: (downlink yutu2)"),
        "{err}"
    );
    assert!(err.contains("; planner good: valid, value 86.001"), "{err}");
    assert!(err.contains("; best: good ("), "{err}");
    let plan = text(&out.stdout);
    assert!(!plan.contains("50.002"), "{plan}");
    assert_eq!(validated_value(DOMAIN, &plan), 86.001);

    // Alone, each is refused: nothing on stdout, exit 3.
    for (name, says) in [
        ("broken", "malformed plan (its fault)"),
        ("invalid", "invalid plan (its fault)"),
        (
            "crash",
            "crashed with exit code 7: fake planner: out of spoons",
        ),
        (
            "silent",
            "malformed plan (its fault): exit code 0 says solved, but it left no plan",
        ),
    ] {
        let out = plan_with(&["--planner", name]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(3), "{name}: {err}");
        assert!(out.stdout.is_empty(), "{name}: {}", text(&out.stdout));
        assert!(err.contains(&format!("; planner {name}: {says}")), "{err}");
    }
}

#[test]
fn ours_wins_over_an_invalid_outside_plan() {
    let out = plan_with(&["--portfolio", "hpom,invalid"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("; planner hpom: valid"), "{err}");
    assert!(err.contains("; planner invalid: invalid plan"), "{err}");
    assert!(err.contains("; best: hpom"), "{err}");
    validated_value(DOMAIN, &text(&out.stdout));
}

#[test]
fn a_hanging_planner_is_killed_with_its_children_at_the_limit() {
    let pid_file = std::env::temp_dir().join(format!("hpom-sleepy-{}.pid", std::process::id()));
    let _ = std::fs::remove_file(&pid_file);
    let start = Instant::now();
    let out = hpom_env(
        &[
            "plan",
            DOMAIN,
            PROBLEM,
            "--planners",
            FAKE,
            "--timeout",
            "1.5",
            "--planner",
            "sleepy",
        ],
        &[("HPOM_FAKE_PID_FILE", pid_file.to_str().expect("utf-8"))],
    );
    let took = start.elapsed();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(
        err.contains("; planner sleepy: time limit reached without a plan"),
        "{err}"
    );
    assert!(took < Duration::from_secs(5), "took {took:?}");
    let pid = std::fs::read_to_string(&pid_file).expect("the fake planner wrote its child's pid");
    let proc = PathBuf::from(format!("/proc/{}", pid.trim()));
    // The child was killed with the group (give the kernel a moment to reap it).
    let gone = (0..50).any(|_| {
        let alive = std::fs::read_to_string(proc.join("stat"))
            .map(|s| !s.contains(") Z "))
            .unwrap_or(false);
        if alive {
            std::thread::sleep(Duration::from_millis(40));
        }
        !alive
    });
    assert!(gone, "the planner's child {} is still running", pid.trim());
}

#[test]
fn bad_planner_names_and_files_are_bad_input() {
    let out = plan_with(&["--planner", "nope"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains(
            "unknown planner 'nope' (known: hpom, broken, invalid, good, sleepy, crash, silent)"
        ),
        "{}",
        text(&out.stderr)
    );
    let out = plan_with(&["--portfolio", "good,good"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("planner 'good' is named twice"));
    // sleepy's command needs HPOM_FAKE_PID_FILE, which is not set here.
    let out = plan_with(&["--planner", "sleepy"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr)
            .contains("planner 'sleepy': environment variable HPOM_FAKE_PID_FILE is not set"),
        "{}",
        text(&out.stderr)
    );
    let out = hpom(&[
        "plan",
        DOMAIN,
        PROBLEM,
        "--planners",
        "tests/planners/absent.toml",
        "--planner",
        "lpg",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("tests/planners/absent.toml: cannot read the planners file"),
        "{}",
        text(&out.stderr)
    );
}

/// The value a member reported on stderr (`; planner NAME: valid, value V, ...`).
fn reported_value(err: &str, name: &str) -> Option<f64> {
    let line = err
        .lines()
        .find(|l| l.starts_with(&format!("; planner {name}: valid, value ")))?;
    let rest = line.split("value ").nth(1)?;
    rest.split(',').next()?.trim().parse().ok()
}

#[test]
fn lpg_and_kairos_from_pypi_solve_rover_comm_alone_and_with_ours() {
    let required = std::env::var("HPOM_REQUIRE_PLANNERS").is_ok_and(|v| v == "1");
    let Some(venv) = std::env::var_os("HPOM_PLANNERS_VENV") else {
        assert!(
            !required,
            "HPOM_REQUIRE_PLANNERS=1 but HPOM_PLANNERS_VENV is not set"
        );
        eprintln!(
            "skipped: HPOM_PLANNERS_VENV is not set (the venv with up-lpg and kairos-planner that .ci/run creates)"
        );
        return;
    };
    let venv = venv.to_string_lossy().into_owned();
    let env = [("HPOM_PLANNERS_VENV", venv.as_str())];
    let run = |extra: &[&str]| {
        let mut args = vec![
            "plan",
            FIXED,
            PROBLEM,
            "--planners",
            "config/planners.toml",
            "--timeout",
            "8",
        ];
        args.extend_from_slice(extra);
        hpom_env(&args, &env)
    };
    let mut values = Vec::new();
    for name in ["lpg", "kairos"] {
        let out = run(&["--planner", name]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{name}: {err}");
        let v = validated_value(FIXED, &text(&out.stdout));
        // stderr shows three decimals.
        let shown = reported_value(&err, name).expect("a value on stderr");
        assert!((shown - v).abs() < 0.001, "{shown} vs {v}: {err}");
        eprintln!("{name}: value {v}\n{}", text(&out.stdout));
        values.push(v);
    }
    let out = run(&["--portfolio", "hpom,lpg,kairos"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    eprintln!("portfolio:\n{err}");
    let best = validated_value(FIXED, &text(&out.stdout));
    let mut members = 0;
    for name in ["hpom", "lpg", "kairos"] {
        if let Some(v) = reported_value(&err, name) {
            members += 1;
            assert!(
                best <= v + 0.001,
                "{name} had {v}, the winner {best}: {err}"
            );
        }
        assert!(err.contains(&format!("; planner {name}: ")), "{err}");
    }
    assert!(members >= 1, "{err}");
    eprintln!(
        "alone: lpg {}, kairos {}; portfolio best {best}",
        values[0], values[1]
    );
}
