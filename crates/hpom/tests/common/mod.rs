//! What the scenario tests share: loading the CE-4 library, running a scenario, and an
//! independent check of an accepted plan ([`rule_breaks`]) that shares no code with the
//! planner's encoding or with stage 7.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs, dead_code)]

use hpom::Registry;
use serde_json::Value as Json;
use std::path::{Path, PathBuf};

pub fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2")
}

pub fn library_json() -> Json {
    serde_json::from_str(&std::fs::read_to_string(dir().join("library.json")).unwrap()).unwrap()
}

pub fn run_json(scenario: &Json) -> (hpom::RunOutput, hpom::Session) {
    let lib_text = std::fs::read_to_string(dir().join("library.json")).unwrap();
    let registry = Registry::builtin();
    let (lib, sc) = match hpom::load(&lib_text, &scenario.to_string(), &registry) {
        Ok(x) => x,
        Err(e) => panic!("{e}"),
    };
    let session = hpom::run_with_budget(&lib, &sc, &registry).unwrap();
    let job = hpom::expand::job_of(&lib.library, &sc);
    (hpom::output(&job, &session), session)
}

pub fn secs(t: &str) -> f64 {
    hpom::time::Utc::parse(t).unwrap().0
}

/// The rule, read straight from the documents: a behavior kind whose `constraints.bracket`
/// is `open` starts the zone of the window its `window` parameter names, `close` ends it;
/// every behavior the operator planned in a zone, and every behavior with a `window`
/// constraint, lies inside that window ([start, end], end the loss of signal); other
/// link-needing behaviors lie inside some window; the operator's behaviors come in the
/// scenario's order; no charge is below the floor. Returns what breaks it.
pub fn rule_breaks(library: &Json, scenario: &Json, out: &hpom::RunOutput) -> Vec<String> {
    let windows: Vec<(f64, f64)> = scenario["forecasts"]["communication"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| {
            (
                secs(w["start"].as_str().unwrap()),
                secs(w["end"].as_str().unwrap()),
            )
        })
        .collect();
    let (mut breaks, ops) = behavior_breaks(library, &windows, out);
    breaks.extend(idle_breaks(library, out));
    breaks.extend(order_breaks(scenario, &ops));
    breaks
}

/// Each behavior: above the floor and its threshold, inside its window (its own, or the
/// TT&C zone it lies in) or some window if it needs the link. Returns what breaks, and
/// the operator's behavior kinds in plan order.
fn behavior_breaks(
    library: &Json,
    windows: &[(f64, f64)],
    out: &hpom::RunOutput,
) -> (Vec<String>, Vec<String>) {
    let kind = |name: &str| -> Json {
        library["behaviors"]
            .as_array()
            .unwrap()
            .iter()
            .find(|b| b["name"] == name)
            .cloned()
            .unwrap_or(Json::Null)
    };
    let floor = library["rover"]["energy_floor"].as_f64().unwrap();
    let mut breaks = Vec::new();
    let mut zone: Option<usize> = None;
    let mut ops = Vec::new();
    for b in &out.behaviors {
        let k = kind(&b.behavior);
        let c = &k["constraints"];
        let (s, e) = (secs(&b.start), secs(&b.end));
        if b.energy_start < floor - 1e-6 || b.energy_end < floor - 1e-6 {
            breaks.push(format!("{} below the floor", b.id));
        }
        if let Some(t) = c["min_energy_at_start"]
            .as_str()
            .and_then(|t| t.parse::<f64>().ok())
            && b.energy_start < t - 1e-6
        {
            breaks.push(format!(
                "{} starts with {:.3} %, under its threshold {t}",
                b.id, b.energy_start
            ));
        }
        let own = c["window"].as_str().map(|param| {
            let v = serde_json::to_value(&b.params[param]).unwrap();
            v.as_f64().unwrap() as usize
        });
        if b.inserted {
            if c["comm_window"] == true && !windows.iter().any(|w| s >= w.0 && e <= w.1) {
                breaks.push(format!("inserted {} outside every window", b.id));
            }
            continue;
        }
        ops.push(b.behavior.clone());
        let bound = match (c["bracket"].as_str(), own) {
            (Some("open"), Some(w)) => {
                zone = Some(w);
                Some(w)
            }
            (Some("close"), Some(w)) => {
                if zone != Some(w) {
                    breaks.push(format!("{} closes window {w} outside its zone", b.id));
                }
                zone = None;
                Some(w)
            }
            (_, Some(w)) => Some(w),
            (_, None) => zone,
        };
        match bound {
            Some(w) => {
                let (a, z) = windows[w];
                if s < a - 1e-6 || e > z + 1e-6 {
                    breaks.push(format!(
                        "{} '{}' [{}, {}] outside its window {w}",
                        b.id, b.behavior, b.start, b.end
                    ));
                }
            }
            None if c["comm_window"] == true && !windows.iter().any(|w| s >= w.0 && e <= w.1) => {
                breaks.push(format!("{} outside every window", b.id));
            }
            None => {}
        }
    }
    (breaks, ops)
}

/// Idle between behaviors: the charge may change only as fast as the wings at full Sun
/// can fill it or the idle mode can drain it (the floor at both ends is checked above).
fn idle_breaks(library: &Json, out: &hpom::RunOutput) -> Vec<String> {
    let mut breaks = Vec::new();
    let rover = &library["rover"];
    let battery = rover["battery_wh"].as_f64().unwrap();
    let wings: f64 = rover["wings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["area_m2"].as_f64().unwrap() * w["efficiency"].as_f64().unwrap() * 1420.0)
        .sum();
    let idle = rover["modes"][rover["idle_mode"].as_str().unwrap()]
        .as_f64()
        .unwrap();
    for w in out.behaviors.windows(2) {
        let gap = secs(&w[1].start) - secs(&w[0].end);
        if gap < -1e-6 {
            breaks.push(format!("{} overlaps {}", w[0].id, w[1].id));
        }
        let change = w[1].energy_start - w[0].energy_end;
        let (up, down) = (
            gap.max(0.0) / 3600.0 * wings / battery * 100.0,
            gap.max(0.0) / 3600.0 * idle / battery * 100.0,
        );
        if change > up + 0.01 || change < -down - 0.01 {
            breaks.push(format!(
                "idle between {} and {} changes the charge by {change:.3} % in {gap:.0} s",
                w[0].id, w[1].id
            ));
        }
    }
    breaks
}

/// The operator's order: each operation's behavior kind, in the scenario's order.
fn order_breaks(scenario: &Json, ops: &[String]) -> Option<String> {
    let op_kind = |op: &str| match op {
        "ttc_entry" => "enter_ttc",
        "ttc_exit" => "exit_ttc",
        "perception_at" => "perceive",
        "move_to" => "blind_move",
        "exploration_at" => "explore",
        other => panic!("the test knows no operation '{other}'"),
    };
    let want: Vec<&str> = scenario["operations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| op_kind(o["operation"].as_str().unwrap()))
        .collect();
    (ops != want).then(|| format!("order {ops:?}, not the operator's {want:?}"))
}

pub fn validates_every_iteration(session: &hpom::Session) {
    for rec in &session.history {
        let (Some(p), Some(fine)) = (&rec.problem, &rec.fine) else {
            continue;
        };
        let (d, pr) = hpom::construct::verify(p).unwrap();
        let plan = pddl::parse_plan(&fine.plan).unwrap();
        let report = validate::validate(&d, &pr, &plan, &validate::Options::default());
        assert!(
            report.valid,
            "iteration {}: {:?}",
            rec.iteration, report.failure
        );
    }
}
