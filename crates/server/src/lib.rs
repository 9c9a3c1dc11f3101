//! The hpom HTTP service (`hpom serve`): the REST API under `/api/v1`, server-sent event
//! streams, and the worker pool that runs planning off the request path.
//!
//! ```text
//! cli (hpom serve) ─► server::serve ─► server::app(state) ─► handlers (api::*)
//!                                            │                    │
//!                                            │                    ├─► store (SQLite)
//!                                            │                    └─► planning (workers) ─► planner, validate, pddl
//!                                            └─► layers: request id, trace, panic → 500 JSON,
//!                                                error normalizer, timeout, body limit, auth
//! ```
//!
//! # What is here
//!
//! - [`app`]: the one router, shared by [`serve`] and the tests.
//! - `GET /healthz`, `GET /readyz` (the database answers), `GET /` and `/console/{file}`: the
//!   browser operator console ([`api::console`]; plain HTML, CSS and ES modules embedded in
//!   the binary, no build step, nothing fetched from outside).
//! - `/api/v1/libraries` (create, list, get), `/api/v1/jobs` (create, list, get),
//!   `/api/v1/plan` (queue, list, get, cancel, events), `POST /api/v1/validate`.
//! - `/api/v1/jobs/{id}/sessions`, `/api/v1/sessions[/{id}[/actions|/iterations[/{n}[/{artifact}]]
//!   |/commands[.csv]|/events]]`: HITL sessions over the HPOM state machine ([`sessions`]);
//!   `/api/v1/sessions/{id}/iterations/{n}/timeline`: an iteration's plan in time
//!   ([`api::timeline`]); `/api/v1/sessions/{id}/iterations/{n}/diff?against=m`: what changed
//!   since an earlier iteration, with causes ([`api::diff`]).
//! - `/api/v1/sessions/{id}/iterations/{n}/margins`: the Monte-Carlo margins of its fine plan
//!   ([`api::margins`]).
//! - `GET /sessions/{id}`: the console's page again, opening that session (a deep link).
//! - `/api/v1/openapi.json` and `/api/v1/docs/` (Swagger UI, vendored: works offline).
//!
//! # Choices
//!
//! - **One error shape.** Every error response is `{code, message, details}`
//!   ([`error::Problem`]) from one enum ([`error::ApiError`]). The extractors of [`extract`]
//!   map malformed JSON to 400, content that does not fit to 422 with the JSON pointer, bad
//!   ids to 400, oversize bodies to 413; a last layer rewrites any other non-JSON error
//!   response (the router's 405, a timeout's 408) to the same shape; a panic becomes a JSON
//!   500. Bad input never gets a 5xx.
//! - **Auth.** Bearer API keys with roles viewer < operator < admin, from configuration; one
//!   policy function ([`auth::required_role`]) decides what each route needs. Without keys
//!   authentication is off and [`config::Config::check`] refuses a non-loopback address.
//! - **Planning runs are durable jobs.** `POST /api/v1/plan` checks the PDDL (faults keep
//!   `file:line:column`), stores a run and queues it; [`planning::Planner`] solves it under a
//!   semaphore of `--solvers` permits (one per core by default; more runs wait, up to
//!   `--max-queued`, then 503) on threads of their own at a lower OS priority
//!   ([`solver_thread`], `--solver-nice`), stores progress about once a
//!   second, honours cancellation within a few hundred expansions, and at start-up queues
//!   again what a crashed process left `running`.
//! - **Events are stored, then streamed.** Every change of a run appends a numbered event;
//!   the SSE endpoint ([`events::sse`]) reads from the database after `Last-Event-ID` and
//!   waits on an in-process wake-up ([`events::EventHub`]), so a reconnecting client misses
//!   nothing, even across a restart of the server.
//! - **Graceful shutdown.** On SIGTERM or SIGINT the server stops accepting, ends event
//!   streams, lets open requests finish, interrupts solves (they return to the queue and
//!   resume at the next start) and closes the database, all within `--shutdown-grace`.
//!
//! # How sessions and the HPOM state machine plug in
//!
//! The HPOM core (crate `hpom`) provides the session state machine as a pure function
//! `(state, event) -> (state, effects)`; [`sessions`] persists it:
//!
//! 1. **Routes** in [`api::sessions`]: `POST /api/v1/jobs/{id}/sessions` (or
//!    `POST /api/v1/sessions` with `job_id`), `GET /api/v1/jobs/{id}/sessions` (newest first),
//!    `GET /api/v1/sessions/{id}`,
//!    `POST /api/v1/sessions/{id}/actions` (`{revision, event}`),
//!    `GET /api/v1/sessions/{id}/iterations[/{n}[/{artifact}]]`,
//!    `GET /api/v1/sessions/{id}/commands[.csv]` and `GET /api/v1/sessions/{id}/events`.
//!    The policy in [`auth::required_role`] gives session actions to operators.
//! 2. **A transition** is: load the session's machine state ([`sessions::SessionRunner::current`];
//!    stored once, [`persist`]), turn the request
//!    into a machine event, call [`hpom::transition`], and write what it returns with
//!    [`store::Store::commit_transition`]: new stage, status, state, iteration artifacts and
//!    events in one transaction, compare-and-swap on `revision` (`409 stale_revision` with
//!    the current revision); an event the machine refuses is a 409 whose code names the
//!    stage (`not_allowed_in_<stage>`).
//! 3. **Effects**: `RunStage` leaves the session `running`, which makes it work for the claim
//!    loop of any server on the database ([`work`]); the server that claims it runs
//!    [`hpom::run_stage`] in [`sessions::SessionRunner`] on a blocking thread under an
//!    observer (the job's time limit, the scenario's expansion budget, cancel, shutdown),
//!    renewing its lease, feeds the event back through the machine and commits.
//! 4. **Events**: `stage` on every transition, `planner_progress` about once a second while
//!    a stage function runs, `report_ready` per finished iteration; served by [`events::sse`]
//!    with `EventStream::Session`.
//! 5. **Resume**: a stage interrupted by shutdown commits nothing and gives its lease up; one
//!    whose server died keeps it until it runs out. Either way the session is still `running`
//!    at its last committed state, and the next claim (this server's next start: a SQLite
//!    server frees every lease at start; or another server) runs the stage again.

