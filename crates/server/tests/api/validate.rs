//! `POST /api/v1/validate`.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::json;

#[tokio::test]
async fn valid_invalid_and_unreadable_plans() {
    let app = spawn_app().await;
    let body = |plan: String| json!({"domain": rover_domain(), "problem": rover_problem("p01"), "plan": plan});
    let r = app
        .post(
            "/api/v1/validate",
            &body(read("tests/pddl/rover-comm/p01.plan")),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["valid"], true);
    assert_eq!(r.body["value"], 86.001);
    assert!(r.body["failure"].is_null());
    let r = app
        .post(
            "/api/v1/validate",
            &body(read("tests/pddl/rover-comm/p01-before-window.plan")),
        )
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    assert_eq!(r.body["valid"], false);
    assert!(r.body["value"].is_null());
    let f = &r.body["failure"];
    assert_eq!(f["kind"], "invariant_violated");
    assert_eq!(f["plan_step"], 3);
    assert_eq!(f["action"], "(downlink yutu2)");
    assert!(
        f["message"]
            .as_str()
            .unwrap()
            .contains("communication_accessible")
    );
    // Plan text that does not parse: file:line:column against plan.txt.
    let r = app
        .post(
            "/api/v1/validate",
            &body("0.000: (move yutu2 s1 s2) [20.000]\n1.0 (oops".into()),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pddl");
    let d = &r.body["details"]["diagnostics"][0];
    assert_eq!(
        (d["file"].as_str(), d["line"].as_u64()),
        (Some("plan.txt"), Some(2))
    );
    let r = app
        .post(
            "/api/v1/validate",
            &json!({"domain": rover_domain(), "problem": rover_problem("p01"), "plan": "", "tolerance": 0}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_tolerance");
    let r = app
        .post(
            "/api/v1/validate",
            &json!({"domain": "(define", "problem": "", "plan": ""}),
        )
        .await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pddl");
    assert_eq!(r.body["details"]["diagnostics"][0]["file"], "domain.pddl");
    app.stop().await;
}
