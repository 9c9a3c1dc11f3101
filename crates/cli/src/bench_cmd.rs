//! `hpom bench DIR... [--timeout S]`: the planner over benchmark folders.
//!
//! Each folder holds `domain.pddl` and problems `pNN.pddl` (a `domain-pNN.pddl` beside a
//! problem is its own domain, as in the IPC sets). Each problem runs as `hpom plan` in a
//! process of its own, one at a time, as a user would run it: the wall time is the
//! command's, nothing one problem leaves behind (memory, threads) weighs on the next, and
//! a crash is that problem's result. Each printed plan is validated again from its text. The
//! table gives, per problem, the result, the time to the first plan, the best value, the
//! planner's lower bound on the makespan and the gap `(value - bound) / value` (where the
//! value is the makespan), when the best plan was found, the wall time and the validator's
//! verdict; totals per folder (with the mean gap) and overall close it.

use crate::pddl_cmd::{load_domain, load_problem};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

/// Arguments of `hpom bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Benchmark folders (each with domain.pddl and pNN.pddl problems).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Wall-clock limit per problem, in seconds.
    #[arg(long, default_value_t = 60.0, value_parser = crate::input::positive_seconds)]
    timeout: f64,
    /// Stop each problem at its first plan.
    #[arg(long)]
    first: bool,
    /// Search threads per problem (default: as `hpom plan`, the cores up to 4). A list
    /// (`--threads 1,2`) runs each problem with each count in turn and says, per folder,
    /// where more threads did worse than fewer.
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(usize))]
    threads: Vec<usize>,
}

/// What one `hpom plan` run printed.
struct Outcome {
    /// `solved`, `unsolvable`, `timeout`, `memory`, `bad-input`, or `error`.
    result: &'static str,
    /// The plan printed on stdout, if any.
    plan: String,
    /// Seconds to the first and to the best plan, from its stderr.
    first: Option<f64>,
    best_at: Option<f64>,
    /// The lower bound on the makespan from the summary line, if the planner told one.
    bound: Option<f64>,
    /// Wall seconds of the whole command.
    wall: f64,
}

