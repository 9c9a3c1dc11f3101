//! Semantic checks of a parsed domain and of problems against it.
//!
//! What the grammar cannot see: every predicate, function, type, constant, object and
//! variable used is declared; arities and argument types match the declarations; nothing is
//! declared twice; procedures and `?duration` appear only where they mean something; TILs are
//! not in the past; the problem names its domain. All faults are returned, each at its place
//! and saying what was expected and what was found.
//!
//! Repetitions VAL accepts (a type declared again with another parent, an object listed with
//! two types, a numeric initial value given twice) are read as VAL reads them and reported as
//! *warnings* ([`Report::warnings`]); with `strict` ([`check_domain_report`], `hpom pddl
//! check --strict`) they are errors. [`crate::Objects`] keeps every type of an object.
//!
//! Design: docs/design/pddl-leniency.md (the readings, their VAL sources, the IPC survey)

use crate::ast::*;
use crate::span::{Diagnostic, Span};
use crate::types::{Objects, TypeTree};
use std::collections::{HashMap, HashSet};

/// What the checker found in one file: faults, and what VAL accepts but a careful writer
/// would not write (see the module docs).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Report {
    /// Faults: the file is not well formed.
    pub errors: Vec<Diagnostic>,
    /// Leniencies taken: the file is read as VAL reads it.
    pub warnings: Vec<Diagnostic>,
}

/// Checks a domain on its own, reading what VAL reads (repetitions are not faults).
pub fn check_domain(domain: &Domain) -> Vec<Diagnostic> {
    check_domain_report(domain, false).errors
}

/// Checks a problem against its (already checked) domain, reading what VAL reads.
pub fn check_problem(domain: &Domain, problem: &Problem) -> Vec<Diagnostic> {
    check_problem_report(domain, problem, false).errors
}

/// Checks a domain; with `strict`, the leniencies of the module docs are errors instead of
/// warnings.
pub fn check_domain_report(domain: &Domain, strict: bool) -> Report {
    let mut c = Checker::new(domain, None, strict);
    c.domain();
    Report {
        errors: c.errors,
        warnings: c.warnings,
    }
}

