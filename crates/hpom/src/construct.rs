//! Stage 5 — automatic problem construction (SPEC §3): the coarse plan becomes a PDDL 2.1
//! temporal domain and problem, in two forms.
//!
//! Each behavior instance is one durative action (`b03_blind_move`), so every instance keeps
//! its own computed numbers and the plan maps back by name. The rules:
//!
//! - **Windows → timed initial literals.** Window `[a, b]` (`b` the instant the link is
//!   lost) becomes `(at a (communication_accessible))` and
//!   `(at b (not (communication_accessible)))` — the paper's `[66, 188] → 189` is the same
//!   rule for a forecast given in inclusive whole seconds, whose loss of signal is 189 —
//!   and, for each window k that a behavior is bound to, the same pair for its own fact
//!   `(in_window_k)`. Times are seconds from the scenario's start, to the millisecond; a
//!   window open at the start is an initial fact. A behavior bound to window k (its
//!   `window` constraint or its TT&C bracket, [`crate::expand::bind_windows`]) holds
//!   `(in_window_k)` at start, over all and at end, so no plan can move it into another
//!   window; other behaviors that need the link hold `(communication_accessible)` (any
//!   window; overlapping forecasts are merged). As the closing literal is its own
//!   happening, work ends at least one ε before it, never after.
//! - **Ordering → `done_*` propositions.** Each behavior needs `(done_X)` of its predecessor
//!   in the operator's order and of the behaviors its `after`/`before` constraints name;
//!   it adds its own at its end. `(todo_X)`, true initially and deleted at the start, lets
//!   each instance run once. One `(idle)` token makes the rover do one behavior at a time.
//! - **Release and deadline → timed literals.** `(at r−ε (released_X))` gates the start
//!   (so it may start at `r`, not before); `(open_X)`, deleted at `d + 0.001`, must hold at
//!   the end.
//! - **Pins.** A behavior the loop settled in an earlier iteration
//!   ([`crate::consistency::feed_back`]) starts exactly where it did: `(released_X)` at
//!   `s − ε` and `(unstarted_X)`, deleted at `s + ε`, needed at its start. It is history
//!   for the problem: stage 7 re-checked its energy on the fine plan, so it has no energy
//!   condition, and it leaves the charge the fine plan computed (`assign`), idle time
//!   before it included, which the problem's energy would otherwise not count.
//! - **Executed behaviors** (a planning round from telemetry,
//!   [`crate::execution`]) are history: no action, their `(done_X)` true initially. The
//!   problem starts from the reported state (energy, waypoint), and `(resumed)`, set by a
//!   timed literal one ε before the report's time, is needed at the start of every action,
//!   so nothing is planned in the past.
//! - **Position.** `(rover_at w)` must hold over all of a behavior that stands at `w`; a
//!   behavior that moves deletes the old one at its start and adds the new one at its end.
//! - **Energy** is the numeric fluent `(energy)` in percent. A behavior needs at its start
//!   its own threshold and enough to stay above the floor through its largest drop; its net
//!   change, with what the rover draws while it waits before the next behavior
//!   ([`PlannedBehavior::idle_drain`]), is one effect at its end.
//! - **Insertable behaviors** (charge) are free actions without an instance: the planner may
//!   use them any number of times, one action per slot in which one can start
//!   ([`crate::expand::insertion_slots`]: where the Sun allows a charge), gated by the slot's
//!   timed literal. A charge to a target `assign`s the target and lasts
//!   `60 + (target − energy) · k` seconds, `k` the slot's seconds per point.
//!
//! The *extended* form names procedures instead of numbers (`:duration (= ?duration
//! blind_move_duration)`, `(increase (energy) blind_move_energy)`, declared in
//! `(:processes ...)`), as the paper writes it; the *standard* form has the numbers filled in
//! and is what the planner and the validator read. Both pass `pddl::check_domain` and
//! `pddl::check_problem`.

