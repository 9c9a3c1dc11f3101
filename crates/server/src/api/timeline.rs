//! `GET /api/v1/sessions/{id}/iterations/{n}/timeline`: one iteration's plan in time, as the
//! operator console draws it and other clients may use it: the communication windows, the fine
//! plan's behaviors (each exactly as `hpom run --format json` prints it, plus its virtual
//! instructions and, when the iteration has a coarse plan, its coarse start and end), the
//! battery charge over time, the floor and each behavior's threshold.

use crate::error::{ApiError, Problem};
use crate::extract::ApiPath;
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use hpom::expand::CoarsePlan;
use hpom::run::OutBehavior;
use hpom::solve::FinePlan;
use hpom::time::Utc;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::{BTreeMap, HashMap};
use store::SessionId;
use utoipa::ToSchema;

/// A communication window of the job's scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TimelineWindow {
    /// 0-based, in the scenario's order (`forecasts.communication`).
    pub index: usize,
    /// First instant with a link, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// Loss of signal: work that needs the link ends at or before it.
    pub end: String,
}

/// A virtual instruction of a behavior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TimelineInstruction {
    /// The instruction.
    pub name: String,
    /// Start, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// End.
    pub end: String,
    /// Its parameter table.
    #[schema(value_type = Object)]
    pub params: Value,
}

/// Where the coarse plan had a behavior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CoarseSpan {
    /// Start in the coarse plan, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// End in the coarse plan.
    pub end: String,
}

/// The fields of one behavior of `hpom run --format json`, as a timeline behavior carries
/// them (the server sends exactly what `hpom run` prints).
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct RunBehavior {
    /// Instance id (`b01`, ...; inserted ones too).
    pub id: String,
    /// Behavior kind (`enter_ttc`, `perceive`, `charge`, ...).
    pub behavior: String,
    /// Start, ISO 8601 UTC with milliseconds.
    pub start: String,
    /// End.
    pub end: String,
    /// Charge at the start, percent.
    pub energy_start: f64,
    /// Charge at the end, percent.
    pub energy_end: f64,
    /// Parameters and branch settings.
    #[schema(value_type = Object)]
    pub params: Value,
    /// Inserted by the planner (a charge, ...).
    pub inserted: bool,
    /// The rover has done it (telemetry): history, not commanded again.
    pub done: bool,
    /// The plan table's note.
    pub note: String,
    /// A move's path in the site frame, metres (`{"x", "y", "z"}`, start and end included;
    /// `z` from the DEM, 0 off one).
    #[schema(value_type = Option<Vec<Object>>)]
    pub path: Option<Value>,
    /// A move's 3-D length, metres.
    pub path_length_m: Option<f64>,
    /// A move's sum of elevation gains, metres.
    pub climb_m: Option<f64>,
    /// A move's steepest footprint slope, degrees.
    pub max_slope_deg: Option<f64>,
    /// A move's `[min, max]` pitch, degrees (positive nose up).
    pub pitch_deg: Option<[f64; 2]>,
    /// A move's `[min, max]` roll, degrees (positive right side down).
    pub roll_deg: Option<[f64; 2]>,
}

/// One behavior of the fine plan: the fields of `hpom run --format json` ([`RunBehavior`]),
/// plus `instructions` and `coarse`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TimelineBehavior {
    /// The behavior as `hpom run --format json` prints it.
    #[serde(flatten)]
    #[schema(inline, value_type = RunBehavior)]
    pub run: OutBehavior,
    /// Its virtual instructions, in order.
    pub instructions: Vec<TimelineInstruction>,
    /// Where the iteration's coarse plan had it; absent for a behavior the coarse plan does not
    /// have (one the planner inserted) or an iteration without a coarse plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coarse: Option<CoarseSpan>,
}

/// The battery charge at an instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EnergyPoint {
    /// ISO 8601 UTC with milliseconds.
    pub t: String,
    /// Charge, percent.
    pub energy: f64,
}

/// The charge a behavior needs at its start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Threshold {
    /// The behavior instance.
    pub id: String,
    /// Charge needed at its start, percent.
    pub energy: f64,
}

/// One iteration's plan in time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Timeline {
    /// The plan's origin (the scenario's `start`), ISO 8601 UTC with milliseconds.
    pub start: String,
    /// The scenario's communication windows.
    pub windows: Vec<TimelineWindow>,
    /// The fine plan's behaviors in plan order (empty when the iteration has no fine plan).
    pub behaviors: Vec<TimelineBehavior>,
    /// The charge at each behavior's start and end and at each instruction's end, in time
    /// order.
    pub energy: Vec<EnergyPoint>,
    /// The rover's energy floor, percent: the charge must never fall below it.
    pub floor: f64,
    /// The behaviors that need a least charge at their start.
    pub thresholds: Vec<Threshold>,
}

