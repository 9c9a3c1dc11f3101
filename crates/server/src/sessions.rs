//! HITL sessions: the HPOM state machine ([`hpom::transition`]) persisted one transition at
//! a time, and the workers that run its automatic stages.
//!
//! A transition is computed from the session's machine state at its current revision
//! ([`SessionRunner::current`]) and written with [`store::Store::commit_transition`] in one
//! transaction, compare-and-swap on `revision`; the state is stored once
//! ([`crate::persist`]). Transitions and JSON work run on blocking threads
//! ([`off_thread`]), never on the async workers. Automatic stages
//! ([`hpom::Effect::RunStage`]) are claimed by the loop of [`crate::work`] with a lease, which
//! the worker keeps through a round's later automatic stages; a failed renewal stops the
//! stage, and a stop at shutdown commits nothing. Iteration numbers are global to the
//! session, so a revision never overwrites an earlier iteration's artifacts.
//!
//! Design: docs/design/server.md (sessions persisted one transition at a time)

use crate::error::ApiError;
use crate::events::EventHub;
use crate::planning::PlanLimits;
use crate::work::Claims;
use hpom::session::TransitionError;
use hpom::{Effect, Stage};
use planner::Observer;
use planner::search::{Progress, Stop};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use store::{EventStream, IterationWrite, JobId, JsonText, NewEvent, SessionId, Store, Transition};
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

/// The status of a session that a worker is running a stage for.
pub const RUNNING: &str = "running";
/// The status of a session waiting for the operator.
pub const WAITING: &str = "waiting_operator";
/// The status of a session in a terminal stage.
pub const FINISHED: &str = "finished";

/// The snake_case name of a stage.
pub fn stage_name(stage: Stage) -> String {
    serde_json::to_value(stage)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

/// The store status of a machine state.
pub fn status_of(s: &hpom::Session) -> &'static str {
    if s.stage.is_terminal() {
        FINISHED
    } else if s.running {
        RUNNING
    } else {
        WAITING
    }
}

/// The session-global number of the iteration in progress or last finished.
pub fn iteration_of(s: &hpom::Session) -> i64 {
    let done = s.history.len() as i64;
    let in_progress = s.running
        && matches!(
            s.stage,
            Stage::ProblemConstruction | Stage::Solving | Stage::ConsistencyAnalysis
        );
    if in_progress { done + 1 } else { done }
}

/// A library and scenario the core has checked, ready for transitions and stages.
pub struct Loaded {
    /// The compiled library.
    pub compiled: hpom::Compiled,
    /// The scenario.
    pub scenario: hpom::Scenario,
}

/// How many jobs' compiled libraries and scenarios [`JobCache`] keeps.
const JOB_CACHE_SIZE: usize = 256;

/// Compiled libraries and scenarios by job. Both are immutable once stored, so a job's
/// compilation is good for every transition of its sessions; without the cache each
/// transition parsed and checked the library again (about a seventh of a session's work).
#[derive(Default)]
pub struct JobCache {
    map: Mutex<Cached>,
    /// What the stored documents are read with ([`crate::Config::stored_document_limits`]).
    limits: hpom::check::Limits,
}

/// The entries, and their keys oldest first.
#[derive(Default)]
struct Cached {
    map: HashMap<JobId, (Arc<Loaded>, Arc<store::Job>)>,
    order: std::collections::VecDeque<JobId>,
}

impl JobCache {
    /// An empty cache that reads documents within `limits`.
    pub fn new(limits: hpom::check::Limits) -> Self {
        JobCache {
            map: Mutex::default(),
            limits,
        }
    }

    /// The compiled job, from the cache, or read (its library) and compiled now and kept
    /// (the oldest entry goes when the cache is full).
    pub async fn get(&self, store: &Store, job: &store::Job) -> Result<Arc<Loaded>, ApiError> {
        if let Some((l, _)) = self.cached(job.id) {
            return Ok(l);
        }
        let library = store.get_library(job.library).await?;
        let loaded = Arc::new(load_with(&library.body, &job.scenario, &self.limits)?);
        if let Ok(mut m) = self.map.lock() {
            let c = &mut *m;
            let entry = (loaded.clone(), Arc::new(job.clone()));
            if c.map.insert(job.id, entry).is_none() {
                c.order.push_back(job.id);
            }
            while c.order.len() > JOB_CACHE_SIZE {
                if let Some(old) = c.order.pop_front() {
                    c.map.remove(&old);
                }
            }
        }
        Ok(loaded)
    }

