//! End-to-end planning on the project's own problems (SPEC §3's compilations: behaviors as
//! durative actions, ordering propositions, windows as timed-literal pairs, energy
//! thresholds), each plan checked by the independent validator.

#![allow(clippy::unwrap_used)]

use planner::search::{Progress, Stop};
use planner::{Observer, SolveOptions, Solved};
use std::path::Path;
use std::time::{Duration, Instant};

struct Budget(Instant, Duration);

impl Observer for Budget {
    fn check(&mut self, _: &Progress) -> Option<Stop> {
        (self.0.elapsed() > self.1).then_some(Stop::Timeout)
    }
}

fn load(domain: &str, problem: &str) -> (pddl::Domain, pddl::Problem) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let d = std::fs::read_to_string(root.join(domain)).unwrap();
    let p = std::fs::read_to_string(root.join(problem)).unwrap();
    (
        pddl::parse_domain(&d).unwrap(),
        pddl::parse_problem(&p).unwrap(),
    )
}

fn solve_text(domain: &str, problem: &str, first_only: bool) -> Solved {
    let d = pddl::parse_domain(domain).unwrap();
    let p = pddl::parse_problem(problem).unwrap();
    assert_eq!(pddl::check_domain(&d), vec![]);
    assert_eq!(pddl::check_problem(&d, &p), vec![]);
    let mut options = SolveOptions::default();
    options.search.first_only = first_only;
    planner::solve(
        &d,
        &p,
        &options,
        &mut Budget(Instant::now(), Duration::from_secs(5)),
    )
    .unwrap()
}

fn solve(problem: &str) -> Solved {
    let (d, p) = load("tests/pddl/rover-comm/domain.pddl", problem);
    let mut b = Budget(Instant::now(), Duration::from_secs(5));
    planner::solve(&d, &p, &SolveOptions::default(), &mut b).unwrap()
}

fn start_of(plan: &pddl::Plan, action: &str) -> f64 {
    plan.steps
        .iter()
        .find(|s| s.action.text == action)
        .and_then(|s| s.time)
        .unwrap_or_else(|| panic!("no {action} in\n{plan}"))
}

#[test]
fn downlink_happens_inside_the_window_after_the_perception() {
    let Solved::Plan { best, .. } = solve("tests/pddl/rover-comm/p01.pddl") else {
        panic!("p01 is solvable")
    };
    let down = start_of(&best.plan, "downlink");
    assert!(down >= 66.001 - 1e-9, "{}", best.plan);
    assert!(down + 20.0 <= 188.999 + 1e-9, "{}", best.plan);
    assert!(
        start_of(&best.plan, "perceive") + 30.0 < down,
        "{}",
        best.plan
    );
    assert!((best.value - (down + 20.0)).abs() < 1e-6);
}

#[test]
fn a_behavior_waits_for_the_next_window_when_the_first_is_too_short() {
    let Solved::Plan { best, .. } = solve("tests/pddl/rover-comm/p02-next-window.pddl") else {
        panic!("p02 is solvable")
    };
    let down = start_of(&best.plan, "downlink");
    assert!((200.001..=280.0).contains(&down), "{}", best.plan);
}

#[test]
fn an_unreachable_goal_is_named() {
    let Solved::Unsolvable(why) = solve("tests/pddl/rover-comm/p03-unreachable.pddl") else {
        panic!("p03 is unsolvable")
    };
    assert!(why.contains("(at yutu2 s3)"), "{why}");
}

#[test]
fn an_energy_threshold_that_cannot_be_met_exhausts_the_space() {
    assert!(matches!(
        solve("tests/pddl/rover-comm/p04-low-energy.pddl"),
        Solved::Unsolvable(_)
    ));
}

const CHARGE_DOMAIN: &str = "(define (domain charge)
  (:requirements :typing :durative-actions :fluents :duration-inequalities)
  (:types rover place)
  (:predicates (at ?r - rover ?p - place) (road ?a ?b - place) (sunny ?p - place))
  (:functions (energy ?r - rover) (dist ?a ?b - place) (speed ?r - rover) (rate ?r - rover))
  (:durative-action drive
    :parameters (?r - rover ?a ?b - place)
    :duration (= ?duration (/ (dist ?a ?b) (speed ?r)))
    :condition (and (at start (at ?r ?a)) (at start (road ?a ?b))
                    (at start (>= (energy ?r) (dist ?a ?b))))
    :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b))
                 (at start (decrease (energy ?r) (dist ?a ?b)))))
  (:durative-action charge
    :parameters (?r - rover ?p - place)
    :duration (and (>= ?duration 10) (<= ?duration 50))
    :condition (and (over all (at ?r ?p)) (at start (sunny ?p)))
    :effect (at end (increase (energy ?r) (* ?duration (rate ?r))))))";

