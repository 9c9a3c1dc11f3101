//! GeoTIFF in and out, through the `tiff` crate.
//!
//! In: the first image of a TIFF, one sample per pixel, placed by ModelPixelScaleTag (33550)
//! and ModelTiepointTag (33922) or by a rotation-free ModelTransformationTag (34264), read as
//! PixelIsArea (GDAL's default). GDAL_NODATA (42113) marks unknown cells. Out: float32 DEMs
//! and u8 hazard masks with ModelPixelScale, ModelTiepoint, GeoKeyDirectory and GDAL_NODATA.

use std::io::Cursor;

use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

use crate::{Dem, Georef, HazardMask, TerrainError};

/// Caller's caps on what a decoder accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    /// Largest width × height accepted.
    pub max_cells: u64,
}

impl Default for DecodeLimits {
    /// 25 million cells (a 5000 × 5000 DEM, 100 MB of float32).
    fn default() -> Self {
        Self {
            max_cells: 25_000_000,
        }
    }
}

type Reader<'a> = Decoder<Cursor<&'a [u8]>>;

/// Decodes a single-band float32 (or float64) GeoTIFF DEM.
pub fn decode_geotiff(bytes: &[u8], limits: &DecodeLimits) -> Result<Dem, TerrainError> {
    let (mut reader, width, height, georef) = open(bytes, limits)?;
    let nodata = read_nodata(&mut reader)?;
    let elevations = match read_image(&mut reader)? {
        DecodingResult::F32(v) => v,
        DecodingResult::F64(v) => v.into_iter().map(|z| z as f32).collect(),
        other => return Err(TerrainError::SampleType(sample_type_name(&other))),
    };
    Dem::new(georef, width, height, elevations, nodata.map(|v| v as f32))
}

/// Decodes a single-band hazard GeoTIFF of any sample type: nonzero = hazard; NaN and the
/// GDAL_NODATA value are no hazard.
pub fn decode_hazard_geotiff(
    bytes: &[u8],
    limits: &DecodeLimits,
) -> Result<HazardMask, TerrainError> {
    let (mut reader, width, height, georef) = open(bytes, limits)?;
    let nodata = read_nodata(&mut reader)?;
    let hazards = hazard_cells(read_image(&mut reader)?, nodata);
    HazardMask::new(georef, width, height, hazards)
}

/// Encodes a DEM as a float32 GeoTIFF (unknown cells as the DEM's nodata value, or NaN).
pub fn encode_geotiff(dem: &Dem) -> Result<Vec<u8>, TerrainError> {
    let nodata = dem.nodata();
    let data: Vec<f32> = match nodata {
        Some(nd) => dem
            .elevations()
            .iter()
            .map(|&z| if z.is_nan() { nd } else { z })
            .collect(),
        None => dem.elevations().to_vec(),
    };
    let nodata_text = nodata.map_or_else(|| "nan".to_owned(), |v| v.to_string());
    encode::<colortype::Gray32Float>(dem.georef(), dem.width(), dem.height(), &data, &nodata_text)
}

/// Encodes a hazard mask as a u8 GeoTIFF (1 = hazard, 0 = none; GDAL_NODATA 255, unused).
pub fn encode_hazard_geotiff(mask: &HazardMask) -> Result<Vec<u8>, TerrainError> {
    let data: Vec<u8> = mask.cells().iter().map(|&h| u8::from(h)).collect();
    encode::<colortype::Gray8>(mask.georef(), mask.width(), mask.height(), &data, "255")
}

fn decode_err(what: &'static str) -> impl Fn(tiff::TiffError) -> TerrainError {
    move |e| TerrainError::Decode {
        what,
        message: e.to_string(),
    }
}

