//! Lifted relaxed reachability: which ground atoms and ground actions a delete-relaxed
//! execution can reach, found without building any unreachable ground action.
//!
//! A semi-naive evaluation of Helmert's (2009) Datalog program, specialised to action
//! schemas: a *full* rule per schema (its bindings are the ground actions, its head the end
//! effects) and, for a durative schema whose start adds atoms, a *start* rule (head: the
//! start effects) — the snap-action relaxation, so required-concurrency plans are kept.
//! Conditions a join cannot express are evaluated on complete bindings with three-valued
//! relaxed semantics (true, false for now, false forever).
//!
//! Design: docs/design/grounding.md

use super::hash::{FxHashMap, FxHashSet};
use super::lifted::{
    JoinAtom, LEffect, LExpr, LFormula, LTerm, QVar, Rel, Rule, RuleKind, Schema, Slot, UNBOUND,
    World,
};
use super::{GroundError, GroundLimits};
use crate::task::arith;

/// Interned ground atoms: keys `[relation, args...]`.
#[derive(Default)]
pub(super) struct Atoms {
    map: FxHashMap<Box<[u32]>, u32>,
    keys: Vec<Box<[u32]>>,
}

impl Atoms {
    pub fn get(&self, key: &[u32]) -> Option<u32> {
        self.map.get(key).copied()
    }

    /// The id of `key`, and whether it is new.
    pub fn intern(&mut self, key: &[u32]) -> (u32, bool) {
        if let Some(id) = self.map.get(key) {
            return (*id, false);
        }
        let id = self.keys.len() as u32;
        let k: Box<[u32]> = key.into();
        self.keys.push(k.clone());
        self.map.insert(k, id);
        (id, true)
    }

    pub fn key(&self, id: u32) -> &[u32] {
        self.keys.get(id as usize).map_or(&[], |k| k)
    }

    pub fn len(&self) -> usize {
        self.keys.len()
    }
}

/// A binding of one rule found by the exploration.
pub(super) struct Instance {
    pub schema: u32,
    pub kind: RuleKind,
    /// The parameters (unbound ones, of a start rule, are `UNBOUND`).
    pub args: Box<[u32]>,
    /// Its body holds (relaxed): for a full rule, the ground action exists.
    pub accepted: bool,
}

/// Three-valued relaxed truth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum R3 {
    Yes,
    Later,
    Never,
}

/// A relaxed value of a numeric expression.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RVal {
    Known(f64),
    /// Reads a fluent, `?duration` or `total-time`.
    Unknown,
    /// Reads an undefined static value.
    Undefined,
}

enum Waiting<'s> {
    Body,
    Effect(&'s LEffect, Box<[u32]>),
}

struct Pending<'s> {
    inst: u32,
    what: Waiting<'s>,
}

/// The result of one join.
struct JoinOut {
    found: Vec<Box<[u32]>>,
    limit: usize,
    overflow: bool,
}

/// The exploration's state.
pub(super) struct Reach<'s> {
    world: &'s World,
    schemas: &'s [Schema],
    limits: GroundLimits,
    atoms: Atoms,
    /// Per atom: an atom of a static relation that holds.
    is_static: Vec<bool>,
    /// Per atom: a fluent atom reached.
    reached: Vec<bool>,
    reached_count: usize,
    queue: Vec<u32>,
    head: usize,
    /// Per relation: its processed atoms.
    all: Vec<Vec<u32>>,
    /// Processed atoms by `(relation, position, object)`.
    by_pos: FxHashMap<u64, Vec<u32>>,
    /// Per relation: the (schema, rule, join atom) it triggers.
    triggers: Vec<Vec<(u32, u32, u32)>>,
    /// Per schema and rule: the bindings found.
    found: Vec<Vec<FxHashSet<Box<[u32]>>>>,
    instances: Vec<Instance>,
    pending: Vec<Pending<'s>>,
    accepted: usize,
    /// Per schema: a check without variables fails, so no instance can apply.
    dead: Vec<bool>,
}

