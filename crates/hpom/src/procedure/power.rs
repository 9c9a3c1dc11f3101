//! Solar power and energy: wing incidence from heading and attitude, charging power, the
//! time to reach a target charge, consumption per work mode.
//!
//! Frames: the local frame is east–north–up; the rover's heading is the azimuth of its
//! forward axis (degrees from north through east), pitch raises the nose, roll lowers the
//! right side. A wing is flat; its normal leans `tilt_deg` from the rover's up axis toward
//! `azimuth_deg` (clockwise from forward). Its power is `S · A · η · max(0, cos i)`, with
//! `i` the angle between the normal and the Sun, and `S = 1361 W/m² / r²` (the solar
//! constant at the Sun's distance `r` in AU; Kopp & Lean 2011). No power when the Sun is below
//! the horizon; shading by the terrain or the rover's mast is not modelled.
//!
//! Energy is in percent of the battery (`battery_wh`), signed: the net of the wings' power and
//! the work mode's consumption, integrated over time with the Sun's motion (trapezoids no
//! longer than 30 min; the Sun moves about 0.5° an hour in the lunar sky).

use super::sun::{SunPosition, sun_at};
use super::{Job, Outputs, Procedure, ProcedureError, ProcedureRequest, RoverSnapshot, outputs};
use crate::model::RoverModel;
use crate::value::Value;

/// Solar irradiance at 1 AU, W/m² (Kopp & Lean 2011).
pub const SOLAR_CONSTANT: f64 = 1361.0;

