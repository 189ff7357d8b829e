//! One Meka tracking episode: objects arrive on the belt (the world's seeded spawner:
//! cylinders and look-alikes); the SR4000 frames at `frame_hz` are perceived with a latency of
//! one frame; the cell tracks the cylinder it recognises (the belt's box, as recognised and
//! inflated, is the controller's obstacle) at a stand-off above it while it is within reach,
//! and returns home otherwise. Scored against the ground truth: tracking error, time to
//! acquire, detections, false targets, clearance between the arm's shapes and the belt, time
//! with the hand inside the belt's box, contacts.

use std::collections::BTreeMap;

use ct_control::{BoxObstacle, IkTrackerConfig, Tracker, make_tracker};
use ct_physics::{BodyFilter, JointCommand, LinkFilter, SimWorld};
use ct_render::Renderer;
use ct_types::{BodyClass, InstanceId, Iso3, PartKind, Point3, UnitQuat, Vec3, na};
use ct_vision_tof::{TargetSource, TofScene};
use ct_vision_tof::belt::OrientedBox;
use serde::{Deserialize, Serialize};

use super::cell::{ARM_ROOT_LINK, MekaCell, TCP_LINK, tof_frame};
use super::track::Tracks;
use crate::clock::Lap;
use crate::pipeline::{MekaPipeline, MpcTuning};
use crate::contacts::Collisions;
use crate::observer::{Boxes3D, ImageLayer, Observer};
use crate::record::{CellKind, EpisodeDetail, EpisodeRecord, Outcome, TargetInReach, TrackingDetail};

/// What an episode does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MekaEpisodeConfig {
    /// Simulated duration, seconds.
    pub duration_s: f64,
    /// Controller: `mpc` or `ik` (the baseline).
    pub controller: String,
    /// SR4000 frame rate, Hz.
    pub frame_hz: f64,
    /// Perception latency: a frame's result is used this long after it was taken, seconds.
    pub latency_s: f64,
    /// The hand's stand-off above the cylinder's top, metres.
    pub standoff_m: f64,
    /// Safety margin the recognised belt box is inflated by, metres.
    pub margin_m: f64,
    /// Farthest stand-off point from the shoulder the cell tracks, metres (the arm's reach).
    pub reach_m: f64,
    /// Keep out of the boxes of the objects on the belt, too (all but the target's).
    pub avoid_objects: bool,
    /// The MPC's horizon and weights.
    pub mpc: MpcTuning,
}

impl Default for MekaEpisodeConfig {
    fn default() -> Self {
        Self::from_pipeline(&MekaPipeline::default())
    }
}

impl MekaEpisodeConfig {
    /// Episodes of 30 s run as `pipeline` says.
    pub fn from_pipeline(pipeline: &MekaPipeline) -> Self {
        let t = &pipeline.tracking;
        Self {
            duration_s: 30.0,
            controller: t.controller.clone(),
            frame_hz: t.frame_hz,
            latency_s: t.latency_s,
            standoff_m: t.standoff_m,
            margin_m: t.margin_m,
            reach_m: t.reach_m,
            avoid_objects: t.avoid_objects,
            mpc: pipeline.mpc.clone(),
        }
    }
}

/// Detections closer than this to a point of the arm's own model are the arm, metres.
pub(crate) const HAND_EXCLUSION_M: f64 = 0.05;
/// Once tracking, the target is followed until its stand-off point is this much beyond reach.
const REACH_HYSTERESIS_M: f64 = 0.03;

/// No frame with signal for this long and the arm holds where it is, seconds.
const FRAMES_LOST_S: f64 = 0.35;

/// A target in reach this long (while no other is tracked) must have been acquired, seconds.
const MISS_AFTER_S: f64 = 4.0;

/// A tracking error below this counts as acquired, metres.
const ACQUIRED_M: f64 = 0.02;
/// A detection within this of a true cylinder's centre is a true detection, metres.
const DETECTED_M: f64 = 0.03;
/// A true cylinder is visible to the camera with at least this many pixels.
const VISIBLE_PX: u64 = 60;
/// The object box around the followed target's top centre grown by this is the target's,
/// not an obstacle, metres.
const TARGET_BOX_M: f64 = 0.04;

