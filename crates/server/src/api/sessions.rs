//! `/api/v1/sessions`: HITL sessions of a job, their operator actions, iterations, artifacts,
//! the accepted command sequence and the event stream. See [`crate::sessions`].

use super::events::{resume_point, sse};
use super::time;
use crate::audit::Audited;
use crate::auth::Caller;
use crate::error::{ApiError, Problem};
use crate::extract::{ApiJson, ApiPath, ApiQuery};
use crate::sessions::AcceptedCommands;
use crate::state::AppState;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::{Extension, Json};
use hpom::expand::BehaviorEdit;
use hpom::{Event, Stage};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use store::{EventStream, JobId, SessionId, SessionStatus};
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

/// What a session waits for.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct WaitingFor {
    /// `operator` (an action) or `worker` (a stage function is running or queued).
    pub kind: String,
    /// The actions that apply now (`type` values of [`Action`]).
    pub actions: Vec<String>,
}

/// A session.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct SessionView {
    /// Its id.
    pub id: Uuid,
    /// The job it runs.
    pub job_id: Uuid,
    /// The stage: the seven of SPEC §4 (`operation_planning` … `consistency_analysis`),
    /// `awaiting_revision`, `accepted`, `cancelled` or `failed`.
    pub stage: String,
    /// `waiting_operator`, `running` or `finished`.
    pub status: String,
    /// Committed transitions so far; every action carries the revision it was based on.
    pub revision: i64,
    /// The iteration of stages 5–7 in progress or last finished (0 before the first).
    pub iteration: i64,
    /// What the session waits for (null when finished).
    pub waiting_for: Option<WaitingFor>,
    /// The last error (a failed stage), or null.
    #[schema(value_type = Object, nullable = true)]
    pub last_error: Option<Value>,
    /// The HPOM machine state as the operator needs it: stage, operations (stage 1),
    /// behaviors (stage 2), the last report, infeasibility or failure, `has_fine_plan`. The
    /// plans and the history are the iterations' artifacts; `?view=full` gives the whole
    /// machine state instead.
    #[schema(value_type = Object)]
    pub state: store::JsonText,
    /// When it was created.
    pub created_at: String,
    /// When its last transition was committed.
    pub updated_at: String,
}

/// What the session waits for; `has_fine_plan` is asked only where it matters (it reads
/// the summary's text again).
fn waiting_for(
    stage: Stage,
    status: SessionStatus,
    has_fine_plan: impl FnOnce() -> bool,
) -> Option<WaitingFor> {
    let actions: &[&str] = match (stage, status) {
        (_, SessionStatus::Running) => &["cancel"],
        (Stage::OperationPlanning, SessionStatus::WaitingOperator) => &[
            "choose_option",
            "set_parameter",
            "set_operations",
            "proceed",
            "cancel",
        ],
        (Stage::CoarseBehaviors, SessionStatus::WaitingOperator) => &[
            "reorder",
            "set_behavior_parameter",
            "set_branch",
            "proceed",
            "cancel",
        ],
        // Accepting needs a fine plan (a problem found infeasible has none).
        (Stage::AwaitingRevision, SessionStatus::WaitingOperator) if has_fine_plan() => {
            &["revise", "accept", "cancel"]
        }
        (Stage::AwaitingRevision, SessionStatus::WaitingOperator) => &["revise", "cancel"],
        _ => return None,
    };
    Some(WaitingFor {
        kind: if status == SessionStatus::Running {
            "worker"
        } else {
            "operator"
        }
        .into(),
        actions: actions.iter().map(|s| s.to_string()).collect(),
    })
}

fn view(s: store::SessionSummary, full: Option<Value>) -> SessionView {
    /// The one field of the summary that reading a session looks at.
    #[derive(Deserialize)]
    struct Flags {
        #[serde(default)]
        has_fine_plan: bool,
    }
    SessionView {
        id: s.id.0,
        job_id: s.job.0,
        waiting_for: waiting_for(s.stage, s.status, || {
            s.summary.read::<Flags>().is_ok_and(|f| f.has_fine_plan)
        }),
        stage: s.stage.name().to_string(),
        status: s.status.as_str().to_string(),
        revision: s.revision,
        iteration: s.iteration,
        last_error: s.last_error,
        // The stored summary goes out as it was stored.
        state: full.map_or(s.summary, |v| store::JsonText::from_value(&v)),
        created_at: time(s.created_at),
        updated_at: time(s.updated_at),
    }
}

