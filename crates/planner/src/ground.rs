//! The grounder: from a parsed domain and problem to the ground [`Task`].
//!
//! Three stages (see the submodules for details):
//! 1. *Compile* each schema, the goal and the metric into a lifted form with variables as
//!    slots and formulas in negation normal form; decide which predicates and functions are
//!    fluent (changed by some effect or TIL) and which are static.
//! 2. *Explore* the delete-relaxed task lifted, as Fast Downward's translator does (Helmert
//!    2009), so that only reachable ground actions are ever built: a semi-naive fixpoint
//!    joining each schema's positive atoms against the reached and static atoms.
//! 3. *Build and simplify*: instantiate the reachable bindings with static facts and values
//!    folded in, then repeat simplification and ground reachability until nothing changes,
//!    and number what is left.

mod build;
mod hash;
mod lifted;
mod reach;
mod simplify;

use crate::task::{Expr, Formula, GroundStats, Metric, Optimization, Task, TaskIndex, Til};
use build::{AtomSt, Builder, GAction, Knowledge, NumSt, Renumber, simplify_rounds};
use lifted::{
    LExpr, LFormula, Schema, UNBOUND, World, compile_goal, compile_metric, compile_schema, plan_all,
};
use reach::{Atoms, Instance, Reach};
use simplify::split;

/// Bounds on the size of the ground task, so that a problem too big to ground fails fast
/// with a typed error instead of exhausting memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GroundLimits {
    /// The most ground actions the relaxed exploration may reach (also bounds the bindings
    /// one join may produce).
    pub max_actions: usize,
    /// The most fluent ground atoms the relaxed exploration may reach.
    pub max_facts: usize,
}

impl Default for GroundLimits {
    /// 5 million of each: a few gigabytes at most.
    fn default() -> Self {
        GroundLimits {
            max_actions: 5_000_000,
            max_facts: 5_000_000,
        }
    }
}

/// Why a task could not be grounded.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GroundError {
    /// More ground actions than [`GroundLimits::max_actions`].
    #[error(
        "grounding limit exceeded: more than {limit} ground actions (limit max_actions), \
         while grounding action `{schema}`"
    )]
    TooManyActions {
        /// The limit.
        limit: usize,
        /// The schema being grounded when it was exceeded.
        schema: String,
    },
    /// More reachable facts than [`GroundLimits::max_facts`].
    #[error(
        "grounding limit exceeded: more than {limit} reachable facts (limit max_facts), \
         reaching {fact}"
    )]
    TooManyFacts {
        /// The limit.
        limit: usize,
        /// The fact that exceeded it.
        fact: String,
    },
    /// A duration or effect refers to an HPOM `:processes` procedure.
    #[error(
        "{place} uses procedure `{procedure}`: the planner needs the problem in its standard \
         PDDL 2.1 form, with the values the procedures compute filled in as numbers"
    )]
    Procedure {
        /// Where (an action, the goal, the metric).
        place: String,
        /// The procedure's name.
        procedure: String,
    },
    /// An undeclared predicate.
    #[error("{place}: unknown predicate `{name}`")]
    UnknownPredicate {
        /// Where.
        place: String,
        /// The name.
        name: String,
    },
    /// An undeclared function.
    #[error("{place}: unknown function `{name}`")]
    UnknownFunction {
        /// Where.
        place: String,
        /// The name.
        name: String,
    },
    /// An undeclared object or constant.
    #[error("{place}: unknown object `{name}`")]
    UnknownObject {
        /// Where.
        place: String,
        /// The name.
        name: String,
    },
    /// An undeclared type.
    #[error("{place}: unknown type `{name}`")]
    UnknownType {
        /// Where.
        place: String,
        /// The name.
        name: String,
    },
    /// A variable that is not a parameter or quantified variable in scope.
    #[error("{place}: unknown variable `?{name}`")]
    UnknownVariable {
        /// Where.
        place: String,
        /// The name, without `?`.
        name: String,
    },
    /// A predicate or function applied to the wrong number of arguments.
    #[error("{place}: `{name}` takes {expected} arguments, found {found}")]
    Arity {
        /// Where.
        place: String,
        /// The predicate or function.
        name: String,
        /// Its declared arity.
        expected: usize,
        /// The arguments given.
        found: usize,
    },
    /// `?duration` outside a durative action, or inside its own duration constraint.
    #[error("{place}: `?duration` is not allowed here")]
    MisplacedDuration {
        /// Where.
        place: String,
    },
    /// `total-time` outside the metric.
    #[error("{place}: `total-time` may only appear in the metric")]
    MisplacedTotalTime {
        /// Where.
        place: String,
    },
    /// A timed initial literal at a negative or non-finite time.
    #[error(
        "timed initial literal {fact} at time {time}: the time must be finite and non-negative"
    )]
    InvalidTil {
        /// The time written.
        time: f64,
        /// The literal's atom.
        fact: String,
    },
    /// The metric reads a value no initial state or action defines.
    #[error("the metric reads a numeric value that is never defined")]
    UndefinedMetric,
}

