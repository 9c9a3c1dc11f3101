//! The canonical printer: a readable, stable rendering of domains and problems.
//!
//! The tree is first turned back into s-expressions, then laid out by one rule: a list that
//! fits in the remaining width stays on one line; otherwise its head (and, for binding forms
//! and timed conditions, its first argument) stays on the opening line and the rest go one per
//! line, indented two spaces. Sections of `define` always break. Parsing the output gives the
//! same tree back (`parse(print(x)) == x`), which the benchmark tests check for every file.

use crate::ast::*;
use std::borrow::Cow;
use std::fmt::Write as _;

const WIDTH: usize = 96;

/// An s-expression being printed, borrowing the tree's names. Lists and groups carry their
/// length on one line, so that laying out a tree measures each node once.
enum Out<'a> {
    Atom(Cow<'a, str>),
    List(Vec<Out<'a>>, usize),
    /// Items printed side by side without parentheses and never broken apart: one group of
    /// a typed list (`a b - t`).
    Group(Vec<Out<'a>>, usize),
}

fn atom<'a>(s: impl Into<Cow<'a, str>>) -> Out<'a> {
    Out::Atom(s.into())
}

/// The items' length on one line, separated by spaces.
fn spaced_len(items: &[Out]) -> usize {
    items.iter().map(flat_len).sum::<usize>() + items.len().saturating_sub(1)
}

fn list(items: Vec<Out<'_>>) -> Out<'_> {
    let n = 2 + spaced_len(&items);
    Out::List(items, n)
}

fn group(items: Vec<Out<'_>>) -> Out<'_> {
    let n = spaced_len(&items);
    Out::Group(items, n)
}

/// Formats a number the way PDDL reads it back exactly: shortest round-trip decimal, never an
/// exponent, never `-0`.
pub fn format_number(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{v}")
}

fn flat(o: &Out, s: &mut String) {
    match o {
        Out::Atom(a) => s.push_str(a),
        Out::Group(items, _) => spaced(items, s),
        Out::List(items, _) => {
            s.push('(');
            spaced(items, s);
            s.push(')');
        }
    }
}

fn spaced(items: &[Out], s: &mut String) {
    for (i, it) in items.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        flat(it, s);
    }
}

fn flat_len(o: &Out) -> usize {
    match o {
        Out::Atom(a) => a.len(),
        Out::List(_, n) | Out::Group(_, n) => *n,
    }
}

/// How many leading items share the opening line when a list breaks.
fn keep_on_head(items: &[Out]) -> usize {
    match items.first() {
        Some(Out::Atom(h)) => match h.as_ref() {
            "forall" | "exists" | "at" | "over" | "when" | "define" => 2,
            ":action" | ":durative-action" | "domain" | "problem" => 2,
            _ => 1,
        },
        _ => 0,
    }
}

fn pretty(o: &Out, indent: usize, force: bool, s: &mut String) {
    let Out::List(items, _) = o else {
        flat(o, s);
        return;
    };
    if !force && indent + flat_len(o) <= WIDTH {
        flat(o, s);
        return;
    }
    let head = keep_on_head(items).min(items.len());
    s.push('(');
    for (i, it) in items[..head].iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        flat(it, s);
    }
    let mut i = head;
    while i < items.len() {
        s.push('\n');
        s.extend(std::iter::repeat_n(' ', indent + 2));
        // Keyword arguments (`:parameters (...)`) stay with their keyword.
        if let Out::Atom(k) = &items[i]
            && k.starts_with(':')
            && i + 1 < items.len()
            && !matches!(&items[i + 1], Out::Atom(n) if n.starts_with(':'))
        {
            s.push_str(k);
            s.push(' ');
            pretty(&items[i + 1], indent + 3 + k.len(), false, s);
            i += 2;
            continue;
        }
        pretty(&items[i], indent + 2, false, s);
        i += 1;
    }
    s.push(')');
}

