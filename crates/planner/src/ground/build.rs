//! From reachable bindings to the ground task: instantiation with folding of static facts
//! and values, rounds of simplification on the ground actions, and renumbering.
//!
//! The rounds repeat three steps until nothing changes:
//! 1. simplify every action with the current knowledge and drop the ones whose condition,
//!    duration or unconditional effect amount became false or undefined, or that have no
//!    effect left;
//! 2. ground relaxed reachability over the remaining actions (snap actions, as in the lifted
//!    exploration) drops actions that are no longer reachable;
//! 3. a fluent atom no remaining action reaches is false forever; one that holds initially
//!    and that no remaining action or TIL deletes is true forever; a numeric variable no
//!    remaining action changes is a constant.

use super::lifted::{LEffect, LExpr, LFormula, LTerm, Schema, UNBOUND, World};
use super::reach::{Atoms, with_key};
use super::simplify::{
    FactSub, NumSub, and_of, bin, bool_formula, compare, neg, or_of, required_facts, split,
    subst_expr, subst_formula,
};
use crate::task::{
    Action, ActionKind, ConditionalEffect, DurationBounds, DurationConstraint, Durative, Effects,
    Expr, FactId, Formula, GroundAtom, Instantaneous, NumEffect, NumId, TimedCondition,
};

/// Changes of one snap action or one conditional effect, with internal ids.
#[derive(Clone, Debug, Default)]
pub(super) struct GSimple {
    pub add: Vec<FactId>,
    pub del: Vec<FactId>,
    pub num: Vec<NumEffect>,
}

impl GSimple {
    fn is_empty(&self) -> bool {
        self.add.is_empty() && self.del.is_empty() && self.num.is_empty()
    }
}

/// A conditional effect with internal ids.
#[derive(Clone, Debug)]
pub(super) struct GCond {
    pub cond: [Formula; 3],
    pub eff: GSimple,
}

/// The effects of one snap action with internal ids.
#[derive(Clone, Debug, Default)]
pub(super) struct GEff {
    pub simple: GSimple,
    pub conds: Vec<GCond>,
}

impl GEff {
    fn is_empty(&self) -> bool {
        self.simple.is_empty() && self.conds.is_empty()
    }
}

/// A ground action with internal ids (atom and numeric table indices).
#[derive(Clone, Debug)]
pub(super) struct GAction {
    pub schema: u32,
    pub args: Box<[u32]>,
    pub durative: bool,
    pub cond: [Formula; 3],
    pub duration: Vec<DurationConstraint>,
    pub eff: [GEff; 2],
}

/// What is known of an atom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum AtomSt {
    True,
    False,
    Fluent,
}

/// What is known of a numeric variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum NumSt {
    Fluent,
    Const(Option<f64>),
}

/// Instantiates bindings into ground actions.
pub(super) struct Builder<'w> {
    world: &'w World,
    pub atoms: Atoms,
    is_static: Vec<bool>,
    pub reached: Vec<bool>,
    /// Fluent numeric variables by `[function, args...]`.
    pub nums: Atoms,
    pub num_init: Vec<Option<f64>>,
}

impl<'w> Builder<'w> {
    pub fn new(world: &'w World, atoms: Atoms, is_static: Vec<bool>, reached: Vec<bool>) -> Self {
        Builder {
            world,
            atoms,
            is_static,
            reached,
            nums: Atoms::default(),
            num_init: Vec::new(),
        }
    }

    fn num_var(&mut self, key: &[u32]) -> NumId {
        let (id, new) = self.nums.intern(key);
        if new {
            self.num_init.push(self.world.values.get(key).copied());
        }
        NumId(id)
    }

