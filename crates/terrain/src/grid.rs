//! Georeference of a north-up raster in the site's local frame.
//!
//! x is east metres, y is north metres; row 0 is the north edge and y decreases with the
//! row. A cell `(col, row)` covers `[west + col·res, west + (col+1)·res]` in x and
//! `[north − (row+1)·res, north − row·res]` in y (GDAL's PixelIsArea); its centre is the
//! middle of that square.

use crate::TerrainError;

/// A cell index: `(col, row)`, column counted east from the west edge, row south from the
/// north edge.
pub type Cell = (usize, usize);

/// Where a north-up raster with square pixels lies in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Georef {
    /// x (east, m) of the raster's west edge.
    pub west: f64,
    /// y (north, m) of the raster's north edge.
    pub north: f64,
    /// Cell size, metres (pixels are square).
    pub resolution: f64,
}

/// An axis-aligned rectangle in the local frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// West edge (x).
    pub min_x: f64,
    /// South edge (y).
    pub min_y: f64,
    /// East edge (x).
    pub max_x: f64,
    /// North edge (y).
    pub max_y: f64,
}

impl Georef {
    /// A georeference after checking that the numbers are usable.
    pub fn new(west: f64, north: f64, resolution: f64) -> Result<Self, TerrainError> {
        if !(west.is_finite() && north.is_finite()) {
            return Err(TerrainError::BadGeoreference(format!(
                "origin ({west}, {north}) is not finite"
            )));
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(TerrainError::BadGeoreference(format!(
                "cell size {resolution} m is not a positive number"
            )));
        }
        Ok(Self {
            west,
            north,
            resolution,
        })
    }

    /// Centre of cell `(col, row)` in the local frame.
    #[must_use]
    pub fn cell_center(&self, (col, row): Cell) -> (f64, f64) {
        (
            self.west + (col as f64 + 0.5) * self.resolution,
            self.north - (row as f64 + 0.5) * self.resolution,
        )
    }

    /// Continuous grid coordinates `(u, v)` of a point: `u` in columns from the west edge,
    /// `v` in rows from the north edge (cell `(c, r)` spans `[c, c+1) × [r, r+1)`).
    #[must_use]
    pub fn to_grid(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (x - self.west) / self.resolution,
            (self.north - y) / self.resolution,
        )
    }

    /// The cell containing a point of a `width` × `height` raster, `None` outside it.
    #[must_use]
    pub fn cell_at(&self, x: f64, y: f64, width: usize, height: usize) -> Option<Cell> {
        let (u, v) = self.to_grid(x, y);
        if !(u >= 0.0 && v >= 0.0) {
            return None;
        }
        let (col, row) = (u.floor() as usize, v.floor() as usize);
        // The east and south edges belong to the last column and row.
        let col = if u == width as f64 { width - 1 } else { col };
        let row = if v == height as f64 { height - 1 } else { row };
        (col < width && row < height).then_some((col, row))
    }

    /// Bounds of a `width` × `height` raster.
    #[must_use]
    pub fn bounds(&self, width: usize, height: usize) -> Bounds {
        Bounds {
            min_x: self.west,
            min_y: self.north - height as f64 * self.resolution,
            max_x: self.west + width as f64 * self.resolution,
            max_y: self.north,
        }
    }
}
