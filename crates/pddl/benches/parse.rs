//! Parse and check throughput: `cargo bench -p pddl`.
//!
//! Reads the largest problem of the shared IPC benchmarks (or `$HPOM_BENCHMARKS`) with its
//! domain, and reports MB/s for parsing alone and for parsing plus checking, as the median of
//! repeated runs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn largest_problem(root: &Path) -> Option<(PathBuf, PathBuf)> {
    let mut best: Option<(u64, PathBuf, PathBuf)> = None;
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        for e in std::fs::read_dir(&dir).ok()?.flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
                continue;
            }
            let name = p.file_name()?.to_str()?.to_owned();
            if !name.ends_with(".pddl") || name.starts_with("domain") {
                continue;
            }
            let size = e.metadata().ok()?.len();
            let own = dir.join(format!("domain-{name}"));
            let domain = if own.exists() {
                own
            } else {
                dir.join("domain.pddl")
            };
            if best.as_ref().is_none_or(|b| size > b.0) {
                best = Some((size, domain, p));
            }
        }
    }
    best.map(|(_, d, p)| (d, p))
}

fn median_time(runs: usize, mut f: impl FnMut()) -> Duration {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    times.sort();
    times[runs / 2]
}

fn main() {
    let root = std::env::var_os("HPOM_BENCHMARKS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/benchmarks")
        });
    let Some((dpath, ppath)) = largest_problem(&root) else {
        println!(
            "no benchmarks at {} (set HPOM_BENCHMARKS); nothing measured",
            root.display()
        );
        return;
    };
    let (Ok(dtext), Ok(ptext)) = (
        std::fs::read_to_string(&dpath),
        std::fs::read_to_string(&ppath),
    ) else {
        println!("cannot read {}", ppath.display());
        return;
    };
    let Ok(domain) = pddl::parse_domain(&dtext) else {
        println!("{} does not parse", dpath.display());
        return;
    };
    let mb = ptext.len() as f64 / 1e6;
    let parse = median_time(21, || {
        std::hint::black_box(pddl::parse_problem(&ptext).ok());
    });
    let both = median_time(21, || {
        if let Ok(p) = pddl::parse_problem(&ptext) {
            std::hint::black_box(pddl::check_problem(&domain, &p));
        }
    });
    println!("file: {} ({:.3} MB)", ppath.display(), mb);
    println!(
        "parse:         {:>8.2} ms  {:>7.1} MB/s",
        parse.as_secs_f64() * 1e3,
        mb / parse.as_secs_f64()
    );
    println!(
        "parse + check: {:>8.2} ms  {:>7.1} MB/s",
        both.as_secs_f64() * 1e3,
        mb / both.as_secs_f64()
    );
}
