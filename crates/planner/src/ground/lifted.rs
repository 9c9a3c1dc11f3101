//! The lifted side of grounding: the task's objects, predicates and functions as integer
//! tables, and each action schema compiled from the syntax tree into a form with variables
//! as slots, formulas in negation normal form and durative parts split by timing.

use super::GroundError;
use super::hash::FxHashMap;
use pddl::ast::{self as ast, ActionDef, CompOp, Condition, DurCondition, DurEffect, Effect};
use pddl::{ArithOp, AssignOp, Instant, NumExpr, Objects, Term, Timing, Type, TypeTree};
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

/// A variable's slot in a binding: parameters first, then quantified variables.
pub(super) type Slot = usize;

/// The marker of an unbound slot.
pub(super) const UNBOUND: u32 = u32::MAX;

/// An argument: a variable or an object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum LTerm {
    Var(Slot),
    Obj(u32),
}

/// A lifted numeric expression.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum LExpr {
    Const(f64),
    Func { func: u32, args: Vec<LTerm> },
    Duration,
    TotalTime,
    Neg(Box<LExpr>),
    Bin(ArithOp, Box<LExpr>, Box<LExpr>),
}

/// A quantified variable: its slot and the index of its domain.
pub(super) type QVar = (Slot, usize);

/// A lifted formula in negation normal form.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum LFormula {
    True,
    False,
    Atom {
        pred: u32,
        args: Vec<LTerm>,
        positive: bool,
    },
    Eq {
        a: LTerm,
        b: LTerm,
        positive: bool,
    },
    Cmp(CompOp, LExpr, LExpr),
    And(Vec<LFormula>),
    Or(Vec<LFormula>),
    Forall(Vec<QVar>, Box<LFormula>),
    Exists(Vec<QVar>, Box<LFormula>),
}

/// A lifted effect of one snap action.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum LEffect {
    Add {
        pred: u32,
        args: Vec<LTerm>,
    },
    Del {
        pred: u32,
        args: Vec<LTerm>,
    },
    Num {
        op: AssignOp,
        func: u32,
        args: Vec<LTerm>,
        value: LExpr,
    },
    And(Vec<LEffect>),
    Forall(Vec<QVar>, Box<LEffect>),
    /// The condition in three timed parts (at start, over all, at end); an instantaneous
    /// action's `when` uses the first.
    When(Box<[LFormula; 3]>, Box<LEffect>),
}

impl LEffect {
    fn is_empty(&self) -> bool {
        match self {
            LEffect::And(v) => v.iter().all(LEffect::is_empty),
            LEffect::Forall(_, b) | LEffect::When(_, b) => b.is_empty(),
            _ => false,
        }
    }
}

/// A relation the join matches atoms of: a predicate, or the table of defined values of a
/// static function (relation `predicates + function`).
pub(super) type Rel = u32;

/// A positive atom the join binds variables with.
#[derive(Clone, Debug)]
pub(super) struct JoinAtom {
    pub rel: Rel,
    pub args: Vec<LTerm>,
    /// Whether its relation is a fluent predicate (its atoms arrive during the exploration).
    pub fluent: bool,
}

/// A test that prunes a partial binding as soon as its slots are bound: equality, a negative
/// static atom, a numeric comparison.
#[derive(Clone, Debug)]
pub(super) struct Check {
    pub formula: LFormula,
    pub slots: Vec<Slot>,
}

/// Which snap action a rule derives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum RuleKind {
    /// The start of a durative action: its body is the at-start condition, its head the
    /// start effects.
    Start,
    /// The whole action: its body is every condition, its head the end effects (or the
    /// effects of an instantaneous action); it decides which ground actions exist.
    Full,
}

/// One Datalog rule of a schema: the join that finds its bindings.
#[derive(Clone, Debug)]
pub(super) struct Rule {
    pub kind: RuleKind,
    pub join: Vec<JoinAtom>,
    pub checks: Vec<Check>,
    /// For each slot, the checks that read it.
    pub checks_by_slot: Vec<Vec<usize>>,
    /// The parameters the rule binds (a start rule leaves the others unbound); those no join
    /// atom binds are enumerated over their type.
    pub vars: Vec<Slot>,
    /// Whether the body has parts beyond the join and the checks (disjunctions,
    /// quantifiers), evaluated on each complete binding.
    pub check_body: bool,
}

/// An action schema, compiled.
#[derive(Clone, Debug)]
pub(super) struct Schema {
    /// Its index in the domain's actions.
    pub index: usize,
    pub name: Arc<str>,
    pub durative: bool,
    /// The domain of each parameter.
    pub params: Vec<usize>,
    /// The domain of every slot (parameters and quantified variables).
    pub slot_domains: Vec<usize>,
    /// At start, over all, at end; an instantaneous action's precondition is the first.
    pub cond: [LFormula; 3],
    pub duration: Vec<(CompOp, LExpr, Instant)>,
    /// Start and end effects; an instantaneous action's effect is the first.
    pub effects: [LEffect; 2],
    /// The full rule, then the start rule if the start adds atoms.
    pub rules: Vec<Rule>,
}

/// The objects of one type (or `either` of types).
#[derive(Clone, Debug, Default)]
pub(super) struct ObjDomain {
    pub objects: Vec<u32>,
    bits: Vec<u64>,
}

impl ObjDomain {
    #[inline]
    pub fn contains(&self, o: u32) -> bool {
        self.bits
            .get(o as usize / 64)
            .is_some_and(|w| w & (1u64 << (o % 64)) != 0)
    }
}

