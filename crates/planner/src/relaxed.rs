//! The search heuristic: FF's relaxed plan (Hoffmann & Nebel 2001) over *compressed* durative
//! actions, as the sequential engines of Kairos (M2) and YAHSP do.
//!
//! Each durative action is relaxed into one step that needs its at-start condition, its
//! over-all and at-end conditions (minus what its own start adds), and adds everything its
//! start and end add. Deletes and negative conditions are ignored; a numeric start condition
//! false in the state waits until some reachable action moves one of its variables in the
//! helpful direction (amounts are ignored). Facts a
//! running action will add at its end, and facts a future timed initial literal adds, count
//! as reachable one layer after the state.
//!
//! The estimate is the number of steps of the relaxed plan extracted from the layered
//! exploration; its steps whose conditions already hold are the *helpful actions* the search
//! tries first. Amounts count once, after extraction: where the plan's steps together use up
//! more of a variable than the state has (their constant decreases summed), the earliest
//! reachable step that raises it joins the plan with what it needs, so that a rover is told
//! to recharge before its battery runs flat far from the sun.

use crate::task::{
    ActionId, ActionKind, AssignOp, CompOp, Comparison, Effects, FactId, FactSet, Formula,
    NumEffect, NumId, Task,
};

/// Precomputed relaxed actions of one task.
#[derive(Clone, Debug)]
pub struct Relaxation {
    /// Numeric start conditions of each action (at start and over all), with the
    /// directions of change of each variable that would help them.
    num_pre: Vec<Vec<NumPre>>,
    /// For each numeric variable and direction (`2 * var + up`), the conditions it helps,
    /// as (action, index into its `num_pre`).
    helps: Vec<Vec<(u32, u32)>>,
    /// The variable directions each action's effects move (`2 * var + up`).
    moves: Vec<Vec<u32>>,
    pre: Vec<Vec<FactId>>,
    add: Vec<Vec<FactId>>,
    consumers: Vec<Vec<u32>>,
    goal: Vec<FactId>,
    facts: usize,
    /// What each action uses up for certain: (variable, amount) of its constant decreases.
    spends: Vec<Vec<(u32, f64)>>,
    /// For each variable, the actions that may raise it (a recharge, a refuel).
    raisers: Vec<Vec<u32>>,
}

/// A numeric condition of a relaxed action and the variable moves that may satisfy it
/// (Metric-FF's monotonicity, coarsened: a condition false now becomes reachable once some
/// reachable action moves one of its variables the helpful way).
#[derive(Clone, Debug)]
struct NumPre {
    comparison: Comparison,
}

