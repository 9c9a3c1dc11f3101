//! Semantic checks of a parsed domain and of problems against it.
//!
//! What the grammar cannot see: every predicate, function, type, constant, object and
//! variable used is declared; arities and argument types match the declarations; nothing is
//! declared twice; procedures and `?duration` appear only where they mean something; TILs are
//! not in the past; the problem names its domain. All faults are returned, each at its place
//! and saying what was expected and what was found.

use crate::ast::*;
use crate::span::{Diagnostic, Span};
use crate::types::{Objects, TypeTree};
use std::collections::{HashMap, HashSet};

/// Checks a domain on its own.
pub fn check_domain(domain: &Domain) -> Vec<Diagnostic> {
    let mut c = Checker::new(domain, None);
    c.domain();
    c.errors
}

/// Checks a problem against its (already checked) domain.
pub fn check_problem(domain: &Domain, problem: &Problem) -> Vec<Diagnostic> {
    let mut c = Checker::new(domain, Some(problem));
    c.problem(problem);
    c.errors
}

/// Where a numeric expression stands, which decides what it may mention.
#[derive(Clone, Copy, PartialEq, Eq)]
enum NumPlace {
    /// A condition: no procedures.
    Condition,
    /// A duration bound or a numeric effect's amount: procedures allowed.
    Computed,
    /// The metric: `total-time` allowed.
    Metric,
}

struct Checker<'a> {
    domain: &'a Domain,
    types: TypeTree,
    objects: Objects,
    predicates: HashMap<&'a str, &'a Signature>,
    functions: HashMap<&'a str, &'a Signature>,
    processes: HashSet<&'a str>,
    errors: Vec<Diagnostic>,
    reported: HashSet<(u32, String)>,
    /// Variables in scope, innermost last.
    scope: Vec<(String, Type)>,
    /// Whether `?duration` may appear.
    in_durative: bool,
}

fn signature_text(s: &Signature) -> String {
    let params: Vec<String> = s
        .parameters
        .iter()
        .map(|p| format!("?{} - {}", p.name, type_text(&p.ty)))
        .collect();
    if params.is_empty() {
        format!("({})", s.name)
    } else {
        format!("({} {})", s.name, params.join(" "))
    }
}

fn type_text(t: &Type) -> String {
    match t {
        Type::Name(n) => n.text.clone(),
        Type::Either(ns) => {
            let v: Vec<&str> = ns.iter().map(|n| n.as_str()).collect();
            format!("(either {})", v.join(" "))
        }
    }
}

impl<'a> Checker<'a> {
    fn new(domain: &'a Domain, problem: Option<&'a Problem>) -> Self {
        Checker {
            domain,
            types: TypeTree::new(domain),
            objects: Objects::new(domain, problem),
            predicates: first_by_name(&domain.predicates),
            functions: first_by_name(&domain.functions),
            processes: domain.processes.iter().map(|p| p.as_str()).collect(),
            errors: Vec::new(),
            reported: HashSet::new(),
            scope: Vec::new(),
            in_durative: false,
        }
    }

    fn error(&mut self, span: Span, message: impl Into<String>) {
        let d = Diagnostic::new(span, message);
        // One type written once for several names (`a b - t`) is one fault, not several.
        if self.reported.insert((d.span.start, d.message.clone())) {
            self.errors.push(d);
        }
    }

