//! Building the events of a plan and executing them happening by happening, as VAL's
//! `Plan.cpp`, `Validator.cpp`, `State.cpp` and `Action.cpp` do.

use crate::Options;
use crate::eval::{EvalError, State, reads};
use crate::ground::{
    Bindings, GCond, GDur, GDurative, GEffects, GExpr, GSpanningWhen, GroundError, Grounder, Id,
    Show, Tables,
};
use crate::own::{Conflict, Owner, Ownership, Thing};
use crate::report::{EventKind, Failure, FailureKind, Report};
use pddl::ast::{ActionDef, AssignOp, CompOp, InitElement, Requirement};
use pddl::plan::format_number;
use pddl::{Domain, Plan, Problem};
use std::collections::HashMap;
use std::sync::Arc;

/// One event: an instantaneous action, one end of a durative action, or a TIL. Its formulas
/// are borrowed from the validator's groundings, which many plans share.
struct Event<'g> {
    time: f64,
    kind: EventKind,
    step: Option<usize>,
    /// `(name args)`, or the literal of a TIL.
    name: &'g str,
    pre: Option<&'g GCond>,
    durs: &'g [GDur],
    /// The plan's duration (durative events only).
    duration: f64,
    effects: &'g GEffects,
    /// The durative run this event starts or ends.
    run: Option<usize>,
}

/// One durative step while it runs.
struct Run<'g> {
    step: usize,
    name: &'g str,
    inv: Option<&'g GCond>,
    /// Indices into `Sim::spanning`.
    spanning: std::ops::Range<usize>,
}

struct Spanning<'g> {
    when: &'g GSpanningWhen,
    /// VAL's `CondCommunicationAction::status`: the condition has held so far.
    status: bool,
    run: usize,
}

/// An entry of VAL's `ExecutionContext`: what is monitored between happenings.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Monitor {
    Invariant(usize),
    Spanning(usize),
}

/// Why executing a happening stopped.
enum Stop {
    Eval(EvalError, &'static str),
    Conflict(Conflict),
}

impl From<Conflict> for Stop {
    fn from(c: Conflict) -> Self {
        Stop::Conflict(c)
    }
}

#[derive(Default)]
struct Record {
    dels: Vec<(Id, Owner)>,
    adds: Vec<(Id, Owner)>,
    updates: Vec<(Id, AssignOp, f64, Owner)>,
}

impl Record {
    fn clear(&mut self) {
        self.dels.clear();
        self.adds.clear();
        self.updates.clear();
    }
}

struct Sim<'t> {
    tables: &'t Tables,
    events: Vec<Event<'t>>,
    runs: Vec<Run<'t>>,
    spanning: Vec<Spanning<'t>>,
    state: State,
    tolerance: f64,
}

fn failure(time: f64, step: Option<usize>, action: Option<String>, kind: FailureKind) -> Failure {
    Failure {
        time,
        step,
        action,
        event: None,
        kind,
    }
}

fn invalid(f: Failure, happenings: usize, makespan: f64) -> Report {
    Report {
        valid: false,
        value: None,
        failure: Some(f),
        happenings,
        makespan,
    }
}

fn ground_failure(e: GroundError) -> FailureKind {
    match e {
        GroundError::Unbound(v) => FailureKind::Unsupported {
            what: format!("variable ?{v} is not bound (check the domain)"),
        },
        GroundError::Unsupported(what) => FailureKind::Unsupported { what },
    }
}

/// A step as grounded, before it is placed in a plan: what its events hold besides their
/// time, index and name.
enum Ground {
    Instant { pre: GCond, effects: GEffects },
    Durative(Box<GDurative>),
}

/// What identifies a step's grounding: its action, its arguments, and its duration when
/// the action is durative (the duration is a number in its constraints and effects), as
/// one string (names hold no spaces), so that a step grounded before is found without
/// allocating: a planner validates thousands of variants of one long plan.
type StepKey = String;

/// Writes `step`'s [`StepKey`] into `key`.
fn step_key(step: &pddl::plan::PlanStep, durative: bool, key: &mut String) {
    use std::fmt::Write;
    key.clear();
    key.push_str(step.action.as_str());
    for a in &step.args {
        key.push(' ');
        key.push_str(a.as_str());
    }
    if let Some(d) = step.duration.filter(|_| durative) {
        // Formatting into a String cannot fail.
        let _ = write!(key, " {:x}", d.to_bits());
    }
}

