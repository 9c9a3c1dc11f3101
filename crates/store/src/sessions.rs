//! Sessions and their iterations: the persisted side of the HITL state machine.
//!
//! The state machine itself lives in the HPOM core; the store only keeps what a transition
//! returns. [`Store::commit_transition`] writes the new session row, the iteration artifacts
//! and the events of one transition in one transaction, and only if the session is still at
//! the revision the transition was computed from.

use crate::Backend;
use crate::batch::{Arg, Batch};
use crate::events::{self, Event, EventStream, NewEvent};
use crate::{JobId, JsonText, Page, PageRequest, Result, SessionId, Store, StoreError, Timestamp};
use crate::{parse_id, parse_json, parse_json_opt};
use hpom::Stage;
use serde_json::Value;
use sqlx::AnyConnection;
use sqlx::FromRow as _;
use sqlx::Row as _;

/// A session's status: who acts next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SessionStatus {
    /// Waiting for an operator's action.
    WaitingOperator,
    /// An automatic stage runs or waits for a worker: work for the claim loop.
    Running,
    /// In a terminal stage (accepted, cancelled, failed).
    Finished,
}

impl SessionStatus {
    /// Every status.
    pub const ALL: [SessionStatus; 3] = [
        SessionStatus::WaitingOperator,
        SessionStatus::Running,
        SessionStatus::Finished,
    ];

    /// The stored (and API) name.
    pub const fn as_str(self) -> &'static str {
        match self {
            SessionStatus::WaitingOperator => "waiting_operator",
            SessionStatus::Running => "running",
            SessionStatus::Finished => "finished",
        }
    }
}

impl std::fmt::Display for SessionStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for SessionStatus {
    type Err = StoreError;
    fn from_str(s: &str) -> Result<Self> {
        SessionStatus::ALL
            .into_iter()
            .find(|st| st.as_str() == s)
            .ok_or_else(|| StoreError::Corrupt(format!("unknown session status {s:?}")))
    }
}

/// A session to create.
#[derive(Clone, Debug, PartialEq)]
pub struct NewSession {
    /// The job it runs.
    pub job: JobId,
    /// The initial stage.
    pub stage: Stage,
    /// The initial status.
    pub status: SessionStatus,
    /// The state machine's initial state, as JSON text, without its iterand.
    pub state: String,
    /// The state's iterand, as JSON text (`None`: null). It is stored apart from the rest of
    /// the state (migration 0010) so that a transition that does not change it does not
    /// write it again ([`Transition::iterand`]).
    pub iterand: Option<String>,
    /// The operator's view of that state (what reading the session returns).
    pub summary: Value,
    /// The events of its creation.
    pub events: Vec<NewEvent>,
}

/// A stored session.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    /// Its id.
    pub id: SessionId,
    /// The job it runs.
    pub job: JobId,
    /// The state machine's stage.
    pub stage: Stage,
    /// Its status within the stage.
    pub status: SessionStatus,
    /// How many transitions were committed (0 at creation).
    pub revision: i64,
    /// The current iteration's number (0 before the first).
    pub iteration: i64,
    /// The state machine's state, without its iterand.
    pub state: Value,
    /// The state's iterand (see [`NewSession::iterand`]).
    pub iterand: Value,
    /// The operator's view of the state.
    pub summary: JsonText,
    /// The last error, if the last transition recorded one.
    pub last_error: Option<Value>,
    /// When it was created.
    pub created_at: Timestamp,
    /// When its last transition was committed.
    pub updated_at: Timestamp,
}

/// A stored session without its machine state: what reading a session needs, cheap to
/// fetch however long its history.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionSummary {
    /// Its id.
    pub id: SessionId,
    /// The job it runs.
    pub job: JobId,
    /// The state machine's stage.
    pub stage: Stage,
    /// Its status within the stage.
    pub status: SessionStatus,
    /// How many transitions were committed.
    pub revision: i64,
    /// The current iteration's number.
    pub iteration: i64,
    /// The operator's view of the state.
    pub summary: JsonText,
    /// The last error, if the last transition recorded one.
    pub last_error: Option<Value>,
    /// When it was created.
    pub created_at: Timestamp,
    /// When its last transition was committed.
    pub updated_at: Timestamp,
}

