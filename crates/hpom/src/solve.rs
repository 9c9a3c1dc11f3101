//! Stage 6 — solving: the standard-form problem goes to the project's planner (or, when
//! every behavior is pinned, the pinned plan is taken without a search: `settled_plan`);
//! the plan (already checked by the independent validator inside `planner::solve`, and
//! checked again here) is mapped back to behavior instances; each behavior's virtual
//! instructions are recomputed from the rover's state at its actual start (dynamic values
//! only), giving the fine plan.

use crate::construct::{ActionRole, ProblemFiles, verify_standard};
use crate::expand::{
    BehaviorInstance, BehaviorSequence, CoarsePlan, Ctx, EPSILON, FaultKind, InstanceSequence,
    OperationPlan, PlannedBehavior, SimState, StageError, expand_behavior, idle_until,
    resolve_behavior,
};
use crate::explain::{Infeasibility, planner_failure, refusal};
use planner::search::{Progress, Stop};
use planner::{Observer, SolveOptions, Solved};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A behavior of the fine plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FineBehavior {
    /// The instance (inserted ones included).
    pub instance: BehaviorInstance,
    /// Its values recomputed at the planner's start time.
    pub planned: PlannedBehavior,
    /// The duration the planner scheduled (the coarse one).
    pub scheduled_duration: f64,
}

/// Stage 6's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinePlan {
    /// Behaviors in start order.
    pub behaviors: Vec<FineBehavior>,
    /// The planner's plan in the IPC format.
    pub plan: String,
    /// The validator's verdict on it.
    pub validated: bool,
    /// Makespan of the planner's plan, seconds.
    pub makespan: f64,
    /// The iteration's problem with the settled prefix pinned had no plan, and this one was
    /// found with the pins released ([`crate::session`]'s stage 6).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unpinned: bool,
}

/// Stage 6's outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum SolveOutcome {
    /// A plan, refined.
    Planned(FinePlan),
    /// No plan: why.
    Infeasible(Infeasibility),
}

/// An observer that stops the planner after a number of expanded states: a budget that is
/// data, not a clock, so runs are reproducible.
#[derive(Clone, Debug)]
pub struct ExpansionBudget {
    /// Most states to expand.
    pub max_expanded: u64,
    /// States expanded when last asked.
    pub expanded: u64,
}

impl ExpansionBudget {
    /// A budget of `max_expanded` states.
    pub fn new(max_expanded: u64) -> Self {
        ExpansionBudget {
            max_expanded,
            expanded: 0,
        }
    }
}

impl Observer for ExpansionBudget {
    fn check(&mut self, progress: &Progress) -> Option<Stop> {
        self.expanded = progress.expanded;
        (progress.expanded >= self.max_expanded).then_some(Stop::Timeout)
    }

    fn budget_used(&self) -> Option<f64> {
        Some(self.expanded as f64 / self.max_expanded.max(1) as f64)
    }
}

/// The behaviors and sequences an iteration plans (the coarse plan's instances, in order).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iterand {
    /// The instances.
    pub behaviors: BehaviorSequence,
    /// Their resolved sequences (stage 3), aligned with `behaviors`.
    pub sequences: Vec<InstanceSequence>,
}

/// Who solves stage 6's standard PDDL task instead of hpom's own planner: the service plugs
/// its portfolio of outside planners in here (this crate starts no processes). Whatever it
/// returns is validated again below before it is mapped back.
pub trait TaskSolver: Send + Sync {
    /// Solves the task of `files` (already parsed as `domain` and `problem`); `observer`
    /// carries the stage's time limit and cancellation. An `Err` is a planner failure.
    fn solve(
        &self,
        domain: &pddl::Domain,
        problem: &pddl::Problem,
        files: &ProblemFiles,
        options: &SolveOptions,
        observer: &mut dyn Observer,
    ) -> Result<Solved, String>;
}

