//! The analytic sun model against JPL DE421 (`tests/data/sun_de421.csv`, generated once by
//! `tests/data/sun_de421.py` with the PyPI packages `de421` and `jplephem`).

#![allow(clippy::unwrap_used)]

use hpom::procedure::sun::{horizontal, subsolar_point};
use hpom::time::Utc;

const SITE: (f64, f64) = (177.59, -45.46);

fn rows() -> Vec<(Utc, f64, f64, f64, f64)> {
    let text = include_str!("data/sun_de421.csv");
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            (Utc::parse(f[0]).unwrap(), n(1), n(2), n(3), n(4))
        })
        .collect()
}

fn angle_diff(a: f64, b: f64) -> f64 {
    ((a - b + 540.0).rem_euclid(360.0) - 180.0).abs()
}

#[test]
fn sun_model_matches_de421() {
    let rows = rows();
    assert!(rows.len() > 300);
    let (mut worst_el, mut worst_az, mut worst_sub) = (0.0f64, 0.0f64, 0.0f64);
    for (t, lon0, lat0, az, el) in rows {
        let (l, b, _) = subsolar_point(t);
        let (e, a) = horizontal(l, b, SITE.0, SITE.1);
        worst_sub = worst_sub.max(angle_diff(l, lon0)).max((b - lat0).abs());
        worst_el = worst_el.max((e - el).abs());
        if el > -80.0 {
            worst_az = worst_az.max(angle_diff(a, az));
        }
    }
    eprintln!("worst: subsolar {worst_sub:.4}°, elevation {worst_el:.4}°, azimuth {worst_az:.4}°");
    assert!(worst_sub < 0.04, "subsolar point off by {worst_sub}°");
    assert!(worst_el < 0.04, "elevation off by {worst_el}°");
    assert!(worst_az < 0.04, "azimuth off by {worst_az}°");
}
