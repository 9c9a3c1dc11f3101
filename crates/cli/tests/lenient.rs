//! What VAL reads, hpom reads: `tests/pddl/lenient/` against `hpom pddl check` (warnings,
//! `--strict` errors) and `hpom validate` (the same verdicts as VAL's `Validate -t 0.001`,
//! which were recorded from it; with VAL at `$HPOM_VAL` or `/work/val/bin/Validate` the
//! test also runs it and compares).

#![allow(clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn hpom(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hpom"))
        .args(args)
        .current_dir(workspace().join("tests/pddl/lenient"))
        .output()
        .expect("run hpom")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn check_warns_about_repetitions_and_strict_refuses_them() {
    let out = hpom(&["pddl", "check", "domain.pddl", "p01.pddl", "p02.pddl"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("domain.pddl:9:11: warning: type 'rover' is declared again with parent agent (before: vehicle); it is a subtype of each, as VAL reads it"),
        "{err}"
    );
    assert!(
        err.contains("p02.pddl:5:55: warning: object 'lander' is declared again with type place (before: vehicle); it is of each type, as VAL reads it"),
        "{err}"
    );
    let out = hpom(&["pddl", "check", "--strict", "domain.pddl", "p01.pddl"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("domain.pddl:9:11: type 'rover' is declared twice"),
        "{}",
        text(&out.stderr)
    );
    let out = hpom(&[
        "pddl",
        "check",
        "--strict",
        "../rover-comm/domain.pddl",
        "rover-energy-twice.pddl",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains(
            "rover-energy-twice.pddl:10:5: initial value of (energy yutu2) given twice (50 and 100)"
        ),
        "{}",
        text(&out.stderr)
    );
}

/// (domain, problem, plan, VAL's verdict: valid?)
const CASES: &[(&str, &str, &str, bool)] = &[
    // rover is a vehicle (drive) and an agent (report): both parents hold.
    ("domain.pddl", "p01.pddl", "p01.plan", true),
    // lander, listed as vehicle and as place, drives to itself.
    ("domain.pddl", "p02.pddl", "p02.plan", true),
    // but it is not an agent.
    ("domain.pddl", "p02.pddl", "p02-wrong-type.plan", false),
    // energy 50 then 100: the last counts, the move may start.
    (
        "../rover-comm/domain.pddl",
        "rover-energy-twice.pddl",
        "../rover-comm/p01.plan",
        true,
    ),
    // energy 100 then 50: the move may not.
    (
        "../rover-comm/domain.pddl",
        "rover-energy-twice-low.pddl",
        "../rover-comm/p01.plan",
        false,
    ),
];

fn val() -> Option<PathBuf> {
    let p = std::env::var_os("HPOM_VAL")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/work/val/bin/Validate"));
    p.is_file().then_some(p)
}

#[test]
fn validate_gives_vals_verdicts_on_the_lenient_files() {
    let val = val();
    if val.is_none() {
        eprintln!("VAL not found (HPOM_VAL): comparing with the recorded verdicts only");
    }
    for (domain, problem, plan, valid) in CASES {
        let out = hpom(&["validate", domain, problem, plan]);
        let stdout = text(&out.stdout);
        let want = if *valid { 0 } else { 1 };
        assert_eq!(
            out.status.code(),
            Some(want),
            "{problem} {plan}: {stdout}{}",
            text(&out.stderr)
        );
        if let Some(val) = &val {
            let v = Command::new(val)
                .args(["-t", "0.001", domain, problem, plan])
                .current_dir(workspace().join("tests/pddl/lenient"))
                .output()
                .expect("run VAL");
            let vs = text(&v.stdout);
            assert_eq!(
                vs.contains("Plan valid"),
                *valid,
                "VAL on {problem} {plan}: {vs}"
            );
            if *valid {
                // The same value as VAL's.
                let value = |s: &str| {
                    s.lines()
                        .find_map(|l| l.strip_prefix("Value: "))
                        .map(|v| v.trim().to_string())
                };
                assert_eq!(
                    value(&stdout),
                    value(&vs),
                    "{problem} {plan}: {stdout} / {vs}"
                );
            }
        }
    }
}

#[test]
fn plan_solves_with_the_lenient_readings() {
    // lander must reach itself as a place; yutu2 reports as an agent.
    let out = hpom(&[
        "plan",
        "domain.pddl",
        "p02.pddl",
        "--timeout",
        "5",
        "--first",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let plan = std::env::temp_dir().join(format!("hpom-lenient-{}.plan", std::process::id()));
    std::fs::write(&plan, &out.stdout).expect("write plan");
    let plan = plan.to_str().expect("utf-8 path");
    let v = hpom(&["validate", "domain.pddl", "p02.pddl", plan]);
    assert_eq!(v.status.code(), Some(0), "{}", text(&v.stdout));
}