    /// The compiled job and the job itself by id: from the cache without reading the job
    /// (jobs are immutable too), or as [`JobCache::get`].
    pub async fn by_id(
        &self,
        store: &Store,
        id: JobId,
    ) -> Result<(Arc<Loaded>, Arc<store::Job>), ApiError> {
        if let Some(hit) = self.cached(id) {
            return Ok(hit);
        }
        let job = Arc::new(store.get_job(id).await?);
        Ok((self.get(store, &job).await?, job))
    }

    fn cached(&self, id: JobId) -> Option<(Arc<Loaded>, Arc<store::Job>)> {
        self.map.lock().ok()?.map.get(&id).cloned()
    }
}

/// Checks a stored library and scenario again (they were checked when stored), within the
/// default limits.
pub fn load(library: &Value, scenario: &Value) -> Result<Loaded, ApiError> {
    load_with(library, scenario, &hpom::check::Limits::DEFAULT)
}

/// Checks a stored library and scenario again within `limits`.
pub fn load_with(
    library: &Value,
    scenario: &Value,
    limits: &hpom::check::Limits,
) -> Result<Loaded, ApiError> {
    let (compiled, scenario) = hpom::load_with(
        &library.to_string(),
        &scenario.to_string(),
        &hpom::Registry::builtin(),
        limits,
    )
    .map_err(|e| ApiError::Internal(format!("a stored job does not load: {e}")))?;
    Ok(Loaded { compiled, scenario })
}

/// Reads a stored machine state that has no slim history records (one with a history still
/// empty, or rehydrated by [`crate::persist::rehydrate`]).
pub fn read_state(state: &Value) -> Result<hpom::Session, ApiError> {
    crate::persist::read_machine(state.clone())
}

/// The stable code of "this action is not allowed in this stage".
pub fn not_allowed_code(stage: Stage) -> &'static str {
    match stage {
        Stage::OperationPlanning => "not_allowed_in_operation_planning",
        Stage::CoarseBehaviors => "not_allowed_in_coarse_behaviors",
        Stage::InstructionGeneration => "not_allowed_in_instruction_generation",
        Stage::InstructionExpansion => "not_allowed_in_instruction_expansion",
        Stage::ProblemConstruction => "not_allowed_in_problem_construction",
        Stage::Solving => "not_allowed_in_solving",
        Stage::ConsistencyAnalysis => "not_allowed_in_consistency_analysis",
        Stage::AwaitingRevision => "not_allowed_in_awaiting_revision",
        Stage::Accepted => "not_allowed_in_accepted",
        Stage::Cancelled => "not_allowed_in_cancelled",
        Stage::Failed => "not_allowed_in_failed",
    }
}

/// A refused event as a 409.
pub fn refused(e: &TransitionError) -> ApiError {
    ApiError::Conflict {
        code: not_allowed_code(e.stage),
        message: e.to_string(),
        details: json!({"stage": stage_name(e.stage), "event": e.event, "reason": e.reason}),
    }
}

/// The write of iteration `number`'s artifacts, leaving out (as `None`: the store keeps
/// what it has) those that the previous transition already wrote to that row with the same
/// value (`before`): a transition only writes what it made. Every artifact is written
/// when the previous transition had another iteration, or none, in progress.
fn iteration_write(
    number: i64,
    before: Option<&crate::persist::InProgress<'_>>,
    coarse: Option<&Arc<hpom::expand::CoarsePlan>>,
    problem: Option<&Arc<hpom::construct::ProblemFiles>>,
    fine: Option<&Arc<hpom::solve::FinePlan>>,
    report: Option<&hpom::consistency::ConsistencyReport>,
) -> Option<IterationWrite> {
    use crate::persist::same;
    let before = before.filter(|b| b.0 == number);
    fn written<T: PartialEq>(old: Option<&Arc<T>>, new: &Arc<T>) -> bool {
        old.is_some_and(|o| same(o, new))
    }
    let coarse = coarse.filter(|c| !before.is_some_and(|b| written(b.1, c)));
    let problem = problem.filter(|p| !before.is_some_and(|b| written(b.2, p)));
    let fine = fine.filter(|f| !before.is_some_and(|b| written(b.3, f)));
    if coarse.is_none() && problem.is_none() && fine.is_none() && report.is_none() {
        return None;
    }
    Some(IterationWrite {
        number,
        coarse_plan: coarse.and_then(|c| JsonText::of(c).ok()),
        domain_extended: problem.map(|p| p.extended_domain.clone()),
        problem_extended: problem.map(|p| p.extended_problem.clone()),
        domain_standard: problem.map(|p| p.standard_domain.clone()),
        problem_standard: problem.map(|p| p.standard_problem.clone()),
        planner_output: fine.and_then(|f| planner_output(f)),
        fine_plan: fine.and_then(|f| JsonText::of(f).ok()),
        report: report.and_then(|r| JsonText::of(r).ok()),
    })
}

