//! The execution loop's log: sign-offs and telemetry reconciliations of a session, written
//! with the transition that recorded them ([`crate::Transition::execution`]).

use crate::batch::Arg;
use crate::{Result, SessionId, Store, Timestamp, parse_json};
use serde_json::Value;

/// What kind of record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExecutionKind {
    /// A flight director signed a command sequence off.
    Signoff,
    /// A telemetry report was reconciled.
    Telemetry,
}

impl ExecutionKind {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            ExecutionKind::Signoff => "signoff",
            ExecutionKind::Telemetry => "telemetry",
        }
    }
}

/// A record to write with a transition.
#[derive(Clone, Debug, PartialEq)]
pub struct ExecutionWrite {
    /// Sign-off or telemetry.
    pub kind: ExecutionKind,
    /// The session-global iteration it concerns (signed, or reconciled against).
    pub iteration: i64,
    /// For a sign-off: the SHA-256 signed (64 hex digits).
    pub sha256: Option<String>,
    /// The record as JSON (the sign-off, or the reconciliation with the report).
    pub body: Value,
}

/// A stored record.
#[derive(Clone, Debug, PartialEq)]
pub struct ExecutionRecord {
    /// The session.
    pub session: SessionId,
    /// The session's revision after the transition that wrote it.
    pub revision: i64,
    /// What was written.
    pub record: ExecutionWrite,
    /// When.
    pub created_at: Timestamp,
}

/// The insert of an execution record of `session` at `revision`, with its arguments.
pub(crate) fn insert(
    session: SessionId,
    revision: i64,
    w: &ExecutionWrite,
    now: Timestamp,
) -> (&'static str, Vec<Arg>) {
    (
        "INSERT INTO session_execution (session_id, revision, kind, iteration, sha256, body, created_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7)",
        vec![
            session.to_string().into(),
            revision.into(),
            w.kind.as_str().to_string().into(),
            w.iteration.into(),
            w.sha256.clone().into(),
            w.body.to_string().into(),
            now.0.into(),
        ],
    )
}

impl Store {
    /// The execution records of `session` of `kind`, oldest first.
    #[tracing::instrument(skip_all, fields(%session))]
    pub async fn list_execution(
        &self,
        session: SessionId,
        kind: ExecutionKind,
    ) -> Result<Vec<ExecutionRecord>> {
        let rows: Vec<(i64, i64, Option<String>, String, i64)> = sqlx::query_as(
            "SELECT revision, iteration, sha256, body, created_at FROM session_execution
             WHERE session_id = $1 AND kind = $2 ORDER BY id",
        )
        .bind(session.to_string())
        .bind(kind.as_str())
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter()
            .map(|(revision, iteration, sha256, body, created_at)| {
                Ok(ExecutionRecord {
                    session,
                    revision,
                    record: ExecutionWrite {
                        kind,
                        iteration,
                        sha256,
                        body: parse_json("execution record", &body)?,
                    },
                    created_at: Timestamp(created_at),
                })
            })
            .collect()
    }
}