impl From<Session> for SessionSummary {
    fn from(s: Session) -> Self {
        SessionSummary {
            id: s.id,
            job: s.job,
            stage: s.stage,
            status: s.status,
            revision: s.revision,
            iteration: s.iteration,
            summary: s.summary,
            last_error: s.last_error,
            created_at: s.created_at,
            updated_at: s.updated_at,
        }
    }
}

/// The artifacts of one iteration to write; `None` leaves a stored artifact as it is.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IterationWrite {
    /// The iteration's number, from 1.
    pub number: i64,
    /// The coarse plan (stage 4).
    pub coarse_plan: Option<JsonText>,
    /// The domain in the extended form, procedures by name (stage 5).
    pub domain_extended: Option<String>,
    /// The problem in the extended form (stage 5).
    pub problem_extended: Option<String>,
    /// The domain in standard PDDL 2.1 (stage 5).
    pub domain_standard: Option<String>,
    /// The problem in standard PDDL 2.1 (stage 5).
    pub problem_standard: Option<String>,
    /// The planner's output: plan, metric, search statistics (stage 6).
    pub planner_output: Option<JsonText>,
    /// The fine plan (stage 6).
    pub fine_plan: Option<JsonText>,
    /// The consistency report (stage 7).
    pub report: Option<JsonText>,
}

/// A stored iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct Iteration {
    /// The session.
    pub session: SessionId,
    /// Its number, from 1.
    pub number: i64,
    /// The artifacts made so far (`number` is the same as above).
    pub artifacts: IterationWrite,
    /// When it was created.
    pub created_at: Timestamp,
    /// When an artifact was last written.
    pub updated_at: Timestamp,
}

/// Which sessions [`Store::find_sessions`] lists (every field `None`: all).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SessionFilter {
    /// Only this job's.
    pub job: Option<JobId>,
    /// Only sessions with this status.
    pub status: Option<SessionStatus>,
    /// Only sessions at this stage.
    pub stage: Option<Stage>,
}

/// One transition of a session, as the state machine returned it.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// The session.
    pub session: SessionId,
    /// The revision the transition was computed from.
    pub expected_revision: i64,
    /// The new stage.
    pub stage: Stage,
    /// The new status.
    pub status: SessionStatus,
    /// The new iteration number.
    pub iteration: i64,
    /// The new state without its iterand, as JSON text (its writer serialises it once,
    /// straight from its types).
    pub state: String,
    /// The new state's iterand as JSON text, when the transition changed it; `None` keeps
    /// the stored one.
    pub iterand: Option<String>,
    /// The operator's view of the new state.
    pub summary: Value,
    /// The error to record (`None` clears it).
    pub last_error: Option<Value>,
    /// Iteration artifacts to write.
    pub iterations: Vec<IterationWrite>,
    /// Events to append to the session's stream.
    pub events: Vec<NewEvent>,
    /// Execution records (sign-offs, telemetry) to log with it.
    pub execution: Vec<crate::ExecutionWrite>,
    /// The lease the committed row keeps: `None` frees it (the usual case: a stage the new
    /// state asks for is claimed afresh); `Some` keeps the session claimed by this owner for
    /// this long from the commit, for a worker that goes on with the next automatic stage
    /// itself.
    pub lease: Option<crate::Lease>,
    /// The commit must survive a power cut (a sign-off, an acceptance, a telemetry
    /// report): on SQLite it is made with `synchronous = FULL` (the others with `NORMAL`,
    /// which WAL keeps consistent but may lose the last commits of a power cut); every
    /// PostgreSQL commit is durable.
    pub durable: bool,
}

#[derive(sqlx::FromRow)]
struct Row {
    #[sqlx(flatten)]
    head: SummaryRow,
    state: String,
    iterand: String,
}

impl Row {
    fn into_session(self) -> Result<Session> {
        let state = parse_json("session state", &self.state)?;
        let iterand = parse_json("session iterand", &self.iterand)?;
        let h = self.head.into_summary()?;
        Ok(Session {
            id: h.id,
            job: h.job,
            stage: h.stage,
            status: h.status,
            revision: h.revision,
            iteration: h.iteration,
            state,
            iterand,
            summary: h.summary,
            last_error: h.last_error,
            created_at: h.created_at,
            updated_at: h.updated_at,
        })
    }
}