/// A session to create with `POST /api/v1/sessions`.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewSessionRequest {
    /// The job.
    pub job_id: Uuid,
}

/// An operator action, mapped to the HPOM machine's event.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Action {
    /// Take the stage's state and go on (stage 1 or 2); also `advance`.
    #[serde(alias = "advance")]
    Proceed,
    /// Stage 1: choose the option of the operation at index `operation`.
    ChooseOption {
        /// 0-based index in the operation plan.
        #[serde(deserialize_with = "crate::extract::integer")]
        operation: usize,
        /// The option's name.
        option: String,
    },
    /// Stage 1: set a parameter of an operation.
    SetParameter {
        /// 0-based index in the operation plan.
        #[serde(deserialize_with = "crate::extract::integer")]
        operation: usize,
        /// The parameter.
        name: String,
        /// Its value.
        #[schema(schema_with = crate::openapi::value_ref)]
        value: Value,
    },
    /// Stage 1: replace the list of operations (add, remove, reorder), each
    /// `{operation, option?, params?}` as in a scenario.
    SetOperations {
        /// The new list, in logical order.
        #[schema(schema_with = crate::openapi::planned_operations_ref)]
        operations: Vec<hpom::scenario::PlannedOperation>,
    },
    /// Stage 2: a new order of the behaviors (every id once).
    Reorder {
        /// Behavior instance ids.
        order: Vec<String>,
    },
    /// Stage 2: set a parameter of one behavior instance.
    SetBehaviorParameter {
        /// The behavior instance's id (`b01`, ...).
        behavior: String,
        /// The parameter.
        name: String,
        /// Its value.
        #[schema(schema_with = crate::openapi::value_ref)]
        value: Value,
    },
    /// Stage 2: set a branch point of one behavior's instruction sequence (a repeat count,
    /// an optional part on or off, a choice's variant).
    SetBranch {
        /// The behavior instance's id.
        behavior: String,
        /// The branch point.
        name: String,
        /// Its setting.
        #[schema(schema_with = crate::openapi::value_ref)]
        value: Value,
    },
    /// From awaiting_revision: back to `operation_planning` or `coarse_behaviors`.
    Revise {
        /// The stage to go back to.
        to: RevisionTarget,
    },
    /// From awaiting_revision: take the fine plan as it is.
    Accept,
    /// Stop the session.
    Cancel,
}

/// The stages a revision goes back to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RevisionTarget {
    /// Stage 1: the operations and their options.
    OperationPlanning,
    /// Stage 2: the behaviors.
    CoarseBehaviors,
}

impl From<RevisionTarget> for Stage {
    fn from(t: RevisionTarget) -> Stage {
        match t {
            RevisionTarget::OperationPlanning => Stage::OperationPlanning,
            RevisionTarget::CoarseBehaviors => Stage::CoarseBehaviors,
        }
    }
}

/// An operator action with the revision it was based on.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ActionRequest {
    /// The session's revision the operator saw.
    #[serde(deserialize_with = "crate::extract::integer")]
    #[schema(minimum = 0)]
    pub revision: i64,
    /// What to do.
    pub event: Action,
}

fn hpom_value(value: Value) -> Result<hpom::value::Value, ApiError> {
    serde_json::from_value(value)
        .map_err(|e| ApiError::invalid_field("invalid_body", "/event/value", e.to_string()))
}

fn to_event(a: Action) -> Result<Event, ApiError> {
    Ok(match a {
        Action::Proceed => Event::Proceed,
        Action::ChooseOption { operation, option } => Event::ChooseOption { operation, option },
        Action::SetParameter {
            operation,
            name,
            value,
        } => Event::SetOperationParam {
            operation,
            name,
            value: hpom_value(value)?,
        },
        Action::SetOperations { operations } => Event::SetOperations { operations },
        Action::Reorder { order } => Event::Reorder { order },
        Action::SetBehaviorParameter {
            behavior,
            name,
            value,
        } => Event::AdjustBehavior {
            behavior,
            edit: BehaviorEdit::Param {
                name,
                value: hpom_value(value)?,
            },
        },
        Action::SetBranch {
            behavior,
            name,
            value,
        } => Event::AdjustBehavior {
            behavior,
            edit: BehaviorEdit::Branch {
                name,
                value: hpom_value(value)?,
            },
        },
        Action::Revise { to } => Event::Revise { to: to.into() },
        Action::Accept => Event::Accept,
        Action::Cancel => Event::Cancel,
    })
}

