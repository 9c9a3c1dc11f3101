//! Terrain model and path sub-planner for planetary rovers.
//!
//! Contract: pure (no I/O) — DEMs and hazard masks come in as GeoTIFF bytes
//! ([`decode_geotiff`], [`decode_hazard_geotiff`]) or from code ([`Dem::from_fn`]) and go out
//! as bytes ([`encode_geotiff`]). A [`TerrainModel`] joins a DEM, an optional hazard mask and
//! the [`RoverLimits`]; [`plan_path`] finds a path whose consecutive points are joined by
//! straight segments checked cell by cell (supercover) against slope, step, roughness,
//! hazards and unknown ground, or says in a [`NoPath`] what blocked it. Bad input is an
//! error, never a panic.
//!
//! Search: 8-connected A* on lazily evaluated cells (footprint plane fit per cell, computed
//! on first touch and cached), admissible octile heuristic, then string pulling into
//! any-angle segments that never cost more than the grid path. Cost = horizontal length ×
//! `sec θ · (1 + α (θ/θmax)²) · (1 + β ρ/ρmax)`. See `docs/design/terrain.md`.
//!
//! Frame: x east, y north (metres); row 0 of a raster is its north edge. Headings are
//! radians clockwise from north.

mod dem;
mod error;
mod geotiff;
mod grid;
mod model;
mod path;
mod search;
mod traverse;

use std::fmt;

pub use dem::{Dem, HazardMask};
pub use error::TerrainError;
pub use geotiff::{
    DecodeLimits, decode_geotiff, decode_hazard_geotiff, encode_geotiff, encode_hazard_geotiff,
};
pub use grid::{Bounds, Cell, Georef};
pub use model::{Attitude, Blocker, CellTerrain, RoverLimits, TerrainModel};
pub use path::{Point3, TerrainPath, measure};
pub use search::{SearchLimits, plan_path};

/// Why [`plan_path`] found no path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoPathReason {
    /// The start's cell is blocked.
    StartBlocked(Blocker),
    /// The goal's cell is blocked.
    GoalBlocked(Blocker),
    /// Every reachable cell was expanded; this blocks the straight line from the nearest
    /// reachable point to the goal.
    Enclosed(Blocker),
    /// Every reachable cell was expanded, yet the straight line from the nearest one to the
    /// goal is clear (should not happen; kept so the search never panics).
    Disconnected,
    /// The search expanded more cells than [`SearchLimits::max_expansions`].
    ExpansionLimit(usize),
}

/// The reachable point nearest to the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// East, metres (a cell centre).
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Horizontal distance to the goal, metres.
    pub distance_m: f64,
}

/// No traversable path: the reason, the nearest reachable point, and the endpoint labels
/// used in the message ("start" and "goal" unless [`NoPath::labelled`]).
#[derive(Debug, Clone, PartialEq)]
pub struct NoPath {
    /// What blocked.
    pub reason: NoPathReason,
    /// The reachable point nearest the goal (`None` when the search never started).
    pub nearest: Option<Nearest>,
    /// The limits in force (for the message).
    pub limits: RoverLimits,
    /// Label of the start in the message.
    pub from: String,
    /// Label of the goal in the message.
    pub to: String,
}

impl NoPath {
    /// A reason without a nearest point, labelled "start" and "goal".
    #[must_use]
    pub fn new(reason: NoPathReason, limits: RoverLimits) -> Self {
        Self {
            reason,
            nearest: None,
            limits,
            from: "start".to_owned(),
            to: "goal".to_owned(),
        }
    }

    /// The same failure with the endpoints named, e.g. `("S2", "target")`.
    #[must_use]
    pub fn labelled(mut self, from: &str, to: &str) -> Self {
        from.clone_into(&mut self.from);
        to.clone_into(&mut self.to);
        self
    }
}

impl fmt::Display for NoPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "no traversable path from {} to {}: ", self.from, self.to)?;
        let l = &self.limits;
        match self.reason {
            NoPathReason::StartBlocked(b) => {
                write!(
                    f,
                    "{} itself is not traversable ({})",
                    self.from,
                    b.describe(l)
                )?;
            }
            NoPathReason::GoalBlocked(b) => {
                write!(
                    f,
                    "{} itself is not traversable ({})",
                    self.to,
                    b.describe(l)
                )?;
            }
            NoPathReason::Enclosed(b) => write!(f, "enclosed by {}", b.describe(l))?,
            NoPathReason::Disconnected => f.write_str("no connected traversable cells")?,
            NoPathReason::ExpansionLimit(n) => write!(f, "search gave up after {n} expansions")?,
        }
        if let Some(near) = &self.nearest {
            write!(
                f,
                " (nearest reachable point {:.1} m short)",
                near.distance_m
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for NoPath {}