fn typed_list(items: &[Typed], var: bool) -> Vec<Out<'_>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let ty = &items[i].ty;
        let mut j = i;
        let mut members = Vec::new();
        while j < items.len() && items[j].ty == *ty {
            let n = &items[j].name.text;
            members.push(if var {
                atom(format!("?{n}"))
            } else {
                atom(n.as_str())
            });
            j += 1;
        }
        let is_object = matches!(ty, Type::Name(n) if n.text == "object");
        // An untyped tail must stay last: a later group would otherwise capture it.
        if !is_object || j < items.len() {
            members.push(atom("-"));
            members.push(type_out(ty));
        }
        out.push(group(members));
        i = j;
    }
    out
}

fn type_out(t: &Type) -> Out<'_> {
    match t {
        Type::Name(n) => atom(n.text.as_str()),
        Type::Either(ns) => {
            let mut v = vec![atom("either")];
            v.extend(ns.iter().map(|n| atom(n.text.as_str())));
            list(v)
        }
    }
}

fn term(t: &Term) -> Out<'_> {
    match t {
        Term::Var(n) => atom(format!("?{}", n.text)),
        Term::Const(n) => atom(n.text.as_str()),
    }
}

fn atom_out(a: &Atom) -> Out<'_> {
    let mut v = vec![atom(a.predicate.text.as_str())];
    v.extend(a.args.iter().map(term));
    list(v)
}

fn fluent(f: &FluentRef) -> Out<'_> {
    let mut v = vec![atom(f.function.text.as_str())];
    v.extend(f.args.iter().map(term));
    list(v)
}

fn num(e: &NumExpr) -> Out<'_> {
    match e {
        NumExpr::Number(v, _) => atom(format_number(*v)),
        NumExpr::Fluent(f) => fluent(f),
        NumExpr::Duration(_) => atom("?duration"),
        NumExpr::TotalTime(_) => list(vec![atom("total-time")]),
        NumExpr::Procedure(n) => atom(n.text.as_str()),
        NumExpr::Op(op, args, _) => {
            let mut v = vec![atom(op.symbol())];
            v.extend(args.iter().map(num));
            list(v)
        }
    }
}

fn condition(c: &Condition) -> Out<'_> {
    match c {
        Condition::And(cs, _) => {
            let mut v = vec![atom("and")];
            v.extend(cs.iter().map(condition));
            list(v)
        }
        Condition::Or(cs, _) => {
            let mut v = vec![atom("or")];
            v.extend(cs.iter().map(condition));
            list(v)
        }
        Condition::Not(c, _) => list(vec![atom("not"), condition(c)]),
        Condition::Imply(a, b, _) => list(vec![atom("imply"), condition(a), condition(b)]),
        Condition::Exists(vs, b, _) => list(vec![
            atom("exists"),
            list(typed_list(vs, true)),
            condition(b),
        ]),
        Condition::Forall(vs, b, _) => list(vec![
            atom("forall"),
            list(typed_list(vs, true)),
            condition(b),
        ]),
        Condition::Atom(a) => atom_out(a),
        Condition::Equal(a, b, _) => list(vec![atom("="), term(a), term(b)]),
        Condition::Compare(op, a, b, _) => list(vec![atom(op.symbol()), num(a), num(b)]),
    }
}

fn effect(e: &Effect) -> Out<'_> {
    match e {
        Effect::And(es, _) => {
            let mut v = vec![atom("and")];
            v.extend(es.iter().map(effect));
            list(v)
        }
        Effect::Forall(vs, b, _) => {
            list(vec![atom("forall"), list(typed_list(vs, true)), effect(b)])
        }
        Effect::When(c, e, _) => list(vec![atom("when"), condition(c), effect(e)]),
        Effect::Add(a) => atom_out(a),
        Effect::Delete(a, _) => list(vec![atom("not"), atom_out(a)]),
        Effect::Numeric(op, f, v, _) => list(vec![atom(op.keyword()), fluent(f), num(v)]),
    }
}

fn dur_condition(c: &DurCondition) -> Out<'_> {
    match c {
        DurCondition::And(cs, _) => {
            let mut v = vec![atom("and")];
            v.extend(cs.iter().map(dur_condition));
            list(v)
        }
        DurCondition::Forall(vs, b, _) => list(vec![
            atom("forall"),
            list(typed_list(vs, true)),
            dur_condition(b),
        ]),
        DurCondition::Timed(t, c, _) => {
            let (a, b) = match t {
                Timing::AtStart => ("at", "start"),
                Timing::OverAll => ("over", "all"),
                Timing::AtEnd => ("at", "end"),
            };
            list(vec![atom(a), atom(b), condition(c)])
        }
    }
}

