//! The one error type of the HTTP layer and its JSON shape, [`Problem`].
//!
//! Every error response of the service, whatever produced it (a handler, an extractor, the
//! router, a middleware, a panic), has the body `{"code", "message", "details"}` with a stable
//! snake_case `code`. Internal faults are logged with the request id and answered with a
//! generic message: nothing about the database or the file system leaks to clients.

use crate::fault::ServiceError;
use axum::Json;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use hpom::Stage;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use store::StoreError;
use utoipa::ToSchema;

/// The body of every error response.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Problem {
    /// A stable, machine-readable code (`not_found`, `malformed_json`, `invalid_pddl`, ...).
    pub code: String,
    /// What went wrong, for people.
    pub message: String,
    /// Structured facts about the fault (the JSON pointer of a bad field, PDDL diagnostics
    /// with file, line and column, the current revision, ...), or null.
    #[schema(value_type = Object, nullable = true)]
    pub details: Value,
}

/// Why a request failed. Each variant fixes the status code; `code` is the stable name.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// 400: the request itself is malformed (bad JSON syntax, a bad id, a bad query).
    #[error("{message}")]
    BadRequest {
        /// Stable code.
        code: &'static str,
        /// For people.
        message: String,
        /// Details.
        details: Value,
    },
    /// 401: no valid API key.
    #[error("{0}")]
    Unauthorized(String),
    /// 403: the key's role is not allowed to do this.
    #[error("{message}")]
    Forbidden {
        /// For people.
        message: String,
        /// Details (required and actual role).
        details: Value,
    },
    /// 404: no such resource.
    #[error("{0}")]
    NotFound(String),
    /// 409: the request conflicts with the resource's state.
    #[error("{message}")]
    Conflict {
        /// Stable code.
        code: &'static str,
        /// For people.
        message: String,
        /// Details.
        details: Value,
    },
    /// 413: the body is larger than the limit.
    #[error("the request body is larger than the limit of {limit} bytes")]
    PayloadTooLarge {
        /// The limit in bytes.
        limit: usize,
    },
    /// 415: the body is not JSON.
    #[error("{0}")]
    UnsupportedMediaType(String),
    /// 422: well-formed JSON whose content is not acceptable (wrong types, missing fields,
    /// invalid PDDL, limits out of range).
    #[error("{message}")]
    Unprocessable {
        /// Stable code.
        code: &'static str,
        /// For people.
        message: String,
        /// Details.
        details: Value,
    },
    /// 503: the service cannot take the request now (queue full, database down).
    #[error("{message}")]
    Unavailable {
        /// Stable code.
        code: &'static str,
        /// For people.
        message: String,
    },
    /// 500: a fault of the service; logged, never detailed to the client.
    #[error("internal error: {0}")]
    Internal(String),
}

impl ApiError {
    /// A 400 with no details.
    pub fn bad_request(code: &'static str, message: impl Into<String>) -> Self {
        ApiError::BadRequest {
            code,
            message: message.into(),
            details: Value::Null,
        }
    }

    /// A 422 naming the offending field by its JSON pointer.
    pub fn invalid_field(code: &'static str, pointer: &str, message: impl Into<String>) -> Self {
        let message = message.into();
        ApiError::Unprocessable {
            code,
            details: json!({"errors": [{"path": pointer, "message": message}]}),
            message: format!("{pointer}: {message}"),
        }
    }

