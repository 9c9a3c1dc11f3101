//! `/api/v1/plan`: direct planning for clients with their own PDDL.
//!
//! `POST` checks the domain and problem on the spot (faults as `file:line:column`, 422) and
//! queues a planning run (202); the worker pool ([`crate::planning`]) solves it. `GET` shows
//! its status, progress and result; `DELETE` cancels it; `GET .../events` streams its events.

use super::events::{resume_point, sse};
use super::{PageInfo, PageQuery, time};
use crate::error::{ApiError, Problem};
use crate::extract::{ApiJson, ApiPath, ApiQuery};
use crate::limits::PlanLimits;
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use store::{CancelOutcome, EventStream, PlanningRun, RunId, RunStatus, RunSummary};
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

/// A planning request. The document's example is the project's rover-comm problem, so that
/// a client (and Schemathesis' examples phase) has one request that plans.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "domain": include_str!("../../../../tests/pddl/rover-comm/domain.pddl"),
    "problem": include_str!("../../../../tests/pddl/rover-comm/p01.pddl"),
    "limits": {"timeout_seconds": 10, "first_only": true},
}))]
pub struct PlanRequest {
    /// The domain, PDDL 2.1 text (faults are reported against `domain.pddl`).
    pub domain: String,
    /// The problem, PDDL text (faults are reported against `problem.pddl`).
    pub problem: String,
    /// Limits of the solve.
    #[serde(default)]
    pub limits: PlanLimits,
}

/// Where a planning run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Waiting for a solver.
    Queued,
    /// Being solved.
    Running,
    /// Finished with a plan (`result.plan`).
    Solved,
    /// Finished: proved to have no plan (`result.reason`).
    Unsolvable,
    /// Finished: a limit was reached before any plan (`result.stopped`).
    NoPlan,
    /// Finished: cancelled.
    Cancelled,
    /// Finished: the problem could not be solved at all (`error`).
    Error,
}

impl From<RunStatus> for RunState {
    fn from(s: RunStatus) -> Self {
        match s {
            RunStatus::Queued => RunState::Queued,
            RunStatus::Running => RunState::Running,
            RunStatus::Solved => RunState::Solved,
            RunStatus::Unsolvable => RunState::Unsolvable,
            RunStatus::NoPlan => RunState::NoPlan,
            RunStatus::Cancelled => RunState::Cancelled,
            RunStatus::Error => RunState::Error,
        }
    }
}

/// Links of a run.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct RunLinks {
    /// The run.
    #[serde(rename = "self")]
    pub self_: String,
    /// Its server-sent event stream.
    pub events: String,
}

/// A planning run.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct RunView {
    /// Its id.
    pub id: Uuid,
    /// Where it is.
    pub status: RunState,
    /// Whether cancellation was asked for.
    pub cancel_requested: bool,
    /// How many times a solver started it (2 or more: resumed after a restart).
    pub attempts: i64,
    /// Its limits.
    pub limits: PlanLimits,
    /// The last progress report: `elapsed_seconds`, `budget_used` (0 to 1), `expanded`,
    /// `generated`, `evaluated`, `stored`, `memory_bytes`, `best`, `plans_found`.
    #[schema(value_type = Object, nullable = true)]
    pub progress: Option<Value>,
    /// The result once finished: for `solved`, `plan` (IPC format), `value`, `steps`,
    /// `stopped` (why improving ended early, or null), `elapsed_seconds`, `statistics`; for
    /// `unsolvable`, `reason`; for `no_plan` and `cancelled`, `stopped`.
    #[schema(value_type = Object, nullable = true)]
    pub result: Option<Value>,
    /// For `error`: what went wrong, in the shape of every error.
    pub error: Option<Problem>,
    /// When it was queued.
    pub created_at: String,
    /// When a solver last started it.
    pub started_at: Option<String>,
    /// When it finished.
    pub finished_at: Option<String>,
    /// Links.
    pub links: RunLinks,
}

fn links(id: RunId) -> RunLinks {
    RunLinks {
        self_: format!("/api/v1/plan/{id}"),
        events: format!("/api/v1/plan/{id}/events"),
    }
}

fn view(run: PlanningRun) -> Result<RunView, ApiError> {
    let limits = serde_json::from_value(run.limits)
        .map_err(|e| ApiError::Internal(format!("stored run limits do not read back: {e}")))?;
    let error = run
        .error
        .map(serde_json::from_value)
        .transpose()
        .map_err(|e| ApiError::Internal(format!("stored run error does not read back: {e}")))?;
    Ok(RunView {
        id: run.id.0,
        status: run.status.into(),
        cancel_requested: run.cancel_requested,
        attempts: run.attempts,
        limits,
        progress: run.progress,
        result: run.result,
        error,
        created_at: time(run.created_at),
        started_at: run.started_at.map(time),
        finished_at: run.finished_at.map(time),
        links: links(run.id),
    })
}

/// A planning run in a list.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct RunSummaryView {
    /// Its id.
    pub id: Uuid,
    /// Where it is.
    pub status: RunState,
    /// When it was queued.
    pub created_at: String,
    /// When it finished.
    pub finished_at: Option<String>,
}

