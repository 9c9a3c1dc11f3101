//! `/api/v1/terrains`: GeoTIFF DEMs and hazard masks made in the test with the terrain
//! crate's encoder, uploaded over real HTTP: stored with their metadata (once per kind and
//! bytes), refused with the decoder's reason (422), by content type (415), by size (413,
//! the route's own limit) and by role (403); read back as metadata and as the downsampled
//! grid the console draws.

use crate::helpers::*;
use reqwest::StatusCode;
use serde_json::Value;
use std::io::Cursor;

/// A 40 × 30 DEM of 0.5 m cells, west edge at x = -10 and north edge at y = 8, a plane
/// rising east and north, with one unknown cell (column 5, row 2).
pub fn sample_dem() -> terrain::Dem {
    terrain::Dem::from_fn(40, 30, 0.5, -10.0, 8.0, |x, y| {
        if (x - -7.25).abs() < 0.1 && (y - 6.75).abs() < 0.1 {
            f32::NAN
        } else {
            (0.1 * x + 0.05 * y + 100.0) as f32
        }
    })
    .unwrap()
}

/// The GeoTIFF bytes of [`sample_dem`].
pub fn sample_dem_bytes() -> Vec<u8> {
    terrain::encode_geotiff(&sample_dem()).unwrap()
}

/// A georeferenced 2 × 2 RGB TIFF: three samples per pixel.
fn three_band_tiff() -> Vec<u8> {
    use tiff::encoder::{TiffEncoder, colortype};
    use tiff::tags::Tag;
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut img = enc.new_image::<colortype::RGB8>(2, 2).unwrap();
    img.encoder()
        .write_tag(Tag::ModelPixelScaleTag, &[1.0f64, 1.0, 0.0][..])
        .unwrap();
    img.encoder()
        .write_tag(
            Tag::ModelTiepointTag,
            &[0.0f64, 0.0, 0.0, 0.0, 2.0, 0.0][..],
        )
        .unwrap();
    img.write_data(&[7u8; 12]).unwrap();
    buf.into_inner()
}

const TIFF: &str = "image/tiff";

/// Uploads `bytes` as a terrain (`query`: `""` or `?kind=...`).
async fn upload(app: &TestApp, query: &str, bytes: Vec<u8>) -> Reply {
    app.post_raw(&format!("/api/v1/terrains{query}"), TIFF, bytes)
        .await
}

#[tokio::test]
async fn a_dem_is_stored_once_and_read_back() {
    let server = spawn_with_roles().await;
    let operator = server.with_key(Some(OPERATOR));
    let viewer = server.with_key(Some(VIEWER));
    let bytes = sample_dem_bytes();
    let r = upload(&operator, "", bytes.clone()).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let t = r.body.clone();
    let id = t["id"].as_str().unwrap().to_string();
    assert_eq!(
        r.headers["location"].to_str().unwrap(),
        format!("/api/v1/terrains/{id}")
    );
    assert_eq!(t["kind"], "dem");
    assert_eq!(
        (t["width"].as_u64(), t["height"].as_u64()),
        (Some(40), Some(30))
    );
    assert_eq!(t["resolution_m"], 0.5);
    assert_eq!(
        t["bounds"],
        serde_json::json!({"min_x": -10.0, "min_y": -7.0, "max_x": 10.0, "max_y": 8.0})
    );
    assert_eq!(t["sha256"], hpom::run::sha256_hex(&bytes));
    assert_eq!(t["bytes"].as_u64(), Some(bytes.len() as u64));
    // The same bytes again: the stored terrain. As a hazard mask: another terrain.
    let again = upload(&operator, "", bytes.clone()).await;
    assert_eq!(again.status, StatusCode::OK, "{}", again.text);
    assert_eq!(again.body, t);
    let mask = upload(&operator, "?kind=hazards", bytes.clone()).await;
    assert_eq!(mask.status, StatusCode::CREATED, "{}", mask.text);
    assert_eq!(mask.body["kind"], "hazards");
    assert_ne!(mask.body["id"], t["id"]);
    // A viewer reads it, but may not upload.
    let got = viewer.get(&format!("/api/v1/terrains/{id}")).await;
    assert_eq!(got.status, StatusCode::OK, "{}", got.text);
    assert_eq!(got.body, t);
    assert_problem(
        &upload(&viewer, "", bytes.clone()).await,
        StatusCode::FORBIDDEN,
        "forbidden",
    );
    assert_problem(
        &upload(&server, "", bytes).await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    );
    assert_problem(
        &viewer
            .get(&format!("/api/v1/terrains/{}", uuid::Uuid::now_v7()))
            .await,
        StatusCode::NOT_FOUND,
        "not_found",
    );
    assert_problem(
        &viewer.get("/api/v1/terrains/nope").await,
        StatusCode::BAD_REQUEST,
        "invalid_id",
    );
    server.stop().await;
}

