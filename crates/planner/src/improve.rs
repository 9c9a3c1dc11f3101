//! Plan-neighbourhood improvement for makespan: a large neighbourhood search over plans
//! (destroy and repair, Shaw 1998) in the spirit of LPG's action-graph moves (Gerevini,
//! Saetti & Serina 2003: remove the actions of a flaw, insert others, reschedule) and of
//! plan adaptation, run beside the search configurations of the anytime phase.
//!
//! The first plans of the sequential phase tend to give most of the work to one agent (one
//! satellite takes every image, one rover every sample), and searching again under a makespan
//! bound rarely moves that work elsewhere. A *move* here does:
//!
//! 1. **Destroy.** Pick a goal fact whose achieving step ends late in the incumbent, and one
//!    object of that step (the agent, the instrument, ...). Remove the step and the steps of
//!    that object that served it: those after the object's previous goal-achieving step. A
//!    second, wider move also removes the steps that handed the goal's objects to the agent
//!    earlier (the boarding of a passenger, the loading of a package, the sample a rover took
//!    before its previous goal), found by following the goal step's conditions that name
//!    both back to their achievers.
//! 2. **Replay.** Run the remaining steps one at a time from the initial state; a step whose
//!    conditions no longer hold is first replaced by a *sibling* (the same schema on the same
//!    objects but for at most two, such as the passenger counts a domain keeps in objects),
//!    and dropped when none runs (its object's later work, for instance). Only the wider and
//!    the earlier moves (below) replay so; they are tried after the others.
//! 3. **Repair.** From the replayed state, search (the sequential engine, a few thousand
//!    expansions) for the goal fact with every action of that object *disabled*: another
//!    agent must do the work (**reassignment**). Then search for whatever of the whole goal the
//!    drop cascade undid. A second kind of move keeps the object allowed, which re-plans the
//!    chain at the end (**reordering**: the object does its goals in another order); a third
//!    re-plans it *before* the object's previous goal chain and replays the rest after it
//!    (**reordering earlier**: an agent that waits for its earlier goal does the later one
//!    in the meantime).
//! 4. **Reschedule.** The steps in sequence go through slack removal
//!    ([`crate::schedule::compress`]), which lifts them to the partial order of their
//!    happenings: work moved to an idle agent runs in parallel with the rest.
//!
//! Only a candidate whose rescheduled makespan beats the incumbent goes on to the caller
//! ([`Control::improved`]), which eliminates redundant steps, compresses and **validates the
//! printed plan** (crate `validate`): an invalid candidate is never reported. Moves are
//! deterministic and are tried latest goal first; a new incumbent restarts the list. The
//! moves may cost, in expansions of their repair searches (and one per replayed step), as
//! many as the search configurations have made: they never take more than about half of
//! the anytime phase from the searches that find the other improvements.
//!
//! Limits: tasks without timed literals and whose value is the makespan; the destroy step's
//! notion of "the object's work" is syntactic (steps naming the object).

use crate::schedule::compress;
use crate::search::{
    self, Control, Outcome, Progress, Schedule, State, Step, Stop, TICK, apply_effects, at_end,
    at_start, tick_at_or_after,
};
use crate::task::{ActionKind, Condition, FactId, GroundAtom, Task};

/// Expansions of each repair search.
const REPAIR_EXPANSIONS: u64 = 4000;
/// How many of the latest goals each incumbent's moves start from.
const LATEST_GOALS: usize = 12;

/// Moves of one turn at most (a turn comes after each search configuration's slice).
const MOVES_PER_TURN: usize = 16;

/// How one move went.
enum Tried {
    /// The caller asked to stop.
    Stopped(Stop),
    /// The incumbent improved.
    Improved,
    /// Tried, no better.
    NoBetter,
    /// Nothing to try: no incumbent, or every move on it tried.
    Idle,
}

