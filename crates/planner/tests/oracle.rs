//! The grounder against a naive oracle that works on the syntax tree directly:
//!
//! 1. *Soundness of the action set*: a brute-force delete-relaxed exploration over every
//!    parameter tuple (snap semantics: a start needs its at-start condition, an end also the
//!    over-all and at-end ones) must accept every ground action the grounder keeps, and reach
//!    every fact it keeps.
//! 2. *Faithfulness of each ground action*: in random states (fluent facts and numeric
//!    variables random, folded ones at their constant values), every condition of every kept
//!    action evaluates as the syntax tree does, and applying its effects gives the same
//!    successor.
//!
//! It runs on the smallest problems of each shared benchmark set (skipped when absent) and on
//! the hand-written domains of `tests/ground.rs` style below.

use pddl::{
    ActionDef, ArithOp, AssignOp, CompOp, Condition, DurCondition, DurEffect, DurationConstraint,
    Effect, InitElement, Instant, NumExpr, Objects, Problem, Term, Timing, Type, TypeTree,
};
use planner::{ActionKind, ConditionalEffect, Effects, FactId, GroundLimits, Task, ground};
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;

type Key = (String, Vec<String>);

struct World<'a> {
    domain: &'a pddl::Domain,
    types: TypeTree,
    objects: Objects,
    init: HashSet<Key>,
    values: HashMap<Key, f64>,
    fluent_preds: HashSet<String>,
    fluent_funcs: HashSet<String>,
    tils: Vec<(Key, bool)>,
}

/// A state as the oracle sees it: truth of atoms, values of functions.
struct State<'s> {
    atom: &'s dyn Fn(&Key) -> bool,
    num: &'s dyn Fn(&Key) -> Option<f64>,
    duration: Option<f64>,
}

type Env = HashMap<String, String>;

fn effect_targets(e: &Effect, p: &mut HashSet<String>, f: &mut HashSet<String>) {
    match e {
        Effect::And(es, _) => es.iter().for_each(|e| effect_targets(e, p, f)),
        Effect::Forall(_, e, _) | Effect::When(_, e, _) => effect_targets(e, p, f),
        Effect::Add(a) | Effect::Delete(a, _) => {
            p.insert(a.predicate.text.clone());
        }
        Effect::Numeric(_, r, _, _) => {
            f.insert(r.function.text.clone());
        }
    }
}

fn dur_targets(e: &DurEffect, p: &mut HashSet<String>, f: &mut HashSet<String>) {
    match e {
        DurEffect::And(es, _) => es.iter().for_each(|e| dur_targets(e, p, f)),
        DurEffect::Forall(_, e, _) | DurEffect::When(_, e, _) => dur_targets(e, p, f),
        DurEffect::Timed(_, e, _) => effect_targets(e, p, f),
    }
}

impl<'a> World<'a> {
    fn new(domain: &'a pddl::Domain, problem: &Problem) -> Self {
        let mut fluent_preds = HashSet::new();
        let mut fluent_funcs = HashSet::new();
        for a in &domain.actions {
            match a {
                ActionDef::Instant(a) => {
                    effect_targets(&a.effect, &mut fluent_preds, &mut fluent_funcs)
                }
                ActionDef::Durative(a) => {
                    dur_targets(&a.effect, &mut fluent_preds, &mut fluent_funcs)
                }
            }
        }
        let mut init = HashSet::new();
        let mut values = HashMap::new();
        let mut tils = Vec::new();
        let names = |ts: &[Term]| ts.iter().map(|t| t.name().text.clone()).collect::<Vec<_>>();
        for e in &problem.init {
            match e {
                InitElement::Atom(a) => {
                    init.insert((a.predicate.text.clone(), names(&a.args)));
                }
                InitElement::Value(f, v, _) => {
                    values.insert((f.function.text.clone(), names(&f.args)), *v);
                }
                InitElement::Timed(_, l, _) => {
                    fluent_preds.insert(l.atom.predicate.text.clone());
                    tils.push((
                        (l.atom.predicate.text.clone(), names(&l.atom.args)),
                        l.positive,
                    ));
                }
                InitElement::NotAtom(..) => {}
            }
        }
        World {
            domain,
            types: TypeTree::new(domain),
            objects: Objects::new(domain, Some(problem)),
            init,
            values,
            fluent_preds,
            fluent_funcs,
            tils,
        }
    }

    fn of_type(&self, ty: &Type) -> Vec<String> {
        self.objects
            .of_type(&self.types, ty)
            .map(str::to_owned)
            .collect()
    }

