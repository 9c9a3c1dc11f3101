//! GeoTIFF decoding and encoding: round trips, refusals, and garbage that must not panic.
#![allow(clippy::unwrap_used)]

use std::io::Cursor;

use terrain::{
    DecodeLimits, Dem, HazardMask, TerrainError, decode_geotiff, decode_hazard_geotiff,
    encode_geotiff, encode_hazard_geotiff,
};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

fn sample_dem() -> Dem {
    Dem::from_fn(7, 5, 0.5, 100.0, 250.0, |x, y| {
        if x > 103.0 && y < 248.5 {
            f32::NAN
        } else {
            (x * 0.1 + y * 0.01) as f32
        }
    })
    .unwrap()
}

/// A TIFF written straight with the `tiff` encoder, with chosen georeference tags.
fn raw_tiff<C: colortype::ColorType>(
    w: u32,
    h: u32,
    data: &[C::Inner],
    tags: &[(Tag, Vec<f64>)],
) -> Vec<u8>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut img = enc.new_image::<C>(w, h).unwrap();
    for (tag, values) in tags {
        img.encoder().write_tag(*tag, &values[..]).unwrap();
    }
    img.write_data(data).unwrap();
    buf.into_inner()
}

fn georef_tags() -> Vec<(Tag, Vec<f64>)> {
    vec![
        (Tag::ModelPixelScaleTag, vec![2.0, 2.0, 0.0]),
        (Tag::ModelTiepointTag, vec![0.0, 0.0, 0.0, 10.0, 20.0, 0.0]),
    ]
}

#[test]
fn dem_round_trips_with_nodata_and_georeference() {
    let dem = sample_dem();
    let bytes = encode_geotiff(&dem).unwrap();
    let back = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap();
    assert_eq!(back.width(), 7);
    assert_eq!(back.height(), 5);
    assert_eq!(back.georef(), dem.georef());
    assert_eq!(back.bounds(), dem.bounds());
    for (a, b) in dem.elevations().iter().zip(back.elevations()) {
        assert!(a == b || (a.is_nan() && b.is_nan()), "{a} vs {b}");
    }
    assert!(back.elevations().iter().any(|z| z.is_nan()));
}

#[test]
fn explicit_nodata_value_maps_to_unknown() {
    let dem = Dem::new(
        *sample_dem().georef(),
        2,
        1,
        vec![1.0, -9999.0],
        Some(-9999.0),
    )
    .unwrap();
    let back = decode_geotiff(&encode_geotiff(&dem).unwrap(), &DecodeLimits::default()).unwrap();
    assert_eq!(back.nodata(), Some(-9999.0));
    assert_eq!(back.cell_elevation((0, 0)), Some(1.0));
    assert_eq!(back.cell_elevation((1, 0)), None);
}

#[test]
fn cell_world_conversions_and_bilinear() {
    let dem = Dem::from_fn(4, 3, 2.0, 10.0, 20.0, |x, _| x as f32).unwrap();
    assert_eq!(dem.cell_center((0, 0)), (11.0, 19.0));
    assert_eq!(dem.cell_at(11.0, 19.0), Some((0, 0)));
    assert_eq!(dem.cell_at(17.9, 14.1), Some((3, 2)));
    assert_eq!(dem.cell_at(18.1, 15.0), None);
    let b = dem.bounds();
    assert_eq!(
        (b.min_x, b.min_y, b.max_x, b.max_y),
        (10.0, 14.0, 18.0, 20.0)
    );
    assert!((dem.elevation_at(12.0, 17.0).unwrap() - 12.0).abs() < 1e-6);
    assert!(
        (dem.elevation_at(10.2, 17.0).unwrap() - 11.0).abs() < 1e-6,
        "clamped at edge"
    );
    assert_eq!(dem.elevation_at(9.9, 17.0), None);
}

