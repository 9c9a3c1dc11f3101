//! The grammar: s-expressions into the [`ast`](crate::ast).
//!
//! Each section and each action is read on its own, so one fault does not hide the next:
//! the parser records a diagnostic, skips the faulty element and goes on, and returns every
//! fault of the file at once. Constructs outside hpom's PDDL subset (derived predicates,
//! continuous effects, preferences, constraints) are rejected as `unsupported: ...` at their
//! location, never ignored.

use crate::ast::*;
use crate::sexp::{self, Sexp};
use crate::span::{Diagnostic, Diagnostics, Span};

/// Parses a domain file.
pub fn parse_domain(text: &str) -> Result<Domain, Diagnostics> {
    parse_domain_warned(text).map(|(d, _)| d)
}

/// Parses a problem file.
pub fn parse_problem(text: &str) -> Result<Problem, Diagnostics> {
    parse_problem_warned(text).map(|(p, _)| p)
}

/// Parses a domain file, also returning the leniencies taken (VAL's readings of what the
/// grammar does not allow, e.g. `?g -goods` for `?g - goods`); `--strict` makes them faults.
pub fn parse_domain_warned(text: &str) -> Result<(Domain, Vec<Diagnostic>), Diagnostics> {
    let mut p = Parser::default();
    let domain = p.domain(text);
    let warnings = std::mem::take(&mut p.warnings);
    p.finish(domain).map(|d| (d, warnings))
}

/// Parses a problem file, also returning the leniencies taken (see [`parse_domain_warned`]).
pub fn parse_problem_warned(text: &str) -> Result<(Problem, Vec<Diagnostic>), Diagnostics> {
    let mut p = Parser::default();
    let problem = p.problem(text);
    let warnings = std::mem::take(&mut p.warnings);
    p.finish(problem).map(|d| (d, warnings))
}

/// A parsed file of either kind.
#[derive(Clone, Debug, PartialEq)]
pub enum PddlFile {
    /// `(define (domain ...) ...)`
    Domain(Domain),
    /// `(define (problem ...) ...)`
    Problem(Problem),
}

/// Parses a file that may be a domain or a problem, telling them apart by the `define` head.
pub fn parse_any(text: &str) -> Result<PddlFile, Diagnostics> {
    let is_problem = sexp::read_all(text)
        .ok()
        .and_then(|top| {
            let items = top.first()?.list()?;
            let head = items.get(1)?.list()?;
            Some(head.first()?.atom()? == "problem")
        })
        .unwrap_or(false);
    if is_problem {
        parse_problem(text).map(PddlFile::Problem)
    } else {
        parse_domain(text).map(PddlFile::Domain)
    }
}

#[derive(Default)]
struct Parser {
    errors: Vec<Diagnostic>,
    /// Leniencies taken.
    warnings: Vec<Diagnostic>,
    /// The domain's `:processes`: a bare name in a numeric position is one of these, or else
    /// a 0-ary function written without parentheses (as VAL accepts).
    processes: std::collections::HashSet<String>,
}

/// Whether `s` is written as a PDDL number (digits, an optional fraction and exponent);
/// `inf`, `nan` and the like, which Rust's `f64` parser takes, are not numbers in PDDL.
fn looks_numeric(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'-' || b[i] == b'+') {
        i += 1;
    }
    let int_start = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let mut digits = i - int_start;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let f = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        digits += i - f;
    }
    if digits == 0 {
        return false;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        if i < b.len() && (b[i] == b'-' || b[i] == b'+') {
            i += 1;
        }
        let e = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == e {
            return false;
        }
    }
    i == b.len()
}

/// Whether `s` may name a function: not a variable, keyword, number or operator (a bare
/// name in a numeric position must print back as `(name)` and read back the same).
fn is_function_name(s: &str) -> bool {
    !(s.starts_with('?')
        || s.starts_with(':')
        || s == "#t"
        || looks_numeric(s)
        || matches!(s, "+" | "-" | "*" | "/"))
}

fn name(text: &str, span: Span) -> Name {
    Name {
        text: text.to_owned(),
        span,
    }
}

impl Parser {
    fn finish<T>(self, value: T) -> Result<T, Diagnostics> {
        if self.errors.is_empty() {
            Ok(value)
        } else {
            Err(Diagnostics(self.errors))
        }
    }

    fn error(&mut self, span: Span, message: impl Into<String>) {
        self.errors.push(Diagnostic::new(span, message));
    }

    fn describe(s: &Sexp) -> String {
        match s {
            Sexp::Atom(a, _) => format!("'{a}'"),
            Sexp::List(items, _) => match items.first().and_then(Sexp::atom) {
                Some(h) => format!("a list starting with '{h}'"),
                None => "a list".into(),
            },
        }
    }

