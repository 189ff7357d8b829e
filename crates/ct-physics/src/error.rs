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
    /// A robot that carries no suction cup was asked to use one.
    #[error("robot {0:?} has no suction cup (give it a [robots.suction] table in the world file)")]
    NoSuction(String),
    /// A body or link named in a query that the world does not hold.
    #[error("no {what} named {name:?} in this world")]
    Unknown {
        /// What kind of thing (`"body"`, `"link of robot \"meka\""`).
        what: String,
        /// The name given.
        name: String,
    },
    /// A robot that starts inside another body (the physics would blow it apart).
    #[error("{body:?} starts inside {other:?} by {depth_m:.3} m at ({:.3}, {:.3}, {:.3}) m (at its initial joint positions); move one of them so that they do not overlap", at[0], at[1], at[2])]
    Overlap {
        /// The robot link (`robot/link`).
        body: String,
        /// The body it is inside.
        other: String,
        /// How deep, metres.
        depth_m: f64,
        /// Where, world frame.
        at: [f64; 3],
    },
    /// A body's pose or velocity became NaN or infinite.
    #[error("body {body:?} diverged at t = {time_s:.4} s: {what}")]
    Diverged {
        /// The body (or `robot/joint` for a joint coordinate).
        body: String,
        /// Simulated time at which it was found, seconds.
        time_s: f64,
        /// What was not finite.
        what: String,
    },
}
