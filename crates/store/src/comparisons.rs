//! Option comparisons of a session: the rows `POST /api/v1/sessions/{id}/compare` computed,
//! with the session's revision at the time.

use crate::{Result, SessionId, Store, StoreError, Timestamp, parse_json};
use serde_json::Value;

/// A stored comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The session.
    pub session: SessionId,
    /// The session's revision it was computed at.
    pub revision: i64,
    /// The rows, as JSON.
    pub rows: Value,
    /// When it was stored.
    pub created_at: Timestamp,
}

impl Store {
    /// Stores a comparison of `session` computed at `revision`. An unknown session is
    /// [`StoreError::NotFound`].
    #[tracing::instrument(skip_all, fields(%session))]
    pub async fn add_comparison(
        &self,
        session: SessionId,
        revision: i64,
        rows: &Value,
    ) -> Result<Comparison> {
        let known: Option<String> = sqlx::query_scalar("SELECT id FROM sessions WHERE id = $1")
            .bind(session.to_string())
            .fetch_optional(&self.pool)
            .await?;
        if known.is_none() {
            return Err(StoreError::NotFound {
                what: "session",
                id: session.to_string(),
            });
        }
        let now = Timestamp::now();
        sqlx::query(
            "INSERT INTO session_comparisons (session_id, revision, rows_json, created_at) \
             VALUES ($1, $2, $3, $4)",
        )
        .bind(session.to_string())
        .bind(revision)
        .bind(rows.to_string())
        .bind(now.0)
        .execute(&self.writer)
        .await?;
        Ok(Comparison {
            session,
            revision,
            rows: rows.clone(),
            created_at: now,
        })
    }

    /// The newest comparison of `session`, if any.
    #[tracing::instrument(skip_all, fields(%session))]
    pub async fn latest_comparison(&self, session: SessionId) -> Result<Option<Comparison>> {
        let row: Option<(i64, String, i64)> = sqlx::query_as(
            "SELECT revision, rows_json, created_at FROM session_comparisons \
             WHERE session_id = $1 ORDER BY id DESC LIMIT 1",
        )
        .bind(session.to_string())
        .fetch_optional(&self.pool)
        .await?;
        row.map(|(revision, rows, created_at)| {
            Ok(Comparison {
                session,
                revision,
                rows: parse_json("comparison rows", &rows)?,
                created_at: Timestamp(created_at),
            })
        })
        .transpose()
    }
}
