//! The one error type of the crate.

use thiserror::Error;

/// What was wrong with the input of a vision function.
///
/// Messages are lower-case, name the offending argument and say what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum VisionError {
    /// An image has zero width or height.
    #[error("{what} is empty ({width}x{height})")]
    EmptyImage {
        /// Which image.
        what: &'static str,
        /// Its width.
        width: usize,
        /// Its height.
        height: usize,
    },
    /// Two images (or an image and a calibration) disagree on size.
    #[error("{what} is {got_width}x{got_height} but {expected_from} says {expected_width}x{expected_height}")]
    SizeMismatch {
        /// Which image.
        what: &'static str,
        /// Its width.
        got_width: usize,
        /// Its height.
        got_height: usize,
        /// What fixes the expected size.
        expected_from: &'static str,
        /// Expected width.
        expected_width: usize,
        /// Expected height.
        expected_height: usize,
    },
    /// A calibration is impossible.
    #[error("calibration: {0}")]
    Calibration(#[from] ct_types::CameraError),
    /// A configuration parameter is out of range.
    #[error("{field} = {value} is invalid ({expected})")]
    Config {
        /// Parameter name.
        field: &'static str,
        /// Offending value, as text.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A number is NaN or infinite, or outside the domain a function accepts.
    #[error("{what}[{index}] = {value} is invalid ({expected})")]
    BadValue {
        /// Which vector or image.
        what: &'static str,
        /// Index of the first bad element.
        index: usize,
        /// The element.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A vector has the wrong length.
    #[error("{what} has {got} elements, expected {expected}")]
    Length {
        /// Which vector.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// A region has too few usable pixels for the measurement asked of it.
    #[error("{what}: only {got} usable pixels, need at least {need}")]
    TooFewPixels {
        /// Which measurement.
        what: &'static str,
        /// Usable pixels found.
        got: usize,
        /// Minimum required.
        need: usize,
    },
    /// The image shows no calibration sphere: its largest object is not round.
    #[error("no calibration sphere in the image: the largest object ({area_px} px, bounding box {width}x{height} at ({x}, {y})) is not a disc ({why})")]
    NotASphere {
        /// Its area, pixels.
        area_px: usize,
        /// Its bounding box's left column.
        x: usize,
        /// Its bounding box's top row.
        y: usize,
        /// Bounding box width, pixels.
        width: usize,
        /// Bounding box height, pixels.
        height: usize,
        /// Which test it failed.
        why: String,
    },
    /// A saved model could not be read.
    #[error("model json: {0}")]
    Json(String),
}

/// Crate result alias.
pub type Result<T, E = VisionError> = std::result::Result<T, E>;

/// `Err(EmptyImage)` when `image` has no pixels.
pub(crate) fn check_nonempty<T>(what: &'static str, image: &ct_types::Image<T>) -> Result<()> {
    if image.width() == 0 || image.height() == 0 {
        return Err(VisionError::EmptyImage { what, width: image.width(), height: image.height() });
    }
    Ok(())
}

/// `Err(SizeMismatch)` unless `image` is `width × height`.
pub(crate) fn check_size<T>(
    what: &'static str,
    image: &ct_types::Image<T>,
    expected_from: &'static str,
    width: usize,
    height: usize,
) -> Result<()> {
    if image.width() != width || image.height() != height {
        return Err(VisionError::SizeMismatch {
            what,
            got_width: image.width(),
            got_height: image.height(),
            expected_from,
            expected_width: width,
            expected_height: height,
        });
    }
    Ok(())
}
