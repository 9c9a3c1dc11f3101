//! The terrain model: DEM + hazards + rover limits, evaluated lazily per cell.
//!
//! A cell's terrain is the least-squares plane fitted to the DEM cells whose centres lie
//! within the footprint disc (radius `max(footprint_radius_m, resolution)`) around it:
//! slope = the plane's tilt, roughness = RMS residual of the fit. A cell is blocked when the
//! disc leaves the DEM, holds unknown ground or a hazard (this inflates both by the
//! footprint), when slope or roughness exceed the limits, or when its elevation differs
//! from one of its 8 neighbours by more than `max_step_m`. The verdict of each cell is
//! computed the first time a search asks for it and cached (atomics, so the model is `Sync`).

use std::fmt;
use std::sync::atomic::{AtomicU32, Ordering};

use crate::grid::Cell;
use crate::{Dem, HazardMask, TerrainError};

/// What the rover may drive over, and how the cost weighs terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoverLimits {
    /// Largest footprint slope, degrees.
    pub max_slope_deg: f64,
    /// Largest elevation difference between a cell and any of its 8 neighbours, metres.
    pub max_step_m: f64,
    /// Radius of the disc over which slope and roughness are fitted; also how far hazards
    /// and unknown ground are inflated. Metres.
    pub footprint_radius_m: f64,
    /// Largest RMS residual of the footprint plane fit, metres (`None`: no limit).
    pub max_roughness_m: Option<f64>,
    /// Weight α of the slope penalty in the cost factor (see [`TerrainModel`]).
    pub slope_weight: f64,
    /// Weight β of the roughness penalty in the cost factor.
    pub roughness_weight: f64,
}

impl Default for RoverLimits {
    /// 20°, 0.3 m steps, 1 m footprint, no roughness limit, α = 1, β = 1.
    fn default() -> Self {
        Self {
            max_slope_deg: 20.0,
            max_step_m: 0.3,
            footprint_radius_m: 1.0,
            max_roughness_m: None,
            slope_weight: 1.0,
            roughness_weight: 1.0,
        }
    }
}

/// Why a cell is not traversable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Blocker {
    /// The point, or part of its footprint, is outside the DEM.
    OutsideDem,
    /// Unknown ground (nodata or NaN) under the footprint.
    UnknownGround,
    /// A hazard cell under the footprint.
    Hazard,
    /// Footprint slope over `max_slope_deg`.
    Slope,
    /// Elevation step to a neighbour over `max_step_m`.
    Step,
    /// Footprint roughness over `max_roughness_m`.
    Roughness,
}

impl Blocker {
    const ALL: [Blocker; 6] = [
        Blocker::OutsideDem,
        Blocker::UnknownGround,
        Blocker::Hazard,
        Blocker::Slope,
        Blocker::Step,
        Blocker::Roughness,
    ];

    /// The blocker in words with the limit that was exceeded, e.g. "slopes over 20°".
    #[must_use]
    pub fn describe(self, limits: &RoverLimits) -> String {
        match self {
            Blocker::OutsideDem => "the DEM edge (footprint outside the DEM)".to_owned(),
            Blocker::UnknownGround => "unknown ground (DEM nodata)".to_owned(),
            Blocker::Hazard => format!(
                "hazards (inflated by the {} m footprint)",
                limits.footprint_radius_m
            ),
            Blocker::Slope => format!("slopes over {}°", limits.max_slope_deg),
            Blocker::Step => format!("steps over {} m", limits.max_step_m),
            Blocker::Roughness => format!(
                "roughness over {} m",
                limits.max_roughness_m.unwrap_or(f64::INFINITY)
            ),
        }
    }

    fn code(self) -> u32 {
        self as u32 + 1
    }
}

impl fmt::Display for Blocker {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Blocker::OutsideDem => "outside the DEM",
            Blocker::UnknownGround => "unknown ground",
            Blocker::Hazard => "hazard",
            Blocker::Slope => "slope over the limit",
            Blocker::Step => "step over the limit",
            Blocker::Roughness => "roughness over the limit",
        })
    }
}