/// Grounds `problem` over `domain`.
///
/// The problem should have passed [`pddl::check_problem`]; faults the checker reports are
/// returned here as typed errors too, never panics. HPOM procedures are rejected
/// ([`GroundError::Procedure`]): the planner works on the standard form.
pub fn ground(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    limits: &GroundLimits,
) -> Result<Task, GroundError> {
    let lifted = compile(domain, problem)?;
    let mut stats = GroundStats {
        objects: lifted.world.objects.len(),
        schemas: lifted.schemas.len(),
        ..GroundStats::default()
    };
    let explored = explore(&lifted, limits, &mut stats)?;
    let is_static = explored.is_static.clone();
    let mut built = build(&lifted, explored)?;
    let mut k = knowledge(&lifted.world, &built.b, &is_static);
    let fluent_before = k.atom.iter().filter(|s| **s == AtomSt::Fluent).count();
    let (rounds, dropped_in_rounds) = simplify_rounds(&mut built.actions, &mut k);
    let dropped_at_build = built.dropped;
    let kept = built.actions.len();
    let (mut task, dropped_at_emit) = emit(domain, problem, &lifted, built, &k)?;
    task.stats = GroundStats {
        reachable_actions: kept + dropped_at_build + dropped_in_rounds,
        pruned_actions: dropped_at_build + dropped_in_rounds + dropped_at_emit,
        folded_atoms: fluent_before.saturating_sub(task.facts.len()),
        folded_nums: k.num.iter().filter(|s| **s != NumSt::Fluent).count(),
        rounds,
        ..stats
    };
    Ok(task)
}

/// Stage 1's result: the schemas, the goal and the metric in lifted form over the world.
struct Lifted {
    world: World,
    schemas: Vec<Schema>,
    goal: LFormula,
    /// The goal's quantified variables (their slots).
    goal_slots: usize,
    metric: Option<(Optimization, LExpr)>,
}

/// Stage 1: compiles each schema (with its join plan), the goal and the metric.
fn compile(domain: &pddl::Domain, problem: &pddl::Problem) -> Result<Lifted, GroundError> {
    let mut world = World::new(domain, problem)?;
    let mut schemas = domain
        .actions
        .iter()
        .enumerate()
        .map(|(i, def)| compile_schema(&mut world, i, def))
        .collect::<Result<Vec<_>, _>>()?;
    plan_all(&world, &mut schemas);
    let (goal, goal_slots) = compile_goal(&mut world, &problem.goal)?;
    let metric = match &problem.metric {
        Some(m) => Some((m.optimization, compile_metric(&mut world, &m.expr)?)),
        None => None,
    };
    Ok(Lifted {
        world,
        schemas,
        goal,
        goal_slots: goal_slots.len(),
        metric,
    })
}

/// Stage 2's result: the atoms reached (and which are static) and the accepted bindings,
/// in schema and argument order.
struct Explored {
    atoms: Atoms,
    is_static: Vec<bool>,
    reached: Vec<bool>,
    instances: Vec<Instance>,
}

/// Stage 2: the lifted delete-relaxed exploration; counts what it reached in `stats`.
fn explore(
    lifted: &Lifted,
    limits: &GroundLimits,
    stats: &mut GroundStats,
) -> Result<Explored, GroundError> {
    let mut reach = Reach::new(&lifted.world, &lifted.schemas, *limits);
    reach.run()?;
    stats.reachable_atoms = reach.reached_count();
    let (atoms, is_static, reached, mut instances) = reach.into_parts();
    stats.bindings = instances.len();
    instances.retain(|i| i.accepted);
    instances.sort_unstable_by(|a, b| (a.schema, &a.args).cmp(&(b.schema, &b.args)));
    stats.static_atoms = is_static.iter().filter(|s| **s).count();
    Ok(Explored {
        atoms,
        is_static,
        reached,
        instances,
    })
}

/// Stage 3's ground actions, goal and metric, before the simplification rounds.
struct Built<'w> {
    b: Builder<'w>,
    actions: Vec<GAction>,
    /// Bindings that gave no action (a statically false condition, an undefined value).
    dropped: usize,
    goal: Formula,
    metric: Option<(Optimization, Expr)>,
}