    /// The single `(define ...)` form of a file, its head atom checked to be `kind`.
    fn define<'a>(&mut self, top: &'a [Sexp], kind: &str) -> Option<(Name, &'a [Sexp])> {
        let Some(first) = top.first() else {
            self.error(
                Span::default(),
                format!("expected '(define ({kind} NAME) ...)', found an empty file"),
            );
            return None;
        };
        if let Some(extra) = top.get(1) {
            self.error(
                extra.span(),
                format!(
                    "expected the end of the file after the define form, found {}",
                    Self::describe(extra)
                ),
            );
        }
        let items = match first {
            Sexp::List(items, _) if items.first().and_then(Sexp::atom) == Some("define") => items,
            other => {
                self.error(
                    other.span(),
                    format!(
                        "expected '(define ({kind} NAME) ...)', found {}",
                        Self::describe(other)
                    ),
                );
                return None;
            }
        };
        let head = items.get(1).and_then(Sexp::list);
        match head {
            Some([Sexp::Atom(k, _), Sexp::Atom(n, ns)]) if k == kind => {
                Some((name(n, *ns), &items[2..]))
            }
            _ => {
                let span = items.get(1).map(Sexp::span).unwrap_or(first.span());
                let found = items
                    .get(1)
                    .map(Self::describe)
                    .unwrap_or_else(|| "nothing".into());
                self.error(span, format!("expected '({kind} NAME)', found {found}"));
                None
            }
        }
    }

    fn domain(&mut self, text: &str) -> Domain {
        let top = match sexp::read_all(text) {
            Ok(t) => t,
            Err(d) => {
                self.errors.push(d);
                return Domain::default();
            }
        };
        let mut domain = Domain::default();
        let Some((n, sections)) = self.define(&top, "domain") else {
            return domain;
        };
        domain.name = n;
        for section in sections {
            if let Sexp::List(items, _) = section
                && items.first().and_then(Sexp::atom) == Some(":processes")
            {
                self.processes
                    .extend(items[1..].iter().filter_map(Sexp::atom).map(str::to_owned));
            }
        }
        for section in sections {
            let Some((key, body, span)) = self.section(section) else {
                continue;
            };
            match key {
                ":requirements" => domain.requirements = self.requirements(body),
                ":types" => domain.types = self.typed_list(body, false),
                ":constants" => domain.constants = self.typed_list(body, false),
                ":predicates" => {
                    for p in body {
                        if let Some(sig) = self.signature(p, "predicate") {
                            domain.predicates.push(sig);
                        }
                    }
                }
                ":functions" => domain.functions = self.functions(body),
                ":processes" => {
                    for p in body {
                        match p {
                            Sexp::Atom(a, s) if !a.starts_with('?') && !looks_numeric(a) => {
                                domain.processes.push(name(a, *s))
                            }
                            other => self.error(
                                other.span(),
                                format!(
                                    "expected a procedure name, found {}",
                                    Self::describe(other)
                                ),
                            ),
                        }
                    }
                }
                ":action" => {
                    if let Some(a) = self.action(body, span) {
                        domain.actions.push(ActionDef::Instant(a));
                    }
                }
                ":durative-action" => {
                    if let Some(a) = self.durative_action(body, span) {
                        domain.actions.push(ActionDef::Durative(a));
                    }
                }
                ":derived" => self.error(
                    span,
                    "unsupported: derived predicates (:derived) are outside hpom's PDDL subset",
                ),
                ":constraints" => self.error(
                    span,
                    "unsupported: state trajectory constraints (:constraints, PDDL 3)",
                ),
                ":timeless" => self.error(span, "unsupported: :timeless (PDDL 1.2)"),
                other => self.error(
                    span,
                    format!(
                        "expected a domain section (:requirements, :types, :constants, \
                         :predicates, :functions, :processes, :action, :durative-action), \
                         found '{other}'"
                    ),
                ),
            }
        }
        domain
    }

    fn problem(&mut self, text: &str) -> Problem {
        let top = match sexp::read_all(text) {
            Ok(t) => t,
            Err(d) => {
                self.errors.push(d);
                return Problem::default();
            }
        };
        let mut problem = Problem::default();
        let Some((n, sections)) = self.define(&top, "problem") else {
            return problem;
        };
        problem.name = n;
        let mut saw_domain = false;
        for section in sections {
            let Some((key, body, span)) = self.section(section) else {
                continue;
            };
            match key {
                ":domain" => match body {
                    [Sexp::Atom(d, s)] => {
                        problem.domain = name(d, *s);
                        saw_domain = true;
                    }
                    _ => self.error(span, "expected '(:domain NAME)'"),
                },
                ":requirements" => problem.requirements = self.requirements(body),
                ":objects" => problem.objects = self.typed_list(body, false),
                ":init" => {
                    for e in body {
                        if let Some(i) = self.init_element(e) {
                            problem.init.push(i);
                        }
                    }
                }
                ":goal" => match body {
                    [g] => {
                        if let Some(g) = self.condition(g) {
                            problem.goal = g;
                        }
                    }
                    _ => self.error(span, "expected '(:goal CONDITION)' with one condition"),
                },
                ":metric" => problem.metric = self.metric(body, span),
                ":constraints" => self.error(
                    span,
                    "unsupported: state trajectory constraints (:constraints, PDDL 3)",
                ),
                ":length" => self.error(span, "unsupported: :length (PDDL 1.2)"),
                other => self.error(
                    span,
                    format!(
                        "expected a problem section (:domain, :requirements, :objects, :init, \
                         :goal, :metric), found '{other}'"
                    ),
                ),
            }
        }
        if !saw_domain {
            self.error(problem.name.span, "expected a '(:domain NAME)' section");
        }
        problem
    }

    /// A `(:keyword ...)` section: its keyword, body and span.
    fn section<'a>(&mut self, s: &'a Sexp) -> Option<(&'a str, &'a [Sexp], Span)> {
        match s {
            Sexp::List(items, span) => match items.first() {
                Some(Sexp::Atom(k, _)) if k.starts_with(':') => Some((k, &items[1..], *span)),
                _ => {
                    self.error(
                        *span,
                        format!(
                            "expected a section '(:keyword ...)', found {}",
                            Self::describe(s)
                        ),
                    );
                    None
                }
            },
            Sexp::Atom(a, span) => {
                self.error(
                    *span,
                    format!("expected a section '(:keyword ...)', found '{a}'"),
                );
                None
            }
        }
    }

    fn requirements(&mut self, body: &[Sexp]) -> Vec<RequirementDecl> {
        let mut out = Vec::new();
        for r in body {
            match r {
                Sexp::Atom(a, s) => match Requirement::from_keyword(a) {
                    Some(requirement) => out.push(RequirementDecl {
                        requirement,
                        span: *s,
                    }),
                    None => {
                        let msg = match a.as_str() {
                            ":derived-predicates" => {
                                "unsupported: requirement ':derived-predicates'".to_string()
                            }
                            ":continuous-effects" | ":time" => {
                                format!("unsupported: requirement '{a}' (continuous effects)")
                            }
                            ":preferences" | ":constraints" => {
                                format!("unsupported: requirement '{a}' (PDDL 3)")
                            }
                            _ => format!("unknown requirement '{a}'"),
                        };
                        self.error(*s, msg)
                    }
                },
                other => self.error(
                    other.span(),
                    format!(
                        "expected a requirement keyword, found {}",
                        Self::describe(other)
                    ),
                ),
            }
        }
        out
    }

    /// `a b - t c - (either u v) d`; with `vars`, every name must be a `?variable`.
    fn typed_list(&mut self, items: &[Sexp], vars: bool) -> Vec<Typed> {
        let mut out = Vec::new();
        let mut pending: Vec<Name> = Vec::new();
        let mut i = 0;
        while i < items.len() {
            match &items[i] {
                Sexp::Atom(a, s) if a == "-" => {
                    let ty = match items.get(i + 1) {
                        Some(t) => self.type_spec(t),
                        None => {
                            self.error(*s, "expected a type after '-', found the end of the list");
                            None
                        }
                    };
                    if pending.is_empty() {
                        self.error(*s, "expected names before '-'");
                    }
                    let ty = ty.unwrap_or_else(Type::object);
                    for n in pending.drain(..) {
                        out.push(Typed {
                            name: n,
                            ty: ty.clone(),
                        });
                    }
                    i += 2;
                    continue;
                }
                // `?g -goods`: VAL's lexer reads a hyphen as its own token, so a type glued
                // to it is still a type (IPC 2006 TPP writes `(ready-to-load ?g -goods ...)`).
                Sexp::Atom(a, s)
                    if a.len() > 1
                        && a.starts_with('-')
                        && !pending.is_empty()
                        && !looks_numeric(a) =>
                {
                    let ty = &a[1..];
                    let tspan = Span::new(s.start as usize + 1, s.end as usize);
                    self.warnings.push(Diagnostic::new(
                        *s,
                        format!(
                            "'{a}' read as '- {ty}' (a type glued to its hyphen), as VAL reads it"
                        ),
                    ));
                    let ty = Type::Name(name(ty, tspan));
                    for n in pending.drain(..) {
                        out.push(Typed {
                            name: n,
                            ty: ty.clone(),
                        });
                    }
                }
                Sexp::Atom(a, s) => {
                    if vars {
                        match a.strip_prefix('?') {
                            Some(v) if !v.is_empty() => pending.push(name(v, *s)),
                            _ => {
                                self.error(*s, format!("expected a variable '?name', found '{a}'"))
                            }
                        }
                    } else if a.starts_with('?') || a.starts_with(':') {
                        self.error(*s, format!("expected a name, found '{a}'"));
                    } else {
                        pending.push(name(a, *s));
                    }
                }
                other => self.error(
                    other.span(),
                    format!("expected a name, found {}", Self::describe(other)),
                ),
            }
            i += 1;
        }
        out.extend(pending.into_iter().map(|n| Typed {
            name: n,
            ty: Type::object(),
        }));
        out
    }

    fn type_spec(&mut self, s: &Sexp) -> Option<Type> {
        match s {
            Sexp::Atom(a, sp) if !a.starts_with('?') && a != "-" => Some(Type::Name(name(a, *sp))),
            Sexp::List(items, sp) if items.first().and_then(Sexp::atom) == Some("either") => {
                let mut names = Vec::new();
                for t in &items[1..] {
                    match t {
                        Sexp::Atom(a, ts) if !a.starts_with('?') => names.push(name(a, *ts)),
                        other => self.error(
                            other.span(),
                            format!("expected a type name, found {}", Self::describe(other)),
                        ),
                    }
                }
                if names.is_empty() {
                    self.error(*sp, "expected at least one type in '(either ...)'");
                    return None;
                }
                Some(Type::Either(names))
            }
            other => {
                self.error(
                    other.span(),
                    format!(
                        "expected a type name or '(either ...)', found {}",
                        Self::describe(other)
                    ),
                );
                None
            }
        }
    }

    fn signature(&mut self, s: &Sexp, what: &str) -> Option<Signature> {
        match s {
            Sexp::List(items, span) => match items.first() {
                Some(Sexp::Atom(n, ns)) if !n.starts_with('?') && !n.starts_with(':') => {
                    Some(Signature {
                        name: name(n, *ns),
                        parameters: self.typed_list(&items[1..], true),
                    })
                }
                _ => {
                    self.error(*span, format!("expected '({what}-name ?param ...)'"));
                    None
                }
            },
            other => {
                self.error(
                    other.span(),
                    format!(
                        "expected '({what}-name ?param ...)', found {}",
                        Self::describe(other)
                    ),
                );
                None
            }
        }
    }

    /// `(:functions (f ?x - t) (g) - number ...)`: only numeric functions are supported.
    fn functions(&mut self, body: &[Sexp]) -> Vec<Signature> {
        let mut out = Vec::new();
        let mut i = 0;
        while i < body.len() {
            match &body[i] {
                Sexp::Atom(a, s) if a == "-" => {
                    match body.get(i + 1) {
                        Some(Sexp::Atom(t, _)) if t == "number" => {}
                        Some(other) => self.error(
                            other.span(),
                            format!(
                                "unsupported: function type {} (only 'number' functions)",
                                Self::describe(other)
                            ),
                        ),
                        None => self.error(*s, "expected 'number' after '-'"),
                    }
                    i += 2;
                    continue;
                }
                other => {
                    if let Some(sig) = self.signature(other, "function") {
                        out.push(sig);
                    }
                }
            }
            i += 1;
        }
        out
    }

    /// Reads `:key value` pairs of an action, reporting unknown and repeated keys.
    fn keyed<'a>(
        &mut self,
        body: &'a [Sexp],
        allowed: &[&str],
    ) -> Vec<(&'a str, Span, Option<&'a Sexp>)> {
        let mut out: Vec<(&str, Span, Option<&Sexp>)> = Vec::new();
        let mut i = 0;
        while i < body.len() {
            match &body[i] {
                Sexp::Atom(k, s) if k.starts_with(':') => {
                    if !allowed.contains(&k.as_str()) {
                        self.error(
                            *s,
                            format!("expected one of {}, found '{k}'", allowed.join(", ")),
                        );
                    } else if out.iter().any(|(o, _, _)| o == k) {
                        self.error(*s, format!("'{k}' given twice"));
                    } else {
                        out.push((k, *s, body.get(i + 1)));
                    }
                    i += 2;
                }
                other => {
                    self.error(
                        other.span(),
                        format!(
                            "expected a keyword such as ':parameters', found {}",
                            Self::describe(other)
                        ),
                    );
                    i += 1;
                }
            }
        }
        out
    }

    fn action_name(&mut self, body: &[Sexp], span: Span) -> Option<Name> {
        match body.first() {
            Some(Sexp::Atom(n, s)) if !n.starts_with(':') && !n.starts_with('?') => {
                Some(name(n, *s))
            }
            _ => {
                self.error(span, "expected the action's name after ':action'");
                None
            }
        }
    }

    fn parameters(&mut self, v: Option<&Sexp>, key_span: Span) -> Vec<Typed> {
        match v {
            Some(Sexp::List(items, _)) => self.typed_list(items, true),
            Some(other) => {
                self.error(
                    other.span(),
                    format!(
                        "expected a parameter list '(?x - type ...)', found {}",
                        Self::describe(other)
                    ),
                );
                Vec::new()
            }
            None => {
                self.error(key_span, "expected a parameter list after ':parameters'");
                Vec::new()
            }
        }
    }

    fn action(&mut self, body: &[Sexp], span: Span) -> Option<Action> {
        let name = self.action_name(body, span)?;
        let mut action = Action {
            name,
            parameters: Vec::new(),
            precondition: Condition::truth(),
            effect: Effect::And(Vec::new(), Span::default()),
            span,
        };
        for (key, ks, value) in self.keyed(&body[1..], &[":parameters", ":precondition", ":effect"])
        {
            match key {
                ":parameters" => action.parameters = self.parameters(value, ks),
                ":precondition" => match value {
                    Some(v) => {
                        if let Some(c) = self.condition(v) {
                            action.precondition = c;
                        }
                    }
                    None => self.error(ks, "expected a condition after ':precondition'"),
                },
                _ => match value {
                    Some(v) => {
                        if let Some(e) = self.effect(v) {
                            action.effect = e;
                        }
                    }
                    None => self.error(ks, "expected an effect after ':effect'"),
                },
            }
        }
        Some(action)
    }

    fn durative_action(&mut self, body: &[Sexp], span: Span) -> Option<DurativeAction> {
        let name = self.action_name(body, span)?;
        let mut action = DurativeAction {
            name,
            parameters: Vec::new(),
            duration: Vec::new(),
            condition: DurCondition::And(Vec::new(), Span::default()),
            effect: DurEffect::And(Vec::new(), Span::default()),
            span,
        };
        let mut saw_duration = false;
        for (key, ks, value) in self.keyed(
            &body[1..],
            &[":parameters", ":duration", ":condition", ":effect"],
        ) {
            let Some(v) = value else {
                self.error(ks, format!("expected a value after '{key}'"));
                continue;
            };
            match key {
                ":parameters" => action.parameters = self.parameters(value, ks),
                ":duration" => {
                    saw_duration = true;
                    self.duration_constraints(v, None, &mut action.duration);
                }
                ":condition" => {
                    if let Some(c) = self.dur_condition(v) {
                        action.condition = c;
                    }
                }
                _ => {
                    if let Some(e) = self.dur_effect(v) {
                        action.effect = e;
                    }
                }
            }
        }
        if !saw_duration {
            self.error(
                action.name.span,
                "expected a ':duration' in a durative action",
            );
        }
        Some(action)
    }

    fn duration_constraints(
        &mut self,
        s: &Sexp,
        timing: Option<Instant>,
        out: &mut Vec<DurationConstraint>,
    ) {
        let Sexp::List(items, span) = s else {
            self.error(
                s.span(),
                format!(
                    "expected '(= ?duration VALUE)', found {}",
                    Self::describe(s)
                ),
            );
            return;
        };
        let head = items.first().and_then(Sexp::atom);
        match head {
            None if items.is_empty() => {}
            Some("and") => {
                for c in &items[1..] {
                    self.duration_constraints(c, timing, out);
                }
            }
            Some("at") if items.len() == 3 && timing.is_none() => {
                let t = match items[1].atom() {
                    Some("start") => Instant::Start,
                    Some("end") => Instant::End,
                    _ => {
                        self.error(items[1].span(), "expected 'start' or 'end' after 'at'");
                        return;
                    }
                };
                self.duration_constraints(&items[2], Some(t), out);
            }
            Some(op @ ("=" | "<=" | ">=" | "<" | ">")) => {
                let op = match op {
                    "=" => CompOp::Eq,
                    "<=" => CompOp::Le,
                    ">=" => CompOp::Ge,
                    "<" => CompOp::Lt,
                    _ => CompOp::Gt,
                };
                if items.len() != 3 {
                    self.error(*span, "expected '(op ?duration VALUE)' with two operands");
                    return;
                }
                if items[1].atom() != Some("?duration") {
                    self.error(
                        items[1].span(),
                        format!("expected '?duration', found {}", Self::describe(&items[1])),
                    );
                    return;
                }
                if let Some(value) = self.num_expr(&items[2]) {
                    out.push(DurationConstraint {
                        op,
                        value,
                        timing,
                        span: *span,
                    });
                }
            }
            _ => self.error(
                *span,
                format!(
                    "expected a duration constraint '(= ?duration VALUE)', found {}",
                    Self::describe(s)
                ),
            ),
        }
    }

    fn vars_and_body<'a>(
        &mut self,
        items: &'a [Sexp],
        span: Span,
        what: &str,
    ) -> Option<(Vec<Typed>, &'a Sexp)> {
        match items {
            [_, Sexp::List(vars, _), body] => Some((self.typed_list(vars, true), body)),
            _ => {
                self.error(span, format!("expected '({what} (?x - type ...) BODY)'"));
                None
            }
        }
    }

    fn term(&mut self, s: &Sexp) -> Option<Term> {
        match s {
            Sexp::Atom(a, sp) => match a.strip_prefix('?') {
                Some(v) if !v.is_empty() => Some(Term::Var(name(v, *sp))),
                Some(_) => {
                    self.error(*sp, "expected a variable name after '?'");
                    None
                }
                None => Some(Term::Const(name(a, *sp))),
            },
            other => {
                self.error(
                    other.span(),
                    format!(
                        "expected a variable or an object name, found {} (PDDL 2.1 has no \
                         object-valued functions)",
                        Self::describe(other)
                    ),
                );
                None
            }
        }
    }

    fn terms(&mut self, items: &[Sexp]) -> Option<Vec<Term>> {
        let mut ok = true;
        let mut out = Vec::with_capacity(items.len());
        for s in items {
            match self.term(s) {
                Some(t) => out.push(t),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn atom_of(&mut self, items: &[Sexp], span: Span) -> Option<Atom> {
        match items.first() {
            Some(Sexp::Atom(p, ps)) if !p.starts_with('?') && !p.starts_with(':') => {
                let args = self.terms(&items[1..])?;
                Some(Atom {
                    predicate: name(p, *ps),
                    args,
                    span,
                })
            }
            Some(other) => {
                self.error(
                    other.span(),
                    format!("expected a predicate name, found {}", Self::describe(other)),
                );
                None
            }
            None => {
                self.error(span, "expected a predicate, found '()'");
                None
            }
        }
    }

    fn atom(&mut self, s: &Sexp) -> Option<Atom> {
        match s {
            Sexp::List(items, span) => self.atom_of(items, *span),
            other => {
                self.error(
                    other.span(),
                    format!(
                        "expected an atom '(predicate ...)', found {}",
                        Self::describe(other)
                    ),
                );
                None
            }
        }
    }

    fn condition(&mut self, s: &Sexp) -> Option<Condition> {
        let Sexp::List(items, span) = s else {
            self.error(
                s.span(),
                format!("expected a condition '(...)', found {}", Self::describe(s)),
            );
            return None;
        };
        let span = *span;
        let Some(head) = items.first() else {
            return Some(Condition::And(Vec::new(), span));
        };
        let rest = &items[1..];
        match head.atom() {
            Some("and") | Some("or") => {
                let parts: Vec<_> = rest.iter().filter_map(|c| self.condition(c)).collect();
                if parts.len() != rest.len() {
                    return None;
                }
                Some(if head.atom() == Some("and") {
                    Condition::And(parts, span)
                } else {
                    Condition::Or(parts, span)
                })
            }
            Some("not") => match rest {
                [c] => Some(Condition::Not(Box::new(self.condition(c)?), span)),
                _ => {
                    self.error(span, "expected '(not CONDITION)' with one condition");
                    None
                }
            },
            Some("imply") => match rest {
                [a, b] => {
                    let a = self.condition(a);
                    let b = self.condition(b);
                    Some(Condition::Imply(Box::new(a?), Box::new(b?), span))
                }
                _ => {
                    self.error(span, "expected '(imply CONDITION CONDITION)'");
                    None
                }
            },
            Some(q @ ("exists" | "forall")) => {
                let (vars, body) = self.vars_and_body(items, span, q)?;
                let body = Box::new(self.condition(body)?);
                Some(if q == "exists" {
                    Condition::Exists(vars, body, span)
                } else {
                    Condition::Forall(vars, body, span)
                })
            }
            Some("preference") => {
                self.error(span, "unsupported: preferences (PDDL 3)");
                None
            }
            Some(op @ ("=" | "<" | "<=" | ">" | ">=")) => {
                let [a, b] = rest else {
                    self.error(span, format!("expected '({op} A B)' with two operands"));
                    return None;
                };
                let is_term = |s: &Sexp| matches!(s, Sexp::Atom(x, _) if !looks_numeric(x) && x != "?duration" && x != "total-time");
                if op == "=" && is_term(a) && is_term(b) {
                    let ta = self.term(a);
                    let tb = self.term(b);
                    return Some(Condition::Equal(ta?, tb?, span));
                }
                let op = match op {
                    "=" => CompOp::Eq,
                    "<" => CompOp::Lt,
                    "<=" => CompOp::Le,
                    ">" => CompOp::Gt,
                    _ => CompOp::Ge,
                };
                let ea = self.num_expr(a);
                let eb = self.num_expr(b);
                Some(Condition::Compare(op, ea?, eb?, span))
            }
            _ => self.atom_of(items, span).map(Condition::Atom),
        }
    }

    fn number(&mut self, a: &str, span: Span) -> Option<f64> {
        if !looks_numeric(a) {
            self.error(span, format!("expected a number, found '{a}'"));
            return None;
        }
        match a.parse::<f64>() {
            Ok(v) if v.is_finite() => Some(v),
            _ => {
                self.error(
                    span,
                    format!("number '{a}' is out of range of a 64-bit float"),
                );
                None
            }
        }
    }

    fn num_expr(&mut self, s: &Sexp) -> Option<NumExpr> {
        match s {
            Sexp::Atom(a, sp) => {
                if looks_numeric(a) {
                    return self.number(a, *sp).map(|v| NumExpr::Number(v, *sp));
                }
                match a.as_str() {
                    "?duration" => Some(NumExpr::Duration(*sp)),
                    "total-time" => Some(NumExpr::TotalTime(*sp)),
                    "#t" => {
                        self.error(*sp, "unsupported: continuous effects (#t)");
                        None
                    }
                    _ if a.starts_with('?') => {
                        self.error(
                            *sp,
                            format!(
                                "expected a number, found variable '{a}' (PDDL 2.1 variables \
                                 denote objects)"
                            ),
                        );
                        None
                    }
                    _ if !is_function_name(a) => {
                        self.error(
                            *sp,
                            format!("expected a number or a function term, found '{a}'"),
                        );
                        None
                    }
                    _ if self.processes.contains(a.as_str()) => {
                        Some(NumExpr::Procedure(name(a, *sp)))
                    }
                    _ => Some(NumExpr::Fluent(FluentRef {
                        function: name(a, *sp),
                        args: Vec::new(),
                        span: *sp,
                    })),
                }
            }
            Sexp::List(items, sp) => {
                let Some(head) = items.first() else {
                    self.error(*sp, "expected a numeric expression, found '()'");
                    return None;
                };
                let op = match head.atom() {
                    Some("+") => Some(ArithOp::Add),
                    Some("-") => Some(ArithOp::Sub),
                    Some("*") => Some(ArithOp::Mul),
                    Some("/") => Some(ArithOp::Div),
                    _ => None,
                };
                if let Some(op) = op {
                    let args = &items[1..];
                    let arity_ok = match op {
                        ArithOp::Sub => (1..=2).contains(&args.len()),
                        ArithOp::Div => args.len() == 2,
                        ArithOp::Add | ArithOp::Mul => args.len() >= 2,
                    };
                    if !arity_ok {
                        self.error(
                            *sp,
                            format!(
                                "expected {} operands for '{}', found {}",
                                match op {
                                    ArithOp::Sub => "1 or 2",
                                    ArithOp::Div => "2",
                                    _ => "2 or more",
                                },
                                op.symbol(),
                                args.len()
                            ),
                        );
                        return None;
                    }
                    let parts: Vec<_> = args.iter().filter_map(|a| self.num_expr(a)).collect();
                    if parts.len() != args.len() {
                        return None;
                    }
                    return Some(NumExpr::Op(op, parts, *sp));
                }
                if head.atom() == Some("total-time") && items.len() == 1 {
                    return Some(NumExpr::TotalTime(*sp));
                }
                self.fluent(items, *sp).map(NumExpr::Fluent)
            }
        }
    }

    fn fluent(&mut self, items: &[Sexp], span: Span) -> Option<FluentRef> {
        match items.first() {
            Some(Sexp::Atom(f, fs)) if is_function_name(f) => {
                let args = self.terms(&items[1..])?;
                Some(FluentRef {
                    function: name(f, *fs),
                    args,
                    span,
                })
            }
            _ => {
                self.error(span, "expected a function term '(function ...)'");
                None
            }
        }
    }

    fn effect(&mut self, s: &Sexp) -> Option<Effect> {
        let Sexp::List(items, span) = s else {
            self.error(
                s.span(),
                format!("expected an effect '(...)', found {}", Self::describe(s)),
            );
            return None;
        };
        let span = *span;
        let Some(head) = items.first() else {
            return Some(Effect::And(Vec::new(), span));
        };
        let rest = &items[1..];
        match head.atom() {
            Some("and") => {
                let parts: Vec<_> = rest.iter().filter_map(|e| self.effect(e)).collect();
                (parts.len() == rest.len()).then_some(Effect::And(parts, span))
            }
            Some("forall") => {
                let (vars, body) = self.vars_and_body(items, span, "forall")?;
                Some(Effect::Forall(vars, Box::new(self.effect(body)?), span))
            }
            Some("when") => match rest {
                [c, e] => {
                    let c = self.condition(c);
                    let e = self.effect(e);
                    Some(Effect::When(c?, Box::new(e?), span))
                }
                _ => {
                    self.error(span, "expected '(when CONDITION EFFECT)'");
                    None
                }
            },
            Some("not") => match rest {
                [a] => Some(Effect::Delete(self.atom(a)?, span)),
                _ => {
                    self.error(span, "expected '(not ATOM)' with one atom");
                    None
                }
            },
            Some(op @ ("assign" | "increase" | "decrease" | "scale-up" | "scale-down")) => {
                let op = match op {
                    "assign" => AssignOp::Assign,
                    "increase" => AssignOp::Increase,
                    "decrease" => AssignOp::Decrease,
                    "scale-up" => AssignOp::ScaleUp,
                    _ => AssignOp::ScaleDown,
                };
                let [target, amount] = rest else {
                    self.error(
                        span,
                        format!("expected '({} (function ...) VALUE)'", op.keyword()),
                    );
                    return None;
                };
                let target = match target {
                    Sexp::List(t, ts) => self.fluent(t, *ts),
                    Sexp::Atom(f, fs) if is_function_name(f) => Some(FluentRef {
                        function: name(f, *fs),
                        args: Vec::new(),
                        span: *fs,
                    }),
                    other => {
                        self.error(
                            other.span(),
                            format!(
                                "expected a function term '(function ...)', found {}",
                                Self::describe(other)
                            ),
                        );
                        None
                    }
                };
                if Self::mentions_continuous_time(amount) {
                    self.error(amount.span(), "unsupported: continuous effects (#t)");
                    return None;
                }
                let amount = self.num_expr(amount);
                Some(Effect::Numeric(op, target?, amount?, span))
            }
            Some("at") if rest.len() == 2 && matches!(rest[0].atom(), Some("start" | "end")) => {
                self.error(
                    span,
                    "expected an instantaneous effect, found a timed effect '(at start|end ...)' \
                     (only durative actions have those)",
                );
                None
            }
            _ => self.atom_of(items, span).map(Effect::Add),
        }
    }

    fn mentions_continuous_time(s: &Sexp) -> bool {
        match s {
            Sexp::Atom(a, _) => a == "#t",
            Sexp::List(items, _) => items.iter().any(Self::mentions_continuous_time),
        }
    }

    fn dur_condition(&mut self, s: &Sexp) -> Option<DurCondition> {
        let Sexp::List(items, span) = s else {
            self.error(
                s.span(),
                format!("expected a timed condition, found {}", Self::describe(s)),
            );
            return None;
        };
        let span = *span;
        let Some(head) = items.first() else {
            return Some(DurCondition::And(Vec::new(), span));
        };
        match (head.atom(), items.len()) {
            (Some("and"), _) => {
                let rest = &items[1..];
                let parts: Vec<_> = rest.iter().filter_map(|c| self.dur_condition(c)).collect();
                (parts.len() == rest.len()).then_some(DurCondition::And(parts, span))
            }
            (Some("forall"), _) => {
                let (vars, body) = self.vars_and_body(items, span, "forall")?;
                Some(DurCondition::Forall(
                    vars,
                    Box::new(self.dur_condition(body)?),
                    span,
                ))
            }
            (Some("at"), 3) => {
                let timing = match items[1].atom() {
                    Some("start") => Timing::AtStart,
                    Some("end") => Timing::AtEnd,
                    _ => {
                        self.error(items[1].span(), "expected 'start' or 'end' after 'at'");
                        return None;
                    }
                };
                Some(DurCondition::Timed(
                    timing,
                    self.condition(&items[2])?,
                    span,
                ))
            }
            (Some("over"), 3) => {
                if items[1].atom() != Some("all") {
                    self.error(items[1].span(), "expected 'all' after 'over'");
                    return None;
                }
                Some(DurCondition::Timed(
                    Timing::OverAll,
                    self.condition(&items[2])?,
                    span,
                ))
            }
            (Some("preference"), _) => {
                self.error(span, "unsupported: preferences (PDDL 3)");
                None
            }
            _ => {
                self.error(
                    span,
                    format!(
                        "expected '(at start C)', '(over all C)', '(at end C)', 'and' or \
                         'forall', found {}",
                        Self::describe(s)
                    ),
                );
                None
            }
        }
    }

    fn dur_effect(&mut self, s: &Sexp) -> Option<DurEffect> {
        let Sexp::List(items, span) = s else {
            self.error(
                s.span(),
                format!("expected a timed effect, found {}", Self::describe(s)),
            );
            return None;
        };
        let span = *span;
        let Some(head) = items.first() else {
            return Some(DurEffect::And(Vec::new(), span));
        };
        match (head.atom(), items.len()) {
            (Some("and"), _) => {
                let rest = &items[1..];
                let parts: Vec<_> = rest.iter().filter_map(|c| self.dur_effect(c)).collect();
                (parts.len() == rest.len()).then_some(DurEffect::And(parts, span))
            }
            (Some("forall"), _) => {
                let (vars, body) = self.vars_and_body(items, span, "forall")?;
                Some(DurEffect::Forall(
                    vars,
                    Box::new(self.dur_effect(body)?),
                    span,
                ))
            }
            (Some("when"), 3) => {
                let c = self.dur_condition(&items[1]);
                let e = self.dur_effect(&items[2]);
                Some(DurEffect::When(c?, Box::new(e?), span))
            }
            (Some("at"), 3) => {
                let instant = match items[1].atom() {
                    Some("start") => Instant::Start,
                    Some("end") => Instant::End,
                    _ => {
                        self.error(items[1].span(), "expected 'start' or 'end' after 'at'");
                        return None;
                    }
                };
                Some(DurEffect::Timed(instant, self.effect(&items[2])?, span))
            }
            (Some("increase" | "decrease"), _) if Self::mentions_continuous_time(s) => {
                self.error(span, "unsupported: continuous effects (#t)");
                None
            }
            _ => {
                self.error(
                    span,
                    format!(
                        "expected '(at start E)', '(at end E)', 'and', 'forall' or 'when', \
                         found {}",
                        Self::describe(s)
                    ),
                );
                None
            }
        }
    }

    fn init_element(&mut self, s: &Sexp) -> Option<InitElement> {
        let Sexp::List(items, span) = s else {
            self.error(
                s.span(),
                format!(
                    "expected an initial fact '(...)', found {}",
                    Self::describe(s)
                ),
            );
            return None;
        };
        let span = *span;
        match items.as_slice() {
            [Sexp::Atom(h, _), Sexp::Atom(t, ts), Sexp::List(lit, ls)]
                if h == "at" && looks_numeric(t) =>
            {
                let time = self.number(t, *ts)?;
                let literal = match lit.first().and_then(Sexp::atom) {
                    Some("not") => match &lit[1..] {
                        [a] => Literal {
                            positive: false,
                            atom: self.atom(a)?,
                        },
                        _ => {
                            self.error(*ls, "expected '(not ATOM)'");
                            return None;
                        }
                    },
                    Some("=") => {
                        self.error(
                            *ls,
                            "unsupported: timed numeric values (only literals may be timed)",
                        );
                        return None;
                    }
                    _ => Literal {
                        positive: true,
                        atom: self.atom_of(lit, *ls)?,
                    },
                };
                Some(InitElement::Timed(time, literal, span))
            }
            [Sexp::Atom(h, _), target, value] if h == "=" => {
                let Sexp::List(t, tspan) = target else {
                    self.error(
                        target.span(),
                        format!(
                            "expected a function term '(function ...)', found {}",
                            Self::describe(target)
                        ),
                    );
                    return None;
                };
                let f = self.fluent(t, *tspan);
                let v = match value {
                    Sexp::Atom(a, vs) => self.number(a, *vs),
                    other => {
                        self.error(
                            other.span(),
                            format!("expected a number, found {}", Self::describe(other)),
                        );
                        None
                    }
                };
                Some(InitElement::Value(f?, v?, span))
            }
            [Sexp::Atom(h, _), a] if h == "not" => Some(InitElement::NotAtom(self.atom(a)?, span)),
            _ => self.atom_of(items, span).map(InitElement::Atom),
        }
    }

    fn metric(&mut self, body: &[Sexp], span: Span) -> Option<Metric> {
        let [Sexp::Atom(dir, ds), expr] = body else {
            self.error(span, "expected '(:metric minimize|maximize EXPRESSION)'");
            return None;
        };
        let optimization = match dir.as_str() {
            "minimize" => Optimization::Minimize,
            "maximize" => Optimization::Maximize,
            other => {
                self.error(
                    *ds,
                    format!("expected 'minimize' or 'maximize', found '{other}'"),
                );
                return None;
            }
        };
        if let Sexp::List(items, s) = expr
            && items.first().and_then(Sexp::atom) == Some("is-violated")
        {
            self.error(*s, "unsupported: preferences (is-violated, PDDL 3)");
            return None;
        }
        Some(Metric {
            optimization,
            expr: self.num_expr(expr)?,
            span,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOMAIN: &str = "(define (domain D) (:requirements :typing :durative-actions :fluents)
      (:types rover place - object)
      (:predicates (at ?r - rover ?p - place) (free))
      (:functions (energy ?r - rover))
      (:durative-action move :parameters (?r - rover ?a ?b - place)
        :duration (= ?duration 5)
        :condition (and (at start (at ?r ?a)) (over all (free)) (at start (>= (energy ?r) 8)))
        :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b))
                     (at end (decrease (energy ?r) 8)))))";

    #[test]
    fn reads_a_durative_domain() {
        let d = parse_domain(DOMAIN).unwrap();
        assert_eq!(d.name.text, "d");
        assert_eq!(d.types.len(), 2);
        assert_eq!(d.predicates.len(), 2);
        let ActionDef::Durative(a) = &d.actions[0] else {
            panic!("expected a durative action")
        };
        assert_eq!(a.parameters.len(), 3);
        assert_eq!(a.duration[0].op, CompOp::Eq);
    }

    #[test]
    fn tells_tils_from_the_at_predicate() {
        let p = parse_problem(
            "(define (problem p) (:domain d) (:objects r - rover a - place)
             (:init (at r a) (at 10.5 (free)) (at 20 (not (free))) (= (energy r) 10))
             (:goal (at r a)) (:metric minimize (total-time)))",
        )
        .unwrap();
        assert!(matches!(p.init[0], InitElement::Atom(_)));
        assert!(matches!(p.init[1], InitElement::Timed(t, _, _) if t == 10.5));
        assert!(matches!(&p.init[2], InitElement::Timed(_, l, _) if !l.positive));
        assert!(matches!(p.init[3], InitElement::Value(_, v, _) if v == 10.0));
        assert!(matches!(p.metric.unwrap().expr, NumExpr::TotalTime(_)));
    }

    #[test]
    fn reports_every_fault_with_its_place() {
        let text = "(define (domain d)\n (:requirements :typing :bogus)\n (:derived (p) (q))\n (:action a :parameters (x) :effect (and)))";
        let e = parse_domain(text).unwrap_err();
        let r = e.render("d.pddl", text);
        assert!(
            r.contains("d.pddl:2:25: unknown requirement ':bogus'"),
            "{r}"
        );
        assert!(
            r.contains("d.pddl:3:2: unsupported: derived predicates"),
            "{r}"
        );
        assert!(
            r.contains("d.pddl:4:26: expected a variable '?name', found 'x'"),
            "{r}"
        );
    }

    #[test]
    fn rejects_non_finite_numbers() {
        for bad in ["1e999", "nan", "inf"] {
            let t = format!("(define (problem p) (:domain d) (:init (= (f) {bad})) (:goal (and)))");
            assert!(parse_problem(&t).is_err(), "{bad}");
        }
    }

    #[test]
    fn operators_are_not_function_names() {
        let t = "(define (domain d) (:functions (f)) (:durative-action a :parameters ()
          :duration (= ?duration /) :condition (and) :effect (at end (increase / 1))))";
        let e = parse_domain(t).unwrap_err();
        assert_eq!(e.0.len(), 2, "{e:?}");
    }

    #[test]
    fn rejects_continuous_effects() {
        let t = "(define (domain d) (:durative-action a :parameters () :duration (= ?duration 1)
          :condition (and) :effect (increase (f) (* #t 2))))";
        let e = parse_domain(t).unwrap_err();
        assert!(e.0[0].message.contains("unsupported: continuous"));
    }

    #[test]
    fn a_type_glued_to_its_hyphen_is_read_with_a_warning() {
        let text = "(define (domain d) (:types goods place)
          (:functions (ready ?g -goods ?m - place) (f ?x - place)))";
        let (d, warnings) = parse_domain_warned(text).unwrap();
        assert_eq!(
            d.functions[0].parameters[0].ty,
            Type::Name(Name {
                text: "goods".into(),
                span: Span::default()
            })
        );
        assert_eq!(warnings.len(), 1);
        assert_eq!(
            warnings[0].render("d.pddl", text),
            "d.pddl:2:33: '-goods' read as '- goods' (a type glued to its hyphen), as VAL reads it"
        );
        // Before any name it is no type: still a fault.
        assert!(parse_domain("(define (domain d) (:predicates (p -goods)))").is_err());
    }
}
