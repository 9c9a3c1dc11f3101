//! The checked-in `api/openapi.yaml` is what the code generates, and is what is served.

use crate::helpers::*;
use utoipa::OpenApi;

#[test]
fn checked_in_openapi_is_current() {
    let generated = server::openapi::yaml().unwrap();
    let path = root().join("api/openapi.yaml");
    if std::env::var_os("HPOM_UPDATE_OPENAPI").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "api/openapi.yaml is not current: run `HPOM_UPDATE_OPENAPI=1 cargo test -p server \
         --test api openapi` and commit the file"
    );
}

#[tokio::test]
async fn served_description_is_the_generated_one() {
    let app = spawn_app().await;
    let served = app.get("/api/v1/openapi.json").await.body;
    let generated: serde_json::Value =
        serde_json::from_str(&server::openapi::ApiDoc::openapi().to_json().unwrap()).unwrap();
    assert_eq!(served, generated);
    // Every route of the router is described.
    for path in [
        "/healthz",
        "/readyz",
        "/api/v1/libraries",
        "/api/v1/libraries/{id}",
        "/api/v1/jobs",
        "/api/v1/jobs/{id}",
        "/api/v1/plan",
        "/api/v1/plan/{id}",
        "/api/v1/plan/{id}/events",
        "/api/v1/validate",
        "/api/v1/jobs/{id}/sessions",
        "/api/v1/sessions",
        "/api/v1/sessions/{id}",
        "/api/v1/sessions/{id}/actions",
        "/api/v1/sessions/{id}/compare",
        "/api/v1/sessions/{id}/iterations",
        "/api/v1/sessions/{id}/iterations/{n}",
        "/api/v1/sessions/{id}/iterations/{n}/{artifact}",
        "/api/v1/sessions/{id}/iterations/{n}/timeline",
        "/api/v1/sessions/{id}/iterations/{n}/margins",
        "/api/v1/sessions/{id}/iterations/{n}/diff",
        "/api/v1/sessions/{id}/signoff",
        "/api/v1/sessions/{id}/telemetry",
        "/api/v1/sessions/{id}/reconciliation",
        "/api/v1/sessions/{id}/commands",
        "/api/v1/sessions/{id}/commands.csv",
        "/api/v1/sessions/{id}/events",
    ] {
        assert!(served["paths"][path].is_object(), "{path} is not described");
    }
    assert!(served["components"]["securitySchemes"]["bearer"].is_object());
    // Operation ids are unique (clients are generated from them).
    let mut ids: Vec<&str> = served["paths"]
        .as_object()
        .unwrap()
        .values()
        .flat_map(|p| p.as_object().unwrap().values())
        .filter_map(|op| op["operationId"].as_str())
        .collect();
    let n = ids.len();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), n, "duplicate operation ids");
    assert!(n >= 30, "{n} operations");
    app.stop().await;
}
