//! One small case per rule of the validator. Every expected verdict and value here was
//! checked against VAL (`Validate -t 0.001`, KCL-Planning/VAL built from source).

mod common;

use common::{invalid, run, valid};
use validate::{EventKind, FailureKind};

const ROVER: &str = r#"
(define (domain rover)
 (:requirements :typing :durative-actions :fluents :negative-preconditions
                :conditional-effects :equality :timed-initial-literals :duration-inequalities)
 (:types rover waypoint)
 (:predicates (at ?r - rover ?w - waypoint) (link ?a ?b - waypoint) (comm) (sent ?r - rover)
              (visited ?w - waypoint) (marked ?w - waypoint) (flag))
 (:functions (energy ?r - rover) (dist ?a ?b - waypoint) (sent-count) (cost) (amount) (undef))
 (:durative-action navigate
  :parameters (?r - rover ?a ?b - waypoint)
  :duration (= ?duration (dist ?a ?b))
  :condition (and (at start (at ?r ?a)) (over all (link ?a ?b)) (at start (>= (energy ?r) 8)))
  :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b))
               (at start (decrease (energy ?r) 8)) (at end (visited ?b))))
 (:durative-action send
  :parameters (?r - rover ?w - waypoint)
  :duration (<= ?duration 10)
  :condition (and (at start (at ?r ?w)) (over all (comm)) (over all (at ?r ?w)))
  :effect (and (at end (sent ?r)) (at end (increase (sent-count) 1))))
 (:durative-action charge
  :parameters (?r - rover)
  :duration (>= ?duration 5)
  :condition (and (at start (<= (energy ?r) 100)))
  :effect (and (at end (increase (energy ?r) (* 2 ?duration)))))
 (:durative-action hold
  :parameters (?r - rover)
  :duration (= ?duration 2)
  :condition (over all (>= (energy ?r) 8))
  :effect (at end (flag)))
 (:durative-action upload
  :parameters (?r - rover)
  :duration (= ?duration 3)
  :condition (at end (comm))
  :effect (at end (sent ?r)))
 (:durative-action hold-all
  :parameters ()
  :duration (= ?duration 2)
  :condition (over all (forall (?r - rover) (>= (energy ?r) 8)))
  :effect (at end (flag)))
 (:action either-way :parameters (?r - rover ?w - waypoint) :precondition (or (flag) (at ?r ?w))
  :effect (and (marked ?w)))
 (:action cut-link :parameters (?a ?b - waypoint) :precondition (link ?a ?b)
  :effect (not (link ?a ?b)))
 (:action look :parameters (?r - rover ?w - waypoint) :precondition (at ?r ?w)
  :effect (and (marked ?w) (increase (cost) 1)))
 (:action mark-visited :parameters (?r - rover) :precondition (and)
  :effect (forall (?w - waypoint) (when (visited ?w) (marked ?w))))
 (:action toggle :parameters () :precondition (and)
  :effect (and (when (flag) (not (flag))) (when (not (flag)) (flag))))
 (:action drain :parameters (?r - rover) :precondition (and)
  :effect (and (decrease (energy ?r) (amount))))
 (:action needs :parameters (?r - rover) :precondition (>= (energy ?r) 8) :effect (flag))
 (:action readundef :parameters () :precondition (> (undef) 0) :effect (flag))
 (:action incundef :parameters () :precondition (and) :effect (and (increase (undef) 3)))
 (:action divide :parameters () :precondition (> (/ (cost) (sent-count)) 0) :effect (flag))
 (:action twice :parameters () :precondition (and)
  :effect (and (assign (cost) 1) (increase (cost) 2)))
)
"#;

/// The rover problem with `init` extra facts, `goal` and `metric` spliced in.
fn rover_problem(extra: &str, goal: &str, metric: &str) -> String {
    format!(
        "(define (problem p1) (:domain rover)
          (:objects r - rover w1 w2 w3 - waypoint)
          (:init (at r w1) (link w1 w2) (link w2 w3) (= (energy r) 20) (= (dist w1 w2) 10)
                 (= (dist w2 w3) 5) (= (sent-count) 0) (= (cost) 0)
                 (at 2 (comm)) (at 20 (not (comm))) {extra})
          (:goal {goal}) {metric})"
    )
}

