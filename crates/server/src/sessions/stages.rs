//! Running a session's automatic stages on this server: the claimed stage on a solver
//! thread under an observer (time limit, expansion budget, cancel, shutdown), its commit,
//! and the chained stages after it under the same lease.

use super::{SessionRunner, status_of, transition_write};
use crate::fault::ServiceError;
use crate::limits::PlanLimits;
use crate::solver_thread::off_thread;
use planner::Observer;
use planner::search::{Progress, Stop};
use serde_json::{Value, json};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use store::{EventKind, EventStream, NewEvent, SessionId, SessionStatus};
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

/// Stops a stage function: the job's time limit, the scenario's expansion budget, the
/// operator's cancellation, the server's shutdown. Reports progress about once a second.
struct StageObserver {
    deadline: Instant,
    limit: Duration,
    budget: hpom::solve::ExpansionBudget,
    cancel: Arc<AtomicBool>,
    shutdown: CancellationToken,
    progress: mpsc::UnboundedSender<Value>,
    last_report: Instant,
}

impl Observer for StageObserver {
    fn check(&mut self, progress: &Progress) -> Option<Stop> {
        if self.last_report.elapsed() >= Duration::from_secs(1) {
            self.last_report = Instant::now();
            let _ = self.progress.send(json!({
                "expanded": progress.expanded,
                "generated": progress.generated,
                "best": progress.best,
            }));
        }
        if self.cancel.load(Ordering::SeqCst) || self.shutdown.is_cancelled() {
            return Some(Stop::Cancelled);
        }
        if Instant::now() >= self.deadline {
            return Some(Stop::Timeout);
        }
        self.budget.check(progress)
    }

    fn budget_used(&self) -> Option<f64> {
        let left = self.deadline.saturating_duration_since(Instant::now());
        let by_time = 1.0 - left.as_secs_f64() / self.limit.as_secs_f64().max(1e-9);
        let by_budget = self.budget.budget_used().unwrap_or(0.0);
        Some(by_time.max(by_budget).clamp(0.0, 1.0))
    }
}

impl SessionRunner {
    /// Runs the stage of a session this server claimed at `revision`, under a solver
    /// `permit` (given up as soon as the stage's work is done: committing it waits for the
    /// database, not for a core), then each automatic stage after it: the commit keeps the
    /// lease when the new state is running again, and the next stage waits for a permit
    /// from `permits` like any other work, without a claim (a claim is a write and a wake of
    /// the claim loop; five automatic stages follow each operator action in a round). A
    /// stage that goes wrong fails the session with the error recorded rather than leaving
    /// it `running` for ever; one that meets the database away is left to run again.
    pub(crate) async fn run_claimed(
        self: &Arc<Self>,
        id: SessionId,
        revision: i64,
        permit: tokio::sync::OwnedSemaphorePermit,
        permits: Arc<tokio::sync::Semaphore>,
    ) {
        let (mut revision, mut permit) = (revision, permit);
        loop {
            match self.step(id, revision, permit).await {
                Ok(None) => return,
                Ok(Some(next)) => {
                    revision = next;
                    permit = match self.wait_for_permit(id, revision, &permits).await {
                        Some(p) => p,
                        None => return,
                    };
                }
                // The database is away: the stage is not at fault. Its lease is given up
                // (or lapses), and the stage runs again once the database is back.
                Err(e) if e.database_away() => {
                    tracing::warn!(session = %id, error = %e, "session stage waits for the database");
                    self.give_up(id).await;
                    return;
                }
                Err(e) => {
                    tracing::error!(session = %id, error = %e, "session stage failed");
                    if !self.shutdown.is_cancelled()
                        && let Err(e) = self.fail(id, revision, &e.to_string()).await
                    {
                        tracing::error!(session = %id, error = %e, "could not record the failure");
                    }
                    return;
                }
            }
        }
    }

    /// A solver permit for the next stage of a session this server holds at `revision`,
    /// renewing the lease while it waits (work ahead of it may take minutes). `None`: the
    /// lease is lost or the session moved on (nothing to do), or the server is stopping (the
    /// lease is given up).
    async fn wait_for_permit(
        &self,
        id: SessionId,
        revision: i64,
        permits: &Arc<tokio::sync::Semaphore>,
    ) -> Option<tokio::sync::OwnedSemaphorePermit> {
        let mut beat = tokio::time::interval(self.claims.heartbeat);
        beat.tick().await;
        // One wait, kept across renewals: its place in the semaphore's queue.
        let mut acquire = std::pin::pin!(permits.clone().acquire_owned());
        loop {
            tokio::select! {
                p = &mut acquire => match p {
                    Ok(p) => return Some(p),
                    Err(_) => break,
                },
                _ = self.shutdown.cancelled() => break,
                _ = beat.tick() => {
                    match self.store.renew_session(id, &self.claims.owner, revision, self.claims.lease).await {
                        Ok(true) => {}
                        Ok(false) => return None,
                        Err(e) => tracing::warn!(error = %e, "cannot renew the session's lease"),
                    }
                }
            }
        }
        self.give_up(id).await;
        None
    }