/// Checks a problem against its domain; `strict` as for [`check_domain_report`].
pub fn check_problem_report(domain: &Domain, problem: &Problem, strict: bool) -> Report {
    let mut c = Checker::new(domain, Some(problem), strict);
    c.problem(problem);
    Report {
        errors: c.errors,
        warnings: c.warnings,
    }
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
    warnings: Vec<Diagnostic>,
    /// Whether the leniencies are errors.
    strict: bool,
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
    fn new(domain: &'a Domain, problem: Option<&'a Problem>, strict: bool) -> Self {
        Checker {
            domain,
            types: TypeTree::new(domain),
            objects: Objects::new(domain, problem),
            predicates: first_by_name(&domain.predicates),
            functions: first_by_name(&domain.functions),
            processes: domain.processes.iter().map(|p| p.as_str()).collect(),
            errors: Vec::new(),
            warnings: Vec::new(),
            strict,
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

    /// A leniency VAL takes: an error when strict (with `strict_message`, today's fault),
    /// a warning otherwise.
    fn lenient(&mut self, span: Span, strict_message: String, warning: String) {
        if self.strict {
            self.error(span, strict_message);
        } else {
            self.warnings.push(Diagnostic::new(span, warning));
        }
    }

    /// Names declared more than once with a type (types with their parent, constants and
    /// objects with their type): read as VAL reads them (module docs).
    fn repeated(&mut self, what: &str, items: &[Typed], relation: &str, reading: &str) {
        let mut seen: HashMap<&str, Vec<&Type>> = HashMap::new();
        for t in items {
            let Some(before) = seen.get_mut(t.name.as_str()) else {
                seen.insert(t.name.as_str(), vec![&t.ty]);
                continue;
            };
            let shown: Vec<String> = before.iter().map(|b| type_text(b)).collect();
            let warning = if before.contains(&&t.ty) {
                format!(
                    "{what} '{}' is declared twice with the same {relation} {}",
                    t.name,
                    type_text(&t.ty)
                )
            } else {
                format!(
                    "{what} '{}' is declared again with {relation} {} (before: {}); {reading}",
                    t.name,
                    type_text(&t.ty),
                    shown.join(", ")
                )
            };
            before.push(&t.ty);
            self.lenient(
                t.name.span,
                format!("{what} '{}' is declared twice", t.name),
                warning,
            );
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
        self.repeated(
            "type",
            &d.types,
            "parent",
            "it is a subtype of each, as VAL reads it",
        );
        self.repeated(
            "constant",
            &d.constants,
            "type",
            "it is of each type, as VAL reads it",
        );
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
        self.repeated(
            "object",
            &p.objects,
            "type",
            "it is of each type, as VAL reads it",
        );
        for o in &p.objects {
            self.check_type(&o.ty);
            if let Some(c) = self
                .domain
                .constants
                .iter()
                .find(|c| c.name.text == o.name.text && c.ty != o.ty)
            {
                let message = format!(
                    "object '{}' is a constant of the domain with type {}, here declared {}",
                    o.name,
                    type_text(&c.ty),
                    type_text(&o.ty)
                );
                let warning = format!("{message}; it is of both types, as VAL reads it");
                self.lenient(o.name.span, message, warning);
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
                        let message = format!(
                            "initial value of {} given twice ({old} and {v})",
                            fluent_text(f)
                        );
                        let warning = format!("{message}; the last ({v}) counts, as VAL reads it");
                        self.lenient(*span, message, warning);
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
            let admitted = match arg {
                // A constant listed with several types is of each (VAL).
                Term::Const(c) => self.objects.is_a(&self.types, &c.text, &param.ty),
                Term::Var(_) => self.types.admits(&param.ty, &actual),
            };
            if !admitted {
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
        let r = render(&check_problem_report(&d, &p, true).errors, text);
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

    #[test]
    fn repetitions_are_warnings_unless_strict() {
        let text = "(define (domain d) (:requirements :typing)
          (:types vehicle agent - object rover - vehicle rover - agent place place)
          (:constants base - place base - agent)
          (:predicates (at ?v - vehicle ?p - place) (busy ?a - agent)))";
        let d = parse_domain(text).unwrap();
        let lenient = check_domain_report(&d, false);
        assert!(lenient.errors.is_empty(), "{:?}", lenient.errors);
        let w = render(&lenient.warnings, text);
        for want in [
            "type 'rover' is declared again with parent agent (before: vehicle); it is a subtype of each",
            "type 'place' is declared twice with the same parent object",
            "constant 'base' is declared again with type agent (before: place); it is of each type",
        ] {
            assert!(w.contains(want), "missing {want:?} in\n{w}");
        }
        let strict = check_domain_report(&d, true);
        assert!(strict.warnings.is_empty());
        let e = render(&strict.errors, text);
        assert!(e.contains("type 'rover' is declared twice"), "{e}");
        assert!(e.contains("constant 'base' is declared twice"), "{e}");
        // Both parents hold: a rover is a vehicle and an agent.
        let tree = TypeTree::new(&d);
        assert!(tree.is_subtype("rover", "vehicle") && tree.is_subtype("rover", "agent"));
    }

    #[test]
    fn an_object_listed_with_two_types_is_of_both() {
        let d = parse_domain(
            "(define (domain d) (:types vehicle agent place)
              (:constants hub - place)
              (:predicates (at ?v - vehicle ?p - place) (busy ?a - agent)))",
        )
        .unwrap();
        let text = "(define (problem p) (:domain d) (:objects r1 - vehicle w - place r1 - agent hub - agent)
          (:init (at r1 w) (busy r1) (busy hub) (at r1 hub)) (:goal (busy r1)))";
        let p = parse_problem(text).unwrap();
        let lenient = check_problem_report(&d, &p, false);
        assert!(
            lenient.errors.is_empty(),
            "{:?}",
            render(&lenient.errors, text)
        );
        let w = render(&lenient.warnings, text);
        assert!(
            w.contains("object 'r1' is declared again with type agent (before: vehicle)"),
            "{w}"
        );
        assert!(w.contains("object 'hub' is a constant of the domain with type place, here declared agent; it is of both types"), "{w}");
        let strict = render(&check_problem_report(&d, &p, true).errors, text);
        assert!(strict.contains("object 'r1' is declared twice"), "{strict}");
        // A type it was not given is still refused.
        let bad = parse_problem(
            "(define (problem p) (:domain d) (:objects r1 - vehicle r1 - agent w - place)
              (:init (at w w)) (:goal (busy r1)))",
        )
        .unwrap();
        let e = check_problem_report(&d, &bad, false).errors;
        assert_eq!(e.len(), 1, "{e:?}");
        let objects = Objects::new(&d, Some(&p));
        let agent = Type::Name(Name {
            text: "agent".into(),
            span: Span::default(),
        });
        assert!(objects.is_a(&TypeTree::new(&d), "r1", &agent));
        assert_eq!(objects.names().filter(|n| *n == "r1").count(), 1);
    }

    #[test]
    fn a_repeated_initial_value_keeps_the_last_with_a_warning() {
        let d = parse_domain(DOMAIN).unwrap();
        let text = "(define (problem p) (:domain d) (:objects r - rover)
          (:init (= (energy r) 1) (= (energy r) 2) (= (energy r) 2)) (:goal (and)))";
        let p = parse_problem(text).unwrap();
        let lenient = check_problem_report(&d, &p, false);
        assert!(lenient.errors.is_empty());
        assert_eq!(lenient.warnings.len(), 1);
        assert!(
            lenient.warnings[0]
                .message
                .ends_with("given twice (1 and 2); the last (2) counts, as VAL reads it")
        );
        assert_eq!(check_problem_report(&d, &p, true).errors.len(), 1);
    }
}
