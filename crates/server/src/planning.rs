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

use crate::claims::Claims;
use crate::config::Config;
use crate::events::EventHub;
use crate::fault::ServiceError;
use crate::limits::PlanLimits;
use planner::search::{Progress, Stop};
use planner::{Observer, SolveError, SolveOptions, Solved};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use store::{EventKind, EventStream, NewEvent, PlanningRun, RunFinish, RunId, RunStatus, Store};
use tokio::sync::{Semaphore, mpsc};
use tokio_util::sync::CancellationToken;
use tokio_util::task::TaskTracker;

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
    pub async fn has_room(&self) -> Result<(), ServiceError> {
        let waiting = self.store.queued_runs().await?;
        if waiting >= i64::try_from(self.config.max_queued).unwrap_or(i64::MAX) {
            Err(ServiceError::QueueFull(waiting))
        } else {
            Ok(())
        }
    }

    /// Queues a planning run of `domain` and `problem` within `limits`, once the limits fit
    /// the server's, the texts parse and check (faults as `file:line:column`) and the queue
    /// has room; the claim loop takes it from there.
    pub async fn submit(
        &self,
        domain: String,
        problem: String,
        limits: PlanLimits,
    ) -> Result<PlanningRun, ServiceError> {
        limits.check("/limits", self.config.max_plan_seconds)?;
        limits.check_planners("/limits", &self.config.planners)?;
        // Stored as text, which on PostgreSQL cannot hold NUL: refused on both backends.
        for (pointer, text) in [("/domain", &domain), ("/problem", &problem)] {
            if text.contains('\0') {
                return Err(ServiceError::invalid_field(
                    "invalid_pddl",
                    pointer,
                    "contains a NUL character",
                ));
            }
        }
        self.has_room().await?;
        let (domain, problem) = crate::solver_thread::off_thread(move || {
            let parsed = crate::pddl_input::domain(&domain)?;
            crate::pddl_input::problem(&parsed, &problem)?;
            Ok((domain, problem))
        })
        .await?;
        let limits = serde_json::to_value(&limits)
            .map_err(|e| ServiceError::Internal(format!("limits to JSON: {e}")))?;
        let run = self
            .store
            .create_run(store::NewRun {
                domain,
                problem,
                limits,
                session: None,
            })
            .await?;
        self.hub.notify(EventStream::Run(run.id));
        self.wake();
        Ok(run)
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
                    .append_event(EventStream::Run(id), NewEvent::new(EventKind::PlanFound, p))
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

fn input_error(e: crate::fault::ServiceError) -> Outcome {
    let (code, details) = match &e {
        crate::fault::ServiceError::Invalid { code, details, .. } => (*code, details.clone()),
        _ => ("internal", Value::Null),
    };
    Outcome::Finished(RunFinish {
        status: RunStatus::Error,
        result: None,
        error: Some(json!({"code": code, "message": e.to_string(), "details": details})),
    })
}
