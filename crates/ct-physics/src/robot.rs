//! Robots as Rapier multibodies (reduced coordinates), built from a [`RobotModel`] with
//! `rapier3d-urdf`, plus what that crate leaves out: collision shapes from loaded meshes
//! (convex hulls), per-link friction, effort/velocity/acceleration limits, mimic joints and
//! the joint servos that drive them.

use std::sync::Arc;

use ct_scene::{JointKind, RobotModel, RobotSpec};
use ct_types::Iso3;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

use crate::convert::{from_pose, to_pose};
use crate::error::PhysicsError;
use crate::servo::{JointCommand, JointServo, VELOCITY_MARGIN};
use crate::shapes::collider_shape;

/// How far ahead of the joint a push's spring is anchored, seconds of push motion. When the
/// joint is blocked the spring stays stretched by `velocity · PUSH_LEAD_S` and, being stiff
/// enough to want twice the effort there, presses with exactly the effort limit. (A pure
/// velocity motor cannot: an implicit velocity constraint on a blocked joint only ever asks
/// for the impulse that would stop the link within one step.)
const PUSH_LEAD_S: f64 = 0.2;

/// Friction of robot links whose URDF gives none.
const DEFAULT_LINK_FRICTION: f32 = 0.8;

/// Rapier's handle on one joint's degree of freedom.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Dof {
    pub handle: MultibodyJointHandle,
    pub axis: JointAxis,
    /// Index of the coordinate in the joint's spatial coordinates (0 = LinX, 3 = AngX).
    pub coord: usize,
}

/// A robot in the world.
#[derive(Debug)]
pub struct RobotInstance {
    /// Name in the world file.
    pub name: String,
    /// The robot's description.
    pub model: Arc<RobotModel>,
    /// Pose of the root link in the world.
    pub world_from_base: Iso3,
    /// Rapier body of each URDF link (`None` for empty frames such as `tool0`).
    pub(crate) link_bodies: Vec<Option<RigidBodyHandle>>,
    /// Rapier degree of freedom of each URDF joint (`None` for fixed joints).
    pub(crate) dofs: Vec<Option<Dof>>,
    /// Drive of each URDF joint (`None` for fixed joints).
    pub(crate) servos: Vec<Option<JointServo>>,
}