/// A predicate or function.
#[derive(Clone, Debug)]
pub(super) struct Symbol {
    pub name: Arc<str>,
    pub arity: usize,
    /// Changed by some effect (or TIL, for predicates).
    pub fluent: bool,
}

/// A timed initial literal, resolved.
#[derive(Clone, Debug)]
pub(super) struct LTil {
    pub time: f64,
    pub key: Box<[u32]>,
    pub positive: bool,
}

/// The integer tables of a task.
pub(super) struct World {
    pub objects: Vec<Arc<str>>,
    object_ids: HashMap<String, u32>,
    pub preds: Vec<Symbol>,
    pred_ids: HashMap<String, u32>,
    pub funcs: Vec<Symbol>,
    func_ids: HashMap<String, u32>,
    processes: HashSet<String>,
    types: TypeTree,
    objs: Objects,
    pub domains: Vec<ObjDomain>,
    domain_ids: HashMap<String, usize>,
    /// Initial values of all functions, by `[function, args...]`.
    pub values: FxHashMap<Box<[u32]>, f64>,
    /// Initial atoms by `[predicate, args...]`, in file order.
    pub init_atoms: Vec<Box<[u32]>>,
    pub tils: Vec<LTil>,
}

impl World {
    /// The tables of `domain` and `problem`; which predicates and functions are fluent.
    pub fn new(domain: &ast::Domain, problem: &ast::Problem) -> Result<World, GroundError> {
        let objs = Objects::new(domain, Some(problem));
        let objects: Vec<Arc<str>> = objs.names().map(Arc::from).collect();
        let object_ids = objects
            .iter()
            .enumerate()
            .map(|(i, o)| (o.to_string(), i as u32))
            .collect();
        let mut changed_preds = HashSet::new();
        let mut changed_funcs = HashSet::new();
        for a in &domain.actions {
            match a {
                ActionDef::Instant(a) => {
                    effect_targets(&a.effect, &mut changed_preds, &mut changed_funcs)
                }
                ActionDef::Durative(a) => {
                    dur_effect_targets(&a.effect, &mut changed_preds, &mut changed_funcs)
                }
            }
        }
        for e in &problem.init {
            if let ast::InitElement::Timed(_, lit, _) = e {
                changed_preds.insert(lit.atom.predicate.text.clone());
            }
        }
        let mut w = World {
            objects,
            object_ids,
            preds: Vec::new(),
            pred_ids: HashMap::new(),
            funcs: Vec::new(),
            func_ids: HashMap::new(),
            processes: domain.processes.iter().map(|p| p.text.clone()).collect(),
            types: TypeTree::new(domain),
            objs,
            domains: Vec::new(),
            domain_ids: HashMap::new(),
            values: FxHashMap::default(),
            init_atoms: Vec::new(),
            tils: Vec::new(),
        };
        for p in &domain.predicates {
            if w.pred_ids.contains_key(&p.name.text) {
                continue;
            }
            w.pred_ids.insert(p.name.text.clone(), w.preds.len() as u32);
            w.preds.push(Symbol {
                name: Arc::from(p.name.as_str()),
                arity: p.parameters.len(),
                fluent: changed_preds.contains(&p.name.text),
            });
        }
        for f in &domain.functions {
            if w.func_ids.contains_key(&f.name.text) {
                continue;
            }
            w.func_ids.insert(f.name.text.clone(), w.funcs.len() as u32);
            w.funcs.push(Symbol {
                name: Arc::from(f.name.as_str()),
                arity: f.parameters.len(),
                fluent: changed_funcs.contains(&f.name.text),
            });
        }
        for e in &problem.init {
            match e {
                ast::InitElement::Atom(a) => {
                    let key = w.ground_atom_key(a, "init")?;
                    w.init_atoms.push(key);
                }
                ast::InitElement::NotAtom(..) => {}
                ast::InitElement::Value(f, v, _) => {
                    let (func, args) = w.ground_fluent(f, "init")?;
                    let mut key = vec![func];
                    key.extend(args);
                    w.values.insert(key.into_boxed_slice(), *v);
                }
                ast::InitElement::Timed(t, lit, _) => {
                    let key = w.ground_atom_key(&lit.atom, "timed initial literal")?;
                    if !t.is_finite() || *t < 0.0 {
                        return Err(GroundError::InvalidTil {
                            time: *t,
                            fact: w.key_name(&key),
                        });
                    }
                    w.tils.push(LTil {
                        time: *t,
                        key,
                        positive: lit.positive,
                    });
                }
            }
        }
        Ok(w)
    }

    /// The number of predicates (relations past it are static function tables).
    pub fn n_preds(&self) -> u32 {
        self.preds.len() as u32
    }

    /// The printable name of an atom key `[predicate, args...]`.
    pub fn key_name(&self, key: &[u32]) -> String {
        let (name, args) = self.key_parts(key, true);
        let mut s = format!("({name}");
        for a in args {
            s.push(' ');
            s.push_str(&a);
        }
        s.push(')');
        s
    }

    /// The predicate (or function, when `atom` is false) name and argument names of a key.
    pub fn key_parts(&self, key: &[u32], atom: bool) -> (Arc<str>, Vec<Arc<str>>) {
        let table = if atom { &self.preds } else { &self.funcs };
        let name = key
            .first()
            .and_then(|p| table.get(*p as usize))
            .map_or_else(|| Arc::from("?"), |s| s.name.clone());
        let args = key.iter().skip(1).map(|o| self.object_name(*o)).collect();
        (name, args)
    }