#[test]
fn model_transformation_without_rotation_is_accepted() {
    let m = vec![
        2.0, 0.0, 0.0, 10.0, 0.0, -2.0, 0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let bytes =
        raw_tiff::<colortype::Gray32Float>(2, 2, &[1.0; 4], &[(Tag::ModelTransformationTag, m)]);
    let dem = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap();
    assert_eq!(dem.cell_center((0, 0)), (11.0, 19.0));
    let mut rotated = vec![2.0, 0.5, 0.0, 10.0, 0.0, -2.0, 0.0, 20.0];
    rotated.extend([0.0; 8]);
    let bytes = raw_tiff::<colortype::Gray32Float>(
        2,
        2,
        &[1.0; 4],
        &[(Tag::ModelTransformationTag, rotated)],
    );
    let err = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap_err();
    assert!(err.to_string().contains("rotated"), "{err}");
}

#[test]
fn float64_dem_is_accepted() {
    let bytes = raw_tiff::<colortype::Gray64Float>(2, 1, &[1.5, 2.5], &georef_tags());
    let dem = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap();
    assert_eq!(dem.elevations(), &[1.5, 2.5]);
}

#[test]
fn multi_band_tiff_is_refused_clearly() {
    let bytes = raw_tiff::<colortype::RGB32Float>(2, 2, &[0.0; 12], &georef_tags());
    let err = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap_err();
    assert_eq!(err, TerrainError::NotSingleBand(3));
    assert_eq!(
        err.to_string(),
        "not a single-band GeoTIFF: 3 samples per pixel"
    );
}

#[test]
fn integer_dem_is_refused_but_integer_hazards_are_read() {
    let bytes = raw_tiff::<colortype::Gray16>(3, 1, &[0, 7, 0], &georef_tags());
    let err = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "DEM samples must be float32 or float64, found uint16"
    );
    let mask = decode_hazard_geotiff(&bytes, &DecodeLimits::default()).unwrap();
    assert_eq!(mask.cells(), &[false, true, false]);
}

#[test]
fn missing_georeference_and_non_square_pixels_are_refused() {
    let bytes = raw_tiff::<colortype::Gray32Float>(2, 2, &[0.0; 4], &[]);
    let err = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap_err();
    assert_eq!(err, TerrainError::MissingGeoreference);
    assert!(err.to_string().contains("ModelPixelScaleTag"));
    let tags = vec![
        (Tag::ModelPixelScaleTag, vec![1.0, 0.5, 0.0]),
        (Tag::ModelTiepointTag, vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ];
    let bytes = raw_tiff::<colortype::Gray32Float>(2, 2, &[0.0; 4], &tags);
    let err = decode_geotiff(&bytes, &DecodeLimits::default()).unwrap_err();
    assert_eq!(err, TerrainError::NonSquarePixels { x: 1.0, y: 0.5 });
}

#[test]
fn size_cap_is_checked_before_reading_pixels() {
    let bytes = encode_geotiff(&sample_dem()).unwrap();
    let err = decode_geotiff(&bytes, &DecodeLimits { max_cells: 34 }).unwrap_err();
    assert_eq!(
        err.to_string(),
        "raster too large: 7 × 5 cells, the limit is 34 cells"
    );
    assert!(decode_geotiff(&bytes, &DecodeLimits { max_cells: 35 }).is_ok());
}

#[test]
fn hazard_mask_round_trips() {
    let mask = HazardMask::from_fn(5, 4, 0.25, 1.0, 2.0, |x, y| x > 1.5 && y > 1.5).unwrap();
    let back = decode_hazard_geotiff(
        &encode_hazard_geotiff(&mask).unwrap(),
        &DecodeLimits::default(),
    )
    .unwrap();
    assert_eq!(back, mask);
}

#[test]
fn garbage_and_truncated_bytes_are_errors_not_panics() {
    let limits = DecodeLimits::default();
    assert!(matches!(
        decode_geotiff(&[], &limits),
        Err(TerrainError::NotTiff(_))
    ));
    assert!(matches!(
        decode_geotiff(b"GIF89a....", &limits),
        Err(TerrainError::NotTiff(_))
    ));
    let good = encode_geotiff(&sample_dem()).unwrap();
    for cut in 0..good.len() {
        assert!(
            decode_geotiff(&good[..cut], &limits).is_err(),
            "cut at {cut}"
        );
        let _ = decode_hazard_geotiff(&good[..cut], &limits);
    }
    // Flip bytes one at a time: any outcome but a panic.
    let mut s: u32 = 12345;
    for i in 0..good.len() {
        let mut bad = good.clone();
        s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
        bad[i] ^= (s >> 16) as u8 | 1;
        let _ = decode_geotiff(&bad, &limits);
    }
    let mut noise = b"II*\0".to_vec();
    noise.extend((0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8));
    assert!(decode_geotiff(&noise, &limits).is_err());
}
