//! The domain error of the service layer: why an operation on libraries, jobs, runs or
//! sessions failed, in the terms of the domain. The services return it; the HTTP layer turns
//! it into a problem response in one place (`impl From<ServiceError> for ApiError`).

use hpom::session::TransitionError;
use serde_json::Value;
use store::StoreError;

/// Why a service operation failed.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// The store refused or failed (not found, stale revision, database fault, ...).
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The HPOM machine refuses the event in the session's stage.
    #[error("{0}")]
    Refused(TransitionError),
    /// One field of the input is not acceptable; `pointer` is its JSON pointer.
    #[error("{pointer}: {message}")]
    InvalidField {
        /// Stable code (`invalid_limits`, `invalid_telemetry`, ...).
        code: &'static str,
        /// The field's JSON pointer.
        pointer: String,
        /// What is wrong with it.
        message: String,
    },
    /// The input is not acceptable as a whole (invalid PDDL with its diagnostics, a scenario
    /// stage 1 refuses).
    #[error("{message}")]
    Invalid {
        /// Stable code (`invalid_pddl`, `invalid_scenario`, ...).
        code: &'static str,
        /// For people.
        message: String,
        /// Structured facts (diagnostics with file, line and column), or null.
        details: Value,
    },
    /// The request conflicts with the resource's state (a session not accepted yet, no
    /// telemetry yet, a stage that does not allow a comparison).
    #[error("{message}")]
    Conflict {
        /// Stable code (`not_accepted`, `no_telemetry`, ...).
        code: &'static str,
        /// For people.
        message: String,
        /// Structured facts (the stage), or an empty object.
        details: Value,
    },
    /// The planning queue cannot take another run now.
    #[error("the planning queue is full ({0} runs waiting); try again later")]
    QueueFull(i64),
    /// A fault of the service itself: a stored document that does not read, a worker that
    /// failed. Logged, never detailed to clients.
    #[error("{0}")]
    Internal(String),
}

impl ServiceError {
    /// Whether the database is away ([`StoreError::database_away`]): the same work may
    /// succeed once it is back.
    pub fn database_away(&self) -> bool {
        matches!(self, ServiceError::Store(e) if e.database_away())
    }

    /// An [`ServiceError::InvalidField`].
    pub fn invalid_field(
        code: &'static str,
        pointer: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        ServiceError::InvalidField {
            code,
            pointer: pointer.into(),
            message: message.into(),
        }
    }

    /// The machine's refusal of `event` in `stage` for `reason`.
    pub fn refused(stage: hpom::Stage, event: &str, reason: &str) -> Self {
        ServiceError::Refused(TransitionError {
            stage,
            event: event.into(),
            reason: reason.into(),
        })
    }
}

impl From<TransitionError> for ServiceError {
    fn from(e: TransitionError) -> Self {
        ServiceError::Refused(e)
    }
}

/// What service operations return.
pub type Result<T, E = ServiceError> = std::result::Result<T, E>;