#[test]
fn numeric_durations_inequalities_and_energy_effects() {
    let problem = "(define (problem c1) (:domain charge)
      (:objects r - rover a b c - place)
      (:init (at r a) (road a b) (road b c) (sunny b) (= (energy r) 12)
             (= (dist a b) 10) (= (dist b c) 20) (= (speed r) 2) (= (rate r) 1))
      (:goal (at r c)))";
    let Solved::Plan { best, .. } = solve_text(CHARGE_DOMAIN, problem, true) else {
        panic!("solvable after charging at b")
    };
    let text = best.plan.to_string();
    assert!(text.contains("(charge r b)"), "{text}");
    assert!(text.contains("(drive r a b) [5.000]"), "{text}");
    assert!(text.contains("(drive r b c) [10.000]"), "{text}");
}

#[test]
fn a_deadline_too_early_makes_the_problem_unsolvable() {
    let domain = "(define (domain dl) (:requirements :durative-actions :timed-initial-literals)
      (:predicates (open) (done))
      (:durative-action work :parameters () :duration (= ?duration 10)
        :condition (over all (open)) :effect (at end (done))))";
    let ok =
        "(define (problem ok) (:domain dl) (:init (open) (at 10.5 (not (open)))) (:goal (done)))";
    let late =
        "(define (problem late) (:domain dl) (:init (open) (at 9.5 (not (open)))) (:goal (done)))";
    assert!(matches!(solve_text(domain, ok, false), Solved::Plan { .. }));
    assert!(matches!(
        solve_text(domain, late, false),
        Solved::Unsolvable(_)
    ));
}

#[test]
fn anytime_search_reports_improving_plans_and_is_deterministic() {
    struct Count(Vec<f64>, Instant);
    impl Observer for Count {
        fn check(&mut self, _: &Progress) -> Option<Stop> {
            (self.1.elapsed() > Duration::from_secs(3)).then_some(Stop::Timeout)
        }
        fn plan_found(&mut self, _: &pddl::Plan, value: f64, _: &Progress) {
            self.0.push(value);
        }
    }
    let (d, p) = load(
        "tests/pddl/rover-comm/domain.pddl",
        "tests/pddl/rover-comm/p01.pddl",
    );
    let run = || {
        let mut c = Count(Vec::new(), Instant::now());
        let r = planner::solve(&d, &p, &SolveOptions::default(), &mut c).unwrap();
        (c.0, matches!(r, Solved::Plan { .. }))
    };
    let (a, solved) = run();
    assert!(solved);
    assert!(a.windows(2).all(|w| w[1] < w[0]), "{a:?}");
    assert_eq!(run().0, a);
}

/// A cancellation token: another thread sets the flag, the search stops at its next check
/// (every few hundred expansions) and says so; progress reports arrive meanwhile.
struct Cancellable {
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
    reports: u64,
    last_expanded: u64,
}

impl Observer for Cancellable {
    fn check(&mut self, p: &Progress) -> Option<Stop> {
        assert!(p.expanded >= self.last_expanded, "progress only grows");
        self.last_expanded = p.expanded;
        self.reports += 1;
        self.flag
            .load(std::sync::atomic::Ordering::SeqCst)
            .then_some(Stop::Cancelled)
    }
}

#[test]
fn a_cancelled_search_stops_promptly_and_says_why() {
    let (d, p) = load("tests/pddl/holes/domain.pddl", "tests/pddl/holes/p10.pddl");
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let setter = {
        let flag = flag.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(300));
            flag.store(true, std::sync::atomic::Ordering::SeqCst);
            Instant::now()
        })
    };
    let mut obs = Cancellable {
        flag,
        reports: 0,
        last_expanded: 0,
    };
    let r = planner::solve(&d, &p, &SolveOptions::default(), &mut obs).unwrap();
    let stopped_at = Instant::now();
    let set_at = setter.join().unwrap();
    assert!(matches!(r, Solved::Stopped(Stop::Cancelled)), "{r:?}");
    assert!(obs.reports > 1, "progress was reported while searching");
    // Debug build, a loaded machine: still well under a second from the flag to the stop.
    assert!(
        stopped_at.duration_since(set_at) < Duration::from_secs(1),
        "stopped {:?} after the cancel",
        stopped_at.duration_since(set_at)
    );
}

fn solve_threads(domain: &str, problem: &str, threads: usize, limit: Duration) -> Solved {
    let (d, p) = load(domain, problem);
    let options = SolveOptions {
        threads,
        ..SolveOptions::default()
    };
    planner::solve(&d, &p, &options, &mut Budget(Instant::now(), limit)).unwrap()
}

