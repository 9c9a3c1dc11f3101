//! Every kind of bad input gets the one JSON error shape, never a 5xx or bare text.

use crate::helpers::*;
use reqwest::{Method, StatusCode};
use serde_json::json;

#[tokio::test]
async fn malformed_and_mistyped_bodies() {
    let app = spawn_app().await;
    for path in [
        "/api/v1/jobs",
        "/api/v1/libraries",
        "/api/v1/plan",
        "/api/v1/validate",
    ] {
        let r = app
            .post_raw(path, "application/json", b"{\"a\": ".to_vec())
            .await;
        assert_problem(&r, StatusCode::BAD_REQUEST, "malformed_json");
        assert_eq!(r.body["details"]["line"], 1);
        let r = app
            .post_raw(path, "application/json", b"{} trailing".to_vec())
            .await;
        assert_problem(&r, StatusCode::BAD_REQUEST, "malformed_json");
        let r = app.post_raw(path, "application/json", Vec::new()).await;
        assert_problem(&r, StatusCode::BAD_REQUEST, "malformed_json");
        let r = app.post_raw(path, "text/plain", b"{}".to_vec()).await;
        assert_problem(
            &r,
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
        );
        let r = app
            .post_raw(path, "application/json", vec![0xff, 0xfe])
            .await;
        assert_eq!(r.status, StatusCode::BAD_REQUEST, "{}", r.text);
    }
    // Wrong types name the field by its JSON pointer.
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": 5, "version": "1"}, "scenario": {}}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    assert_eq!(r.body["details"]["errors"][0]["path"], "/library/name");
    let r = app.post("/api/v1/jobs", &json!({"scenario": {}})).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    assert!(r.text.contains("library"), "{}", r.text);
    let r = app.post("/api/v1/jobs", &json!([1, 2])).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": "x", "problem": "y", "limits": {"timeout_seconds": "soon"}}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    assert_eq!(
        r.body["details"]["errors"][0]["path"],
        "/limits/timeout_seconds"
    );
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": "x", "problem": "y", "extra": 1}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    app.stop().await;
}

#[tokio::test]
async fn bodies_over_the_limit_get_413() {
    let app = spawn_app().await;
    // 2 MiB of valid JSON plus a little: refused before it is parsed.
    let big = format!("{{\"scenario\": \"{}\"}}", "x".repeat(2 * 1024 * 1024));
    for path in ["/api/v1/jobs", "/api/v1/plan", "/api/v1/libraries"] {
        let r = app
            .post_raw(path, "application/json", big.clone().into_bytes())
            .await;
        assert_problem(&r, StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large");
        assert_eq!(r.body["details"]["limit"], 2 * 1024 * 1024);
    }
    // Just under the limit is read (and then judged on its content).
    let ok = format!(
        "{{\"domain\": \"{}\", \"problem\": \"\"}}",
        " ".repeat(2 * 1024 * 1024 - 100)
    );
    let r = app
        .post_raw("/api/v1/plan", "application/json", ok.into_bytes())
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pddl");
    // A smaller configured limit applies too.
    let small = spawn_with(|c| c.body_limit = 4096).await;
    let r = small
        .post_raw("/api/v1/jobs", "application/json", vec![b' '; 5000])
        .await;
    assert_problem(&r, StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large");
    small.stop().await;
    app.stop().await;
}

#[tokio::test]
async fn ids_routes_methods_and_queries() {
    let app = spawn_app().await;
    let unknown = "01a26c46-685a-76c1-a992-d2c63a9baa01";
    for base in ["/api/v1/jobs", "/api/v1/libraries", "/api/v1/plan"] {
        let r = app.get(&format!("{base}/not-a-uuid")).await;
        assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_id");
        assert_eq!(r.body["details"]["value"], "not-a-uuid");
        let r = app.get(&format!("{base}/{unknown}")).await;
        assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
        for q in ["limit=0", "limit=201", "limit=abc", "before=xyz"] {
            let r = app.get(&format!("{base}?{q}")).await;
            assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_query");
        }
    }
    let r = app.delete(&format!("/api/v1/plan/{unknown}")).await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    let r = app.delete("/api/v1/plan/12").await;
    assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_id");
    let r = app.get(&format!("/api/v1/plan/{unknown}/events")).await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    let r = app.get("/api/v1/nothing/here").await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    let r = app.get("/nothing").await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    let r = app.call(Method::PUT, "/api/v1/jobs", None).await;
    assert_problem(&r, StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed");
    let r = app.call(Method::PATCH, "/healthz", None).await;
    assert_problem(&r, StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed");
    let r = app.delete("/api/v1/jobs").await;
    assert_problem(&r, StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed");
    app.stop().await;
}

/// Text with a NUL character, which PostgreSQL cannot store, is a 422 on both backends (not a
/// database error), naming where it is.
#[tokio::test]
async fn nul_characters_are_refused_where_they_are() {
    let app = spawn_app().await;
    let r = app
        .post("/api/v1/libraries?version=1%00x", &ce4_library("yutu2"))
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_query");
    assert!(r.text.contains("?version"), "{}", r.text);
    create_library(&app, "yutu2", "1").await;
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "yutu2", "version": "1"}, "name": "a\u{0}b",
                    "scenario": ce4_scenario()}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    assert!(r.text.contains("/name"), "{}", r.text);
    let r = app
        .post(
            "/api/v1/plan",
            &json!({"domain": format!("{}\n; \u{0}", rover_domain()),
                    "problem": rover_problem("p01")}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pddl");
    assert!(r.text.contains("/domain"), "{}", r.text);
    // The server still answers.
    assert_eq!(app.get("/readyz").await.status, StatusCode::OK);
}
