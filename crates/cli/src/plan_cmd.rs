//! `hpom plan DOMAIN PROBLEM [--timeout S] [--first] [--memory MB]`.

use crate::pddl_cmd::{load_domain, load_problem};
use planner::search::{Progress, Stop};
use planner::{Observer, SolveOptions, Solved};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `hpom plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// The domain file.
    domain: PathBuf,
    /// The problem file.
    problem: PathBuf,
    /// Wall-clock limit in seconds; the best plan found by then is printed.
    #[arg(long, default_value_t = 60.0)]
    timeout: f64,
    /// Stop at the first plan instead of improving it until the limit.
    #[arg(long)]
    first: bool,
    /// Memory limit in MiB: the heap in use by the whole process (task, heuristic tables,
    /// search states); reaching it stops the search cleanly (exit 3 without a plan).
    #[arg(long, default_value_t = 4096)]
    memory: usize,
    /// Report search progress on stderr about once a second.
    #[arg(long, short)]
    verbose: bool,
}

struct Clock {
    start: Instant,
    limit: Duration,
    memory: usize,
    /// The most heap seen at a check.
    peak: usize,
    verbose: bool,
    last_report: Instant,
}

impl Observer for Clock {
    fn check(&mut self, p: &Progress) -> Option<Stop> {
        let heap = crate::heap::in_use();
        self.peak = self.peak.max(heap);
        if self.verbose && self.last_report.elapsed() >= Duration::from_secs(1) {
            self.last_report = Instant::now();
            eprintln!(
                "; {:.1} s: {} expanded, {} evaluated, {} stored, heap {} MiB, best {}",
                self.start.elapsed().as_secs_f64(),
                p.expanded,
                p.evaluated,
                p.stored,
                heap >> 20,
                p.best.map_or("-".to_string(), |b| format!("{b:.3}"))
            );
        }
        if heap > self.memory {
            return Some(Stop::Memory);
        }
        (self.start.elapsed() >= self.limit).then_some(Stop::Timeout)
    }

    fn budget_used(&self) -> Option<f64> {
        Some(self.start.elapsed().as_secs_f64() / self.limit.as_secs_f64().max(1e-9))
    }

    fn plan_found(&mut self, plan: &pddl::Plan, value: f64, progress: &Progress) {
        eprintln!(
            "; plan with value {value:.3} ({} steps) after {:.3} s, {} states expanded",
            plan.steps.len(),
            self.start.elapsed().as_secs_f64(),
            progress.expanded
        );
    }
}

fn limit_name(s: Stop) -> &'static str {
    match s {
        Stop::Timeout => "time limit",
        Stop::Memory => "memory limit",
        Stop::Cancelled => "cancellation",
        Stop::Budget => "phase budget",
    }
}

/// Runs `hpom plan`: exit 0 solved, 1 unsolvable, 2 bad input, 3 limit reached without a plan.
pub fn run(args: PlanArgs) -> ExitCode {
    let start = Instant::now();
    if !(args.timeout.is_finite() && args.timeout > 0.0) {
        eprintln!(
            "--timeout must be a positive number of seconds, found {}",
            args.timeout
        );
        return ExitCode::from(2);
    }
    let Some((_, domain)) = load_domain(&args.domain) else {
        return ExitCode::from(2);
    };
    let Some(problem) = load_problem(&args.problem, &domain) else {
        return ExitCode::from(2);
    };
    let mut options = SolveOptions::default();
    options.search.first_only = args.first;
    options.search.memory_limit = args.memory.saturating_mul(1 << 20);
    let mut clock = Clock {
        start,
        limit: Duration::from_secs_f64(args.timeout),
        memory: options.search.memory_limit,
        peak: 0,
        verbose: args.verbose,
        last_report: start,
    };
    match planner::solve(&domain, &problem, &options, &mut clock) {
        Ok(Solved::Plan { best, stopped }) => {
            print!("{}", best.plan);
            let why = stopped.map_or("search space exhausted".to_string(), |s| {
                limit_name(s).to_string()
            });
            eprintln!(
                "; best value {:.3}, {} steps, {:.3} s ({why})",
                best.value,
                best.plan.steps.len(),
                start.elapsed().as_secs_f64()
            );
            ExitCode::SUCCESS
        }
        Ok(Solved::Unsolvable(why)) => {
            eprintln!("unsolvable: {why}");
            ExitCode::from(1)
        }
        Ok(Solved::Stopped(s)) => {
            eprintln!(
                "no plan found within the {} ({:.3} s; heap at most {} MiB, limit {} MiB)",
                limit_name(s),
                start.elapsed().as_secs_f64(),
                clock.peak >> 20,
                args.memory
            );
            ExitCode::from(3)
        }
        Err(planner::SolveError::Ground(e)) => {
            eprintln!("{}: {e}", args.problem.display());
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(4)
        }
    }
}
