//! Every domain and problem of the shared IPC benchmarks parses, checks clean and survives a
//! print/parse round trip. The benchmarks live outside the repository; the test says so and
//! passes vacuously only when they are absent (set `HPOM_BENCHMARKS` to point elsewhere).

use std::path::{Path, PathBuf};

#[path = "../../../tests/support/benchmarks.rs"]
mod shared;
use shared::root;

/// Each problem file with the domain file that belongs to it.
fn pairs(root: &Path) -> Vec<(PathBuf, PathBuf)> {
    let mut out = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for f in files {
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
    out
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_benchmark_parses_checks_and_round_trips() {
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
        let dtext = read(dpath);
        let ptext = read(ppath);
        let domain = match pddl::parse_domain(&dtext) {
            Ok(d) => d,
            Err(e) => {
                failures.push(e.render(&dpath.display().to_string(), &dtext));
                continue;
            }
        };
        let problem = match pddl::parse_problem(&ptext) {
            Ok(p) => p,
            Err(e) => {
                failures.push(e.render(&ppath.display().to_string(), &ptext));
                continue;
            }
        };
        let faults = pddl::check_domain(&domain);
        if !faults.is_empty() {
            failures.push(pddl::Diagnostics(faults).render(&dpath.display().to_string(), &dtext));
        }
        let faults = pddl::check_problem(&domain, &problem);
        if !faults.is_empty() {
            failures.push(pddl::Diagnostics(faults).render(&ppath.display().to_string(), &ptext));
        }
        let printed = pddl::print_domain(&domain);
        match pddl::parse_domain(&printed) {
            Ok(again) if again == domain => {}
            Ok(_) => failures.push(format!(
                "{}: round trip changed the domain\n",
                dpath.display()
            )),
            Err(e) => failures.push(format!(
                "{}: printed form does not parse: {}",
                dpath.display(),
                e.render("printed", &printed)
            )),
        }
        let printed = pddl::print_problem(&problem);
        match pddl::parse_problem(&printed) {
            Ok(again) if again == problem => {}
            Ok(_) => failures.push(format!(
                "{}: round trip changed the problem\n",
                ppath.display()
            )),
            Err(e) => failures.push(format!(
                "{}: printed form does not parse: {}",
                ppath.display(),
                e.render("printed", &printed)
            )),
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("")
    );
}
