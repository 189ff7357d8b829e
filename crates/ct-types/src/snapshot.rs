//! The read-only view of a world at one instant, shared by the renderer, the scorer and the
//! recorder. **Ground truth:** available in the simulation, not on the real cell; perception
//! never receives it.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::light::Lighting;
use crate::math::Iso3;
use crate::parts::PartKind;
use crate::shape::Visual;

/// Identifies a body in rendered instance masks. `0` is the background (no body).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct InstanceId(pub u32);

impl InstanceId {
    /// The background.
    pub const BACKGROUND: InstanceId = InstanceId(0);
}

/// What a body is.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(tag = "class", rename_all = "snake_case")]
pub enum BodyClass {
    /// A part from the catalog.
    Part {
        /// Which part.
        kind: PartKind,
    },
    /// One link of a robot.
    RobotLink {
        /// Robot name in the world file.
        robot: String,
        /// Link name in the URDF.
        link: String,
    },
    /// Static furniture: table, bin, conveyor, floor.
    Fixture {
        /// Kind of fixture ("table", "bin", "conveyor", "floor", ...).
        fixture: String,
    },
}

/// One body at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyView {
    /// Instance id (non-zero, unique in the world).
    pub id: InstanceId,
    /// Unique name ("kr16/link_3", "part_07", "table").
    pub name: String,
    /// What the body is.
    pub class: BodyClass,
    /// Pose of the body frame in the world.
    pub world_from_body: Iso3,
    /// Linear velocity of the body origin, world frame, m/s.
    pub linear_velocity: [f64; 3],
    /// Angular velocity, world frame, rad/s.
    pub angular_velocity: [f64; 3],
    /// What the body looks like (shared between snapshots).
    pub visuals: Arc<Vec<Visual>>,
}

/// The joint state of one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// Robot name in the world file.
    pub robot: String,
    /// Actuated joint names, in the robot's joint order.
    pub joint_names: Vec<String>,
    /// Joint positions (rad or m).
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s or m/s).
    pub velocities: Vec<f64>,
}

/// Where a sensor is at this instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorPose {
    /// Sensor name in the world file.
    pub name: String,
    /// Pose of the sensor frame (OpenCV convention) in the world.
    pub world_from_sensor: Iso3,
}

/// Everything a renderer or scorer may know about a world at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSnapshot {
    /// Simulated time, seconds since the world was built.
    pub time_s: f64,
    /// Every body, sorted by instance id.
    pub bodies: Vec<BodyView>,
    /// Robots' joint states, in world-file order.
    pub robots: Vec<RobotState>,
    /// Sensor poses, in world-file order.
    pub sensors: Vec<SensorPose>,
    /// Lights as they are now.
    pub lighting: Lighting,
}

impl SceneSnapshot {
    /// The body with instance id `id`.
    pub fn body(&self, id: InstanceId) -> Option<&BodyView> {
        self.bodies.binary_search_by_key(&id, |b| b.id).ok().map(|i| &self.bodies[i])
    }

    /// The body named `name`.
    pub fn body_named(&self, name: &str) -> Option<&BodyView> {
        self.bodies.iter().find(|b| b.name == name)
    }

    /// The pose of sensor `name`.
    pub fn sensor_pose(&self, name: &str) -> Option<&Iso3> {
        self.sensors.iter().find(|s| s.name == name).map(|s| &s.world_from_sensor)
    }

    /// The parts, in id order.
    pub fn parts(&self) -> impl Iterator<Item = (&BodyView, PartKind)> {
        self.bodies.iter().filter_map(|b| match b.class {
            BodyClass::Part { kind } => Some((b, kind)),
            _ => None,
        })
    }
}