pub mod api;
pub mod auth;
pub mod compare_runs;
pub mod config;
pub mod error;
pub mod events;
pub mod extract;
pub mod openapi;
pub mod outside;
pub mod pddl_input;
pub mod persist;
pub mod planning;
pub mod serve;
pub mod sessions;
pub mod solver_thread;
pub mod state;
pub mod work;

pub use config::{Config, ServeArgs};
pub use serve::{Server, run_blocking};
pub use state::AppState;

use axum::extract::{DefaultBodyLimit, Request};
use axum::http::{HeaderName, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Extension, Json, Router, middleware};
use error::{ApiError, problem_for_status};
use std::any::Any;
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::sensitive_headers::SetSensitiveRequestHeadersLayer;
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use utoipa_swagger_ui::SwaggerUi;

/// The header that carries the request id (set if the client did not send one, and echoed
/// in the response).
pub const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// The whole service as a router: routes, auth, and the layers listed in the crate docs.
pub fn app(state: AppState) -> Router {
    let body_limit = state.config.body_limit;
    let timeout = state.config.request_timeout;
    let v1 = Router::new()
        .route(
            "/libraries",
            get(api::libraries::list).post(api::libraries::create),
        )
        .route("/libraries/{id}", get(api::libraries::get))
        .route("/jobs", get(api::jobs::list).post(api::jobs::create))
        .route("/jobs/{id}", get(api::jobs::get))
        .route("/plan", get(api::plan::list).post(api::plan::create))
        .route("/plan/{id}", get(api::plan::get).delete(api::plan::cancel))
        .route("/plan/{id}/events", get(api::plan::events))
        .route("/validate", axum::routing::post(api::validate::validate))
        .route("/stages", get(api::stages::list))
        .route(
            "/jobs/{id}/sessions",
            get(api::sessions::list_for_job).post(api::sessions::create_for_job),
        )
        .route("/sessions", axum::routing::post(api::sessions::create))
        .route("/sessions/{id}", get(api::sessions::get))
        .route(
            "/sessions/{id}/actions",
            axum::routing::post(api::sessions::act),
        )
        .route(
            "/sessions/{id}/compare",
            get(api::compare::latest).post(api::compare::compare),
        )
        .route("/sessions/{id}/iterations", get(api::sessions::iterations))
        .route(
            "/sessions/{id}/iterations/{n}",
            get(api::sessions::iteration),
        )
        .route(
            "/sessions/{id}/iterations/{n}/timeline",
            get(api::timeline::get),
        )
        .route("/sessions/{id}/iterations/{n}/diff", get(api::diff::get))
        .route(
            "/sessions/{id}/iterations/{n}/margins",
            get(api::margins::get),
        )
        .route(
            "/sessions/{id}/iterations/{n}/{artifact}",
            get(api::sessions::artifact),
        )
        .route(
            "/sessions/{id}/signoff",
            axum::routing::post(api::execution::signoff),
        )
        .route(
            "/sessions/{id}/telemetry",
            axum::routing::post(api::execution::telemetry),
        )
        .route(
            "/sessions/{id}/reconciliation",
            get(api::execution::reconciliation),
        )
        .route("/sessions/{id}/commands", get(api::sessions::commands))
        .route(
            "/sessions/{id}/commands.csv",
            get(api::sessions::commands_csv),
        )
        .route("/sessions/{id}/events", get(api::sessions::events));
    Router::new()
        .route("/", get(api::console::index))
        .route("/sessions/{id}", get(api::console::index))
        .route("/console/{file}", get(api::console::asset))
        .route("/healthz", get(api::health::healthz))
        .route("/readyz", get(api::health::readyz))
        .nest("/api/v1", v1)
        .merge(
            SwaggerUi::new("/api/v1/docs")
                .external_url_unchecked("/api/v1/openapi.json", openapi::document(&state.config)),
        )
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(middleware::from_fn_with_state(
            state.clone(),
            auth::authenticate,
        ))
        .layer(
            ServiceBuilder::new()
                .layer(SetSensitiveRequestHeadersLayer::new([
                    header::AUTHORIZATION,
                ]))
                .layer(SetRequestIdLayer::new(REQUEST_ID, MakeRequestUuid))
                .layer(
                    TraceLayer::new_for_http()
                        .make_span_with(|req: &Request| {
                            let id = req
                                .headers()
                                .get(REQUEST_ID)
                                .and_then(|v| v.to_str().ok())
                                .unwrap_or("-");
                            tracing::info_span!(
                                "request",
                                request_id = %id,
                                method = %req.method(),
                                path = %req.uri().path(),
                            )
                        })
                        .on_response(DefaultOnResponse::new().level(tracing::Level::INFO)),
                )
                .layer(PropagateRequestIdLayer::new(REQUEST_ID))
                .layer(CatchPanicLayer::custom(panic_response))
                .layer(middleware::map_response(json_errors))
                .layer(TimeoutLayer::with_status_code(
                    StatusCode::REQUEST_TIMEOUT,
                    timeout,
                ))
                .layer(DefaultBodyLimit::max(body_limit))
                .layer(Extension(extract::BodyLimit(body_limit))),
        )
        .with_state(state)
}

