//! The typed error of decoding, encoding and building a terrain model.

/// What went wrong reading or writing a raster, or building a [`crate::TerrainModel`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TerrainError {
    /// The bytes are not a TIFF the `tiff` crate can open.
    #[error("not a TIFF: {0}")]
    NotTiff(String),
    /// The TIFF opened but a tag or the image data could not be read.
    #[error("unreadable TIFF {what}: {message}")]
    Decode {
        /// What was being read ("image data", "ModelPixelScaleTag", ...).
        what: &'static str,
        /// The decoder's message.
        message: String,
    },
    /// The raster has more than one sample per pixel.
    #[error("not a single-band GeoTIFF: {0} samples per pixel")]
    NotSingleBand(u64),
    /// The DEM's sample type is not a float.
    #[error("DEM samples must be float32 or float64, found {0}")]
    SampleType(&'static str),
    /// Neither ModelPixelScale + ModelTiepoint nor ModelTransformation is present.
    #[error(
        "missing georeference: need ModelPixelScaleTag (33550) and ModelTiepointTag (33922), \
         or ModelTransformationTag (34264)"
    )]
    MissingGeoreference,
    /// The georeference is present but unusable (rotated, zero or negative scale, ...).
    #[error("unsupported georeference: {0}")]
    BadGeoreference(String),
    /// Pixels are not square.
    #[error("non-square pixels are not supported: {x} m east × {y} m north")]
    NonSquarePixels {
        /// Pixel size along x (east), metres.
        x: f64,
        /// Pixel size along y (north), metres.
        y: f64,
    },
    /// The raster has no cells.
    #[error("empty raster: {width} × {height} cells")]
    Empty {
        /// Width in cells.
        width: u64,
        /// Height in cells.
        height: u64,
    },
    /// The raster has more cells than the caller allows.
    #[error("raster too large: {width} × {height} cells, the limit is {max_cells} cells")]
    TooLarge {
        /// Width in cells.
        width: u64,
        /// Height in cells.
        height: u64,
        /// The caller's cap ([`crate::DecodeLimits::max_cells`]).
        max_cells: u64,
    },
    /// The GDAL_NODATA tag is not a number.
    #[error("GDAL_NODATA (42113) is not a number: {0:?}")]
    BadNodata(String),
    /// The number of cells given does not match width × height.
    #[error("cell count {found} does not match {width} × {height}")]
    CellCount {
        /// Cells given.
        found: usize,
        /// Width in cells.
        width: usize,
        /// Height in cells.
        height: usize,
    },
    /// A rover limit is not a positive finite number.
    #[error("rover limit {name} must be a positive finite number, got {value}")]
    BadLimit {
        /// The field of [`crate::RoverLimits`].
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The TIFF encoder failed.
    #[error("cannot encode GeoTIFF: {0}")]
    Encode(String),
}
