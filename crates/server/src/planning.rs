//! Planning runs: the bounded worker pool that solves them off the request path.
//!
//! A run is a row of the store (the durable queue, shared by every server on the database),
//! claimed by [`crate::work`] when one of `solvers` permits is free and solved on a solver
//! thread ([`crate::solver_thread`]) under a lease renewed every heartbeat. Progress is stored
//! about once a second (`progress` events), improved plans as `plan_found`. A cancellation
//! is recorded in the store, so it reaches the server solving the run; at shutdown the run
//! goes back to the queue.
//!
//! Design: docs/design/server.md (planning runs)

use crate::config::Config;
use crate::events::EventHub;
use crate::work::Claims;
use planner::search::{Progress, Stop};
use planner::{Observer, SolveError, SolveOptions, Solved};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use store::{EventStream, NewEvent, PlanningRun, RunFinish, RunId, RunStatus, Store};
use tokio::sync::{Semaphore, mpsc};
use tokio_util::sync::CancellationToken;
use tokio_util::task::TaskTracker;
use utoipa::ToSchema;

/// Limits of one solve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanLimits {
    /// Wall-clock limit in seconds (default 10; at most the server's `--max-plan-seconds`).
    /// The best plan found by then is the result.
    #[serde(default = "default_timeout")]
    // The maximum is the server's `--max-plan-seconds`: `openapi::document` writes it.
    #[schema(default = 10.0, exclusive_minimum = 0.0)]
    pub timeout_seconds: f64,
    /// Stop at the first plan instead of improving it until the limit.
    #[serde(default)]
    pub first_only: bool,
    /// Memory for stored search states, in MiB (default 1024, from 16 to 16384).
    #[serde(
        default = "default_memory",
        deserialize_with = "crate::extract::integer"
    )]
    #[schema(default = 1024, minimum = 16, maximum = 16384)]
    pub memory_mib: u64,
    /// Plan with this planner: `hpom` (ours, the default) or an entry of the server's
    /// planners file (`hpom serve --planners`). An outside plan is used only if it
    /// validates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<String>,
    /// Run these planners at once (`hpom` for ours) and keep the best validated plan; the
    /// result lists each one's outcome. Not with `planner`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub portfolio: Option<Vec<String>>,
}

fn default_timeout() -> f64 {
    10.0
}

fn default_memory() -> u64 {
    1024
}

impl Default for PlanLimits {
    fn default() -> Self {
        PlanLimits {
            timeout_seconds: default_timeout(),
            first_only: false,
            memory_mib: default_memory(),
            planner: None,
            portfolio: None,
        }
    }
}

impl PlanLimits {
    /// The planners to run: `planner`, or `portfolio`, or ours alone.
    pub fn planner_names(&self) -> Vec<String> {
        match (&self.planner, &self.portfolio) {
            (Some(p), _) => vec![p.clone()],
            (None, Some(list)) => list.clone(),
            (None, None) => vec![portfolio::OURS.to_string()],
        }
    }

    /// Checks `planner` and `portfolio` against the server's planners file.
    pub fn check_planners(
        &self,
        base: &str,
        planners: &portfolio::PlannersFile,
    ) -> Result<(), crate::error::ApiError> {
        let field = if self.planner.is_some() {
            "planner"
        } else {
            "portfolio"
        };
        let invalid = |message: String| {
            crate::error::ApiError::invalid_field(
                "invalid_limits",
                &format!("{base}/{field}"),
                message,
            )
        };
        if self.planner.is_some() && self.portfolio.is_some() {
            return Err(invalid("give planner or portfolio, not both".into()));
        }
        let names = self.planner_names();
        if names.is_empty() {
            return Err(invalid("the portfolio is empty".into()));
        }
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(invalid(format!("planner '{n}' is named twice")));
            }
        }
        planners
            .check_names(&names)
            .map_err(|e| invalid(e.to_string()))
    }

    /// Checks the ranges; the error names the field by its JSON pointer under `base`.
    pub fn check(&self, base: &str, max_seconds: f64) -> Result<(), crate::error::ApiError> {
        let t = self.timeout_seconds;
        if !(t.is_finite() && t > 0.0 && t <= max_seconds) {
            return Err(crate::error::ApiError::invalid_field(
                "invalid_limits",
                &format!("{base}/timeout_seconds"),
                format!("must be more than 0 and at most {max_seconds} seconds, found {t}"),
            ));
        }
        if !(16..=16384).contains(&self.memory_mib) {
            return Err(crate::error::ApiError::invalid_field(
                "invalid_limits",
                &format!("{base}/memory_mib"),
                format!("must be from 16 to 16384 MiB, found {}", self.memory_mib),
            ));
        }
        Ok(())
    }
}