fn problem() -> String {
    rover_problem("", "(and (at r w3))", "(:metric minimize (total-time))")
}

const TWO_LEGS: &str = "0.000: (navigate r w1 w2) [10.000]\n10.001: (navigate r w2 w3) [5.000]\n";

#[test]
fn valid_plan_and_makespan_value() {
    let r = valid(ROVER, &problem(), TWO_LEGS, 15.001);
    assert_eq!(r.makespan, 15.001);
    // Starts and ends, plus the two TILs.
    assert_eq!(r.happenings, 6);
}

#[test]
fn unsatisfied_at_start_condition() {
    let f = invalid(ROVER, &problem(), "0: (navigate r w2 w3) [5]\n");
    assert_eq!(f.step, Some(0));
    assert_eq!(f.action.as_deref(), Some("(navigate r w2 w3)"));
    assert_eq!(f.event, Some(EventKind::Start));
    assert!(matches!(
        &f.kind,
        FailureKind::UnsatisfiedPrecondition { timing: EventKind::Start, condition } if condition == "(at r w2)"
    ));
    assert_eq!(
        f.to_string(),
        "at 0.000: (navigate r w2 w3) - start (plan step 1): at start condition not satisfied: (at r w2)"
    );
}

#[test]
fn adjacent_steps_need_epsilon() {
    // The second leg starts when the first ends: its start condition is checked before the
    // end's effects.
    let f = invalid(
        ROVER,
        &problem(),
        "0: (navigate r w1 w2) [10]\n10: (navigate r w2 w3) [5]\n",
    );
    assert_eq!(f.time, 10.0);
    assert_eq!(f.step, Some(1));
    // Within tolerance/10 it is the same happening.
    invalid(
        ROVER,
        &problem(),
        "0: (navigate r w1 w2) [10]\n10.0001: (navigate r w2 w3) [5]\n",
    );
    // Beyond it, a different one (VAL itself needs no more than that).
    valid(
        ROVER,
        &problem(),
        "0: (navigate r w1 w2) [10]\n10.0002: (navigate r w2 w3) [5]\n",
        15.0002,
    );
}

#[test]
fn invariant_broken_by_another_action() {
    let f = invalid(
        ROVER,
        &problem(),
        "0: (navigate r w1 w2) [10]\n5: (cut-link w1 w2)\n10.001: (navigate r w2 w3) [5]\n",
    );
    assert_eq!(f.time, 5.0);
    assert_eq!(f.step, Some(0));
    match &f.kind {
        FailureKind::InvariantViolated {
            condition,
            broken_by,
        } => {
            assert_eq!(condition, "(link w1 w2)");
            assert_eq!(broken_by.as_deref(), Some("(cut-link w1 w2)"));
        }
        k => panic!("unexpected {k}"),
    }
}

#[test]
fn invariant_not_checked_at_the_ends() {
    // Cutting the link in the same happening as the end is outside the open interval.
    valid(
        ROVER,
        &problem(),
        "0: (navigate r w1 w2) [10]\n10: (cut-link w1 w2)\n10.001: (navigate r w2 w3) [5]\n",
        15.001,
    );
}

#[test]
fn invariant_broken_by_a_til() {
    // send runs 15.002..20.002; the TIL at 20 deletes (comm) inside the interval.
    let plan = format!("{TWO_LEGS}15.002: (send r w3) [5]\n");
    let f = invalid(ROVER, &problem(), &plan);
    assert_eq!(f.time, 20.0);
    match &f.kind {
        FailureKind::InvariantViolated {
            condition,
            broken_by,
        } => {
            assert_eq!(condition, "(comm)");
            assert_eq!(
                broken_by.as_deref(),
                Some("timed initial literal (at 20.000 (not (comm)))")
            );
        }
        k => panic!("unexpected {k}"),
    }
    // Ending exactly when the TIL happens is fine: the end is not inside the interval.
    let plan = format!("{TWO_LEGS}15.002: (send r w3) [4.998]\n");
    valid(ROVER, &problem(), &plan, 20.0);
    // 0.001 later the TIL is inside again.
    let plan = format!("{TWO_LEGS}15.002: (send r w3) [4.999]\n");
    invalid(ROVER, &problem(), &plan);
}

