//! External computation procedures (sub-planners, SPEC §3): the trait, the registry, the
//! built-ins, and the adapter point for procedures served outside the process.
//!
//! Every call receives the *detailed behavior state* ([`ProcedureRequest`]) and returns named
//! values ([`Outputs`]); job data the same for every call comes as [`Job`].
//! [`Procedure::call`] is synchronous (expansion is pure and CPU-bound); a
//! [`RemoteProcedure`] goes through a caller-supplied [`Transport`], and its failures are
//! typed ([`ProcedureError::Timeout`], [`ProcedureError::Transport`],
//! [`ProcedureError::Failed`]) and name the procedure.
//!
//! Design: docs/design/expansion-and-procedures.md

pub mod path;
pub mod power;
pub mod sun;

use crate::model::RoverModel;
use crate::scenario::{Map, Site, SunSample};
use crate::time::Utc;
use crate::value::{Point, Value};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Named values a procedure returns.
pub type Outputs = BTreeMap<String, Value>;

/// Job data every procedure call may read.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// The plan's origin.
    pub origin: Utc,
    /// The landing site.
    pub site: Site,
    /// The rover's power and drive model.
    pub rover: RoverModel,
    /// The terrain.
    pub map: Map,
    /// A sun forecast to interpolate, if the job gives one.
    pub sun_forecast: Vec<SunSample>,
    /// Communication windows `[start, end]`, seconds from the origin.
    pub windows: Vec<(f64, f64)>,
    /// Each window's uplink rate, bits per second (the scenario's, else the rover's; 0
    /// when neither gives one).
    pub uplink_bps: Vec<f64>,
    /// The library's command dictionary, if it has one.
    pub dictionary: Option<crate::model::CommandDictionary>,
    /// The waypoint graph of `map`, built on first use (`Default` for a new job).
    pub graph: path::GraphCache,
}

/// The rover's state at the start of an instruction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoverSnapshot {
    /// The instant.
    pub time: Utc,
    /// Where the rover is.
    pub position: Point,
    /// The waypoint it stands at, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoint: Option<String>,
    /// Heading, degrees from north through east.
    pub heading_deg: f64,
    /// Roll, degrees.
    pub roll_deg: f64,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Work mode.
    pub work_mode: String,
    /// Battery charge, percent.
    pub energy: f64,
}

/// One call of a procedure: the detailed behavior state and the named inputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProcedureRequest {
    /// The procedure called.
    pub procedure: String,
    /// The behavior instance it computes for.
    pub behavior_id: String,
    /// The behavior kind.
    pub behavior: String,
    /// The instruction it computes for.
    pub instruction: String,
    /// The rover's state when the instruction starts.
    pub state: RoverSnapshot,
    /// The behavior's parameters.
    pub params: BTreeMap<String, Value>,
    /// The behavior's branch settings.
    pub branches: BTreeMap<String, Value>,
    /// The call's named inputs.
    pub inputs: BTreeMap<String, Value>,
}

impl ProcedureRequest {
    /// Input `name` as a number.
    pub fn number(&self, name: &str) -> Result<f64, ProcedureError> {
        let v = self.input(name)?;
        v.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| ProcedureError::BadInput {
                procedure: self.procedure.clone(),
                input: name.into(),
                message: format!("expected a number, found '{v}'"),
            })
    }

    /// Input `name` as given.
    pub fn input(&self, name: &str) -> Result<&Value, ProcedureError> {
        self.inputs
            .get(name)
            .ok_or_else(|| ProcedureError::MissingInput {
                procedure: self.procedure.clone(),
                input: name.into(),
            })
    }

    /// Input `name` as a number, or `default` when absent.
    pub fn number_or(&self, name: &str, default: f64) -> Result<f64, ProcedureError> {
        if self.inputs.contains_key(name) {
            self.number(name)
        } else {
            Ok(default)
        }
    }

    /// A fault of this call.
    pub fn failed(&self, message: impl Into<String>) -> ProcedureError {
        ProcedureError::Failed {
            procedure: self.procedure.clone(),
            message: message.into(),
        }
    }
}