fn helping_moves(c: &Comparison) -> Vec<u32> {
    let (mut lhs, mut rhs) = (Vec::new(), Vec::new());
    c.lhs.vars(&mut lhs);
    c.rhs.vars(&mut rhs);
    let mut out = Vec::new();
    let mut add = |vars: &[NumId], up: bool| {
        out.extend(vars.iter().map(|v| 2 * v.0 + u32::from(up)));
    };
    match c.op {
        CompOp::Ge | CompOp::Gt => {
            add(&lhs, true);
            add(&rhs, false);
        }
        CompOp::Le | CompOp::Lt => {
            add(&lhs, false);
            add(&rhs, true);
        }
        CompOp::Eq => {
            for up in [false, true] {
                add(&lhs, up);
                add(&rhs, up);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn effect_moves(e: &Effects, out: &mut Vec<u32>) {
    let mut one = |n: &NumEffect| {
        let v = 2 * n.var.0;
        let sign = n.value.constant().map(f64::signum);
        match (n.op, sign) {
            (AssignOp::Increase, Some(s)) if s < 0.0 => out.push(v),
            (AssignOp::Increase, _) => out.push(v + 1),
            (AssignOp::Decrease, Some(s)) if s < 0.0 => out.push(v + 1),
            (AssignOp::Decrease, _) => out.push(v),
            _ => {
                out.push(v);
                out.push(v + 1);
            }
        }
    };
    e.num.iter().for_each(&mut one);
    for c in &e.conditional {
        c.num.iter().for_each(&mut one);
    }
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
    /// The time by which the relaxation reaches every goal, where it models time (the
    /// temporal relaxation): no plan from the state ends earlier.
    pub end: Option<f64>,
}

/// Reusable buffers of an evaluation.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    /// For each action, the relaxed action that first made each of its false numeric
    /// conditions reachable (`u32::MAX` while none has).
    num_achiever: Vec<Vec<u32>>,
    /// For each action, which of its numeric conditions were false in the state.
    num_false: Vec<Vec<bool>>,
    level: Vec<u32>,
    achiever: Vec<u32>,
    unsat: Vec<u32>,
    marked: Vec<bool>,
    in_plan: Vec<bool>,
    /// What the relaxed plan's steps use up, per variable they touch.
    spent: Vec<(u32, f64)>,
}

/// A relaxed plan being extracted.
#[derive(Default)]
struct Extracted {
    /// Its steps, in the order extracted.
    steps: Vec<u32>,
    h: u32,
    helpful: Vec<ActionId>,
    waits: bool,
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
        let mut num_pre: Vec<Vec<NumPre>> = Vec::with_capacity(task.actions.len());
        let mut moves: Vec<Vec<u32>> = Vec::with_capacity(task.actions.len());
        let mut helps: Vec<Vec<(u32, u32)>> = vec![Vec::new(); 2 * task.nums.len()];
        let mut spends = Vec::with_capacity(task.actions.len());
        for (i, a) in task.actions.iter().enumerate() {
            let (conds, effects): (Vec<&Comparison>, Vec<&Effects>) = match &a.kind {
                ActionKind::Instant(x) => (x.precondition.num.iter().collect(), vec![&x.effects]),
                ActionKind::Durative(d) => (
                    d.at_start.num.iter().chain(&d.over_all.num).collect(),
                    vec![&d.start, &d.end],
                ),
            };
            let mut list = Vec::new();
            for c in conds {
                if c.lhs.reads_duration() || c.rhs.reads_duration() {
                    continue;
                }
                for m in helping_moves(c) {
                    if let Some(h) = helps.get_mut(m as usize) {
                        h.push((i as u32, list.len() as u32));
                    }
                }
                list.push(NumPre {
                    comparison: c.clone(),
                });
            }
            num_pre.push(list);
            let mut spent = Vec::new();
            for e in &effects {
                for n in &e.num {
                    let amount = match (n.op, n.value.constant()) {
                        (AssignOp::Decrease, Some(c)) => c,
                        (AssignOp::Increase, Some(c)) => -c,
                        _ => continue,
                    };
                    if amount > 0.0 {
                        spent.push((n.var.0, amount));
                    }
                }
            }
            spends.push(spent);
            let mut mv = Vec::new();
            for e in effects {
                effect_moves(e, &mut mv);
            }
            mv.sort_unstable();
            mv.dedup();
            moves.push(mv);
        }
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
        let mut raisers = vec![Vec::new(); task.nums.len()];
        for (i, mv) in moves.iter().enumerate() {
            for m in mv.iter().filter(|m| *m % 2 == 1) {
                if let Some(r) = raisers.get_mut((m / 2) as usize) {
                    r.push(i as u32);
                }
            }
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
            num_pre,
            helps,
            moves,
            pre,
            add,
            consumers,
            goal,
            facts: n,
            spends,
            raisers,
        }
    }

    /// The goal facts the relaxation aims at.
    pub fn goal(&self) -> &[FactId] {
        &self.goal
    }

    /// Facts reachable from `facts` plus `soon` in the relaxation (for explaining why a
    /// problem is unsolvable).
    pub fn reachable(&self, facts: &FactSet, nums: &[f64], soon: &[FactId]) -> Vec<bool> {
        let mut scratch = Scratch::default();
        self.explore(facts, nums, soon, &mut scratch);
        scratch.level.iter().map(|l| *l != UNREACHED).collect()
    }

    fn explore(&self, facts: &FactSet, nums: &[f64], soon: &[FactId], s: &mut Scratch) {
        let n_actions = self.pre.len();
        s.num_false.resize(n_actions, Vec::new());
        s.num_achiever.resize(n_actions, Vec::new());
        s.level.clear();
        s.level.resize(self.facts, UNREACHED);
        s.achiever.clear();
        s.achiever.resize(self.facts, u32::MAX);
        s.unsat.clear();
        s.unsat.extend(self.pre.iter().map(|p| p.len() as u32));
        for (a, conds) in self.num_pre.iter().enumerate() {
            let nf = &mut s.num_false[a];
            nf.clear();
            nf.extend(conds.iter().map(|c| !c.comparison.holds(nums, None)));
            let ach = &mut s.num_achiever[a];
            ach.clear();
            ach.resize(conds.len(), u32::MAX);
            s.unsat[a] += nf.iter().filter(|x| **x).count() as u32;
        }
        let mut frontier: Vec<FactId> = Vec::new();
        for f in facts.iter() {
            if let Some(l) = s.level.get_mut(f.index()) {
                *l = 0;
                frontier.push(f);
            }
        }
        let mut ready: Vec<u32> = (0..n_actions as u32)
            .filter(|a| s.unsat[*a as usize] == 0)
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
            let applied: Vec<u32> = ready.clone();
            for a in ready.drain(..) {
                for &f in &self.add[a as usize] {
                    if s.level[f.index()] == UNREACHED {
                        s.level[f.index()] = layer;
                        s.achiever[f.index()] = a;
                        new_facts.push(f);
                    }
                }
            }
            // Numeric conditions that the applied actions' moves may now satisfy.
            let mut newly_ready = Vec::new();
            for &a in &applied {
                for &m in &self.moves[a as usize] {
                    for &(b, k) in &self.helps[m as usize] {
                        let (bi, ki) = (b as usize, k as usize);
                        if s.num_false[bi][ki] && s.num_achiever[bi][ki] == u32::MAX {
                            s.num_achiever[bi][ki] = a;
                            s.unsat[bi] -= 1;
                            if s.unsat[bi] == 0 {
                                newly_ready.push(b);
                            }
                        }
                    }
                }
            }
            if new_facts.is_empty() && newly_ready.is_empty() {
                break;
            }
            ready.extend(newly_ready);
            frontier = new_facts;
        }
    }

    /// Evaluates a state whose true facts are `facts`; `soon` are facts that running actions
    /// or future timed literals will add.
    pub fn evaluate(
        &self,
        facts: &FactSet,
        nums: &[f64],
        soon: &[FactId],
        s: &mut Scratch,
    ) -> Estimate {
        self.explore(facts, nums, soon, s);
        if self
            .goal
            .iter()
            .any(|g| s.level.get(g.index()).is_none_or(|l| *l == UNREACHED))
        {
            return Estimate {
                h: None,
                helpful: Vec::new(),
                waits: false,
                end: None,
            };
        }
        s.marked.clear();
        s.marked.resize(self.facts, false);
        s.in_plan.clear();
        s.in_plan.resize(self.pre.len(), false);
        let mut plan = Extracted::default();
        let mut todo: Vec<FactId> = self.goal.clone();
        self.extract(&mut todo, s, &mut plan);
        if self.refill(nums, s, &mut plan, &mut todo) {
            self.extract(&mut todo, s, &mut plan);
        }
        Estimate {
            h: Some(plan.h),
            helpful: plan.helpful,
            waits: plan.waits,
            end: None,
        }
    }

    /// Adds to `plan` the relaxed actions that support the facts of `todo`, and theirs.
    fn extract(&self, todo: &mut Vec<FactId>, s: &mut Scratch, plan: &mut Extracted) {
        while let Some(g) = todo.pop() {
            let gi = g.index();
            if s.marked[gi] || s.level[gi] == 0 {
                continue;
            }
            s.marked[gi] = true;
            let a = s.achiever[gi];
            if a == u32::MAX {
                plan.waits = true; // supplied by a running action or a timed literal
                continue;
            }
            self.add_step(a, s, plan, todo);
        }
    }

    /// Puts action `a` into the relaxed plan, with the actions that made its numeric
    /// conditions reachable; their conditions go to `todo`.
    fn add_step(&self, a: u32, s: &mut Scratch, plan: &mut Extracted, todo: &mut Vec<FactId>) {
        if s.in_plan[a as usize] {
            return;
        }
        s.in_plan[a as usize] = true;
        plan.h += 1;
        plan.steps.push(a);
        let pre = &self.pre[a as usize];
        let num_ok = !s.num_false[a as usize].iter().any(|x| *x);
        if num_ok && pre.iter().all(|p| s.level[p.index()] == 0) {
            plan.helpful.push(ActionId(a));
        }
        todo.extend_from_slice(pre);
        // The actions that made its numeric conditions reachable join the plan.
        for k in 0..s.num_false[a as usize].len() {
            let b = s.num_achiever[a as usize][k];
            if s.num_false[a as usize][k] && b != u32::MAX && !s.in_plan[b as usize] {
                s.in_plan[b as usize] = true;
                plan.h += 1;
                plan.steps.push(b);
                let bpre = &self.pre[b as usize];
                if bpre.iter().all(|p| s.level[p.index()] == 0) {
                    plan.helpful.push(ActionId(b));
                }
                todo.extend_from_slice(bpre);
            }
        }
    }

    /// Where the relaxed plan's steps together use up more of a variable than the state
    /// has (a rover's energy over the navigations it plans) and none of them raises it,
    /// adds the earliest reachable action that does (a recharge) and puts the facts it
    /// needs on `todo`. Deletes are relaxed, but consumption adds up: without this, a plan
    /// that runs the battery flat far from the sun looks as good as one that recharges on
    /// the way, until it is too late. True if a step was added.
    fn refill(
        &self,
        nums: &[f64],
        s: &mut Scratch,
        plan: &mut Extracted,
        todo: &mut Vec<FactId>,
    ) -> bool {
        // Only the variables the plan spends are visited: a few, where the task has many.
        s.spent.clear();
        for &a in &plan.steps {
            for &(v, amount) in &self.spends[a as usize] {
                match s.spent.iter_mut().find(|(w, _)| *w == v) {
                    Some((_, total)) => *total += amount,
                    None => s.spent.push((v, amount)),
                }
            }
        }
        s.spent.sort_unstable_by_key(|(v, _)| *v);
        let mut added = false;
        for k in 0..s.spent.len() {
            let (v, total) = s.spent[k];
            let v = v as usize;
            // A plan that raises the variable itself (a truck's deliveries free the
            // capacity its loads take) is left as it is.
            let has = nums.get(v).copied().unwrap_or(f64::INFINITY);
            if total <= has + 1e-9 || self.raisers[v].iter().any(|b| s.in_plan[*b as usize]) {
                continue;
            }
            let reached = |b: &u32| s.unsat[*b as usize] == 0;
            let level = |b: &u32| {
                self.pre[*b as usize]
                    .iter()
                    .map(|p| s.level[p.index()])
                    .max()
                    .unwrap_or(0)
            };
            let Some(b) = self.raisers[v]
                .iter()
                .filter(|b| reached(b))
                .min_by_key(|b| level(b))
            else {
                continue;
            };
            self.add_step(*b, s, plan, todo);
            added = true;
        }
        added
    }
}