#[test]
fn til_within_the_window_of_a_start_counts_as_simultaneous() {
    // (comm) appears at 2; a start at 1.9999 shares the happening, so the invariant is
    // first checked after the TIL has applied. The goal is simply not reached.
    let f = invalid(ROVER, &problem(), "1.9999: (send r w1) [3]\n");
    assert!(
        matches!(f.kind, FailureKind::GoalNotSatisfied { .. }),
        "{f}"
    );
    let f = invalid(ROVER, &problem(), "1.5: (send r w1) [3]\n");
    assert!(
        matches!(f.kind, FailureKind::InvariantViolated { .. }),
        "{f}"
    );
}

#[test]
fn duration_equality_with_tolerance() {
    let goal_only = |plan: &str| {
        let f = invalid(ROVER, &rover_problem("", "(flag)", ""), plan);
        matches!(f.kind, FailureKind::GoalNotSatisfied { .. })
    };
    assert!(goal_only("0: (navigate r w1 w2) [10.0009]\n"));
    assert!(goal_only("0: (navigate r w1 w2) [9.9991]\n"));
    let f = invalid(ROVER, &problem(), "0: (navigate r w1 w2) [10.0011]\n");
    match &f.kind {
        FailureKind::BadDuration {
            actual,
            constraint,
            bound,
            tolerance,
        } => {
            assert_eq!(*actual, 10.0011);
            assert_eq!(constraint, "(= ?duration (dist w1 w2))");
            assert_eq!(*bound, 10.0);
            assert_eq!(*tolerance, 0.001);
        }
        k => panic!("unexpected {k}"),
    }
}

#[test]
fn duration_inequalities_with_tolerance() {
    let p = rover_problem("", "(flag)", "");
    let goal_only = |plan: &str| {
        let f = invalid(ROVER, &p, plan);
        matches!(f.kind, FailureKind::GoalNotSatisfied { .. })
    };
    // (>= ?duration 5)
    assert!(goal_only("0: (charge r) [4.9991]\n"));
    let f = invalid(ROVER, &p, "0: (charge r) [4.998]\n");
    assert!(matches!(f.kind, FailureKind::BadDuration { .. }), "{f}");
    // (<= ?duration 10): send at 2.5 from w1 while (comm) holds until 20.
    assert!(goal_only("2.5: (send r w1) [10.0009]\n"));
    let f = invalid(ROVER, &p, "2.5: (send r w1) [10.002]\n");
    assert!(matches!(f.kind, FailureKind::BadDuration { .. }), "{f}");
}

#[test]
fn strict_duration_bounds_have_no_slack() {
    // VAL's grammar has no strict duration constraints, but its checker treats them without
    // tolerance (Action.cpp); so do we.
    let d = ROVER.replace("(>= ?duration 5)", "(> ?duration 5)");
    let p = rover_problem("", "(flag)", "");
    let f = invalid(&d, &p, "0: (charge r) [5]\n");
    assert!(matches!(f.kind, FailureKind::BadDuration { tolerance, .. } if tolerance == 0.0));
    let f = invalid(&d, &p, "0: (charge r) [5.0000001]\n");
    assert!(
        matches!(f.kind, FailureKind::GoalNotSatisfied { .. }),
        "{f}"
    );
}

#[test]
fn duration_in_effects_uses_the_plan_duration() {
    // charge adds 2 * ?duration energy at its end.
    let p = rover_problem("", "(flag)", "(:metric maximize (energy r))");
    let f = invalid(ROVER, &p, "0: (charge r) [6.5]\n");
    assert!(matches!(f.kind, FailureKind::GoalNotSatisfied { .. }));
    let p = rover_problem("", "(>= (energy r) 33)", "(:metric maximize (energy r))");
    valid(ROVER, &p, "0: (charge r) [6.5]\n", 33.0);
}