    /// A ground expression; `None` when it reads an undefined static value.
    pub fn expr(&mut self, e: &LExpr, env: &[u32]) -> Option<Expr> {
        Some(match e {
            LExpr::Const(v) => Expr::Const(*v),
            LExpr::Func { func, args } => {
                let fluent = self
                    .world
                    .funcs
                    .get(*func as usize)
                    .is_some_and(|f| f.fluent);
                if fluent {
                    Expr::Var(with_key(*func, args, env, |k| self.num_var(k)))
                } else {
                    Expr::Const(with_key(*func, args, env, |k| {
                        self.world.values.get(k).copied()
                    })?)
                }
            }
            LExpr::Duration => Expr::Duration,
            LExpr::TotalTime => Expr::TotalTime,
            LExpr::Neg(e) => neg(self.expr(e, env)?),
            LExpr::Bin(op, a, b) => {
                let a = self.expr(a, env)?;
                let b = self.expr(b, env)?;
                bin(*op, a, b)?
            }
        })
    }

    /// A ground formula, folded with the static facts and the reachable atoms.
    pub fn formula(&mut self, f: &LFormula, env: &mut Vec<u32>) -> Formula {
        match f {
            LFormula::True => Formula::True,
            LFormula::False => Formula::False,
            LFormula::Atom {
                pred,
                args,
                positive,
            } => {
                let id = with_key(*pred, args, env, |k| self.atoms.get(k));
                let fluent = self
                    .world
                    .preds
                    .get(*pred as usize)
                    .is_some_and(|p| p.fluent);
                if fluent {
                    match id {
                        Some(i) if self.reached[i as usize] => Formula::Lit(FactId(i), *positive),
                        _ => bool_formula(!*positive),
                    }
                } else {
                    let holds = id.is_some_and(|i| self.is_static[i as usize]);
                    bool_formula(holds == *positive)
                }
            }
            LFormula::Eq { a, b, positive } => {
                bool_formula((term(*a, env) == term(*b, env)) == *positive)
            }
            LFormula::Cmp(op, a, b) => match (self.expr(a, env), self.expr(b, env)) {
                (Some(a), Some(b)) => compare(*op, a, b),
                _ => Formula::False,
            },
            LFormula::And(fs) | LFormula::Or(fs) => {
                let conj = matches!(f, LFormula::And(_));
                let mut parts = Vec::with_capacity(fs.len());
                for x in fs {
                    let y = self.formula(x, env);
                    if y == bool_formula(!conj) {
                        return y;
                    }
                    parts.push(y);
                }
                if conj { and_of(parts) } else { or_of(parts) }
            }
            LFormula::Forall(vars, body) | LFormula::Exists(vars, body) => {
                let conj = matches!(f, LFormula::Forall(..));
                let mut parts = Vec::new();
                if !self.quantified(vars, body, env, conj, &mut parts) {
                    return bool_formula(!conj);
                }
                if conj { and_of(parts) } else { or_of(parts) }
            }
        }
    }

    /// Expands a quantifier into `parts`; false when one instance decides it (a false
    /// instance of a `forall`, a true one of an `exists`).
    fn quantified(
        &mut self,
        vars: &[(usize, usize)],
        body: &LFormula,
        env: &mut Vec<u32>,
        conj: bool,
        parts: &mut Vec<Formula>,
    ) -> bool {
        let Some(((slot, dom), rest)) = vars.split_first() else {
            let y = self.formula(body, env);
            if y == bool_formula(!conj) {
                return false;
            }
            parts.push(y);
            return true;
        };
        let world = self.world;
        let Some(d) = world.domains.get(*dom) else {
            return true;
        };
        if *slot >= env.len() {
            env.resize(*slot + 1, UNBOUND);
        }
        for &o in &d.objects {
            env[*slot] = o;
            if !self.quantified(rest, body, env, conj, parts) {
                env[*slot] = UNBOUND;
                return false;
            }
        }
        env[*slot] = UNBOUND;
        true
    }

    fn conjoin(ctx: Option<&[Formula; 3]>, new: [Formula; 3]) -> [Formula; 3] {
        match ctx {
            None => new,
            Some(c) => {
                let [a, b, d] = new;
                [
                    and_of(vec![c[0].clone(), a]),
                    and_of(vec![c[1].clone(), b]),
                    and_of(vec![c[2].clone(), d]),
                ]
            }
        }
    }

