//! `/api/v1/terrains`: GeoTIFF rasters (a DEM or a hazard mask) that a job's scenario names
//! as `terrain:ID` in `map.terrain.dem` and `map.terrain.hazards`.
//!
//! An upload is the GeoTIFF's bytes (`content-type: image/tiff`), size-limited by its own
//! option (`--max-terrain-bytes`) and decoded within `--max-terrain-cells` before anything
//! is stored; the same bytes uploaded again as the same kind are the stored terrain (200).

use crate::error::{ApiError, Problem};
use crate::extract::{ApiPath, ApiQuery, TiffBody};
use crate::state::AppState;
use crate::terrains::{DEFAULT_PREVIEW_SIDE, MAX_PREVIEW_SIDE, Preview};
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use store::{Created, Terrain, TerrainBounds, TerrainId, TerrainKind as StoredKind};
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

/// What a terrain raster is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TerrainKind {
    /// A digital elevation model: one float32 or float64 elevation (m) per cell; GDAL_NODATA
    /// and NaN cells are unknown ground.
    Dem,
    /// A hazard mask: nonzero cells are hazards.
    Hazards,
}

impl From<TerrainKind> for StoredKind {
    fn from(k: TerrainKind) -> Self {
        match k {
            TerrainKind::Dem => StoredKind::Dem,
            TerrainKind::Hazards => StoredKind::Hazards,
        }
    }
}

impl From<StoredKind> for TerrainKind {
    fn from(k: StoredKind) -> Self {
        match k {
            StoredKind::Dem => TerrainKind::Dem,
            StoredKind::Hazards => TerrainKind::Hazards,
        }
    }
}

/// The edges of a raster in the site frame (x east, y north), metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TerrainBoundsView {
    /// The west edge.
    pub min_x: f64,
    /// The south edge.
    pub min_y: f64,
    /// The east edge.
    pub max_x: f64,
    /// The north edge.
    pub max_y: f64,
}

impl From<TerrainBounds> for TerrainBoundsView {
    fn from(b: TerrainBounds) -> Self {
        TerrainBoundsView {
            min_x: b.min_x,
            min_y: b.min_y,
            max_x: b.max_x,
            max_y: b.max_y,
        }
    }
}

/// A stored terrain: what decoding its GeoTIFF found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TerrainView {
    /// Its id; a scenario names it as `terrain:ID`.
    pub id: Uuid,
    /// DEM or hazard mask.
    pub kind: TerrainKind,
    /// Columns.
    #[schema(minimum = 1)]
    pub width: u64,
    /// Rows.
    #[schema(minimum = 1)]
    pub height: u64,
    /// Cell size, metres (square cells).
    #[schema(exclusive_minimum = 0.0)]
    pub resolution_m: f64,
    /// Where the raster lies.
    pub bounds: TerrainBoundsView,
    /// SHA-256 of the uploaded bytes, hex.
    #[schema(pattern = "^[0-9a-f]{64}$")]
    pub sha256: String,
    /// How many bytes were uploaded.
    pub bytes: u64,
    /// When it was first stored.
    pub created_at: String,
}

impl From<Terrain> for TerrainView {
    fn from(t: Terrain) -> Self {
        TerrainView {
            id: t.id.0,
            kind: t.kind.into(),
            width: t.width,
            height: t.height,
            resolution_m: t.resolution_m,
            bounds: t.bounds.into(),
            sha256: t.sha256,
            bytes: t.byte_length,
            created_at: super::time(t.created_at),
        }
    }
}

/// The query of an upload.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct CreateTerrainQuery {
    /// What the GeoTIFF is: `dem` (the default) or `hazards`.
    pub kind: Option<TerrainKind>,
}

/// A GeoTIFF file's bytes (for the document: a binary body).
#[derive(ToSchema)]
#[schema(value_type = String, format = Binary)]
pub struct GeoTiff(pub Vec<u8>);