/// Runs `hpom plan` on one problem, as a child process, with `threads` search threads
/// (`None`: its default).
fn plan_one(domain: &Path, problem: &Path, args: &BenchArgs, threads: Option<usize>) -> Outcome {
    let start = Instant::now();
    let mut cmd = match std::env::current_exe() {
        Ok(exe) => Command::new(exe),
        Err(_) => Command::new("hpom"),
    };
    cmd.arg("plan")
        .arg(domain)
        .arg(problem)
        .args(["--timeout", &args.timeout.to_string()]);
    if args.first {
        cmd.arg("--first");
    }
    if let Some(n) = threads {
        cmd.args(["--threads", &n.to_string()]);
    }
    let out = match cmd.output() {
        Ok(o) => o,
        Err(_) => {
            return Outcome {
                result: "error",
                plan: String::new(),
                first: None,
                best_at: None,
                bound: None,
                wall: start.elapsed().as_secs_f64(),
            };
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&out.stderr);
    // "; plan with value V (N steps) after T s, ..."
    let times: Vec<f64> = err
        .lines()
        .filter_map(|l| l.strip_prefix("; plan with value "))
        .filter_map(|l| l.split(" after ").nth(1))
        .filter_map(|l| l.split(' ').next())
        .filter_map(|t| t.parse().ok())
        .collect();
    // "; best value V, N steps, T s (why), lower bound B, gap G %"
    let bound = err
        .lines()
        .filter(|l| l.starts_with("; best value "))
        .filter_map(|l| l.split(", lower bound ").nth(1))
        .filter_map(|l| l.split(',').next())
        .find_map(|b| b.trim().parse().ok());
    let result = match out.status.code() {
        Some(0) => "solved",
        Some(1) => "unsolvable",
        Some(2) => "bad-input",
        Some(3) if err.contains("memory limit") => "memory",
        Some(3) => "timeout",
        _ => "error",
    };
    Outcome {
        result,
        plan: String::from_utf8_lossy(&out.stdout).into_owned(),
        first: times.first().copied(),
        best_at: times.last().copied(),
        bound,
        wall,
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

/// What one folder's rows add up to.
#[derive(Default)]
struct Tally {
    solved: usize,
    valid: usize,
    firsts: Vec<f64>,
    gaps: Vec<f64>,
}

/// Prints the row of one run of one problem and counts it; the validated value of its plan,
/// if any.
fn row(
    label: &str,
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    o: &Outcome,
    tally: &mut Tally,
) -> Option<f64> {
    if o.result != "solved" {
        outln!(
            "{label:<48} {:<8} {:>9} {:>12} {:>12} {:>6} {:>9} {:>9.3}",
            o.result,
            "-",
            "-",
            "-",
            "-",
            "-",
            o.wall
        );
        return None;
    }
    tally.solved += 1;
    let report = pddl::parse_plan(&o.plan)
        .ok()
        .map(|p| validate::validate(domain, problem, &p, &validate::Options::default()));
    let ok = report.as_ref().is_some_and(|r| r.valid);
    if ok {
        tally.valid += 1;
    }
    let value = report.and_then(|r| r.value).unwrap_or(f64::NAN);
    let first = o.first.unwrap_or(o.wall);
    tally.firsts.push(first);
    let gap = o
        .bound
        .filter(|_| value.is_finite() && value > 0.0)
        .map(|b| 100.0 * (value - b).max(0.0) / value);
    tally.gaps.extend(gap);
    outln!(
        "{label:<48} {:<8} {first:>9.3} {value:>12.3} {:>12} {:>6} {:>9.3} {:>9.3} {:>6}",
        "solved",
        o.bound.map_or("-".into(), |b| format!("{b:.3}")),
        gap.map_or("-".into(), |g| format!("{g:.1}")),
        o.best_at.unwrap_or(first),
        o.wall,
        if ok { "yes" } else { "NO" }
    );
    (ok && value.is_finite()).then_some(value)
}

/// Whether `more` (the value with more threads) is worse than `fewer`'s, for a metric
/// maximised or not; no plan is worse than any.
fn worse(more: Option<f64>, fewer: Option<f64>, maximize: bool) -> bool {
    const SLACK: f64 = 1e-6;
    match (more, fewer) {
        (None, Some(_)) => true,
        (Some(m), Some(f)) if maximize => m < f - SLACK * f.abs().max(1.0),
        (Some(m), Some(f)) => m > f + SLACK * f.abs().max(1.0),
        _ => false,
    }
}

/// Runs `hpom bench`; exit 0 when every plan produced validated, 2 on unreadable folders.
pub fn run(args: BenchArgs) -> ExitCode {
    outln!(
        "{:<48} {:<8} {:>9} {:>12} {:>12} {:>6} {:>9} {:>9} {:>6}",
        "problem",
        "result",
        "first s",
        "value",
        "bound",
        "gap %",
        "best s",
        "wall s",
        "valid"
    );
    let counts: Vec<Option<usize>> = if args.threads.is_empty() {
        vec![None]
    } else {
        args.threads.iter().copied().map(Some).collect()
    };
    let (mut all_total, mut all_solved, mut all_valid) = (0, 0, 0);
    let mut bad_input = false;
    for dir in &args.dirs {
        let list = problems(dir);
        if list.is_empty() {
            eprintln!("{}: no problems (pNN.pddl) found", dir.display());
            bad_input = true;
            continue;
        }
        let mut tally = Tally::default();
        // Where a thread count did worse than the one before it in the list.
        let mut losses: Vec<String> = Vec::new();
        for (dpath, ppath) in &list {
            let name = format!(
                "{}/{}",
                dir.file_name().and_then(|n| n.to_str()).unwrap_or("?"),
                ppath.file_name().and_then(|n| n.to_str()).unwrap_or("?")
            );
            let Some((_, domain)) = load_domain(dpath) else {
                outln!("{name:<48} {:<8}", "bad-input");
                continue;
            };
            let Some(problem) = load_problem(ppath, &domain) else {
                outln!("{name:<48} {:<8}", "bad-input");
                continue;
            };
            let maximize = problem
                .metric
                .as_ref()
                .is_some_and(|m| m.optimization == pddl::Optimization::Maximize);
            let mut previous: Option<(usize, Option<f64>)> = None;
            for &threads in &counts {
                let label = match threads {
                    Some(n) if counts.len() > 1 => format!("{name} [{n}t]"),
                    _ => name.clone(),
                };
                let o = plan_one(dpath, ppath, &args, threads);
                let value = row(&label, &domain, &problem, &o, &mut tally);
                if let (Some((n, before)), Some(now)) = (previous, threads)
                    && now > n
                    && worse(value, before, maximize)
                {
                    let show = |v: Option<f64>| v.map_or("none".into(), |v| format!("{v:.3}"));
                    losses.push(format!(
                        "{name} ({n}t {}, {now}t {})",
                        show(before),
                        show(value)
                    ));
                }
                previous = threads.map(|n| (n, value));
            }
        }
        let mean_gap = (!tally.gaps.is_empty())
            .then(|| tally.gaps.iter().sum::<f64>() / tally.gaps.len() as f64);
        let runs = list.len() * counts.len();
        outln!(
            "{:<48} solved {}/{runs} valid {}/{} median first plan {} mean gap {}",
            format!("total {}", dir.display()),
            tally.solved,
            tally.valid,
            tally.solved,
            median(tally.firsts).map_or("-".into(), |m| format!("{m:.3} s")),
            mean_gap.map_or("-".into(), |g| format!("{g:.1} %"))
        );
        if counts.len() > 1 {
            outln!(
                "{:<48} more threads worse on {} of {}{}{}",
                format!("threads {}", dir.display()),
                losses.len(),
                list.len(),
                if losses.is_empty() { "" } else { ": " },
                losses.join(", ")
            );
        }
        all_total += runs;
        all_solved += tally.solved;
        all_valid += tally.valid;
    }
    outln!("overall solved {all_solved}/{all_total} valid {all_valid}/{all_solved}");
    if bad_input {
        ExitCode::from(2)
    } else if all_valid == all_solved {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
