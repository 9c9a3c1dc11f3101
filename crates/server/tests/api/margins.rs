//! `GET /api/v1/sessions/{id}/iterations/{n}/margins`: the CE-4 plan's margins are what the
//! core computes, deterministic for one seed, 1 at spread 0; parameters out of range are 422
//! naming the parameter.

use crate::helpers::*;
use crate::sessions::{ce4_session, drive};
use reqwest::StatusCode;
use std::time::Duration;

#[tokio::test]
async fn the_ce4_margins_are_deterministic_and_checked() {
    let app = spawn_app().await;
    let id = ce4_session(&app).await;
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let n = s["iteration"].as_i64().unwrap();
    let base = format!("/api/v1/sessions/{id}/iterations/{n}/margins");

    let a = app
        .get(&format!("{base}?samples=2000&seed=5&spread=2"))
        .await;
    assert_eq!(a.status, StatusCode::OK, "{}", a.text);
    let b = app
        .get(&format!("{base}?samples=2000&seed=5&spread=2"))
        .await;
    assert_eq!(a.body, b.body);
    assert_eq!(a.body["samples"], 2000);
    assert_eq!(a.body["seed"], 5);
    let p = a.body["p_success"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p));
    let timeline = app
        .get(&format!("/api/v1/sessions/{id}/iterations/{n}/timeline"))
        .await;
    let ids: Vec<&str> = timeline.body["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["id"].as_str().unwrap())
        .collect();
    let mids: Vec<&str> = a.body["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, mids);
    for b in a.body["behaviors"].as_array().unwrap() {
        for k in ["p_window_miss", "p_energy_floor"] {
            assert!((0.0..=1.0).contains(&b[k].as_f64().unwrap()), "{b}");
        }
        assert!(b.get("slack_s").is_some(), "{b}");
    }

    // Defaults, and spread 0: the plan itself.
    let d = app.get(&base).await;
    assert_eq!(d.status, StatusCode::OK, "{}", d.text);
    assert_eq!(d.body["samples"], 10000);
    assert_eq!(d.body["seed"], 1);
    let z = app.get(&format!("{base}?samples=100&spread=0")).await;
    assert_eq!(z.body["p_success"], 1.0, "{}", z.text);

    // Out of range: 422 naming the parameter; malformed: 400.
    for (q, name) in [
        ("samples=0", "samples"),
        ("samples=100001", "samples"),
        ("spread=10.5", "spread"),
        ("spread=-1", "spread"),
    ] {
        let r = app.get(&format!("{base}?{q}")).await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_query");
        assert!(
            r.body["message"].as_str().unwrap().starts_with(name),
            "{}",
            r.text
        );
    }
    let r = app.get(&format!("{base}?samples=many")).await;
    assert_eq!(r.status, StatusCode::BAD_REQUEST, "{}", r.text);
    let r = app
        .get(&format!("/api/v1/sessions/{id}/iterations/99/margins"))
        .await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    app.stop().await;
}
