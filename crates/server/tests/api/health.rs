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

/// The PostgreSQL run of this suite (`tests/api_postgres`) is built only when
/// `HPOM_TEST_POSTGRES` names a server; say when it is not, and fail when CI requires it.
#[test]
fn the_postgres_suite_is_built_when_a_server_is_given() {
    let configured = std::env::var_os("HPOM_TEST_POSTGRES").is_some_and(|v| !v.is_empty());
    let required = std::env::var("HPOM_REQUIRE_POSTGRES").is_ok_and(|v| v == "1");
    if !configured {
        assert!(
            !required,
            "HPOM_REQUIRE_POSTGRES=1 but HPOM_TEST_POSTGRES is not set"
        );
        eprintln!(
            "note: the API suite on PostgreSQL is skipped; start a server with \
             `eval \"$(.ci/postgres start)\"` to run it"
        );
    }
}

/// `tests/api_postgres` includes every test file of this suite but those it says it leaves
/// out, so that a new file cannot silently run on SQLite only.
#[test]
fn the_postgres_suite_has_every_test_file() {
    let modules = |rel: &str| -> Vec<String> {
        read(rel)
            .lines()
            .filter_map(|l| l.strip_prefix("mod "))
            .map(|m| m.trim_end_matches(';').to_string())
            .collect()
    };
    let here = modules("crates/server/tests/api/main.rs");
    let there = modules("crates/server/tests/api_postgres/main.rs");
    let doc = read("crates/server/tests/api_postgres/main.rs");
    for m in &here {
        assert!(
            there.contains(m) || doc.contains(&format!("`{m}`")),
            "tests/api_postgres/main.rs neither includes nor names `{m}`"
        );
    }
}
