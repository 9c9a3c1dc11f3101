//! Bearer keys and roles.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::json;
use server::config::{ApiKeys, ConfigError, Role};
use server::serve::ServeError;

#[tokio::test]
async fn roles_decide_what_a_key_may_do() {
    let app = spawn_with_roles().await;
    let anon = app.with_key(None);
    let bad = app.with_key(Some("not-a-key-at-all-0000"));
    let viewer = app.with_key(Some(VIEWER));
    let operator = app.with_key(Some(OPERATOR));
    let admin = app.with_key(Some(ADMIN));

    // Public routes need no key (and ignore a bad one).
    for path in [
        "/healthz",
        "/readyz",
        "/",
        "/api/v1/openapi.json",
        "/api/v1/docs/",
    ] {
        assert_eq!(anon.get(path).await.status, StatusCode::OK, "{path}");
        assert_eq!(bad.get(path).await.status, StatusCode::OK, "{path}");
    }
    // Everything else does.
    let r = anon.get("/api/v1/jobs").await;
    assert_problem(&r, StatusCode::UNAUTHORIZED, "unauthorized");
    assert_eq!(r.headers["www-authenticate"], "Bearer");
    let r = bad.get("/api/v1/jobs").await;
    assert_problem(&r, StatusCode::UNAUTHORIZED, "unauthorized");
    let r = anon.post("/api/v1/jobs", &json!({})).await;
    assert_problem(&r, StatusCode::UNAUTHORIZED, "unauthorized");

    // Viewers read and validate.
    assert_eq!(viewer.get("/api/v1/jobs").await.status, StatusCode::OK);
    assert_eq!(viewer.get("/api/v1/libraries").await.status, StatusCode::OK);
    assert_eq!(viewer.get("/api/v1/plan").await.status, StatusCode::OK);
    let r = viewer
        .post(
            "/api/v1/validate",
            &json!({"domain": rover_domain(), "problem": rover_problem("p01"),
                    "plan": read("tests/pddl/rover-comm/p01.plan")}),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let r = viewer
        .post("/api/v1/plan", &json!({"domain": "", "problem": ""}))
        .await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    assert_eq!(r.body["details"]["required"], "operator");
    assert_eq!(r.body["details"]["role"], "viewer");
    let r = viewer
        .delete("/api/v1/plan/01a26c46-685a-76c1-a992-d2c63a9baa01")
        .await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");

    // Libraries are for admins.
    let lib = ce4_library("ce4");
    let r = viewer.post("/api/v1/libraries", &lib).await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    let r = operator.post("/api/v1/libraries", &lib).await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    assert_eq!(r.body["details"]["required"], "admin");
    assert_eq!(
        admin.post("/api/v1/libraries", &lib).await.status,
        StatusCode::CREATED
    );

    // Operators create jobs and planning runs; admins may too.
    let job = json!({"library": {"name": "ce4", "version": "1"}, "scenario": ce4_scenario()});
    assert_eq!(
        operator.post("/api/v1/jobs", &job).await.status,
        StatusCode::CREATED
    );
    assert_eq!(
        admin.post("/api/v1/jobs", &job).await.status,
        StatusCode::CREATED
    );
    let r = viewer.post("/api/v1/jobs", &job).await;
    assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    let id = operator
        .submit(&rover_domain(), &rover_problem("p01"), json!({}))
        .await;
    assert_eq!(
        viewer.get(&format!("/api/v1/plan/{id}")).await.status,
        StatusCode::OK
    );
    // Another scheme is no key.
    let r = app
        .client
        .get(format!("{}/api/v1/jobs", app.base))
        .header("authorization", format!("Basic {VIEWER}"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    app.stop().await;
}

#[tokio::test]
async fn without_keys_only_loopback() {
    // No keys: every request is allowed...
    let app = spawn_app().await;
    assert_eq!(
        app.post("/api/v1/libraries", &ce4_library("a"))
            .await
            .status,
        StatusCode::CREATED
    );
    app.stop().await;
    // ...and a non-loopback address is refused at start.
    let dir = tempfile::tempdir().unwrap();
    let mut config = test_config(dir.path().join("x.db"));
    config.listen = "0.0.0.0:0".parse().unwrap();
    match server::Server::start(config.clone()).await {
        Err(ServeError::Config(ConfigError::OpenWithoutKeys(_))) => {}
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("an open server without keys must not start"),
    }
    // (With keys the same address is accepted: `Config::check`, tested in the crate; not
    // bound here, so that tests listen on loopback only.)
    config.keys = ApiKeys::none().with(ADMIN, Role::Admin);
    assert!(config.check().is_ok());
}