fn instant(i: Instant) -> &'static str {
    match i {
        Instant::Start => "start",
        Instant::End => "end",
    }
}

fn dur_effect(e: &DurEffect) -> Out<'_> {
    match e {
        DurEffect::And(es, _) => {
            let mut v = vec![atom("and")];
            v.extend(es.iter().map(dur_effect));
            list(v)
        }
        DurEffect::Forall(vs, b, _) => list(vec![
            atom("forall"),
            list(typed_list(vs, true)),
            dur_effect(b),
        ]),
        DurEffect::When(c, e, _) => list(vec![atom("when"), dur_condition(c), dur_effect(e)]),
        DurEffect::Timed(i, e, _) => list(vec![atom("at"), atom(instant(*i)), effect(e)]),
    }
}

fn duration(cs: &[DurationConstraint]) -> Out<'_> {
    let one = |c| -> Out<'_> {
        let c: &DurationConstraint = c;
        let inner = list(vec![atom(c.op.symbol()), atom("?duration"), num(&c.value)]);
        match c.timing {
            Some(i) => list(vec![atom("at"), atom(instant(i)), inner]),
            None => inner,
        }
    };
    match cs {
        [] => list(Vec::new()),
        [c] => one(c),
        _ => {
            let mut v = vec![atom("and")];
            v.extend(cs.iter().map(one));
            list(v)
        }
    }
}

fn requirements(rs: &[RequirementDecl]) -> Option<Out<'_>> {
    if rs.is_empty() {
        return None;
    }
    let mut v = vec![atom(":requirements")];
    v.extend(rs.iter().map(|r| atom(r.requirement.keyword())));
    Some(list(v))
}

fn signature(s: &Signature) -> Out<'_> {
    let mut v = vec![atom(s.name.text.as_str())];
    v.extend(typed_list(&s.parameters, true));
    list(v)
}

fn render(define: Out) -> String {
    let Out::List(items, _) = define else {
        return String::new();
    };
    let mut s = String::new();
    s.push('(');
    flat(&items[0], &mut s);
    s.push(' ');
    flat(&items[1], &mut s);
    for it in &items[2..] {
        s.push_str("\n  ");
        let force = matches!(it, Out::List(v, _) if matches!(v.first(), Some(Out::Atom(h)) if h == ":action" || h == ":durative-action" || h == ":predicates" || h == ":init"));
        pretty(it, 2, force, &mut s);
    }
    s.push_str(")\n");
    s
}

/// Prints a domain in canonical form.
pub fn print_domain(d: &Domain) -> String {
    let mut v = vec![
        atom("define"),
        list(vec![atom("domain"), atom(d.name.text.as_str())]),
    ];
    v.extend(requirements(&d.requirements));
    if !d.types.is_empty() {
        let mut t = vec![atom(":types")];
        t.extend(typed_list(&d.types, false));
        v.push(list(t));
    }
    if !d.constants.is_empty() {
        let mut t = vec![atom(":constants")];
        t.extend(typed_list(&d.constants, false));
        v.push(list(t));
    }
    if !d.predicates.is_empty() {
        let mut t = vec![atom(":predicates")];
        t.extend(d.predicates.iter().map(signature));
        v.push(list(t));
    }
    if !d.functions.is_empty() {
        let mut t = vec![atom(":functions")];
        for f in &d.functions {
            t.push(signature(f));
        }
        t.push(atom("-"));
        t.push(atom("number"));
        v.push(list(t));
    }
    if !d.processes.is_empty() {
        let mut t = vec![atom(":processes")];
        t.extend(d.processes.iter().map(|p| atom(p.text.as_str())));
        v.push(list(t));
    }
    for a in &d.actions {
        v.push(match a {
            ActionDef::Instant(a) => list(vec![
                atom(":action"),
                atom(a.name.text.as_str()),
                atom(":parameters"),
                list(typed_list(&a.parameters, true)),
                atom(":precondition"),
                condition(&a.precondition),
                atom(":effect"),
                effect(&a.effect),
            ]),
            ActionDef::Durative(a) => list(vec![
                atom(":durative-action"),
                atom(a.name.text.as_str()),
                atom(":parameters"),
                list(typed_list(&a.parameters, true)),
                atom(":duration"),
                duration(&a.duration),
                atom(":condition"),
                dur_condition(&a.condition),
                atom(":effect"),
                dur_effect(&a.effect),
            ]),
        });
    }
    render(list(v))
}

