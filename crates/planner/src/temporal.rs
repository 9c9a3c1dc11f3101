//! A temporal relaxed planning graph for tasks with timed initial literals (after the TRPG of
//! CRIKEY3/POPF, Coles et al. 2008–2010).
//!
//! Deletes and numeric conditions are relaxed as in [`crate::relaxed`], but time is not:
//! facts are reached at *times*, found by a Dijkstra-like sweep in which a durative action
//! starts as soon as its start conditions are reached and adds its end effects one duration
//! later. *Window facts* — facts that only timed literals change — are kept exact: they hold
//! only inside their windows, so an action that needs one at its start, over its whole
//! duration, or at its end is placed in the first window that fits, ε inside its edges, or
//! not at all. A goal that cannot be reached is then a proof that the state is a dead end
//! (a window closed, a deadline passed), which the layered relaxation cannot see.
//!
//! The estimate is the size of the relaxed plan extracted from the earliest supporters, like
//! FF's; its steps whose conditions hold now are the helpful actions.

use crate::relaxed::Estimate;
use crate::search::TICK;
use crate::task::{ActionId, ActionKind, FactId, FactSet, Formula, Task};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Times as integer microseconds, so the priority queue orders them exactly.
type Micros = i64;

fn micros(t: f64) -> Micros {
    (t * 1e6).round() as Micros
}

const EPS: Micros = (TICK * 1e6) as Micros;
const NEVER: Micros = Micros::MAX;

#[derive(Clone, Debug)]
struct RelaxedAction {
    /// Ordinary conditions needed at the start (at-start, and over-all ones its start does
    /// not add).
    pre_start: Vec<FactId>,
    /// Ordinary at-end conditions its own start does not add.
    pre_end: Vec<FactId>,
    /// Window facts needed at the start, over all, and at the end.
    win_start: Vec<u32>,
    win_all: Vec<u32>,
    win_end: Vec<u32>,
    add_start: Vec<FactId>,
    add_end: Vec<FactId>,
    duration: Micros,
}

/// The temporal relaxation of one task.
#[derive(Clone, Debug)]
pub struct TemporalRelaxation {
    actions: Vec<RelaxedAction>,
    /// For each fact, the actions that wait on it (start or end conditions).
    consumers: Vec<Vec<u32>>,
    /// For each fact, its window index, if it is a window fact.
    window_of: Vec<Option<u32>>,
    /// The window facts.
    windows: Vec<FactId>,
    /// The timed literals touching each window fact: (time, add?), in time order.
    toggles: Vec<Vec<(Micros, bool, usize)>>,
    goal: Vec<FactId>,
    goal_windows: Vec<u32>,
    /// For each action, how many ordinary conditions it waits on (the sweep's counters
    /// start from these).
    conditions: Vec<u32>,
    /// The actions with no ordinary conditions.
    unconditioned: Vec<u32>,
}

/// Reusable buffers.
#[derive(Clone, Debug, Default)]
pub struct TemporalScratch {
    time: Vec<Micros>,
    supporter: Vec<u32>,
    waiting: Vec<u32>,
    start_at: Vec<Micros>,
    marked: Vec<bool>,
    in_plan: Vec<bool>,
    intervals: Vec<Vec<(Micros, Micros)>>,
    /// The ordinary facts true now, in id order: the sweep's first events, kept out of the
    /// heap (see [`TemporalRelaxation::evaluate`]).
    now_facts: Vec<u32>,
}

/// The facts `f` needs true: its positive literals, through conjunctions.
pub(crate) fn positive(f: &Formula, out: &mut Vec<FactId>) {
    match f {
        Formula::Lit(id, true) => out.push(*id),
        Formula::And(fs) => fs.iter().for_each(|f| positive(f, out)),
        _ => {}
    }
}

/// What a delete relaxation keeps of one action (this one and [`crate::bound`]'s): the
/// positive facts it needs at its start (at-start and over-all conditions its own start
/// does not add), at its end (likewise), and the facts it adds at each, conditional
/// effects included. Conditions are sorted and without repeats.
pub(crate) struct RelaxedParts {
    pub(crate) start: Vec<FactId>,
    /// Those of `start` needed over all (sorted).
    pub(crate) over_all: Vec<FactId>,
    pub(crate) end: Vec<FactId>,
    pub(crate) add_start: Vec<FactId>,
    pub(crate) add_end: Vec<FactId>,
}

