//! `GET /api/v1/stages`: every stage of a session, in order, for every role.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::json;

#[tokio::test]
async fn the_stages_are_listed_in_order_with_numbers_labels_and_kinds() {
    let app = spawn_app().await;
    let r = app.get("/api/v1/stages").await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let stages = r.body.as_array().unwrap();
    let ids: Vec<&str> = stages.iter().map(|s| s["id"].as_str().unwrap()).collect();
    assert_eq!(
        ids,
        [
            "operation_planning",
            "coarse_behaviors",
            "instruction_generation",
            "instruction_expansion",
            "problem_construction",
            "solving",
            "consistency_analysis",
            "awaiting_revision",
            "accepted",
            "cancelled",
            "failed"
        ]
    );
    assert_eq!(
        stages[0],
        json!({"id": "operation_planning", "number": 1, "label": "Operation planning", "kind": "operator"})
    );
    assert_eq!(
        stages[5],
        json!({"id": "solving", "number": 6, "label": "Solving", "kind": "automatic"})
    );
    for (i, s) in stages.iter().enumerate() {
        let numbered = i < 7;
        assert_eq!(
            s["number"],
            if numbered { json!(i + 1) } else { json!(null) },
            "{s}"
        );
        let automatic = (2..7).contains(&i);
        assert_eq!(
            s["kind"],
            if automatic { "automatic" } else { "operator" },
            "{s}"
        );
        assert!(!s["label"].as_str().unwrap().is_empty(), "{s}");
    }
    assert_eq!(stages[7]["label"], "Awaiting revision");
    app.stop().await;
}

#[tokio::test]
async fn every_role_reads_the_stages() {
    let app = spawn_with_roles().await;
    for key in [VIEWER, OPERATOR, ADMIN] {
        let r = app.with_key(Some(key)).get("/api/v1/stages").await;
        assert_eq!(r.status, StatusCode::OK, "{key}: {}", r.text);
        assert_eq!(r.body.as_array().unwrap().len(), 11);
    }
    let r = app.with_key(None).get("/api/v1/stages").await;
    assert_problem(&r, StatusCode::UNAUTHORIZED, "unauthorized");
    app.stop().await;
}