    /// The status code.
    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::BadRequest { .. } => StatusCode::BAD_REQUEST,
            ApiError::Unauthorized(_) => StatusCode::UNAUTHORIZED,
            ApiError::Forbidden { .. } => StatusCode::FORBIDDEN,
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::Conflict { .. } => StatusCode::CONFLICT,
            ApiError::PayloadTooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::UnsupportedMediaType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ApiError::Unprocessable { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            ApiError::Unavailable { .. } => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// The JSON body.
    pub fn problem(&self) -> Problem {
        let (code, details) = match self {
            ApiError::BadRequest { code, details, .. }
            | ApiError::Conflict { code, details, .. }
            | ApiError::Unprocessable { code, details, .. } => (*code, details.clone()),
            ApiError::Unauthorized(_) => ("unauthorized", Value::Null),
            ApiError::Forbidden { details, .. } => ("forbidden", details.clone()),
            ApiError::NotFound(_) => ("not_found", Value::Null),
            ApiError::PayloadTooLarge { limit } => ("payload_too_large", json!({"limit": limit})),
            ApiError::UnsupportedMediaType(_) => ("unsupported_media_type", Value::Null),
            ApiError::Unavailable { code, .. } => (*code, Value::Null),
            ApiError::Internal(_) => ("internal", Value::Null),
        };
        let message = match self {
            ApiError::Internal(_) => "internal error; the server log has the details".to_string(),
            other => other.to_string(),
        };
        Problem {
            code: code.to_string(),
            message,
            details,
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if let ApiError::Internal(why) = &self {
            tracing::error!(error = %why, "internal error");
        }
        let status = self.status();
        let mut response = (status, Json(self.problem())).into_response();
        if status == StatusCode::UNAUTHORIZED {
            response
                .headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        if status == StatusCode::SERVICE_UNAVAILABLE {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("5"));
        }
        response
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::NotFound { .. } => ApiError::NotFound(e.to_string()),
            StoreError::LibraryVersionExists { ref id, .. } => ApiError::Conflict {
                code: "library_version_exists",
                details: json!({"id": id.to_string()}),
                message: format!("{e}; library versions are immutable"),
            },
            StoreError::StaleRevision { expected, current } => ApiError::Conflict {
                code: "stale_revision",
                message: e.to_string(),
                details: json!({"expected": expected, "current": current}),
            },
            ref e @ StoreError::Database(_) if e.database_away() => {
                tracing::warn!(error = %e, "the database does not answer");
                ApiError::Unavailable {
                    code: "database_unavailable",
                    message: "the database does not answer; try again shortly".into(),
                }
            }
            StoreError::Database(sqlx_error) => {
                ApiError::Internal(format!("database: {sqlx_error}"))
            }
            other => ApiError::Internal(other.to_string()),
        }
    }
}

impl From<ServiceError> for ApiError {
    fn from(e: ServiceError) -> Self {
        match e {
            ServiceError::Store(e) => e.into(),
            ServiceError::Refused(t) => ApiError::Conflict {
                code: not_allowed_code(t.stage),
                message: t.to_string(),
                details: json!({"stage": t.stage.name(), "event": t.event, "reason": t.reason}),
            },
            ServiceError::InvalidField {
                code,
                pointer,
                message,
            } => ApiError::invalid_field(code, &pointer, message),
            ServiceError::Invalid {
                code,
                message,
                details,
            } => ApiError::Unprocessable {
                code,
                message,
                details,
            },
            ServiceError::Conflict {
                code,
                message,
                details,
            } => ApiError::Conflict {
                code,
                message,
                details,
            },
            e @ ServiceError::QueueFull(_) => ApiError::Unavailable {
                code: "queue_full",
                message: e.to_string(),
            },
            ServiceError::Internal(why) => ApiError::Internal(why),
        }
    }
}

/// The stable code of "this action is not allowed in this stage".
pub fn not_allowed_code(stage: Stage) -> &'static str {
    match stage {
        Stage::OperationPlanning => "not_allowed_in_operation_planning",
        Stage::CoarseBehaviors => "not_allowed_in_coarse_behaviors",
        Stage::InstructionGeneration => "not_allowed_in_instruction_generation",
        Stage::InstructionExpansion => "not_allowed_in_instruction_expansion",
        Stage::ProblemConstruction => "not_allowed_in_problem_construction",
        Stage::Solving => "not_allowed_in_solving",
        Stage::ConsistencyAnalysis => "not_allowed_in_consistency_analysis",
        Stage::AwaitingRevision => "not_allowed_in_awaiting_revision",
        Stage::Accepted => "not_allowed_in_accepted",
        Stage::Cancelled => "not_allowed_in_cancelled",
        Stage::Failed => "not_allowed_in_failed",
    }
}

/// A problem body for an error response that something other than [`ApiError`] produced
/// (the router's 405, a layer's 408 or 413), keyed by the status.
pub fn problem_for_status(status: StatusCode) -> Problem {
    let code = match status {
        StatusCode::BAD_REQUEST => "bad_request",
        StatusCode::UNAUTHORIZED => "unauthorized",
        StatusCode::FORBIDDEN => "forbidden",
        StatusCode::NOT_FOUND => "not_found",
        StatusCode::METHOD_NOT_ALLOWED => "method_not_allowed",
        StatusCode::REQUEST_TIMEOUT => "request_timeout",
        StatusCode::PAYLOAD_TOO_LARGE => "payload_too_large",
        StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported_media_type",
        StatusCode::UNPROCESSABLE_ENTITY => "unprocessable",
        StatusCode::SERVICE_UNAVAILABLE => "unavailable",
        s if s.is_server_error() => "internal",
        _ => "error",
    };
    Problem {
        code: code.to_string(),
        message: status
            .canonical_reason()
            .unwrap_or("error")
            .to_ascii_lowercase(),
        details: Value::Null,
    }
}