    fn key(&self, pred: &str, args: &[Term], env: &Env) -> Key {
        let args = args
            .iter()
            .map(|t| match t {
                Term::Var(v) => env.get(&v.text).cloned().unwrap_or_default(),
                Term::Const(c) => c.text.clone(),
            })
            .collect();
        (pred.to_owned(), args)
    }

    fn num(&self, e: &NumExpr, env: &Env, s: &State) -> Option<f64> {
        let v = match e {
            NumExpr::Number(v, _) => *v,
            NumExpr::Fluent(f) => (s.num)(&self.key(&f.function.text, &f.args, env))?,
            NumExpr::Duration(_) => s.duration?,
            NumExpr::TotalTime(_) | NumExpr::Procedure(_) => return None,
            NumExpr::Op(op, args, _) => {
                let vals: Option<Vec<f64>> = args.iter().map(|a| self.num(a, env, s)).collect();
                let vals = vals?;
                match (op, vals.as_slice()) {
                    (ArithOp::Sub, [x]) => -x,
                    (_, [first, rest @ ..]) => {
                        let mut acc = *first;
                        for r in rest {
                            acc = match op {
                                ArithOp::Add => acc + r,
                                ArithOp::Sub => acc - r,
                                ArithOp::Mul => acc * r,
                                ArithOp::Div => {
                                    if *r == 0.0 {
                                        return None;
                                    }
                                    acc / r
                                }
                            };
                        }
                        acc
                    }
                    _ => return None,
                }
            }
        };
        v.is_finite().then_some(v)
    }

    /// Exact evaluation (a comparison reading an undefined value is false, whatever the
    /// negations around it, as the grounder's negation normal form has it).
    fn holds(&self, c: &Condition, positive: bool, env: &mut Env, s: &State) -> bool {
        match c {
            Condition::And(cs, _) => {
                if positive {
                    cs.iter().all(|c| self.holds(c, true, env, s))
                } else {
                    cs.iter().any(|c| self.holds(c, false, env, s))
                }
            }
            Condition::Or(cs, _) => {
                if positive {
                    cs.iter().any(|c| self.holds(c, true, env, s))
                } else {
                    cs.iter().all(|c| self.holds(c, false, env, s))
                }
            }
            Condition::Not(c, _) => self.holds(c, !positive, env, s),
            Condition::Imply(a, b, _) => {
                if positive {
                    self.holds(a, false, env, s) || self.holds(b, true, env, s)
                } else {
                    self.holds(a, true, env, s) && self.holds(b, false, env, s)
                }
            }
            Condition::Exists(vars, body, _) | Condition::Forall(vars, body, _) => {
                let exists = matches!(c, Condition::Exists(..)) == positive;
                self.quantify(
                    vars,
                    0,
                    env,
                    &mut |w, env| w.holds(body, positive, env, s),
                    exists,
                )
            }
            Condition::Atom(a) => (s.atom)(&self.key(&a.predicate.text, &a.args, env)) == positive,
            Condition::Equal(a, b, _) => {
                let x = self.key("", std::slice::from_ref(a), env).1;
                let y = self.key("", std::slice::from_ref(b), env).1;
                (x == y) == positive
            }
            Condition::Compare(op, a, b, _) => match (self.num(a, env, s), self.num(b, env, s)) {
                (Some(x), Some(y)) => op.holds(x, y) == positive,
                _ => false,
            },
        }
    }

    fn quantify(
        &self,
        vars: &[pddl::Typed],
        i: usize,
        env: &mut Env,
        f: &mut dyn FnMut(&Self, &mut Env) -> bool,
        exists: bool,
    ) -> bool {
        let Some(v) = vars.get(i) else {
            return f(self, env);
        };
        let old = env.get(&v.name.text).cloned();
        let mut result = !exists;
        for o in self.of_type(&v.ty) {
            env.insert(v.name.text.clone(), o);
            let r = self.quantify(vars, i + 1, env, f, exists);
            if r == exists {
                result = exists;
                break;
            }
        }
        match old {
            Some(o) => env.insert(v.name.text.clone(), o),
            None => env.remove(&v.name.text),
        };
        result
    }

