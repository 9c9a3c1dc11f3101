//! How a session's machine state is stored: once.
//!
//! The `iterations` table holds every finished iteration's artifacts, so the stored state
//! does not repeat them: each history record is stored **slim** (its number, its
//! infeasibility, the PDDL action map, which artifacts it has) and the current plans as
//! references `{"$iteration": n}` when an iteration row holds them; the iterand is a column
//! of its own. [`rehydrate`] fills the slim records back from the rows, [`stored_state`]
//! gives the text to store, and [`Machines`] keeps the state of each server's last committed
//! revision (a revision names one state for ever).
//!
//! Design: docs/design/storage.md (a session's machine state, stored once)

use crate::fault::ServiceError;
use hpom::Stage;
use serde_json::{Map, Value, json};
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};
use store::{Iteration, SessionId};

/// The key of a slim record's artifact flags (a whole record has `coarse` instead).
const ARTIFACTS: &str = "artifacts";

/// The key of a reference to an iteration row, in place of a plan that the row holds (no
/// plan's fields start with `$`).
const ROW: &str = "$iteration";

/// The artifacts that the commit of a state left in the row of the iteration it has in
/// progress: its number, coarse plan, problem files (from stage 6 on) and fine plan (at
/// stage 7). `None` when no iteration is in progress.
pub(crate) type InProgress<'a> = (
    i64,
    Option<&'a Arc<hpom::expand::CoarsePlan>>,
    Option<&'a Arc<hpom::construct::ProblemFiles>>,
    Option<&'a Arc<hpom::solve::FinePlan>>,
);

/// Whether two shared artifacts are equal: at once when they are one value (a transition
/// shares what it does not change), else by comparing them.
pub(crate) fn same<T: PartialEq>(a: &Arc<T>, b: &Arc<T>) -> bool {
    Arc::ptr_eq(a, b) || **a == **b
}

/// The iteration in progress and what its row holds once this state is committed.
pub(crate) fn in_progress(s: &hpom::Session) -> Option<InProgress<'_>> {
    let running = s.running
        && matches!(
            s.stage,
            Stage::ProblemConstruction | Stage::Solving | Stage::ConsistencyAnalysis
        );
    running.then(|| {
        let problem = if s.stage == Stage::ProblemConstruction {
            None
        } else {
            s.problem.as_ref()
        };
        let fine = if s.stage == Stage::ConsistencyAnalysis {
            s.fine.as_ref()
        } else {
            None
        };
        (s.history.len() as i64 + 1, s.coarse.as_ref(), problem, fine)
    })
}

/// The iteration rows that hold the state's current plans once it is committed: for each
/// of coarse plan, problem and fine plan, the number of a row holding exactly that value,
/// if one does. The row in progress first, then the history, newest first.
fn rows_holding(m: &hpom::Session) -> [Option<i64>; 3] {
    fn find<T: PartialEq>(
        current: Option<&Arc<T>>,
        in_row: Option<(i64, Option<&Arc<T>>)>,
        history: &[hpom::session::IterationRecord],
        of: impl Fn(&hpom::session::IterationRecord) -> Option<&Arc<T>>,
    ) -> Option<i64> {
        let current = current?;
        if let Some((n, Some(v))) = in_row
            && same(v, current)
        {
            return Some(n);
        }
        history
            .iter()
            .rev()
            .find(|r| of(r).is_some_and(|v| same(v, current)))
            .map(|r| i64::from(r.iteration))
    }
    let row = in_progress(m);
    [
        find(
            m.coarse.as_ref(),
            row.map(|r| (r.0, r.1)),
            &m.history,
            |r| Some(&r.coarse),
        ),
        find(
            m.problem.as_ref(),
            row.map(|r| (r.0, r.2)),
            &m.history,
            |r| r.problem.as_ref(),
        ),
        find(m.fine.as_ref(), row.map(|r| (r.0, r.3)), &m.history, |r| {
            r.fine.as_ref()
        }),
    ]
}

/// A machine state as stored ([`stored_state`]), and the operator's view of it.
pub struct StoredState {
    /// The state's JSON text without its iterand, every history record slim.
    pub text: String,
    /// The iterand's JSON text, stored apart (migration `0010_iterand_apart`): `None` when
    /// it is the one of the state before, which is stored already.
    pub iterand: Option<String>,
    /// The summary that reading a session returns: the state without [`HEAVY`] parts,
    /// plus `has_fine_plan`.
    pub summary: Value,
}

