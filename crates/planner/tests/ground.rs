//! The grounder on small hand-written domains: what is folded, what is kept, what is dropped.

use planner::{
    ActionKind, CompOp, Expr, Formula, GroundError, GroundLimits, Instant, Task, ground,
};

fn try_task(domain: &str, problem: &str, limits: &GroundLimits) -> Result<Task, GroundError> {
    let d = pddl::parse_domain(domain).unwrap_or_else(|e| panic!("{}", e.render("domain", domain)));
    let p =
        pddl::parse_problem(problem).unwrap_or_else(|e| panic!("{}", e.render("problem", problem)));
    ground(&d, &p, limits)
}

fn task(domain: &str, problem: &str) -> Task {
    try_task(domain, problem, &GroundLimits::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The ground actions as plan steps, sorted.
fn steps(t: &Task) -> Vec<String> {
    let mut v: Vec<String> = t.actions.iter().map(|a| a.to_string()).collect();
    v.sort();
    v
}

fn facts(t: &Task) -> Vec<String> {
    let mut v: Vec<String> = t.facts.iter().map(|f| f.to_string()).collect();
    v.sort();
    v
}

const DRIVE: &str = "
(define (domain drive)
  (:requirements :typing :durative-actions :numeric-fluents)
  (:types place vehicle - object truck car - vehicle)
  (:predicates (at ?v - vehicle ?p - place) (road ?a ?b - place))
  (:functions (distance ?a ?b - place) (speed ?v - vehicle) (fuel ?v - vehicle))
  (:durative-action drive
    :parameters (?v - vehicle ?a ?b - place)
    :duration (= ?duration (/ (distance ?a ?b) (speed ?v)))
    :condition (and (at start (at ?v ?a)) (at start (road ?a ?b))
                    (at start (>= (fuel ?v) (distance ?a ?b))))
    :effect (and (at start (not (at ?v ?a))) (at end (at ?v ?b))
                 (at start (decrease (fuel ?v) (distance ?a ?b))))))";

#[test]
fn static_predicates_and_functions_fold_and_unreachable_actions_are_not_built() {
    let t = task(
        DRIVE,
        "(define (problem p) (:domain drive)
          (:objects a b c d - place t1 - truck)
          (:init (at t1 a) (road a b) (road b c) (road c a) (road d a)
                 (= (distance a b) 10) (= (distance b c) 20) (= (distance d a) 5)
                 (= (speed t1) 2) (= (fuel t1) 100))
          (:goal (at t1 c)))",
    );
    // `road` is static and gone; `at t1 d` is unreachable (no road into d); drive c→a has no
    // distance (undefined: dropped), and nothing starts at d.
    assert_eq!(facts(&t), ["(at t1 a)", "(at t1 b)", "(at t1 c)"]);
    assert_eq!(steps(&t), ["(drive t1 a b)", "(drive t1 b c)"]);
    let ab = t.find_action("drive", &["t1", "a", "b"]).unwrap();
    let d = t.actions[ab.index()].durative().unwrap();
    assert_eq!(d.constant_duration(), Some(5.0));
    assert!(t.actions[ab.index()].is_duration_constant());
    assert_eq!(
        t.condition_string(&d.at_start),
        "(and (at t1 a) (>= (fuel t1) 10))"
    );
    assert_eq!(t.nums.len(), 1);
    assert_eq!(t.nums[0].to_string(), "(fuel t1)");
    assert_eq!(t.init_nums, vec![100.0]);
    assert_eq!(d.start.num.len(), 1);
    assert_eq!(d.start.num[0].value, Expr::Const(10.0));
    assert_eq!(t.condition_string(&t.goal), "(at t1 c)");
    // Readers and writers.
    let fuel = t.find_num("fuel", &["t1"]).unwrap();
    assert_eq!(t.index.num_writers.get(fuel.index()).len(), 2);
    let at_b = t.find_fact("at", &["t1", "b"]).unwrap();
    assert_eq!(t.index.fact_adders.get(at_b.index()), &[ab]);
    assert_eq!(t.index.fact_readers.get(at_b.index()).len(), 1);
    assert_eq!(t.index.fact_deleters.get(at_b.index()).len(), 1);
}

#[test]
fn types_with_either_and_subtypes() {
    let domain = "
    (define (domain typing)
      (:requirements :typing)
      (:types vehicle - object truck plane - vehicle ship - object tank - truck)
      (:predicates (used ?x - object) (free ?x - object))
      (:action use-vehicle :parameters (?v - vehicle)
        :precondition (free ?v) :effect (used ?v))
      (:action use-either :parameters (?v - (either plane ship))
        :precondition (free ?v) :effect (used ?v)))";
    let t = task(
        domain,
        "(define (problem p) (:domain typing)
          (:objects t1 - truck k1 - tank p1 - plane s1 - ship)
          (:init (free t1) (free k1) (free p1) (free s1))
          (:goal (used s1)))",
    );
    assert_eq!(
        steps(&t),
        [
            "(use-either p1)",
            "(use-either s1)",
            "(use-vehicle k1)",
            "(use-vehicle p1)",
            "(use-vehicle t1)",
        ]
    );
    // `free` is never deleted and true initially: folded away; only `used` is fluent.
    assert_eq!(
        facts(&t),
        ["(used k1)", "(used p1)", "(used s1)", "(used t1)"]
    );
    for a in &t.actions {
        assert!(a.instant().unwrap().precondition.is_true());
    }
}

