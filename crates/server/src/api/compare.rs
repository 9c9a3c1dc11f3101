//! `/api/v1/sessions/{id}/compare`: every option of every operation that has more than one,
//! each run through the whole loop as `hpom run` (and `hpom compare`) does, for the session's
//! current operations. The rows are stored with the session at the revision they were
//! computed at; `GET` gives the newest.

use crate::error::{ApiError, Problem};
use crate::extract::{ApiJson, ApiPath};
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use hpom::Stage;
use hpom::compare::Row;
use serde::{Deserialize, Serialize};
use store::SessionId;
use utoipa::ToSchema;

/// A comparison to run, based on the session's revision the operator saw.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareRequest {
    /// The session's revision.
    #[serde(deserialize_with = "crate::extract::integer")]
    #[schema(minimum = 0)]
    pub revision: i64,
}

/// One (operation, option) of a comparison.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct CompareRow {
    /// The operation's index in the operation plan, 1-based (`choose_option` takes it
    /// 0-based).
    pub operation: usize,
    /// The operation type.
    pub name: String,
    /// The option.
    pub option: String,
    /// Whether it is the operation's current choice.
    pub current: bool,
    /// Whether it is the operation's best accepted row by makespan.
    pub best: bool,
    /// `accepted`, `awaiting_revision` or `failed`.
    #[schema(value_type = String)]
    pub outcome: Stage,
    /// The last behavior's end minus the scenario's start, seconds.
    pub makespan_s: Option<f64>,
    /// The lowest charge of the plan, percent.
    pub min_energy: Option<f64>,
    /// The charge at the end, percent.
    pub final_energy: Option<f64>,
    /// Time the plan uses the link, seconds.
    pub link_s: Option<f64>,
    /// Iterations of stages 5–7 run.
    pub iterations: u32,
    /// Why it is not accepted, in operator terms.
    pub explanation: Option<String>,
}

impl From<Row> for CompareRow {
    fn from(r: Row) -> Self {
        CompareRow {
            operation: r.operation,
            name: r.name,
            option: r.option,
            current: r.current,
            best: r.best,
            outcome: r.outcome,
            makespan_s: r.makespan_s,
            min_energy: r.min_energy,
            final_energy: r.final_energy,
            link_s: r.link_s,
            iterations: r.iterations,
            explanation: r.explanation,
        }
    }
}

/// A comparison: its rows and the session's revision they were computed at.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct CompareResponse {
    /// One per (operation, option), in operation order.
    pub rows: Vec<CompareRow>,
    /// The session's revision (send it with `choose_option`).
    pub revision: i64,
}

/// Compares every option of the session's operations (stage 1, or awaiting revision): one
/// row per (operation, option), each the whole loop run as `hpom run` runs it. The rows are
/// stored with the session.
#[utoipa::path(post, path = "/api/v1/sessions/{id}/compare", operation_id = "compare_options", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    request_body = CompareRequest,
    responses(
        (status = 200, description = "The rows, stored with the session", body = CompareResponse),
        (status = 400, description = "Malformed JSON or not a UUID", body = Problem),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "A stale revision (code stale_revision, details.current), or a stage that is not operation_planning or awaiting_revision, or a stage running (code compare_not_allowed, details.stage)", body = Problem),
        (status = 422, description = "Wrong fields or types (invalid_body), or operations stage 1 refuses (invalid_operations)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn compare(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
    ApiJson(req): ApiJson<CompareRequest>,
) -> Result<Json<CompareResponse>, ApiError> {
    let rows = state.sessions.compare_options(id, req.revision).await?;
    Ok(Json(CompareResponse {
        rows,
        revision: req.revision,
    }))
}

/// The newest comparison stored with the session.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/compare", operation_id = "get_comparison", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    responses(
        (status = 200, description = "The newest comparison", body = CompareResponse),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "None compared yet (code no_comparison)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn latest(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
) -> Result<Json<CompareResponse>, ApiError> {
    state.store.get_session_summary(id).await?;
    let Some(c) = state.store.latest_comparison(id).await? else {
        // The session exists; what is missing is a comparison (409, as for a session's
        // commands before it is accepted).
        return Err(ApiError::Conflict {
            code: "no_comparison",
            message: format!("session {id} has no comparison yet"),
            details: serde_json::json!({}),
        });
    };
    let rows: Vec<CompareRow> = serde_json::from_value(c.rows)
        .map_err(|e| ApiError::Internal(format!("stored comparison rows do not read: {e}")))?;
    Ok(Json(CompareResponse {
        rows,
        revision: c.revision,
    }))
}
