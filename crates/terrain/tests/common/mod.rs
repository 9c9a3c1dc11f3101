//! Shared test helpers: build rasters, push them through GeoTIFF, and an independent checker
//! that recomputes slope, steps and hazards from the raster alone.
#![allow(dead_code, clippy::unwrap_used)]

use terrain::{
    DecodeLimits, Dem, HazardMask, RoverLimits, SearchLimits, TerrainModel, TerrainPath,
    decode_geotiff, decode_hazard_geotiff, encode_geotiff, encode_hazard_geotiff,
};

/// A DEM made by `f`, written as GeoTIFF and read back.
pub fn dem_via_tiff(
    width: usize,
    height: usize,
    res: f64,
    west: f64,
    north: f64,
    f: impl FnMut(f64, f64) -> f32,
) -> Dem {
    let dem = Dem::from_fn(width, height, res, west, north, f).unwrap();
    let bytes = encode_geotiff(&dem).unwrap();
    decode_geotiff(&bytes, &DecodeLimits::default()).unwrap()
}

/// A hazard mask made by `f`, written as GeoTIFF and read back.
pub fn hazards_via_tiff(
    width: usize,
    height: usize,
    res: f64,
    west: f64,
    north: f64,
    f: impl FnMut(f64, f64) -> bool,
) -> HazardMask {
    let mask = HazardMask::from_fn(width, height, res, west, north, f).unwrap();
    let bytes = encode_hazard_geotiff(&mask).unwrap();
    decode_hazard_geotiff(&bytes, &DecodeLimits::default()).unwrap()
}

pub fn limits(max_slope_deg: f64, footprint_radius_m: f64) -> RoverLimits {
    RoverLimits {
        max_slope_deg,
        max_step_m: 0.5,
        footprint_radius_m,
        ..RoverLimits::default()
    }
}

pub fn search() -> SearchLimits {
    SearchLimits::default()
}

/// Independent check of a path against the raster: every cell under every segment (sampled
/// finely) has its footprint inside the DEM, known, hazard-free, with slope (from its own
/// least-squares fit) and steps within the limits. Also: length ≥ straight line.
pub struct Checker<'a> {
    pub dem: &'a Dem,
    pub hazards: Option<&'a HazardMask>,
    pub limits: RoverLimits,
}

impl Checker<'_> {
    fn z(&self, c: i64, r: i64) -> Option<f64> {
        if c < 0 || r < 0 || c >= self.dem.width() as i64 || r >= self.dem.height() as i64 {
            return None;
        }
        let z = self.dem.elevations()[r as usize * self.dem.width() + c as usize];
        (!z.is_nan()).then_some(f64::from(z))
    }

    fn hazard(&self, c: i64, r: i64) -> bool {
        let Some(mask) = self.hazards else {
            return false;
        };
        let (x, y) = self.dem.cell_center((c as usize, r as usize));
        let g = mask.georef();
        let col = ((x - g.west) / g.resolution).floor();
        let row = ((g.north - y) / g.resolution).floor();
        if col < 0.0 || row < 0.0 || col >= mask.width() as f64 || row >= mask.height() as f64 {
            return false;
        }
        mask.cells()[row as usize * mask.width() + col as usize]
    }

    /// Slope (degrees) of the plane z = a + b·x + c·y fitted by normal equations.
    pub fn slope_deg(&self, c: i64, r: i64) -> Result<f64, String> {
        let res = self.dem.resolution();
        let rad = self.limits.footprint_radius_m.max(res);
        let reach = (rad / res).ceil() as i64;
        let mut m = [[0.0f64; 3]; 3];
        let mut v = [0.0f64; 3];
        for dr in -reach..=reach {
            for dc in -reach..=reach {
                let (x, y) = (dc as f64 * res, -(dr as f64) * res);
                if x * x + y * y > rad * rad + 1e-6 {
                    continue;
                }
                let z = self
                    .z(c + dc, r + dr)
                    .ok_or(format!("unknown/outside near {c},{r}"))?;
                if self.hazard(c + dc, r + dr) {
                    return Err(format!("hazard under footprint of cell {c},{r}"));
                }
                let p = [1.0, x, y];
                for i in 0..3 {
                    for j in 0..3 {
                        m[i][j] += p[i] * p[j];
                    }
                    v[i] += p[i] * z;
                }
            }
        }
        let det = |a: [[f64; 3]; 3]| {
            a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
        };
        let d = det(m);
        let col = |k: usize| {
            let mut a = m;
            for i in 0..3 {
                a[i][k] = v[i];
            }
            det(a) / d
        };
        Ok(col(1).hypot(col(2)).atan().to_degrees())
    }

    fn check_cell(&self, c: i64, r: i64) -> Result<(), String> {
        let slope = self.slope_deg(c, r)?;
        if slope > self.limits.max_slope_deg + 0.01 {
            return Err(format!("cell {c},{r} slope {slope:.2}°"));
        }
        let z = self.z(c, r).ok_or("unknown")?;
        for dr in -1..=1 {
            for dc in -1..=1 {
                if let Some(zn) = self.z(c + dc, r + dr)
                    && (zn - z).abs() > self.limits.max_step_m + 1e-4
                {
                    return Err(format!("cell {c},{r} step {:.2} m", (zn - z).abs()));
                }
            }
        }
        Ok(())
    }

    /// Every cell under the path (sampled every 1/50 of a cell) passes `check_cell`.
    pub fn check(&self, path: &TerrainPath) {
        let res = self.dem.resolution();
        let g = self.dem.georef();
        let mut seen = std::collections::HashSet::new();
        for pair in path.points.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let len = (b.x - a.x).hypot(b.y - a.y);
            let n = ((len / res) * 50.0).ceil().max(1.0) as usize;
            for i in 0..=n {
                let t = i as f64 / n as f64;
                let (x, y) = (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
                let c = ((x - g.west) / res).floor() as i64;
                let r = ((g.north - y) / res).floor() as i64;
                if seen.insert((c, r)) {
                    self.check_cell(c, r)
                        .unwrap_or_else(|e| panic!("path crosses bad ground: {e}"));
                }
            }
        }
    }
}

/// Straight-line distance between the path's ends.
pub fn straight(path: &TerrainPath) -> f64 {
    let (a, b) = (path.points[0], path.points[path.points.len() - 1]);
    (b.x - a.x).hypot(b.y - a.y)
}

/// Horizontal length of the path.
pub fn flat_length(path: &TerrainPath) -> f64 {
    path.points
        .windows(2)
        .map(|p| (p[1].x - p[0].x).hypot(p[1].y - p[0].y))
        .sum()
}

/// Smallest distance from `(cx, cy)` to any point of the path's segments.
pub fn min_distance_to(path: &TerrainPath, cx: f64, cy: f64) -> f64 {
    let mut best = f64::INFINITY;
    for p in path.points.windows(2) {
        let (ax, ay, bx, by) = (p[0].x, p[0].y, p[1].x, p[1].y);
        let (dx, dy) = (bx - ax, by - ay);
        let l2 = dx * dx + dy * dy;
        let t = if l2 == 0.0 {
            0.0
        } else {
            (((cx - ax) * dx + (cy - ay) * dy) / l2).clamp(0.0, 1.0)
        };
        best = best.min((ax + t * dx - cx).hypot(ay + t * dy - cy));
    }
    best
}

pub fn model(dem: Dem, hazards: Option<&HazardMask>, limits: RoverLimits) -> TerrainModel {
    TerrainModel::new(dem, hazards, limits).unwrap()
}
