//! Stage 5 — automatic problem construction (SPEC §3): the coarse plan becomes a PDDL 2.1
//! temporal domain and problem, in two forms.
//!
//! Each behavior instance is one durative action (`b03_blind_move`), so every instance keeps
//! its own computed numbers and the plan maps back by name. Windows become timed initial
//! literals (a behavior bound to window k holds its own `(in_window_k)`), ordering becomes
//! `done_*` propositions, releases, deadlines and pins become timed literals, energy is the
//! fluent `(energy)` in percent, and insertable behaviors (charge) are free actions, one per
//! slot. The *extended* form names procedures (`(:processes ...)`); the *standard* form has
//! the numbers filled in and is what the planner and the validator read. Both pass
//! `pddl::check_domain` and `pddl::check_problem`.
//!
//! Design: docs/design/problem-construction.md

use crate::expand::{
    CoarsePlan, Ctx, EPSILON, InsertSlot, Insertable, MIN_INSERTED_DURATION, PlannedBehavior,
    SimState, StageError, round_ms,
};
use pddl::{
    ActionDef, ArithOp, AssignOp, Atom, CompOp, Condition, Domain, DurCondition, DurEffect,
    DurationConstraint, DurativeAction, Effect, FluentRef, InitElement, Instant, Literal, Metric,
    Name, NumExpr, Optimization, Problem, Requirement, RequirementDecl, Signature, Span, Term,
    Timing, Type, Typed,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

// Kept here as well: it was stage 5's before it moved to the module that owns the behavior.
pub use crate::expand::energy_needed;

/// What a PDDL action stands for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "of", rename_all = "snake_case")]
pub enum ActionRole {
    /// A behavior instance, by id.
    Behavior(String),
    /// A free action of an insertable behavior kind.
    Insert(String),
    /// A free action of an insertable behavior kind whose sized parameter (a charge's
    /// `target`) the planner chose: this value ([`crate::model::Sizing`]).
    Sized {
        /// The behavior kind.
        behavior: String,
        /// The value of its sized parameter.
        target: f64,
    },
}

/// Stage 5's result: the two forms of domain and problem, and how to read a plan back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProblemFiles {
    /// Standard PDDL 2.1 domain (numbers filled in).
    pub standard_domain: String,
    /// Standard PDDL 2.1 problem.
    pub standard_problem: String,
    /// Extended domain (`:processes`, procedures by name).
    pub extended_domain: String,
    /// Extended problem (the same objects, facts and timed literals).
    pub extended_problem: String,
    /// PDDL action name → what it stands for.
    pub actions: BTreeMap<String, ActionRole>,
    /// The standard form as stage 5 built it ([`Built`]); never stored.
    #[serde(skip)]
    pub built: Built,
}

/// The standard form's domain and problem as stage 5 built them, so that stage 6 in the
/// same process solves them without reading the text again: the printer keeps
/// `parse(print(x)) == x`, so they are what reading the text would give. Files read from
/// storage have none, and stage 6 reads their text; so do files whose text was changed
/// after stage 5 (the texts they were built as are kept to compare). No part of the files'
/// equality.
#[derive(Clone, Default)]
pub struct Built(Option<Arc<BuiltForm>>);

/// One form as built, and the text it was printed as.
struct BuiltForm {
    parsed: Arc<(pddl::Domain, pddl::Problem)>,
    domain_text: String,
    problem_text: String,
}

impl PartialEq for Built {
    fn eq(&self, _: &Built) -> bool {
        true
    }
}

impl std::fmt::Debug for Built {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Built(..)"
        } else {
            "Built(none)"
        })
    }
}

/// A PDDL name from free text: lower case, `[a-z0-9_-]`, starting with a letter.
pub fn pddl_name(s: &str) -> String {
    let mut out: String = s
        .to_lowercase()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if !out.starts_with(|c: char| c.is_ascii_alphabetic()) {
        out.insert(0, 'x');
    }
    out
}

/// Formats a PDDL number with at most three decimals.
fn num(x: f64) -> String {
    pddl::print::format_number(round_ms(x))
}

/// Rounds up to the millisecond (a duration or threshold never gets shorter or lower).
fn ceil_ms(x: f64) -> f64 {
    (x * 1000.0 - 1e-6).ceil() / 1000.0
}

struct Names {
    waypoints: BTreeMap<String, String>,
}

impl Names {
    fn new(ctx: &Ctx) -> Self {
        let mut used = BTreeSet::new();
        let mut waypoints = BTreeMap::new();
        for w in &ctx.job.map.waypoints {
            let mut n = pddl_name(&w.name);
            while !used.insert(n.clone()) || n == "object" {
                n.push('_');
            }
            waypoints.insert(w.name.clone(), n);
        }
        Names { waypoints }
    }
}

