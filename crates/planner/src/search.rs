//! Forward search over snap actions with explicit time (decision epochs).
//!
//! A state holds the true facts, the numeric values, the running durative actions with their
//! end times, the index of the next timed initial literal, and the time of the last
//! happening. From a state the search may *start* a durative action (or apply an
//! instantaneous one) at the next free instant, one tick (ε = 1 ms) after the last happening
//! and at least ε before the next scheduled event, or *advance* to the next event. Every
//! happening is kept ε apart, so every plan found is valid under VAL's semantics; actions
//! start only at decision epochs. Lazy greedy best-first search on [`crate::relaxed`], anytime
//! after the first plan: a state is pruned when it cannot end before the best makespan (its
//! clock, its last running action's end, or the temporal relaxation's end reaches it).
//!
//! Design: docs/design/planner-search.md

use crate::relaxed::{Estimate, Relaxation, Scratch};
use crate::task::{
    Action, ActionId, ActionKind, Condition, Durative, Effects, FactId, FactSet, Formula,
    Instantaneous, NumEffect, Task, TimedCondition,
};
use crate::temporal::{TemporalRelaxation, TemporalScratch};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Pops from the helpful-actions queue granted for each new best heuristic value.
const BOOST: u32 = 1000;

/// The grid of start times, and the least separation of two happenings: 1 ms.
pub const TICK: f64 = 0.001;

/// Why a search stopped before it was done.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The wall-clock limit was reached.
    Timeout,
    /// The memory limit was reached.
    Memory,
    /// The caller cancelled.
    Cancelled,
    /// The phase's expansion budget ran out (internal to the planner's portfolio).
    Budget,
}

/// Figures of a search in progress.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// States expanded.
    pub expanded: u64,
    /// States generated (before duplicate detection).
    pub generated: u64,
    /// Heuristic evaluations.
    pub evaluated: u64,
    /// States stored.
    pub stored: usize,
    /// Approximate bytes held by stored states.
    pub memory: usize,
    /// Makespan of the best plan so far.
    pub best: Option<f64>,
}

/// What the caller provides: when to stop and where to report.
pub trait Control {
    /// Asked every few hundred expansions; `Some` stops the search.
    fn check(&mut self, progress: &Progress) -> Option<Stop>;
    /// A plan better than all before was found.
    fn improved(&mut self, _plan: &Schedule, _progress: &Progress) {}
    /// The best makespan known elsewhere (another thread's plan): states not earlier are
    /// pruned. Asked with [`Control::check`].
    fn bound(&self) -> f64 {
        f64::INFINITY
    }
    /// Whether another search has ended the whole search (asked between searches).
    fn finished(&self) -> bool {
        false
    }
    /// The best plan known, as scheduled (for the plan-neighbourhood improvement of the
    /// anytime phase); `None` if there is none or the caller keeps none.
    fn incumbent(&self) -> Option<Schedule> {
        None
    }
}

/// One step of a found plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The ground action.
    pub action: ActionId,
    /// Start time in seconds.
    pub time: f64,
    /// Duration (durative actions only).
    pub duration: Option<f64>,
}

/// A timed plan: steps in start-time order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Schedule {
    /// The steps.
    pub steps: Vec<Step>,
}

impl Schedule {
    /// The time of the last happening (start or end).
    pub fn makespan(&self) -> f64 {
        self.steps
            .iter()
            .map(|s| s.time + s.duration.unwrap_or(0.0))
            .fold(0.0, f64::max)
    }
}

/// How the search ended.
#[derive(Clone, Debug)]
pub enum Outcome {
    /// Plans were found; the best is last.
    Solved {
        /// Every improving plan, in the order found.
        plans: Vec<Schedule>,
        /// Why the search stopped before exhausting the space, if it did.
        stopped: Option<Stop>,
    },
    /// The reachable space was exhausted without a plan.
    Exhausted,
    /// Even relaxed, these goal facts cannot be reached.
    Unreachable(Vec<FactId>),
    /// Stopped before any plan.
    Stopped(Stop),
}

