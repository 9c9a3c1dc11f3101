//! Grounding time: `cargo bench -p planner`.
//!
//! For each benchmark set of the shared IPC benchmarks (or `$HPOM_BENCHMARKS`), grounds every
//! problem once, takes the largest one (the most ground actions), and prints one row for it:
//! ground actions, facts, numeric variables and TILs, and the median grounding time of several
//! runs (parsing is not timed). `HPOM_BENCH_FILTER=text` keeps only the sets whose path
//! contains `text`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Per benchmark folder: its name and each problem with its domain.
fn sets(root: &Path) -> Vec<(String, Vec<(PathBuf, PathBuf)>)> {
    let mut out = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut problems = Vec::new();
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
                continue;
            }
            let Some(name) = p.file_name().and_then(|n| n.to_str()) else {
                continue;
            };
            if !name.ends_with(".pddl") || name.starts_with("domain") {
                continue;
            }
            let own = dir.join(format!("domain-{name}"));
            let domain = if own.exists() {
                own
            } else {
                dir.join("domain.pddl")
            };
            problems.push((domain, p));
        }
        if !problems.is_empty() {
            problems.sort();
            let set = dir.strip_prefix(root).unwrap_or(&dir).display().to_string();
            out.push((set, problems));
        }
    }
    out.sort();
    out
}

fn load(dpath: &Path, ppath: &Path) -> Option<(pddl::Domain, pddl::Problem)> {
    let dtext = std::fs::read_to_string(dpath).ok()?;
    let ptext = std::fs::read_to_string(ppath).ok()?;
    Some((
        pddl::parse_domain(&dtext).ok()?,
        pddl::parse_problem(&ptext).ok()?,
    ))
}

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times.get(times.len() / 2).copied().unwrap_or_default()
}

#[path = "../../../tests/support/benchmarks.rs"]
mod shared;

fn main() {
    // Absent benchmarks are said by `root` itself; nothing is measured then.
    let Some(root) = shared::root() else {
        return;
    };
    let filter = std::env::var("HPOM_BENCH_FILTER").unwrap_or_default();
    let sets = sets(&root);
    if sets.is_empty() {
        println!(
            "no benchmarks at {} (set HPOM_BENCHMARKS); nothing measured",
            root.display()
        );
        return;
    }
    println!(
        "{:<72} {:>8} {:>7} {:>5} {:>5} {:>10}",
        "largest problem of each set (most ground actions)",
        "actions",
        "facts",
        "nums",
        "tils",
        "time"
    );
    let limits = planner::GroundLimits::default();
    for (set, problems) in sets {
        if !set.contains(&filter) {
            continue;
        }
        // The largest: the most ground actions.
        let mut best: Option<(usize, PathBuf, PathBuf)> = None;
        for (d, p) in &problems {
            let Some((domain, problem)) = load(d, p) else {
                println!("{:<72} does not parse", p.display());
                continue;
            };
            match planner::ground(&domain, &problem, &limits) {
                Ok(t) => {
                    if best.as_ref().is_none_or(|b| t.actions.len() > b.0) {
                        best = Some((t.actions.len(), d.clone(), p.clone()));
                    }
                }
                Err(e) => println!("{:<72} error: {e}", p.display()),
            }
        }
        let Some((_, dpath, ppath)) = best else {
            continue;
        };
        let Some((domain, problem)) = load(&dpath, &ppath) else {
            continue;
        };
        let name = format!(
            "{set}/{}",
            ppath.file_name().and_then(|n| n.to_str()).unwrap_or("")
        );
        // Warm up once, then time up to 7 runs within about 3 seconds.
        let first = Instant::now();
        let Ok(task) = planner::ground(&domain, &problem, &limits) else {
            continue;
        };
        let once = first.elapsed();
        let runs = (3.0 / once.as_secs_f64().max(1e-6)).clamp(1.0, 7.0) as usize;
        let mut times = vec![once];
        for _ in 0..runs {
            let t = Instant::now();
            std::hint::black_box(planner::ground(&domain, &problem, &limits).ok());
            times.push(t.elapsed());
        }
        println!(
            "{name:<72} {:>8} {:>7} {:>5} {:>5} {:>8.1} ms",
            task.actions.len(),
            task.facts.len(),
            task.nums.len(),
            task.tils.len(),
            median(times).as_secs_f64() * 1e3
        );
    }
}
