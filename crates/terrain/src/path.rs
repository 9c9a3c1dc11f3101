//! The planned path and what the rover meets along it.

use crate::model::{TerrainModel, attitude};
use crate::traverse::supercover;

/// A point in the local frame: x east, y north, z elevation (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point3 {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Elevation, metres (bilinear from the DEM).
    pub z: f64,
}

/// A planned path: straight segments between `points`, each checked cell by cell.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainPath {
    /// Start, turning points, goal.
    pub points: Vec<Point3>,
    /// 3-D length, metres (segments sampled at most half a cell apart).
    pub length_m: f64,
    /// Sum of the positive elevation gains along the samples, metres.
    pub climb_m: f64,
    /// Largest footprint slope over the cells the segments cross, degrees.
    pub max_slope_deg: f64,
    /// `[min, max]` pitch over those cells for the segment's heading (positive nose-up).
    pub pitch_deg: [f64; 2],
    /// `[min, max]` roll over those cells (positive right side down).
    pub roll_deg: [f64; 2],
    /// Mean pitch over those cells, degrees.
    pub mean_pitch_deg: f64,
    /// Mean roll over those cells, degrees.
    pub mean_roll_deg: f64,
    /// Cells the A* expanded (a measure of the search's work).
    pub expansions: usize,
}

/// Elevation at a point, falling back to the containing cell (a path never leaves known
/// ground, so the fallback only guards the bilinear edge cases).
fn elevation(model: &TerrainModel, (x, y): (f64, f64)) -> f64 {
    let dem = model.dem();
    dem.elevation_at(x, y)
        .or_else(|| {
            dem.cell_at(x, y)
                .and_then(|c| dem.cell_elevation(c))
                .map(f64::from)
        })
        .unwrap_or(0.0)
}

/// Measures a polyline over the terrain (a path planned elsewhere, or again): its 3-D
/// length, climb, slopes and attitudes, as [`crate::plan_path`] reports them. The segments
/// are not checked against the limits.
pub fn measure(model: &TerrainModel, points: &[(f64, f64)]) -> TerrainPath {
    summarize(model, points, 0)
}

/// Measures a checked polyline: 3-D length, climb, slopes and attitudes.
pub(crate) fn summarize(
    model: &TerrainModel,
    points: &[(f64, f64)],
    expansions: usize,
) -> TerrainPath {
    let mut path = TerrainPath {
        points: points
            .iter()
            .map(|&(x, y)| Point3 {
                x,
                y,
                z: elevation(model, (x, y)),
            })
            .collect(),
        length_m: 0.0,
        climb_m: 0.0,
        max_slope_deg: 0.0,
        pitch_deg: [f64::INFINITY, f64::NEG_INFINITY],
        roll_deg: [f64::INFINITY, f64::NEG_INFINITY],
        mean_pitch_deg: 0.0,
        mean_roll_deg: 0.0,
        expansions,
    };
    let mut cells = 0usize;
    for pair in points.windows(2) {
        measure_profile(model, pair[0], pair[1], &mut path);
        cells += measure_attitude(model, pair[0], pair[1], &mut path);
    }
    if cells == 0 {
        path.pitch_deg = [0.0, 0.0];
        path.roll_deg = [0.0, 0.0];
    } else {
        path.mean_pitch_deg /= cells as f64;
        path.mean_roll_deg /= cells as f64;
    }
    path
}

/// Adds a segment's 3-D length and climb, sampled at most half a cell apart.
fn measure_profile(model: &TerrainModel, a: (f64, f64), b: (f64, f64), path: &mut TerrainPath) {
    let res = model.dem().resolution();
    let flat = (b.0 - a.0).hypot(b.1 - a.1);
    let steps = ((flat / (0.5 * res)).ceil() as usize).max(1);
    let mut z_prev = elevation(model, a);
    for i in 1..=steps {
        let t = i as f64 / steps as f64;
        let z = elevation(model, (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
        let dz = z - z_prev;
        path.length_m += (flat / steps as f64).hypot(dz);
        path.climb_m += dz.max(0.0);
        z_prev = z;
    }
}

/// Folds the slope, pitch and roll of every cell the segment crosses into `path` (the means
/// as sums); returns how many cells it folded.
fn measure_attitude(
    model: &TerrainModel,
    a: (f64, f64),
    b: (f64, f64),
    path: &mut TerrainPath,
) -> usize {
    let mut cells = 0;
    let geo = model.dem().georef();
    let heading = (b.0 - a.0).atan2(b.1 - a.1);
    let _ = supercover::<()>(geo.to_grid(a.0, a.1), geo.to_grid(b.0, b.1), |(c, r), _| {
        if c < 0 || r < 0 {
            return Ok(());
        }
        if let Ok(plane) = model.fit_plane((c as usize, r as usize)) {
            let att = attitude(&plane, heading);
            path.max_slope_deg = path.max_slope_deg.max(plane.slope_deg());
            path.pitch_deg = [
                path.pitch_deg[0].min(att.pitch_deg),
                path.pitch_deg[1].max(att.pitch_deg),
            ];
            path.roll_deg = [
                path.roll_deg[0].min(att.roll_deg),
                path.roll_deg[1].max(att.roll_deg),
            ];
            path.mean_pitch_deg += att.pitch_deg;
            path.mean_roll_deg += att.roll_deg;
            cells += 1;
        }
        Ok(())
    });
    cells
}
