//! The planner's front door: ground, search, remove slack, validate.
//!
//! Every plan that leaves here has passed the independent validator (crate `validate`, VAL's
//! semantics at ε = 1 ms) on exactly the text that will be printed. The compressed schedule is
//! preferred; if it fails validation the search's own (always ε-separated) schedule is used;
//! if that fails too, it is a planner bug and reported as [`SolveError::InvalidPlan`], never
//! emitted.

use crate::ground::{GroundError, GroundLimits, ground};
use crate::schedule::compress;
use crate::search::{self, Control, Outcome, Progress, Schedule, Stop};
use crate::task::Task;
use pddl::{Domain, Name, Plan, PlanStep, Problem};

/// Everything the planner can be told.
#[derive(Clone, Debug, Default)]
pub struct SolveOptions {
    /// Grounding limits.
    pub ground: GroundLimits,
    /// Search options (first plan only, memory cap).
    pub search: search::Options,
}

/// What the caller of [`solve`] provides: stopping and reporting.
pub trait Observer {
    /// Asked every few hundred expansions; `Some` stops the search.
    fn check(&mut self, progress: &Progress) -> Option<Stop>;
    /// A validated plan better than all before: its text and the validator's value.
    fn plan_found(&mut self, _plan: &Plan, _value: f64, _progress: &Progress) {}
    /// The share of the time budget used so far, in `[0, 1]`, if the observer keeps time;
    /// the planner uses it to split the budget between its search phases.
    fn budget_used(&self) -> Option<f64> {
        None
    }
}

/// A validated plan.
#[derive(Clone, Debug)]
pub struct Found {
    /// The plan as it will be printed.
    pub plan: Plan,
    /// The validator's value: the metric, or the makespan without one.
    pub value: f64,
}

/// How solving ended.
#[derive(Clone, Debug)]
pub enum Solved {
    /// A plan; `stopped` says why the improvement phase ended early, if it did.
    Plan {
        /// The best plan.
        best: Found,
        /// The limit that ended the anytime phase, if any.
        stopped: Option<Stop>,
    },
    /// Proved unsolvable: why, for the user.
    Unsolvable(String),
    /// A limit was reached before any plan.
    Stopped(Stop),
}

/// Faults that are not an answer.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The task could not be grounded.
    #[error(transparent)]
    Ground(#[from] GroundError),
    /// The search produced a plan the validator rejects: a planner bug.
    #[error("internal error: the planner produced an invalid plan ({0}); it was not emitted")]
    InvalidPlan(String),
}

/// The printable plan of a schedule.
pub fn to_plan(task: &Task, schedule: &Schedule) -> Plan {
    let steps = schedule
        .steps
        .iter()
        .filter_map(|s| {
            let a = task.actions.get(s.action.index())?;
            Some(PlanStep {
                time: Some(s.time),
                action: Name::new(a.name.clone()),
                args: a.args.iter().map(|x| Name::new(x.clone())).collect(),
                duration: s.duration,
                span: pddl::Span::default(),
            })
        })
        .collect();
    Plan { steps }
}

struct Checker<'a> {
    /// Stop the current phase once this share of the budget is used.
    phase_share: f64,
    /// ... but only once there is a plan (a phase that searches for the first one goes on).
    share_needs_plan: bool,
    best_makespan: f64,
    domain: &'a Domain,
    problem: &'a Problem,
    task: &'a Task,
    observer: &'a mut dyn Observer,
    best: Option<Found>,
    error: Option<String>,
    maximize: bool,
}

impl Checker<'_> {
    /// Validates a plan as printed (text round trip included).
    fn check_plan(&self, schedule: &Schedule) -> Result<Found, String> {
        let plan = to_plan(self.task, schedule);
        let printed = plan.to_string();
        let reread = pddl::parse_plan(&printed).map_err(|e| e.to_string())?;
        let report = validate::validate(
            self.domain,
            self.problem,
            &reread,
            &validate::Options::default(),
        );
        if report.valid {
            Ok(Found {
                plan: reread,
                value: report.value.unwrap_or(report.makespan),
            })
        } else {
            Err(report
                .failure
                .map(|f| f.to_string())
                .unwrap_or_else(|| "rejected".into()))
        }
    }

    fn better(&self, value: f64) -> bool {
        match &self.best {
            None => true,
            Some(b) if self.maximize => value > b.value,
            Some(b) => value < b.value,
        }
    }
}