/// A step's grounding and its name `(action args)`, kept by the validator for every plan
/// that has the step: events borrow them instead of each plan cloning its formulas (the
/// clones and their frees were most of the time a planner spent validating its variants).
struct Grounded {
    ground: Ground,
    name: String,
}

/// `(action args)`, as VAL names a step.
fn step_name(step: &pddl::plan::PlanStep) -> String {
    let mut name = format!("({}", step.action.text);
    for a in &step.args {
        name.push(' ');
        name.push_str(&a.text);
    }
    name.push(')');
    name
}

/// The problem's own parts, grounded: the timed literals (time, effects, name), the goal,
/// the metric and the initial state.
struct ProblemParts {
    tils: Vec<(f64, GEffects, String)>,
    goal: GCond,
    metric: Option<GExpr>,
    init_atoms: Vec<Id>,
    init_values: Vec<(Id, f64)>,
}

/// A domain and problem to validate many plans against, grounding each formula once: the
/// problem's parts at the first plan that reaches them, each distinct step (action,
/// arguments, duration) at the first plan that has it. A planner that tries many variants
/// of one plan (dropping a step, compressing the schedule) validates each variant by
/// simulation alone. Reports are exactly those of [`crate::validate`], which is one plan on
/// a new `Validator`.
pub struct Validator<'a> {
    domain: &'a Domain,
    /// The domain's actions by name (the first of a name, as [`Domain::action`] finds it):
    /// a plan step looked its action up by a scan of the domain's list, and an HPOM problem
    /// has an action per behavior, so that scan made a validation quadratic in the plan.
    actions: HashMap<&'a str, &'a ActionDef>,
    problem: &'a Problem,
    options: Options,
    g: Grounder,
    steps: HashMap<StepKey, Result<Arc<Grounded>, FailureKind>>,
    parts: Option<Result<ProblemParts, Failure>>,
}

impl<'a> Validator<'a> {
    /// A validator of plans for `problem` in `domain` (nothing is grounded yet).
    pub fn new(domain: &'a Domain, problem: &'a Problem, options: &Options) -> Self {
        let mut actions = HashMap::with_capacity(domain.actions.len());
        for a in &domain.actions {
            actions.entry(a.name().as_str()).or_insert(a);
        }
        Validator {
            domain,
            actions,
            problem,
            options: *options,
            g: Grounder::new(domain, problem),
            steps: HashMap::new(),
            parts: None,
        }
    }

    /// Validates `plan`; see the crate documentation for the semantics.
    pub fn validate(&mut self, plan: &Plan) -> Report {
        let steps = match self.ground_steps(plan) {
            Ok(steps) => steps,
            Err(f) => return invalid(f, 0, 0.0),
        };
        let (g, problem) = (&mut self.g, self.problem);
        let parts = match self.parts.get_or_insert_with(|| ground_problem(g, problem)) {
            Ok(p) => &*p,
            Err(f) => return invalid(f.clone(), 0, 0.0),
        };
        let (events, runs, spanning) = schedule(&steps, parts);
        // VAL's step count (plan steps plus TILs): `total-time` outside durative domains and
        // the value of a plan without a metric.
        let step_count = (plan.steps.len() + parts.tils.len()) as f64;
        let tables = &self.g.tables;
        let mut state = initial_state(tables, parts);
        if !self.domain.has_requirement(Requirement::DurativeActions) {
            state.total_time_override = Some(step_count);
        }
        let mut sim = Sim {
            tables,
            events,
            runs,
            spanning,
            state,
            tolerance: self.options.tolerance,
        };
        sim.execute(&parts.goal, parts.metric.as_ref(), step_count)
    }

