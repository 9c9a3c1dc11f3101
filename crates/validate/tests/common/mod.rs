//! Helpers shared by the integration tests.
#![allow(dead_code)]

use validate::{Options, Report};

/// Parses the three texts and validates with VAL's IPC tolerance.
pub fn run(domain: &str, problem: &str, plan: &str) -> Report {
    let d = pddl::parse_domain(domain)
        .unwrap_or_else(|e| panic!("domain: {}", e.render("domain", domain)));
    let p = pddl::parse_problem(problem)
        .unwrap_or_else(|e| panic!("problem: {}", e.render("problem", problem)));
    let pl = pddl::parse_plan(plan).unwrap_or_else(|e| panic!("plan: {}", e.render("plan", plan)));
    validate::validate(&d, &p, &pl, &Options::default())
}

/// Asserts the plan is valid with `value`, and returns the report.
#[track_caller]
pub fn valid(domain: &str, problem: &str, plan: &str, value: f64) -> Report {
    let r = run(domain, problem, plan);
    assert!(r.valid, "expected valid, got {r}");
    let v = r.value.unwrap_or(f64::NAN);
    assert!((v - value).abs() < 1e-9, "expected value {value}, got {v}");
    r
}

/// Asserts the plan is invalid and returns its failure's one-line text.
#[track_caller]
pub fn invalid(domain: &str, problem: &str, plan: &str) -> validate::Failure {
    let r = run(domain, problem, plan);
    assert!(!r.valid, "expected invalid, got {r}");
    match r.failure {
        Some(f) => f,
        None => panic!("invalid without a failure"),
    }
}