use crate::expand::{
    CoarsePlan, Ctx, EPSILON, MIN_INSERTED_DURATION, PlannedBehavior, SimState, StageError,
    round_ms,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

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
/// coarse plan, checked with `pddl::check_*`.
pub fn problem_construction(
    ctx: &Ctx,
    coarse: &CoarsePlan,
    initial: &SimState,
    problem_name: &str,
) -> Result<ProblemFiles, StageError> {
    let names = Names::new(ctx);
    let domain_name = pddl_name(&ctx.lib.library.name);
    let lib = &ctx.lib.library;
    let mut preds: Vec<String> = vec![
        "(idle)".into(),
        "(communication_accessible)".into(),
        "(rover_at ?w - waypoint)".into(),
    ];
    let mut init: Vec<String> = vec!["(idle)".into()];
    let mut tils: Vec<(f64, String)> = Vec::new();
    let mut goal = Vec::new();
    let mut std_actions = String::new();
    let mut ext_actions = String::new();
    let mut processes: BTreeSet<String> = BTreeSet::new();
    let mut actions = BTreeMap::new();
    let action_name = |b: &PlannedBehavior| pddl_name(&format!("{}_{}", b.id, b.behavior));
    // The windows some behavior is bound to: each gets its own fact.
    let mut bound: BTreeSet<usize> = BTreeSet::new();

    // Ordering beyond the chain: the library's after/before constraints.
    let n = coarse.behaviors.len();
    let mut extra: Vec<BTreeSet<String>> = vec![BTreeSet::new(); n];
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
    // A planning round from telemetry starts at the reported time: nothing the planner
    // places (a behavior or an inserted charge) may start before it, as that is the past.
    let resume = (initial.time > 0.0).then(|| round_ms(initial.time));
    if let Some(r) = resume {
        preds.push("(resumed)".into());
        if r - EPSILON > 0.0 {
            tils.push((r - EPSILON, "(resumed)".into()));
        } else {
            init.push("(resumed)".into());
        }
    }
    for (i, b) in coarse.behaviors.iter().enumerate() {
        let id = pddl_name(&b.id);
        if b.executed {
            // History: done, so what comes after it may start; no action to plan.
            preds.push(format!("(done_{id})"));
            init.push(format!("(done_{id})"));
            continue;
        }
        let an = action_name(b);
        actions.insert(an.clone(), ActionRole::Behavior(b.id.clone()));
        preds.push(format!("(todo_{id})"));
        preds.push(format!("(done_{id})"));
        init.push(format!("(todo_{id})"));
        goal.push(format!("(done_{id})"));
        let mut cond: Vec<String> = vec![
            "(at start (idle))".into(),
            format!("(at start (todo_{id}))"),
        ];
        let mut eff: Vec<String> = vec![
            "(at start (not (idle)))".into(),
            format!("(at start (not (todo_{id})))"),
            "(at end (idle))".into(),
            format!("(at end (done_{id}))"),
        ];
        if resume.is_some() {
            cond.push("(at start (resumed))".into());
        }
        // Ordering: the predecessor in the operator's order, and the constraints.
        let mut needs = std::mem::take(&mut extra[i]);
        if i > 0 {
            needs.insert(pddl_name(&coarse.behaviors[i - 1].id));
        }
        for n in &needs {
            cond.push(format!("(at start (done_{n}))"));
        }
        let link = match b.window {
            Some(k) => {
                bound.insert(k);
                Some(format!("(in_window_{k})"))
            }
            None => b
                .comm_window
                .then(|| "(communication_accessible)".to_string()),
        };
        if let Some(fact) = link {
            for t in ["at start", "over all", "at end"] {
                cond.push(format!("({t} {fact})"));
            }
        }
        // The literal comes one ε before the earliest start, as the start that reads it is
        // a happening of its own.
        let release = b.pinned.or(b.release).map(|r| round_ms(r) - EPSILON);
        if let Some(r) = release.filter(|r| *r > 0.0) {
            preds.push(format!("(released_{id})"));
            tils.push((r, format!("(released_{id})")));
            cond.push(format!("(at start (released_{id}))"));
        }
        if let Some(p) = b.pinned {
            preds.push(format!("(unstarted_{id})"));
            init.push(format!("(unstarted_{id})"));
            tils.push((round_ms(p) + EPSILON, format!("(not (unstarted_{id}))")));
            cond.push(format!("(at start (unstarted_{id}))"));
        }
        if let Some(d) = b.deadline {
            preds.push(format!("(open_{id})"));
            let close = round_ms(d + 0.001);
            if close > 0.0 {
                init.push(format!("(open_{id})"));
                tils.push((close, format!("(not (open_{id}))")));
            }
            cond.push(format!("(at end (open_{id}))"));
        }
        // A move may start off the waypoints (a planning round from a reported position
        // between them) and still arrive at one, which what follows it needs.
        let pb = b
            .position_before
            .as_ref()
            .and_then(|w| names.waypoints.get(w));
        let pa = b
            .position_after
            .as_ref()
            .and_then(|w| names.waypoints.get(w));
        if b.position_before.is_some() && b.position_before == b.position_after {
            if let Some(w) = pb {
                cond.push(format!("(at start (rover_at {w}))"));
                cond.push(format!("(over all (rover_at {w}))"));
            }
        } else {
            if let Some(wb) = pb {
                cond.push(format!("(at start (rover_at {wb}))"));
                eff.push(format!("(at start (not (rover_at {wb})))"));
            }
            if let Some(wa) = pa {
                eff.push(format!("(at end (rover_at {wa}))"));
            }
        }
        let need = energy_needed(ctx, b);
        if need > 0.0 && b.pinned.is_none() {
            cond.push(format!("(at start (>= (energy) {}))", num(ceil_ms(need))));
        }
        // The idle before the next behavior is this one's too: the charge it draws
        // while the rover waits (for a window, a release) comes with this end, so that the
        // next start, its threshold and any charge in between see it.
        let idle_after = coarse
            .behaviors
            .get(i + 1)
            .map_or(0.0, PlannedBehavior::idle_drain);
        let max = ctx.job.rover.energy_max;
        let delta = round_ms(b.energy_delta() + idle_after);
        let kind = pddl_name(&b.behavior);
        // A charge to a target, pinned as an instance in a later iteration, still charges to
        // its target: the rover's charge before it includes idle time the PDDL does not
        // count, so a fixed increase would leave the problem short of what the plan had.
        // Its own end charge: a sized charge's target is its own, not the default.
        let target = coarse
            .insertable
            .iter()
            .find(|i| i.behavior == b.behavior)
            .and_then(|i| i.target)
            .filter(|_| b.energy_delta() > 0.0)
            .map(|_| b.energy_end);
        let (std_eff, ext_eff) = if b.pinned.is_some() {
            let e = (b.energy_end + idle_after).clamp(0.0, max);
            let a = format!("(at end (assign (energy) {}))", num(e));
            (Some(a.clone()), Some(a))
        } else if let Some(t) = target {
            let a = format!(
                "(at end (assign (energy) {}))",
                num((t + idle_after).clamp(0.0, max))
            );
            (Some(a.clone()), Some(a))
        } else if delta < 0.0 {
            (
                Some(format!("(at end (decrease (energy) {}))", num(-delta))),
                Some(format!("(at end (increase (energy) {kind}_energy))")),
            )
        } else if delta > 0.0 {
            (
                Some(format!("(at end (increase (energy) {}))", num(delta))),
                Some(format!("(at end (increase (energy) {kind}_energy))")),
            )
        } else {
            (None, None)
        };
        let duration = ceil_ms(b.duration.max(0.001));
        processes.insert(format!("{kind}_duration"));
        if ext_eff.is_some() {
            processes.insert(format!("{kind}_energy"));
        }
        let render = |dur: &str, extra: &Option<String>| {
            let mut e = eff.clone();
            if let Some(x) = extra {
                e.push(x.clone());
            }
            action_text(&an, dur, &cond, &e)
        };
        std_actions.push_str(&render(&num(duration), &std_eff));
        ext_actions.push_str(&render(&format!("{kind}_duration"), &ext_eff));
    }
    for ins in &coarse.insertable {
        let Some(est) = &ins.estimate else { continue };
        let base = pddl_name(&ins.behavior);
        // One action per slot in which it can be inserted, gated by the slot's own fact and
        // lasting the slot's longest duration; without slots (a plan stored before them),
        // one action anywhere with the estimate's duration.
        let slots: Vec<(String, Option<String>, Option<&crate::expand::InsertSlot>)> =
            match &ins.slots {
                None => vec![(base.clone(), None, None)],
                Some(slots) => slots
                    .iter()
                    .enumerate()
                    .map(|(k, slot)| {
                        let an = if slots.len() == 1 {
                            base.clone()
                        } else {
                            format!("{base}_s{k}")
                        };
                        let fact = format!("(slot_{an})");
                        preds.push(fact.clone());
                        let open = round_ms(slot.from) - EPSILON;
                        if open > resume.unwrap_or(0.0) {
                            tils.push((open, fact.clone()));
                        } else {
                            init.push(fact.clone());
                        }
                        tils.push((round_ms(slot.to) + EPSILON, format!("(not {fact})")));
                        (an, Some(fact), Some(slot))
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
            levels.iter().map(move |level| {
                let name = match level {
                    Some(l) if sized => format!("{an}_to{}", num(*l).replace('.', "_")),
                    _ => an.clone(),
                };
                // A charge lasts what its deficit needs at the slot's rate.
                let duration = match (level, slot.and_then(|s| s.per_percent)) {
                    (Some(t), Some(k)) => format!(
                        "(+ {} (* (- {} (energy)) {}))",
                        num(MIN_INSERTED_DURATION),
                        num(*t),
                        pddl::print::format_number((k * 1e6).ceil() / 1e6)
                    ),
                    _ => num(ceil_ms(slot.map_or(est.duration, |s| s.duration))),
                };
                (name, fact.clone(), duration, *level)
            })
        });
        let each: Vec<(String, Option<String>, String, Option<f64>)> = each.collect();
        for (an, fact, duration, level) in each {
            let role = match level {
                Some(target) if sized => ActionRole::Sized {
                    behavior: ins.behavior.clone(),
                    target,
                },
                _ => ActionRole::Insert(ins.behavior.clone()),
            };
            actions.insert(an.clone(), role);
            let mut cond = vec!["(at start (idle))".to_string()];
            if let Some(f) = &fact {
                cond.push(format!("(at start {f})"));
                // The slot was found from the floor up (`insertion_slots`): a charge from
                // less is not known to reach its target before the Sun fails it.
                if level.is_some() {
                    let from = ctx.job.rover.energy_floor.min(est.state_before.energy);
                    cond.push(format!("(at start (>= (energy) {}))", num(from)));
                }
            }
            if resume.is_some() {
                cond.push("(at start (resumed))".into());
            }
            let eff = vec![
                "(at start (not (idle)))".to_string(),
                "(at end (idle))".to_string(),
            ];
            if est.comm_window {
                for t in ["at start", "over all", "at end"] {
                    cond.push(format!("({t} (communication_accessible))"));
                }
            }
            let (std_e, ext_e) = match level {
                Some(t) => {
                    cond.push(format!("(at start (< (energy) {}))", num(t)));
                    let a = format!("(at end (assign (energy) {}))", num(t));
                    (Some(a.clone()), Some(a))
                }
                None => {
                    let d = round_ms(est.energy_delta());
                    if d == 0.0 {
                        (None, None)
                    } else {
                        processes.insert(format!("{an}_energy"));
                        (
                            Some(if d < 0.0 {
                                format!("(at end (decrease (energy) {}))", num(-d))
                            } else {
                                format!("(at end (increase (energy) {}))", num(d))
                            }),
                            Some(format!("(at end (increase (energy) {an}_energy))")),
                        )
                    }
                }
            };
            processes.insert(format!("{an}_duration"));
            let with = |x: &Option<String>| {
                let mut e = eff.clone();
                if let Some(x) = x {
                    e.push(x.clone());
                }
                e
            };
            std_actions.push_str(&action_text(&an, &duration, &cond, &with(&std_e)));
            ext_actions.push_str(&action_text(
                &an,
                &format!("{an}_duration"),
                &cond,
                &with(&ext_e),
            ));
        }
    }
    // Windows: the link (merged where forecasts overlap), and each bound window's own fact.
    let mut link: Vec<(f64, f64)> = Vec::new();
    for &(a, b) in &ctx.job.windows {
        let (a, b) = (round_ms(a), round_ms(b));
        match link.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => link.push((a, b)),
        }
    }
    let spans = link
        .into_iter()
        .map(|w| ("(communication_accessible)".to_string(), w))
        .chain(bound.iter().filter_map(|&k| {
            let &(a, b) = ctx.job.windows.get(k)?;
            preds.push(format!("(in_window_{k})"));
            Some((format!("(in_window_{k})"), (round_ms(a), round_ms(b))))
        }))
        .collect::<Vec<_>>();
    for (fact, (open, close)) in spans {
        if close <= 0.0 {
            continue;
        }
        if open <= 0.0 {
            init.push(fact.clone());
        } else {
            tils.push((open, fact.clone()));
        }
        tils.push((close, format!("(not {fact})")));
    }
    if let Some(w) = initial
        .waypoint
        .as_ref()
        .and_then(|w| names.waypoints.get(w))
    {
        init.push(format!("(rover_at {w})"));
    }
    // The idle before the first behavior planned (from the round's start, or after the
    // behaviors done) has no behavior before it to carry it: the initial charge does.
    let first_idle = coarse
        .behaviors
        .iter()
        .find(|b| !b.executed)
        .map_or(0.0, PlannedBehavior::idle_drain);
    let energy0 = (initial.energy + first_idle).clamp(0.0, ctx.job.rover.energy_max);
    init.push(format!("(= (energy) {})", num(energy0)));
    tils.sort_by(|x, y| x.0.total_cmp(&y.0));

    let objects: Vec<&str> = names.waypoints.values().map(String::as_str).collect();
    let header = |ext: bool| {
        let mut d = String::new();
        let _ = writeln!(d, "(define (domain {domain_name})");
        let _ = writeln!(
            d,
            "  (:requirements :typing :durative-actions :fluents :timed-initial-literals)"
        );
        let _ = writeln!(d, "  (:types waypoint)");
        if !objects.is_empty() {
            let _ = writeln!(d, "  (:constants {} - waypoint)", objects.join(" "));
        }
        let _ = writeln!(d, "  (:predicates\n    {})", preds.join("\n    "));
        let _ = writeln!(d, "  (:functions (energy))");
        if ext {
            let ps: Vec<&str> = processes.iter().map(String::as_str).collect();
            let _ = writeln!(d, "  (:processes {})", ps.join(" "));
        }
        d
    };
    let standard_domain = format!("{}{std_actions})\n", header(false));
    let extended_domain = format!("{}{ext_actions})\n", header(true));
    let mut problem = String::new();
    let _ = writeln!(problem, "(define (problem {})", pddl_name(problem_name));
    let _ = writeln!(problem, "  (:domain {domain_name})");
    let _ = writeln!(problem, "  (:init");
    for f in &init {
        let _ = writeln!(problem, "    {f}");
    }
    for (t, lit) in &tils {
        let _ = writeln!(problem, "    (at {} {lit})", num(*t));
    }
    let _ = writeln!(problem, "  )");
    let _ = writeln!(problem, "  (:goal (and {}))", goal.join(" "));
    let _ = writeln!(problem, "  (:metric minimize (total-time)))");
    let files = ProblemFiles {
        standard_domain,
        standard_problem: problem.clone(),
        extended_domain,
        extended_problem: problem,
        actions,
    };
    verify(&files)?;
    Ok(files)
}

fn action_text(name: &str, duration: &str, cond: &[String], eff: &[String]) -> String {
    format!(
        "  (:durative-action {name}\n    :parameters ()\n    :duration (= ?duration {duration})\n    :condition (and {})\n    :effect (and {}))\n",
        cond.join("\n      "),
        eff.join("\n      ")
    )
}

/// Parses and checks both forms; any fault is an hpom bug, reported, never ignored. Returns
/// the standard form, parsed.
pub fn verify(files: &ProblemFiles) -> Result<(pddl::Domain, pddl::Problem), StageError> {
    parse_checked("extended", &files.extended_domain, &files.extended_problem)?;
    verify_standard(files)
}

/// Parses and checks the standard form only: what stage 6 solves. Stage 5 verified both
/// forms when it wrote them ([`verify`]), and the extended form is an artifact that nothing
/// after it reads, so parsing it again at each solve (a third of stage 6's parsing) was
/// wasted.
pub fn verify_standard(files: &ProblemFiles) -> Result<(pddl::Domain, pddl::Problem), StageError> {
    parse_checked("standard", &files.standard_domain, &files.standard_problem)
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
    // Each fault rendered against the text its span points into (a problem's faults were
    // rendered against the domain's text, at the wrong line).
    if let Some(f) = pddl::check_domain(&domain).first() {
        return Err(StageError::Pddl(format!(
            "{which}: {}",
            f.render("domain.pddl", d)
        )));
    }
    if let Some(f) = pddl::check_problem(&domain, &problem).first() {
        return Err(StageError::Pddl(format!(
            "{which}: {}",
            f.render("problem.pddl", p)
        )));
    }
    Ok((domain, problem))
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