/// One destroy-and-repair move.
#[derive(Clone, Debug)]
struct Move {
    /// The goal fact whose chain is re-planned.
    goal: FactId,
    /// Steps of the incumbent to remove.
    remove: Vec<usize>,
    /// The object whose actions the repair may not use, if any.
    disable: Option<String>,
    /// Where the repair goes: before this step of the incumbent (the rest replayed after
    /// it), or after all of it.
    before: Option<usize>,
    /// Whether the replay replaces a step that no longer runs by a sibling
    /// ([`replay_adapting`]) before it drops it.
    adapt: bool,
}

/// The neighbourhood search's state between turns.
pub(crate) struct Improver {
    /// The makespan of the incumbent the moves were made for.
    built_for: f64,
    moves: Vec<Move>,
    /// For each schema and argument position, whether more than one object fills it (only
    /// such objects can hand their work to another).
    replaceable: Vec<Vec<bool>>,
    /// Expansions the moves have cost so far (their repair searches, and one per replayed
    /// step).
    spent: u64,
    /// For each schema, its ground actions in id order (where a step's siblings are).
    by_schema: Vec<Vec<u32>>,
}

impl Improver {
    /// An improver for `task`, or `None` where it does not apply (timed literals, or a
    /// metric other than the makespan).
    pub(crate) fn new(task: &Task, value_is_makespan: bool) -> Option<Self> {
        if !task.tils.is_empty() || !value_is_makespan {
            return None;
        }
        let schemas = task.actions.iter().map(|a| a.schema + 1).max().unwrap_or(0);
        let mut seen: Vec<Vec<Option<&str>>> = vec![Vec::new(); schemas];
        let mut replaceable: Vec<Vec<bool>> = vec![Vec::new(); schemas];
        let mut by_schema: Vec<Vec<u32>> = vec![Vec::new(); schemas];
        for (id, a) in task.actions.iter().enumerate() {
            by_schema[a.schema].push(id as u32);
            let (s, r) = (&mut seen[a.schema], &mut replaceable[a.schema]);
            s.resize(s.len().max(a.args.len()), None);
            r.resize(r.len().max(a.args.len()), false);
            for (k, arg) in a.args.iter().enumerate() {
                match s[k] {
                    None => s[k] = Some(arg),
                    Some(o) if o != arg => r[k] = true,
                    Some(_) => {}
                }
            }
        }
        Some(Improver {
            built_for: f64::NAN,
            moves: Vec::new(),
            replaceable,
            spent: 0,
            by_schema,
        })
    }

    /// Up to [`MOVES_PER_TURN`] moves from the incumbent, until one improves it or the
    /// moves have cost `allowance` expansions in all (the search configurations' own, so that
    /// the moves never take more than half of the phase); `Some` when the caller asked to
    /// stop during them.
    pub(crate) fn turn(
        &mut self,
        task: &Task,
        control: &mut dyn Control,
        allowance: u64,
    ) -> Option<Stop> {
        for _ in 0..MOVES_PER_TURN {
            if self.spent >= allowance {
                return None;
            }
            match self.one_move(task, control) {
                Tried::Stopped(stop) => return Some(stop),
                Tried::Improved | Tried::Idle => return None,
                Tried::NoBetter => {}
            }
        }
        None
    }

    /// One move from the incumbent.
    fn one_move(&mut self, task: &Task, control: &mut dyn Control) -> Tried {
        let Some(incumbent) = control.incumbent() else {
            return Tried::Idle;
        };
        let makespan = incumbent.makespan();
        if makespan.to_bits() != self.built_for.to_bits() {
            self.built_for = makespan;
            self.moves = self.moves_for(task, &incumbent);
        }
        let Some(m) = self.moves.pop() else {
            return Tried::Idle;
        };
        let mut sub = Sub {
            parent: control,
            stop: None,
            expanded: 0,
            running: 0,
        };
        let candidate = apply(task, &self.by_schema, &incumbent, &m, &mut sub);
        // A move costs its repairs' expansions and one per step replayed.
        self.spent += sub.expanded + incumbent.steps.len() as u64;
        if let Some(stop) = sub.stop {
            return Tried::Stopped(stop);
        }
        let Some(candidate) = candidate else {
            return Tried::NoBetter;
        };
        let better = compress(task, &candidate)
            .is_some_and(|c| c.makespan() < makespan - TICK / 2.0)
            || candidate.makespan() < makespan - TICK / 2.0;
        if better {
            let progress = Progress {
                best: Some(makespan),
                ..Progress::default()
            };
            control.improved(&candidate, &progress);
            let now = control.incumbent().map_or(makespan, |s| s.makespan());
            if now < makespan {
                return Tried::Improved;
            }
        }
        Tried::NoBetter
    }