/// The parts of the machine state that reading a session leaves out: the iteration history
/// and the plans, which the iterations and their artifacts serve. (Migration 0002 fills the
/// summary of older rows with the same rule, in SQL.)
pub const HEAVY: [&str; 5] = ["history", "coarse", "fine", "problem", "iterand"];

/// The machine state as stored, with its summary. The heavy parts are set aside while the
/// light rest is serialised into a tree (which is the summary too), and are then written
/// as text straight from their types: the plans are most of the state, and building them
/// as a tree only to print and drop it was most of a transition's write. They are put back
/// before this returns (`machine` is `&mut` only for that).
///
/// The iterand (the behaviors and sequences the iteration plans, two thirds of a CE-4
/// state) is stored apart and only when it is not the one of `prev`, the state stored
/// before (`None`: there is none): most transitions leave it as it was, and writing it again
/// at each was most of what they wrote.
pub fn stored_state(
    machine: &mut hpom::Session,
    prev: Option<&hpom::Session>,
) -> Result<StoredState, ServiceError> {
    let to_json =
        |e: serde_json::Error| ServiceError::Internal(format!("session state to JSON: {e}"));
    let history: Vec<Value> = machine
        .history
        .iter()
        .map(slim_record)
        .collect::<Result<_, _>>()
        .map_err(to_json)?;
    let kept = (
        std::mem::take(&mut machine.history),
        machine.iterand.take(),
        machine.coarse.take(),
        machine.problem.take(),
        machine.fine.take(),
    );
    let light = serde_json::to_value(&*machine);
    (
        machine.history,
        machine.iterand,
        machine.coarse,
        machine.problem,
        machine.fine,
    ) = kept;
    let Value::Object(mut light) = light.map_err(to_json)? else {
        return Err(ServiceError::Internal(
            "a session state serialises to a non-object".into(),
        ));
    };
    for key in HEAVY {
        light.remove(key);
    }
    let mut text = serde_json::to_string(&light).map_err(to_json)?;
    text.pop(); // the closing brace; the heavy fields follow
    // In the order of HEAVY, which names them for the summary.
    let [coarse_row, problem_row, fine_row] = rows_holding(machine);
    let reference = |n: i64| Ok(json!({ ROW: n }).to_string());
    let parts = [
        ("history", serde_json::to_string(&history)),
        (
            "coarse",
            coarse_row.map_or_else(|| serde_json::to_string(&machine.coarse), reference),
        ),
        (
            "fine",
            fine_row.map_or_else(|| serde_json::to_string(&machine.fine), reference),
        ),
        (
            "problem",
            match (problem_row, &machine.problem) {
                (Some(n), Some(p)) => serde_json::to_value(&p.actions)
                    .map(|actions| json!({ ROW: n, "actions": actions }).to_string()),
                _ => serde_json::to_string(&machine.problem),
            },
        ),
    ];
    // The iterand, last in HEAVY, is stored apart.
    debug_assert!(parts.iter().map(|p| p.0).eq(HEAVY[..4].iter().copied()));
    for (key, part) in parts {
        if text.len() > 1 {
            text.push(',');
        }
        text.push('"');
        text.push_str(key);
        text.push_str("\":");
        text.push_str(&part.map_err(to_json)?);
    }
    text.push('}');
    let unchanged = prev.is_some_and(|p| match (&p.iterand, &machine.iterand) {
        (Some(a), Some(b)) => same(a, b),
        (None, None) => true,
        _ => false,
    });
    let iterand = if unchanged {
        None
    } else {
        Some(serde_json::to_string(&machine.iterand).map_err(to_json)?)
    };
    light.insert("has_fine_plan".into(), Value::Bool(machine.fine.is_some()));
    Ok(StoredState {
        text,
        iterand,
        summary: Value::Object(light),
    })
}

/// A history record as stored: what the iteration row does not hold.
fn slim_record(rec: &hpom::session::IterationRecord) -> Result<Value, serde_json::Error> {
    Ok(json!({
        "iteration": rec.iteration,
        "infeasibility": serde_json::to_value(&rec.infeasibility)?,
        ARTIFACTS: {
            "problem_actions": match &rec.problem {
                Some(p) => serde_json::to_value(&p.actions)?,
                None => Value::Null,
            },
            "fine": rec.fine.is_some(),
            "report": rec.report.is_some(),
        },
    }))
}