/// Opens the TIFF and checks size, band count and georeference before any pixel is read.
fn open<'a>(
    bytes: &'a [u8],
    limits: &DecodeLimits,
) -> Result<(Reader<'a>, usize, usize, Georef), TerrainError> {
    let mut tiff_limits = Limits::default();
    let byte_cap = usize::try_from(limits.max_cells.saturating_mul(8)).unwrap_or(usize::MAX);
    tiff_limits.decoding_buffer_size = byte_cap.max(1024);
    let mut reader = Decoder::new(Cursor::new(bytes))
        .map_err(|e| TerrainError::NotTiff(e.to_string()))?
        .with_limits(tiff_limits);
    let (w, h) = reader.dimensions().map_err(decode_err("dimensions"))?;
    let (width, height) = (u64::from(w), u64::from(h));
    if width == 0 || height == 0 {
        return Err(TerrainError::Empty { width, height });
    }
    if width * height > limits.max_cells {
        return Err(TerrainError::TooLarge {
            width,
            height,
            max_cells: limits.max_cells,
        });
    }
    let samples = reader
        .find_tag_unsigned::<u64>(Tag::SamplesPerPixel)
        .map_err(decode_err("SamplesPerPixel"))?
        .unwrap_or(1);
    if samples != 1 {
        return Err(TerrainError::NotSingleBand(samples));
    }
    let georef = read_georef(&mut reader)?;
    Ok((reader, w as usize, h as usize, georef))
}

fn read_f64s(reader: &mut Reader<'_>, tag: Tag) -> Result<Option<Vec<f64>>, TerrainError> {
    let what = match tag {
        Tag::ModelPixelScaleTag => "ModelPixelScaleTag",
        Tag::ModelTiepointTag => "ModelTiepointTag",
        _ => "ModelTransformationTag",
    };
    reader
        .find_tag(tag)
        .map_err(decode_err(what))?
        .map(|v| v.into_f64_vec().map_err(decode_err(what)))
        .transpose()
}

/// The georeference from scale + tiepoint, or else from a rotation-free transformation.
fn read_georef(reader: &mut Reader<'_>) -> Result<Georef, TerrainError> {
    let scale = read_f64s(reader, Tag::ModelPixelScaleTag)?;
    let tiepoint = read_f64s(reader, Tag::ModelTiepointTag)?;
    if let (Some(scale), Some(tie)) = (&scale, &tiepoint) {
        if scale.len() < 2 || tie.len() < 6 {
            return Err(TerrainError::BadGeoreference(format!(
                "ModelPixelScaleTag has {} values (need 3), ModelTiepointTag {} (need 6)",
                scale.len(),
                tie.len()
            )));
        }
        let (sx, sy) = (scale[0], scale[1]);
        return georef_from(sx, sy, tie[3] - tie[0] * sx, tie[4] + tie[1] * sy);
    }
    let Some(m) = read_f64s(reader, Tag::ModelTransformationTag)? else {
        return Err(TerrainError::MissingGeoreference);
    };
    if m.len() < 8 {
        return Err(TerrainError::BadGeoreference(format!(
            "ModelTransformationTag has {} values (need 16)",
            m.len()
        )));
    }
    if m[1] != 0.0 || m[4] != 0.0 {
        return Err(TerrainError::BadGeoreference(format!(
            "rotated or sheared raster (ModelTransformation terms {} and {})",
            m[1], m[4]
        )));
    }
    georef_from(m[0], -m[5], m[3], m[7])
}

/// A georeference from pixel sizes (x east, y south-going row, both positive) and the
/// north-west corner.
fn georef_from(sx: f64, sy: f64, west: f64, north: f64) -> Result<Georef, TerrainError> {
    if !(sx.is_finite() && sy.is_finite() && sx > 0.0 && sy > 0.0) {
        return Err(TerrainError::BadGeoreference(format!(
            "pixel size {sx} × {sy} m is not positive (only north-up rasters are supported)"
        )));
    }
    if (sx - sy).abs() > 1e-9 * sx.max(sy) {
        return Err(TerrainError::NonSquarePixels { x: sx, y: sy });
    }
    Georef::new(west, north, sx)
}

fn read_nodata(reader: &mut Reader<'_>) -> Result<Option<f64>, TerrainError> {
    let Some(value) = reader
        .find_tag(Tag::GdalNodata)
        .map_err(decode_err("GDAL_NODATA"))?
    else {
        return Ok(None);
    };
    let text = value.into_string().map_err(decode_err("GDAL_NODATA"))?;
    let trimmed = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
    trimmed
        .parse::<f64>()
        .map(Some)
        .map_err(|_| TerrainError::BadNodata(trimmed.to_owned()))
}