    /// The moves from `plan`, the one to try first last.
    fn moves_for(&self, task: &Task, plan: &Schedule) -> Vec<Move> {
        let steps = &plan.steps;
        let init = task.init_state();
        let goals: Vec<FactId> = task
            .goal
            .pos
            .iter()
            .copied()
            .filter(|g| !init.contains(*g))
            .collect();
        let adds: Vec<Vec<FactId>> = steps
            .iter()
            .map(|s| {
                task.action(s.action)
                    .map(|a| a.facts_added())
                    .unwrap_or_default()
            })
            .collect();
        let is_goal_step = |j: usize| adds[j].iter().any(|f| goals.binary_search(f).is_ok());
        // Each goal's last achiever, latest end first.
        let mut achieved: Vec<(f64, FactId, usize)> = goals
            .iter()
            .filter_map(|g| {
                let i = (0..steps.len()).rev().find(|&j| adds[j].contains(g))?;
                let s = &steps[i];
                Some((s.time + s.duration.unwrap_or(0.0), *g, i))
            })
            .collect();
        achieved.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        // The first round's moves come first, in their order; the wider and earlier ones
        // after them (they cost more, and help where the first ones cannot).
        let mut out = Vec::new();
        let mut second = Vec::new();
        for &(_, goal, i) in achieved.iter().take(LATEST_GOALS) {
            let Some(action) = task.action(steps[i].action) else {
                continue;
            };
            let mut first_chain = None;
            for (k, o) in action.args.iter().enumerate() {
                let swappable = self
                    .replaceable
                    .get(action.schema)
                    .and_then(|r| r.get(k))
                    .copied()
                    .unwrap_or(false);
                if !swappable {
                    continue;
                }
                let names = |j: usize| {
                    task.action(steps[j].action)
                        .is_some_and(|a| a.args.iter().any(|x| x == o))
                };
                let from = (0..i).rev().find(|&j| names(j) && is_goal_step(j));
                let chain: Vec<usize> = (from.map_or(0, |f| f + 1)..=i)
                    .filter(|&j| names(j))
                    .collect();
                first_chain.get_or_insert_with(|| chain.clone());
                // The goal's object may have come to the agent earlier (a passenger boarded,
                // a package loaded, a sample taken before the agent's previous goal): a
                // second move removes that too, or the object stays with the agent and no
                // other can finish its goal.
                let mut wider = chain.clone();
                wider.extend(
                    handed_over(task, steps, &adds, i, o, goal)
                        .into_iter()
                        .filter(|j| !chain.contains(j)),
                );
                wider.sort_unstable();
                let widened = wider.len() > chain.len();
                // The object's previous goal chain starts here: doing this goal before it
                // (**reordering earlier**) lets an agent that waits for its earlier goal do
                // the later one in the meantime.
                let earlier = from.map(|f| {
                    let before = (0..f).rev().find(|&j| names(j) && is_goal_step(j));
                    (before.map_or(0, |b| b + 1)..=f)
                        .find(|&j| names(j))
                        .unwrap_or(f)
                });
                out.push(Move {
                    goal,
                    remove: chain.clone(),
                    disable: Some(o.clone()),
                    before: None,
                    adapt: false,
                });
                if widened {
                    second.push(Move {
                        goal,
                        remove: wider,
                        disable: Some(o.clone()),
                        before: None,
                        adapt: true,
                    });
                }
                if let Some(p) = earlier {
                    second.push(Move {
                        goal,
                        remove: chain,
                        disable: None,
                        before: Some(p),
                        adapt: true,
                    });
                }
            }
            if let Some(chain) = first_chain {
                out.push(Move {
                    goal,
                    remove: chain,
                    disable: None,
                    before: None,
                    adapt: false,
                });
            }
        }
        out.extend(second);
        out.reverse();
        out
    }
}