    /// Instantiates an effect into `target` (whose condition is `ctx`); nested conditional
    /// effects go to `conds`. `None` when a numeric amount is undefined (the action is
    /// dropped).
    fn effect(
        &mut self,
        e: &LEffect,
        env: &mut Vec<u32>,
        ctx: Option<&[Formula; 3]>,
        target: &mut GSimple,
        conds: &mut Vec<GCond>,
    ) -> Option<()> {
        match e {
            LEffect::Add { pred, args } => {
                let (id, new) = with_key(*pred, args, env, |k| self.atoms.intern(k));
                if new {
                    self.is_static.push(false);
                    self.reached.push(true);
                } else if let Some(r) = self.reached.get_mut(id as usize) {
                    *r = true;
                }
                target.add.push(FactId(id));
            }
            LEffect::Del { pred, args } => {
                if let Some(id) = with_key(*pred, args, env, |k| self.atoms.get(k))
                    && self.reached.get(id as usize).copied().unwrap_or(false)
                {
                    target.del.push(FactId(id));
                }
            }
            LEffect::Num {
                op,
                func,
                args,
                value,
            } => {
                let var = with_key(*func, args, env, |k| self.num_var(k));
                let value = self.expr(value, env)?;
                target.num.push(NumEffect {
                    op: *op,
                    var,
                    value,
                });
            }
            LEffect::And(es) => {
                for e in es {
                    self.effect(e, env, ctx, target, conds)?;
                }
            }
            LEffect::Forall(vars, body) => {
                return self.forall_effect(vars, body, env, ctx, target, conds);
            }
            LEffect::When(c, body) => {
                let new = [
                    self.formula(&c[0], env),
                    self.formula(&c[1], env),
                    self.formula(&c[2], env),
                ];
                let cond = Self::conjoin(ctx, new);
                if cond.contains(&Formula::False) {
                    return Some(());
                }
                if cond.iter().all(|f| *f == Formula::True) {
                    return self.effect(body, env, ctx, target, conds);
                }
                let mut inner = GSimple::default();
                self.effect(body, env, Some(&cond), &mut inner, conds)?;
                if !inner.is_empty() {
                    conds.push(GCond { cond, eff: inner });
                }
            }
        }
        Some(())
    }

    fn forall_effect(
        &mut self,
        vars: &[(usize, usize)],
        body: &LEffect,
        env: &mut Vec<u32>,
        ctx: Option<&[Formula; 3]>,
        target: &mut GSimple,
        conds: &mut Vec<GCond>,
    ) -> Option<()> {
        let Some(((slot, dom), rest)) = vars.split_first() else {
            return self.effect(body, env, ctx, target, conds);
        };
        let world = self.world;
        let d = world.domains.get(*dom)?;
        if *slot >= env.len() {
            env.resize(*slot + 1, UNBOUND);
        }
        for &o in &d.objects {
            env[*slot] = o;
            self.forall_effect(rest, body, env, ctx, target, conds)?;
        }
        env[*slot] = UNBOUND;
        Some(())
    }

    /// The ground action of schema `s` with parameters `args`; `None` when it can never
    /// apply.
    pub fn action(&mut self, si: u32, s: &Schema, args: &[u32]) -> Option<GAction> {
        let mut env = vec![UNBOUND; s.slot_domains.len().max(args.len())];
        env[..args.len()].copy_from_slice(args);
        let mut cond = [Formula::True, Formula::True, Formula::True];
        for (i, f) in s.cond.iter().enumerate() {
            cond[i] = self.formula(f, &mut env);
            if cond[i] == Formula::False {
                return None;
            }
        }
        let mut duration = Vec::with_capacity(s.duration.len());
        for (op, e, timing) in &s.duration {
            duration.push(DurationConstraint {
                op: *op,
                value: self.expr(e, &env)?,
                timing: *timing,
            });
        }
        if !duration_possible(&duration) {
            return None;
        }
        let mut eff = [GEff::default(), GEff::default()];
        for (i, e) in s.effects.iter().enumerate() {
            let GEff { simple, conds } = &mut eff[i];
            self.effect(e, &mut env, None, simple, conds)?;
        }
        Some(GAction {
            schema: si,
            args: args.into(),
            durative: s.durative,
            cond,
            duration,
            eff,
        })
    }
}