/// Stage 6 — solving: plan, map back, recompute the instructions at the actual start times.
/// `plan` (stage 1's operations) is for explaining a problem without a plan. `solver`
/// replaces hpom's planner when given.
#[allow(clippy::too_many_arguments)]
pub fn solving(
    ctx: &Ctx,
    plan: &OperationPlan,
    iterand: &Iterand,
    coarse: &CoarsePlan,
    files: &ProblemFiles,
    initial: &SimState,
    options: &SolveOptions,
    solver: Option<&dyn TaskSolver>,
    observer: &mut dyn Observer,
) -> Result<SolveOutcome, StageError> {
    let parsed = verify_standard(files)?;
    let (domain, problem) = (&parsed.0, &parsed.1);
    // Every behavior pinned: the plan is already known; only its validation is left.
    let settled = solver
        .is_none()
        .then(|| settled_plan(domain, problem, coarse, files))
        .flatten();
    // The settled plan's verdict is the check below already: it is not validated twice.
    let mut verdict = None;
    let solved = match (settled, solver) {
        (Some((best, report)), _) => {
            verdict = Some(report);
            Ok(Solved::Plan {
                best,
                stopped: None,
            })
        }
        (None, Some(s)) => s.solve(domain, problem, files, options, observer),
        (None, None) => {
            planner::solve(domain, problem, options, observer).map_err(|e| e.to_string())
        }
    }
    .map_err(StageError::Planner)?;
    let (found, proved) = match solved {
        Solved::Plan { best, .. } => (Ok(best), false),
        Solved::Unsolvable(why) => (Err(why), true),
        Solved::Stopped(s) => (
            Err(format!(
                "the search stopped ({s:?}) before any plan was found"
            )),
            false,
        ),
    };
    let best = match found {
        Ok(best) => best,
        Err(why) => {
            return Ok(SolveOutcome::Infeasible(planner_failure(
                ctx,
                plan,
                &iterand.behaviors,
                coarse,
                initial.energy,
                &why,
                proved,
            )));
        }
    };
    let report = verdict.unwrap_or_else(|| {
        validate::validate(domain, problem, &best.plan, &validate::Options::default())
    });
    if !report.valid {
        return Err(StageError::Planner(format!(
            "the plan does not validate: {}",
            report
                .failure
                .map_or_else(|| "rejected".into(), |f| f.to_string())
        )));
    }
    let steps = plan_steps(&best.plan, files)?;
    let mut replay = Replay::new(ctx, iterand, coarse, initial);
    for k in 0..steps.len() {
        if let Some(refused) = replay.step(plan, &steps, k)? {
            return Ok(SolveOutcome::Infeasible(refused));
        }
    }
    Ok(SolveOutcome::Planned(FinePlan {
        behaviors: replay.out,
        plan: best.plan.to_string(),
        validated: report.valid,
        makespan: report.makespan,
        unpinned: false,
    }))
}

