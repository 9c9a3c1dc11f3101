//! Two properties on the shared IPC benchmarks (skipped when they are absent; set
//! `HPOM_BENCHMARKS` to point elsewhere): the makespan lower bound never exceeds the makespan
//! of a plan found, and two threads solve depots p05 when one does, no worse. Both stop by
//! counting the observer's checks (one per 256 expansions of thread 0), not by the clock, so
//! thread 0 does the same work whatever the machine's load.

#![allow(clippy::unwrap_used)]

use planner::search::{Progress, Stop};
use planner::{MakespanBound, Observer, SolveOptions, Solved};

#[path = "../../../tests/support/benchmarks.rs"]
mod shared;
use shared::root;

/// Stops after `limit` checks; keeps every plan's value and the bound.
#[derive(Default)]
struct Counted {
    checks: u64,
    limit: u64,
    values: Vec<f64>,
    /// Checks made when the first plan came.
    first_at: Option<u64>,
    bound: Option<MakespanBound>,
}

impl Observer for Counted {
    fn check(&mut self, _: &Progress) -> Option<Stop> {
        self.checks += 1;
        (self.checks > self.limit).then_some(Stop::Timeout)
    }

    fn plan_found(&mut self, _: &pddl::Plan, value: f64, _: &Progress) {
        self.values.push(value);
        self.first_at.get_or_insert(self.checks);
    }

    fn bound_known(&mut self, bound: &MakespanBound) {
        self.bound = Some(*bound);
    }
}

/// Solves `set/pNN` with `threads` threads and at most `checks` checks.
fn run(root: &std::path::Path, set: &str, problem: &str, threads: usize, checks: u64) -> Counted {
    let dir = root.join(set);
    let d = std::fs::read_to_string(dir.join("domain.pddl")).unwrap();
    let p = std::fs::read_to_string(dir.join(problem)).unwrap();
    let (d, p) = (
        pddl::parse_domain(&d).unwrap(),
        pddl::parse_problem(&p).unwrap(),
    );
    let options = SolveOptions {
        threads,
        ..SolveOptions::default()
    };
    let mut observer = Counted {
        limit: checks,
        ..Counted::default()
    };
    let solved = planner::solve(&d, &p, &options, &mut observer).unwrap();
    if let Solved::Plan { best, .. } = &solved {
        assert!(observer.values.contains(&best.value));
    }
    observer
}

#[test]
fn the_makespan_bound_is_below_every_plan_found() {
    let Some(root) = root() else { return };
    let problems = [
        ("ipc-2002/satellite-time-simple-automatic", "p01.pddl"),
        ("ipc-2002/satellite-time-automatic", "p03.pddl"),
        ("ipc-2002/rovers-time-simple-automatic", "p02.pddl"),
        ("ipc-2002/rovers-time-automatic", "p01.pddl"),
        ("ipc-2002/driverlog-time-automatic", "p02.pddl"),
        ("ipc-2002/depots-time-simple-automatic", "p01.pddl"),
        ("ipc-2002/zenotravel-time-simple-automatic", "p03.pddl"),
        ("ipc-2008/elevator-temporal-satisficing-strips", "p01.pddl"),
    ];
    let mut plans = 0;
    for (set, problem) in problems {
        let o = run(&root, set, problem, 1, 100);
        let bound = o
            .bound
            .unwrap_or_else(|| panic!("{set}/{problem}: no bound"));
        assert!(bound.makespan > 0.0, "{set}/{problem}: {bound:?}");
        for v in &o.values {
            assert!(
                bound.makespan <= *v + 1e-9,
                "{set}/{problem}: {bound:?} above a plan of {v}"
            );
        }
        println!(
            "{set}/{problem}: bound {:.3}, plans {:?}",
            bound.makespan, o.values
        );
        plans += o.values.len();
    }
    assert!(plans >= problems.len(), "only {plans} plans");
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes in a debug build: cargo test --release -p planner --test threads"
)]
fn two_threads_solve_depots_p05_when_one_does_and_no_worse() {
    let Some(root) = root() else { return };
    let set = "ipc-2002/depots-time-automatic";
    let checks = std::env::var("HPOM_P05_CHECKS")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(700);
    let one = run(&root, set, "p05.pddl", 1, checks);
    let Some(&v1) = one.values.last() else {
        panic!("one thread found no plan within {checks} checks");
    };
    let two = run(&root, set, "p05.pddl", 2, checks);
    let v2 = two.values.last().copied().unwrap_or(f64::INFINITY);
    println!(
        "depots p05: one thread {:?} (first after {:?} checks), two threads {:?}",
        one.values, one.first_at, two.values
    );
    assert!(v2 <= v1 + 1e-9, "two threads {v2}, one {v1}");
}
