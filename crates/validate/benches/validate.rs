//! Validation speed against plan length: `cargo bench -p validate`.
//!
//! Builds a token-passing domain over a chain of N places, a plan of N durative moves (2N
//! happenings, plus a timed literal window every 100 moves), and reports the median time of
//! `validate` for several N: validation should grow linearly.

use std::time::{Duration, Instant};

fn task(n: usize) -> (String, String, String) {
    let domain = "(define (domain chain)
  (:requirements :typing :durative-actions :fluents :timed-initial-literals)
  (:types place)
  (:predicates (at ?p - place) (link ?a ?b - place) (open))
  (:functions (moves))
  (:durative-action move
    :parameters (?a ?b - place)
    :duration (= ?duration 2)
    :condition (and (at start (at ?a)) (at start (link ?a ?b)) (over all (open)))
    :effect (and (at start (not (at ?a))) (at end (at ?b)) (at end (increase (moves) 1)))))"
        .to_string();
    let mut objects = String::new();
    let mut init = String::from("(at p0) (open) (= (moves) 0)");
    for i in 0..=n {
        objects.push_str(&format!(" p{i}"));
        if i < n {
            init.push_str(&format!(" (link p{i} p{})", i + 1));
        }
    }
    let horizon = n as f64 * 2.001 + 10.0;
    init.push_str(&format!(" (at {horizon} (not (open)))"));
    let problem = format!(
        "(define (problem chain{n}) (:domain chain) (:objects{objects} - place)
  (:init {init}) (:goal (and (at p{n}) (>= (moves) {n}))) (:metric minimize (total-time)))"
    );
    let mut plan = String::new();
    for i in 0..n {
        plan.push_str(&format!(
            "{:.3}: (move p{i} p{}) [2.000]\n",
            i as f64 * 2.001,
            i + 1
        ));
    }
    (domain, problem, plan)
}

fn main() {
    println!(
        "{:>8} {:>11} {:>12} {:>14}",
        "steps", "happenings", "median ms", "µs/happening"
    );
    for n in [1_000usize, 4_000, 16_000] {
        let (d, p, pl) = task(n);
        let (Ok(domain), Ok(problem), Ok(plan)) = (
            pddl::parse_domain(&d),
            pddl::parse_problem(&p),
            pddl::parse_plan(&pl),
        ) else {
            println!("generated task does not parse");
            return;
        };
        let opts = validate::Options::default();
        let mut times: Vec<Duration> = Vec::new();
        let mut happenings = 0;
        for _ in 0..11 {
            let t = Instant::now();
            let r = validate::validate(&domain, &problem, &plan, &opts);
            times.push(t.elapsed());
            if !r.valid {
                println!(
                    "generated plan is invalid: {:?}",
                    r.failure.map(|f| f.to_string())
                );
                return;
            }
            happenings = r.happenings;
        }
        times.sort();
        let m = times[times.len() / 2].as_secs_f64();
        println!(
            "{n:>8} {happenings:>11} {:>12.2} {:>14.2}",
            m * 1e3,
            m * 1e6 / happenings.max(1) as f64
        );
    }
}