    /// The delete-relaxed truth: positive fluent atoms by `reached`, negative ones true,
    /// static ones exact, comparisons exact on static values and true otherwise.
    fn relaxed(
        &self,
        c: &Condition,
        positive: bool,
        env: &mut Env,
        reached: &HashSet<Key>,
    ) -> bool {
        match c {
            Condition::And(cs, _) | Condition::Or(cs, _) => {
                let all = matches!(c, Condition::And(..)) == positive;
                if all {
                    cs.iter().all(|c| self.relaxed(c, positive, env, reached))
                } else {
                    cs.iter().any(|c| self.relaxed(c, positive, env, reached))
                }
            }
            Condition::Not(c, _) => self.relaxed(c, !positive, env, reached),
            Condition::Imply(a, b, _) => {
                if positive {
                    self.relaxed(a, false, env, reached) || self.relaxed(b, true, env, reached)
                } else {
                    self.relaxed(a, true, env, reached) && self.relaxed(b, false, env, reached)
                }
            }
            Condition::Exists(vars, body, _) | Condition::Forall(vars, body, _) => {
                let exists = matches!(c, Condition::Exists(..)) == positive;
                self.quantify(
                    vars,
                    0,
                    env,
                    &mut |w, env| w.relaxed(body, positive, env, reached),
                    exists,
                )
            }
            Condition::Atom(a) => {
                let k = self.key(&a.predicate.text, &a.args, env);
                if self.fluent_preds.contains(&k.0) {
                    !positive || reached.contains(&k)
                } else {
                    self.init.contains(&k) == positive
                }
            }
            Condition::Equal(..) => {
                let s = State {
                    atom: &|_| false,
                    num: &|_| None,
                    duration: None,
                };
                self.holds(c, positive, env, &s)
            }
            Condition::Compare(_, a, b, _) => {
                if self.reads_fluent(a) || self.reads_fluent(b) {
                    // Still false when a static value it reads is undefined.
                    return self.static_defined(a, env) && self.static_defined(b, env);
                }
                let s = State {
                    atom: &|_| false,
                    num: &|k| self.values.get(k).copied(),
                    duration: None,
                };
                self.holds(c, positive, env, &s)
            }
        }
    }

    fn reads_fluent(&self, e: &NumExpr) -> bool {
        match e {
            NumExpr::Fluent(f) => self.fluent_funcs.contains(&f.function.text),
            NumExpr::Duration(_) | NumExpr::TotalTime(_) | NumExpr::Procedure(_) => true,
            NumExpr::Op(_, args, _) => args.iter().any(|a| self.reads_fluent(a)),
            NumExpr::Number(..) => false,
        }
    }

    fn static_defined(&self, e: &NumExpr, env: &Env) -> bool {
        match e {
            NumExpr::Fluent(f) => {
                self.fluent_funcs.contains(&f.function.text)
                    || self
                        .values
                        .contains_key(&self.key(&f.function.text, &f.args, env))
            }
            NumExpr::Op(_, args, _) => args.iter().all(|a| self.static_defined(a, env)),
            _ => true,
        }
    }

    fn dur_condition<'c>(
        &self,
        c: &'c DurCondition,
        timing: Timing,
        out: &mut Vec<(Vec<pddl::Typed>, &'c Condition)>,
        outer: &[pddl::Typed],
    ) {
        match c {
            DurCondition::And(cs, _) => cs
                .iter()
                .for_each(|c| self.dur_condition(c, timing, out, outer)),
            DurCondition::Forall(vars, body, _) => {
                let mut o = outer.to_vec();
                o.extend(vars.iter().cloned());
                self.dur_condition(body, timing, out, &o);
            }
            DurCondition::Timed(t, c, _) => {
                if *t == timing {
                    out.push((outer.to_vec(), c));
                }
            }
        }
    }

    /// A timed part of a durative condition, exact or relaxed.
    fn dur_holds(
        &self,
        c: &DurCondition,
        timing: Timing,
        env: &mut Env,
        eval: &mut dyn FnMut(&Self, &Condition, &mut Env) -> bool,
    ) -> bool {
        let mut parts = Vec::new();
        self.dur_condition(c, timing, &mut parts, &[]);
        parts
            .iter()
            .all(|(vars, c)| self.quantify(vars, 0, env, &mut |w, env| eval(w, c, env), false))
    }
}

/// The changes of an effect in a state: adds, deletes, numeric updates (with the amount).
#[derive(Default, Debug)]
struct Changes {
    add: HashSet<Key>,
    del: HashSet<Key>,
    num: Vec<(AssignOp, Key, Option<f64>)>,
}

