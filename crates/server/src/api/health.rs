//! Liveness, readiness, and the page at `/`.

use crate::error::ApiError;
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::response::Html;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The answer of `/healthz` and `/readyz`.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// `ok` (alive) or `ready` (the database answers).
    pub status: String,
    /// The server's version.
    pub version: String,
    /// Planning runs waiting for a solver (readiness only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub queued: Option<usize>,
    /// Planning runs being solved (readiness only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub running: Option<usize>,
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", operation_id = "healthz", tag = "health",
    responses((status = 200, description = "The server is alive", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        queued: None,
        running: None,
    })
}

/// Readiness: the database answers.
#[utoipa::path(get, path = "/readyz", operation_id = "readyz", tag = "health",
    responses(
        (status = 200, description = "Ready to serve", body = Health),
        (status = 503, description = "The database does not answer", body = crate::error::Problem),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    state.store.ping().await.map_err(|e| {
        tracing::warn!(error = %e, "readiness check failed");
        ApiError::Unavailable {
            code: "not_ready",
            message: "the database does not answer".into(),
        }
    })?;
    let (queued, running) = state.planner.load();
    Ok(Json(Health {
        status: "ready".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        queued: Some(queued),
        running: Some(running),
    }))
}

const INDEX: &str = r#"<!doctype html>
<html lang="en">
<head><meta charset="utf-8"><title>hpom</title>
<style>body{font:16px/1.5 system-ui,sans-serif;max-width:40em;margin:3em auto;padding:0 1em}</style>
</head>
<body>
<h1>hpom</h1>
<p>The planning service for teleoperated planetary rovers is running.</p>
<p>The operator console is not here yet: it arrives together with the sessions API (the
human-in-the-loop state machine). Until then, use the HTTP API:</p>
<ul>
<li><a href="/api/v1/docs/">API documentation</a> (works offline)</li>
<li><a href="/api/v1/openapi.json">OpenAPI description</a></li>
<li><a href="/healthz">/healthz</a> and <a href="/readyz">/readyz</a></li>
</ul>
</body>
</html>
"#;

/// The page at `/`: says where the console will be and links the API docs.
pub async fn index() -> Html<&'static str> {
    Html(INDEX)
}
