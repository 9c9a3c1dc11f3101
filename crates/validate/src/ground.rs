//! Ground formulas, expressions and effects, and the grounding of the lifted syntax tree.
//!
//! Every ground atom and numeric fluent is interned once into a dense id, so the state is two
//! vectors and a formula is evaluated without hashing. Quantifiers are expanded over the
//! typed objects when a plan step is grounded, once per step, never per happening.

use pddl::ast::{
    ArithOp, AssignOp, Atom, CompOp, Condition, DurCondition, DurEffect, Effect, FluentRef,
    Instant, NumExpr, Term, Timing, Typed,
};
use pddl::{Domain, Objects, TypeTree};
use std::collections::HashMap;
use std::fmt::Write as _;

/// A dense id of an object, atom or fluent.
pub(crate) type Id = u32;

/// Interned names, atoms and fluents of one validation run.
#[derive(Debug, Default)]
pub(crate) struct Tables {
    objects: Vec<String>,
    object_index: HashMap<String, Id>,
    symbols: Vec<String>,
    symbol_index: HashMap<String, Id>,
    atoms: Vec<Vec<Id>>,
    atom_index: HashMap<Vec<Id>, Id>,
    fluents: Vec<Vec<Id>>,
    fluent_index: HashMap<Vec<Id>, Id>,
}

impl Tables {
    /// The id of object `name`, interning it if new.
    pub(crate) fn object(&mut self, name: &str) -> Id {
        intern(&mut self.objects, &mut self.object_index, name)
    }

    /// The id of an already interned object.
    pub(crate) fn find_object(&self, name: &str) -> Option<Id> {
        self.object_index.get(name).copied()
    }

    fn symbol(&mut self, name: &str) -> Id {
        intern(&mut self.symbols, &mut self.symbol_index, name)
    }

    /// The atom `(pred args...)`.
    pub(crate) fn atom(&mut self, pred: &str, args: &[Id]) -> Id {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(self.symbol(pred));
        key.extend_from_slice(args);
        intern_key(&mut self.atoms, &mut self.atom_index, key)
    }

    /// The fluent `(func args...)`.
    pub(crate) fn fluent(&mut self, func: &str, args: &[Id]) -> Id {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(self.symbol(func));
        key.extend_from_slice(args);
        intern_key(&mut self.fluents, &mut self.fluent_index, key)
    }

    /// How many atoms are interned.
    pub(crate) fn atom_count(&self) -> usize {
        self.atoms.len()
    }

    /// How many fluents are interned.
    pub(crate) fn fluent_count(&self) -> usize {
        self.fluents.len()
    }

    fn write_key(&self, out: &mut String, key: &[Id]) {
        out.push('(');
        if let Some((head, args)) = key.split_first() {
            out.push_str(self.symbols.get(*head as usize).map_or("?", String::as_str));
            for a in args {
                out.push(' ');
                out.push_str(self.object_name(*a));
            }
        }
        out.push(')');
    }

    /// The name of object `id`.
    pub(crate) fn object_name(&self, id: Id) -> &str {
        self.objects.get(id as usize).map_or("?", String::as_str)
    }

    /// `(pred a b)`.
    pub(crate) fn atom_name(&self, id: Id) -> String {
        let mut s = String::new();
        if let Some(k) = self.atoms.get(id as usize) {
            self.write_key(&mut s, k);
        }
        s
    }

    /// `(func a b)`.
    pub(crate) fn fluent_name(&self, id: Id) -> String {
        let mut s = String::new();
        if let Some(k) = self.fluents.get(id as usize) {
            self.write_key(&mut s, k);
        }
        s
    }
}

fn intern(names: &mut Vec<String>, index: &mut HashMap<String, Id>, name: &str) -> Id {
    if let Some(&id) = index.get(name) {
        return id;
    }
    let id = names.len() as Id;
    names.push(name.to_string());
    index.insert(name.to_string(), id);
    id
}

fn intern_key(keys: &mut Vec<Vec<Id>>, index: &mut HashMap<Vec<Id>, Id>, key: Vec<Id>) -> Id {
    if let Some(&id) = index.get(&key) {
        return id;
    }
    let id = keys.len() as Id;
    keys.push(key.clone());
    index.insert(key, id);
    id
}

