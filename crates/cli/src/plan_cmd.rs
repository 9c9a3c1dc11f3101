//! `hpom plan DOMAIN PROBLEM [--timeout S] [--first] [--memory MB] [--threads N]
//! [--planner NAME | --portfolio A,B] [--planners FILE]`.

use crate::pddl_cmd::{load_domain, load_problem};
use planner::search::{Progress, Stop};
use planner::{Observer, SolveOptions, Solved};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

/// Arguments of `hpom plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// The domain file.
    domain: PathBuf,
    /// The problem file.
    problem: PathBuf,
    /// Wall-clock limit in seconds; the best plan found by then is printed.
    #[arg(long, default_value_t = 60.0, value_parser = crate::input::positive_seconds)]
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
    /// Search threads: different search configurations at once, sharing the best plan.
    /// Default: the machine's cores, at most 4. `--threads 1` is deterministic.
    #[arg(long)]
    threads: Option<usize>,
    /// Plan with this planner: `hpom` (ours, the default) or an entry of the planners file.
    /// An outside planner's plan is printed only if it validates.
    #[arg(long, conflicts_with = "portfolio")]
    planner: Option<String>,
    /// Run these planners at once (comma-separated, `hpom` for ours) and print the best
    /// validated plan; each one's outcome goes to stderr.
    #[arg(long, value_name = "A,B")]
    portfolio: Option<String>,
    /// The planners file (`planners.toml`; its form is in `config/planners.toml`).
    #[arg(long, env = "HPOM_PLANNERS", default_value = "planners.toml")]
    planners: PathBuf,
}

/// The default number of search threads: the cores, at most 4 (the improvement phase has at
/// most four configurations to share out).
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(4))
}

struct Clock {
    start: Instant,
    limit: Duration,
    memory: usize,
    /// The most heap seen at a check.
    peak: Arc<AtomicUsize>,
    verbose: bool,
    last_report: Instant,
    /// The best plan so far, for the watchdog.
    best: Arc<Mutex<Option<(pddl::Plan, f64)>>>,
    /// The planner's lower bound on the makespan, once told.
    bound: Arc<Mutex<Option<f64>>>,
}