/// Tunables of the search.
#[derive(Clone, Debug)]
pub struct Options {
    /// Stop at the first plan.
    pub first_only: bool,
    /// Stop when stored states take about this many bytes.
    pub memory_limit: usize,
    /// Run one action at a time: a start only when nothing runs (durative actions are
    /// *compressed*, as in Kairos' M2 or YAHSP). Always valid, far fewer states, but blind to
    /// concurrency the problem may need; the scheduler restores parallelism afterwards.
    pub sequential: bool,
    /// Prune states whose time reaches this makespan (an incumbent found elsewhere).
    pub bound: f64,
    /// Stop after this many expansions (a share of the budget for one phase).
    pub max_expansions: u64,
    /// Break ties between states of equal heuristic value by their clock, earliest first
    /// (else first in, first out): favours plans that keep agents busy in parallel.
    pub time_ties: bool,
    /// Guide by the temporal relaxed planning graph even without timed literals: its
    /// relaxed plan takes each fact from its *earliest* achiever, which spreads work over
    /// agents that can act in parallel.
    pub temporal_guidance: bool,
    /// Break ties between states of equal heuristic value by the makespan they promise
    /// (the temporal relaxation's end, or the end of the last running action if later),
    /// earliest first: of two ways to the same facts in as many steps, the shorter goes
    /// first (driverlog's road through s4 over the long one, zenotravel's zoom over fly),
    /// which counting steps cannot tell apart. Takes precedence over `time_ties`.
    pub makespan_guidance: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            first_only: false,
            memory_limit: 4 << 30,
            sequential: false,
            bound: f64::INFINITY,
            max_expansions: u64::MAX,
            time_ties: false,
            temporal_guidance: false,
            makespan_guidance: false,
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Running {
    action: ActionId,
    end: f64,
    duration: f64,
}

#[derive(Clone, Debug)]
pub(crate) struct State {
    pub(crate) facts: FactSet,
    pub(crate) nums: Vec<f64>,
    /// Sorted by end time.
    running: Vec<Running>,
    next_til: usize,
    /// Time of the last happening; `None` before the first.
    last: Option<f64>,
}

impl State {
    /// A state with these facts and values, nothing running, before any happening.
    pub(crate) fn at_rest(facts: FactSet, nums: Vec<f64>) -> Self {
        State {
            facts,
            nums,
            running: Vec::new(),
            next_til: 0,
            last: None,
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Op {
    Root,
    Start {
        action: ActionId,
        tick: i64,
        duration: f64,
    },
    Instant {
        action: ActionId,
        tick: i64,
    },
    Advance,
}

struct Node {
    state: State,
    parent: u32,
    op: Op,
    /// `Some` once evaluated; `Some(None)` is a dead end.
    h: Option<Option<u32>>,
    replaced: bool,
}

/// How a queue orders states of equal priority.
#[derive(Clone, Copy)]
enum Tie {
    /// First in, first out.
    FirstIn,
    /// Earliest clock first, then first in: among states equally close to the goal, the
    /// one whose clock is earliest keeps agents working in parallel.
    Clock,
    /// The earliest promised end (in ticks) first, then first in.
    Promise(u64),
}

/// Whole ticks in `t` seconds, within what a queue's tie key holds (40 bits, 35 years).
fn ticks(t: f64) -> u64 {
    ((t / TICK).round().max(0.0) as u64).min((1 << 40) - 1)
}

fn time_of(tick: i64) -> f64 {
    // Division, not multiplication by 0.001, gives the double nearest to the decimal.
    tick as f64 / 1000.0
}

/// The first tick at or after `t` (with slack for rounding of values on the grid).
pub(crate) fn tick_at_or_after(t: f64) -> i64 {
    ((t / TICK) - 1e-6).ceil() as i64
}

/// The loop state of a search between slices.
#[derive(Default)]
struct RunState {
    started: bool,
    plans: Vec<Schedule>,
    /// States not earlier than this are pruned: the best makespan known.
    bound: f64,
    turn: usize,
    best_h: u32,
    boost: u32,
    succ: Vec<(Op, State)>,
}

struct Engine<'a> {
    run: RunState,
    task: &'a Task,
    relax: Relaxation,
    temporal: Option<TemporalRelaxation>,
    /// Whether the temporal relaxation's relaxed plan guides (else it only tells the end).
    temporal_steps: bool,
    tscratch: TemporalScratch,
    scratch: Scratch,
    nodes: Vec<Node>,
    seen: HashMap<Box<[u64]>, u32>,
    open: [BinaryHeap<Reverse<(u32, u64, u32)>>; 2],
    seq: u64,
    progress: Progress,
    til_times: Vec<f64>,
    /// For each fact, the actions whose first start condition it is; a state only tries
    /// the actions triggered by its true facts, plus `always`.
    triggers: Vec<Vec<u32>>,
    /// Actions with no positive start condition.
    always: Vec<u32>,
    /// For each durative action, the facts its end reads or writes (sorted), or `None` when
    /// that cannot be told from facts alone (general formulas, conditional effects): a timed
    /// literal within ε of its end interferes with it only if it touches one of them.
    end_facts: Vec<Option<Vec<FactId>>>,
}

pub(crate) fn apply_effects(
    e: &Effects,
    when: fn(&TimedCondition) -> &Condition,
    pre: &State,
    duration: Option<f64>,
    out: &mut State,
) -> bool {
    let mut num_updates: Vec<(usize, f64)> = Vec::new();
    let num = |n: &NumEffect, out: &mut Vec<(usize, f64)>| -> bool {
        let Some(v) = n.value.eval(&pre.nums, duration) else {
            return false;
        };
        let Some(old) = pre.nums.get(n.var.index()) else {
            return false;
        };
        let new = n.op.apply(*old, v);
        if !new.is_finite() {
            return false;
        }
        out.push((n.var.index(), new));
        true
    };
    for f in &e.del {
        out.facts.remove(*f);
    }
    let fired: Vec<usize> = e
        .conditional
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            let cond = when(&c.condition);
            cond.holds_in(&pre.facts, &pre.nums, duration)
        })
        .map(|(i, _)| i)
        .collect();
    for &i in &fired {
        for f in &e.conditional[i].del {
            out.facts.remove(*f);
        }
    }
    for f in &e.add {
        out.facts.insert(*f);
    }
    for &i in &fired {
        for f in &e.conditional[i].add {
            out.facts.insert(*f);
        }
    }
    for n in &e.num {
        if !num(n, &mut num_updates) {
            return false;
        }
    }
    for &i in &fired {
        for n in &e.conditional[i].num {
            if !num(n, &mut num_updates) {
                return false;
            }
        }
    }
    for (i, v) in num_updates {
        out.nums[i] = if v == 0.0 { 0.0 } else { v };
    }
    true
}

pub(crate) fn at_start(c: &TimedCondition) -> &Condition {
    &c.at_start
}

pub(crate) fn at_end(c: &TimedCondition) -> &Condition {
    &c.at_end
}

impl<'a> Engine<'a> {
    fn new(task: &'a Task) -> Self {
        Engine {
            run: RunState::default(),
            task,
            relax: Relaxation::new(task),
            temporal: TemporalRelaxation::new(task),
            temporal_steps: true,
            tscratch: TemporalScratch::default(),
            scratch: Scratch::default(),
            nodes: Vec::new(),
            seen: HashMap::new(),
            open: [BinaryHeap::new(), BinaryHeap::new()],
            seq: 0,
            progress: Progress::default(),
            til_times: task.tils.iter().map(|t| t.time).collect(),
            triggers: Self::triggers(task).0,
            always: Self::triggers(task).1,
            end_facts: task.actions.iter().map(Self::end_facts).collect(),
        }
    }