/// The store write of one transition from `prev` (at `revision`) to `next`. The state is
/// stored once ([`crate::persist`]): the history records this transition adds go to their
/// iteration rows, in the same transaction as the slim state that points to them. (`next`
/// is `&mut` only to set its history aside while the rest is serialised; it is returned as
/// it came.)
pub fn transition_write(
    id: SessionId,
    revision: i64,
    prev: Option<&hpom::Session>,
    next: &mut hpom::Session,
    effects: &[Effect],
) -> Result<Transition, ApiError> {
    let stored = crate::persist::stored_state(next, prev)?;
    let next = &*next;
    let before = prev.and_then(crate::persist::in_progress);
    let mut iterations = Vec::new();
    let known = prev.map_or(0, |p| p.history.len());
    for (i, rec) in next.history.iter().enumerate().skip(known) {
        iterations.extend(iteration_write(
            i as i64 + 1,
            before.as_ref(),
            Some(&rec.coarse),
            rec.problem.as_ref(),
            rec.fine.as_ref(),
            rec.report.as_ref(),
        ));
    }
    if let Some((number, coarse, problem, fine)) = crate::persist::in_progress(next) {
        iterations.extend(iteration_write(
            number,
            before.as_ref(),
            coarse,
            problem,
            fine,
            None,
        ));
    }
    let mut events = vec![NewEvent {
        kind: "stage".into(),
        data: json!({
            "stage": stage_name(next.stage),
            "status": status_of(next),
            "revision": revision + 1,
            "iteration": iteration_of(next),
            "effects": serde_json::to_value(effects).unwrap_or(Value::Null),
        }),
    }];
    for (i, rec) in next.history.iter().enumerate().skip(known) {
        if rec.report.is_some() {
            events.push(NewEvent {
                kind: "report_ready".into(),
                data: json!({"iteration": i + 1, "consistent": rec.report.as_ref().map(|r| r.consistent)}),
            });
        }
    }
    // The execution loop's records this transition added, logged with it.
    let mut execution = Vec::new();
    let known_signoffs = prev.map_or(0, |p| p.signoffs.len());
    for so in next.signoffs.iter().skip(known_signoffs) {
        execution.push(store::ExecutionWrite {
            kind: store::ExecutionKind::Signoff,
            iteration: i64::from(so.iteration),
            sha256: Some(so.sha256.clone()),
            body: serde_json::to_value(so).unwrap_or(Value::Null),
        });
        events.push(NewEvent {
            kind: "signed_off".into(),
            data: json!({"iteration": so.iteration, "sha256": so.sha256, "by": so.by, "signed_at": so.signed_at}),
        });
    }
    let known_recs = prev.map_or(0, |p| p.reconciliations.len());
    for rec in next.reconciliations.iter().skip(known_recs) {
        execution.push(store::ExecutionWrite {
            kind: store::ExecutionKind::Telemetry,
            iteration: i64::from(rec.iteration),
            sha256: None,
            body: serde_json::to_value(rec).unwrap_or(Value::Null),
        });
        events.push(NewEvent {
            kind: "reconciled".into(),
            data: json!({"at": rec.at, "replanned": rec.replanned, "iteration": rec.iteration, "new_iteration": rec.new_iteration}),
        });
    }
    Ok(Transition {
        session: id,
        expected_revision: revision,
        stage: stage_name(next.stage),
        status: status_of(next).into(),
        iteration: iteration_of(next),
        summary: stored.summary,
        state: stored.text,
        iterand: stored.iterand,
        last_error: next
            .failure
            .as_ref()
            .map(|f| json!({"code": "stage_failed", "kind": f.kind(), "message": f.to_string()})),
        iterations,
        events,
        execution,
        lease: None,
    })
}

fn planner_output(f: &hpom::solve::FinePlan) -> Option<JsonText> {
    #[derive(serde::Serialize)]
    struct Output<'a> {
        plan: &'a str,
        makespan: f64,
        validated: bool,
    }
    JsonText::of(&Output {
        plan: &f.plan,
        makespan: f.makespan,
        validated: f.validated,
    })
    .ok()
}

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