impl From<RunSummary> for RunSummaryView {
    fn from(r: RunSummary) -> Self {
        RunSummaryView {
            id: r.id.0,
            status: r.status.into(),
            created_at: time(r.created_at),
            finished_at: r.finished_at.map(time),
        }
    }
}

/// A page of planning runs, newest first.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct RunList {
    /// The runs.
    pub items: Vec<RunSummaryView>,
    /// The cursor of the next page.
    #[serde(flatten)]
    pub page: PageInfo,
}

/// Queues a planning run. The domain and problem are parsed and checked first: faults are a
/// 422 `invalid_pddl` whose `details.diagnostics` give file, line, column and message.
#[utoipa::path(post, path = "/api/v1/plan", operation_id = "create_planning_run", tag = "planning", request_body = PlanRequest,
    responses(
        (status = 202, description = "Queued", body = RunView,
            headers(("location" = String, description = "The run's URL"))),
        (status = 400, description = "Malformed JSON", body = Problem),
        (status = 413, description = "Body over the limit", body = Problem),
        (status = 415, description = "Not JSON", body = Problem),
        (status = 422, description = "Bad PDDL (invalid_pddl), wrong fields (invalid_body) or limits (invalid_limits)", body = Problem),
        (status = 503, description = "The queue is full (queue_full)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<PlanRequest>,
) -> Result<Response, ApiError> {
    let run = state
        .planner
        .submit(req.domain, req.problem, req.limits)
        .await?;
    let id = run.id;
    let mut headers = HeaderMap::new();
    if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/plan/{id}")) {
        headers.insert(header::LOCATION, v);
    }
    Ok((StatusCode::ACCEPTED, headers, Json(view(run)?)).into_response())
}

/// Lists planning runs, newest first.
#[utoipa::path(get, path = "/api/v1/plan", operation_id = "list_planning_runs", tag = "planning", params(PageQuery),
    responses(
        (status = 200, description = "A page of runs", body = RunList),
        (status = 400, description = "Bad query (code invalid_query)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<PageQuery>,
) -> Result<Json<RunList>, ApiError> {
    let found = state.store.list_runs(q.request()?).await?;
    Ok(Json(RunList {
        items: found.items.into_iter().map(Into::into).collect(),
        page: PageInfo { next: found.next },
    }))
}

/// One planning run: status, progress, result.
#[utoipa::path(get, path = "/api/v1/plan/{id}", operation_id = "get_planning_run", tag = "planning",
    params(("id" = Uuid, Path, description = "The run's id")),
    responses(
        (status = 200, description = "The run", body = RunView),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such run", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<RunId>,
) -> Result<Json<RunView>, ApiError> {
    Ok(Json(view(state.store.get_run(id).await?)?))
}

/// Cancels a planning run. A queued run is cancelled at once (200, status `cancelled`); a
/// running one stops within moments (202, `cancel_requested`; watch its status or events).
#[utoipa::path(delete, path = "/api/v1/plan/{id}", operation_id = "cancel_planning_run", tag = "planning",
    params(("id" = Uuid, Path, description = "The run's id")),
    responses(
        (status = 200, description = "Cancelled (it was queued)", body = RunView),
        (status = 202, description = "Cancellation requested (it is running)", body = RunView),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such run", body = Problem),
        (status = 409, description = "Already finished (code run_finished)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn cancel(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<RunId>,
) -> Result<Response, ApiError> {
    let outcome = state.store.request_cancel(id).await?;
    state.hub.notify(EventStream::Run(id));
    match outcome {
        CancelOutcome::Cancelled(run) => Ok((StatusCode::OK, Json(view(run)?)).into_response()),
        CancelOutcome::Requested(run) => {
            state.planner.cancel(id);
            Ok((StatusCode::ACCEPTED, Json(view(run)?)).into_response())
        }
        CancelOutcome::AlreadyFinished(run) => Err(ApiError::Conflict {
            code: "run_finished",
            message: format!("planning run {id} already finished ({})", run.status),
            details: serde_json::json!({"status": run.status.as_str()}),
        }),
    }
}

/// The query of an event stream.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct EventsQuery {
    /// Start after this event number (the `Last-Event-ID` header, if sent, wins).
    #[param(minimum = 0)]
    pub after: Option<i64>,
}

/// The run's events as server-sent events: `status` (`{"status": ...}` at every change),
/// `progress` (about once a second while solving), `plan_found` (each improved plan), and
/// `cancel_requested`. Each event's id is its number; reconnect with `Last-Event-ID` to
/// resume. The stream ends after the run's final status.
#[utoipa::path(get, path = "/api/v1/plan/{id}/events", operation_id = "planning_run_events", tag = "planning",
    params(
        ("id" = Uuid, Path, description = "The run's id"),
        ("last-event-id" = Option<u64>, Header, description = "Resume after this event", minimum = 0),
        EventsQuery,
    ),
    responses(
        (status = 200, description = "The events (each with id, event and data)", content_type = "text/event-stream", body = crate::api::events::ServerSentEvent),
        (status = 400, description = "Bad id or Last-Event-ID", body = Problem),
        (status = 404, description = "No such run", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn events(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<RunId>,
    ApiQuery(q): ApiQuery<EventsQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let after = resume_point(&headers, q.after)?;
    state.store.get_run(id).await?;
    Ok(sse(state, EventStream::Run(id), after).into_response())
}