async fn create_for(state: &AppState, job_id: JobId) -> Result<Response, ApiError> {
    let s = state.sessions.create(job_id).await?;
    let mut headers = HeaderMap::new();
    if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/sessions/{}", s.id)) {
        headers.insert(header::LOCATION, v);
    }
    let audited = Audited::session(format!("created session of job {job_id}"), s.id, s.revision);
    Ok((
        StatusCode::CREATED,
        headers,
        Extension(audited),
        Json(view(s, None)),
    )
        .into_response())
}

/// Starts a session for a job, at stage 1 (operation planning, waiting for the operator).
#[utoipa::path(post, path = "/api/v1/jobs/{id}/sessions", operation_id = "create_job_session", tag = "sessions",
    params(("id" = Uuid, Path, description = "The job's id")),
    responses(
        (status = 201, description = "Created", body = SessionView,
            headers(("location" = String, description = "The session's URL"))),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such job", body = Problem),
        (status = 422, description = "Stage 1 refuses the scenario (code invalid_scenario)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn create_for_job(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<JobId>,
) -> Result<Response, ApiError> {
    create_for(&state, id).await
}

/// A page of a job's sessions, newest first (each as `GET /api/v1/sessions/{id}` gives it).
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct SessionList {
    /// The sessions.
    pub items: Vec<SessionView>,
    /// The cursor of the next page.
    #[serde(flatten)]
    pub page: super::PageInfo,
}

/// Lists the sessions of a job, newest first.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/sessions", operation_id = "list_job_sessions", tag = "sessions",
    params(("id" = Uuid, Path, description = "The job's id"), super::PageQuery),
    responses(
        (status = 200, description = "A page of the job's sessions", body = SessionList),
        (status = 400, description = "Not a UUID (code invalid_id), or a bad query (invalid_query)", body = Problem),
        (status = 404, description = "No such job", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn list_for_job(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<JobId>,
    ApiQuery(q): ApiQuery<super::PageQuery>,
) -> Result<Json<SessionList>, ApiError> {
    let found = state.store.list_sessions(id, q.request()?).await?;
    Ok(Json(SessionList {
        items: found.items.into_iter().map(|s| view(s, None)).collect(),
        page: super::PageInfo { next: found.next },
    }))
}

/// A session's status, as a filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StatusFilter {
    /// Waiting for an operator's action.
    WaitingOperator,
    /// A stage is running.
    Running,
    /// Accepted, cancelled or failed.
    Finished,
}

/// Whom a session waits for, as a filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum WaitingForFilter {
    /// An operator (an action).
    Operator,
    /// A worker (a stage running or queued).
    Worker,
}

/// A session's stage, as a filter: one of [`Stage::ALL`] by its [`Stage::name`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(transparent)]
pub struct StageFilter(Stage);

impl StageFilter {
    fn stage(self) -> Stage {
        self.0
    }
}

// By hand, so that the document's list of stages is the model's own (`Stage::ALL`) and
// cannot drift from it.
impl utoipa::PartialSchema for StageFilter {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        utoipa::openapi::schema::ObjectBuilder::new()
            .schema_type(utoipa::openapi::schema::Type::String)
            .description(Some("A session's stage, as a filter."))
            .enum_values(Some(Stage::ALL.map(Stage::name)))
            .into()
    }
}

impl utoipa::ToSchema for StageFilter {}

/// The query of `GET /api/v1/sessions`.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct SessionsQuery {
    /// Only sessions with this status.
    #[param(inline)]
    pub status: Option<StatusFilter>,
    /// Only sessions at this stage.
    #[param(inline)]
    pub stage: Option<StageFilter>,
    /// Only sessions waiting for an operator (an action) or a worker (a stage running).
    #[param(inline)]
    pub waiting_for: Option<WaitingForFilter>,
    /// Only this job's sessions.
    pub job: Option<Uuid>,
    /// The `next` cursor of the previous page: only sessions older than it.
    pub after: Option<Uuid>,
    /// At most this many (1 to 200, default 50).
    #[param(minimum = 1, maximum = 200)]
    pub limit: Option<u32>,
}

