//! Stage 6 takes the plan of an iteration whose behaviors are all pinned without searching
//! (`solve::settled_plan`): that plan must be the one the planner finds for the same problem,
//! or the shortcut would change what the loop produces.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use hpom::session::StageOutput;
use hpom::{Effect, Event, Round, Stage};

/// Drives a session by hand and, at every stage 6 whose problem has every behavior pinned,
/// compares stage 6's plan with the planner's plan for the same files. Returns how many
/// such stages there were.
fn compare_settled(scenario: &serde_json::Value) -> usize {
    let lib_text = std::fs::read_to_string(common::dir().join("library.json")).unwrap();
    let registry = hpom::Registry::builtin();
    let (lib, sc) = hpom::load(&lib_text, &scenario.to_string(), &registry).unwrap();
    let job = hpom::expand::job_of(&lib.library, &sc);
    let mut options = planner::SolveOptions::default();
    options.search.first_only = true;
    let ctx = hpom::StageContext {
        ctx: hpom::expand::Ctx {
            lib: &lib,
            job: &job,
            registry: &registry,
        },
        initial: hpom::expand::initial_state(&job, &sc),
        name: sc.name.clone(),
        solve_options: options.clone(),
        solver: None,
    };
    let (mut s, mut effects) = hpom::Session::new(&lib, &sc).unwrap();
    let mut compared = 0;
    for _ in 0..100 {
        let Some(effect) = effects
            .iter()
            .find(|e| !matches!(e, Effect::IterationRecorded { .. }))
            .cloned()
        else {
            break;
        };
        let event = match effect {
            Effect::RunStage { .. } => {
                let mut budget = hpom::solve::ExpansionBudget::new(sc.settings.planner_expansions);
                let event = hpom::run_stage(&ctx, &s, &mut budget);
                if let (
                    Round::Problem {
                        coarse, problem, ..
                    },
                    Event::StageCompleted { output, .. },
                ) = (&s.round, &event)
                    && s.stage == Stage::Solving
                    && coarse
                        .behaviors
                        .iter()
                        .all(|b| b.pinned.is_some() || b.executed)
                {
                    let StageOutput::Fine(fine) = &**output else {
                        panic!("a settled iteration has a plan: {output:?}");
                    };
                    let (domain, pddl_problem) = hpom::construct::verify(problem).unwrap();
                    let mut budget =
                        hpom::solve::ExpansionBudget::new(sc.settings.planner_expansions);
                    let solved = planner::solve(&domain, &pddl_problem, &options, &mut budget);
                    let Ok(planner::Solved::Plan { best, .. }) = solved else {
                        panic!("the planner finds no plan for a settled iteration");
                    };
                    assert_eq!(fine.plan, best.plan.to_string());
                    compared += 1;
                }
                event
            }
            Effect::AwaitOperator {
                stage: Stage::AwaitingRevision,
            }
            | Effect::Finished { .. } => break,
            Effect::AwaitOperator { .. } => Event::Proceed,
            Effect::IterationRecorded { .. } => continue,
        };
        let (next, e) = hpom::transition(&lib, &s, event).unwrap();
        s = next;
        effects = e;
    }
    compared
}

#[test]
fn a_settled_iteration_has_the_planners_plan() {
    let ce4: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::dir().join("scenario.json")).unwrap(),
    )
    .unwrap();
    let cases = [
        ce4,
        hpom::scenario::traverse(30),
        hpom::scenario::traverse_windows(12, 4),
    ];
    let compared: usize = cases.iter().map(compare_settled).sum();
    // Each of these converges in two iterations, the second one settled.
    assert!(compared >= cases.len(), "{compared} settled iterations");
}