fn iso(origin: Utc, t: f64) -> String {
    origin.plus(t).to_iso()
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// The timeline of a fine plan (and its coarse plan) of a job.
pub fn timeline(
    job: &hpom::procedure::Job,
    scenario: &hpom::Scenario,
    fine: Option<FinePlan>,
    coarse: Option<&CoarsePlan>,
) -> Timeline {
    let origin = job.origin;
    let coarse_of: HashMap<&str, CoarseSpan> = coarse
        .map(|c| {
            c.behaviors
                .iter()
                .map(|b| {
                    (
                        b.id.as_str(),
                        CoarseSpan {
                            start: iso(origin, b.start),
                            end: iso(origin, b.end()),
                        },
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    // The run output's behaviors exactly as `hpom run` prints them, from this fine plan.
    let (run_behaviors, run_instructions) = hpom::run::plan_lines(job, fine.as_ref());
    let mut instructions: HashMap<&str, Vec<TimelineInstruction>> = HashMap::new();
    for i in &run_instructions {
        instructions
            .entry(i.behavior_id.as_str())
            .or_default()
            .push(TimelineInstruction {
                name: i.name.clone(),
                start: i.start.clone(),
                end: i.end.clone(),
                params: serde_json::to_value(&i.params).unwrap_or(Value::Null),
            });
    }
    let behaviors = run_behaviors
        .iter()
        .map(|b| TimelineBehavior {
            instructions: instructions.remove(b.id.as_str()).unwrap_or_default(),
            coarse: coarse_of.get(b.id.as_str()).cloned(),
            run: b.clone(),
        })
        .collect();
    let mut energy: BTreeMap<i64, f64> = BTreeMap::new();
    let mut thresholds = Vec::new();
    if let Some(fine) = &fine {
        let ms = |t: f64| (t * 1000.0).round() as i64;
        for fb in &fine.behaviors {
            let p = &fb.planned;
            energy.insert(ms(p.start), round3(p.energy_start));
            let mut e = p.energy_start;
            for i in &p.instructions {
                energy.entry(ms(i.start)).or_insert(round3(e));
                e += i.energy;
                energy.insert(ms(i.start + i.duration), round3(e));
            }
            energy.insert(ms(p.end()), round3(p.energy_end));
            if let Some(th) = p.min_energy_at_start {
                thresholds.push(Threshold {
                    id: p.id.clone(),
                    energy: round3(th),
                });
            }
        }
    }
    Timeline {
        start: origin.to_iso(),
        windows: scenario
            .forecasts
            .communication
            .iter()
            .enumerate()
            .map(|(index, w)| TimelineWindow {
                index,
                start: w.start.to_iso(),
                end: w.end.to_iso(),
            })
            .collect(),
        behaviors,
        energy: energy
            .into_iter()
            .map(|(t, e)| EnergyPoint {
                t: iso(origin, t as f64 / 1000.0),
                energy: e,
            })
            .collect(),
        floor: job.rover.energy_floor,
        thresholds,
    }
}

/// One iteration's plan in time: the job's communication windows (0-based `index`), the fine
/// plan's behaviors — each with exactly the fields of `hpom run --format json` plus
/// `instructions` and, when the iteration has a coarse plan, `coarse: {start, end}` — the
/// charge over time (`energy`), the `floor` and each behavior's `thresholds`. All times ISO 8601
/// UTC with milliseconds.
#[utoipa::path(get, path = "/api/v1/sessions/{id}/iterations/{n}/timeline", operation_id = "get_timeline", tag = "sessions",
    params(("id" = Uuid, Path, description = "The session's id"), ("n" = i64, Path, minimum = 1, description = "The iteration, from 1")),
    responses(
        (status = 200, description = "The iteration's plan in time", body = Timeline),
        (status = 404, description = "No such session or iteration", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath((id, n)): ApiPath<(SessionId, i64)>,
) -> Result<Json<Timeline>, ApiError> {
    let it = state.store.get_iteration(id, n).await?;
    let stored = state.store.get_session_summary(id).await?;
    let (loaded, _) = state.sessions.jobs.by_id(&state.store, stored.job).await?;
    let fine: Option<FinePlan> = it
        .artifacts
        .fine_plan
        .as_ref()
        .map(store::JsonText::read)
        .transpose()
        .map_err(|e| ApiError::Internal(format!("a stored fine plan does not read: {e}")))?;
    let coarse: Option<CoarsePlan> = it
        .artifacts
        .coarse_plan
        .as_ref()
        .map(store::JsonText::read)
        .transpose()
        .map_err(|e| ApiError::Internal(format!("a stored coarse plan does not read: {e}")))?;
    let hjob = hpom::expand::job_of(&loaded.compiled.library, &loaded.scenario);
    Ok(Json(timeline(
        &hjob,
        &loaded.scenario,
        fine,
        coarse.as_ref(),
    )))
}
