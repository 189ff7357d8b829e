//! What can go wrong when rendering, each variant naming the offending input.

use ct_types::CameraError;
use thiserror::Error;

/// A render that could not be made. Messages are lower case and name what was wrong.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RenderError {
    /// The sensor named in the config has no pose in the snapshot.
    #[error("sensor {name:?} has no pose in the snapshot (known sensors: {known})")]
    SensorNotInSnapshot {
        /// The sensor that was asked for.
        name: String,
        /// The sensors the snapshot holds, comma separated.
        known: String,
    },
    /// A camera model that cannot exist.
    #[error("sensor {sensor:?}: {source}")]
    Camera {
        /// Sensor (or view) name.
        sensor: String,
        /// What is wrong with the intrinsics.
        source: CameraError,
    },
    /// A pose with NaN or infinite numbers.
    #[error("{what} has a non-finite pose: {pose}")]
    NonFinitePose {
        /// Which pose ("sensor \"bb2\"", "body \"part_03\"", ...).
        what: String,
        /// The pose as printed.
        pose: String,
    },
    /// A sensor or light parameter outside its meaningful range.
    #[error("{field} = {value} is impossible ({expected})")]
    Parameter {
        /// Dotted field path (`tof.modulation_hz`, `lights[2].intensity`).
        field: String,
        /// The offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A triangle mesh with indices out of range or non-finite vertices.
    #[error("body {body:?}, visual {visual}: {problem}")]
    BadMesh {
        /// Body name.
        body: String,
        /// Index of the visual in the body.
        visual: usize,
        /// What `TriMesh::check` found.
        problem: String,
    },
    /// Lens distortion so strong that the undistorted view would be impractically large.
    #[error("sensor {sensor:?}: lens distortion too strong to render (undistorted view {width}x{height} px)")]
    DistortionTooStrong {
        /// Sensor name.
        sensor: String,
        /// Width the undistorted view would need.
        width: u64,
        /// Height the undistorted view would need.
        height: u64,
    },
    /// An image could not be encoded (export).
    #[error("encoding {file}: {message}")]
    Encode {
        /// File name being encoded.
        file: String,
        /// The encoder's message.
        message: String,
    },
}

/// Checks that a number is finite and inside `range`, naming the field otherwise.
pub(crate) fn check_range(
    field: &str,
    value: f64,
    range: std::ops::RangeInclusive<f64>,
    expected: &'static str,
) -> Result<(), RenderError> {
    if value.is_finite() && range.contains(&value) {
        Ok(())
    } else {
        Err(RenderError::Parameter { field: field.to_string(), value, expected })
    }
}

/// Checks that every number of a pose is finite.
pub(crate) fn check_pose(what: impl FnOnce() -> String, pose: &ct_types::Iso3) -> Result<(), RenderError> {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    if t.iter().chain(q.iter()).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(RenderError::NonFinitePose { what: what(), pose: format!("{pose:?}") })
    }
}