#[tokio::test]
async fn the_elevation_preview_is_the_dem_in_blocks_from_the_north() {
    let app = spawn_app().await;
    let dem = sample_dem();
    let r = upload(&app, "", sample_dem_bytes()).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let id = r.body["id"].as_str().unwrap().to_string();
    // Whole: every cell, row 0 north, the unknown cell null.
    let full = app.get(&format!("/api/v1/terrains/{id}/elevation")).await;
    assert_eq!(full.status, StatusCode::OK, "{}", full.text);
    let p = &full.body;
    assert_eq!(
        (p["width"].as_u64(), p["height"].as_u64()),
        (Some(40), Some(30))
    );
    assert_eq!(p["cell_m"], 0.5);
    assert_eq!(p["bounds"], r.body["bounds"]);
    let values = p["values"].as_array().unwrap();
    assert_eq!(values.len(), 40 * 30);
    for (i, v) in values.iter().enumerate() {
        let z = dem.elevations()[i];
        if z.is_nan() {
            assert!(v.is_null(), "cell {i}: {v}");
        } else {
            assert!(
                (v.as_f64().unwrap() - f64::from(z)).abs() < 1e-3,
                "cell {i}: {v} {z}"
            );
        }
    }
    assert!(values[2 * 40 + 5].is_null(), "the unknown cell");
    // North-west corner first: the centre (-9.75, 7.75).
    let nw = 0.1 * -9.75 + 0.05 * 7.75 + 100.0;
    assert!(
        (values[0].as_f64().unwrap() - nw).abs() < 1e-3,
        "{}",
        values[0]
    );
    let (min, max) = (p["min"].as_f64().unwrap(), p["max"].as_f64().unwrap());
    assert!(min < nw && nw < max, "{min} {max}");
    // At most 16 a side: blocks of 3 cells, 14 × 10, the bounds as far as whole blocks go.
    let small = app
        .get(&format!("/api/v1/terrains/{id}/elevation?max_side=16"))
        .await;
    assert_eq!(small.status, StatusCode::OK, "{}", small.text);
    let s = &small.body;
    assert_eq!(
        (s["width"].as_u64(), s["height"].as_u64()),
        (Some(14), Some(10))
    );
    assert_eq!(s["cell_m"], 1.5);
    assert_eq!(s["values"].as_array().unwrap().len(), 140);
    assert_eq!(s["bounds"]["max_x"], 11.0);
    assert_eq!(s["bounds"]["min_y"], -7.0);
    // A hazard mask: 0/1, 1 where any cell of the block is a hazard.
    let mask =
        terrain::HazardMask::from_fn(4, 4, 1.0, 0.0, 4.0, |x, y| x < 1.0 && y > 3.0).unwrap();
    let m = upload(
        &app,
        "?kind=hazards",
        terrain::encode_hazard_geotiff(&mask).unwrap(),
    )
    .await;
    assert_eq!(m.status, StatusCode::CREATED, "{}", m.text);
    let mid = m.body["id"].as_str().unwrap();
    let mp = app
        .get(&format!("/api/v1/terrains/{mid}/elevation?max_side=2"))
        .await;
    assert_eq!(mp.status, StatusCode::OK, "{}", mp.text);
    assert_eq!(mp.body["values"], serde_json::json!([1.0, 0.0, 0.0, 0.0]));
    assert_eq!(
        (mp.body["min"].as_f64(), mp.body["max"].as_f64()),
        (Some(0.0), Some(1.0))
    );
    for bad in ["0", "1025", "x"] {
        assert_problem(
            &app.get(&format!("/api/v1/terrains/{id}/elevation?max_side={bad}"))
                .await,
            StatusCode::BAD_REQUEST,
            "invalid_query",
        );
    }
    assert_problem(
        &app.get(&format!(
            "/api/v1/terrains/{}/elevation",
            uuid::Uuid::now_v7()
        ))
        .await,
        StatusCode::NOT_FOUND,
        "not_found",
    );
    app.stop().await;
}

