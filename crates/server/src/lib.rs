//! The hpom HTTP service (`hpom serve`): the REST API under `/api/v1`, server-sent event
//! streams, the browser operator console, and the workers that run planning and the
//! automatic stages of sessions off the request path.
//!
//! [`app`] is the one router, shared by [`serve`] and the tests. Contract: every error
//! response is `{code, message, details}` ([`error::Problem`]) and bad input never gets a
//! 5xx; one policy function ([`auth::required_role`]) decides the role each route needs
//! (viewer < operator < admin), and without keys [`config::Config::check`] refuses a
//! non-loopback address. Sessions are the HPOM state machine ([`hpom::transition`])
//! persisted one transition at a time ([`sessions`]), compare-and-swap on `revision`;
//! planning runs and automatic stages are durable work claimed from the database with
//! leases ([`work`]); events are stored, then streamed ([`api::events::sse`]), so a client that
//! reconnects misses nothing. The layers, outside in: request id, trace, panic → 500 JSON,
//! error normalizer, timeout, body limit, auth, the audit trail ([`audit`]). Handlers ([`api`]) extract, call one
//! service function ([`sessions`], [`planning`], [`catalog`], [`terrains`]) and map its
//! [`fault::ServiceError`]; imports point from the handlers down to the services, never up.
//!
//! Design: docs/design/service-layer.md (the layers), docs/design/server.md (routes, choices, how sessions plug in); the API reference
//! is docs/api.md and `api/openapi.yaml`.

pub mod api;
pub mod audit;
pub mod auth;
pub mod catalog;
pub mod claims;
pub mod compare_runs;
pub mod config;
pub mod error;
pub mod events;
pub mod extract;
pub mod fault;
pub mod limits;
pub mod openapi;
pub mod outside;
pub mod pddl_input;
pub mod planning;
pub mod serve;
pub mod sessions;
pub mod solver_thread;
pub mod state;
pub mod terrains;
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

/// The routes of an accepted session under `/api/v1`: sign-off, telemetry, the commands and
/// their uplink.
fn accepted_routes() -> Router<AppState> {
    Router::new()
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
        .route("/sessions/{id}/uplink", get(api::uplink::get))
        .route(
            "/sessions/{id}/uplink/day.seq.json",
            get(api::uplink::day_seqjson),
        )
        .route(
            "/sessions/{id}/uplink/{k}/seq.json",
            get(api::uplink::package_seqjson),
        )
}

/// The whole service as a router: routes, auth, and the layers listed in the crate docs.
pub fn app(state: AppState) -> Router {
    let body_limit = state.config.body_limit;
    let timeout = state.config.request_timeout;
    let v1 = v1_routes(state.config.max_terrain_bytes);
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
        .layer(middleware::from_fn_with_state(state.clone(), audit::record))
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

/// The routes under `/api/v1`. A terrain upload has its own body limit (`terrain_limit`),
/// which its extractor names in a 413.
fn v1_routes(terrain_limit: usize) -> Router<AppState> {
    Router::new()
        .route(
            "/libraries",
            get(api::libraries::list).post(api::libraries::create),
        )
        .route("/libraries/{id}", get(api::libraries::get))
        .route("/jobs", get(api::jobs::list).post(api::jobs::create))
        .route("/jobs/{id}", get(api::jobs::get))
        .route("/audit", get(api::audit::list))
        .route(
            "/terrains",
            axum::routing::post(api::terrains::create).layer::<_, std::convert::Infallible>(
                ServiceBuilder::new()
                    .layer(DefaultBodyLimit::max(terrain_limit))
                    .layer(Extension(extract::BodyLimit(terrain_limit))),
            ),
        )
        .route("/terrains/{id}", get(api::terrains::get))
        .route("/terrains/{id}/elevation", get(api::terrains::elevation))
        .route("/plan", get(api::plan::list).post(api::plan::create))
        .route("/plan/{id}", get(api::plan::get).delete(api::plan::cancel))
        .route("/plan/{id}/events", get(api::plan::events))
        .route("/validate", axum::routing::post(api::validate::validate))
        .route("/stages", get(api::stages::list))
        .route(
            "/jobs/{id}/sessions",
            get(api::sessions::list_for_job).post(api::sessions::create_for_job),
        )
        .route(
            "/sessions",
            get(api::sessions::list).post(api::sessions::create),
        )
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
        .merge(accepted_routes())
        .route("/sessions/{id}/events", get(api::sessions::events))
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
