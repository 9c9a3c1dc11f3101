//! A lower bound on the makespan of every valid plan: the temporal *h^max* of the initial
//! state (Haslum & Geffner, "Heuristic Planning with Time and Resources", ECP 2001; the
//! temporal relaxed planning graph of CRIKEY3/POPF without its relaxed-plan extraction).
//!
//! Deletes, negative and disjunctive conditions and numeric conditions are ignored, and
//! every action may run as often and as concurrently as it likes. What is kept is time: a
//! fact is reached at the earliest time any relaxed schedule can add it. A durative action
//! starts once its at-start and over-all conditions (those its own start does not add) are
//! reached, adds its start effects then, and its end effects once its shortest duration has
//! passed and its at-end conditions are reached. A Dijkstra-like sweep over fact times
//! computes the least fixpoint. Facts true initially are reached at 0, facts a timed literal
//! adds at the literal's time.
//!
//! Why it is a bound: by induction over the happenings of any valid plan, every fact true
//! after a happening at time `t` was reached by the sweep at a time `≤ t` (each condition a
//! step needs holds when it needs it, so its start is not before the sweep's start for it,
//! and its end not before the sweep's end). A goal fact that is neither true initially nor
//! added by a timed literal must be added by a step of the plan, at a time `≤` the makespan.
//! So the latest such goal time is a lower bound. Durations count as their least allowed
//! value *minus the validator's tolerance* (VAL accepts a duration up to 1 ms short), and
//! state-dependent durations as zero, so the bound holds for every plan the validator accepts.
//!
//! The bound is often far below the optimum where agents must work in sequence (it sees no
//! resource contention); it is exact where one causal chain decides the makespan.

use crate::search::TICK;
use crate::task::{ActionKind, FactId, Task};
use crate::temporal::{RelaxedParts, positive};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The bound and how sure a plan at it is to be optimal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MakespanBound {
    /// No valid plan has a smaller makespan.
    pub makespan: f64,
    /// Steps on the chain of happenings that decides the bound: a plan within
    /// [`MakespanBound::tolerance`] of the bound cannot be beaten by more than the 1 ms
    /// separations and duration tolerance of that chain.
    pub chain: usize,
}

impl MakespanBound {
    /// How far above the bound a plan may be and still count as meeting it: 2 ms per step on
    /// the deciding chain (1 ms of duration tolerance and 1 ms of separation between
    /// happenings, which the relaxation leaves out).
    pub fn tolerance(&self) -> f64 {
        2.0 * TICK * self.chain as f64 + 1e-9
    }

    /// Whether a plan of makespan `makespan` meets the bound (see
    /// [`MakespanBound::tolerance`]).
    pub fn met_by(&self, makespan: f64) -> bool {
        makespan <= self.makespan + self.tolerance()
    }
}

/// One action of the relaxation.
struct Relaxed {
    /// Conditions needed at the start (and over all).
    start: Vec<FactId>,
    /// Conditions needed at the end.
    end: Vec<FactId>,
    add_start: Vec<FactId>,
    add_end: Vec<FactId>,
    /// The least duration, less the validator's tolerance (0 when state-dependent).
    duration: f64,
}

fn relax(task: &Task) -> Vec<Relaxed> {
    let relaxed = |a: &crate::task::Action| {
        let parts = RelaxedParts::of(&a.kind);
        let duration = match &a.kind {
            ActionKind::Instant(_) => 0.0,
            ActionKind::Durative(d) => d.constant_bounds().map_or(0.0, |b| (b.min - TICK).max(0.0)),
        };
        Relaxed {
            start: parts.start,
            end: parts.end,
            add_start: parts.add_start,
            add_end: parts.add_end,
            duration,
        }
    };
    task.actions.iter().map(relaxed).collect()
}

/// Non-negative times as ordered keys (the bits of a non-negative `f64` order as it does).
fn key(t: f64) -> u64 {
    t.max(0.0).to_bits()
}

