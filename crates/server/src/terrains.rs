//! Terrains: GeoTIFF rasters (a DEM or a hazard mask) uploaded as they are, decoded once to
//! check them and learn their size and place, stored with their SHA-256, and read back as a
//! downsampled grid for the console's map. Decoding runs on a blocking thread, never on the
//! async workers.
//!
//! A scenario names a stored terrain as `terrain:ID` (`map.terrain.dem`, `map.terrain.hazards`).

use crate::fault::ServiceError;
use crate::solver_thread::off_thread;
use axum::body::Bytes;
use serde_json::json;
use std::collections::HashMap;
use store::{
    Created, NewTerrain, Store, StoreError, Terrain, TerrainBounds, TerrainId, TerrainKind,
};
use terrain::{DecodeLimits, Dem, Georef, HazardMask, TerrainError};

/// The largest side of an elevation preview ([`elevation`]).
pub const MAX_PREVIEW_SIDE: usize = 1024;

/// The side of an elevation preview when the request names none.
pub const DEFAULT_PREVIEW_SIDE: usize = 256;

/// A decoded terrain raster of either kind.
pub enum Raster {
    /// An elevation model.
    Dem(Dem),
    /// A hazard mask.
    Hazards(HazardMask),
}

impl Raster {
    /// Decodes `bytes` as a raster of `kind` within `limits`.
    pub fn decode(
        kind: TerrainKind,
        bytes: &[u8],
        limits: &DecodeLimits,
    ) -> Result<Raster, TerrainError> {
        Ok(match kind {
            TerrainKind::Dem => Raster::Dem(terrain::decode_geotiff(bytes, limits)?),
            TerrainKind::Hazards => Raster::Hazards(terrain::decode_hazard_geotiff(bytes, limits)?),
        })
    }

    /// Width and height in cells.
    pub fn size(&self) -> (usize, usize) {
        match self {
            Raster::Dem(d) => (d.width(), d.height()),
            Raster::Hazards(h) => (h.width(), h.height()),
        }
    }

    /// Where it lies.
    pub fn georef(&self) -> &Georef {
        match self {
            Raster::Dem(d) => d.georef(),
            Raster::Hazards(h) => h.georef(),
        }
    }

    /// Its edges in the site frame.
    pub fn bounds(&self) -> TerrainBounds {
        let (w, h) = self.size();
        let b = self.georef().bounds(w, h);
        TerrainBounds {
            min_x: b.min_x,
            min_y: b.min_y,
            max_x: b.max_x,
            max_y: b.max_y,
        }
    }
}

/// The refusal of bytes that do not decode as a `kind` raster: 422 `invalid_terrain` with
/// the decoder's reason.
fn invalid(kind: TerrainKind, e: &TerrainError) -> ServiceError {
    let what = match kind {
        TerrainKind::Dem => "DEM",
        TerrainKind::Hazards => "hazard mask",
    };
    ServiceError::Invalid {
        code: "invalid_terrain",
        message: format!("the body is not a readable single-band GeoTIFF {what}: {e}"),
        details: json!({"kind": kind.as_str(), "reason": e.to_string()}),
    }
}

/// Decodes `bytes` as a `kind` raster within `limits` (off the async workers) and stores
/// them with what decoding found. The same bytes of the same kind again are the stored
/// terrain ([`Created::Existing`]).
pub async fn store_terrain(
    store: &Store,
    limits: DecodeLimits,
    kind: TerrainKind,
    bytes: Bytes,
) -> Result<Created<Terrain>, ServiceError> {
    let new = off_thread(move || {
        let raster = Raster::decode(kind, &bytes, &limits).map_err(|e| invalid(kind, &e))?;
        let (width, height) = raster.size();
        Ok(NewTerrain {
            kind,
            sha256: hpom::run::sha256_hex(&bytes),
            width: width as u64,
            height: height as u64,
            resolution_m: raster.georef().resolution,
            bounds: raster.bounds(),
            bytes: bytes.to_vec(),
        })
    })
    .await?;
    Ok(store.create_terrain(new).await?)
}

/// A raster downsampled for drawing: blocks of `block` × `block` cells, row 0 north.
#[derive(Clone, Debug, PartialEq)]
pub struct Preview {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// The side of a preview cell, metres (the raster's cell size times the block).
    pub cell_m: f64,
    /// The area the preview's cells cover: the raster's west and north edges, and as far
    /// east and south as whole preview cells reach (the last column and row may cover
    /// fewer raster cells).
    pub bounds: TerrainBounds,
    /// The least value (none when every cell is unknown).
    pub min: Option<f64>,
    /// The greatest value.
    pub max: Option<f64>,
    /// Row-major values from the north edge: the mean elevation of each block's known
    /// cells (none when it has none), or 1 when any cell of the block is a hazard, else 0.
    pub values: Vec<Option<f64>>,
}

