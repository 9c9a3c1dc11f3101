//! The audit trail: every successful write of the API, appended in the order recorded,
//! with its actor (the API key holder's name). Read by actor, by session and after a
//! sequence number, oldest first.

use crate::{Result, SessionId, Store, StoreError, Timestamp};

/// A write to record.
#[derive(Clone, Debug, PartialEq)]
pub struct NewAudit {
    /// Who made it (the key holder's name).
    pub actor: String,
    /// Their role (`viewer`, `operator`, `admin`).
    pub role: String,
    /// The HTTP method.
    pub method: String,
    /// The route template (`/api/v1/sessions/{id}/actions`).
    pub route: String,
    /// The path as requested.
    pub path: String,
    /// The response's status.
    pub status: u16,
    /// What it was, in words (`stored library yutu2 version 1`, `action accept`).
    pub what: String,
    /// The resource it made or touched (an id or a path), if any.
    pub resource: Option<String>,
    /// The session it concerns, if any.
    pub session: Option<SessionId>,
    /// The session's revision it produced, if any.
    pub revision: Option<i64>,
}

/// A recorded write.
#[derive(Clone, Debug, PartialEq)]
pub struct AuditEntry {
    /// Its number: the order of recording.
    pub seq: i64,
    /// When it was recorded.
    pub at: Timestamp,
    /// The rest, as recorded.
    pub entry: NewAudit,
}

/// Which entries to list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AuditFilter {
    /// Only entries numbered after this.
    pub after: Option<i64>,
    /// Only this actor's.
    pub actor: Option<String>,
    /// Only this session's.
    pub session: Option<SessionId>,
    /// At most this many (1 to 1000).
    pub limit: u32,
}

#[derive(sqlx::FromRow)]
struct Row {
    seq: i64,
    at: i64,
    actor: String,
    role: String,
    method: String,
    route: String,
    path: String,
    status: i64,
    what: String,
    resource: Option<String>,
    session_id: Option<String>,
    revision: Option<i64>,
}

impl Row {
    fn into_entry(self) -> Result<AuditEntry> {
        let session = match &self.session_id {
            Some(s) => Some(crate::parse_id("session", s)?),
            None => None,
        };
        let status = u16::try_from(self.status)
            .map_err(|_| StoreError::Corrupt(format!("audit.status is {}", self.status)))?;
        Ok(AuditEntry {
            seq: self.seq,
            at: Timestamp(self.at),
            entry: NewAudit {
                actor: self.actor,
                role: self.role,
                method: self.method,
                route: self.route,
                path: self.path,
                status,
                what: self.what,
                resource: self.resource,
                session,
                revision: self.revision,
            },
        })
    }
}

impl Store {
    /// Appends a write to the audit trail; returns its number.
    #[tracing::instrument(skip_all, fields(actor = %new.actor, route = %new.route))]
    pub async fn append_audit(&self, new: &NewAudit) -> Result<i64> {
        let mut tx = self.write_tx().await?;
        let seq: i64 = sqlx::query_scalar(
            "INSERT INTO audit (at, actor, role, method, route, path, status, what, resource,
                 session_id, revision)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11)
             RETURNING seq",
        )
        .bind(Timestamp::now().0)
        .bind(&new.actor)
        .bind(&new.role)
        .bind(&new.method)
        .bind(&new.route)
        .bind(&new.path)
        .bind(i64::from(new.status))
        .bind(&new.what)
        .bind(&new.resource)
        .bind(new.session.map(|s| s.to_string()))
        .bind(new.revision)
        .fetch_one(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(seq)
    }

    /// The entries `filter` selects, oldest first.
    pub async fn list_audit(&self, filter: &AuditFilter) -> Result<Vec<AuditEntry>> {
        let rows: Vec<Row> = sqlx::query_as(
            "SELECT seq, at, actor, role, method, route, path, status, what, resource,
                    session_id, revision
             FROM audit
             WHERE seq > $1
               AND ($2 IS NULL OR actor = $2)
               AND ($3 IS NULL OR session_id = $3)
             ORDER BY seq
             LIMIT $4",
        )
        .bind(filter.after.unwrap_or(0))
        .bind(&filter.actor)
        .bind(filter.session.map(|s| s.to_string()))
        .bind(i64::from(filter.limit.clamp(1, 1000)))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(Row::into_entry).collect()
    }
}
