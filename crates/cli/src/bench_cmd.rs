//! `hpom bench DIR... [--timeout S]`: the planner over benchmark folders.
//!
//! Each folder holds `domain.pddl` and problems `pNN.pddl` (a `domain-pNN.pddl` beside a
//! problem is its own domain, as in the IPC sets). Problems run one at a time in this
//! process; each printed plan is validated again from its text. The table gives, per
//! problem, whether it was solved, the time to the first plan, the best value and the time it
//! was found, and the validator's verdict; totals per folder and overall close it.

use crate::pddl_cmd::{load_domain, load_problem};
use planner::search::{Progress, Stop};
use planner::{Observer, SolveOptions, Solved};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `hpom bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Benchmark folders (each with domain.pddl and pNN.pddl problems).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Wall-clock limit per problem, in seconds.
    #[arg(long, default_value_t = 60.0)]
    timeout: f64,
    /// Stop each problem at its first plan.
    #[arg(long)]
    first: bool,
}

/// The heap a benchmark problem may use (as `hpom plan`'s default `--memory`).
const BENCH_MEMORY: usize = 4096 << 20;

struct Timer {
    start: Instant,
    limit: Duration,
    first: Option<f64>,
    best_at: Option<f64>,
}

impl Observer for Timer {
    fn check(&mut self, _: &Progress) -> Option<Stop> {
        if crate::heap::in_use() > BENCH_MEMORY {
            return Some(Stop::Memory);
        }
        (self.start.elapsed() >= self.limit).then_some(Stop::Timeout)
    }

    fn budget_used(&self) -> Option<f64> {
        Some(self.start.elapsed().as_secs_f64() / self.limit.as_secs_f64().max(1e-9))
    }

    fn plan_found(&mut self, _: &pddl::Plan, _: f64, _: &Progress) {
        let t = self.start.elapsed().as_secs_f64();
        self.first.get_or_insert(t);
        self.best_at = Some(t);
    }
}

/// The problems of a folder with their domains, in name order.
fn problems(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .flatten()
        .filter_map(|e| e.file_name().to_str().map(str::to_owned))
        .filter(|n| n.ends_with(".pddl") && !n.starts_with("domain"))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|n| {
            let own = dir.join(format!("domain-{n}"));
            let domain = if own.exists() {
                own
            } else {
                dir.join("domain.pddl")
            };
            (domain, dir.join(n))
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Runs `hpom bench`; exit 0 when every plan produced validated, 2 on unreadable folders.
pub fn run(args: BenchArgs) -> ExitCode {
    println!(
        "{:<48} {:<8} {:>9} {:>12} {:>9} {:>9}",
        "problem", "result", "first s", "value", "best s", "valid"
    );
    let (mut all_total, mut all_solved, mut all_valid) = (0, 0, 0);
    let mut bad_input = false;
    for dir in &args.dirs {
        let list = problems(dir);
        if list.is_empty() {
            eprintln!("{}: no problems (pNN.pddl) found", dir.display());
            bad_input = true;
            continue;
        }
        let (mut solved, mut valid) = (0, 0);
        let mut firsts = Vec::new();
        for (dpath, ppath) in &list {
            let label = format!(
                "{}/{}",
                dir.file_name().and_then(|n| n.to_str()).unwrap_or("?"),
                ppath.file_name().and_then(|n| n.to_str()).unwrap_or("?")
            );
            let Some((_, domain)) = load_domain(dpath) else {
                println!("{label:<48} {:<8}", "bad-input");
                continue;
            };
            let Some(problem) = load_problem(ppath, &domain) else {
                println!("{label:<48} {:<8}", "bad-input");
                continue;
            };
            let mut options = SolveOptions::default();
            options.search.first_only = args.first;
            let mut timer = Timer {
                start: Instant::now(),
                limit: Duration::from_secs_f64(args.timeout.max(0.001)),
                first: None,
                best_at: None,
            };
            match planner::solve(&domain, &problem, &options, &mut timer) {
                Ok(Solved::Plan { best, .. }) => {
                    solved += 1;
                    let text = best.plan.to_string();
                    let ok = pddl::parse_plan(&text).is_ok_and(|p| {
                        validate::validate(&domain, &problem, &p, &validate::Options::default())
                            .valid
                    });
                    if ok {
                        valid += 1;
                    }
                    let first = timer.first.unwrap_or(0.0);
                    firsts.push(first);
                    println!(
                        "{label:<48} {:<8} {first:>9.3} {:>12.3} {:>9.3} {:>9}",
                        "solved",
                        best.value,
                        timer.best_at.unwrap_or(first),
                        if ok { "yes" } else { "NO" }
                    );
                }
                Ok(Solved::Unsolvable(_)) => println!("{label:<48} {:<8}", "unsolvable"),
                Ok(Solved::Stopped(_)) => println!("{label:<48} {:<8}", "timeout"),
                Err(e) => println!("{label:<48} {:<8} {e}", "error"),
            }
        }
        println!(
            "{:<48} solved {solved}/{} valid {valid}/{solved} median first plan {}",
            format!("total {}", dir.display()),
            list.len(),
            median(firsts).map_or("-".into(), |m| format!("{m:.3} s"))
        );
        all_total += list.len();
        all_solved += solved;
        all_valid += valid;
    }
    println!("overall solved {all_solved}/{all_total} valid {all_valid}/{all_solved}");
    if bad_input {
        ExitCode::from(2)
    } else if all_valid == all_solved {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
