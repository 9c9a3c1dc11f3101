//! `POST /api/v1/validate`: the plan validator (VAL's semantics), synchronously.

use crate::error::{ApiError, Problem};
use crate::extract::ApiJson;
use axum::Json;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use validate::{EventKind, FailureKind};

/// A validation request. The document's example is the project's rover-comm problem and
/// its valid plan.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "domain": include_str!("../../../../tests/pddl/rover-comm/domain.pddl"),
    "problem": include_str!("../../../../tests/pddl/rover-comm/p01.pddl"),
    "plan": include_str!("../../../../tests/pddl/rover-comm/p01.plan"),
}))]
pub struct ValidateRequest {
    /// The domain, PDDL text (faults are reported against `domain.pddl`).
    pub domain: String,
    /// The problem, PDDL text (faults against `problem.pddl`).
    pub problem: String,
    /// The plan in the IPC format, `0.000: (action arg ...) [duration]` a line (faults
    /// against `plan.txt`).
    pub plan: String,
    /// VAL's `-t`: the slack of duration constraints and ten times the width of a happening,
    /// in seconds (default 0.001).
    #[serde(default = "default_tolerance")]
    #[schema(default = 0.001, exclusive_minimum = 0.0, maximum = 1.0)]
    pub tolerance: f64,
}

fn default_tolerance() -> f64 {
    0.001
}

/// Why a plan is not valid.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct FailureView {
    /// A stable code: `unknown_action`, `bad_arguments`, `missing_duration`,
    /// `unsatisfied_precondition`, `invariant_violated`, `bad_duration`, `mutex`,
    /// `goal_not_satisfied`, `undefined_fluent`, `division_by_zero`, `unsupported`.
    pub kind: String,
    /// The whole explanation, as `hpom validate` prints it.
    pub message: String,
    /// The time of the failing happening.
    pub time: f64,
    /// The plan step at fault, counted from 1.
    pub plan_step: Option<usize>,
    /// The ground action or timed literal at fault.
    pub action: Option<String>,
    /// Which point of the step: `action`, `start`, `end` or `timed_literal`.
    pub event: Option<String>,
}

/// The verdict.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct ValidateResponse {
    /// Whether VAL would say `Plan valid`.
    pub valid: bool,
    /// The plan's value (the metric, or VAL's step count without one), when valid.
    pub value: Option<f64>,
    /// The time of the last happening holding a plan step.
    pub makespan: f64,
    /// How many happenings the plan has.
    pub happenings: usize,
    /// The first failure, when not valid.
    pub failure: Option<FailureView>,
}

fn kind_code(k: &FailureKind) -> &'static str {
    match k {
        FailureKind::UnknownAction { .. } => "unknown_action",
        FailureKind::BadArguments { .. } => "bad_arguments",
        FailureKind::MissingDuration => "missing_duration",
        FailureKind::UnsatisfiedPrecondition { .. } => "unsatisfied_precondition",
        FailureKind::InvariantViolated { .. } => "invariant_violated",
        FailureKind::BadDuration { .. } => "bad_duration",
        FailureKind::Mutex { .. } => "mutex",
        FailureKind::GoalNotSatisfied { .. } => "goal_not_satisfied",
        FailureKind::UndefinedFluent { .. } => "undefined_fluent",
        FailureKind::DivisionByZero { .. } => "division_by_zero",
        FailureKind::Unsupported { .. } => "unsupported",
    }
}

fn event_name(e: EventKind) -> &'static str {
    match e {
        EventKind::Action => "action",
        EventKind::Start => "start",
        EventKind::End => "end",
        EventKind::TimedLiteral => "timed_literal",
    }
}

/// Validates a plan with VAL's semantics (`Validate -t 0.001` by default). An invalid plan is
/// a 200 with `valid: false` and the first failure; PDDL or plan text that does not parse or
/// check is a 422 `invalid_pddl` with file, line and column.
#[utoipa::path(post, path = "/api/v1/validate", operation_id = "validate_plan", tag = "planning", request_body = ValidateRequest,
    responses(
        (status = 200, description = "The verdict", body = ValidateResponse),
        (status = 400, description = "Malformed JSON", body = Problem),
        (status = 413, description = "Body over the limit", body = Problem),
        (status = 415, description = "Not JSON", body = Problem),
        (status = 422, description = "Bad PDDL or plan text (invalid_pddl), wrong fields (invalid_body), bad tolerance (invalid_tolerance)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn validate(
    ApiJson(req): ApiJson<ValidateRequest>,
) -> Result<Json<ValidateResponse>, ApiError> {
    if !(req.tolerance.is_finite() && req.tolerance > 0.0 && req.tolerance <= 1.0) {
        return Err(ApiError::invalid_field(
            "invalid_tolerance",
            "/tolerance",
            format!(
                "must be more than 0 and at most 1 second, found {}",
                req.tolerance
            ),
        ));
    }
    tokio::task::spawn_blocking(move || {
        let domain = crate::pddl_input::domain(&req.domain)?;
        let problem = crate::pddl_input::problem(&domain, &req.problem)?;
        let plan = crate::pddl_input::plan(&req.plan)?;
        let options = validate::Options {
            tolerance: req.tolerance,
        };
        let report = validate::validate(&domain, &problem, &plan, &options);
        Ok(Json(ValidateResponse {
            valid: report.valid,
            value: if report.valid { report.value } else { None },
            makespan: report.makespan,
            happenings: report.happenings,
            failure: report.failure.as_ref().map(|f| FailureView {
                kind: kind_code(&f.kind).to_string(),
                message: f.to_string(),
                time: f.time,
                plan_step: f.step.map(|s| s + 1),
                action: f.action.clone(),
                event: f.event.map(|e| event_name(e).to_string()),
            }),
        }))
    })
    .await
    .map_err(|e| ApiError::Internal(format!("validation failed: {e}")))?
}
