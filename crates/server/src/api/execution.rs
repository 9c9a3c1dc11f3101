//! The execution loop of an accepted session: `POST /api/v1/sessions/{id}/signoff` (a
//! flight director signs the command sequence off), `POST .../telemetry` (the rover's
//! state, reconciled with the fine plan; beyond the library's tolerances a new planning
//! round starts from it, run by the session's workers) and `GET .../reconciliation` (the
//! latest report). The logic is [`hpom::execution`]; this module parses, checks the
//! revision and the stage, and commits the transition.

use crate::audit::Audited;
use crate::auth::Caller;
use crate::error::{ApiError, Problem};
use crate::extract::{ApiJson, ApiPath};
use crate::state::AppState;
use axum::Extension;
use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use hpom::execution::{ReportedPosition, Telemetry};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use store::{ExecutionKind, SessionId};
use utoipa::ToSchema;

/// Longest name a sign-off may carry.
pub const MAX_SIGNER: usize = 200;

/// A sign-off request.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SignoffRequest {
    /// The session's revision the flight director saw.
    #[serde(deserialize_with = "crate::extract::integer")]
    #[schema(minimum = 0)]
    pub revision: i64,
    /// Who signs (1 to 200 characters, not all blank). With API keys the signer is the
    /// key's holder: leave it out, or give exactly that name. Without keys (loopback
    /// only) it is required.
    #[serde(default)]
    #[schema(min_length = 1, max_length = 200, pattern = "\\S")]
    pub by: Option<String>,
}

/// One signature of a command sequence.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct SignerView {
    /// Who signed.
    pub by: String,
    /// When, ISO 8601 UTC with milliseconds.
    pub signed_at: String,
}

/// A sign-off as recorded.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct SignoffView {
    /// SHA-256 (lower-case hex) of the exact `commands.csv` bytes signed.
    pub sha256: String,
    /// The (session-global) iteration whose commands were signed.
    pub iteration: i64,
    /// Who signed.
    pub by: String,
    /// When, ISO 8601 UTC with milliseconds.
    pub signed_at: String,
    /// The session's revision after the sign-off.
    pub revision: i64,
    /// SHA-256 of the uplink manifest of the signed commands (every package's window,
    /// times, size, commands and hash); null without uplink packages.
    pub uplink_sha256: Option<String>,
    /// Each uplink package's SHA-256 (of its own rows of `commands.csv`).
    pub packages: Vec<crate::api::uplink::PackageHash>,
    /// Whether the sequence is signed now: `quorum` different names have signed it.
    pub signed: bool,
    /// Every signature of these bytes so far, in order.
    pub signers: Vec<SignerView>,
    /// Different signers the sequence needs (`hpom serve --signoff-quorum`).
    pub quorum: u32,
    /// Signatures still needed (0 once signed).
    pub still_needed: u32,
}

/// The signatures of a command sequence as the views show them.
pub fn signers_view(signers: &[hpom::execution::Signoff]) -> Vec<SignerView> {
    signers
        .iter()
        .map(|s| SignerView {
            by: s.by.clone(),
            signed_at: s.signed_at.clone(),
        })
        .collect()
}

/// Signatures still needed for `quorum`.
pub fn still_needed(quorum: u32, signers: usize) -> u32 {
    quorum.saturating_sub(u32::try_from(signers).unwrap_or(u32::MAX))
}

/// Who signs: the key's holder (a `by` that differs is refused), or, without keys, the
/// `by` of the body (required).
fn signer(caller: &Caller, by: Option<&str>) -> Result<String, ApiError> {
    let by = by.map(str::trim);
    if let Some(b) = by
        && (b.is_empty() || b.chars().count() > MAX_SIGNER)
    {
        return Err(ApiError::invalid_field(
            "invalid_signoff",
            "/by",
            format!("the signer's name must have 1 to {MAX_SIGNER} characters"),
        ));
    }
    match (caller.authenticated, by) {
        (true, Some(b)) if b != caller.name => Err(ApiError::invalid_field(
            "invalid_signoff",
            "/by",
            format!(
                "the signer is the key's holder, {}; the body names {b}",
                caller.name
            ),
        )),
        (true, _) => Ok(caller.name.clone()),
        (false, Some(b)) => Ok(b.to_string()),
        (false, None) => Err(ApiError::invalid_field(
            "invalid_signoff",
            "/by",
            "without API keys a sign-off names its signer in by".to_string(),
        )),
    }
}