#[test]
fn mutex_at_the_same_time() {
    let p = rover_problem("", "(flag)", "");
    let f = invalid(ROVER, &p, "0: (navigate r w1 w2) [10]\n0: (look r w1)\n");
    assert_eq!(f.event, Some(EventKind::Start));
    match &f.kind {
        FailureKind::Mutex { other, on } => {
            assert_eq!(other, "(look r w1)");
            assert_eq!(on, "(at r w1)");
        }
        k => panic!("unexpected {k}"),
    }
}

#[test]
fn mutex_within_the_happening_window() {
    let p = rover_problem("", "(flag)", "");
    // 0.00005 apart: one happening (tolerance/10 = 0.0001), so a mutex.
    let f = invalid(
        ROVER,
        &p,
        "0: (navigate r w1 w2) [10]\n0.00005: (look r w1)\n",
    );
    assert!(matches!(f.kind, FailureKind::Mutex { .. }), "{f}");
    // 0.0005 apart: two happenings, executed in order; no mutex in VAL.
    let f = invalid(
        ROVER,
        &p,
        "0.0005: (navigate r w1 w2) [10]\n0: (look r w1)\n",
    );
    assert!(
        matches!(f.kind, FailureKind::GoalNotSatisfied { .. }),
        "{f}"
    );
}

#[test]
fn mutex_with_a_til() {
    // upload needs (comm) at its end; ending with the TIL that deletes it is a mutex.
    let p = rover_problem("", "(sent r)", "(:metric minimize (total-time))");
    let f = invalid(ROVER, &p, "17: (upload r) [3]\n");
    assert_eq!(f.event, Some(EventKind::End));
    match &f.kind {
        FailureKind::Mutex { other, on } => {
            assert_eq!(on, "(comm)");
            assert_eq!(other, "timed initial literal (at 20.000 (not (comm)))");
        }
        k => panic!("unexpected {k}"),
    }
    valid(ROVER, &p, "16.999: (upload r) [3]\n", 19.999);
    // Ending 0.00005 before the TIL is the same happening: a mutex too.
    let f = invalid(ROVER, &p, "16.99995: (upload r) [3]\n");
    assert!(matches!(f.kind, FailureKind::Mutex { .. }), "{f}");
}

#[test]
fn mutex_over_a_disjunct() {
    // Every atom a condition mentions is claimed, true or not.
    let p = rover_problem("", "(flag)", "");
    let f = invalid(
        ROVER,
        &p,
        "0: (either-way r w1)\n0: (navigate r w1 w2) [10]\n",
    );
    assert!(
        matches!(&f.kind, FailureKind::Mutex { on, .. } if on == "(at r w1)"),
        "{f}"
    );
}

#[test]
fn mutex_between_tils() {
    let p = rover_problem("(at 5 (flag)) (at 5 (not (flag)))", "(flag)", "");
    let f = invalid(ROVER, &p, "0: (look r w1)\n");
    assert_eq!(f.event, Some(EventKind::TimedLiteral));
    assert_eq!(f.step, None);
    assert_eq!(
        f.to_string(),
        "at 5.000: timed initial literal (at 5.000 (not (flag))): mutex violation with timed \
         initial literal (at 5.000 (flag)) over (flag) (interfering events in one happening)"
    );
    // 0.001 apart they are separate happenings; the value counts the TILs as steps.
    let p = rover_problem(
        "(at 5 (flag)) (at 5.001 (not (flag))) (at 5.002 (flag))",
        "(flag)",
        "",
    );
    valid(ROVER, &p, "0: (look r w1)\n", 6.0);
}

#[test]
fn an_action_may_overlap_itself() {
    let p = rover_problem("", "(flag)", "");
    valid(ROVER, &p, "0: (hold r) [2]\n0.5: (hold r) [2]\n", 4.0);
    valid(ROVER, &p, "0: (hold r) [2]\n0: (hold r) [2]\n", 4.0);
}