#[test]
fn equality_negative_preconditions_and_constants() {
    let domain = "
    (define (domain eq)
      (:requirements :typing :equality :negative-preconditions)
      (:types cell)
      (:constants home - cell)
      (:predicates (at ?c - cell) (blocked ?c - cell) (visited ?c - cell))
      (:action move :parameters (?a ?b - cell)
        :precondition (and (at ?a) (not (= ?a ?b)) (not (blocked ?b)) (not (visited ?b)))
        :effect (and (not (at ?a)) (at ?b) (visited ?b)))
      (:action stay-home :parameters (?a - cell)
        :precondition (and (at ?a) (= ?a home))
        :effect (visited ?a)))";
    let t = task(
        domain,
        "(define (problem p) (:domain eq)
          (:objects x y - cell)
          (:init (at home) (blocked y))
          (:goal (visited x)))",
    );
    assert_eq!(
        steps(&t),
        ["(move home x)", "(move x home)", "(stay-home home)",]
    );
    let m = t.find_action("move", &["home", "x"]).unwrap();
    let pre = &t.actions[m.index()].instant().unwrap().precondition;
    // `blocked` is static (folded); `visited` is fluent and kept negative.
    assert_eq!(t.condition_string(pre), "(and (at home) (not (visited x)))");
}

#[test]
fn quantifiers_expand_over_objects_and_fold_statics() {
    let domain = "
    (define (domain quant)
      (:requirements :typing :adl)
      (:types pkg truck)
      (:predicates (in ?p - pkg ?t - truck) (fragile ?p - pkg) (ready ?t - truck)
                   (loaded ?p - pkg) (sent ?t - truck))
      (:action load :parameters (?p - pkg ?t - truck)
        :precondition (ready ?t)
        :effect (and (in ?p ?t) (loaded ?p)))
      (:action send :parameters (?t - truck)
        :precondition (and (forall (?p - pkg) (imply (fragile ?p) (not (in ?p ?t))))
                           (exists (?p - pkg) (in ?p ?t)))
        :effect (sent ?t)))";
    let t = task(
        domain,
        "(define (problem p) (:domain quant)
          (:objects a b c - pkg t - truck)
          (:init (ready t) (fragile b))
          (:goal (sent t)))",
    );
    let s = t.find_action("send", &["t"]).unwrap();
    let pre = &t.actions[s.index()].instant().unwrap().precondition;
    // forall: only the fragile package remains, as a negative literal; exists: a disjunction.
    assert_eq!(
        t.condition_string(pre),
        "(and (not (in b t)) (or (in a t) (in b t) (in c t)))"
    );
    assert!(!pre.is_simple());
    let f = t.find_fact("in", &["a", "t"]).unwrap();
    assert!(pre.holds(&|x| x == f, &[], None));
    assert!(!pre.holds(&|_| false, &[], None));
}