/// Stores a terrain: the body is a single-band GeoTIFF (a DEM of float32 or float64
/// elevations, or with `?kind=hazards` a mask whose nonzero cells are hazards), placed by
/// ModelPixelScale and ModelTiepoint or a ModelTransformation without rotation, square cells.
/// The same bytes of the same kind again are the stored terrain (200).
#[utoipa::path(post, path = "/api/v1/terrains", operation_id = "create_terrain", tag = "terrains",
    params(CreateTerrainQuery),
    request_body(content = GeoTiff, content_type = "image/tiff", description = "The GeoTIFF file, at most `--max-terrain-bytes` (64 MiB by default)"),
    responses(
        (status = 201, description = "Stored", body = TerrainView,
            headers(("location" = String, description = "The terrain's URL"))),
        (status = 200, description = "These bytes were already stored as this kind", body = TerrainView),
        (status = 400, description = "Bad query (code invalid_query)", body = Problem),
        (status = 413, description = "Body over `--max-terrain-bytes` (code payload_too_large, details.limit)", body = Problem),
        (status = 415, description = "Not `content-type: image/tiff` (code unsupported_media_type)", body = Problem),
        (status = 422, description = "Not a readable single-band GeoTIFF of this kind, or more cells than `--max-terrain-cells` (code invalid_terrain, the decoder's reason in details.reason)", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<CreateTerrainQuery>,
    TiffBody(bytes): TiffBody,
) -> Result<Response, ApiError> {
    let kind = q.kind.unwrap_or(TerrainKind::Dem).into();
    let created =
        crate::terrains::store_terrain(&state.store, state.config.terrain_limits, kind, bytes)
            .await?;
    Ok(match created {
        Created::New(t) => {
            let mut headers = HeaderMap::new();
            if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/terrains/{}", t.id)) {
                headers.insert(header::LOCATION, v);
            }
            (StatusCode::CREATED, headers, Json(TerrainView::from(t))).into_response()
        }
        Created::Existing(t) => (StatusCode::OK, Json(TerrainView::from(t))).into_response(),
    })
}

/// One terrain's metadata.
#[utoipa::path(get, path = "/api/v1/terrains/{id}", operation_id = "get_terrain", tag = "terrains",
    params(("id" = Uuid, Path, description = "The terrain's id")),
    responses(
        (status = 200, description = "The terrain", body = TerrainView),
        (status = 400, description = "Not a UUID (code invalid_id)", body = Problem),
        (status = 404, description = "No such terrain", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<TerrainId>,
) -> Result<Json<TerrainView>, ApiError> {
    Ok(Json(state.store.get_terrain(id).await?.into()))
}

/// The query of an elevation preview.
#[derive(Clone, Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ElevationQuery {
    /// The longer side of the preview at most, in cells (1 to 1024, default 256).
    #[param(minimum = 1, maximum = 1024)]
    pub max_side: Option<u32>,
}

/// A terrain downsampled for drawing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ElevationView {
    /// Columns.
    pub width: u64,
    /// Rows.
    pub height: u64,
    /// The side of a cell, metres (the terrain's cell size times the block size).
    pub cell_m: f64,
    /// The area the cells cover: the terrain's west and north edges, and as far east and
    /// south as whole cells reach (the last column and row may cover less of the terrain).
    pub bounds: TerrainBoundsView,
    /// The least value, or null when no cell is known.
    pub min: Option<f64>,
    /// The greatest value, or null when no cell is known.
    pub max: Option<f64>,
    /// `width × height` values, row-major from the north edge (row 0 north, column 0 west):
    /// for a DEM the mean elevation (m) of each block's known cells, null when it has none;
    /// for a hazard mask 1 when any cell of the block is a hazard, else 0.
    pub values: Vec<Option<f64>>,
}

impl From<Preview> for ElevationView {
    fn from(p: Preview) -> Self {
        ElevationView {
            width: p.width as u64,
            height: p.height as u64,
            cell_m: p.cell_m,
            bounds: p.bounds.into(),
            min: p.min,
            max: p.max,
            values: p.values,
        }
    }
}

/// A terrain downsampled for the console's map: blocks of whole cells, the longer side at
/// most `max_side`; a DEM's mean elevations (null: unknown), a hazard mask's 0/1 (1: any
/// hazard in the block).
#[utoipa::path(get, path = "/api/v1/terrains/{id}/elevation", operation_id = "get_terrain_elevation", tag = "terrains",
    params(("id" = Uuid, Path, description = "The terrain's id"), ElevationQuery),
    responses(
        (status = 200, description = "The downsampled grid", body = ElevationView),
        (status = 400, description = "Not a UUID (code invalid_id) or max_side out of range (invalid_query)", body = Problem),
        (status = 404, description = "No such terrain", body = Problem),
    ),
    security(("bearer" = [])))]
pub async fn elevation(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<TerrainId>,
    ApiQuery(q): ApiQuery<ElevationQuery>,
) -> Result<Json<ElevationView>, ApiError> {
    let side = q.max_side.map_or(DEFAULT_PREVIEW_SIDE, |n| n as usize);
    if !(1..=MAX_PREVIEW_SIDE).contains(&side) {
        return Err(ApiError::bad_request(
            "invalid_query",
            format!("max_side must be from 1 to {MAX_PREVIEW_SIDE}, found {side}"),
        ));
    }
    let preview =
        crate::terrains::elevation(&state.store, state.config.terrain_limits, id, side).await?;
    Ok(Json(preview.into()))
}
