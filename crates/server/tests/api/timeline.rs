//! `GET /api/v1/sessions/{id}/iterations/{n}/timeline`: the CE-4 day in time — its two
//! windows, the fine plan's behaviors with exactly the fields of `hpom run --format json`
//! (plus instructions and the coarse span), the charge over time, the floor and thresholds;
//! 404s like the other iteration routes.

use crate::helpers::*;
use crate::sessions::{ce4_session, drive};
use reqwest::StatusCode;
use serde_json::Value;
use std::collections::BTreeSet;
use std::time::Duration;

const ISO_MS: fn(&str) -> bool = |s| {
    s.len() == 24
        && s.ends_with('Z')
        && s.as_bytes()[10] == b'T'
        && s.as_bytes()[19] == b'.'
        && humantime::parse_rfc3339(s).is_ok()
};

fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object().unwrap().keys().cloned().collect()
}

/// What `hpom run --format json` prints for the CE-4 scenario.
fn hpom_run_ce4() -> Value {
    let (compiled, scenario) = hpom::load(
        &read("tests/scenarios/ce4-yutu2/library.json"),
        &read("tests/scenarios/ce4-yutu2/scenario.json"),
        &hpom::Registry::builtin(),
    )
    .unwrap();
    let session = hpom::run_with_budget(&compiled, &scenario, &hpom::Registry::builtin()).unwrap();
    let job = hpom::expand::job_of(&compiled.library, &scenario);
    serde_json::to_value(hpom::output(&job, &session)).unwrap()
}

