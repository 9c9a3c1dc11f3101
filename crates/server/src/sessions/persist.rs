//! How a session's machine state is stored: once.
//!
//! The `iterations` table holds every finished iteration's artifacts, so the stored state
//! does not repeat them: each history record is stored **slim** (its number, its
//! infeasibility, the PDDL action map, which artifacts it has) and the current plans as
//! references `{"$iteration": n}` when an iteration row holds them; the iterand is a column
//! of its own. [`read_machine`] fills the slim records back from the rows, [`stored_state`]
//! gives the text to store, and [`Machines`] keeps the state of each server's last committed
//! revision (a revision names one state for ever).
//!
//! Design: docs/design/storage.md (a session's machine state, stored once)

use crate::fault::ServiceError;
use hpom::Stage;
use hpom::construct::{ActionRole, ProblemFiles};
use hpom::expand::CoarsePlan;
use hpom::explain::Infeasibility;
use hpom::session::IterationRecord;
use hpom::solve::{FinePlan, Iterand};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::{Arc, Mutex};
use store::{Iteration, SessionId};

/// A problem's PDDL action names and what each stands for.
type Actions = BTreeMap<String, ActionRole>;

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
            s.round.problem()
        };
        let fine = if s.stage == Stage::ConsistencyAnalysis {
            s.round.fine()
        } else {
            None
        };
        (s.history.len() as i64 + 1, s.round.coarse(), problem, fine)
    })
}

/// The iteration rows that hold the state's current plans once it is committed: for each
/// of coarse plan, problem and fine plan, the number of a row holding exactly that value,
/// if one does. The row in progress first, then the history, newest first.
fn rows_holding(m: &hpom::Session) -> [Option<i64>; 3] {
    fn find<T: PartialEq>(
        current: Option<&Arc<T>>,
        in_row: Option<(i64, Option<&Arc<T>>)>,
        history: &[IterationRecord],
        of: impl Fn(&IterationRecord) -> Option<&Arc<T>>,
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
    let r = &m.round;
    [
        find(r.coarse(), row.map(|r| (r.0, r.1)), &m.history, |r| {
            Some(&r.coarse)
        }),
        find(r.problem(), row.map(|r| (r.0, r.2)), &m.history, |r| {
            r.problem.as_ref()
        }),
        find(r.fine(), row.map(|r| (r.0, r.3)), &m.history, |r| {
            r.fine.as_ref()
        }),
    ]
}

/// A plan in a stored state: a reference to the iteration row that holds it, or the plan
/// itself (or none).
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum StoredPlan<T> {
    /// Held by iteration `iteration`'s row.
    Row {
        #[serde(rename = "$iteration")]
        iteration: i64,
    },
    /// Stored here.
    Whole(Option<T>),
}

impl<T> Default for StoredPlan<T> {
    fn default() -> Self {
        StoredPlan::Whole(None)
    }
}

/// Problem files in a stored state: the row's PDDL texts with the action map (which the
/// row does not hold), or the files themselves (or none).
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum StoredProblem<A, P> {
    /// The texts held by iteration `iteration`'s row.
    Row {
        #[serde(rename = "$iteration")]
        iteration: i64,
        actions: A,
    },
    /// Stored here.
    Whole(Option<P>),
}

impl<A, P> Default for StoredProblem<A, P> {
    fn default() -> Self {
        StoredProblem::Whole(None)
    }
}

/// A history record as stored: what its iteration row does not hold (slim), or the whole
/// record (as older servers stored it).
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum StoredRecord {
    /// The row holds the plans and the report.
    Slim {
        iteration: u32,
        infeasibility: Option<Infeasibility>,
        artifacts: Artifacts,
    },
    /// Stored here.
    Whole(Box<IterationRecord>),
}

/// Which of its row's artifacts a slim record has.
#[derive(Serialize, Deserialize)]
struct Artifacts {
    /// The problem's action map (`None`: the iteration has no problem files).
    problem_actions: Option<Actions>,
    fine: bool,
    report: bool,
}

/// The parts of a machine state that reading a session returns (its summary), borrowed:
/// the state without [`HEAVY`].
#[derive(Serialize)]
struct Light<'a> {
    stage: Stage,
    running: bool,
    iteration: u32,
    max_iterations: u32,
    operations: &'a hpom::expand::OperationPlan,
    behaviors: Option<&'a hpom::expand::BehaviorSequence>,
    report: Option<&'a hpom::consistency::ConsistencyReport>,
    infeasibility: &'a Option<Infeasibility>,
    failure: &'a Option<hpom::expand::StageError>,
    #[serde(skip_serializing_if = "Option::is_none")]
    execution: &'a Option<hpom::execution::Execution>,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    signoffs: &'a [hpom::execution::Signoff],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    reconciliations: &'a [hpom::execution::Reconciliation],
}