    /// The atom (or numeric variable, when `atom` is false) of a key, printable.
    pub fn ground_atom(&self, key: &[u32], atom: bool) -> crate::task::GroundAtom {
        let (name, args) = self.key_parts(key, atom);
        crate::task::GroundAtom {
            name: name.to_string(),
            args: args.iter().map(|a| a.to_string()).collect(),
        }
    }

    /// The name of object `o`.
    pub fn object_name(&self, o: u32) -> Arc<str> {
        self.objects
            .get(o as usize)
            .cloned()
            .unwrap_or_else(|| Arc::from("?"))
    }

    fn ground_atom_key(&self, a: &ast::Atom, place: &str) -> Result<Box<[u32]>, GroundError> {
        let pred = self.pred(&a.predicate.text, a.args.len(), place)?;
        let mut key = vec![pred];
        for t in &a.args {
            key.push(self.ground_term(t, place)?);
        }
        Ok(key.into_boxed_slice())
    }

    fn ground_fluent(
        &self,
        f: &ast::FluentRef,
        place: &str,
    ) -> Result<(u32, Vec<u32>), GroundError> {
        let func = self.func(&f.function.text, f.args.len(), place)?;
        let args = f
            .args
            .iter()
            .map(|t| self.ground_term(t, place))
            .collect::<Result<_, _>>()?;
        Ok((func, args))
    }

    fn ground_term(&self, t: &Term, place: &str) -> Result<u32, GroundError> {
        match t {
            Term::Const(n) => self.object(&n.text, place),
            Term::Var(v) => Err(GroundError::UnknownVariable {
                place: place.to_owned(),
                name: v.text.clone(),
            }),
        }
    }

    fn object(&self, name: &str, place: &str) -> Result<u32, GroundError> {
        self.object_ids
            .get(name)
            .copied()
            .ok_or_else(|| GroundError::UnknownObject {
                place: place.to_owned(),
                name: name.to_owned(),
            })
    }

    fn pred(&self, name: &str, arity: usize, place: &str) -> Result<u32, GroundError> {
        let id = *self
            .pred_ids
            .get(name)
            .ok_or_else(|| GroundError::UnknownPredicate {
                place: place.to_owned(),
                name: name.to_owned(),
            })?;
        let expected = self.preds.get(id as usize).map_or(0, |p| p.arity);
        check_arity(place, name, expected, arity)?;
        Ok(id)
    }

    fn func(&self, name: &str, arity: usize, place: &str) -> Result<u32, GroundError> {
        let id = *self
            .func_ids
            .get(name)
            .ok_or_else(|| GroundError::UnknownFunction {
                place: place.to_owned(),
                name: name.to_owned(),
            })?;
        let expected = self.funcs.get(id as usize).map_or(0, |p| p.arity);
        check_arity(place, name, expected, arity)?;
        Ok(id)
    }

    /// The index of the domain of objects of type `ty`.
    pub fn domain(&mut self, ty: &Type, place: &str) -> Result<usize, GroundError> {
        let mut names: Vec<&str> = ty.names().iter().map(|n| n.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        let key = names.join(" ");
        if let Some(d) = self.domain_ids.get(&key) {
            return Ok(*d);
        }
        for n in &names {
            if !self.types.contains(n) {
                return Err(GroundError::UnknownType {
                    place: place.to_owned(),
                    name: (*n).to_owned(),
                });
            }
        }
        let mut d = ObjDomain {
            objects: Vec::new(),
            bits: vec![0; self.objects.len().div_ceil(64)],
        };
        for o in self.objs.of_type(&self.types, ty) {
            if let Some(id) = self.object_ids.get(o) {
                d.objects.push(*id);
                d.bits[*id as usize / 64] |= 1u64 << (id % 64);
            }
        }
        let idx = self.domains.len();
        self.domains.push(d);
        self.domain_ids.insert(key, idx);
        Ok(idx)
    }
}

fn effect_targets(e: &Effect, preds: &mut HashSet<String>, funcs: &mut HashSet<String>) {
    match e {
        Effect::And(es, _) => es.iter().for_each(|e| effect_targets(e, preds, funcs)),
        Effect::Forall(_, e, _) | Effect::When(_, e, _) => effect_targets(e, preds, funcs),
        Effect::Add(a) | Effect::Delete(a, _) => {
            preds.insert(a.predicate.text.clone());
        }
        Effect::Numeric(_, f, _, _) => {
            funcs.insert(f.function.text.clone());
        }
    }
}

fn dur_effect_targets(e: &DurEffect, preds: &mut HashSet<String>, funcs: &mut HashSet<String>) {
    match e {
        DurEffect::And(es, _) => es.iter().for_each(|e| dur_effect_targets(e, preds, funcs)),
        DurEffect::Forall(_, e, _) | DurEffect::When(_, e, _) => {
            dur_effect_targets(e, preds, funcs)
        }
        DurEffect::Timed(_, e, _) => effect_targets(e, preds, funcs),
    }
}

/// Compiles formulas and effects of one place (an action, the goal or the metric).
pub(super) struct Compiler<'w> {
    world: &'w mut World,
    place: String,
    scope: Vec<(String, Slot)>,
    pub slot_domains: Vec<usize>,
    durative: bool,
    metric: bool,
    in_duration: bool,
}

