//! Outside planners and portfolios: `hpom plan --planner NAME`, `--portfolio A,B`, and the
//! `planner` / `portfolio` limits of the service's planning runs.
//!
//! Planners are described by a file (`planners.toml`, [`config`]; the example is
//! `config/planners.toml`) and run as child processes in their own process group, in a fresh
//! folder, killed with the group at the limit or on cancellation. Nothing unvalidated
//! leaves: every plan is parsed and checked with crate `validate`, and a malformed or invalid
//! plan is that planner's fault ([`Verdict`]). The best validated plan wins (by the metric,
//! else by makespan; ties to the member listed first).
//!
//! Design: docs/design/portfolio.md

pub mod config;
mod run;

pub use config::{
    ConfigError, ExitMeaning, OURS, PlanSource, PlannerSpec, PlannersFile, Quirk, expand,
};
pub use run::{apply_quirks, find_plan_files};

use planner::search::{Progress, Stop};
use planner::{Observer, SolveOptions, Solved};
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The task to plan: the parsed files (for validation and our planner) and their texts
/// (written for outside planners).
pub struct Task<'a> {
    /// The domain.
    pub domain: &'a pddl::Domain,
    /// The problem.
    pub problem: &'a pddl::Problem,
    /// The domain's text.
    pub domain_text: &'a str,
    /// The problem's text.
    pub problem_text: &'a str,
}

/// Limits shared by every member of a run.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Wall clock for the whole run.
    pub timeout: Duration,
    /// Set to stop every member at once (outside ones are killed).
    pub cancel: Arc<AtomicBool>,
    /// Our planner: stop at its first plan.
    pub first_only: bool,
    /// Our planner: memory for its search, in bytes.
    pub memory_bytes: usize,
}

/// What became of one member.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum Verdict {
    /// A plan that validated; `value` is what the portfolio compares.
    Valid {
        /// The metric, or the makespan without one.
        value: f64,
        /// The validator's makespan.
        makespan: f64,
    },
    /// A plan that parses but fails validation: the validator's reason.
    Invalid {
        /// The first failing happening and why.
        reason: String,
    },
    /// Output that is not a plan (does not parse, or no plan where the exit code said so).
    Malformed {
        /// What is wrong, with line and column for parse faults.
        reason: String,
    },
    /// Killed at the time limit without a plan.
    Timeout,
    /// Stopped without a plan, by its own limit or giving up (its exit code said so).
    NoPlan {
        /// What it said.
        reason: String,
    },
    /// It proved (or says it proved) that no plan exists.
    Unsolvable {
        /// Why, where known.
        reason: String,
    },
    /// Died with an unlisted exit code, by a signal, or could not be started.
    Crashed {
        /// The exit code, if it exited.
        exit_code: Option<i32>,
        /// What happened (the end of its standard error, the signal, the start failure).
        reason: String,
    },
    /// Stopped by cancellation.
    Cancelled,
}

impl Verdict {
    /// One line for people: `valid, value 86.001`, `invalid: ...`.
    pub fn summary(&self) -> String {
        match self {
            Verdict::Valid { value, makespan } => {
                format!("valid, value {value:.3}, makespan {makespan:.3}")
            }
            Verdict::Invalid { reason } => format!("invalid plan (its fault): {reason}"),
            Verdict::Malformed { reason } => format!("malformed plan (its fault): {reason}"),
            Verdict::Timeout => "time limit reached without a plan".into(),
            Verdict::NoPlan { reason } => format!("no plan: {reason}"),
            Verdict::Unsolvable { reason } => format!("unsolvable: {reason}"),
            Verdict::Crashed { exit_code, reason } => match exit_code {
                Some(c) => format!("crashed with exit code {c}: {reason}"),
                None => format!("crashed: {reason}"),
            },
            Verdict::Cancelled => "cancelled".into(),
        }
    }
}

/// One member's result.
#[derive(Clone, Debug, Serialize)]
pub struct Member {
    /// Its name (`hpom` or an entry of the planners file).
    pub name: String,
    /// What became of it.
    #[serde(flatten)]
    pub verdict: Verdict,
    /// Its best valid plan (with `Valid`).
    #[serde(skip)]
    pub plan: Option<pddl::Plan>,
    /// Plans of it that were rejected although it has a valid one (anytime planners), with
    /// why: still its fault, reported, never used.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rejected: Vec<String>,
    /// Its exit code (outside planners that exited).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exit_code: Option<i32>,
    /// Wall-clock seconds it ran.
    pub elapsed_seconds: f64,
}