/// Stage 5 — automatic problem construction: both forms of domain and problem from the
/// coarse plan, built as `pddl::ast` trees, printed, and checked with `pddl::check_*`.
pub fn problem_construction(
    ctx: &Ctx,
    coarse: &CoarsePlan,
    initial: &SimState,
    problem_name: &str,
) -> Result<ProblemFiles, StageError> {
    let mut c = Construction::new(ctx, coarse, initial);
    c.resumption();
    for (i, b) in coarse.behaviors.iter().enumerate() {
        c.behavior(i, b);
    }
    for ins in &coarse.insertable {
        c.insertable(ins);
    }
    c.windows();
    c.initial_state();
    c.finish(problem_name)
}

/// What stage 5 gathers, phase by phase, before it writes the two forms: the domain's
/// predicates and processes, each form's actions, and the problem's facts and goal (the
/// problem is the same in both forms).
struct Construction<'a> {
    ctx: &'a Ctx<'a>,
    coarse: &'a CoarsePlan,
    initial: &'a SimState,
    names: Names,
    /// The reported time of a planning round from telemetry; `None` from the day's start.
    resume: Option<f64>,
    /// Per behavior, the ids its library's `after`/`before` constraints order it after.
    extra: Vec<BTreeSet<String>>,
    /// The windows some behavior is bound to: each gets its own fact.
    bound: BTreeSet<usize>,
    predicates: Vec<Signature>,
    init: Vec<InitElement>,
    /// Timed initial literals, sorted by time when the problem is written.
    tils: Vec<(f64, Literal)>,
    goal: Vec<Condition>,
    standard: Vec<ActionDef>,
    extended: Vec<ActionDef>,
    processes: BTreeSet<String>,
    actions: BTreeMap<String, ActionRole>,
}

/// One durative action's conditions and effects, shared by both forms until its duration
/// and energy effect, which differ, are added ([`Construction::push_action`]).
#[derive(Default)]
struct Parts {
    condition: Vec<DurCondition>,
    effect: Vec<DurEffect>,
}

impl Parts {
    fn need(&mut self, timing: Timing, c: Condition) {
        self.condition
            .push(DurCondition::Timed(timing, c, Span::default()));
    }

    /// `fact` at start, over all and at end.
    fn hold(&mut self, fact: &Atom) {
        for t in [Timing::AtStart, Timing::OverAll, Timing::AtEnd] {
            self.need(t, holds(fact));
        }
    }

    fn add(&mut self, at: Instant, e: Effect) {
        self.effect.push(DurEffect::Timed(at, e, Span::default()));
    }

    /// The `(idle)` token: taken at the start, given back at the end.
    fn occupy(&mut self) {
        self.need(Timing::AtStart, holds(&fact("idle")));
        self.add(
            Instant::Start,
            Effect::Delete(fact("idle"), Span::default()),
        );
        self.add(Instant::End, Effect::Add(fact("idle")));
    }
}

/// A PDDL action's energy effect in each form: the standard one with the number, the
/// extended one naming its procedure.
type EnergyEffects = (Option<Effect>, Option<Effect>);

/// One free action of an insertable behavior: its slot's fact and the level it charges to.
struct InsertVariant {
    name: String,
    role: ActionRole,
    fact: Option<Atom>,
    duration: NumExpr,
    level: Option<f64>,
}

impl<'a> Construction<'a> {
    fn new(ctx: &'a Ctx<'a>, coarse: &'a CoarsePlan, initial: &'a SimState) -> Self {
        Construction {
            ctx,
            coarse,
            initial,
            names: Names::new(ctx),
            resume: None,
            extra: ordering_constraints(ctx, coarse),
            bound: BTreeSet::new(),
            predicates: vec![
                signature("idle"),
                signature("communication_accessible"),
                Signature {
                    name: Name::new("rover_at"),
                    parameters: vec![Typed {
                        name: Name::new("w"),
                        ty: Type::Name(Name::new("waypoint")),
                    }],
                },
            ],
            init: vec![InitElement::Atom(fact("idle"))],
            tils: Vec::new(),
            goal: Vec::new(),
            standard: Vec::new(),
            extended: Vec::new(),
            processes: BTreeSet::new(),
            actions: BTreeMap::new(),
        }
    }