impl<'w> Compiler<'w> {
    pub fn new(world: &'w mut World, place: String) -> Self {
        Compiler {
            world,
            place,
            scope: Vec::new(),
            slot_domains: Vec::new(),
            durative: false,
            metric: false,
            in_duration: false,
        }
    }

    fn bind(&mut self, vars: &[ast::Typed]) -> Result<Vec<QVar>, GroundError> {
        let mut out = Vec::with_capacity(vars.len());
        for v in vars {
            let d = self.world.domain(&v.ty, &self.place)?;
            let slot = self.slot_domains.len();
            self.slot_domains.push(d);
            self.scope.push((v.name.text.clone(), slot));
            out.push((slot, d));
        }
        Ok(out)
    }

    fn unbind(&mut self, n: usize) {
        let keep = self.scope.len().saturating_sub(n);
        self.scope.truncate(keep);
    }

    fn term(&self, t: &Term) -> Result<LTerm, GroundError> {
        match t {
            Term::Var(v) => self
                .scope
                .iter()
                .rev()
                .find(|(n, _)| *n == v.text)
                .map(|(_, s)| LTerm::Var(*s))
                .ok_or_else(|| GroundError::UnknownVariable {
                    place: self.place.clone(),
                    name: v.text.clone(),
                }),
            Term::Const(c) => self.world.object(&c.text, &self.place).map(LTerm::Obj),
        }
    }

    fn terms(&self, ts: &[Term]) -> Result<Vec<LTerm>, GroundError> {
        ts.iter().map(|t| self.term(t)).collect()
    }

    fn atom(&self, a: &ast::Atom) -> Result<(u32, Vec<LTerm>), GroundError> {
        let pred = self
            .world
            .pred(&a.predicate.text, a.args.len(), &self.place)?;
        Ok((pred, self.terms(&a.args)?))
    }

    /// A numeric expression.
    pub fn expr(&self, e: &NumExpr) -> Result<LExpr, GroundError> {
        Ok(match e {
            NumExpr::Number(v, _) => LExpr::Const(*v),
            NumExpr::Fluent(f) => {
                let func = self
                    .world
                    .func(&f.function.text, f.args.len(), &self.place)?;
                LExpr::Func {
                    func,
                    args: self.terms(&f.args)?,
                }
            }
            NumExpr::Duration(_) => {
                if !self.durative {
                    return Err(GroundError::MisplacedDuration {
                        place: self.place.clone(),
                    });
                }
                if self.in_duration {
                    return Err(GroundError::MisplacedDuration {
                        place: format!("{} (duration constraint)", self.place),
                    });
                }
                LExpr::Duration
            }
            NumExpr::TotalTime(_) => {
                if !self.metric {
                    return Err(GroundError::MisplacedTotalTime {
                        place: self.place.clone(),
                    });
                }
                LExpr::TotalTime
            }
            NumExpr::Procedure(p) => {
                return Err(GroundError::Procedure {
                    place: self.place.clone(),
                    procedure: p.text.clone(),
                });
            }
            NumExpr::Op(op, args, _) => {
                let mut parts = args.iter().map(|a| self.expr(a));
                match (op, args.len()) {
                    (ArithOp::Sub, 1) => LExpr::Neg(Box::new(
                        parts.next().transpose()?.unwrap_or(LExpr::Const(0.0)),
                    )),
                    (_, 0) => LExpr::Const(if *op == ArithOp::Mul { 1.0 } else { 0.0 }),
                    (ArithOp::Add | ArithOp::Mul, n) if n > MAX_CHAIN => {
                        // A long sum or product becomes a balanced tree, so evaluation never
                        // recurses deeper than the logarithm of its length.
                        balanced(*op, parts.collect::<Result<Vec<_>, _>>()?)
                    }
                    _ => {
                        let mut acc = parts.next().transpose()?.unwrap_or(LExpr::Const(0.0));
                        for p in parts {
                            acc = LExpr::Bin(*op, Box::new(acc), Box::new(p?));
                        }
                        acc
                    }
                }
            }
        })
    }

    /// A goal description, in negation normal form (`positive` false compiles its negation).
    pub fn condition(&mut self, c: &Condition, positive: bool) -> Result<LFormula, GroundError> {
        Ok(match c {
            Condition::And(cs, _) | Condition::Or(cs, _) => {
                let parts = cs
                    .iter()
                    .map(|c| self.condition(c, positive))
                    .collect::<Result<Vec<_>, _>>()?;
                match (
                    matches!(c, Condition::And(..)) == positive,
                    parts.is_empty(),
                ) {
                    (true, true) => LFormula::True,
                    (true, false) => LFormula::And(parts),
                    (false, true) => LFormula::False,
                    (false, false) => LFormula::Or(parts),
                }
            }
            Condition::Not(c, _) => self.condition(c, !positive)?,
            Condition::Imply(a, b, _) => {
                // a → b is ¬a ∨ b; its negation is a ∧ ¬b.
                let fa = self.condition(a, !positive)?;
                let fb = self.condition(b, positive)?;
                if positive {
                    LFormula::Or(vec![fa, fb])
                } else {
                    LFormula::And(vec![fa, fb])
                }
            }
            Condition::Exists(vars, body, _) | Condition::Forall(vars, body, _) => {
                let qs = self.bind(vars)?;
                let body = self.condition(body, positive);
                self.unbind(vars.len());
                let body = Box::new(body?);
                if matches!(c, Condition::Exists(..)) == positive {
                    LFormula::Exists(qs, body)
                } else {
                    LFormula::Forall(qs, body)
                }
            }
            Condition::Atom(a) => {
                let (pred, args) = self.atom(a)?;
                LFormula::Atom {
                    pred,
                    args,
                    positive,
                }
            }
            Condition::Equal(a, b, _) => {
                if self.is_numeric_name(a) || self.is_numeric_name(b) {
                    let ea = self.expr(&self.term_as_number(a))?;
                    let eb = self.expr(&self.term_as_number(b))?;
                    compare(CompOp::Eq, ea, eb, positive)
                } else {
                    LFormula::Eq {
                        a: self.term(a)?,
                        b: self.term(b)?,
                        positive,
                    }
                }
            }
            Condition::Compare(op, a, b, _) => compare(*op, self.expr(a)?, self.expr(b)?, positive),
        })
    }