impl<'s> Reach<'s> {
    pub fn new(world: &'s World, schemas: &'s [Schema], limits: GroundLimits) -> Self {
        let n_rel = world.preds.len() + world.funcs.len();
        let mut triggers = vec![Vec::new(); n_rel];
        for (si, s) in schemas.iter().enumerate() {
            for (ri, r) in s.rules.iter().enumerate() {
                for (ji, j) in r.join.iter().enumerate() {
                    if j.fluent
                        && let Some(t) = triggers.get_mut(j.rel as usize)
                    {
                        t.push((si as u32, ri as u32, ji as u32));
                    }
                }
            }
        }
        Reach {
            world,
            schemas,
            limits,
            atoms: Atoms::default(),
            is_static: Vec::new(),
            reached: Vec::new(),
            reached_count: 0,
            queue: Vec::new(),
            head: 0,
            all: vec![Vec::new(); n_rel],
            by_pos: FxHashMap::default(),
            triggers,
            found: schemas
                .iter()
                .map(|s| s.rules.iter().map(|_| FxHashSet::default()).collect())
                .collect(),
            instances: Vec::new(),
            pending: Vec::new(),
            accepted: 0,
            dead: vec![false; schemas.len()],
        }
    }

    fn intern(&mut self, key: &[u32]) -> u32 {
        let (id, new) = self.atoms.intern(key);
        if new {
            self.is_static.push(false);
            self.reached.push(false);
        }
        id
    }

    fn index(&mut self, atom: u32) {
        let key = self.atoms.key(atom);
        let Some(rel) = key.first().map(|r| *r as usize) else {
            return;
        };
        for (pos, obj) in key.iter().skip(1).enumerate() {
            let k = pos_key(rel, pos, *obj);
            self.by_pos.entry(k).or_default().push(atom);
        }
        if let Some(v) = self.all.get_mut(rel) {
            v.push(atom);
        }
    }

    /// Marks a fluent atom reached and queues it.
    fn reach(&mut self, key: &[u32]) -> Result<(), GroundError> {
        let id = self.intern(key);
        let i = id as usize;
        if self.reached[i] {
            return Ok(());
        }
        self.reached[i] = true;
        self.reached_count += 1;
        if self.reached_count > self.limits.max_facts {
            return Err(GroundError::TooManyFacts {
                limit: self.limits.max_facts,
                fact: self.world.key_name(key),
            });
        }
        self.queue.push(id);
        Ok(())
    }

    /// Runs the exploration to its fixpoint.
    pub fn run(&mut self) -> Result<(), GroundError> {
        let world = self.world;
        let n_preds = world.n_preds();
        // Static facts: atoms of static predicates, and the defined values of static
        // functions (as relations past the predicates).
        for key in &world.init_atoms {
            let fluent = key
                .first()
                .and_then(|p| world.preds.get(*p as usize))
                .is_some_and(|p| p.fluent);
            if !fluent {
                let id = self.intern(key);
                if !self.is_static[id as usize] {
                    self.is_static[id as usize] = true;
                    self.index(id);
                }
            }
        }
        let mut values: Vec<&Box<[u32]>> = world.values.keys().collect();
        values.sort_unstable();
        for key in values {
            let Some(f) = key.first() else { continue };
            if world.funcs.get(*f as usize).is_some_and(|f| !f.fluent) {
                let mut k = key.to_vec();
                k[0] += n_preds;
                let id = self.intern(&k);
                if !self.is_static[id as usize] {
                    self.is_static[id as usize] = true;
                    self.index(id);
                }
            }
        }
        for key in &world.init_atoms {
            let fluent = key
                .first()
                .and_then(|p| world.preds.get(*p as usize))
                .is_some_and(|p| p.fluent);
            if fluent {
                self.reach(key)?;
            }
        }
        for til in &world.tils {
            if til.positive {
                self.reach(&til.key)?;
            } else {
                self.intern(&til.key);
            }
        }
        let schemas = self.schemas;
        for (si, s) in schemas.iter().enumerate() {
            let mut env = vec![UNBOUND; s.slot_domains.len()];
            let dead = s.rules.iter().any(|r| {
                r.checks
                    .iter()
                    .any(|c| c.slots.is_empty() && self.eval(&c.formula, &mut env) != R3::Yes)
            });
            self.dead[si] = dead;
            if dead {
                continue;
            }
            for (ri, r) in s.rules.iter().enumerate() {
                if !r.join.iter().any(|j| j.fluent) {
                    let out = self.join(si, ri, None)?;
                    for args in out {
                        self.consider(si, ri, args)?;
                    }
                }
            }
        }
        loop {
            while let Some(&atom) = self.queue.get(self.head) {
                self.head += 1;
                self.index(atom);
                let rel = self.atoms.key(atom).first().copied().unwrap_or(u32::MAX);
                let Some(triggers) = self.triggers.get(rel as usize) else {
                    continue;
                };
                for (si, ri, ji) in triggers.clone() {
                    let (si, ri) = (si as usize, ri as usize);
                    if self.dead[si] {
                        continue;
                    }
                    let out = self.join(si, ri, Some((ji as usize, atom)))?;
                    for args in out {
                        self.consider(si, ri, args)?;
                    }
                }
            }
            if !self.revisit()? {
                break;
            }
        }
        Ok(())
    }