impl RobotInstance {
    /// Builds `spec` into the sets, at its initial joint positions.
    pub(crate) fn insert(spec: &RobotSpec, dt: f64, bodies: &mut RigidBodySet, colliders: &mut ColliderSet, multibodies: &mut MultibodyJointSet) -> Result<Self, PhysicsError> {
        let model = spec.model.clone();
        let options = UrdfLoaderOptions {
            create_colliders_from_collision_shapes: false,
            create_colliders_from_visual_shapes: false,
            apply_imported_mass_props: true,
            enable_joint_collisions: false,
            make_roots_fixed: true,
            shift: to_pose(&spec.world_from_base),
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            ..UrdfLoaderOptions::default()
        };
        let urdf = UrdfRobot::from_robot(&model.urdf, options, std::path::Path::new(""));
        // Remember which URDF link and joint every Rapier element came from.
        let link_of_body: Vec<usize> = urdf.links.iter().map(|l| l.urdf_link_index).collect();
        let joint_sources: Vec<usize> = urdf.joints.iter().map(|j| j.source_urdf_joint_index()).collect();
        let handles = urdf.insert_using_multibody_joints(bodies, colliders, multibodies, UrdfMultibodyOptions::DISABLE_SELF_CONTACTS);

        let mut link_bodies = vec![None; model.links.len()];
        for (k, h) in handles.links.iter().enumerate() {
            link_bodies[link_of_body[k]] = Some(h.body);
        }
        let mut dofs = vec![None; model.joints.len()];
        for (k, h) in handles.joints.iter().enumerate() {
            let j = joint_sources[k];
            let (axis, coord) = match model.joints[j].kind {
                JointKind::Fixed => continue,
                JointKind::Prismatic => (JointAxis::LinX, 0),
                JointKind::Revolute | JointKind::Continuous => (JointAxis::AngX, 3),
            };
            let handle = h.joint.ok_or_else(|| PhysicsError::Joint { robot: spec.name.clone(), message: format!("joint {:?} could not be inserted as a multibody joint", model.joints[j].name) })?;
            dofs[j] = Some(Dof { handle, axis, coord });
        }
        for (j, joint) in model.joints.iter().enumerate() {
            if joint.kind.is_moving() && dofs[j].is_none() {
                return Err(PhysicsError::Joint { robot: spec.name.clone(), message: format!("moving joint {:?} has no degree of freedom in the multibody", joint.name) });
            }
        }

        // Mimic joints are mechanical couplings: q_follower = multiplier · q_leader + offset,
        // enforced by the multibody; only the leader is driven.
        for (f, joint) in model.joints.iter().enumerate() {
            let Some(m) = joint.mimic else { continue };
            let (Some(df), Some(dl)) = (dofs[f], dofs[m.joint]) else { continue };
            let (Some((_, link2)), Some((_, link1))) = (multibodies.get(df.handle), multibodies.get(dl.handle)) else { continue };
            if let Some((mb, _)) = multibodies.get_mut(dl.handle) {
                mb.add_dof_coupling(MultibodyDofCoupling { link1, dof1: 0, axis1: dl.coord, link2, dof2: 0, axis2: df.coord, coeff: m.multiplier as f32, offset: m.offset as f32 });
            }
        }

        // Collision shapes, one collider per URDF <collision>.
        for (l, link) in model.links.iter().enumerate() {
            let Some(body) = link_bodies[l] else { continue };
            for (c, col) in link.collisions.iter().enumerate() {
                let (shape, offset) = collider_shape(&col.shape).map_err(|message| PhysicsError::Shape { body: format!("{}/{} collision #{c}", spec.name, link.name), message })?;
                let collider = ColliderBuilder::new(shape)
                    .position(to_pose(&col.link_from_shape) * offset)
                    .density(0.0)
                    .friction(link.friction.map(|f| f as f32).unwrap_or(DEFAULT_LINK_FRICTION))
                    .active_events(ActiveEvents::COLLISION_EVENTS)
                    .build();
                colliders.insert_with_parent(collider, body, bodies);
            }
            // A moving link without mass would make the multibody singular.
            if let Some(rb) = bodies.get_mut(body)
                && rb.mass() <= 1e-6
                && !rb.is_fixed()
            {
                rb.set_additional_mass_properties(MassProperties::new(Vector::ZERO, 1e-3, Vector::splat(1e-7)), true);
            }
        }

        let servos = model
            .joints
            .iter()
            .enumerate()
            .map(|(j, joint)| {
                // Mimic followers are moved by the coupling, not by a drive of their own.
                if joint.mimic.is_some() {
                    return None;
                }
                let limits = joint.limits?;
                let q0 = spec.initial_positions[j];
                let vmax = limits.velocity * VELOCITY_MARGIN;
                let amax = limits.acceleration.unwrap_or(limits.velocity * spec.servo.acceleration_per_velocity);
                let w = std::f64::consts::TAU * spec.servo.bandwidth_hz;
                let ki = if spec.servo.integral_time_s > 0.0 { 1.0 / spec.servo.integral_time_s } else { 0.0 };
                // Stable explicit integration of the setpoint needs the bandwidth well below the step rate.
                let w = w.min(0.25 / dt);
                Some(JointServo::new(q0, vmax, amax, (limits.lower, limits.upper), (w * w, 2.0 * spec.servo.damping_ratio * w, ki), limits.effort))
            })
            .collect();

        let mut robot = Self { name: spec.name.clone(), model, world_from_base: spec.world_from_base, link_bodies, dofs, servos };
        robot.set_positions(&spec.initial_positions, bodies, multibodies);
        Ok(robot)
    }

