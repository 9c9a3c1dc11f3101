//! Events: per stream (a session or a planning run), numbered 1, 2, 3... for SSE resume.

use crate::{Result, RunId, SessionId, Store, StoreError, Timestamp, parse_json};
use serde_json::Value;
use sqlx::AnyConnection;
use std::fmt;

/// Whose events: a session's or a planning run's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EventStream {
    /// A HITL session's stream.
    Session(SessionId),
    /// A planning run's stream.
    Run(RunId),
}

impl fmt::Display for EventStream {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EventStream::Session(id) => write!(f, "session {id}"),
            EventStream::Run(id) => write!(f, "planning run {id}"),
        }
    }
}

impl EventStream {
    fn id_text(&self) -> String {
        match self {
            EventStream::Session(id) => id.to_string(),
            EventStream::Run(id) => id.to_string(),
        }
    }
}

/// What an event says happened: its SSE event name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// A planning run's status changed (`queued`, `running`, a terminal status).
    Status,
    /// A planning run's search progress.
    Progress,
    /// A planning run found a better plan.
    PlanFound,
    /// A client asked to cancel a planning run.
    CancelRequested,
    /// A session committed a transition: its new stage, status and revision.
    Stage,
    /// The search progress of a session's stage 6.
    PlannerProgress,
    /// A session's iteration has its consistency report.
    ReportReady,
    /// A session's commands were signed off.
    SignedOff,
    /// A session's telemetry was reconciled with its plan.
    Reconciled,
}

impl EventKind {
    /// Every kind.
    pub const ALL: [EventKind; 9] = [
        EventKind::Status,
        EventKind::Progress,
        EventKind::PlanFound,
        EventKind::CancelRequested,
        EventKind::Stage,
        EventKind::PlannerProgress,
        EventKind::ReportReady,
        EventKind::SignedOff,
        EventKind::Reconciled,
    ];

    /// The stored (and SSE) name.
    pub const fn as_str(self) -> &'static str {
        match self {
            EventKind::Status => "status",
            EventKind::Progress => "progress",
            EventKind::PlanFound => "plan_found",
            EventKind::CancelRequested => "cancel_requested",
            EventKind::Stage => "stage",
            EventKind::PlannerProgress => "planner_progress",
            EventKind::ReportReady => "report_ready",
            EventKind::SignedOff => "signed_off",
            EventKind::Reconciled => "reconciled",
        }
    }
}

impl fmt::Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for EventKind {
    type Err = StoreError;
    fn from_str(s: &str) -> Result<Self> {
        EventKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| StoreError::Corrupt(format!("unknown event kind {s:?}")))
    }
}

/// An event to append.
#[derive(Clone, Debug, PartialEq)]
pub struct NewEvent {
    /// What happened: the SSE event name.
    pub kind: EventKind,
    /// Its data.
    pub data: Value,
}

impl NewEvent {
    /// An event of `kind` with `data`.
    pub fn new(kind: EventKind, data: Value) -> Self {
        NewEvent { kind, data }
    }
}

/// A stored event.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Its stream.
    pub stream: EventStream,
    /// Its number in the stream, from 1: the SSE id.
    pub seq: i64,
    /// What happened.
    pub kind: EventKind,
    /// Its data.
    pub data: Value,
    /// When it was stored.
    pub created_at: Timestamp,
}

#[derive(sqlx::FromRow)]
struct Row {
    seq: i64,
    kind: String,
    data: String,
    created_at: i64,
}

/// The insert of an event into `stream` (`$1` the stream's id, `$2` kind, `$3` data as
/// JSON text, `$4` time) that numbers it after the stream's last one and returns its number.
pub(crate) fn insert_sql(stream: EventStream) -> &'static str {
    match stream {
        EventStream::Session(_) => {
            "INSERT INTO events (session_id, seq, kind, data, created_at)
             SELECT $1, COALESCE(MAX(seq), 0) + 1, $2, $3, $4 FROM events WHERE session_id = $1
             RETURNING seq"
        }
        EventStream::Run(_) => {
            "INSERT INTO events (run_id, seq, kind, data, created_at)
             SELECT $1, COALESCE(MAX(seq), 0) + 1, $2, $3, $4 FROM events WHERE run_id = $1
             RETURNING seq"
        }
    }
}

/// Appends an event on `conn` (inside the caller's transaction, if any); one statement, so the
/// number is assigned atomically.
pub(crate) async fn append(
    backend: crate::Backend,
    conn: &mut AnyConnection,
    stream: EventStream,
    event: &NewEvent,
    now: Timestamp,
) -> Result<Event> {
    let sql = insert_sql(stream);
    if backend == crate::Backend::Postgres {
        // Two transactions must not number events of one stream alike: each takes the
        // stream owner's row lock first (SQLite's single writer serialises them anyway).
        let lock = match stream {
            EventStream::Session(_) => "SELECT id FROM sessions WHERE id = $1 FOR UPDATE",
            EventStream::Run(_) => "SELECT id FROM planning_runs WHERE id = $1 FOR UPDATE",
        };
        sqlx::query(lock)
            .bind(stream.id_text())
            .execute(&mut *conn)
            .await?;
    }
    let seq: i64 = sqlx::query_scalar(sql)
        .bind(stream.id_text())
        .bind(event.kind.as_str())
        .bind(event.data.to_string())
        .bind(now.0)
        .fetch_one(conn)
        .await?;
    Ok(Event {
        stream,
        seq,
        kind: event.kind,
        data: event.data.clone(),
        created_at: now,
    })
}

impl Store {
    /// Appends an event to a stream whose owner exists
    /// ([`StoreError::Constraint`] otherwise).
    #[tracing::instrument(skip_all, fields(%stream, kind = %event.kind))]
    pub async fn append_event(&self, stream: EventStream, event: NewEvent) -> Result<Event> {
        let mut tx = self.write_tx().await?;
        let e = append(self.backend, &mut tx, stream, &event, Timestamp::now()).await?;
        tx.commit().await?;
        Ok(e)
    }

    /// At most `limit` events of a stream numbered above `after`, in order.
    #[tracing::instrument(skip_all, fields(%stream, after))]
    pub async fn events_after(
        &self,
        stream: EventStream,
        after: i64,
        limit: u32,
    ) -> Result<Vec<Event>> {
        let sql = match stream {
            EventStream::Session(_) => {
                "SELECT seq, kind, data, created_at FROM events
                 WHERE session_id = $1 AND seq > $2 ORDER BY seq LIMIT $3"
            }
            EventStream::Run(_) => {
                "SELECT seq, kind, data, created_at FROM events
                 WHERE run_id = $1 AND seq > $2 ORDER BY seq LIMIT $3"
            }
        };
        let rows: Vec<Row> = sqlx::query_as(sql)
            .bind(stream.id_text())
            .bind(after)
            .bind(i64::from(limit))
            .fetch_all(&self.pool)
            .await?;
        rows.into_iter()
            .map(|r| {
                Ok(Event {
                    stream,
                    seq: r.seq,
                    data: parse_json("event data", &r.data)?,
                    kind: r.kind.parse()?,
                    created_at: Timestamp(r.created_at),
                })
            })
            .collect()
    }
}
