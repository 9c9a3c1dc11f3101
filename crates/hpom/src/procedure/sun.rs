//! The sun at the landing site: an analytic model of the selenographic subsolar point, or a
//! forecast table given with the job, interpolated.
//!
//! The model follows Meeus, *Astronomical Algorithms* (ch. 25, 47, 53); times are UTC turned
//! into TT with the leap-second table ([`Utc::tt_jd`]). Against JPL's DE421 the test
//! `sun_model_matches_de421` holds elevation, azimuth and the subsolar point below 0.04°.
//! Azimuths are degrees from north through east (`azimuth_south_deg` gives the paper's
//! convention).
//!
//! Design: docs/design/expansion-and-procedures.md (the model and its measured error)

use super::{Job, Outputs, Procedure, ProcedureError, ProcedureRequest, outputs};
use crate::time::Utc;
use crate::value::Value;

/// The Sun as seen from a place on the Moon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunPosition {
    /// Azimuth, degrees from north through east, `[0, 360)`.
    pub azimuth_deg: f64,
    /// Elevation above the horizon, degrees.
    pub elevation_deg: f64,
    /// Distance Sun–Moon in astronomical units (1 for a forecast table).
    pub distance_au: f64,
}

/// The selenographic coordinates of the subsolar point (degrees; longitude east in
/// `(-180, 180]`) and the Sun's distance in AU.
pub fn subsolar_point(t: Utc) -> (f64, f64, f64) {
    // The last instant asked on this thread, and its answer. Expansion asks for each
    // instruction's start and end, and an instruction starts when the one before ended: of
    // the 677 instants a CE-4 session asks for, 302 are the one asked just before.
    type Point = (f64, f64, f64);
    thread_local! {
        static LAST: std::cell::Cell<Option<(u64, Point)>> = const { std::cell::Cell::new(None) };
    }
    let key = t.0.to_bits();
    if let Some((k, point)) = LAST.get()
        && k == key
    {
        return point;
    }
    let point = compute_subsolar_point(t);
    LAST.set(Some((key, point)));
    point
}