/// Runs the automatic stages of sessions on the planning pool.
pub struct SessionRunner {
    store: Store,
    hub: EventHub,
    shutdown: CancellationToken,
    cancels: Mutex<HashMap<SessionId, Arc<AtomicBool>>>,
    claims: Claims,
    /// Compiled jobs, shared with the handlers.
    pub jobs: JobCache,
    /// The machine states of the revisions last committed, shared with the handlers.
    pub machines: crate::persist::Machines,
    /// The outside planners a job's `planner` / `portfolio` limits may name (stage 6).
    pub planners: Arc<portfolio::PlannersFile>,
    /// The nice value of the threads that run stages ([`crate::solver_thread`]).
    pub solver_nice: i32,
}

/// Runs CPU work (a transition, (de)serialising a machine state) on a blocking thread, off
/// the async workers that answer requests.
pub async fn off_thread<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError::Internal(format!("a blocking task failed: {e}")))?
}

impl SessionRunner {
    /// A runner whose stages the claim loop starts, holding leases with `claims`.
    pub fn new(store: Store, hub: EventHub, shutdown: CancellationToken, claims: Claims) -> Self {
        SessionRunner {
            store,
            hub,
            shutdown,
            claims,
            cancels: Mutex::new(HashMap::new()),
            jobs: JobCache::default(),
            machines: crate::persist::Machines::default(),
            planners: Arc::default(),
            solver_nice: crate::solver_thread::DEFAULT_NICE,
        }
    }

    /// The session (without its stored state) and its whole machine state at its current
    /// revision: the state from [`crate::persist::Machines`] when this server has it at
    /// that revision, else read, rehydrated and parsed (on a blocking thread) and kept.
    pub async fn current(
        &self,
        id: SessionId,
    ) -> Result<(store::SessionSummary, Arc<hpom::Session>), ApiError> {
        let head = self.store.get_session_summary(id).await?;
        if let Some(m) = self.machines.get(id, head.revision) {
            return Ok((head, m));
        }
        let (stored, state) = self.whole_state(id).await?;
        let machine = Arc::new(off_thread(move || crate::persist::read_machine(state)).await?);
        self.machines
            .put(stored.id, stored.revision, machine.clone());
        Ok((stored.into(), machine))
    }

    /// The stored session and its whole machine state as JSON (slim history records
    /// rehydrated from the iteration rows), as [`hpom::Session`] serialises it.
    pub async fn whole_state(&self, id: SessionId) -> Result<(store::Session, Value), ApiError> {
        let mut stored = self.store.get_session(id).await?;
        let mut state = std::mem::take(&mut stored.state);
        // The iterand is stored apart (`persist::stored_state`).
        if let Value::Object(m) = &mut state {
            m.insert("iterand".into(), std::mem::take(&mut stored.iterand));
        }
        if !crate::persist::slim_numbers(&state).is_empty() {
            let rows = self.store.list_iterations(id).await?;
            state = off_thread(move || {
                crate::persist::rehydrate(&mut state, &rows)?;
                Ok(state)
            })
            .await?;
        }
        Ok((stored, state))
    }

    /// Acts on the effects of a committed transition (now at `revision`, with the machine
    /// state `machine`, kept for the next transition): wakes its event streams, and the
    /// claim loop when the new state asks for an automatic stage.
    pub fn after_commit(
        &self,
        id: SessionId,
        revision: i64,
        machine: hpom::Session,
        effects: &[Effect],
    ) {
        self.machines.put(id, revision, Arc::new(machine));
        self.hub.notify(EventStream::Session(id));
        if effects.iter().any(|e| matches!(e, Effect::RunStage { .. })) {
            self.claims.wake.notify_one();
        }
    }

    /// Asks the running stage of a session to stop (its result will then be stale).
    pub fn cancel(&self, id: SessionId) {
        if let Ok(map) = self.cancels.lock()
            && let Some(flag) = map.get(&id)
        {
            flag.store(true, Ordering::SeqCst);
        }
    }