/// The steps before step `i` that gave the goal's objects to `agent`: walking back from
/// `i` through the facts its conditions need that name both `agent` and an object of
/// `goal` (`(boarded p3 slow0)`, `(in package1 truck1)`, `(have_soil_analysis rover0 wp2)`),
/// each fact's last achiever before the step that needs it, and so on from there.
fn handed_over(
    task: &Task,
    steps: &[Step],
    adds: &[Vec<FactId>],
    i: usize,
    agent: &str,
    goal: FactId,
) -> Vec<usize> {
    let Some(goal_args) = task.fact(goal).map(|g| &g.args) else {
        return Vec::new();
    };
    let links = |f: &FactId| {
        task.fact(*f).is_some_and(|a| {
            a.args.iter().any(|x| x == agent) && a.args.iter().any(|x| goal_args.contains(x))
        })
    };
    let mut found = Vec::new();
    let mut todo = vec![i];
    while let Some(k) = todo.pop() {
        let Some(action) = task.action(steps[k].action) else {
            continue;
        };
        let needs: Vec<FactId> = match &action.kind {
            ActionKind::Instant(a) => a.precondition.pos.clone(),
            ActionKind::Durative(d) => [&d.at_start.pos, &d.over_all.pos, &d.at_end.pos]
                .into_iter()
                .flatten()
                .copied()
                .collect(),
        };
        for f in needs.iter().filter(|f| links(f)) {
            if let Some(j) = (0..k).rev().find(|&j| adds[j].contains(f))
                && !found.contains(&j)
            {
                found.push(j);
                todo.push(j);
            }
        }
    }
    found
}

/// The control of a repair search: it stops when the caller's control says so, reports
/// nothing and prunes nothing (its times are not the plan's).
struct Sub<'c> {
    parent: &'c mut dyn Control,
    stop: Option<Stop>,
    /// Expansions of the repair searches so far, as last checked (every 256).
    expanded: u64,
    /// The running repair search's expansions at its last check.
    running: u64,
}

impl Sub<'_> {
    /// The running repair search has ended: its expansions count.
    fn finish_search(&mut self) {
        self.expanded += std::mem::take(&mut self.running);
    }
}

impl Control for Sub<'_> {
    fn check(&mut self, progress: &Progress) -> Option<Stop> {
        self.running = progress.expanded;
        let stop = self.parent.check(progress);
        if stop.is_some() {
            self.stop = stop;
        }
        stop
    }
}

/// The candidate plan of move `m` on `plan`, in sequence (one step at a time), or `None`
/// when a repair finds nothing.
fn apply(
    task: &Task,
    by_schema: &[Vec<u32>],
    plan: &Schedule,
    m: &Move,
    control: &mut Sub<'_>,
) -> Option<Schedule> {
    let cut = m.before.unwrap_or(plan.steps.len());
    let kept = |range: std::ops::Range<usize>| -> Vec<Step> {
        range
            .filter(|j| !m.remove.contains(j))
            .filter_map(|j| plan.steps.get(j).cloned())
            .collect()
    };
    let start = State::at_rest(task.init_state(), task.init_nums.clone());
    let play = |state, steps: &[Step]| match m.adapt {
        true => replay_adapting(task, by_schema, state, steps),
        false => replay(task, state, steps),
    };
    let (mut steps, state) = play(start, &kept(0..cut));
    let goal = Condition {
        pos: vec![m.goal],
        ..Condition::truth()
    };
    let (more, state) = repair(task, state, goal, m.disable.as_deref(), control)?;
    steps.extend(more);
    let (more, state) = play(state, &kept(cut..plan.steps.len()));
    steps.extend(more);
    if !task.goal.holds_in(&state.facts, &state.nums, None) {
        let (more, _) = repair(task, state, task.goal.clone(), None, control)?;
        steps.extend(more);
    }
    Some(in_sequence(steps))
}