/// A joint's servo setpoint `since` seconds after the tracker commanded velocity `v` from
/// position `commanded` (physics step `dt`): along the ramp, with the lead that keeps a servo
/// of acceleration limit `accel` moving at `v`.
pub(crate) fn ramp_setpoint(commanded: f64, v: f64, accel: f64, since: f64, dt: f64) -> f64 {
    let a = accel.max(1e-6);
    commanded + v * since + v * v.abs() / (2.0 * a) + v * dt / 2.0
}

/// Runs episode `index` of a batch seeded with `seed`.
pub fn run_episode(cell: &MekaCell, config: &MekaEpisodeConfig, index: usize, seed: u64, observer: &mut dyn Observer) -> EpisodeRecord {
    let mut wall = Lap::start();
    let episode_seed = crate::batch::episode_seed(seed, index);
    let mut record = EpisodeRecord::new(index, episode_seed, &cell.world.name, CellKind::MekaConveyor, EpisodeDetail::Tracking(TrackingDetail::default()));
    let mut detail = TrackingDetail { controller: config.controller.clone(), ..Default::default() };
    if let Err(reason) = run(cell, config, episode_seed, observer, &mut record, &mut detail) {
        record.finish(Outcome::Error, Some(reason));
    }
    record.detail = EpisodeDetail::Tracking(detail);
    if !cell.faults.is_none() {
        record.fault_set = Some(cell.faults.name.clone());
    }
    record.wall_time_s = wall.lap();
    record
}

/// The true belt box (belt and frame, down to the floor), world frame: centre pose and half
/// extents.
fn true_belt_box(cell: &MekaCell) -> (Iso3, [f64; 3]) {
    belt_box(&cell.belt)
}

/// The box of conveyor `b` (belt and frame, down to the floor), world frame: centre pose and
/// half extents.
pub(crate) fn belt_box(b: &ct_scene::ConveyorSpec) -> (Iso3, [f64; 3]) {
    let top = b.world_from_belt.translation.z;
    let half = [b.length_m / 2.0, b.width_m / 2.0 + 0.02, top / 2.0];
    (b.world_from_belt * Iso3::translation(0.0, 0.0, -top / 2.0), half)
}

pub(crate) fn inside(pose: &Iso3, half: &[f64; 3], p: &Point3) -> bool {
    let l = pose.inverse() * p;
    l.x.abs() <= half[0] && l.y.abs() <= half[1] && l.z.abs() <= half[2]
}

/// Pose (in the frame `frame_from_camera` maps to) of a box perception reported in the
/// camera frame.
fn box_pose(b: &OrientedBox, frame_from_camera: &Iso3) -> Iso3 {
    let axes: Vec<Vec3> = b.axes.iter().map(|a| frame_from_camera.rotation * Vec3::from(*a)).collect();
    let m = na::Matrix3::from_columns(&[axes[0], axes[1], axes[2]]);
    let r = UnitQuat::from_rotation_matrix(&na::Rotation3::from_matrix(&m));
    Iso3::from_parts((frame_from_camera * Point3::from(b.centre)).coords.into(), r)
}

/// A box perception reported, as the controller's obstacle in the base frame, inflated.
fn box_obstacle(cell: &MekaCell, b: &OrientedBox, margin: f64) -> Option<BoxObstacle> {
    let pose = box_pose(b, &cell.base_from_camera);
    let h = b.half_extents;
    BoxObstacle::new(pose.translation.vector, pose.rotation, Vec3::new(h[0], h[1], h[2])).ok().map(|o| o.inflated(margin))
}

/// The recognised belt box in the base frame, inflated.
fn obstacle(cell: &MekaCell, scene: &TofScene, margin: f64) -> Option<BoxObstacle> {
    box_obstacle(cell, &scene.belt.as_ref()?.bbox, margin)
}

/// The objects on the belt the arm must keep out of (base frame, inflated): every one
/// perception boxed but the followed target's (the box around `target`, the tracked top
/// centre, grown by [`TARGET_BOX_M`]) and any the arm is already inside (`arm`: points along
/// it; such a box is the arm, or a contact the controller cannot undo by avoiding it).
fn object_obstacles(cell: &MekaCell, scene: &TofScene, target: Option<Vec3>, arm: &[Vec3], margin: f64) -> Vec<BoxObstacle> {
    let camera_from_base = cell.base_from_camera.inverse();
    let camera = |p: &Vec3| (camera_from_base * Point3::from(*p)).coords.into();
    scene
        .objects
        .iter()
        .filter(|o| !target.is_some_and(|t| o.bbox.contains(camera(&t), TARGET_BOX_M)))
        .filter(|o| !arm.iter().any(|p| o.bbox.contains(camera(p), 0.0)))
        .filter_map(|o| box_obstacle(cell, &o.bbox, margin))
        .collect()
}