/// Unit vector `[east, north, up]` toward azimuth `az` and elevation `el` (degrees).
pub fn direction(az: f64, el: f64) -> [f64; 3] {
    let (a, e) = (az.to_radians(), el.to_radians());
    [a.sin() * e.cos(), a.cos() * e.cos(), e.sin()]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn add(a: [f64; 3], ka: f64, b: [f64; 3], kb: f64) -> [f64; 3] {
    [
        a[0] * ka + b[0] * kb,
        a[1] * ka + b[1] * kb,
        a[2] * ka + b[2] * kb,
    ]
}

/// The rover's forward, right and up axes in the local frame.
pub fn body_axes(heading: f64, pitch: f64, roll: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let h = heading.to_radians();
    let f0 = [h.sin(), h.cos(), 0.0];
    let r0 = [h.cos(), -h.sin(), 0.0];
    let u0 = [0.0, 0.0, 1.0];
    let (p, r) = (pitch.to_radians(), roll.to_radians());
    let f = add(f0, p.cos(), u0, p.sin());
    let u1 = add(u0, p.cos(), f0, -p.sin());
    let right = add(r0, r.cos(), u1, -r.sin());
    let up = add(u1, r.cos(), r0, r.sin());
    (f, right, up)
}

/// Incidence angle (degrees) of the Sun on each wing, and the wings' total power (W).
pub fn wing_power(
    rover: &RoverModel,
    sun: &SunPosition,
    heading: f64,
    pitch: f64,
    roll: f64,
) -> (Vec<f64>, f64) {
    let s = direction(sun.azimuth_deg, sun.elevation_deg);
    let (f, right, up) = body_axes(heading, pitch, roll);
    let irradiance = SOLAR_CONSTANT / (sun.distance_au * sun.distance_au).max(1e-6);
    let mut total = 0.0;
    let mut angles = Vec::with_capacity(rover.wings.len());
    for w in &rover.wings {
        let (t, a) = (w.tilt_deg.to_radians(), w.azimuth_deg.to_radians());
        let lean = add(f, a.cos(), right, a.sin());
        let n = add(up, t.cos(), lean, t.sin());
        let c = dot(n, s).clamp(-1.0, 1.0);
        angles.push(c.acos().to_degrees());
        if sun.elevation_deg > 0.0 && c > 0.0 {
            total += irradiance * w.area_m2 * w.efficiency * c;
        }
    }
    (angles, total)
}

/// Consumption of a work mode, watts.
pub fn consumption(rover: &RoverModel, mode: &str) -> Result<f64, String> {
    rover
        .modes
        .get(mode)
        .copied()
        .ok_or_else(|| format!("the rover model has no consumption for work mode '{mode}'"))
}

/// Net power (W) at `state`'s time offset by `dt` seconds, in `mode`.
fn net_power(job: &Job, state: &RoverSnapshot, mode: &str, dt: f64) -> Result<f64, String> {
    let sun = sun_at(job, state.time.plus(dt))?;
    let (_, p) = wing_power(
        &job.rover,
        &sun,
        state.heading_deg,
        state.pitch_deg,
        state.roll_deg,
    );
    Ok(p - consumption(&job.rover, mode)?)
}

/// Net energy change (percent of the battery) over `duration` seconds from `state` in
/// `mode`.
pub fn energy_balance(
    job: &Job,
    state: &RoverSnapshot,
    mode: &str,
    duration: f64,
) -> Result<f64, String> {
    if duration <= 0.0 {
        return Ok(0.0);
    }
    let steps = (duration / 1800.0).ceil().max(1.0) as usize;
    let h = duration / steps as f64;
    let mut wh = 0.0;
    let mut prev = net_power(job, state, mode, 0.0)?;
    for k in 1..=steps {
        let next = net_power(job, state, mode, k as f64 * h)?;
        wh += (prev + next) / 2.0 * h / 3600.0;
        prev = next;
    }
    Ok(wh / job.rover.battery_wh * 100.0)
}

/// Seconds to charge from `state.energy` to `target` percent in `mode`, stepping with the
/// Sun (steps of at most 10 min, the last one solved exactly); fails when net power is not
/// positive or the target is not reached within 15 days.
pub fn charge_time(
    job: &Job,
    state: &RoverSnapshot,
    mode: &str,
    target: f64,
) -> Result<(f64, f64), String> {
    let need_wh = (target - state.energy) / 100.0 * job.rover.battery_wh;
    let p0 = net_power(job, state, mode, 0.0)?;
    if need_wh <= 0.0 {
        return Ok((0.0, p0));
    }
    if p0 <= 0.0 {
        let sun = sun_at(job, state.time)?;
        return Err(format!(
            "no net charging power at {} (sun elevation {:.2}°, net {:.1} W)",
            state.time.to_iso(),
            sun.elevation_deg,
            p0
        ));
    }
    let step = 600.0;
    let (mut t, mut got, mut p) = (0.0, 0.0, p0);
    while t < 15.0 * 86_400.0 {
        let q = net_power(job, state, mode, t + step)?;
        let gain = (p + q) / 2.0 * step / 3600.0;
        if got + gain >= need_wh {
            // Solve the last step with the power varying linearly: p·x + (q−p)x²/(2·step).
            let rest = (need_wh - got) * 3600.0;
            let k = (q - p) / (2.0 * step);
            let x = if k.abs() < 1e-12 {
                rest / p
            } else {
                let disc = (p * p + 4.0 * k * rest).max(0.0);
                (-p + disc.sqrt()) / (2.0 * k)
            };
            return Ok((t + x.clamp(0.0, step), p0));
        }
        if q <= 0.0 {
            return Err(format!(
                "charging stops at {}: no net power left (the Sun is too low)",
                state.time.plus(t + step).to_iso()
            ));
        }
        got += gain;
        t += step;
        p = q;
    }
    Err("the target charge is not reached within 15 days".into())
}

fn mode_input(req: &ProcedureRequest) -> Result<String, ProcedureError> {
    match req.inputs.get("mode") {
        None => Ok(req.state.work_mode.clone()),
        Some(Value::Str(s)) => Ok(s.clone()),
        Some(v) => Err(ProcedureError::BadInput {
            procedure: req.procedure.clone(),
            input: "mode".into(),
            message: format!("expected a work mode name, found '{v}'"),
        }),
    }
}

/// `solar_power`: the wings' incidence angles and total power at the request's state.
pub struct SolarPower;

impl Procedure for SolarPower {
    fn name(&self) -> &str {
        "solar_power"
    }

    fn outputs(&self) -> Vec<String> {
        ["power_w", "incidence_deg", "net_w"]
            .map(String::from)
            .to_vec()
    }

    fn call(&self, job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let s = &req.state;
        let sun = sun_at(job, s.time).map_err(|m| req.failed(m))?;
        let (angles, p) = wing_power(&job.rover, &sun, s.heading_deg, s.pitch_deg, s.roll_deg);
        let mode = mode_input(req)?;
        let c = consumption(&job.rover, &mode).map_err(|m| req.failed(m))?;
        Ok(outputs([
            ("power_w", Value::Float(p)),
            (
                "incidence_deg",
                Value::List(angles.into_iter().map(Value::Float).collect()),
            ),
            ("net_w", Value::Float(p - c)),
        ]))
    }
}

/// `energy_balance`: net energy change (percent) over input `duration` in input `mode`
/// (default: the current work mode).
pub struct EnergyBalance;

impl Procedure for EnergyBalance {
    fn name(&self) -> &str {
        "energy_balance"
    }

    fn outputs(&self) -> Vec<String> {
        vec!["energy".into()]
    }

    fn call(&self, job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let d = req.number("duration")?;
        let mode = mode_input(req)?;
        let e = energy_balance(job, &req.state, &mode, d).map_err(|m| req.failed(m))?;
        Ok(outputs([("energy", Value::Float(e))]))
    }
}

/// `charge_time`: seconds to reach input `target` percent in input `mode` (default
/// `charge`), the energy gained, and the initial net power.
pub struct ChargeTime;

impl Procedure for ChargeTime {
    fn name(&self) -> &str {
        "charge_time"
    }

    fn outputs(&self) -> Vec<String> {
        ["duration", "energy", "power_w"].map(String::from).to_vec()
    }

    fn call(&self, job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let target = req.number("target")?.min(job.rover.energy_max);
        let mode = match req.inputs.get("mode") {
            None => "charge".to_string(),
            Some(_) => mode_input(req)?,
        };
        let (d, p) = charge_time(job, &req.state, &mode, target).map_err(|m| req.failed(m))?;
        Ok(outputs([
            ("duration", Value::Float(d)),
            ("energy", Value::Float((target - req.state.energy).max(0.0))),
            ("power_w", Value::Float(p)),
        ]))
    }
}

/// `consumption`: the consumption (W) of input `mode` (default: the current one).
pub struct Consumption;

impl Procedure for Consumption {
    fn name(&self) -> &str {
        "consumption"
    }

    fn outputs(&self) -> Vec<String> {
        vec!["power_w".into()]
    }

    fn call(&self, job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let mode = mode_input(req)?;
        let c = consumption(&job.rover, &mode).map_err(|m| req.failed(m))?;
        Ok(outputs([("power_w", Value::Float(c))]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedure::tests::{job, request};
    use crate::scenario::SunSample;
    use crate::time::Utc;

    fn sun(az: f64, el: f64) -> SunPosition {
        SunPosition {
            azimuth_deg: az,
            elevation_deg: el,
            distance_au: 1.0,
        }
    }

    #[test]
    fn flat_wings_see_the_sine_of_the_elevation() {
        let j = job();
        // Two flat wings of 0.5 m² at 25 %: 2 · 1361 · 0.5 · 0.25 · sin 30° = 170.125 W.
        let (angles, p) = wing_power(&j.rover, &sun(123.0, 30.0), 0.0, 0.0, 0.0);
        assert!((p - 170.125).abs() < 1e-9, "{p}");
        assert!(angles.iter().all(|a| (a - 60.0).abs() < 1e-9));
        // Below the horizon: nothing.
        assert_eq!(wing_power(&j.rover, &sun(0.0, -1.0), 0.0, 0.0, 0.0).1, 0.0);
    }

    #[test]
    fn tilted_wings_depend_on_heading_and_attitude() {
        let mut j = job();
        for w in &mut j.rover.wings {
            w.tilt_deg = 60.0;
        }
        // Heading north, sun due east at 30°: the right wing (leaning east by 60°) faces the
        // sun exactly; the left one leans west, 120° from it.
        let (a, p) = wing_power(&j.rover, &sun(90.0, 30.0), 0.0, 0.0, 0.0);
        assert!(
            (a[1] - 0.0).abs() < 1e-6 && (a[0] - 120.0).abs() < 1e-6,
            "{a:?}"
        );
        assert!((p - 1361.0 * 0.5 * 0.25).abs() < 1e-6);
        // Turned to face east, both wings lean north/south: cos i = cos 60° · sin 30° = 0.25.
        let (a, _) = wing_power(&j.rover, &sun(90.0, 30.0), 90.0, 0.0, 0.0);
        let expect = (60f64.to_radians().cos() * 30f64.to_radians().sin())
            .acos()
            .to_degrees();
        assert!(a.iter().all(|x| (x - expect).abs() < 1e-6), "{a:?}");
        // Rolling 10° right-side-down tilts the right wing 10° further from an eastern sun
        // at 30° (it now leans 70° from the vertical, so i = 10°).
        let (a, _) = wing_power(&j.rover, &sun(90.0, 30.0), 0.0, 0.0, 10.0);
        assert!((a[1] - 10.0).abs() < 1e-6, "{a:?}");
    }

    fn fixed_sun_job(el: f64) -> Job {
        let mut j = job();
        let t0 = Utc::parse("2019-12-23T00:00Z").unwrap();
        j.sun_forecast = vec![
            SunSample {
                time: t0,
                azimuth_deg: 90.0,
                elevation_deg: el,
            },
            SunSample {
                time: t0.plus(30.0 * 86_400.0),
                azimuth_deg: 90.0,
                elevation_deg: el,
            },
        ];
        j
    }

    #[test]
    fn charge_time_by_hand() {
        // Flat wings, sun at 30°: 170.125 W; charge mode uses 20 W: net 150.125 W.
        // From 50 % to 80 % of 720 Wh is 216 Wh: 216 / 150.125 h = 5179.683... s.
        let j = fixed_sun_job(30.0);
        let r = request("charge_time", &[("target", Value::Float(80.0))]);
        let out = ChargeTime.call(&j, &r).unwrap();
        let d = out["duration"].as_f64().unwrap();
        assert!((d - 216.0 / 150.125 * 3600.0).abs() < 1e-6, "{d}");
        assert_eq!(out["energy"], Value::Float(30.0));
        // No sun: an error, not an endless charge.
        let dark = fixed_sun_job(-5.0);
        assert!(matches!(
            ChargeTime.call(&dark, &r),
            Err(ProcedureError::Failed { .. })
        ));
    }

    #[test]
    fn energy_balance_and_consumption_by_hand() {
        // Drive mode: 100 W against 170.125 W of sun: +70.125 W for 1 h = 70.125 Wh of 720.
        let j = fixed_sun_job(30.0);
        let r = request(
            "energy_balance",
            &[
                ("duration", Value::Float(3600.0)),
                ("mode", Value::Str("drive".into())),
            ],
        );
        let e = EnergyBalance.call(&j, &r).unwrap()["energy"]
            .as_f64()
            .unwrap();
        assert!((e - 70.125 / 720.0 * 100.0).abs() < 1e-9, "{e}");
        let c = request("consumption", &[("mode", Value::Str("idle".into()))]);
        assert_eq!(
            Consumption.call(&j, &c).unwrap()["power_w"],
            Value::Float(40.0)
        );
        let bad = request("consumption", &[("mode", Value::Str("warp".into()))]);
        assert!(Consumption.call(&j, &bad).is_err());
    }

    /// On a DEM the rover stands as the ground lies: on a slope falling away from the Sun
    /// (east) its flat wings lean west, and the same hour of work costs more charge.
    #[test]
    fn a_slope_facing_away_from_the_sun_costs_charge() {
        let j = fixed_sun_job(30.0);
        // Ground rising 15° to the east, so it faces west, away from the morning Sun.
        let rise = 15f64.to_radians().tan();
        let dem =
            ::terrain::Dem::from_fn(40, 40, 0.25, -5.0, 5.0, |x, _| (rise * x) as f32).unwrap();
        let model =
            ::terrain::TerrainModel::new(dem, None, ::terrain::RoverLimits::default()).unwrap();
        let (pitch, roll) = crate::terrain::attitude(&model, 0.0, 0.0, 0.0).unwrap();
        // Heading north: the right (east) side is up.
        assert!(
            pitch.abs() < 1e-6 && (roll + 15.0).abs() < 0.1,
            "{pitch} {roll}"
        );
        let flat = request("energy_balance", &[]).state;
        let mut sloped = flat.clone();
        (sloped.pitch_deg, sloped.roll_deg) = (pitch, roll);
        let on_flat = energy_balance(&j, &flat, "idle", 3600.0).unwrap();
        let on_slope = energy_balance(&j, &sloped, "idle", 3600.0).unwrap();
        assert!(on_slope < on_flat - 1.0, "{on_slope} vs {on_flat}");
    }
}