#[test]
fn total_time_is_the_step_count_without_the_durative_requirement() {
    // VAL decides "durative" by the declared requirement, not by the actions.
    let d = "(define (domain t) (:requirements :typing) (:types a)
      (:predicates (p ?x - a) (q ?x - a))
      (:durative-action d :parameters (?x - a) :duration (= ?duration 7)
        :condition (at start (p ?x)) :effect (at end (q ?x))))";
    let p = "(define (problem q) (:domain t) (:objects o - a) (:init (p o)) (:goal (q o))
      (:metric minimize (total-time)))";
    valid(d, p, "0: (d o) [7]\n", 1.0);
}

#[test]
fn mutex_with_itself_over_a_fluent() {
    let f = invalid(ROVER, &problem(), "0: (twice)\n");
    assert!(
        matches!(&f.kind, FailureKind::Mutex { on, .. } if on == "(cost)"),
        "{f}"
    );
}

#[test]
fn commuting_increases_are_not_a_mutex() {
    let p = rover_problem("", "(>= (cost) 2)", "(:metric minimize (cost))");
    valid(ROVER, &p, "1: (look r w1)\n1: (look r w1)\n", 2.0);
}

#[test]
fn goal_not_reached() {
    let f = invalid(ROVER, &problem(), "0: (navigate r w1 w2) [10]\n");
    assert_eq!(
        f.kind,
        FailureKind::GoalNotSatisfied {
            goals: vec!["(at r w3)".into()]
        }
    );
    // The last happening is the TIL at 20.
    assert_eq!(f.time, 20.0);
}

#[test]
fn goal_checked_after_later_tils() {
    // (comm) holds when the plan ends at 15.001 but a TIL removes it at 20.
    let p = rover_problem(
        "",
        "(and (at r w3) (comm))",
        "(:metric minimize (total-time))",
    );
    let f = invalid(ROVER, &p, TWO_LEGS);
    assert!(matches!(&f.kind, FailureKind::GoalNotSatisfied { goals } if goals == &["(comm)"]));
}

#[test]
fn metric_taken_before_later_tils() {
    let p = rover_problem(
        "(at 30 (flag))",
        "(at r w3)",
        "(:metric minimize (+ (total-time) (sent-count)))",
    );
    valid(ROVER, &p, TWO_LEGS, 15.001);
}

#[test]
fn value_without_metric_is_the_step_count() {
    // Two steps plus two TILs, as VAL counts.
    let p = rover_problem("", "(at r w3)", "");
    valid(ROVER, &p, TWO_LEGS, 4.0);
}

#[test]
fn metric_over_fluents() {
    let p = rover_problem(
        "",
        "(marked w1)",
        "(:metric minimize (+ (* 10 (cost)) (energy r)))",
    );
    valid(ROVER, &p, "0: (look r w1)\n", 30.0);
}

#[test]
fn untimed_steps_are_timed_one_two_three() {
    // VAL times them 1, 2, ...: the second leg starts at 2, while the first runs until 11.
    let f = invalid(
        ROVER,
        &problem(),
        "(navigate r w1 w2) [10]\n(navigate r w2 w3) [5]\n",
    );
    assert_eq!(f.time, 2.0);
    assert_eq!(f.step, Some(1));
    let p = rover_problem("", "(marked w1)", "(:metric minimize (total-time))");
    valid(ROVER, &p, "(look r w1)\n(look r w1)\n", 2.0);
}

#[test]
fn conditional_effects_and_forall() {
    let p = rover_problem(
        "",
        "(and (marked w2) (not (marked w3)) (not (marked w1)))",
        "",
    );
    valid(
        ROVER,
        &p,
        "0: (navigate r w1 w2) [10]\n10.001: (mark-visited r)\n",
        4.0,
    );
    // Both conditions are read in the state before: toggling twice restores (flag)'s absence.
    let p = rover_problem("", "(flag)", "");
    valid(ROVER, &p, "1: (toggle)\n", 3.0);
    let f = invalid(ROVER, &p, "1: (toggle)\n2: (toggle)\n");
    assert!(matches!(f.kind, FailureKind::GoalNotSatisfied { .. }));
}

