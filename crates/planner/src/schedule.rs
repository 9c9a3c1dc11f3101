//! Slack removal: reschedule a found plan on the partial order its happenings induce.
//!
//! The search keeps *every* pair of happenings ε apart and starts actions one at a time, so
//! its plans are long. Here each happening (an action's start or end, or a timed literal)
//! is ordered only after the happenings it must follow: the last writer of each fact or value
//! it reads or writes, and the readers since that write (as in plan deordering, Bäckström
//! 1998, and POPF's ordering rules). Over-all conditions count as read at both ends of their
//! action, so a deleter can never move inside the interval. Each ordering becomes
//! `t_j >= t_i + ε`, each durative action `t_end = t_start + d`, each timed literal a pinned time; the
//! earliest solution of these difference constraints (a longest-path fixpoint) is the least
//! makespan schedule for that order. Start times stay on the 1 ms grid, rounded up, so every
//! gap survives printing.
//!
//! The result is a proposal: the caller validates it and keeps the original if it fails.

use crate::search::{Schedule, Step, TICK};
use crate::task::{ActionKind, Condition, Effects, FactId, NumId, Task};

#[derive(Default)]
struct Access {
    reads: Vec<usize>,
    writes: Vec<usize>,
}

/// One happening of the plan.
struct Event {
    /// Index into the steps, or `None` for a timed literal.
    step: Option<usize>,
    /// Offset from the step's start (0 for a start, d for an end).
    offset: f64,
    /// Pinned time of a timed literal.
    pinned: Option<f64>,
    facts: Access,
    nums: Access,
}

fn cond_reads(c: &Condition, facts: &mut Vec<usize>, nums: &mut Vec<usize>) {
    let mut f: Vec<FactId> = Vec::new();
    c.facts(&mut f);
    facts.extend(f.iter().map(|x| x.index()));
    let mut n: Vec<NumId> = Vec::new();
    c.vars(&mut n);
    nums.extend(n.iter().map(|x| x.index()));
}

fn effect_access(e: &Effects, fa: &mut Access, na: &mut Access) {
    fa.writes
        .extend(e.add.iter().chain(&e.del).map(|f| f.index()));
    for n in &e.num {
        na.writes.push(n.var.index());
        let mut v = Vec::new();
        n.value.vars(&mut v);
        na.reads.extend(v.iter().map(|x| x.index()));
    }
    for c in &e.conditional {
        for part in c.condition.parts() {
            cond_reads(part, &mut fa.reads, &mut na.reads);
        }
        fa.writes
            .extend(c.add.iter().chain(&c.del).map(|f| f.index()));
        for n in &c.num {
            na.writes.push(n.var.index());
            let mut v = Vec::new();
            n.value.vars(&mut v);
            na.reads.extend(v.iter().map(|x| x.index()));
        }
    }
}

fn events(task: &Task, plan: &Schedule) -> Vec<Event> {
    let mut out = Vec::new();
    for (i, s) in plan.steps.iter().enumerate() {
        let Some(a) = task.actions.get(s.action.index()) else {
            continue;
        };
        match &a.kind {
            ActionKind::Instant(inst) => {
                let mut e = Event {
                    step: Some(i),
                    offset: 0.0,
                    pinned: None,
                    facts: Access::default(),
                    nums: Access::default(),
                };
                cond_reads(&inst.precondition, &mut e.facts.reads, &mut e.nums.reads);
                effect_access(&inst.effects, &mut e.facts, &mut e.nums);
                out.push(e);
            }
            ActionKind::Durative(d) => {
                let mut start = Event {
                    step: Some(i),
                    offset: 0.0,
                    pinned: None,
                    facts: Access::default(),
                    nums: Access::default(),
                };
                cond_reads(&d.at_start, &mut start.facts.reads, &mut start.nums.reads);
                cond_reads(&d.over_all, &mut start.facts.reads, &mut start.nums.reads);
                for c in &d.duration {
                    let mut v = Vec::new();
                    c.value.vars(&mut v);
                    start.nums.reads.extend(v.iter().map(|x| x.index()));
                }
                effect_access(&d.start, &mut start.facts, &mut start.nums);
                let mut end = Event {
                    step: Some(i),
                    offset: s.duration.unwrap_or(0.0),
                    pinned: None,
                    facts: Access::default(),
                    nums: Access::default(),
                };
                cond_reads(&d.at_end, &mut end.facts.reads, &mut end.nums.reads);
                cond_reads(&d.over_all, &mut end.facts.reads, &mut end.nums.reads);
                effect_access(&d.end, &mut end.facts, &mut end.nums);
                out.push(start);
                out.push(end);
            }
        }
    }
    for t in &task.tils {
        out.push(Event {
            step: None,
            offset: 0.0,
            pinned: Some(t.time),
            facts: Access {
                reads: Vec::new(),
                writes: vec![t.fact.index()],
            },
            nums: Access::default(),
        });
    }
    out
}