impl World<'_> {
    fn effect(
        &self,
        e: &Effect,
        env: &mut Env,
        s: &State,
        cond_ok: &mut dyn FnMut(&Self, &Condition, &mut Env) -> bool,
        out: &mut Changes,
    ) {
        match e {
            Effect::And(es, _) => es.iter().for_each(|e| self.effect(e, env, s, cond_ok, out)),
            Effect::Forall(vars, body, _) => {
                self.quantify(
                    vars,
                    0,
                    env,
                    &mut |w, env| {
                        w.effect(body, env, s, cond_ok, out);
                        true
                    },
                    false,
                );
            }
            Effect::When(c, body, _) => {
                if cond_ok(self, c, env) {
                    self.effect(body, env, s, cond_ok, out);
                }
            }
            Effect::Add(a) => {
                out.add.insert(self.key(&a.predicate.text, &a.args, env));
            }
            Effect::Delete(a, _) => {
                out.del.insert(self.key(&a.predicate.text, &a.args, env));
            }
            Effect::Numeric(op, f, v, _) => {
                out.num.push((
                    *op,
                    self.key(&f.function.text, &f.args, env),
                    self.num(v, env, s),
                ));
            }
        }
    }

    fn dur_effect(
        &self,
        e: &DurEffect,
        instant: Instant,
        env: &mut Env,
        s: &State,
        cond_ok: &mut dyn FnMut(&Self, &DurCondition, &mut Env) -> bool,
        out: &mut Changes,
    ) {
        match e {
            DurEffect::And(es, _) => es
                .iter()
                .for_each(|e| self.dur_effect(e, instant, env, s, cond_ok, out)),
            DurEffect::Forall(vars, body, _) => {
                self.quantify(
                    vars,
                    0,
                    env,
                    &mut |w, env| {
                        w.dur_effect(body, instant, env, s, cond_ok, out);
                        true
                    },
                    false,
                );
            }
            DurEffect::When(c, body, _) => {
                if cond_ok(self, c, env) {
                    self.dur_effect(body, instant, env, s, cond_ok, out);
                }
            }
            DurEffect::Timed(i, e, _) => {
                if *i == instant {
                    let mut ok = |w: &Self, c: &Condition, env: &mut Env| w.holds(c, true, env, s);
                    self.effect(e, env, s, &mut ok, out);
                }
            }
        }
    }
}

/// Every parameter tuple of a schema, if there are at most `cap`.
fn tuples(w: &World, def: &ActionDef, cap: usize) -> Option<Vec<Vec<String>>> {
    let doms: Vec<Vec<String>> = def.parameters().iter().map(|p| w.of_type(&p.ty)).collect();
    let total = doms
        .iter()
        .try_fold(1usize, |acc, d| acc.checked_mul(d.len()))?;
    if total > cap {
        return None;
    }
    let mut out = vec![Vec::new()];
    for d in &doms {
        out = out
            .into_iter()
            .flat_map(|t| {
                d.iter().map(move |o| {
                    let mut t = t.clone();
                    t.push(o.clone());
                    t
                })
            })
            .collect();
    }
    Some(out)
}

fn env_of(def: &ActionDef, args: &[String]) -> Env {
    def.parameters()
        .iter()
        .zip(args)
        .map(|(p, a)| (p.name.text.clone(), a.clone()))
        .collect()
}

/// The naive relaxed exploration: the accepted actions (as plan steps) and reached atoms.
fn oracle(w: &World, cap: usize) -> Option<(HashSet<String>, HashSet<Key>)> {
    let mut reached: HashSet<Key> = w
        .init
        .iter()
        .filter(|k| w.fluent_preds.contains(&k.0))
        .cloned()
        .collect();
    reached.extend(w.tils.iter().filter(|t| t.1).map(|t| t.0.clone()));
    let mut cands = Vec::new();
    for (i, def) in w.domain.actions.iter().enumerate() {
        for t in tuples(w, def, cap)? {
            cands.push((i, t));
        }
    }
    let mut started = vec![false; cands.len()];
    let mut accepted = vec![false; cands.len()];
    loop {
        let before = (reached.len(), accepted.iter().filter(|a| **a).count());
        // Effects are walked again each pass: their conditions may have become reachable.
        for (ci, (i, args)) in cands.iter().enumerate() {
            let def = &w.domain.actions[*i];
            let snapshot = reached.clone();
            let changes = relax(w, def, args, &snapshot, &mut started[ci], &mut accepted[ci]);
            reached.extend(changes.add);
        }
        if (reached.len(), accepted.iter().filter(|a| **a).count()) == before {
            break;
        }
    }
    let steps = cands
        .iter()
        .zip(&accepted)
        .filter(|(_, a)| **a)
        .map(|((i, args), _)| step_name(w, *i, args))
        .collect();
    Some((steps, reached))
}