/// A plan from `state` to `goal` that uses no action naming `disable`, replayed: its steps
/// and the state after them.
fn repair(
    task: &Task,
    state: State,
    goal: Condition,
    disable: Option<&str>,
    control: &mut Sub<'_>,
) -> Option<(Vec<Step>, State)> {
    if goal.holds_in(&state.facts, &state.nums, None) {
        return Some((Vec::new(), state));
    }
    let sub = restart(task, &state, goal, disable);
    let options = search::Options {
        first_only: true,
        sequential: true,
        max_expansions: REPAIR_EXPANSIONS,
        memory_limit: 256 << 20,
        ..search::Options::default()
    };
    let outcome = search::search(&sub, &options, control);
    control.finish_search();
    let plan = match outcome {
        Outcome::Solved { mut plans, .. } => plans.pop()?,
        _ => return None,
    };
    let (steps, after) = replay(task, state, &plan.steps);
    (steps.len() == plan.steps.len()).then_some((steps, after))
}

/// `task` from `state` to `goal`, with the actions naming `disable` made inapplicable (their
/// start needs a fact that never holds, so the relaxation knows too).
fn restart(task: &Task, state: &State, goal: Condition, disable: Option<&str>) -> Task {
    let mut sub = task.clone();
    sub.init = state
        .facts
        .iter()
        .filter(|f| f.index() < task.facts.len())
        .collect();
    sub.init_nums.clone_from(&state.nums);
    sub.goal = goal;
    if let Some(o) = disable {
        let never = FactId(sub.facts.len() as u32);
        sub.facts.push(GroundAtom {
            name: "hpom-disabled".into(),
            args: Vec::new(),
        });
        for a in sub
            .actions
            .iter_mut()
            .filter(|a| a.args.iter().any(|x| x == o))
        {
            match &mut a.kind {
                ActionKind::Instant(i) => i.precondition.pos.push(never),
                ActionKind::Durative(d) => d.at_start.pos.push(never),
            }
        }
        sub.rebuild_index();
    }
    sub
}

/// The duration step `step` takes in `state`: its own if still allowed, else the least
/// allowed (as the search chooses); `None` when none is.
fn duration_in(task: &Task, state: &State, step: &Step) -> Option<Option<f64>> {
    let Some(d) = task.action(step.action)?.durative() else {
        return Some(None);
    };
    let b = d.bounds_in(&state.nums)?;
    if !b.is_feasible() {
        return None;
    }
    let allowed = |v: f64| {
        (v > b.min || (v == b.min && !b.min_strict)) && (v < b.max || (v == b.max && !b.max_strict))
    };
    let v = match step.duration {
        Some(v) if allowed(v) => v,
        _ if b.is_fixed() => b.min,
        _ => if b.min_strict { b.min + TICK } else { b.min }.max(TICK),
    };
    (allowed(v) && (v == 0.0 || v >= TICK)).then_some(Some(v))
}

/// Runs `steps` one at a time from `state` (each durative step starts, then ends, before the
/// next), dropping every step that cannot run where it is; the steps kept (with the
/// durations they ran with) and the state after them.
/// [`replay`], but a step that no longer runs is first replaced by a sibling that does: the
/// same action schema on the same objects but for at most [`SIBLING_DIFFERENCES`] of them
/// (`(board p1 slow0 n1 n0 n1)` for `(board p1 slow0 n1 n1 n2)` once an earlier passenger is
/// gone: the count the domain keeps in objects changed, the step's purpose did not).
/// Without it, removing one step of an agent drops all its later work.
fn replay_adapting(
    task: &Task,
    by_schema: &[Vec<u32>],
    mut state: State,
    steps: &[Step],
) -> (Vec<Step>, State) {
    let mut kept = Vec::new();
    for step in steps {
        let next = run_one(task, &state, step).or_else(|| sibling(task, by_schema, &state, step));
        if let Some(next) = next {
            state = next.1;
            kept.push(next.0);
        }
    }
    (kept, state)
}