    /// Whether `t` names a 0-ary function or a procedure rather than an object (`(= f g)`
    /// written without parentheses).
    fn is_numeric_name(&self, t: &Term) -> bool {
        match t {
            Term::Const(n) => {
                !self.world.object_ids.contains_key(&n.text)
                    && (self.world.processes.contains(&n.text)
                        || self.world.func_ids.contains_key(&n.text))
            }
            Term::Var(_) => false,
        }
    }

    fn term_as_number(&self, t: &Term) -> NumExpr {
        let n = t.name().clone();
        if self.world.processes.contains(&n.text) {
            return NumExpr::Procedure(n);
        }
        let span = n.span;
        NumExpr::Fluent(ast::FluentRef {
            function: n,
            args: Vec::new(),
            span,
        })
    }

    /// The parts of a durative condition at `timing`.
    fn dur_condition(&mut self, c: &DurCondition, timing: Timing) -> Result<LFormula, GroundError> {
        Ok(match c {
            DurCondition::And(cs, _) => LFormula::And(
                cs.iter()
                    .map(|c| self.dur_condition(c, timing))
                    .collect::<Result<_, _>>()?,
            ),
            DurCondition::Forall(vars, body, _) => {
                let qs = self.bind(vars)?;
                let body = self.dur_condition(body, timing);
                self.unbind(vars.len());
                LFormula::Forall(qs, Box::new(body?))
            }
            DurCondition::Timed(t, c, _) => {
                if *t == timing {
                    self.condition(c, true)?
                } else {
                    LFormula::True
                }
            }
        })
    }

    fn dur_condition_parts(&mut self, c: &DurCondition) -> Result<[LFormula; 3], GroundError> {
        Ok([
            self.dur_condition(c, Timing::AtStart)?,
            self.dur_condition(c, Timing::OverAll)?,
            self.dur_condition(c, Timing::AtEnd)?,
        ])
    }

    /// An effect; a `when` inside puts its condition at timed part `when_part`.
    fn effect(&mut self, e: &Effect, when_part: usize) -> Result<LEffect, GroundError> {
        Ok(match e {
            Effect::And(es, _) => LEffect::And(
                es.iter()
                    .map(|e| self.effect(e, when_part))
                    .collect::<Result<_, _>>()?,
            ),
            Effect::Forall(vars, body, _) => {
                let qs = self.bind(vars)?;
                let body = self.effect(body, when_part);
                self.unbind(vars.len());
                LEffect::Forall(qs, Box::new(body?))
            }
            Effect::When(c, body, _) => {
                let c = self.condition(c, true)?;
                let mut parts = [LFormula::True, LFormula::True, LFormula::True];
                if let Some(p) = parts.get_mut(when_part) {
                    *p = c;
                }
                LEffect::When(Box::new(parts), Box::new(self.effect(body, when_part)?))
            }
            Effect::Add(a) => {
                let (pred, args) = self.atom(a)?;
                LEffect::Add { pred, args }
            }
            Effect::Delete(a, _) => {
                let (pred, args) = self.atom(a)?;
                LEffect::Del { pred, args }
            }
            Effect::Numeric(op, f, value, _) => {
                let func = self
                    .world
                    .func(&f.function.text, f.args.len(), &self.place)?;
                LEffect::Num {
                    op: *op,
                    func,
                    args: self.terms(&f.args)?,
                    value: self.expr(value)?,
                }
            }
        })
    }

    /// The parts of a durative effect at `instant`.
    fn dur_effect(&mut self, e: &DurEffect, instant: Instant) -> Result<LEffect, GroundError> {
        Ok(match e {
            DurEffect::And(es, _) => LEffect::And(
                es.iter()
                    .map(|e| self.dur_effect(e, instant))
                    .collect::<Result<_, _>>()?,
            ),
            DurEffect::Forall(vars, body, _) => {
                let qs = self.bind(vars)?;
                let body = self.dur_effect(body, instant);
                self.unbind(vars.len());
                LEffect::Forall(qs, Box::new(body?))
            }
            DurEffect::Timed(i, e, _) => {
                if *i == instant {
                    self.effect(e, if instant == Instant::Start { 0 } else { 2 })?
                } else {
                    LEffect::And(Vec::new())
                }
            }
            DurEffect::When(c, body, _) => {
                let body = self.dur_effect(body, instant)?;
                if body.is_empty() {
                    LEffect::And(Vec::new())
                } else {
                    LEffect::When(Box::new(self.dur_condition_parts(c)?), Box::new(body))
                }
            }
        })
    }
}