#[test]
fn conditional_effects_instantaneous_and_durative() {
    let domain = "
    (define (domain cond)
      (:requirements :typing :conditional-effects :durative-actions)
      (:types item)
      (:predicates (dirty ?i - item) (clean ?i - item) (hot) (cooked ?i - item) (wet ?i - item))
      (:action wash :parameters ()
        :precondition (and)
        :effect (forall (?i - item) (when (dirty ?i) (and (clean ?i) (not (dirty ?i)) (wet ?i)))))
      (:action heat :parameters () :precondition (and) :effect (hot))
      (:durative-action cook :parameters (?i - item)
        :duration (= ?duration 3)
        :condition (at start (clean ?i))
        :effect (and (at end (cooked ?i))
                     (when (and (at start (hot)) (at end (wet ?i))) (at end (not (wet ?i)))))))";
    let t = task(
        domain,
        "(define (problem p) (:domain cond)
          (:objects a b - item)
          (:init (dirty a))
          (:goal (cooked a)))",
    );
    // b is never dirty: its conditional effect is statically false and gone, and so is
    // everything about b (never clean, so cook b is unreachable).
    assert_eq!(steps(&t), ["(cook a)", "(heat)", "(wash)"]);
    let w = t.find_action("wash", &[]).unwrap();
    let e = &t.actions[w.index()].instant().unwrap().effects;
    assert!(e.add.is_empty() && e.del.is_empty());
    assert_eq!(e.conditional.len(), 1);
    let ce = &e.conditional[0];
    assert_eq!(t.condition_string(&ce.condition.at_start), "(dirty a)");
    assert!(ce.condition.over_all.is_true() && ce.condition.at_end.is_true());
    assert_eq!(ce.add.len(), 2);
    assert_eq!(ce.del, vec![t.find_fact("dirty", &["a"]).unwrap()]);
    let c = t.find_action("cook", &["a"]).unwrap();
    let d = t.actions[c.index()].durative().unwrap();
    assert_eq!(d.end.conditional.len(), 1);
    let ce = &d.end.conditional[0];
    assert_eq!(t.condition_string(&ce.condition.at_start), "(hot)");
    assert!(ce.condition.over_all.is_true());
    assert_eq!(t.condition_string(&ce.condition.at_end), "(wet a)");
    assert_eq!(ce.del, vec![t.find_fact("wet", &["a"]).unwrap()]);
}

const WINDOWS: &str = "
(define (domain windows)
  (:requirements :typing :durative-actions :timed-initial-literals)
  (:types obs)
  (:predicates (visible ?o - obs) (done ?o - obs) (station-up) (calibrated))
  (:durative-action observe :parameters (?o - obs)
    :duration (= ?duration 2)
    :condition (and (over all (visible ?o)) (at start (station-up)) (at start (calibrated)))
    :effect (at end (done ?o))))";

#[test]
fn til_facts_stay_fluent_and_tils_are_sorted() {
    let t = task(
        WINDOWS,
        "(define (problem p) (:domain windows)
          (:objects o1 o2 o3 - obs)
          (:init (calibrated) (station-up)
                 (at 30 (not (visible o1))) (at 10 (visible o1))
                 (at 5 (visible o2)) (at 50 (station-up)))
          (:goal (and (done o1) (done o2))))",
    );
    // visible o1/o2 only come from TILs: fluent. station-up holds initially and nothing
    // deletes it, so it is constant and its TIL a no-op; calibrated is constant too. o3 is
    // never visible: observe o3 is unreachable.
    assert_eq!(
        facts(&t),
        ["(done o1)", "(done o2)", "(visible o1)", "(visible o2)"]
    );
    assert_eq!(steps(&t), ["(observe o1)", "(observe o2)"]);
    let times: Vec<(f64, String, bool)> = t
        .tils
        .iter()
        .map(|x| (x.time, t.facts[x.fact.index()].to_string(), x.add))
        .collect();
    assert_eq!(
        times,
        [
            (5.0, "(visible o2)".to_owned(), true),
            (10.0, "(visible o1)".to_owned(), true),
            (30.0, "(visible o1)".to_owned(), false),
        ]
    );
    assert!(t.init.is_empty());
    let o1 = t.find_action("observe", &["o1"]).unwrap();
    let d = t.actions[o1.index()].durative().unwrap();
    assert!(d.at_start.is_true());
    assert_eq!(t.condition_string(&d.over_all), "(visible o1)");
}

