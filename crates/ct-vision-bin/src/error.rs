//! The one error type of the crate.

use thiserror::Error;

/// What was wrong with the input of a bin-picking vision function.
///
/// Messages are lower-case, name the offending argument and say what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum BinVisionError {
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
    #[error("{what} is {got_width}x{got_height} but {expected_from} is {expected_width}x{expected_height}")]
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
    /// An image is smaller than an operator's window.
    #[error("{what} are {width}x{height} but the operator's window needs at least {min_width}x{min_height}")]
    ImageTooSmall {
        /// Which images.
        what: &'static str,
        /// Their width.
        width: usize,
        /// Their height.
        height: usize,
        /// Least width.
        min_width: usize,
        /// Least height.
        min_height: usize,
    },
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
    /// A calibration cannot be made or does not fit the measurement.
    #[error("calibration: {0}")]
    Calibration(String),
    /// A model database or eigenspace is empty or inconsistent.
    #[error("model: {0}")]
    Model(String),
    /// One surface (region) cannot be processed: too few valid depth points, a degenerate
    /// or too steep plane, a mask too small to measure.
    #[error("region {label}: {reason}")]
    Surface {
        /// The region's label.
        label: u32,
        /// What is wrong with it.
        reason: String,
    },
    /// A JSON document (models, database, eigenspace, configuration) cannot be parsed.
    #[error("{what}: malformed JSON: {message}")]
    Json {
        /// Which document.
        what: &'static str,
        /// The parser's message (with line and column).
        message: String,
    },
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, BinVisionError>;

/// `Err(EmptyImage)` if `width` or `height` is zero.
pub(crate) fn check_not_empty(what: &'static str, width: usize, height: usize) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(BinVisionError::EmptyImage { what, width, height });
    }
    Ok(())
}