/// The result of a portfolio run.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    /// Every member, in the order asked.
    pub members: Vec<Member>,
    /// The index of the winner in `members`, if any plan validated.
    pub winner: Option<usize>,
}

impl Outcome {
    /// The winning member.
    pub fn best(&self) -> Option<&Member> {
        self.winner.and_then(|i| self.members.get(i))
    }

    /// Whether a member proved the problem unsolvable and none found a plan.
    pub fn unsolvable(&self) -> bool {
        self.winner.is_none()
            && self
                .members
                .iter()
                .any(|m| matches!(m.verdict, Verdict::Unsolvable { .. }))
    }
}

/// A fault that prevents the run itself.
#[derive(Debug, thiserror::Error)]
pub enum PortfolioError {
    /// The planners file or a name.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// No members.
    #[error("the portfolio is empty")]
    Empty,
    /// A name given twice.
    #[error("planner '{0}' is named twice in the portfolio")]
    Repeated(String),
    /// The run's folder could not be made.
    #[error("cannot make a folder for the run: {0}")]
    Folder(std::io::Error),
}

/// Splits `A,B` into names (trimmed, empty parts dropped).
pub fn parse_names(list: &str) -> Vec<String> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect()
}

/// The value to compare and whether smaller is better: the metric in its direction when
/// the problem has one, else the makespan.
fn judge(problem: &pddl::Problem, report: &validate::Report) -> f64 {
    match (&problem.metric, report.value) {
        (Some(_), Some(v)) => v,
        _ => report.makespan,
    }
}

fn maximize(problem: &pddl::Problem) -> bool {
    problem
        .metric
        .as_ref()
        .is_some_and(|m| m.optimization == pddl::Optimization::Maximize)
}

/// Validates one plan text; `Ok((plan, value, makespan))` or the verdict against it.
pub fn check_plan_text(task: &Task<'_>, text: &str) -> Result<(pddl::Plan, f64, f64), Verdict> {
    let plan = pddl::parse_plan(text).map_err(|e| Verdict::Malformed {
        reason: e.render("plan", text).trim_end().replace('\n', "; "),
    })?;
    if plan.steps.is_empty() {
        return Err(Verdict::Malformed {
            reason: "the plan has no steps".into(),
        });
    }
    let report = validate::validate(
        task.domain,
        task.problem,
        &plan,
        &validate::Options::default(),
    );
    if !report.valid {
        return Err(Verdict::Invalid {
            reason: report
                .failure
                .map_or_else(|| "rejected".to_string(), |f| f.to_string()),
        });
    }
    let value = judge(task.problem, &report);
    Ok((plan, value, report.makespan))
}

