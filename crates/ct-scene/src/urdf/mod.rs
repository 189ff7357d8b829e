//! Robots as plain data: a URDF parsed (with `urdf-rs`), checked, its meshes resolved inside
//! the robot's package and loaded, and what `urdf-rs` leaves out added back — joint
//! velocity, effort and acceleration limits, damping, mimic couplings, per-link friction
//! from `<gazebo reference="…"><mu1>`.
//!
//! The physics crate turns a [`RobotModel`] into Rapier multibodies; the control crate
//! computes kinematics from it. Neither needs to read a file.

mod kinematics;
mod limits;
mod load;

pub use load::{load_robot, parse_robot};

use std::path::PathBuf;

use ct_types::{Iso3, Shape, Vec3, Visual};

use crate::error::SceneWarning;

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid.
    Fixed,
    /// Rotation about the axis within position limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis within position limits.
    Prismatic,
}

impl JointKind {
    /// Whether the joint has a degree of freedom.
    pub fn is_moving(self) -> bool {
        self != JointKind::Fixed
    }
}

/// Limits of a moving joint, in rad (rad/s, N·m) or m (m/s, N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (`-inf` for continuous joints).
    pub lower: f64,
    /// Upper position limit (`+inf` for continuous joints).
    pub upper: f64,
    /// Velocity limit, > 0.
    pub velocity: f64,
    /// Effort limit (torque or force); `None` when the URDF gives 0 (unspecified).
    pub effort: Option<f64>,
    /// Acceleration limit from URDF 1.2 `acceleration`, when given.
    pub acceleration: Option<f64>,
}

impl JointLimits {
    /// `q` clamped into the position limits.
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.lower, self.upper)
    }
}

/// `q_follower = multiplier · q_leader + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// Index of the leading joint.
    pub joint: usize,
    /// Gear ratio.
    pub multiplier: f64,
    /// Offset, rad or m.
    pub offset: f64,
}

/// One joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    /// Name in the URDF.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// The joint frame in the parent link frame (the URDF `<origin>`).
    pub parent_from_joint: Iso3,
    /// Unit axis in the joint frame (zero for fixed joints).
    pub axis: Vec3,
    /// Limits (moving joints only).
    pub limits: Option<JointLimits>,
    /// Mimic coupling, if the joint follows another.
    pub mimic: Option<Mimic>,
    /// Viscous damping, N·m·s/rad or N·s/m.
    pub damping: f64,
    /// Dry friction, N·m or N.
    pub friction: f64,
}

impl JointModel {
    /// The child link frame in the parent link frame at joint position `q`.
    pub fn parent_from_child(&self, q: f64) -> Iso3 {
        match self.kind {
            JointKind::Fixed => self.parent_from_joint,
            JointKind::Revolute | JointKind::Continuous => {
                self.parent_from_joint
                    * Iso3::from_parts(
                        ct_types::na::Translation3::identity(),
                        ct_types::UnitQuat::from_axis_angle(&ct_types::na::Unit::new_unchecked(self.axis), q),
                    )
            }
            JointKind::Prismatic => self.parent_from_joint * Iso3::translation(self.axis.x * q, self.axis.y * q, self.axis.z * q),
        }
    }
}

/// Mass properties of a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertialModel {
    /// Mass, kg.
    pub mass_kg: f64,
    /// The inertia frame (centre of mass) in the link frame.
    pub link_from_com: Iso3,
    /// `[ixx, ixy, ixz, iyy, iyz, izz]` about the centre of mass in the inertia frame, kg·m².
    pub inertia: [f64; 6],
}

/// One collision shape of a link.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionModel {
    /// The `name` attribute, if any.
    pub name: Option<String>,
    /// The shape in the link frame.
    pub link_from_shape: Iso3,
    /// The shape (meshes already loaded and scaled).
    pub shape: Shape,
}

/// One link.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkModel {
    /// Name in the URDF.
    pub name: String,
    /// Mass properties, if the link has an `<inertial>` with positive mass.
    pub inertial: Option<InertialModel>,
    /// What it looks like.
    pub visuals: Vec<Visual>,
    /// What it collides with.
    pub collisions: Vec<CollisionModel>,
    /// Coulomb friction of its collision shapes (`<gazebo reference><mu1>`), if given.
    pub friction: Option<f64>,
}

/// A checked robot description.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// The `<robot name>`.
    pub name: String,
    /// The URDF path as given (for messages).
    pub file: String,
    /// The package directory mesh references are resolved in.
    pub package_root: PathBuf,
    /// Links, in URDF order.
    pub links: Vec<LinkModel>,
    /// Joints, in URDF order.
    pub joints: Vec<JointModel>,
    /// Index of the root link.
    pub root: usize,
    /// Joint indices ordered from the root to the leaves.
    pub joint_order: Vec<usize>,
    /// The parsed URDF as `urdf-rs` gives it (the physics crate feeds it to `rapier3d-urdf`).
    pub urdf: urdf_rs::Robot,
    /// What the loader tolerated.
    pub warnings: Vec<SceneWarning>,
}

impl RobotModel {
    /// Index of the link named `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The moving joints that are not mimics, in URDF order: the robot's actuated joints.
    pub fn actuated_joints(&self) -> Vec<usize> {
        (0..self.joints.len()).filter(|&j| self.joints[j].kind.is_moving() && self.joints[j].mimic.is_none()).collect()
    }

    /// The joint whose child is link `link`, if any.
    pub fn parent_joint(&self, link: usize) -> Option<usize> {
        self.joints.iter().position(|j| j.child == link)
    }

    /// Total mass, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.links.iter().filter_map(|l| l.inertial.map(|i| i.mass_kg)).sum()
    }
}