/// [`subsolar_point`], computed.
fn compute_subsolar_point(t: Utc) -> (f64, f64, f64) {
    let jde = t.tt_jd();
    let tc = (jde - 2_451_545.0) / 36_525.0;
    let (t2, t3, t4) = (tc * tc, tc * tc * tc, tc * tc * tc * tc);
    let norm = |x: f64| x.rem_euclid(360.0);
    // Moon's mean elements (Meeus 47.1–47.7).
    let lp = norm(
        218.316_447_7 + 481_267.881_234_21 * tc - 0.001_578_6 * t2 + t3 / 538_841.0
            - t4 / 65_194_000.0,
    );
    let d = norm(
        297.850_192_1 + 445_267.111_403_4 * tc - 0.001_881_9 * t2 + t3 / 545_868.0
            - t4 / 113_065_000.0,
    );
    let m = norm(357.529_109_2 + 35_999.050_290_9 * tc - 0.000_153_6 * t2 + t3 / 24_490_000.0);
    let mp = norm(
        134.963_396_4 + 477_198.867_505_5 * tc + 0.008_741_4 * t2 + t3 / 69_699.0
            - t4 / 14_712_000.0,
    );
    let f = norm(
        93.272_095_0 + 483_202.017_523_3 * tc - 0.003_653_9 * t2 - t3 / 3_526_000.0
            + t4 / 863_310_000.0,
    );
    let om = norm(
        125.044_547_9 - 1_934.136_289_1 * tc + 0.002_075_4 * t2 + t3 / 467_441.0
            - t4 / 60_616_000.0,
    );
    let e = 1.0 - 0.002_516 * tc - 0.000_007_4 * t2;
    let (lam, beta, dist_km) = moon_geocentric(tc, lp, d, m, mp, f, e);

    // The Sun (Meeus ch. 25): geometric longitude and distance.
    let l0 = norm(280.466_46 + 36_000.769_83 * tc + 0.000_303_2 * t2);
    let ms = norm(357.529_11 + 35_999.050_29 * tc - 0.000_153_7 * t2);
    let ecc = 0.016_708_634 - 0.000_042_037 * tc - 0.000_000_126_7 * t2;
    let msr = ms.to_radians();
    let c = (1.914_602 - 0.004_817 * tc - 0.000_014 * t2) * msr.sin()
        + (0.019_993 - 0.000_101 * tc) * (2.0 * msr).sin()
        + 0.000_289 * (3.0 * msr).sin();
    let sun_lon = norm(l0 + c);
    let nu = (ms + c).to_radians();
    let r_au = 1.000_001_018 * (1.0 - ecc * ecc) / (1.0 + ecc * nu.cos());
    let r_km = r_au * 149_597_870.7;

    // Heliocentric direction of the Moon (Meeus ch. 53).
    let ratio = dist_km / r_km;
    let lam_h = sun_lon
        + 180.0
        + ratio.to_degrees() * beta.to_radians().cos() * (sun_lon - lam).to_radians().sin();
    let beta_h = ratio * beta;
    let r_sun_moon_au = (r_km
        + dist_km * beta.to_radians().cos() * (sun_lon - lam).to_radians().cos())
        / 149_597_870.7;

    // Optical part (Cassini's laws).
    let i = 1.542_42_f64.to_radians();
    let w = (lam_h - om).to_radians();
    let bh = beta_h.to_radians();
    let a = (w.sin() * bh.cos() * i.cos() - bh.sin() * i.sin()).atan2(w.cos() * bh.cos());
    let l_opt = a.to_degrees() - f;
    let b_opt = (-w.sin() * bh.cos() * i.sin() - bh.sin() * i.cos())
        .asin()
        .to_degrees();

    // Physical librations (Meeus 53.2).
    let k1 = (119.75 + 131.849 * tc).to_radians();
    let k2 = (72.56 + 20.186 * tc).to_radians();
    let (mr, mpr, fr, dr, omr) = (
        m.to_radians(),
        mp.to_radians(),
        f.to_radians(),
        d.to_radians(),
        om.to_radians(),
    );
    let rho = -0.027_52 * mpr.cos() - 0.022_45 * fr.sin() + 0.006_84 * (mpr - 2.0 * fr).cos()
        - 0.002_93 * (2.0 * fr).cos()
        - 0.000_85 * (2.0 * fr - 2.0 * dr).cos()
        - 0.000_54 * (mpr - 2.0 * dr).cos()
        - 0.000_20 * (mpr + fr).sin()
        - 0.000_20 * (mpr + 2.0 * fr).cos()
        - 0.000_20 * (mpr - fr).cos()
        + 0.000_14 * (mpr + 2.0 * fr - 2.0 * dr).cos();
    let sigma = -0.028_16 * mpr.sin() + 0.022_44 * fr.cos()
        - 0.006_82 * (mpr - 2.0 * fr).sin()
        - 0.002_79 * (2.0 * fr).sin()
        - 0.000_83 * (2.0 * fr - 2.0 * dr).sin()
        + 0.000_69 * (mpr - 2.0 * dr).sin()
        + 0.000_40 * (mpr + fr).cos()
        - 0.000_25 * (2.0 * mpr).sin()
        - 0.000_23 * (mpr + 2.0 * fr).sin()
        + 0.000_20 * (mpr - fr).cos()
        + 0.000_19 * (mpr - fr).sin()
        + 0.000_13 * (mpr + 2.0 * fr - 2.0 * dr).sin()
        - 0.000_10 * (mpr - 3.0 * fr).cos();
    let tau = 0.025_20 * e * mr.sin() + 0.004_73 * (2.0 * mpr - 2.0 * fr).sin()
        - 0.004_67 * mpr.sin()
        + 0.003_96 * k1.sin()
        + 0.002_76 * (2.0 * mpr - 2.0 * dr).sin()
        + 0.001_96 * omr.sin()
        - 0.001_83 * (mpr - fr).cos()
        + 0.001_15 * (mpr - 2.0 * dr).sin()
        - 0.000_96 * (mpr - dr).sin()
        + 0.000_46 * (2.0 * fr - 2.0 * dr).sin()
        - 0.000_39 * (mpr - fr).sin()
        - 0.000_32 * (mpr - mr - dr).sin()
        + 0.000_27 * (2.0 * mpr - mr - 2.0 * dr).sin()
        + 0.000_23 * k2.sin()
        - 0.000_14 * (2.0 * dr).sin()
        + 0.000_14 * (2.0 * mpr - 2.0 * fr).cos()
        - 0.000_12 * (mpr - 2.0 * fr).sin()
        - 0.000_12 * (2.0 * mpr).sin()
        + 0.000_11 * (2.0 * mpr - 2.0 * mr - 2.0 * dr).sin();
    let l_phys = -tau + (rho * a.cos() + sigma * a.sin()) * b_opt.to_radians().tan();
    let b_phys = sigma * a.cos() - rho * a.sin();
    let lon = (l_opt + l_phys + 180.0).rem_euclid(360.0) - 180.0;
    (lon, b_opt + b_phys, r_sun_moon_au)
}