/// A machine state as written: the light part (already a tree: it is the summary too),
/// then the heavy parts written straight from their types. The iterand is stored apart.
#[derive(Serialize)]
struct Written<'a> {
    #[serde(flatten)]
    light: &'a Map<String, Value>,
    history: Vec<StoredRecord>,
    coarse: StoredPlan<&'a Arc<CoarsePlan>>,
    fine: StoredPlan<&'a Arc<FinePlan>>,
    problem: StoredProblem<&'a Actions, &'a Arc<ProblemFiles>>,
}

/// A machine state as read (without its iterand, which is stored apart).
#[derive(Deserialize)]
struct Read {
    stage: Stage,
    running: bool,
    iteration: u32,
    max_iterations: u32,
    operations: hpom::expand::OperationPlan,
    behaviors: Option<hpom::expand::BehaviorSequence>,
    report: Option<hpom::consistency::ConsistencyReport>,
    infeasibility: Option<Infeasibility>,
    failure: Option<hpom::expand::StageError>,
    #[serde(default)]
    execution: Option<hpom::execution::Execution>,
    #[serde(default)]
    signoffs: Vec<hpom::execution::Signoff>,
    #[serde(default)]
    reconciliations: Vec<hpom::execution::Reconciliation>,
    #[serde(default)]
    history: Vec<StoredRecord>,
    #[serde(default)]
    coarse: StoredPlan<Arc<CoarsePlan>>,
    #[serde(default)]
    fine: StoredPlan<Arc<FinePlan>>,
    #[serde(default)]
    problem: StoredProblem<Actions, Arc<ProblemFiles>>,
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

/// The machine state as stored, with its summary: the plans that an iteration row holds
/// are references to it, history records are slim.
///
/// The iterand (the behaviors and sequences the iteration plans, two thirds of a CE-4
/// state) is stored apart and only when it is not the one of `prev`, the state stored
/// before (`None`: there is none): most transitions leave it as it was, and writing it again
/// at each was most of what they wrote.
pub fn stored_state(
    machine: &hpom::Session,
    prev: Option<&hpom::Session>,
) -> Result<StoredState, ServiceError> {
    let to_json =
        |e: serde_json::Error| ServiceError::Internal(format!("session state to JSON: {e}"));
    let Value::Object(mut light) = serde_json::to_value(light(machine)).map_err(to_json)? else {
        return Err(ServiceError::Internal(
            "a session state serialises to a non-object".into(),
        ));
    };
    let [coarse_row, problem_row, fine_row] = rows_holding(machine);
    let r = &machine.round;
    let written = Written {
        light: &light,
        history: machine.history.iter().map(slim_record).collect(),
        coarse: stored_plan(coarse_row, r.coarse()),
        fine: stored_plan(fine_row, r.fine()),
        problem: match (problem_row, r.problem()) {
            (Some(iteration), Some(p)) => StoredProblem::Row {
                iteration,
                actions: &p.actions,
            },
            (_, p) => StoredProblem::Whole(p),
        },
    };
    let text = serde_json::to_string(&written).map_err(to_json)?;
    let unchanged = prev.is_some_and(|p| match (p.round.iterand(), r.iterand()) {
        (Some(a), Some(b)) => same(a, b),
        (None, None) => true,
        _ => false,
    });
    let iterand = if unchanged {
        None
    } else {
        Some(serde_json::to_string(&r.iterand()).map_err(to_json)?)
    };
    light.insert("has_fine_plan".into(), Value::Bool(r.fine().is_some()));
    Ok(StoredState {
        text,
        iterand,
        summary: Value::Object(light),
    })
}

/// The light part of a machine state.
fn light(m: &hpom::Session) -> Light<'_> {
    Light {
        stage: m.stage,
        running: m.running,
        iteration: m.iteration,
        max_iterations: m.max_iterations,
        operations: &m.operations,
        behaviors: m.round.behaviors(),
        report: m.round.report(),
        infeasibility: &m.infeasibility,
        failure: &m.failure,
        execution: &m.execution,
        signoffs: &m.signoffs,
        reconciliations: &m.reconciliations,
    }
}

