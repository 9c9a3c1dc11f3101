//! The search heuristic: FF's relaxed plan (Hoffmann & Nebel 2001) over *compressed* durative
//! actions, as the sequential engines of Kairos (M2) and YAHSP do.
//!
//! Each durative action is relaxed into one step that needs its at-start condition, its
//! over-all and at-end conditions (minus what its own start adds), and adds everything its
//! start and end add. Deletes, negative conditions and numeric conditions are ignored (the
//! numeric relaxation is future work: energy and fuel are not guided, only checked). Facts a
//! running action will add at its end, and facts a future timed initial literal adds, count
//! as reachable one layer after the state.
//!
//! The estimate is the number of steps of the relaxed plan extracted from the layered
//! exploration; its steps whose conditions already hold are the *helpful actions* the search
//! tries first.

use crate::task::{ActionId, ActionKind, FactId, FactSet, Formula, Task};

/// Precomputed relaxed actions of one task.
#[derive(Clone, Debug)]
pub struct Relaxation {
    pre: Vec<Vec<FactId>>,
    add: Vec<Vec<FactId>>,
    consumers: Vec<Vec<u32>>,
    goal: Vec<FactId>,
    facts: usize,
}

/// What one evaluation found.
#[derive(Clone, Debug, Default)]
pub struct Estimate {
    /// Steps of the relaxed plan; `None` when a goal is unreachable even relaxed.
    pub h: Option<u32>,
    /// Relaxed-plan actions whose conditions hold now.
    pub helpful: Vec<ActionId>,
    /// Whether the relaxed plan relies on a fact that only a running action's end or a
    /// future timed literal supplies, so that letting time pass is helpful.
    pub waits: bool,
}

/// Reusable buffers of an evaluation.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    level: Vec<u32>,
    achiever: Vec<u32>,
    unsat: Vec<u32>,
    marked: Vec<bool>,
    in_plan: Vec<bool>,
}

const UNREACHED: u32 = u32::MAX;

fn positive_literals(f: &Formula, out: &mut Vec<FactId>) {
    match f {
        Formula::Lit(id, true) => out.push(*id),
        Formula::And(fs) => fs.iter().for_each(|f| positive_literals(f, out)),
        _ => {}
    }
}

impl Relaxation {
    /// Builds the relaxed actions of `task`.
    pub fn new(task: &Task) -> Self {
        let n = task.facts.len();
        let mut pre = Vec::with_capacity(task.actions.len());
        let mut add = Vec::with_capacity(task.actions.len());
        for a in &task.actions {
            let (mut p, mut ad) = (Vec::new(), Vec::new());
            match &a.kind {
                ActionKind::Instant(i) => {
                    p.extend_from_slice(&i.precondition.pos);
                    positive_literals(&i.precondition.rest, &mut p);
                    ad.extend_from_slice(&i.effects.add);
                    for c in &i.effects.conditional {
                        ad.extend_from_slice(&c.add);
                    }
                }
                ActionKind::Durative(d) => {
                    p.extend_from_slice(&d.at_start.pos);
                    positive_literals(&d.at_start.rest, &mut p);
                    let later = d.over_all.pos.iter().chain(&d.at_end.pos);
                    p.extend(later.filter(|f| d.start.add.binary_search(f).is_err()));
                    for e in [&d.start, &d.end] {
                        ad.extend_from_slice(&e.add);
                        for c in &e.conditional {
                            ad.extend_from_slice(&c.add);
                        }
                    }
                }
            }
            p.sort_unstable();
            p.dedup();
            ad.sort_unstable();
            ad.dedup();
            pre.push(p);
            add.push(ad);
        }
        let mut consumers = vec![Vec::new(); n];
        for (i, p) in pre.iter().enumerate() {
            for f in p {
                if let Some(c) = consumers.get_mut(f.index()) {
                    c.push(i as u32);
                }
            }
        }
        let mut goal = task.goal.pos.clone();
        positive_literals(&task.goal.rest, &mut goal);
        goal.sort_unstable();
        goal.dedup();
        Relaxation {
            pre,
            add,
            consumers,
            goal,
            facts: n,
        }
    }