async fn not_found(req: Request) -> ApiError {
    ApiError::NotFound(format!(
        "no route for {} {}",
        req.method(),
        req.uri().path()
    ))
}

async fn method_not_allowed(req: Request) -> Response {
    let p = error::Problem {
        code: "method_not_allowed".into(),
        message: format!("{} is not allowed on {}", req.method(), req.uri().path()),
        details: serde_json::Value::Null,
    };
    (StatusCode::METHOD_NOT_ALLOWED, Json(p)).into_response()
}

fn panic_response(_: Box<dyn Any + Send + 'static>) -> Response {
    ApiError::Internal("a handler panicked".into()).into_response()
}

/// Rewrites an error response that is not JSON (from a layer or the router) into the one
/// error shape, keeping its status and headers.
async fn json_errors(response: Response) -> Response {
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let is_json = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|ct| ct.starts_with("application/json"));
    if is_json {
        return response;
    }
    let (mut parts, _) = response.into_parts();
    let body = serde_json::to_vec(&problem_for_status(status)).unwrap_or_default();
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    Response::from_parts(parts, axum::body::Body::from(body))
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::body::Body;

    #[tokio::test]
    async fn bare_error_responses_become_problems() {
        // What the timeout layer answers: a bare 408.
        let bare = Response::builder()
            .status(StatusCode::REQUEST_TIMEOUT)
            .header("x-request-id", "r1")
            .body(Body::empty())
            .unwrap();
        let fixed = json_errors(bare).await;
        assert_eq!(fixed.status(), StatusCode::REQUEST_TIMEOUT);
        assert_eq!(fixed.headers()["content-type"], "application/json");
        assert_eq!(fixed.headers()["x-request-id"], "r1");
        let bytes = axum::body::to_bytes(fixed.into_body(), 1 << 16)
            .await
            .unwrap();
        let p: error::Problem = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(p.code, "request_timeout");
        // JSON errors and successes pass through.
        let ok = json_errors(Json(serde_json::json!({"a": 1})).into_response()).await;
        assert_eq!(ok.status(), StatusCode::OK);
        let mine = json_errors(ApiError::NotFound("x".into()).into_response()).await;
        let bytes = axum::body::to_bytes(mine.into_body(), 1 << 16)
            .await
            .unwrap();
        let p: error::Problem = serde_json::from_slice(&bytes).unwrap();
        assert_eq!((p.code.as_str(), p.message.as_str()), ("not_found", "x"));
    }

    #[test]
    fn internal_errors_do_not_leak() {
        let p = ApiError::Internal("database: disk I/O error at /secret/path".into()).problem();
        assert_eq!(p.code, "internal");
        assert!(!p.message.contains("secret"));
    }
}
