//! What clients do to sessions: start one for a job, act on it, sign its commands off,
//! report telemetry, read its accepted commands. Each write is one transition of the HPOM
//! machine from the revision the client saw, committed compare-and-swap on that revision
//! (a later revision is `stale_revision`), then acted on ([`SessionRunner::after_commit`]).

use super::{Loaded, SessionRunner, status_of, transition_write};
use crate::fault::ServiceError;
use crate::solver_thread::off_thread;
use hpom::execution::{Signoff, Telemetry};
use hpom::{Effect, Event, Stage};
use serde_json::{Value, json};
use std::sync::Arc;
use store::{
    EventKind, EventStream, JobId, NewEvent, NewSession, SessionId, SessionSummary, StoreError,
    Timestamp,
};

/// The accepted command sequence of a session: what `commands.csv` serves and a sign-off
/// hashes.
pub struct AcceptedCommands {
    /// The (session-global) iteration whose plan it is.
    pub iteration: i64,
    /// The commands, in time order.
    pub rows: Vec<hpom::run::CommandRow>,
    /// The CSV bytes.
    pub csv: String,
    /// SHA-256 (lower-case hex) of the CSV bytes.
    pub sha256: String,
    /// The sign-off that made the quorum for exactly these bytes, if they are signed.
    pub signoff: Option<Signoff>,
    /// Every sign-off of exactly these bytes, in order, one per signer.
    pub signers: Vec<Signoff>,
    /// Different signers these bytes need (`--signoff-quorum`).
    pub quorum: u32,
    /// The uplink packages, in time order (none without a command dictionary).
    pub packages: Vec<hpom::run::UplinkPackage>,
    /// SHA-256 of the uplink manifest ([`hpom::run::uplink_csv`]), with packages.
    pub uplink_sha256: Option<String>,
    /// Every communication window with its capacity and the bytes the packages use.
    pub windows: Vec<hpom::run::UplinkWindowUse>,
}

/// Which SeqJSON sequence of the accepted commands to give.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeqJsonPart {
    /// Uplink package `k` (1-based).
    Package(usize),
    /// The whole day.
    Day,
}

/// A transition computed and ready to commit.
struct Computed {
    write: store::Transition,
    next: hpom::Session,
    effects: Vec<Effect>,
}

impl SessionRunner {
    /// Starts a session for job `job`, at stage 1 (operation planning, waiting for the
    /// operator). A scenario stage 1 refuses is `invalid_scenario`.
    pub async fn create(&self, job: JobId) -> Result<SessionSummary, ServiceError> {
        let (loaded, _) = self.jobs.by_id(&self.store, job).await?;
        let (machine, new) = off_thread(move || first_state(&loaded, job)).await?;
        let (s, _) = self.store.create_session(new).await?;
        self.machines.put(s.id, s.revision, Arc::new(machine));
        self.hub.notify(EventStream::Session(s.id));
        Ok(s)
    }

    /// Applies an operator's `event` to session `id` at `revision`. A stage-1 edit must
    /// leave operations that fit the job's scenario (`invalid_operations`).
    pub async fn act(
        &self,
        id: SessionId,
        revision: i64,
        event: Event,
        actor: &str,
    ) -> Result<SessionSummary, ServiceError> {
        let is_cancel = matches!(event, Event::Cancel);
        let (stored, machine) = self.at_revision(id, revision).await?;
        let (loaded, _) = self.jobs.by_id(&self.store, stored.job).await?;
        let computed = off_thread(move || {
            let stage1_edit = matches!(
                event,
                Event::SetOperations { .. }
                    | Event::SetOperationParam { .. }
                    | Event::ChooseOption { .. }
            );
            let (next, effects) = hpom::transition(&loaded.compiled, &machine, event)?;
            if stage1_edit {
                check_operations(&loaded, &next)?;
            }
            compute(id, revision, &machine, next, effects)
        })
        .await?;
        let s = self.commit(id, done_by(computed, actor)).await?;
        if is_cancel {
            self.cancel(id);
        }
        Ok(s)
    }

    /// Signs the accepted commands of session `id` at `revision` off as `by`: the SHA-256 of
    /// the exact bytes `commands.csv` serves now. Returns the session, the sign-off and the
    /// commands it covers (with their uplink packages and hashes).
    pub async fn sign_off(
        &self,
        id: SessionId,
        revision: i64,
        by: String,
    ) -> Result<(SessionSummary, Signoff, AcceptedCommands), ServiceError> {
        let (stored, machine) = self.accepted_at(id, revision, "sign_off").await?;
        let (loaded, _) = self.jobs.by_id(&self.store, stored.job).await?;
        let signed_at = iso_millis(Timestamp::now());
        let quorum = self.signoff_quorum;
        let (computed, signoff, accepted) = off_thread(move || {
            let accepted = accepted_commands(&loaded, &machine, quorum);
            let signoff = Signoff {
                iteration: machine.history.len() as u32,
                sha256: accepted.sha256.clone(),
                by,
                signed_at,
                revision: revision + 1,
            };
            let event = Event::SignOff {
                signoff: signoff.clone(),
            };
            let (next, effects) = hpom::transition(&loaded.compiled, &machine, event)?;
            let computed = compute(id, revision, &machine, next, effects)?;
            let mut accepted = accepted;
            accepted.signers.push(signoff.clone());
            accepted.signoff = accepted.signers.get((quorum.max(1) - 1) as usize).cloned();
            Ok((computed, signoff, accepted))
        })
        .await?;
        let computed = done_by(computed, &signoff.by);
        Ok((self.commit(id, computed).await?, signoff, accepted))
    }