fn term(t: LTerm, env: &[u32]) -> u32 {
    match t {
        LTerm::Obj(o) => o,
        LTerm::Var(s) => env.get(s).copied().unwrap_or(UNBOUND),
    }
}

/// Whether constant duration constraints leave some non-negative duration.
fn duration_possible(ds: &[DurationConstraint]) -> bool {
    let mut b = DurationBounds::unbounded();
    for d in ds {
        match d.value.constant() {
            Some(v) => b.restrict(d.op, v),
            None => return true,
        }
    }
    b.is_feasible() && b.max >= 0.0
}

/// The knowledge the rounds refine.
pub(super) struct Knowledge {
    pub atom: Vec<AtomSt>,
    pub num: Vec<NumSt>,
    /// Per atom: holds initially.
    pub init: Vec<bool>,
    /// `(time, atom, add)`.
    pub tils: Vec<(f64, u32, bool)>,
    /// Per numeric variable: its initial value.
    pub num_init: Vec<Option<f64>>,
}

impl Knowledge {
    fn fact_sub(&self, f: FactId) -> FactSub {
        match self.atom.get(f.index()) {
            Some(AtomSt::True) => FactSub::True,
            Some(AtomSt::Fluent) => FactSub::Keep(f),
            _ => FactSub::False,
        }
    }

    fn num_sub(&self, n: NumId) -> NumSub {
        match self.num.get(n.index()) {
            Some(NumSt::Fluent) => NumSub::Keep(n),
            Some(NumSt::Const(Some(v))) => NumSub::Const(*v),
            _ => NumSub::Undefined,
        }
    }
}

/// Simplifies `s` with the knowledge: changes of facts or variables that are no longer fluent
/// are no-ops and dropped. `None` when an amount became undefined.
fn subst_simple(s: &GSimple, k: &Knowledge) -> Option<GSimple> {
    let fluent = |f: &&FactId| k.atom.get(f.index()) == Some(&AtomSt::Fluent);
    let mut out = GSimple {
        add: s.add.iter().filter(fluent).copied().collect(),
        del: s.del.iter().filter(fluent).copied().collect(),
        num: Vec::with_capacity(s.num.len()),
    };
    for n in &s.num {
        if k.num.get(n.var.index()) != Some(&NumSt::Fluent) {
            continue;
        }
        out.num.push(NumEffect {
            op: n.op,
            var: n.var,
            value: subst_expr(&n.value, &|v| k.num_sub(v))?,
        });
    }
    Some(out)
}

/// Simplifies an action in place; `false` when it can never apply or does nothing.
fn resimplify(a: &mut GAction, k: &Knowledge) -> bool {
    let fs = |f| k.fact_sub(f);
    let ns = |n| k.num_sub(n);
    for c in &mut a.cond {
        *c = subst_formula(c, &fs, &ns);
        if *c == Formula::False {
            return false;
        }
    }
    for d in &mut a.duration {
        match subst_expr(&d.value, &ns) {
            Some(v) => d.value = v,
            None => return false,
        }
    }
    if !duration_possible(&a.duration) {
        return false;
    }
    for e in &mut a.eff {
        let Some(mut simple) = subst_simple(&e.simple, k) else {
            return false;
        };
        let mut conds = Vec::with_capacity(e.conds.len());
        for c in &e.conds {
            let cond = [
                subst_formula(&c.cond[0], &fs, &ns),
                subst_formula(&c.cond[1], &fs, &ns),
                subst_formula(&c.cond[2], &fs, &ns),
            ];
            if cond.contains(&Formula::False) {
                continue;
            }
            let Some(eff) = subst_simple(&c.eff, k) else {
                return false;
            };
            if eff.is_empty() {
                continue;
            }
            if cond.iter().all(|f| *f == Formula::True) {
                simple.add.extend(eff.add);
                simple.del.extend(eff.del);
                simple.num.extend(eff.num);
            } else {
                conds.push(GCond { cond, eff });
            }
        }
        *e = GEff { simple, conds };
    }
    !(a.eff[0].is_empty() && a.eff[1].is_empty())
}