    fn end_facts(a: &Action) -> Option<Vec<FactId>> {
        let d = a.durative()?;
        if !matches!(d.at_end.rest, Formula::True) || !d.end.conditional.is_empty() {
            return None;
        }
        let mut f: Vec<FactId> = [&d.at_end.pos, &d.at_end.neg, &d.end.add, &d.end.del]
            .into_iter()
            .flatten()
            .copied()
            .collect();
        f.sort_unstable();
        f.dedup();
        Some(f)
    }

    fn triggers(task: &Task) -> (Vec<Vec<u32>>, Vec<u32>) {
        let mut triggers = vec![Vec::new(); task.facts.len()];
        let mut always = Vec::new();
        for (i, a) in task.actions.iter().enumerate() {
            let pos = match &a.kind {
                ActionKind::Instant(inst) => &inst.precondition.pos,
                ActionKind::Durative(d) => &d.at_start.pos,
            };
            match pos.first().and_then(|f| triggers.get_mut(f.index())) {
                Some(list) => list.push(i as u32),
                None => always.push(i as u32),
            }
        }
        (triggers, always)
    }

    fn initial(&self) -> State {
        let mut facts = FactSet::new(self.task.facts.len());
        for f in &self.task.init {
            facts.insert(*f);
        }
        State {
            facts,
            nums: self.task.init_nums.clone(),
            running: Vec::new(),
            next_til: 0,
            last: None,
        }
    }

    fn key(&self, s: &State) -> Box<[u64]> {
        let mut k =
            Vec::with_capacity(s.facts.words().len() + s.nums.len() + 2 * s.running.len() + 1);
        k.extend_from_slice(s.facts.words());
        k.extend(s.nums.iter().map(|v| v.to_bits()));
        k.push(s.next_til as u64);
        let base = s.last.unwrap_or(0.0);
        for r in &s.running {
            k.push(u64::from(r.action.0));
            k.push((((r.end - base) * 1e6).round() as i64) as u64);
        }
        k.into_boxed_slice()
    }

