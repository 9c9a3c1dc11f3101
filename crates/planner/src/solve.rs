//! The planner's front door: ground, search, remove slack, validate.
//!
//! Every plan that leaves here has passed the independent validator (crate `validate`, VAL's
//! semantics at ε = 1 ms) on exactly the text that will be printed. The compressed schedule is
//! preferred; if it fails validation the search's own (always ε-separated) schedule is used;
//! if that fails too, it is a planner bug and reported as [`SolveError::InvalidPlan`], never
//! emitted.

use crate::bound::{MakespanBound, makespan_bound};
use crate::ground::{GroundError, GroundLimits, ground};
use crate::improve::Improver;
use crate::schedule::compress;
use crate::search::{self, Control, Outcome, Progress, Schedule, Slice, Stop};
use crate::task::{Expr, Task};
use crate::timeline::{Timeline, Verdict};
use pddl::{Domain, Name, Plan, PlanStep, Problem};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, mpsc};

/// Everything the planner can be told.
#[derive(Clone, Debug, Default)]
pub struct SolveOptions {
    /// Grounding limits.
    pub ground: GroundLimits,
    /// Search options (first plan only, memory cap).
    pub search: search::Options,
    /// Search threads (0 and 1 both mean one). Thread 0 runs the one-thread pipeline whole
    /// and prunes by its own plans only, so that what it finds does not depend on the
    /// others; each extra thread runs the improvement phase's configurations (and the
    /// plan-neighbourhood improvement) from the start, pruned by the best plan of all. One
    /// thread is deterministic; with several, which plans come first depends on timing, but
    /// the best is never worse than thread 0's, which is the one-thread result.
    pub threads: usize,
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
    /// The lower bound on the makespan of every valid plan ([`crate::bound`]), told once
    /// before the search when the plan's value is its makespan.
    fn bound_known(&mut self, _bound: &MakespanBound) {}
}

/// A validated plan.
#[derive(Clone, Debug)]
pub struct Found {
    /// The plan as it will be printed.
    pub plan: Plan,
    /// The validator's value: the metric, or VAL's step count without one.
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

/// Makes a schedule the search found printable: greedy action elimination, slack removal,
/// and the validator's verdict on the printed text. Each thread has its own (one validator,
/// so each step is grounded once per thread).
struct Polish<'a> {
    validator: validate::Validator<'a>,
    task: &'a Task,
    maximize: bool,
}

