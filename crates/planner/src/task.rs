//! The ground task: what the search works on.
//!
//! Everything is indexed by dense ids so a state can be a bitset of facts plus a vector of
//! `f64` numeric values:
//!
//! - [`FactId`] numbers the *fluent* ground atoms (the ones some action or TIL may change);
//!   atoms that never change were folded into the conditions as `true`/`false`.
//! - [`NumId`] numbers the fluent numeric variables; numeric functions no action changes were
//!   folded into constants.
//! - [`ActionId`] numbers the ground actions.
//!
//! An undefined numeric value (a function with no initial value) is `f64::NAN` in
//! [`Task::init_nums`]; every evaluation helper treats reading it as failure, which matches
//! PDDL's semantics (a condition or effect that reads an undefined value makes the action
//! inapplicable).

use std::fmt::{self, Write as _};

pub use pddl::{ArithOp, AssignOp, CompOp, Instant, Optimization};

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub u32);

        impl $name {
            /// The id as an index into the task's tables.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}

id_type!(
    /// A fluent ground atom: an index into [`Task::facts`].
    FactId
);
id_type!(
    /// A fluent numeric variable: an index into [`Task::nums`] and into a state's values.
    NumId
);
id_type!(
    /// A ground action: an index into [`Task::actions`].
    ActionId
);

/// A ground atom or ground numeric variable: a predicate or function applied to objects.
/// Prints as PDDL, `(at truck1 depot0)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct GroundAtom {
    /// The predicate or function name (lower case).
    pub name: String,
    /// The objects it is applied to.
    pub args: Vec<String>,
}

impl fmt::Display for GroundAtom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_char('(')?;
        f.write_str(&self.name)?;
        for a in &self.args {
            f.write_char(' ')?;
            f.write_str(a)?;
        }
        f.write_char(')')
    }
}

/// A ground numeric expression, simplified: constants are folded, so an expression over
/// static functions only is a single [`Expr::Const`].
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A number.
    Const(f64),
    /// The current value of a fluent numeric variable.
    Var(NumId),
    /// `?duration` of the durative action the expression belongs to.
    Duration,
    /// `total-time`, the makespan (only in the metric).
    TotalTime,
    /// Unary minus.
    Neg(Box<Expr>),
    /// A binary arithmetic operation.
    Bin(ArithOp, Box<Expr>, Box<Expr>),
}

impl Expr {
    /// The value if the expression is a constant.
    #[inline]
    pub fn constant(&self) -> Option<f64> {
        match self {
            Expr::Const(v) => Some(*v),
            _ => None,
        }
    }

    /// Whether the expression reads no variable, `?duration` or `total-time`.
    pub fn is_constant(&self) -> bool {
        matches!(self, Expr::Const(_))
    }

    /// The value in a state with numeric values `nums`, for an action of duration `duration`
    /// (`None` outside durative actions). `None` when it reads an undefined value (NaN),
    /// `?duration` without one, `total-time`, or divides by zero.
    #[inline]
    pub fn eval(&self, nums: &[f64], duration: Option<f64>) -> Option<f64> {
        self.eval_full(nums, duration, None)
    }

    /// The value of a metric expression at the end of a plan of makespan `total_time`.
    pub fn eval_metric(&self, nums: &[f64], total_time: f64) -> Option<f64> {
        self.eval_full(nums, None, Some(total_time))
    }

    fn eval_full(&self, nums: &[f64], duration: Option<f64>, total: Option<f64>) -> Option<f64> {
        let v = match self {
            Expr::Const(v) => *v,
            Expr::Var(n) => *nums.get(n.index())?,
            Expr::Duration => duration?,
            Expr::TotalTime => total?,
            Expr::Neg(e) => -e.eval_full(nums, duration, total)?,
            Expr::Bin(op, a, b) => {
                let a = a.eval_full(nums, duration, total)?;
                let b = b.eval_full(nums, duration, total)?;
                arith(*op, a, b)?
            }
        };
        v.is_finite().then_some(v)
    }

    /// Appends every numeric variable the expression reads to `out` (with repeats).
    pub fn vars(&self, out: &mut Vec<NumId>) {
        match self {
            Expr::Var(n) => out.push(*n),
            Expr::Neg(e) => e.vars(out),
            Expr::Bin(_, a, b) => {
                a.vars(out);
                b.vars(out);
            }
            Expr::Const(_) | Expr::Duration | Expr::TotalTime => {}
        }
    }

    /// Whether the expression reads `?duration`.
    pub fn reads_duration(&self) -> bool {
        match self {
            Expr::Duration => true,
            Expr::Neg(e) => e.reads_duration(),
            Expr::Bin(_, a, b) => a.reads_duration() || b.reads_duration(),
            Expr::Const(_) | Expr::Var(_) | Expr::TotalTime => false,
        }
    }
}