/// A plan as stored: a reference when `row` holds it.
fn stored_plan<T>(row: Option<i64>, plan: Option<T>) -> StoredPlan<T> {
    match (row, plan) {
        (Some(iteration), Some(_)) => StoredPlan::Row { iteration },
        (_, plan) => StoredPlan::Whole(plan),
    }
}

/// A history record as stored: what the iteration row does not hold.
fn slim_record(rec: &IterationRecord) -> StoredRecord {
    StoredRecord::Slim {
        iteration: rec.iteration,
        infeasibility: rec.infeasibility.clone(),
        artifacts: Artifacts {
            problem_actions: rec.problem.as_ref().map(|p| p.actions.clone()),
            fine: rec.fine.is_some(),
            report: rec.report.is_some(),
        },
    }
}

/// The iteration numbers whose rows a stored state refers to (its slim history records and
/// plan references): the rows [`read_machine`] needs.
pub fn slim_numbers(state: &Value) -> Vec<i64> {
    let reference = |v: &Value| v.get(ROW).and_then(Value::as_i64);
    let mut numbers: Vec<i64> = state["history"]
        .as_array()
        .map(|h| {
            h.iter()
                .filter(|r| r.get(ARTIFACTS).is_some())
                .filter_map(|r| r["iteration"].as_i64())
                .collect()
        })
        .unwrap_or_default();
    numbers.extend(
        ["coarse", "problem", "fine"]
            .map(|k| reference(&state[k]))
            .into_iter()
            .flatten(),
    );
    numbers
}

/// The error of a stored state that names an artifact its iteration row does not hold.
fn missing(n: i64, what: &str) -> ServiceError {
    ServiceError::Internal(format!(
        "a stored session state names iteration {n}, whose {what} is not stored"
    ))
}

/// The rows a stored state refers to, by number.
struct Rows<'a>(&'a [Iteration]);

impl Rows<'_> {
    fn row(&self, n: i64) -> Result<&store::IterationWrite, ServiceError> {
        self.0
            .iter()
            .find(|r| r.number == n)
            .map(|r| &r.artifacts)
            .ok_or_else(|| missing(n, "row"))
    }

    /// A JSON artifact of row `n`, read as `T` (`what` names it in the error).
    fn artifact<T: serde::de::DeserializeOwned>(
        &self,
        n: i64,
        of: impl Fn(&store::IterationWrite) -> &Option<store::JsonText>,
        what: &str,
    ) -> Result<T, ServiceError> {
        let text = of(self.row(n)?).as_ref().ok_or_else(|| missing(n, what))?;
        text.read().map_err(|e| {
            ServiceError::Internal(format!("iteration {n}'s stored {what} does not read: {e}"))
        })
    }

    /// Row `n`'s problem files, with the action map the state kept.
    fn problem(&self, n: i64, actions: Actions) -> Result<ProblemFiles, ServiceError> {
        let row = self.row(n)?;
        let text = |t: &Option<String>, what: &str| t.clone().ok_or_else(|| missing(n, what));
        Ok(ProblemFiles {
            standard_domain: text(&row.domain_standard, "domain")?,
            standard_problem: text(&row.problem_standard, "problem")?,
            extended_domain: text(&row.domain_extended, "extended domain")?,
            extended_problem: text(&row.problem_extended, "extended problem")?,
            actions,
            built: hpom::construct::Built::default(),
        })
    }

    fn plan<T: serde::de::DeserializeOwned>(
        &self,
        p: StoredPlan<Arc<T>>,
        of: impl Fn(&store::IterationWrite) -> &Option<store::JsonText>,
        what: &str,
    ) -> Result<Option<Arc<T>>, ServiceError> {
        match p {
            StoredPlan::Whole(p) => Ok(p),
            StoredPlan::Row { iteration } => self.artifact(iteration, of, what).map(Some),
        }
    }

    fn record(&self, rec: StoredRecord) -> Result<IterationRecord, ServiceError> {
        let (iteration, infeasibility, flags) = match rec {
            StoredRecord::Whole(rec) => return Ok(*rec),
            StoredRecord::Slim {
                iteration,
                infeasibility,
                artifacts,
            } => (iteration, infeasibility, artifacts),
        };
        let n = i64::from(iteration);
        let problem = match flags.problem_actions {
            Some(actions) => Some(Arc::new(self.problem(n, actions)?)),
            None => None,
        };
        let fine = flags
            .fine
            .then(|| self.artifact(n, |r| &r.fine_plan, "fine plan"))
            .transpose()?;
        let report = flags
            .report
            .then(|| self.artifact(n, |r| &r.report, "report"))
            .transpose()?;
        Ok(IterationRecord {
            iteration,
            coarse: self.artifact(n, |r| &r.coarse_plan, "coarse plan")?,
            problem,
            fine,
            report,
            infeasibility,
        })
    }
}

