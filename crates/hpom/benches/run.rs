//! Times a whole session (`hpom run`) on the CE-4 case and on generated traverses of about
//! 10, 100 and 1 000 behaviors, inside one window and over daily windows with TT&C
//! brackets (about 100 and 1 000 behaviors with the charges): `cargo bench -p hpom`.
//!
//! The generated scenarios use the CE-4 library: perception (option `quick`) and a blind
//! move in turn along a line of waypoints 6 m apart, inside one long window, under a fixed
//! forecast sun (so no lunar night interrupts them); charges are inserted where energy
//! requires. Each case runs a few times; the table gives the best wall-clock time, the
//! iterations, the time per iteration and per behavior. Names given after `--` run only
//! those cases. The allocator is the one the `hpom` binary runs the loop on (mimalloc).

#![allow(clippy::unwrap_used, missing_docs)]

#[global_allocator]
static HEAP: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::path::Path;
use std::time::Instant;

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2")
}

fn generated(n_behaviors: usize) -> String {
    hpom::scenario::traverse(n_behaviors).to_string()
}

/// One session driven by hand, timing each automatic stage.
fn stage_times(
    lib: &hpom::Compiled,
    sc: &hpom::Scenario,
    registry: &hpom::Registry,
) -> Vec<(hpom::Stage, f64)> {
    use hpom::{Effect, Event};
    let job = hpom::expand::job_of(&lib.library, sc);
    let mut options = planner::SolveOptions::default();
    options.search.first_only = true;
    let ctx = hpom::StageContext {
        ctx: hpom::expand::Ctx {
            lib,
            job: &job,
            registry,
        },
        initial: hpom::expand::initial_state(&job, sc),
        name: sc.name.clone(),
        solve_options: options,
        solver: None,
    };
    let mut budget = hpom::solve::ExpansionBudget::new(sc.settings.planner_expansions);
    let (mut s, mut eff) = hpom::Session::new(lib, sc).unwrap();
    let mut times: Vec<(hpom::Stage, f64)> = Vec::new();
    while let Some(e) = eff
        .iter()
        .find(|e| !matches!(e, Effect::IterationRecorded { .. }))
        .cloned()
    {
        let ev = match e {
            Effect::RunStage { stage, .. } => {
                let t = Instant::now();
                let ev = hpom::run_stage(&ctx, &s, &mut budget);
                let dt = t.elapsed().as_secs_f64();
                match times.iter_mut().find(|(st, _)| *st == stage) {
                    Some(x) => x.1 += dt,
                    None => times.push((stage, dt)),
                }
                ev
            }
            Effect::AwaitOperator {
                stage: hpom::Stage::AwaitingRevision,
            } => break,
            Effect::AwaitOperator { .. } => Event::Proceed,
            _ => break,
        };
        let (n, e2) = hpom::transition(lib, &s, ev).unwrap();
        s = n;
        eff = e2;
    }
    times
}

fn main() {
    let lib_text = std::fs::read_to_string(root().join("library.json")).unwrap();
    let ce4 = std::fs::read_to_string(root().join("scenario.json")).unwrap();
    let registry = hpom::Registry::builtin();
    let cases: Vec<(String, String)> = vec![
        ("ce4-yutu2".into(), ce4),
        ("generated-10".into(), generated(10)),
        ("generated-100".into(), generated(100)),
        ("generated-1000".into(), generated(1000)),
        (
            "windows-40x10".into(),
            hpom::scenario::traverse_windows(40, 10).to_string(),
        ),
        (
            "windows-400x100".into(),
            hpom::scenario::traverse_windows(400, 100).to_string(),
        ),
    ];
    // `cargo bench -p hpom --bench run -- NAME...` runs only the cases named (cargo adds
    // `--bench` itself).
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let cases: Vec<(String, String)> = cases
        .into_iter()
        .filter(|(name, _)| only.is_empty() || only.contains(name))
        .collect();
    let mut breakdown = Vec::new();
    println!(
        "| case | behaviors | iterations | outcome | best run | per iteration | per behavior·iteration |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, sc_text) in cases {
        let (lib, sc) = hpom::load(&lib_text, &sc_text, &registry).unwrap();
        // Runs vary by up to 1.8x on a shared 2-core machine: the best of a few is the
        // figure that compares between commits.
        let reps = if name.ends_with("1000") || name.ends_with("x100") {
            3
        } else {
            5
        };
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..reps {
            let t = Instant::now();
            let s = hpom::run_with_budget(&lib, &sc, &registry).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            last = Some(s);
        }
        let s = last.unwrap();
        if let Some(f) = &s.failure {
            println!("{name}: failed: {f}");
        }
        if let Some(r) = s.round.report().filter(|r| !r.consistent) {
            let mut hist = std::collections::BTreeMap::new();
            for item in &r.items {
                *hist
                    .entry((
                        item.behavior.clone(),
                        item.field.clone(),
                        item.instruction.clone(),
                    ))
                    .or_insert(0) += 1;
            }
            println!("{name}: {hist:?}");
            for item in r.items.iter().filter(|i| i.behavior != "charge").take(3) {
                println!("{name}: {:?}: {}", item.severity, item.message);
            }
            for h in &s.history {
                let c = h.report.as_ref().map_or(0, |r| r.items.len());
                println!("{name}: iteration {} has {c} findings", h.iteration);
            }
        }
        if let Some(i) = &s.infeasibility {
            println!("{name}: infeasible: {}", i.summary);
        }
        let n = s.round.fine().map_or(0, |f| f.behaviors.len());
        let parts: Vec<String> = stage_times(&lib, &sc, &registry)
            .into_iter()
            .map(|(st, t)| format!("{st:?} {:.1} ms", t * 1e3))
            .collect();
        breakdown.push(format!("{name}: {}", parts.join(", ")));
        let it = s.iteration.max(1);
        println!(
            "| {name} | {n} | {} | {:?} | {:.1} ms | {:.1} ms | {:.3} ms |",
            s.iteration,
            s.stage,
            best * 1e3,
            best * 1e3 / it as f64,
            best * 1e3 / (it as f64 * n.max(1) as f64)
        );
    }
    println!();
    println!("time per stage, all iterations together:");
    for b in breakdown {
        println!("  {b}");
    }
}