/// The plane fitted under a footprint: `z = z0 + gx·(x − xc) + gy·(y − yc)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Plane {
    /// dz/dx (east), m/m.
    pub gx: f64,
    /// dz/dy (north), m/m.
    pub gy: f64,
    /// RMS residual, m.
    pub rms: f64,
}

impl Plane {
    pub(crate) fn slope_deg(&self) -> f64 {
        self.gx.hypot(self.gy).atan().to_degrees()
    }
}

/// The terrain under a traversable cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellTerrain {
    /// Footprint slope, degrees.
    pub slope_deg: f64,
    /// RMS residual of the footprint plane fit, metres.
    pub roughness_m: f64,
    /// Cost per metre of horizontal travel across the cell (≥ 1).
    pub cost_factor: f64,
}

/// Rover attitude on the footprint plane for a heading.
///
/// Heading is in radians **clockwise from north** (0 = north, π/2 = east). `pitch_deg` is the
/// slope along the heading, positive nose-up; `roll_deg` is the slope across it, positive when
/// the right side is down. Both are the tilt angles of the ground along the body axes:
/// `tan pitch = ∇z·forward`, `tan roll = −∇z·right`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Pitch, degrees, positive nose-up.
    pub pitch_deg: f64,
    /// Roll, degrees, positive right side down.
    pub roll_deg: f64,
    /// Unit upward normal of the footprint plane, `[east, north, up]`.
    pub normal: [f64; 3],
}

/// The search packs cell indices in 31 bits.
const MAX_CELLS: u64 = 1 << 31;

/// Cache word: 0 = not evaluated, 1..=6 = [`Blocker::code`], else the cost factor's f32 bits.
const UNKNOWN: u32 = 0;

/// DEM + hazards + limits, with a lazily filled per-cell verdict cache.
///
/// Cost factor of a traversable cell: `f = sec θ · (1 + α (θ/θmax)²) · (1 + β ρ/ρmax)`
/// (θ slope, ρ roughness; the β term only with a roughness limit); `f ≥ 1`, so straight-line
/// distance is an admissible heuristic.
#[derive(Debug)]
pub struct TerrainModel {
    dem: Dem,
    hazards: Option<Vec<bool>>,
    limits: RoverLimits,
    disc: Vec<(isize, isize)>,
    sum_dx2: f64,
    sum_dy2: f64,
    cache: Vec<AtomicU32>,
}

fn check_limit(name: &'static str, value: f64) -> Result<(), TerrainError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(TerrainError::BadLimit { name, value })
    }
}

fn check_limits(limits: &RoverLimits) -> Result<(), TerrainError> {
    check_limit("max_slope_deg", limits.max_slope_deg)?;
    check_limit("max_step_m", limits.max_step_m)?;
    check_limit("footprint_radius_m", limits.footprint_radius_m)?;
    if let Some(r) = limits.max_roughness_m {
        check_limit("max_roughness_m", r)?;
    }
    for (name, w) in [
        ("slope_weight", limits.slope_weight),
        ("roughness_weight", limits.roughness_weight),
    ] {
        if !(w.is_finite() && w >= 0.0) {
            return Err(TerrainError::BadLimit { name, value: w });
        }
    }
    Ok(())
}

/// Offsets `(dcol, drow)` of the cells whose centres lie within `radius` of a cell centre.
fn disc_offsets(radius_m: f64, resolution: f64) -> Vec<(isize, isize)> {
    let r = radius_m.max(resolution) / resolution;
    let reach = (r + 1e-9).floor() as isize;
    let mut disc = Vec::new();
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            if ((dc * dc + dr * dr) as f64) <= r * r + 1e-9 {
                disc.push((dc, dr));
            }
        }
    }
    disc
}