/// Stage 3, first part: instantiates every accepted binding, the goal and the metric with
/// static facts and values folded in.
fn build(lifted: &Lifted, explored: Explored) -> Result<Built<'_>, GroundError> {
    let Explored {
        atoms,
        is_static,
        reached,
        instances,
    } = explored;
    let mut b = Builder::new(&lifted.world, atoms, is_static, reached);
    let mut actions = Vec::with_capacity(instances.len());
    for inst in &instances {
        if let Some(s) = lifted.schemas.get(inst.schema as usize)
            && let Some(a) = b.action(inst.schema, s, &inst.args)
        {
            actions.push(a);
        }
    }
    let dropped = instances.len() - actions.len();
    drop(instances);
    let mut genv = vec![UNBOUND; lifted.goal_slots];
    let goal = b.formula(&lifted.goal, &mut genv);
    let metric = match &lifted.metric {
        Some((optimization, e)) => Some((
            *optimization,
            b.expr(e, &[]).ok_or(GroundError::UndefinedMetric)?,
        )),
        None => None,
    };
    Ok(Built {
        b,
        actions,
        dropped,
        goal,
        metric,
    })
}

/// What is known of each atom and numeric variable before the rounds: static atoms are
/// true, reached ones fluent, the rest false; the initial state and the TILs.
fn knowledge(world: &World, b: &Builder<'_>, is_static: &[bool]) -> Knowledge {
    let n_atoms = b.atoms.len();
    let mut atom = vec![AtomSt::False; n_atoms];
    for (i, st) in atom.iter_mut().enumerate() {
        if is_static.get(i).copied().unwrap_or(false) {
            *st = AtomSt::True;
        } else if b.reached.get(i).copied().unwrap_or(false) {
            *st = AtomSt::Fluent;
        }
    }
    let mut init = vec![false; n_atoms];
    for key in &world.init_atoms {
        if let Some(id) = b.atoms.get(key) {
            init[id as usize] = true;
        }
    }
    let tils: Vec<(f64, u32, bool)> = world
        .tils
        .iter()
        .filter_map(|t| Some((t.time, b.atoms.get(&t.key)?, t.positive)))
        .collect();
    Knowledge {
        atom,
        num: vec![NumSt::Fluent; b.nums.len()],
        init,
        tils,
        num_init: b.num_init.clone(),
    }
}

/// Stage 3, last part: numbers what is left and writes the task (without its stats), with
/// the number of actions that turned out inapplicable here.
fn emit(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    lifted: &Lifted,
    built: Built<'_>,
    k: &Knowledge,
) -> Result<(Task, usize), GroundError> {
    let world = &lifted.world;
    let ren = Renumber::new(world, &built.b.atoms, &built.b.nums, k);
    let mut out_actions = Vec::with_capacity(built.actions.len());
    let mut dropped = 0;
    for a in built.actions {
        match lifted
            .schemas
            .get(a.schema as usize)
            .and_then(|s| ren.action(&a, world, s, k))
        {
            Some(x) => out_actions.push(x),
            None => dropped += 1,
        }
    }
    let mut task_tils: Vec<Til> = k
        .tils
        .iter()
        .filter_map(|(time, f, add)| {
            Some(Til {
                time: *time,
                fact: ren.fact.get(*f as usize).copied().flatten()?,
                add: *add,
            })
        })
        .collect();
    task_tils.sort_by(|a, b| a.time.total_cmp(&b.time));
    let mut init_facts: Vec<_> = k
        .init
        .iter()
        .enumerate()
        .filter(|(_, i)| **i)
        .filter_map(|(f, _)| ren.fact.get(f).copied().flatten())
        .collect();
    init_facts.sort_unstable();
    let init_nums: Vec<f64> = ren
        .num_old
        .iter()
        .map(|old| {
            k.num_init
                .get(*old as usize)
                .copied()
                .flatten()
                .unwrap_or(f64::NAN)
        })
        .collect();
    let goal = split(ren.formula(&built.goal, k));
    let metric = match built.metric {
        Some((optimization, e)) => Some(Metric {
            optimization,
            expr: ren.expr(&e, k).ok_or(GroundError::UndefinedMetric)?,
        }),
        None => None,
    };
    let index = TaskIndex::new(&out_actions, ren.facts.len(), ren.nums.len());
    let task = Task {
        domain: domain.name.text.clone(),
        problem: problem.name.text.clone(),
        facts: ren.facts,
        nums: ren.nums,
        init: init_facts,
        init_nums,
        actions: out_actions,
        tils: task_tils,
        goal,
        metric,
        index,
        stats: GroundStats::default(),
    };
    Ok((task, dropped))
}
