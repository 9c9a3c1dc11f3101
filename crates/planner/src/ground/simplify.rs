//! Simplification of ground formulas and expressions: constant folding, `true`/`false`
//! propagation, flattening, and substitution of folded facts and numeric variables.

use crate::task::{ArithOp, CompOp, Comparison, Condition, Expr, FactId, Formula, NumId, arith};

/// What a fact stands for after folding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum FactSub {
    True,
    False,
    Keep(FactId),
}

/// What a numeric variable stands for after folding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum NumSub {
    Keep(NumId),
    Const(f64),
    Undefined,
}

/// A constant, with `-0.0` normalised to `0.0`.
fn konst(v: f64) -> Expr {
    Expr::Const(if v == 0.0 { 0.0 } else { v })
}

/// `-e`, folded.
pub(super) fn neg(e: Expr) -> Expr {
    match e {
        Expr::Const(v) => konst(-v),
        Expr::Neg(inner) => *inner,
        e => Expr::Neg(Box::new(e)),
    }
}

/// `a op b`, folded; `None` when both are constants and the result is undefined (division by
/// zero).
pub(super) fn bin(op: ArithOp, a: Expr, b: Expr) -> Option<Expr> {
    Some(match (op, a, b) {
        (op, Expr::Const(x), Expr::Const(y)) => konst(arith(op, x, y)?),
        (ArithOp::Add, Expr::Const(0.0), e)
        | (ArithOp::Add | ArithOp::Sub, e, Expr::Const(0.0)) => e,
        (ArithOp::Sub, Expr::Const(0.0), e) => neg(e),
        (ArithOp::Mul, Expr::Const(1.0), e)
        | (ArithOp::Mul | ArithOp::Div, e, Expr::Const(1.0)) => e,
        (ArithOp::Div, _, Expr::Const(0.0)) => return None,
        (op, a, b) => Expr::Bin(op, Box::new(a), Box::new(b)),
    })
}

/// `a op b` as a formula, decided when both are constants.
pub(super) fn compare(op: CompOp, lhs: Expr, rhs: Expr) -> Formula {
    match (&lhs, &rhs) {
        (Expr::Const(a), Expr::Const(b)) => {
            if op.holds(*a, *b) {
                Formula::True
            } else {
                Formula::False
            }
        }
        _ => Formula::Compare(Comparison { lhs, op, rhs }),
    }
}

/// The conjunction, flattened; literals first (sorted, no repeats), `False` when it contains a
/// literal and its negation.
pub(super) fn and_of(items: Vec<Formula>) -> Formula {
    junction(items, true)
}

/// The disjunction, flattened; `True` when it contains a literal and its negation.
pub(super) fn or_of(items: Vec<Formula>) -> Formula {
    junction(items, false)
}

fn junction(items: Vec<Formula>, conj: bool) -> Formula {
    let (unit, zero) = if conj {
        (Formula::True, Formula::False)
    } else {
        (Formula::False, Formula::True)
    };
    let mut lits: Vec<(FactId, bool)> = Vec::new();
    let mut others: Vec<Formula> = Vec::new();
    let mut todo = items;
    todo.reverse();
    while let Some(f) = todo.pop() {
        match f {
            Formula::True | Formula::False => {
                if f == zero {
                    return zero;
                }
            }
            Formula::And(inner) if conj => todo.extend(inner.into_iter().rev()),
            Formula::Or(inner) if !conj => todo.extend(inner.into_iter().rev()),
            Formula::Lit(a, b) => lits.push((a, b)),
            f => others.push(f),
        }
    }
    lits.sort_unstable();
    lits.dedup();
    if lits.windows(2).any(|w| w[0].0 == w[1].0) {
        return zero;
    }
    let mut out: Vec<Formula> = lits.into_iter().map(|(a, b)| Formula::Lit(a, b)).collect();
    out.extend(others);
    match out.len() {
        0 => unit,
        1 => out.pop().unwrap_or(unit),
        _ => {
            if conj {
                Formula::And(out)
            } else {
                Formula::Or(out)
            }
        }
    }
}

/// `e` with variables substituted; `None` when it reads an undefined value.
pub(super) fn subst_expr(e: &Expr, num: &impl Fn(NumId) -> NumSub) -> Option<Expr> {
    Some(match e {
        Expr::Const(v) => konst(*v),
        Expr::Var(n) => match num(*n) {
            NumSub::Keep(m) => Expr::Var(m),
            NumSub::Const(v) => konst(v),
            NumSub::Undefined => return None,
        },
        Expr::Duration => Expr::Duration,
        Expr::TotalTime => Expr::TotalTime,
        Expr::Neg(e) => neg(subst_expr(e, num)?),
        Expr::Bin(op, a, b) => bin(*op, subst_expr(a, num)?, subst_expr(b, num)?)?,
    })
}