    fn duplicates<'n>(&mut self, what: &str, names: impl IntoIterator<Item = &'n Name>) {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for n in names {
            if seen.insert(n.as_str(), n.span).is_some() {
                self.error(n.span, format!("{what} '{n}' is declared twice"));
            }
        }
    }

    fn check_type(&mut self, t: &Type) {
        for n in t.names() {
            if !self.types.contains(&n.text) {
                let known: Vec<&str> = self.domain.types.iter().map(|t| t.name.as_str()).collect();
                let msg = if known.is_empty() {
                    format!("undeclared type '{n}' (the domain declares no :types)")
                } else {
                    format!(
                        "undeclared type '{n}' (declared: object, {})",
                        known.join(", ")
                    )
                };
                self.error(n.span, msg);
            }
        }
    }

    fn domain(&mut self) {
        let d = self.domain;
        self.duplicates("type", d.types.iter().map(|t| &t.name));
        self.duplicates("constant", d.constants.iter().map(|t| &t.name));
        self.duplicates("predicate", d.predicates.iter().map(|p| &p.name));
        self.duplicates("function", d.functions.iter().map(|p| &p.name));
        self.duplicates("procedure", d.processes.iter());
        self.duplicates("action", d.actions.iter().map(ActionDef::name));
        let mut req_seen = HashSet::new();
        for r in &d.requirements {
            if !req_seen.insert(r.requirement) {
                self.error(
                    r.span,
                    format!("requirement '{}' is given twice", r.requirement.keyword()),
                );
            }
        }
        for t in &d.types {
            if t.name.text == "object" && !matches!(&t.ty, Type::Name(n) if n.text == "object") {
                self.error(
                    t.name.span,
                    "type 'object' is the root and cannot have a parent",
                );
            }
            for p in t.ty.names() {
                if p.text != t.name.text
                    && p.text != "object"
                    && self.types.is_subtype(&p.text, &t.name.text)
                {
                    self.error(
                        p.span,
                        format!("type '{}' is its own ancestor (through '{p}')", t.name),
                    );
                }
            }
        }
        for c in &d.constants {
            self.check_type(&c.ty);
        }
        for s in d.predicates.iter().chain(d.functions.iter()) {
            self.duplicates("parameter", s.parameters.iter().map(|p| &p.name));
            for p in &s.parameters {
                self.check_type(&p.ty);
            }
        }
        for p in &d.processes {
            if self.functions.contains_key(p.as_str()) || self.predicates.contains_key(p.as_str()) {
                self.error(
                    p.span,
                    format!("procedure '{p}' has the name of a predicate or function"),
                );
            }
        }
        for a in &d.actions {
            self.duplicates("parameter", a.parameters().iter().map(|p| &p.name));
            for p in a.parameters() {
                self.check_type(&p.ty);
            }
            self.scope = a
                .parameters()
                .iter()
                .map(|p| (p.name.text.clone(), p.ty.clone()))
                .collect();
            match a {
                ActionDef::Instant(a) => {
                    self.in_durative = false;
                    self.condition(&a.precondition);
                    self.effect(&a.effect);
                }
                ActionDef::Durative(a) => {
                    self.in_durative = true;
                    for c in &a.duration {
                        self.num(&c.value, NumPlace::Computed);
                    }
                    self.dur_condition(&a.condition);
                    self.dur_effect(&a.effect);
                }
            }
            self.scope.clear();
        }
    }

    fn problem(&mut self, p: &Problem) {
        if p.domain.text != self.domain.name.text {
            self.error(
                p.domain.span,
                format!(
                    "problem is for domain '{}', but the domain given is '{}'",
                    p.domain, self.domain.name
                ),
            );
        }
        self.duplicates("object", p.objects.iter().map(|o| &o.name));
        for o in &p.objects {
            self.check_type(&o.ty);
            if let Some(c) = self
                .domain
                .constants
                .iter()
                .find(|c| c.name.text == o.name.text)
                && c.ty != o.ty
            {
                self.error(
                    o.name.span,
                    format!(
                        "object '{}' is a constant of the domain with type {}, here declared {}",
                        o.name,
                        type_text(&c.ty),
                        type_text(&o.ty)
                    ),
                );
            }
        }
        let mut values: HashMap<(String, Vec<String>), f64> = HashMap::new();
        for e in &p.init {
            match e {
                InitElement::Atom(a) | InitElement::NotAtom(a, _) => self.atom(a),
                InitElement::Value(f, v, span) => {
                    self.fluent(f);
                    let key = (
                        f.function.text.clone(),
                        f.args.iter().map(|t| t.name().text.clone()).collect(),
                    );
                    if let Some(old) = values.insert(key, *v)
                        && old != *v
                    {
                        self.error(
                            *span,
                            format!(
                                "initial value of {} given twice ({old} and {v})",
                                fluent_text(f)
                            ),
                        );
                    }
                }
                InitElement::Timed(t, l, span) => {
                    if *t < 0.0 {
                        self.error(
                            *span,
                            format!("expected a timed initial literal at time >= 0, found {t}"),
                        );
                    }
                    self.atom(&l.atom);
                }
            }
        }
        self.condition(&p.goal);
        if let Some(m) = &p.metric {
            self.num(&m.expr, NumPlace::Metric);
        }
    }

    fn term_type(&mut self, t: &Term) -> Option<Type> {
        match t {
            Term::Var(v) => match self.scope.iter().rev().find(|(n, _)| *n == v.text) {
                Some((_, ty)) => Some(ty.clone()),
                None => {
                    self.error(v.span, format!("undeclared variable '?{v}' (not a parameter or quantified variable here)"));
                    None
                }
            },
            Term::Const(c) => match self.objects.type_of(&c.text) {
                Some(ty) => Some(ty.clone()),
                None => {
                    self.error(c.span, format!("undeclared constant or object '{c}'"));
                    None
                }
            },
        }
    }

    fn args(&mut self, what: &str, sig: &Signature, args: &[Term], span: Span) {
        if sig.parameters.len() != args.len() {
            self.error(
                span,
                format!(
                    "{what} '{}' takes {} argument(s) {}, found {}",
                    sig.name,
                    sig.parameters.len(),
                    signature_text(sig),
                    args.len()
                ),
            );
            return;
        }
        for (i, (param, arg)) in sig.parameters.iter().zip(args).enumerate() {
            let Some(actual) = self.term_type(arg) else {
                continue;
            };
            if !self.types.admits(&param.ty, &actual) {
                let shown = match arg {
                    Term::Var(v) => format!("?{v}"),
                    Term::Const(c) => c.text.clone(),
                };
                self.error(
                    arg.name().span,
                    format!(
                        "argument {} of '{}' must be of type {}, found '{shown}' of type {}",
                        i + 1,
                        sig.name,
                        type_text(&param.ty),
                        type_text(&actual)
                    ),
                );
            }
        }
    }

    fn atom(&mut self, a: &Atom) {
        match self.predicates.get(a.predicate.as_str()).copied() {
            Some(sig) => self.args("predicate", sig, &a.args, a.span),
            None => {
                self.error(
                    a.predicate.span,
                    format!("undeclared predicate '{}'", a.predicate),
                );
                for t in &a.args {
                    self.term_type(t);
                }
            }
        }
    }

    fn fluent(&mut self, f: &FluentRef) {
        match self.functions.get(f.function.as_str()).copied() {
            Some(sig) => self.args("function", sig, &f.args, f.span),
            None => {
                let msg = if self.predicates.contains_key(f.function.as_str()) {
                    format!("expected a function, found predicate '{}'", f.function)
                } else {
                    format!("undeclared function '{}'", f.function)
                };
                self.error(f.function.span, msg);
            }
        }
    }

    fn with_vars(&mut self, vars: &[Typed], body: impl FnOnce(&mut Self)) {
        self.duplicates("variable", vars.iter().map(|v| &v.name));
        for v in vars {
            self.check_type(&v.ty);
        }
        let depth = self.scope.len();
        self.scope
            .extend(vars.iter().map(|v| (v.name.text.clone(), v.ty.clone())));
        body(self);
        self.scope.truncate(depth);
    }

    fn condition(&mut self, c: &Condition) {
        match c {
            Condition::And(cs, _) | Condition::Or(cs, _) => {
                cs.iter().for_each(|c| self.condition(c))
            }
            Condition::Not(c, _) => self.condition(c),
            Condition::Imply(a, b, _) => {
                self.condition(a);
                self.condition(b);
            }
            Condition::Exists(vs, b, _) | Condition::Forall(vs, b, _) => {
                self.with_vars(vs, |s| s.condition(b))
            }
            Condition::Atom(a) => self.atom(a),
            Condition::Equal(a, b, _) => {
                self.term_type(a);
                self.term_type(b);
            }
            Condition::Compare(_, a, b, _) => {
                self.num(a, NumPlace::Condition);
                self.num(b, NumPlace::Condition);
            }
        }
    }

    fn num(&mut self, e: &NumExpr, place: NumPlace) {
        match e {
            NumExpr::Number(..) => {}
            NumExpr::Fluent(f) => self.fluent(f),
            NumExpr::Duration(s) => {
                if !self.in_durative || place == NumPlace::Metric {
                    self.error(*s, "'?duration' may only appear inside a durative action");
                }
            }
            NumExpr::TotalTime(s) => {
                if place != NumPlace::Metric {
                    self.error(*s, "'total-time' may only appear in a :metric");
                }
            }
            NumExpr::Procedure(n) => {
                if !self.processes.contains(n.as_str()) {
                    self.error(
                        n.span,
                        format!("undeclared procedure '{n}' (declare it in :processes)"),
                    );
                } else if place != NumPlace::Computed {
                    self.error(
                        n.span,
                        format!("procedure '{n}' may only stand for a duration or a numeric effect amount"),
                    );
                }
            }
            NumExpr::Op(_, args, _) => args.iter().for_each(|a| self.num(a, place)),
        }
    }

    fn effect(&mut self, e: &Effect) {
        match e {
            Effect::And(es, _) => es.iter().for_each(|e| self.effect(e)),
            Effect::Forall(vs, b, _) => self.with_vars(vs, |s| s.effect(b)),
            Effect::When(c, e, _) => {
                self.condition(c);
                self.effect(e);
            }
            Effect::Add(a) | Effect::Delete(a, _) => self.atom(a),
            Effect::Numeric(_, f, v, _) => {
                self.fluent(f);
                self.num(v, NumPlace::Computed);
            }
        }
    }

    fn dur_condition(&mut self, c: &DurCondition) {
        match c {
            DurCondition::And(cs, _) => cs.iter().for_each(|c| self.dur_condition(c)),
            DurCondition::Forall(vs, b, _) => self.with_vars(vs, |s| s.dur_condition(b)),
            DurCondition::Timed(_, c, _) => self.condition(c),
        }
    }

    fn dur_effect(&mut self, e: &DurEffect) {
        match e {
            DurEffect::And(es, _) => es.iter().for_each(|e| self.dur_effect(e)),
            DurEffect::Forall(vs, b, _) => self.with_vars(vs, |s| s.dur_effect(b)),
            DurEffect::When(c, e, _) => {
                self.dur_condition(c);
                self.dur_effect(e);
            }
            DurEffect::Timed(_, e, _) => self.effect(e),
        }
    }
}

