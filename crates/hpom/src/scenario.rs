//! A job (scenario): which library, the rover's initial state, the forecasts (communication
//! windows, optionally the sun), the map, and the operations to complete — SPEC §6's "job",
//! and the input of `hpom run`.

use crate::time::Utc;
use crate::value::{Point, Value};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `format` every scenario declares.
pub const SCENARIO_FORMAT: &str = "hpom-scenario";
/// The scenario format version this crate reads.
pub const SCENARIO_VERSION: u32 = 1;

/// A job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Always `hpom-scenario`.
    pub format: String,
    /// Format version; 1.
    pub version: u32,
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The library, as a path relative to the scenario file (read by the caller; this crate
    /// does no I/O).
    pub library: String,
    /// The plan's origin: nothing starts earlier. Plan times are seconds from here.
    pub start: Utc,
    /// Where on the body the rover is.
    pub site: Site,
    /// The rover's state at `start`.
    pub rover: RoverState,
    /// Forecasts.
    pub forecasts: Forecasts,
    /// The terrain.
    pub map: Map,
    /// Stage 1: the operations to complete, in logical order.
    pub operations: Vec<PlannedOperation>,
    /// Tunables of the run.
    #[serde(default)]
    pub settings: Settings,
}

/// The landing site.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Site {
    /// Selenographic longitude, degrees east (mean-Earth frame).
    pub longitude_deg: f64,
    /// Selenographic latitude, degrees.
    pub latitude_deg: f64,
}

/// The rover's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoverState {
    /// The waypoint it stands at.
    pub position: String,
    /// Heading, degrees from north through east.
    pub heading_deg: f64,
    /// Roll, degrees (right side down positive).
    #[serde(default)]
    pub roll_deg: f64,
    /// Pitch, degrees (nose up positive).
    #[serde(default)]
    pub pitch_deg: f64,
    /// Battery charge, percent.
    pub energy: f64,
    /// Work mode.
    pub work_mode: String,
}

/// Forecasts given with the job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Forecasts {
    /// Communication (TT&C) windows, in time order.
    pub communication: Vec<Window>,
    /// A sun forecast at the site; when given it is interpolated instead of the analytic
    /// model.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sun: Vec<SunSample>,
}

/// A communication window, both ends included.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// First instant with a link.
    pub start: Utc,
    /// Last instant with a link.
    pub end: Utc,
    /// Ground-to-rover uplink rate in this window, bits per second (absent: the
    /// library's `rover.uplink_bps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uplink_bps: Option<f64>,
}

/// One row of a sun forecast.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SunSample {
    /// When.
    pub time: Utc,
    /// Azimuth, degrees from north through east.
    pub azimuth_deg: f64,
    /// Elevation above the horizon, degrees.
    pub elevation_deg: f64,
}

/// The terrain: waypoints, and traversable edges between them, an inline grid, or the
/// terrain team's DEM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Map {
    /// Named points of the local frame (x east, y north, metres).
    pub waypoints: Vec<Waypoint>,
    /// Traversable edges (both directions). Empty and no grid: every pair is traversable
    /// in a straight line.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub edges: Vec<Edge>,
    /// A terrain grid; when given, paths are planned over it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<Grid>,
    /// The terrain team's rasters; when given, paths are planned over the DEM.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain: Option<TerrainRef>,
}

impl Map {
    /// The waypoint named `name`.
    pub fn waypoint(&self, name: &str) -> Option<&Waypoint> {
        self.waypoints.iter().find(|w| w.name == name)
    }

    /// The terrain model read from the map's rasters, once [`crate::terrain::attach`] has
    /// read them.
    pub fn terrain_model(&self) -> Option<&::terrain::TerrainModel> {
        self.terrain.as_ref()?.loaded.as_ref().map(|l| &*l.0)
    }
}

/// The terrain team's rasters: a digital elevation model and, optionally, a hazard mask.
/// With the CLI each is a GeoTIFF file relative to the scenario; the service takes
/// `terrain:ID`, a terrain stored with `POST /api/v1/terrains`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TerrainRef {
    /// The DEM: one band of float32 elevations in metres, georeferenced in the site frame
    /// (ModelPixelScale and ModelTiepoint); its nodata value is unknown ground.
    pub dem: String,
    /// The hazard mask: one band, nonzero where the terrain team flagged a hazard.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hazards: Option<String>,
    /// The rasters once read; not part of the document.
    #[serde(skip)]
    #[schemars(skip)]
    pub loaded: Option<LoadedTerrain>,
}

