//! The checked-in `api/openapi.yaml` is what the code generates, and is what is served.

use crate::helpers::*;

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
    let generated = server::openapi::document(&test_config(app.db.clone()));
    assert_eq!(served, generated);
    // Every route of the router is described.
    for path in [
        "/healthz",
        "/readyz",
        "/api/v1/libraries",
        "/api/v1/libraries/{id}",
        "/api/v1/jobs",
        "/api/v1/jobs/{id}",
        "/api/v1/terrains",
        "/api/v1/terrains/{id}",
        "/api/v1/terrains/{id}/elevation",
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

/// Every `$ref` of `v` (a JSON pointer into `doc`).
fn refs<'a>(v: &'a serde_json::Value, out: &mut Vec<&'a str>) {
    match v {
        serde_json::Value::Object(m) => {
            if let Some(r) = m.get("$ref").and_then(|r| r.as_str()) {
                out.push(r);
            }
            m.values().for_each(|x| refs(x, out));
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| refs(x, out)),
        _ => {}
    }
}

#[test]
fn the_description_is_whole_and_follows_its_conventions() {
    let doc = server::openapi::document(&server::Config::new("x.db"));
    // Every reference resolves (the embedded HPOM schemas included).
    let mut all = Vec::new();
    refs(&doc, &mut all);
    assert!(all.len() > 50, "{} references", all.len());
    for r in all {
        let pointer = r.strip_prefix('#').unwrap_or(r);
        assert!(doc.pointer(pointer).is_some(), "{r} does not resolve");
    }
    // The responses every operation of its shape has; parameters are never nullable; the
    // links go from producers to reads with the id.
    let mut links = 0;
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let responses = op["responses"].as_object().unwrap();
            let has = |s: &str| responses.contains_key(s);
            if op["security"].as_array().is_some_and(|s| !s.is_empty()) {
                assert!(has("401") && has("403"), "{method} {path}");
            }
            if op.get("requestBody").is_some() {
                assert!(has("400") && has("413") && has("415"), "{method} {path}");
            }
            for p in op["parameters"].as_array().into_iter().flatten() {
                assert!(has("400"), "{method} {path}");
                let t = &p["schema"]["type"];
                assert!(!t.is_array() && t != "null", "{method} {path} {p}");
            }
            for r in responses.values() {
                for (name, link) in r["links"].as_object().into_iter().flatten() {
                    links += 1;
                    assert_eq!(link["operationId"], *name);
                    // The id goes to the path, or (for create_session) to the body.
                    assert!(
                        link["parameters"]["path.id"].is_string()
                            || link["requestBody"]["job_id"].is_string(),
                        "{link}"
                    );
                }
            }
        }
    }
    assert!(links > 40, "{links} links");
    // The planning time limit's maximum is the configured one.
    let mut config = server::Config::new("x.db");
    config.max_plan_seconds = 42.0;
    let doc = server::openapi::document(&config);
    assert_eq!(
        doc["components"]["schemas"]["PlanLimits"]["properties"]["timeout_seconds"]["maximum"],
        42.0
    );
}