/// The iteration number a stored plan refers to, if it is a reference.
fn reference(plan: &Value) -> Option<i64> {
    plan.get(ROW)?.as_i64()
}

/// The iteration numbers a stored state's slim history records and plan references point
/// to.
pub fn slim_numbers(state: &Value) -> Vec<i64> {
    let mut numbers: Vec<i64> = state["history"]
        .as_array()
        .map(|h| {
            h.iter()
                .filter(|r| r.get(ARTIFACTS).is_some() && r.get("coarse").is_none())
                .filter_map(|r| r["iteration"].as_i64())
                .collect()
        })
        .unwrap_or_default();
    numbers.extend(
        ["coarse", "problem", "fine"]
            .iter()
            .filter_map(|k| reference(&state[*k])),
    );
    numbers
}

/// The error of a stored state that names an artifact its iteration row does not hold.
fn missing(n: i64, what: &str) -> ServiceError {
    ServiceError::Internal(format!(
        "a stored session state names iteration {n}, whose {what} is not stored"
    ))
}

/// A row's artifact that a stored state names (`what` for the error when it is not there).
fn artifact(n: i64, v: &Option<store::JsonText>, what: &str) -> Result<Value, ServiceError> {
    v.as_ref()
        .map(store::JsonText::to_value)
        .ok_or_else(|| missing(n, what))
}

/// Problem files as [`hpom::construct::ProblemFiles`] serialises them: the row's four PDDL
/// texts and the stored action map.
fn problem_of(n: i64, row: &store::IterationWrite, actions: &Value) -> Result<Value, ServiceError> {
    let mut p = Map::new();
    p.insert("actions".into(), actions.clone());
    for (key, text, what) in [
        ("standard_domain", &row.domain_standard, "domain"),
        ("standard_problem", &row.problem_standard, "problem"),
        ("extended_domain", &row.domain_extended, "extended domain"),
        (
            "extended_problem",
            &row.problem_extended,
            "extended problem",
        ),
    ] {
        let text = text.clone().ok_or_else(|| missing(n, what))?;
        p.insert(key.into(), Value::String(text));
    }
    Ok(Value::Object(p))
}

/// Fills the slim history records and the plan references of a stored state from the
/// session's iteration rows (`rows`: at least those [`slim_numbers`] names), giving the
/// state as [`hpom::Session`] serialises it.
pub fn rehydrate(state: &mut Value, rows: &[Iteration]) -> Result<(), ServiceError> {
    let row = |n: i64| {
        rows.iter()
            .find(|r| r.number == n)
            .map(|r| &r.artifacts)
            .ok_or_else(|| missing(n, "row"))
    };
    if let Some(history) = state.get_mut("history").and_then(Value::as_array_mut) {
        for rec in history.iter_mut() {
            let Some(m) = rec.as_object_mut() else {
                continue;
            };
            if m.contains_key("coarse") {
                continue; // stored whole
            }
            let Some(flags) = m.remove(ARTIFACTS) else {
                continue;
            };
            let n = m.get("iteration").and_then(Value::as_i64).unwrap_or(0);
            let row = row(n)?;
            let coarse = artifact(n, &row.coarse_plan, "coarse plan")?;
            let problem = match flags.get("problem_actions") {
                Some(actions) if !actions.is_null() => problem_of(n, row, actions)?,
                _ => Value::Null,
            };
            let optional = |flag: &str, v: &Option<store::JsonText>, what: &str| {
                if flags.get(flag).and_then(Value::as_bool).unwrap_or(false) {
                    artifact(n, v, what)
                } else {
                    Ok(Value::Null)
                }
            };
            let fine = optional("fine", &row.fine_plan, "fine plan")?;
            let report = optional("report", &row.report, "report")?;
            m.insert("coarse".into(), coarse);
            m.insert("problem".into(), problem);
            m.insert("fine".into(), fine);
            m.insert("report".into(), report);
        }
    }
    let Some(m) = state.as_object_mut() else {
        return Ok(());
    };
    for (key, what) in [
        ("coarse", "coarse plan"),
        ("problem", "problem"),
        ("fine", "fine plan"),
    ] {
        let Some(slot) = m.get_mut(key) else {
            continue;
        };
        let Some(n) = reference(slot) else {
            continue; // stored whole (or none)
        };
        let row = row(n)?;
        *slot = match key {
            "problem" => {
                let actions = slot.get("actions").cloned().unwrap_or(Value::Null);
                problem_of(n, row, &actions)?
            }
            "coarse" => artifact(n, &row.coarse_plan, what)?,
            _ => artifact(n, &row.fine_plan, what)?,
        };
    }
    Ok(())
}