/// The episode body; `Err` is a set-up failure (the record says `error`).
fn run(cell: &MekaCell, config: &MekaEpisodeConfig, seed: u64, observer: &mut dyn Observer, record: &mut EpisodeRecord, detail: &mut TrackingDetail) -> Result<(), String> {
    let mut clock = Lap::start();
    let mut world = SimWorld::build(cell.world.clone(), seed).map_err(|e| e.to_string())?;
    let robot = cell.robot.clone();
    let model = cell.model.clone();
    let tcp = model.link_index(TCP_LINK).ok_or("no hand_tcp link")?;
    let mut tracker: Box<dyn Tracker> = make_tracker(&config.controller, cell.arm.clone(), config.mpc.config(config.margin_m), IkTrackerConfig::default()).map_err(|e| e.to_string())?;
    let chain = cell.arm.chain.clone();
    let period = tracker.period_s();
    let dt = world.timestep_s();
    let steps_per_period = (period / dt).round().max(1.0) as u64;
    let frame_every = ((1.0 / config.frame_hz) / dt).round().max(1.0) as u64;
    let latency_steps = (config.latency_s / dt).round() as u64;
    let (box_pose, box_half) = true_belt_box(cell);
    let shoulder = model.forward_kinematics(&cell.home)[model.link_index(ARM_ROOT_LINK).ok_or("no shoulder link")?].translation.vector;
    let home_tcp = cell.arm.tcp(&chain.from_full(&cell.home));
    record.task = format!("track cylinders on the belt for {:.0} s ({})", config.duration_s, config.controller);
    detail.obstacles = vec![cell.belt.name.clone()];
    observer.time(0.0);
    observer.scene(&world.snapshot());
    observer.note(&record.task);
    observer.boxes("truth/belt_box", &Boxes3D { poses: vec![box_pose], half_extents: vec![box_half], labels: vec!["belt box (true)".into()], rgb: [200, 60, 60] });
    record.wall_profile.setup_s = clock.lap();

    let mut renderer = Renderer::new();
    let mut collisions = Collisions::new(&robot);
    let mut pending: Vec<(u64, TofScene)> = Vec::new();
    let mut track = Tracks::default();
    let standoff = Vec3::new(0.0, 0.0, config.standoff_m);
    // A target is worth following while its stand-off point is within reach (the followed one
    // until it is a little beyond).
    let wanted = |p: Vec3, followed: bool| (p + standoff - shoulder).norm() <= config.reach_m + if followed { REACH_HYSTERESIS_M } else { 0.0 };
    let mut obstacle_box: Option<BoxObstacle> = None;
    // The objects on the belt as the last perceived frame boxed them.
    let mut object_boxes: Vec<BoxObstacle> = Vec::new();
    let mut commanded = chain.from_full(&cell.home);
    let mut velocity = vec![0.0; chain.joints.len()];
    let mut t_command = 0.0;
    let accel: Vec<f64> = chain.joints.iter().map(|j| j.acceleration).collect();
    // Scores.
    let mut detected_by = [0usize; 3];
    let (mut frames_visible, mut frames_detected, mut false_frames, mut frames_with_target) = (0usize, 0usize, 0usize, 0usize);
    let mut errors: Vec<f64> = Vec::new();
    // The tracking error split: the reference against the true stand-off point (perception,
    // calibration, prediction) and the hand against the reference (control).
    let (mut reference_errors, mut control_errors): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let mut reference_now = home_tcp;
    let mut min_clearance = f64::INFINITY;
    // ... and the look-alikes riding the belt (blocks, bottles, cups).
    let mut min_lookalike_clearance = f64::INFINITY;
    let mut inside_s = 0.0;
    let mut limit_hits = 0usize;
    // Per true cylinder that came within reach: when it did, when it was acquired (seconds
    // after), how long it was in reach while the cell was tracking no other cylinder.
    let mut acquire: BTreeMap<InstanceId, (f64, Option<f64>)> = BTreeMap::new();
    // Control periods (not summed seconds, which would drift off the period's multiples).
    let mut free_in_reach: BTreeMap<InstanceId, u32> = BTreeMap::new();
    let mut in_reach: BTreeMap<InstanceId, u32> = BTreeMap::new();
    let mut tracked_for: BTreeMap<InstanceId, u32> = BTreeMap::new();
    // Targets the hand is locked on: tracked and once within ACQUIRED_M since it began
    // tracking them (the error while it travels to a target is the acquisition, not tracking).
    let mut locked: BTreeMap<InstanceId, bool> = BTreeMap::new();
    let mut arrivals: Vec<InstanceId> = Vec::new();
    let mut executed: Vec<Point3> = Vec::new();
    let mut reference_path: Vec<Point3> = Vec::new();
    let mut tracking_now: Option<Vec3> = None;
    let total = (config.duration_s / dt).round() as u64;
    let mut frame_index = 0u64;
    // The target perception may continue through the hand's occlusion.
    let mut memory = super::memory::TargetMemory::default();
    // Faults, and the cell's watch over its frames and encoders.
    let mut faults = crate::faults::FaultPlan::draw(&cell.faults, seed);
    let mut encoders = crate::faults::EncoderMonitor::default();
    let mut last_signal_t = 0.0;
    let (mut held_s, mut holds, mut holding) = (0.0, 0usize, false);
    let mut stopped: Option<String> = None;
    for step in 0..total {
        let t = world.time_s();
        if !faults.is_none() {
            if let Some(scale) = faults.belt_speed(t) {
                world.set_belt_speed_scale(scale).map_err(|e| e.to_string())?;
            }
            if let Some(l) = faults.lighting(&world.lighting().clone(), t) {
                world.set_lighting(l);
            }
        }
        let offsets = if faults.is_none() { None } else { faults.encoder_offsets(t, chain.joints.len()) };
        // What the controller reads: the joints, with an encoder's offset if one jumped.
        let read = |world: &SimWorld| -> Result<(Vec<f64>, Vec<f64>), String> {
            let (mut q, v) = world.joint_state(&robot).map_err(|e| e.to_string())?;
            if let Some(o) = &offsets {
                for (j, oj) in chain.joints.iter().zip(o) {
                    if let Some(k) = model.joint_index(&j.name) {
                        q[k] += oj;
                    }
                }
            }
            Ok((q, v))
        };
        // A frame: render, perceive (its result is used after the latency); none if dropped,
        // and a frame without signal (black) is not perceived.
        let frame_fault = if step % frame_every == 0 && !faults.is_none() { faults.frame_fault(t) } else { None };
        if step % frame_every == 0 && frame_fault != Some(crate::faults::FaultKind::DroppedFrames) {
            let sensor = if faults.is_none() { cell.sensor.clone() } else { faults.sensor(&cell.sensor, t) };
            if !faults.is_none() {
                world.set_sensor_mount(&sensor.name, sensor.mount_from_sensor).map_err(|e| e.to_string())?;
            }
            let (f, mut frame) = tof_frame(&mut renderer, &world, &sensor, seed, frame_index).map_err(|e| e.to_string())?;
            frame_index += 1;
            if frame_fault == Some(crate::faults::FaultKind::BlackFrames) {
                frame.distance.as_mut_slice().fill(0.0);
                frame.amplitude.as_mut_slice().fill(0.0);
                frame.confidence.as_mut_slice().fill(0.0);
            }
            let signal = crate::faults::tof_has_signal(&frame.amplitude);
            if signal {
                last_signal_t = t;
            }
            if signal {
            record.wall_profile.render_s += clock.lap();
            // The robot's own arm, where its encoders and the calibration put it, is no target.
            let (q_frame, _) = read(&world)?;
            let period = step / frame_every;
            let scene = cell.pipeline.perceive_tracking(&frame, &cell.own_body(&q_frame), memory.previous(period)).map_err(|e| format!("perception: {e}"))?;
            memory.update(period, scene.target.as_ref());
            record.wall_profile.perception_s += clock.lap();
            // Score the frame against the truth: visible cylinders, what was reported.
            let camera_from_world = f.ground_truth.world_from_camera.inverse();
            let visible: Vec<Point3> = f
                .ground_truth
                .instances
                .iter()
                .filter(|b| matches!(b.class, BodyClass::Part { kind: PartKind::Cylinder }) && b.visible_pixels >= VISIBLE_PX)
                .map(|b| camera_from_world * (b.world_from_body * Point3::new(0.0, 0.0, 0.06)))
                .collect();
            if let Some(target) = &scene.target {
                frames_with_target += 1;
                let c = Point3::from(target.centre);
                if !visible.iter().any(|v| (v - c).norm() < DETECTED_M) {
                    false_frames += 1;
                }
            }
            if !visible.is_empty() {
                frames_visible += 1;
                if let Some(tg) = scene.target.as_ref().filter(|tg| visible.iter().any(|v| (v - Point3::from(tg.centre)).norm() < DETECTED_M)) {
                    frames_detected += 1;
                    detected_by[match tg.source {
                        TargetSource::Ransac => 0,
                        TargetSource::Fusion => 1,
                        TargetSource::Tracked => 2,
                    }] += 1;
                }
            }
            if frame_index % 10 == 1 {
                let camera = format!("{}/camera", cell.sensor.name);
                observer.time(t);
                observer.camera(&camera, &cell.calibration.intrinsics, &f.ground_truth.world_from_camera);
                // The SR4000 measures range along each ray; the viewer draws depth along +z.
                observer.image(&camera, "depth", ImageLayer::Depth(&cell.pipeline.rays().depth_along_z(&frame.distance)));
                observer.image(&camera, "amplitude", ImageLayer::Scalar(&frame.amplitude));
            }
            show_scene(observer, cell, &scene, t);
            record.wall_profile.observe_s += clock.lap();
            pending.push((step + latency_steps, scene));
            }
        }
        // Perception results that have arrived.
        while let Some(pos) = pending.iter().position(|(at, _)| *at <= step) {
            let (_, scene) = pending.remove(pos);
            if obstacle_box.is_none()
                && let Some(o) = obstacle(cell, &scene, config.margin_m)
            {
                obstacle_box = Some(o);
            }
            // The robot knows where its own hand is: a "target" at the hand is the hand.
            let (q_full, _) = read(&world)?;
            let hand_now = cell.arm.kinematics(&chain.from_full(&q_full));
            let seen = scene
                .target
                .as_ref()
                .filter(|tg| {
                    let c = (cell.base_from_camera * Point3::from(tg.centre)).coords;
                    hand_now.points.iter().chain(std::iter::once(&hand_now.tcp)).all(|p| (p - c).norm() > HAND_EXCLUSION_M)
                })
                .map(|tg| {
                    // The cylinder's top centre in the base frame.
                    let c = cell.base_from_camera * Point3::from(tg.centre);
                    let axis = cell.base_from_camera.rotation * Vec3::from(tg.axis);
                    c.coords + axis * (tg.height_m / 2.0)
                });
            // The frame was taken one latency ago.
            track.update(t - config.latency_s, seen, wanted);
            let followed = track.predict(t - config.latency_s, 0.0, 1).map(|p| p[0]);
            let arm: Vec<Vec3> = hand_now.points.iter().copied().chain(std::iter::once(hand_now.tcp)).collect();
            if config.avoid_objects {
                object_boxes = object_obstacles(cell, &scene, followed, &arm, config.margin_m);
            }
        }
        // A control period: the reference, one tracker step, the commanded velocity.
        if step % steps_per_period == 0 {
            let (q_full, v_full) = read(&world)?;
            let q = chain.from_full(&q_full);
            // The encoders agree with the joints' motion, or the arm stops where it is.
            if let Some((j, r)) = encoders.check(&q, &chain.from_full(&v_full), period) {
                stopped = Some(format!("joint {} ({}) read {:.2}° off its motion at {t:.2} s: an implausible encoder reading; the arm was stopped where it was", j + 1, chain.joints[j].name, r.to_degrees()));
                break;
            }
            // No frame with signal for this long: hold where the hand is (a safe stop) and
            // forget the tracks, which would otherwise coast on old frames.
            let blind = t - last_signal_t > FRAMES_LOST_S;
            if blind && !holding {
                holds += 1;
                track = Tracks::default();
            }
            holding = blind;
            if blind {
                held_s += period;
            }
            let here = cell.arm.tcp(&q);
            let reference: Vec<Vec3> = match if blind { None } else { track.predict(t, period, tracker.horizon()) } {
                _ if blind => vec![here; tracker.horizon()],
                Some(points) if points.first().is_some_and(|p| wanted(*p, tracking_now.is_some())) => {
                    tracking_now = points.first().copied();
                    points.iter().map(|p| p + standoff).collect()
                }
                _ => {
                    tracking_now = None;
                    vec![home_tcp; tracker.horizon()]
                }
            };
            reference_path.push(Point3::from(reference[0]));
            reference_now = reference[0];
            let obstacles: Vec<BoxObstacle> = obstacle_box.iter().chain(&object_boxes).cloned().collect();
            match tracker.step(&q, &reference, &obstacles) {
                Ok(s) => {
                    // Integrate from the last commanded positions (servo lag does not add up).
                    for (c, v) in commanded.iter_mut().zip(&velocity) {
                        *c += v * (t - t_command);
                    }
                    velocity = s.velocity;
                    t_command = t;
                }
                Err(e) => return Err(format!("controller: {e}")),
            }
            record.wall_profile.planning_s += clock.lap();
            // Joint-limit hits: a joint within 1° of a limit.
            for (j, qj) in chain.joints.iter().zip(&q) {
                if qj - j.lower < 1f64.to_radians() || j.upper - qj < 1f64.to_radians() {
                    limit_hits += 1;
                }
            }
        }
        // Servo setpoints along the commanded ramp, with the lead that keeps the setpoint
        // generator moving.
        let since = t - t_command + dt;
        for (k, j) in chain.joints.iter().enumerate() {
            let target = ramp_setpoint(commanded[k], velocity[k], accel[k], since, dt);
            world.command_joint(&robot, &j.name, JointCommand::Position(target)).map_err(|e| e.to_string())?;
        }
        world.step();
        world.check_finite().map_err(|e| format!("the physics diverged: {e}"))?;
        collisions.update(&world, |_, _| false);
        record.wall_profile.physics_s += clock.lap();
        // Scores every control period.
        if step % steps_per_period == 0 {
            let poses = world.link_poses(&robot).map_err(|e| e.to_string())?;
            let hand = Point3::from(poses[tcp].translation.vector);
            executed.push(hand);
            if inside(&box_pose, &box_half, &hand) {
                inside_s += period;
            }
            if let Ok(Some(c)) = world.min_distance(&robot, &LinkFilter::Subtree(ARM_ROOT_LINK.into()), &BodyFilter::Named(vec![cell.belt.name.clone()])) {
                min_clearance = min_clearance.min(c.distance_m);
                observer.score("clearance_m", c.distance_m);
            }
            let lookalikes: Vec<InstanceId> = world.parts().iter().filter(|(_, k, _, _)| *k != PartKind::Cylinder).map(|(id, ..)| *id).collect();
            if !lookalikes.is_empty()
                && let Ok(Some(c)) = world.min_distance(&robot, &LinkFilter::Subtree(ARM_ROOT_LINK.into()), &BodyFilter::Ids(lookalikes))
            {
                min_lookalike_clearance = min_lookalike_clearance.min(c.distance_m);
            }
            // The true target: every cylinder whose stand-off point is within reach.
            let tracked_other = |id: InstanceId, world: &SimWorld| {
                tracking_now.is_some_and(|p| {
                    world.parts().iter().any(|(o, k, pose, _)| *o != id && *k == PartKind::Cylinder && (cell.world_from_base * Point3::from(p) - pose * Point3::new(0.0, 0.0, k.model().height_m)).norm() < 0.05)
                })
            };
            for (id, kind, pose, _) in world.parts() {
                if kind != PartKind::Cylinder {
                    continue;
                }
                if !arrivals.contains(&id) {
                    arrivals.push(id);
                    detail.arrivals.push(kind.name().to_string());
                }
                let top = pose * Point3::new(0.0, 0.0, kind.model().height_m);
                let goal = cell.world_from_base * (cell.world_from_base.inverse() * top + Vec3::new(0.0, 0.0, config.standoff_m));
                let reachable = (cell.world_from_base.inverse() * goal - Point3::from(shoulder)).norm() <= config.reach_m;
                if !reachable {
                    continue;
                }
                if !tracked_other(id, &world) {
                    *free_in_reach.entry(id).or_insert(0) += 1;
                }
                *in_reach.entry(id).or_insert(0) += 1;
                let entry = acquire.entry(id).or_insert((t, None));
                let error = (hand - goal).norm();
                let tracked = tracking_now.is_some_and(|p| (cell.world_from_base * Point3::from(p) - top).norm() < 0.05);
                if tracked {
                    *tracked_for.entry(id).or_insert(0) += 1;
                }
                if entry.1.is_none() && tracked && error < ACQUIRED_M {
                    entry.1 = Some(t - entry.0);
                }
                let lock = locked.entry(id).or_insert(false);
                *lock = tracked && (*lock || error < ACQUIRED_M);
                if *lock {
                    errors.push(error);
                    let reference_world = cell.world_from_base * Point3::from(reference_now);
                    reference_errors.push((reference_world - goal).norm());
                    control_errors.push((hand - reference_world).norm());
                }
            }
            record.wall_profile.physics_s += clock.lap();
            if step % (steps_per_period * 2) == 0 {
                observer.time(world.time_s());
                observer.scene(&world.snapshot());
                observer.tool(&poses[tcp]);
                record.wall_profile.observe_s += clock.lap();
            }
        }
    }
    observer.path("plan/reference", &reference_path.iter().map(|p| cell.world_from_base * p).collect::<Vec<_>>(), [80, 160, 255]);
    // The episode's scores.
    record.sim_time_s = world.time_s();
    record.collisions = collisions.events;
    record.collision_pairs = collisions.pairs();
    let belt_contacts = record.collision_pairs.iter().filter(|p| p.ends_with(&format!("- {}", cell.belt.name))).count();
    record.set_metric("min_clearance_m", min_clearance);
    if min_lookalike_clearance.is_finite() {
        record.set_metric("min_lookalike_clearance_m", min_lookalike_clearance);
    }
    record.set_metric("time_inside_box_s", inside_s);
    record.set_metric("belt_contacts", belt_contacts as f64);
    record.set_metric("joint_limit_hits", limit_hits as f64);
    record.set_metric("frames_target_visible", frames_visible as f64);
    record.set_metric("frames_target_detected", frames_detected as f64);
    // Which stage found them: the cylinder search, the fusion stage, the track through the
    // hand's occlusion.
    for (name, n) in ["frames_detected_ransac", "frames_detected_fusion", "frames_detected_tracked"].into_iter().zip(detected_by) {
        record.set_metric(name, n as f64);
    }
    record.set_metric("false_target_frames", false_frames as f64);
    record.set_metric("frames_with_target", frames_with_target as f64);
    if frames_visible > 0 {
        record.set_metric("detection_rate", frames_detected as f64 / frames_visible as f64);
    }
    if !errors.is_empty() {
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        record.set_metric("tracking_rms_m", rms);
        record.set_metric("tracking_max_m", errors.iter().copied().fold(0.0, f64::max));
        let rms = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt();
        record.set_metric("reference_error_rms_m", rms(&reference_errors));
        record.set_metric("control_error_rms_m", rms(&control_errors));
    }
    let acquired: Vec<f64> = acquire.values().filter_map(|a| a.1).collect();
    // Missed: never acquired although in reach for at least MISS_AFTER_S while the cell
    // tracked no other cylinder (one hand tracks one target at a time).
    let missed = acquire.iter().filter(|(id, a)| a.1.is_none() && f64::from(free_in_reach.get(id).copied().unwrap_or(0)) * period >= MISS_AFTER_S).count();
    record.set_metric("targets_missed", missed as f64);
    let arrival_of: BTreeMap<InstanceId, usize> = arrivals.iter().enumerate().map(|(k, id)| (*id, k)).collect();
    let mut targets: Vec<TargetInReach> = acquire
        .iter()
        .map(|(id, (entered, after))| TargetInReach {
            arrival: arrival_of.get(id).copied().unwrap_or(usize::MAX),
            entered_s: *entered,
            in_reach_s: f64::from(in_reach.get(id).copied().unwrap_or(0)) * period,
            free_in_reach_s: f64::from(free_in_reach.get(id).copied().unwrap_or(0)) * period,
            tracked_s: f64::from(tracked_for.get(id).copied().unwrap_or(0)) * period,
            acquired_after_s: *after,
        })
        .collect();
    targets.sort_by_key(|tg| tg.arrival);
    detail.targets = targets;
    record.set_metric("targets_in_reach", acquire.len() as f64);
    record.set_metric("targets_acquired", acquired.len() as f64);
    if !acquired.is_empty() {
        record.set_metric("mean_time_to_acquire_s", acquired.iter().sum::<f64>() / acquired.len() as f64);
    }
    let rms = record.metric("tracking_rms_m");
    record.faults = faults.events;
    if !cell.faults.is_none() {
        record.set_metric("encoder_residual_max_deg", encoders.max_residual_rad.to_degrees());
    }
    if holds > 0 {
        record.set_metric("safe_stops", holds as f64);
        record.set_metric("safe_stop_s", held_s);
    }
    let (outcome, reason) = if belt_contacts > 0 || inside_s > 0.0 {
        (Outcome::Collision, Some(format!("the arm touched the belt {belt_contacts} times and the hand spent {inside_s:.2} s inside its box")))
    } else if record.collisions > 0 {
        (Outcome::Collision, Some(format!("{} collisions: {}", record.collisions, record.collision_pairs.join(", "))))
    } else if let Some(why) = stopped {
        (Outcome::Stopped, Some(why))
    } else if holds > 0 {
        (Outcome::Stopped, Some(format!("no frame with signal for {held_s:.2} s in {holds} spells: the arm held where it was")))
    } else if acquire.is_empty() {
        (Outcome::Incomplete, Some(format!("no cylinder came within reach in {:.0} s", config.duration_s)))
    } else if missed > 0 {
        (Outcome::Lost, Some(format!("{missed} of {} targets in reach were never acquired", acquire.len())))
    } else if acquired.is_empty() {
        (Outcome::Incomplete, Some(format!("no target was in reach long enough to acquire in {:.0} s", config.duration_s)))
    } else if rms.is_some_and(|r| r > ACQUIRED_M) {
        (Outcome::Lost, Some(format!("tracking RMS {:.1} mm", rms.unwrap_or(0.0) * 1000.0)))
    } else {
        (Outcome::Success, None)
    };
    record.finish(outcome, reason);
    record.check_parts_lost(&world);
    observer.time(world.time_s());
    observer.path("executed/hand", &executed, [255, 160, 40]);
    observer.note(&format!("{outcome:?}: {} targets in reach, {} acquired", acquire.len(), acquired.len()));
    record.wall_profile.observe_s += clock.lap();
    Ok(())
}

