//! Planning runs: a durable queue of solves for the server's worker pool.

use crate::events::{self, Event, EventKind, EventStream, NewEvent};
use crate::{Page, PageRequest, Result, RunId, SessionId, Store, StoreError, Timestamp};
use crate::{parse_id, parse_json, parse_json_opt};
use serde_json::{Value, json};
use sqlx::AnyConnection;
use std::fmt;
use std::str::FromStr;

/// Where a planning run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RunStatus {
    /// Waiting for a solver.
    Queued,
    /// Being solved.
    Running,
    /// Finished with a plan.
    Solved,
    /// Finished: the problem has no plan.
    Unsolvable,
    /// Finished: a limit was reached before any plan.
    NoPlan,
    /// Finished: cancelled by a client.
    Cancelled,
    /// Finished: the input could not be solved at all (a grounding fault, an internal error).
    Error,
}

impl RunStatus {
    /// Every status.
    pub const ALL: [RunStatus; 7] = [
        RunStatus::Queued,
        RunStatus::Running,
        RunStatus::Solved,
        RunStatus::Unsolvable,
        RunStatus::NoPlan,
        RunStatus::Cancelled,
        RunStatus::Error,
    ];

    /// The stored (and API) name.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Queued => "queued",
            RunStatus::Running => "running",
            RunStatus::Solved => "solved",
            RunStatus::Unsolvable => "unsolvable",
            RunStatus::NoPlan => "no_plan",
            RunStatus::Cancelled => "cancelled",
            RunStatus::Error => "error",
        }
    }

    /// Whether the run is over.
    pub fn is_terminal(self) -> bool {
        !matches!(self, RunStatus::Queued | RunStatus::Running)
    }
}

impl fmt::Display for RunStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for RunStatus {
    type Err = StoreError;
    fn from_str(s: &str) -> Result<Self> {
        RunStatus::ALL
            .into_iter()
            .find(|st| st.as_str() == s)
            .ok_or_else(|| StoreError::Corrupt(format!("unknown run status {s:?}")))
    }
}

/// A planning run to queue.
#[derive(Clone, Debug, PartialEq)]
pub struct NewRun {
    /// The domain's PDDL text.
    pub domain: String,
    /// The problem's PDDL text.
    pub problem: String,
    /// The limits (time, memory, ...), as the server defines them.
    pub limits: Value,
    /// The session and iteration the run solves for; `None` for direct planning.
    pub session: Option<(SessionId, i64)>,
}

/// A stored planning run.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanningRun {
    /// Its id.
    pub id: RunId,
    /// The session and iteration it solves for, if any.
    pub session: Option<(SessionId, i64)>,
    /// The domain's PDDL text.
    pub domain: String,
    /// The problem's PDDL text.
    pub problem: String,
    /// The limits.
    pub limits: Value,
    /// Where it is.
    pub status: RunStatus,
    /// Whether a client asked to cancel it while it was running.
    pub cancel_requested: bool,
    /// How many times a solver started it (more than one after a restart).
    pub attempts: i64,
    /// The last progress figures reported.
    pub progress: Option<Value>,
    /// The result, once finished with one.
    pub result: Option<Value>,
    /// The error, once finished with one.
    pub error: Option<Value>,
    /// When it was queued.
    pub created_at: Timestamp,
    /// When a solver last started it.
    pub started_at: Option<Timestamp>,
    /// When it finished.
    pub finished_at: Option<Timestamp>,
}

/// A planning run without its PDDL texts and result, for lists.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Its id.
    pub id: RunId,
    /// Where it is.
    pub status: RunStatus,
    /// When it was queued.
    pub created_at: Timestamp,
    /// When it finished.
    pub finished_at: Option<Timestamp>,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub struct RunFinish {
    /// A terminal status.
    pub status: RunStatus,
    /// The result, if any.
    pub result: Option<Value>,
    /// The error, if any.
    pub error: Option<Value>,
}

/// What a cancellation request did.
#[derive(Clone, Debug, PartialEq)]
pub enum CancelOutcome {
    /// The run was queued and is now cancelled.
    Cancelled(PlanningRun),
    /// The run is running; the request is recorded for its solver to act on.
    Requested(PlanningRun),
    /// The run had already finished; nothing changed.
    AlreadyFinished(PlanningRun),
}

#[derive(sqlx::FromRow)]
struct Row {
    id: String,
    session_id: Option<String>,
    iteration: Option<i64>,
    domain: String,
    problem: String,
    limits: String,
    status: String,
    cancel_requested: i64,
    attempts: i64,
    progress: Option<String>,
    result: Option<String>,
    error: Option<String>,
    created_at: i64,
    started_at: Option<i64>,
    finished_at: Option<i64>,
}

