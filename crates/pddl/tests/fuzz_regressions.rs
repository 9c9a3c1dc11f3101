//! Inputs the fuzzer once crashed on, replayed through the fuzz target's properties: no
//! panic, and whatever parses prints to a form that parses back to the same tree.

use std::path::Path;

fn properties(text: &str) {
    if let Ok(d) = pddl::parse_domain(text) {
        let _ = pddl::check_domain(&d);
        assert_eq!(pddl::parse_domain(&pddl::print_domain(&d)).ok(), Some(d));
    }
    if let Ok(p) = pddl::parse_problem(text) {
        assert_eq!(pddl::parse_problem(&pddl::print_problem(&p)).ok(), Some(p));
    }
    if let Ok(plan) = pddl::parse_plan(text) {
        assert_eq!(pddl::parse_plan(&plan.to_string()).ok(), Some(plan));
    }
}

#[test]
fn every_recorded_crash_input_is_handled() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir)
        .expect("regression folder")
        .flatten()
    {
        let bytes = std::fs::read(entry.path()).expect("readable");
        properties(&String::from_utf8_lossy(&bytes));
        n += 1;
    }
    assert!(n >= 2, "expected the recorded inputs in {}", dir.display());
}