/// Most arguments a sibling of a step may differ in ([`replay_adapting`]).
const SIBLING_DIFFERENCES: usize = 2;

/// The first action (by id) of `step`'s schema (`by_schema`) that differs from it in at most
/// [`SIBLING_DIFFERENCES`] arguments, and runs in `s`.
fn sibling(task: &Task, by_schema: &[Vec<u32>], s: &State, step: &Step) -> Option<(Step, State)> {
    let action = task.action(step.action)?;
    let near = |b: &crate::task::Action| {
        b.args.len() == action.args.len()
            && b.args
                .iter()
                .zip(&action.args)
                .filter(|(x, y)| x != y)
                .count()
                <= SIBLING_DIFFERENCES
    };
    (by_schema.get(action.schema)?.iter())
        .filter(|&&k| k != step.action.0 && near(&task.actions[k as usize]))
        .find_map(|&k| {
            let candidate = Step {
                action: crate::task::ActionId(k),
                ..step.clone()
            };
            run_one(task, s, &candidate)
        })
}

fn replay(task: &Task, mut state: State, steps: &[Step]) -> (Vec<Step>, State) {
    let mut kept = Vec::new();
    for step in steps {
        if let Some(next) = run_one(task, &state, step) {
            state = next.1;
            kept.push(next.0);
        }
    }
    (kept, state)
}

/// The state after `step` alone from `s`, if it can run there.
fn run_one(task: &Task, s: &State, step: &Step) -> Option<(Step, State)> {
    let action = task.action(step.action)?;
    let duration = duration_in(task, s, step)?;
    let mut n = s.clone();
    match &action.kind {
        ActionKind::Instant(i) => {
            if !i.precondition.holds_in(&s.facts, &s.nums, None)
                || !apply_effects(&i.effects, at_start, s, None, &mut n)
            {
                return None;
            }
        }
        ActionKind::Durative(d) => {
            let dur = duration?;
            if !d.at_start.holds_in(&s.facts, &s.nums, Some(dur)) {
                return None;
            }
            if dur == 0.0 {
                // One happening: both conditions before it, then both effects.
                if !d.at_end.holds_in(&s.facts, &s.nums, Some(dur))
                    || !apply_effects(&d.start, at_start, s, Some(dur), &mut n)
                    || !apply_effects(&d.end, at_end, s, Some(dur), &mut n)
                {
                    return None;
                }
            } else {
                if !apply_effects(&d.start, at_start, s, Some(dur), &mut n)
                    || !d.over_all.holds_in(&n.facts, &n.nums, Some(dur))
                    || !d.at_end.holds_in(&n.facts, &n.nums, Some(dur))
                {
                    return None;
                }
                let mid = n.clone();
                if !apply_effects(&d.end, at_end, &mid, Some(dur), &mut n) {
                    return None;
                }
            }
        }
    }
    let step = Step {
        action: step.action,
        time: 0.0,
        duration,
    };
    Some((step, n))
}