/// Shows what perception made of a frame: the recognised belt box and the target.
fn show_scene(observer: &mut dyn Observer, cell: &MekaCell, scene: &TofScene, t: f64) {
    let world_from_camera = cell.world_from_base * cell.base_from_camera;
    observer.time(t);
    if let Some(b) = &scene.belt {
        observer.boxes("perception/belt_box", &Boxes3D { poses: vec![box_pose(&b.bbox, &world_from_camera)], half_extents: vec![b.bbox.half_extents], labels: vec!["belt box (seen)".into()], rgb: [255, 120, 0] });
    }
    observer.boxes(
        "perception/objects",
        &Boxes3D {
            poses: scene.objects.iter().map(|o| box_pose(&o.bbox, &world_from_camera)).collect(),
            half_extents: scene.objects.iter().map(|o| o.bbox.half_extents).collect(),
            labels: scene.objects.iter().map(|o| format!("object on the belt ({} points)", o.points)).collect(),
            rgb: [230, 200, 60],
        },
    );
    let points: Vec<Point3> = scene.target.iter().map(|tg| world_from_camera * Point3::from(tg.centre)).collect();
    let labels: Vec<String> = scene.target.iter().map(|tg| format!("target ({:?})", tg.source)).collect();
    observer.points("perception/target", &points, &labels, [60, 220, 90]);
    let regions: Vec<Point3> = scene.regions.iter().map(|r| world_from_camera * Point3::from(r.centroid)).collect();
    let classes: Vec<String> = scene.regions.iter().map(|r| format!("{:?} {:.2}", r.class, r.score.unwrap_or(f64::NAN))).collect();
    observer.points("perception/regions", &regions, &classes, [180, 180, 255]);
}
