//! The state and the evaluation of ground formulas and expressions, as VAL's `State.cpp` and
//! `Proposition.cpp` do it.

use crate::ground::{GCond, GExpr, Id};
use pddl::ast::{ArithOp, AssignOp, CompOp};

/// VAL's fixed slack for numeric comparisons outside invariants (`tooSmall` in
/// `Comparison::evaluateAtPointError`, Proposition.cpp). It does not follow `-t`.
pub const COMPARISON_SLACK: f64 = 0.0001;

/// Why an expression has no value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub(crate) enum EvalError {
    /// A fluent read before it was given a value (VAL's `BadAccessError`).
    #[error("undefined fluent")]
    Undefined(Id),
    /// A division by zero.
    #[error("division by zero")]
    DivisionByZero,
}

/// A world state: which atoms hold, the value of each fluent, and VAL's notion of "now".
#[derive(Clone, Debug)]
pub(crate) struct State {
    pub facts: Vec<bool>,
    pub values: Vec<Option<f64>>,
    /// The time of the happening that produced the state.
    pub time: f64,
    /// What `total-time` means outside durative domains (VAL's `simpleLength`).
    pub total_time_override: Option<f64>,
}

impl State {
    pub(crate) fn new(atoms: usize, fluents: usize) -> Self {
        State {
            facts: vec![false; atoms],
            values: vec![None; fluents],
            time: 0.0,
            total_time_override: None,
        }
    }

    pub(crate) fn holds(&self, a: Id) -> bool {
        self.facts.get(a as usize).copied().unwrap_or(false)
    }

    pub(crate) fn set(&mut self, a: Id, v: bool) {
        if let Some(slot) = self.facts.get_mut(a as usize) {
            *slot = v;
        }
    }

    pub(crate) fn value(&self, f: Id) -> Result<f64, EvalError> {
        self.values
            .get(f as usize)
            .copied()
            .flatten()
            .ok_or(EvalError::Undefined(f))
    }

    /// Applies a numeric update. An undefined fluent counts as 0, as VAL's `State::update`
    /// (which reads `feValue[fe]` through `std::map::operator[]`).
    pub(crate) fn update(&mut self, f: Id, op: AssignOp, amount: f64) {
        if let Some(slot) = self.values.get_mut(f as usize) {
            let old = slot.unwrap_or(0.0);
            *slot = Some(op.apply(old, amount));
        }
    }

    pub(crate) fn eval(&self, e: &GExpr) -> Result<f64, EvalError> {
        Ok(match e {
            GExpr::Num(v) => *v,
            GExpr::Fluent(f) => self.value(*f)?,
            GExpr::TotalTime => self.total_time_override.unwrap_or(self.time),
            GExpr::Op(op, args) => {
                let mut it = args.iter();
                let Some(first) = it.next() else {
                    return Ok(match op {
                        ArithOp::Mul => 1.0,
                        _ => 0.0,
                    });
                };
                let mut acc = self.eval(first)?;
                if args.len() == 1 && *op == ArithOp::Sub {
                    return Ok(-acc);
                }
                for a in it {
                    let v = self.eval(a)?;
                    acc = match op {
                        ArithOp::Add => acc + v,
                        ArithOp::Sub => acc - v,
                        ArithOp::Mul => acc * v,
                        ArithOp::Div => {
                            if v == 0.0 {
                                return Err(EvalError::DivisionByZero);
                            }
                            acc / v
                        }
                    };
                }
                acc
            }
        })
    }

    /// Whether `c` holds.
    pub(crate) fn check(&self, c: &GCond) -> Result<bool, EvalError> {
        Ok(match c {
            GCond::Equal(a, b) => a == b,
            GCond::Atom(a) => self.holds(*a),
            GCond::Not(c) => !self.check(c)?,
            GCond::And(cs) => {
                for c in cs {
                    if !self.check(c)? {
                        return Ok(false);
                    }
                }
                true
            }
            GCond::Or(cs) => {
                for c in cs {
                    if self.check(c)? {
                        return Ok(true);
                    }
                }
                false
            }
            GCond::Imply(a, b) => !self.check(a)? || self.check(b)?,
            GCond::Cmp {
                op,
                lhs,
                rhs,
                exact,
            } => {
                let l = self.eval(lhs)?;
                let r = self.eval(rhs)?;
                compare(*op, l, r, *exact)
            }
        })
    }
}

/// VAL's comparison: exact for invariants (`evaluateAtPoint`), otherwise with a slack of
/// [`COMPARISON_SLACK`] on the difference (`evaluateAtPointError`).
pub(crate) fn compare(op: CompOp, l: f64, r: f64, exact: bool) -> bool {
    if exact {
        return op.holds(l, r);
    }
    let d = l - r;
    let s = COMPARISON_SLACK;
    match op {
        CompOp::Gt => d > -s,
        CompOp::Ge => d >= -s,
        CompOp::Lt => d < s,
        CompOp::Le => d <= s,
        CompOp::Eq => d < s && d > -s,
    }
}

/// Visits every atom and fluent a condition reads.
pub(crate) fn reads(c: &GCond, atoms: &mut Vec<Id>, fluents: &mut Vec<Id>) {
    match c {
        GCond::Equal(..) => {}
        GCond::Atom(a) => atoms.push(*a),
        GCond::Not(c) => reads(c, atoms, fluents),
        GCond::And(cs) | GCond::Or(cs) => cs.iter().for_each(|c| reads(c, atoms, fluents)),
        GCond::Imply(a, b) => {
            reads(a, atoms, fluents);
            reads(b, atoms, fluents);
        }
        GCond::Cmp { lhs, rhs, .. } => {
            expr_reads(lhs, fluents);
            expr_reads(rhs, fluents);
        }
    }
}

/// Visits every fluent an expression reads, left to right.
pub(crate) fn expr_reads(e: &GExpr, fluents: &mut Vec<Id>) {
    match e {
        GExpr::Num(_) | GExpr::TotalTime => {}
        GExpr::Fluent(f) => fluents.push(*f),
        GExpr::Op(_, args) => args.iter().for_each(|a| expr_reads(a, fluents)),
    }
}