/// A telemetry report with the revision it was based on.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TelemetryRequest {
    /// The session's revision the report was based on.
    #[serde(deserialize_with = "crate::extract::integer")]
    #[schema(minimum = 0)]
    pub revision: i64,
    /// When the state was measured, ISO 8601 UTC (`2019-12-24T05:36:32.397Z`).
    pub at: String,
    /// Every behavior completed so far, in plan order (`b01`, ..., inserted `c01` too).
    pub completed: Vec<String>,
    /// Battery charge, percent (0 to the rover's maximum, which the library sets).
    #[schema(minimum = 0)]
    pub energy: f64,
    /// A waypoint's name (`"S2"`) or a point of the map's frame (`{"x": -32.5, "y": -0.9}`,
    /// metres).
    #[schema(value_type = Object)]
    pub position: Value,
    /// Heading, degrees from north through east, if measured.
    #[serde(default)]
    pub heading_deg: Option<f64>,
}

impl TelemetryRequest {
    /// The report for the core, refusing a time or a position that does not read (422
    /// naming the field).
    fn report(&self) -> Result<Telemetry, ApiError> {
        let at = hpom::time::Utc::parse(&self.at)
            .map_err(|e| ApiError::invalid_field("invalid_telemetry", "/at", e.to_string()))?;
        let position: ReportedPosition =
            serde_json::from_value(self.position.clone()).map_err(|_| {
                ApiError::invalid_field(
                    "invalid_telemetry",
                    "/position",
                    "a waypoint's name or {\"x\": metres, \"y\": metres}",
                )
            })?;
        Ok(Telemetry {
            at,
            completed: self.completed.clone(),
            energy: self.energy,
            position,
            heading_deg: self.heading_deg,
        })
    }
}

/// The answer to a telemetry report: its reconciliation, and whether a new planning round
/// started (follow it with the session's events or `GET /api/v1/sessions/{id}`).
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct TelemetryAccepted {
    /// The session's revision after the report.
    pub revision: i64,
    /// The session's stage after the report (`accepted`, or `instruction_expansion` when a
    /// round from the reported state runs).
    pub stage: String,
    /// The reconciliation (as `GET .../reconciliation` serves it).
    pub reconciliation: ReconciliationView,
}

/// One comparison of a telemetry report with the fine plan.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct FindingView {
    /// `state` (the rover's state at `at`) or a behavior's id.
    pub item: String,
    /// `energy` (percent), `position` (metres), `heading` (degrees) or `end` (seconds).
    pub field: String,
    /// What the plan predicted (a number, a point, an ISO time).
    #[schema(value_type = Object)]
    pub predicted: Value,
    /// What the report says (null: not reported done).
    #[schema(value_type = Object, nullable = true)]
    pub actual: Value,
    /// Actual minus predicted (a position: the distance).
    pub delta: f64,
    /// The library's tolerance (`tolerances.telemetry`).
    pub tolerance: f64,
    /// Beyond the tolerance.
    pub beyond_tolerance: bool,
    /// In operator terms.
    pub message: String,
}

/// A telemetry report's reconciliation (the schema of [`hpom::execution::Reconciliation`]).
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct ReconciliationView {
    /// The report's time, ISO 8601 UTC with milliseconds.
    pub at: String,
    /// The behaviors reported done.
    pub completed: Vec<String>,
    /// The comparisons.
    pub findings: Vec<FindingView>,
    /// A finding was beyond tolerance: the rest was planned again from the report.
    pub replanned: bool,
    /// The iteration whose fine plan the report was compared with.
    pub iteration: i64,
    /// The first iteration of the new planning round, when replanned.
    #[serde(default)]
    pub new_iteration: Option<i64>,
    /// The report as received.
    #[schema(value_type = Object)]
    pub telemetry: Value,
}

fn reconciliation_view(v: Value) -> Result<ReconciliationView, ApiError> {
    serde_json::from_value(v)
        .map_err(|e| ApiError::Internal(format!("a stored reconciliation does not read: {e}")))
}