impl Polish<'_> {
    /// Validates a plan as printed (text round trip included).
    fn check_plan(&mut self, schedule: &Schedule) -> Result<Found, String> {
        let plan = to_plan(self.task, schedule);
        let printed = plan.to_string();
        let reread = pddl::parse_plan(&printed).map_err(|e| e.to_string())?;
        let report = self.validator.validate(&reread);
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

    /// Eliminates, compresses and validates `schedule`: the validated plan and the schedule
    /// it prints (the compressed one if it validates, else the search's own). `best` is
    /// the best value so far (elimination keeps a maximised metric from falling below it);
    /// `stop` is asked now and then during elimination.
    fn finish(
        &mut self,
        schedule: &Schedule,
        best: Option<f64>,
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<(Found, Schedule), String> {
        let reduced = self.eliminate(schedule, best, stop);
        if let Some(c) = compress(self.task, &reduced)
            && let Ok(f) = self.check_plan(&c)
        {
            return Ok((f, c));
        }
        self.check_plan(&reduced).map(|f| (f, reduced))
    }

    /// Greedy action elimination (Nakhost & Müller, ICAPS 2010): for each step in turn,
    /// drop it and every later step that then fails, and keep the shorter plan if it still
    /// reaches the goal. Searches guided by a relaxed plan leave detours (a crate loaded and
    /// unloaded again, a truck driven back and forth) that no rescheduling removes. The
    /// validator judges each candidate at the steps' own times and names the step that
    /// fails, which is the next one to drop. Bounded: at most `4 n` validations, and it
    /// stops when `stop` says so. Steps that [`indispensable`] proves needed are not
    /// tried, and a cascade that would drop one stops: in an HPOM plan that is nearly every
    /// step (each behavior's action alone achieves its part of the goal), and those failing
    /// validations were most of the time a large plan took to solve.
    fn eliminate(
        &mut self,
        schedule: &Schedule,
        best: Option<f64>,
        stop: &mut dyn FnMut() -> bool,
    ) -> Schedule {
        let mut steps = schedule.steps.clone();
        let n = steps.len();
        if !(2..=2000).contains(&n) {
            return schedule.clone();
        }
        let mut needed = indispensable(self.task, &steps);
        // The printable plan of `steps`, kept in step with them: a candidate's removals are
        // made in it and undone when the candidate is rejected, instead of printing every
        // step's names again for each validation (most of a 1,500-step plan's elimination).
        let mut plan = to_plan(self.task, schedule);
        if plan.steps.len() != n {
            return schedule.clone();
        }
        let mut timeline = Timeline::new(self.task, &steps);
        let (mut validations, mut plays) = (0, 0);
        let mut i = 0;
        while i < steps.len() && validations < 4 * n {
            if needed.get(i).copied().unwrap_or(false) {
                i += 1;
                continue;
            }
            if (validations + plays) % 32 == 0 && stop() {
                break;
            }
            // The model's answer first: a candidate it sees fail is not validated.
            if plays < 8 * n && !may_drop(&timeline, i, &needed, &mut plays) {
                i += 1;
                continue;
            }
            let mut candidate = steps.clone();
            candidate.remove(i);
            // Which of the candidate's steps are needed: a cascade that reaches one can only
            // fail, so it stops there.
            let mut candidate_needed = needed.clone();
            candidate_needed.remove(i);
            let mut removed = vec![(i, plan.steps.remove(i))];
            let accepted = loop {
                validations += 1;
                let report = self.validator.validate(&plan);
                if report.valid {
                    let better = match (report.value, best) {
                        (Some(v), Some(b)) if self.maximize => v >= b,
                        _ => true,
                    };
                    break better;
                }
                // Only a step at or after the one removed may be dropped in its wake.
                match report.failure.and_then(|f| f.step) {
                    Some(j)
                        if j >= i
                            && j < candidate.len()
                            && !candidate_needed[j]
                            && validations < 4 * n =>
                    {
                        candidate.remove(j);
                        candidate_needed.remove(j);
                        removed.push((j, plan.steps.remove(j)));
                    }
                    _ => break false,
                }
            };
            if accepted {
                steps = candidate;
                needed = indispensable(self.task, &steps);
                timeline = Timeline::new(self.task, &steps);
            } else {
                for (k, step) in removed.into_iter().rev() {
                    plan.steps.insert(k, step);
                }
                i += 1;
            }
        }
        Schedule { steps }
    }
}

/// The control of thread 0, which runs the one-thread pipeline whole: it reports to the
/// observer, validates its own plans, and collects the other threads' (validated there).
struct Checker<'a> {
    /// Stop the current phase once this share of the budget is used.
    phase_share: f64,
    /// ... but only once there is a plan (a phase that searches for the first one goes on).
    share_needs_plan: bool,
    /// The best makespan of thread 0's own plans: its searches prune by this alone, so
    /// that they run as they would with one thread whatever the others find.
    own_makespan: f64,
    polish: Polish<'a>,
    observer: &'a mut dyn Observer,
    best: Option<Found>,
    /// The schedule of thread 0's own best plan, which its plan-neighbourhood improvement
    /// starts from (not the other threads', so that it runs as it would alone).
    own_schedule: Option<Schedule>,
    error: Option<String>,
    /// The incumbent and the signals the threads share ...
    shared: &'a Shared,
    /// ... and the plans the other threads found and validated.
    inbox: Option<mpsc::Receiver<(Found, Schedule)>>,
    /// The main search's latest progress, passed on with the other threads' plans.
    last: Progress,
}

