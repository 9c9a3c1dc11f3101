//! Terrain in: CE-4 over a DEM of its own (written as GeoTIFF by this file, and kept in
//! `tests/scenarios/ce4-terrain/`), with a boulder on the straight line and a crater
//! beside it. The plan keeps Table 1's shape; every move carries its path with elevations,
//! and the path keeps clear of the boulder; a target walled in by cliffs waits for revision
//! with the finding that says so; a slope facing away from the Sun costs the rover charge.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use common::{dir, run_json};
use hpom::{Registry, Stage};
use serde_json::Value as Json;
use std::path::Path;

/// The DEM's frame: 0.2 m cells over x −55..−15, y −12..10 (the CE-4 waypoints lie on
/// y ≈ −1 between x −45 and −27).
const WEST: f64 = -55.0;
const NORTH: f64 = 10.0;
const RES: f64 = 0.2;
const WIDTH: usize = 200;
const HEIGHT: usize = 110;

/// The boulder the terrain team flagged, on the line from S1 to S2.
const BOULDER: (f64, f64, f64) = (-29.6, -1.05, 0.4);

/// Ground that rises gently to the west with a low swell, and a crater south of S2–S3.
fn ce4_elevation(x: f64, y: f64) -> f32 {
    let base = -0.02 * x + 0.05 * (0.3 * x).sin() * (0.2 * y).cos();
    let (cx, cy, r) = (-35.2, -6.5, 3.0);
    let d = (x - cx).hypot(y - cy);
    let crater = if d < r {
        -0.6 * (1.0 - (d / r).powi(2))
    } else if d < 1.6 * r {
        0.15 * (1.0 - (d - r) / (0.6 * r))
    } else {
        0.0
    };
    (base + crater) as f32
}

fn ce4_dem() -> terrain::Dem {
    terrain::Dem::from_fn(WIDTH, HEIGHT, RES, WEST, NORTH, ce4_elevation).unwrap()
}

fn ce4_hazards() -> terrain::HazardMask {
    terrain::HazardMask::from_fn(WIDTH, HEIGHT, RES, WEST, NORTH, |x, y| {
        (x - BOULDER.0).hypot(y - BOULDER.1) <= BOULDER.2
    })
    .unwrap()
}

fn terrain_dir() -> std::path::PathBuf {
    dir().join("../ce4-terrain")
}

/// The committed rasters are the ones this code writes (`HPOM_REGENERATE=1` writes them).
#[test]
fn the_ce4_rasters_are_the_ones_this_file_generates() {
    let dem = terrain::encode_geotiff(&ce4_dem()).unwrap();
    let hazards = terrain::encode_hazard_geotiff(&ce4_hazards()).unwrap();
    let d = terrain_dir();
    if std::env::var_os("HPOM_REGENERATE").is_some() {
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("dem.tif"), &dem).unwrap();
        std::fs::write(d.join("hazards.tif"), &hazards).unwrap();
    }
    assert_eq!(std::fs::read(d.join("dem.tif")).unwrap(), dem, "dem.tif");
    assert_eq!(
        std::fs::read(d.join("hazards.tif")).unwrap(),
        hazards,
        "hazards.tif"
    );
}

/// CE-4's scenario with the DEM and hazard mask as its map's terrain, and no edges.
fn terrain_scenario() -> Json {
    let sc: Json = serde_json::from_str(
        &std::fs::read_to_string(terrain_dir().join("scenario.json")).unwrap(),
    )
    .unwrap();
    assert!(sc["map"].get("edges").is_none(), "a DEM needs no edges");
    sc
}

/// Loads `sc` with its rasters read from `files` (name → bytes).
fn load_with_rasters(
    sc: &Json,
    files: &dyn Fn(&str) -> Option<Vec<u8>>,
) -> (hpom::Compiled, hpom::Scenario) {
    let lib_text = std::fs::read_to_string(dir().join("library.json")).unwrap();
    let (lib, mut scenario) = hpom::load(&lib_text, &sc.to_string(), &Registry::builtin())
        .unwrap_or_else(|e| panic!("{e}"));
    let mut read = |name: &str| files(name).ok_or_else(|| format!("no file {name}"));
    hpom::terrain::attach(
        &lib,
        &mut scenario,
        &mut read,
        &terrain::DecodeLimits::default(),
    )
    .unwrap();
    (lib, scenario)
}

fn from_disk(name: &str) -> Option<Vec<u8>> {
    std::fs::read(terrain_dir().join(name)).ok()
}

fn run(lib: &hpom::Compiled, sc: &hpom::Scenario) -> (hpom::RunOutput, hpom::Session) {
    let registry = Registry::builtin();
    let session = hpom::run_with_budget(lib, sc, &registry).unwrap();
    let job = hpom::expand::job_of(&lib.library, sc);
    (hpom::output(&job, &session), session)
}