/// What the solver thread tells its task.
enum Update {
    Progress(Value),
    PlanFound(Value),
}

/// How a solve ended, seen from the pool.
enum Outcome {
    /// Write this and tell the clients.
    Finished(RunFinish),
    /// The server is stopping: put the run back in the queue.
    Interrupted,
}

/// The worker pool.
pub struct Planner {
    store: Store,
    hub: EventHub,
    config: Arc<Config>,
    shutdown: CancellationToken,
    permits: Arc<Semaphore>,
    running: Mutex<HashMap<RunId, Arc<AtomicBool>>>,
    tracker: TaskTracker,
    claims: Claims,
}

/// The queue cannot take another run now.
#[derive(Debug, thiserror::Error)]
pub enum QueueFull {
    /// Too many runs wait.
    #[error("the planning queue is full ({0} runs waiting); try again later")]
    Full(i64),
    /// The queue cannot be read.
    #[error(transparent)]
    Store(#[from] store::StoreError),
}

impl Planner {
    /// A pool of `config.solvers` solvers, claiming work with `claims`.
    pub fn new(
        store: Store,
        hub: EventHub,
        config: Arc<Config>,
        shutdown: CancellationToken,
        claims: Claims,
    ) -> Self {
        Planner {
            permits: Arc::new(Semaphore::new(config.solvers.max(1))),
            store,
            hub,
            config,
            shutdown,
            running: Mutex::new(HashMap::new()),
            tracker: TaskTracker::new(),
            claims,
        }
    }

    /// The store the pool claims from.
    pub(crate) fn store(&self) -> &Store {
        &self.store
    }

    /// The server's shutdown token.
    pub(crate) fn shutdown_token(&self) -> CancellationToken {
        self.shutdown.clone()
    }

    /// The pool's solver permits and task tracker, shared with session stages
    /// ([`crate::sessions::SessionRunner`]): one bound for every automatic piece of work.
    pub(crate) fn pool(&self) -> (Arc<Semaphore>, TaskTracker) {
        (self.permits.clone(), self.tracker.clone())
    }

    /// Whether another run may be queued: fewer than `max_queued` wait, on every server.
    pub async fn has_room(&self) -> Result<(), QueueFull> {
        let waiting = self.store.queued_runs().await?;
        if waiting >= i64::try_from(self.config.max_queued).unwrap_or(i64::MAX) {
            Err(QueueFull::Full(waiting))
        } else {
            Ok(())
        }
    }

    /// How many runs wait for a solver (on every server sharing the database), and how many
    /// this server is solving.
    pub async fn load(&self) -> Result<(usize, usize), store::StoreError> {
        let running = self.running.lock().map_or(0, |m| m.len());
        let waiting = self.store.queued_runs().await?;
        Ok((usize::try_from(waiting).unwrap_or(0), running))
    }

    /// Says that a run was queued: the claim loop looks at once.
    pub fn wake(&self) {
        self.claims.wake.notify_one();
    }

    /// Asks the solver of a running run to stop (the store already records the request).
    pub fn cancel(&self, id: RunId) {
        if let Ok(map) = self.running.lock()
            && let Some(flag) = map.get(&id)
        {
            flag.store(true, Ordering::SeqCst);
        }
    }

    /// Stops taking runs and waits up to `grace` for the solves to stop (they are put back in
    /// the queue). The shutdown token must be cancelled first.
    pub async fn stop(&self, grace: Duration) {
        self.tracker.close();
        if tokio::time::timeout(grace, self.tracker.wait())
            .await
            .is_err()
        {
            tracing::warn!("planning runs still stopping after the grace period");
        }
    }