    /// The atom table, the static and reached flags, and the bindings found.
    pub fn into_parts(self) -> (Atoms, Vec<bool>, Vec<bool>, Vec<Instance>) {
        (self.atoms, self.is_static, self.reached, self.instances)
    }

    /// The number of fluent atoms reached.
    pub fn reached_count(&self) -> usize {
        self.reached_count
    }

    /// A new complete binding of rule `ri` of schema `si`.
    fn consider(&mut self, si: usize, ri: usize, args: Box<[u32]>) -> Result<(), GroundError> {
        if !self.found[si][ri].insert(args.clone()) {
            return Ok(());
        }
        let id = self.instances.len() as u32;
        self.instances.push(Instance {
            schema: si as u32,
            kind: self.schemas[si].rules[ri].kind,
            args,
            accepted: false,
        });
        match self.body_state(id) {
            R3::Yes => self.fire(id),
            R3::Later => {
                self.pending.push(Pending {
                    inst: id,
                    what: Waiting::Body,
                });
                Ok(())
            }
            R3::Never => Ok(()),
        }
    }

    fn env_of(&self, inst: u32) -> (usize, Vec<u32>) {
        let i = &self.instances[inst as usize];
        let s = &self.schemas[i.schema as usize];
        let mut env = vec![UNBOUND; s.slot_domains.len().max(i.args.len())];
        env[..i.args.len()].copy_from_slice(&i.args);
        (i.schema as usize, env)
    }

    /// The relaxed truth of the parts of an instance's body the join did not decide.
    fn body_state(&self, inst: u32) -> R3 {
        let (si, mut env) = self.env_of(inst);
        let s = &self.schemas[si];
        let kind = self.instances[inst as usize].kind;
        let Some(rule) = s.rules.iter().find(|r| r.kind == kind) else {
            return R3::Never;
        };
        if !rule.check_body {
            return R3::Yes;
        }
        match kind {
            RuleKind::Start => self.eval(&s.cond[0], &mut env),
            RuleKind::Full => self.eval_all(&s.cond, &mut env),
        }
    }

    /// The body of an instance holds: its head's atoms are reached.
    fn fire(&mut self, inst: u32) -> Result<(), GroundError> {
        let (si, mut env) = self.env_of(inst);
        let schemas = self.schemas;
        let s = &schemas[si];
        let head = match self.instances[inst as usize].kind {
            RuleKind::Start => &s.effects[0],
            RuleKind::Full => {
                self.accepted += 1;
                if self.accepted > self.limits.max_actions {
                    return Err(GroundError::TooManyActions {
                        limit: self.limits.max_actions,
                        schema: s.name.to_string(),
                    });
                }
                self.instances[inst as usize].accepted = true;
                // A durative action's start effects are the start rule's head (there is
                // none when they add nothing).
                if s.durative {
                    &s.effects[1]
                } else {
                    &s.effects[0]
                }
            }
        };
        self.effects(inst, head, &mut env)
    }

    /// Reaches the atoms `e` adds under the binding `env`.
    fn effects(
        &mut self,
        inst: u32,
        e: &'s LEffect,
        env: &mut Vec<u32>,
    ) -> Result<(), GroundError> {
        match e {
            LEffect::Add { pred, args } => with_key(*pred, args, env, |k| self.reach(k)),
            LEffect::Del { .. } | LEffect::Num { .. } => Ok(()),
            LEffect::And(es) => {
                for e in es {
                    self.effects(inst, e, env)?;
                }
                Ok(())
            }
            LEffect::Forall(vars, body) => self.forall_effects(inst, vars, body, env),
            LEffect::When(cond, body) => match self.eval_all(&cond[..], env) {
                R3::Yes => self.effects(inst, body, env),
                R3::Later => {
                    self.pending.push(Pending {
                        inst,
                        what: Waiting::Effect(e, env.as_slice().into()),
                    });
                    Ok(())
                }
                R3::Never => Ok(()),
            },
        }
    }

