//! A schedule played at its own times on the planner's model of the task, with a checkpoint
//! before each step, so that a variant of it without some steps is played only from where
//! it first differs.
//!
//! Action elimination ([`crate::solve`]) asks, for each step of a long plan, whether the
//! plan still reaches the goal without it. The validator answers from the plan's text and
//! plays it from the start every time, which made elimination quadratic: in an HPOM plan of
//! 1,500 steps, 500 charges are tried and every one is needed. This is a cheaper first
//! answer, never the last: a variant it rejects is kept out, one it accepts still goes to
//! the validator. Where the two models differ (the validator's separation and mutex rules,
//! ties at one instant), the cost is an elimination missed, never an invalid plan.
//!
//! Happenings at one time are played ends first, then timed literals (deletes before adds),
//! then starts and instant steps, each group in step order.

use crate::search::{State, Step, apply_effects, at_end, at_start};
use crate::task::{ActionKind, FactSet, Task};

/// What a variant of the schedule comes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// Every step runs and the goal holds at the end.
    Reaches,
    /// This step fails (a condition at its start or end, or an invariant while it runs).
    Fails(usize),
    /// Every step runs, but the goal does not hold at the end.
    MissesGoal,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    End,
    Literal(usize),
    Start,
}

#[derive(Clone, Copy, Debug)]
struct Happening {
    time: f64,
    kind: Kind,
    step: usize,
}

/// The model's state between two happenings: the facts and values, and the steps running
/// with their durations.
#[derive(Clone, Debug)]
struct Point {
    state: State,
    running: Vec<(usize, f64)>,
}

/// The happenings of a schedule in the order they are played, and the state before each
/// step's first happening.
pub(crate) struct Timeline<'t> {
    task: &'t Task,
    steps: Vec<Step>,
    happenings: Vec<Happening>,
    /// For each step, the index of its first happening and the point before it, as the
    /// whole schedule plays.
    checkpoints: Vec<Option<(usize, Point)>>,
    /// How the whole schedule plays: a valid plan that does not reach its goal here is one
    /// the model cannot judge, and [`Timeline::without`] then answers nothing.
    whole: Verdict,
}

impl<'t> Timeline<'t> {
    /// The timeline of `steps` (a valid plan's), with its checkpoints.
    pub(crate) fn new(task: &'t Task, steps: &[Step]) -> Self {
        let mut happenings = Vec::with_capacity(2 * steps.len() + task.tils.len());
        for (k, s) in steps.iter().enumerate() {
            happenings.push(Happening {
                time: s.time,
                kind: Kind::Start,
                step: k,
            });
            let durative = task
                .action(s.action)
                .is_some_and(|a| matches!(a.kind, ActionKind::Durative(_)));
            if durative {
                happenings.push(Happening {
                    time: s.time + s.duration.unwrap_or(0.0),
                    kind: Kind::End,
                    step: k,
                });
            }
        }
        for (i, til) in task.tils.iter().enumerate() {
            happenings.push(Happening {
                time: til.time,
                kind: Kind::Literal(i),
                step: usize::MAX,
            });
        }
        let instantaneous = |k: usize| steps.get(k).is_some_and(|s| s.duration == Some(0.0));
        let rank = |h: &Happening| match h.kind {
            // A step of no duration ends right after it starts.
            Kind::End if instantaneous(h.step) => (3, h.step, 0),
            Kind::End => (0, h.step, 0),
            // Deletes before adds, as a happening of literals is applied.
            Kind::Literal(i) => (1, usize::from(task.tils[i].add), i),
            Kind::Start => (2, h.step, 0),
        };
        happenings.sort_by(|a, b| a.time.total_cmp(&b.time).then(rank(a).cmp(&rank(b))));
        let mut timeline = Timeline {
            task,
            steps: steps.to_vec(),
            happenings,
            checkpoints: vec![None; steps.len()],
            whole: Verdict::MissesGoal,
        };
        let mut checkpoints = vec![None; steps.len()];
        let start = timeline.start();
        timeline.whole = timeline.play(0, start, &[], Some(&mut checkpoints));
        timeline.checkpoints = checkpoints;
        timeline
    }