/// The makespan bound of `task`, or `None` when some goal fact cannot be reached even
/// relaxed (then there is no plan to bound).
pub fn makespan_bound(task: &Task) -> Option<MakespanBound> {
    if task.goal.is_false() {
        return None;
    }
    let n = task.facts.len();
    let actions = relax(task);
    let mut time = vec![f64::INFINITY; n];
    // Steps on the chain that reached each fact.
    let mut depth = vec![0usize; n];
    let mut queue: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    let mut free = vec![false; n];
    for f in &task.init {
        if let Some(t) = time.get_mut(f.index()) {
            *t = 0.0;
            free[f.index()] = true;
            queue.push(Reverse((key(0.0), f.0)));
        }
    }
    for til in task.tils.iter().filter(|t| t.add) {
        let f = til.fact.index();
        if f < n {
            free[f] = true;
            if til.time < time[f] {
                time[f] = til.time.max(0.0);
                queue.push(Reverse((key(time[f]), til.fact.0)));
            }
        }
    }
    // Node `2 a` is the start of action `a` (it waits on the start conditions and adds the
    // start effects), node `2 a + 1` its end (it waits on all conditions): the start effects
    // are added as soon as the start conditions are reached, never later.
    let mut consumers: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut waiting: Vec<usize> = Vec::with_capacity(2 * actions.len());
    for (i, a) in actions.iter().enumerate() {
        for (node, conds) in [
            (2 * i, a.start.clone()),
            (2 * i + 1, [&a.start[..], &a.end[..]].concat()),
        ] {
            let mut conds = conds;
            conds.sort_unstable();
            conds.dedup();
            conds.retain(|f| f.index() < n);
            for f in &conds {
                consumers[f.index()].push(node as u32);
            }
            waiting.push(conds.len());
        }
    }
    let fire =
        |node: usize, time: &mut Vec<f64>, depth: &mut Vec<usize>, queue: &mut BinaryHeap<_>| {
            let Some(a) = actions.get(node / 2) else {
                return;
            };
            // The latest of some facts' times, with the chain depth of the latest one.
            let latest = |fs: &[FactId], time: &[f64], depth: &[usize]| {
                fs.iter()
                    .filter_map(|f| Some((*time.get(f.index())?, *depth.get(f.index())?)))
                    .fold((0.0, 0), |(t, d), (u, e)| {
                        if u > t || (u == t && e > d) {
                            (u, e)
                        } else {
                            (t, d)
                        }
                    })
            };
            let (s, ds) = latest(&a.start, time, depth);
            let (adds, t, d) = if node.is_multiple_of(2) {
                (&a.add_start, s, ds + 1)
            } else {
                let (e_cond, de) = latest(&a.end, time, depth);
                if e_cond > s + a.duration {
                    (&a.add_end, e_cond, de + 1)
                } else {
                    (&a.add_end, s + a.duration, ds + 1)
                }
            };
            for f in adds {
                let fi = f.index();
                if fi < time.len() && t < time[fi] {
                    time[fi] = t;
                    depth[fi] = d;
                    queue.push(Reverse((key(t), f.0)));
                }
            }
        };
    let ready: Vec<usize> = (0..waiting.len()).filter(|&k| waiting[k] == 0).collect();
    for node in ready {
        fire(node, &mut time, &mut depth, &mut queue);
    }
    while let Some(Reverse((k, f))) = queue.pop() {
        let fi = f as usize;
        if key(time[fi]) != k {
            continue;
        }
        for &node in &consumers[fi] {
            let w = &mut waiting[node as usize];
            *w -= 1;
            if *w == 0 {
                fire(node as usize, &mut time, &mut depth, &mut queue);
            }
        }
    }
    let mut goal = task.goal.pos.clone();
    positive(&task.goal.rest, &mut goal);
    let mut best = MakespanBound {
        makespan: 0.0,
        chain: 0,
    };
    for g in goal {
        let gi = g.index();
        if gi >= n || free[gi] {
            continue;
        }
        let t = time[gi];
        if !t.is_finite() {
            return None;
        }
        if t > best.makespan || (t == best.makespan && depth[gi] > best.chain) {
            best = MakespanBound {
                makespan: t,
                chain: depth[gi],
            };
        }
    }
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::{GroundLimits, ground};

    fn task(domain: &str, problem: &str) -> Task {
        let d = pddl::parse_domain(domain).unwrap_or_else(|e| panic!("{e:?}"));
        let p = pddl::parse_problem(problem).unwrap_or_else(|e| panic!("{e:?}"));
        ground(&d, &p, &GroundLimits::default()).unwrap_or_else(|e| panic!("{e}"))
    }

    const WALK: &str = "(define (domain walk)
  (:requirements :typing :durative-actions :timed-initial-literals)
  (:types place agent)
  (:predicates (at ?r - agent ?p - place) (link ?a ?b - place) (visited ?p - place)
               (beacon ?p - place))
  (:durative-action move
    :parameters (?r - agent ?a ?b - place)
    :duration (= ?duration 1)
    :condition (and (at start (at ?r ?a)) (over all (link ?a ?b)))
    :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b)) (at end (visited ?b))))
  (:durative-action survey
    :parameters (?r - agent ?p - place)
    :duration (= ?duration 5)
    :condition (and (over all (at ?r ?p)) (at end (beacon ?p)))
    :effect (at end (visited ?p))))";

    fn bound(problem: &str) -> MakespanBound {
        makespan_bound(&task(WALK, problem)).unwrap_or_else(|| panic!("no bound"))
    }

    #[test]
    fn a_chain_of_moves_bounds_by_its_length() {
        let b = bound(
            "(define (problem p) (:domain walk) (:objects a b c - place r - agent)
  (:init (at r a) (link a b) (link b c))
  (:goal (visited c)))",
        );
        // Two moves of 1 s, each allowed 1 ms short by the validator.
        assert!((b.makespan - 1.998).abs() < 1e-9, "{b:?}");
        assert_eq!(b.chain, 2);
        assert!(b.met_by(2.001) && !b.met_by(2.1));
    }

    #[test]
    fn agents_in_parallel_bound_by_the_longest_chain_not_the_sum() {
        let b = bound(
            "(define (problem p) (:domain walk) (:objects a b c d - place r s - agent)
  (:init (at r a) (at s c) (link a b) (link c d) (link d a))
  (:goal (and (visited b) (visited a))))",
        );
        // r reaches b in 1 s; s reaches a via d in 2 s; together 2, not 3.
        assert!((b.makespan - 1.998).abs() < 1e-9, "{b:?}");
    }

    #[test]
    fn end_conditions_and_timed_literals_are_waited_for() {
        // The survey may end only once the beacon is up at 7, and it takes 5 s: its end is
        // at 7, not at 5. A goal a timed literal adds counts nothing.
        let b = bound(
            "(define (problem p) (:domain walk) (:objects a b - place r - agent)
  (:init (at r a) (link a b) (at 7 (beacon a)) (at 9 (visited b)))
  (:goal (and (visited a) (visited b))))",
        );
        assert!((b.makespan - 7.0).abs() < 1e-9, "{b:?}");
    }

    #[test]
    fn an_unreachable_goal_has_no_bound() {
        let t = task(
            WALK,
            "(define (problem p) (:domain walk) (:objects a b - place r - agent)
  (:init (at r a))
  (:goal (visited b)))",
        );
        assert_eq!(makespan_bound(&t), None);
    }
}
