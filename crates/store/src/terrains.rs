//! Terrains: uploaded GeoTIFF rasters (a DEM or a hazard mask) that scenarios name as
//! `terrain:ID`, kept as uploaded with the metadata decoding found. One row per kind and
//! SHA-256 of the bytes; immutable once stored.

use crate::libraries::Created;
use crate::{Result, Store, StoreError, TerrainId, Timestamp, parse_id};
use std::fmt;
use std::str::FromStr;

/// What a terrain raster is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TerrainKind {
    /// A digital elevation model (`dem`): one elevation in metres per cell.
    Dem,
    /// A hazard mask (`hazards`): nonzero cells are hazards.
    Hazards,
}

impl TerrainKind {
    /// The stored (and API) name: `dem` or `hazards`.
    pub fn as_str(self) -> &'static str {
        match self {
            TerrainKind::Dem => "dem",
            TerrainKind::Hazards => "hazards",
        }
    }
}

impl fmt::Display for TerrainKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for TerrainKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s {
            "dem" => Ok(TerrainKind::Dem),
            "hazards" => Ok(TerrainKind::Hazards),
            other => Err(format!("{other:?} is not a terrain kind (dem, hazards)")),
        }
    }
}

/// Where a raster lies in the site frame (x east, y north, metres): its outer edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainBounds {
    /// The west edge.
    pub min_x: f64,
    /// The south edge.
    pub min_y: f64,
    /// The east edge.
    pub max_x: f64,
    /// The north edge.
    pub max_y: f64,
}

/// A terrain to store: the bytes as uploaded and what decoding them found.
#[derive(Clone, Debug, PartialEq)]
pub struct NewTerrain {
    /// DEM or hazard mask.
    pub kind: TerrainKind,
    /// The SHA-256 of `bytes`, 64 lower-case hex digits.
    pub sha256: String,
    /// Width in cells.
    pub width: u64,
    /// Height in cells.
    pub height: u64,
    /// Cell size, metres.
    pub resolution_m: f64,
    /// The raster's edges.
    pub bounds: TerrainBounds,
    /// The GeoTIFF bytes.
    pub bytes: Vec<u8>,
}

/// A stored terrain's metadata (its bytes: [`Store::get_terrain_bytes`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    /// Its id.
    pub id: TerrainId,
    /// DEM or hazard mask.
    pub kind: TerrainKind,
    /// When it was stored.
    pub created_at: Timestamp,
    /// The SHA-256 of the bytes.
    pub sha256: String,
    /// How many bytes.
    pub byte_length: u64,
    /// Width in cells.
    pub width: u64,
    /// Height in cells.
    pub height: u64,
    /// Cell size, metres.
    pub resolution_m: f64,
    /// The raster's edges.
    pub bounds: TerrainBounds,
}

#[derive(sqlx::FromRow)]
struct Row {
    id: String,
    kind: String,
    created_at: i64,
    sha256: String,
    byte_length: i64,
    width: i64,
    height: i64,
    resolution_m: f64,
    min_x: f64,
    min_y: f64,
    max_x: f64,
    max_y: f64,
}

/// The columns of [`Row`], for `concat!`.
macro_rules! columns {
    () => {
        "id, kind, created_at, sha256, byte_length, width, height, resolution_m, \
         min_x, min_y, max_x, max_y"
    };
}

impl Row {
    fn into_terrain(self) -> Result<Terrain> {
        let count = |column: &str, v: i64| {
            u64::try_from(v).map_err(|_| StoreError::Corrupt(format!("terrains.{column} is {v}")))
        };
        Ok(Terrain {
            id: parse_id("terrain", &self.id)?,
            kind: self
                .kind
                .parse()
                .map_err(|e| StoreError::Corrupt(format!("terrains.kind: {e}")))?,
            created_at: Timestamp(self.created_at),
            sha256: self.sha256,
            byte_length: count("byte_length", self.byte_length)?,
            width: count("width", self.width)?,
            height: count("height", self.height)?,
            resolution_m: self.resolution_m,
            bounds: TerrainBounds {
                min_x: self.min_x,
                min_y: self.min_y,
                max_x: self.max_x,
                max_y: self.max_y,
            },
        })
    }
}