    /// Solves a run this server claimed, renewing its lease until the outcome is written.
    #[tracing::instrument(skip_all, fields(run = %run.id))]
    pub(crate) async fn solve(&self, run: PlanningRun) {
        let id = run.id;
        // The flag is in place before anyone can see the run running here, so a cancellation
        // that finds it running always reaches the solver.
        let flag = Arc::new(AtomicBool::new(false));
        if let Ok(mut map) = self.running.lock() {
            map.insert(id, flag.clone());
        }
        self.hub.notify(EventStream::Run(id));
        tracing::info!(attempt = run.attempts, "solving");
        let lost = AtomicBool::new(false);
        let outcome = tokio::select! {
            o = self.solve_running(run, flag.clone()) => o,
            _ = self.keep_lease(id, &flag, &lost) => Outcome::Interrupted,
        };
        if let Ok(mut map) = self.running.lock() {
            map.remove(&id);
        }
        if lost.load(Ordering::SeqCst) {
            tracing::warn!(
                "lease lost while solving (another server took the run); result dropped"
            );
            return;
        }
        let owner = &*self.claims.owner;
        let written = match outcome {
            Outcome::Finished(finish) => {
                tracing::info!(status = %finish.status, "finished");
                self.store.finish_run(id, owner, finish).await.map(|_| ())
            }
            Outcome::Interrupted => {
                tracing::info!("interrupted by shutdown; back in the queue");
                self.store
                    .requeue_run(
                        id,
                        owner,
                        "the server is shutting down; the run resumes at its next start or on another server",
                    )
                    .await
            }
        };
        if let Err(e) = written {
            tracing::error!(error = %e, "cannot write the run's outcome");
        }
        self.hub.notify(EventStream::Run(id));
    }

    /// Renews the lease on run `id` every heartbeat; never returns. Sets `flag` when a client
    /// cancelled the run (from any server) and also `lost` when the lease is lost.
    async fn keep_lease(&self, id: RunId, flag: &AtomicBool, lost: &AtomicBool) {
        let mut beat = tokio::time::interval(self.claims.heartbeat);
        beat.tick().await;
        loop {
            beat.tick().await;
            match self
                .store
                .renew_run(id, &self.claims.owner, self.claims.lease)
                .await
            {
                Ok(Some(cancel)) => {
                    if cancel {
                        flag.store(true, Ordering::SeqCst);
                    }
                }
                Ok(None) => {
                    lost.store(true, Ordering::SeqCst);
                    flag.store(true, Ordering::SeqCst);
                }
                Err(e) => tracing::warn!(error = %e, "cannot renew the run's lease"),
            }
        }
    }

    async fn solve_running(&self, run: PlanningRun, cancel: Arc<AtomicBool>) -> Outcome {
        let id = run.id;
        let limits: PlanLimits = match serde_json::from_value(run.limits.clone()) {
            Ok(l) => l,
            Err(e) => {
                return Outcome::Finished(error_finish(
                    "internal",
                    &format!("stored limits do not read back: {e}"),
                ));
            }
        };
        let (tx, mut rx) = mpsc::unbounded_channel();
        let shutdown = self.shutdown.clone();
        let interval = self.config.progress_interval;
        let planners = self.config.planners.clone();
        let blocking = crate::solver_thread::run(self.config.solver_nice, move || {
            if limits.planner_names() != [portfolio::OURS] {
                return solve_portfolio(&run, &limits, &planners, cancel, shutdown);
            }
            solve_blocking(&run, &limits, cancel, shutdown, interval, tx)
        });
        while let Some(update) = rx.recv().await {
            let stored = match update {
                Update::Progress(p) => self
                    .store
                    .record_progress(id, &self.claims.owner, p)
                    .await
                    .map(|_| ()),
                Update::PlanFound(p) => self
                    .store
                    .append_event(EventStream::Run(id), NewEvent::new("plan_found", p))
                    .await
                    .map(|_| ()),
            };
            match stored {
                Ok(()) => self.hub.notify(EventStream::Run(id)),
                Err(e) => tracing::warn!(error = %e, "cannot store planner progress"),
            }
        }
        match blocking.await {
            Ok(outcome) => outcome,
            Err(e) => {
                tracing::error!(error = %e, "the planner thread failed");
                Outcome::Finished(error_finish("internal", "the planner failed unexpectedly"))
            }
        }
    }
}

fn error_finish(code: &str, message: &str) -> RunFinish {
    RunFinish {
        status: RunStatus::Error,
        result: None,
        error: Some(json!({"code": code, "message": message, "details": null})),
    }
}

/// The API name of a limit.
pub fn stop_name(s: Stop) -> &'static str {
    match s {
        Stop::Timeout => "time_limit",
        Stop::Memory => "memory_limit",
        Stop::Cancelled => "cancelled",
        Stop::Budget => "budget",
    }
}

