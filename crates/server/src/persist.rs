//! How a session's machine state is stored: once.
//!
//! An [`hpom::Session`] keeps every finished iteration in `history`, each record with its
//! coarse plan, PDDL files, fine plan and consistency report. The `iterations` table holds
//! exactly those artifacts (written by the transition that records the iteration, in the
//! same transaction), so the stored state does not repeat them: each history record is
//! stored **slim**, as its number, its infeasibility (which has no column), the PDDL
//! action map (idem, small) and which of the optional artifacts it has:
//!
//! ```json
//! {"iteration": 2, "infeasibility": null,
//!  "artifacts": {"problem_actions": {"a_b01": ...} | null, "fine": true, "report": true}}
//! ```
//!
//! and is **rehydrated** from row `iteration` of the session's iterations when the whole
//! state is read ([`rehydrate`]). Before this (migration `0005_slim_history`), the history
//! was stored twice and made most of the state's 216 KB, parsed and written again on every
//! transition.
//!
//! The rows a slim record points to never change after it is written: a transition writes
//! the rows of the records it adds and the row of the iteration in progress (number
//! `history.len() + 1`), never an earlier one. So reading the session row and then its
//! iteration rows needs no common snapshot.
//!
//! A record stored whole (a row written before migration 0005 whose artifacts did not match
//! its iteration row, so the migration kept it) is read as it is: [`rehydrate`] only fills
//! slim records.
//!
//! The fast path does not read the state at all: [`Machines`] keeps the machine state of
//! the last revision each server committed, and a revision names one state for ever
//! (compare-and-swap on `revision`), so a cached state at the session's current revision
//! is the stored one.

use crate::error::ApiError;
use serde_json::{Map, Value, json};
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};
use store::{Iteration, SessionId};

/// The key of a slim record's artifact flags (a whole record has `coarse` instead).
const ARTIFACTS: &str = "artifacts";