#[test]
fn invariants_may_come_from_the_actions_own_start_or_a_concurrent_one() {
    // match-cellar style: mend needs light over all, which only light-match's start gives
    // (and its end takes away); light-match's own invariant comes from its own start.
    let domain = "
    (define (domain cellar)
      (:requirements :typing :durative-actions)
      (:types match fuse)
      (:predicates (unused ?m - match) (light) (burning ?m - match) (mended ?f - fuse)
                   (handfree))
      (:durative-action light-match :parameters (?m - match)
        :duration (= ?duration 5)
        :condition (and (at start (unused ?m)) (over all (burning ?m)))
        :effect (and (at start (not (unused ?m))) (at start (burning ?m)) (at start (light))
                     (at end (not (light))) (at end (not (burning ?m)))))
      (:durative-action mend :parameters (?f - fuse)
        :duration (= ?duration 2)
        :condition (and (at start (handfree)) (over all (light)))
        :effect (and (at start (not (handfree))) (at end (handfree)) (at end (mended ?f)))))";
    let t = task(
        domain,
        "(define (problem p) (:domain cellar)
          (:objects m1 - match f1 - fuse)
          (:init (unused m1) (handfree))
          (:goal (mended f1)))",
    );
    assert_eq!(steps(&t), ["(light-match m1)", "(mend f1)"]);
    let l = t.find_action("light-match", &["m1"]).unwrap();
    let d = t.actions[l.index()].durative().unwrap();
    assert_eq!(t.condition_string(&d.over_all), "(burning m1)");
    assert_eq!(d.start.add.len(), 2);
}

#[test]
fn durations_from_functions_and_inequalities() {
    let domain = "
    (define (domain dur)
      (:requirements :typing :durative-actions :numeric-fluents :duration-inequalities)
      (:types r)
      (:predicates (idle ?x - r) (worked ?x - r))
      (:functions (base ?x - r) (extra) (energy ?x - r))
      (:durative-action work :parameters (?x - r)
        :duration (and (>= ?duration (base ?x)) (<= ?duration (+ (base ?x) (extra))))
        :condition (at start (idle ?x))
        :effect (and (at end (worked ?x)) (at end (increase (energy ?x) (* 2 ?duration)))))
      (:durative-action charge :parameters (?x - r)
        :duration (= ?duration (energy ?x))
        :condition (at start (idle ?x))
        :effect (at end (decrease (energy ?x) 1)))
      (:durative-action broken :parameters (?x - r)
        :duration (and (>= ?duration 5) (<= ?duration 3))
        :condition (at start (idle ?x))
        :effect (at end (worked ?x))))";
    let t = task(
        domain,
        "(define (problem p) (:domain dur)
          (:objects a b - r)
          (:init (idle a) (idle b) (= (base a) 2) (= (extra) 1.5) (= (energy a) 0))
          (:goal (worked a)))",
    );
    // b has no base: work b reads an undefined static value and is dropped; broken has no
    // possible duration.
    assert_eq!(steps(&t), ["(charge a)", "(charge b)", "(work a)"]);
    let w = t.find_action("work", &["a"]).unwrap();
    let d = t.actions[w.index()].durative().unwrap();
    let b = d.constant_bounds().unwrap();
    assert_eq!(
        (b.min, b.max, b.min_strict, b.max_strict),
        (2.0, 3.5, false, false)
    );
    assert_eq!(d.constant_duration(), None);
    assert_eq!(
        d.end.num[0].value,
        Expr::Bin(
            pddl::ArithOp::Mul,
            Box::new(Expr::Const(2.0)),
            Box::new(Expr::Duration)
        )
    );
    // The duration of charge depends on the state.
    let c = t.find_action("charge", &["a"]).unwrap();
    assert!(!t.actions[c.index()].is_duration_constant());
    let cd = t.actions[c.index()].durative().unwrap();
    assert_eq!(cd.duration[0].op, CompOp::Eq);
    assert_eq!(cd.duration[0].timing, Instant::Start);
    let ea = t.find_num("energy", &["a"]).unwrap();
    let eb = t.find_num("energy", &["b"]).unwrap();
    assert_eq!(cd.duration[0].value, Expr::Var(ea));
    assert!(t.init_nums[eb.index()].is_nan());
    assert_eq!(cd.bounds_in(&[4.0, 4.0]).map(|b| b.min), Some(4.0));
}