/// Reads a whole machine state (slim records rehydrated) into the machine's type.
pub fn read_machine(state: Value) -> Result<hpom::Session, ServiceError> {
    serde_json::from_value(state)
        .map_err(|e| ServiceError::Internal(format!("a stored session state does not read: {e}")))
}

/// How many sessions' machine states [`Machines`] keeps.
const MACHINES: usize = 256;

/// The machine state of the revision this server last committed (or read), per session:
/// what the next transition starts from, without reading and parsing it again. Terminal
/// sessions are not kept (their few later actions read the store).
#[derive(Default)]
pub struct Machines {
    inner: Mutex<CachedMachines>,
}

#[derive(Default)]
struct CachedMachines {
    map: HashMap<SessionId, (i64, Arc<hpom::Session>)>,
    order: VecDeque<SessionId>,
}

impl Machines {
    /// The state of `id` at `revision`, if kept.
    pub fn get(&self, id: SessionId, revision: i64) -> Option<Arc<hpom::Session>> {
        let m = self.inner.lock().ok()?;
        m.map
            .get(&id)
            .filter(|(r, _)| *r == revision)
            .map(|(_, s)| s.clone())
    }

    /// Keeps the state of `id` at `revision` (the newest revision wins; a terminal state
    /// drops the entry). The oldest session goes when full. The states it replaces (and a
    /// `machine` it does not keep) are dropped after the lock is released: freeing what a
    /// state does not share with its successor must not hold up the other requests' lookups.
    pub fn put(&self, id: SessionId, revision: i64, machine: Arc<hpom::Session>) {
        let mut replaced = Vec::new();
        {
            let Ok(mut m) = self.inner.lock() else {
                return;
            };
            let c = &mut *m;
            if machine.stage.is_terminal() {
                replaced.extend(c.map.remove(&id));
            } else {
                match c.map.get(&id) {
                    Some((r, _)) if *r > revision => {}
                    Some(_) => replaced.extend(c.map.insert(id, (revision, machine))),
                    None => {
                        c.map.insert(id, (revision, machine));
                        c.order.push_back(id);
                    }
                }
                // `order` may name sessions already dropped (terminal); they go first.
                while c.map.len() > MACHINES || c.order.len() > 2 * MACHINES {
                    match c.order.pop_front() {
                        Some(old) if c.order.contains(&old) => {}
                        Some(old) => replaced.extend(c.map.remove(&old)),
                        None => break,
                    }
                }
            }
        }
        drop(replaced);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ce4() -> (hpom::Compiled, hpom::Scenario) {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/scenarios/ce4-yutu2");
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        hpom::load_with(
            &read("library.json"),
            &read("scenario.json"),
            &hpom::Registry::builtin(),
            &hpom::check::Limits::DEFAULT,
        )
        .unwrap()
    }

    /// A whole CE-4 session through the machine, every transition stored as the service
    /// stores it (the iteration rows merged as the store merges them: a `None` keeps what
    /// the row has, and so does a `None` iterand): at every revision the stored text, with
    /// its iterand and rehydrated from the rows, is the machine state; from stage 6 on the
    /// plans are references, not copies; and most transitions do not write the iterand.
    #[test]
    fn every_stored_revision_rehydrates_to_its_machine_state() {
        let (compiled, scenario) = ce4();
        let registry = hpom::Registry::builtin();
        let job = hpom::expand::job_of(&compiled.library, &scenario);
        let mut options = planner::SolveOptions::default();
        options.search.first_only = true;
        let sc = hpom::StageContext {
            ctx: hpom::expand::Ctx {
                lib: &compiled,
                job: &job,
                registry: &registry,
            },
            initial: hpom::expand::initial_state(&job, &scenario),
            name: scenario.name.clone(),
            solve_options: options,
            solver: None,
        };
        let id = SessionId::new();
        let (mut machine, mut effects) = hpom::Session::new(&compiled, &scenario).unwrap();
        let mut iterand = stored_state(&mut machine, None).unwrap().iterand.unwrap();
        let (mut iterand_writes, mut transitions) = (0, 0);
        let mut rows: Vec<Iteration> = Vec::new();
        let mut references = 0;
        let mut revision = 0;
        while machine.stage != hpom::Stage::Accepted {
            assert!(revision < 40, "the session does not end");
            let event = if machine.running {
                hpom::run_stage(
                    &sc,
                    &machine,
                    &mut hpom::solve::ExpansionBudget::new(1_000_000),
                )
            } else if machine.stage == hpom::Stage::AwaitingRevision {
                hpom::Event::Accept
            } else {
                hpom::Event::Proceed
            };
            let (mut next, eff) = hpom::transition(&compiled, &machine, event).unwrap();
            let t = super::super::transition_write(id, revision, Some(&machine), &mut next, &eff)
                .unwrap();
            for w in t.iterations {
                let at = match rows.iter().position(|r| r.number == w.number) {
                    Some(at) => at,
                    None => {
                        rows.push(Iteration {
                            session: id,
                            number: w.number,
                            artifacts: store::IterationWrite {
                                number: w.number,
                                ..Default::default()
                            },
                            created_at: store::Timestamp(0),
                            updated_at: store::Timestamp(0),
                        });
                        rows.len() - 1
                    }
                };
                let a = &mut rows[at].artifacts;
                macro_rules! keep {
                    ($($f:ident),*) => { $( if w.$f.is_some() { a.$f = w.$f.clone(); } )* };
                }
                keep!(
                    coarse_plan,
                    domain_extended,
                    problem_extended,
                    domain_standard,
                    problem_standard,
                    planner_output,
                    fine_plan,
                    report
                );
            }
            let mut stored: Value = serde_json::from_str(&t.state).unwrap();
            assert!(stored.get("iterand").is_none(), "stored apart");
            transitions += 1;
            if let Some(text) = &t.iterand {
                iterand.clone_from(text);
                iterand_writes += 1;
            }
            stored["iterand"] = serde_json::from_str(&iterand).unwrap();
            references += ["coarse", "problem", "fine"]
                .iter()
                .filter(|k| reference(&stored[**k]).is_some())
                .count();
            rehydrate(&mut stored, &rows).unwrap();
            assert_eq!(
                stored,
                serde_json::to_value(&next).unwrap(),
                "revision {} ({:?})",
                revision + 1,
                next.stage
            );
            assert_eq!(read_machine(stored).unwrap(), next);
            machine = next;
            effects = eff;
            revision += 1;
        }
        assert!(!effects.is_empty());
        assert!(machine.history.len() >= 2, "more than one iteration");
        assert!(references >= 6, "plans stored as references: {references}");
        assert!(
            iterand_writes * 2 < transitions,
            "the iterand written by {iterand_writes} of {transitions} transitions"
        );
    }

    /// The stored text and iterand read back as the machine serialises itself (the history,
    /// empty here, aside), and the summary is that value without the heavy parts.
    #[test]
    fn stored_text_is_the_state_and_the_summary_its_light_part() {
        let (compiled, scenario) = ce4();
        let (mut machine, _) = hpom::Session::new(&compiled, &scenario).unwrap();
        let whole = serde_json::to_value(&machine).unwrap();
        let stored = stored_state(&mut machine, None).unwrap();
        let mut text: Value = serde_json::from_str(&stored.text).unwrap();
        assert!(text.get("iterand").is_none());
        text["iterand"] = serde_json::from_str(&stored.iterand.unwrap()).unwrap();
        assert_eq!(text, whole);
        // Stored after itself, it has its iterand stored already.
        let prev = machine.clone();
        assert_eq!(
            stored_state(&mut machine, Some(&prev)).unwrap().iterand,
            None
        );
        assert_eq!(serde_json::to_value(&machine).unwrap(), whole, "put back");
        let mut light = whole.as_object().unwrap().clone();
        for k in HEAVY {
            assert!(light.remove(k).is_some(), "{k}");
        }
        light.insert("has_fine_plan".into(), Value::Bool(false));
        assert_eq!(stored.summary, Value::Object(light));
    }
}