/// `(action args)` of action `i` of the domain.
fn step_name(w: &World, i: usize, args: &[String]) -> String {
    let mut s = format!("({}", w.domain.actions[i].name());
    for a in args {
        s.push(' ');
        s.push_str(a);
    }
    s.push(')');
    s
}

/// One pass of the relaxed exploration over one candidate: whether it starts and is
/// accepted (once so, always so), and the effects it then has in `snapshot`.
fn relax(
    w: &World,
    def: &ActionDef,
    args: &[String],
    snapshot: &HashSet<Key>,
    started: &mut bool,
    accepted: &mut bool,
) -> Changes {
    let mut env = env_of(def, args);
    let no_state = State {
        atom: &|_| false,
        num: &|k| w.values.get(k).copied(),
        duration: None,
    };
    let mut changes = Changes::default();
    match def {
        ActionDef::Instant(a) => {
            if *accepted || w.relaxed(&a.precondition, true, &mut env, snapshot) {
                *accepted = true;
                let mut ok =
                    |w: &World, c: &Condition, env: &mut Env| w.relaxed(c, true, env, snapshot);
                w.effect(&a.effect, &mut env, &no_state, &mut ok, &mut changes);
            }
        }
        ActionDef::Durative(a) => {
            if !duration_possible(w, &a.duration, &env, &no_state) {
                return changes;
            }
            let mut relax =
                |w: &World, c: &Condition, env: &mut Env| w.relaxed(c, true, env, snapshot);
            let mut ok = |w: &World, c: &DurCondition, env: &mut Env| {
                [Timing::AtStart, Timing::OverAll, Timing::AtEnd]
                    .iter()
                    .all(|t| {
                        w.dur_holds(c, *t, env, &mut |w, c, env| {
                            w.relaxed(c, true, env, snapshot)
                        })
                    })
            };
            if *started || w.dur_holds(&a.condition, Timing::AtStart, &mut env, &mut relax) {
                *started = true;
                w.dur_effect(
                    &a.effect,
                    Instant::Start,
                    &mut env,
                    &no_state,
                    &mut ok,
                    &mut changes,
                );
            }
            if *accepted
                || (*started
                    && w.dur_holds(&a.condition, Timing::OverAll, &mut env, &mut relax)
                    && w.dur_holds(&a.condition, Timing::AtEnd, &mut env, &mut relax))
            {
                *accepted = true;
                w.dur_effect(
                    &a.effect,
                    Instant::End,
                    &mut env,
                    &no_state,
                    &mut ok,
                    &mut changes,
                );
            }
        }
    }
    changes
}

/// Whether some duration meets the constraints: none reads an undefined static value, and
/// the bounds of those that read no fluent leave room.
fn duration_possible(
    w: &World,
    duration: &[DurationConstraint],
    env: &Env,
    no_state: &State,
) -> bool {
    let mut lo = 0.0f64;
    let mut hi = f64::INFINITY;
    for d in duration {
        if w.reads_fluent(&d.value) {
            if !w.static_defined(&d.value, env) {
                return false;
            }
            continue;
        }
        match w.num(&d.value, env, no_state) {
            None => return false,
            Some(v) => match d.op {
                CompOp::Eq => {
                    lo = lo.max(v);
                    hi = hi.min(v);
                }
                CompOp::Ge | CompOp::Gt => lo = lo.max(v),
                CompOp::Le | CompOp::Lt => hi = hi.min(v),
            },
        }
    }
    lo <= hi
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn bool(&mut self) -> bool {
        self.next().is_multiple_of(2)
    }
}

/// Applies ground effects (conditions read in `facts`/`nums`) to a copy.
fn apply_ground(
    t: &Task,
    e: &Effects,
    facts: &[bool],
    nums: &[f64],
    dur: Option<f64>,
) -> (Vec<bool>, Vec<Option<f64>>) {
    let holds = |f: FactId| facts[f.index()];
    let mut dels = e.del.clone();
    let mut adds = e.add.clone();
    let mut upd = e.num.clone();
    for c in &e.conditional {
        let ConditionalEffect {
            condition,
            add,
            del,
            num,
        } = c;
        if condition.parts().iter().all(|p| p.holds(&holds, nums, dur)) {
            adds.extend(add);
            dels.extend(del);
            upd.extend(num.iter().cloned());
        }
    }
    let mut out = facts.to_vec();
    for d in dels {
        out[d.index()] = false;
    }
    for a in adds {
        out[a.index()] = true;
    }
    let mut vals: Vec<Option<f64>> = nums.iter().map(|v| v.is_finite().then_some(*v)).collect();
    for n in upd {
        let amount = n.value.eval(nums, dur);
        vals[n.var.index()] = match (vals[n.var.index()], amount) {
            (old, Some(a)) if n.op == AssignOp::Assign => {
                let _ = old;
                Some(a)
            }
            (Some(old), Some(a)) => Some(n.op.apply(old, a)),
            _ => None,
        };
    }
    let _ = t;
    (out, vals)
}