/// The block size and preview size of a `width` × `height` raster whose longer side is at
/// most `max_side` preview cells.
fn blocks(width: usize, height: usize, max_side: usize) -> (usize, usize, usize) {
    let k = width.max(height).div_ceil(max_side.max(1)).max(1);
    (k, width.div_ceil(k), height.div_ceil(k))
}

/// Downsamples `raster` to at most `max_side` cells a side.
pub fn preview(raster: &Raster, max_side: usize) -> Preview {
    let (width, height) = raster.size();
    let (k, out_w, out_h) = blocks(width, height, max_side);
    let mut sum = vec![0.0f64; out_w * out_h];
    let mut count = vec![0u32; out_w * out_h];
    for row in 0..height {
        let base = (row / k) * out_w;
        for col in 0..width {
            let value = match raster {
                Raster::Dem(d) => d
                    .elevations()
                    .get(row * width + col)
                    .map(|&z| f64::from(z))
                    .filter(|z| z.is_finite()),
                Raster::Hazards(h) => h
                    .cells()
                    .get(row * width + col)
                    .map(|&b| f64::from(u8::from(b))),
            };
            if let Some(v) = value {
                let i = base + col / k;
                match raster {
                    Raster::Dem(_) => sum[i] += v,
                    Raster::Hazards(_) => sum[i] = sum[i].max(v),
                }
                count[i] += 1;
            }
        }
    }
    let round = |v: f64| (v * 1000.0).round() / 1000.0;
    let values: Vec<Option<f64>> = sum
        .iter()
        .zip(&count)
        .map(|(&s, &n)| match raster {
            _ if n == 0 => None,
            Raster::Dem(_) => Some(round(s / f64::from(n))),
            Raster::Hazards(_) => Some(s),
        })
        .collect();
    let known = || values.iter().flatten().copied();
    let g = raster.georef();
    let cell_m = g.resolution * k as f64;
    Preview {
        width: out_w,
        height: out_h,
        cell_m,
        bounds: TerrainBounds {
            min_x: g.west,
            min_y: g.north - out_h as f64 * cell_m,
            max_x: g.west + out_w as f64 * cell_m,
            max_y: g.north,
        },
        min: known().reduce(f64::min),
        max: known().reduce(f64::max),
        values,
    }
}

/// The stored terrain `id` downsampled to at most `max_side` cells a side (decoded off the
/// async workers, within the configured cells or the terrain's own, whichever is more, so
/// that a lowered limit does not strand what was stored under a higher one).
pub async fn elevation(
    store: &Store,
    limits: DecodeLimits,
    id: TerrainId,
    max_side: usize,
) -> Result<Preview, ServiceError> {
    let meta = store.get_terrain(id).await?;
    let bytes = store.get_terrain_bytes(id).await?;
    let limits = DecodeLimits {
        max_cells: limits.max_cells.max(meta.width.saturating_mul(meta.height)),
    };
    off_thread(move || {
        let raster = Raster::decode(meta.kind, &bytes, &limits).map_err(|e| {
            ServiceError::Internal(format!("stored terrain {id} does not decode: {e}"))
        })?;
        Ok(preview(&raster, max_side))
    })
    .await
}

/// How a scenario names a stored terrain: `terrain:` and its id.
pub const REFERENCE_PREFIX: &str = "terrain:";

/// The rasters a scenario's map names: the field's JSON pointer under `/scenario`, the kind
/// it must be, the name.
fn named(scenario: &hpom::Scenario) -> Vec<(&'static str, TerrainKind, String)> {
    let Some(t) = &scenario.map.terrain else {
        return Vec::new();
    };
    let mut out = vec![("/scenario/map/terrain/dem", TerrainKind::Dem, t.dem.clone())];
    if let Some(h) = &t.hazards {
        out.push((
            "/scenario/map/terrain/hazards",
            TerrainKind::Hazards,
            h.clone(),
        ));
    }
    out
}

/// The bytes of the stored terrain `name` names at `pointer`, which must be of `kind`; and
/// its cells.
async fn read_named(
    store: &Store,
    pointer: &str,
    kind: TerrainKind,
    name: &str,
) -> Result<(Vec<u8>, u64), ServiceError> {
    let form = || {
        ServiceError::invalid_field(
            "invalid_scenario",
            pointer,
            format!(
                "'{name}' is not {REFERENCE_PREFIX}ID, the id of a terrain stored with POST \
                 /api/v1/terrains"
            ),
        )
    };
    let id: TerrainId = name
        .strip_prefix(REFERENCE_PREFIX)
        .ok_or_else(form)?
        .parse()
        .map_err(|_| form())?;
    let meta = match store.get_terrain(id).await {
        Ok(t) => t,
        Err(StoreError::NotFound { .. }) => {
            return Err(ServiceError::invalid_field(
                "unknown_terrain",
                pointer,
                format!("no terrain {id} is stored"),
            ));
        }
        Err(e) => return Err(e.into()),
    };
    if meta.kind != kind {
        return Err(ServiceError::invalid_field(
            "invalid_scenario",
            pointer,
            format!("terrain {id} is a {} raster, not a {kind} one", meta.kind),
        ));
    }
    let cells = meta.width.saturating_mul(meta.height);
    Ok((store.get_terrain_bytes(id).await?, cells))
}