#[test]
fn undefined_values_make_only_their_disjunct_false() {
    let domain = "
    (define (domain undef)
      (:requirements :typing :numeric-fluents :disjunctive-preconditions)
      (:types x)
      (:predicates (ok ?a - x) (flag ?a - x) (go ?a - x))
      (:functions (w ?a - x))
      (:action a1 :parameters (?a - x)
        :precondition (or (> (w ?a) 3) (flag ?a))
        :effect (ok ?a))
      (:action raise :parameters (?a - x) :precondition (go ?a) :effect (flag ?a)))";
    let t = task(
        domain,
        "(define (problem p) (:domain undef)
          (:objects a b c - x)
          (:init (= (w a) 5) (= (w b) 1) (go b))
          (:goal (ok a)))",
    );
    // a: w = 5 makes it true; b: w = 1, needs flag b (reachable); c: w undefined and never
    // flagged.
    assert_eq!(steps(&t), ["(a1 a)", "(a1 b)", "(raise b)"]);
    let ab = t.find_action("a1", &["b"]).unwrap();
    let pre = &t.actions[ab.index()].instant().unwrap().precondition;
    assert_eq!(t.condition_string(pre), "(flag b)");
    let aa = t.find_action("a1", &["a"]).unwrap();
    assert!(
        t.actions[aa.index()]
            .instant()
            .unwrap()
            .precondition
            .is_true()
    );
}

#[test]
fn atoms_never_deleted_fold_to_true_and_never_added_to_false() {
    let domain = "
    (define (domain fold)
      (:requirements :negative-preconditions)
      (:predicates (a) (b) (c) (d) (e))
      (:action x :parameters () :precondition (and (a) (not (c))) :effect (and (b) (e)))
      (:action y :parameters () :precondition (b) :effect (and (d) (not (e))))
      (:action z :parameters () :precondition (c) :effect (d)))";
    let t = task(
        domain,
        "(define (problem p) (:domain fold) (:objects) (:init (a) (e)) (:goal (and (d) (not (c)))))",
    );
    // a: initially true, never deleted → true; c: never added → false (z is unreachable,
    // the goal's (not c) is true); e is deleted by y, so it stays.
    assert_eq!(steps(&t), ["(x)", "(y)"]);
    assert_eq!(facts(&t), ["(b)", "(d)", "(e)"]);
    let x = t.find_action("x", &[]).unwrap();
    assert!(
        t.actions[x.index()]
            .instant()
            .unwrap()
            .precondition
            .is_true()
    );
    assert_eq!(t.condition_string(&t.goal), "(d)");
    assert_eq!(t.init, vec![t.find_fact("e", &[]).unwrap()]);
}

#[test]
fn adds_win_over_deletes_and_actions_without_effects_are_dropped() {
    let domain = "
    (define (domain ad)
      (:predicates (p) (q))
      (:action toggle :parameters () :precondition (q) :effect (and (not (p)) (p) (not (q)) (q)))
      (:action noop :parameters () :precondition (p) :effect (and))
      (:action set :parameters () :precondition (and) :effect (and (p) (not (q)))))";
    let t = task(
        domain,
        "(define (problem p) (:domain ad) (:objects) (:init (q)) (:goal (p)))",
    );
    assert_eq!(steps(&t), ["(set)", "(toggle)"]);
    let a = t.find_action("toggle", &[]).unwrap();
    let e = &t.actions[a.index()].instant().unwrap().effects;
    assert_eq!(e.add.len(), 2);
    assert!(e.del.is_empty());
}

#[test]
fn procedures_are_rejected_with_a_typed_error() {
    let domain = "
    (define (domain hpom)
      (:requirements :typing :durative-actions :numeric-fluents)
      (:types rover location)
      (:predicates (at ?r - rover ?l - location))
      (:functions (energy))
      (:processes proc1 proc2)
      (:durative-action move :parameters (?r - rover ?from ?to - location)
        :duration (= ?duration proc1)
        :condition (and (at start (at ?r ?from)) (at start (>= (energy) 80)))
        :effect (and (at end (at ?r ?to)) (at end (decrease (energy) proc2)))))";
    let err = try_task(
        domain,
        "(define (problem p) (:domain hpom) (:objects r - rover a b - location)
          (:init (at r a) (= (energy) 100)) (:goal (at r b)))",
        &GroundLimits::default(),
    )
    .unwrap_err();
    assert_eq!(
        err,
        GroundError::Procedure {
            place: "action `move`".into(),
            procedure: "proc1".into()
        }
    );
    assert!(err.to_string().contains("standard PDDL 2.1 form"));
}