/// The steps one after another on the 1 ms grid, each starting 1 ms after the previous ends.
fn in_sequence(steps: Vec<Step>) -> Schedule {
    let mut tick: i64 = 0;
    let steps = steps
        .into_iter()
        .map(|mut s| {
            s.time = tick as f64 / 1000.0;
            let end = s.time + s.duration.unwrap_or(0.0);
            tick = tick_at_or_after(end + TICK).max(tick + 1);
            s
        })
        .collect();
    Schedule { steps }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::{GroundLimits, ground};
    use crate::solve::to_plan;

    const DOMAIN: &str = "(define (domain walk)
  (:requirements :typing :durative-actions)
  (:types place agent)
  (:predicates (at ?r - agent ?p - place) (link ?a ?b - place) (visited ?p - place))
  (:durative-action move
    :parameters (?r - agent ?a ?b - place)
    :duration (= ?duration 1)
    :condition (and (at start (at ?r ?a)) (over all (link ?a ?b)))
    :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b)) (at end (visited ?b)))))";

    const PROBLEM: &str = "(define (problem p) (:domain walk)
  (:objects a b c - place r s - agent)
  (:init (at r a) (at s a) (link a b) (link b c) (link a c))
  (:goal (and (visited b) (visited c))))";

    /// Keeps one incumbent and records what is reported.
    struct Keep {
        incumbent: Schedule,
        reported: Vec<Schedule>,
    }

    impl Control for Keep {
        fn check(&mut self, _: &Progress) -> Option<Stop> {
            None
        }
        fn improved(&mut self, plan: &Schedule, _: &Progress) {
            self.reported.push(plan.clone());
        }
        fn incumbent(&self) -> Option<Schedule> {
            Some(self.incumbent.clone())
        }
    }

    /// The shortest candidate (compressed) that eight turns of moves from `incumbent` report.
    fn best_after_moves(task: &Task, incumbent: Schedule) -> Schedule {
        let mut control = Keep {
            incumbent,
            reported: Vec::new(),
        };
        let mut improver = Improver::new(task, true).unwrap_or_else(|| panic!("applies"));
        for _ in 0..8 {
            assert_eq!(improver.turn(task, &mut control, u64::MAX), None);
        }
        control
            .reported
            .iter()
            .filter_map(|c| compress(task, c))
            .min_by(|a, b| a.makespan().total_cmp(&b.makespan()))
            .unwrap_or_else(|| panic!("no candidate reported"))
    }

    #[test]
    fn a_late_goal_moves_to_the_idle_agent_and_the_candidate_validates() {
        let d = pddl::parse_domain(DOMAIN).unwrap_or_else(|e| panic!("{e:?}"));
        let p = pddl::parse_problem(PROBLEM).unwrap_or_else(|e| panic!("{e:?}"));
        let task = ground(&d, &p, &GroundLimits::default()).unwrap_or_else(|e| panic!("{e}"));
        let step = |args: [&str; 3], time: f64| Step {
            action: task
                .find_action("move", &args)
                .unwrap_or_else(|| panic!("no (move {args:?})")),
            time,
            duration: Some(1.0),
        };
        // r does both goals, one after the other; s idles.
        let incumbent = Schedule {
            steps: vec![step(["r", "a", "b"], 0.0), step(["r", "b", "c"], 1.001)],
        };
        let best = best_after_moves(&task, incumbent);
        assert!((best.makespan() - 1.0).abs() < 1e-9, "{best:?}");
        let plan = to_plan(&task, &best);
        let report = validate::validate(&d, &p, &plan, &validate::Options::default());
        assert!(report.valid, "{plan}\n{:?}", report.failure);
        assert!(plan.to_string().contains("(move s a c)"), "{plan}");
    }

    const LIFTS: &str = "(define (domain lifts)
  (:requirements :typing :durative-actions)
  (:types lift floor person count)
  (:predicates (lift-at ?l - lift ?f - floor) (person-at ?p - person ?f - floor)
               (in ?p - person ?l - lift) (load ?l - lift ?c - count) (next ?c ?d - count)
               (serves ?l - lift ?f - floor))
  (:durative-action move
    :parameters (?l - lift ?a ?b - floor)
    :duration (= ?duration 10)
    :condition (and (at start (lift-at ?l ?a)) (at start (serves ?l ?b)))
    :effect (and (at start (not (lift-at ?l ?a))) (at end (lift-at ?l ?b))))
  (:durative-action board
    :parameters (?p - person ?l - lift ?f - floor ?c ?d - count)
    :duration (= ?duration 1)
    :condition (and (at start (person-at ?p ?f)) (at start (load ?l ?c)) (at start (next ?c ?d))
                    (over all (lift-at ?l ?f)))
    :effect (and (at start (not (person-at ?p ?f))) (at start (not (load ?l ?c)))
                 (at end (in ?p ?l)) (at end (load ?l ?d))))
  (:durative-action leave
    :parameters (?p - person ?l - lift ?f - floor ?c ?d - count)
    :duration (= ?duration 1)
    :condition (and (at start (in ?p ?l)) (at start (load ?l ?d)) (at start (next ?c ?d))
                    (over all (lift-at ?l ?f)))
    :effect (and (at start (not (in ?p ?l))) (at start (not (load ?l ?d)))
                 (at end (person-at ?p ?f)) (at end (load ?l ?c)))))";

    const TWO_LIFTS: &str = "(define (problem p) (:domain lifts)
  (:objects a b - lift f0 f1 f2 - floor p q - person c0 c1 c2 - count)
  (:init (lift-at a f0) (lift-at b f2) (person-at p f0) (person-at q f0)
         (load a c0) (load b c0) (next c0 c1) (next c1 c2)
         (serves a f0) (serves a f1) (serves a f2) (serves b f0) (serves b f2))
  (:goal (and (person-at p f1) (person-at q f2))))";

    /// Lift a takes both passengers in at once and drops them in turn; lift b, which does
    /// not serve p's floor, idles. Moving q to b needs q's boarding of a removed too (it
    /// came long before a's previous goal), and then a's later steps count one passenger
    /// fewer.
    #[test]
    fn a_goal_whose_object_boarded_long_before_moves_to_the_idle_agent() {
        let d = pddl::parse_domain(LIFTS).unwrap_or_else(|e| panic!("{e:?}"));
        let p = pddl::parse_problem(TWO_LIFTS).unwrap_or_else(|e| panic!("{e:?}"));
        let task = ground(&d, &p, &GroundLimits::default()).unwrap_or_else(|e| panic!("{e}"));
        let step = |name: &str, args: &[&str], time: f64, duration: f64| Step {
            action: task
                .find_action(name, args)
                .unwrap_or_else(|| panic!("no ({name} {args:?})")),
            time,
            duration: Some(duration),
        };
        let incumbent = Schedule {
            steps: vec![
                step("board", &["p", "a", "f0", "c0", "c1"], 0.0, 1.0),
                step("board", &["q", "a", "f0", "c1", "c2"], 1.001, 1.0),
                step("move", &["a", "f0", "f1"], 2.002, 10.0),
                step("leave", &["p", "a", "f1", "c1", "c2"], 12.003, 1.0),
                step("move", &["a", "f1", "f2"], 13.004, 10.0),
                step("leave", &["q", "a", "f2", "c0", "c1"], 23.005, 1.0),
            ],
        };
        let best = best_after_moves(&task, incumbent);
        let plan = to_plan(&task, &best);
        let report = validate::validate(&d, &p, &plan, &validate::Options::default());
        assert!(report.valid, "{plan}\n{:?}", report.failure);
        assert!(best.makespan() < 23.0, "{plan}");
        assert!(plan.to_string().contains("(board q b f0 c0 c1)"), "{plan}");
        assert!(plan.to_string().contains("(leave p a f1 c0 c1)"), "{plan}");
    }

    #[test]
    fn it_does_not_apply_to_other_metrics() {
        let d = pddl::parse_domain(DOMAIN).unwrap_or_else(|e| panic!("{e:?}"));
        let p = pddl::parse_problem(PROBLEM).unwrap_or_else(|e| panic!("{e:?}"));
        let task = ground(&d, &p, &GroundLimits::default()).unwrap_or_else(|e| panic!("{e}"));
        assert!(Improver::new(&task, false).is_none());
    }
}