struct RunObserver {
    start: Instant,
    limit: Duration,
    cancel: Arc<AtomicBool>,
    shutdown: CancellationToken,
    interval: Duration,
    last_report: Instant,
    plans: u32,
    last: Progress,
    tx: mpsc::UnboundedSender<Update>,
}

fn progress_json(p: &Progress, elapsed: f64, budget: f64, plans: u32) -> Value {
    json!({
        "elapsed_seconds": elapsed,
        "budget_used": budget.clamp(0.0, 1.0),
        "expanded": p.expanded,
        "generated": p.generated,
        "evaluated": p.evaluated,
        "stored": p.stored,
        "memory_bytes": p.memory,
        "best": p.best,
        "plans_found": plans,
    })
}

impl RunObserver {
    fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn budget(&self) -> f64 {
        self.elapsed() / self.limit.as_secs_f64().max(1e-9)
    }
}

impl Observer for RunObserver {
    fn check(&mut self, p: &Progress) -> Option<Stop> {
        self.last = p.clone();
        if self.last_report.elapsed() >= self.interval {
            self.last_report = Instant::now();
            let _ = self.tx.send(Update::Progress(progress_json(
                p,
                self.elapsed(),
                self.budget(),
                self.plans,
            )));
        }
        if self.cancel.load(Ordering::SeqCst) || self.shutdown.is_cancelled() {
            return Some(Stop::Cancelled);
        }
        (self.start.elapsed() >= self.limit).then_some(Stop::Timeout)
    }

    fn budget_used(&self) -> Option<f64> {
        Some(self.budget())
    }

    fn plan_found(&mut self, plan: &pddl::Plan, value: f64, p: &Progress) {
        self.plans += 1;
        self.last = p.clone();
        let _ = self.tx.send(Update::PlanFound(json!({
            "value": value,
            "steps": plan.steps.len(),
            "elapsed_seconds": self.elapsed(),
            "expanded": p.expanded,
            "plan": plan.to_string(),
        })));
    }
}

/// The run's domain and problem, parsed again (they were checked when it was submitted).
fn read_texts(run: &PlanningRun) -> Result<(pddl::Domain, pddl::Problem), Outcome> {
    let domain = crate::pddl_input::domain(&run.domain).map_err(input_error)?;
    let problem = crate::pddl_input::problem(&domain, &run.problem).map_err(input_error)?;
    Ok((domain, problem))
}

/// Solves one run on the current (blocking) thread.
fn solve_blocking(
    run: &PlanningRun,
    limits: &PlanLimits,
    cancel: Arc<AtomicBool>,
    shutdown: CancellationToken,
    interval: Duration,
    tx: mpsc::UnboundedSender<Update>,
) -> Outcome {
    let (domain, problem) = match read_texts(run) {
        Ok(texts) => texts,
        Err(outcome) => return outcome,
    };
    let mut options = SolveOptions::default();
    options.search.first_only = limits.first_only;
    options.search.memory_limit =
        usize::try_from(limits.memory_mib.saturating_mul(1 << 20)).unwrap_or(usize::MAX);
    let now = Instant::now();
    let mut observer = RunObserver {
        start: now,
        limit: Duration::from_secs_f64(limits.timeout_seconds.max(0.001)),
        cancel: cancel.clone(),
        shutdown: shutdown.clone(),
        interval,
        last_report: now,
        plans: 0,
        last: Progress::default(),
        tx,
    };
    let solved = planner::solve(&domain, &problem, &options, &mut observer);
    let elapsed = observer.elapsed();
    let statistics = progress_json(&observer.last, elapsed, observer.budget(), observer.plans);
    let interrupted = shutdown.is_cancelled() && !cancel.load(Ordering::SeqCst);
    let finish = |status, result| {
        Outcome::Finished(RunFinish {
            status,
            result: Some(result),
            error: None,
        })
    };
    match solved {
        Ok(_) if interrupted => Outcome::Interrupted,
        Ok(Solved::Plan { best, stopped }) => finish(
            RunStatus::Solved,
            json!({
                "plan": best.plan.to_string(),
                "value": best.value,
                "steps": best.plan.steps.len(),
                "stopped": stopped.map(stop_name),
                "elapsed_seconds": elapsed,
                "statistics": statistics,
            }),
        ),
        Ok(Solved::Unsolvable(why)) => finish(
            RunStatus::Unsolvable,
            json!({"reason": why, "elapsed_seconds": elapsed, "statistics": statistics}),
        ),
        Ok(Solved::Stopped(Stop::Cancelled)) => finish(
            RunStatus::Cancelled,
            json!({"stopped": "cancelled", "elapsed_seconds": elapsed, "statistics": statistics}),
        ),
        Ok(Solved::Stopped(s)) => finish(
            RunStatus::NoPlan,
            json!({"stopped": stop_name(s), "elapsed_seconds": elapsed, "statistics": statistics}),
        ),
        Err(SolveError::Ground(e)) => {
            Outcome::Finished(error_finish("ground_error", &e.to_string()))
        }
        Err(e) => Outcome::Finished(error_finish("internal", &e.to_string())),
    }
}