#[test]
fn two_threads_prove_unsolvability_and_find_valid_plans() {
    // The other thread's exhaustion ends the search for both, well before the limit.
    let start = Instant::now();
    assert!(matches!(
        solve_threads(
            "tests/pddl/rover-comm/domain.pddl",
            "tests/pddl/rover-comm/p04-low-energy.pddl",
            2,
            Duration::from_secs(20)
        ),
        Solved::Unsolvable(_)
    ));
    assert!(start.elapsed() < Duration::from_secs(15));
    // Plans found on either thread are validated by the main one before they count.
    let two = solve_threads(
        "tests/pddl/rover-comm/domain.pddl",
        "tests/pddl/rover-comm/p01.pddl",
        2,
        Duration::from_secs(2),
    );
    let Solved::Plan { best: b, .. } = two else {
        panic!("p01 is solvable")
    };
    let (d, p) = load(
        "tests/pddl/rover-comm/domain.pddl",
        "tests/pddl/rover-comm/p01.pddl",
    );
    let report = validate::validate(&d, &p, &b.plan, &validate::Options::default());
    assert!(report.valid, "{}", b.plan);
    assert!((report.value.unwrap_or(report.makespan) - b.value).abs() < 1e-6);
}

#[test]
fn a_cancelled_search_on_two_threads_stops_promptly() {
    let (d, p) = load("tests/pddl/holes/domain.pddl", "tests/pddl/holes/p10.pddl");
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let setter = flag.clone();
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        setter.store(true, std::sync::atomic::Ordering::SeqCst);
    });
    let mut c = Cancellable {
        flag,
        reports: 0,
        last_expanded: 0,
    };
    let options = SolveOptions {
        threads: 2,
        ..SolveOptions::default()
    };
    let start = Instant::now();
    let r = planner::solve(&d, &p, &options, &mut c).unwrap();
    assert!(matches!(r, Solved::Stopped(Stop::Cancelled)), "{r:?}");
    assert!(start.elapsed() < Duration::from_secs(5));
}

/// A rover at `a` must visit `b` and `c`: `b` is 40 s away, `c` 10 s, and `b` and `c` are
/// 10 s apart. Both first legs are in the relaxed plan (two steps either way), and the
/// search generates the one to `b` first.
const TWO_VISITS_DOMAIN: &str = "(define (domain two-visits)
  (:requirements :typing :durative-actions :fluents)
  (:types place)
  (:predicates (at ?p - place) (visited ?p - place) (road ?from ?to - place))
  (:functions (length ?from ?to - place))
  (:durative-action drive :parameters (?from ?to - place)
    :duration (= ?duration (length ?from ?to))
    :condition (and (at start (at ?from)) (over all (road ?from ?to)))
    :effect (and (at start (not (at ?from))) (at end (at ?to)) (at end (visited ?to)))))";

const TWO_VISITS_PROBLEM: &str = "(define (problem two-visits-1) (:domain two-visits)
  (:objects a b c - place)
  (:init (at a) (road a b) (road a c) (road b c) (road c b)
    (= (length a b) 40) (= (length a c) 10) (= (length b c) 10) (= (length c b) 10))
  (:goal (and (visited b) (visited c))))";

struct Unlimited;

impl planner::search::Control for Unlimited {
    fn check(&mut self, _: &Progress) -> Option<Stop> {
        None
    }
}

fn first_plan_makespan(makespan_guidance: bool) -> f64 {
    let d = pddl::parse_domain(TWO_VISITS_DOMAIN).unwrap();
    let p = pddl::parse_problem(TWO_VISITS_PROBLEM).unwrap();
    let task = planner::ground(&d, &p, &Default::default()).unwrap();
    let options = planner::search::Options {
        first_only: true,
        makespan_guidance,
        ..Default::default()
    };
    match planner::search::search(&task, &options, &mut Unlimited) {
        planner::search::Outcome::Solved { plans, .. } => plans.last().unwrap().makespan(),
        other => panic!("{other:?}"),
    }
}

#[test]
fn ties_broken_by_the_promised_makespan_take_the_shorter_way() {
    assert!((first_plan_makespan(true) - 20.0).abs() < 0.01);
    // The control: first in, first out drives to `b` first.
    assert!(first_plan_makespan(false) > 45.0);
}

/// Whether solving told a makespan bound.
struct BoundTold(bool);

impl Observer for BoundTold {
    fn check(&mut self, _: &Progress) -> Option<Stop> {
        None
    }
    fn bound_known(&mut self, _: &planner::MakespanBound) {
        self.0 = true;
    }
}

fn bound_told(problem: &str) -> bool {
    let d = pddl::parse_domain(TWO_VISITS_DOMAIN).unwrap();
    let p = pddl::parse_problem(problem).unwrap();
    let mut told = BoundTold(false);
    let solved = planner::solve(&d, &p, &SolveOptions::default(), &mut told).unwrap();
    assert!(matches!(solved, Solved::Plan { .. }), "{solved:?}");
    told.0
}

#[test]
fn a_makespan_bound_is_told_only_where_the_value_is_the_makespan() {
    // Without a metric the value is the step count (VAL's), which the bound does not bound.
    assert!(!bound_told(TWO_VISITS_PROBLEM));
    let timed = TWO_VISITS_PROBLEM.replace(
        "(:goal (and (visited b) (visited c))))",
        "(:goal (and (visited b) (visited c))) (:metric minimize (total-time)))",
    );
    assert!(bound_told(&timed));
}
