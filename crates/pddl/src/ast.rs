//! The syntax tree of PDDL 2.1 (levels 1–3) with PDDL 2.2 timed initial literals and the
//! HPOM `:processes` extension.
//!
//! The tree is faithful to the source: `and`, `forall` and `when` stay where the author wrote
//! them, so the printer can reproduce a readable file and diagnostics can point at any node.
//! Every name is lower-cased (PDDL is case-insensitive) and carries its [`Span`]; spans never
//! take part in equality, so `parse(print(x)) == x` compares meaning, not layout.

use crate::span::Span;
use std::fmt;

/// A lower-cased PDDL identifier with the place it was written.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Name {
    /// The identifier, lower-cased, without the `?` of a variable.
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

impl Name {
    /// A name with no source location (for generated trees).
    pub fn new(text: impl Into<String>) -> Self {
        Name {
            text: text.into().to_lowercase(),
            span: Span::default(),
        }
    }

    /// The identifier as a string slice.
    pub fn as_str(&self) -> &str {
        &self.text
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// The type of a typed list entry: one type or `(either t1 t2 ...)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Type {
    /// A single named type (`object` when none was written).
    Name(Name),
    /// `(either t1 t2 ...)`: any of the listed types.
    Either(Vec<Name>),
}

impl Type {
    /// The root type `object`, used where a typed list gives no type.
    pub fn object() -> Self {
        Type::Name(Name::new("object"))
    }

    /// The type names this type admits.
    pub fn names(&self) -> &[Name] {
        match self {
            Type::Name(n) => std::slice::from_ref(n),
            Type::Either(ns) => ns,
        }
    }
}

/// A name with its declared type, one entry of a typed list (`a b - t`).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Typed {
    /// The declared name (a type, constant, object or variable).
    pub name: Name,
    /// Its type.
    pub ty: Type,
}

/// A requirement flag such as `:durative-actions`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)]
pub enum Requirement {
    Strips,
    Typing,
    NegativePreconditions,
    DisjunctivePreconditions,
    Equality,
    ExistentialPreconditions,
    UniversalPreconditions,
    QuantifiedPreconditions,
    ConditionalEffects,
    Adl,
    NumericFluents,
    Fluents,
    DurativeActions,
    DurationInequalities,
    TimedInitialLiterals,
    ActionCosts,
}

impl Requirement {
    /// Every supported requirement with its keyword.
    pub const ALL: [(Requirement, &'static str); 16] = [
        (Requirement::Strips, ":strips"),
        (Requirement::Typing, ":typing"),
        (
            Requirement::NegativePreconditions,
            ":negative-preconditions",
        ),
        (
            Requirement::DisjunctivePreconditions,
            ":disjunctive-preconditions",
        ),
        (Requirement::Equality, ":equality"),
        (
            Requirement::ExistentialPreconditions,
            ":existential-preconditions",
        ),
        (
            Requirement::UniversalPreconditions,
            ":universal-preconditions",
        ),
        (
            Requirement::QuantifiedPreconditions,
            ":quantified-preconditions",
        ),
        (Requirement::ConditionalEffects, ":conditional-effects"),
        (Requirement::Adl, ":adl"),
        (Requirement::NumericFluents, ":numeric-fluents"),
        (Requirement::Fluents, ":fluents"),
        (Requirement::DurativeActions, ":durative-actions"),
        (Requirement::DurationInequalities, ":duration-inequalities"),
        (Requirement::TimedInitialLiterals, ":timed-initial-literals"),
        (Requirement::ActionCosts, ":action-costs"),
    ];

    /// The requirement written as `keyword` (lower-case, with the colon).
    pub fn from_keyword(keyword: &str) -> Option<Self> {
        Self::ALL
            .iter()
            .find(|(_, k)| *k == keyword)
            .map(|(r, _)| *r)
    }

    /// The keyword, with its colon.
    pub fn keyword(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(r, _)| *r == self)
            .map(|(_, k)| *k)
            .unwrap_or(":strips")
    }
}

/// A requirement as written, with its location.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RequirementDecl {
    /// Which requirement.
    pub requirement: Requirement,
    /// Where it was written.
    pub span: Span,
}

/// An argument of an atom: a variable (`?x`) or a constant/object name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Term {
    /// `?x`; the name is stored without the `?`.
    Var(Name),
    /// A constant of the domain or an object of the problem.
    Const(Name),
}