impl SessionsQuery {
    /// The store's filter; `None` when `status` and `waiting_for` contradict each other
    /// (nothing can match).
    fn filter(&self) -> Option<store::SessionFilter> {
        let status = self.status.map(|s| match s {
            StatusFilter::WaitingOperator => SessionStatus::WaitingOperator,
            StatusFilter::Running => SessionStatus::Running,
            StatusFilter::Finished => SessionStatus::Finished,
        });
        let waiting = self.waiting_for.map(|w| match w {
            WaitingForFilter::Operator => SessionStatus::WaitingOperator,
            WaitingForFilter::Worker => SessionStatus::Running,
        });
        if let (Some(s), Some(w)) = (status, waiting)
            && s != w
        {
            return None;
        }
        Some(store::SessionFilter {
            job: self.job.map(JobId),
            status: status.or(waiting),
            stage: self.stage.map(StageFilter::stage),
        })
    }
}

/// Lists sessions across jobs, newest first, by status, stage, what they wait for, or job:
/// where an operator finds their work.
#[utoipa::path(get, path = "/api/v1/sessions", operation_id = "list_sessions", tag = "sessions",
    params(SessionsQuery),
    responses(
        (status = 200, description = "A page of sessions", body = SessionList),
        (status = 400, description = "An unknown status, stage or waiting_for, or a bad limit (invalid_query)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<SessionsQuery>,
) -> Result<Json<SessionList>, ApiError> {
    let page = super::PageQuery {
        limit: q.limit,
        before: q.after,
    }
    .request()?;
    let Some(filter) = q.filter() else {
        return Ok(Json(SessionList {
            items: Vec::new(),
            page: super::PageInfo { next: None },
        }));
    };
    let found = state.store.find_sessions(&filter, page).await?;
    Ok(Json(SessionList {
        items: found.items.into_iter().map(|s| view(s, None)).collect(),
        page: super::PageInfo { next: found.next },
    }))
}

/// Starts a session for the job named in the body.
#[utoipa::path(post, path = "/api/v1/sessions", operation_id = "create_session", tag = "sessions",
    request_body = NewSessionRequest,
    responses(
        (status = 201, description = "Created", body = SessionView,
            headers(("location" = String, description = "The session's URL"))),
        (status = 400, description = "Malformed JSON", body = Problem),
        (status = 404, description = "No such job", body = Problem),
        (status = 422, description = "Wrong fields (invalid_body) or a scenario stage 1 refuses (invalid_scenario)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<NewSessionRequest>,
) -> Result<Response, ApiError> {
    create_for(&state, JobId(req.job_id)).await
}

/// The query of `GET /api/v1/sessions/{id}`.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct SessionQuery {
    /// `summary` (default: the operator's view of the state) or `full` (the whole machine
    /// state, with the plans and the iteration history).
    #[param(inline)]
    pub view: Option<SessionViewKind>,
}

/// How much of the machine state `GET /api/v1/sessions/{id}` gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SessionViewKind {
    /// The operator's view of the state (without the plans and the history).
    #[default]
    Summary,
    /// The whole machine state.
    Full,
}

/// One session: stage, status, revision, iteration, what it waits for, last error.
#[utoipa::path(get, path = "/api/v1/sessions/{id}", operation_id = "get_session", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"), SessionQuery),
    responses(
        (status = 200, description = "The session", body = SessionView),
        (status = 400, description = "Not a UUID (code invalid_id), or an unknown view (invalid_query)", body = Problem),
        (status = 404, description = "No such session", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
    ApiQuery(q): ApiQuery<SessionQuery>,
) -> Result<Json<SessionView>, ApiError> {
    match q.view.unwrap_or_default() {
        SessionViewKind::Summary => {
            Ok(Json(view(state.store.get_session_summary(id).await?, None)))
        }
        SessionViewKind::Full => {
            let (s, full) = state.sessions.full_state(id).await?;
            Ok(Json(view(s, Some(full))))
        }
    }
}

/// An operator action. The transition and its outputs are committed in one transaction,
/// only if the session is still at `revision`.
#[utoipa::path(post, path = "/api/v1/sessions/{id}/actions", operation_id = "session_action", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    request_body = ActionRequest,
    responses(
        (status = 200, description = "Applied; the session after it", body = SessionView),
        (status = 400, description = "Malformed JSON or not a UUID", body = Problem),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "A stale revision (code stale_revision, details.current), or an action the stage does not allow (code not_allowed_in_<stage>, details.stage and reason)", body = Problem),
        (status = 422, description = "Wrong fields or types (invalid_body)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn act(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<SessionId>,
    ApiJson(req): ApiJson<ActionRequest>,
) -> Result<(Extension<Audited>, Json<SessionView>), ApiError> {
    let event = to_event(req.event)?;
    let what = format!("action {}", hpom::session::event_name(&event));
    let s = state
        .sessions
        .act(id, req.revision, event, &caller.name)
        .await?;
    let audited = Audited::session(what, id, s.revision);
    Ok((Extension(audited), Json(view(s, None))))
}

/// An iteration in a list.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct IterationSummary {
    /// Its number, from 1 (global to the session).
    pub number: i64,
    /// The artifacts stored so far (names as in the artifact URL).
    pub artifacts: Vec<String>,
    /// When it was created.
    pub created_at: String,
    /// When an artifact was last written.
    pub updated_at: String,
}