/// Compares every kept action with the syntax tree in random states.
fn check_actions(w: &World, t: &Task, rounds: usize, seed: u64) -> Result<(), String> {
    let mut rng = Rng(seed | 1);
    let ix = Indexes::of(t);
    let step = (t.actions.len() / 400).max(1);
    for _ in 0..rounds {
        let sample = Sample::random(&mut rng, t);
        let atom = |k: &Key| match ix.fact.get(k) {
            Some(i) => sample.facts[*i],
            // Folded: true when it holds initially (only atoms never deleted are folded
            // that way), false otherwise.
            None => w.init.contains(k),
        };
        let num = |k: &Key| match ix.num.get(k) {
            Some(i) => Some(sample.nums[*i]),
            None => w.values.get(k).copied(),
        };
        let s = State {
            atom: &atom,
            num: &num,
            duration: Some(sample.dur),
        };
        for a in t.actions.iter().step_by(step) {
            check_action(w, t, a, &s, &ix, &sample)?;
        }
    }
    Ok(())
}

/// Where each fact and numeric variable of the task is, by name and arguments.
struct Indexes {
    fact: HashMap<Key, usize>,
    num: HashMap<Key, usize>,
}

impl Indexes {
    fn of(t: &Task) -> Self {
        let by_key = |atoms: &[planner::GroundAtom]| {
            atoms
                .iter()
                .enumerate()
                .map(|(i, f)| ((f.name.clone(), f.args.clone()), i))
                .collect()
        };
        Indexes {
            fact: by_key(&t.facts),
            num: by_key(&t.nums),
        }
    }
}

/// A random state of the task's fluents, and the duration the actions are read with.
struct Sample {
    facts: Vec<bool>,
    nums: Vec<f64>,
    dur: f64,
}

impl Sample {
    fn random(rng: &mut Rng, t: &Task) -> Self {
        let facts: Vec<bool> = (0..t.facts.len()).map(|_| rng.bool()).collect();
        let nums: Vec<f64> = (0..t.nums.len())
            .map(|i| {
                let v = t.init_nums[i];
                match rng.next() % 4 {
                    0 if v.is_finite() => v,
                    1 => (rng.next() % 7) as f64,
                    _ => (rng.next() % 300) as f64 - 50.0,
                }
            })
            .collect();
        Sample {
            facts,
            nums,
            dur: 3.25,
        }
    }
}

/// The conditions of a ground action, what the syntax tree says of each, and each of its
/// effects with the changes the syntax tree makes.
type Readings<'t> = (
    Vec<&'t planner::Condition>,
    Vec<bool>,
    Vec<(&'t Effects, Changes)>,
);

/// Ground action `a` against its schema in state `s` (`sample`, as the task numbers it).
fn check_action(
    w: &World,
    t: &Task,
    a: &planner::Action,
    s: &State,
    ix: &Indexes,
    sample: &Sample,
) -> Result<(), String> {
    let (conds, ast_conds, effs) = readings(w, a, s)?;
    let holds = |f: FactId| sample.facts[f.index()];
    for (c, ast) in conds.iter().zip(&ast_conds) {
        let ours = c.holds(&holds, &sample.nums, Some(sample.dur));
        if ours != *ast {
            return Err(format!(
                "{a}: condition {} is {ours}, the syntax tree says {ast}",
                t.condition_string(c)
            ));
        }
    }
    for (g, ch) in effs {
        check_effect(w, t, a, g, &ch, ix, sample)?;
    }
    Ok(())
}