/// `a op b` on finite numbers; `None` for a division by zero or a non-finite result.
#[inline]
pub(crate) fn arith(op: ArithOp, a: f64, b: f64) -> Option<f64> {
    let v = match op {
        ArithOp::Add => a + b,
        ArithOp::Sub => a - b,
        ArithOp::Mul => a * b,
        ArithOp::Div => {
            if b == 0.0 {
                return None;
            }
            a / b
        }
    };
    v.is_finite().then_some(v)
}

/// A numeric comparison `lhs op rhs`.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The left operand.
    pub lhs: Expr,
    /// The operator.
    pub op: CompOp,
    /// The right operand.
    pub rhs: Expr,
}

impl Comparison {
    /// Whether it holds (exactly, as VAL compares); false if either side is undefined.
    #[inline]
    pub fn holds(&self, nums: &[f64], duration: Option<f64>) -> bool {
        match (self.lhs.eval(nums, duration), self.rhs.eval(nums, duration)) {
            (Some(a), Some(b)) => self.op.holds(a, b),
            _ => false,
        }
    }
}

/// A ground formula in negation normal form: negation only on facts; numeric comparisons
/// under a negation were rewritten with the opposite operator. Quantifiers were expanded over
/// the objects, `imply` rewritten as `or`.
#[derive(Clone, Debug, PartialEq)]
pub enum Formula {
    /// Always holds.
    True,
    /// Never holds.
    False,
    /// A fact (`true`) or its negation (`false`).
    Lit(FactId, bool),
    /// A numeric comparison.
    Compare(Comparison),
    /// All of them.
    And(Vec<Formula>),
    /// Any of them.
    Or(Vec<Formula>),
}

impl Formula {
    /// Whether the formula holds where `fact` tells which facts are true.
    pub fn holds<F: Fn(FactId) -> bool>(
        &self,
        fact: &F,
        nums: &[f64],
        duration: Option<f64>,
    ) -> bool {
        match self {
            Formula::True => true,
            Formula::False => false,
            Formula::Lit(f, positive) => fact(*f) == *positive,
            Formula::Compare(c) => c.holds(nums, duration),
            Formula::And(fs) => fs.iter().all(|f| f.holds(fact, nums, duration)),
            Formula::Or(fs) => fs.iter().any(|f| f.holds(fact, nums, duration)),
        }
    }

    /// Appends every fact the formula mentions (either sign) to `out`.
    pub fn facts(&self, out: &mut Vec<FactId>) {
        match self {
            Formula::Lit(f, _) => out.push(*f),
            Formula::And(fs) | Formula::Or(fs) => fs.iter().for_each(|f| f.facts(out)),
            Formula::True | Formula::False | Formula::Compare(_) => {}
        }
    }

    /// Appends every numeric variable the formula reads to `out`.
    pub fn vars(&self, out: &mut Vec<NumId>) {
        match self {
            Formula::Compare(c) => {
                c.lhs.vars(out);
                c.rhs.vars(out);
            }
            Formula::And(fs) | Formula::Or(fs) => fs.iter().for_each(|f| f.vars(out)),
            Formula::True | Formula::False | Formula::Lit(..) => {}
        }
    }
}

/// A ground condition, split for fast evaluation: it holds when every fact of `pos` is true,
/// every fact of `neg` is false, every comparison of `num` holds, and `rest` holds. `rest`
/// is [`Formula::True`] unless the condition had disjunctions (or quantifiers, `imply`,
/// negated conjunctions) that do not reduce to literals; a statically false condition has
/// `rest == Formula::False` and empty lists.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// Facts that must hold, sorted, no repeats.
    pub pos: Vec<FactId>,
    /// Facts that must not hold, sorted, no repeats.
    pub neg: Vec<FactId>,
    /// Numeric comparisons that must hold.
    pub num: Vec<Comparison>,
    /// The general remainder.
    pub rest: Formula,
}

impl Default for Condition {
    fn default() -> Self {
        Condition::truth()
    }
}

impl Condition {
    /// The condition that always holds.
    pub fn truth() -> Self {
        Condition {
            pos: Vec::new(),
            neg: Vec::new(),
            num: Vec::new(),
            rest: Formula::True,
        }
    }

    /// Whether it always holds.
    pub fn is_true(&self) -> bool {
        self.pos.is_empty()
            && self.neg.is_empty()
            && self.num.is_empty()
            && self.rest == Formula::True
    }

    /// Whether it can never hold.
    pub fn is_false(&self) -> bool {
        self.rest == Formula::False
    }

    /// Whether it is a plain conjunction of literals and comparisons (`rest` is true).
    pub fn is_simple(&self) -> bool {
        self.rest == Formula::True
    }