impl RelaxedParts {
    pub(crate) fn of(kind: &ActionKind) -> Self {
        let mut r = RelaxedParts {
            start: Vec::new(),
            over_all: Vec::new(),
            end: Vec::new(),
            add_start: Vec::new(),
            add_end: Vec::new(),
        };
        match kind {
            ActionKind::Instant(i) => {
                r.start.extend_from_slice(&i.precondition.pos);
                positive(&i.precondition.rest, &mut r.start);
                r.add_start.extend_from_slice(&i.effects.add);
                for c in &i.effects.conditional {
                    r.add_start.extend_from_slice(&c.add);
                }
            }
            ActionKind::Durative(d) => {
                let own = |f: &FactId| d.start.add.binary_search(f).is_err();
                r.start.extend_from_slice(&d.at_start.pos);
                positive(&d.at_start.rest, &mut r.start);
                r.over_all.extend_from_slice(&d.over_all.pos);
                positive(&d.over_all.rest, &mut r.over_all);
                r.over_all.retain(own);
                r.start.extend_from_slice(&r.over_all);
                let mut end = d.at_end.pos.clone();
                positive(&d.at_end.rest, &mut end);
                r.end.extend(end.into_iter().filter(own));
                r.add_start.extend_from_slice(&d.start.add);
                r.add_end.extend_from_slice(&d.end.add);
                for c in &d.start.conditional {
                    r.add_start.extend_from_slice(&c.add);
                }
                for c in &d.end.conditional {
                    r.add_end.extend_from_slice(&c.add);
                }
            }
        }
        for v in [&mut r.start, &mut r.over_all, &mut r.end] {
            v.sort_unstable();
            v.dedup();
        }
        r
    }
}

impl TemporalRelaxation {
    /// Builds the relaxation; `None` when the task has no timed literals (the layered
    /// relaxation is as good and cheaper there).
    pub fn new(task: &Task) -> Option<Self> {
        if task.tils.is_empty() {
            return None;
        }
        Some(Self::build(task))
    }

    /// Builds the relaxation whether or not the task has timed literals: without them it
    /// has no window facts and estimates by time alone (used to direct the anytime phase at
    /// makespan).
    pub fn build(task: &Task) -> Self {
        let n = task.facts.len();
        let mut window_of = vec![None; n];
        let mut windows = Vec::new();
        let mut toggles: Vec<Vec<(Micros, bool, usize)>> = Vec::new();
        for (i, til) in task.tils.iter().enumerate() {
            let f = til.fact.index();
            if f >= n || !task.index.fact_adders.get(f).is_empty() {
                continue;
            }
            let w = match window_of[f] {
                Some(w) => w,
                None => {
                    let w = windows.len() as u32;
                    window_of[f] = Some(w);
                    windows.push(til.fact);
                    toggles.push(Vec::new());
                    w
                }
            };
            toggles[w as usize].push((micros(til.time), til.add, i));
        }
        let split = |facts: &[FactId], plain: &mut Vec<FactId>, win: &mut Vec<u32>| {
            for f in facts {
                match window_of.get(f.index()).copied().flatten() {
                    Some(w) => win.push(w),
                    None => plain.push(*f),
                }
            }
        };
        let mut actions = Vec::with_capacity(task.actions.len());
        for a in &task.actions {
            let parts = RelaxedParts::of(&a.kind);
            let mut r = RelaxedAction {
                pre_start: Vec::new(),
                pre_end: Vec::new(),
                win_start: Vec::new(),
                win_all: Vec::new(),
                win_end: Vec::new(),
                add_start: parts.add_start,
                add_end: parts.add_end,
                duration: 0,
            };
            match &a.kind {
                ActionKind::Instant(_) => split(&parts.start, &mut r.pre_start, &mut r.win_start),
                ActionKind::Durative(d) => {
                    // A window fact needed over all must hold for the whole duration, not
                    // only at the start: those are told apart here.
                    let (over_all, at_start): (Vec<FactId>, Vec<FactId>) = parts
                        .start
                        .iter()
                        .partition(|f| parts.over_all.binary_search(f).is_ok());
                    split(&at_start, &mut r.pre_start, &mut r.win_start);
                    split(&over_all, &mut r.pre_start, &mut r.win_all);
                    split(&parts.end, &mut r.pre_end, &mut r.win_end);
                    r.duration = d
                        .constant_bounds()
                        .map(|b| micros(b.min.max(0.0)))
                        .unwrap_or(0);
                }
            }
            for v in [&mut r.pre_start, &mut r.pre_end] {
                v.sort_unstable();
                v.dedup();
            }
            actions.push(r);
        }
        let mut consumers = vec![Vec::new(); n];
        for (i, a) in actions.iter().enumerate() {
            for f in a.pre_start.iter().chain(&a.pre_end) {
                if let Some(c) = consumers.get_mut(f.index()) {
                    c.push(i as u32);
                }
            }
        }
        let mut goal_all = task.goal.pos.clone();
        positive(&task.goal.rest, &mut goal_all);
        let (mut goal, mut goal_windows) = (Vec::new(), Vec::new());
        split(&goal_all, &mut goal, &mut goal_windows);
        let conditions: Vec<u32> = actions
            .iter()
            .map(|a| (a.pre_start.len() + a.pre_end.len()) as u32)
            .collect();
        let unconditioned = (0..actions.len() as u32)
            .filter(|&i| conditions[i as usize] == 0)
            .collect();
        TemporalRelaxation {
            actions,
            consumers,
            window_of,
            windows,
            toggles,
            goal,
            goal_windows,
            conditions,
            unconditioned,
        }
    }