/// A machine state as stored ([`stored_state`]), and the operator's view of it.
pub struct StoredState {
    /// The state's JSON text, every history record slim.
    pub text: String,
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
pub fn stored_state(machine: &mut hpom::Session) -> Result<StoredState, ApiError> {
    let to_json = |e: serde_json::Error| ApiError::Internal(format!("session state to JSON: {e}"));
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
        return Err(ApiError::Internal(
            "a session state serialises to a non-object".into(),
        ));
    };
    for key in HEAVY {
        light.remove(key);
    }
    let mut text = serde_json::to_string(&light).map_err(to_json)?;
    text.pop(); // the closing brace; the heavy fields follow
    // In the order of HEAVY, which names them for the summary.
    let parts = [
        ("history", serde_json::to_string(&history)),
        ("coarse", serde_json::to_string(&machine.coarse)),
        ("fine", serde_json::to_string(&machine.fine)),
        ("problem", serde_json::to_string(&machine.problem)),
        ("iterand", serde_json::to_string(&machine.iterand)),
    ];
    debug_assert!(parts.iter().map(|p| p.0).eq(HEAVY));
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
    light.insert("has_fine_plan".into(), Value::Bool(machine.fine.is_some()));
    Ok(StoredState {
        text,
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

/// The iteration numbers a stored state's slim history records point to.
pub fn slim_numbers(state: &Value) -> Vec<i64> {
    state["history"]
        .as_array()
        .map(|h| {
            h.iter()
                .filter(|r| r.get(ARTIFACTS).is_some() && r.get("coarse").is_none())
                .filter_map(|r| r["iteration"].as_i64())
                .collect()
        })
        .unwrap_or_default()
}

/// Fills the slim history records of a stored state from the session's iteration rows
/// (`rows`: at least those [`slim_numbers`] names), giving the state as
/// [`hpom::Session`] serialises it.
pub fn rehydrate(state: &mut Value, rows: &[Iteration]) -> Result<(), ApiError> {
    let Some(history) = state.get_mut("history").and_then(Value::as_array_mut) else {
        return Ok(());
    };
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
        let corrupt = |what: &str| {
            ApiError::Internal(format!(
                "a stored session state names iteration {n}, whose {what} is not stored"
            ))
        };
        let row = rows
            .iter()
            .find(|r| r.number == n)
            .map(|r| &r.artifacts)
            .ok_or_else(|| corrupt("row"))?;
        let coarse = row
            .coarse_plan
            .clone()
            .ok_or_else(|| corrupt("coarse plan"))?;
        let problem = match flags.get("problem_actions") {
            Some(actions) if !actions.is_null() => {
                let text = |t: &Option<String>, what: &str| {
                    t.clone().map(Value::String).ok_or_else(|| corrupt(what))
                };
                let mut p = Map::new();
                p.insert("actions".into(), actions.clone());
                p.insert(
                    "standard_domain".into(),
                    text(&row.domain_standard, "domain")?,
                );
                p.insert(
                    "standard_problem".into(),
                    text(&row.problem_standard, "problem")?,
                );
                p.insert(
                    "extended_domain".into(),
                    text(&row.domain_extended, "extended domain")?,
                );
                p.insert(
                    "extended_problem".into(),
                    text(&row.problem_extended, "extended problem")?,
                );
                Value::Object(p)
            }
            _ => Value::Null,
        };
        let optional = |flag: &str, v: &Option<Value>, what: &str| {
            if flags.get(flag).and_then(Value::as_bool).unwrap_or(false) {
                v.clone().ok_or_else(|| corrupt(what))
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
    Ok(())
}

/// Reads a whole machine state (slim records rehydrated) into the machine's type.
pub fn read_machine(state: Value) -> Result<hpom::Session, ApiError> {
    serde_json::from_value(state)
        .map_err(|e| ApiError::Internal(format!("a stored session state does not read: {e}")))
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
    /// drops the entry). The oldest session goes when full.
    pub fn put(&self, id: SessionId, revision: i64, machine: Arc<hpom::Session>) {
        let Ok(mut m) = self.inner.lock() else {
            return;
        };
        let c = &mut *m;
        if machine.stage.is_terminal() {
            c.map.remove(&id);
            return;
        }
        match c.map.get(&id) {
            Some((r, _)) if *r > revision => {}
            Some(_) => {
                c.map.insert(id, (revision, machine));
            }
            None => {
                c.map.insert(id, (revision, machine));
                c.order.push_back(id);
            }
        }
        // `order` may name sessions already dropped (terminal); they go first.
        while c.map.len() > MACHINES || c.order.len() > 2 * MACHINES {
            match c.order.pop_front() {
                Some(old) if c.order.contains(&old) => {}
                Some(old) => {
                    c.map.remove(&old);
                }
                None => break,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stored text reads back as the machine serialises itself (the history, empty
    /// here, aside), and the summary is that value without the heavy parts.
    #[test]
    fn stored_text_is_the_state_and_the_summary_its_light_part() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/scenarios/ce4-yutu2");
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        let (compiled, scenario) = hpom::load_with(
            &read("library.json"),
            &read("scenario.json"),
            &hpom::Registry::builtin(),
            &hpom::check::Limits::DEFAULT,
        )
        .unwrap();
        let (mut machine, _) = hpom::Session::new(&compiled, &scenario).unwrap();
        let whole = serde_json::to_value(&machine).unwrap();
        let stored = stored_state(&mut machine).unwrap();
        let text: Value = serde_json::from_str(&stored.text).unwrap();
        assert_eq!(text, whole);
        assert_eq!(serde_json::to_value(&machine).unwrap(), whole, "put back");
        let mut light = whole.as_object().unwrap().clone();
        for k in HEAVY {
            assert!(light.remove(k).is_some(), "{k}");
        }
        light.insert("has_fine_plan".into(), Value::Bool(false));
        assert_eq!(stored.summary, Value::Object(light));
    }
}