impl Checker<'_> {
    fn better(&self, value: f64) -> bool {
        match &self.best {
            None => true,
            Some(b) if self.polish.maximize => value > b.value,
            Some(b) => value < b.value,
        }
    }

    /// Takes a validated plan (this thread's or another's) as the incumbent if it is better.
    fn accept(&mut self, found: Found, schedule: Schedule, progress: &Progress) {
        let makespan = schedule.makespan();
        self.shared.tighten(makespan);
        if self.better(found.value) {
            self.observer.plan_found(&found.plan, found.value, progress);
            self.best = Some(found);
            self.shared.offer(&schedule);
        }
    }
}

/// Whether dropping step `i` (and the steps not `needed` that then fail, in turn) may leave
/// a plan that reaches the goal, as the planner's model plays it ([`Timeline`]): `false`
/// only when the model sees it fail, so the validator is not asked. Counts its plays (at
/// most one per step of the plan; past that, the validator decides).
fn may_drop(timeline: &Timeline<'_>, i: usize, needed: &[bool], plays: &mut usize) -> bool {
    let limit = *plays + needed.len();
    let mut skip = vec![false; needed.len()];
    skip[i] = true;
    loop {
        if *plays >= limit {
            return true;
        }
        *plays += 1;
        match timeline.without(&skip) {
            None | Some(Verdict::Reaches) => return true,
            Some(Verdict::MissesGoal) => return false,
            Some(Verdict::Fails(j)) => {
                if j < i || skip.get(j).is_none_or(|&s| s) || needed[j] {
                    return false;
                }
                skip[j] = true;
            }
        }
    }
}

/// Which steps of a valid plan no elimination can drop: a step is needed when it is the
/// only one of the plan that may add (conditionally or not) a fact of the goal's conjunction
/// that is neither true initially nor added by a timed literal, or such a fact of a condition
/// (at start, over all, at end) of a needed step. Without it that fact never holds, so the
/// goal, or the needed step (and, when it is dropped in turn, the goal), fails: trying to drop
/// it could only fail. Other steps may or may not be droppable; they are tried.
fn indispensable(task: &Task, steps: &[search::Step]) -> Vec<bool> {
    /// No step adds the fact (`usize::MAX`), or more than one does (`usize::MAX - 1`).
    const NONE: usize = usize::MAX;
    const MANY: usize = usize::MAX - 1;
    let mut free = vec![false; task.facts.len()];
    for f in &task.init {
        if let Some(x) = free.get_mut(f.index()) {
            *x = true;
        }
    }
    for t in task.tils.iter().filter(|t| t.add) {
        if let Some(x) = free.get_mut(t.fact.index()) {
            *x = true;
        }
    }
    let mut adder = vec![NONE; task.facts.len()];
    for (k, step) in steps.iter().enumerate() {
        let Some(action) = task.actions.get(step.action.index()) else {
            return vec![false; steps.len()];
        };
        for f in action.facts_added() {
            if let Some(a) = adder.get_mut(f.index()) {
                *a = if *a == NONE { k } else { MANY };
            }
        }
    }
    let mut needed = vec![false; steps.len()];
    let mut todo = Vec::new();
    let need = |f: crate::task::FactId, todo: &mut Vec<usize>, needed: &mut Vec<bool>| {
        if free.get(f.index()).copied().unwrap_or(true) {
            return;
        }
        match adder.get(f.index()) {
            Some(&k) if k < steps.len() && !needed[k] => {
                needed[k] = true;
                todo.push(k);
            }
            _ => {}
        }
    };
    for &f in &task.goal.pos {
        need(f, &mut todo, &mut needed);
    }
    while let Some(k) = todo.pop() {
        let Some(action) = task.actions.get(steps[k].action.index()) else {
            continue;
        };
        for c in action.conditions() {
            for &f in &c.pos {
                need(f, &mut todo, &mut needed);
            }
        }
    }
    needed
}

impl Checker<'_> {
    /// Takes the plans other threads found.
    fn drain(&mut self) {
        let Some(inbox) = self.inbox.take() else {
            return;
        };
        while let Ok((found, schedule)) = inbox.try_recv() {
            let progress = self.last.clone();
            self.accept(found, schedule, &progress);
        }
        self.inbox = Some(inbox);
    }
}