    /// Whether it holds where `fact` tells which facts are true.
    #[inline]
    pub fn holds<F: Fn(FactId) -> bool>(
        &self,
        fact: &F,
        nums: &[f64],
        duration: Option<f64>,
    ) -> bool {
        self.pos.iter().all(|f| fact(*f))
            && !self.neg.iter().any(|f| fact(*f))
            && self.num.iter().all(|c| c.holds(nums, duration))
            && (self.rest == Formula::True || self.rest.holds(fact, nums, duration))
    }

    /// Whether it holds in the state `facts`, `nums`.
    #[inline]
    pub fn holds_in(&self, facts: &FactSet, nums: &[f64], duration: Option<f64>) -> bool {
        self.holds(&|f| facts.contains(f), nums, duration)
    }

    /// Appends every fact the condition mentions (either sign) to `out`.
    pub fn facts(&self, out: &mut Vec<FactId>) {
        out.extend_from_slice(&self.pos);
        out.extend_from_slice(&self.neg);
        self.rest.facts(out);
    }

    /// Appends every numeric variable the condition reads to `out`.
    pub fn vars(&self, out: &mut Vec<NumId>) {
        for c in &self.num {
            c.lhs.vars(out);
            c.rhs.vars(out);
        }
        self.rest.vars(out);
    }

    /// The condition as one formula.
    pub fn to_formula(&self) -> Formula {
        if self.rest == Formula::False {
            return Formula::False;
        }
        let mut parts: Vec<Formula> = self.pos.iter().map(|f| Formula::Lit(*f, true)).collect();
        parts.extend(self.neg.iter().map(|f| Formula::Lit(*f, false)));
        parts.extend(self.num.iter().cloned().map(Formula::Compare));
        match &self.rest {
            Formula::True => {}
            Formula::And(fs) => parts.extend(fs.iter().cloned()),
            r => parts.push(r.clone()),
        }
        match parts.len() {
            0 => Formula::True,
            1 => parts.pop().unwrap_or(Formula::True),
            _ => Formula::And(parts),
        }
    }
}

/// A numeric effect `(op var value)`. `value` is evaluated in the state the effect's snap
/// action is applied in.
#[derive(Clone, Debug, PartialEq)]
pub struct NumEffect {
    /// `assign`, `increase`, `decrease`, `scale-up` or `scale-down`.
    pub op: AssignOp,
    /// The variable changed.
    pub var: NumId,
    /// The amount.
    pub value: Expr,
}

/// The condition of a conditional effect of a durative action, with its timed parts as
/// written. For an instantaneous action only `at_start` (the `when` condition) is used and
/// the others are true.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct TimedCondition {
    /// `(at start ...)` parts, or the whole condition of an instantaneous `when`.
    pub at_start: Condition,
    /// `(over all ...)` parts.
    pub over_all: Condition,
    /// `(at end ...)` parts.
    pub at_end: Condition,
}

impl TimedCondition {
    /// Whether every part always holds.
    pub fn is_true(&self) -> bool {
        self.at_start.is_true() && self.over_all.is_true() && self.at_end.is_true()
    }

    /// The three parts in the order start, over all, end.
    pub fn parts(&self) -> [&Condition; 3] {
        [&self.at_start, &self.over_all, &self.at_end]
    }
}

/// A conditional effect: when `condition` holds, the listed changes happen.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ConditionalEffect {
    /// When the effect happens.
    pub condition: TimedCondition,
    /// Facts made true, sorted.
    pub add: Vec<FactId>,
    /// Facts made false, sorted.
    pub del: Vec<FactId>,
    /// Numeric changes.
    pub num: Vec<NumEffect>,
}

/// The effects of one snap action (an instantaneous action, or the start or end of a durative
/// one). Deletes happen before adds (PDDL 2.1), so a fact in both `add` and `del` would end up
/// true; such facts are removed from `del`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Effects {
    /// Facts made true, sorted, no repeats.
    pub add: Vec<FactId>,
    /// Facts made false, sorted, no repeats, none of `add`.
    pub del: Vec<FactId>,
    /// Numeric changes.
    pub num: Vec<NumEffect>,
    /// Conditional effects.
    pub conditional: Vec<ConditionalEffect>,
}

impl Effects {
    /// Whether nothing changes.
    pub fn is_empty(&self) -> bool {
        self.add.is_empty()
            && self.del.is_empty()
            && self.num.is_empty()
            && self.conditional.is_empty()
    }
}

/// One duration constraint `(op ?duration value)`.
#[derive(Clone, Debug, PartialEq)]
pub struct DurationConstraint {
    /// `=`, `<=`, `>=`, `<` or `>`.
    pub op: CompOp,
    /// The bound, constant when it reads only static functions.
    pub value: Expr,
    /// When the bound is evaluated: `Start` unless written `(at end ...)`.
    pub timing: Instant,
}

