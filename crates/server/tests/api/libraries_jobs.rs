//! Libraries and jobs.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::json;

#[tokio::test]
async fn libraries_create_list_get() {
    let app = spawn_app().await;
    let doc = ce4_library("ce4-yutu2");
    let r = app.post("/api/v1/libraries?version=1.0.0", &doc).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let id = r.body["id"].as_str().unwrap().to_string();
    assert_eq!(
        r.headers["location"],
        format!("/api/v1/libraries/{id}").as_str()
    );
    assert_eq!(r.body["body"], doc);
    // The same again: 200, the same id.
    let r = app.post("/api/v1/libraries?version=1.0.0", &doc).await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.body["id"], id.as_str());
    // Other content under the same version: refused.
    let mut other = doc.clone();
    other["description"] = json!("another text");
    let r = app.post("/api/v1/libraries?version=1.0.0", &other).await;
    assert_problem(&r, StatusCode::CONFLICT, "library_version_exists");
    assert_eq!(r.body["details"]["id"], id.as_str());
    let r = app.get(&format!("/api/v1/libraries/{id}")).await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.body["body"], doc);
    // Lists: newest first, by name, paginated.
    for v in ["1.1.0", "1.2.0"] {
        create_library(&app, "ce4-yutu2", v).await;
    }
    create_library(&app, "other", "1").await;
    let r = app.get("/api/v1/libraries?name=ce4-yutu2&limit=2").await;
    assert_eq!(r.status, StatusCode::OK);
    let versions: Vec<_> = r.body["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["version"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(versions, ["1.2.0", "1.1.0"]);
    assert!(r.body["items"][0].get("body").is_none());
    let next = r.body["next"].as_str().unwrap().to_string();
    let r = app
        .get(&format!(
            "/api/v1/libraries?name=ce4-yutu2&limit=2&before={next}"
        ))
        .await;
    assert_eq!(r.body["items"].as_array().unwrap().len(), 1);
    assert!(r.body["next"].is_null());
    assert_eq!(
        app.get("/api/v1/libraries").await.body["items"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    app.stop().await;
}

#[tokio::test]
async fn library_documents_need_a_name_and_a_version() {
    let app = spawn_app().await;
    let mut no_name = ce4_library("x");
    no_name.as_object_mut().unwrap().remove("name");
    let mut bad_name = ce4_library("x");
    bad_name["name"] = json!(1);
    for doc in [
        json!([]),
        json!("x"),
        json!({"version": "1"}),
        no_name,
        bad_name,
    ] {
        let r = app.post("/api/v1/libraries", &doc).await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_library");
        assert!(
            r.body["details"]["errors"][0]["path"].is_string(),
            "{}",
            r.text
        );
    }
    for q in ["version=", &format!("version={}", "v".repeat(101))] {
        let r = app
            .post(&format!("/api/v1/libraries?{q}"), &ce4_library("x"))
            .await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_query");
    }
    app.stop().await;
}

#[tokio::test]
async fn jobs_create_list_get() {
    let app = spawn_app().await;
    let lib = create_library(&app, "ce4", "1").await;
    let scenario = ce4_scenario();
    let mut ids = Vec::new();
    for i in 0..5 {
        let r = app
            .post(
                "/api/v1/jobs",
                &json!({"library": {"name": "ce4", "version": "1"}, "name": format!("day {i}"),
                        "scenario": scenario, "limits": {"timeout_seconds": 30}}),
            )
            .await;
        assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
        assert_eq!(r.body["library"]["id"], lib.as_str());
        assert_eq!(r.body["limits"]["timeout_seconds"], 30.0);
        assert_eq!(r.body["limits"]["memory_mib"], 1024);
        let id = r.body["id"].as_str().unwrap().to_string();
        assert_eq!(r.headers["location"], format!("/api/v1/jobs/{id}").as_str());
        ids.push(id);
    }
    let r = app.get(&format!("/api/v1/jobs/{}", ids[0])).await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.body["scenario"], scenario);
    assert_eq!(r.body["name"], "day 0");
    // Pages of two, newest first, until `next` is null.
    let mut seen = Vec::new();
    let mut next: Option<String> = None;
    loop {
        let q = match &next {
            Some(n) => format!("?limit=2&before={n}"),
            None => "?limit=2".to_string(),
        };
        let r = app.get(&format!("/api/v1/jobs{q}")).await;
        assert_eq!(r.status, StatusCode::OK);
        for j in r.body["items"].as_array().unwrap() {
            seen.push(j["id"].as_str().unwrap().to_string());
        }
        match r.body["next"].as_str() {
            Some(n) => next = Some(n.to_string()),
            None => break,
        }
    }
    ids.reverse();
    assert_eq!(seen, ids);
    app.stop().await;
}

#[tokio::test]
async fn job_content_is_checked() {
    let app = spawn_app().await;
    create_library(&app, "ce4", "1").await;
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "ce4", "version": "2"}, "scenario": {}}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "unknown_library");
    assert_eq!(r.body["details"]["errors"][0]["path"], "/library");
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "ce4", "version": "1"}, "scenario": [1]}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    assert_eq!(r.body["details"]["errors"][0]["path"], "/scenario");
    for (limits, path) in [
        (json!({"timeout_seconds": 0}), "/limits/timeout_seconds"),
        (json!({"timeout_seconds": -1}), "/limits/timeout_seconds"),
        (
            json!({"timeout_seconds": 100000}),
            "/limits/timeout_seconds",
        ),
        (json!({"memory_mib": 1}), "/limits/memory_mib"),
    ] {
        let r = app
            .post(
                "/api/v1/jobs",
                &json!({"library": {"name": "ce4", "version": "1"}, "scenario": {}, "limits": limits}),
            )
            .await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_limits");
        assert_eq!(r.body["details"]["errors"][0]["path"], path);
    }
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "ce4", "version": "1"}, "scenario": {},
                    "limits": {"memory_mib": -5}}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_body");
    // A scenario the HPOM core refuses: 422 with paths under /scenario.
    let r = app
        .post(
            "/api/v1/jobs",
            &json!({"library": {"name": "ce4", "version": "1"}, "scenario": {}}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_scenario");
    assert!(
        r.body["details"]["errors"][0]["path"]
            .as_str()
            .unwrap()
            .starts_with("/scenario"),
        "{}",
        r.text
    );
    app.stop().await;
}

/// The document limits are the server's configuration (`hpom serve --max-expression-bytes`
/// and the others): a server with lowered ones refuses, naming the limit, the CE-4 library
/// and scenario that one with the defaults stores; documents stored before still load.
#[tokio::test]
async fn lowered_document_limits_refuse_what_the_defaults_accept() {
    let (_dir, db) = fresh_db().await;
    let roomy = spawn_on(&db, |_| {}).await;
    create_library(&roomy, "ce4", "1").await;
    let job = json!({"library": {"name": "ce4", "version": "1"}, "scenario": ce4_scenario()});
    let r = roomy.post("/api/v1/jobs", &job).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    roomy.stop().await;

    let app = spawn_on(&db, |c| {
        // The CE-4 library's longest expression has 95 bytes; its scenario plans 11
        // operations.
        c.document_limits.expression.max_bytes = 64;
        c.document_limits.max_scenario_operations = 4;
    })
    .await;
    let r = app
        .post("/api/v1/libraries?version=2", &ce4_library("ce4"))
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_library");
    assert!(r.text.contains("max_expression_bytes = 64"), "{}", r.text);
    // A new job over the library stored under the defaults: the library still loads (a
    // stored document is read within limits no stricter than the defaults), the scenario is
    // over the lowered limit.
    let r = app.post("/api/v1/jobs", &job).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_scenario");
    assert!(r.text.contains("max_scenario_operations = 4"), "{}", r.text);
    app.stop().await;
}