impl Row {
    fn into_run(self) -> Result<PlanningRun> {
        let session = match (self.session_id, self.iteration) {
            (Some(s), Some(i)) => Some((parse_id("session", &s)?, i)),
            _ => None,
        };
        Ok(PlanningRun {
            id: parse_id("planning run", &self.id)?,
            session,
            limits: parse_json("run limits", &self.limits)?,
            status: self.status.parse()?,
            cancel_requested: self.cancel_requested != 0,
            attempts: self.attempts,
            progress: parse_json_opt("run progress", self.progress.as_deref())?,
            result: parse_json_opt("run result", self.result.as_deref())?,
            error: parse_json_opt("run error", self.error.as_deref())?,
            domain: self.domain,
            problem: self.problem,
            created_at: Timestamp(self.created_at),
            started_at: self.started_at.map(Timestamp),
            finished_at: self.finished_at.map(Timestamp),
        })
    }
}

pub(crate) async fn fetch(conn: &mut AnyConnection, id: RunId) -> Result<PlanningRun> {
    let row: Option<Row> = sqlx::query_as(
        "SELECT id, session_id, iteration, domain, problem, limits, status, cancel_requested,
                attempts, progress, result, error, created_at, started_at, finished_at
         FROM planning_runs WHERE id = $1",
    )
    .bind(id.to_string())
    .fetch_optional(conn)
    .await?;
    row.ok_or_else(|| StoreError::NotFound {
        what: "planning run",
        id: id.to_string(),
    })?
    .into_run()
}

fn run_event(kind: EventKind, data: Value) -> NewEvent {
    NewEvent::new(kind, data)
}