/// The iterations of a session.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct IterationList {
    /// In order.
    pub items: Vec<IterationSummary>,
}

/// One iteration with every artifact stored so far.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct IterationView {
    /// Its number, from 1.
    pub number: i64,
    /// The coarse plan (stage 4, or fed back).
    #[schema(value_type = Object, nullable = true)]
    pub coarse_plan: Option<Value>,
    /// Standard PDDL 2.1 domain.
    pub domain_standard: Option<String>,
    /// Standard PDDL 2.1 problem.
    pub problem_standard: Option<String>,
    /// Extended domain (`:processes`, procedures by name).
    pub domain_extended: Option<String>,
    /// Extended problem.
    pub problem_extended: Option<String>,
    /// The planner's output: plan, makespan, validated.
    #[schema(value_type = Object, nullable = true)]
    pub planner_output: Option<Value>,
    /// The fine plan.
    #[schema(value_type = Object, nullable = true)]
    pub fine_plan: Option<Value>,
    /// The consistency report.
    #[schema(value_type = Object, nullable = true)]
    pub report: Option<Value>,
    /// When it was created.
    pub created_at: String,
    /// When an artifact was last written.
    pub updated_at: String,
}

fn artifact_names(a: &store::IterationWrite) -> Vec<String> {
    let mut v = Vec::new();
    let mut add = |present: bool, name: &str| {
        if present {
            v.push(name.to_string());
        }
    };
    add(a.coarse_plan.is_some(), "coarse_plan");
    add(a.domain_standard.is_some(), "domain.pddl");
    add(a.problem_standard.is_some(), "problem.pddl");
    add(a.domain_extended.is_some(), "domain.extended.pddl");
    add(a.problem_extended.is_some(), "problem.extended.pddl");
    add(a.planner_output.is_some(), "planner_output");
    add(a.fine_plan.is_some(), "fine_plan");
    add(a.report.is_some(), "report");
    v
}

