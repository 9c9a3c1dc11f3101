//! Session stage 6 with outside planners: a job's `planner` / `portfolio` limits turn into
//! an [`hpom::solve::TaskSolver`] over the server's planners file. Kept apart from the
//! session runner, which only plugs it in.

use crate::limits::PlanLimits;
use planner::search::{Progress, Stop};
use planner::{Found, Observer, SolveOptions, Solved};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Stage 6's solver for a job whose limits name outside planners.
pub struct StageSolver {
    planners: Arc<portfolio::PlannersFile>,
    names: Vec<String>,
    timeout: Duration,
}

/// The solver for `limits`, or `None` when they name only hpom's planner.
pub fn stage_solver(
    limits: &PlanLimits,
    planners: &Arc<portfolio::PlannersFile>,
) -> Option<StageSolver> {
    let names = limits.planner_names();
    (names != [portfolio::OURS]).then(|| StageSolver {
        planners: planners.clone(),
        names,
        timeout: Duration::from_secs_f64(limits.timeout_seconds.max(0.001)),
    })
}

impl hpom::solve::TaskSolver for StageSolver {
    fn solve(
        &self,
        domain: &pddl::Domain,
        problem: &pddl::Problem,
        files: &hpom::construct::ProblemFiles,
        options: &SolveOptions,
        observer: &mut dyn Observer,
    ) -> Result<Solved, String> {
        let task = portfolio::Task {
            domain,
            problem,
            domain_text: &files.standard_domain,
            problem_text: &files.standard_problem,
        };
        let limits = portfolio::Limits {
            timeout: self.timeout,
            cancel: Arc::new(AtomicBool::new(false)),
            first_only: options.search.first_only,
            memory_bytes: options.search.memory_limit,
        };
        // The members keep the time limit themselves; the observer is asked only whether
        // the session was cancelled or the server is stopping.
        let mut cancelled = false;
        let mut stop = || {
            cancelled = matches!(observer.check(&Progress::default()), Some(Stop::Cancelled));
            cancelled
        };
        let env = |v: &str| std::env::var(v).ok();
        let outcome =
            portfolio::solve(&self.planners, &self.names, &task, &limits, &env, &mut stop)
                .map_err(|e| e.to_string())?;
        let summary: Vec<String> = outcome
            .members
            .iter()
            .map(|m| format!("{}: {}", m.name, m.verdict.summary()))
            .collect();
        tracing::info!(members = %summary.join("; "), "stage 6 portfolio");
        if let Some(best) = outcome.best()
            && let (Some(plan), portfolio::Verdict::Valid { value, .. }) =
                (&best.plan, &best.verdict)
        {
            return Ok(Solved::Plan {
                best: Found {
                    plan: plan.clone(),
                    value: *value,
                },
                stopped: None,
            });
        }
        if cancelled {
            return Ok(Solved::Stopped(Stop::Cancelled));
        }
        if outcome.unsolvable() {
            return Ok(Solved::Unsolvable(format!(
                "no planner found a plan and one says none exists ({})",
                summary.join("; ")
            )));
        }
        Err(format!(
            "no planner of {} found a valid plan: {}",
            self.names.join(","),
            summary.join("; ")
        ))
    }
}