    fn next_event(&self, s: &State) -> f64 {
        let end = s.running.first().map_or(f64::INFINITY, |r| r.end);
        let til = self
            .til_times
            .get(s.next_til)
            .copied()
            .unwrap_or(f64::INFINITY);
        end.min(til)
    }

    fn first_free_tick(s: &State) -> i64 {
        match s.last {
            Some(t) => tick_at_or_after(t + TICK),
            None => 0,
        }
    }

    /// Whether `t` lies within ε of a running end or a pending timed literal. Exactly ε
    /// apart is apart: the comparison leaves room for the rounding of sums such as
    /// `51703.999 + 250`, which lands a hair below `51954 - 0.001`.
    ///
    /// A timed literal collides with the end of `a` only when it touches a fact that end
    /// reads or writes (VAL's mutex rule); other literals may share its instant.
    fn collides(&self, s: &State, t: f64, a: ActionId) -> Option<f64> {
        const SEP: f64 = TICK * (1.0 - 1e-6);
        if let Some(r) = s.running.iter().find(|r| (r.end - t).abs() < SEP) {
            return Some(r.end);
        }
        let from = s.next_til.min(self.til_times.len());
        let tils = &self.til_times[from..];
        let i = tils.partition_point(|x| *x <= t - SEP);
        let touched = self.end_facts.get(a.index()).and_then(Option::as_ref);
        tils[i..]
            .iter()
            .enumerate()
            .take_while(|(_, x)| **x < t + SEP)
            .find(|(j, _)| {
                let fact = self.task.tils[from + i + j].fact;
                touched.is_none_or(|f| f.binary_search(&fact).is_ok())
            })
            .map(|(_, x)| *x)
    }

    fn invariants_hold(&self, s: &State) -> bool {
        s.running.iter().all(|r| {
            self.task.actions[r.action.index()]
                .durative()
                .is_none_or(|d| d.over_all.holds_in(&s.facts, &s.nums, Some(r.duration)))
        })
    }

    fn choose_duration(&self, s: &State, a: ActionId) -> Option<f64> {
        let d = self.task.actions[a.index()].durative()?;
        let b = d.bounds_in(&s.nums)?;
        if !b.is_feasible() {
            return None;
        }
        if b.is_fixed() {
            return (b.min == 0.0 || b.min >= TICK).then_some(b.min);
        }
        let v = if b.min_strict { b.min + TICK } else { b.min }.max(TICK);
        let ok = v.is_finite() && (v < b.max || (v == b.max && !b.max_strict));
        ok.then_some(v)
    }

    fn successors(&self, s: &State, sequential: bool, out: &mut Vec<(Op, State)>) {
        if sequential && !s.running.is_empty() {
            if let Some(n) = self.advance(s) {
                out.push((Op::Advance, n));
            }
            return;
        }
        let first = Self::first_free_tick(s);
        let latest = self.next_event(s) - TICK;
        for i in self.candidates(s) {
            let id = ActionId(i);
            match &self.task.actions[i as usize].kind {
                ActionKind::Instant(inst) => self.push_instant(s, id, inst, first, latest, out),
                ActionKind::Durative(d) => self.push_start(s, id, d, first, latest, out),
            }
        }
        if let Some(n) = self.advance(s) {
            out.push((Op::Advance, n));
        }
    }

    /// The actions that may apply in `s`: those without a positive precondition and those
    /// a fact of `s` triggers, in the task's order (it decides tie-breaking).
    #[inline]
    fn candidates(&self, s: &State) -> Vec<u32> {
        let mut candidates: Vec<u32> = self.always.clone();
        for f in s.facts.iter() {
            if let Some(list) = self.triggers.get(f.index()) {
                candidates.extend_from_slice(list);
            }
        }
        candidates.sort_unstable();
        candidates
    }

    /// Instant action `id` at tick `first`, if that is before `latest` and it applies.
    #[inline]
    fn push_instant(
        &self,
        s: &State,
        id: ActionId,
        inst: &Instantaneous,
        first: i64,
        latest: f64,
        out: &mut Vec<(Op, State)>,
    ) {
        let t = time_of(first);
        if t > latest + 1e-9 || !inst.precondition.holds_in(&s.facts, &s.nums, None) {
            return;
        }
        let mut n = s.clone();
        if !apply_effects(&inst.effects, at_start, s, None, &mut n) {
            return;
        }
        n.last = Some(t);
        if self.invariants_hold(&n) {
            out.push((
                Op::Instant {
                    action: id,
                    tick: first,
                },
                n,
            ));
        }
    }