    fn forall_effects(
        &mut self,
        inst: u32,
        vars: &'s [QVar],
        body: &'s LEffect,
        env: &mut Vec<u32>,
    ) -> Result<(), GroundError> {
        let Some(((slot, dom), rest)) = vars.split_first() else {
            return self.effects(inst, body, env);
        };
        let world = self.world;
        let Some(d) = world.domains.get(*dom) else {
            return Ok(());
        };
        if *slot >= env.len() {
            env.resize(*slot + 1, UNBOUND);
        }
        for &o in &d.objects {
            env[*slot] = o;
            self.forall_effects(inst, rest, body, env)?;
        }
        env[*slot] = UNBOUND;
        Ok(())
    }

    /// Re-evaluates the pending bindings and effects; whether any progressed.
    fn revisit(&mut self) -> Result<bool, GroundError> {
        let pending = std::mem::take(&mut self.pending);
        let mut progress = false;
        for p in pending {
            match &p.what {
                Waiting::Body => match self.body_state(p.inst) {
                    R3::Yes => {
                        progress = true;
                        self.fire(p.inst)?;
                    }
                    R3::Later => self.pending.push(p),
                    R3::Never => {}
                },
                Waiting::Effect(e, env) => {
                    let e: &'s LEffect = e;
                    let mut env = env.to_vec();
                    let LEffect::When(cond, body) = e else {
                        continue;
                    };
                    match self.eval_all(&cond[..], &mut env) {
                        R3::Yes => {
                            progress = true;
                            self.effects(p.inst, body, &mut env)?;
                        }
                        R3::Later => self.pending.push(p),
                        R3::Never => {}
                    }
                }
            }
        }
        Ok(progress)
    }

    // ----- the join -----

    /// Every binding of rule `ri` of schema `si` that matches its join atoms (with `pivot`, a
    /// join atom index and the atom it is matched with) and passes its checks.
    fn join(
        &self,
        si: usize,
        ri: usize,
        pivot: Option<(usize, u32)>,
    ) -> Result<Vec<Box<[u32]>>, GroundError> {
        let s = &self.schemas[si];
        let Some(r) = s.rules.get(ri) else {
            return Ok(Vec::new());
        };
        let mut env = vec![UNBOUND; s.slot_domains.len().max(s.params.len())];
        let mut out = JoinOut {
            found: Vec::new(),
            limit: self.limits.max_actions,
            overflow: false,
        };
        let mut remaining: Vec<usize> = (0..r.join.len()).collect();
        let mut bound = Vec::new();
        if let Some((ji, atom)) = pivot {
            remaining.retain(|j| *j != ji);
            if let Some(ja) = r.join.get(ji)
                && self.bind(s, ja, atom, &mut env, &mut bound)
                && self.checks_pass(r, &mut env, &bound)
            {
                self.join_rec(s, r, &mut env, &mut remaining, &mut out);
            }
        } else {
            self.join_rec(s, r, &mut env, &mut remaining, &mut out);
        }
        if out.overflow {
            return Err(GroundError::TooManyActions {
                limit: self.limits.max_actions,
                schema: s.name.to_string(),
            });
        }
        Ok(out.found)
    }

    fn join_rec(
        &self,
        s: &Schema,
        r: &Rule,
        env: &mut Vec<u32>,
        remaining: &mut Vec<usize>,
        out: &mut JoinOut,
    ) {
        if out.overflow {
            return;
        }
        if remaining.is_empty() {
            self.enumerate_free(s, r, env, 0, out);
            return;
        }
        // The most constrained join atom: the fewest candidates under the binding.
        let mut best = 0;
        let mut best_count = usize::MAX;
        for (k, &j) in remaining.iter().enumerate() {
            let n = self.candidates(&r.join[j], env).len();
            if n < best_count {
                best = k;
                best_count = n;
                if n == 0 {
                    return;
                }
            }
        }
        let j = remaining.swap_remove(best);
        let ja = &r.join[j];
        let cands = self.candidates(ja, env);
        let mut bound = Vec::new();
        for &atom in cands {
            bound.clear();
            if self.bind(s, ja, atom, env, &mut bound) && self.checks_pass(r, env, &bound) {
                self.join_rec(s, r, env, remaining, out);
            }
            for slot in &bound {
                env[*slot] = UNBOUND;
            }
            if out.overflow {
                break;
            }
        }
        remaining.push(j);
        let last = remaining.len() - 1;
        remaining.swap(best, last);
    }