/// Reads a stored machine state (`state`, and `iterand`, stored apart) into the machine's
/// type, its slim history records and plan references filled from the session's iteration
/// rows (`rows`: at least those [`slim_numbers`] names).
pub fn read_machine(
    state: Value,
    iterand: Value,
    rows: &[Iteration],
) -> Result<hpom::Session, ServiceError> {
    let corrupt =
        |e: String| ServiceError::Internal(format!("a stored session state does not read: {e}"));
    let read: Read = serde_json::from_value(state).map_err(|e| corrupt(e.to_string()))?;
    let iterand: Option<Arc<Iterand>> =
        serde_json::from_value(iterand).map_err(|e| corrupt(format!("its iterand: {e}")))?;
    let rows = Rows(rows);
    let problem = match read.problem {
        StoredProblem::Whole(p) => p,
        StoredProblem::Row { iteration, actions } => {
            Some(Arc::new(rows.problem(iteration, actions)?))
        }
    };
    let parts = hpom::session::SessionParts {
        stage: read.stage,
        running: read.running,
        iteration: read.iteration,
        max_iterations: read.max_iterations,
        operations: read.operations,
        behaviors: read.behaviors,
        iterand,
        coarse: rows.plan(read.coarse, |r| &r.coarse_plan, "coarse plan")?,
        problem,
        fine: rows.plan(read.fine, |r| &r.fine_plan, "fine plan")?,
        report: read.report,
        infeasibility: read.infeasibility,
        history: (read.history.into_iter())
            .map(|r| rows.record(r))
            .collect::<Result<_, _>>()?,
        failure: read.failure,
        execution: read.execution,
        signoffs: read.signoffs,
        reconciliations: read.reconciliations,
    };
    hpom::Session::try_from(parts).map_err(corrupt)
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
        let mut iterand = stored_state(&machine, None).unwrap().iterand.unwrap();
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
            let (next, eff) = hpom::transition(&compiled, &machine, event).unwrap();
            let t =
                super::super::transition_write(id, revision, Some(&machine), &next, &eff).unwrap();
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
            let stored: Value = serde_json::from_str(&t.state).unwrap();
            assert!(stored.get("iterand").is_none(), "stored apart");
            transitions += 1;
            if let Some(text) = &t.iterand {
                iterand.clone_from(text);
                iterand_writes += 1;
            }
            references += ["coarse", "problem", "fine"]
                .iter()
                .filter(|k| stored[**k].get(ROW).is_some())
                .count();
            let back = read_machine(stored, serde_json::from_str(&iterand).unwrap(), &rows);
            assert_eq!(
                back.unwrap(),
                next,
                "revision {} ({:?})",
                revision + 1,
                next.stage
            );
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
        let (machine, _) = hpom::Session::new(&compiled, &scenario).unwrap();
        let whole = serde_json::to_value(&machine).unwrap();
        let stored = stored_state(&machine, None).unwrap();
        let mut text: Value = serde_json::from_str(&stored.text).unwrap();
        assert!(text.get("iterand").is_none());
        text["iterand"] = serde_json::from_str(&stored.iterand.unwrap()).unwrap();
        assert_eq!(text, whole);
        // Stored after itself, it has its iterand stored already.
        let prev = machine.clone();
        assert_eq!(stored_state(&machine, Some(&prev)).unwrap().iterand, None);
        assert_eq!(serde_json::to_value(&machine).unwrap(), whole, "put back");
        let mut light = whole.as_object().unwrap().clone();
        for k in HEAVY {
            assert!(light.remove(k).is_some(), "{k}");
        }
        light.insert("has_fine_plan".into(), Value::Bool(false));
        assert_eq!(stored.summary, Value::Object(light));
    }
}