impl Store {
    /// Queues a planning run, with its first event (`queued`).
    #[tracing::instrument(skip_all)]
    pub async fn create_run(&self, new: NewRun) -> Result<PlanningRun> {
        let id = RunId::new();
        let now = Timestamp::now();
        let mut tx = self.write_tx().await?;
        sqlx::query(
            "INSERT INTO planning_runs (id, session_id, iteration, domain, problem, limits,
                                        status, created_at, updated_at)
             VALUES ($1, $2, $3, $4, $5, $6, 'queued', $7, $8)",
        )
        .bind(id.to_string())
        .bind(new.session.map(|(s, _)| s.to_string()))
        .bind(new.session.map(|(_, i)| i))
        .bind(&new.domain)
        .bind(&new.problem)
        .bind(new.limits.to_string())
        .bind(now.0)
        .bind(now.0)
        .execute(&mut *tx)
        .await?;
        events::append(
            self.backend,
            &mut tx,
            EventStream::Run(id),
            &run_event(EventKind::Status, json!({"status": "queued"})),
            now,
        )
        .await?;
        let run = fetch(&mut tx, id).await?;
        tx.commit().await?;
        Ok(run)
    }

    /// The planning run with this id.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn get_run(&self, id: RunId) -> Result<PlanningRun> {
        let mut conn = self.pool.acquire().await?;
        fetch(&mut conn, id).await
    }

    /// Planning runs, newest first.
    #[tracing::instrument(skip_all)]
    pub async fn list_runs(&self, page: PageRequest) -> Result<Page<RunSummary>> {
        let rows: Vec<(String, String, i64, Option<i64>)> = sqlx::query_as(
            "SELECT id, status, created_at, finished_at FROM planning_runs
             WHERE ($1 IS NULL OR id < $1) ORDER BY id DESC LIMIT $2",
        )
        .bind(page.sql_before())
        .bind(page.sql_limit() + 1)
        .fetch_all(&self.pool)
        .await?;
        let items = rows
            .into_iter()
            .map(|(id, status, created, finished)| {
                Ok(RunSummary {
                    id: parse_id("planning run", &id)?,
                    status: status.parse()?,
                    created_at: Timestamp(created),
                    finished_at: finished.map(Timestamp),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Page::from_rows(items, &page, |r| r.id.0))
    }

    /// Records the progress figures of a run `owner` is solving, and appends them as a
    /// `progress` event. `None`: `owner` does not hold the run's lease any more; nothing is
    /// written.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn record_progress(
        &self,
        id: RunId,
        owner: &str,
        progress: Value,
    ) -> Result<Option<Event>> {
        let now = Timestamp::now();
        let mut tx = self.write_tx().await?;
        let done = sqlx::query(
            "UPDATE planning_runs SET progress = $1, updated_at = $2
             WHERE id = $3 AND status = 'running' AND lease_owner = $4",
        )
        .bind(progress.to_string())
        .bind(now.0)
        .bind(id.to_string())
        .bind(owner)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 0 {
            return Ok(None);
        }
        let event = events::append(
            self.backend,
            &mut tx,
            EventStream::Run(id),
            &run_event(EventKind::Progress, progress),
            now,
        )
        .await?;
        tx.commit().await?;
        Ok(Some(event))
    }

    /// Finishes a run `owner` is solving with a terminal status, result and error, and
    /// appends a `status` event holding the status. A run that is not running, or whose lease
    /// `owner` lost, is left as it is and returned unchanged.
    #[tracing::instrument(skip_all, fields(%id, status = %finish.status))]
    pub async fn finish_run(
        &self,
        id: RunId,
        owner: &str,
        finish: RunFinish,
    ) -> Result<PlanningRun> {
        if !finish.status.is_terminal() {
            return Err(StoreError::Constraint(format!(
                "cannot finish a run as {}",
                finish.status
            )));
        }
        let now = Timestamp::now();
        let mut tx = self.write_tx().await?;
        let done = sqlx::query(
            "UPDATE planning_runs
             SET status = $1, result = $2, error = $3, finished_at = $4, updated_at = $5,
                 lease_owner = NULL, lease_until = NULL
             WHERE id = $6 AND status = 'running' AND lease_owner = $7",
        )
        .bind(finish.status.as_str())
        .bind(finish.result.as_ref().map(Value::to_string))
        .bind(finish.error.as_ref().map(Value::to_string))
        .bind(now.0)
        .bind(now.0)
        .bind(id.to_string())
        .bind(owner)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 1 {
            events::append(
                self.backend,
                &mut tx,
                EventStream::Run(id),
                &run_event(EventKind::Status, json!({"status": finish.status.as_str()})),
                now,
            )
            .await?;
        }
        let run = fetch(&mut tx, id).await?;
        tx.commit().await?;
        Ok(run)
    }

    /// Asks to cancel a run: a queued run is cancelled at once; for a running one the request
    /// is recorded (and survives a restart); a finished one is left alone.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn request_cancel(&self, id: RunId) -> Result<CancelOutcome> {
        let now = Timestamp::now();
        let mut tx = self.write_tx().await?;
        let run = fetch(&mut tx, id).await?;
        let outcome = match run.status {
            RunStatus::Queued => {
                sqlx::query(
                    "UPDATE planning_runs SET status = 'cancelled', cancel_requested = 1,
                            finished_at = $1, updated_at = $2 WHERE id = $3",
                )
                .bind(now.0)
                .bind(now.0)
                .bind(id.to_string())
                .execute(&mut *tx)
                .await?;
                events::append(
                    self.backend,
                    &mut tx,
                    EventStream::Run(id),
                    &run_event(EventKind::Status, json!({"status": "cancelled"})),
                    now,
                )
                .await?;
                CancelOutcome::Cancelled(fetch(&mut tx, id).await?)
            }
            RunStatus::Running => {
                if !run.cancel_requested {
                    sqlx::query(
                        "UPDATE planning_runs SET cancel_requested = 1, updated_at = $1
                         WHERE id = $2",
                    )
                    .bind(now.0)
                    .bind(id.to_string())
                    .execute(&mut *tx)
                    .await?;
                    events::append(
                        self.backend,
                        &mut tx,
                        EventStream::Run(id),
                        &run_event(EventKind::CancelRequested, json!({})),
                        now,
                    )
                    .await?;
                }
                CancelOutcome::Requested(fetch(&mut tx, id).await?)
            }
            _ => CancelOutcome::AlreadyFinished(run),
        };
        tx.commit().await?;
        Ok(outcome)
    }

    /// Puts a run `owner` is solving back in the queue (the server is stopping; this or
    /// another server resumes it), with a `status` event saying why.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn requeue_run(&self, id: RunId, owner: &str, reason: &str) -> Result<()> {
        let now = Timestamp::now();
        let mut tx = self.write_tx().await?;
        let done = sqlx::query(
            "UPDATE planning_runs SET status = 'queued', updated_at = $1,
                    lease_owner = NULL, lease_until = NULL
             WHERE id = $2 AND status = 'running' AND lease_owner = $3",
        )
        .bind(now.0)
        .bind(id.to_string())
        .bind(owner)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 1 {
            events::append(
                self.backend,
                &mut tx,
                EventStream::Run(id),
                &run_event(
                    EventKind::Status,
                    json!({"status": "queued", "reason": reason}),
                ),
                now,
            )
            .await?;
        }
        tx.commit().await?;
        Ok(())
    }
}