/// A ground numeric expression.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum GExpr {
    /// A constant (numbers, and `?duration` once the step's duration is known).
    Num(f64),
    /// A fluent's current value.
    Fluent(Id),
    /// `total-time`.
    TotalTime,
    /// An operator over operands (folded left).
    Op(ArithOp, Vec<GExpr>),
}

/// A ground condition.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum GCond {
    /// `(= a b)` between objects.
    Equal(Id, Id),
    /// A ground atom.
    Atom(Id),
    /// Negation.
    Not(Box<GCond>),
    /// Conjunction, children ordered as VAL evaluates them (literals before comparisons).
    And(Vec<GCond>),
    /// Disjunction, in source order.
    Or(Vec<GCond>),
    /// Implication.
    Imply(Box<GCond>, Box<GCond>),
    /// A numeric comparison; `exact` when VAL compares exactly (invariants outside
    /// quantifiers), otherwise with VAL's fixed slack of 0.0001.
    Cmp {
        op: CompOp,
        lhs: GExpr,
        rhs: GExpr,
        exact: bool,
    },
}

impl GCond {
    /// The number of comparisons inside (VAL's evaluation rank of a conjunct).
    fn comparisons(&self) -> usize {
        match self {
            GCond::Equal(..) | GCond::Atom(_) => 0,
            GCond::Not(c) => c.comparisons(),
            GCond::And(cs) | GCond::Or(cs) => cs.iter().map(GCond::comparisons).sum(),
            GCond::Imply(a, b) => a.comparisons() + b.comparisons(),
            GCond::Cmp { .. } => 1,
        }
    }

    /// The conjunction of `cs`, ordered as VAL's `ConjGoal::evaluate` does.
    pub(crate) fn and(mut cs: Vec<GCond>) -> GCond {
        cs.sort_by_key(GCond::comparisons);
        GCond::And(cs)
    }
}

/// One numeric effect.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GAssign {
    pub op: AssignOp,
    pub fluent: Id,
    pub rhs: GExpr,
}

/// Ground effects in the shape of VAL's `effect_lists`: handled in the order adds, deletes,
/// conditional effects, numeric effects, then each instance of each universal effect.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct GEffects {
    pub adds: Vec<Id>,
    pub dels: Vec<Id>,
    pub conds: Vec<(GCond, GEffects)>,
    pub assigns: Vec<GAssign>,
    pub foralls: Vec<GEffects>,
}

impl GEffects {
    /// Whether there is nothing to do (VAL's emptiness test also ignores conditional effects,
    /// but it never has them where this is used).
    pub(crate) fn is_empty(&self) -> bool {
        self.adds.is_empty()
            && self.dels.is_empty()
            && self.conds.is_empty()
            && self.assigns.is_empty()
            && self.foralls.is_empty()
    }
}

/// A conditional effect whose condition and effect lie at different points of a durative
/// action: VAL's `CondCommunicationAction`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GSpanningWhen {
    /// The `at start` part of the condition, checked when the action starts.
    pub init: Option<GCond>,
    /// The `over all` part, monitored while the action runs.
    pub inv: Option<GCond>,
    /// The `at end` part: VAL never evaluates it (see the crate docs).
    pub ignored_end: Option<GCond>,
    /// The `at end` effects, applied at the end if the condition held.
    pub effects: GEffects,
}

/// A ground duration constraint.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GDur {
    pub op: CompOp,
    pub rhs: GExpr,
}

/// A durative action grounded for one plan step.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct GDurative {
    pub start_pre: Option<GCond>,
    pub inv: Option<GCond>,
    pub end_pre: Option<GCond>,
    pub start_durs: Vec<GDur>,
    pub end_durs: Vec<GDur>,
    pub start_effects: GEffects,
    pub end_effects: GEffects,
    pub spanning: Vec<GSpanningWhen>,
}

/// Why a formula could not be grounded.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub(crate) enum GroundError {
    /// A variable with no binding.
    #[error("variable ?{0} is not bound")]
    Unbound(String),
    /// Something VAL does not accept either.
    #[error("{0}")]
    Unsupported(String),
}

/// Grounds lifted formulas of one domain and problem.
pub(crate) struct Grounder {
    pub tables: Tables,
    types: TypeTree,
    objects: Objects,
    range_cache: HashMap<String, Vec<Id>>,
}