impl Control for Checker<'_> {
    fn bound(&self) -> f64 {
        self.own_makespan
    }

    fn finished(&self) -> bool {
        self.shared.done.load(Ordering::SeqCst)
    }

    fn check(&mut self, progress: &Progress) -> Option<Stop> {
        match self.observer.check(progress) {
            // The other threads give way first: they stop and free their states, and this
            // one goes on as it would alone.
            Some(Stop::Memory) if self.shared.live.load(Ordering::SeqCst) > 0 => {
                self.shared.shed.store(true, Ordering::SeqCst);
            }
            Some(stop) => return Some(stop),
            None => {}
        }
        self.last.clone_from(progress);
        self.drain();
        if self.finished() {
            return Some(Stop::Budget);
        }
        if self.share_needs_plan && self.best.is_none() {
            return None;
        }
        let used = self.observer.budget_used().unwrap_or(0.0);
        (used >= self.phase_share).then_some(Stop::Budget)
    }

    fn improved(&mut self, schedule: &Schedule, progress: &Progress) {
        let best = self.best.as_ref().map(|b| b.value);
        let mut stop = || self.observer.check(progress).is_some();
        match self.polish.finish(schedule, best, &mut stop) {
            Ok((found, printed)) => {
                if printed.makespan() < self.own_makespan {
                    self.own_makespan = printed.makespan();
                    self.own_schedule = Some(printed.clone());
                }
                self.accept(found, printed, progress);
            }
            Err(why) => {
                self.error.get_or_insert(why);
            }
        }
    }

    fn incumbent(&self) -> Option<Schedule> {
        self.own_schedule.clone()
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
    let by_makespan = value_is_makespan(&task);
    let lower = by_makespan.then(|| makespan_bound(&task)).flatten();
    if let Some(b) = &lower {
        observer.bound_known(b);
    }
    let threads = options.threads.max(1);
    let search_options = options.search.clone();
    let configs = improvement_configs(&task, &search_options);
    let shared = Shared::new(search_options.bound, lower);
    let (found_tx, found_rx) = mpsc::channel();
    let polish = |task| Polish {
        validator: validate::Validator::new(domain, problem, &validate::Options::default()),
        task,
        maximize,
    };
    let mut checker = Checker {
        phase_share: first_plan_share(&task, threads),
        share_needs_plan: false,
        own_makespan: search_options.bound,
        polish: polish(&task),
        observer,
        best: None,
        own_schedule: None,
        error: None,
        shared: &shared,
        inbox: (threads > 1).then_some(found_rx),
        last: Progress::default(),
    };
    let task = &task;
    let turns = std::thread::scope(|scope| {
        // Thread 0 (this one) runs the one-thread pipeline whole; threads 1.. add searches
        // of their own from the start, never taking work from it.
        for k in 1..threads {
            let mine = extra_configs(&configs, k, search_options.memory_limit / 2);
            let tx = found_tx.clone();
            let shared = &shared;
            let polish = polish(task);
            shared.live.fetch_add(1, Ordering::SeqCst);
            scope.spawn(move || {
                let mut worker = Worker {
                    shared,
                    found: tx,
                    polish,
                };
                let mut improver = Improver::new(task, by_makespan);
                let result = take_turns(task, &mine, &mut worker, &mut improver);
                // A search that ran out of states before anyone had a plan proves there is
                // none. Below a bound it proves less (a plan it pruned may compress below
                // the bound), so thread 0 goes on then.
                if result.exhausted && shared.bound().is_infinite() {
                    shared.done.store(true, Ordering::SeqCst);
                }
                drop(worker);
                shared.live.fetch_sub(1, Ordering::SeqCst);
            });
        }
        drop(found_tx);
        let mut improver = Improver::new(task, by_makespan);
        let result = main_thread(task, &search_options, &configs, &mut checker, &mut improver);
        shared.stop.store(true, Ordering::SeqCst);
        result
    });
    // Plans the other threads sent after this one stopped listening.
    checker.drain();
    let exhausted = turns.exhausted || shared.done.load(Ordering::SeqCst);
    if let Some(best) = checker.best {
        return Ok(Solved::Plan {
            best,
            stopped: turns.stopped,
        });
    }
    if let Some(why) = checker.error {
        return Err(SolveError::InvalidPlan(why));
    }
    if exhausted {
        return Ok(unsolvable(task, Outcome::Exhausted));
    }
    Ok(unsolvable(task, turns.outcome))
}

