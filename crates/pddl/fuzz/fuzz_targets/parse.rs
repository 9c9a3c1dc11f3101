//! Any bytes through every reader: the domain, problem and plan parsers, the checker on what
//! parses, and the printer's round trip. A panic, or a printed form that reads back
//! differently, is a crash.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(d) = pddl::parse_domain(&text) {
        let _ = pddl::check_domain(&d);
        let again = pddl::parse_domain(&pddl::print_domain(&d));
        assert_eq!(again.as_ref().ok(), Some(&d));
        if let Ok(p) = pddl::parse_problem(&text) {
            let _ = pddl::check_problem(&d, &p);
        }
    }
    if let Ok(p) = pddl::parse_problem(&text) {
        let again = pddl::parse_problem(&pddl::print_problem(&p));
        assert_eq!(again.as_ref().ok(), Some(&p));
    }
    if let Ok(plan) = pddl::parse_plan(&text) {
        let again = pddl::parse_plan(&plan.to_string());
        assert_eq!(again.ok(), Some(plan));
    }
});