#[test]
fn limits_give_typed_errors() {
    let problem = "(define (problem p) (:domain drive)
          (:objects a b c - place t1 t2 - truck)
          (:init (at t1 a) (at t2 a) (road a b) (road b c) (road a c)
                 (= (distance a b) 1) (= (distance b c) 1) (= (distance a c) 1)
                 (= (speed t1) 1) (= (speed t2) 1) (= (fuel t1) 9) (= (fuel t2) 9))
          (:goal (at t1 c)))";
    let few_actions = GroundLimits {
        max_actions: 3,
        ..GroundLimits::default()
    };
    match try_task(DRIVE, problem, &few_actions) {
        Err(GroundError::TooManyActions { limit: 3, schema }) => assert_eq!(schema, "drive"),
        other => panic!("expected TooManyActions, got {other:?}"),
    }
    let few_facts = GroundLimits {
        max_facts: 4,
        ..GroundLimits::default()
    };
    let err = try_task(DRIVE, problem, &few_facts).unwrap_err();
    assert!(
        matches!(err, GroundError::TooManyFacts { limit: 4, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("max_facts"));
    let t = try_task(DRIVE, problem, &GroundLimits::default()).unwrap();
    assert_eq!(t.actions.len(), 6);
}

#[test]
fn unreachable_goals_are_statically_false() {
    let t = task(
        WINDOWS,
        "(define (problem p) (:domain windows) (:objects o1 - obs)
          (:init (calibrated) (station-up)) (:goal (done o1)))",
    );
    assert!(t.actions.is_empty());
    assert!(t.goal.is_false());
    assert_eq!(t.goal.rest, Formula::False);
}

#[test]
fn metrics_fold_statics_and_keep_total_time() {
    let domain = "
    (define (domain m)
      (:requirements :numeric-fluents)
      (:predicates (p))
      (:functions (cost) (weight))
      (:action a :parameters () :precondition (and) :effect (and (p) (increase (cost) 2))))";
    let t = task(
        domain,
        "(define (problem p) (:domain m) (:objects) (:init (= (cost) 0) (= (weight) 3))
          (:goal (p)) (:metric minimize (+ (total-time) (* (weight) (cost)))))",
    );
    let m = t.metric.as_ref().unwrap();
    assert_eq!(t.expr_string(&m.expr), "(+ (total-time) (* 3 (cost)))");
    assert_eq!(m.expr.eval_metric(&[4.0], 10.0), Some(22.0));
    assert!(matches!(t.actions[0].kind, ActionKind::Instant(_)));
}

#[test]
fn faults_in_unchecked_input_are_errors_not_panics() {
    let domain = "(define (domain f) (:predicates (p ?x)) (:action a :parameters (?x) :precondition (p ?x) :effect (not (p ?x))))";
    let err = try_task(
        domain,
        "(define (problem p) (:domain f) (:objects o) (:init (q o)) (:goal (p o)))",
        &GroundLimits::default(),
    )
    .unwrap_err();
    assert_eq!(
        err,
        GroundError::UnknownPredicate {
            place: "init".into(),
            name: "q".into()
        }
    );
    let err = try_task(
        domain,
        "(define (problem p) (:domain f) (:objects o) (:init (p o z)) (:goal (p o)))",
        &GroundLimits::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            GroundError::Arity {
                expected: 1,
                found: 2,
                ..
            }
        ),
        "{err:?}"
    );
    let err = try_task(
        domain,
        "(define (problem p) (:domain f) (:objects o) (:init (p o)) (:goal (p nobody)))",
        &GroundLimits::default(),
    )
    .unwrap_err();
    assert!(matches!(err, GroundError::UnknownObject { .. }), "{err:?}");
}