/// The plan of an iteration in which every behavior still to plan is pinned, with the
/// validator's verdict, if it validates: each pinned action at its pin, with the duration
/// its action declares.
///
/// Why the planner need not search then: a pin admits one start tick (its `released_*`
/// literal comes one ε before it and its `unstarted_*` one is cleared one ε after), and the
/// goal needs every behavior's action, so every valid plan has these steps at these times.
/// The only other steps a plan could have are free insertions; the planner's action
/// elimination drops any whose removal still validates, which this plan does. So the
/// planner would return this plan, after a search that costs as much as the first
/// iteration's (half of a 1,000-behavior session). A plan that does not validate (a pin
/// that no longer fits) goes to the planner as before.
fn settled_plan(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    coarse: &CoarsePlan,
    files: &ProblemFiles,
) -> Option<(planner::Found, validate::Report)> {
    let open: Vec<&PlannedBehavior> = coarse.behaviors.iter().filter(|b| !b.executed).collect();
    if open.is_empty() || open.iter().any(|b| b.pinned.is_none()) || !coarse_is_sole(files, &open) {
        return None;
    }
    let action_of: BTreeMap<&str, &str> = (files.actions.iter())
        .filter_map(|(name, role)| match role {
            ActionRole::Behavior(id) => Some((id.as_str(), name.as_str())),
            ActionRole::Insert(_) | ActionRole::Sized { .. } => None,
        })
        .collect();
    let duration_of: BTreeMap<&str, f64> = (domain.actions.iter())
        .filter_map(|a| match a {
            pddl::ActionDef::Durative(d) => match d.duration.as_slice() {
                [c] if c.op == pddl::CompOp::Eq && c.timing.is_none() => match c.value {
                    pddl::NumExpr::Number(x, _) => Some((d.name.as_str(), x)),
                    _ => None,
                },
                _ => None,
            },
            pddl::ActionDef::Instant(_) => None,
        })
        .collect();
    let mut steps = Vec::with_capacity(open.len());
    for b in open {
        let name = *action_of.get(b.id.as_str())?;
        let duration = *duration_of.get(name)?;
        steps.push((crate::expand::round_ms(b.pinned?), name, duration));
    }
    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The planner starts nothing at the instant of a timed literal (it starts one ε before
    // the next event or after it), which VAL allows when the literal touches nothing the
    // start does: such a plan is the planner's to refuse, and the loop's to release the
    // pins of (the blocking-pin scenario), so it goes to the planner as before.
    let mut tils: Vec<f64> = (problem.init.iter())
        .filter_map(|e| match e {
            pddl::InitElement::Timed(t, _, _) => Some(*t),
            _ => None,
        })
        .collect();
    tils.sort_by(f64::total_cmp);
    let at_a_literal = |t: f64| {
        let k = tils.partition_point(|x| *x < t - EPSILON / 2.0);
        tils.get(k).is_some_and(|x| *x < t + EPSILON / 2.0)
    };
    if steps.iter().any(|(t, _, _)| at_a_literal(*t)) {
        return None;
    }
    // As the planner does: the plan is judged as printed and read back.
    let mut text = String::new();
    for (t, name, d) in &steps {
        text.push_str(&format!("{t}: ({name}) [{d}]\n"));
    }
    let plan = pddl::parse_plan(&text).ok()?;
    let report = validate::validate(domain, problem, &plan, &validate::Options::default());
    let found = planner::Found {
        value: report.value.unwrap_or(report.makespan),
        plan,
    };
    report.valid.then_some((found, report))
}

/// Whether `open` are all the behaviors the problem's actions stand for (so that the goal
/// is theirs alone).
fn coarse_is_sole(files: &ProblemFiles, open: &[&PlannedBehavior]) -> bool {
    let behaviors = (files.actions.values())
        .filter(|r| matches!(r, ActionRole::Behavior(_)))
        .count();
    behaviors == open.len()
}

/// One step of the planner's plan: its start, its duration, and what its action stands for.
type Step<'f> = (f64, f64, &'f ActionRole);

/// The plan's steps in time order, mapped back to what their actions stand for.
fn plan_steps<'f>(plan: &pddl::Plan, files: &'f ProblemFiles) -> Result<Vec<Step<'f>>, StageError> {
    let mut steps: Vec<Step<'f>> = Vec::new();
    for s in &plan.steps {
        let role = files.actions.get(s.action.as_str()).ok_or_else(|| {
            StageError::Planner(format!("the plan uses unknown action '{}'", s.action))
        })?;
        steps.push((s.time.unwrap_or(0.0), s.duration.unwrap_or(0.0), role));
    }
    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(steps)
}

/// The fine plan being computed step by step: each behavior's instructions again at the
/// time the planner placed it, from the state the steps before it left.
struct Replay<'a> {
    ctx: &'a Ctx<'a>,
    iterand: &'a Iterand,
    coarse: &'a CoarsePlan,
    /// Instance id → its index in the iterand's sequence.
    by_id: BTreeMap<&'a str, usize>,
    /// How many inserted behaviors there are so far (they are numbered `c01`, `c02`, ...).
    inserted: usize,
    /// The digits of an inserted behavior's number.
    width: usize,
    state: SimState,
    out: Vec<FineBehavior>,
}

impl<'a> Replay<'a> {
    fn new(
        ctx: &'a Ctx<'a>,
        iterand: &'a Iterand,
        coarse: &'a CoarsePlan,
        initial: &SimState,
    ) -> Self {
        let behaviors = &iterand.behaviors.behaviors;
        // Executed behaviors (a round from telemetry) are history: the PDDL has no action for
        // them, and the fine plan keeps them as they were; the planner's plan follows them,
        // from the reported state `initial`.
        let out: Vec<FineBehavior> = coarse
            .behaviors
            .iter()
            .zip(behaviors)
            .filter(|(p, _)| p.executed)
            .map(|(p, inst)| FineBehavior {
                instance: inst.clone(),
                planned: p.clone(),
                scheduled_duration: p.duration,
            })
            .collect();
        Replay {
            ctx,
            iterand,
            coarse,
            by_id: (behaviors.iter().enumerate())
                .map(|(i, b)| (b.id.as_str(), i))
                .collect(),
            inserted: behaviors.iter().filter(|b| b.inserted).count(),
            width: 2usize.max(behaviors.len().to_string().len()),
            state: initial.clone(),
            out,
        }
    }