/// The longest `+` or `*` chain folded left to right (as written, and as VAL evaluates it);
/// longer ones are balanced.
const MAX_CHAIN: usize = 64;

fn balanced(op: ArithOp, mut parts: Vec<LExpr>) -> LExpr {
    if parts.len() <= 1 {
        return parts
            .pop()
            .unwrap_or(LExpr::Const(if op == ArithOp::Mul { 1.0 } else { 0.0 }));
    }
    let right = parts.split_off(parts.len() / 2);
    LExpr::Bin(
        op,
        Box::new(balanced(op, parts)),
        Box::new(balanced(op, right)),
    )
}

fn compare(op: CompOp, a: LExpr, b: LExpr, positive: bool) -> LFormula {
    if positive {
        return LFormula::Cmp(op, a, b);
    }
    match op {
        CompOp::Lt => LFormula::Cmp(CompOp::Ge, a, b),
        CompOp::Le => LFormula::Cmp(CompOp::Gt, a, b),
        CompOp::Ge => LFormula::Cmp(CompOp::Lt, a, b),
        CompOp::Gt => LFormula::Cmp(CompOp::Le, a, b),
        CompOp::Eq => LFormula::Or(vec![
            LFormula::Cmp(CompOp::Lt, a.clone(), b.clone()),
            LFormula::Cmp(CompOp::Gt, a, b),
        ]),
    }
}

/// Compiles the action schema `def` (the `index`th of the domain) and plans its join.
pub(super) fn compile_schema(
    world: &mut World,
    index: usize,
    def: &ActionDef,
) -> Result<Schema, GroundError> {
    let name: Arc<str> = Arc::from(def.name().as_str());
    let mut c = Compiler::new(world, format!("action `{name}`"));
    let params = c.bind(def.parameters())?;
    let (durative, cond, duration, effects) = match def {
        ActionDef::Instant(a) => {
            let pre = c.condition(&a.precondition, true)?;
            let eff = c.effect(&a.effect, 0)?;
            (
                false,
                [pre, LFormula::True, LFormula::True],
                Vec::new(),
                [eff, LEffect::And(Vec::new())],
            )
        }
        ActionDef::Durative(a) => {
            c.durative = true;
            c.in_duration = true;
            let duration = a
                .duration
                .iter()
                .map(|d| Ok((d.op, c.expr(&d.value)?, d.timing.unwrap_or(Instant::Start))))
                .collect::<Result<Vec<_>, GroundError>>()?;
            c.in_duration = false;
            let cond = c.dur_condition_parts(&a.condition)?;
            let start = c.dur_effect(&a.effect, Instant::Start)?;
            let end = c.dur_effect(&a.effect, Instant::End)?;
            (true, cond, duration, [start, end])
        }
    };
    let slot_domains = c.slot_domains;
    Ok(Schema {
        index,
        name,
        durative,
        params: params.iter().map(|(_, d)| *d).collect(),
        slot_domains,
        cond,
        duration,
        effects,
        rules: Vec::new(),
    })
}

fn top_level<'f>(f: &'f LFormula, out: &mut Vec<&'f LFormula>) {
    match f {
        LFormula::And(fs) => fs.iter().for_each(|f| top_level(f, out)),
        LFormula::True => {}
        _ => out.push(f),
    }
}

fn term_slots(ts: &[LTerm], out: &mut Vec<Slot>) {
    for t in ts {
        if let LTerm::Var(s) = t {
            out.push(*s);
        }
    }
}

fn expr_slots(e: &LExpr, out: &mut Vec<Slot>) {
    match e {
        LExpr::Func { args, .. } => term_slots(args, out),
        LExpr::Neg(e) => expr_slots(e, out),
        LExpr::Bin(_, a, b) => {
            expr_slots(a, out);
            expr_slots(b, out);
        }
        LExpr::Const(_) | LExpr::Duration | LExpr::TotalTime => {}
    }
}

/// Static function terms whose value must be defined for the action to apply: they become
/// join atoms over the table of defined values, so undefined combinations are never built.
fn required_static_funcs(world: &World, e: &LExpr, n_params: usize, out: &mut Vec<JoinAtom>) {
    match e {
        LExpr::Func { func, args } => {
            let is_static = world.funcs.get(*func as usize).is_some_and(|f| !f.fluent);
            let params_only = args
                .iter()
                .all(|t| matches!(t, LTerm::Obj(_)) || matches!(t, LTerm::Var(s) if *s < n_params));
            if is_static && params_only {
                out.push(JoinAtom {
                    rel: world.n_preds() + func,
                    args: args.clone(),
                    fluent: false,
                });
            }
        }
        LExpr::Neg(e) => required_static_funcs(world, e, n_params, out),
        LExpr::Bin(_, a, b) => {
            required_static_funcs(world, a, n_params, out);
            required_static_funcs(world, b, n_params, out);
        }
        LExpr::Const(_) | LExpr::Duration | LExpr::TotalTime => {}
    }
}

fn unconditional_amounts<'e>(e: &'e LEffect, out: &mut Vec<&'e LExpr>) {
    match e {
        LEffect::And(es) => es.iter().for_each(|e| unconditional_amounts(e, out)),
        LEffect::Num { value, .. } => out.push(value),
        _ => {}
    }
}

