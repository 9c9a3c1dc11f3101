//! Path planning over DEMs generated here, written as GeoTIFF and decoded again.
#![allow(clippy::unwrap_used)]

mod common;

use common::{
    Checker, dem_via_tiff, flat_length, hazards_via_tiff, limits, min_distance_to, model, search,
    straight,
};
use terrain::{Blocker, NoPathReason, plan_path};

#[test]
fn flat_plane_gives_a_straight_line() {
    let dem = dem_via_tiff(100, 100, 1.0, 0.0, 100.0, |_, _| 5.0);
    let lim = limits(20.0, 1.5);
    let m = model(dem.clone(), None, lim);
    let path = plan_path(&m, (10.3, 50.2), (90.7, 38.9), &search()).unwrap();
    let d = straight(&path);
    assert!(path.length_m >= d - 1e-9, "{} < {d}", path.length_m);
    assert!(path.length_m <= d * 1.01, "{} vs {d}", path.length_m);
    assert!(path.max_slope_deg < 0.01);
    assert_eq!(path.points[0].z, 5.0);
    assert!(path.climb_m.abs() < 1e-9);
    Checker {
        dem: &dem,
        hazards: None,
        limits: lim,
    }
    .check(&path);
}

/// South flat, a ramp of `deg` across the whole width (y from 40 to 80), north flat.
fn ramp(deg: f64) -> terrain::Dem {
    let t = deg.to_radians().tan();
    dem_via_tiff(60, 120, 1.0, 0.0, 120.0, move |_, y| {
        ((y.clamp(40.0, 80.0) - 40.0) * t) as f32
    })
}

#[test]
fn tilted_plane_under_the_limit_is_crossed() {
    let dem = ramp(15.0);
    let lim = limits(20.0, 1.5);
    let m = model(dem.clone(), None, lim);
    let path = plan_path(&m, (30.0, 10.0), (30.0, 110.0), &search()).unwrap();
    assert!(
        path.max_slope_deg > 14.0 && path.max_slope_deg <= 20.0,
        "{}",
        path.max_slope_deg
    );
    assert!(
        path.pitch_deg[1] > 14.0,
        "heading north climbs nose-up: {:?}",
        path.pitch_deg
    );
    assert!(path.climb_m > 40.0 * 15f64.to_radians().tan() - 0.1);
    assert!(path.length_m >= straight(&path));
    Checker {
        dem: &dem,
        hazards: None,
        limits: lim,
    }
    .check(&path);
}

#[test]
fn tilted_plane_over_the_limit_blocks_with_slopes() {
    let m = model(ramp(25.0), None, limits(20.0, 1.5));
    let err = plan_path(&m, (30.0, 10.0), (30.0, 110.0), &search()).unwrap_err();
    assert_eq!(err.reason, NoPathReason::Enclosed(Blocker::Slope), "{err}");
    assert!(err.to_string().contains("slopes over 20°"), "{err}");
}

/// A bowl: wall of `deg` from r = 30 in to r = 20, flat floor inside.
fn crater(deg: f64) -> terrain::Dem {
    let t = deg.to_radians().tan();
    dem_via_tiff(200, 200, 1.0, 0.0, 200.0, move |x, y| {
        let r = (x - 100.0).hypot(y - 100.0);
        (-(30.0 - r.clamp(20.0, 30.0)) * t) as f32
    })
}

#[test]
fn steep_crater_is_driven_around() {
    let dem = crater(35.0);
    let lim = limits(20.0, 1.5);
    let m = model(dem.clone(), None, lim);
    let path = plan_path(&m, (20.0, 100.0), (180.0, 100.0), &search()).unwrap();
    let closest = min_distance_to(&path, 100.0, 100.0);
    assert!(
        closest >= 28.0,
        "path enters the crater: {closest} m from its centre"
    );
    assert!(flat_length(&path) > 170.0);
    Checker {
        dem: &dem,
        hazards: None,
        limits: lim,
    }
    .check(&path);
}

#[test]
fn gentle_crater_is_driven_across() {
    let dem = crater(8.0);
    let lim = limits(20.0, 1.5);
    let m = model(dem.clone(), None, lim);
    let path = plan_path(&m, (20.0, 100.0), (180.0, 100.0), &search()).unwrap();
    let closest = min_distance_to(&path, 100.0, 100.0);
    assert!(
        closest < 10.0,
        "path goes around: {closest} m from the centre"
    );
    assert!(path.climb_m > 1.0 && path.length_m > 160.0);
    assert!(
        path.pitch_deg[0] < -7.0 && path.pitch_deg[1] > 7.0,
        "{:?}",
        path.pitch_deg
    );
    Checker {
        dem: &dem,
        hazards: None,
        limits: lim,
    }
    .check(&path);
}

/// A deterministic scatter of 1 m × 1 m boulders on a 0.25 m hazard grid, clear near x < 8
/// and x > 67.
fn boulders() -> terrain::HazardMask {
    let mut seeds = Vec::new();
    let mut s: u64 = 0x2545_f491_4f6c_dd1d;
    for _ in 0..180 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let x = 8.0 + (s % 5900) as f64 / 100.0;
        let y = ((s >> 20) % 7500) as f64 / 100.0;
        seeds.push((x, y));
    }
    hazards_via_tiff(300, 300, 0.25, 0.0, 75.0, move |x, y| {
        seeds
            .iter()
            .any(|&(bx, by)| (x - bx).abs() < 0.5 && (y - by).abs() < 0.5)
    })
}