/// Reads action `a`'s conditions and effects both ways (see [`Readings`]).
fn readings<'t>(w: &World, a: &'t planner::Action, s: &State) -> Result<Readings<'t>, String> {
    let def = &w.domain.actions[a.schema];
    let mut env = env_of(def, &a.args);
    let mut exact = |w: &World, c: &Condition, env: &mut Env| w.holds(c, true, env, s);
    Ok(match (&a.kind, def) {
        (ActionKind::Instant(g), ActionDef::Instant(d)) => {
            let mut ch = Changes::default();
            w.effect(&d.effect, &mut env, s, &mut exact, &mut ch);
            (
                vec![&g.precondition],
                vec![w.holds(&d.precondition, true, &mut env, s)],
                vec![(&g.effects, ch)],
            )
        }
        (ActionKind::Durative(g), ActionDef::Durative(d)) => {
            let parts = [Timing::AtStart, Timing::OverAll, Timing::AtEnd]
                .map(|tm| w.dur_holds(&d.condition, tm, &mut env, &mut exact));
            let mut cond_ok = |w: &World, c: &DurCondition, env: &mut Env| {
                [Timing::AtStart, Timing::OverAll, Timing::AtEnd]
                    .iter()
                    .all(|tm| w.dur_holds(c, *tm, env, &mut |w, c, env| w.holds(c, true, env, s)))
            };
            let mut st = Changes::default();
            w.dur_effect(
                &d.effect,
                Instant::Start,
                &mut env,
                s,
                &mut cond_ok,
                &mut st,
            );
            let mut en = Changes::default();
            w.dur_effect(&d.effect, Instant::End, &mut env, s, &mut cond_ok, &mut en);
            (
                vec![&g.at_start, &g.over_all, &g.at_end],
                parts.to_vec(),
                vec![(&g.start, st), (&g.end, en)],
            )
        }
        _ => return Err(format!("{a}: kind differs from its schema")),
    })
}

