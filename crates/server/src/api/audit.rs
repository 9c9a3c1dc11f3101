//! `GET /api/v1/audit`: the audit trail ([`crate::audit`]), every successful write in the
//! order recorded, with its actor; admin role.

use crate::error::{ApiError, Problem};
use crate::extract::ApiQuery;
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use store::{AuditFilter, SessionId};
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

/// The query of the audit listing.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct AuditQuery {
    /// Only entries after this `seq` (the `next` of the previous page).
    #[param(minimum = 0)]
    pub after: Option<i64>,
    /// At most this many (1 to 1000, default 100).
    #[param(minimum = 1, maximum = 1000)]
    pub limit: Option<u32>,
    /// Only this actor's writes (an API key holder's name).
    pub actor: Option<String>,
    /// Only writes to this session.
    pub session: Option<Uuid>,
}

/// One write.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct AuditView {
    /// Its number: the order of recording.
    pub seq: i64,
    /// When it was recorded, ISO 8601 UTC with milliseconds.
    pub at: String,
    /// Who made it: the API key holder's name (`local` without keys).
    pub actor: String,
    /// Their role.
    pub role: String,
    /// What it was.
    pub what: String,
    /// The HTTP method.
    pub method: String,
    /// The route template.
    pub route: String,
    /// The path requested.
    pub path: String,
    /// The response's status.
    pub status: u16,
    /// The resource it made or touched.
    pub resource: Option<String>,
    /// The session concerned.
    pub session_id: Option<Uuid>,
    /// The session's revision it produced.
    pub revision: Option<i64>,
}

/// A page of the audit trail.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct AuditList {
    /// The entries, oldest first.
    pub items: Vec<AuditView>,
    /// The `after` of the next page (the last `seq`), null when this page is the end.
    pub next: Option<i64>,
}

/// The audit trail: every write the API answered with success, in order.
#[utoipa::path(get, path = "/api/v1/audit", operation_id = "list_audit", tag = "audit",
    params(AuditQuery),
    responses(
        (status = 200, description = "A page of the trail, oldest first", body = AuditList),
        (status = 400, description = "A bad query (invalid_query)", body = Problem),
        (status = 403, description = "The key's role is below admin", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<AuditQuery>,
) -> Result<Json<AuditList>, ApiError> {
    let limit = q.limit.unwrap_or(100);
    if !(1..=1000).contains(&limit) {
        return Err(ApiError::bad_request(
            "invalid_query",
            format!("limit must be from 1 to 1000, found {limit}"),
        ));
    }
    if q.after.is_some_and(|a| a < 0) {
        return Err(ApiError::bad_request(
            "invalid_query",
            "after must be 0 or more",
        ));
    }
    let filter = AuditFilter {
        after: q.after,
        actor: q.actor.clone(),
        session: q.session.map(SessionId),
        limit,
    };
    let rows = state.store.list_audit(&filter).await?;
    let full = rows.len() == limit as usize;
    let items: Vec<AuditView> = rows
        .into_iter()
        .map(|r| AuditView {
            seq: r.seq,
            at: super::time(r.at),
            actor: r.entry.actor,
            role: r.entry.role,
            what: r.entry.what,
            method: r.entry.method,
            route: r.entry.route,
            path: r.entry.path,
            status: r.entry.status,
            resource: r.entry.resource,
            session_id: r.entry.session.map(|s| s.0),
            revision: r.entry.revision,
        })
        .collect();
    let next = full.then(|| items.last().map(|i| i.seq)).flatten();
    Ok(Json(AuditList { items, next }))
}