    /// The start of durative action `id`, at the first tick from `first` whose end collides
    /// with no other end or timed literal (a zero duration is one happening instead).
    #[inline]
    fn push_start(
        &self,
        s: &State,
        id: ActionId,
        d: &Durative,
        first: i64,
        latest: f64,
        out: &mut Vec<(Op, State)>,
    ) {
        if !d.at_start.pos.iter().all(|f| s.facts.contains(*f)) {
            return;
        }
        if s.running.iter().any(|r| r.action == id) {
            return;
        }
        let Some(dur) = self.choose_duration(s, id) else {
            return;
        };
        if !d.at_start.holds_in(&s.facts, &s.nums, Some(dur)) {
            return;
        }
        if dur == 0.0 {
            self.push_happening(s, id, d, first, latest, out);
            return;
        }
        let Some(tick) = self.start_tick(s, id, dur, first, latest) else {
            return;
        };
        let t = time_of(tick);
        let mut n = s.clone();
        if !apply_effects(&d.start, at_start, s, Some(dur), &mut n) {
            return;
        }
        n.last = Some(t);
        let run = Running {
            action: id,
            end: t + dur,
            duration: dur,
        };
        let pos = n.running.partition_point(|r| r.end <= run.end);
        n.running.insert(pos, run);
        if self.invariants_hold(&n) {
            out.push((
                Op::Start {
                    action: id,
                    tick,
                    duration: dur,
                },
                n,
            ));
        }
    }

    /// A zero-duration action at tick `first`: start and end form one happening, both
    /// conditions in the state before it, then both effects (VAL's `Happening::applyTo`).
    #[inline]
    fn push_happening(
        &self,
        s: &State,
        id: ActionId,
        d: &Durative,
        first: i64,
        latest: f64,
        out: &mut Vec<(Op, State)>,
    ) {
        let t = time_of(first);
        if t > latest + 1e-9 || !d.at_end.holds_in(&s.facts, &s.nums, Some(0.0)) {
            return;
        }
        let mut n = s.clone();
        if !apply_effects(&d.start, at_start, s, Some(0.0), &mut n)
            || !apply_effects(&d.end, at_end, s, Some(0.0), &mut n)
        {
            return;
        }
        n.last = Some(t);
        if self.invariants_hold(&n) {
            out.push((
                Op::Start {
                    action: id,
                    tick: first,
                    duration: 0.0,
                },
                n,
            ));
        }
    }

    /// The first tick from `first`, up to `latest` and within 8 tries, at which action `id`
    /// of duration `dur` would end apart from every running end and timed literal.
    #[inline]
    fn start_tick(
        &self,
        s: &State,
        id: ActionId,
        dur: f64,
        first: i64,
        latest: f64,
    ) -> Option<i64> {
        let mut tick = first;
        for _ in 0..8 {
            let t = time_of(tick);
            if t > latest + 1e-9 {
                return None;
            }
            match self.collides(s, t + dur, id) {
                Some(e) => tick = tick_at_or_after(e + TICK - dur).max(tick + 1),
                None => return Some(tick),
            }
        }
        None
    }

    /// The state after the next event (an action's end or the next timed literals).
    fn advance(&self, s: &State) -> Option<State> {
        let next = self.next_event(s);
        if !next.is_finite() {
            return None;
        }
        let mut n = s.clone();
        let til_next = self
            .til_times
            .get(s.next_til)
            .copied()
            .unwrap_or(f64::INFINITY);
        if til_next <= next {
            let mut i = s.next_til;
            // Literals at one time form one happening: deletes first, then adds.
            let same = |j: usize| {
                self.til_times
                    .get(j)
                    .is_some_and(|t| (t - til_next).abs() < 1e-9)
            };
            let mut j = i;
            while same(j) {
                let til = self.task.tils[j];
                if !til.add {
                    n.facts.remove(til.fact);
                }
                j += 1;
            }
            while same(i) {
                let til = self.task.tils[i];
                if til.add {
                    n.facts.insert(til.fact);
                }
                i += 1;
            }
            n.next_til = i;
            n.last = Some(til_next);
        } else {
            let r = n.running.remove(0);
            let d = self.task.actions[r.action.index()].durative()?;
            if !d.at_end.holds_in(&s.facts, &s.nums, Some(r.duration)) {
                return None;
            }
            let mut pre = s.clone();
            pre.running.remove(0);
            if !apply_effects(&d.end, at_end, &pre, Some(r.duration), &mut n) {
                return None;
            }
            n.last = Some(r.end);
        }
        self.invariants_hold(&n).then_some(n)
    }

    /// `s` advanced until nothing runs (its actions' ends and the timed literals before
    /// them), or `None` if an end or an invariant fails on the way.
    fn run_to_end(&self, s: &State) -> Option<State> {
        let mut s = self.advance(s)?;
        while !s.running.is_empty() {
            s = self.advance(&s)?;
        }
        Some(s)
    }