impl Checker<'_> {
    /// Greedy action elimination (Nakhost & Müller, ICAPS 2010): for each step in turn,
    /// drop it and every later step that then fails, and keep the shorter plan if it still
    /// reaches the goal. Searches guided by a relaxed plan leave detours (a crate loaded and
    /// unloaded again, a truck driven back and forth) that no rescheduling removes. The
    /// validator judges each candidate at the steps' own times and names the step that
    /// fails, which is the next one to drop. Bounded: at most `4 n` validations, and it
    /// stops when the observer asks.
    fn eliminate(&mut self, schedule: &Schedule, progress: &Progress) -> Schedule {
        let mut steps = schedule.steps.clone();
        let n = steps.len();
        if !(2..=2000).contains(&n) {
            return schedule.clone();
        }
        let mut validations = 0;
        let mut i = 0;
        while i < steps.len() && validations < 4 * n {
            if validations % 32 == 0 && self.observer.check(progress).is_some() {
                break;
            }
            let mut candidate = steps.clone();
            candidate.remove(i);
            let accepted = loop {
                validations += 1;
                let plan = to_plan(
                    self.task,
                    &Schedule {
                        steps: candidate.clone(),
                    },
                );
                let report = validate::validate(
                    self.domain,
                    self.problem,
                    &plan,
                    &validate::Options::default(),
                );
                if report.valid {
                    let better = match (report.value, self.best.as_ref()) {
                        (Some(v), Some(b)) if self.maximize => v >= b.value,
                        _ => true,
                    };
                    break better;
                }
                // Only a step at or after the one removed may be dropped in its wake.
                match report.failure.and_then(|f| f.step) {
                    Some(j) if j >= i && j < candidate.len() && validations < 4 * n => {
                        candidate.remove(j);
                    }
                    _ => break false,
                }
            };
            if accepted {
                steps = candidate;
            } else {
                i += 1;
            }
        }
        Schedule { steps }
    }
}

impl Control for Checker<'_> {
    fn check(&mut self, progress: &Progress) -> Option<Stop> {
        if let Some(stop) = self.observer.check(progress) {
            return Some(stop);
        }
        if self.share_needs_plan && self.best.is_none() {
            return None;
        }
        let used = self.observer.budget_used().unwrap_or(0.0);
        (used >= self.phase_share).then_some(Stop::Budget)
    }

    fn improved(&mut self, schedule: &Schedule, progress: &Progress) {
        let reduced = self.eliminate(schedule, progress);
        let schedule = &reduced;
        let compressed = compress(self.task, schedule)
            .and_then(|c| self.check_plan(&c).ok().map(|f| (f, c.makespan())));
        let (found, makespan) = match compressed {
            Some(f) => f,
            None => match self.check_plan(schedule) {
                Ok(f) => (f, schedule.makespan()),
                Err(why) => {
                    self.error.get_or_insert(why);
                    return;
                }
            },
        };
        self.best_makespan = self.best_makespan.min(makespan);
        if self.better(found.value) {
            self.observer.plan_found(&found.plan, found.value, progress);
            self.best = Some(found);
        }
    }
}

/// The positive goal atoms of a conjunctive goal that are neither initially true nor among
/// the task's fluent facts, i.e. that nothing can ever make true.
fn never_true_goals(problem: &Problem, task: &Task) -> Vec<String> {
    fn atoms<'a>(c: &'a pddl::Condition, out: &mut Vec<&'a pddl::Atom>) {
        match c {
            pddl::Condition::And(cs, _) => cs.iter().for_each(|c| atoms(c, out)),
            pddl::Condition::Atom(a) => out.push(a),
            _ => {}
        }
    }
    let mut goal = Vec::new();
    atoms(&problem.goal, &mut goal);
    let initially: std::collections::HashSet<&pddl::Atom> = problem
        .init
        .iter()
        .filter_map(|e| match e {
            pddl::InitElement::Atom(a) => Some(a),
            _ => None,
        })
        .collect();
    goal.into_iter()
        .filter(|a| {
            let args: Vec<&str> = a.args.iter().map(|t| t.name().as_str()).collect();
            task.find_fact(a.predicate.as_str(), &args).is_none() && !initially.contains(a)
        })
        .map(pddl::print::atom_to_string)
        .collect()
}