/// A count as the integer column that holds it.
fn column_int(what: &str, v: u64) -> Result<i64> {
    i64::try_from(v).map_err(|_| StoreError::Constraint(format!("{what} {v} is out of range")))
}

impl Store {
    /// Stores a terrain. Bytes of the same kind and SHA-256 already stored are that row, as
    /// [`Created::Existing`] (nothing is written; its id and time are the first upload's).
    #[tracing::instrument(skip_all, fields(kind = %new.kind, bytes = new.bytes.len()))]
    pub async fn create_terrain(&self, new: NewTerrain) -> Result<Created<Terrain>> {
        if let Some(t) = self.find_terrain(new.kind, &new.sha256).await? {
            return Ok(Created::Existing(t));
        }
        let terrain = Terrain {
            id: TerrainId::new(),
            kind: new.kind,
            created_at: Timestamp::now(),
            byte_length: u64::try_from(new.bytes.len()).unwrap_or(u64::MAX),
            sha256: new.sha256,
            width: new.width,
            height: new.height,
            resolution_m: new.resolution_m,
            bounds: new.bounds,
        };
        let mut tx = self.write_tx().await?;
        // Another upload of the same bytes may have come first (several servers on one
        // PostgreSQL database): then nothing is inserted and that row is the answer.
        let done = sqlx::query(
            "INSERT INTO terrains (id, kind, created_at, sha256, byte_length, width, height,
                 resolution_m, min_x, min_y, max_x, max_y, data)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13)
             ON CONFLICT (kind, sha256) DO NOTHING",
        )
        .bind(terrain.id.to_string())
        .bind(terrain.kind.as_str())
        .bind(terrain.created_at.0)
        .bind(&terrain.sha256)
        .bind(column_int("byte length", terrain.byte_length)?)
        .bind(column_int("width", terrain.width)?)
        .bind(column_int("height", terrain.height)?)
        .bind(terrain.resolution_m)
        .bind(terrain.bounds.min_x)
        .bind(terrain.bounds.min_y)
        .bind(terrain.bounds.max_x)
        .bind(terrain.bounds.max_y)
        .bind(new.bytes)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        if done.rows_affected() == 1 {
            return Ok(Created::New(terrain));
        }
        match self.find_terrain(terrain.kind, &terrain.sha256).await? {
            Some(t) => Ok(Created::Existing(t)),
            None => Err(StoreError::Constraint(
                "the terrain was neither inserted nor found".into(),
            )),
        }
    }

    /// The terrain of this kind and SHA-256, if stored.
    async fn find_terrain(&self, kind: TerrainKind, sha256: &str) -> Result<Option<Terrain>> {
        let row: Option<Row> = sqlx::query_as(concat!(
            "SELECT ",
            columns!(),
            " FROM terrains WHERE kind = $1 AND sha256 = $2"
        ))
        .bind(kind.as_str())
        .bind(sha256)
        .fetch_optional(&self.pool)
        .await?;
        row.map(Row::into_terrain).transpose()
    }

    /// The metadata of the terrain with this id.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn get_terrain(&self, id: TerrainId) -> Result<Terrain> {
        let row: Option<Row> = sqlx::query_as(concat!(
            "SELECT ",
            columns!(),
            " FROM terrains WHERE id = $1"
        ))
        .bind(id.to_string())
        .fetch_optional(&self.pool)
        .await?;
        row.ok_or_else(|| StoreError::NotFound {
            what: "terrain",
            id: id.to_string(),
        })?
        .into_terrain()
    }

    /// The GeoTIFF bytes of the terrain with this id, as uploaded.
    #[tracing::instrument(skip_all, fields(%id))]
    pub async fn get_terrain_bytes(&self, id: TerrainId) -> Result<Vec<u8>> {
        let row: Option<(Vec<u8>,)> = sqlx::query_as("SELECT data FROM terrains WHERE id = $1")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.map(|(bytes,)| bytes)
            .ok_or_else(|| StoreError::NotFound {
                what: "terrain",
                id: id.to_string(),
            })
    }
}