/// The most bindings one quantifier may expand to (a guard against exhausting memory).
const MAX_INSTANCES: usize = 1_000_000;

/// Variable bindings, innermost last.
pub(crate) type Bindings<'b> = Vec<(&'b str, Id)>;

fn lookup(bindings: &Bindings<'_>, var: &str) -> Option<Id> {
    bindings
        .iter()
        .rev()
        .find(|(v, _)| *v == var)
        .map(|(_, o)| *o)
}

/// Where a formula is grounded: whether comparisons are exact (VAL's invariant checks).
#[derive(Clone, Copy)]
struct Ctx {
    exact: bool,
    duration: f64,
}

impl Grounder {
    /// A grounder for `domain` and `problem`, with every declared object interned first.
    pub(crate) fn new(domain: &Domain, problem: &pddl::Problem) -> Self {
        let types = TypeTree::new(domain);
        let objects = Objects::new(domain, Some(problem));
        let mut tables = Tables::default();
        for o in objects.names() {
            tables.object(o);
        }
        Grounder {
            tables,
            types,
            objects,
            range_cache: HashMap::new(),
        }
    }

    /// The type tree.
    pub(crate) fn types(&self) -> &TypeTree {
        &self.types
    }

    /// The declared objects.
    pub(crate) fn objects(&self) -> &Objects {
        &self.objects
    }

    /// The objects of a type, as VAL's `TypeChecker::range`.
    fn range(&mut self, ty: &pddl::ast::Type) -> Vec<Id> {
        let key: Vec<&str> = ty.names().iter().map(|n| n.as_str()).collect();
        let key = key.join(" ");
        if let Some(r) = self.range_cache.get(&key) {
            return r.clone();
        }
        let names: Vec<String> = self
            .objects
            .of_type(&self.types, ty)
            .map(str::to_string)
            .collect();
        let ids: Vec<Id> = names.iter().map(|n| self.tables.object(n)).collect();
        self.range_cache.insert(key, ids.clone());
        ids
    }

    /// Every binding of `vars`, in VAL's order (first variable outermost).
    fn instances(&mut self, vars: &[Typed]) -> Result<Vec<Vec<Id>>, GroundError> {
        let mut out = vec![Vec::new()];
        for v in vars {
            let r = self.range(&v.ty);
            if out.len().saturating_mul(r.len()) > MAX_INSTANCES {
                return Err(GroundError::Unsupported(format!(
                    "a quantifier with more than {MAX_INSTANCES} bindings"
                )));
            }
            let mut next = Vec::with_capacity(out.len() * r.len());
            for prefix in &out {
                for o in &r {
                    let mut p = prefix.clone();
                    p.push(*o);
                    next.push(p);
                }
            }
            out = next;
        }
        Ok(out)
    }

    fn term(&mut self, t: &Term, b: &Bindings<'_>) -> Result<Id, GroundError> {
        match t {
            Term::Var(n) => {
                lookup(b, n.as_str()).ok_or_else(|| GroundError::Unbound(n.text.clone()))
            }
            Term::Const(n) => Ok(self.tables.object(n.as_str())),
        }
    }

    fn terms(&mut self, ts: &[Term], b: &Bindings<'_>) -> Result<Vec<Id>, GroundError> {
        ts.iter().map(|t| self.term(t, b)).collect()
    }

    /// The ground atom of `a`.
    pub(crate) fn atom(&mut self, a: &Atom, b: &Bindings<'_>) -> Result<Id, GroundError> {
        let args = self.terms(&a.args, b)?;
        Ok(self.tables.atom(a.predicate.as_str(), &args))
    }

    /// The ground fluent of `f`.
    pub(crate) fn fluent(&mut self, f: &FluentRef, b: &Bindings<'_>) -> Result<Id, GroundError> {
        let args = self.terms(&f.args, b)?;
        Ok(self.tables.fluent(f.function.as_str(), &args))
    }

    fn expr(&mut self, e: &NumExpr, b: &Bindings<'_>, ctx: Ctx) -> Result<GExpr, GroundError> {
        Ok(match e {
            NumExpr::Number(v, _) => GExpr::Num(*v),
            NumExpr::Fluent(f) => GExpr::Fluent(self.fluent(f, b)?),
            NumExpr::Duration(_) => GExpr::Num(ctx.duration),
            NumExpr::TotalTime(_) => GExpr::TotalTime,
            NumExpr::Procedure(n) => {
                return Err(GroundError::Unsupported(format!(
                    "procedure '{n}' has no value: validate the standard PDDL form with the numbers filled in"
                )));
            }
            NumExpr::Op(op, args, _) => GExpr::Op(
                *op,
                args.iter()
                    .map(|a| self.expr(a, b, ctx))
                    .collect::<Result<_, _>>()?,
            ),
        })
    }