#[test]
fn quantified_durative_conditions_and_bare_function_equality() {
    let domain = "
    (define (domain q)
      (:requirements :typing :durative-actions :universal-preconditions :numeric-fluents)
      (:types slot)
      (:predicates (free ?s - slot) (full) (armed))
      (:functions (level) (target))
      (:durative-action fill :parameters ()
        :duration (= ?duration 1)
        :condition (and (forall (?s - slot) (at start (free ?s))) (at end (= level target)))
        :effect (and (at end (full)) (forall (?s - slot) (at start (not (free ?s))))))
      (:action arm :parameters () :precondition (and) :effect (and (armed) (increase (level) 1))))";
    let t = task(
        domain,
        "(define (problem p) (:domain q) (:objects a b - slot)
          (:init (free a) (free b) (= (level) 0) (= (target) 2)) (:goal (full)))",
    );
    let f = t.find_action("fill", &[]).unwrap();
    let d = t.actions[f.index()].durative().unwrap();
    assert_eq!(t.condition_string(&d.at_start), "(and (free a) (free b))");
    assert_eq!(t.condition_string(&d.at_end), "(= (level) 2)");
    assert_eq!(d.start.del.len(), 2);
}

#[test]
fn facts_touched_by_actions_and_tils_stay_fluent() {
    let t = task(
        WINDOWS,
        "(define (problem p) (:domain windows)
          (:objects o1 - obs)
          (:init (calibrated) (station-up) (visible o1)
                 (at 10 (not (visible o1))) (at 20 (visible o1)) (at 20 (not (station-up))))
          (:goal (done o1)))",
    );
    assert_eq!(facts(&t), ["(done o1)", "(station-up)", "(visible o1)"]);
    assert_eq!(t.init.len(), 2);
    assert_eq!(t.tils.len(), 3);
    // Same time: file order.
    assert_eq!(t.facts[t.tils[1].fact.index()].to_string(), "(visible o1)");
    assert_eq!(t.facts[t.tils[2].fact.index()].to_string(), "(station-up)");
}

#[test]
fn long_sums_do_not_recurse_deeply() {
    let terms: Vec<String> = (0..50_000).map(|i| format!("{}", i % 3)).collect();
    let domain = format!(
        "(define (domain long) (:requirements :numeric-fluents) (:predicates (p))
          (:functions (x))
          (:action a :parameters () :precondition (< (x) (+ {})) :effect (and (p) (increase (x) 1))))",
        terms.join(" ")
    );
    let t = task(
        &domain,
        "(define (problem p) (:domain long) (:objects) (:init (= (x) 0)) (:goal (p)))",
    );
    let pre = &t.actions[0].instant().unwrap().precondition;
    assert_eq!(pre.num[0].rhs, Expr::Const(49_999.0));
}

#[test]
fn start_rules_use_invariants_that_no_start_can_add() {
    // `at` is only ever added at ends, so lift's invariant (at ?h ?p) must hold before it
    // starts: hoist h2 stands elsewhere and never lifts c, and put (which needs lifting h2 c)
    // is never built.
    let domain = "
    (define (domain hoist)
      (:requirements :typing :durative-actions)
      (:types hoist crate place)
      (:predicates (at ?x - object ?p - place) (lifting ?h - hoist ?c - crate) (free ?h - hoist)
                   (done ?c - crate))
      (:durative-action lift :parameters (?h - hoist ?c - crate ?p - place)
        :duration (= ?duration 1)
        :condition (and (over all (at ?h ?p)) (at start (at ?c ?p)) (at start (free ?h)))
        :effect (and (at start (lifting ?h ?c)) (at start (not (at ?c ?p))) (at start (not (free ?h)))))
      (:durative-action put :parameters (?h - hoist ?c - crate ?p - place)
        :duration (= ?duration 1)
        :condition (and (over all (at ?h ?p)) (at start (lifting ?h ?c)))
        :effect (and (at end (at ?c ?p)) (at end (done ?c)) (at end (free ?h))
                     (at end (not (lifting ?h ?c))))))";
    let t = task(
        domain,
        "(define (problem p) (:domain hoist) (:objects h1 h2 - hoist c - crate p1 p2 - place)
          (:init (at h1 p1) (at h2 p2) (at c p1) (free h1) (free h2)) (:goal (done c)))",
    );
    assert_eq!(steps(&t), ["(lift h1 c p1)", "(put h1 c p1)"]);
    assert!(t.find_fact("lifting", &["h2", "c"]).is_none());
    // Already in the lifted exploration: (lifting h2 c) and (at c p2) are never reached.
    assert_eq!(t.stats.reachable_atoms, 7);
}