#[derive(sqlx::FromRow)]
struct SummaryRow {
    id: String,
    job_id: String,
    stage: String,
    status: String,
    revision: i64,
    iteration: i64,
    summary: String,
    last_error: Option<String>,
    created_at: i64,
    updated_at: i64,
}

#[derive(sqlx::FromRow)]
struct IterationRow {
    session_id: String,
    number: i64,
    coarse_plan: Option<String>,
    domain_extended: Option<String>,
    problem_extended: Option<String>,
    domain_standard: Option<String>,
    problem_standard: Option<String>,
    planner_output: Option<String>,
    fine_plan: Option<String>,
    report: Option<String>,
    created_at: i64,
    updated_at: i64,
}

impl IterationRow {
    fn into_iteration(self) -> Result<Iteration> {
        Ok(Iteration {
            session: parse_id("session", &self.session_id)?,
            number: self.number,
            artifacts: IterationWrite {
                number: self.number,
                coarse_plan: text_opt("coarse plan", self.coarse_plan)?,
                domain_extended: self.domain_extended,
                problem_extended: self.problem_extended,
                domain_standard: self.domain_standard,
                problem_standard: self.problem_standard,
                planner_output: text_opt("planner output", self.planner_output)?,
                fine_plan: text_opt("fine plan", self.fine_plan)?,
                report: text_opt("report", self.report)?,
            },
            created_at: Timestamp(self.created_at),
            updated_at: Timestamp(self.updated_at),
        })
    }
}

/// Stored JSON text, checked, when there is some.
fn text_opt(what: &str, text: Option<String>) -> Result<Option<JsonText>> {
    text.map(|t| JsonText::parse(what, t)).transpose()
}

async fn fetch(conn: &mut AnyConnection, id: SessionId) -> Result<Session> {
    // The state has its own table (migration 0007): the session's row, read by every poll
    // and claim and rewritten by every lease, stays small.
    let row: Option<Row> = sqlx::query_as(
        "SELECT s.id, s.job_id, s.stage, s.status, s.revision, s.iteration, st.state,
                st.iterand, s.summary, s.last_error, s.created_at, s.updated_at
         FROM sessions AS s JOIN session_states AS st ON st.session_id = s.id
         WHERE s.id = $1",
    )
    .bind(id.to_string())
    .fetch_optional(conn)
    .await?;
    row.ok_or_else(|| StoreError::NotFound {
        what: "session",
        id: id.to_string(),
    })?
    .into_session()
}

async fn fetch_summary(conn: &mut AnyConnection, id: SessionId) -> Result<SessionSummary> {
    let row: Option<SummaryRow> = sqlx::query_as(
        "SELECT id, job_id, stage, status, revision, iteration, summary, last_error,
                created_at, updated_at
         FROM sessions WHERE id = $1",
    )
    .bind(id.to_string())
    .fetch_optional(conn)
    .await?;
    row.ok_or_else(|| StoreError::NotFound {
        what: "session",
        id: id.to_string(),
    })?
    .into_summary()
}

impl SummaryRow {
    fn into_summary(self) -> Result<SessionSummary> {
        Ok(SessionSummary {
            id: parse_id("session", &self.id)?,
            job: parse_id("job", &self.job_id)?,
            summary: JsonText::parse("session summary", self.summary)?,
            last_error: parse_json_opt("session error", self.last_error.as_deref())?,
            stage: Stage::from_name(&self.stage)
                .ok_or_else(|| StoreError::Corrupt(format!("unknown stage {:?}", self.stage)))?,
            status: self.status.parse()?,
            revision: self.revision,
            iteration: self.iteration,
            created_at: Timestamp(self.created_at),
            updated_at: Timestamp(self.updated_at),
        })
    }
}

/// The head of the insert of an iteration's row: its columns. Shared by
/// [`ITERATION_UPSERT`] and [`postgres_transition`], like [`iteration_merge!`].
macro_rules! iteration_insert {
    () => {
        "INSERT INTO iterations (session_id, number, coarse_plan, domain_extended,
                         problem_extended, domain_standard, problem_standard,
                         planner_output, fine_plan, report, created_at, updated_at)"
    };
}