/// The iterations of a session.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/iterations", operation_id = "list_iterations", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    responses(
        (status = 200, description = "The iterations, in order", body = IterationList),
        (status = 404, description = "No such session", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn iterations(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
) -> Result<Json<IterationList>, ApiError> {
    state.store.get_session_summary(id).await?;
    let list = state.store.list_iterations(id).await?;
    Ok(Json(IterationList {
        items: list
            .into_iter()
            .map(|i| IterationSummary {
                number: i.number,
                artifacts: artifact_names(&i.artifacts),
                created_at: time(i.created_at),
                updated_at: time(i.updated_at),
            })
            .collect(),
    }))
}

/// One iteration and its artifacts.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/iterations/{n}", operation_id = "get_iteration", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"), ("n" = i64, Path, minimum = 1, description = "The iteration, from 1")),
    responses(
        (status = 200, description = "The iteration", body = IterationView),
        (status = 404, description = "No such session or iteration", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn iteration(
    State(state): State<AppState>,
    ApiPath((id, n)): ApiPath<(SessionId, i64)>,
) -> Result<Json<IterationView>, ApiError> {
    let i = state.store.get_iteration(id, n).await?;
    let a = i.artifacts;
    Ok(Json(IterationView {
        number: i.number,
        coarse_plan: a.coarse_plan.as_ref().map(store::JsonText::to_value),
        domain_standard: a.domain_standard,
        problem_standard: a.problem_standard,
        domain_extended: a.domain_extended,
        problem_extended: a.problem_extended,
        planner_output: a.planner_output.as_ref().map(store::JsonText::to_value),
        fine_plan: a.fine_plan.as_ref().map(store::JsonText::to_value),
        report: a.report.as_ref().map(store::JsonText::to_value),
        created_at: time(i.created_at),
        updated_at: time(i.updated_at),
    }))
}

/// The query of a PDDL artifact.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ArtifactQuery {
    /// For `domain.pddl` and `problem.pddl`: `standard` (default) or `extended`.
    #[param(inline)]
    pub form: Option<PddlForm>,
}

/// The form of a PDDL artifact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PddlForm {
    /// Standard PDDL 2.1 (for any planner or VAL).
    #[default]
    Standard,
    /// With `:processes`, procedures by name.
    Extended,
}

/// The artifacts of an iteration, by the name in their URL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub enum ArtifactName {
    /// The coarse plan (JSON).
    #[serde(rename = "coarse_plan")]
    CoarsePlan,
    /// The planner's output (JSON).
    #[serde(rename = "planner_output")]
    PlannerOutput,
    /// The fine plan (JSON).
    #[serde(rename = "fine_plan")]
    FinePlan,
    /// The consistency report (JSON).
    #[serde(rename = "report")]
    Report,
    /// The domain (text; `?form=extended` for the extended form).
    #[serde(rename = "domain.pddl")]
    Domain,
    /// The problem (text; `?form=extended` for the extended form).
    #[serde(rename = "problem.pddl")]
    Problem,
    /// The extended domain (text).
    #[serde(rename = "domain.extended.pddl")]
    DomainExtended,
    /// The extended problem (text).
    #[serde(rename = "problem.extended.pddl")]
    ProblemExtended,
}

/// One artifact of an iteration: `coarse_plan`, `planner_output`, `fine_plan`, `report`
/// (JSON), `domain.pddl`, `problem.pddl` (text; `?form=extended` for the extended form, also
/// `domain.extended.pddl`, `problem.extended.pddl`).
#[utoipa::path(get, path = "/api/v1/sessions/{id}/iterations/{n}/{artifact}", operation_id = "get_artifact", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"), ("n" = i64, Path, minimum = 1, description = "The iteration, from 1"),
        ("artifact" = inline(ArtifactName), Path, description = "The artifact's name"), ArtifactQuery),
    responses(
        (status = 200, description = "The artifact (JSON, or text/plain for PDDL)",
            content((Object = "application/json"), (String = "text/plain"))),
        (status = 400, description = "Bad form (code invalid_query)", body = Problem),
        (status = 404, description = "No such session, iteration, artifact, or not made yet", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn artifact(
    State(state): State<AppState>,
    ApiPath((id, n, name)): ApiPath<(SessionId, i64, String)>,
    ApiQuery(q): ApiQuery<ArtifactQuery>,
) -> Result<Response, ApiError> {
    let extended = q.form.unwrap_or_default() == PddlForm::Extended;
    // Parsed here rather than by the path extractor so that another name is a 404 (no such
    // artifact), as before the names were a closed set in the document.
    let artifact: Option<ArtifactName> = serde_json::from_value(Value::String(name.clone())).ok();
    let a = state.store.get_iteration(id, n).await?.artifacts;
    let missing = || ApiError::NotFound(format!("iteration {n} has no {name} (yet)"));
    let text = |t: Option<String>| -> Result<Response, ApiError> {
        let t = t.ok_or_else(missing)?;
        Ok(([(header::CONTENT_TYPE, "text/plain; charset=utf-8")], t).into_response())
    };
    let json = |v: Option<store::JsonText>| -> Result<Response, ApiError> {
        Ok(Json(v.ok_or_else(missing)?).into_response())
    };
    match artifact {
        Some(ArtifactName::CoarsePlan) => json(a.coarse_plan),
        Some(ArtifactName::PlannerOutput) => json(a.planner_output),
        Some(ArtifactName::FinePlan) => json(a.fine_plan),
        Some(ArtifactName::Report) => json(a.report),
        Some(ArtifactName::Domain) if extended => text(a.domain_extended),
        Some(ArtifactName::Domain) => text(a.domain_standard),
        Some(ArtifactName::Problem) if extended => text(a.problem_extended),
        Some(ArtifactName::Problem) => text(a.problem_standard),
        Some(ArtifactName::DomainExtended) => text(a.domain_extended),
        Some(ArtifactName::ProblemExtended) => text(a.problem_extended),
        None => Err(ApiError::NotFound(format!("no artifact {name:?}"))),
    }
}

/// One time-tagged command of the accepted sequence.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct Command {
    /// 1-based position.
    pub seq: usize,
    /// Start, ISO 8601 UTC.
    pub start: String,
    /// End.
    pub end: String,
    /// The behavior instance it belongs to.
    pub behavior_id: String,
    /// That behavior's kind (`enter_ttc`, `perceive`, ...).
    pub behavior: String,
    /// The instruction.
    pub name: String,
    /// Its parameters: with a command dictionary, its arguments as encoded (floats rounded
    /// to their decimal places, enums by name); without one, every parameter raw.
    #[schema(value_type = Object)]
    pub params: Value,
    /// The command's stem in the dictionary (null without a dictionary).
    pub stem: Option<String>,
    /// Its arguments in the dictionary's order, typed and encoded (empty without one).
    pub args: Vec<CommandArg>,
    /// Encoded size, bytes (null without a dictionary).
    #[schema(minimum = 0)]
    pub bytes: Option<u64>,
    /// The uplink package (1-based) that carries it (null when not packaged).
    #[schema(minimum = 1)]
    pub package: Option<usize>,
    /// The communication window (0-based) that package is sent in.
    #[schema(minimum = 0)]
    pub window: Option<usize>,
}

/// The type of a command argument on board.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ArgKind {
    /// A real number with a fixed number of decimal places.
    Float,
    /// A whole number.
    Integer,
    /// One of a list of names (sent by name).
    Enum,
    /// `true` or `false`.
    Boolean,
    /// Text.
    String,
}