impl Term {
    /// The name inside the term.
    pub fn name(&self) -> &Name {
        match self {
            Term::Var(n) | Term::Const(n) => n,
        }
    }
}

/// `(predicate t1 t2 ...)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Atom {
    /// The predicate.
    pub predicate: Name,
    /// Its arguments.
    pub args: Vec<Term>,
    /// The whole atom.
    pub span: Span,
}

/// `(function t1 t2 ...)`: a numeric fluent reference.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct FluentRef {
    /// The function.
    pub function: Name,
    /// Its arguments.
    pub args: Vec<Term>,
    /// The whole reference.
    pub span: Span,
}

/// An arithmetic operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ArithOp {
    /// `+`, n-ary.
    Add,
    /// `-`, binary, or unary negation with one operand.
    Sub,
    /// `*`, n-ary.
    Mul,
    /// `/`, binary.
    Div,
}

impl ArithOp {
    /// The operator's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            ArithOp::Add => "+",
            ArithOp::Sub => "-",
            ArithOp::Mul => "*",
            ArithOp::Div => "/",
        }
    }
}

/// A numeric expression.
#[derive(Clone, Debug, PartialEq)]
pub enum NumExpr {
    /// A literal number.
    Number(f64, Span),
    /// The current value of a numeric fluent.
    Fluent(FluentRef),
    /// `?duration` inside a durative action.
    Duration(Span),
    /// `total-time` or `(total-time)` in a metric.
    TotalTime(Span),
    /// A procedure declared in the domain's `:processes` (HPOM extension, SPEC §3): its value
    /// is computed outside the planner.
    Procedure(Name),
    /// `(op e1 e2 ...)`; `-` with one operand is negation.
    Op(ArithOp, Vec<NumExpr>, Span),
}

impl NumExpr {
    /// Where the expression was written.
    pub fn span(&self) -> Span {
        match self {
            NumExpr::Number(_, s) | NumExpr::Duration(s) | NumExpr::TotalTime(s) => *s,
            NumExpr::Fluent(f) => f.span,
            NumExpr::Procedure(n) => n.span,
            NumExpr::Op(_, _, s) => *s,
        }
    }
}

/// A numeric comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CompOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `=`
    Eq,
    /// `>=`
    Ge,
    /// `>`
    Gt,
}

impl CompOp {
    /// The operator's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            CompOp::Lt => "<",
            CompOp::Le => "<=",
            CompOp::Eq => "=",
            CompOp::Ge => ">=",
            CompOp::Gt => ">",
        }
    }

    /// Whether `a op b` holds (exact comparison of doubles, as VAL does).
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            CompOp::Lt => a < b,
            CompOp::Le => a <= b,
            CompOp::Eq => a == b,
            CompOp::Ge => a >= b,
            CompOp::Gt => a > b,
        }
    }
}

/// A goal description (precondition, goal, or the condition of a `when`).
#[derive(Clone, Debug, PartialEq)]
pub enum Condition {
    /// `(and ...)`; empty is true.
    And(Vec<Condition>, Span),
    /// `(or ...)`; empty is false.
    Or(Vec<Condition>, Span),
    /// `(not c)`.
    Not(Box<Condition>, Span),
    /// `(imply a b)`.
    Imply(Box<Condition>, Box<Condition>, Span),
    /// `(exists (vars) c)`.
    Exists(Vec<Typed>, Box<Condition>, Span),
    /// `(forall (vars) c)`.
    Forall(Vec<Typed>, Box<Condition>, Span),
    /// A predicate atom.
    Atom(Atom),
    /// `(= t1 t2)` between objects (`:equality`).
    Equal(Term, Term, Span),
    /// A numeric comparison.
    Compare(CompOp, NumExpr, NumExpr, Span),
}

impl Condition {
    /// The empty conjunction, which always holds.
    pub fn truth() -> Self {
        Condition::And(Vec::new(), Span::default())
    }

    /// Where the condition was written.
    pub fn span(&self) -> Span {
        match self {
            Condition::And(_, s)
            | Condition::Or(_, s)
            | Condition::Not(_, s)
            | Condition::Imply(_, _, s)
            | Condition::Exists(_, _, s)
            | Condition::Forall(_, _, s)
            | Condition::Equal(_, _, s)
            | Condition::Compare(_, _, _, s) => *s,
            Condition::Atom(a) => a.span,
        }
    }
}

/// How a numeric effect changes its fluent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AssignOp {
    /// `assign`
    Assign,
    /// `increase`
    Increase,
    /// `decrease`
    Decrease,
    /// `scale-up`
    ScaleUp,
    /// `scale-down`
    ScaleDown,
}