/// The share of the budget after which thread 0's first-plan search (one action at a time)
/// gives way to the improvement configurations, if it has no plan by then. With one thread
/// it is half (a fifth and less where timed literals make the temporal guidance of the
/// configurations the better bet). With more threads those configurations already run on
/// the others from the start, so thread 0 keeps searching for its first plan to the end:
/// a shared machine slows it, and a share measured by the clock would stop it short of
/// where it gets alone (depots p05 of IPC 2002 at 10 s, first plan at 4.6 s alone).
fn first_plan_share(task: &Task, threads: usize) -> f64 {
    match (threads, task.tils.is_empty()) {
        (0 | 1, true) => 0.5,
        (0 | 1, false) => 0.15,
        _ => 1.0,
    }
}

/// Whether the value of a plan is its makespan: the metric minimises `(total-time)`.
/// Without a metric the validator values a plan, as VAL does, by its step count.
fn value_is_makespan(task: &Task) -> bool {
    task.metric.as_ref().is_some_and(|m| {
        m.optimization == pddl::Optimization::Minimize && matches!(m.expr, Expr::TotalTime)
    })
}

/// The configurations of extra thread `k`: those of the improvement phase, from the `k - 1`-th
/// on (so that each extra thread starts with another), with `memory` bytes of states in all.
fn extra_configs(configs: &[search::Options], k: usize, memory: usize) -> Vec<search::Options> {
    let n = configs.len().max(1);
    (0..configs.len())
        .filter_map(|i| configs.get((i + k - 1) % n))
        .map(|c| {
            let mut c = c.clone();
            c.memory_limit = memory;
            c
        })
        .collect()
}

/// Why a search ended, for the caller: the limit that stopped it, if it was not internal.
fn external(o: &Outcome) -> Option<Stop> {
    match o {
        Outcome::Stopped(s)
        | Outcome::Solved {
            stopped: Some(s), ..
        } => (*s != Stop::Budget).then_some(*s),
        _ => None,
    }
}

/// What one thread's searches ended with.
struct Turns {
    /// The last search's outcome.
    outcome: Outcome,
    /// The limit that stopped it from outside, if any.
    stopped: Option<Stop>,
    /// A search ended by itself: the whole space below the bound was searched (or, with
    /// `first_only`, a plan was found).
    exhausted: bool,
}

/// The search on the main thread: phase 1 (one action at a time, for the first plan), then
/// its share of the improvement configurations.
fn main_thread(
    task: &Task,
    options: &search::Options,
    configs: &[search::Options],
    checker: &mut Checker<'_>,
    improver: &mut Option<Improver>,
) -> Turns {
    let mut first = options.clone();
    first.sequential = true;
    first.first_only = true;
    if checker.observer.budget_used().is_none() {
        first.max_expansions = first.max_expansions.min(200_000);
    }
    let outcome = search::search(task, &first, checker);
    let stopped = external(&outcome);
    // An unreachable goal is reported as such (the outcome names it), not as exhaustion.
    let unreachable = matches!(outcome, Outcome::Unreachable(_));
    if unreachable || stopped.is_some() || (options.first_only && checker.best.is_some()) {
        return Turns {
            outcome,
            stopped,
            exhausted: false,
        };
    }
    checker.phase_share = f64::INFINITY;
    take_turns(task, configs, checker, improver)
}