    /// Each step's time, duration and grounding (grounded at the first plan that has the
    /// step), or the failure of the first step that cannot be grounded.
    fn ground_steps(&mut self, plan: &Plan) -> Result<Vec<(f64, f64, Arc<Grounded>)>, Failure> {
        let mut steps = Vec::with_capacity(plan.steps.len());
        // VAL times untimed steps 1, 2, 3, ... (`planBuilder::defaultTime`).
        let mut default_time = 1.0;
        let mut key = String::new();
        for (i, step) in plan.steps.iter().enumerate() {
            let time = step.time.unwrap_or_else(|| {
                let t = default_time;
                default_time += 1.0;
                t
            });
            let def = self.actions.get(step.action.as_str()).copied();
            let durative = matches!(def, Some(ActionDef::Durative(_)));
            step_key(step, durative, &mut key);
            let grounded = match self.steps.get(key.as_str()) {
                Some(g) => g.clone(),
                None => {
                    let g = ground_step(&mut self.g, def, step).map(|ground| {
                        Arc::new(Grounded {
                            ground,
                            name: step_name(step),
                        })
                    });
                    self.steps.insert(key.clone(), g.clone());
                    g
                }
            };
            match grounded {
                Ok(g) => steps.push((time, step.duration.unwrap_or(0.0), g)),
                Err(kind) => return Err(failure(time, Some(i), Some(step_name(step)), kind)),
            }
        }
        Ok(steps)
    }
}

/// The events of the plan's steps (an instant step's one, a durative step's start and end,
/// with its run and the conditions that span it), then the timed initial literals.
fn schedule<'g>(
    steps: &'g [(f64, f64, Arc<Grounded>)],
    parts: &'g ProblemParts,
) -> (Vec<Event<'g>>, Vec<Run<'g>>, Vec<Spanning<'g>>) {
    let mut events = Vec::with_capacity(2 * steps.len() + parts.tils.len());
    let mut runs = Vec::new();
    let mut spanning = Vec::new();
    for (i, (time, d, grounded)) in steps.iter().enumerate() {
        let (time, name) = (*time, grounded.name.as_str());
        match &grounded.ground {
            Ground::Instant { pre, effects } => events.push(Event {
                time,
                kind: EventKind::Action,
                step: Some(i),
                name,
                pre: Some(pre),
                durs: &[],
                duration: 0.0,
                effects,
                run: None,
            }),
            Ground::Durative(gd) => {
                // A durative step's grounding needs its duration: it is in the key.
                let d = *d;
                let r = runs.len();
                let first = spanning.len();
                spanning.extend(gd.spanning.iter().map(|when| Spanning {
                    when,
                    status: true,
                    run: r,
                }));
                runs.push(Run {
                    step: i,
                    name,
                    inv: gd.inv.as_ref(),
                    spanning: first..spanning.len(),
                });
                events.push(Event {
                    time,
                    kind: EventKind::Start,
                    step: Some(i),
                    name,
                    pre: gd.start_pre.as_ref(),
                    durs: &gd.start_durs,
                    duration: d,
                    effects: &gd.start_effects,
                    run: Some(r),
                });
                events.push(Event {
                    time: time + d,
                    kind: EventKind::End,
                    step: Some(i),
                    name,
                    pre: gd.end_pre.as_ref(),
                    durs: &gd.end_durs,
                    duration: d,
                    effects: &gd.end_effects,
                    run: Some(r),
                });
            }
        }
    }
    // Timed initial literals become actions of their own, after the plan's steps
    // (`getTimedInitialLiteralActions`, Validate/main.cpp).
    for (t, effects, name) in &parts.tils {
        events.push(Event {
            time: *t,
            kind: EventKind::TimedLiteral,
            step: None,
            name,
            pre: None,
            durs: &[],
            duration: 0.0,
            effects,
            run: None,
        });
    }
    (events, runs, spanning)
}

/// The initial state: the problem's initial atoms and values.
fn initial_state(tables: &Tables, parts: &ProblemParts) -> State {
    let mut state = State::new(tables.atom_count(), tables.fluent_count());
    for &a in &parts.init_atoms {
        state.set(a, true);
    }
    for &(f, v) in &parts.init_values {
        if let Some(slot) = state.values.get_mut(f as usize) {
            *slot = Some(v);
        }
    }
    state
}