/// Signs the accepted command sequence off: records the SHA-256 of the exact bytes
/// `commands.csv` serves for the current iteration, who signed and when. Any later plan
/// (a revision, a round from telemetry) is unsigned until signed again.
#[utoipa::path(post, path = "/api/v1/sessions/{id}/signoff", operation_id = "sign_off", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    request_body = SignoffRequest,
    responses(
        (status = 201, description = "Signed", body = SignoffView),
        (status = 400, description = "Malformed JSON or not a UUID", body = Problem),
        (status = 403, description = "The key's role is below operator", body = Problem),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "A stale revision (stale_revision), or not accepted (not_allowed_in_<stage>)", body = Problem),
        (status = 422, description = "Wrong fields (invalid_body), an empty or too long name (invalid_signoff, /by)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn signoff(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<SessionId>,
    ApiJson(req): ApiJson<SignoffRequest>,
) -> Result<(StatusCode, Extension<Audited>, Json<SignoffView>), ApiError> {
    let by = signer(&caller, req.by.as_deref())?;
    let (s, signoff, accepted) = state.sessions.sign_off(id, req.revision, by).await?;
    let quorum = accepted.quorum;
    let audited = Audited::session(
        format!(
            "signed off iteration {} sha256 {}",
            signoff.iteration, signoff.sha256
        ),
        id,
        s.revision,
    );
    Ok((
        StatusCode::CREATED,
        Extension(audited),
        Json(SignoffView {
            sha256: signoff.sha256,
            iteration: i64::from(signoff.iteration),
            by: signoff.by,
            signed_at: signoff.signed_at,
            revision: s.revision,
            packages: crate::api::uplink::package_hashes(&accepted.packages),
            uplink_sha256: accepted.uplink_sha256,
            signed: accepted.signoff.is_some(),
            still_needed: still_needed(quorum, accepted.signers.len()),
            signers: signers_view(&accepted.signers),
            quorum,
        }),
    ))
}

/// Takes a telemetry report of an accepted (or signed) session: reconciles it with the fine
/// plan and, when anything is beyond the library's tolerances, starts a new planning round
/// from the reported state (the completed behaviors are history; stages 4–7 run in the
/// session's workers, ending accepted or awaiting revision). A report that does not fit
/// (an unknown behavior, a time before the session's start, a list out of plan order, ...)
/// changes nothing: 422 naming the field.
#[utoipa::path(post, path = "/api/v1/sessions/{id}/telemetry", operation_id = "post_telemetry", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    request_body = TelemetryRequest,
    responses(
        (status = 202, description = "Reconciled; a new round runs when `reconciliation.replanned`", body = TelemetryAccepted),
        (status = 400, description = "Malformed JSON or not a UUID", body = Problem),
        (status = 403, description = "The key's role is below operator", body = Problem),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "A stale revision (stale_revision), or not accepted (not_allowed_in_<stage>)", body = Problem),
        (status = 422, description = "Wrong fields (invalid_body), or a report that does not fit the plan (invalid_telemetry; details.errors[0].path names the field)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn telemetry(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<SessionId>,
    ApiJson(req): ApiJson<TelemetryRequest>,
) -> Result<(StatusCode, Extension<Audited>, Json<TelemetryAccepted>), ApiError> {
    let report = req.report()?;
    let at = req.at.clone();
    let (s, stage, rec) = state
        .sessions
        .report_telemetry(id, req.revision, report, &caller.name)
        .await?;
    let audited = Audited::session(format!("telemetry at {at}"), id, s.revision);
    Ok((
        StatusCode::ACCEPTED,
        Extension(audited),
        Json(TelemetryAccepted {
            revision: s.revision,
            stage: stage.name().to_string(),
            reconciliation: reconciliation_view(rec)?,
        }),
    ))
}

/// The latest telemetry reconciliation of a session (earlier ones stay in the session's
/// history, `GET /api/v1/sessions/{id}?view=full`, `reconciliations`).
#[utoipa::path(get, path = "/api/v1/sessions/{id}/reconciliation", operation_id = "get_reconciliation", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id")),
    responses(
        (status = 200, description = "The latest reconciliation", body = ReconciliationView),
        (status = 404, description = "No such session", body = Problem),
        (status = 409, description = "No telemetry yet (code no_telemetry)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn reconciliation(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<SessionId>,
) -> Result<Json<ReconciliationView>, ApiError> {
    state.store.get_session_summary(id).await?;
    let list = state
        .store
        .list_execution(id, ExecutionKind::Telemetry)
        .await?;
    let last = list
        .into_iter()
        .next_back()
        // The session exists; what is missing is a report, as `commands` answers 409 for a
        // session with no accepted plan yet.
        .ok_or_else(|| ApiError::Conflict {
            code: "no_telemetry",
            message: format!("session {id} has no telemetry yet"),
            details: json!({}),
        })?;
    Ok(Json(reconciliation_view(last.record.body)?))
}