impl From<hpom::model::ArgType> for ArgKind {
    fn from(t: hpom::model::ArgType) -> ArgKind {
        use hpom::model::ArgType as T;
        match t {
            T::Float => ArgKind::Float,
            T::Integer => ArgKind::Integer,
            T::Enum => ArgKind::Enum,
            T::Boolean => ArgKind::Boolean,
            T::String => ArgKind::String,
        }
    }
}

/// One argument of a command, encoded by the dictionary.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct CommandArg {
    /// The argument (the instruction parameter it carries).
    pub name: String,
    /// Its type on board.
    #[serde(rename = "type")]
    pub ty: ArgKind,
    /// The value as encoded (a float rounded to its decimal places, an enum's name).
    #[schema(schema_with = crate::openapi::value_ref)]
    pub value: Value,
    /// The value as `commands.csv` writes it (JSON text, floats with exactly their decimal
    /// places).
    pub text: String,
    /// Unit, for people (null when unitless).
    pub unit: Option<String>,
}

impl From<hpom::commanding::CommandArg> for CommandArg {
    fn from(a: hpom::commanding::CommandArg) -> CommandArg {
        CommandArg {
            name: a.name,
            ty: a.ty.into(),
            value: serde_json::to_value(&a.value).unwrap_or(Value::Null),
            text: a.text,
            unit: a.unit,
        }
    }
}

impl From<hpom::run::CommandRow> for Command {
    fn from(c: hpom::run::CommandRow) -> Command {
        Command {
            seq: c.seq,
            start: c.start,
            end: c.end,
            behavior_id: c.behavior_id,
            behavior: c.behavior,
            name: c.name,
            params: serde_json::to_value(&c.params).unwrap_or(Value::Null),
            stem: c.stem,
            args: c.args.into_iter().map(CommandArg::from).collect(),
            bytes: c.bytes,
            package: c.package,
            window: c.window,
        }
    }
}

/// The accepted command sequence (what is still to uplink: behaviors the rover has done
/// are left out), with its hash and sign-off.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct CommandSequence {
    /// The session.
    pub session: Uuid,
    /// The (session-global) iteration whose fine plan it is.
    pub iteration: i64,
    /// SHA-256 (lower-case hex) of the exact bytes `commands.csv` serves for it (also the
    /// `X-Plan-Sha256` header of both).
    pub sha256: String,
    /// Whether exactly this sequence is signed off (this iteration, this hash, by as many
    /// different names as the quorum asks); a later plan is unsigned until signed again.
    pub signed: bool,
    /// Who completed the quorum, when signed.
    pub signed_by: Option<String>,
    /// When the quorum was completed (ISO 8601 UTC with milliseconds), when signed.
    pub signed_at: Option<String>,
    /// Every signature of exactly this sequence so far, in order.
    pub signers: Vec<crate::api::execution::SignerView>,
    /// Different signers it needs (`hpom serve --signoff-quorum`).
    pub quorum: u32,
    /// Signatures still needed (0 once signed).
    pub still_needed: u32,
    /// SHA-256 of the uplink manifest (`GET .../uplink`); null without uplink packages.
    pub uplink_sha256: Option<String>,
    /// In time order.
    pub commands: Vec<Command>,
}