/// A terrain model shared by every job of a scenario (equal when it is the same model).
#[derive(Clone)]
pub struct LoadedTerrain(pub std::sync::Arc<::terrain::TerrainModel>);

impl PartialEq for LoadedTerrain {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

impl std::fmt::Debug for LoadedTerrain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let dem = self.0.dem();
        write!(f, "LoadedTerrain({}×{} cells)", dem.width(), dem.height())
    }
}

/// A named point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Name (`S1`, `target`).
    pub name: String,
    /// Metres east.
    pub x: f64,
    /// Metres north.
    pub y: f64,
}

impl Waypoint {
    /// The waypoint as a point.
    pub fn point(&self) -> Point {
        Point {
            x: self.x,
            y: self.y,
        }
    }
}

/// A traversable edge between two waypoints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Edge {
    /// One end.
    pub from: String,
    /// The other end.
    pub to: String,
    /// Cost factor (1: flat ground; 1.5: 50 % slower).
    #[serde(default = "one")]
    pub cost: f64,
}

fn one() -> f64 {
    1.0
}

/// A terrain grid: cells of `cell_m` metres, row 0 at `origin` (south-west corner), rows
/// going north.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// South-west corner of cell (0, 0).
    pub origin: Point,
    /// Cell size, metres.
    pub cell_m: f64,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Elevation of each cell, metres, row-major (`height * width` values); empty: flat.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub elevation: Vec<f64>,
    /// Obstacle cells as (column, row).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<(usize, usize)>,
}

/// One operation of the job's plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlannedOperation {
    /// The library operation.
    pub operation: String,
    /// The chosen option; absent: the operation's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub option: Option<String>,
    /// Parameters of the operation.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: BTreeMap<String, Value>,
}

/// Tunables of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Most iterations of stages 5–7 before the session waits for revision.
    #[serde(default = "five")]
    pub max_iterations: u32,
    /// Planner budget per solve, in expanded states.
    #[serde(default = "budget")]
    pub planner_expansions: u64,
}

fn five() -> u32 {
    5
}

fn budget() -> u64 {
    200_000
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: five(),
            planner_expansions: budget(),
        }
    }
}

/// A generated day for the CE-4 library (`library.json`) with about `n_behaviors` behaviors,
/// for benchmarks and load tests: perception (option `quick`) and a blind move in turn along
/// a line of waypoints 6 m apart, inside one long communication window, under a fixed sun
/// (so no lunar night interrupts them); the planner inserts charges where energy requires.
pub fn traverse(n_behaviors: usize) -> serde_json::Value {
    use serde_json::json;
    let pairs = n_behaviors.div_ceil(2).max(1);
    let mut waypoints = Vec::new();
    let mut edges = Vec::new();
    let mut ops = vec![json!({"operation": "ttc_entry", "params": {"window": 0}})];
    for k in 0..=pairs {
        waypoints.push(json!({"name": format!("W{k}"), "x": -6.0 * k as f64, "y": 0.0}));
        if k > 0 {
            edges.push(json!({"from": format!("W{}", k - 1), "to": format!("W{k}")}));
        }
    }
    for k in 0..pairs {
        ops.push(json!({"operation": "perception_at", "option": "quick",
            "params": {"site": format!("W{k}")}}));
        ops.push(json!({"operation": "move_to", "params": {"to": format!("W{}", k + 1)}}));
    }
    ops.truncate(n_behaviors.max(2));
    let days = (n_behaviors as f64 * 1.2 / 24.0).ceil() + 30.0;
    // 2019-12-23T22:31:50Z, the CE-4 day's first window.
    let start = Utc(1_577_140_310.0);
    let end = start.plus(days * 86_400.0);
    json!({
        "format": SCENARIO_FORMAT, "version": SCENARIO_VERSION,
        "name": format!("generated-{n_behaviors}"),
        "library": "library.json",
        "start": start.to_iso(),
        "site": {"longitude_deg": 177.59, "latitude_deg": -45.46},
        "rover": {"position": "W0", "heading_deg": 270, "energy": 100, "work_mode": "idle"},
        "forecasts": {
            "communication": [{"start": start.to_iso(), "end": end.to_iso()}],
            "sun": [
                {"time": start.to_iso(), "azimuth_deg": 45.0, "elevation_deg": 30.0},
                {"time": end.plus(86_400.0).to_iso(), "azimuth_deg": 45.0, "elevation_deg": 30.0}
            ]
        },
        "map": {"waypoints": waypoints, "edges": edges},
        "operations": ops,
        "settings": {"max_iterations": 5, "planner_expansions": 2_000_000}
    })
}