fn read_image(reader: &mut Reader<'_>) -> Result<DecodingResult, TerrainError> {
    reader.read_image().map_err(decode_err("image data"))
}

fn sample_type_name(result: &DecodingResult) -> &'static str {
    match result {
        DecodingResult::U8(_) => "uint8",
        DecodingResult::U16(_) => "uint16",
        DecodingResult::U32(_) => "uint32",
        DecodingResult::U64(_) => "uint64",
        DecodingResult::I8(_) => "int8",
        DecodingResult::I16(_) => "int16",
        DecodingResult::I32(_) => "int32",
        DecodingResult::I64(_) => "int64",
        DecodingResult::F16(_) => "float16",
        DecodingResult::F32(_) => "float32",
        DecodingResult::F64(_) => "float64",
    }
}

fn flags<T: Copy>(v: &[T], is_hazard: impl Fn(T) -> bool) -> Vec<bool> {
    v.iter().map(|&s| is_hazard(s)).collect()
}

/// Nonzero samples are hazards; the nodata value and NaN are not.
fn hazard_cells(result: DecodingResult, nodata: Option<f64>) -> Vec<bool> {
    let hazard = |s: f64| s != 0.0 && !s.is_nan() && Some(s) != nodata;
    match result {
        DecodingResult::U8(v) => flags(&v, |s| hazard(f64::from(s))),
        DecodingResult::U16(v) => flags(&v, |s| hazard(f64::from(s))),
        DecodingResult::U32(v) => flags(&v, |s| hazard(f64::from(s))),
        DecodingResult::U64(v) => flags(&v, |s| hazard(s as f64)),
        DecodingResult::I8(v) => flags(&v, |s| hazard(f64::from(s))),
        DecodingResult::I16(v) => flags(&v, |s| hazard(f64::from(s))),
        DecodingResult::I32(v) => flags(&v, |s| hazard(f64::from(s))),
        DecodingResult::I64(v) => flags(&v, |s| hazard(s as f64)),
        DecodingResult::F16(v) => flags(&v, |s| hazard(f64::from(s.to_f32()))),
        DecodingResult::F32(v) => flags(&v, |s| hazard(f64::from(s))),
        DecodingResult::F64(v) => flags(&v, hazard),
    }
}

/// Writes one image of colour type `C` with the georeference tags.
fn encode<C>(
    georef: &Georef,
    width: usize,
    height: usize,
    data: &[C::Inner],
    nodata: &str,
) -> Result<Vec<u8>, TerrainError>
where
    C: colortype::ColorType,
    [C::Inner]: tiff::encoder::TiffValue,
{
    let err = |e: tiff::TiffError| TerrainError::Encode(e.to_string());
    let too_big = || TerrainError::Encode(format!("{width} × {height} exceeds u32"));
    let w = u32::try_from(width).map_err(|_| too_big())?;
    let h = u32::try_from(height).map_err(|_| too_big())?;
    let res = georef.resolution;
    // GTModelType user-defined (local frame), GTRasterType PixelIsArea.
    let geokeys: [u16; 12] = [1, 1, 0, 2, 1024, 0, 1, 32767, 1025, 0, 1, 1];
    let mut buf = Cursor::new(Vec::new());
    let mut encoder = TiffEncoder::new(&mut buf).map_err(err)?;
    let mut image = encoder.new_image::<C>(w, h).map_err(err)?;
    let dir = image.encoder();
    dir.write_tag(Tag::ModelPixelScaleTag, &[res, res, 0.0][..])
        .map_err(err)?;
    let tie = [0.0, 0.0, 0.0, georef.west, georef.north, 0.0];
    dir.write_tag(Tag::ModelTiepointTag, &tie[..])
        .map_err(err)?;
    dir.write_tag(Tag::GeoKeyDirectoryTag, &geokeys[..])
        .map_err(err)?;
    dir.write_tag(Tag::GdalNodata, nodata).map_err(err)?;
    image.write_data(data).map_err(err)?;
    Ok(buf.into_inner())
}