/// Why a procedure gave no result.
#[derive(Clone, Debug, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum ProcedureError {
    /// No procedure of that name is registered.
    #[error("no procedure '{0}' is registered")]
    Unknown(String),
    /// A required input was not given.
    #[error("procedure '{procedure}' needs input '{input}'")]
    MissingInput {
        /// The procedure.
        procedure: String,
        /// The input.
        input: String,
    },
    /// An input has the wrong kind or an impossible value.
    #[error("procedure '{procedure}', input '{input}': {message}")]
    BadInput {
        /// The procedure.
        procedure: String,
        /// The input.
        input: String,
        /// What is wrong.
        message: String,
    },
    /// The model has no answer for this state (no path, sun below the horizon, ...).
    #[error("procedure '{procedure}': {message}")]
    Failed {
        /// The procedure.
        procedure: String,
        /// Why.
        message: String,
    },
    /// A remote procedure did not answer in time.
    #[error("procedure '{procedure}' did not answer within {after_s} s")]
    Timeout {
        /// The procedure.
        procedure: String,
        /// The limit, seconds.
        after_s: f64,
    },
    /// A remote procedure could not be reached or answered nonsense.
    #[error("procedure '{procedure}': transport failed: {message}")]
    Transport {
        /// The procedure.
        procedure: String,
        /// What failed.
        message: String,
    },
}

/// A computation procedure. Implementations must be deterministic functions of their
/// arguments: the consistency analysis relies on recomputation giving the same values for
/// the same state.
pub trait Procedure: Send + Sync {
    /// The name libraries call it by.
    fn name(&self) -> &str;
    /// The outputs it returns (libraries may only select these).
    fn outputs(&self) -> Vec<String>;
    /// Computes the outputs for one request.
    fn call(&self, job: &Job, request: &ProcedureRequest) -> Result<Outputs, ProcedureError>;
}

/// What a remote procedure's transport is given: where, what, and how long to wait.
pub trait Transport: Send + Sync {
    /// POSTs `body` to `url` and returns the JSON answer, giving up after `timeout_s`
    /// seconds with [`TransportError::Timeout`].
    fn post_json(
        &self,
        url: &str,
        body: &serde_json::Value,
        timeout_s: f64,
    ) -> Result<serde_json::Value, TransportError>;
}

/// A transport failure.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TransportError {
    /// No answer in time.
    #[error("timed out")]
    Timeout,
    /// Anything else (connection, status, body).
    #[error("{0}")]
    Other(String),
}

/// A procedure served outside the process: JSON `{"job": {...}, "request": {...}}` in,
/// `{"outputs": {...}}` out.
pub struct RemoteProcedure {
    /// The name libraries call it by.
    pub name: String,
    /// Where it is served.
    pub url: String,
    /// The outputs it declares.
    pub outputs: Vec<String>,
    /// How long to wait for an answer, seconds.
    pub timeout_s: f64,
    /// The I/O, supplied by the caller.
    pub transport: Arc<dyn Transport>,
}

impl Procedure for RemoteProcedure {
    fn name(&self) -> &str {
        &self.name
    }

    fn outputs(&self) -> Vec<String> {
        self.outputs.clone()
    }

    fn call(&self, job: &Job, request: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let body = serde_json::json!({
            "job": {
                "origin": job.origin.to_iso(),
                "site": {"longitude_deg": job.site.longitude_deg, "latitude_deg": job.site.latitude_deg},
            },
            "request": request,
        });
        let answer = self
            .transport
            .post_json(&self.url, &body, self.timeout_s)
            .map_err(|e| match e {
                TransportError::Timeout => ProcedureError::Timeout {
                    procedure: self.name.clone(),
                    after_s: self.timeout_s,
                },
                TransportError::Other(m) => ProcedureError::Transport {
                    procedure: self.name.clone(),
                    message: m,
                },
            })?;
        let outputs = answer
            .get("outputs")
            .cloned()
            .ok_or_else(|| ProcedureError::Transport {
                procedure: self.name.clone(),
                message: "the answer has no 'outputs' object".into(),
            })?;
        serde_json::from_value::<Outputs>(outputs).map_err(|e| ProcedureError::Transport {
            procedure: self.name.clone(),
            message: format!("unreadable outputs: {e}"),
        })
    }
}