/// Prints a problem in canonical form.
pub fn print_problem(p: &Problem) -> String {
    let mut v = vec![
        atom("define"),
        list(vec![atom("problem"), atom(p.name.text.as_str())]),
    ];
    v.push(list(vec![atom(":domain"), atom(p.domain.text.as_str())]));
    v.extend(requirements(&p.requirements));
    if !p.objects.is_empty() {
        let mut t = vec![atom(":objects")];
        t.extend(typed_list(&p.objects, false));
        v.push(list(t));
    }
    let mut init = vec![atom(":init")];
    for e in &p.init {
        init.push(match e {
            InitElement::Atom(a) => atom_out(a),
            InitElement::NotAtom(a, _) => list(vec![atom("not"), atom_out(a)]),
            InitElement::Value(f, x, _) => {
                list(vec![atom("="), fluent(f), atom(format_number(*x))])
            }
            InitElement::Timed(t, l, _) => {
                let lit = if l.positive {
                    atom_out(&l.atom)
                } else {
                    list(vec![atom("not"), atom_out(&l.atom)])
                };
                list(vec![atom("at"), atom(format_number(*t)), lit])
            }
        });
    }
    v.push(list(init));
    v.push(list(vec![atom(":goal"), condition(&p.goal)]));
    if let Some(m) = &p.metric {
        let dir = match m.optimization {
            Optimization::Minimize => "minimize",
            Optimization::Maximize => "maximize",
        };
        v.push(list(vec![atom(":metric"), atom(dir), num(&m.expr)]));
    }
    render(list(v))
}

/// Prints one condition on one line (for messages).
pub fn condition_to_string(c: &Condition) -> String {
    let mut s = String::new();
    flat(&condition(c), &mut s);
    s
}

/// Prints one numeric expression on one line (for messages).
pub fn num_expr_to_string(e: &NumExpr) -> String {
    let mut s = String::new();
    flat(&num(e), &mut s);
    s
}

/// Prints one atom on one line, e.g. `(at ?r ?p)`.
pub fn atom_to_string(a: &Atom) -> String {
    let mut s = String::new();
    let _ = write!(s, "({}", a.predicate);
    for t in &a.args {
        s.push(' ');
        flat(&term(t), &mut s);
    }
    s.push(')');
    s
}

#[cfg(test)]
mod tests {
    use crate::{parse_domain, parse_problem};

    #[test]
    fn round_trips_and_stays_readable() {
        let text = "(define (domain d) (:requirements :typing :durative-actions :fluents)
          (:types rover place) (:predicates (at ?r - rover ?p - place))
          (:functions (energy ?r - rover))
          (:durative-action move :parameters (?r - rover ?a ?b - place)
            :duration (and (>= ?duration 1) (<= ?duration (energy ?r)))
            :condition (and (at start (at ?r ?a)) (over all (forall (?q - place) (not (at ?r ?q)))))
            :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b))
                         (when (at end (> (energy ?r) 0)) (at end (decrease (energy ?r) (* 2 ?duration)))))))";
        let d = parse_domain(text).unwrap();
        let printed = super::print_domain(&d);
        assert_eq!(parse_domain(&printed).unwrap(), d, "{printed}");
        assert!(
            printed
                .contains("\n  (:durative-action move\n    :parameters (?r - rover ?a ?b - place)"),
            "{printed}"
        );
        let p = parse_problem("(define (problem p) (:domain d) (:objects r - rover a b) (:init (at 5 (at r a)) (= (energy r) -0.5)) (:goal (at r b)))").unwrap();
        let printed = super::print_problem(&p);
        assert_eq!(parse_problem(&printed).unwrap(), p, "{printed}");
    }
}
