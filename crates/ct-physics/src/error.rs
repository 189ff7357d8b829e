//! What can go wrong building or driving a world.

use thiserror::Error;

/// A world that cannot be built or a command that cannot be followed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PhysicsError {
    /// A shape Rapier cannot use (a degenerate mesh hull, for example).
    #[error("{body}: {message}")]
    Shape {
        /// The body.
        body: String,
        /// What is wrong.
        message: String,
    },
    /// A robot the world does not hold.
    #[error("no robot named {0:?} in this world")]
    UnknownRobot(String),
    /// A joint the robot does not have, or one that cannot be commanded.
    #[error("robot {robot:?}: {message}")]
    Joint {
        /// The robot.
        robot: String,
        /// What is wrong.
        message: String,
    },
    /// A command value that is not a finite number.
    #[error("robot {robot:?}: joint {joint:?} command {value} is not a finite number")]
    NotFinite {
        /// The robot.
        robot: String,
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
}
