//! HITL sessions: the HPOM state machine ([`hpom::transition`]) persisted one transition at
//! a time, and the workers that run its automatic stages.
//!
//! A transition is computed from the session's machine state at its current revision
//! ([`SessionRunner::current`]) and written with [`store::Store::commit_transition`] in one
//! transaction, compare-and-swap on `revision`; the state is stored once ([`persist`]).
//! Transitions and JSON work run on blocking threads ([`off_thread`]), never on the async
//! workers. What clients do is in `actions` and `compare`; automatic stages
//! ([`hpom::Effect::RunStage`]) are claimed by the loop of [`crate::work`] with a lease, which
//! the worker (`stages`) keeps through a round's later automatic stages; a failed renewal
//! stops the stage, and a stop at shutdown commits nothing. Iteration numbers are global to
//! the session, so a revision never overwrites an earlier iteration's artifacts.
//!
//! Design: docs/design/server.md (sessions persisted one transition at a time),
//! docs/design/service-layer.md

mod actions;
mod compare;
mod jobs;
pub mod persist;
mod stages;
mod write;

pub use actions::{AcceptedCommands, SeqJsonPart, accepted_commands, iso_millis};
pub use jobs::{JobCache, Loaded, load, load_with};
pub use persist::read_machine;
pub use write::transition_write;

use crate::claims::Claims;
use crate::events::EventHub;
use crate::fault::ServiceError;
use crate::solver_thread::off_thread;
use hpom::{Effect, Stage};
use serde_json::Value;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use store::{EventStream, SessionId, SessionStatus, Store};
use tokio_util::sync::CancellationToken;

/// The store status of a machine state.
pub fn status_of(s: &hpom::Session) -> SessionStatus {
    if s.stage.is_terminal() {
        SessionStatus::Finished
    } else if s.running {
        SessionStatus::Running
    } else {
        SessionStatus::WaitingOperator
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
    pub machines: persist::Machines,
    /// The outside planners a job's `planner` / `portfolio` limits may name (stage 6).
    pub planners: Arc<portfolio::PlannersFile>,
    /// The nice value of the threads that run stages ([`crate::solver_thread`]).
    pub solver_nice: i32,
    /// Different signers a command sequence needs (`--signoff-quorum`).
    pub signoff_quorum: u32,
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
            machines: persist::Machines::default(),
            planners: Arc::default(),
            solver_nice: crate::solver_thread::DEFAULT_NICE,
            signoff_quorum: 1,
        }
    }

    /// The session (without its stored state) and its whole machine state at its current
    /// revision: the state from [`persist::Machines`] when this server has it at
    /// that revision, else read ([`SessionRunner::stored_machine`]) and kept.
    pub async fn current(
        &self,
        id: SessionId,
    ) -> Result<(store::SessionSummary, Arc<hpom::Session>), ServiceError> {
        let head = self.store.get_session_summary(id).await?;
        if let Some(m) = self.machines.get(id, head.revision) {
            return Ok((head, m));
        }
        let (stored, machine) = self.stored_machine(id).await?;
        let machine = Arc::new(machine);
        self.machines
            .put(stored.id, stored.revision, machine.clone());
        Ok((stored.into(), machine))
    }

    /// The session and its whole machine state as JSON (`?view=full`).
    pub async fn full_state(
        &self,
        id: SessionId,
    ) -> Result<(store::SessionSummary, Value), ServiceError> {
        let (head, machine) = self.current(id).await?;
        let full = off_thread(move || {
            serde_json::to_value(&*machine)
                .map_err(|e| ServiceError::Internal(format!("session state to JSON: {e}")))
        })
        .await?;
        Ok((head, full))
    }

    /// The stored session and its machine state, read from the store: the state, its
    /// iterand and the iteration rows it refers to, parsed on a blocking thread.
    pub async fn stored_machine(
        &self,
        id: SessionId,
    ) -> Result<(store::Session, hpom::Session), ServiceError> {
        let mut stored = self.store.get_session(id).await?;
        let state = std::mem::take(&mut stored.state);
        let iterand = std::mem::take(&mut stored.iterand);
        let rows = if persist::slim_numbers(&state).is_empty() {
            Vec::new()
        } else {
            self.store.list_iterations(id).await?
        };
        let machine = off_thread(move || persist::read_machine(state, iterand, &rows)).await?;
        Ok((stored, machine))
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
}
