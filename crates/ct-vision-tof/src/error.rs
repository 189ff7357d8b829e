//! The one error type of the crate.

use thiserror::Error;

/// What was wrong with the input of a time-of-flight perception function.
///
/// Messages are lower-case, name the offending argument and say what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TofVisionError {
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
    /// An image and the calibration disagree on size.
    #[error(
        "{what} is {got_width}x{got_height} but the calibration is {expected_width}x{expected_height}"
    )]
    SizeMismatch {
        /// Which image.
        what: &'static str,
        /// Its width.
        got_width: usize,
        /// Its height.
        got_height: usize,
        /// Expected width.
        expected_width: usize,
        /// Expected height.
        expected_height: usize,
    },
    /// A pixel value is NaN, infinite or outside its physical range.
    #[error("{what} at pixel ({x}, {y}) is {value} ({expected})")]
    BadPixel {
        /// Which image.
        what: &'static str,
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// The offending value.
        value: f32,
        /// What was expected.
        expected: &'static str,
    },
    /// The calibration is impossible or does not cover the measurement.
    #[error("calibration: {0}")]
    Calibration(String),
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
    /// A classifier (network, normaliser, feature settings) is malformed or does not fit the
    /// features it is given.
    #[error("classifier: {0}")]
    Classifier(String),
    /// Training data is missing or inconsistent.
    #[error("training: {0}")]
    Training(String),
    /// JSON that could not be parsed into the expected type.
    #[error("{what}: malformed JSON: {message}")]
    Json {
        /// What was being read.
        what: &'static str,
        /// The parser's message (with line and column).
        message: String,
    },
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, TofVisionError>;

/// `Err(Config)` unless `value` is finite and inside `range`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    range: std::ops::RangeInclusive<f64>,
    expected: &'static str,
) -> Result<()> {
    if value.is_finite() && range.contains(&value) {
        Ok(())
    } else {
        Err(TofVisionError::Config {
            field,
            value: value.to_string(),
            expected,
        })
    }
}

/// `Err(Config)` unless `value` is inside `range`.
pub(crate) fn check_count(
    field: &'static str,
    value: usize,
    range: std::ops::RangeInclusive<usize>,
    expected: &'static str,
) -> Result<()> {
    if range.contains(&value) {
        Ok(())
    } else {
        Err(TofVisionError::Config {
            field,
            value: value.to_string(),
            expected,
        })
    }
}