/// Ground relaxed reachability over snap actions: which actions can end, and which atoms
/// can be reached.
fn ground_reach(actions: &[GAction], k: &Knowledge) -> (Vec<bool>, Vec<bool>) {
    let n_atoms = k.atom.len();
    let mut start_need = vec![0u32; actions.len()];
    let mut end_need = vec![0u32; actions.len()];
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for (i, a) in actions.iter().enumerate() {
        for (part, conds) in [(0u32, &a.cond[..1]), (1u32, &a.cond[1..])] {
            let mut req = Vec::new();
            for c in conds {
                required_facts(c, &mut req);
            }
            req.sort_unstable();
            req.dedup();
            let node = i as u32 * 2 + part;
            for f in &req {
                pairs.push((f.0, node));
            }
            if part == 0 {
                start_need[i] = req.len() as u32;
            } else {
                end_need[i] = req.len() as u32 + 1;
            }
        }
    }
    // Watchers in compressed rows.
    let mut offsets = vec![0u32; n_atoms + 1];
    for (f, _) in &pairs {
        if let Some(o) = offsets.get_mut(*f as usize + 1) {
            *o += 1;
        }
    }
    for i in 1..offsets.len() {
        offsets[i] += offsets[i - 1];
    }
    let mut next = offsets.clone();
    let mut watch = vec![0u32; pairs.len()];
    for (f, node) in &pairs {
        if let Some(slot) = next.get_mut(*f as usize) {
            watch[*slot as usize] = *node;
            *slot += 1;
        }
    }
    let mut reached = vec![false; n_atoms];
    let mut queue: Vec<u32> = Vec::new();
    let push = |f: u32, reached: &mut Vec<bool>, queue: &mut Vec<u32>| {
        if let Some(r) = reached.get_mut(f as usize)
            && !*r
        {
            *r = true;
            queue.push(f);
        }
    };
    for (i, init) in k.init.iter().enumerate() {
        if *init && k.atom.get(i) == Some(&AtomSt::Fluent) {
            push(i as u32, &mut reached, &mut queue);
        }
    }
    for (_, f, add) in &k.tils {
        if *add {
            push(*f, &mut reached, &mut queue);
        }
    }
    let mut done = vec![false; actions.len()];
    let mut fire: Vec<u32> = Vec::new();
    for (i, need) in start_need.iter().enumerate() {
        if *need == 0 {
            fire.push(i as u32 * 2);
        }
    }
    let mut head = 0;
    loop {
        while let Some(node) = fire.pop() {
            let i = (node / 2) as usize;
            let part = (node % 2) as usize;
            let Some(a) = actions.get(i) else { continue };
            let e = &a.eff[part];
            for f in e
                .simple
                .add
                .iter()
                .chain(e.conds.iter().flat_map(|c| c.eff.add.iter()))
            {
                push(f.0, &mut reached, &mut queue);
            }
            if part == 0 {
                end_need[i] -= 1;
                if end_need[i] == 0 {
                    fire.push(node + 1);
                }
            } else {
                done[i] = true;
            }
        }
        let Some(&f) = queue.get(head) else { break };
        head += 1;
        let (s, e) = (
            offsets[f as usize] as usize,
            offsets[f as usize + 1] as usize,
        );
        for &node in &watch[s..e] {
            let i = (node / 2) as usize;
            let need = if node % 2 == 0 {
                &mut start_need[i]
            } else {
                &mut end_need[i]
            };
            *need -= 1;
            if *need == 0 {
                fire.push(node);
            }
        }
    }
    (done, reached)
}