/// The allowed durations when every duration constraint is constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DurationBounds {
    /// The lower bound (0 when none was given).
    pub min: f64,
    /// Whether the lower bound is strict (`>`).
    pub min_strict: bool,
    /// The upper bound (`f64::INFINITY` when none was given).
    pub max: f64,
    /// Whether the upper bound is strict (`<`).
    pub max_strict: bool,
}

impl DurationBounds {
    /// No constraint: `[0, ∞)`.
    pub fn unbounded() -> Self {
        DurationBounds {
            min: 0.0,
            min_strict: false,
            max: f64::INFINITY,
            max_strict: false,
        }
    }

    /// Narrows the bounds by `?duration op value`.
    pub fn restrict(&mut self, op: CompOp, value: f64) {
        let lower = |b: &mut Self, v: f64, strict: bool| {
            if v > b.min || (v == b.min && strict) {
                b.min = v;
                b.min_strict = strict;
            }
        };
        let upper = |b: &mut Self, v: f64, strict: bool| {
            if v < b.max || (v == b.max && strict) {
                b.max = v;
                b.max_strict = strict;
            }
        };
        match op {
            CompOp::Eq => {
                lower(self, value, false);
                upper(self, value, false);
            }
            CompOp::Ge => lower(self, value, false),
            CompOp::Gt => lower(self, value, true),
            CompOp::Le => upper(self, value, false),
            CompOp::Lt => upper(self, value, true),
        }
    }

    /// Whether some duration satisfies the bounds.
    pub fn is_feasible(&self) -> bool {
        self.min < self.max || (self.min == self.max && !self.min_strict && !self.max_strict)
    }

    /// Whether exactly one duration is allowed.
    pub fn is_fixed(&self) -> bool {
        self.min == self.max && !self.min_strict && !self.max_strict
    }
}

/// A ground durative action: a start snap action, an end snap action and the invariant that
/// must hold while it runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Durative {
    /// The conjunction of the duration constraints; empty for `:duration ()`.
    pub duration: Vec<DurationConstraint>,
    /// Must hold when it starts.
    pub at_start: Condition,
    /// Must hold strictly between start and end.
    pub over_all: Condition,
    /// Must hold when it ends.
    pub at_end: Condition,
    /// Applied when it starts.
    pub start: Effects,
    /// Applied when it ends.
    pub end: Effects,
}

impl Durative {
    /// Whether every duration constraint is a constant (the duration does not depend on the
    /// state).
    pub fn is_duration_constant(&self) -> bool {
        self.duration.iter().all(|d| d.value.is_constant())
    }

    /// The duration, when it is fixed by constants (`(= ?duration 5)`).
    pub fn constant_duration(&self) -> Option<f64> {
        let b = self.constant_bounds()?;
        b.is_fixed().then_some(b.min)
    }

    /// The allowed durations, when every constraint is constant.
    pub fn constant_bounds(&self) -> Option<DurationBounds> {
        let mut b = DurationBounds::unbounded();
        for d in &self.duration {
            b.restrict(d.op, d.value.constant()?);
        }
        Some(b)
    }

    /// The allowed durations with every bound evaluated in one state (the start state; bounds
    /// written `at end` are evaluated there too, which is exact only when the end does not
    /// change what they read). `None` when a bound is undefined there.
    pub fn bounds_in(&self, nums: &[f64]) -> Option<DurationBounds> {
        let mut b = DurationBounds::unbounded();
        for d in &self.duration {
            b.restrict(d.op, d.value.eval(nums, None)?);
        }
        Some(b)
    }
}

/// A ground instantaneous action.
#[derive(Clone, Debug, PartialEq)]
pub struct Instantaneous {
    /// Its precondition.
    pub precondition: Condition,
    /// Its effects.
    pub effects: Effects,
}

/// What kind of action a ground action is.
// Durative actions dominate temporal tasks, so boxing them would cost an indirection on the
// common path to save memory on the rare instantaneous ones.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum ActionKind {
    /// `:action`.
    Instant(Instantaneous),
    /// `:durative-action`.
    Durative(Durative),
}

/// A ground action. Prints as a plan step, `(name arg ...)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// The schema's name (lower case).
    pub name: String,
    /// The objects bound to the schema's parameters, in order.
    pub args: Vec<String>,
    /// The index of the schema in the domain's `actions`.
    pub schema: usize,
    /// Conditions and effects.
    pub kind: ActionKind,
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_char('(')?;
        f.write_str(&self.name)?;
        for a in &self.args {
            f.write_char(' ')?;
            f.write_str(a)?;
        }
        f.write_char(')')
    }
}

impl Action {
    /// Whether it is a durative action.
    pub fn is_durative(&self) -> bool {
        matches!(self.kind, ActionKind::Durative(_))
    }

    /// The durative part, if it is one.
    pub fn durative(&self) -> Option<&Durative> {
        match &self.kind {
            ActionKind::Durative(d) => Some(d),
            ActionKind::Instant(_) => None,
        }
    }