    /// A planning round from telemetry starts at the reported time: nothing the planner
    /// places (a behavior or an inserted charge) may start before it, as that is the past.
    fn resumption(&mut self) {
        self.resume = (self.initial.time > 0.0).then(|| round_ms(self.initial.time));
        if let Some(r) = self.resume {
            self.declare("resumed");
            if r - EPSILON > 0.0 {
                self.at(r - EPSILON, true, fact("resumed"));
            } else {
                self.init.push(InitElement::Atom(fact("resumed")));
            }
        }
    }

    /// One behavior instance: its bookkeeping facts and its durative action in both forms.
    fn behavior(&mut self, i: usize, b: &PlannedBehavior) {
        let id = pddl_name(&b.id);
        if b.executed {
            // History: done, so what comes after it may start; no action to plan.
            self.declare(&format!("done_{id}"));
            self.init
                .push(InitElement::Atom(fact(&format!("done_{id}"))));
            return;
        }
        let name = pddl_name(&format!("{}_{}", b.id, b.behavior));
        self.actions
            .insert(name.clone(), ActionRole::Behavior(b.id.clone()));
        let parts = self.instance_parts(i, b, &id);
        let (standard, extended) = self.energy_effects(i, b);
        let kind = pddl_name(&b.behavior);
        self.processes.insert(format!("{kind}_duration"));
        if extended.is_some() {
            self.processes.insert(format!("{kind}_energy"));
        }
        let duration = number(ceil_ms(b.duration.max(0.001)));
        let procedure = NumExpr::Procedure(Name::new(format!("{kind}_duration")));
        self.push_action(&name, &parts, (duration, standard), (procedure, extended));
    }

    /// The conditions and effects of an instance's action, in the order the rules give
    /// them: run once, in order, in its window, within its release and deadline, where it
    /// stands, with the charge it needs.
    fn instance_parts(&mut self, i: usize, b: &PlannedBehavior, id: &str) -> Parts {
        let (todo, done) = (format!("todo_{id}"), format!("done_{id}"));
        self.declare(&todo);
        self.declare(&done);
        self.init.push(InitElement::Atom(fact(&todo)));
        self.goal.push(holds(&fact(&done)));
        let mut parts = Parts::default();
        parts.need(Timing::AtStart, holds(&fact("idle")));
        parts.need(Timing::AtStart, holds(&fact(&todo)));
        parts.add(
            Instant::Start,
            Effect::Delete(fact("idle"), Span::default()),
        );
        parts.add(Instant::Start, Effect::Delete(fact(&todo), Span::default()));
        parts.add(Instant::End, Effect::Add(fact("idle")));
        parts.add(Instant::End, Effect::Add(fact(&done)));
        if self.resume.is_some() {
            parts.need(Timing::AtStart, holds(&fact("resumed")));
        }
        self.ordering(i, &mut parts);
        self.link(b, &mut parts);
        self.time_gates(b, id, &mut parts);
        self.position(b, &mut parts);
        let need = energy_needed(self.ctx, b);
        if need > 0.0 && b.pinned.is_none() {
            parts.need(Timing::AtStart, energy_at_least(ceil_ms(need)));
        }
        parts
    }

    /// Ordering: the predecessor in the operator's order, and the constraints.
    fn ordering(&mut self, i: usize, parts: &mut Parts) {
        let mut needs = std::mem::take(&mut self.extra[i]);
        if i > 0 {
            needs.insert(pddl_name(&self.coarse.behaviors[i - 1].id));
        }
        for n in &needs {
            parts.need(Timing::AtStart, holds(&fact(&format!("done_{n}"))));
        }
    }

    /// The link a behavior needs: its own window's fact if it is bound to one, else any
    /// window's.
    fn link(&mut self, b: &PlannedBehavior, parts: &mut Parts) {
        let link = match b.window {
            Some(k) => {
                self.bound.insert(k);
                Some(fact(&format!("in_window_{k}")))
            }
            None => b.comm_window.then(|| fact("communication_accessible")),
        };
        if let Some(f) = link {
            parts.hold(&f);
        }
    }