/// Whether the segment a–b passes within `clearance` of the point c (horizontally).
fn passes_within(a: (f64, f64), b: (f64, f64), c: (f64, f64), clearance: f64) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 == 0.0 {
        0.0
    } else {
        (((c.0 - a.0) * dx + (c.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    };
    (a.0 + t * dx - c.0).hypot(a.1 + t * dy - c.1) < clearance
}

#[test]
fn ce4_over_its_dem_keeps_table_1s_shape_and_drives_around_the_boulder() {
    let (graph, _) = run_json(
        &serde_json::from_str(&std::fs::read_to_string(dir().join("scenario.json")).unwrap())
            .unwrap(),
    );
    let (lib, sc) = load_with_rasters(&terrain_scenario(), &from_disk);
    let (out, session) = run(&lib, &sc);
    assert_eq!(session.stage, Stage::Accepted, "{:?}", out.infeasibility);
    let kinds = |o: &hpom::RunOutput| -> Vec<String> {
        o.behaviors.iter().map(|b| b.behavior.clone()).collect()
    };
    assert_eq!(
        kinds(&out),
        kinds(&graph),
        "the same behaviors in the same order"
    );
    let moves: Vec<_> = out.behaviors.iter().filter(|b| b.path.is_some()).collect();
    assert_eq!(moves.len(), 3, "S1→S2→S3→target");
    for b in &moves {
        let p = b.path.as_ref().unwrap();
        assert!(p.path.len() >= 2);
        let (a, z) = (p.path[0], p.path[p.path.len() - 1]);
        let straight = (z.x - a.x).hypot(z.y - a.y);
        assert!(p.path_length_m >= straight - 1e-6, "{} no shorter", b.id);
        assert!(p.path.iter().all(|q| q.z != 0.0), "elevations from the DEM");
        assert!(p.max_slope_deg > 0.0 && p.max_slope_deg <= 20.0);
        // Clear of the boulder by its radius and the footprint's (0.75 m), less a cell
        // for the raster's steps.
        for w in p.path.windows(2) {
            assert!(
                !passes_within(
                    (w[0].x, w[0].y),
                    (w[1].x, w[1].y),
                    (BOULDER.0, BOULDER.1),
                    BOULDER.2 + 0.75 - RES
                ),
                "{} passes the boulder: {:?}",
                b.id,
                p.path
            );
        }
    }
    let first = moves[0].path.as_ref().unwrap();
    assert!(
        first.path.len() > 2,
        "the first move bends round the boulder"
    );
}

/// A cliff ring around the target: no path, and the operator is told why.
#[test]
fn a_target_walled_in_by_cliffs_waits_for_revision_with_the_reason() {
    let target = (-45.1, -1.1);
    let walled = terrain::Dem::from_fn(WIDTH, HEIGHT, RES, WEST, NORTH, |x, y| {
        let d = (x - target.0).hypot(y - target.1);
        ce4_elevation(x, y) + if (2.0..2.6).contains(&d) { 3.0 } else { 0.0 }
    })
    .unwrap();
    let bytes = terrain::encode_geotiff(&walled).unwrap();
    let files = move |name: &str| {
        if name.ends_with("dem.tif") {
            Some(bytes.clone())
        } else {
            from_disk(name)
        }
    };
    let (lib, sc) = load_with_rasters(&terrain_scenario(), &files);
    let (out, session) = run(&lib, &sc);
    assert_eq!(session.stage, Stage::AwaitingRevision);
    let inf = out.infeasibility.expect("a finding");
    let text = serde_json::to_string(&inf).unwrap();
    assert!(
        text.contains("no traversable path from S3 to target: enclosed by slopes over 20°"),
        "{text}"
    );
    assert!(text.contains("short)"), "the nearest point: {text}");
}

/// A raster that is not a GeoTIFF is refused with the map's pointer, not read as ground.
#[test]
fn a_dem_that_is_not_a_geotiff_is_refused_naming_the_field() {
    let lib_text = std::fs::read_to_string(dir().join("library.json")).unwrap();
    let (lib, mut sc) = hpom::load(
        &lib_text,
        &terrain_scenario().to_string(),
        &Registry::builtin(),
    )
    .unwrap();
    let mut read = |_: &str| Ok(b"not a tiff".to_vec());
    let err = hpom::terrain::attach(&lib, &mut sc, &mut read, &terrain::DecodeLimits::default())
        .unwrap_err();
    assert_eq!(err.pointer, "/map/terrain/dem");
    assert!(Path::new(&err.name).ends_with("dem.tif"), "{err}");
}