    /// Gives up this server's lease on a session whose next stage it will not run (the
    /// server is stopping): the stage runs on the next start or on another server.
    async fn give_up(&self, id: SessionId) {
        if let Err(e) = self.store.release_session(id, &self.claims.owner).await {
            tracing::warn!(session = %id, error = %e, "cannot give up the session's lease");
        }
    }

    /// Commits `stage_failed` for a stage whose worker went wrong (a panic, a machine
    /// refusal, a store fault), if the session is still at `revision`.
    async fn fail(&self, id: SessionId, revision: i64, why: &str) -> Result<(), ServiceError> {
        let (stored, machine) = self.current(id).await?;
        if stored.revision != revision || stored.status != SessionStatus::Running {
            return Ok(());
        }
        let (loaded, _) = self.jobs.by_id(&self.store, stored.job).await?;
        let why = why.to_string();
        let (t, next) = off_thread(move || {
            let event = hpom::Event::StageFailed {
                stage: machine.stage,
                error: hpom::expand::StageError::Internal(format!("the service failed: {why}")),
            };
            let (next, effects) = hpom::transition(&loaded.compiled, &machine, event)?;
            let t = transition_write(id, revision, Some(&machine), &next, &effects)?;
            Ok((t, next))
        })
        .await?;
        match self.store.commit_transition(t).await {
            Ok((s, _)) => {
                self.machines.put(id, s.revision, Arc::new(next));
                self.hub.notify(EventStream::Session(id));
                Ok(())
            }
            Err(store::StoreError::StaleRevision { .. }) => {
                self.hub.notify(EventStream::Session(id));
                Ok(())
            }
            Err(e) => Err(e.into()),
        }
    }

    /// Runs one stage of a session held at `revision` and commits it. `Some(revision)`: the
    /// new state, at that revision, asks for another automatic stage and the lease is kept
    /// for it.
    #[tracing::instrument(skip(self, permit), fields(session = %id))]
    async fn step(
        self: &Arc<Self>,
        id: SessionId,
        revision: i64,
        permit: tokio::sync::OwnedSemaphorePermit,
    ) -> Result<Option<i64>, ServiceError> {
        let (stored, session) = self.current(id).await?;
        if stored.revision != revision || stored.status != SessionStatus::Running {
            return Ok(None); // moved on: someone else acts on it
        }
        let (loaded, job) = self.jobs.by_id(&self.store, stored.job).await?;
        let flag = Arc::new(AtomicBool::new(false));
        if let Ok(mut map) = self.cancels.lock() {
            map.insert(id, flag.clone());
        }
        let (tx, rx) = mpsc::unbounded_channel::<Value>();
        let work = StageWork {
            id,
            revision,
            session,
            loaded,
            limits: serde_json::from_value(job.limits.clone()).unwrap_or_default(),
            planners: self.planners.clone(),
            cancel: flag.clone(),
            shutdown: self.shutdown.clone(),
            progress: tx,
            lease: store::Lease {
                owner: self.claims.owner.to_string(),
                duration: self.claims.lease,
            },
        };
        // A thread of its own at the solvers' priority: the stage's search, then the
        // transition and its write (the state's JSON).
        let joined = self
            .watch_stage(
                id,
                revision,
                &flag,
                rx,
                crate::solver_thread::run(self.solver_nice, move || work.run()),
            )
            .await;
        // The stage's work is done: the solver permit goes to the next piece of work while
        // this one is committed (the lease still covers the session until the commit).
        drop(permit);
        if let Ok(mut map) = self.cancels.lock() {
            map.remove(&id);
        }
        if self.shutdown.is_cancelled() {
            tracing::info!("stage interrupted by shutdown; it resumes at the next start");
            self.store.release_session(id, &self.claims.owner).await?;
            return Ok(None);
        }
        let done = joined.map_err(|e| ServiceError::Internal(format!("stage thread: {e}")))??;
        self.commit_stage(id, done).await
    }