    fn cond<'b>(
        &mut self,
        c: &'b Condition,
        b: &mut Bindings<'b>,
        ctx: Ctx,
    ) -> Result<GCond, GroundError> {
        Ok(match c {
            Condition::And(cs, _) => GCond::and(
                cs.iter()
                    .map(|c| self.cond(c, b, ctx))
                    .collect::<Result<_, _>>()?,
            ),
            Condition::Or(cs, _) => GCond::Or(
                cs.iter()
                    .map(|c| self.cond(c, b, ctx))
                    .collect::<Result<_, _>>()?,
            ),
            Condition::Not(c, _) => GCond::Not(Box::new(self.cond(c, b, ctx)?)),
            Condition::Imply(x, y, _) => GCond::Imply(
                Box::new(self.cond(x, b, ctx)?),
                Box::new(self.cond(y, b, ctx)?),
            ),
            Condition::Exists(vars, body, _) | Condition::Forall(vars, body, _) => {
                let universal = matches!(c, Condition::Forall(..));
                // VAL rebuilds each instance as a fresh proposition, so comparisons under a
                // quantifier always get the slack, even inside an invariant.
                let inner = Ctx {
                    exact: false,
                    ..ctx
                };
                let mut parts = Vec::new();
                for inst in self.instances(vars)? {
                    let depth = b.len();
                    for (v, o) in vars.iter().zip(&inst) {
                        b.push((v.name.as_str(), *o));
                    }
                    let g = self.cond(body, b, inner);
                    b.truncate(depth);
                    parts.push(g?);
                }
                if universal {
                    GCond::and(parts)
                } else {
                    GCond::Or(parts)
                }
            }
            Condition::Atom(a) => GCond::Atom(self.atom(a, b)?),
            Condition::Equal(x, y, _) => GCond::Equal(self.term(x, b)?, self.term(y, b)?),
            Condition::Compare(op, l, r, _) => GCond::Cmp {
                op: *op,
                lhs: self.expr(l, b, ctx)?,
                rhs: self.expr(r, b, ctx)?,
                exact: ctx.exact,
            },
        })
    }

    /// Grounds a condition (preconditions, goals, conditions of `when`): comparisons with slack.
    pub(crate) fn condition<'b>(
        &mut self,
        c: &'b Condition,
        b: &mut Bindings<'b>,
        duration: f64,
    ) -> Result<GCond, GroundError> {
        self.cond(
            c,
            b,
            Ctx {
                exact: false,
                duration,
            },
        )
    }

    /// Grounds a numeric expression (metric, duration bounds).
    pub(crate) fn expression(
        &mut self,
        e: &NumExpr,
        b: &Bindings<'_>,
        duration: f64,
    ) -> Result<GExpr, GroundError> {
        self.expr(
            e,
            b,
            Ctx {
                exact: false,
                duration,
            },
        )
    }

    fn effect_into<'b>(
        &mut self,
        e: &'b Effect,
        b: &mut Bindings<'b>,
        ctx: Ctx,
        out: &mut GEffects,
    ) -> Result<(), GroundError> {
        match e {
            Effect::And(es, _) => {
                for e in es {
                    self.effect_into(e, b, ctx, out)?;
                }
            }
            Effect::Forall(vars, body, _) => {
                for inst in self.instances(vars)? {
                    let depth = b.len();
                    for (v, o) in vars.iter().zip(&inst) {
                        b.push((v.name.as_str(), *o));
                    }
                    let mut one = GEffects::default();
                    let r = self.effect_into(body, b, ctx, &mut one);
                    b.truncate(depth);
                    r?;
                    out.foralls.push(one);
                }
            }
            Effect::When(c, body, _) => {
                let cond = self.cond(c, b, ctx)?;
                let mut then = GEffects::default();
                self.effect_into(body, b, ctx, &mut then)?;
                out.conds.push((cond, then));
            }
            Effect::Add(a) => out.adds.push(self.atom(a, b)?),
            Effect::Delete(a, _) => out.dels.push(self.atom(a, b)?),
            Effect::Numeric(op, f, rhs, _) => {
                let fluent = self.fluent(f, b)?;
                let rhs = self.expr(rhs, b, ctx)?;
                out.assigns.push(GAssign {
                    op: *op,
                    fluent,
                    rhs,
                });
            }
        }
        Ok(())
    }

    /// Grounds an instantaneous effect.
    pub(crate) fn effect<'b>(
        &mut self,
        e: &'b Effect,
        b: &mut Bindings<'b>,
    ) -> Result<GEffects, GroundError> {
        let mut out = GEffects::default();
        self.effect_into(
            e,
            b,
            Ctx {
                exact: false,
                duration: 0.0,
            },
            &mut out,
        )?;
        Ok(out)
    }

    /// Splits a durative condition into its `at start`, `over all` and `at end` parts.
    fn dur_condition<'b>(
        &mut self,
        c: &'b DurCondition,
        b: &mut Bindings<'b>,
        duration: f64,
        parts: &mut [Vec<GCond>; 3],
    ) -> Result<(), GroundError> {
        match c {
            DurCondition::And(cs, _) => {
                for c in cs {
                    self.dur_condition(c, b, duration, parts)?;
                }
            }
            DurCondition::Forall(vars, body, _) => {
                for inst in self.instances(vars)? {
                    let depth = b.len();
                    for (v, o) in vars.iter().zip(&inst) {
                        b.push((v.name.as_str(), *o));
                    }
                    let r = self.dur_condition(body, b, duration, parts);
                    b.truncate(depth);
                    r?;
                }
            }
            DurCondition::Timed(t, c, _) => {
                let (slot, exact) = match t {
                    Timing::AtStart => (0, false),
                    // VAL's invariant checks compare exactly (degree-0 polynomials).
                    Timing::OverAll => (1, true),
                    Timing::AtEnd => (2, false),
                };
                let g = self.cond(c, b, Ctx { exact, duration })?;
                parts[slot].push(g);
            }
        }
        Ok(())
    }

    fn dur_effect<'b>(
        &mut self,
        e: &'b DurEffect,
        b: &mut Bindings<'b>,
        duration: f64,
        out: &mut GDurative,
        nested_when: bool,
    ) -> Result<(), GroundError> {
        let ctx = Ctx {
            exact: false,
            duration,
        };
        match e {
            DurEffect::And(es, _) => {
                for e in es {
                    self.dur_effect(e, b, duration, out, nested_when)?;
                }
            }
            DurEffect::Forall(vars, body, _) => {
                for inst in self.instances(vars)? {
                    let depth = b.len();
                    for (v, o) in vars.iter().zip(&inst) {
                        b.push((v.name.as_str(), *o));
                    }
                    let mut one = GDurative::default();
                    let r = self.dur_effect(body, b, duration, &mut one, nested_when);
                    b.truncate(depth);
                    r?;
                    if !one.start_effects.is_empty() {
                        out.start_effects.foralls.push(one.start_effects);
                    }
                    if !one.end_effects.is_empty() {
                        out.end_effects.foralls.push(one.end_effects);
                    }
                    out.spanning.extend(one.spanning);
                }
            }
            DurEffect::Timed(Instant::Start, e, _) => {
                self.effect_into(e, b, ctx, &mut out.start_effects)?;
            }
            DurEffect::Timed(Instant::End, e, _) => {
                self.effect_into(e, b, ctx, &mut out.end_effects)?;
            }
            DurEffect::When(c, body, _) => {
                if nested_when {
                    return Err(GroundError::Unsupported(
                        "a timed conditional effect nested in another".into(),
                    ));
                }
                let mut parts: [Vec<GCond>; 3] = Default::default();
                self.dur_condition(c, b, duration, &mut parts)?;
                let [gls, gli, gle] = parts;
                let mut local = GDurative::default();
                self.dur_effect(body, b, duration, &mut local, true)?;
                let (ls, le) = (local.start_effects, local.end_effects);
                // As VAL's `handleDAConditionalEffects` (Plan.cpp).
                if (!gli.is_empty() || !gle.is_empty()) && !ls.is_empty() {
                    return Err(GroundError::Unsupported(
                        "conditional effects cannot depend on future events (an at start effect \
                         under an over all or at end condition)"
                            .into(),
                    ));
                }
                if le.is_empty() && gli.is_empty() && gle.is_empty() {
                    out.start_effects.conds.push((GCond::and(gls), ls));
                    return Ok(());
                }
                if !ls.is_empty() {
                    out.start_effects.conds.push((GCond::and(gls.clone()), ls));
                }
                if gls.is_empty() && gli.is_empty() {
                    out.end_effects.conds.push((GCond::and(gle), le));
                    return Ok(());
                }
                let opt = |v: Vec<GCond>| (!v.is_empty()).then(|| GCond::and(v));
                out.spanning.push(GSpanningWhen {
                    init: opt(gls),
                    inv: opt(gli),
                    ignored_end: opt(gle),
                    effects: le,
                });
            }
        }
        Ok(())
    }

    /// Grounds a durative action for one step with the plan's `duration`.
    pub(crate) fn durative<'b>(
        &mut self,
        da: &'b pddl::ast::DurativeAction,
        b: &mut Bindings<'b>,
        duration: f64,
    ) -> Result<GDurative, GroundError> {
        let mut out = GDurative::default();
        let mut parts: [Vec<GCond>; 3] = Default::default();
        self.dur_condition(&da.condition, b, duration, &mut parts)?;
        let [gls, gli, gle] = parts;
        out.start_pre = (!gls.is_empty()).then(|| GCond::and(gls));
        out.inv = (!gli.is_empty()).then(|| GCond::and(gli));
        out.end_pre = (!gle.is_empty()).then(|| GCond::and(gle));
        for dc in &da.duration {
            let rhs = self.expression(&dc.value, b, duration)?;
            let g = GDur { op: dc.op, rhs };
            match dc.timing {
                Some(Instant::End) => out.end_durs.push(g),
                None | Some(Instant::Start) => out.start_durs.push(g),
            }
        }
        self.dur_effect(&da.effect, b, duration, &mut out, false)?;
        Ok(out)
    }
}

