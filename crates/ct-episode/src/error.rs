//! Failures that stop an episode or a cell from being set up (a failed grasp is not one of
//! them: it is an [`crate::Outcome`]).

use thiserror::Error;

/// A cell or episode that cannot run.
#[derive(Debug, Error)]
pub enum EpisodeError {
    /// The world lacks what the episode needs (a robot, a table, a stereo sensor...).
    #[error("{world}: {message}")]
    World {
        /// World name.
        world: String,
        /// What is missing.
        message: String,
    },
    /// Physics refused a command or a body.
    #[error(transparent)]
    Physics(#[from] ct_physics::PhysicsError),
    /// The renderer refused a frame.
    #[error("rendering: {0}")]
    Render(String),
    /// Recognition refused its input.
    #[error("vision: {0}")]
    Vision(String),
    /// Kinematics or planning failed during set-up.
    #[error(transparent)]
    Control(#[from] ct_control::ControlError),
    /// A batch option that does not apply to the cell, or an impossible one.
    #[error("{0}")]
    Options(String),
    /// Calibration could not be computed.
    #[error("calibration: {0}")]
    Calibration(String),
    /// A calibration was computed but did not meet its bounds: the cell refuses to run on it.
    #[error("calibration: {0}")]
    CalibrationBounds(String),
}
