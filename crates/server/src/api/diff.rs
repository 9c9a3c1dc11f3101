//! `GET /api/v1/sessions/{id}/iterations/{n}/diff?against=m`: what changed between two
//! iterations of a session, each change with its cause ([`hpom::diff`]).

use crate::error::{ApiError, Problem};
use crate::extract::{ApiPath, ApiQuery};
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use hpom::consistency::ConsistencyReport;
use hpom::expand::CoarsePlan;
use hpom::session::IterationRecord;
use hpom::solve::FinePlan;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use store::SessionId;
use utoipa::{IntoParams, ToSchema};

/// The query of a diff.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct DiffQuery {
    /// The earlier iteration to compare with (from 1; default `n - 1`).
    #[param(minimum = 1)]
    pub against: Option<i64>,
}

/// One change between two iterations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ChangeView {
    /// The behavior instance, `plan` or `report`.
    pub item: String,
    /// `behavior`, `start`, `duration`, `energy` (the fine plan), `coarse_behavior`,
    /// `coarse_duration`, `coarse_energy`, `pinned` (what the later iteration was planned
    /// with), `findings` (the report) or `fine_plan`.
    pub field: String,
    /// The earlier value (`null` when the item is new).
    pub from: Value,
    /// The later value (`null` when the item is gone).
    pub to: Value,
    /// Why, in operator terms.
    pub cause: String,
}

/// The changes from iteration `from` to iteration `to`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DiffView {
    /// The earlier iteration.
    pub from: u32,
    /// The later iteration.
    pub to: u32,
    /// What changed.
    pub changes: Vec<ChangeView>,
}

async fn record(state: &AppState, id: SessionId, n: i64) -> Result<IterationRecord, ApiError> {
    let it = state.store.get_iteration(id, n).await?;
    let parse = |what: &str, e: serde_json::Error| {
        ApiError::Internal(format!(
            "a stored {what} of iteration {n} does not read: {e}"
        ))
    };
    let coarse: CoarsePlan = match it.artifacts.coarse_plan {
        Some(t) => t.read().map_err(|e| parse("coarse plan", e))?,
        None => CoarsePlan {
            behaviors: Vec::new(),
            insertable: Vec::new(),
            bracket_faults: Vec::new(),
        },
    };
    let fine: Option<FinePlan> = it
        .artifacts
        .fine_plan
        .as_ref()
        .map(store::JsonText::read)
        .transpose()
        .map_err(|e| parse("fine plan", e))?;
    let report: Option<ConsistencyReport> = it
        .artifacts
        .report
        .as_ref()
        .map(store::JsonText::read)
        .transpose()
        .map_err(|e| parse("report", e))?;
    Ok(IterationRecord {
        iteration: u32::try_from(n).unwrap_or(0),
        coarse: coarse.into(),
        problem: None,
        fine: fine.map(Into::into),
        report: report.map(std::sync::Arc::new),
        infeasibility: None,
    })
}

/// What changed between iteration `against` (default `n - 1`) and iteration `n`: behaviors
/// added or removed, start, duration and energy shifts of the fine plan, what the later
/// iteration was planned with (fed-back values, pins), the report's verdict — each with its
/// cause.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/iterations/{n}/diff", operation_id = "get_iteration_diff", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"), ("n" = i64, Path, minimum = 1, description = "The later iteration, from 1"), DiffQuery),
    responses(
        (status = 200, description = "The changes", body = DiffView),
        (status = 400, description = "Bad id or query (codes invalid_id, invalid_query)", body = Problem),
        (status = 404, description = "No such session or iteration", body = Problem),
        (status = 422, description = "`against` is not an earlier iteration (code invalid_against)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath((id, n)): ApiPath<(SessionId, i64)>,
    ApiQuery(q): ApiQuery<DiffQuery>,
) -> Result<Json<DiffView>, ApiError> {
    // The iteration first: no such session or iteration is a 404 whatever `against` says.
    let later = record(&state, id, n).await?;
    let against = q.against.unwrap_or(n - 1);
    if against < 1 || against >= n {
        return Err(ApiError::invalid_field(
            "invalid_against",
            "/against",
            format!("must be an earlier iteration than {n} (1 to {})", n - 1),
        ));
    }
    let earlier = record(&state, id, against).await?;
    let stored = state.store.get_session_summary(id).await?;
    let (loaded, _) = state.sessions.jobs.by_id(&state.store, stored.job).await?;
    let hjob = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
    let d = hpom::diff::diff(&hjob, &earlier, &later);
    Ok(Json(DiffView {
        from: d.from,
        to: d.to,
        changes: d
            .changes
            .into_iter()
            .map(|c| ChangeView {
                item: c.item,
                field: c.field,
                from: c.from,
                to: c.to,
                cause: c.cause,
            })
            .collect(),
    }))
}