    /// Release, pin and deadline, each a timed literal and a condition on it.
    fn time_gates(&mut self, b: &PlannedBehavior, id: &str, parts: &mut Parts) {
        // The literal comes one ε before the earliest start, as the start that reads it is
        // a happening of its own.
        let release = b.pinned.or(b.release).map(|r| round_ms(r) - EPSILON);
        if let Some(r) = release.filter(|r| *r > 0.0) {
            let released = format!("released_{id}");
            self.declare(&released);
            self.at(r, true, fact(&released));
            parts.need(Timing::AtStart, holds(&fact(&released)));
        }
        if let Some(p) = b.pinned {
            let unstarted = format!("unstarted_{id}");
            self.declare(&unstarted);
            self.init.push(InitElement::Atom(fact(&unstarted)));
            self.at(round_ms(p) + EPSILON, false, fact(&unstarted));
            parts.need(Timing::AtStart, holds(&fact(&unstarted)));
        }
        if let Some(d) = b.deadline {
            let open = format!("open_{id}");
            self.declare(&open);
            let close = round_ms(d + 0.001);
            if close > 0.0 {
                self.init.push(InitElement::Atom(fact(&open)));
                self.at(close, false, fact(&open));
            }
            parts.need(Timing::AtEnd, holds(&fact(&open)));
        }
    }

    /// Where the behavior stands, or where it moves from and to.
    fn position(&self, b: &PlannedBehavior, parts: &mut Parts) {
        // A move may start off the waypoints (a planning round from a reported position
        // between them) and still arrive at one, which what follows it needs.
        let waypoint = |w: &Option<String>| w.as_ref().and_then(|w| self.names.waypoints.get(w));
        let (before, after) = (waypoint(&b.position_before), waypoint(&b.position_after));
        if b.position_before.is_some() && b.position_before == b.position_after {
            if let Some(w) = before {
                parts.need(Timing::AtStart, holds(&rover_at(w)));
                parts.need(Timing::OverAll, holds(&rover_at(w)));
            }
            return;
        }
        if let Some(w) = before {
            parts.need(Timing::AtStart, holds(&rover_at(w)));
            parts.add(Instant::Start, Effect::Delete(rover_at(w), Span::default()));
        }
        if let Some(w) = after {
            parts.add(Instant::End, Effect::Add(rover_at(w)));
        }
    }

    /// An instance's energy effect at its end, in each form.
    fn energy_effects(&self, i: usize, b: &PlannedBehavior) -> EnergyEffects {
        // The idle before the next behavior is this one's too: the charge it draws
        // while the rover waits (for a window, a release) comes with this end, so that the
        // next start, its threshold and any charge in between see it.
        let idle_after = self
            .coarse
            .behaviors
            .get(i + 1)
            .map_or(0.0, PlannedBehavior::idle_drain);
        let max = self.ctx.job.rover.energy_max;
        let delta = round_ms(b.energy_delta() + idle_after);
        let procedure = format!("{}_energy", pddl_name(&b.behavior));
        // A charge to a target, pinned as an instance in a later iteration, still charges to
        // its target: the rover's charge before it includes idle time the PDDL does not
        // count, so a fixed increase would leave the problem short of what the plan had.
        // Its own end charge: a sized charge's target is its own, not the default.
        let target = self
            .coarse
            .insertable
            .iter()
            .find(|i| i.behavior == b.behavior)
            .and_then(|i| i.target)
            .filter(|_| b.energy_delta() > 0.0)
            .map(|_| b.energy_end);
        if b.pinned.is_some() {
            both(assign_energy((b.energy_end + idle_after).clamp(0.0, max)))
        } else if let Some(t) = target {
            both(assign_energy((t + idle_after).clamp(0.0, max)))
        } else {
            change_energy(delta, &procedure)
        }
    }

    /// An insertable behavior: one free action per slot and level.
    fn insertable(&mut self, ins: &Insertable) {
        let Some(est) = &ins.estimate else { return };
        for v in self.insert_variants(ins, est) {
            self.insert_action(est, v);
        }
    }

    /// The actions of an insertable behavior, with their slot facts declared.
    fn insert_variants(&mut self, ins: &Insertable, est: &PlannedBehavior) -> Vec<InsertVariant> {
        let base = pddl_name(&ins.behavior);
        // One action per slot in which it can be inserted, gated by the slot's own fact and
        // lasting the slot's longest duration; without slots (a plan stored before them),
        // one action anywhere with the estimate's duration.
        let slots: Vec<(String, Option<Atom>, Option<&InsertSlot>)> = match &ins.slots {
            None => vec![(base, None, None)],
            Some(slots) => slots
                .iter()
                .enumerate()
                .map(|(k, slot)| {
                    let an = if slots.len() == 1 {
                        base.clone()
                    } else {
                        format!("{base}_s{k}")
                    };
                    (an.clone(), Some(self.slot_fact(&an, slot)), Some(slot))
                })
                .collect(),
        };
        // A sized charge: one action per level the planner may charge to (`charge_s3_to85`).
        let levels: Vec<Option<f64>> = match ins.target {
            Some(_) if !ins.levels.is_empty() => ins.levels.iter().map(|l| Some(*l)).collect(),
            t => vec![t],
        };
        let sized = levels.len() > 1;
        let each = slots.iter().flat_map(|(an, fact, slot)| {
            levels.iter().map(move |&level| {
                let (name, role) = match level {
                    Some(target) if sized => (
                        format!("{an}_to{}", num(target).replace('.', "_")),
                        ActionRole::Sized {
                            behavior: ins.behavior.clone(),
                            target,
                        },
                    ),
                    _ => (an.clone(), ActionRole::Insert(ins.behavior.clone())),
                };
                InsertVariant {
                    name,
                    role,
                    fact: fact.clone(),
                    duration: insert_duration(est, *slot, level),
                    level,
                }
            })
        });
        each.collect()
    }