#[tokio::test]
async fn unreadable_terrains_are_refused_with_the_reason() {
    let app = spawn_with(|c| c.terrain_limits.max_cells = 1000).await;
    let problem = |r: &Reply| -> (String, Value) {
        assert_problem(r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_terrain");
        (
            r.body["message"].as_str().unwrap().to_string(),
            r.body["details"].clone(),
        )
    };
    let (message, details) = problem(&upload(&app, "", three_band_tiff()).await);
    assert!(
        message.contains("not a single-band GeoTIFF: 3 samples per pixel"),
        "{message}"
    );
    assert_eq!(details["kind"], "dem");
    assert_eq!(
        details["reason"],
        "not a single-band GeoTIFF: 3 samples per pixel"
    );
    let (message, _) = problem(&upload(&app, "?kind=hazards", three_band_tiff()).await);
    assert!(message.contains("hazard mask"), "{message}");
    let (message, _) = problem(&upload(&app, "", b"not a tiff at all".to_vec()).await);
    assert!(message.contains("not a TIFF"), "{message}");
    let (message, _) = problem(&upload(&app, "", Vec::new()).await);
    assert!(message.contains("not a TIFF"), "{message}");
    // More cells than --max-terrain-cells (40 × 30 > 1000).
    let (message, _) = problem(&upload(&app, "", sample_dem_bytes()).await);
    assert!(message.contains("the limit is 1000 cells"), "{message}");
    // A hazard mask's u8 samples are no DEM.
    let mask = terrain::HazardMask::from_fn(2, 2, 1.0, 0.0, 2.0, |_, _| true).unwrap();
    let (message, _) =
        problem(&upload(&app, "", terrain::encode_hazard_geotiff(&mask).unwrap()).await);
    assert!(message.contains("float32 or float64"), "{message}");
    // Not a GeoTIFF by its content type; an unknown kind.
    for ct in ["application/octet-stream", "application/json", "image/png"] {
        let r = app
            .post_raw("/api/v1/terrains", ct, sample_dem_bytes())
            .await;
        assert_problem(
            &r,
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
        );
    }
    let r = app
        .post_raw(
            "/api/v1/terrains",
            "image/tiff; application=geotiff",
            three_band_tiff(),
        )
        .await;
    assert_eq!(
        r.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "a parameter is fine: {}",
        r.text
    );
    assert_problem(
        &upload(&app, "?kind=slope", sample_dem_bytes()).await,
        StatusCode::BAD_REQUEST,
        "invalid_query",
    );
    app.stop().await;
}

/// The upload's body limit is its own option, not `--body-limit`.
#[tokio::test]
async fn terrain_uploads_have_their_own_size_limit() {
    let app = spawn_with(|c| {
        c.body_limit = 4096;
        c.max_terrain_bytes = 16 * 1024;
    })
    .await;
    let bytes = sample_dem_bytes();
    assert!(
        bytes.len() > 4096 && bytes.len() < 16 * 1024,
        "{}",
        bytes.len()
    );
    let r = upload(&app, "", bytes).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let r = upload(&app, "", vec![0u8; 16 * 1024 + 1]).await;
    assert_problem(&r, StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large");
    assert_eq!(r.body["details"]["limit"], 16 * 1024);
    // JSON routes keep the server's body limit.
    let r = app
        .post_raw("/api/v1/jobs", "application/json", vec![b' '; 5000])
        .await;
    assert_problem(&r, StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large");
    assert_eq!(r.body["details"]["limit"], 4096);
    app.stop().await;
}

/// A DEM under the CE-4 waypoints (x from -55 to -15, y from -10 to 8, 0.5 m cells): a
/// plane rising 2 cm a metre to the east.
fn ce4_dem() -> Vec<u8> {
    let dem =
        terrain::Dem::from_fn(80, 36, 0.5, -55.0, 8.0, |x, _| (10.0 + 0.02 * x) as f32).unwrap();
    terrain::encode_geotiff(&dem).unwrap()
}

/// The CE-4 scenario over a stored DEM instead of its edges.
fn ce4_over(dem: &str) -> Value {
    let mut scenario = ce4_scenario();
    scenario["name"] = serde_json::json!("ce4-over-a-stored-dem");
    let map = scenario["map"].as_object_mut().unwrap();
    map.remove("edges");
    map.insert("terrain".into(), serde_json::json!({"dem": dem}));
    scenario
}

/// A job whose scenario names a stored DEM is checked against it, and its session plans
/// the moves over it: every move of the accepted plan has a path whose heights are the DEM's.
#[tokio::test]
async fn a_job_over_a_stored_dem_plans_its_moves_on_it() {
    use crate::sessions::{drive, session_for};
    let app = spawn_app().await;
    let r = upload(&app, "", ce4_dem()).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    let id = r.body["id"].as_str().unwrap().to_string();
    let session = session_for(
        &app,
        ce4_over(&format!("terrain:{id}")),
        serde_json::json!({"timeout_seconds": 60, "first_only": true}),
    )
    .await;
    let s = drive(&app, &session, std::time::Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");
    let n = s["iteration"].as_i64().unwrap();
    let t = app
        .get(&format!(
            "/api/v1/sessions/{session}/iterations/{n}/timeline"
        ))
        .await;
    assert_eq!(t.status, StatusCode::OK, "{}", t.text);
    let moves: Vec<&Value> = t.body["behaviors"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b.get("path").is_some_and(|p| !p.is_null()))
        .collect();
    assert_eq!(moves.len(), 3, "S1 to S2 to S3 to the target: {}", t.text);
    for b in moves {
        let path = b["path"].as_array().unwrap();
        assert!(path.len() >= 2, "{b}");
        for p in path {
            let (x, z) = (p["x"].as_f64().unwrap(), p["z"].as_f64().unwrap());
            assert!(
                (z - (10.0 + 0.02 * x)).abs() < 0.05,
                "{} at x {x}: z {z}",
                b["id"]
            );
        }
        assert!(b["path_length_m"].as_f64().unwrap() > 5.0, "{b}");
    }
    app.stop().await;
}

/// What a job's scenario may name as a DEM: `terrain:ID` of a stored DEM under its
/// waypoints; anything else is refused naming the field.
#[tokio::test]
async fn a_job_names_a_stored_dem_or_is_refused() {
    let app = spawn_app().await;
    create_library(&app, "yutu2", "1").await;
    let job = |scenario: Value| serde_json::json!({"library": {"name": "yutu2", "version": "1"}, "scenario": scenario});
    let dem = upload(&app, "", ce4_dem()).await.body["id"]
        .as_str()
        .unwrap()
        .to_string();
    let mask = terrain::HazardMask::from_fn(4, 4, 1.0, -40.0, 0.0, |_, _| false).unwrap();
    let mask = upload(
        &app,
        "?kind=hazards",
        terrain::encode_hazard_geotiff(&mask).unwrap(),
    )
    .await;
    let mask = mask.body["id"].as_str().unwrap().to_string();
    let elsewhere = upload(&app, "", sample_dem_bytes()).await.body["id"]
        .as_str()
        .unwrap()
        .to_string();
    let cases = [
        (
            "dem.tif".to_string(),
            "invalid_scenario",
            "/scenario/map/terrain/dem",
            "terrain:ID",
        ),
        (
            "terrain:nope".into(),
            "invalid_scenario",
            "/scenario/map/terrain/dem",
            "terrain:ID",
        ),
        (
            format!("terrain:{}", uuid::Uuid::now_v7()),
            "unknown_terrain",
            "/scenario/map/terrain/dem",
            "no terrain",
        ),
        (
            format!("terrain:{mask}"),
            "invalid_scenario",
            "/scenario/map/terrain/dem",
            "not a dem",
        ),
        (
            format!("terrain:{elsewhere}"),
            "invalid_scenario",
            "/scenario/map/waypoints/0",
            "off the DEM",
        ),
    ];
    for (name, code, pointer, says) in cases {
        let r = app.post("/api/v1/jobs", &job(ce4_over(&name))).await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, code);
        assert_eq!(
            r.body["details"]["errors"][0]["path"], pointer,
            "{name}: {}",
            r.text
        );
        assert!(
            r.body["message"].as_str().unwrap().contains(says),
            "{name}: {}",
            r.text
        );
    }
    // A hazard mask must be one.
    let mut scenario = ce4_over(&format!("terrain:{dem}"));
    scenario["map"]["terrain"]["hazards"] = serde_json::json!(format!("terrain:{dem}"));
    let r = app.post("/api/v1/jobs", &job(scenario)).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_scenario");
    assert_eq!(
        r.body["details"]["errors"][0]["path"],
        "/scenario/map/terrain/hazards"
    );
    let mut scenario = ce4_over(&format!("terrain:{dem}"));
    scenario["map"]["terrain"]["hazards"] = serde_json::json!(format!("terrain:{mask}"));
    let r = app.post("/api/v1/jobs", &job(scenario)).await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    app.stop().await;
}
