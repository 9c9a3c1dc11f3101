//! Every problem of the shared IPC benchmarks grounds without error, with a goal that is not
//! statically false and with ids that stay in range; prints the counts. The benchmarks live
//! outside the repository: the test says so and passes vacuously only when they are absent
//! (set `HPOM_BENCHMARKS` to point elsewhere).

use planner::{GroundLimits, Task, ground};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[path = "../../../tests/support/benchmarks.rs"]
mod shared;
use shared::root;

/// Each problem file with the domain file that belongs to it, sorted.
fn pairs(root: &Path) -> Vec<(PathBuf, PathBuf)> {
    let mut out = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for f in entries.flatten().map(|e| e.path()) {
            if f.is_dir() {
                dirs.push(f);
                continue;
            }
            let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.ends_with(".pddl") && !name.starts_with("domain") {
                let own = dir.join(format!("domain-{name}"));
                let domain = if own.exists() {
                    own
                } else {
                    dir.join("domain.pddl")
                };
                out.push((domain, f));
            }
        }
    }
    out.sort();
    out
}

/// Every id in the task is in range and every list is sorted as documented.
fn check_consistency(t: &Task) -> Result<(), String> {
    let nf = t.facts.len() as u32;
    let nn = t.nums.len() as u32;
    let sorted = |v: &[planner::FactId]| v.windows(2).all(|w| w[0] < w[1]);
    for a in &t.actions {
        for c in a.conditions() {
            if c.is_false() {
                return Err(format!("{a}: false condition kept"));
            }
            if !sorted(&c.pos) || !sorted(&c.neg) {
                return Err(format!("{a}: condition lists not sorted"));
            }
        }
        for f in a
            .facts_read()
            .iter()
            .chain(&a.facts_added())
            .chain(&a.facts_deleted())
        {
            if f.0 >= nf {
                return Err(format!("{a}: fact id {} out of range", f.0));
            }
        }
        for n in a.nums_read().iter().chain(&a.nums_written()) {
            if n.0 >= nn {
                return Err(format!("{a}: numeric id {} out of range", n.0));
            }
        }
        for e in a.effects() {
            if !sorted(&e.add) || !sorted(&e.del) || e.del.iter().any(|d| e.add.contains(d)) {
                return Err(format!("{a}: effect lists not sorted or overlapping"));
            }
        }
        if a.effects().iter().all(|e| e.is_empty()) {
            return Err(format!("{a}: no effect"));
        }
    }
    if t.init_nums.len() != t.nums.len() {
        return Err("init_nums and nums differ in length".into());
    }
    if t.tils.windows(2).any(|w| w[0].time > w[1].time) {
        return Err("TILs not sorted".into());
    }
    Ok(())
}

#[test]
fn every_benchmark_grounds() {
    let Some(root) = root() else { return };
    let pairs = pairs(&root);
    assert!(
        pairs.len() > 100,
        "found only {} problems under {}",
        pairs.len(),
        root.display()
    );
    let mut failures = Vec::new();
    for (dpath, ppath) in &pairs {
        let (Ok(dtext), Ok(ptext)) = (
            std::fs::read_to_string(dpath),
            std::fs::read_to_string(ppath),
        ) else {
            failures.push(format!("{}: unreadable", ppath.display()));
            continue;
        };
        let (Ok(domain), Ok(problem)) = (pddl::parse_domain(&dtext), pddl::parse_problem(&ptext))
        else {
            failures.push(format!("{}: does not parse", ppath.display()));
            continue;
        };
        let t0 = Instant::now();
        match ground(&domain, &problem, &GroundLimits::default()) {
            Ok(task) => {
                let name = ppath
                    .strip_prefix(&root)
                    .unwrap_or(ppath)
                    .display()
                    .to_string();
                println!(
                    "{name:<70} actions {:>7} facts {:>6} nums {:>4} tils {:>4} {:>8.1} ms",
                    task.actions.len(),
                    task.facts.len(),
                    task.nums.len(),
                    task.tils.len(),
                    t0.elapsed().as_secs_f64() * 1e3
                );
                if task.goal.is_false() {
                    failures.push(format!("{name}: goal statically false"));
                }
                if task.actions.is_empty() {
                    failures.push(format!("{name}: no actions"));
                }
                if let Err(e) = check_consistency(&task) {
                    failures.push(format!("{name}: {e}"));
                }
            }
            Err(e) => failures.push(format!("{}: {e}", ppath.display())),
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The improvement phase's temporal guidance spreads imaging over the satellites: on
/// satellite-time p06 of IPC 2002 the first plan (one satellite does most of the work) has
/// makespan 239; the layered guidance alone never got below it in 10 s, the temporal one
/// reaches 56.1 (Kairos 1.0.6: 64.5). One thread, so the order of searches is fixed; the
/// search stops once below 100, and the limit is generous for slow machines.
#[test]
fn the_improvement_phase_spreads_work_over_parallel_agents() {
    use planner::search::{Progress, Stop};
    use planner::{Observer, SolveOptions, Solved};
    struct UntilBelow(f64, Instant);
    impl Observer for UntilBelow {
        fn check(&mut self, _: &Progress) -> Option<Stop> {
            if self.0 < 100.0 {
                return Some(Stop::Cancelled);
            }
            (self.1.elapsed().as_secs() > 60).then_some(Stop::Timeout)
        }
        fn plan_found(&mut self, _: &pddl::Plan, value: f64, _: &Progress) {
            self.0 = value;
        }
    }
    let Some(root) = root() else { return };
    let dir = root.join("ipc-2002/satellite-time-automatic");
    let (Ok(d), Ok(p)) = (
        std::fs::read_to_string(dir.join("domain.pddl")),
        std::fs::read_to_string(dir.join("p06.pddl")),
    ) else {
        eprintln!(
            "skipping: no satellite-time-automatic p06 under {}",
            root.display()
        );
        return;
    };
    let (Ok(d), Ok(p)) = (pddl::parse_domain(&d), pddl::parse_problem(&p)) else {
        panic!("satellite-time p06 parses")
    };
    let options = SolveOptions {
        threads: 1,
        ..SolveOptions::default()
    };
    let mut observer = UntilBelow(f64::INFINITY, Instant::now());
    let solved = planner::solve(&d, &p, &options, &mut observer);
    let Ok(Solved::Plan { best, .. }) = solved else {
        panic!("p06 is solvable: {solved:?}")
    };
    assert!(
        best.value < 100.0,
        "makespan {}:\n{}",
        best.value,
        best.plan
    );
}