    /// A slot's own fact, true from one ε before the slot opens to one ε after it closes.
    fn slot_fact(&mut self, action: &str, slot: &InsertSlot) -> Atom {
        let name = format!("slot_{action}");
        self.declare(&name);
        let open = round_ms(slot.from) - EPSILON;
        if open > self.resume.unwrap_or(0.0) {
            self.at(open, true, fact(&name));
        } else {
            self.init.push(InitElement::Atom(fact(&name)));
        }
        self.at(round_ms(slot.to) + EPSILON, false, fact(&name));
        fact(&name)
    }

    /// One free action of an insertable behavior, in both forms.
    fn insert_action(&mut self, est: &PlannedBehavior, v: InsertVariant) {
        let an = v.name;
        self.actions.insert(an.clone(), v.role);
        let mut parts = Parts::default();
        parts.occupy();
        if let Some(f) = &v.fact {
            parts.need(Timing::AtStart, holds(f));
            // The slot was found from the floor up (`insertion_slots`): a charge from
            // less is not known to reach its target before the Sun fails it.
            if v.level.is_some() {
                let from = self.ctx.job.rover.energy_floor.min(est.state_before.energy);
                parts.need(Timing::AtStart, energy_at_least(from));
            }
        }
        if self.resume.is_some() {
            parts.need(Timing::AtStart, holds(&fact("resumed")));
        }
        if est.comm_window {
            parts.hold(&fact("communication_accessible"));
        }
        let (standard, extended) = match v.level {
            Some(t) => {
                parts.need(Timing::AtStart, energy_compare(CompOp::Lt, t));
                both(assign_energy(t))
            }
            None => {
                let d = round_ms(est.energy_delta());
                if d != 0.0 {
                    self.processes.insert(format!("{an}_energy"));
                }
                change_energy(d, &format!("{an}_energy"))
            }
        };
        self.processes.insert(format!("{an}_duration"));
        let procedure = NumExpr::Procedure(Name::new(format!("{an}_duration")));
        self.push_action(&an, &parts, (v.duration, standard), (procedure, extended));
    }