/// Runs the named planners at once and picks the best validated plan. `file` defines the
/// outside ones (`hpom` is ours); `env` looks up `${VAR}` in their commands; `stop` is
/// asked about every 10 ms on the calling thread while they run, and `true` cancels them
/// all (a client's cancellation, a server shutdown, a session's observer).
pub fn solve(
    file: &PlannersFile,
    names: &[String],
    task: &Task<'_>,
    limits: &Limits,
    env: &(dyn Fn(&str) -> Option<String> + Sync),
    stop: &mut dyn FnMut() -> bool,
) -> Result<Outcome, PortfolioError> {
    if names.is_empty() {
        return Err(PortfolioError::Empty);
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(PortfolioError::Repeated(n.clone()));
        }
    }
    file.check_names(names)?;
    // Commands are filled in before anything starts, so an unset variable is bad input.
    let dir = tempfile::Builder::new()
        .prefix("hpom-portfolio-")
        .tempdir()
        .map_err(PortfolioError::Folder)?;
    let mut jobs = Vec::new();
    for n in names {
        if n == OURS {
            jobs.push(None);
        } else if let Some(spec) = file.get(n) {
            let prepared = run::prepare(spec, task, dir.path(), limits.timeout, env)?;
            jobs.push(Some(prepared));
        }
    }
    let start = Instant::now();
    let members: Vec<Member> = std::thread::scope(|s| {
        let handles: Vec<_> = jobs
            .into_iter()
            .zip(names)
            .map(|(job, name)| {
                let builder = std::thread::Builder::new()
                    .name(format!("member-{name}"))
                    .stack_size(64 << 20);
                let name = name.clone();
                let spawned = builder.spawn_scoped(s, move || match job {
                    None => ours(task, limits, start),
                    Some(p) => run::run(p, task, limits, start),
                });
                (name, spawned)
            })
            .collect();
        loop {
            let done = handles
                .iter()
                .all(|(_, h)| h.as_ref().map_or(true, |h| h.is_finished()));
            if done {
                break;
            }
            if !limits.cancel.load(Ordering::Relaxed) && stop() {
                limits.cancel.store(true, Ordering::Relaxed);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        handles
            .into_iter()
            .map(|(name, h)| {
                let crashed = |reason: String| Member {
                    name: name.clone(),
                    verdict: Verdict::Crashed {
                        exit_code: None,
                        reason,
                    },
                    plan: None,
                    rejected: Vec::new(),
                    exit_code: None,
                    elapsed_seconds: start.elapsed().as_secs_f64(),
                };
                match h {
                    Ok(h) => h
                        .join()
                        .unwrap_or_else(|_| crashed("its thread panicked".into())),
                    Err(e) => crashed(format!("cannot start its thread: {e}")),
                }
            })
            .collect()
    });
    let maximize = maximize(task.problem);
    let mut winner: Option<(usize, f64)> = None;
    for (i, m) in members.iter().enumerate() {
        if let Verdict::Valid { value, .. } = m.verdict {
            let better = match winner {
                None => true,
                Some((_, b)) if maximize => value > b,
                Some((_, b)) => value < b,
            };
            if better {
                winner = Some((i, value));
            }
        }
    }
    Ok(Outcome {
        members,
        winner: winner.map(|(i, _)| i),
    })
}

/// How much of the limit our planner leaves for its own ending (slack removal, the last
/// validation): 5 %, at most 200 ms, as `hpom plan` does.
fn ending(limit: Duration) -> Duration {
    Duration::from_millis(200).min(limit.mul_f64(0.05))
}

struct OursObserver {
    start: Instant,
    limit: Duration,
    cancel: Arc<AtomicBool>,
}

impl Observer for OursObserver {
    fn check(&mut self, _: &Progress) -> Option<Stop> {
        if self.cancel.load(Ordering::Relaxed) {
            return Some(Stop::Cancelled);
        }
        (self.start.elapsed() >= self.limit).then_some(Stop::Timeout)
    }

    fn budget_used(&self) -> Option<f64> {
        Some(self.start.elapsed().as_secs_f64() / self.limit.as_secs_f64().max(1e-9))
    }
}

fn ours(task: &Task<'_>, limits: &Limits, start: Instant) -> Member {
    let mut options = SolveOptions::default();
    options.search.first_only = limits.first_only;
    options.search.memory_limit = limits.memory_bytes;
    let mut observer = OursObserver {
        start,
        limit: limits.timeout.saturating_sub(ending(limits.timeout)),
        cancel: limits.cancel.clone(),
    };
    let solved = planner::solve(task.domain, task.problem, &options, &mut observer);
    let mut member = Member {
        name: OURS.into(),
        verdict: Verdict::Timeout,
        plan: None,
        rejected: Vec::new(),
        exit_code: None,
        elapsed_seconds: 0.0,
    };
    member.verdict = match solved {
        // Our plans go through the same check as everyone's: the text as printed.
        Ok(Solved::Plan { best, .. }) => match check_plan_text(task, &best.plan.to_string()) {
            Ok((plan, value, makespan)) => {
                member.plan = Some(plan);
                Verdict::Valid { value, makespan }
            }
            Err(v) => v,
        },
        Ok(Solved::Unsolvable(reason)) => Verdict::Unsolvable { reason },
        Ok(Solved::Stopped(Stop::Cancelled)) => Verdict::Cancelled,
        Ok(Solved::Stopped(Stop::Timeout)) => Verdict::Timeout,
        Ok(Solved::Stopped(s)) => Verdict::NoPlan {
            reason: format!("stopped by its {s:?} limit"),
        },
        Err(e) => Verdict::Crashed {
            exit_code: None,
            reason: e.to_string(),
        },
    };
    member.elapsed_seconds = start.elapsed().as_secs_f64();
    member
}
