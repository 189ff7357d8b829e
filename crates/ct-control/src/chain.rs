//! A serial chain cut out of a robot's link tree: from a base link to a tip link, with the
//! joints in between, their fixed offsets, forward kinematics and the geometric Jacobian.

use ct_scene::{JointKind, RobotModel};
use ct_types::{Iso3, Vec3, na};

use crate::error::ControlError;

/// One moving joint of a chain.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainJoint {
    /// Index of the joint in the robot's URDF order.
    pub urdf_index: usize,
    /// Name.
    pub name: String,
    /// Revolute (or continuous) or prismatic.
    pub prismatic: bool,
    /// Offset from the previous moving joint's frame (after its motion) to this joint's frame.
    pub prev_from_joint: Iso3,
    /// Unit axis in the joint frame.
    pub axis: Vec3,
    /// Position limits.
    pub lower: f64,
    /// Position limits.
    pub upper: f64,
    /// Velocity limit.
    pub velocity: f64,
    /// Acceleration limit (URDF, or a multiple of the velocity limit).
    pub acceleration: f64,
}

/// The chain from `base` to `tip`.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// Base link name.
    pub base: String,
    /// Tip link name.
    pub tip: String,
    /// Moving joints from base to tip (mimic joints are not part of a chain).
    pub joints: Vec<ChainJoint>,
    /// Offset from the last joint's frame to the tip.
    pub last_from_tip: Iso3,
}

/// Acceleration limit for joints whose URDF gives none, as a multiple of the velocity limit.
pub const DEFAULT_ACCELERATION_PER_VELOCITY: f64 = 3.0;

impl Chain {
    /// The chain of `model` from link `base` to link `tip`. Fails if `tip` does not descend from
    /// `base`, or if a mimic joint lies in between (a chain's joints must be independent).
    pub fn new(model: &RobotModel, base: &str, tip: &str) -> Result<Self, ControlError> {
        let link = |name: &str| model.link_index(name).ok_or_else(|| ControlError::Model(format!("{}: no link named {name:?}", model.file)));
        let (base_i, tip_i) = (link(base)?, link(tip)?);
        // Walk up from the tip.
        let mut path = Vec::new();
        let mut l = tip_i;
        while l != base_i {
            let j = model.parent_joint(l).ok_or_else(|| ControlError::Model(format!("{}: link {tip:?} does not descend from {base:?}", model.file)))?;
            path.push(j);
            l = model.joints[j].parent;
        }
        path.reverse();
        let mut joints = Vec::new();
        let mut acc = Iso3::identity();
        for j in path {
            let joint = &model.joints[j];
            if joint.mimic.is_some() {
                return Err(ControlError::Model(format!("{}: joint {:?} between {base:?} and {tip:?} is a mimic", model.file, joint.name)));
            }
            match joint.kind {
                JointKind::Fixed => acc *= joint.parent_from_joint,
                kind => {
                    let limits = joint.limits.ok_or_else(|| ControlError::Model(format!("{}: joint {:?} has no limits", model.file, joint.name)))?;
                    joints.push(ChainJoint {
                        urdf_index: j,
                        name: joint.name.clone(),
                        prismatic: kind == JointKind::Prismatic,
                        prev_from_joint: acc * joint.parent_from_joint,
                        axis: joint.axis,
                        lower: limits.lower,
                        upper: limits.upper,
                        velocity: limits.velocity,
                        acceleration: limits.acceleration.unwrap_or(limits.velocity * DEFAULT_ACCELERATION_PER_VELOCITY),
                    });
                    acc = Iso3::identity();
                }
            }
        }
        Ok(Self { base: base.to_string(), tip: tip.to_string(), joints, last_from_tip: acc })
    }

    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The motion of joint `k` at position `q`.
    fn motion(&self, k: usize, q: f64) -> Iso3 {
        let j = &self.joints[k];
        if j.prismatic {
            Iso3::translation(j.axis.x * q, j.axis.y * q, j.axis.z * q)
        } else {
            Iso3::from_parts(na::Translation3::identity(), ct_types::UnitQuat::from_axis_angle(&na::Unit::new_unchecked(j.axis), q))
        }
    }

    /// `base_from_tip` at chain positions `q` (one per chain joint).
    pub fn forward(&self, q: &[f64]) -> Iso3 {
        let mut t = Iso3::identity();
        for (k, j) in self.joints.iter().enumerate() {
            t = t * j.prev_from_joint * self.motion(k, q[k]);
        }
        t * self.last_from_tip
    }

    /// The frames of every joint (after its motion) and the tip, in the base frame.
    pub fn frames(&self, q: &[f64]) -> (Vec<Iso3>, Iso3) {
        let mut t = Iso3::identity();
        let mut out = Vec::with_capacity(self.joints.len());
        for (k, j) in self.joints.iter().enumerate() {
            t = t * j.prev_from_joint * self.motion(k, q[k]);
            out.push(t);
        }
        (out, t * self.last_from_tip)
    }

    /// The geometric Jacobian (6 × dof, rows: linear then angular velocity of the tip in the
    /// base frame) at `q`.
    pub fn jacobian(&self, q: &[f64]) -> na::DMatrix<f64> {
        let (frames, tip) = self.frames(q);
        let p = tip.translation.vector;
        let mut jac = na::DMatrix::zeros(6, self.joints.len());
        for (k, j) in self.joints.iter().enumerate() {
            let axis = frames[k].rotation * j.axis;
            let o = frames[k].translation.vector;
            let (lin, ang) = if j.prismatic { (axis, Vec3::zeros()) } else { (axis.cross(&(p - o)), axis) };
            for r in 0..3 {
                jac[(r, k)] = lin[r];
                jac[(r + 3, k)] = ang[r];
            }
        }
        jac
    }

    /// Whether `q` lies within the joint limits (with slack `eps`).
    pub fn within_limits(&self, q: &[f64], eps: f64) -> bool {
        self.joints.iter().zip(q).all(|(j, &v)| v >= j.lower - eps && v <= j.upper + eps)
    }

    /// `q` clamped into the joint limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (j, v) in self.joints.iter().zip(q.iter_mut()) {
            *v = v.clamp(j.lower, j.upper);
        }
    }

    /// Chain positions picked out of a full joint vector (URDF order).
    pub fn from_full(&self, full: &[f64]) -> Vec<f64> {
        self.joints.iter().map(|j| full[j.urdf_index]).collect()
    }

    /// Writes chain positions into a full joint vector (URDF order).
    pub fn into_full(&self, q: &[f64], full: &mut [f64]) {
        for (j, v) in self.joints.iter().zip(q) {
            full[j.urdf_index] = *v;
        }
    }
}

/// The 6-vector error `[p_target − p; rotation vector of R_target·Rᵀ]` from `current` to
/// `target` (both in the same frame).
pub fn pose_error(current: &Iso3, target: &Iso3) -> na::Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    na::Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}