/// A generated CE-4-style traverse over daily communication windows, for the loop's
/// convergence tests and benchmarks: `pairs` perceptions (option `quick`) and blind moves
/// along a line of waypoints 6 m apart, spread evenly over `windows` windows, each window's
/// work bracketed by its TT&C entry and exit. Windows follow the CE-4 rhythm (14 h 26 min
/// of link every 25 h 10 min from 2019-12-23T22:31:50Z). The sun is a forecast that stays
/// up but moves (elevation 36–44°, azimuth 25–65°, on periods of days), so charge times
/// depend on when the planner puts the charges, as in the lunar day.
pub fn traverse_windows(pairs: usize, windows: usize) -> serde_json::Value {
    use serde_json::json;
    let windows = windows.clamp(1, pairs.max(1));
    let start = Utc(1_577_140_310.0);
    let period = 25.0 * 3600.0 + 600.0;
    let length = 14.0 * 3600.0 + 25.0 * 60.0 + 54.0;
    let mut waypoints = Vec::new();
    let mut edges = Vec::new();
    for k in 0..=pairs {
        waypoints.push(json!({"name": format!("W{k}"), "x": -6.0 * k as f64, "y": 0.0}));
        if k > 0 {
            edges.push(json!({"from": format!("W{}", k - 1), "to": format!("W{k}")}));
        }
    }
    let mut ops = Vec::new();
    let mut forecast = Vec::new();
    let mut k = 0;
    for w in 0..windows {
        // The first `pairs % windows` windows take one pair more.
        let share = pairs / windows + usize::from(w < pairs % windows);
        ops.push(json!({"operation": "ttc_entry", "params": {"window": w}}));
        for _ in 0..share {
            ops.push(json!({"operation": "perception_at", "option": "quick",
                "params": {"site": format!("W{k}")}}));
            ops.push(json!({"operation": "move_to", "params": {"to": format!("W{}", k + 1)}}));
            k += 1;
        }
        ops.push(json!({"operation": "ttc_exit", "params": {"window": w}}));
        let a = start.plus(w as f64 * period);
        forecast.push(json!({"start": a.to_iso(), "end": a.plus(length).to_iso()}));
    }
    let days = windows as f64 * period / 86_400.0 + 2.0;
    let mut sun = Vec::new();
    let step = 6.0 * 3600.0;
    let mut t = 0.0;
    while t <= days * 86_400.0 {
        let tau = std::f64::consts::TAU;
        let el = 40.0 + 4.0 * (tau * t / (3.0 * 86_400.0)).sin();
        let az = 45.0 + 20.0 * (tau * t / (5.0 * 86_400.0)).sin();
        sun.push(json!({"time": start.plus(t).to_iso(),
            "azimuth_deg": (az * 1000.0_f64).round() / 1000.0,
            "elevation_deg": (el * 1000.0_f64).round() / 1000.0}));
        t += step;
    }
    json!({
        "format": SCENARIO_FORMAT, "version": SCENARIO_VERSION,
        "name": format!("traverse-{pairs}-over-{windows}-windows"),
        "description": format!("{pairs} quick perceptions and blind moves over {windows} daily windows, each window's work in its TT&C bracket"),
        "library": "library.json",
        "start": start.to_iso(),
        "site": {"longitude_deg": 177.59, "latitude_deg": -45.46},
        "rover": {"position": "W0", "heading_deg": 270, "energy": 100, "work_mode": "idle"},
        "forecasts": {"communication": forecast, "sun": sun},
        "map": {"waypoints": waypoints, "edges": edges},
        "operations": ops,
        "settings": {"max_iterations": 5, "planner_expansions": 2_000_000}
    })
}