/// Declarations by name; a duplicate (reported elsewhere) does not replace the first.
fn first_by_name(sigs: &[Signature]) -> HashMap<&str, &Signature> {
    let mut map = HashMap::new();
    for s in sigs {
        map.entry(s.name.as_str()).or_insert(s);
    }
    map
}

fn fluent_text(f: &FluentRef) -> String {
    let args: Vec<&str> = f.args.iter().map(|t| t.name().as_str()).collect();
    if args.is_empty() {
        format!("({})", f.function)
    } else {
        format!("({} {})", f.function, args.join(" "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse_domain, parse_problem};

    const DOMAIN: &str = "(define (domain d) (:requirements :typing :fluents :durative-actions)
      (:types rover place - object)
      (:predicates (at ?r - rover ?p - place))
      (:functions (energy ?r - rover))
      (:processes proc1)
      (:durative-action move :parameters (?r - rover ?a ?b - place)
        :duration (= ?duration proc1)
        :condition (at start (at ?r ?a))
        :effect (and (at end (at ?r ?b)) (at end (decrease (energy ?r) proc1)))))";

    fn render(errors: &[Diagnostic], text: &str) -> String {
        crate::Diagnostics(errors.to_vec()).render("f.pddl", text)
    }

    #[test]
    fn a_well_formed_domain_with_procedures_checks_clean() {
        let d = parse_domain(DOMAIN).unwrap();
        assert_eq!(check_domain(&d), vec![]);
    }

    #[test]
    fn domain_faults_are_all_reported() {
        let text = "(define (domain d) (:types rover place)
          (:predicates (at ?r - rover ?p - place) (at ?x) (p ?x - thing))
          (:functions (energy ?r - rover))
          (:action a :parameters (?r - rover ?p - place)
            :precondition (and (at ?p ?r) (at ?r) (q) (>= (energy ?r) proc) (> (fuel) 1))
            :effect (and (at ?r ?z) (increase (energy ?r) ?duration))))";
        let d = parse_domain(text).unwrap();
        let r = render(&check_domain(&d), text);
        for want in [
            "predicate 'at' is declared twice",
            "undeclared type 'thing'",
            "argument 1 of 'at' must be of type rover, found '?p' of type place",
            "predicate 'at' takes 2 argument(s) (at ?r - rover ?p - place), found 1",
            "undeclared predicate 'q'",
            "undeclared function 'proc'",
            "undeclared function 'fuel'",
            "undeclared variable '?z'",
            "'?duration' may only appear inside a durative action",
        ] {
            assert!(r.contains(want), "missing {want:?} in\n{r}");
        }
    }

    #[test]
    fn procedures_only_where_values_are_computed() {
        let text = DOMAIN.replace(
            ":condition (at start (at ?r ?a))",
            ":condition (at start (>= (energy ?r) proc1))",
        );
        let d = parse_domain(&text).unwrap();
        let r = render(&check_domain(&d), &text);
        assert!(
            r.contains("procedure 'proc1' may only stand for a duration"),
            "{r}"
        );
    }

    #[test]
    fn problem_faults_are_all_reported() {
        let d = parse_domain(DOMAIN).unwrap();
        let text = "(define (problem p) (:domain other) (:objects r r - rover a - place b - thing)
          (:init (at a r) (at -1 (at r a)) (= (energy r) 1) (= (energy r) 2) (at r c))
          (:goal (at r ?x)) (:metric minimize (total-time)))";
        let p = parse_problem(text).unwrap();
        let r = render(&check_problem(&d, &p), text);
        for want in [
            "f.pddl:1:30: problem is for domain 'other', but the domain given is 'd'",
            "object 'r' is declared twice",
            "undeclared type 'thing'",
            "argument 1 of 'at' must be of type rover, found 'a' of type place",
            "expected a timed initial literal at time >= 0, found -1",
            "initial value of (energy r) given twice (1 and 2)",
            "undeclared constant or object 'c'",
            "undeclared variable '?x'",
        ] {
            assert!(r.contains(want), "missing {want:?} in\n{r}");
        }
    }
}