    /// Windows: the link (merged where forecasts overlap), and each bound window's own fact.
    fn windows(&mut self) {
        let mut link: Vec<(f64, f64)> = Vec::new();
        for &(a, b) in &self.ctx.job.windows {
            let (a, b) = (round_ms(a), round_ms(b));
            match link.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => link.push((a, b)),
            }
        }
        let mut spans: Vec<(String, (f64, f64))> = link
            .into_iter()
            .map(|w| ("communication_accessible".to_string(), w))
            .collect();
        for k in self.bound.clone() {
            if let Some(&(a, b)) = self.ctx.job.windows.get(k) {
                self.declare(&format!("in_window_{k}"));
                spans.push((format!("in_window_{k}"), (round_ms(a), round_ms(b))));
            }
        }
        for (name, (open, close)) in spans {
            if close <= 0.0 {
                continue;
            }
            if open <= 0.0 {
                self.init.push(InitElement::Atom(fact(&name)));
            } else {
                self.at(open, true, fact(&name));
            }
            self.at(close, false, fact(&name));
        }
    }

    /// Where the rover starts and with what charge.
    fn initial_state(&mut self) {
        if let Some(w) = self
            .initial
            .waypoint
            .as_ref()
            .and_then(|w| self.names.waypoints.get(w))
        {
            self.init.push(InitElement::Atom(rover_at(w)));
        }
        // The idle before the first behavior planned (from the round's start, or after the
        // behaviors done) has no behavior before it to carry it: the initial charge does.
        let first_idle = self
            .coarse
            .behaviors
            .iter()
            .find(|b| !b.executed)
            .map_or(0.0, PlannedBehavior::idle_drain);
        let energy0 = (self.initial.energy + first_idle).clamp(0.0, self.ctx.job.rover.energy_max);
        self.init.push(InitElement::Value(
            energy(),
            round_ms(energy0),
            Span::default(),
        ));
    }

    /// Both forms as trees, printed; the trees checked as the parser would check the text.
    fn finish(mut self, problem_name: &str) -> Result<ProblemFiles, StageError> {
        self.tils.sort_by(|x, y| x.0.total_cmp(&y.0));
        let domain_name = Name::new(pddl_name(&self.ctx.lib.library.name));
        let mut init = std::mem::take(&mut self.init);
        init.extend(
            self.tils
                .drain(..)
                .map(|(t, l)| InitElement::Timed(round_ms(t), l, Span::default())),
        );
        let problem = Problem {
            name: Name::new(pddl_name(problem_name)),
            domain: domain_name.clone(),
            requirements: Vec::new(),
            objects: Vec::new(),
            init,
            goal: Condition::And(std::mem::take(&mut self.goal), Span::default()),
            metric: Some(Metric {
                optimization: Optimization::Minimize,
                expr: NumExpr::TotalTime(Span::default()),
                span: Span::default(),
            }),
        };
        let (standard, extended) = (
            std::mem::take(&mut self.standard),
            std::mem::take(&mut self.extended),
        );
        let standard = self.domain(&domain_name, standard, false);
        let extended = self.domain(&domain_name, extended, true);
        let problem_text = pddl::print_problem(&problem);
        let files = ProblemFiles {
            standard_domain: pddl::print_domain(&standard),
            standard_problem: problem_text.clone(),
            extended_domain: pddl::print_domain(&extended),
            extended_problem: problem_text,
            actions: self.actions,
            built: Built::default(),
        };
        check_pair(
            "extended",
            &extended,
            &problem,
            &files.extended_domain,
            &files.extended_problem,
        )?;
        check_pair(
            "standard",
            &standard,
            &problem,
            &files.standard_domain,
            &files.standard_problem,
        )?;
        // The printer's promise, parse(print(x)) == x, is what lets stage 6 read the text.
        debug_assert!(pddl::parse_domain(&files.standard_domain).is_ok_and(|d| d == standard));
        debug_assert!(pddl::parse_domain(&files.extended_domain).is_ok_and(|d| d == extended));
        debug_assert!(pddl::parse_problem(&files.standard_problem).is_ok_and(|p| p == problem));
        Ok(ProblemFiles {
            built: Built(Some(Arc::new(BuiltForm {
                parsed: Arc::new((standard, problem)),
                domain_text: files.standard_domain.clone(),
                problem_text: files.standard_problem.clone(),
            }))),
            ..files
        })
    }

    /// The domain of one form (`extended`: procedures by name, declared in `:processes`).
    fn domain(&self, name: &Name, actions: Vec<ActionDef>, extended: bool) -> Domain {
        let waypoint = || Type::Name(Name::new("waypoint"));
        Domain {
            name: name.clone(),
            requirements: [
                Requirement::Typing,
                Requirement::DurativeActions,
                Requirement::Fluents,
                Requirement::TimedInitialLiterals,
            ]
            .map(|requirement| RequirementDecl {
                requirement,
                span: Span::default(),
            })
            .to_vec(),
            types: vec![Typed {
                name: Name::new("waypoint"),
                ty: Type::object(),
            }],
            constants: (self.names.waypoints.values())
                .map(|w| Typed {
                    name: Name::new(w.as_str()),
                    ty: waypoint(),
                })
                .collect(),
            predicates: self.predicates.clone(),
            functions: vec![signature("energy")],
            processes: if extended {
                self.processes.iter().map(Name::new).collect()
            } else {
                Vec::new()
            },
            actions,
        }
    }

    /// The action in both forms: the same conditions and effects, each form with its own
    /// duration and energy effect.
    fn push_action(
        &mut self,
        name: &str,
        parts: &Parts,
        standard: (NumExpr, Option<Effect>),
        extended: (NumExpr, Option<Effect>),
    ) {
        let action = |(duration, energy): (NumExpr, Option<Effect>)| {
            let mut effect = parts.effect.clone();
            effect.extend(energy.map(|e| DurEffect::Timed(Instant::End, e, Span::default())));
            ActionDef::Durative(DurativeAction {
                name: Name::new(name),
                parameters: Vec::new(),
                duration: vec![DurationConstraint {
                    op: CompOp::Eq,
                    value: duration,
                    timing: None,
                    span: Span::default(),
                }],
                condition: DurCondition::And(parts.condition.clone(), Span::default()),
                effect: DurEffect::And(effect, Span::default()),
                span: Span::default(),
            })
        };
        self.standard.push(action(standard));
        self.extended.push(action(extended));
    }

    /// Declares a proposition of the domain.
    fn declare(&mut self, name: &str) {
        self.predicates.push(signature(name));
    }

    /// A timed initial literal: `fact` becomes true (`positive`) or false at `t`.
    fn at(&mut self, t: f64, positive: bool, atom: Atom) {
        self.tils.push((t, Literal { positive, atom }));
    }
}