fn formula_slots(f: &LFormula, out: &mut Vec<Slot>) {
    match f {
        LFormula::True | LFormula::False => {}
        LFormula::Atom { args, .. } => term_slots(args, out),
        LFormula::Eq { a, b, .. } => term_slots(&[*a, *b], out),
        LFormula::Cmp(_, a, b) => {
            expr_slots(a, out);
            expr_slots(b, out);
        }
        LFormula::And(fs) | LFormula::Or(fs) => fs.iter().for_each(|f| formula_slots(f, out)),
        LFormula::Forall(_, b) | LFormula::Exists(_, b) => formula_slots(b, out),
    }
}

fn effect_slots(e: &LEffect, out: &mut Vec<Slot>) {
    match e {
        LEffect::Add { args, .. } | LEffect::Del { args, .. } => term_slots(args, out),
        LEffect::Num { args, value, .. } => {
            term_slots(args, out);
            expr_slots(value, out);
        }
        LEffect::And(es) => es.iter().for_each(|e| effect_slots(e, out)),
        LEffect::Forall(_, b) => effect_slots(b, out),
        LEffect::When(c, b) => {
            c.iter().for_each(|f| formula_slots(f, out));
            effect_slots(b, out);
        }
    }
}

fn added_preds(e: &LEffect, out: &mut HashSet<u32>) {
    match e {
        LEffect::Add { pred, .. } => {
            out.insert(*pred);
        }
        LEffect::Del { .. } | LEffect::Num { .. } => {}
        LEffect::And(es) => es.iter().for_each(|e| added_preds(e, out)),
        LEffect::Forall(_, b) | LEffect::When(_, b) => added_preds(b, out),
    }
}

/// Plans the rules of every schema (see [`plan_rules`]).
pub(super) fn plan_all(world: &World, schemas: &mut [Schema]) {
    // Predicates some durative action's start may add.
    let mut start_added = HashSet::new();
    for s in schemas.iter().filter(|s| s.durative) {
        added_preds(&s.effects[0], &mut start_added);
    }
    for s in schemas {
        plan_rules(world, s, &start_added);
    }
}

fn has_adds(e: &LEffect) -> bool {
    match e {
        LEffect::Add { .. } => true,
        LEffect::Del { .. } | LEffect::Num { .. } => false,
        LEffect::And(es) => es.iter().any(has_adds),
        LEffect::Forall(_, b) | LEffect::When(_, b) => has_adds(b),
    }
}

fn join_slots(j: &JoinAtom) -> Vec<Slot> {
    let mut v = Vec::new();
    term_slots(&j.args, &mut v);
    v
}

/// Builds a rule from its join atoms, the checks it may use and its variables.
fn make_rule(
    kind: RuleKind,
    join: Vec<JoinAtom>,
    checks: &[Check],
    vars: Vec<Slot>,
    check_body: bool,
    n_slots: usize,
) -> Rule {
    // The same atom written twice (say at start and over all) is joined once.
    let mut unique: Vec<JoinAtom> = Vec::new();
    for j in join {
        if !unique.iter().any(|u| u.rel == j.rel && u.args == j.args) {
            unique.push(j);
        }
    }
    let checks: Vec<Check> = checks
        .iter()
        .filter(|c| c.slots.iter().all(|s| vars.contains(s)))
        .cloned()
        .collect();
    let mut by_slot = vec![Vec::new(); n_slots];
    for (i, c) in checks.iter().enumerate() {
        for slot in &c.slots {
            if let Some(v) = by_slot.get_mut(*slot) {
                v.push(i);
            }
        }
    }
    Rule {
        kind,
        join: unique,
        checks,
        checks_by_slot: by_slot,
        vars,
        check_body,
    }
}

/// Chooses the rules of a schema: their join atoms and pruning checks (see `reach`).
///
/// The start rule may also join over-all atoms of predicates no durative action's start adds
/// (`start_added`). Such an atom must hold just after the start, in the state the start's
/// happening leaves. Only the action's own start, or snap actions and TILs happening at the
/// same instant, could have changed it then, and none of those adds it or depends on this
/// start (simultaneous events may not read each other's effects). So it held, or was
/// derivable, before the start.
fn plan_rules(world: &World, s: &mut Schema, start_added: &HashSet<u32>) {
    let RuleParts {
        full_join,
        start_join,
        static_join,
        invariant_join,
        checks,
        start_body,
        full_body,
    } = RuleParts::of(world, s, start_added);
    let mut join = full_join;
    join.extend(static_join.iter().cloned());
    let all_params: Vec<Slot> = (0..s.params.len()).collect();
    let n_slots = s.slot_domains.len();
    let mut rules = vec![make_rule(
        RuleKind::Full,
        join,
        &checks,
        all_params,
        full_body,
        n_slots,
    )];
    if s.durative && has_adds(&s.effects[0]) {
        let start = start_rule(
            s,
            start_join,
            &static_join,
            &invariant_join,
            &checks,
            start_body,
        );
        rules.push(start);
    }
    s.rules = rules;
}

/// A schema's conditions sorted for its rules: the positive atoms each rule joins, the
/// checks, and whether a rule's body has more (see [`plan_rules`]).
#[derive(Default)]
struct RuleParts {
    /// Every positive fluent atom (the full rule).
    full_join: Vec<JoinAtom>,
    /// The positive fluent atoms at start.
    start_join: Vec<JoinAtom>,
    /// The positive static atoms, and the tables of the static functions the amounts need.
    static_join: Vec<JoinAtom>,
    /// The positive fluent atoms over all that no durative action's start adds.
    invariant_join: Vec<JoinAtom>,
    /// Equalities, negative static atoms and comparisons, each with its slots.
    checks: Vec<Check>,
    /// The at-start condition has parts beyond atoms and checks.
    start_body: bool,
    /// Some condition has parts beyond atoms and checks.
    full_body: bool,
}