/// What an upsert of an iteration's row keeps of the stored row: an artifact written NULL
/// keeps the stored one. One text for both backends' upserts, so that they cannot drift.
macro_rules! iteration_merge {
    () => {
        " ON CONFLICT (session_id, number) DO UPDATE SET
     coarse_plan = COALESCE(excluded.coarse_plan, iterations.coarse_plan),
     domain_extended = COALESCE(excluded.domain_extended, iterations.domain_extended),
     problem_extended = COALESCE(excluded.problem_extended, iterations.problem_extended),
     domain_standard = COALESCE(excluded.domain_standard, iterations.domain_standard),
     problem_standard = COALESCE(excluded.problem_standard, iterations.problem_standard),
     planner_output = COALESCE(excluded.planner_output, iterations.planner_output),
     fine_plan = COALESCE(excluded.fine_plan, iterations.fine_plan),
     report = COALESCE(excluded.report, iterations.report),
     updated_at = excluded.updated_at"
    };
}

/// The upsert of an iteration's artifacts (`$1` session, `$2` number, `$3`–`$10` the
/// artifacts, NULL keeping what the row has, `$11` the time).
const ITERATION_UPSERT: &str = concat!(
    iteration_insert!(),
    " VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $11)",
    iteration_merge!()
);

/// Refuses an iteration number below 1 (what the schema's check would say).
fn check_number(it: &IterationWrite) -> Result<()> {
    if it.number < 1 {
        return Err(StoreError::Constraint(format!(
            "iteration numbers start at 1, found {}",
            it.number
        )));
    }
    Ok(())
}

/// The arguments of [`ITERATION_UPSERT`] for `it`.
fn iteration_args(session: SessionId, it: IterationWrite, now: Timestamp) -> Result<Vec<Arg>> {
    check_number(&it)?;
    let json = |v: Option<JsonText>| Arg::Text(v.map(JsonText::into_string));
    Ok(vec![
        session.to_string().into(),
        it.number.into(),
        json(it.coarse_plan),
        it.domain_extended.into(),
        it.problem_extended.into(),
        it.domain_standard.into(),
        it.problem_standard.into(),
        json(it.planner_output),
        json(it.fine_plan),
        json(it.report),
        now.0.into(),
    ])
}

/// The compare-and-swap of a transition: the session's new row if it is still at the
/// expected revision (`$1` stage, `$2` status, `$3` iteration, `$4` summary, `$5` last
/// error, `$6` the time, `$7` the session, `$8` the expected revision, `$9` and `$10` the
/// lease: [`cas_args`]). One text for both backends.
macro_rules! compare_and_swap {
    () => {
        "UPDATE sessions SET stage = $1, status = $2, iteration = $3, summary = $4,
                last_error = $5, revision = revision + 1, updated_at = $6,
                lease_owner = $9, lease_until = $10
         WHERE id = $7 AND revision = $8"
    };
}

/// The columns of a [`SummaryRow`], as a transition returns them.
macro_rules! summary_columns {
    () => {
        "id, job_id, stage, status, revision, iteration, summary, last_error, created_at,
         updated_at"
    };
}

/// The arguments of [`compare_and_swap!`].
fn cas_args(
    t: &Transition,
    now: Timestamp,
    summary: String,
    last_error: Option<String>,
) -> Vec<Arg> {
    let lease_until = t
        .lease
        .as_ref()
        .map(|l| crate::claims::until(now, l.duration));
    vec![
        t.stage.name().to_string().into(),
        t.status.as_str().to_string().into(),
        t.iteration.into(),
        summary.into(),
        last_error.into(),
        now.0.into(),
        t.session.to_string().into(),
        t.expected_revision.into(),
        t.lease.as_ref().map(|l| l.owner.clone()).into(),
        lease_until.into(),
    ]
}

/// How many times a transition's statement runs on PostgreSQL when its events' numbers keep
/// being taken by other writers ([`postgres_transition`]).
const NUMBERING_ATTEMPTS: u32 = 3;