    /// Takes a telemetry report of an accepted (or signed) session at `revision`: reconciles
    /// it with the fine plan and, when anything is beyond the library's tolerances, starts a
    /// new round from the reported state. Returns the session, its new stage and the
    /// reconciliation as stored.
    pub async fn report_telemetry(
        &self,
        id: SessionId,
        revision: i64,
        report: Telemetry,
        actor: &str,
    ) -> Result<(SessionSummary, Stage, Value), ServiceError> {
        let (stored, machine) = self.accepted_at(id, revision, "telemetry").await?;
        let (loaded, _) = self.jobs.by_id(&self.store, stored.job).await?;
        let (computed, reconciliation) = off_thread(move || {
            let event = telemetry_event(&loaded, &machine, &report)?;
            let (next, effects) = hpom::transition(&loaded.compiled, &machine, event)?;
            let reconciliation = next
                .reconciliations
                .last()
                .and_then(|r| serde_json::to_value(r).ok())
                .ok_or_else(|| {
                    ServiceError::Internal("the reconciliation was not recorded".into())
                })?;
            Ok((
                compute(id, revision, &machine, next, effects)?,
                reconciliation,
            ))
        })
        .await?;
        let stage = computed.next.stage;
        let computed = done_by(computed, actor);
        Ok((self.commit(id, computed).await?, stage, reconciliation))
    }

    /// The accepted command sequence of session `id` (`not_accepted` before acceptance).
    pub async fn commands(&self, id: SessionId) -> Result<AcceptedCommands, ServiceError> {
        let (loaded, machine) = self.accepted(id).await?;
        let quorum = self.signoff_quorum;
        off_thread(move || Ok(accepted_commands(&loaded, &machine, quorum))).await
    }

    /// One SeqJSON sequence of the accepted commands of session `id` (`not_accepted` before
    /// acceptance): a package's, `None` when there is no such package, or the day's.
    pub async fn seqjson(
        &self,
        id: SessionId,
        part: SeqJsonPart,
    ) -> Result<Option<Value>, ServiceError> {
        let (loaded, machine) = self.accepted(id).await?;
        off_thread(move || {
            let job = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
            let out = hpom::output(&job, &machine);
            let name = &loaded.scenario.name;
            Ok(match part {
                SeqJsonPart::Day => Some(hpom::seqjson::day_sequence(name, &out)),
                SeqJsonPart::Package(k) => out
                    .uplink
                    .iter()
                    .find(|p| p.package == k)
                    .map(|p| hpom::seqjson::package_sequence(name, &out, p)),
            })
        })
        .await
    }

    /// The job and machine state of session `id` once it is accepted with a fine plan and
    /// idle; `not_accepted` otherwise.
    async fn accepted(
        &self,
        id: SessionId,
    ) -> Result<(Arc<Loaded>, Arc<hpom::Session>), ServiceError> {
        let (stored, machine) = self.current(id).await?;
        if machine.stage != Stage::Accepted || machine.running || machine.round.fine().is_none() {
            return Err(ServiceError::Conflict {
                code: "not_accepted",
                message: format!(
                    "the session is in stage {}, not accepted",
                    stored.stage.name()
                ),
                details: json!({"stage": stored.stage.name()}),
            });
        }
        let (loaded, _) = self.jobs.by_id(&self.store, stored.job).await?;
        Ok((loaded, machine))
    }

    /// The session and its machine state, if it is still at `revision`.
    pub async fn at_revision(
        &self,
        id: SessionId,
        revision: i64,
    ) -> Result<(SessionSummary, Arc<hpom::Session>), ServiceError> {
        let (stored, machine) = self.current(id).await?;
        if stored.revision != revision {
            return Err(StoreError::StaleRevision {
                expected: revision,
                current: stored.revision,
            }
            .into());
        }
        Ok((stored, machine))
    }

    /// The session at `revision`, which must be accepted and idle for `event`.
    async fn accepted_at(
        &self,
        id: SessionId,
        revision: i64,
        event: &str,
    ) -> Result<(SessionSummary, Arc<hpom::Session>), ServiceError> {
        let (stored, machine) = self.at_revision(id, revision).await?;
        if machine.stage != Stage::Accepted || machine.running {
            return Err(ServiceError::refused(
                machine.stage,
                event,
                "only an accepted session takes this",
            ));
        }
        Ok((stored, machine))
    }