impl RuleParts {
    /// Sorts every top-level item of `s`'s conditions.
    fn of(world: &World, s: &Schema, start_added: &HashSet<u32>) -> RuleParts {
        let mut parts = RuleParts::default();
        let mut amounts: Vec<&LExpr> = s.duration.iter().map(|(_, e, _)| e).collect();
        for e in &s.effects {
            unconditional_amounts(e, &mut amounts);
        }
        for (timing, f) in s.cond.iter().enumerate() {
            let mut items = Vec::new();
            top_level(f, &mut items);
            for item in items {
                parts.add(world, item, timing, start_added, &mut amounts);
            }
        }
        for e in amounts {
            required_static_funcs(world, e, s.params.len(), &mut parts.static_join);
        }
        for c in &mut parts.checks {
            c.slots.sort_unstable();
            c.slots.dedup();
        }
        parts
    }

    /// One item of the condition at `timing` (0 at start, 1 over all, 2 at end); the sides
    /// of a comparison go to `amounts`.
    fn add<'f>(
        &mut self,
        world: &World,
        item: &'f LFormula,
        timing: usize,
        start_added: &HashSet<u32>,
        amounts: &mut Vec<&'f LExpr>,
    ) {
        match item {
            LFormula::Atom {
                pred,
                args,
                positive: true,
            } => {
                let fluent = world.preds.get(*pred as usize).is_some_and(|p| p.fluent);
                let j = JoinAtom {
                    rel: *pred,
                    args: args.clone(),
                    fluent,
                };
                if !fluent {
                    self.static_join.push(j.clone());
                } else if timing == 0 {
                    self.start_join.push(j.clone());
                } else if timing == 1 && !start_added.contains(pred) {
                    self.invariant_join.push(j.clone());
                }
                self.full_join.push(j);
            }
            LFormula::Atom {
                pred,
                args,
                positive: false,
            } => {
                let fluent = world.preds.get(*pred as usize).is_some_and(|p| p.fluent);
                if !fluent {
                    let mut slots = Vec::new();
                    term_slots(args, &mut slots);
                    self.checks.push(Check {
                        formula: item.clone(),
                        slots,
                    });
                }
            }
            LFormula::Eq { a, b, .. } => {
                let mut slots = Vec::new();
                term_slots(&[*a, *b], &mut slots);
                self.checks.push(Check {
                    formula: item.clone(),
                    slots,
                });
            }
            LFormula::Cmp(_, a, b) => {
                amounts.push(a);
                amounts.push(b);
                let mut slots = Vec::new();
                expr_slots(a, &mut slots);
                expr_slots(b, &mut slots);
                self.checks.push(Check {
                    formula: item.clone(),
                    slots,
                });
            }
            LFormula::False => self.checks.push(Check {
                formula: LFormula::False,
                slots: Vec::new(),
            }),
            _ => {
                self.full_body = true;
                if timing == 0 {
                    self.start_body = true;
                }
            }
        }
    }
}

/// The start rule of durative schema `s`: it binds only the start's own variables (those of
/// its condition and its effects), joined over its atoms at start, narrowed by the static
/// atoms and invariants within those variables that held before the start (see
/// [`plan_rules`]).
fn start_rule(
    s: &Schema,
    start_join: Vec<JoinAtom>,
    static_join: &[JoinAtom],
    invariant_join: &[JoinAtom],
    checks: &[Check],
    start_body: bool,
) -> Rule {
    let n_params = s.params.len();
    let mut vars = Vec::new();
    start_join
        .iter()
        .for_each(|j| term_slots(&j.args, &mut vars));
    formula_slots(&s.cond[0], &mut vars);
    effect_slots(&s.effects[0], &mut vars);
    vars.retain(|v| *v < n_params);
    vars.sort_unstable();
    vars.dedup();
    let mut join = start_join;
    join.extend(
        static_join
            .iter()
            .chain(invariant_join)
            .filter(|j| join_slots(j).iter().all(|v| vars.contains(v)))
            .cloned(),
    );
    make_rule(
        RuleKind::Start,
        join,
        checks,
        vars,
        start_body,
        s.slot_domains.len(),
    )
}

/// The goal, compiled (its quantified variables get slots from 0).
pub(super) fn compile_goal(
    world: &mut World,
    goal: &Condition,
) -> Result<(LFormula, Vec<usize>), GroundError> {
    let mut c = Compiler::new(world, "goal".to_owned());
    let f = c.condition(goal, true)?;
    Ok((f, c.slot_domains))
}

/// The metric expression, compiled.
pub(super) fn compile_metric(world: &mut World, e: &NumExpr) -> Result<LExpr, GroundError> {
    let mut c = Compiler::new(world, "metric".to_owned());
    c.metric = true;
    c.expr(e)
}

/// An arity error naming the predicate or function and where it was used.
fn check_arity(place: &str, name: &str, expected: usize, found: usize) -> Result<(), GroundError> {
    if expected == found {
        return Ok(());
    }
    Err(GroundError::Arity {
        place: place.to_owned(),
        name: name.to_owned(),
        expected,
        found,
    })
}
