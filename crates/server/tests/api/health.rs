//! Health, readiness, the page at `/`, the docs.

use crate::helpers::*;
use reqwest::StatusCode;

#[tokio::test]
async fn health_and_readiness() {
    let app = spawn_app().await;
    let r = app.get("/healthz").await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.body["status"], "ok");
    let r = app.get("/readyz").await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.body["status"], "ready");
    assert_eq!(r.body["queued"], 0);
    // Every response carries a request id; one sent by the client is kept.
    assert!(r.headers.get("x-request-id").is_some());
    let sent = app
        .client
        .get(format!("{}/healthz", app.base))
        .header("x-request-id", "abc-123")
        .send()
        .await
        .unwrap();
    assert_eq!(sent.headers()["x-request-id"], "abc-123");
    app.stop().await;
}

#[tokio::test]
async fn index_page_and_offline_docs() {
    let app = spawn_app().await;
    let r = app.get("/").await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(r.text.contains("/api/v1/docs/"), "{}", r.text);
    // The Swagger UI is served from the binary (vendored), so it works offline.
    let r = app.get("/api/v1/docs/").await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(r.text.to_lowercase().contains("swagger"), "{}", r.text);
    let r = app.get("/api/v1/docs/swagger-ui-bundle.js").await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(r.text.len() > 100_000);
    let r = app.get("/api/v1/openapi.json").await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(r.body["paths"]["/api/v1/plan"].is_object());
    app.stop().await;
}