/// Ordering beyond the chain: the library's after/before constraints, as the ids each
/// behavior must follow.
fn ordering_constraints(ctx: &Ctx, coarse: &CoarsePlan) -> Vec<BTreeSet<String>> {
    let lib = &ctx.lib.library;
    let mut extra: Vec<BTreeSet<String>> = vec![BTreeSet::new(); coarse.behaviors.len()];
    for (i, b) in coarse.behaviors.iter().enumerate() {
        let Some(kind) = lib.behavior(&b.behavior) else {
            continue;
        };
        for a in &kind.constraints.after {
            if let Some(p) = coarse.behaviors[..i].iter().rposition(|x| &x.behavior == a) {
                extra[i].insert(pddl_name(&coarse.behaviors[p].id));
            }
        }
        for k in &kind.constraints.before {
            if let Some(j) = coarse.behaviors[i + 1..]
                .iter()
                .position(|x| &x.behavior == k)
            {
                extra[i + 1 + j].insert(pddl_name(&b.id));
            }
        }
    }
    extra
}

/// How long an inserted action lasts: what a charge's deficit needs at its slot's rate, or
/// the slot's (the estimate's) duration.
fn insert_duration(
    est: &PlannedBehavior,
    slot: Option<&InsertSlot>,
    level: Option<f64>,
) -> NumExpr {
    match (level, slot.and_then(|s| s.per_percent)) {
        (Some(t), Some(k)) => {
            let op = |o, args| NumExpr::Op(o, args, Span::default());
            let deficit = op(ArithOp::Sub, vec![number(t), NumExpr::Fluent(energy())]);
            // Per-percent rates keep six decimals, rounded up: a charge never gets shorter.
            let rate = NumExpr::Number((k * 1e6).ceil() / 1e6, Span::default());
            op(
                ArithOp::Add,
                vec![
                    number(MIN_INSERTED_DURATION),
                    op(ArithOp::Mul, vec![deficit, rate]),
                ],
            )
        }
        _ => number(ceil_ms(slot.map_or(est.duration, |s| s.duration))),
    }
}

/// A proposition without arguments, as declared.
fn signature(name: &str) -> Signature {
    Signature {
        name: Name::new(name),
        parameters: Vec::new(),
    }
}

/// A proposition without arguments.
fn fact(name: &str) -> Atom {
    Atom {
        predicate: Name::new(name),
        args: Vec::new(),
        span: Span::default(),
    }
}

/// `(rover_at w)`.
fn rover_at(w: &str) -> Atom {
    Atom {
        predicate: Name::new("rover_at"),
        args: vec![Term::Const(Name::new(w))],
        span: Span::default(),
    }
}

fn holds(atom: &Atom) -> Condition {
    Condition::Atom(atom.clone())
}

/// A number as PDDL gets it: to the millisecond.
fn number(x: f64) -> NumExpr {
    NumExpr::Number(round_ms(x), Span::default())
}

/// `(energy)`, the rover's charge in percent.
fn energy() -> FluentRef {
    FluentRef {
        function: Name::new("energy"),
        args: Vec::new(),
        span: Span::default(),
    }
}

/// `(op (energy) x)`.
fn energy_compare(op: CompOp, x: f64) -> Condition {
    Condition::Compare(op, NumExpr::Fluent(energy()), number(x), Span::default())
}

/// `(>= (energy) x)`.
fn energy_at_least(x: f64) -> Condition {
    energy_compare(CompOp::Ge, x)
}

/// `(assign (energy) x)`.
fn assign_energy(x: f64) -> Effect {
    Effect::Numeric(AssignOp::Assign, energy(), number(x), Span::default())
}

/// The same effect in both forms.
fn both(e: Effect) -> EnergyEffects {
    (Some(e.clone()), Some(e))
}