/// Phase 2, concurrent and anytime, below the best makespan so far: `configs` take turns of
/// [`SLICE`] expansions, each resuming its own search where it paused (a one-thread
/// portfolio: no configuration's work is lost), every one pruning by the best makespan any
/// has found. Until some plan is known only the first configuration runs, so that a deep
/// first plan (depots p09 of IPC 2002) is not slowed by the others. Expansions, not
/// seconds, decide the turns, so a single thread is repeatable; the time limit only decides
/// how far it gets. Once there is an incumbent, the plan-neighbourhood improvement
/// ([`crate::improve`]) takes a turn of a few moves after each configuration's slice.
fn take_turns(
    task: &Task,
    configs: &[search::Options],
    control: &mut dyn Control,
    improver: &mut Option<Improver>,
) -> Turns {
    let mut turns = Turns {
        outcome: Outcome::Stopped(Stop::Budget),
        stopped: None,
        exhausted: false,
    };
    let mut searches: Vec<Option<search::Search<'_>>> = Vec::new();
    let mut live = configs.len();
    // The configurations' expansions so far: the moves may spend as many.
    let mut searched: u64 = 0;
    while live > 0 {
        for (i, config) in configs.iter().enumerate() {
            let first_alive = searches.first().is_none_or(|s| s.is_some());
            if i > 0 && first_alive && control.bound().is_infinite() {
                break;
            }
            if searches.len() <= i {
                let mut run = config.clone();
                run.bound = run.bound.min(control.bound());
                if i > 0 {
                    // Later configurations share the memory of the first.
                    run.memory_limit /= configs.len();
                }
                searches.push(Some(search::Search::new(task, &run)));
            }
            let Some(search) = searches[i].as_mut() else {
                continue;
            };
            match search.resume(SLICE, control) {
                Slice::Paused => {}
                Slice::Done(outcome) => {
                    turns.stopped = external(&outcome);
                    turns.exhausted = matches!(
                        outcome,
                        Outcome::Exhausted | Outcome::Solved { stopped: None, .. }
                    );
                    turns.outcome = outcome;
                    // Stopped from outside, or the whole space below the bound searched (or,
                    // with `first_only`, a plan): no configuration can do better. A search
                    // out of its memory or expansions leaves the others to go on.
                    let own_limit = matches!(turns.stopped, None | Some(Stop::Memory));
                    if turns.exhausted || !own_limit || live == 1 {
                        return turns;
                    }
                    turns.stopped = None;
                    searches[i] = None;
                    live -= 1;
                }
            }
            searched += SLICE;
            if let Some(stop) = (improver.as_mut()).and_then(|i| i.turn(task, control, searched)) {
                turns.stopped = (stop != Stop::Budget).then_some(stop);
                return turns;
            }
            if control.finished() {
                return turns;
            }
        }
    }
    turns
}

/// The incumbent and the stop signals shared by the search threads.
struct Shared {
    /// The main thread is done: the others stop.
    stop: AtomicBool,
    /// Some thread's search ended by itself (no other can do better), or a plan meets the
    /// makespan bound.
    done: AtomicBool,
    /// The heap is at the memory limit: the extra threads stop and free their states.
    shed: AtomicBool,
    /// Extra threads still running.
    live: AtomicUsize,
    /// The best makespan known, as `f64` bits (non-negative, so the bits order as the
    /// numbers do).
    bound: AtomicU64,
    /// The lower bound on the makespan, where the value is the makespan.
    lower: Option<MakespanBound>,
    /// The best plan's schedule, for the extra threads' plan-neighbourhood improvement.
    incumbent: Mutex<Option<Schedule>>,
}

impl Shared {
    fn new(bound: f64, lower: Option<MakespanBound>) -> Self {
        Shared {
            stop: AtomicBool::new(false),
            done: AtomicBool::new(false),
            shed: AtomicBool::new(false),
            live: AtomicUsize::new(0),
            bound: AtomicU64::new(bound.max(0.0).to_bits()),
            lower,
            incumbent: Mutex::new(None),
        }
    }

    fn bound(&self) -> f64 {
        f64::from_bits(self.bound.load(Ordering::SeqCst))
    }

    /// Records a validated plan's makespan; one that meets the lower bound ends the search.
    fn tighten(&self, makespan: f64) {
        self.bound
            .fetch_min(makespan.max(0.0).to_bits(), Ordering::SeqCst);
        if self.lower.is_some_and(|l| l.met_by(makespan)) {
            self.done.store(true, Ordering::SeqCst);
        }
    }