#[tokio::test]
async fn the_ce4_timeline_has_windows_behaviors_energy_and_coarse_spans() {
    let app = spawn_app().await;
    let id = ce4_session(&app).await;
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let n = s["iteration"].as_i64().unwrap();
    let r = app
        .get(&format!("/api/v1/sessions/{id}/iterations/{n}/timeline"))
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text);
    let t = &r.body;
    assert_eq!(t["start"], "2019-12-23T22:31:50.000Z");
    let windows = t["windows"].as_array().unwrap();
    assert_eq!(windows.len(), 2, "{}", t["windows"]);
    assert_eq!(windows[0]["index"], 0);
    assert_eq!(windows[1]["index"], 1);
    assert_eq!(windows[0]["start"], "2019-12-23T22:31:50.000Z");
    assert_eq!(windows[1]["end"], "2019-12-25T12:57:44.000Z");
    assert!(t["floor"].as_f64().unwrap() > 0.0);

    // Each behavior: exactly the run output's fields, plus instructions and coarse.
    let run = hpom_run_ce4();
    let run_behaviors = run["behaviors"].as_array().unwrap();
    let behaviors = t["behaviors"].as_array().unwrap();
    assert_eq!(behaviors.len(), run_behaviors.len());
    assert!(
        behaviors.iter().any(|b| b["inserted"] == true),
        "a charge is inserted"
    );
    for (b, rb) in behaviors.iter().zip(run_behaviors) {
        // A move carries its path's figures too; the run output's behavior has them alike.
        let mut expected = keys(rb);
        expected.insert("instructions".into());
        // A fed-back coarse plan has the inserted behaviors of the iteration before too.
        if b["inserted"] == false || b.get("coarse").is_some() {
            expected.insert("coarse".into());
        }
        assert_eq!(keys(b), expected, "{b}");
        let mut stripped = b.clone();
        stripped.as_object_mut().unwrap().remove("instructions");
        stripped.as_object_mut().unwrap().remove("coarse");
        assert_eq!(&stripped, rb, "the service's fine plan is hpom run's");
        assert!(ISO_MS(b["start"].as_str().unwrap()) && ISO_MS(b["end"].as_str().unwrap()));
        let ins = b["instructions"].as_array().unwrap();
        assert!(!ins.is_empty(), "{b}");
        for i in ins {
            assert_eq!(
                keys(i),
                ["end", "name", "params", "start"].map(String::from).into()
            );
            assert!(i["start"].as_str() >= b["start"].as_str());
            assert!(i["end"].as_str() <= b["end"].as_str());
        }
        if let Some(c) = b.get("coarse") {
            assert!(ISO_MS(c["start"].as_str().unwrap()) && ISO_MS(c["end"].as_str().unwrap()));
        }
    }
    // Every accepted command is one of the timeline's instructions (the dictionary leaves
    // out what the ground does: delays, computations, the relay's set-up).
    let cmds = app.get(&format!("/api/v1/sessions/{id}/commands")).await;
    let instructions: BTreeSet<(String, String, String)> = behaviors
        .iter()
        .flat_map(|b| {
            b["instructions"].as_array().unwrap().iter().map(move |i| {
                (
                    b["id"].as_str().unwrap().to_string(),
                    i["name"].as_str().unwrap().to_string(),
                    i["start"].as_str().unwrap().to_string(),
                )
            })
        })
        .collect();
    let commands = cmds.body["commands"].as_array().unwrap();
    assert!(!commands.is_empty() && commands.len() <= instructions.len());
    for c in commands {
        let key = (
            c["behavior_id"].as_str().unwrap().to_string(),
            c["name"].as_str().unwrap().to_string(),
            c["start"].as_str().unwrap().to_string(),
        );
        assert!(instructions.contains(&key), "{c}");
    }

    // Energy: in time order, from the first behavior's start charge, ending at the last's end.
    let energy = t["energy"].as_array().unwrap();
    assert!(energy.len() > 2 * behaviors.len(), "{}", energy.len());
    assert!(
        energy
            .windows(2)
            .all(|w| w[0]["t"].as_str() < w[1]["t"].as_str())
    );
    assert!(energy.iter().all(|p| ISO_MS(p["t"].as_str().unwrap())));
    assert_eq!(energy[0]["t"], behaviors[0]["start"]);
    assert_eq!(energy[0]["energy"], behaviors[0]["energy_start"]);
    let last = behaviors.last().unwrap();
    assert_eq!(energy.last().unwrap()["t"], last["end"]);
    assert_eq!(energy.last().unwrap()["energy"], last["energy_end"]);
    for th in t["thresholds"].as_array().unwrap() {
        assert!(behaviors.iter().any(|b| b["id"] == th["id"]), "{th}");
        assert!(th["energy"].as_f64().is_some());
    }

    // An earlier iteration has its own plan; 404s like the other iteration routes.
    let first = app
        .get(&format!("/api/v1/sessions/{id}/iterations/1/timeline"))
        .await;
    assert_eq!(first.status, StatusCode::OK, "{}", first.text);
    let r = app
        .get(&format!("/api/v1/sessions/{id}/iterations/99/timeline"))
        .await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    let r = app
        .get("/api/v1/sessions/0190a5a0-0000-7000-8000-000000000000/iterations/1/timeline")
        .await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    let r = app.get("/api/v1/sessions/nope/iterations/1/timeline").await;
    assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_id");
    app.stop().await;
}

#[tokio::test]
async fn a_session_url_serves_the_console_page() {
    let app = spawn_app().await;
    let root_page = app.get("/").await;
    let r = app
        .get("/sessions/0190a5a0-0000-7000-8000-000000000000")
        .await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.headers["content-type"], "text/html; charset=utf-8");
    assert_eq!(r.text, root_page.text);
    let csp = r.headers["content-security-policy"].to_str().unwrap();
    assert!(
        csp.contains("script-src 'self'") && !csp.contains("unsafe"),
        "{csp}"
    );
    // Every URL the page loads is absolute, so it loads from /sessions/{id} as from /.
    for attr in ["src=\"", "href=\""] {
        for (i, _) in r.text.match_indices(attr) {
            let url = &r.text[i + attr.len()..];
            assert!(
                url.starts_with('/') || url.starts_with('#') || url.starts_with("data:"),
                "a relative URL in the page: {}",
                &url[..url.find('"').unwrap()]
            );
        }
    }
    app.stop().await;
}
