//! The layered relaxation's estimate where consumption adds up: a relaxed plan that uses up
//! more than the state has takes a step that raises it.

#![allow(clippy::unwrap_used)]

use planner::relaxed::{Relaxation, Scratch};
use planner::task::{ActionId, FactSet, Task};

/// A rover at `a` must reach `c` over `b`; each leg takes 8 units of energy, and it can
/// charge in the sun at `a`.
const DOMAIN: &str = "(define (domain charge)
  (:requirements :typing :durative-actions :fluents)
  (:types place)
  (:predicates (at ?p - place) (road ?from ?to - place) (sunny ?p - place))
  (:functions (energy))
  (:durative-action go :parameters (?from ?to - place)
    :duration (= ?duration 5)
    :condition (and (at start (at ?from)) (over all (road ?from ?to)) (at start (>= (energy) 8)))
    :effect (and (at start (not (at ?from))) (at end (at ?to)) (at start (decrease (energy) 8))))
  (:durative-action charge :parameters (?p - place)
    :duration (= ?duration 10)
    :condition (and (at start (at ?p)) (over all (sunny ?p)))
    :effect (at end (increase (energy) 20))))";

fn problem(energy: u32) -> String {
    format!(
        "(define (problem charge-1) (:domain charge)
           (:objects a b c - place)
           (:init (at a) (road a b) (road b c) (sunny a) (= (energy) {energy}))
           (:goal (at c)))"
    )
}

fn task(energy: u32) -> Task {
    let d = pddl::parse_domain(DOMAIN).unwrap();
    let p = pddl::parse_problem(&problem(energy)).unwrap();
    planner::ground(&d, &p, &Default::default()).unwrap()
}

/// The estimate of the initial state: relaxed steps and helpful actions.
fn initial_estimate(task: &Task) -> (u32, Vec<ActionId>) {
    let mut facts = FactSet::new(task.facts.len());
    for f in &task.init {
        facts.insert(*f);
    }
    let relaxation = Relaxation::new(task);
    let est = relaxation.evaluate(&facts, &task.init_nums, &[], &mut Scratch::default());
    (est.h.unwrap(), est.helpful)
}

#[test]
fn a_plan_that_runs_the_battery_flat_counts_a_charge() {
    let t = task(10);
    let (h, helpful) = initial_estimate(&t);
    let charge = t.find_action("charge", &["a"]).unwrap();
    assert_eq!(h, 3, "two legs and the charge");
    assert!(helpful.contains(&charge), "{helpful:?}");
}

#[test]
fn a_plan_the_battery_affords_counts_no_charge() {
    let t = task(16);
    let (h, helpful) = initial_estimate(&t);
    let charge = t.find_action("charge", &["a"]).unwrap();
    assert_eq!(h, 2);
    assert!(!helpful.contains(&charge));
}