#[test]
fn boulder_field_is_avoided_with_inflation() {
    let dem = dem_via_tiff(150, 150, 0.5, 0.0, 75.0, |x, y| {
        (0.02 * x + 0.01 * y) as f32
    });
    let mask = boulders();
    let lim = limits(20.0, 0.75);
    let m = model(dem.clone(), Some(&mask), lim);
    let path = plan_path(&m, (3.0, 37.0), (72.0, 30.0), &search()).unwrap();
    assert!(path.length_m >= straight(&path));
    Checker {
        dem: &dem,
        hazards: Some(&mask),
        limits: lim,
    }
    .check(&path);
    // Hazards are in the model, on the DEM grid: the straight line itself is blocked.
    assert!(
        m.hazards()
            .is_some_and(|h| h.iter().filter(|&&b| b).count() > 500)
    );
}

#[test]
fn target_walled_in_by_cliffs_reports_enclosure() {
    // A 6 m high ring wall (15 m ≤ r ≤ 20 m) around the goal at (80, 60).
    let dem = dem_via_tiff(120, 120, 1.0, 0.0, 120.0, |x, y| {
        let r = (x - 80.0).hypot(y - 60.0);
        if (15.0..=20.0).contains(&r) { 6.0 } else { 0.0 }
    });
    let m = model(dem, None, limits(20.0, 1.5));
    let err = plan_path(&m, (10.0, 60.0), (80.0, 60.0), &search())
        .unwrap_err()
        .labelled("S2", "target");
    assert_eq!(err.reason, NoPathReason::Enclosed(Blocker::Slope));
    let text = err.to_string();
    assert!(
        text.starts_with("no traversable path from S2 to target: enclosed by slopes over 20°"),
        "{text}"
    );
    let near = err.nearest.unwrap();
    assert!(near.distance_m > 19.0, "{near:?}");
    assert!(text.contains("m short"), "{text}");
}

#[test]
fn blocked_endpoints_are_named() {
    let dem = dem_via_tiff(50, 50, 1.0, 0.0, 50.0, |x, _| {
        if x > 40.0 { f32::NAN } else { 0.0 }
    });
    let m = model(dem, None, limits(20.0, 1.0));
    let err = plan_path(&m, (-5.0, 20.0), (20.0, 20.0), &search()).unwrap_err();
    assert_eq!(err.reason, NoPathReason::StartBlocked(Blocker::OutsideDem));
    let err = plan_path(&m, (10.0, 20.0), (45.0, 20.0), &search()).unwrap_err();
    assert_eq!(
        err.reason,
        NoPathReason::GoalBlocked(Blocker::UnknownGround)
    );
    assert!(
        err.to_string()
            .contains("goal itself is not traversable (unknown ground"),
        "{err}"
    );
}

#[test]
fn expansion_limit_is_a_reason_not_a_crash() {
    let m = model(
        dem_via_tiff(100, 100, 1.0, 0.0, 100.0, |_, _| 0.0),
        None,
        limits(20.0, 1.0),
    );
    let lim = terrain::SearchLimits { max_expansions: 10 };
    let err = plan_path(&m, (5.0, 5.0), (95.0, 95.0), &lim).unwrap_err();
    assert_eq!(err.reason, NoPathReason::ExpansionLimit(11));
    assert!(err.nearest.is_some_and(|n| n.distance_m > 0.0));
}

#[test]
fn attitude_signs_follow_the_documented_convention() {
    // Ground rises 10 % to the north.
    let m = model(
        dem_via_tiff(40, 40, 1.0, 0.0, 40.0, |_, y| (0.1 * y) as f32),
        None,
        limits(20.0, 1.5),
    );
    let north = m.attitude_at(20.0, 20.0, 0.0).unwrap();
    assert!((north.pitch_deg - 0.1f64.atan().to_degrees()).abs() < 1e-4);
    assert!(north.roll_deg.abs() < 1e-4);
    // Heading east, the right side faces south, downhill: positive roll.
    let east = m
        .attitude_at(20.0, 20.0, std::f64::consts::FRAC_PI_2)
        .unwrap();
    assert!(east.pitch_deg.abs() < 1e-4);
    assert!((east.roll_deg - 0.1f64.atan().to_degrees()).abs() < 1e-4);
    assert!(north.normal[1] < 0.0 && north.normal[2] > 0.9);
    assert!(m.attitude_at(-1.0, 20.0, 0.0).is_none());
}

#[test]
fn same_cell_start_and_goal() {
    let m = model(
        dem_via_tiff(20, 20, 1.0, 0.0, 20.0, |_, _| 0.0),
        None,
        limits(20.0, 1.0),
    );
    let path = plan_path(&m, (10.2, 10.2), (10.7, 10.6), &search()).unwrap();
    assert_eq!(path.points.len(), 2);
}

#[test]
#[should_panic(expected = "path crosses bad ground")]
fn checker_rejects_a_straight_line_through_the_steep_crater() {
    let dem = crater(35.0);
    let p = |x: f64| terrain::Point3 {
        x,
        y: 100.0,
        z: 0.0,
    };
    let path = terrain::TerrainPath {
        points: vec![p(20.0), p(180.0)],
        length_m: 160.0,
        climb_m: 0.0,
        max_slope_deg: 0.0,
        pitch_deg: [0.0, 0.0],
        roll_deg: [0.0, 0.0],
        mean_pitch_deg: 0.0,
        mean_roll_deg: 0.0,
        expansions: 0,
    };
    Checker {
        dem: &dem,
        hazards: None,
        limits: limits(20.0, 1.5),
    }
    .check(&path);
}

#[test]
fn boulder_path_is_not_the_straight_line() {
    let dem = dem_via_tiff(150, 150, 0.5, 0.0, 75.0, |_, _| 0.0);
    let mask = boulders();
    let m = model(dem, Some(&mask), limits(20.0, 0.75));
    let path = plan_path(&m, (3.0, 37.0), (72.0, 30.0), &search()).unwrap();
    assert!(path.points.len() > 3, "{} points", path.points.len());
}