    /// The open intervals of every window fact from `now` on, given which facts hold now and
    /// which timed literals are still to come.
    fn intervals(&self, facts: &FactSet, now: Micros, next_til: usize, s: &mut TemporalScratch) {
        s.intervals.resize(self.windows.len(), Vec::new());
        for (w, f) in self.windows.iter().enumerate() {
            let iv = &mut s.intervals[w];
            iv.clear();
            let mut open = facts.contains(*f).then_some(now);
            // A window's toggles are in timed-literal order: the past ones are a prefix,
            // skipped at once rather than one by one at every evaluation.
            let toggles = &self.toggles[w];
            let first = toggles.partition_point(|&(_, _, idx)| idx < next_til);
            for &(t, add, _) in &toggles[first..] {
                match (add, open) {
                    (true, None) => open = Some(t),
                    (false, Some(o)) => {
                        if t > o {
                            iv.push((o, t));
                        }
                        open = None;
                    }
                    _ => {}
                }
            }
            if let Some(o) = open {
                iv.push((o, NEVER));
            }
        }
    }

    /// The earliest start `t >= from` such that every window fact in `at_start` is open at
    /// `t`, every one in `over_all` over `[t, t + d]`, and every one in `at_end` at `t + d`,
    /// each ε inside its window's edges (a window opened at time `o` is seen from `o + ε`;
    /// one the current state already has is seen at once).
    fn fit(&self, a: &RelaxedAction, from: Micros, now: Micros, s: &TemporalScratch) -> Micros {
        if a.win_start.is_empty() && a.win_all.is_empty() && a.win_end.is_empty() {
            return from;
        }
        let d = a.duration;
        let mut t = from;
        // Each round moves `t` to the next window edge, so rounds are bounded by the number of
        // windows involved.
        for _ in 0..64 {
            let mut moved = false;
            let needs = a
                .win_start
                .iter()
                .map(|w| (w, 0, 0))
                .chain(a.win_all.iter().map(|w| (w, 0, d)))
                .chain(a.win_end.iter().map(|w| (w, d, d)));
            for (w, lo, hi) in needs {
                let iv = &s.intervals[*w as usize];
                // The first interval that can still contain [t + lo, t + hi].
                let fits = iv.iter().find_map(|&(o, c)| {
                    let first = if o == now { o } else { o.saturating_add(EPS) };
                    let last = if c == NEVER { NEVER } else { c - EPS };
                    let start = t.max(first.saturating_sub(lo));
                    (start.saturating_add(hi) <= last).then_some(start)
                });
                match fits {
                    Some(start) if start == t => {}
                    Some(start) => {
                        t = start;
                        moved = true;
                    }
                    None => return NEVER,
                }
            }
            if !moved {
                return t;
            }
        }
        NEVER
    }