    fn is_goal(&self, s: &State) -> bool {
        if !s.running.is_empty() {
            return false;
        }
        if s.next_til >= self.task.tils.len() {
            return self.task.goal.holds_in(&s.facts, &s.nums, None);
        }
        // VAL checks the goal after every timed literal, also those after the plan.
        let mut facts = s.facts.clone();
        for til in &self.task.tils[s.next_til..] {
            if til.add {
                facts.insert(til.fact);
            } else {
                facts.remove(til.fact);
            }
        }
        self.task.goal.holds_in(&facts, &s.nums, None)
    }

    /// The heuristic estimate of a stored state: the temporal relaxation where it guides,
    /// the layered one otherwise (with the temporal relaxation's end, where it is built).
    fn estimate(&mut self, idx: u32) -> Estimate {
        match (self.temporal.is_some(), self.temporal_steps) {
            (false, _) => self.layered_estimate(idx),
            (true, true) => self.temporal_estimate(idx),
            (true, false) => {
                let end = self.temporal_estimate(idx).end;
                let mut est = self.layered_estimate(idx);
                est.end = end;
                est
            }
        }
    }

    fn layered_estimate(&mut self, idx: u32) -> Estimate {
        let s = &self.nodes[idx as usize].state;
        let soon = self.soon(s);
        self.relax
            .evaluate(&s.facts, &s.nums, &soon, &mut self.scratch)
    }

    fn temporal_estimate(&mut self, idx: u32) -> Estimate {
        let s = &self.nodes[idx as usize].state;
        if let Some(t) = &self.temporal {
            let mut pending = Vec::new();
            for r in &s.running {
                if let Some(d) = self.task.actions[r.action.index()].durative() {
                    pending.extend(d.end.add.iter().map(|f| (*f, r.end)));
                }
            }
            let now = s.last.unwrap_or(0.0);
            return t.evaluate(
                self.task,
                &s.facts,
                now,
                &pending,
                s.next_til,
                &mut self.tscratch,
            );
        }
        Estimate::default()
    }

    fn soon(&self, s: &State) -> Vec<FactId> {
        let mut soon = Vec::new();
        for r in &s.running {
            if let Some(d) = self.task.actions[r.action.index()].durative() {
                soon.extend_from_slice(&d.end.add);
            }
        }
        soon.extend(
            self.task.tils[s.next_til.min(self.task.tils.len())..]
                .iter()
                .filter(|t| t.add)
                .map(|t| t.fact),
        );
        soon
    }

    /// Queues a node at priority `prio`, ties broken as `tie` says.
    fn push(&mut self, prio: u32, node: u32, preferred: bool, tie: Tie) {
        self.seq += 1;
        let tie = match tie {
            Tie::FirstIn => self.seq,
            Tie::Clock => {
                let t = self.nodes[node as usize].state.last.unwrap_or(0.0);
                ticks(t) << 24 | (self.seq & 0xff_ffff)
            }
            Tie::Promise(t) => t << 24 | (self.seq & 0xff_ffff),
        };
        self.open[0].push(Reverse((prio, tie, node)));
        if preferred {
            self.open[1].push(Reverse((prio, tie, node)));
        }
    }

    fn node_bytes(s: &State) -> usize {
        std::mem::size_of::<Node>()
            + 2 * (s.facts.words().len() + s.nums.len()) * 8
            + s.running.len() * 40
            + 48
    }

    fn extract(&self, mut idx: u32) -> Schedule {
        let mut steps = Vec::new();
        loop {
            let node = &self.nodes[idx as usize];
            match node.op {
                Op::Root => break,
                Op::Start {
                    action,
                    tick,
                    duration,
                } => steps.push(Step {
                    action,
                    time: time_of(tick),
                    duration: Some(duration),
                }),
                Op::Instant { action, tick } => steps.push(Step {
                    action,
                    time: time_of(tick),
                    duration: None,
                }),
                Op::Advance => {}
            }
            idx = node.parent;
        }
        steps.reverse();
        Schedule { steps }
    }

    /// Puts the initial state on the open list; `Some` when the goal is unreachable even
    /// relaxed, so there is nothing to search.
    fn begin(&mut self) -> Option<Outcome> {
        let init = self.initial();
        let soon = self.soon(&init);
        let reach = self.relax.reachable(&init.facts, &init.nums, &soon);
        let unreachable: Vec<FactId> = self
            .relax
            .goal()
            .iter()
            .copied()
            .filter(|g| !reach.get(g.index()).copied().unwrap_or(false))
            .collect();
        if !unreachable.is_empty() {
            return Some(Outcome::Unreachable(unreachable));
        }
        let key = self.key(&init);
        self.progress.memory += Self::node_bytes(&init);
        self.nodes.push(Node {
            state: init,
            parent: 0,
            op: Op::Root,
            h: None,
            replaced: false,
        });
        self.seen.insert(key, 0);
        self.push(0, 0, true, Tie::FirstIn);
        None
    }