#[test]
fn numeric_preconditions_have_vals_slack() {
    // energy 20 - 12.00005 = 7.99995: (>= (energy r) 8) holds for VAL (slack 0.0001).
    let p = rover_problem("(= (amount) 12.00005)", "(flag)", "");
    valid(ROVER, &p, "0: (drain r)\n1: (needs r)\n", 4.0);
    let p = rover_problem("(= (amount) 12.0002)", "(flag)", "");
    let f = invalid(ROVER, &p, "0: (drain r)\n1: (needs r)\n");
    match &f.kind {
        FailureKind::UnsatisfiedPrecondition { condition, .. } => {
            assert!(
                condition.starts_with("(>= (energy r) 8) (7.9998"),
                "{condition}"
            );
        }
        k => panic!("unexpected {k}"),
    }
}

#[test]
fn numeric_invariants_are_exact() {
    // The same 7.99995 breaks an over all condition, which VAL compares exactly.
    let p = rover_problem("(= (amount) 12.00005)", "(flag)", "");
    let f = invalid(ROVER, &p, "0: (hold r) [2]\n1: (drain r)\n");
    match &f.kind {
        FailureKind::InvariantViolated {
            condition,
            broken_by,
        } => {
            assert_eq!(condition, "(>= (energy r) 8) (7.99995 >= 8)");
            assert_eq!(broken_by.as_deref(), Some("(drain r)"));
        }
        k => panic!("unexpected {k}"),
    }
}

#[test]
fn quantified_invariants_have_the_slack() {
    // Under a quantifier VAL rebuilds the comparison and compares with slack again.
    let p = rover_problem("(= (amount) 12.00005)", "(flag)", "");
    valid(ROVER, &p, "0: (hold-all) [2]\n1: (drain r)\n", 4.0);
}

#[test]
fn undefined_fluents() {
    let p = rover_problem("", "(flag)", "");
    let f = invalid(ROVER, &p, "0: (readundef)\n");
    assert!(matches!(&f.kind, FailureKind::UndefinedFluent { fluent, .. } if fluent == "(undef)"));
    // Increasing an undefined fluent starts from 0, as VAL does.
    valid(ROVER, &p, "0: (incundef)\n1: (readundef)\n", 4.0);
}

#[test]
fn division_by_zero_is_a_failure() {
    let p = rover_problem("", "(flag)", "");
    let f = invalid(ROVER, &p, "0: (divide)\n");
    assert!(matches!(f.kind, FailureKind::DivisionByZero { .. }), "{f}");
}

#[test]
fn bad_steps() {
    let p = problem();
    let f = invalid(ROVER, &p, "0: (fly r w1 w2) [10]\n");
    assert!(matches!(f.kind, FailureKind::UnknownAction { .. }));
    let f = invalid(ROVER, &p, "0: (navigate r w1) [10]\n");
    assert!(matches!(f.kind, FailureKind::BadArguments { .. }));
    let f = invalid(ROVER, &p, "0: (navigate r w1 nowhere) [10]\n");
    assert!(matches!(f.kind, FailureKind::BadArguments { .. }));
    let f = invalid(ROVER, &p, "0: (navigate w1 w1 w2) [10]\n");
    assert!(
        matches!(&f.kind, FailureKind::BadArguments { reason } if reason.contains("type rover"))
    );
    let f = invalid(ROVER, &p, "0: (navigate r w1 w2)\n");
    assert_eq!(f.kind, FailureKind::MissingDuration);
    // A bad step fails the plan even after an earlier failure in time.
    let f = invalid(ROVER, &p, "5: (navigate r w2 w3) [5]\n0: (fly)\n");
    assert!(matches!(f.kind, FailureKind::UnknownAction { .. }));
}

#[test]
fn empty_plan() {
    let p = "(define (problem q) (:domain cd) (:init (ready) (a)) (:goal (ready)) (:metric minimize (total-time)))";
    valid(SPANNING, p, "", 0.0);
    let f = invalid(SPANNING, SPANNING_PROBLEM, "");
    assert!(matches!(f.kind, FailureKind::GoalNotSatisfied { .. }));
    // With TILs but no steps VAL reads outside its array for the plan's end (its value here
    // came out as 2); we take the value in the initial state, after no plan step.
    let p = rover_problem("", "(at r w1)", "(:metric minimize (total-time))");
    valid(ROVER, &p, "", 0.0);
}