impl AssignOp {
    /// The operator's keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            AssignOp::Assign => "assign",
            AssignOp::Increase => "increase",
            AssignOp::Decrease => "decrease",
            AssignOp::ScaleUp => "scale-up",
            AssignOp::ScaleDown => "scale-down",
        }
    }

    /// The new value of a fluent holding `old` when the effect's amount is `amount`.
    pub fn apply(self, old: f64, amount: f64) -> f64 {
        match self {
            AssignOp::Assign => amount,
            AssignOp::Increase => old + amount,
            AssignOp::Decrease => old - amount,
            AssignOp::ScaleUp => old * amount,
            AssignOp::ScaleDown => old / amount,
        }
    }
}

/// An effect of an instantaneous action, or one timed part of a durative action's effect.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    /// `(and ...)`.
    And(Vec<Effect>, Span),
    /// `(forall (vars) e)`.
    Forall(Vec<Typed>, Box<Effect>, Span),
    /// `(when c e)`.
    When(Condition, Box<Effect>, Span),
    /// Makes an atom true.
    Add(Atom),
    /// `(not atom)`: makes an atom false.
    Delete(Atom, Span),
    /// A numeric effect.
    Numeric(AssignOp, FluentRef, NumExpr, Span),
}

impl Effect {
    /// Where the effect was written.
    pub fn span(&self) -> Span {
        match self {
            Effect::And(_, s)
            | Effect::Forall(_, _, s)
            | Effect::When(_, _, s)
            | Effect::Delete(_, s)
            | Effect::Numeric(_, _, _, s) => *s,
            Effect::Add(a) => a.span,
        }
    }
}

/// When a timed condition must hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Timing {
    /// `at start`
    AtStart,
    /// `over all`: on the open interval between start and end.
    OverAll,
    /// `at end`
    AtEnd,
}

/// The end of a durative action an effect belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Instant {
    /// `at start`
    Start,
    /// `at end`
    End,
}

/// The condition of a durative action.
#[derive(Clone, Debug, PartialEq)]
pub enum DurCondition {
    /// `(and ...)`.
    And(Vec<DurCondition>, Span),
    /// `(forall (vars) c)`.
    Forall(Vec<Typed>, Box<DurCondition>, Span),
    /// `(at start c)`, `(over all c)`, `(at end c)`.
    Timed(Timing, Condition, Span),
}

/// The effect of a durative action.
#[derive(Clone, Debug, PartialEq)]
pub enum DurEffect {
    /// `(and ...)`.
    And(Vec<DurEffect>, Span),
    /// `(forall (vars) e)`.
    Forall(Vec<Typed>, Box<DurEffect>, Span),
    /// `(when timed-condition timed-effect)`.
    When(DurCondition, Box<DurEffect>, Span),
    /// `(at start e)` or `(at end e)`.
    Timed(Instant, Effect, Span),
}

/// One duration constraint: `(op ?duration value)`, possibly under `at start`/`at end`.
#[derive(Clone, Debug, PartialEq)]
pub struct DurationConstraint {
    /// `=`, `<=`, `>=`, `<` or `>`.
    pub op: CompOp,
    /// The bound.
    pub value: NumExpr,
    /// When the bound is evaluated: `None` for the usual untimed form (at start).
    pub timing: Option<Instant>,
    /// The whole constraint.
    pub span: Span,
}

/// An instantaneous action (`:action`).
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// Its name.
    pub name: Name,
    /// Its parameters.
    pub parameters: Vec<Typed>,
    /// Its precondition (`(and)` when absent).
    pub precondition: Condition,
    /// Its effect.
    pub effect: Effect,
    /// The whole definition.
    pub span: Span,
}

/// A durative action (`:durative-action`).
#[derive(Clone, Debug, PartialEq)]
pub struct DurativeAction {
    /// Its name.
    pub name: Name,
    /// Its parameters.
    pub parameters: Vec<Typed>,
    /// The conjunction of its duration constraints (empty for `()`).
    pub duration: Vec<DurationConstraint>,
    /// Its condition.
    pub condition: DurCondition,
    /// Its effect.
    pub effect: DurEffect,
    /// The whole definition.
    pub span: Span,
}

/// An action definition of either kind, in the order of the file.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionDef {
    /// `:action`
    Instant(Action),
    /// `:durative-action`
    Durative(DurativeAction),
}

