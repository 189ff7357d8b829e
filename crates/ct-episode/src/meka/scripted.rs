//! A tracker following a scripted reference in physics (the Meka paper's Fig. 7a): no
//! perception, the reference path and the belt's box given, the arm's servos driven every
//! physics step along the tracker's velocity ramp exactly as in an episode
//! ([`super::episode`]), and the executed path scored against the belt's box.

use std::sync::Arc;

use ct_control::{BoxObstacle, IkTrackerConfig, MpcConfig, Tracker, make_tracker};
use ct_physics::{BodyFilter, JointCommand, LinkFilter, SimWorld};
use ct_scene::WorldSpec;
use ct_types::{Point3, Vec3};
use serde::{Deserialize, Serialize};

use super::cell::{ARM_ROOT_LINK, TCP_LINK, arm_model};
use super::episode::{belt_box, inside, ramp_setpoint};
use crate::contacts::Collisions;

/// What a scripted run did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScriptedRun {
    /// The controller.
    pub controller: String,
    /// The hand's tool point each control period, world frame.
    pub executed: Vec<Point3>,
    /// The reference each period aimed at, world frame.
    pub reference: Vec<Point3>,
    /// Least distance of the arm's control spheres (measured joints) outside the box, less
    /// their radii, metres (negative: inside).
    pub min_sphere_clearance_m: f64,
    /// Least exact distance between the arm's collision shapes and the belt, metres (0 when
    /// they touch).
    pub min_shape_clearance_m: f64,
    /// Time the hand's tool point spent inside the belt's box, seconds.
    pub time_inside_box_s: f64,
    /// Links of the robot that touched the belt.
    pub belt_contacts: usize,
    /// RMS of the hand against the reference over the periods `count` accepted, metres.
    pub tracking_rms_m: f64,
    /// Periods counted in [`Self::tracking_rms_m`].
    pub tracked_periods: usize,
}

/// Runs `controller` (`"mpc"` or `"ik"`) on the first robot of `world` (its start posture
/// as the arm model's, the torso held) for `duration_s`, aiming the hand's tool point at
/// `reference(t)` (robot base frame, `t` in seconds), with the box of the world's first
/// conveyor (belt and frame down to the floor) as the obstacle. The tracking error is
/// counted over the periods `count(t, reference)` accepts.
pub fn follow_reference(world: Arc<WorldSpec>, seed: u64, controller: &str, mpc: MpcConfig, duration_s: f64, reference: &dyn Fn(f64) -> Vec3, count: &dyn Fn(f64, Vec3) -> bool) -> Result<ScriptedRun, String> {
    let spec = world.robots.first().ok_or("no robot")?.clone();
    let belt = world.conveyors.first().ok_or("no conveyor")?.clone();
    let mut w = SimWorld::build(world.clone(), seed).map_err(|e| e.to_string())?;
    let model = spec.model.clone();
    let home = spec.initial_positions.clone();
    let arm = arm_model(&model, &home).map_err(|e| e.to_string())?;
    let chain = arm.chain.clone();
    let tcp = model.link_index(TCP_LINK).ok_or("no hand_tcp link")?;
    let (box_pose, box_half) = belt_box(&belt);
    let base_from_world = spec.world_from_base.inverse();
    let box_in_base = base_from_world * box_pose;
    let obstacle = BoxObstacle::new(box_in_base.translation.vector, box_in_base.rotation, Vec3::new(box_half[0], box_half[1], box_half[2])).map_err(|e| e.to_string())?;
    let mut tracker: Box<dyn Tracker> = make_tracker(controller, arm.clone(), mpc, IkTrackerConfig::default()).map_err(|e| e.to_string())?;
    let period = tracker.period_s();
    let dt = w.timestep_s();
    let steps_per_period = (period / dt).round().max(1.0) as u64;
    let accel: Vec<f64> = chain.joints.iter().map(|j| j.acceleration).collect();
    let radii: Vec<f64> = arm.points().map(|p| p.radius).collect();
    let mut commanded = chain.from_full(&home);
    let mut velocity = vec![0.0; chain.joints.len()];
    let mut t_command = 0.0;
    let mut collisions = Collisions::new(&spec.name);
    let mut run = ScriptedRun {
        controller: controller.to_string(),
        executed: Vec::new(),
        reference: Vec::new(),
        min_sphere_clearance_m: f64::INFINITY,
        min_shape_clearance_m: f64::INFINITY,
        time_inside_box_s: 0.0,
        belt_contacts: 0,
        tracking_rms_m: 0.0,
        tracked_periods: 0,
    };
    let mut aim = Vec3::zeros();
    let mut sum_sq = 0.0;
    let total = (duration_s / dt).round() as u64;
    for step in 0..total {
        let t = w.time_s();
        if step % steps_per_period == 0 {
            let (q_full, _) = w.joint_state(&spec.name).map_err(|e| e.to_string())?;
            let q = chain.from_full(&q_full);
            let refs: Vec<Vec3> = (1..=tracker.horizon()).map(|k| reference(t + k as f64 * period)).collect();
            aim = refs[0];
            let s = tracker.step(&q, &refs, std::slice::from_ref(&obstacle)).map_err(|e| format!("controller at {t:.2} s: {e}"))?;
            for (c, v) in commanded.iter_mut().zip(&velocity) {
                *c += v * (t - t_command);
            }
            velocity = s.velocity;
            t_command = t;
        }
        let since = t - t_command + dt;
        for (k, j) in chain.joints.iter().enumerate() {
            let target = ramp_setpoint(commanded[k], velocity[k], accel[k], since, dt);
            w.command_joint(&spec.name, &j.name, JointCommand::Position(target)).map_err(|e| e.to_string())?;
        }
        w.step();
        collisions.update(&w, |_, _| false);
        if step % steps_per_period == 0 {
            let poses = w.link_poses(&spec.name).map_err(|e| e.to_string())?;
            let hand = Point3::from(poses[tcp].translation.vector);
            run.executed.push(hand);
            run.reference.push(spec.world_from_base * Point3::from(aim));
            if inside(&box_pose, &box_half, &hand) {
                run.time_inside_box_s += period;
            }
            let (q_full, _) = w.joint_state(&spec.name).map_err(|e| e.to_string())?;
            let k = arm.kinematics(&chain.from_full(&q_full));
            let spheres = k.points.iter().zip(&radii).map(|(c, r)| obstacle.signed_distance(c) - r).fold(f64::INFINITY, f64::min);
            run.min_sphere_clearance_m = run.min_sphere_clearance_m.min(spheres);
            if let Ok(Some(c)) = w.min_distance(&spec.name, &LinkFilter::Subtree(ARM_ROOT_LINK.into()), &BodyFilter::Named(vec![belt.name.clone()])) {
                run.min_shape_clearance_m = run.min_shape_clearance_m.min(c.distance_m);
            }
            if count(t, aim) {
                let e = (base_from_world * hand).coords - aim;
                sum_sq += e.norm_squared();
                run.tracked_periods += 1;
            }
        }
    }
    run.belt_contacts = collisions.pairs().iter().filter(|p| p.ends_with(&format!("- {}", belt.name))).count();
    run.tracking_rms_m = (sum_sq / run.tracked_periods.max(1) as f64).sqrt();
    Ok(run)
}
