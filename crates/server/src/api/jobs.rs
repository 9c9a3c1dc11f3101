//! `/api/v1/jobs`: a scenario over one library version, with planner limits.
//!
//! `scenario` is an HPOM scenario document (format `hpom-scenario`: start, site, rover state,
//! forecasts, map, operations, settings), checked by the HPOM core against the library
//! version the job names; faults come back as a 422 with JSON pointers under `/scenario`.

use super::{PageInfo, PageQuery, time};
use crate::error::{ApiError, Problem};
use crate::extract::{ApiJson, ApiPath, ApiQuery};
use crate::limits::PlanLimits;
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use store::{Job, JobId, JobSummary};
use utoipa::ToSchema;
use uuid::Uuid;

/// Which library version a job uses.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LibraryRef {
    /// The library's name (as stored: 1 to 200 characters, not all blank).
    #[schema(min_length = 1, max_length = 200, pattern = r"\S")]
    pub name: String,
    /// The version (as stored: 1 to 100 characters, not all blank).
    #[schema(min_length = 1, max_length = 100, pattern = r"\S")]
    pub version: String,
}

/// A job to create.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewJobRequest {
    /// The library version the scenario is written against (it must be stored).
    pub library: LibraryRef,
    /// A name for people (at most 200 characters).
    #[serde(default)]
    #[schema(max_length = 200)]
    pub name: Option<String>,
    /// The scenario: an HPOM scenario document (format `hpom-scenario`).
    #[schema(schema_with = crate::openapi::scenario_ref)]
    pub scenario: Value,
    /// Planner limits for the job's solves.
    #[serde(default)]
    pub limits: PlanLimits,
}

/// The library version of a job.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct JobLibrary {
    /// The version's id.
    pub id: Uuid,
    /// The library's name.
    pub name: String,
    /// The version.
    pub version: String,
}

/// A stored job.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct JobView {
    /// Its id.
    pub id: Uuid,
    /// The library version.
    pub library: JobLibrary,
    /// A name for people.
    pub name: Option<String>,
    /// The scenario as sent.
    #[schema(value_type = Object)]
    pub scenario: Value,
    /// Planner limits.
    pub limits: PlanLimits,
    /// When it was created.
    pub created_at: String,
}

/// A job in a list.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct JobSummaryView {
    /// Its id.
    pub id: Uuid,
    /// The id of its library version.
    pub library_id: Uuid,
    /// A name for people.
    pub name: Option<String>,
    /// When it was created.
    pub created_at: String,
}

impl From<JobSummary> for JobSummaryView {
    fn from(j: JobSummary) -> Self {
        JobSummaryView {
            id: j.id.0,
            library_id: j.library.0,
            name: j.name,
            created_at: time(j.created_at),
        }
    }
}

/// A page of jobs, newest first.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct JobList {
    /// The jobs.
    pub items: Vec<JobSummaryView>,
    /// The cursor of the next page.
    #[serde(flatten)]
    pub page: PageInfo,
}

async fn view(state: &AppState, job: Job) -> Result<JobView, ApiError> {
    let lib = state.store.get_library(job.library).await?;
    let limits = serde_json::from_value(job.limits)
        .map_err(|e| ApiError::Internal(format!("stored job limits do not read back: {e}")))?;
    Ok(JobView {
        id: job.id.0,
        library: JobLibrary {
            id: lib.id.0,
            name: lib.name,
            version: lib.version,
        },
        name: job.name,
        scenario: job.scenario,
        limits,
        created_at: time(job.created_at),
    })
}

/// Creates a job.
#[utoipa::path(post, path = "/api/v1/jobs", operation_id = "create_job", tag = "jobs", request_body = NewJobRequest,
    responses(
        (status = 201, description = "Created", body = JobView,
            headers(("location" = String, description = "The job's URL"))),
        (status = 400, description = "Malformed JSON", body = Problem),
        (status = 413, description = "Body over the limit", body = Problem),
        (status = 415, description = "Not JSON", body = Problem),
        (status = 422, description = "Wrong fields or types (invalid_body), limits out of range (invalid_limits), no such library (unknown_library), a `map.terrain` raster that is no stored terrain (unknown_terrain), a scenario the HPOM core refuses or whose rasters do not fit it (invalid_scenario, every fault's JSON pointer in details.errors)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<NewJobRequest>,
) -> Result<(StatusCode, HeaderMap, Json<JobView>), ApiError> {
    if !req.scenario.is_object() {
        return Err(ApiError::invalid_field(
            "invalid_body",
            "/scenario",
            "must be a JSON object",
        ));
    }
    // NUL: PostgreSQL text cannot hold it, so neither backend takes it.
    if let Some(name) = &req.name
        && (name.chars().count() > 200 || name.contains('\0'))
    {
        return Err(ApiError::invalid_field(
            "invalid_body",
            "/name",
            "must be at most 200 characters, without NUL",
        ));
    }
    let job = crate::catalog::create_job(
        &state.store,
        &state.config,
        crate::catalog::JobInput {
            library: (req.library.name, req.library.version),
            name: req.name,
            scenario: req.scenario,
            limits: req.limits,
        },
    )
    .await?;
    let mut headers = HeaderMap::new();
    if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/jobs/{}", job.id)) {
        headers.insert(header::LOCATION, v);
    }
    Ok((StatusCode::CREATED, headers, Json(view(&state, job).await?)))
}

/// Lists jobs, newest first.
#[utoipa::path(get, path = "/api/v1/jobs", operation_id = "list_jobs", tag = "jobs", params(PageQuery),
    responses(
        (status = 200, description = "A page of jobs", body = JobList),
        (status = 400, description = "Bad query (code invalid_query)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<PageQuery>,
) -> Result<Json<JobList>, ApiError> {
    let found = state.store.list_jobs(q.request()?).await?;
    Ok(Json(JobList {
        items: found.items.into_iter().map(Into::into).collect(),
        page: PageInfo { next: found.next },
    }))
}

/// One job.
#[utoipa::path(get, path = "/api/v1/jobs/{id}", operation_id = "get_job", tag = "jobs",
    params(("id" = Uuid, Path, description = "The job's id")),
    responses(
        (status = 200, description = "The job", body = JobView),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such job", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<JobId>,
) -> Result<Json<JobView>, ApiError> {
    let job = state.store.get_job(id).await?;
    Ok(Json(view(&state, job).await?))
}