    /// Evaluates a state at time `now` whose true facts are `facts`; `pending` are facts
    /// that running actions add at the given times; `next_til` indexes the first timed
    /// literal still to come.
    pub fn evaluate(
        &self,
        task: &Task,
        facts: &FactSet,
        now: f64,
        pending: &[(FactId, f64)],
        next_til: usize,
        s: &mut TemporalScratch,
    ) -> Estimate {
        let now = micros(now);
        let n = self.window_of.len();
        self.intervals(facts, now, next_til, s);
        s.time.clear();
        s.time.resize(n, NEVER);
        s.supporter.clear();
        s.supporter.resize(n, u32::MAX);
        s.waiting.clone_from(&self.conditions);
        s.start_at.clear();
        s.start_at.resize(self.actions.len(), NEVER);
        let mut queue: BinaryHeap<Reverse<(Micros, u32)>> = BinaryHeap::new();
        // The facts true now are most of the sweep's events and all come first: a sorted
        // list merged with the heap pops them in the heap's own order (time, then id)
        // without pushing each one.
        s.now_facts.clear();
        for f in facts.iter() {
            if f.index() < n && self.window_of[f.index()].is_none() {
                s.time[f.index()] = now;
                s.now_facts.push(f.0);
            }
        }
        s.now_facts.sort_unstable();
        let mut next_now = 0;
        for &(f, t) in pending {
            let t = micros(t);
            if f.index() < n && t < s.time[f.index()] {
                s.time[f.index()] = t;
                queue.push(Reverse((t, f.0)));
            }
        }
        for til in task.tils.iter().skip(next_til) {
            let f = til.fact.index();
            if til.add && f < n && self.window_of[f].is_none() {
                let t = micros(til.time);
                if t < s.time[f] {
                    s.time[f] = t;
                    queue.push(Reverse((t, til.fact.0)));
                }
            }
        }
        // Actions with no ordinary conditions start as early as their windows allow.
        for &i in &self.unconditioned {
            self.schedule(i as usize, now, now, s, &mut queue);
        }
        loop {
            let listed = s.now_facts.get(next_now).copied();
            let (t, f) = match (listed, queue.peek()) {
                (Some(f), Some(&Reverse(top))) if top < (now, f) => {
                    queue.pop();
                    top
                }
                (Some(f), _) => {
                    next_now += 1;
                    (now, f)
                }
                (None, Some(&Reverse(top))) => {
                    queue.pop();
                    top
                }
                (None, None) => break,
            };
            if s.time[f as usize] != t {
                continue;
            }
            for &a in &self.consumers[f as usize] {
                let w = &mut s.waiting[a as usize];
                *w -= 1;
                if *w == 0 {
                    let act = &self.actions[a as usize];
                    let ready = act
                        .pre_start
                        .iter()
                        .map(|p| s.time[p.index()])
                        .max()
                        .unwrap_or(now);
                    let end_ready = act
                        .pre_end
                        .iter()
                        .map(|p| s.time[p.index()].saturating_sub(act.duration))
                        .max()
                        .unwrap_or(now);
                    self.schedule(
                        a as usize,
                        ready.max(end_ready).max(now),
                        now,
                        s,
                        &mut queue,
                    );
                }
            }
        }
        let goal_time = self
            .goal
            .iter()
            .map(|g| s.time[g.index()])
            .max()
            .unwrap_or(now);
        let windows_ok = self.goal_windows.iter().all(|w| {
            s.intervals[*w as usize]
                .last()
                .is_some_and(|&(_, c)| c == NEVER)
        });
        if goal_time == NEVER || !windows_ok {
            return Estimate {
                h: None,
                helpful: Vec::new(),
                waits: false,
                end: None,
            };
        }
        let mut estimate = self.extract(facts, s);
        estimate.end = Some(goal_time as f64 / 1e6);
        estimate
    }

    fn schedule(
        &self,
        a: usize,
        ready: Micros,
        now: Micros,
        s: &mut TemporalScratch,
        queue: &mut BinaryHeap<Reverse<(Micros, u32)>>,
    ) {
        let act = &self.actions[a];
        let t = self.fit(act, ready, now, s);
        if t == NEVER {
            return;
        }
        s.start_at[a] = t;
        let end = t.saturating_add(act.duration);
        for (adds, at) in [(&act.add_start, t), (&act.add_end, end)] {
            for f in adds {
                let fi = f.index();
                if fi < s.time.len() && at < s.time[fi] {
                    s.time[fi] = at;
                    s.supporter[fi] = a as u32;
                    queue.push(Reverse((at, f.0)));
                }
            }
        }
    }

    fn extract(&self, facts: &FactSet, s: &mut TemporalScratch) -> Estimate {
        let n = self.window_of.len();
        s.marked.clear();
        s.marked.resize(n, false);
        s.in_plan.clear();
        s.in_plan.resize(self.actions.len(), false);
        let mut todo: Vec<FactId> = self.goal.clone();
        let (mut h, mut helpful, mut waits) = (0u32, Vec::new(), false);
        while let Some(g) = todo.pop() {
            let gi = g.index();
            if s.marked[gi] || facts.contains(g) {
                continue;
            }
            s.marked[gi] = true;
            let a = s.supporter[gi];
            if a == u32::MAX {
                waits = true;
                continue;
            }
            if !s.in_plan[a as usize] {
                s.in_plan[a as usize] = true;
                h += 1;
                let act = &self.actions[a as usize];
                let closed = act
                    .win_start
                    .iter()
                    .chain(&act.win_all)
                    .any(|w| !facts.contains(self.windows[*w as usize]));
                // Waiting for a window to open is progress too.
                waits |= closed;
                if !closed && act.pre_start.iter().all(|p| facts.contains(*p)) {
                    helpful.push(ActionId(a));
                }
                todo.extend_from_slice(&act.pre_start);
                todo.extend_from_slice(&act.pre_end);
            }
        }
        Estimate {
            h: Some(h),
            helpful,
            waits,
            end: None,
        }
    }
}