/// Solves one run with outside planners (and ours, if named): every member's outcome goes
/// into the result as `planners`, the best validated plan is the run's plan.
fn solve_portfolio(
    run: &PlanningRun,
    limits: &PlanLimits,
    planners: &portfolio::PlannersFile,
    cancel: Arc<AtomicBool>,
    shutdown: CancellationToken,
) -> Outcome {
    let (domain, problem) = match read_texts(run) {
        Ok(texts) => texts,
        Err(outcome) => return outcome,
    };
    let task = portfolio::Task {
        domain: &domain,
        problem: &problem,
        domain_text: &run.domain,
        problem_text: &run.problem,
    };
    let run_limits = portfolio::Limits {
        timeout: Duration::from_secs_f64(limits.timeout_seconds.max(0.001)),
        cancel: Arc::new(AtomicBool::new(false)),
        first_only: limits.first_only,
        memory_bytes: usize::try_from(limits.memory_mib.saturating_mul(1 << 20))
            .unwrap_or(usize::MAX),
    };
    let start = Instant::now();
    let env = |v: &str| std::env::var(v).ok();
    let mut stop = || cancel.load(Ordering::SeqCst) || shutdown.is_cancelled();
    let names = limits.planner_names();
    let outcome = match portfolio::solve(planners, &names, &task, &run_limits, &env, &mut stop) {
        Ok(o) => o,
        Err(e) => return Outcome::Finished(error_finish("planner_error", &e.to_string())),
    };
    let elapsed = start.elapsed().as_secs_f64();
    if shutdown.is_cancelled() && !cancel.load(Ordering::SeqCst) {
        return Outcome::Interrupted;
    }
    let members = serde_json::to_value(&outcome.members).unwrap_or(Value::Null);
    let finish = |status, result| {
        Outcome::Finished(RunFinish {
            status,
            result: Some(result),
            error: None,
        })
    };
    match outcome.best() {
        Some(best) => finish(
            RunStatus::Solved,
            json!({
                "plan": best.plan.as_ref().map(|p| p.to_string()),
                "value": match best.verdict {
                    portfolio::Verdict::Valid { value, .. } => Some(value),
                    _ => None,
                },
                "steps": best.plan.as_ref().map_or(0, |p| p.steps.len()),
                "planner": best.name,
                "planners": members,
                "elapsed_seconds": elapsed,
            }),
        ),
        None if cancel.load(Ordering::SeqCst) => finish(
            RunStatus::Cancelled,
            json!({"stopped": "cancelled", "planners": members, "elapsed_seconds": elapsed}),
        ),
        None if outcome.unsolvable() => finish(
            RunStatus::Unsolvable,
            json!({
                "reason": "no planner found a plan and one says none exists",
                "planners": members,
                "elapsed_seconds": elapsed,
            }),
        ),
        None => finish(
            RunStatus::NoPlan,
            json!({"stopped": "no valid plan", "planners": members, "elapsed_seconds": elapsed}),
        ),
    }
}

fn input_error(e: crate::error::ApiError) -> Outcome {
    let p = e.problem();
    Outcome::Finished(RunFinish {
        status: RunStatus::Error,
        result: None,
        error: Some(json!({"code": p.code, "message": p.message, "details": p.details})),
    })
}