    /// The instantaneous part, if it is one.
    pub fn instant(&self) -> Option<&Instantaneous> {
        match &self.kind {
            ActionKind::Instant(i) => Some(i),
            ActionKind::Durative(_) => None,
        }
    }

    /// Whether its duration is fixed or bounded by constants only (always true for an
    /// instantaneous action).
    pub fn is_duration_constant(&self) -> bool {
        self.durative().is_none_or(Durative::is_duration_constant)
    }

    /// Every condition of the action: the precondition, or at start, over all and at end.
    pub fn conditions(&self) -> Vec<&Condition> {
        match &self.kind {
            ActionKind::Instant(i) => vec![&i.precondition],
            ActionKind::Durative(d) => vec![&d.at_start, &d.over_all, &d.at_end],
        }
    }

    /// Every effect set of the action: one for an instantaneous action, start and end for a
    /// durative one.
    pub fn effects(&self) -> Vec<&Effects> {
        match &self.kind {
            ActionKind::Instant(i) => vec![&i.effects],
            ActionKind::Durative(d) => vec![&d.start, &d.end],
        }
    }

    /// Every fact the action reads: in its conditions and in its conditional effects'
    /// conditions. Sorted, no repeats.
    pub fn facts_read(&self) -> Vec<FactId> {
        let mut out = Vec::new();
        for c in self.conditions() {
            c.facts(&mut out);
        }
        for e in self.effects() {
            for ce in &e.conditional {
                for c in ce.condition.parts() {
                    c.facts(&mut out);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Every numeric variable the action reads: in conditions, durations, effect amounts,
    /// and the old value of every variable it increases, decreases or scales. Sorted, no
    /// repeats.
    pub fn nums_read(&self) -> Vec<NumId> {
        let mut out = Vec::new();
        for c in self.conditions() {
            c.vars(&mut out);
        }
        if let Some(d) = self.durative() {
            for dc in &d.duration {
                dc.value.vars(&mut out);
            }
        }
        let effect = |n: &NumEffect, out: &mut Vec<NumId>| {
            n.value.vars(out);
            if n.op != AssignOp::Assign {
                out.push(n.var);
            }
        };
        for e in self.effects() {
            for n in &e.num {
                effect(n, &mut out);
            }
            for ce in &e.conditional {
                for c in ce.condition.parts() {
                    c.vars(&mut out);
                }
                for n in &ce.num {
                    effect(n, &mut out);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Every fact the action may add (including conditionally). Sorted, no repeats.
    pub fn facts_added(&self) -> Vec<FactId> {
        self.collect_effects(
            |e, out| out.extend_from_slice(&e.add),
            |c, out| out.extend_from_slice(&c.add),
        )
    }

    /// Every fact the action may delete (including conditionally). Sorted, no repeats.
    pub fn facts_deleted(&self) -> Vec<FactId> {
        self.collect_effects(
            |e, out| out.extend_from_slice(&e.del),
            |c, out| out.extend_from_slice(&c.del),
        )
    }

    /// Every numeric variable the action may change. Sorted, no repeats.
    pub fn nums_written(&self) -> Vec<NumId> {
        self.collect_effects(
            |e, out| out.extend(e.num.iter().map(|n| n.var)),
            |c, out| out.extend(c.num.iter().map(|n| n.var)),
        )
    }

    fn collect_effects<T: Ord>(
        &self,
        simple: impl Fn(&Effects, &mut Vec<T>),
        cond: impl Fn(&ConditionalEffect, &mut Vec<T>),
    ) -> Vec<T> {
        let mut out = Vec::new();
        for e in self.effects() {
            simple(e, &mut out);
            for c in &e.conditional {
                cond(c, &mut out);
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// A timed initial literal: at `time`, `fact` becomes true (`add`) or false.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Til {
    /// When it happens.
    pub time: f64,
    /// The fact.
    pub fact: FactId,
    /// `true` for `(at t f)`, `false` for `(at t (not f))`.
    pub add: bool,
}

/// The plan metric.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    /// Minimise or maximise.
    pub optimization: Optimization,
    /// Over numeric variables (their final values) and [`Expr::TotalTime`].
    pub expr: Expr,
}

/// For each fact or numeric variable, a list of actions (compressed rows: one flat array and
/// offsets).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Incidence {
    offsets: Vec<u32>,
    items: Vec<ActionId>,
}

impl Incidence {
    /// Builds the rows from `(row, action)` pairs; rows with no pair are empty.
    pub fn from_pairs(rows: usize, pairs: &[(u32, ActionId)]) -> Self {
        let mut counts = vec![0u32; rows + 1];
        for (r, _) in pairs {
            if let Some(c) = counts.get_mut(*r as usize + 1) {
                *c += 1;
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let offsets = counts.clone();
        let mut next = counts;
        let mut items = vec![ActionId(0); offsets.last().copied().unwrap_or(0) as usize];
        for (r, a) in pairs {
            if let Some(slot) = next.get_mut(*r as usize) {
                items[*slot as usize] = *a;
                *slot += 1;
            }
        }
        let mut inc = Incidence { offsets, items };
        for r in 0..rows {
            let (s, e) = inc.bounds(r);
            let row = &mut inc.items[s..e];
            row.sort_unstable();
        }
        inc
    }

    fn bounds(&self, row: usize) -> (usize, usize) {
        match (self.offsets.get(row), self.offsets.get(row + 1)) {
            (Some(s), Some(e)) => (*s as usize, *e as usize),
            _ => (0, 0),
        }
    }

    /// The actions of row `row`, sorted (empty past the last row).
    #[inline]
    pub fn get(&self, row: usize) -> &[ActionId] {
        let (s, e) = self.bounds(row);
        &self.items[s..e]
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
}

/// Which actions read and write each fact and numeric variable, for interference (mutex)
/// checks and partial-order scheduling.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TaskIndex {
    /// Per fact: actions whose conditions (any timing, including conditional effects') read it.
    pub fact_readers: Incidence,
    /// Per fact: actions that may add it.
    pub fact_adders: Incidence,
    /// Per fact: actions that may delete it.
    pub fact_deleters: Incidence,
    /// Per numeric variable: actions that read it (see [`Action::nums_read`]).
    pub num_readers: Incidence,
    /// Per numeric variable: actions that may change it.
    pub num_writers: Incidence,
}

impl TaskIndex {
    /// Builds the index of `actions` over `facts` facts and `nums` numeric variables.
    pub fn new(actions: &[Action], facts: usize, nums: usize) -> Self {
        let mut reads = Vec::new();
        let mut adds = Vec::new();
        let mut dels = Vec::new();
        let mut nreads = Vec::new();
        let mut nwrites = Vec::new();
        for (i, a) in actions.iter().enumerate() {
            let id = ActionId(i as u32);
            reads.extend(a.facts_read().into_iter().map(|f| (f.0, id)));
            adds.extend(a.facts_added().into_iter().map(|f| (f.0, id)));
            dels.extend(a.facts_deleted().into_iter().map(|f| (f.0, id)));
            nreads.extend(a.nums_read().into_iter().map(|n| (n.0, id)));
            nwrites.extend(a.nums_written().into_iter().map(|n| (n.0, id)));
        }
        TaskIndex {
            fact_readers: Incidence::from_pairs(facts, &reads),
            fact_adders: Incidence::from_pairs(facts, &adds),
            fact_deleters: Incidence::from_pairs(facts, &dels),
            num_readers: Incidence::from_pairs(nums, &nreads),
            num_writers: Incidence::from_pairs(nums, &nwrites),
        }
    }
}

/// A set of facts as a bitset.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct FactSet {
    words: Vec<u64>,
}

impl FactSet {
    /// The empty set over `facts` facts.
    pub fn new(facts: usize) -> Self {
        FactSet {
            words: vec![0; facts.div_ceil(64)],
        }
    }

    /// Whether `f` is in the set.
    #[inline]
    pub fn contains(&self, f: FactId) -> bool {
        self.words
            .get(f.index() / 64)
            .is_some_and(|w| w & (1u64 << (f.0 % 64)) != 0)
    }

    /// Adds `f` (growing the set if needed).
    #[inline]
    pub fn insert(&mut self, f: FactId) {
        let w = f.index() / 64;
        if w >= self.words.len() {
            self.words.resize(w + 1, 0);
        }
        self.words[w] |= 1u64 << (f.0 % 64);
    }

    /// Removes `f`.
    #[inline]
    pub fn remove(&mut self, f: FactId) {
        if let Some(w) = self.words.get_mut(f.index() / 64) {
            *w &= !(1u64 << (f.0 % 64));
        }
    }

    /// The facts in the set, in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = FactId> + '_ {
        self.words.iter().enumerate().flat_map(|(i, w)| {
            let mut w = *w;
            std::iter::from_fn(move || {
                if w == 0 {
                    return None;
                }
                let b = w.trailing_zeros();
                w &= w - 1;
                Some(FactId(i as u32 * 64 + b))
            })
        })
    }

    /// The underlying words (bit `i % 64` of word `i / 64` is fact `i`).
    pub fn words(&self) -> &[u64] {
        &self.words
    }
}

/// Figures from grounding, for reports and tuning.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GroundStats {
    /// Objects (constants and problem objects).
    pub objects: usize,
    /// Action schemas in the domain.
    pub schemas: usize,
    /// Ground atoms of static predicates that hold initially.
    pub static_atoms: usize,
    /// Distinct bindings the lifted exploration's joins produced (of start rules and of
    /// whole actions, including those whose other conditions then failed).
    pub bindings: usize,
    /// Fluent atoms found reachable by the lifted relaxed exploration.
    pub reachable_atoms: usize,
    /// Ground actions found reachable by the lifted relaxed exploration.
    pub reachable_actions: usize,
    /// Of those, dropped later: statically false conditions, undefined values, unreachable
    /// after simplification, or no effect.
    pub pruned_actions: usize,
    /// Reachable atoms folded to constants afterwards (never deleted, or never reached).
    pub folded_atoms: usize,
    /// Numeric variables folded to constants (never changed by a remaining action).
    pub folded_nums: usize,
    /// Simplification rounds after the exploration.
    pub rounds: usize,
}

/// The ground task.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Task {
    /// The domain's name.
    pub domain: String,
    /// The problem's name.
    pub problem: String,
    /// The fluent facts, by [`FactId`]; sorted by predicate (in declaration order) and
    /// arguments (in object order).
    pub facts: Vec<GroundAtom>,
    /// The fluent numeric variables, by [`NumId`].
    pub nums: Vec<GroundAtom>,
    /// The facts true initially, sorted.
    pub init: Vec<FactId>,
    /// The initial value of each numeric variable; `f64::NAN` when undefined.
    pub init_nums: Vec<f64>,
    /// The ground actions, by [`ActionId`]; sorted by schema and arguments.
    pub actions: Vec<Action>,
    /// The timed initial literals, sorted by time (stable: file order within one time).
    pub tils: Vec<Til>,
    /// The goal; [`Condition::is_false`] when it is statically unreachable.
    pub goal: Condition,
    /// The metric, if the problem has one.
    pub metric: Option<Metric>,
    /// Readers and writers of each fact and numeric variable. Rebuild it with
    /// [`Task::rebuild_index`] after changing `actions`.
    pub index: TaskIndex,
    /// Grounding figures.
    pub stats: GroundStats,
}

impl Task {
    /// The fact with id `f`.
    pub fn fact(&self, f: FactId) -> Option<&GroundAtom> {
        self.facts.get(f.index())
    }

    /// The numeric variable with id `n`.
    pub fn num(&self, n: NumId) -> Option<&GroundAtom> {
        self.nums.get(n.index())
    }

    /// The action with id `a`.
    pub fn action(&self, a: ActionId) -> Option<&Action> {
        self.actions.get(a.index())
    }

    /// The id of the fluent fact `(predicate args...)` (names in lower case).
    pub fn find_fact(&self, predicate: &str, args: &[&str]) -> Option<FactId> {
        find(&self.facts, predicate, args).map(FactId)
    }

    /// The id of the fluent numeric variable `(function args...)`.
    pub fn find_num(&self, function: &str, args: &[&str]) -> Option<NumId> {
        find(&self.nums, function, args).map(NumId)
    }

    /// The id of the ground action `(name args...)`.
    pub fn find_action(&self, name: &str, args: &[&str]) -> Option<ActionId> {
        self.actions
            .iter()
            .position(|a| {
                a.name == name && a.args.iter().map(String::as_str).eq(args.iter().copied())
            })
            .map(|i| ActionId(i as u32))
    }

    /// The initial facts as a bitset.
    pub fn init_state(&self) -> FactSet {
        let mut s = FactSet::new(self.facts.len());
        for f in &self.init {
            s.insert(*f);
        }
        s
    }

    /// Recomputes [`Task::index`] from the actions.
    pub fn rebuild_index(&mut self) {
        self.index = TaskIndex::new(&self.actions, self.facts.len(), self.nums.len());
    }

    /// A numeric expression as PDDL text.
    pub fn expr_string(&self, e: &Expr) -> String {
        let mut s = String::new();
        self.write_expr(&mut s, e);
        s
    }

    /// A formula as PDDL text.
    pub fn formula_string(&self, f: &Formula) -> String {
        let mut s = String::new();
        self.write_formula(&mut s, f);
        s
    }

    /// A condition as PDDL text (one `and` of its parts).
    pub fn condition_string(&self, c: &Condition) -> String {
        self.formula_string(&c.to_formula())
    }

    fn write_expr(&self, s: &mut String, e: &Expr) {
        match e {
            Expr::Const(v) => {
                let _ = write!(s, "{v}");
            }
            Expr::Var(n) => match self.num(*n) {
                Some(a) => {
                    let _ = write!(s, "{a}");
                }
                None => {
                    let _ = write!(s, "(?num{})", n.0);
                }
            },
            Expr::Duration => s.push_str("?duration"),
            Expr::TotalTime => s.push_str("(total-time)"),
            Expr::Neg(e) => {
                s.push_str("(- ");
                self.write_expr(s, e);
                s.push(')');
            }
            Expr::Bin(op, a, b) => {
                s.push('(');
                s.push_str(op.symbol());
                s.push(' ');
                self.write_expr(s, a);
                s.push(' ');
                self.write_expr(s, b);
                s.push(')');
            }
        }
    }

    fn write_fact(&self, s: &mut String, f: FactId) {
        match self.fact(f) {
            Some(a) => {
                let _ = write!(s, "{a}");
            }
            None => {
                let _ = write!(s, "(?fact{})", f.0);
            }
        }
    }

    fn write_formula(&self, s: &mut String, f: &Formula) {
        match f {
            Formula::True => s.push_str("(and)"),
            Formula::False => s.push_str("(or)"),
            Formula::Lit(f, true) => self.write_fact(s, *f),
            Formula::Lit(f, false) => {
                s.push_str("(not ");
                self.write_fact(s, *f);
                s.push(')');
            }
            Formula::Compare(c) => {
                s.push('(');
                s.push_str(c.op.symbol());
                s.push(' ');
                self.write_expr(s, &c.lhs);
                s.push(' ');
                self.write_expr(s, &c.rhs);
                s.push(')');
            }
            Formula::And(fs) | Formula::Or(fs) => {
                s.push_str(if matches!(f, Formula::And(_)) {
                    "(and"
                } else {
                    "(or"
                });
                for x in fs {
                    s.push(' ');
                    self.write_formula(s, x);
                }
                s.push(')');
            }
        }
    }
}

fn find(table: &[GroundAtom], name: &str, args: &[&str]) -> Option<u32> {
    table
        .iter()
        .position(|a| a.name == name && a.args.iter().map(String::as_str).eq(args.iter().copied()))
        .map(|i| i as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duration_bounds_narrow_and_detect_infeasibility() {
        let mut b = DurationBounds::unbounded();
        b.restrict(CompOp::Ge, 2.0);
        b.restrict(CompOp::Lt, 5.0);
        assert!(b.is_feasible() && !b.is_fixed());
        b.restrict(CompOp::Gt, 2.0);
        assert!(b.min_strict);
        b.restrict(CompOp::Eq, 6.0);
        assert!(!b.is_feasible());
        let mut c = DurationBounds::unbounded();
        c.restrict(CompOp::Eq, 3.0);
        assert!(c.is_fixed());
    }

    #[test]
    fn expressions_fail_on_undefined_values_and_division_by_zero() {
        let e = Expr::Bin(
            ArithOp::Div,
            Box::new(Expr::Var(NumId(0))),
            Box::new(Expr::Var(NumId(1))),
        );
        assert_eq!(e.eval(&[6.0, 2.0], None), Some(3.0));
        assert_eq!(e.eval(&[6.0, 0.0], None), None);
        assert_eq!(e.eval(&[f64::NAN, 2.0], None), None);
        assert_eq!(Expr::Duration.eval(&[], Some(4.0)), Some(4.0));
        assert_eq!(Expr::Duration.eval(&[], None), None);
        assert_eq!(Expr::TotalTime.eval_metric(&[], 7.0), Some(7.0));
    }

    #[test]
    fn fact_sets_and_incidence() {
        let mut s = FactSet::new(3);
        s.insert(FactId(1));
        s.insert(FactId(130));
        assert!(s.contains(FactId(1)) && s.contains(FactId(130)) && !s.contains(FactId(2)));
        assert_eq!(s.iter().collect::<Vec<_>>(), vec![FactId(1), FactId(130)]);
        s.remove(FactId(1));
        assert!(!s.contains(FactId(1)));
        let inc = Incidence::from_pairs(3, &[(2, ActionId(5)), (0, ActionId(1)), (2, ActionId(3))]);
        assert_eq!(inc.get(0), &[ActionId(1)]);
        assert!(inc.get(1).is_empty());
        assert_eq!(inc.get(2), &[ActionId(3), ActionId(5)]);
        assert!(inc.get(9).is_empty());
    }

    #[test]
    fn conditions_evaluate_all_parts() {
        let c = Condition {
            pos: vec![FactId(0)],
            neg: vec![FactId(1)],
            num: vec![Comparison {
                lhs: Expr::Var(NumId(0)),
                op: CompOp::Ge,
                rhs: Expr::Const(1.0),
            }],
            rest: Formula::Or(vec![
                Formula::Lit(FactId(2), true),
                Formula::Lit(FactId(3), true),
            ]),
        };
        let mut s = FactSet::new(4);
        s.insert(FactId(0));
        s.insert(FactId(3));
        assert!(c.holds_in(&s, &[1.0], None));
        assert!(!c.holds_in(&s, &[0.5], None));
        assert!(!c.holds_in(&s, &[f64::NAN], None));
        s.insert(FactId(1));
        assert!(!c.holds_in(&s, &[1.0], None));
    }
}