fn event_time(plan: &Schedule, e: &Event) -> f64 {
    match (e.pinned, e.step) {
        (Some(t), _) => t,
        (None, Some(i)) => plan.steps[i].time + e.offset,
        (None, None) => 0.0,
    }
}

/// Orderings `(before, after)` between events given in time order, from the last writer and
/// the readers since of every fact and value.
fn orderings(evs: &[Event], order: &[usize], facts: usize, nums: usize) -> Vec<(usize, usize)> {
    // A step's own start and end are tied by its duration, not by an ordering.
    let same_step = |a: usize, b: usize| evs[a].step.is_some() && evs[a].step == evs[b].step;
    let mut edges = Vec::new();
    let mut last_write = [vec![usize::MAX; facts], vec![usize::MAX; nums]];
    let mut readers: [Vec<Vec<usize>>; 2] = [vec![Vec::new(); facts], vec![Vec::new(); nums]];
    for &i in order {
        for (k, acc) in [&evs[i].facts, &evs[i].nums].into_iter().enumerate() {
            for &r in &acc.reads {
                if let Some(&w) = last_write[k].get(r)
                    && w != usize::MAX
                    && w != i
                {
                    edges.push((w, i));
                }
            }
            for &w in &acc.writes {
                let Some(&lw) = last_write[k].get(w) else {
                    continue;
                };
                if lw != usize::MAX && lw != i {
                    edges.push((lw, i));
                }
                for &r in &readers[k][w] {
                    if r != i {
                        edges.push((r, i));
                    }
                }
            }
            for &r in &acc.reads {
                if let Some(list) = readers[k].get_mut(r) {
                    list.push(i);
                }
            }
            for &w in &acc.writes {
                if let Some(slot) = last_write[k].get_mut(w) {
                    *slot = i;
                    readers[k][w].clear();
                }
            }
        }
    }
    edges.retain(|&(a, b)| !same_step(a, b));
    edges.sort_unstable();
    edges.dedup();
    edges
}

fn ceil_tick(t: f64) -> f64 {
    ((t / TICK) - 1e-6).ceil() / 1000.0
}

/// The plan with every step as early as its orderings allow, or `None` if the orderings
/// cannot be met (a timed literal would have to move).
pub fn compress(task: &Task, plan: &Schedule) -> Option<Schedule> {
    let evs = events(task, plan);
    let mut order: Vec<usize> = (0..evs.len()).collect();
    order.sort_by(|a, b| {
        event_time(plan, &evs[*a])
            .total_cmp(&event_time(plan, &evs[*b]))
            .then(a.cmp(b))
    });
    let edges = orderings(&evs, &order, task.facts.len(), task.nums.len());
    let mut start: Vec<f64> = vec![0.0; plan.steps.len()];
    let time = |start: &[f64], e: &Event| match (e.pinned, e.step) {
        (Some(t), _) => t,
        (None, Some(i)) => start[i] + e.offset,
        (None, None) => 0.0,
    };
    let mut changed = true;
    let mut rounds = 0;
    while changed {
        changed = false;
        rounds += 1;
        if rounds > evs.len() + 2 {
            return None;
        }
        for &(a, b) in &edges {
            let need = time(&start, &evs[a]) + TICK;
            let eb = &evs[b];
            match (eb.pinned, eb.step) {
                (Some(t), _) => {
                    if need > t + 1e-9 {
                        return None;
                    }
                }
                (None, Some(i)) => {
                    let s = ceil_tick(need - eb.offset);
                    if s > start[i] + 1e-9 {
                        start[i] = s;
                        changed = true;
                    }
                }
                (None, None) => {}
            }
        }
    }
    let mut steps: Vec<Step> = plan
        .steps
        .iter()
        .zip(&start)
        .map(|(s, t)| Step {
            action: s.action,
            time: *t,
            duration: s.duration,
        })
        .collect();
    steps.sort_by(|a, b| a.time.total_cmp(&b.time));
    Some(Schedule { steps })
}