/// The procedures a session may call, by name.
#[derive(Clone, Default)]
pub struct Registry {
    procedures: BTreeMap<String, Arc<dyn Procedure>>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.procedures.keys()).finish()
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Registry::default()
    }

    /// The built-in procedures: `path_planner`, `sun`, `solar_power`, `energy_balance`,
    /// `charge_time`, `consumption`, `downlink`, `delay`.
    pub fn builtin() -> Self {
        let mut r = Registry::new();
        r.register(Arc::new(path::PathPlanner));
        r.register(Arc::new(sun::SunProcedure));
        r.register(Arc::new(power::SolarPower));
        r.register(Arc::new(power::EnergyBalance));
        r.register(Arc::new(power::ChargeTime));
        r.register(Arc::new(power::Consumption));
        r.register(Arc::new(Downlink));
        r.register(Arc::new(Delay));
        r
    }

    /// Adds (or replaces) a procedure under its name.
    pub fn register(&mut self, p: Arc<dyn Procedure>) {
        self.procedures.insert(p.name().to_string(), p);
    }

    /// The procedure named `name`.
    pub fn get(&self, name: &str) -> Option<&Arc<dyn Procedure>> {
        self.procedures.get(name)
    }

    /// The registered names.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.procedures.keys().map(String::as_str)
    }

    /// Calls procedure `request.procedure`.
    pub fn call(&self, job: &Job, request: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let p = self
            .get(&request.procedure)
            .ok_or_else(|| ProcedureError::Unknown(request.procedure.clone()))?;
        p.call(job, request)
    }
}