/// Grounds one plan step of action `def` (none: the domain has no such action), checking
/// its arity and argument types first, or says what is wrong with it.
fn ground_step(
    g: &mut Grounder,
    def: Option<&ActionDef>,
    step: &pddl::plan::PlanStep,
) -> Result<Ground, FailureKind> {
    let Some(def) = def else {
        return Err(FailureKind::UnknownAction {
            name: step.action.text.clone(),
        });
    };
    let params = def.parameters();
    if params.len() != step.args.len() {
        return Err(FailureKind::BadArguments {
            reason: format!(
                "{} takes {} argument(s), the plan gives {}",
                def.name(),
                params.len(),
                step.args.len()
            ),
        });
    }
    let mut bindings: Bindings<'_> = Vec::with_capacity(params.len());
    for (p, a) in params.iter().zip(&step.args) {
        if g.objects().type_of(a.as_str()).is_none() {
            return Err(FailureKind::BadArguments {
                reason: format!("'{}' is not an object of the problem", a.text),
            });
        }
        // An object listed with several types is of each (VAL).
        if !g.objects().is_a(g.types(), a.as_str(), &p.ty) {
            let want: Vec<&str> = p.ty.names().iter().map(|n| n.as_str()).collect();
            return Err(FailureKind::BadArguments {
                reason: format!(
                    "'{}' is not of type {} (parameter ?{})",
                    a.text,
                    want.join(" or "),
                    p.name
                ),
            });
        }
        let Some(id) = g.tables.find_object(a.as_str()) else {
            return Err(FailureKind::BadArguments {
                reason: format!("'{}' is not an object of the problem", a.text),
            });
        };
        bindings.push((p.name.as_str(), id));
    }
    match def {
        ActionDef::Instant(a) => {
            let pre = g
                .condition(&a.precondition, &mut bindings, 0.0)
                .map_err(ground_failure)?;
            let effects = g.effect(&a.effect, &mut bindings).map_err(ground_failure)?;
            Ok(Ground::Instant { pre, effects })
        }
        ActionDef::Durative(da) => {
            let Some(d) = step.duration else {
                return Err(FailureKind::MissingDuration);
            };
            let gd = g.durative(da, &mut bindings, d).map_err(ground_failure)?;
            Ok(Ground::Durative(Box::new(gd)))
        }
    }
}

/// Grounds the problem's timed literals, goal, metric and initial state, in that order (the
/// first that cannot be grounded is the failure).
fn ground_problem(g: &mut Grounder, problem: &Problem) -> Result<ProblemParts, Failure> {
    let no_bindings: Bindings<'_> = Vec::new();
    let mut tils = Vec::new();
    for el in &problem.init {
        let InitElement::Timed(t, lit, _) = el else {
            continue;
        };
        let atom = g
            .atom(&lit.atom, &no_bindings)
            .map_err(|e| failure(*t, None, None, ground_failure(e)))?;
        let mut effects = GEffects::default();
        let literal = if lit.positive {
            effects.adds.push(atom);
            g.tables.atom_name(atom)
        } else {
            effects.dels.push(atom);
            format!("(not {})", g.tables.atom_name(atom))
        };
        tils.push((
            *t,
            effects,
            format!("timed initial literal (at {} {literal})", format_number(*t)),
        ));
    }
    let at_start = |e| failure(0.0, None, None, ground_failure(e));
    let goal = g
        .condition(&problem.goal, &mut Vec::new(), 0.0)
        .map_err(at_start)?;
    let metric = match &problem.metric {
        Some(m) => Some(g.expression(&m.expr, &no_bindings, 0.0).map_err(at_start)?),
        None => None,
    };
    let mut init_atoms = Vec::new();
    let mut init_values = Vec::new();
    for el in &problem.init {
        match el {
            InitElement::Atom(a) => init_atoms.push(g.atom(a, &no_bindings).map_err(at_start)?),
            InitElement::Value(f, v, _) => {
                init_values.push((g.fluent(f, &no_bindings).map_err(at_start)?, *v))
            }
            InitElement::NotAtom(..) | InitElement::Timed(..) => {}
        }
    }
    Ok(ProblemParts {
        tils,
        goal,
        metric,
        init_atoms,
        init_values,
    })
}