/// On PostgreSQL, a whole transition as one statement of data-modifying CTEs, run outside
/// any explicit transaction (one round trip, where `BEGIN`, the compare-and-swap, the writes
/// and `COMMIT` took four): the compare-and-swap (`cas`, [`compare_and_swap!`]), then, from
/// its row so that nothing is written when it matched none, the state, the iterations
/// ([`ITERATION_UPSERT`]'s upsert each), the execution records and the events numbered after
/// the stream's last one. The statement answers the session's new row and the number before
/// the first event's, or no row when the session is not at the expected revision.
///
/// PostgreSQL runs every data-modifying CTE once and to completion, all of them on one
/// snapshot, so two may not touch one row: writes to one iteration number are merged first
/// (later fields over earlier, as the upserts in turn would). That snapshot is taken before
/// the compare-and-swap waits for the session's row lock, so an event another writer
/// committed meanwhile can be missing from `last`: the insert then breaks the stream's
/// unique numbering, the statement writes nothing, and [`Store::commit_on_postgres`] runs it
/// again.
fn postgres_transition(
    t: &mut Transition,
    now: Timestamp,
    summary: String,
    last_error: Option<String>,
) -> Result<(String, Vec<Arg>)> {
    let mut args = cas_args(t, now, summary, last_error);
    let next = |args: &mut Vec<Arg>, a: Arg| {
        args.push(a);
        format!("${}", args.len())
    };
    let state = next(&mut args, std::mem::take(&mut t.state).into());
    let iterand = next(&mut args, t.iterand.take().into());
    let mut sql = format!(
        concat!(
            "WITH cas AS (",
            compare_and_swap!(),
            " RETURNING ",
            summary_columns!(),
            "),\n st AS (UPDATE session_states SET state = {state},
                iterand = COALESCE({iterand}, iterand)
                WHERE session_id = (SELECT id FROM cas))"
        ),
        state = state,
        iterand = iterand
    );
    let revision = t.expected_revision + 1;
    for (k, it) in merge_by_number(std::mem::take(&mut t.iterations))?
        .into_iter()
        .enumerate()
    {
        let json = |v: Option<JsonText>| Arg::Text(v.map(JsonText::into_string));
        let vals = [
            next(&mut args, it.number.into()),
            next(&mut args, json(it.coarse_plan)),
            next(&mut args, it.domain_extended.into()),
            next(&mut args, it.problem_extended.into()),
            next(&mut args, it.domain_standard.into()),
            next(&mut args, it.problem_standard.into()),
            next(&mut args, json(it.planner_output)),
            next(&mut args, json(it.fine_plan)),
            next(&mut args, json(it.report)),
        ]
        .join(", ");
        sql.push_str(&format!(
            concat!(
                ",\n it{k} AS (",
                iteration_insert!(),
                " SELECT $7, {vals}, $6, $6 FROM cas",
                iteration_merge!(),
                ")"
            ),
            k = k,
            vals = vals
        ));
    }
    for (k, x) in t.execution.iter().enumerate() {
        let vals = [
            next(&mut args, revision.into()),
            next(&mut args, x.kind.as_str().to_string().into()),
            next(&mut args, x.iteration.into()),
            next(&mut args, x.sha256.clone().into()),
            next(&mut args, x.body.to_string().into()),
        ]
        .join(", ");
        sql.push_str(&format!(
            ",\n ex{k} AS (INSERT INTO session_execution
                 (session_id, revision, kind, iteration, sha256, body, created_at)
             SELECT $7, {vals}, $6 FROM cas)"
        ));
    }
    if t.events.is_empty() {
        sql.push_str(concat!(
            "\nSELECT ",
            summary_columns!(),
            ", 0::BIGINT AS before FROM cas"
        ));
        return Ok((sql, args));
    }
    let rows: Vec<String> = t
        .events
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let kind = next(&mut args, e.kind.as_str().to_string().into());
            let data = next(&mut args, e.data.to_string().into());
            format!("({}, {kind}, {data})", k + 1)
        })
        .collect();
    sql.push_str(&format!(
        concat!(
            ",\n last AS (SELECT COALESCE(MAX(seq), 0) AS seq FROM events WHERE session_id = $7),
             ev AS (INSERT INTO events (session_id, seq, kind, data, created_at)
                    SELECT $7, last.seq + v.k, v.kind, v.data, $6
                    FROM cas, last, (VALUES {rows}) AS v (k, kind, data))
             SELECT ",
            summary_columns!(),
            ", last.seq AS before FROM cas, last"
        ),
        rows = rows.join(", ")
    ));
    Ok((sql, args))
}

/// The events a transition wrote to `stream` at `now`, with the numbers they were given.
fn numbered(
    stream: EventStream,
    events: Vec<NewEvent>,
    seqs: impl IntoIterator<Item = i64>,
    now: Timestamp,
) -> Vec<Event> {
    events
        .into_iter()
        .zip(seqs)
        .map(|(e, seq)| Event {
            stream,
            seq,
            kind: e.kind,
            data: e.data,
            created_at: now,
        })
        .collect()
}