    /// Runs the stage of a session this server claimed at `revision`, under a solver
    /// `permit` (given up as soon as the stage's work is done: committing it waits for the
    /// database, not for a core), then each automatic stage after it: the commit keeps the
    /// lease when the new state is running again, and the next stage waits for a permit
    /// from `permits` like any other work, without a claim (a claim is a write and a wake of
    /// the claim loop; five automatic stages follow each operator action in a round). A
    /// stage that goes wrong fails the session with the error recorded rather than leaving
    /// it `running` for ever.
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
                Err(e) => {
                    tracing::error!(session = %id, error = %e, "session stage failed");
                    if !self.shutdown.is_cancelled()
                        && let Err(e) = self.fail(id, revision, &e.problem().message).await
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
    async fn fail(&self, id: SessionId, revision: i64, why: &str) -> Result<(), ApiError> {
        let (stored, machine) = self.current(id).await?;
        if stored.revision != revision || stored.status != RUNNING {
            return Ok(());
        }
        let (loaded, _) = self.jobs.by_id(&self.store, stored.job).await?;
        let why = why.to_string();
        let (t, next) = off_thread(move || {
            let event = hpom::Event::StageFailed {
                stage: machine.stage,
                error: hpom::expand::StageError::Internal(format!("the service failed: {why}")),
            };
            let (mut next, effects) =
                hpom::transition(&loaded.compiled, &machine, event).map_err(|e| refused(&e))?;
            let t = transition_write(id, revision, Some(&machine), &mut next, &effects)?;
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
    ) -> Result<Option<i64>, ApiError> {
        let (stored, session) = self.current(id).await?;
        if stored.revision != revision || stored.status != RUNNING {
            return Ok(None); // moved on: someone else acts on it
        }
        let (loaded, job) = self.jobs.by_id(&self.store, stored.job).await?;
        let limits: PlanLimits = serde_json::from_value(job.limits.clone()).unwrap_or_default();
        let flag = Arc::new(AtomicBool::new(false));
        if let Ok(mut map) = self.cancels.lock() {
            map.insert(id, flag.clone());
        }
        let flag_here = flag.clone();
        let (tx, mut rx) = mpsc::unbounded_channel::<Value>();
        let shutdown = self.shutdown.clone();
        let planners = self.planners.clone();
        let lease = store::Lease {
            owner: self.claims.owner.to_string(),
            duration: self.claims.lease,
        };
        // A thread of its own at the solvers' priority: the stage's search, then the
        // transition and its write (the state's JSON).
        let work = crate::solver_thread::run(self.solver_nice, move || {
            let outside = crate::outside::stage_solver(&limits, &planners);
            let job = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
            let mut options = planner::SolveOptions::default();
            options.search.first_only = limits.first_only;
            options.search.memory_limit =
                usize::try_from(limits.memory_mib.saturating_mul(1 << 20)).unwrap_or(usize::MAX);
            let registry = hpom::Registry::builtin();
            let sc = hpom::StageContext {
                ctx: hpom::expand::Ctx {
                    lib: &loaded.compiled,
                    job: &job,
                    registry: &registry,
                },
                initial: hpom::expand::initial_state(&job, &loaded.scenario),
                name: loaded.scenario.name.clone(),
                solve_options: options,
                solver: outside.as_ref().map(|s| s as &dyn hpom::solve::TaskSolver),
            };
            let limit = Duration::from_secs_f64(limits.timeout_seconds.max(0.001));
            let mut observer = StageObserver {
                deadline: Instant::now() + limit,
                limit,
                budget: hpom::solve::ExpansionBudget::new(
                    loaded.scenario.settings.planner_expansions,
                ),
                cancel: flag,
                shutdown,
                progress: tx,
                last_report: Instant::now(),
            };
            let event = hpom::run_stage(&sc, &session, &mut observer);
            let (mut next, effects) = hpom::transition(&loaded.compiled, &session, event)
                .map_err(|e| ApiError::Internal(format!("machine: {e}")))?;
            let mut t = transition_write(id, revision, Some(&session), &mut next, &effects)?;
            t.lease = (status_of(&next) == RUNNING).then_some(lease);
            Ok::<_, ApiError>((t, next, effects))
        });
        let mut work = std::pin::pin!(work);
        let mut beat = tokio::time::interval(self.claims.heartbeat);
        beat.tick().await;
        let joined = loop {
            tokio::select! {
                r = &mut work => break r,
                _ = beat.tick() => {
                    match self.store.renew_session(id, &self.claims.owner, revision, self.claims.lease).await {
                        Ok(true) => {}
                        // Moved on (any server) or the lease is lost: the result would be stale.
                        Ok(false) => flag_here.store(true, Ordering::SeqCst),
                        Err(e) => tracing::warn!(error = %e, "cannot renew the session's lease"),
                    }
                }
                Some(p) = rx.recv() => {
                    let _ = self.store.append_event(
                        EventStream::Session(id),
                        NewEvent { kind: "planner_progress".into(), data: p },
                    ).await;
                    self.hub.notify(EventStream::Session(id));
                }
            }
        };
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
        let (t, next, effects) =
            joined.map_err(|e| ApiError::Internal(format!("stage thread: {e}")))??;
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
