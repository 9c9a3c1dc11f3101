//! Timing of one path over a generated 2000 × 2000 DEM (0.5 m cells, 1 km square) with
//! rolling ground, craters and a boulder field; start and goal 1000 cells apart.
//!
//! `cargo bench -p terrain --bench path` prints the median of N runs of: building the
//! model (hazard resampling, cache allocation), planning on the fresh model (cold cache),
//! and planning again on it (warm cache).

use std::time::{Duration, Instant};

use terrain::{Dem, HazardMask, RoverLimits, SearchLimits, TerrainModel, plan_path};

const N: usize = 2000;
const RES: f64 = 0.5;
const RUNS: usize = 9;

/// Craters: centre x, centre y, radius (m); walls of ~35° over the outer 40 % of the radius.
const CRATERS: [(f64, f64, f64); 6] = [
    (500.0, 500.0, 60.0),
    (420.0, 560.0, 25.0),
    (600.0, 430.0, 30.0),
    (700.0, 540.0, 40.0),
    (330.0, 470.0, 20.0),
    (560.0, 610.0, 35.0),
];

fn elevation(x: f64, y: f64) -> f32 {
    let rolling = 0.6 * (x / 37.0).sin() * (y / 53.0).cos() + 0.3 * ((x + y) / 17.0).sin();
    let mut z = rolling;
    for (cx, cy, r) in CRATERS {
        let d = (x - cx).hypot(y - cy);
        let wall = 0.4 * r;
        if d < r {
            z -= (r - d).min(wall) * 35f64.to_radians().tan();
        }
    }
    z as f32
}

fn boulders() -> Vec<(f64, f64)> {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..4000)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (
                200.0 + (s % 60_000) as f64 / 100.0,
                300.0 + ((s >> 24) % 40_000) as f64 / 100.0,
            )
        })
        .collect()
}

fn median(mut v: Vec<Duration>) -> f64 {
    v.sort();
    v[v.len() / 2].as_secs_f64() * 1e3
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dem = Dem::from_fn(N, N, RES, 0.0, N as f64 * RES, elevation)?;
    let rocks = boulders();
    let mut grid = vec![false; N * N];
    for (bx, by) in rocks {
        if let Some((c, r)) = dem.cell_at(bx, by) {
            grid[r * N + c] = true;
        }
    }
    let mask = HazardMask::new(*dem.georef(), N, N, grid)?;
    let limits = RoverLimits {
        max_slope_deg: 20.0,
        max_step_m: 0.3,
        footprint_radius_m: 1.0,
        max_roughness_m: Some(0.15),
        ..RoverLimits::default()
    };
    let (start, goal) = ((250.0, 500.0), (750.0, 500.0));
    let search = SearchLimits::default();
    let (mut build, mut cold, mut warm) = (Vec::new(), Vec::new(), Vec::new());
    let mut summary = String::new();
    for _ in 0..RUNS {
        let t0 = Instant::now();
        let model = TerrainModel::new(dem.clone(), Some(&mask), limits)?;
        let t1 = Instant::now();
        let path = plan_path(&model, start, goal, &search)?;
        let t2 = Instant::now();
        plan_path(&model, start, goal, &search)?;
        let t3 = Instant::now();
        build.push(t1 - t0);
        cold.push(t2 - t1);
        warm.push(t3 - t2);
        summary = format!(
            "{} points, {:.1} m (straight 500 m), climb {:.1} m, max slope {:.1}°, {} expansions",
            path.points.len(),
            path.length_m,
            path.climb_m,
            path.max_slope_deg,
            path.expansions
        );
    }
    println!("terrain path bench: {N} × {N} DEM at {RES} m, start→goal 1000 cells, {RUNS} runs");
    println!("  path: {summary}");
    println!(
        "  model build (clone DEM + resample hazards + cache): median {:.1} ms",
        median(build)
    );
    println!(
        "  plan_path, cold cache:                                median {:.1} ms",
        median(cold)
    );
    println!(
        "  plan_path, warm cache:                                median {:.1} ms",
        median(warm)
    );
    Ok(())
}