    /// The processed atoms that may match `ja` under `env`: those of its relation, narrowed by
    /// the bound argument with the shortest list.
    fn candidates(&self, ja: &JoinAtom, env: &[u32]) -> &[u32] {
        let mut best: &[u32] = self.all.get(ja.rel as usize).map_or(&[], Vec::as_slice);
        for (pos, t) in ja.args.iter().enumerate() {
            let obj = match t {
                LTerm::Obj(o) => *o,
                LTerm::Var(s) => match env.get(*s) {
                    Some(&v) if v != UNBOUND => v,
                    _ => continue,
                },
            };
            let list = self
                .by_pos
                .get(&pos_key(ja.rel as usize, pos, obj))
                .map_or(&[][..], Vec::as_slice);
            if list.len() < best.len() {
                best = list;
            }
        }
        best
    }

    /// Matches `atom` with `ja`, binding its unbound variables (recorded in `bound`).
    fn bind(
        &self,
        s: &Schema,
        ja: &JoinAtom,
        atom: u32,
        env: &mut [u32],
        bound: &mut Vec<Slot>,
    ) -> bool {
        let key = self.atoms.key(atom);
        if key.len() != ja.args.len() + 1 || key[0] != ja.rel {
            return false;
        }
        for (t, &obj) in ja.args.iter().zip(&key[1..]) {
            match t {
                LTerm::Obj(o) => {
                    if *o != obj {
                        return false;
                    }
                }
                LTerm::Var(slot) => {
                    let Some(cur) = env.get(*slot).copied() else {
                        return false;
                    };
                    if cur == UNBOUND {
                        let ok = s
                            .slot_domains
                            .get(*slot)
                            .and_then(|d| self.world.domains.get(*d))
                            .is_some_and(|d| d.contains(obj));
                        if !ok {
                            return false;
                        }
                        env[*slot] = obj;
                        bound.push(*slot);
                    } else if cur != obj {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Runs the checks whose last slot was just bound.
    fn checks_pass(&self, r: &Rule, env: &mut Vec<u32>, bound: &[Slot]) -> bool {
        for slot in bound {
            let Some(cs) = r.checks_by_slot.get(*slot) else {
                continue;
            };
            for &c in cs {
                let check = &r.checks[c];
                if check
                    .slots
                    .iter()
                    .all(|x| env.get(*x).is_some_and(|v| *v != UNBOUND))
                    && self.eval(&check.formula, env) != R3::Yes
                {
                    return false;
                }
            }
        }
        true
    }

    /// Binds the rule's variables no join atom bound, from the `from`th on, over their types.
    fn enumerate_free(
        &self,
        s: &Schema,
        r: &Rule,
        env: &mut Vec<u32>,
        from: usize,
        out: &mut JoinOut,
    ) {
        let next = (from..r.vars.len()).find(|k| env.get(r.vars[*k]) == Some(&UNBOUND));
        let Some(k) = next else {
            if out.found.len() >= out.limit {
                out.overflow = true;
                return;
            }
            out.found.push(env[..s.params.len()].into());
            return;
        };
        let p = r.vars[k];
        let Some(d) = s
            .slot_domains
            .get(p)
            .and_then(|d| self.world.domains.get(*d))
        else {
            return;
        };
        for &o in &d.objects {
            env[p] = o;
            if self.checks_pass(r, env, &[p]) {
                self.enumerate_free(s, r, env, k + 1, out);
            }
            if out.overflow {
                break;
            }
        }
        env[p] = UNBOUND;
    }

    // ----- relaxed evaluation -----

    /// The relaxed truth of the conjunction of `fs`.
    fn eval_all(&self, fs: &[LFormula], env: &mut Vec<u32>) -> R3 {
        let mut r = R3::Yes;
        for f in fs {
            match self.eval(f, env) {
                R3::Never => return R3::Never,
                R3::Later => r = R3::Later,
                R3::Yes => {}
            }
        }
        r
    }

    /// The relaxed truth of `f` under `env` (quantified slots are used as scratch).
    fn eval(&self, f: &LFormula, env: &mut Vec<u32>) -> R3 {
        match f {
            LFormula::True => R3::Yes,
            LFormula::False => R3::Never,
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
                    if !*positive || id.is_some_and(|i| self.reached[i as usize]) {
                        R3::Yes
                    } else {
                        R3::Later
                    }
                } else {
                    let holds = id.is_some_and(|i| self.is_static[i as usize]);
                    if holds == *positive {
                        R3::Yes
                    } else {
                        R3::Never
                    }
                }
            }
            LFormula::Eq { a, b, positive } => {
                if (term(*a, env) == term(*b, env)) == *positive {
                    R3::Yes
                } else {
                    R3::Never
                }
            }
            LFormula::Cmp(op, a, b) => match (self.value(a, env), self.value(b, env)) {
                (RVal::Undefined, _) | (_, RVal::Undefined) => R3::Never,
                (RVal::Known(x), RVal::Known(y)) => {
                    if op.holds(x, y) {
                        R3::Yes
                    } else {
                        R3::Never
                    }
                }
                _ => R3::Yes,
            },
            LFormula::And(fs) => self.eval_all(fs, env),
            LFormula::Or(fs) => {
                let mut r = R3::Never;
                for f in fs {
                    match self.eval(f, env) {
                        R3::Yes => return R3::Yes,
                        R3::Later => r = R3::Later,
                        R3::Never => {}
                    }
                }
                r
            }
            LFormula::Forall(vars, body) => self.quantified(vars, body, env, true),
            LFormula::Exists(vars, body) => self.quantified(vars, body, env, false),
        }
    }

    fn quantified(&self, vars: &[QVar], body: &LFormula, env: &mut Vec<u32>, all: bool) -> R3 {
        let Some(((slot, dom), rest)) = vars.split_first() else {
            return self.eval(body, env);
        };
        let Some(d) = self.world.domains.get(*dom) else {
            return if all { R3::Yes } else { R3::Never };
        };
        if *slot >= env.len() {
            env.resize(*slot + 1, UNBOUND);
        }
        let mut r = if all { R3::Yes } else { R3::Never };
        for &o in &d.objects {
            env[*slot] = o;
            match (self.quantified(rest, body, env, all), all) {
                (R3::Never, true) => {
                    r = R3::Never;
                    break;
                }
                (R3::Yes, false) => {
                    r = R3::Yes;
                    break;
                }
                (R3::Later, _) => r = R3::Later,
                _ => {}
            }
        }
        env[*slot] = UNBOUND;
        r
    }

    fn value(&self, e: &LExpr, env: &[u32]) -> RVal {
        match e {
            LExpr::Const(v) => RVal::Known(*v),
            LExpr::Func { func, args } => {
                if self
                    .world
                    .funcs
                    .get(*func as usize)
                    .is_none_or(|f| f.fluent)
                {
                    return RVal::Unknown;
                }
                match with_key(*func, args, env, |k| self.world.values.get(k).copied()) {
                    Some(v) => RVal::Known(v),
                    None => RVal::Undefined,
                }
            }
            LExpr::Duration | LExpr::TotalTime => RVal::Unknown,
            LExpr::Neg(e) => match self.value(e, env) {
                RVal::Known(v) => RVal::Known(-v),
                r => r,
            },
            LExpr::Bin(op, a, b) => match (self.value(a, env), self.value(b, env)) {
                (RVal::Undefined, _) | (_, RVal::Undefined) => RVal::Undefined,
                (RVal::Known(x), RVal::Known(y)) => {
                    arith(*op, x, y).map_or(RVal::Undefined, RVal::Known)
                }
                _ => RVal::Unknown,
            },
        }
    }
}

/// The index key of `(relation, position, object)`. Collisions (past 256 positions) only
/// add candidates, which matching rejects.
#[inline]
fn pos_key(rel: usize, pos: usize, obj: u32) -> u64 {
    ((rel as u64) << 40) ^ ((pos as u64) << 32) ^ u64::from(obj)
}

#[inline]
fn term(t: LTerm, env: &[u32]) -> u32 {
    match t {
        LTerm::Obj(o) => o,
        LTerm::Var(s) => env.get(s).copied().unwrap_or(UNBOUND),
    }
}

/// `[rel, args...]` under `env`.
pub(super) fn ground_key(rel: Rel, args: &[LTerm], env: &[u32]) -> Vec<u32> {
    let mut k = Vec::with_capacity(args.len() + 1);
    k.push(rel);
    k.extend(args.iter().map(|t| term(*t, env)));
    k
}

/// Calls `f` with the key `[rel, args...]` under `env`, built on the stack when short.
#[inline]
pub(super) fn with_key<T>(rel: Rel, args: &[LTerm], env: &[u32], f: impl FnOnce(&[u32]) -> T) -> T {
    if args.len() < 8 {
        let mut buf = [0u32; 8];
        buf[0] = rel;
        for (i, t) in args.iter().enumerate() {
            buf[i + 1] = term(*t, env);
        }
        f(&buf[..=args.len()])
    } else {
        f(&ground_key(rel, args, env))
    }
}