    /// Offers a validated schedule as the incumbent of the improvement.
    fn offer(&self, schedule: &Schedule) {
        if let Ok(mut slot) = self.incumbent.lock() {
            let better = slot
                .as_ref()
                .is_none_or(|s| schedule.makespan() < s.makespan());
            if better {
                *slot = Some(schedule.clone());
            }
        }
    }
}

/// The control of a search on an extra thread: it stops when the main thread does, prunes
/// by the shared incumbent, validates its own plans and sends them to the main thread.
struct Worker<'s> {
    shared: &'s Shared,
    found: mpsc::Sender<(Found, Schedule)>,
    polish: Polish<'s>,
}

impl Control for Worker<'_> {
    fn check(&mut self, _progress: &Progress) -> Option<Stop> {
        self.finished().then_some(Stop::Cancelled)
    }

    fn improved(&mut self, plan: &Schedule, _progress: &Progress) {
        let shared = self.shared;
        let mut stop = || shared.stop.load(Ordering::SeqCst);
        // A plan that fails validation here is dropped: thread 0's own plans decide
        // whether the planner reports an error.
        if let Ok((found, printed)) = self.polish.finish(plan, None, &mut stop) {
            shared.tighten(printed.makespan());
            shared.offer(&printed);
            // The main thread hangs up only once it has stopped; the plan is then drained.
            let _ = self.found.send((found, printed));
        }
    }

    fn bound(&self) -> f64 {
        self.shared.bound()
    }

    fn finished(&self) -> bool {
        self.shared.stop.load(Ordering::SeqCst)
            || self.shared.done.load(Ordering::SeqCst)
            || self.shared.shed.load(Ordering::SeqCst)
    }

    fn incumbent(&self) -> Option<Schedule> {
        self.shared.incumbent.lock().ok().and_then(|s| s.clone())
    }
}

/// Expansions of each configuration's turn in the improvement phase.
const SLICE: u64 = 2048;