    /// The outcome of a search that stopped for `stop`, with the plans found so far.
    fn stopped(&mut self, stop: Stop) -> Outcome {
        let plans = std::mem::take(&mut self.run.plans);
        if plans.is_empty() {
            Outcome::Stopped(stop)
        } else {
            Outcome::Solved {
                plans,
                stopped: Some(stop),
            }
        }
    }

    /// Searches on for about `expansions` more expansions (checked every 256), or to the end.
    fn resume(&mut self, options: &Options, expansions: u64, control: &mut dyn Control) -> Slice {
        if !self.run.started {
            self.run.started = true;
            self.run.bound = options.bound;
            self.run.best_h = u32::MAX;
            if let Some(outcome) = self.begin() {
                return Slice::Done(outcome);
            }
        }
        let pause_at = self.progress.expanded.saturating_add(expansions);
        let mut succ = std::mem::take(&mut self.run.succ);
        let result = self.search_on(options, pause_at, control, &mut succ);
        self.run.succ = succ;
        result
    }

    /// Stores `child` (reached from node `idx`, of estimate `h`, by `op`) and queues it,
    /// unless it reaches `bound` or a state as good was seen.
    #[allow(clippy::too_many_arguments)]
    fn enqueue(
        &mut self,
        idx: u32,
        (h, end): (u32, f64),
        op: Op,
        child: State,
        preferred: bool,
        bound: f64,
        options: &Options,
    ) {
        // One action at a time, a state with an action running has one successor,
        // the advance to its end: the start and the advances to the end are taken as
        // one step, so that only states at rest are evaluated (half as many).
        let (child, started) = if options.sequential && !child.running.is_empty() {
            let Some(done) = self.run_to_end(&child) else {
                return;
            };
            (done, Some(child))
        } else {
            (child, None)
        };
        // A plan ends after every running action: the last to end bounds it from below.
        let ends_by = child
            .running
            .last()
            .map_or(child.last.unwrap_or(0.0), |r| r.end);
        if ends_by >= bound - TICK / 2.0 {
            return;
        }
        let key = self.key(&child);
        // The started state, if any, is stored (for the plan's steps) just before.
        let new_idx = (self.nodes.len() + usize::from(started.is_some())) as u32;
        match self.seen.get(&key).copied() {
            Some(old) => {
                let old_t = self.nodes[old as usize].state.last.unwrap_or(0.0);
                if old_t <= child.last.unwrap_or(0.0) {
                    return;
                }
                self.nodes[old as usize].replaced = true;
                self.seen.insert(key, new_idx);
            }
            None => {
                self.progress.memory += Self::node_bytes(&child) + key.len() * 8;
                self.seen.insert(key, new_idx);
            }
        }
        let (parent, op) = match started {
            Some(started) => {
                self.progress.memory += Self::node_bytes(&started);
                // Never queued: it is only a link of the plan's chain.
                self.nodes.push(Node {
                    state: started,
                    parent: idx,
                    op,
                    h: Some(Some(h)),
                    replaced: false,
                });
                (new_idx - 1, Op::Advance)
            }
            None => (idx, op),
        };
        self.nodes.push(Node {
            state: child,
            parent,
            op,
            h: None,
            replaced: false,
        });
        let (prio, tie) = if options.makespan_guidance {
            // The child's own end is known only once it is evaluated (lazily): until then
            // it promises its parent's, or the end of what it started if that is later.
            (h, Tie::Promise(ticks(end.max(ends_by))))
        } else if options.time_ties {
            (h, Tie::Clock)
        } else {
            (h, Tie::FirstIn)
        };
        self.push(prio, new_idx, preferred, tie);
    }