impl TerrainModel {
    /// A model of `dem` with an optional hazard mask (resampled onto the DEM grid by
    /// nearest cell). Fails on limits that are not positive numbers, or a DEM of 2³¹ cells
    /// or more.
    pub fn new(
        dem: Dem,
        hazards: Option<&HazardMask>,
        limits: RoverLimits,
    ) -> Result<Self, TerrainError> {
        check_limits(&limits)?;
        let cells = dem.elevations().len() as u64;
        if cells >= MAX_CELLS {
            return Err(TerrainError::TooLarge {
                width: dem.width() as u64,
                height: dem.height() as u64,
                max_cells: MAX_CELLS - 1,
            });
        }
        let res = dem.resolution();
        let disc = disc_offsets(limits.footprint_radius_m, res);
        let sum_dx2 = disc.iter().map(|&(dc, _)| (dc as f64 * res).powi(2)).sum();
        let sum_dy2 = disc.iter().map(|&(_, dr)| (dr as f64 * res).powi(2)).sum();
        let hazards = hazards.map(|h| h.resample_to(&dem));
        let cache = (0..dem.elevations().len())
            .map(|_| AtomicU32::new(UNKNOWN))
            .collect();
        Ok(Self {
            dem,
            hazards,
            limits,
            disc,
            sum_dx2,
            sum_dy2,
            cache,
        })
    }

    /// The DEM.
    #[must_use]
    pub fn dem(&self) -> &Dem {
        &self.dem
    }

    /// The rover limits.
    #[must_use]
    pub fn limits(&self) -> &RoverLimits {
        &self.limits
    }

    /// The hazard mask on the DEM grid (row-major), if one was given.
    #[must_use]
    pub fn hazards(&self) -> Option<&[bool]> {
        self.hazards.as_deref()
    }

    /// The footprint disc as cell offsets `(dcol, drow)` around a cell.
    #[must_use]
    pub fn footprint_offsets(&self) -> &[(isize, isize)] {
        &self.disc
    }

    /// The terrain of the cell under a point, or why it is blocked.
    pub fn terrain_at(&self, x: f64, y: f64) -> Result<CellTerrain, Blocker> {
        let cell = self.dem.cell_at(x, y).ok_or(Blocker::OutsideDem)?;
        let plane = self.evaluate(cell)?;
        Ok(CellTerrain {
            slope_deg: plane.slope_deg(),
            roughness_m: plane.rms,
            cost_factor: self.cost_factor(&plane),
        })
    }

    /// Attitude of the rover at a point for a heading (radians clockwise from north), from
    /// the footprint plane; `None` when the footprint leaves the DEM or holds unknown ground.
    #[must_use]
    pub fn attitude_at(&self, x: f64, y: f64, heading_rad: f64) -> Option<Attitude> {
        let cell = self.dem.cell_at(x, y)?;
        self.fit_plane(cell).ok().map(|p| attitude(&p, heading_rad))
    }

    /// Cost factor of a cell (≥ 1), or why it is blocked; evaluated once, then cached.
    pub(crate) fn cell_cost(&self, cell: Cell) -> Result<f32, Blocker> {
        let idx = cell.1 * self.dem.width() + cell.0;
        let word = self.cache[idx].load(Ordering::Relaxed);
        if word != UNKNOWN {
            return decode_word(word);
        }
        let verdict = self
            .evaluate(cell)
            .map(|plane| self.cost_factor(&plane) as f32);
        let word = match verdict {
            Ok(f) => f.to_bits(),
            Err(b) => b.code(),
        };
        self.cache[idx].store(word, Ordering::Relaxed);
        verdict
    }

    /// The full verdict of a cell: its footprint plane, or the first blocker found.
    pub(crate) fn evaluate(&self, cell: Cell) -> Result<Plane, Blocker> {
        let plane = self.fit_plane(cell)?;
        if self.hazard_under(cell) {
            return Err(Blocker::Hazard);
        }
        if plane.slope_deg() > self.limits.max_slope_deg {
            return Err(Blocker::Slope);
        }
        if self.step_over(cell) {
            return Err(Blocker::Step);
        }
        if self.limits.max_roughness_m.is_some_and(|r| plane.rms > r) {
            return Err(Blocker::Roughness);
        }
        Ok(plane)
    }