/// Solves a checked domain and problem.
pub fn solve(
    domain: &Domain,
    problem: &Problem,
    options: &SolveOptions,
    observer: &mut dyn Observer,
) -> Result<Solved, SolveError> {
    let task = ground(domain, problem, &options.ground)?;
    if task.goal.is_false() {
        let missing = never_true_goals(problem, &task);
        let what = if missing.is_empty() {
            "the goal".to_string()
        } else {
            format!("goal {}", missing.join(", "))
        };
        return Ok(Solved::Unsolvable(format!(
            "{what} can never hold: no action or timed literal can make it true"
        )));
    }
    let maximize = problem
        .metric
        .as_ref()
        .is_some_and(|m| m.optimization == pddl::Optimization::Maximize);
    let mut checker = Checker {
        phase_share: if task.tils.is_empty() { 0.5 } else { 0.15 },
        share_needs_plan: false,
        best_makespan: f64::INFINITY,
        domain,
        problem,
        task: &task,
        observer,
        best: None,
        error: None,
        maximize,
    };
    // Phase 1: one action at a time (compressed), for the first plan, on half the budget.
    let mut first = options.search.clone();
    first.sequential = true;
    first.first_only = true;
    if checker.observer.budget_used().is_none() {
        first.max_expansions = first.max_expansions.min(200_000);
    }
    let outcome1 = search::search(&task, &first, &mut checker);
    if let Outcome::Unreachable(_) = outcome1 {
        return Ok(unsolvable(&task, outcome1));
    }
    let external = |o: &Outcome| match o {
        Outcome::Stopped(s)
        | Outcome::Solved {
            stopped: Some(s), ..
        } => (*s != Stop::Budget).then_some(*s),
        _ => None,
    };
    let mut stopped = external(&outcome1);
    let mut outcome = outcome1;
    // Phase 2: concurrent, anytime, below the best makespan so far, ties first in first
    // out, up to three quarters of the budget (or on, while there is no plan yet).
    if stopped.is_none() && !(options.search.first_only && checker.best.is_some()) {
        checker.phase_share = 0.75;
        checker.share_needs_plan = true;
        let mut second = options.search.clone();
        second.sequential = false;
        second.bound = second.bound.min(checker.best_makespan);
        outcome = search::search(&task, &second, &mut checker);
        stopped = external(&outcome);
        // Phase 3: the same search again from the start below the new best, ties to the
        // earliest clock. The orders find different plans (FIFO: satellite, depots; by
        // clock: elevator, driverlog), so the budget is split between them.
        let budget_ended = matches!(
            outcome,
            Outcome::Stopped(Stop::Budget)
                | Outcome::Solved {
                    stopped: Some(Stop::Budget),
                    ..
                }
        );
        if stopped.is_none() && budget_ended && !options.search.first_only {
            checker.phase_share = f64::INFINITY;
            let mut third = second.clone();
            third.time_ties = true;
            third.bound = options.search.bound.min(checker.best_makespan);
            outcome = search::search(&task, &third, &mut checker);
            stopped = external(&outcome);
        }
    }
    if let Some(best) = checker.best {
        return Ok(Solved::Plan { best, stopped });
    }
    if let Some(why) = checker.error {
        return Err(SolveError::InvalidPlan(why));
    }
    Ok(unsolvable(&task, outcome))
}

fn unsolvable(task: &Task, outcome: Outcome) -> Solved {
    match outcome {
        Outcome::Solved { .. } | Outcome::Exhausted => Solved::Unsolvable(
            "the reachable state space was exhausted without reaching the goal".into(),
        ),
        Outcome::Unreachable(goals) => {
            let names: Vec<String> = goals
                .iter()
                .filter_map(|g| task.fact(*g).map(|f| f.to_string()))
                .collect();
            Solved::Unsolvable(format!(
                "goal {} cannot be reached, even ignoring deletes and numeric conditions",
                names.join(", ")
            ))
        }
        Outcome::Stopped(s) => Solved::Stopped(s),
    }
}