    fn start(&self) -> Point {
        let facts: FactSet = self.task.init_state();
        Point {
            state: State::at_rest(facts, self.task.init_nums.clone()),
            running: Vec::new(),
        }
    }

    /// Plays the schedule without the steps `skip` marks, from the checkpoint before the
    /// first of them; `None` when the model cannot judge this schedule (see
    /// [`Timeline::whole`]).
    pub(crate) fn without(&self, skip: &[bool]) -> Option<Verdict> {
        if self.whole != Verdict::Reaches {
            return None;
        }
        // The earliest checkpoint of a dropped step: before it the variant plays as the
        // whole schedule does.
        let mut from: Option<&(usize, Point)> = None;
        for (k, _) in skip.iter().enumerate().filter(|(_, s)| **s) {
            match self.checkpoints.get(k).and_then(Option::as_ref) {
                Some(c) if from.is_none_or(|f| c.0 < f.0) => from = Some(c),
                Some(_) => {}
                None => return Some(self.play(0, self.start(), skip, None)),
            }
        }
        Some(match from {
            Some((at, point)) => self.play(*at, point.clone(), skip, None),
            None => self.play(0, self.start(), skip, None),
        })
    }

    fn play(
        &self,
        from: usize,
        mut p: Point,
        skip: &[bool],
        mut checkpoints: Option<&mut Vec<Option<(usize, Point)>>>,
    ) -> Verdict {
        let skipped = |k: usize| skip.get(k).copied().unwrap_or(false);
        for (at, h) in self.happenings.iter().enumerate().skip(from) {
            if h.step != usize::MAX && skipped(h.step) {
                continue;
            }
            if let (Kind::Start, Some(c)) = (h.kind, checkpoints.as_deref_mut())
                && let Some(slot) = c.get_mut(h.step)
            {
                *slot = Some((at, p.clone()));
            }
            if let Err(failed) = self.happen(h, &mut p) {
                return Verdict::Fails(failed);
            }
            if let Some(&(k, _)) = p.running.iter().find(|&&(k, d)| !self.invariant(k, d, &p)) {
                return Verdict::Fails(k);
            }
        }
        if self.task.goal.holds_in(&p.state.facts, &p.state.nums, None) {
            Verdict::Reaches
        } else {
            Verdict::MissesGoal
        }
    }

    /// Plays one happening on `p`; `Err` names the step that fails.
    fn happen(&self, h: &Happening, p: &mut Point) -> Result<(), usize> {
        if let Kind::Literal(i) = h.kind {
            let til = &self.task.tils[i];
            if til.add {
                p.state.facts.insert(til.fact);
            } else {
                p.state.facts.remove(til.fact);
            }
            return Ok(());
        }
        let k = h.step;
        let step = self.steps.get(k).ok_or(k)?;
        let action = self.task.action(step.action).ok_or(k)?;
        let pre = p.state.clone();
        let ok = match (&action.kind, h.kind) {
            (ActionKind::Instant(i), _) => {
                i.precondition.holds_in(&pre.facts, &pre.nums, None)
                    && apply_effects(&i.effects, at_start, &pre, None, &mut p.state)
            }
            (ActionKind::Durative(d), Kind::Start) => {
                let dur = step.duration.unwrap_or(0.0);
                p.running.push((k, dur));
                d.at_start.holds_in(&pre.facts, &pre.nums, Some(dur))
                    && apply_effects(&d.start, at_start, &pre, Some(dur), &mut p.state)
            }
            (ActionKind::Durative(d), _) => {
                let dur = step.duration.unwrap_or(0.0);
                p.running.retain(|&(r, _)| r != k);
                d.at_end.holds_in(&pre.facts, &pre.nums, Some(dur))
                    && apply_effects(&d.end, at_end, &pre, Some(dur), &mut p.state)
            }
        };
        ok.then_some(()).ok_or(k)
    }

    /// Whether running step `k` (of duration `d`) keeps its over-all condition at `p`.
    fn invariant(&self, k: usize, d: f64, p: &Point) -> bool {
        let Some(step) = self.steps.get(k) else {
            return false;
        };
        self.task
            .action(step.action)
            .and_then(|a| a.durative())
            .is_none_or(|dur| {
                dur.over_all
                    .holds_in(&p.state.facts, &p.state.nums, Some(d))
            })
    }
}