    fn cost_factor(&self, plane: &Plane) -> f64 {
        let l = &self.limits;
        let sec = (1.0 + plane.gx * plane.gx + plane.gy * plane.gy).sqrt();
        let s = plane.slope_deg() / l.max_slope_deg;
        let rough = l
            .max_roughness_m
            .map_or(1.0, |r| 1.0 + l.roughness_weight * plane.rms / r);
        sec * (1.0 + l.slope_weight * s * s) * rough
    }

    /// The least-squares plane over the footprint disc (the disc is symmetric, so the fit
    /// decouples: gx = Σ dx·z / Σ dx², gy = Σ dy·z / Σ dy²).
    pub(crate) fn fit_plane(&self, (col, row): Cell) -> Result<Plane, Blocker> {
        let (w, h) = (self.dem.width() as isize, self.dem.height() as isize);
        let res = self.dem.resolution();
        let z = self.dem.elevations();
        let (c, r) = (col as isize, row as isize);
        if c >= w || r >= h {
            return Err(Blocker::OutsideDem);
        }
        let zc = f64::from(z[row * self.dem.width() + col]);
        if zc.is_nan() {
            return Err(Blocker::UnknownGround);
        }
        let (mut s, mut s2, mut sx, mut sy) = (0.0, 0.0, 0.0, 0.0);
        let mut unknown = false;
        for &(dc, dr) in &self.disc {
            let (cc, rr) = (c + dc, r + dr);
            if cc < 0 || rr < 0 || cc >= w || rr >= h {
                return Err(Blocker::OutsideDem);
            }
            let zi = f64::from(z[(rr * w + cc) as usize]) - zc;
            unknown |= zi.is_nan();
            s += zi;
            s2 += zi * zi;
            sx += dc as f64 * res * zi;
            sy += -(dr as f64) * res * zi;
        }
        if unknown {
            return Err(Blocker::UnknownGround);
        }
        let n = self.disc.len() as f64;
        let (gx, gy) = (sx / self.sum_dx2, sy / self.sum_dy2);
        let rss = s2 - s * s / n - gx * sx - gy * sy;
        Ok(Plane {
            gx,
            gy,
            rms: (rss.max(0.0) / n).sqrt(),
        })
    }

    fn hazard_under(&self, (col, row): Cell) -> bool {
        let Some(hz) = &self.hazards else {
            return false;
        };
        let w = self.dem.width() as isize;
        // fit_plane has checked that the disc lies inside the DEM.
        self.disc.iter().any(|&(dc, dr)| {
            let idx = (row as isize + dr) * w + col as isize + dc;
            hz.get(idx as usize).copied().unwrap_or(true)
        })
    }

    fn step_over(&self, (col, row): Cell) -> bool {
        let zc = self.dem.cell_elevation((col, row)).unwrap_or(f32::NAN);
        let max = self.limits.max_step_m;
        (-1isize..=1).any(|dr| {
            (-1isize..=1).any(|dc| {
                let (cc, rr) = (col as isize + dc, row as isize + dr);
                cc >= 0
                    && rr >= 0
                    && self
                        .dem
                        .cell_elevation((cc as usize, rr as usize))
                        .is_some_and(|zn| f64::from((zn - zc).abs()) > max)
            })
        })
    }
}

fn decode_word(word: u32) -> Result<f32, Blocker> {
    if word <= Blocker::ALL.len() as u32 {
        Err(Blocker::ALL[(word - 1) as usize])
    } else {
        Ok(f32::from_bits(word))
    }
}

/// Pitch, roll and normal of a plane for a heading clockwise from north.
pub(crate) fn attitude(plane: &Plane, heading_rad: f64) -> Attitude {
    let (sin, cos) = heading_rad.sin_cos();
    let along = plane.gx * sin + plane.gy * cos;
    let right = plane.gx * cos - plane.gy * sin;
    let norm = (1.0 + plane.gx * plane.gx + plane.gy * plane.gy).sqrt();
    Attitude {
        pitch_deg: along.atan().to_degrees(),
        roll_deg: (-right).atan().to_degrees(),
        normal: [-plane.gx / norm, -plane.gy / norm, 1.0 / norm],
    }
}