/// Effect `g` of action `a` applied to `sample` gives the successor the syntax tree's
/// changes `ch` give, facts and numbers.
fn check_effect(
    w: &World,
    t: &Task,
    a: &planner::Action,
    g: &Effects,
    ch: &Changes,
    ix: &Indexes,
    sample: &Sample,
) -> Result<(), String> {
    let (facts, nums) = (&sample.facts, &sample.nums);
    let (ours, our_nums) = apply_ground(t, g, facts, nums, Some(sample.dur));
    let mut theirs = facts.clone();
    for k in &ch.del {
        if let Some(i) = ix.fact.get(k) {
            theirs[*i] = false;
        }
    }
    for k in &ch.add {
        if let Some(i) = ix.fact.get(k) {
            theirs[*i] = true;
        } else if !w.init.contains(k) {
            return Err(format!("{a}: adds {k:?}, folded to false"));
        }
    }
    if ours != theirs {
        let diff: Vec<String> = (0..ours.len())
            .filter(|i| ours[*i] != theirs[*i])
            .map(|i| format!("{} ours {} tree {}", t.facts[i], ours[i], theirs[i]))
            .collect();
        return Err(format!("{a}: successor differs: {diff:?}"));
    }
    let mut their_nums: Vec<Option<f64>> = nums.iter().map(|v| Some(*v)).collect();
    for (op, k, amount) in &ch.num {
        let Some(i) = ix.num.get(k) else {
            return Err(format!("{a}: changes {k:?}, which was folded"));
        };
        their_nums[*i] = match (their_nums[*i], amount) {
            (_, Some(x)) if *op == AssignOp::Assign => Some(*x),
            (Some(old), Some(x)) => Some(op.apply(old, *x)),
            _ => None,
        };
    }
    let same = our_nums.iter().zip(&their_nums).all(|(x, y)| match (x, y) {
        (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * x.abs().max(1.0),
        (None, None) => true,
        _ => false,
    });
    if !same {
        return Err(format!(
            "{a}: numeric successor differs: {our_nums:?} vs {their_nums:?}"
        ));
    }
    Ok(())
}

/// Both checks on one problem; `Ok(None)` when too big for the oracle.
fn compare(domain: &pddl::Domain, problem: &Problem, cap: usize) -> Result<Option<String>, String> {
    let t = ground(domain, problem, &GroundLimits::default()).map_err(|e| e.to_string())?;
    let w = World::new(domain, problem);
    check_actions(&w, &t, 6, 0x9e37_79b9_7f4a_7c15)?;
    let Some((steps, reached)) = oracle(&w, cap) else {
        return Ok(None);
    };
    for a in &t.actions {
        let s = a.to_string();
        if !steps.contains(&s) {
            return Err(format!("{s} kept but not relaxed-reachable"));
        }
    }
    for f in &t.facts {
        if !reached.contains(&(f.name.clone(), f.args.clone()))
            && !w.init.contains(&(f.name.clone(), f.args.clone()))
        {
            return Err(format!("{f} kept but not relaxed-reachable"));
        }
    }
    Ok(Some(format!(
        "{} actions kept of {} relaxed-reachable; {} facts of {} reached",
        t.actions.len(),
        steps.len(),
        t.facts.len(),
        reached.len()
    )))
}

#[path = "../../../tests/support/benchmarks.rs"]
mod shared;
use shared::root;

#[test]
fn small_benchmarks_agree_with_the_oracle() {
    let Some(root) = root() else {
        return;
    };
    let mut failures = Vec::new();
    let mut compared = 0;
    let mut dirs = vec![root.clone()];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for f in &files {
            if f.is_dir() {
                dirs.push(f.clone());
            }
        }
        // Unoptimised builds check the first problem of each set, with a smaller oracle.
        let names: &[&str] = if cfg!(debug_assertions) {
            &["p01.pddl"]
        } else {
            &["p01.pddl", "p02.pddl", "p03.pddl"]
        };
        let cap = if cfg!(debug_assertions) {
            20_000
        } else {
            200_000
        };
        for name in names {
            let p = dir.join(name);
            if !p.exists() {
                continue;
            }
            let own = dir.join(format!("domain-{name}"));
            let d = if own.exists() {
                own
            } else {
                dir.join("domain.pddl")
            };
            let (Ok(dt), Ok(pt)) = (std::fs::read_to_string(&d), std::fs::read_to_string(&p))
            else {
                continue;
            };
            let (Ok(domain), Ok(problem)) = (pddl::parse_domain(&dt), pddl::parse_problem(&pt))
            else {
                continue;
            };
            let label = p.strip_prefix(&root).unwrap_or(&p).display().to_string();
            match compare(&domain, &problem, cap) {
                Ok(Some(msg)) => {
                    compared += 1;
                    println!("{label}: {msg}");
                }
                Ok(None) => println!("{label}: too big for the oracle (faithfulness checked only)"),
                Err(e) => failures.push(format!("{label}: {e}")),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    println!("{compared} problems compared with the oracle");
}

#[test]
fn adl_domain_agrees_with_the_oracle() {
    let domain = "
    (define (domain adl)
      (:requirements :adl :durative-actions :numeric-fluents :timed-initial-literals)
      (:types thing - object box ball - thing room)
      (:predicates (in ?t - thing ?r - room) (open ?r - room) (lit ?r - room) (heavy ?t - thing)
                   (carried ?t - thing) (door ?a ?b - room) (seen ?t - thing))
      (:functions (load) (cap) (dist ?a ?b - room) (w ?t - thing))
      (:action pick :parameters (?t - thing ?r - room)
        :precondition (and (in ?t ?r) (or (lit ?r) (exists (?b - ball) (in ?b ?r)))
                           (imply (heavy ?t) (<= (+ (load) (w ?t)) (cap))) (not (carried ?t)))
        :effect (and (carried ?t) (not (in ?t ?r)) (increase (load) (w ?t))
                     (forall (?o - thing) (when (and (in ?o ?r) (not (= ?o ?t))) (seen ?o)))))
      (:durative-action carry :parameters (?t - thing ?a ?b - room)
        :duration (= ?duration (* 2 (dist ?a ?b)))
        :condition (and (at start (carried ?t)) (over all (open ?b)) (at start (door ?a ?b)))
        :effect (and (at end (in ?t ?b)) (at end (not (carried ?t))) (at end (decrease (load) (w ?t)))
                     (when (at end (lit ?b)) (at end (seen ?t)))))
      (:action light :parameters (?r - room) :precondition (open ?r) :effect (lit ?r)))";
    let problem = "
    (define (problem p) (:domain adl)
      (:objects b1 b2 - box x - ball r1 r2 r3 - room)
      (:init (in b1 r1) (in b2 r1) (in x r2) (heavy b2) (door r1 r2) (door r2 r3) (door r3 r1)
             (= (load) 0) (= (cap) 5) (= (dist r1 r2) 3) (= (dist r2 r3) 1) (= (w b1) 2) (= (w b2) 4)
             (= (w x) 1) (at 10 (open r2)) (at 20 (not (open r2))) (open r3))
      (:goal (and (in b1 r3) (seen x))))";
    let d = pddl::parse_domain(domain).unwrap();
    let p = pddl::parse_problem(problem).unwrap();
    let msg = compare(&d, &p, 100_000).unwrap().unwrap();
    println!("{msg}");
}