const SPANNING: &str = r#"
(define (domain cd)
 (:requirements :typing :durative-actions :conditional-effects :negative-preconditions)
 (:predicates (ready) (a) (b) (c) (d))
 (:durative-action work :parameters () :duration (= ?duration 4)
  :condition (at start (ready))
  :effect (and (when (and (at start (a)) (at end (b))) (at end (c)))))
 (:durative-action work2 :parameters () :duration (= ?duration 4)
  :condition (at start (ready))
  :effect (and (when (over all (a)) (at end (c)))))
 (:durative-action work3 :parameters () :duration (= ?duration 4)
  :condition (at start (ready))
  :effect (and (when (at end (b)) (at end (c))) (when (at start (a)) (at start (d)))))
 (:durative-action bad :parameters () :duration (= ?duration 4)
  :condition (at start (ready))
  :effect (when (at end (b)) (at start (d))))
 (:action kill-a :parameters () :precondition (and) :effect (not (a)))
 (:action set-b :parameters () :precondition (and) :effect (b))
)
"#;

const SPANNING_PROBLEM: &str = "(define (problem q) (:domain cd) (:init (ready) (a)) (:goal (c)))";

#[test]
fn timed_conditional_effects() {
    let d = SPANNING;
    let p = SPANNING_PROBLEM;
    // over all part monitored while the action runs.
    valid(d, p, "0: (work2) [4]\n", 1.0);
    let f = invalid(d, p, "0: (work2) [4]\n1: (kill-a)\n");
    assert!(matches!(f.kind, FailureKind::GoalNotSatisfied { .. }));
    // Killing (a) in the end's happening is outside the interval.
    valid(d, p, "0: (work2) [4]\n4: (kill-a)\n", 2.0);
    // An at end condition with at end effects is decided at the end.
    let f = invalid(d, p, "0: (work3) [4]\n");
    assert!(matches!(f.kind, FailureKind::GoalNotSatisfied { .. }));
    valid(d, p, "0: (work3) [4]\n1: (set-b)\n", 2.0);
    // Conditions may not reach forward to at start effects.
    let f = invalid(d, p, "0: (bad) [4]\n");
    assert!(matches!(f.kind, FailureKind::Unsupported { .. }), "{f}");
}

#[test]
fn spanning_condition_ignores_its_at_end_part_as_val_does() {
    // (b) never holds, yet VAL adds (c): it records the at start and over all parts of a
    // spanning condition and never evaluates the at end part. Copied for agreement.
    valid(SPANNING, SPANNING_PROBLEM, "0: (work) [4]\n", 1.0);
}

#[test]
fn long_plans_are_fast() {
    // 2,000 happenings: a shuttle back and forth.
    let d = r#"(define (domain shuttle) (:requirements :typing :durative-actions :fluents)
      (:types place)
      (:predicates (at ?p - place) (road ?a ?b - place))
      (:functions (trips))
      (:durative-action go :parameters (?a ?b - place) :duration (= ?duration 1)
        :condition (and (at start (at ?a)) (over all (road ?a ?b)))
        :effect (and (at start (not (at ?a))) (at end (at ?b)) (at end (increase (trips) 1)))))"#;
    let p = "(define (problem s) (:domain shuttle) (:objects a b - place)
      (:init (at a) (road a b) (road b a) (= (trips) 0)) (:goal (at a))
      (:metric minimize (trips)))";
    let mut plan = String::new();
    let mut t = 0.0_f64;
    for i in 0..1000 {
        let (x, y) = if i % 2 == 0 { ("a", "b") } else { ("b", "a") };
        plan.push_str(&format!("{t:.3}: (go {x} {y}) [1.000]\n"));
        t += 1.001;
    }
    let start = std::time::Instant::now();
    let r = run(d, p, &plan);
    let took = start.elapsed();
    assert!(r.valid, "{r}");
    assert_eq!(r.value, Some(1000.0));
    assert_eq!(r.happenings, 2000);
    // Debug builds are slow; release takes a few milliseconds.
    assert!(took.as_secs_f64() < 2.0, "took {took:?}");
}