/// Writes ground formulas in PDDL syntax.
pub(crate) struct Show<'t>(pub &'t Tables);

impl Show<'_> {
    pub(crate) fn expr(&self, e: &GExpr, out: &mut String) {
        match e {
            GExpr::Num(v) => {
                let _ = write!(out, "{v}");
            }
            GExpr::Fluent(f) => out.push_str(&self.0.fluent_name(*f)),
            GExpr::TotalTime => out.push_str("(total-time)"),
            GExpr::Op(op, args) => {
                out.push('(');
                out.push_str(op.symbol());
                for a in args {
                    out.push(' ');
                    self.expr(a, out);
                }
                out.push(')');
            }
        }
    }

    pub(crate) fn cond(&self, c: &GCond, out: &mut String) {
        let list = |name: &str, cs: &[GCond], out: &mut String| {
            out.push('(');
            out.push_str(name);
            for c in cs {
                out.push(' ');
                self.cond(c, out);
            }
            out.push(')');
        };
        match c {
            GCond::Equal(a, b) => {
                let _ = write!(
                    out,
                    "(= {} {})",
                    self.0.object_name(*a),
                    self.0.object_name(*b)
                );
            }
            GCond::Atom(a) => out.push_str(&self.0.atom_name(*a)),
            GCond::Not(c) => {
                out.push_str("(not ");
                self.cond(c, out);
                out.push(')');
            }
            GCond::And(cs) => list("and", cs, out),
            GCond::Or(cs) => list("or", cs, out),
            GCond::Imply(a, b) => {
                out.push_str("(imply ");
                self.cond(a, out);
                out.push(' ');
                self.cond(b, out);
                out.push(')');
            }
            GCond::Cmp { op, lhs, rhs, .. } => {
                out.push('(');
                out.push_str(op.symbol());
                out.push(' ');
                self.expr(lhs, out);
                out.push(' ');
                self.expr(rhs, out);
                out.push(')');
            }
        }
    }

    pub(crate) fn cond_string(&self, c: &GCond) -> String {
        let mut s = String::new();
        self.cond(c, &mut s);
        s
    }

    pub(crate) fn expr_string(&self, e: &GExpr) -> String {
        let mut s = String::new();
        self.expr(e, &mut s);
        s
    }
}