    /// Teleports the joints to `positions` (one per URDF joint), at rest.
    pub(crate) fn set_positions(&mut self, positions: &[f64], bodies: &mut RigidBodySet, multibodies: &mut MultibodyJointSet) {
        let q = self.model.complete_positions(positions);
        // All of a robot's joints live in one multibody (its root is fixed).
        let links: Vec<(usize, usize, usize)> =
            self.dofs.iter().enumerate().filter_map(|(j, d)| d.and_then(|d| multibodies.get(d.handle).map(|(_, link)| (j, link, d.coord)))).collect();
        let Some(first) = self.dofs.iter().flatten().next().copied() else { return };
        let Some((mb, _)) = multibodies.get_mut(first.handle) else { return };
        let current: Vec<(usize, f64)> = links
            .iter()
            .filter_map(|&(j, link, coord)| {
                let link = mb.link(link)?;
                Some((link.assembly_id(), q[j] - f64::from(link.joint().coords()[coord])))
            })
            .collect();
        let mut disp = vec![0.0f32; mb.ndofs()];
        for (id, delta) in current {
            disp[id] = delta as f32;
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        // The root stands where the world file puts the robot: the loader's shift does not
        // reach a multibody's root (it stayed at the origin, whatever the robot's pose).
        // Rapier takes the root's pose from its body when the root first resolves to fixed,
        // in the call at insertion; a robot's base pose never changes after that. (A URDF
        // whose empty root holds several fixed children makes several multibodies: only the
        // first is placed here — no robot of ours is built so.)
        let root = mb.root().rigid_body_handle();
        if let Some(l) = self.link_bodies.iter().position(|b| *b == Some(root))
            && let Some(rb) = bodies.get_mut(root)
        {
            let world_from_root = self.world_from_base * self.model.forward_kinematics(&q)[l];
            rb.set_position(to_pose(&world_from_root), false);
        }
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
        for (j, s) in self.servos.iter_mut().enumerate() {
            if let Some(s) = s {
                *s = JointServo::new(q[j], s.max_velocity, s.max_acceleration, s.limits, (s.stiffness, s.damping, s.integral_gain), s.effort);
            }
        }
    }

    /// Measured position and velocity of every joint (zero for fixed joints).
    pub(crate) fn joint_state(&self, multibodies: &MultibodyJointSet) -> (Vec<f64>, Vec<f64>) {
        let mut q = vec![0.0; self.dofs.len()];
        let mut v = vec![0.0; self.dofs.len()];
        for (j, d) in self.dofs.iter().enumerate() {
            let Some(d) = d else { continue };
            if let Some((mb, link_id)) = multibodies.get(d.handle)
                && let Some(link) = mb.link(link_id)
            {
                q[j] = f64::from(link.joint().coords()[d.coord]);
                v[j] = mb.joint_velocity(link).get(0).copied().map(f64::from).unwrap_or(0.0);
            }
        }
        (q, v)
    }

    /// Sets the command of joint `j` (mimic followers cannot be commanded: they follow).
    pub(crate) fn command(&mut self, j: usize, command: JointCommand) -> Result<(), PhysicsError> {
        let joint = &self.model.joints[j];
        if joint.mimic.is_some() {
            return Err(PhysicsError::Joint { robot: self.name.clone(), message: format!("joint {:?} follows a mimic coupling and cannot be commanded", joint.name) });
        }
        let value = match command {
            JointCommand::Position(q) => q,
            JointCommand::Push { velocity, effort } => velocity + effort,
        };
        if !value.is_finite() {
            return Err(PhysicsError::NotFinite { robot: self.name.clone(), joint: joint.name.clone(), value });
        }
        let servo = self.servos[j].as_mut().ok_or_else(|| PhysicsError::Joint { robot: self.name.clone(), message: format!("joint {:?} is fixed", joint.name) })?;
        servo.set_command(command);
        Ok(())
    }

    /// Runs every drive for one step of `dt`: advances setpoints, couples mimics, and hands
    /// the motor targets to Rapier.
    pub(crate) fn drive(&mut self, dt: f64, multibodies: &mut MultibodyJointSet) {
        let (q, _) = self.joint_state(multibodies);
        for s in self.servos.iter_mut().flatten() {
            s.advance(dt);
        }
        // Force-based gains scaled by each joint's inertia with the others held: the servo
        // then has the same bandwidth in every pose (Rapier's acceleration-based motors scale by
        // the inverse-mass diagonal instead, which lets strongly coupled joints lag).
        let inertia = self.model.drive_inertias(&q);
        for (j, servo) in self.servos.iter_mut().enumerate() {
            let (Some(servo), Some(dof)) = (servo.as_mut(), self.dofs[j]) else { continue };
            if self.model.joints[j].mimic.is_some() {
                continue; // moved by its leader through the multibody coupling
            }
            let (target, target_vel) = servo.motor_target(q[j], dt);
            let m = inertia[j].max(1e-4);
            let (stiffness, damping, max_force) = match servo.command() {
                JointCommand::Position(_) => (servo.stiffness * m, servo.damping * m, servo.effort.unwrap_or(f64::from(f32::MAX))),
                JointCommand::Push { velocity, effort } => {
                    let lead = (velocity.abs() * PUSH_LEAD_S).max(1e-4);
                    let k = 2.0 * effort.abs() / lead;
                    (k, 2.0 * (k * m).sqrt(), effort.abs())
                }
            };
            if let Some((mb, link_id)) = multibodies.get_mut(dof.handle)
                && let Some(link) = mb.link_mut(link_id)
            {
                let data = &mut link.joint.data;
                data.set_motor_model(dof.axis, MotorModel::ForceBased);
                data.set_motor(dof.axis, target as f32, target_vel as f32, stiffness as f32, damping as f32);
                data.set_motor_max_force(dof.axis, max_force as f32);
            }
        }
    }

    /// The setpoint (position, velocity) joint `j`'s drive is tracking, if it has a drive.
    pub fn servo_setpoint(&self, j: usize) -> Option<(f64, f64)> {
        self.servos.get(j)?.as_ref().map(JointServo::setpoint)
    }

    /// Pose of every URDF link in the world, from the measured joint positions (exact: a
    /// multibody has no constraint drift).
    pub(crate) fn link_poses(&self, multibodies: &MultibodyJointSet) -> Vec<Iso3> {
        let (q, _) = self.joint_state(multibodies);
        self.model.forward_kinematics(&q).into_iter().map(|p| self.world_from_base * p).collect()
    }

    /// Pose of each link's Rapier body, where it has one (equal to [`Self::link_poses`]: a body
    /// frame is its URDF link frame).
    pub fn body_poses(&self, world: &crate::SimWorld) -> Vec<Option<Iso3>> {
        self.body_poses_in(&world.bodies)
    }

    pub(crate) fn body_poses_in(&self, bodies: &RigidBodySet) -> Vec<Option<Iso3>> {
        self.link_bodies.iter().map(|b| b.and_then(|h| bodies.get(h)).map(|rb| from_pose(rb.position()))).collect()
    }
}
