//! The terrain team's rasters, read into the scenario's map.
//!
//! A scenario names its DEM and hazard mask (`map.terrain`); the caller, which does the I/O,
//! hands [`attach`] the bytes of each name, and the map then holds a
//! [`::terrain::TerrainModel`] built with the library's drive limits. The path planner plans
//! over it and the rover's attitude where it stands comes from it (design:
//! docs/design/terrain.md).

use crate::check::Compiled;
use crate::model::DriveModel;
use crate::scenario::{LoadedTerrain, Scenario};
use ::terrain::{DecodeLimits, RoverLimits, TerrainModel};
use std::sync::Arc;

/// A raster of the scenario that could not be read or does not fit the map.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{pointer} ('{name}'): {message}")]
pub struct AttachError {
    /// JSON pointer into the scenario (`/map/terrain/dem`).
    pub pointer: String,
    /// The name the scenario gives (a file or `terrain:ID`).
    pub name: String,
    /// What is wrong.
    pub message: String,
}

/// The raster names a scenario's map gives (the DEM first), for the caller to fetch.
pub fn references(scenario: &Scenario) -> Vec<String> {
    let Some(t) = &scenario.map.terrain else {
        return Vec::new();
    };
    std::iter::once(t.dem.clone())
        .chain(t.hazards.clone())
        .collect()
}

/// Reads the scenario's rasters (`read` gives a name's bytes) into its map, with the
/// library's drive limits. Every waypoint must lie on the DEM. Without `map.terrain` it does
/// nothing.
pub fn attach(
    compiled: &Compiled,
    scenario: &mut Scenario,
    read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    limits: &DecodeLimits,
) -> Result<(), AttachError> {
    let Some(t) = &scenario.map.terrain else {
        return Ok(());
    };
    let fault = |pointer: &str, name: &str, message: String| AttachError {
        pointer: pointer.into(),
        name: name.into(),
        message,
    };
    let dem_bytes = read(&t.dem).map_err(|m| fault("/map/terrain/dem", &t.dem, m))?;
    let dem = ::terrain::decode_geotiff(&dem_bytes, limits)
        .map_err(|e| fault("/map/terrain/dem", &t.dem, e.to_string()))?;
    let hazards = match &t.hazards {
        Some(name) => {
            let bytes = read(name).map_err(|m| fault("/map/terrain/hazards", name, m))?;
            Some(
                ::terrain::decode_hazard_geotiff(&bytes, limits)
                    .map_err(|e| fault("/map/terrain/hazards", name, e.to_string()))?,
            )
        }
        None => None,
    };
    let model = TerrainModel::new(
        dem,
        hazards.as_ref(),
        rover_limits(&compiled.library.rover.drive),
    )
    .map_err(|e| fault("/map/terrain/dem", &t.dem, e.to_string()))?;
    check_waypoints(scenario, &model, &t.dem)?;
    if let Some(t) = &mut scenario.map.terrain {
        t.loaded = Some(LoadedTerrain(Arc::new(model)));
    }
    Ok(())
}

/// The path planner's limits from the library's drive model.
pub fn rover_limits(drive: &DriveModel) -> RoverLimits {
    RoverLimits {
        max_slope_deg: drive.max_slope_deg,
        max_step_m: drive.max_step_m,
        footprint_radius_m: drive.footprint_radius_m,
        max_roughness_m: drive.max_roughness_m,
        ..RoverLimits::default()
    }
}

/// Every waypoint on the DEM: a point off it could never be reached or left.
fn check_waypoints(
    scenario: &Scenario,
    model: &TerrainModel,
    dem: &str,
) -> Result<(), AttachError> {
    let b = model.dem().bounds();
    for (i, w) in scenario.map.waypoints.iter().enumerate() {
        if !(b.min_x..=b.max_x).contains(&w.x) || !(b.min_y..=b.max_y).contains(&w.y) {
            return Err(AttachError {
                pointer: format!("/map/waypoints/{i}"),
                name: dem.into(),
                message: format!(
                    "waypoint '{}' at ({}, {}) is off the DEM, which covers x {}..{} and y {}..{}",
                    w.name, w.x, w.y, b.min_x, b.max_x, b.min_y, b.max_y
                ),
            });
        }
    }
    Ok(())
}

/// The rover's pitch and roll (degrees) standing at `(x, y)` with `heading_deg` (from
/// north through east), from the plane under its footprint; `None` off known ground.
pub fn attitude(model: &TerrainModel, x: f64, y: f64, heading_deg: f64) -> Option<(f64, f64)> {
    let a = model.attitude_at(x, y, heading_deg.to_radians())?;
    Some((a.pitch_deg, a.roll_deg))
}