/// The header that carries the SHA-256 of the command sequence's CSV bytes.
pub const PLAN_SHA256: &str = "x-plan-sha256";

/// The accepted command sequence of a session, its CSV bytes and their SHA-256, from its
/// machine state (`revision`, `stage` as stored).
pub struct Served {
    /// As JSON.
    pub sequence: CommandSequence,
    /// The CSV bytes.
    pub csv: String,
}

/// The command sequence as served, from the accepted commands of session `id`.
pub fn served(id: SessionId, c: AcceptedCommands) -> Served {
    Served {
        sequence: CommandSequence {
            session: id.0,
            iteration: c.iteration,
            signed: c.signoff.is_some(),
            signed_by: c.signoff.as_ref().map(|s| s.by.clone()),
            signed_at: c.signoff.as_ref().map(|s| s.signed_at.clone()),
            still_needed: crate::api::execution::still_needed(c.quorum, c.signers.len()),
            signers: crate::api::execution::signers_view(&c.signers),
            quorum: c.quorum,
            sha256: c.sha256,
            uplink_sha256: c.uplink_sha256,
            commands: c.rows.into_iter().map(Command::from).collect(),
        },
        csv: c.csv,
    }
}

async fn commands_of(state: &AppState, id: SessionId) -> Result<Served, ApiError> {
    Ok(served(id, state.sessions.commands(id).await?))
}

fn hash_header(sha256: &str) -> HeaderMap {
    let mut h = HeaderMap::new();
    if let Ok(v) = HeaderValue::from_str(sha256) {
        h.insert(PLAN_SHA256, v);
    }
    h
}

/// The accepted command sequence as JSON.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/commands", operation_id = "get_commands", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    responses(
        (status = 200, description = "The time-tagged commands still to uplink, with their hash and sign-off", body = CommandSequence,
            headers(("x-plan-sha256" = String, description = "SHA-256 of the commands.csv bytes of this sequence"))),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "Not accepted (code not_accepted)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn commands(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
) -> Result<Response, ApiError> {
    let s = commands_of(&state, id).await?;
    Ok((hash_header(&s.sequence.sha256), Json(s.sequence)).into_response())
}

/// The accepted command sequence as CSV: `seq,start,end,behavior_id,name,params` (params
/// as JSON), with a command dictionary followed by `stem,bytes,package,window`; the bytes a
/// sign-off hashes.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/commands.csv", operation_id = "get_commands_csv", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    responses(
        (status = 200, description = "CSV with a header row", content_type = "text/csv", body = String,
            headers(("x-plan-sha256" = String, description = "SHA-256 of these bytes"))),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "Not accepted (code not_accepted)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn commands_csv(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
) -> Result<Response, ApiError> {
    let s = commands_of(&state, id).await?;
    let mut headers = hash_header(&s.sequence.sha256);
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/csv; charset=utf-8"),
    );
    Ok((headers, s.csv).into_response())
}

/// The query of an event stream.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct EventsQuery {
    /// Resume after this event number (the `Last-Event-ID` header wins).
    #[param(minimum = 0)]
    pub after: Option<i64>,
}

/// The session's events as server-sent events: `stage` (every transition), `planner_progress`,
/// `report_ready`. Resumable with `Last-Event-ID`.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/events", operation_id = "session_events", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"), EventsQuery,
        ("last-event-id" = Option<u64>, Header, description = "Resume after this event", minimum = 0)),
    responses(
        (status = 200, description = "The events (each with id, event and data)", content_type = "text/event-stream", body = crate::api::events::ServerSentEvent),
        (status = 400, description = "Bad Last-Event-ID", body = Problem),
        (status = 404, description = "No such session", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn events(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
    ApiQuery(q): ApiQuery<EventsQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    state.store.get_session_summary(id).await?;
    let after = resume_point(&headers, q.after)?;
    Ok(sse(state, EventStream::Session(id), after).into_response())
}