impl Sim<'_> {
    fn label(&self, owner: Owner) -> String {
        let n = self.events.len();
        let o = owner as usize;
        if o < n {
            let e = &self.events[o];
            format!("{}{}", e.name, e.kind.suffix())
        } else {
            match self.spanning.get(o - n) {
                Some(s) => format!(
                    "{} - conditional effect",
                    self.runs.get(s.run).map_or("?", |r| r.name)
                ),
                None => "?".into(),
            }
        }
    }

    fn thing(&self, t: Thing) -> String {
        match t {
            Thing::Atom(a) => self.tables.atom_name(a),
            Thing::Fluent(f) => self.tables.fluent_name(f),
        }
    }

    fn event_failure(&self, time: f64, ev: usize, kind: FailureKind) -> Failure {
        let e = &self.events[ev];
        Failure {
            time,
            step: e.step,
            action: Some(e.name.to_string()),
            event: Some(e.kind),
            kind,
        }
    }

    fn eval_failure(&self, err: EvalError, context: &str) -> FailureKind {
        match err {
            EvalError::Undefined(f) => FailureKind::UndefinedFluent {
                fluent: self.tables.fluent_name(f),
                context: context.to_string(),
            },
            EvalError::DivisionByZero => FailureKind::DivisionByZero {
                context: context.to_string(),
            },
        }
    }

    /// The first false part of `c`, with the values of compared numbers.
    fn explain(&self, c: &GCond) -> String {
        let show = Show(self.tables);
        match c {
            GCond::And(cs) => {
                for c in cs {
                    if !self.state.check(c).unwrap_or(false) {
                        return self.explain(c);
                    }
                }
                show.cond_string(c)
            }
            GCond::Cmp { op, lhs, rhs, .. } => {
                format!("{} {}", show.cond_string(c), self.values(*op, lhs, rhs))
            }
            GCond::Not(inner) => match inner.as_ref() {
                GCond::Cmp { op, lhs, rhs, .. } => {
                    format!("{} {}", show.cond_string(c), self.values(*op, lhs, rhs))
                }
                _ => show.cond_string(c),
            },
            _ => show.cond_string(c),
        }
    }

    /// `(5 >= 8)`: a comparison with its operands' values.
    fn values(&self, op: CompOp, lhs: &GExpr, rhs: &GExpr) -> String {
        let v = |e: &GExpr| {
            self.state
                .eval(e)
                .map_or_else(|_| "undefined".to_string(), |x| x.to_string())
        };
        format!("({} {} {})", v(lhs), op.symbol(), v(rhs))
    }

    fn execute(&mut self, goal: &GCond, metric: Option<&GExpr>, step_count: f64) -> Report {
        // Sort by time; equal times keep creation order (VAL sorts by time, then by the
        // address of the action object, which follows allocation order in practice).
        let mut order: Vec<usize> = (0..self.events.len()).collect();
        order.sort_by(|&a, &b| {
            self.events[a]
                .time
                .total_cmp(&self.events[b].time)
                .then(a.cmp(&b))
        });
        // Group into happenings: everything within tolerance/10 of the group's first event
        // (`struct after`, Plan.h).
        let window = self.tolerance / 10.0;
        let mut happenings: Vec<(f64, Vec<usize>)> = Vec::new();
        for &e in &order {
            let t = self.events[e].time;
            match happenings.last_mut() {
                Some((t0, evs)) if t <= *t0 + window => evs.push(e),
                _ => happenings.push((t, vec![e])),
            }
        }
        // The last time of a plan step (not a TIL); later happenings are "after the plan".
        let last_real = order
            .iter()
            .rev()
            .map(|&e| &self.events[e])
            .find(|e| e.kind != EventKind::TimedLiteral)
            .map(|e| e.time);
        let count = happenings.len();
        let makespan = match last_real {
            Some(d) => happenings
                .iter()
                .rev()
                .find(|(t, _)| *t <= d)
                .map_or(0.0, |(t, _)| *t),
            None => 0.0,
        };

        let mut context: Vec<Monitor> = Vec::new();
        let mut own = Ownership::default();
        let mut record = Record::default();
        let mut snapshot: Option<State> = None;
        for k in 0..count {
            let time = happenings[k].0;
            let evs = std::mem::take(&mut happenings[k].1);
            let after_plan = last_real.is_none_or(|d| time > d);
            if k > 0 && !context.is_empty() {
                let prev = happenings[k - 1].0;
                if let Err(f) = self.check_monitors(&context, time, prev, &record) {
                    return invalid(f, count, makespan);
                }
            }
            if after_plan && snapshot.is_none() {
                snapshot = Some(self.state.clone());
            }
            // VAL's `adjustContext`, before the happening executes.
            for &e in &evs {
                let ev = &self.events[e];
                let Some(r) = ev.run else { continue };
                match ev.kind {
                    EventKind::Start => {
                        if self.runs[r].inv.is_some() {
                            context.push(Monitor::Invariant(r));
                        }
                        for s in self.runs[r].spanning.clone() {
                            context.push(Monitor::Spanning(s));
                        }
                    }
                    EventKind::End => {
                        context.retain(|m| *m != Monitor::Invariant(r));
                        for s in self.runs[r].spanning.clone() {
                            if let Some(p) = context.iter().position(|m| *m == Monitor::Spanning(s))
                            {
                                context.remove(p);
                            }
                        }
                    }
                    EventKind::Action | EventKind::TimedLiteral => {}
                }
            }
            if let Err(f) = self.check_happening(time, &evs) {
                return invalid(f, count, makespan);
            }
            self.state.time = time;
            if let Err(f) = self.apply_happening(time, &evs, &mut own, &mut record) {
                return invalid(f, count, makespan);
            }
        }

        let end_time = happenings.last().map_or(0.0, |h| h.0);
        match self.state.check(goal) {
            Ok(true) => {}
            Ok(false) => {
                let mut goals = Vec::new();
                self.unsatisfied(goal, &mut goals);
                return invalid(
                    failure(
                        end_time,
                        None,
                        None,
                        FailureKind::GoalNotSatisfied { goals },
                    ),
                    count,
                    makespan,
                );
            }
            Err(e) => {
                let kind = self.eval_failure(e, "the goal");
                return invalid(failure(end_time, None, None, kind), count, makespan);
            }
        }
        let final_state = snapshot.as_ref().unwrap_or(&self.state);
        let value = match metric {
            Some(m) => match final_state.eval(m) {
                Ok(v) => v,
                Err(e) => {
                    let kind = self.eval_failure(e, "the metric");
                    return invalid(failure(end_time, None, None, kind), count, makespan);
                }
            },
            None => step_count,
        };
        Report {
            valid: true,
            value: Some(value),
            failure: None,
            happenings: count,
            makespan,
        }
    }

    /// The top-level conjuncts of the goal that are false.
    fn unsatisfied(&self, g: &GCond, out: &mut Vec<String>) {
        match g {
            GCond::And(cs) => {
                for c in cs {
                    if !self.state.check(c).unwrap_or(false) {
                        self.unsatisfied(c, out);
                    }
                }
            }
            _ => out.push(self.explain(g)),
        }
    }

    /// VAL's invariant happening between two regular ones: every running action's `over all`
    /// condition in the state after the previous happening, and the `over all` parts of
    /// spanning conditional effects.
    fn check_monitors(
        &mut self,
        context: &[Monitor],
        time: f64,
        prev_time: f64,
        record: &Record,
    ) -> Result<(), Failure> {
        self.state.time = time;
        for m in context {
            match *m {
                Monitor::Invariant(r) => {
                    let Some(inv) = self.runs[r].inv.as_ref() else {
                        continue;
                    };
                    let run_fail = |kind| Failure {
                        time: prev_time,
                        step: Some(self.runs[r].step),
                        action: Some(self.runs[r].name.to_string()),
                        event: None,
                        kind,
                    };
                    match self.state.check(inv) {
                        Ok(true) => {}
                        Ok(false) => {
                            let condition = self.explain(inv);
                            let broken_by = self.blame(inv, record);
                            return Err(run_fail(FailureKind::InvariantViolated {
                                condition,
                                broken_by,
                            }));
                        }
                        Err(e) => {
                            return Err(run_fail(self.eval_failure(e, "an over all condition")));
                        }
                    }
                }
                Monitor::Spanning(s) => {
                    let sp = &self.spanning[s];
                    let Some(inv) = sp.when.inv.as_ref() else {
                        continue;
                    };
                    if !sp.status {
                        continue;
                    }
                    match self.state.check(inv) {
                        Ok(true) => {}
                        Ok(false) => self.spanning[s].status = false,
                        Err(e) => {
                            let r = sp.run;
                            return Err(Failure {
                                time: prev_time,
                                step: Some(self.runs[r].step),
                                action: Some(self.runs[r].name.to_string()),
                                event: None,
                                kind: self.eval_failure(
                                    e,
                                    "the over all condition of a conditional effect",
                                ),
                            });
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The events of the last happening that changed something `inv` reads.
    fn blame(&self, inv: &GCond, record: &Record) -> Option<String> {
        let (mut atoms, mut fluents) = (Vec::new(), Vec::new());
        reads(inv, &mut atoms, &mut fluents);
        let mut who: Vec<Owner> = Vec::new();
        let mut note = |o: Owner| {
            if !who.contains(&o) {
                who.push(o);
            }
        };
        for (a, o) in record.dels.iter().chain(&record.adds) {
            if atoms.contains(a) {
                note(*o);
            }
        }
        for (f, _, _, o) in &record.updates {
            if fluents.contains(f) {
                note(*o);
            }
        }
        if who.is_empty() {
            return None;
        }
        Some(
            who.iter()
                .map(|o| self.label(*o))
                .collect::<Vec<_>>()
                .join(", "),
        )
    }

    /// VAL's `Happening::canHappen`: every event's conditions in the state before it.
    fn check_happening(&mut self, time: f64, evs: &[usize]) -> Result<(), Failure> {
        for &e in evs {
            let ev = &self.events[e];
            if ev.kind == EventKind::Start
                && let Some(r) = ev.run
            {
                for s in self.runs[r].spanning.clone() {
                    let status = match self.spanning[s].when.init.as_ref() {
                        None => true,
                        Some(c) => match self.state.check(c) {
                            Ok(b) => b,
                            Err(err) => {
                                let kind =
                                    self.eval_failure(err, "the condition of a conditional effect");
                                return Err(self.event_failure(time, e, kind));
                            }
                        },
                    };
                    self.spanning[s].status = status;
                }
            }
            let ev = &self.events[e];
            for d in ev.durs {
                let bound = match self.state.eval(&d.rhs) {
                    Ok(b) => b,
                    Err(err) => {
                        let kind = self.eval_failure(err, "the duration constraint");
                        return Err(self.event_failure(time, e, kind));
                    }
                };
                let actual = ev.duration;
                let tol = self.tolerance;
                let ok = match d.op {
                    CompOp::Gt => actual > bound,
                    CompOp::Lt => actual < bound,
                    CompOp::Ge => tol >= bound - actual,
                    CompOp::Le => actual - bound <= tol,
                    CompOp::Eq => (actual - bound).abs() < tol,
                };
                if !ok {
                    let show = Show(self.tables);
                    let constraint =
                        format!("({} ?duration {})", d.op.symbol(), show.expr_string(&d.rhs));
                    let tolerance = if matches!(d.op, CompOp::Gt | CompOp::Lt) {
                        0.0
                    } else {
                        tol
                    };
                    return Err(self.event_failure(
                        time,
                        e,
                        FailureKind::BadDuration {
                            actual,
                            constraint,
                            bound,
                            tolerance,
                        },
                    ));
                }
            }
            if let Some(pre) = &ev.pre {
                match self.state.check(pre) {
                    Ok(true) => {}
                    Ok(false) => {
                        let condition = self.explain(pre);
                        let timing = ev.kind;
                        return Err(self.event_failure(
                            time,
                            e,
                            FailureKind::UnsatisfiedPrecondition { timing, condition },
                        ));
                    }
                    Err(err) => {
                        let kind = self.eval_failure(err, "a condition");
                        return Err(self.event_failure(time, e, kind));
                    }
                }
            }
        }
        Ok(())
    }

    /// VAL's `Happening::applyTo`: ownership (mutex) checks, then all deletes, all adds and
    /// the numeric updates, every right-hand side evaluated in the state before.
    fn apply_happening(
        &mut self,
        time: f64,
        evs: &[usize],
        own: &mut Ownership,
        record: &mut Record,
    ) -> Result<(), Failure> {
        own.clear();
        record.clear();
        let n = self.events.len() as Owner;
        // Conditions are claimed only when the happening has more than one event.
        let mark = evs.len() > 1;
        if mark {
            for &e in evs {
                let by = e as Owner;
                let ev = &self.events[e];
                if ev.kind == EventKind::Start
                    && let Some(r) = ev.run
                {
                    for s in self.runs[r].spanning.clone() {
                        if let Some(c) = &self.spanning[s].when.init {
                            let _ = own.mark_cond(by, c);
                        }
                    }
                }
                if let Some(pre) = &ev.pre {
                    let _ = own.mark_cond(by, pre);
                }
                for d in ev.durs {
                    let _ = own.mark_expr(by, &d.rhs);
                }
            }
        }
        for &e in evs {
            let ev = &self.events[e];
            let by = e as Owner;
            let mut result = self.effects(by, ev.effects, mark, own, record);
            if result.is_ok()
                && ev.kind == EventKind::End
                && let Some(r) = ev.run
            {
                for s in self.runs[r].spanning.clone() {
                    if self.spanning[s].status {
                        let sp_owner = n + s as Owner;
                        result = self.effects(
                            sp_owner,
                            &self.spanning[s].when.effects,
                            true,
                            own,
                            record,
                        );
                        if result.is_err() {
                            break;
                        }
                    }
                }
            }
            match result {
                Ok(()) => {}
                Err(Stop::Eval(err, context)) => {
                    let kind = self.eval_failure(err, context);
                    return Err(self.event_failure(time, e, kind));
                }
                Err(Stop::Conflict(mut c)) => {
                    // Report from a plan step's side when a TIL is refused.
                    let is_til = |o: Owner| {
                        self.events
                            .get(o as usize)
                            .is_some_and(|e| e.kind == EventKind::TimedLiteral)
                    };
                    if let Some(o) = c.other
                        && is_til(c.by)
                        && (o as usize) < self.events.len()
                        && !is_til(o)
                    {
                        c.other = Some(c.by);
                        c.by = o;
                    }
                    let other = match c.other {
                        Some(o) => self.label(o),
                        None => "itself (it changes the same thing twice, or reads and changes it \
                                 in incompatible ways)"
                            .to_string(),
                    };
                    let on = self.thing(c.on);
                    let culprit = if (c.by as usize) < self.events.len() {
                        c.by as usize
                    } else {
                        e
                    };
                    return Err(self.event_failure(
                        time,
                        culprit,
                        FailureKind::Mutex { other, on },
                    ));
                }
            }
        }
        for (a, _) in &record.dels {
            self.state.set(*a, false);
        }
        for (a, _) in &record.adds {
            self.state.set(*a, true);
        }
        for (f, op, v, _) in &record.updates {
            self.state.update(*f, *op, *v);
        }
        Ok(())
    }

    /// VAL's `Action::handleEffects`.
    fn effects(
        &self,
        by: Owner,
        effs: &GEffects,
        mark: bool,
        own: &mut Ownership,
        record: &mut Record,
    ) -> Result<(), Stop> {
        for &a in &effs.adds {
            own.add(by, a)?;
            record.adds.push((a, by));
        }
        for &a in &effs.dels {
            own.del(by, a)?;
            record.dels.push((a, by));
        }
        for (c, sub) in &effs.conds {
            let holds = self
                .state
                .check(c)
                .map_err(|e| Stop::Eval(e, "the condition of a conditional effect"))?;
            if holds {
                if mark {
                    own.mark_cond(by, c)?;
                }
                self.effects(by, sub, mark, own, record)?;
            }
        }
        for asg in &effs.assigns {
            let v = self
                .state
                .eval(&asg.rhs)
                .map_err(|e| Stop::Eval(e, "a numeric effect"))?;
            if asg.op == AssignOp::ScaleDown && v == 0.0 {
                return Err(Stop::Eval(EvalError::DivisionByZero, "a scale-down effect"));
            }
            own.update(by, asg.fluent, asg.op, &asg.rhs)?;
            record.updates.push((asg.fluent, asg.op, v, by));
        }
        for f in &effs.foralls {
            self.effects(by, f, mark, own, record)?;
        }
        Ok(())
    }
}