    /// Waits for a stage's `work`, renewing the lease every heartbeat (a renewal that fails
    /// sets `cancel`: the session moved on, the result would be stale) and storing its
    /// progress as `planner_progress` events.
    async fn watch_stage<T>(
        &self,
        id: SessionId,
        revision: i64,
        cancel: &AtomicBool,
        mut progress: mpsc::UnboundedReceiver<Value>,
        work: impl std::future::Future<Output = T>,
    ) -> T {
        let mut work = std::pin::pin!(work);
        let mut beat = tokio::time::interval(self.claims.heartbeat);
        beat.tick().await;
        loop {
            tokio::select! {
                r = &mut work => return r,
                _ = beat.tick() => {
                    match self.store.renew_session(id, &self.claims.owner, revision, self.claims.lease).await {
                        Ok(true) => {}
                        Ok(false) => cancel.store(true, Ordering::SeqCst),
                        Err(e) => tracing::warn!(error = %e, "cannot renew the session's lease"),
                    }
                }
                Some(p) = progress.recv() => {
                    let _ = self.store.append_event(
                        EventStream::Session(id),
                        NewEvent { kind: EventKind::PlannerProgress, data: p },
                    ).await;
                    self.hub.notify(EventStream::Session(id));
                }
            }
        }
    }

    /// Commits a finished stage. `Some(revision)`: the write kept the lease for the next
    /// automatic stage.
    async fn commit_stage(
        &self,
        id: SessionId,
        (t, next, effects): StageDone,
    ) -> Result<Option<i64>, ServiceError> {
        let chained = t.lease.is_some();
        match self.store.commit_transition(t).await {
            Ok((s, _)) if chained => {
                self.machines.put(id, s.revision, Arc::new(next));
                self.hub.notify(EventStream::Session(id));
                Ok(Some(s.revision))
            }
            Ok((s, _)) => {
                self.after_commit(id, s.revision, next, &effects);
                Ok(None)
            }
            Err(store::StoreError::StaleRevision { .. }) => Ok(None), // cancelled meanwhile
            Err(e) => Err(e.into()),
        }
    }
}

/// A finished stage: its store write, the new machine state and its effects.
type StageDone = (store::Transition, hpom::Session, Vec<hpom::Effect>);

/// What one stage runs with on its solver thread.
struct StageWork {
    id: SessionId,
    revision: i64,
    session: Arc<hpom::Session>,
    loaded: Arc<super::Loaded>,
    limits: PlanLimits,
    planners: Arc<portfolio::PlannersFile>,
    cancel: Arc<AtomicBool>,
    shutdown: CancellationToken,
    progress: mpsc::UnboundedSender<Value>,
    lease: store::Lease,
}

impl StageWork {
    /// Runs the stage function under the job's limits, feeds its event through the machine
    /// and makes the store write (keeping the lease when the next stage is automatic too).
    fn run(self) -> Result<StageDone, ServiceError> {
        let loaded = &self.loaded;
        let outside = crate::outside::stage_solver(&self.limits, &self.planners);
        let job = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
        let registry = hpom::Registry::builtin();
        let sc = hpom::StageContext {
            ctx: hpom::expand::Ctx {
                lib: &loaded.compiled,
                job: &job,
                registry: &registry,
            },
            initial: hpom::expand::initial_state(&job, &loaded.scenario),
            name: loaded.scenario.name.clone(),
            solve_options: self.solve_options(),
            solver: outside.as_ref().map(|s| s as &dyn hpom::solve::TaskSolver),
        };
        let limit = Duration::from_secs_f64(self.limits.timeout_seconds.max(0.001));
        let mut observer = StageObserver {
            deadline: Instant::now() + limit,
            limit,
            budget: hpom::solve::ExpansionBudget::new(loaded.scenario.settings.planner_expansions),
            cancel: self.cancel.clone(),
            shutdown: self.shutdown.clone(),
            progress: self.progress.clone(),
            last_report: Instant::now(),
        };
        let event = hpom::run_stage(&sc, &self.session, &mut observer);
        let (next, effects) = hpom::transition(&loaded.compiled, &self.session, event)?;
        let mut t = transition_write(self.id, self.revision, Some(&self.session), &next, &effects)?;
        t.lease = (status_of(&next) == SessionStatus::Running).then_some(self.lease);
        Ok((t, next, effects))
    }

    /// The planner's options from the job's limits.
    fn solve_options(&self) -> planner::SolveOptions {
        let mut options = planner::SolveOptions::default();
        options.search.first_only = self.limits.first_only;
        options.search.memory_limit =
            usize::try_from(self.limits.memory_mib.saturating_mul(1 << 20)).unwrap_or(usize::MAX);
        options
    }
}