impl Observer for Clock {
    fn check(&mut self, p: &Progress) -> Option<Stop> {
        let heap = crate::heap::in_use();
        self.peak.fetch_max(heap, Ordering::Relaxed);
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

    fn bound_known(&mut self, bound: &planner::MakespanBound) {
        if self.verbose {
            eprintln!(
                "; makespan lower bound {:.3} (a chain of {} steps), after {:.3} s",
                bound.makespan,
                bound.chain,
                self.start.elapsed().as_secs_f64()
            );
        }
        if let Ok(mut b) = self.bound.lock() {
            *b = Some(bound.makespan);
        }
    }

    fn plan_found(&mut self, plan: &pddl::Plan, value: f64, progress: &Progress) {
        eprintln!(
            "; plan with value {value:.3} ({} steps) after {:.3} s, {} states expanded",
            plan.steps.len(),
            self.start.elapsed().as_secs_f64(),
            progress.expanded
        );
        if let Ok(mut b) = self.best.lock() {
            *b = Some((plan.clone(), value));
        }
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

/// How much of the time limit the search leaves for the planner's own ending (slack
/// removal, validation, freeing its states): 5 %, at most this.
const ENDING: Duration = Duration::from_millis(200);

/// Runs `hpom plan`: exit 0 solved, 1 unsolvable, 2 bad input, 3 limit reached without a plan.
pub fn run(args: PlanArgs) -> ExitCode {
    let start = Instant::now();
    let Some((_, domain)) = load_domain(&args.domain) else {
        return ExitCode::from(2);
    };
    let Some(problem) = load_problem(&args.problem, &domain) else {
        return ExitCode::from(2);
    };
    if args.threads == Some(0) {
        eprintln!("--threads must be at least 1");
        return ExitCode::from(2);
    }
    let names = match (&args.planner, &args.portfolio) {
        (Some(p), _) => vec![p.trim().to_string()],
        (None, Some(list)) => portfolio::parse_names(list),
        (None, None) => vec![portfolio::OURS.to_string()],
    };
    if names != [portfolio::OURS] {
        return run_portfolio(&args, &names, &domain, &problem);
    }
    let options = solve_options(&args);
    // The user's limit is wall clock for the whole command. The search stops a little
    // before it; a watchdog prints the best plan at the limit itself if the planner has not
    // returned by then (one expansion can stall, e.g. a hash table doubling at millions of
    // states, and freeing gigabytes of states takes seconds).
    let limit = Duration::from_secs_f64(args.timeout);
    let search_limit = limit.saturating_sub(ENDING.min(limit.mul_f64(0.05)));
    let best = Arc::new(Mutex::new(None));
    let bound = Arc::new(Mutex::new(None));
    let peak = Arc::new(AtomicUsize::new(0));
    let mut clock = Clock {
        start,
        limit: search_limit,
        memory: options.search.memory_limit,
        peak: peak.clone(),
        verbose: args.verbose,
        last_report: start,
        best: best.clone(),
        bound: bound.clone(),
    };
    let (tx, rx) = mpsc::channel();
    let solver = std::thread::Builder::new()
        .name("planner".into())
        .stack_size(64 << 20)
        .spawn(move || {
            let r = planner::solve(&domain, &problem, &options, &mut clock);
            let _ = tx.send(r);
        });
    if let Err(e) = solver {
        eprintln!("cannot start the planner thread: {e}");
        return ExitCode::from(4);
    }
    match wait_for_the_planner(&rx, start, limit, &best, &bound) {
        Ok(result) => report(result, &args, start, &peak, &bound),
        Err(code) => code,
    }
}

/// The planner's options from the command line.
fn solve_options(args: &PlanArgs) -> SolveOptions {
    let mut options = SolveOptions {
        threads: args.threads.unwrap_or_else(default_threads),
        ..SolveOptions::default()
    };
    options.search.first_only = args.first;
    options.search.memory_limit = args.memory.saturating_mul(1 << 20);
    options
}

/// What the planner returned by the limit. Past it, the best plan so far is printed and the
/// process exits without waiting for the planner; a planner thread that died is exit 4.
fn wait_for_the_planner(
    rx: &mpsc::Receiver<Result<Solved, planner::SolveError>>,
    start: Instant,
    limit: Duration,
    best: &Mutex<Option<(pddl::Plan, f64)>>,
    bound: &Mutex<Option<f64>>,
) -> Result<Result<Solved, planner::SolveError>, ExitCode> {
    let waited = limit.saturating_sub(start.elapsed());
    match rx.recv_timeout(waited) {
        Ok(r) => Ok(r),
        Err(mpsc::RecvTimeoutError::Timeout) => {
            // The planner is still busy after the limit: print what it found and leave
            // without waiting for it.
            let code = match best.lock().ok().and_then(|b| b.clone()) {
                Some((plan, value)) => {
                    out!("{plan}");
                    eprintln!(
                        "; best value {value:.3}, {} steps, {:.3} s (time limit){}",
                        plan.steps.len(),
                        start.elapsed().as_secs_f64(),
                        gap_note(value, bound)
                    );
                    0
                }
                None => {
                    eprintln!(
                        "no plan found within the time limit ({:.3} s)",
                        start.elapsed().as_secs_f64()
                    );
                    3
                }
            };
            let _ = std::io::stdout().flush();
            std::process::exit(code);
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            eprintln!("the planner thread failed");
            Err(ExitCode::from(4))
        }
    }
}

/// `, lower bound B, gap G %` for the summary line, when the planner told a makespan bound
/// (the value is then the makespan); the gap is `(value - bound) / value`.
fn gap_note(value: f64, bound: &Mutex<Option<f64>>) -> String {
    match bound.lock().ok().and_then(|b| *b) {
        Some(b) => {
            let gap = if value > 0.0 {
                100.0 * (value - b).max(0.0) / value
            } else {
                0.0
            };
            format!(", lower bound {b:.3}, gap {gap:.1} %")
        }
        None => String::new(),
    }
}

/// Prints the planner's result (the plan on stdout, the summary on stderr) and its exit
/// code.
fn report(
    result: Result<Solved, planner::SolveError>,
    args: &PlanArgs,
    start: Instant,
    peak: &AtomicUsize,
    bound: &Mutex<Option<f64>>,
) -> ExitCode {
    match result {
        Ok(Solved::Plan { best, stopped }) => {
            out!("{}", best.plan);
            let why = stopped.map_or(
                "search space exhausted or lower bound met".to_string(),
                |s| limit_name(s).to_string(),
            );
            eprintln!(
                "; best value {:.3}, {} steps, {:.3} s ({why}){}",
                best.value,
                best.plan.steps.len(),
                start.elapsed().as_secs_f64(),
                gap_note(best.value, bound)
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
                peak.load(Ordering::Relaxed) >> 20,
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

/// `--planner NAME` (an outside one) or `--portfolio A,B`: every member at once, the best
/// validated plan on stdout, each member's outcome on stderr.
fn run_portfolio(
    args: &PlanArgs,
    names: &[String],
    domain: &pddl::Domain,
    problem: &pddl::Problem,
) -> ExitCode {
    // Only `hpom` needs no planners file.
    let file = if names.iter().all(|n| n == portfolio::OURS) {
        portfolio::PlannersFile::default()
    } else {
        match portfolio::PlannersFile::load(&args.planners) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        }
    };
    let texts = crate::input::read(&args.domain)
        .and_then(|d| crate::input::read(&args.problem).map(|p| (d, p)));
    let (dsrc, psrc) = match texts {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let task = portfolio::Task {
        domain,
        problem,
        domain_text: &dsrc.text,
        problem_text: &psrc.text,
    };
    let limits = portfolio::Limits {
        timeout: Duration::from_secs_f64(args.timeout),
        cancel: Arc::new(std::sync::atomic::AtomicBool::new(false)),
        first_only: args.first,
        memory_bytes: args.memory.saturating_mul(1 << 20),
    };
    let env = |v: &str| std::env::var(v).ok();
    let outcome = match portfolio::solve(&file, names, &task, &limits, &env, &mut || false) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    for m in &outcome.members {
        eprintln!(
            "; planner {}: {} ({:.3} s)",
            m.name,
            m.verdict.summary(),
            m.elapsed_seconds
        );
        for r in &m.rejected {
            eprintln!(";   rejected (its fault): {r}");
        }
    }
    match outcome.best() {
        Some(best) => {
            if let Some(plan) = &best.plan {
                out!("{plan}");
            }
            eprintln!("; best: {} ({})", best.name, best.verdict.summary());
            ExitCode::SUCCESS
        }
        None if outcome.unsolvable() => {
            eprintln!("unsolvable: no planner found a plan and one says none exists");
            ExitCode::from(1)
        }
        None => {
            eprintln!(
                "no valid plan within the time limit ({:.3} s)",
                args.timeout
            );
            ExitCode::from(3)
        }
    }
}