    /// Commits a computed transition and acts on its effects.
    async fn commit(
        &self,
        id: SessionId,
        computed: Computed,
    ) -> Result<SessionSummary, ServiceError> {
        let (s, _) = self.store.commit_transition(computed.write).await?;
        self.after_commit(id, s.revision, computed.next, &computed.effects);
        Ok(s)
    }
}

/// The transition's events name the operator who caused it (`actor`); those of the
/// automatic stages name none: the service ran them.
fn done_by(mut computed: Computed, actor: &str) -> Computed {
    for e in &mut computed.write.events {
        if let Some(data) = e.data.as_object_mut() {
            data.insert("actor".into(), Value::String(actor.to_string()));
        }
    }
    computed
}

/// The store write of the transition from `machine` (at `revision`) to `next`.
fn compute(
    id: SessionId,
    revision: i64,
    machine: &hpom::Session,
    next: hpom::Session,
    effects: Vec<Effect>,
) -> Result<Computed, ServiceError> {
    let write = transition_write(id, revision, Some(machine), &next, &effects)?;
    Ok(Computed {
        write,
        next,
        effects,
    })
}

/// The machine's first state for a job and the session row that stores it.
fn first_state(loaded: &Loaded, job: JobId) -> Result<(hpom::Session, NewSession), ServiceError> {
    let (machine, effects) =
        hpom::Session::new(&loaded.compiled, &loaded.scenario).map_err(|e| {
            ServiceError::Invalid {
                code: "invalid_scenario",
                message: format!("stage 1 refuses the job's scenario: {e}"),
                details: Value::Null,
            }
        })?;
    let st = super::persist::stored_state(&machine, None)?;
    let new = NewSession {
        job,
        stage: machine.stage,
        status: status_of(&machine),
        summary: st.summary,
        state: st.text,
        iterand: st.iterand,
        events: vec![NewEvent {
            kind: EventKind::Stage,
            data: json!({
                "stage": machine.stage.name(),
                "status": status_of(&machine).as_str(),
                "revision": 0,
                "iteration": 0,
                "effects": serde_json::to_value(&effects).unwrap_or(Value::Null),
            }),
        }],
    };
    Ok((machine, new))
}

/// Stage-1 edits are checked against the job's scenario as a whole (waypoints named by
/// position parameters exist), with the pointers of the scenario check under `/event`.
fn check_operations(loaded: &Loaded, next: &hpom::Session) -> Result<(), ServiceError> {
    let sc = super::jobs::with_operations(&loaded.scenario, next);
    hpom::check::check_scenario(&sc, &loaded.compiled.library).map_err(|issues| {
        ServiceError::Invalid {
            code: "invalid_operations",
            message: format!("the operations do not fit the job's scenario: {issues}"),
            details: json!({ "errors": issues.0.iter().map(|i| json!({
                "path": format!("/event{}", i.pointer),
                "message": i.message,
            })).collect::<Vec<_>>() }),
        }
    })
}

/// The machine event of a telemetry report; a report that does not fit the plan is
/// `invalid_telemetry` naming the field.
fn telemetry_event(
    loaded: &Loaded,
    machine: &hpom::Session,
    report: &Telemetry,
) -> Result<Event, ServiceError> {
    let job = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
    let registry = hpom::Registry::builtin();
    let ctx = hpom::expand::Ctx {
        lib: &loaded.compiled,
        job: &job,
        registry: &registry,
    };
    hpom::run::telemetry_event(&ctx, machine, report).map_err(|e| match e {
        hpom::run::RunError::Telemetry(t) => {
            ServiceError::invalid_field("invalid_telemetry", t.field, t.message)
        }
        hpom::run::RunError::Transition(t) => ServiceError::Refused(t),
        other => ServiceError::Internal(other.to_string()),
    })
}

/// The command sequence of an accepted machine state.
pub fn accepted_commands(
    loaded: &Loaded,
    machine: &hpom::Session,
    quorum: u32,
) -> AcceptedCommands {
    let job = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
    let out = hpom::output(&job, machine);
    let rows = hpom::run::commands(&out);
    let csv = hpom::run::commands_csv(&rows);
    let sha256 = hpom::run::sha256_hex(csv.as_bytes());
    let signers: Vec<Signoff> = machine.signers(&sha256).into_iter().cloned().collect();
    AcceptedCommands {
        iteration: machine.history.len() as i64,
        signoff: signers.get((quorum.max(1) - 1) as usize).cloned(),
        signers,
        quorum,
        rows,
        csv,
        sha256,
        windows: hpom::run::uplink_windows(&job, &out.uplink, hpom::run::not_before(machine)),
        packages: out.uplink,
        uplink_sha256: out.uplink_sha256,
    }
}

/// A time as RFC 3339 UTC with milliseconds (`2026-12-12T10:00:00.123Z`), as every edge of
/// the service writes times.
pub fn iso_millis(ts: Timestamp) -> String {
    humantime::format_rfc3339_millis(ts.to_system_time()).to_string()
}