/// Reads the stored terrains a scenario's map names (`map.terrain.dem` and `hazards`) and
/// attaches them to it with [`hpom::terrain::attach`] (on a blocking thread), within
/// `limits` or the terrains' own size, whichever is more. Each name must be `terrain:ID` of
/// a stored terrain of its kind: otherwise `invalid_scenario` (another form, or a terrain of
/// the other kind) or `unknown_terrain` (none stored), naming the field under `/scenario`;
/// what `attach` refuses (a waypoint off the DEM, ...) is `invalid_scenario` at its pointer.
/// A scenario without `map.terrain` comes back as it is.
pub async fn attach_stored(
    store: &Store,
    limits: DecodeLimits,
    compiled: hpom::Compiled,
    mut scenario: hpom::Scenario,
) -> Result<(hpom::Compiled, hpom::Scenario), ServiceError> {
    let named = named(&scenario);
    if named.is_empty() {
        return Ok((compiled, scenario));
    }
    let mut rasters: HashMap<String, Vec<u8>> = HashMap::new();
    let mut max_cells = limits.max_cells;
    for (pointer, kind, name) in named {
        let (bytes, cells) = read_named(store, pointer, kind, &name).await?;
        max_cells = max_cells.max(cells);
        rasters.insert(name, bytes);
    }
    off_thread(move || {
        let mut read = |name: &str| {
            rasters
                .remove(name)
                .ok_or_else(|| format!("'{name}' was read already"))
        };
        hpom::terrain::attach(
            &compiled,
            &mut scenario,
            &mut read,
            &DecodeLimits { max_cells },
        )
        .map_err(|e| {
            ServiceError::invalid_field(
                "invalid_scenario",
                format!("/scenario{}", e.pointer),
                format!("'{}': {}", e.name, e.message),
            )
        })?;
        Ok((compiled, scenario))
    })
    .await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_keep_the_longer_side_within_the_limit() {
        assert_eq!(blocks(10, 5, 256), (1, 10, 5));
        assert_eq!(blocks(1000, 10, 256), (4, 250, 3));
        assert_eq!(blocks(1025, 1025, 1024), (2, 513, 513));
        assert_eq!(blocks(7, 7, 1), (7, 1, 1));
    }

    /// A 4 × 3 DEM in blocks of 2: means of the known cells, the partial last row, a block
    /// with no known cell; a hazard mask's blocks are 1 when any cell is a hazard.
    #[test]
    fn previews_average_elevations_and_keep_any_hazard() {
        let z = [
            1.0,
            3.0,
            5.0,
            f32::NAN,
            2.0,
            4.0,
            f32::NAN,
            f32::NAN,
            7.0,
            7.0,
            0.0,
            1.0,
        ];
        let georef = Georef::new(10.0, 20.0, 0.5).unwrap();
        let dem = Dem::new(georef, 4, 3, z.to_vec(), None).unwrap();
        let p = preview(&Raster::Dem(dem), 2);
        assert_eq!((p.width, p.height, p.cell_m), (2, 2, 1.0));
        assert_eq!(p.values, [Some(2.5), Some(5.0), Some(7.0), Some(0.5)]);
        assert_eq!((p.min, p.max), (Some(0.5), Some(7.0)));
        assert_eq!(
            (
                p.bounds.min_x,
                p.bounds.max_x,
                p.bounds.min_y,
                p.bounds.max_y
            ),
            (10.0, 12.0, 18.0, 20.0)
        );
        let unknown = Dem::new(georef, 2, 1, vec![f32::NAN; 2], None).unwrap();
        let p = preview(&Raster::Dem(unknown), 256);
        assert_eq!(
            (p.values.clone(), p.min, p.max),
            (vec![None, None], None, None)
        );
        let cells = [false, true, false, false, false, false, false, false, false];
        let mask = HazardMask::new(georef, 3, 3, cells.to_vec()).unwrap();
        let p = preview(&Raster::Hazards(mask), 2);
        assert_eq!(p.values, [Some(1.0), Some(0.0), Some(0.0), Some(0.0)]);
    }
}