/// The Moon's geocentric ecliptic longitude and latitude (degrees) and distance (km) from
/// the largest terms of Meeus's tables 47.A and 47.B.
fn moon_geocentric(tc: f64, lp: f64, d: f64, m: f64, mp: f64, f: f64, e: f64) -> (f64, f64, f64) {
    // (D, M, M', F, Σl [1e-6 deg], Σr [m])
    const LR: [(f64, f64, f64, f64, f64, f64); 20] = [
        (0.0, 0.0, 1.0, 0.0, 6_288_774.0, -20_905_355.0),
        (2.0, 0.0, -1.0, 0.0, 1_274_027.0, -3_699_111.0),
        (2.0, 0.0, 0.0, 0.0, 658_314.0, -2_955_968.0),
        (0.0, 0.0, 2.0, 0.0, 213_618.0, -569_925.0),
        (0.0, 1.0, 0.0, 0.0, -185_116.0, 48_888.0),
        (0.0, 0.0, 0.0, 2.0, -114_332.0, -3_149.0),
        (2.0, 0.0, -2.0, 0.0, 58_793.0, 246_158.0),
        (2.0, -1.0, -1.0, 0.0, 57_066.0, -152_138.0),
        (2.0, 0.0, 1.0, 0.0, 53_322.0, -170_733.0),
        (2.0, -1.0, 0.0, 0.0, 45_758.0, -204_586.0),
        (0.0, 1.0, -1.0, 0.0, -40_923.0, -129_620.0),
        (1.0, 0.0, 0.0, 0.0, -34_720.0, 108_743.0),
        (0.0, 1.0, 1.0, 0.0, -30_383.0, 104_755.0),
        (2.0, 0.0, 0.0, -2.0, 15_327.0, 10_321.0),
        (0.0, 0.0, 1.0, 2.0, -12_528.0, 0.0),
        (0.0, 0.0, 1.0, -2.0, 10_980.0, 79_661.0),
        (4.0, 0.0, -1.0, 0.0, 10_675.0, -34_782.0),
        (0.0, 0.0, 3.0, 0.0, 10_034.0, -23_210.0),
        (4.0, 0.0, -2.0, 0.0, 8_548.0, -21_636.0),
        (2.0, 1.0, -1.0, 0.0, -7_888.0, 24_208.0),
    ];
    // (D, M, M', F, Σb [1e-6 deg])
    const B: [(f64, f64, f64, f64, f64); 10] = [
        (0.0, 0.0, 0.0, 1.0, 5_128_122.0),
        (0.0, 0.0, 1.0, 1.0, 280_602.0),
        (0.0, 0.0, 1.0, -1.0, 277_693.0),
        (2.0, 0.0, 0.0, -1.0, 173_237.0),
        (2.0, 0.0, -1.0, 1.0, 55_413.0),
        (2.0, 0.0, -1.0, -1.0, 46_271.0),
        (2.0, 0.0, 0.0, 1.0, 32_573.0),
        (0.0, 0.0, 2.0, 1.0, 17_198.0),
        (2.0, 0.0, 1.0, -1.0, 9_266.0),
        (0.0, 0.0, 2.0, -1.0, 8_822.0),
    ];
    let ecc = |mm: f64| match mm.abs() as i32 {
        1 => e,
        2 => e * e,
        _ => 1.0,
    };
    let (mut sl, mut sr, mut sb) = (0.0, 0.0, 0.0);
    for (cd, cm, cmp, cf, l, r) in LR {
        let arg = (cd * d + cm * m + cmp * mp + cf * f).to_radians();
        sl += l * ecc(cm) * arg.sin();
        sr += r * ecc(cm) * arg.cos();
    }
    for (cd, cm, cmp, cf, b) in B {
        let arg = (cd * d + cm * m + cmp * mp + cf * f).to_radians();
        sb += b * ecc(cm) * arg.sin();
    }
    let a1 = (119.75 + 131.849 * tc).to_radians();
    let a3 = (313.45 + 481_266.484 * tc).to_radians();
    sl += 3958.0 * a1.sin() + 1962.0 * (lp - f).to_radians().sin();
    sb += -2235.0 * lp.to_radians().sin() + 382.0 * a3.sin();
    (lp + sl / 1e6, sb / 1e6, 385_000.56 + sr / 1000.0)
}

