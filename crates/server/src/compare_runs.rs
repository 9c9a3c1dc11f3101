//! Running a whole HITL loop per case outside the request path, shared by `hpom run`,
//! `hpom compare` and `POST /api/v1/sessions/{id}/compare`: the planner limits of one solve
//! ([`SolveLimits`]) and the comparison's cases run on the machine's cores ([`run_cases`]).

use hpom::compare::{Case, Row};
use planner::search::{Progress, Stop};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Stops the planner at the scenario's expansion budget or at a wall-clock limit per solve,
/// whichever comes first.
pub struct SolveLimits {
    budget: hpom::solve::ExpansionBudget,
    start: Instant,
    limit: Duration,
}

impl SolveLimits {
    /// Limits of `expansions` expanded states and `limit` of wall-clock time per solve.
    pub fn new(expansions: u64, limit: Duration) -> Self {
        SolveLimits {
            budget: hpom::solve::ExpansionBudget::new(expansions),
            start: Instant::now(),
            limit,
        }
    }
}

impl planner::Observer for SolveLimits {
    fn check(&mut self, p: &Progress) -> Option<Stop> {
        if p.expanded < self.budget.expanded {
            // A new solve: the budget and the clock start again.
            self.start = Instant::now();
        }
        self.budget
            .check(p)
            .or_else(|| (self.start.elapsed() >= self.limit).then_some(Stop::Timeout))
    }

    fn budget_used(&self) -> Option<f64> {
        let t = self.start.elapsed().as_secs_f64() / self.limit.as_secs_f64().max(1e-9);
        Some(t.max(self.budget.budget_used().unwrap_or(0.0)))
    }
}

/// Runs the comparison's cases on `threads` threads (at least one), each solve with the
/// scenario's expansion budget and `limit`; every operation's current choice is the same
/// scenario, so it runs once. The rows come back in the cases' order, the best marked.
pub fn run_cases(
    lib: &hpom::Compiled,
    registry: &hpom::Registry,
    cases: &[Case],
    limit: Duration,
    threads: usize,
) -> Vec<Row> {
    let first_current = cases.iter().position(|c| c.current);
    let todo: Vec<usize> = (0..cases.len())
        .filter(|&i| !cases[i].current || Some(i) == first_current)
        .collect();
    let results: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; cases.len()]);
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1).min(todo.len().max(1)) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = todo.get(k) else { break };
                    let case = &cases[i];
                    let mut limits =
                        SolveLimits::new(case.scenario.settings.planner_expansions, limit);
                    let row = hpom::compare::run_case(lib, case, registry, &mut limits);
                    if let Ok(mut r) = results.lock() {
                        r[i] = Some(row);
                    }
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_default();
    let current = first_current.and_then(|i| results.get(i).cloned().flatten());
    let mut rows: Vec<Row> = cases
        .iter()
        .zip(results)
        .filter_map(|(case, r)| match (r, &current) {
            (Some(r), _) => Some(r),
            (None, Some(c)) if case.current => Some(hpom::compare::reuse(c, case)),
            _ => None,
        })
        .collect();
    hpom::compare::mark_best(&mut rows);
    rows
}