/// Runs the rounds; returns how many ran and how many actions were dropped.
pub(super) fn simplify_rounds(actions: &mut Vec<GAction>, k: &mut Knowledge) -> (usize, usize) {
    const MAX_ROUNDS: usize = 64;
    let start = actions.len();
    let mut rounds = 0;
    loop {
        rounds += 1;
        let before = actions.len();
        if rounds == 1 {
            // Instantiation already folded what is known before the first round.
            actions.retain(|a| !(a.eff[0].is_empty() && a.eff[1].is_empty()));
        } else {
            actions.retain_mut(|a| resimplify(a, k));
        }
        let (done, reached) = ground_reach(actions, k);
        let mut keep = done.into_iter();
        actions.retain(|_| keep.next().unwrap_or(false));
        let mut changed = actions.len() != before;
        let mut deleted = vec![false; k.atom.len()];
        let mut written = vec![false; k.num.len()];
        for a in actions.iter() {
            for e in &a.eff {
                for s in std::iter::once(&e.simple).chain(e.conds.iter().map(|c| &c.eff)) {
                    for f in &s.del {
                        if let Some(d) = deleted.get_mut(f.index()) {
                            *d = true;
                        }
                    }
                    for n in &s.num {
                        if let Some(w) = written.get_mut(n.var.index()) {
                            *w = true;
                        }
                    }
                }
            }
        }
        for (_, f, add) in &k.tils {
            if !*add && let Some(d) = deleted.get_mut(*f as usize) {
                *d = true;
            }
        }
        for i in 0..k.atom.len() {
            if k.atom[i] != AtomSt::Fluent {
                continue;
            }
            if !reached[i] {
                k.atom[i] = AtomSt::False;
                changed = true;
            } else if k.init[i] && !deleted[i] {
                k.atom[i] = AtomSt::True;
                changed = true;
            }
        }
        for (n, st) in k.num.iter_mut().enumerate() {
            if *st == NumSt::Fluent && !written[n] {
                changed = true;
                *st = NumSt::Const(k.num_init.get(n).copied().flatten());
            }
        }
        if !changed || rounds >= MAX_ROUNDS {
            break;
        }
    }
    (rounds, start - actions.len())
}

/// The final numbering of facts and numeric variables.
pub(super) struct Renumber {
    pub fact: Vec<Option<FactId>>,
    pub num: Vec<Option<NumId>>,
    pub facts: Vec<GroundAtom>,
    pub nums: Vec<GroundAtom>,
    pub num_old: Vec<u32>,
}

impl Renumber {
    pub fn new(world: &World, atoms: &Atoms, nums: &Atoms, k: &Knowledge) -> Self {
        let mut fact_ids: Vec<u32> = (0..atoms.len() as u32)
            .filter(|i| k.atom.get(*i as usize) == Some(&AtomSt::Fluent))
            .collect();
        fact_ids.sort_by(|a, b| atoms.key(*a).cmp(atoms.key(*b)));
        let mut fact = vec![None; atoms.len()];
        let mut facts = Vec::with_capacity(fact_ids.len());
        for (new, old) in fact_ids.iter().enumerate() {
            fact[*old as usize] = Some(FactId(new as u32));
            facts.push(world.ground_atom(atoms.key(*old), true));
        }
        let mut num_ids: Vec<u32> = (0..nums.len() as u32)
            .filter(|i| k.num.get(*i as usize) == Some(&NumSt::Fluent))
            .collect();
        num_ids.sort_by(|a, b| nums.key(*a).cmp(nums.key(*b)));
        let mut num = vec![None; nums.len()];
        let mut num_names = Vec::with_capacity(num_ids.len());
        for (new, old) in num_ids.iter().enumerate() {
            num[*old as usize] = Some(NumId(new as u32));
            num_names.push(world.ground_atom(nums.key(*old), false));
        }
        Renumber {
            fact,
            num,
            facts,
            nums: num_names,
            num_old: num_ids,
        }
    }

    fn fact_sub<'a>(&'a self, k: &'a Knowledge) -> impl Fn(FactId) -> FactSub + 'a {
        move |f| match k.fact_sub(f) {
            FactSub::Keep(f) => match self.fact.get(f.index()).copied().flatten() {
                Some(n) => FactSub::Keep(n),
                None => FactSub::False,
            },
            other => other,
        }
    }