impl ActionDef {
    /// The action's name.
    pub fn name(&self) -> &Name {
        match self {
            ActionDef::Instant(a) => &a.name,
            ActionDef::Durative(a) => &a.name,
        }
    }

    /// The action's parameters.
    pub fn parameters(&self) -> &[Typed] {
        match self {
            ActionDef::Instant(a) => &a.parameters,
            ActionDef::Durative(a) => &a.parameters,
        }
    }

    /// The whole definition's location.
    pub fn span(&self) -> Span {
        match self {
            ActionDef::Instant(a) => a.span,
            ActionDef::Durative(a) => a.span,
        }
    }
}

/// A predicate or function declaration: a name and typed parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Signature {
    /// The declared name.
    pub name: Name,
    /// Its typed parameters.
    pub parameters: Vec<Typed>,
}

/// A domain file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Domain {
    /// `(domain NAME)`.
    pub name: Name,
    /// `(:requirements ...)`.
    pub requirements: Vec<RequirementDecl>,
    /// `(:types ...)`: each type with its parent.
    pub types: Vec<Typed>,
    /// `(:constants ...)`.
    pub constants: Vec<Typed>,
    /// `(:predicates ...)`.
    pub predicates: Vec<Signature>,
    /// `(:functions ...)`; all numeric.
    pub functions: Vec<Signature>,
    /// `(:processes ...)`: HPOM's external computation procedures (SPEC §3).
    pub processes: Vec<Name>,
    /// Actions and durative actions, in file order.
    pub actions: Vec<ActionDef>,
}

impl Domain {
    /// Whether the domain declares `requirement`, counting the ones `:adl`, `:fluents` and
    /// `:quantified-preconditions` imply.
    pub fn has_requirement(&self, requirement: Requirement) -> bool {
        use Requirement as R;
        self.requirements.iter().any(|d| {
            d.requirement == requirement
                || match d.requirement {
                    R::Adl => matches!(
                        requirement,
                        R::Strips
                            | R::Typing
                            | R::NegativePreconditions
                            | R::DisjunctivePreconditions
                            | R::Equality
                            | R::ExistentialPreconditions
                            | R::UniversalPreconditions
                            | R::QuantifiedPreconditions
                            | R::ConditionalEffects
                    ),
                    R::QuantifiedPreconditions => matches!(
                        requirement,
                        R::ExistentialPreconditions | R::UniversalPreconditions
                    ),
                    R::Fluents => requirement == R::NumericFluents,
                    _ => false,
                }
        })
    }

    /// The action named `name`.
    pub fn action(&self, name: &str) -> Option<&ActionDef> {
        self.actions.iter().find(|a| a.name().text == name)
    }
}

/// One element of a problem's `:init`.
#[derive(Clone, Debug, PartialEq)]
pub enum InitElement {
    /// A ground atom that holds initially.
    Atom(Atom),
    /// `(not atom)`: stated false (the closed-world default, but legal to write).
    NotAtom(Atom, Span),
    /// `(= (f a b) value)`: a numeric fluent's initial value.
    Value(FluentRef, f64, Span),
    /// `(at T literal)`: a timed initial literal (PDDL 2.2).
    Timed(f64, Literal, Span),
}

/// A ground literal of a timed initial literal.
#[derive(Clone, Debug, PartialEq)]
pub struct Literal {
    /// `false` for `(not atom)`.
    pub positive: bool,
    /// The atom.
    pub atom: Atom,
}

/// Whether a metric is minimised or maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Optimization {
    /// `minimize`
    Minimize,
    /// `maximize`
    Maximize,
}

/// `(:metric minimize|maximize expr)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    /// The direction.
    pub optimization: Optimization,
    /// The expression.
    pub expr: NumExpr,
    /// The whole metric.
    pub span: Span,
}

/// A problem file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Problem {
    /// `(problem NAME)`.
    pub name: Name,
    /// `(:domain NAME)`.
    pub domain: Name,
    /// `(:requirements ...)`, if any.
    pub requirements: Vec<RequirementDecl>,
    /// `(:objects ...)`.
    pub objects: Vec<Typed>,
    /// `(:init ...)`.
    pub init: Vec<InitElement>,
    /// `(:goal ...)`.
    pub goal: Condition,
    /// `(:metric ...)`, if any.
    pub metric: Option<Metric>,
}

impl Default for Name {
    fn default() -> Self {
        Name::new("")
    }
}

impl Default for Condition {
    fn default() -> Self {
        Condition::truth()
    }
}
