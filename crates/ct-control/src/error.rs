//! What kinematics and planning can refuse.

use thiserror::Error;

/// A failure of kinematics or planning.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    /// The robot model does not have the structure asked for.
    #[error("{0}")]
    Model(String),
    /// No joint solution reaches the pose within the limits.
    #[error("unreachable: {0}")]
    Unreachable(String),
    /// A number that must be finite is not.
    #[error("{0} is not finite")]
    NotFinite(&'static str),
}
