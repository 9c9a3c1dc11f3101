//! In-memory rasters: the elevation model ([`Dem`]) and a hazard mask ([`HazardMask`]).
//!
//! Both are north-up grids placed by a [`Georef`]. A DEM cell holds an elevation in metres
//! or NaN for unknown ground (the decoder maps the GDAL_NODATA value to NaN).

use crate::TerrainError;
use crate::grid::{Bounds, Cell, Georef};

/// A digital elevation model: one f32 elevation (m) per cell, NaN = unknown ground.
#[derive(Debug, Clone, PartialEq)]
pub struct Dem {
    georef: Georef,
    width: usize,
    height: usize,
    elevations: Vec<f32>,
    nodata: Option<f32>,
}

/// A hazard raster: `true` = hazard (the GeoTIFF's sample was nonzero).
#[derive(Debug, Clone, PartialEq)]
pub struct HazardMask {
    georef: Georef,
    width: usize,
    height: usize,
    hazards: Vec<bool>,
}

fn check_shape(width: usize, height: usize, found: usize) -> Result<(), TerrainError> {
    if width == 0 || height == 0 {
        return Err(TerrainError::Empty {
            width: width as u64,
            height: height as u64,
        });
    }
    if width.checked_mul(height) != Some(found) {
        return Err(TerrainError::CellCount {
            found,
            width,
            height,
        });
    }
    Ok(())
}

/// Cells of a `width` × `height` grid in row-major order, each made by `f(x, y)` of its centre.
fn cells_from_fn<T>(
    georef: &Georef,
    width: usize,
    height: usize,
    mut f: impl FnMut(f64, f64) -> T,
) -> Vec<T> {
    let mut cells = Vec::with_capacity(width.saturating_mul(height));
    for row in 0..height {
        for col in 0..width {
            let (x, y) = georef.cell_center((col, row));
            cells.push(f(x, y));
        }
    }
    cells
}

impl Dem {
    /// A DEM from row-major elevations (row 0 north). NaN, and cells equal to `nodata`,
    /// are unknown ground; `nodata` is kept for [`crate::encode_geotiff`].
    pub fn new(
        georef: Georef,
        width: usize,
        height: usize,
        mut elevations: Vec<f32>,
        nodata: Option<f32>,
    ) -> Result<Self, TerrainError> {
        check_shape(width, height, elevations.len())?;
        if let Some(nd) = nodata {
            for z in &mut elevations {
                if *z == nd {
                    *z = f32::NAN;
                }
            }
        }
        Ok(Self {
            georef,
            width,
            height,
            elevations,
            nodata,
        })
    }

    /// A DEM of `width` × `height` cells of `resolution` m whose west edge is at x = `west`
    /// and north edge at y = `north`; `f(x, y)` gives the elevation at each cell centre
    /// (NaN = unknown ground).
    pub fn from_fn(
        width: usize,
        height: usize,
        resolution: f64,
        west: f64,
        north: f64,
        f: impl FnMut(f64, f64) -> f32,
    ) -> Result<Self, TerrainError> {
        let georef = Georef::new(west, north, resolution)?;
        check_shape(width, height, width.saturating_mul(height))?;
        let elevations = cells_from_fn(&georef, width, height, f);
        Self::new(georef, width, height, elevations, None)
    }

    /// Width in cells (columns).
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells (rows).
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Cell size, metres.
    #[must_use]
    pub fn resolution(&self) -> f64 {
        self.georef.resolution
    }

    /// Where the raster lies.
    #[must_use]
    pub fn georef(&self) -> &Georef {
        &self.georef
    }