    /// The goal facts the relaxation aims at.
    pub fn goal(&self) -> &[FactId] {
        &self.goal
    }

    /// Facts reachable from `facts` plus `soon` in the relaxation (for explaining why a
    /// problem is unsolvable).
    pub fn reachable(&self, facts: &FactSet, soon: &[FactId]) -> Vec<bool> {
        let mut scratch = Scratch::default();
        self.explore(facts, soon, &mut scratch);
        scratch.level.iter().map(|l| *l != UNREACHED).collect()
    }

    fn explore(&self, facts: &FactSet, soon: &[FactId], s: &mut Scratch) {
        let n_actions = self.pre.len();
        s.level.clear();
        s.level.resize(self.facts, UNREACHED);
        s.achiever.clear();
        s.achiever.resize(self.facts, u32::MAX);
        s.unsat.clear();
        s.unsat.extend(self.pre.iter().map(|p| p.len() as u32));
        let mut frontier: Vec<FactId> = Vec::new();
        for f in facts.iter() {
            if let Some(l) = s.level.get_mut(f.index()) {
                *l = 0;
                frontier.push(f);
            }
        }
        let mut ready: Vec<u32> = (0..n_actions as u32)
            .filter(|a| self.pre[*a as usize].is_empty())
            .collect();
        let mut next_soon: Vec<FactId> = soon
            .iter()
            .copied()
            .filter(|f| s.level.get(f.index()) == Some(&UNREACHED))
            .collect();
        let mut layer = 0u32;
        loop {
            for f in frontier.drain(..) {
                for &a in &self.consumers[f.index()] {
                    let u = &mut s.unsat[a as usize];
                    *u -= 1;
                    if *u == 0 {
                        ready.push(a);
                    }
                }
            }
            layer += 1;
            let mut new_facts = Vec::new();
            for f in next_soon.drain(..) {
                if s.level[f.index()] == UNREACHED {
                    s.level[f.index()] = layer;
                    new_facts.push(f);
                }
            }
            for a in ready.drain(..) {
                for &f in &self.add[a as usize] {
                    if s.level[f.index()] == UNREACHED {
                        s.level[f.index()] = layer;
                        s.achiever[f.index()] = a;
                        new_facts.push(f);
                    }
                }
            }
            if new_facts.is_empty() {
                break;
            }
            frontier = new_facts;
        }
    }

    /// Evaluates a state whose true facts are `facts`; `soon` are facts that running actions
    /// or future timed literals will add.
    pub fn evaluate(&self, facts: &FactSet, soon: &[FactId], s: &mut Scratch) -> Estimate {
        self.explore(facts, soon, s);
        if self
            .goal
            .iter()
            .any(|g| s.level.get(g.index()).is_none_or(|l| *l == UNREACHED))
        {
            return Estimate {
                h: None,
                helpful: Vec::new(),
                waits: false,
            };
        }
        s.marked.clear();
        s.marked.resize(self.facts, false);
        s.in_plan.clear();
        s.in_plan.resize(self.pre.len(), false);
        let mut todo: Vec<FactId> = self.goal.clone();
        let mut h = 0u32;
        let mut helpful = Vec::new();
        let mut waits = false;
        while let Some(g) = todo.pop() {
            let gi = g.index();
            if s.marked[gi] || s.level[gi] == 0 {
                continue;
            }
            s.marked[gi] = true;
            let a = s.achiever[gi];
            if a == u32::MAX {
                waits = true; // supplied by a running action or a timed literal
                continue;
            }
            if !s.in_plan[a as usize] {
                s.in_plan[a as usize] = true;
                h += 1;
                let pre = &self.pre[a as usize];
                if pre.iter().all(|p| s.level[p.index()] == 0) {
                    helpful.push(ActionId(a));
                }
                todo.extend_from_slice(pre);
            }
        }
        Estimate {
            h: Some(h),
            helpful,
            waits,
        }
    }
}