    fn search_on(
        &mut self,
        options: &Options,
        pause_at: u64,
        control: &mut dyn Control,
        succ: &mut Vec<(Op, State)>,
    ) -> Slice {
        loop {
            if self.progress.expanded.is_multiple_of(256) {
                self.progress.stored = self.nodes.len();
                self.run.bound = self.run.bound.min(control.bound());
                if let Some(stop) = control.check(&self.progress) {
                    return Slice::Done(self.stopped(stop));
                }
                if self.progress.expanded >= options.max_expansions {
                    return Slice::Done(self.stopped(Stop::Budget));
                }
                if self.progress.memory > options.memory_limit {
                    return Slice::Done(self.stopped(Stop::Memory));
                }
                if self.progress.expanded >= pause_at {
                    return Slice::Paused;
                }
            }
            self.run.turn += 1;
            let bound = self.run.bound;
            // Alternate the queues; after progress, favour helpful actions for a while
            // (LAMA's preferred-operator boost).
            let q = if (self.run.boost > 0 || self.run.turn.is_multiple_of(2))
                && !self.open[1].is_empty()
            {
                self.run.boost = self.run.boost.saturating_sub(1);
                1
            } else {
                0
            };
            let q = if self.open[q].is_empty() { 1 - q } else { q };
            let Some(Reverse((_, _, idx))) = self.open[q].pop() else {
                break;
            };
            let node = &self.nodes[idx as usize];
            if node.replaced || node.h.is_some() {
                continue;
            }
            if node.state.last.unwrap_or(0.0) >= bound - TICK / 2.0 {
                continue;
            }
            if self.is_goal(&node.state) {
                let plan = self.extract(idx);
                self.run.bound = node.state.last.unwrap_or(0.0);
                self.progress.best = Some(plan.makespan());
                control.improved(&plan, &self.progress);
                self.run.plans.push(plan);
                self.nodes[idx as usize].h = Some(Some(0));
                if options.first_only {
                    return Slice::Done(Outcome::Solved {
                        plans: std::mem::take(&mut self.run.plans),
                        stopped: None,
                    });
                }
                continue;
            }
            let est = self.estimate(idx);
            self.progress.evaluated += 1;
            self.nodes[idx as usize].h = Some(est.h);
            let Some(h) = est.h else { continue };
            // The relaxation's end is a lower bound on every plan from here: one that
            // cannot end before the incumbent is not worth expanding.
            if est.end.is_some_and(|end| end >= bound - TICK / 2.0) {
                continue;
            }
            if h < self.run.best_h {
                self.run.best_h = h;
                self.run.boost += BOOST;
            }
            self.progress.expanded += 1;
            succ.clear();
            let state = self.nodes[idx as usize].state.clone();
            self.successors(&state, options.sequential, succ);
            self.progress.generated += succ.len() as u64;
            for (op, child) in succ.drain(..) {
                let preferred = match op {
                    Op::Start { action, .. } | Op::Instant { action, .. } => {
                        est.helpful.contains(&action)
                    }
                    _ => est.waits || !state.running.is_empty(),
                };
                let end = est.end.unwrap_or(0.0);
                self.enqueue(idx, (h, end), op, child, preferred, bound, options);
            }
        }
        let plans = std::mem::take(&mut self.run.plans);
        Slice::Done(if plans.is_empty() {
            Outcome::Exhausted
        } else {
            Outcome::Solved {
                plans,
                stopped: None,
            }
        })
    }
}

/// How a slice of a [`Search`] ended.
#[derive(Clone, Debug)]
pub enum Slice {
    /// The slice's expansions are used up; [`Search::resume`] goes on from here.
    Paused,
    /// The search is over.
    Done(Outcome),
}

/// A search that can be paused and resumed, so that one thread can interleave several
/// configurations without losing any one's work (the improvement phase of [`crate::solve()`]).
pub struct Search<'a> {
    engine: Engine<'a>,
    options: Options,
}

impl<'a> Search<'a> {
    /// A search of `task` with `options`; nothing runs before [`Search::resume`].
    pub fn new(task: &'a Task, options: &Options) -> Self {
        let mut engine = Engine::new(task);
        if options.temporal_guidance && engine.temporal.is_none() {
            engine.temporal = Some(TemporalRelaxation::build(task));
        }
        if options.makespan_guidance && engine.temporal.is_none() {
            // The layered relaxation counts the numeric steps (refuels) the temporal one
            // ignores; the temporal one tells the end.
            engine.temporal = Some(TemporalRelaxation::build(task));
            engine.temporal_steps = false;
        }
        Search {
            engine,
            options: options.clone(),
        }
    }

    /// Runs about `expansions` more expansions (counted in steps of 256), or until the search
    /// ends. A search that is [`Slice::Done`] is not to be resumed.
    pub fn resume(&mut self, expansions: u64, control: &mut dyn Control) -> Slice {
        let options = self.options.clone();
        self.engine.resume(&options, expansions, control)
    }
}

/// Searches `task` for timed plans.
pub fn search(task: &Task, options: &Options, control: &mut dyn Control) -> Outcome {
    match Search::new(task, options).resume(u64::MAX, control) {
        Slice::Done(outcome) => outcome,
        // Unbounded slices end only with the search.
        Slice::Paused => Outcome::Stopped(Stop::Budget),
    }
}