    /// Outer edges of the raster in the local frame.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        self.georef.bounds(self.width, self.height)
    }

    /// The value written as GDAL_NODATA (NaN cells are encoded as it); `None` writes "nan".
    #[must_use]
    pub fn nodata(&self) -> Option<f32> {
        self.nodata
    }

    /// Row-major elevations, row 0 north; NaN = unknown ground.
    #[must_use]
    pub fn elevations(&self) -> &[f32] {
        &self.elevations
    }

    /// Centre of a cell in the local frame.
    #[must_use]
    pub fn cell_center(&self, cell: Cell) -> (f64, f64) {
        self.georef.cell_center(cell)
    }

    /// The cell containing a point, `None` outside the DEM.
    #[must_use]
    pub fn cell_at(&self, x: f64, y: f64) -> Option<Cell> {
        self.georef.cell_at(x, y, self.width, self.height)
    }

    /// Elevation of a cell, `None` outside or unknown.
    #[must_use]
    pub fn cell_elevation(&self, (col, row): Cell) -> Option<f32> {
        if col >= self.width || row >= self.height {
            return None;
        }
        let z = self.elevations[row * self.width + col];
        (!z.is_nan()).then_some(z)
    }

    /// Elevation at a point, bilinear between cell centres (clamped to the edge cells within
    /// half a cell of the border); `None` outside the DEM or next to unknown ground.
    #[must_use]
    pub fn elevation_at(&self, x: f64, y: f64) -> Option<f64> {
        self.cell_at(x, y)?;
        let (u, v) = self.georef.to_grid(x, y);
        let u = (u - 0.5).clamp(0.0, (self.width - 1) as f64);
        let v = (v - 0.5).clamp(0.0, (self.height - 1) as f64);
        let (c0, r0) = (u.floor() as usize, v.floor() as usize);
        let (fu, fv) = (u - c0 as f64, v - r0 as f64);
        let mut sum = 0.0;
        for (dc, dr, w) in [
            (0, 0, (1.0 - fu) * (1.0 - fv)),
            (1, 0, fu * (1.0 - fv)),
            (0, 1, (1.0 - fu) * fv),
            (1, 1, fu * fv),
        ] {
            if w > 0.0 {
                sum += w * f64::from(self.cell_elevation((c0 + dc, r0 + dr))?);
            }
        }
        Some(sum)
    }
}

impl HazardMask {
    /// A mask from row-major cells (row 0 north), `true` = hazard.
    pub fn new(
        georef: Georef,
        width: usize,
        height: usize,
        hazards: Vec<bool>,
    ) -> Result<Self, TerrainError> {
        check_shape(width, height, hazards.len())?;
        Ok(Self {
            georef,
            width,
            height,
            hazards,
        })
    }

    /// A mask placed like [`Dem::from_fn`]; `f(x, y)` at each cell centre, `true` = hazard.
    pub fn from_fn(
        width: usize,
        height: usize,
        resolution: f64,
        west: f64,
        north: f64,
        f: impl FnMut(f64, f64) -> bool,
    ) -> Result<Self, TerrainError> {
        let georef = Georef::new(west, north, resolution)?;
        check_shape(width, height, width.saturating_mul(height))?;
        let hazards = cells_from_fn(&georef, width, height, f);
        Self::new(georef, width, height, hazards)
    }

    /// Width in cells.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Where the raster lies.
    #[must_use]
    pub fn georef(&self) -> &Georef {
        &self.georef
    }

    /// Row-major cells, row 0 north; `true` = hazard.
    #[must_use]
    pub fn cells(&self) -> &[bool] {
        &self.hazards
    }

    /// Whether the mask cell under a point is a hazard (`false` outside the mask).
    #[must_use]
    pub fn hazard_at(&self, x: f64, y: f64) -> bool {
        self.georef
            .cell_at(x, y, self.width, self.height)
            .is_some_and(|(col, row)| self.hazards[row * self.width + col])
    }

    /// This mask resampled onto `dem`'s grid by nearest cell (the mask cell under each DEM
    /// cell centre).
    #[must_use]
    pub fn resample_to(&self, dem: &Dem) -> Vec<bool> {
        if self.georef == dem.georef && self.width == dem.width && self.height == dem.height {
            return self.hazards.clone();
        }
        cells_from_fn(&dem.georef, dem.width, dem.height, |x, y| {
            self.hazard_at(x, y)
        })
    }
}