/// `f` with facts and variables substituted, simplified. A comparison that reads an undefined
/// value is false.
pub(super) fn subst_formula(
    f: &Formula,
    fact: &impl Fn(FactId) -> FactSub,
    num: &impl Fn(NumId) -> NumSub,
) -> Formula {
    match f {
        Formula::True => Formula::True,
        Formula::False => Formula::False,
        Formula::Lit(a, positive) => match fact(*a) {
            FactSub::True => bool_formula(*positive),
            FactSub::False => bool_formula(!*positive),
            FactSub::Keep(b) => Formula::Lit(b, *positive),
        },
        Formula::Compare(c) => match (subst_expr(&c.lhs, num), subst_expr(&c.rhs, num)) {
            (Some(a), Some(b)) => compare(c.op, a, b),
            _ => Formula::False,
        },
        Formula::And(fs) | Formula::Or(fs) => {
            let conj = matches!(f, Formula::And(_));
            let mut parts = Vec::with_capacity(fs.len());
            for x in fs {
                let y = subst_formula(x, fact, num);
                match (&y, conj) {
                    (Formula::False, true) => return Formula::False,
                    (Formula::True, false) => return Formula::True,
                    _ => parts.push(y),
                }
            }
            junction(parts, conj)
        }
    }
}

/// `True` or `False`.
pub(super) fn bool_formula(b: bool) -> Formula {
    if b { Formula::True } else { Formula::False }
}

/// The facts a formula requires positively at its top level.
pub(super) fn required_facts(f: &Formula, out: &mut Vec<FactId>) {
    match f {
        Formula::Lit(a, true) => out.push(*a),
        Formula::And(fs) => fs.iter().for_each(|f| required_facts(f, out)),
        _ => {}
    }
}

/// Splits a simplified formula into the fast parts of a [`Condition`].
pub(super) fn split(f: Formula) -> Condition {
    let mut c = Condition::truth();
    let items = match f {
        Formula::False => {
            c.rest = Formula::False;
            return c;
        }
        Formula::And(items) => items,
        f => vec![f],
    };
    let mut rest = Vec::new();
    for item in items {
        match item {
            Formula::Lit(a, true) => c.pos.push(a),
            Formula::Lit(a, false) => c.neg.push(a),
            Formula::Compare(cmp) => c.num.push(cmp),
            Formula::True => {}
            f => rest.push(f),
        }
    }
    c.pos.sort_unstable();
    c.pos.dedup();
    c.neg.sort_unstable();
    c.neg.dedup();
    c.rest = match rest.len() {
        0 => Formula::True,
        1 => rest.pop().unwrap_or(Formula::True),
        _ => Formula::And(rest),
    };
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lit(i: u32, b: bool) -> Formula {
        Formula::Lit(FactId(i), b)
    }

    #[test]
    fn junctions_flatten_fold_and_detect_complements() {
        assert_eq!(and_of(vec![]), Formula::True);
        assert_eq!(or_of(vec![]), Formula::False);
        assert_eq!(and_of(vec![lit(1, true), Formula::True]), lit(1, true));
        assert_eq!(and_of(vec![lit(1, true), lit(1, false)]), Formula::False);
        assert_eq!(or_of(vec![lit(1, true), lit(1, false)]), Formula::True);
        assert_eq!(
            and_of(vec![lit(2, true), and_of(vec![lit(1, true), lit(2, true)])]),
            Formula::And(vec![lit(1, true), lit(2, true)])
        );
        assert_eq!(or_of(vec![Formula::False, lit(3, false)]), lit(3, false));
    }

    #[test]
    fn expressions_fold_constants_and_identities() {
        let x = Expr::Var(NumId(0));
        assert_eq!(bin(ArithOp::Add, konst(2.0), konst(3.0)), Some(konst(5.0)));
        assert_eq!(bin(ArithOp::Div, konst(2.0), konst(0.0)), None);
        assert_eq!(bin(ArithOp::Div, x.clone(), konst(0.0)), None);
        assert_eq!(bin(ArithOp::Mul, konst(1.0), x.clone()), Some(x.clone()));
        assert_eq!(
            bin(ArithOp::Sub, konst(0.0), x.clone()),
            Some(neg(x.clone()))
        );
        assert_eq!(neg(neg(x.clone())), x);
        assert_eq!(neg(konst(0.0)), Expr::Const(0.0));
        let sub = |n: NumId| {
            if n.0 == 0 {
                NumSub::Const(4.0)
            } else {
                NumSub::Undefined
            }
        };
        let e = Expr::Bin(ArithOp::Mul, Box::new(x.clone()), Box::new(konst(2.0)));
        assert_eq!(subst_expr(&e, &sub), Some(konst(8.0)));
        let u = Expr::Bin(
            ArithOp::Mul,
            Box::new(Expr::Var(NumId(1))),
            Box::new(konst(0.0)),
        );
        assert_eq!(subst_expr(&u, &sub), None);
    }

    #[test]
    fn split_separates_literals_comparisons_and_rest() {
        let f = and_of(vec![
            lit(2, true),
            lit(1, false),
            Formula::Compare(Comparison {
                lhs: Expr::Var(NumId(0)),
                op: CompOp::Gt,
                rhs: konst(0.0),
            }),
            or_of(vec![lit(3, true), lit(4, true)]),
        ]);
        let c = split(f);
        assert_eq!(c.pos, vec![FactId(2)]);
        assert_eq!(c.neg, vec![FactId(1)]);
        assert_eq!(c.num.len(), 1);
        assert_eq!(c.rest, Formula::Or(vec![lit(3, true), lit(4, true)]));
        assert!(split(Formula::False).is_false());
    }
}