fn outputs<const N: usize>(pairs: [(&str, Value); N]) -> Outputs {
    pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// Whether `[start, end]` (seconds from the origin) lies inside one window.
pub fn inside_a_window(windows: &[(f64, f64)], start: f64, end: f64) -> bool {
    windows
        .iter()
        .any(|(a, b)| start >= a - 1e-6 && end <= b + 1e-6)
}

/// `downlink`: duration of sending `volume_mbit` megabits at `rate_kbps` kilobits per
/// second, plus `overhead_s` (link set-up); `in_window` says whether the whole transfer,
/// started at the request's time, falls inside a communication window.
pub struct Downlink;

impl Procedure for Downlink {
    fn name(&self) -> &str {
        "downlink"
    }

    fn outputs(&self) -> Vec<String> {
        vec!["duration".into(), "in_window".into()]
    }

    fn call(&self, job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let volume = req.number("volume_mbit")?;
        let rate = req.number("rate_kbps")?;
        let overhead = req.number_or("overhead_s", 0.0)?;
        if rate <= 0.0 {
            return Err(ProcedureError::BadInput {
                procedure: req.procedure.clone(),
                input: "rate_kbps".into(),
                message: format!("must be positive, found {rate}"),
            });
        }
        if volume < 0.0 {
            return Err(ProcedureError::BadInput {
                procedure: req.procedure.clone(),
                input: "volume_mbit".into(),
                message: format!("must not be negative, found {volume}"),
            });
        }
        let duration = volume * 1000.0 / rate + overhead;
        let start = req.state.time.since(job.origin);
        Ok(outputs([
            ("duration", Value::Float(duration)),
            (
                "in_window",
                Value::Bool(inside_a_window(&job.windows, start, start + duration)),
            ),
        ]))
    }
}

/// `delay`: a time placeholder of `seconds`.
pub struct Delay;

impl Procedure for Delay {
    fn name(&self) -> &str {
        "delay"
    }

    fn outputs(&self) -> Vec<String> {
        vec!["duration".into()]
    }

    fn call(&self, _job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let s = req.number("seconds")?;
        if s < 0.0 {
            return Err(req.failed(format!("a delay cannot be negative ({s} s)")));
        }
        Ok(outputs([("duration", Value::Float(s))]))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::{DriveModel, Wing};

    /// A job at the CE-4 site with a simple rover, for procedure tests.
    pub(crate) fn job() -> Job {
        Job {
            origin: Utc::parse("2019-12-23T22:31:50Z").unwrap(),
            site: Site {
                longitude_deg: 177.59,
                latitude_deg: -45.46,
            },
            rover: RoverModel {
                battery_wh: 720.0,
                energy_floor: 30.0,
                energy_max: 100.0,
                wings: vec![
                    Wing {
                        name: "left".into(),
                        area_m2: 0.5,
                        efficiency: 0.25,
                        tilt_deg: 0.0,
                        azimuth_deg: 270.0,
                    },
                    Wing {
                        name: "right".into(),
                        area_m2: 0.5,
                        efficiency: 0.25,
                        tilt_deg: 0.0,
                        azimuth_deg: 90.0,
                    },
                ],
                modes: [("drive", 100.0), ("charge", 20.0), ("idle", 40.0)]
                    .into_iter()
                    .map(|(k, v)| (k.to_string(), v))
                    .collect(),
                idle_mode: "idle".into(),
                drive: DriveModel {
                    speed_m_s: 0.05,
                    turn_rate_deg_s: 1.0,
                    max_slope_deg: 20.0,
                    max_step_m: 0.2,
                    footprint_radius_m: 0.75,
                    max_roughness_m: None,
                    mode: "drive".into(),
                },
                uplink_bps: None,
            },
            map: Map {
                waypoints: vec![],
                edges: vec![],
                grid: None,
                terrain: None,
            },
            sun_forecast: vec![],
            windows: vec![(0.0, 1000.0)],
            uplink_bps: vec![0.0],
            dictionary: None,
            graph: Default::default(),
        }
    }

    pub(crate) fn request(procedure: &str, inputs: &[(&str, Value)]) -> ProcedureRequest {
        ProcedureRequest {
            procedure: procedure.into(),
            behavior_id: "b01".into(),
            behavior: "test".into(),
            instruction: "test".into(),
            state: RoverSnapshot {
                time: Utc::parse("2019-12-23T22:31:50Z").unwrap(),
                position: Point { x: 0.0, y: 0.0 },
                waypoint: None,
                heading_deg: 0.0,
                roll_deg: 0.0,
                pitch_deg: 0.0,
                work_mode: "idle".into(),
                energy: 50.0,
            },
            params: BTreeMap::new(),
            branches: BTreeMap::new(),
            inputs: inputs
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
        }
    }

    #[test]
    fn downlink_duration_is_volume_over_rate() {
        let r = request(
            "downlink",
            &[
                ("volume_mbit", Value::Float(600.0)),
                ("rate_kbps", Value::Float(2048.0)),
                ("overhead_s", Value::Float(10.0)),
            ],
        );
        let out = Registry::builtin().call(&job(), &r).unwrap();
        // 600 Mbit = 600 000 kbit at 2048 kbit/s = 292.96875 s, plus 10 s.
        assert_eq!(out["duration"], Value::Float(302.96875));
        assert_eq!(out["in_window"], Value::Bool(true));
        let long = request(
            "downlink",
            &[
                ("volume_mbit", Value::Float(600.0)),
                ("rate_kbps", Value::Float(256.0)),
            ],
        );
        let out = Registry::builtin().call(&job(), &long).unwrap();
        assert_eq!(out["duration"], Value::Float(2343.75));
        assert_eq!(out["in_window"], Value::Bool(false), "2343.75 s > window");
        let zero = request(
            "downlink",
            &[
                ("volume_mbit", Value::Float(1.0)),
                ("rate_kbps", Value::Float(0.0)),
            ],
        );
        assert!(matches!(
            Registry::builtin().call(&job(), &zero),
            Err(ProcedureError::BadInput { .. })
        ));
    }

    #[test]
    fn delay_is_a_placeholder_and_unknown_names_are_errors() {
        let r = request("delay", &[("seconds", Value::Int(90))]);
        assert_eq!(
            Registry::builtin().call(&job(), &r).unwrap()["duration"],
            Value::Float(90.0)
        );
        let missing = request("delay", &[]);
        assert!(matches!(
            Registry::builtin().call(&job(), &missing),
            Err(ProcedureError::MissingInput { .. })
        ));
        let unknown = request("teleport", &[]);
        assert_eq!(
            Registry::builtin().call(&job(), &unknown),
            Err(ProcedureError::Unknown("teleport".into()))
        );
    }

    struct Fake(Result<serde_json::Value, TransportError>);
    impl Transport for Fake {
        fn post_json(
            &self,
            url: &str,
            body: &serde_json::Value,
            timeout_s: f64,
        ) -> Result<serde_json::Value, TransportError> {
            assert_eq!(url, "http://127.0.0.1:9/proc");
            assert_eq!(body["request"]["procedure"], "remote_sun");
            assert_eq!(timeout_s, 2.5);
            self.0.clone()
        }
    }

    #[test]
    fn remote_procedures_go_through_the_transport_with_a_timeout() {
        let remote = |answer| RemoteProcedure {
            name: "remote_sun".into(),
            url: "http://127.0.0.1:9/proc".into(),
            outputs: vec!["elevation_deg".into()],
            timeout_s: 2.5,
            transport: Arc::new(Fake(answer)),
        };
        let r = request("remote_sun", &[]);
        let ok = remote(Ok(serde_json::json!({"outputs": {"elevation_deg": 35.5}})));
        assert_eq!(
            ok.call(&job(), &r).unwrap()["elevation_deg"],
            Value::Float(35.5)
        );
        let slow = remote(Err(TransportError::Timeout));
        assert_eq!(
            slow.call(&job(), &r),
            Err(ProcedureError::Timeout {
                procedure: "remote_sun".into(),
                after_s: 2.5
            })
        );
        let junk = remote(Ok(serde_json::json!({"result": 1})));
        assert!(matches!(
            junk.call(&job(), &r),
            Err(ProcedureError::Transport { .. })
        ));
    }
}