    /// Step `k` of `steps`: its behavior computed where the planner placed it, or the
    /// model's refusal of it (a finding for the operator).
    fn step(
        &mut self,
        plan: &OperationPlan,
        steps: &[Step],
        k: usize,
    ) -> Result<Option<Infeasibility>, StageError> {
        let (start, dur, role) = steps[k];
        let (instance, sequence, previous) = self.instance(role)?;
        let (ctx, state) = (self.ctx, &mut self.state);
        let idle_from = state.energy;
        let computed = if start > state.time {
            idle_until(ctx, state, start).map_err(|m| StageError::Behavior {
                behavior_id: instance.id.clone(),
                behavior: instance.behavior.clone(),
                message: m,
            })
        } else {
            state.time = start;
            Ok(())
        }
        .and_then(|()| expand_behavior(ctx, &instance, &sequence, state, previous));
        let mut planned = match computed {
            Ok(p) => p,
            // The model refuses what the planner chose (a charge where the Sun gives no
            // power): a finding for the operator, naming the behavior the step came before.
            Err(e) if e.kind() != FaultKind::System => {
                let before = steps[k + 1..].iter().find_map(|(_, _, r)| match r {
                    ActionRole::Behavior(id) => Some(id.as_str()),
                    ActionRole::Insert(_) | ActionRole::Sized { .. } => None,
                });
                let behaviors = Some(&self.iterand.behaviors);
                return Ok(Some(refusal(ctx, plan, behaviors, &e, 6, before)));
            }
            Err(e) => return Err(e),
        };
        planned.idle_energy = planned.energy_start - idle_from;
        // The window the operator's brackets bound it to (stage 4) stays its window.
        if let ActionRole::Behavior(_) = role {
            planned.window = previous.map_or(planned.window, |p| p.window);
        }
        self.out.push(FineBehavior {
            instance,
            planned,
            scheduled_duration: dur,
        });
        Ok(None)
    }

    /// The instance a step stands for, its sequence, and what it was computed as before.
    fn instance(
        &mut self,
        role: &ActionRole,
    ) -> Result<
        (
            BehaviorInstance,
            InstanceSequence,
            Option<&'a PlannedBehavior>,
        ),
        StageError,
    > {
        let (ctx, iterand, coarse) = (self.ctx, self.iterand, self.coarse);
        match role {
            ActionRole::Behavior(id) => {
                let k = *self.by_id.get(id.as_str()).ok_or_else(|| {
                    StageError::Planner(format!("the plan names unknown behavior '{id}'"))
                })?;
                Ok((
                    iterand.behaviors.behaviors[k].clone(),
                    iterand.sequences[k].clone(),
                    coarse.behaviors.get(k),
                ))
            }
            ActionRole::Insert(kind) | ActionRole::Sized { behavior: kind, .. } => {
                let ins = coarse
                    .insertable
                    .iter()
                    .find(|i| &i.behavior == kind)
                    .ok_or_else(|| StageError::Planner(format!("no insertable '{kind}'")))?;
                self.inserted += 1;
                let mut inst = ins.instance.clone();
                inst.id = format!("c{:0width$}", self.inserted, width = self.width);
                // A sized charge takes the value the planner chose, and every value is
                // computed again from it (the estimate's were for the default).
                let mut previous = ins.estimate.as_ref();
                if let ActionRole::Sized { target, .. } = role
                    && let Some(sizing) = ctx
                        .lib
                        .library
                        .behavior(kind)
                        .and_then(|b| b.sized.as_ref())
                {
                    inst.params
                        .insert(sizing.param.clone(), crate::value::Value::Float(*target));
                    previous = None;
                }
                let seq = resolve_behavior(ctx.lib, &inst)?;
                Ok((inst, seq, previous))
            }
        }
    }
}