/// Elevation and azimuth (degrees) of a direction with selenographic coordinates
/// `(lon0, lat0)` seen from `(lon, lat)`.
pub fn horizontal(lon0: f64, lat0: f64, lon: f64, lat: f64) -> (f64, f64) {
    let (l0, b0, lo, la) = (
        lon0.to_radians(),
        lat0.to_radians(),
        lon.to_radians(),
        lat.to_radians(),
    );
    let s = [b0.cos() * l0.cos(), b0.cos() * l0.sin(), b0.sin()];
    let up = [la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin()];
    let east = [-lo.sin(), lo.cos(), 0.0];
    let north = [-la.sin() * lo.cos(), -la.sin() * lo.sin(), la.cos()];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let el = dot(s, up).clamp(-1.0, 1.0).asin().to_degrees();
    let az = dot(s, east)
        .atan2(dot(s, north))
        .to_degrees()
        .rem_euclid(360.0);
    (el, az)
}

/// The Sun at the job's site at `t`: interpolated from the job's forecast when it has one,
/// otherwise from the analytic model.
pub fn sun_at(job: &Job, t: Utc) -> Result<SunPosition, String> {
    if job.sun_forecast.is_empty() {
        let (lon0, lat0, r) = subsolar_point(t);
        let (el, az) = horizontal(lon0, lat0, job.site.longitude_deg, job.site.latitude_deg);
        return Ok(SunPosition {
            azimuth_deg: az,
            elevation_deg: el,
            distance_au: r,
        });
    }
    let f = &job.sun_forecast;
    let first = f[0].time;
    let last = f[f.len() - 1].time;
    if t.0 < first.0 - 1e-6 || t.0 > last.0 + 1e-6 {
        return Err(format!(
            "{} is outside the sun forecast ({} to {})",
            t.to_iso(),
            first.to_iso(),
            last.to_iso()
        ));
    }
    let k = f
        .partition_point(|s| s.time.0 <= t.0)
        .clamp(1, f.len().max(2) - 1);
    let (a, b) = if f.len() == 1 {
        (&f[0], &f[0])
    } else {
        (&f[k - 1], &f[k])
    };
    let span = b.time.0 - a.time.0;
    let w = if span > 0.0 {
        ((t.0 - a.time.0) / span).clamp(0.0, 1.0)
    } else {
        0.0
    };
    // Interpolate the azimuth the short way round.
    let daz = (b.azimuth_deg - a.azimuth_deg + 540.0).rem_euclid(360.0) - 180.0;
    Ok(SunPosition {
        azimuth_deg: (a.azimuth_deg + w * daz).rem_euclid(360.0),
        elevation_deg: a.elevation_deg + w * (b.elevation_deg - a.elevation_deg),
        distance_au: 1.0,
    })
}