    fn num_sub<'a>(&'a self, k: &'a Knowledge) -> impl Fn(NumId) -> NumSub + 'a {
        move |n| match k.num_sub(n) {
            NumSub::Keep(n) => match self.num.get(n.index()).copied().flatten() {
                Some(m) => NumSub::Keep(m),
                None => NumSub::Undefined,
            },
            other => other,
        }
    }

    /// A formula in final ids.
    pub fn formula(&self, f: &Formula, k: &Knowledge) -> Formula {
        subst_formula(f, &self.fact_sub(k), &self.num_sub(k))
    }

    /// An expression in final ids; `None` when undefined.
    pub fn expr(&self, e: &Expr, k: &Knowledge) -> Option<Expr> {
        subst_expr(e, &self.num_sub(k))
    }

    fn simple(
        &self,
        s: &GSimple,
        k: &Knowledge,
    ) -> Option<(Vec<FactId>, Vec<FactId>, Vec<NumEffect>)> {
        let facts = |v: &[FactId]| {
            let mut out: Vec<FactId> = v
                .iter()
                .filter_map(|f| self.fact.get(f.index()).copied().flatten())
                .collect();
            out.sort_unstable();
            out.dedup();
            out
        };
        let add = facts(&s.add);
        let mut del = facts(&s.del);
        del.retain(|f| add.binary_search(f).is_err());
        let mut num = Vec::with_capacity(s.num.len());
        for n in &s.num {
            let Some(var) = self.num.get(n.var.index()).copied().flatten() else {
                continue;
            };
            num.push(NumEffect {
                op: n.op,
                var,
                value: self.expr(&n.value, k)?,
            });
        }
        Some((add, del, num))
    }

    fn effects(&self, e: &GEff, k: &Knowledge) -> Option<Effects> {
        let (add, del, num) = self.simple(&e.simple, k)?;
        let mut conditional = Vec::with_capacity(e.conds.len());
        for c in &e.conds {
            let parts = [
                split(self.formula(&c.cond[0], k)),
                split(self.formula(&c.cond[1], k)),
                split(self.formula(&c.cond[2], k)),
            ];
            if parts.iter().any(|p| p.is_false()) {
                continue;
            }
            let (add, del, num) = self.simple(&c.eff, k)?;
            let [at_start, over_all, at_end] = parts;
            conditional.push(ConditionalEffect {
                condition: TimedCondition {
                    at_start,
                    over_all,
                    at_end,
                },
                add,
                del,
                num,
            });
        }
        Some(Effects {
            add,
            del,
            num,
            conditional,
        })
    }

    /// The public action; `None` when it turned out inapplicable.
    pub fn action(
        &self,
        a: &GAction,
        world: &World,
        schema: &Schema,
        k: &Knowledge,
    ) -> Option<Action> {
        let [c0, c1, c2] = [
            split(self.formula(&a.cond[0], k)),
            split(self.formula(&a.cond[1], k)),
            split(self.formula(&a.cond[2], k)),
        ];
        if c0.is_false() || c1.is_false() || c2.is_false() {
            return None;
        }
        let kind = if a.durative {
            let mut duration = Vec::with_capacity(a.duration.len());
            for d in &a.duration {
                duration.push(DurationConstraint {
                    op: d.op,
                    value: self.expr(&d.value, k)?,
                    timing: d.timing,
                });
            }
            ActionKind::Durative(Durative {
                duration,
                at_start: c0,
                over_all: c1,
                at_end: c2,
                start: self.effects(&a.eff[0], k)?,
                end: self.effects(&a.eff[1], k)?,
            })
        } else {
            ActionKind::Instant(Instantaneous {
                precondition: c0,
                effects: self.effects(&a.eff[0], k)?,
            })
        };
        Some(Action {
            name: schema.name.to_string(),
            args: a
                .args
                .iter()
                .map(|o| world.object_name(*o).to_string())
                .collect(),
            schema: schema.index,
            kind,
        })
    }
}