/// Iteration writes with one per number, in the order of first appearance: a later write's
/// artifacts over an earlier one's.
fn merge_by_number(writes: Vec<IterationWrite>) -> Result<Vec<IterationWrite>> {
    let mut out: Vec<IterationWrite> = Vec::with_capacity(writes.len());
    for w in writes {
        check_number(&w)?;
        match out.iter_mut().find(|o| o.number == w.number) {
            Some(o) => {
                let keep = |new: Option<String>, old: &mut Option<String>| {
                    if new.is_some() {
                        *old = new;
                    }
                };
                keep(w.domain_extended, &mut o.domain_extended);
                keep(w.problem_extended, &mut o.problem_extended);
                keep(w.domain_standard, &mut o.domain_standard);
                keep(w.problem_standard, &mut o.problem_standard);
                o.coarse_plan = w.coarse_plan.or(o.coarse_plan.take());
                o.planner_output = w.planner_output.or(o.planner_output.take());
                o.fine_plan = w.fine_plan.or(o.fine_plan.take());
                o.report = w.report.or(o.report.take());
            }
            None => out.push(w),
        }
    }
    Ok(out)
}

impl Store {
    /// Creates a session for a job (which must exist), with the events of its creation;
    /// returns it without its state (the caller has that).
    #[tracing::instrument(skip_all, fields(job = %new.job))]
    pub async fn create_session(&self, new: NewSession) -> Result<(SessionSummary, Vec<Event>)> {
        let id = SessionId::new();
        let now = Timestamp::now();
        // Serialised before the write lock is taken.
        let (state, summary) = (new.state, new.summary.to_string());
        let mut tx = self.write_tx().await?;
        let done = sqlx::query(
            "INSERT INTO sessions (id, job_id, stage, status, revision, iteration,
                                   summary, created_at, updated_at)
             SELECT $1, id, $2, $3, 0, 0, $4, $5, $6 FROM jobs WHERE id = $7",
        )
        .bind(id.to_string())
        .bind(new.stage.name())
        .bind(new.status.as_str())
        .bind(summary)
        .bind(now.0)
        .bind(now.0)
        .bind(new.job.to_string())
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                what: "job",
                id: new.job.to_string(),
            });
        }
        sqlx::query("INSERT INTO session_states (session_id, state, iterand) VALUES ($1, $2, $3)")
            .bind(id.to_string())
            .bind(state)
            .bind(new.iterand.unwrap_or_else(|| "null".into()))
            .execute(&mut *tx)
            .await?;
        let mut written = Vec::with_capacity(new.events.len());
        for e in &new.events {
            written.push(
                events::append(self.backend, &mut tx, EventStream::Session(id), e, now).await?,
            );
        }
        let session = fetch_summary(&mut tx, id).await?;
        tx.commit().await?;
        self.committed(&session);
        Ok((session, written))
    }

    /// The session with this id.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn get_session(&self, id: SessionId) -> Result<Session> {
        let mut conn = self.reads.take(&self.pool).await?;
        let session = fetch(&mut conn, id).await;
        if matches!(session, Ok(_) | Err(StoreError::NotFound { .. })) {
            self.reads.put(conn);
        }
        session
    }

    /// The session with this id without its machine state (see [`SessionSummary`]).
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn get_session_summary(&self, id: SessionId) -> Result<SessionSummary> {
        if let Some(c) = &self.summaries
            && let Some(row) = c.get(id)
        {
            return Ok(row);
        }
        let mut conn = self.reads.take(&self.pool).await?;
        let row = fetch_summary(&mut conn, id).await;
        // A session that is not there is an answer too; any other error keeps the
        // connection out of the stash.
        if matches!(row, Ok(_) | Err(StoreError::NotFound { .. })) {
            self.reads.put(conn);
        }
        let row = row?;
        self.committed(&row);
        Ok(row)
    }

    /// The sessions of a job, newest first, without their states. An unknown job is
    /// [`StoreError::NotFound`].
    #[tracing::instrument(skip_all, fields(%job))]
    pub async fn list_sessions(
        &self,
        job: JobId,
        page: PageRequest,
    ) -> Result<Page<SessionSummary>> {
        let known: Option<String> = sqlx::query_scalar("SELECT id FROM jobs WHERE id = $1")
            .bind(job.to_string())
            .fetch_optional(&self.pool)
            .await?;
        if known.is_none() {
            return Err(StoreError::NotFound {
                what: "job",
                id: job.to_string(),
            });
        }
        let filter = SessionFilter {
            job: Some(job),
            ..SessionFilter::default()
        };
        self.find_sessions(&filter, page).await
    }

    /// Sessions across jobs, newest first, as `filter` selects them (a page of
    /// `page.limit`, older than `page.before`).
    pub async fn find_sessions(
        &self,
        filter: &SessionFilter,
        page: PageRequest,
    ) -> Result<Page<SessionSummary>> {
        let rows: Vec<SummaryRow> = sqlx::query_as(
            "SELECT id, job_id, stage, status, revision, iteration, summary, last_error,
                    created_at, updated_at
             FROM sessions
             WHERE ($1 IS NULL OR id < $1)
               AND ($2 IS NULL OR job_id = $2)
               AND ($3 IS NULL OR status = $3)
               AND ($4 IS NULL OR stage = $4)
             ORDER BY id DESC LIMIT $5",
        )
        .bind(page.sql_before())
        .bind(filter.job.map(|j| j.to_string()))
        .bind(filter.status.map(|s| s.as_str().to_string()))
        .bind(filter.stage.map(|s| s.name().to_string()))
        .bind(page.sql_limit() + 1)
        .fetch_all(&self.pool)
        .await?;
        let items = rows
            .into_iter()
            .map(SummaryRow::into_summary)
            .collect::<Result<Vec<_>>>()?;
        Ok(Page::from_rows(items, &page, |s| s.id.0))
    }

    /// Commits one transition: the session's new row (revision + 1), its iteration artifacts
    /// and its events, in one transaction. If the session moved on since
    /// `expected_revision`, nothing is written: [`StoreError::StaleRevision`]. Returns the
    /// session without its state (the caller has that). The session's lease is freed (a stage
    /// the new state asks for is claimed afresh, [`Store::claim_session`]) unless the
    /// transition keeps it ([`Transition::lease`]).
    #[tracing::instrument(skip_all, fields(session = %t.session, revision = t.expected_revision))]
    pub async fn commit_transition(&self, t: Transition) -> Result<(SessionSummary, Vec<Event>)> {
        let now = Timestamp::now();
        // Serialised before the write lock is taken: the lock is held for the writes only.
        let summary = t.summary.to_string();
        let last_error = t.last_error.as_ref().map(Value::to_string);
        if self.backend == Backend::Postgres {
            return self.commit_on_postgres(t, now, summary, last_error).await;
        }
        // A kept write connection ([`crate::stash`]), back in the stash once committed; on
        // any error it goes back to the pool, whose ping flushes the rollback.
        let mut conn = self.writes.take(&self.writer).await?;
        let durable = t.durable;
        if durable {
            sqlx::raw_sql("PRAGMA synchronous = FULL")
                .execute(&mut *conn)
                .await?;
        }
        // PostgreSQL returned above: `BEGIN IMMEDIATE`, as in [`Store::write_tx`].
        let mut tx = sqlx::Connection::begin_with(&mut *conn, "BEGIN IMMEDIATE").await?;
        // The row as it is after the update (what the caller gets back) comes with it: the
        // rest of the transaction does not change it.
        let updated = crate::batch::bind(
            sqlx::query(concat!(
                compare_and_swap!(),
                " RETURNING ",
                summary_columns!()
            )),
            cas_args(&t, now, summary, last_error),
        )
        .fetch_optional(&mut *tx)
        .await?
        .map(|r| SummaryRow::from_row(&r))
        .transpose()?;
        let Some(updated) = updated else {
            let current = fetch_summary(&mut tx, t.session).await?;
            return Err(StoreError::StaleRevision {
                expected: t.expected_revision,
                current: current.revision,
            });
        };
        // The rest in one call to the connection's thread: one batch.
        let stream = EventStream::Session(t.session);
        let id = t.session.to_string();
        let mut batch = Batch::default();
        batch.push(
            "UPDATE session_states SET state = $1, iterand = COALESCE($3, iterand)
             WHERE session_id = $2",
            vec![t.state.into(), id.clone().into(), t.iterand.into()],
        );
        for it in t.iterations {
            batch.push(ITERATION_UPSERT, iteration_args(t.session, it, now)?);
        }
        for x in &t.execution {
            let (sql, args) = crate::execution::insert(t.session, t.expected_revision + 1, x, now);
            batch.push(sql, args);
        }
        for e in &t.events {
            batch.push(
                events::insert_sql(stream),
                vec![
                    id.clone().into(),
                    e.kind.as_str().to_string().into(),
                    e.data.to_string().into(),
                    now.0.into(),
                ],
            );
        }
        let seqs = batch.run(&mut tx).await?;
        if seqs.len() != t.events.len() {
            return Err(StoreError::Corrupt(format!(
                "{} events written, {} numbered",
                t.events.len(),
                seqs.len()
            )));
        }
        let written = numbered(stream, t.events, seqs, now);
        tx.commit().await?;
        if durable {
            sqlx::raw_sql("PRAGMA synchronous = NORMAL")
                .execute(&mut *conn)
                .await?;
        }
        self.writes.put(conn);
        let updated = updated.into_summary()?;
        self.committed(&updated);
        Ok((updated, written))
    }

    /// [`Store::commit_transition`] on PostgreSQL: one statement ([`postgres_transition`]) on
    /// a kept write connection, run again (up to [`NUMBERING_ATTEMPTS`] in all) when another
    /// writer took its events' numbers meanwhile.
    async fn commit_on_postgres(
        &self,
        mut t: Transition,
        now: Timestamp,
        summary: String,
        last_error: Option<String>,
    ) -> Result<(SessionSummary, Vec<Event>)> {
        let (sql, args) = postgres_transition(&mut t, now, summary, last_error)?;
        // Back in the stash once committed; after an error it goes back to the pool. Outside
        // an explicit transaction a failed statement leaves nothing open on it.
        let mut conn = self.writes.take(&self.writer).await?;
        let mut attempt = 1;
        let row = loop {
            let run =
                crate::batch::bind(sqlx::query(sqlx::AssertSqlSafe(sql.clone())), args.clone())
                    .fetch_optional(&mut *conn)
                    .await;
            match run {
                Err(sqlx::Error::Database(e))
                    if attempt < NUMBERING_ATTEMPTS
                        && e.constraint() == Some("events_by_session") =>
                {
                    attempt += 1;
                }
                run => break run?,
            }
        };
        let Some(row) = row else {
            let current = fetch_summary(&mut conn, t.session).await?;
            return Err(StoreError::StaleRevision {
                expected: t.expected_revision,
                current: current.revision,
            });
        };
        let before: i64 = row.try_get("before")?;
        let updated = SummaryRow::from_row(&row)?.into_summary()?;
        self.writes.put(conn);
        let written = numbered(EventStream::Session(t.session), t.events, before + 1.., now);
        self.committed(&updated);
        Ok((updated, written))
    }

    /// The iterations of a session, in order.
    #[tracing::instrument(skip_all, fields(%session))]
    pub async fn list_iterations(&self, session: SessionId) -> Result<Vec<Iteration>> {
        let rows: Vec<IterationRow> = sqlx::query_as(
            "SELECT session_id, number, coarse_plan, domain_extended, problem_extended,
                    domain_standard, problem_standard, planner_output, fine_plan, report,
                    created_at, updated_at
             FROM iterations WHERE session_id = $1 ORDER BY number",
        )
        .bind(session.to_string())
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(IterationRow::into_iteration).collect()
    }

    /// One iteration of a session.
    #[tracing::instrument(skip_all, fields(%session, number))]
    pub async fn get_iteration(&self, session: SessionId, number: i64) -> Result<Iteration> {
        let row: Option<IterationRow> = sqlx::query_as(
            "SELECT session_id, number, coarse_plan, domain_extended, problem_extended,
                    domain_standard, problem_standard, planner_output, fine_plan, report,
                    created_at, updated_at
             FROM iterations WHERE session_id = $1 AND number = $2",
        )
        .bind(session.to_string())
        .bind(number)
        .fetch_optional(&self.pool)
        .await?;
        row.ok_or_else(|| StoreError::NotFound {
            what: "iteration",
            id: format!("{session}/{number}"),
        })?
        .into_iteration()
    }
}