/// `sun`: azimuth and elevation at the site at the request's time plus `offset_s`.
pub struct SunProcedure;

impl Procedure for SunProcedure {
    fn name(&self) -> &str {
        "sun"
    }

    fn outputs(&self) -> Vec<String> {
        [
            "azimuth_deg",
            "elevation_deg",
            "azimuth_south_deg",
            "distance_au",
        ]
        .map(String::from)
        .to_vec()
    }

    fn call(&self, job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let offset = req.number_or("offset_s", 0.0)?;
        let s = sun_at(job, req.state.time.plus(offset)).map_err(|m| req.failed(m))?;
        let south = (180.0 - s.azimuth_deg + 540.0).rem_euclid(360.0) - 180.0;
        Ok(outputs([
            ("azimuth_deg", Value::Float(s.azimuth_deg)),
            ("elevation_deg", Value::Float(s.elevation_deg)),
            ("azimuth_south_deg", Value::Float(south)),
            ("distance_au", Value::Float(s.distance_au)),
        ]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::SunSample;

    #[test]
    fn horizontal_coordinates_by_hand() {
        // Subsolar point at the site: the Sun is at the zenith.
        let (el, _) = horizontal(177.59, -45.46, 177.59, -45.46);
        assert!((el - 90.0).abs() < 1e-9);
        // Subsolar point on the equator on the site's meridian: the Sun is due north, 90° −
        // 45.46° high.
        let (el, az) = horizontal(177.59, 0.0, 177.59, -45.46);
        assert!((el - 44.54).abs() < 1e-9 && az.abs() < 1e-9, "{el} {az}");
        // 90° east of the site on the equator: on the eastern horizon.
        let (el, az) = horizontal(-92.41, 0.0, 177.59, -45.46);
        assert!(el.abs() < 1e-9 && (az - 90.0).abs() < 1e-9, "{el} {az}");
    }

    #[test]
    fn forecast_tables_are_interpolated() {
        let mut job = crate::procedure::tests::job();
        let t0 = Utc::parse("2019-12-24T00:00Z").unwrap();
        job.sun_forecast = vec![
            SunSample {
                time: t0,
                azimuth_deg: 350.0,
                elevation_deg: 20.0,
            },
            SunSample {
                time: t0.plus(3600.0),
                azimuth_deg: 10.0,
                elevation_deg: 22.0,
            },
        ];
        let s = sun_at(&job, t0.plus(900.0)).unwrap();
        assert!((s.azimuth_deg - 355.0).abs() < 1e-9, "{s:?}");
        assert!((s.elevation_deg - 20.5).abs() < 1e-9);
        assert!(sun_at(&job, t0.plus(7200.0)).is_err());
    }

    /// The memo of the last instant answers that instant only.
    #[test]
    fn the_last_instant_is_remembered_exactly() {
        let a = Utc(1_576_000_000.0);
        let b = Utc(a.0 + 1e-3);
        for t in [a, a, b, a, b, b] {
            assert_eq!(subsolar_point(t), compute_subsolar_point(t));
        }
        assert_ne!(subsolar_point(a), subsolar_point(b));
    }

    #[test]
    fn morning_sun_at_von_karman_in_december_2019() {
        // SPEC §5: 35–40° high and rising on 2019-12-23/24, in the east-north-east.
        let job = crate::procedure::tests::job();
        let a = sun_at(&job, Utc::parse("2019-12-23T22:31:50Z").unwrap()).unwrap();
        let b = sun_at(&job, Utc::parse("2019-12-24T12:57:44Z").unwrap()).unwrap();
        assert!(
            a.elevation_deg > 34.0 && b.elevation_deg < 40.0,
            "{a:?} {b:?}"
        );
        assert!(b.elevation_deg > a.elevation_deg);
        assert!(a.azimuth_deg > 30.0 && a.azimuth_deg < 60.0, "{a:?}");
    }
}