/// The search configurations the improvement phase takes turns with: ties first in first
/// out, or earliest clock first (which keeps more agents busy at once: elevator p05 of IPC
/// 2008 141 → 86 at 3 s, but satellite p05 200 → 553 when used alone); and, on tasks without
/// timed literals, the layered relaxation or the temporal one, whose relaxed plan takes every
/// fact from its earliest achiever and so spreads work over agents that act in parallel
/// (satellite-time p06 of IPC 2002: 239 → 56 at 5 s). With timed literals every
/// configuration is guided by the temporal relaxation already. Last, ties broken by the
/// makespan a state promises ([`search::Options::makespan_guidance`]), which takes the
/// shorter of two equally long ways (driverlog-time p08 412 → 288, elevator p01 of IPC
/// 2008 108 → 80, at 10 s with one thread).
fn improvement_configs(task: &Task, base: &search::Options) -> Vec<search::Options> {
    let mut out = Vec::new();
    let guidance: &[bool] = if task.tils.is_empty() {
        &[false, true]
    } else {
        &[false]
    };
    for &time_ties in &[false, true] {
        for &temporal_guidance in guidance {
            let mut o = base.clone();
            o.sequential = false;
            o.time_ties = time_ties;
            o.temporal_guidance = temporal_guidance;
            out.push(o);
        }
    }
    let mut o = base.clone();
    o.sequential = false;
    o.makespan_guidance = true;
    out.push(o);
    out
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

#[cfg(test)]
mod tests {
    use super::*;

    const DOMAIN: &str = "(define (domain walk)
  (:requirements :typing :durative-actions)
  (:types place)
  (:predicates (at ?p - place) (link ?a ?b - place) (visited ?p - place))
  (:durative-action move
    :parameters (?a ?b - place)
    :duration (= ?duration 1)
    :condition (and (at start (at ?a)) (over all (link ?a ?b)))
    :effect (and (at start (not (at ?a))) (at end (at ?b)) (at end (visited ?b)))))";

    fn task() -> Task {
        let problem = "(define (problem p) (:domain walk)
  (:objects a b c - place)
  (:init (at a) (link a b) (link b a) (link b c))
  (:goal (visited c)))";
        let domain = pddl::parse_domain(DOMAIN).unwrap_or_else(|e| panic!("{e:?}"));
        let problem = pddl::parse_problem(problem).unwrap_or_else(|e| panic!("{e:?}"));
        ground(&domain, &problem, &GroundLimits::default()).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The steps `(move from to)` in turn, 1.01 s apart.
    fn plan(task: &Task, moves: &[(&str, &str)]) -> Vec<search::Step> {
        moves
            .iter()
            .enumerate()
            .map(|(k, (from, to))| {
                let i = task
                    .actions
                    .iter()
                    .position(|a| a.args == [from.to_string(), to.to_string()])
                    .unwrap_or_else(|| panic!("no action (move {from} {to})"));
                search::Step {
                    action: crate::task::ActionId(i as u32),
                    time: k as f64 * 1.01,
                    duration: Some(1.0),
                }
            })
            .collect()
    }

    #[test]
    fn a_chain_to_the_goal_is_needed_step_by_step() {
        let t = task();
        let steps = plan(&t, &[("a", "b"), ("b", "c")]);
        assert_eq!(indispensable(&t, &steps), [true, true]);
    }

    #[test]
    fn a_detour_may_be_dropped_and_is_tried() {
        let t = task();
        // (at b) and (visited b) are added twice, (visited a) is in no goal or condition:
        // only the last move is provably needed.
        let steps = plan(&t, &[("a", "b"), ("b", "a"), ("a", "b"), ("b", "c")]);
        assert_eq!(indispensable(&t, &steps), [false, false, false, true]);
    }

    #[test]
    fn the_timeline_drops_a_detour_and_keeps_what_the_goal_needs() {
        let t = task();
        let steps = plan(&t, &[("a", "b"), ("b", "a"), ("a", "b"), ("b", "c")]);
        let timeline = Timeline::new(&t, &steps);
        let needed = indispensable(&t, &steps);
        assert_eq!(timeline.without(&[false; 4]), Some(Verdict::Reaches));
        // Without the way back, the second (move a b) starts where the rover is not: it
        // fails, is not needed, and dropping it too leaves a plan to the goal.
        assert_eq!(
            timeline.without(&[false, true, false, false]),
            Some(Verdict::Fails(2))
        );
        let mut plays = 0;
        assert!(may_drop(&timeline, 1, &needed, &mut plays));
        assert_eq!(plays, 2);
        // Without the second (move a b) the rover is back at a when the needed last move
        // starts: that candidate is not worth a validation.
        assert!(!may_drop(&timeline, 2, &needed, &mut plays));
        assert_eq!(plays, 3);
        // Without the last one the goal is missed.
        assert_eq!(
            timeline.without(&[false, false, false, true]),
            Some(Verdict::MissesGoal)
        );
    }

    #[test]
    fn elimination_without_validations_leaves_the_shortest_plan() {
        let domain = pddl::parse_domain(DOMAIN).unwrap_or_else(|e| panic!("{e:?}"));
        let problem = pddl::parse_problem(
            "(define (problem p) (:domain walk)
  (:objects a b c - place)
  (:init (at a) (link a b) (link b a) (link b c))
  (:goal (visited c)))",
        )
        .unwrap_or_else(|e| panic!("{e:?}"));
        let t = task();
        let mut polish = Polish {
            validator: validate::Validator::new(&domain, &problem, &validate::Options::default()),
            task: &t,
            maximize: false,
        };
        let steps = plan(&t, &[("a", "b"), ("b", "a"), ("a", "b"), ("b", "c")]);
        let reduced = polish.eliminate(&Schedule { steps }, None, &mut || false);
        let moves: Vec<&[String]> = reduced
            .steps
            .iter()
            .map(|s| t.actions[s.action.index()].args.as_slice())
            .collect();
        assert_eq!(moves, [["a", "b"], ["b", "c"]]);
    }
}