/// A net change of `delta`: by the number in the standard form, by the procedure in the
/// extended one (the procedure's value carries the sign); none for no change.
fn change_energy(delta: f64, procedure: &str) -> EnergyEffects {
    let numeric = |op, x| Effect::Numeric(op, energy(), x, Span::default());
    let standard = if delta < 0.0 {
        numeric(AssignOp::Decrease, number(-delta))
    } else if delta > 0.0 {
        numeric(AssignOp::Increase, number(delta))
    } else {
        return (None, None);
    };
    let extended = numeric(AssignOp::Increase, NumExpr::Procedure(Name::new(procedure)));
    (Some(standard), Some(extended))
}

/// Parses and checks both forms; any fault is an hpom bug, reported, never ignored. Returns
/// the standard form, parsed.
pub fn verify(files: &ProblemFiles) -> Result<(pddl::Domain, pddl::Problem), StageError> {
    parse_checked("extended", &files.extended_domain, &files.extended_problem)?;
    parse_checked("standard", &files.standard_domain, &files.standard_problem)
}

/// Parses and checks the standard form only: what stage 6 solves. Stage 5 verified both
/// forms when it wrote them ([`verify`]), and the extended form is an artifact that nothing
/// after it reads, so parsing it again at each solve (a third of stage 6's parsing) was
/// wasted. Files stage 5 built in this process are taken as built ([`Built`]): stage 5
/// checked them.
pub fn verify_standard(
    files: &ProblemFiles,
) -> Result<Arc<(pddl::Domain, pddl::Problem)>, StageError> {
    match &files.built.0 {
        Some(b)
            if b.domain_text == files.standard_domain
                && b.problem_text == files.standard_problem =>
        {
            Ok(Arc::clone(&b.parsed))
        }
        _ => {
            parse_checked("standard", &files.standard_domain, &files.standard_problem).map(Arc::new)
        }
    }
}

/// One form's domain and problem, parsed and checked (`which` names the form in a fault).
fn parse_checked(
    which: &str,
    d: &str,
    p: &str,
) -> Result<(pddl::Domain, pddl::Problem), StageError> {
    let domain = pddl::parse_domain(d)
        .map_err(|e| StageError::Pddl(format!("{which} domain: {}", e.render("domain.pddl", d))))?;
    let problem = pddl::parse_problem(p).map_err(|e| {
        StageError::Pddl(format!("{which} problem: {}", e.render("problem.pddl", p)))
    })?;
    check_pair(which, &domain, &problem, d, p)?;
    Ok((domain, problem))
}

/// Checks one form's domain and problem, each fault rendered against the text its span
/// points into (`d`, `p`: the printed domain and problem).
fn check_pair(
    which: &str,
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    d: &str,
    p: &str,
) -> Result<(), StageError> {
    // Each fault rendered against the text its span points into (a problem's faults were
    // rendered against the domain's text, at the wrong line).
    if let Some(f) = pddl::check_domain(domain).first() {
        return Err(StageError::Pddl(format!(
            "{which}: {}",
            f.render("domain.pddl", d)
        )));
    }
    if let Some(f) = pddl::check_problem(domain, problem).first() {
        return Err(StageError::Pddl(format!(
            "{which}: {}",
            f.render("problem.pddl", p)
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOMAIN: &str = "(define (domain d)\n  (:requirements :strips)\n  (:predicates (p))\n  (:action a :parameters () :precondition (p) :effect (not (p))))\n";

    fn files(standard_problem: &str, extended_problem: &str) -> ProblemFiles {
        ProblemFiles {
            standard_domain: DOMAIN.into(),
            standard_problem: standard_problem.into(),
            extended_domain: DOMAIN.into(),
            extended_problem: extended_problem.into(),
            actions: BTreeMap::new(),
            built: Built::default(),
        }
    }

    const GOOD: &str = "(define (problem q) (:domain d)\n  (:init (p))\n  (:goal (not (p))))\n";
    const BAD: &str = "(define (problem q) (:domain d)\n  (:init (p))\n  (:goal (nosuch)))\n";

    /// A fault of a problem is located in the problem's text, and stage 6, which solves the
    /// standard form, reads only that one (stage 5 verified both).
    #[test]
    fn faults_are_located_in_their_file_and_stage_6_reads_the_standard_form() {
        let Err(StageError::Pddl(m)) = verify(&files(BAD, GOOD)) else {
            panic!("a fault in the standard problem is reported");
        };
        assert!(m.starts_with("standard: problem.pddl:3:"), "{m}");
        let Err(StageError::Pddl(m)) = verify(&files(GOOD, BAD)) else {
            panic!("a fault in the extended problem is reported");
        };
        assert!(m.starts_with("extended: problem.pddl:3:"), "{m}");
        assert!(verify_standard(&files(GOOD, BAD)).is_ok());
        assert!(verify(&files(GOOD, GOOD)).is_ok());
    }
}
