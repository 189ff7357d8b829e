//! One KR16 episode: lay out look-alike parts, look at them with the stereo pair, recognise
//! them, pick the asked-for one, lift it and hold it — all in physics — and score it.
//!
//! Perception gets the rendered pair and the calibrations only; the ground truth (the parts'
//! true poses, the world's contacts) is read by the scoring code in this module and nowhere
//! else.

use ct_control::{JointTrajectory, cartesian_line};
use ct_physics::{JointCommand, SimWorld};
use ct_render::Renderer;
use ct_types::{InstanceId, Iso3, PartKind, Point3, stream_rng};
use ct_vision::descriptor::describe_pair;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::cell::{FINGER_JOINT, Kr16Cell, TCP_LINK, empty_world};
use super::grasp::{GRASP_ABOVE_SUPPORT_M, GRASP_BELOW_TOP_M, min_width};
use crate::clock::Lap;
use crate::drive::Drive;
use crate::observer::{Observer, Overlay2D};
use crate::placement::{PartSet, Placement, place};
use ct_scene::WorldSpec;
use crate::record::{CellKind, EpisodeDetail, EpisodeRecord, Outcome, PickDetail};

/// What an episode does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Kr16EpisodeConfig {
    /// Which parts are laid out.
    pub parts: PartSet,
    /// The part to pick; `None` draws one of the laid-out kinds.
    pub target: Option<PartKind>,
}

impl Default for Kr16EpisodeConfig {
    fn default() -> Self {
        Self { parts: PartSet::SquarePair, target: None }
    }
}

/// A part counts as lifted this high above where it lay, metres (scoring, not the pipeline).
const LIFTED_M: f64 = 0.10;
/// Holding time, seconds.
const HOLD_S: f64 = 2.0;
/// The jaws closing this much beyond where they stopped on the part means it is gone, metres.
const GRIP_LOST_M: f64 = 0.004;

/// Runs episode `index` of a batch seeded with `seed`.
pub fn run_episode(cell: &Kr16Cell, config: &Kr16EpisodeConfig, index: usize, seed: u64, observer: &mut dyn Observer) -> EpisodeRecord {
    let wall = Lap::start();
    let episode_seed = crate::batch::episode_seed(seed, index);
    let mut record = EpisodeRecord::new(index, episode_seed, &cell.world.name, CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail::default()));
    let mut detail = PickDetail::default();
    if let Err(reason) = run(cell, config, episode_seed, observer, &mut record, &mut detail) {
        record.finish(Outcome::Error, Some(reason));
    }
    record.detail = EpisodeDetail::Pick(detail);
    if !cell.faults.is_none() {
        record.fault_set = Some(cell.faults.name.clone());
    }
    let mut wall = wall;
    record.wall_time_s = wall.lap();
    record
}

/// Ground truth of the laid-out parts: what the scorer compares with.
struct Truth {
    ids: Vec<(InstanceId, PartKind)>,
    start: Vec<Iso3>,
}

/// The scene an episode of `world` seeded `seed` looks at: the world without its own parts,
/// `parts` laid out from `seed`, the arm `robot` commanded to `home` and 0.25 s stepped.
/// Returns the world, the placements and the parts' ids and kinds in placement order. Shared
/// with dataset export ([`crate::dataset`]), so an export's frame `k` is episode `k`'s scene.
pub(crate) fn lay_out(world: &WorldSpec, robot: &str, home: &[f64], parts: PartSet, seed: u64) -> Result<(SimWorld, Vec<Placement>, Vec<(InstanceId, PartKind)>), String> {
    let spec = std::sync::Arc::new(empty_world(world));
    let mut sim = SimWorld::build(spec, seed).map_err(|e| e.to_string())?;
    let placements = place(world, parts, seed)?;
    let mut ids = Vec::with_capacity(placements.len());
    for (k, p) in placements.iter().enumerate() {
        let id = sim.add_part(p.kind, &p.world_from_part, &format!("{}_{k}", p.kind.short_name())).map_err(|e| e.to_string())?;
        ids.push((id, p.kind));
    }
    sim.command_positions(robot, home).map_err(|e| e.to_string())?;
    sim.step_for(0.25);
    Ok((sim, placements, ids))
}

/// Ends the episode early with `outcome`.
fn stop(record: &mut EpisodeRecord, world: &SimWorld, outcome: Outcome, reason: String) -> Result<(), String> {
    record.finish(outcome, Some(reason));
    record.sim_time_s = world.time_s();
    Ok(())
}

/// The episode body; `Err` is a set-up failure (the record says `error`).
fn run(cell: &Kr16Cell, config: &Kr16EpisodeConfig, seed: u64, observer: &mut dyn Observer, record: &mut EpisodeRecord, detail: &mut PickDetail) -> Result<(), String> {
    let mut clock = Lap::start();
    let robot = cell.robot.clone();
    // The calibration the episode runs on, as the cell knows it (no truth).
    record.set_metric("hand_eye_rms_m", cell.report.hand_eye_rms_m);
    record.set_metric("hand_eye_table_error_m", cell.report.hand_eye_table_error_m);
    // Scored: how far the estimate is from the truth.
    record.set_metric("hand_eye_position_error_m", cell.report.hand_eye_position_error_m);
    record.set_metric("hand_eye_rotation_error_deg", cell.report.hand_eye_rotation_error_deg);
    record.set_metric("hand_eye_table_true_error_m", cell.report.hand_eye_table_true_error_m);
    // Lay out the parts and choose the task.
    let (mut world, placements, ids) = lay_out(&cell.world, &robot, &cell.home, config.parts, seed)?;
    let model = world.robot(&robot).map_err(|e| e.to_string())?.model.clone();
    let tcp_link = model.link_index(TCP_LINK).ok_or("no tcp link")?;
    let chain = cell.ik.chain().clone();
    let mut truth = Truth { ids, start: Vec::new() };
    let mut rng = stream_rng(seed, "task");
    let target_kind = match config.target {
        Some(k) => k,
        None => placements[rng.random_range(0..placements.len())].kind,
    };
    detail.target = target_kind.name().to_string();
    record.task = format!("pick {}", target_kind.name());
    let target_id = truth.ids.iter().find(|(_, k)| *k == target_kind).map(|(id, _)| *id).ok_or_else(|| format!("{target_kind} is not among the laid-out parts"))?;
    truth.start = truth.ids.iter().map(|(id, _)| world.parts().into_iter().find(|p| p.0 == *id).map(|p| p.2).unwrap_or_default()).collect();
    observer.time(world.time_s());
    observer.scene(&world.snapshot());
    observer.note(&record.task);
    record.wall_profile.setup_s = clock.lap();

    // Look (the faults drawn for this episode act on the frame; the frame is checked).
    let mut faults = crate::faults::FaultPlan::draw(&cell.faults, seed);
    let mut renderer = Renderer::new();
    let (frame, mut pair) = match super::faults::look(&mut renderer, &mut world, cell, &mut faults, seed)? {
        Ok(look) => look,
        Err(reason) => {
            record.faults = faults.events;
            return stop(record, &world, Outcome::Refused, reason);
        }
    };
    if !cell.faults.is_none() {
        // Under a fault set, what the frame check measured (for reports; not used).
        let stats = crate::faults::GrayStats::of(&pair.left);
        record.set_metric("frame_noise_ratio", stats.noise / cell.frame_reference.noise.max(0.1));
        record.set_metric("frame_brightness_ratio", stats.mean / cell.frame_reference.mean.max(0.1));
    }
    // Perception works with the calibration it was given, which may be off the true camera.
    pair.calibration.intrinsics = cell.intrinsics_error.believed(&pair.calibration.intrinsics);
    record.wall_profile.render_s = clock.lap();
    let (disparity, observations) = describe_pair(&pair.left, &pair.right, &pair.calibration, &cell.light, &cell.pair_config).map_err(|e| format!("recognition: {e}"))?;
    record.set_metric("objects_seen", observations.len() as f64);
    // Class and confidence per object; `None` without a descriptor or a matching class.
    let mut predictions: Vec<Option<(usize, f32)>> = Vec::with_capacity(observations.len());
    for o in &observations {
        let p = match &o.descriptor {
            Ok(d) => cell.classifier.predict(d).map_err(|e| format!("classification: {e}"))?,
            Err(_) => None,
        };
        predictions.push(p);
    }
    let class = cell.class_of(target_kind).ok_or("target is not a trained class")?;
    let chosen = predictions
        .iter()
        .enumerate()
        .filter_map(|(i, p)| p.filter(|p| p.0 == class).map(|p| (i, p.1)))
        .fold(None, |best: Option<(usize, f32)>, cur| if best.is_some_and(|b| b.1 >= cur.1) { best } else { Some(cur) });
    record.wall_profile.perception_s = clock.lap();
    show_stereo(observer, cell, &frame, &pair, &disparity.disparity, &observations, &predictions, chosen.map(|c| c.0));
    record.wall_profile.observe_s += clock.lap();
    let Some((chosen, confidence)) = chosen else {
        return stop(record, &world, Outcome::NotFound, format!("no object recognised as {target_kind} among {}", observations.len()));
    };
    detail.recognized = Some(target_kind.name().to_string());
    record.set_metric("recognition_confidence", f64::from(confidence));
    let obs = &observations[chosen];
    let depth = obs.depth.as_ref().ok_or("the chosen object has no stereo depth")?;

    // Where to grasp, in the robot base frame (through the hand–eye estimate).
    let to_base = |p: [f64; 3]| cell.base_from_camera * Point3::new(p[0], p[1], p[2]);
    let top = to_base(depth.highest_point_in_camera);
    let centre = to_base(depth.centroid_in_camera);
    // The grasp height: above the support stereo measured around the part (the highest point
    // of a pyramid's apex is often unmatched), else the paper's highest point minus an offset.
    let grasp_z = match depth.surround_depth_m {
        Some(d) => {
            let c = obs.blob.centroid_px;
            let support = cell.base_from_camera * pair.calibration.intrinsics.unproject(c[0], c[1], d);
            if let Err(reason) = super::faults::check_support(&cell.table_top_in_base, &support) {
                record.faults = faults.events;
                return stop(record, &world, Outcome::Refused, reason);
            }
            support.z + GRASP_ABOVE_SUPPORT_M
        }
        None => top.z - GRASP_BELOW_TOP_M,
    };
    let grasp_point = Point3::new(centre.x, centre.y, grasp_z);
    let boundary: Vec<[f64; 2]> = obs.blob.boundary.iter().map(|b| [f64::from(b[0]), f64::from(b[1])]).collect();
    let (_, dir_px) = min_width(&boundary).ok_or("degenerate contour")?;
    let fx = pair.calibration.intrinsics.fx;
    // Score the grasp point against the truth (the part's centroid, its top minus the offset).
    let part_index = truth.ids.iter().position(|(id, _)| *id == target_id).unwrap_or(0);
    let true_pose = cell.world_from_base.inverse() * truth.start[part_index];
    let true_top = true_pose * Point3::new(0.0, 0.0, target_kind.model().height_m);
    let true_support = true_pose * Point3::origin();
    let true_grasp = match depth.surround_depth_m {
        Some(_) => Point3::new(true_top.x, true_top.y, true_support.z + GRASP_ABOVE_SUPPORT_M),
        None => Point3::new(true_top.x, true_top.y, true_top.z - GRASP_BELOW_TOP_M),
    };
    let e = grasp_point - true_grasp;
    record.set_metric("grasp_position_error_m", e.norm());
    record.set_metric("grasp_error_x_m", e.x);
    record.set_metric("grasp_error_y_m", e.y);
    record.set_metric("grasp_error_z_m", e.z);

    // Plan: the grasp whose approach, descent and lift are clear of what the cell perceived.
    let (q_now, _) = world.joint_state(&robot).map_err(|e| e.to_string())?;
    let start = chain.from_full(&q_now);
    let request = super::paths::GraspRequest {
        cell: super::paths::CellGeometry::of(cell),
        observations: &observations,
        chosen,
        intrinsics: &pair.calibration.intrinsics,
        grasp_point,
        narrow_dir_px: dir_px,
        metres_per_px: depth.median_depth_m / fx,
        q_full: &q_now,
        start: &start,
    };
    let plan = match super::paths::plan_grasp(&request)? {
        Ok(plan) => plan,
        Err(why) => return stop(record, &world, Outcome::Unreachable, why),
    };
    record.set_metric("planned_clearance_m", plan.clearance.min_m());
    record.set_metric("planned_arm_clearance_m", plan.clearance.arm_m);
    if plan.clearance.payload_m.is_finite() {
        record.set_metric("planned_payload_clearance_m", plan.clearance.payload_m);
    }
    record.set_metric("grasp_candidates_refused", plan.refused as f64);
    let (grasp, q_above, opening) = (plan.grasp, plan.q_above, plan.opening);
    let above = Iso3::translation(0.0, 0.0, cell.pipeline.grasp.approach_m) * grasp;
    let lifted = Iso3::translation(0.0, 0.0, cell.pipeline.grasp.lift_m) * grasp;
    let vmax: Vec<f64> = chain.joints.iter().map(|j| 0.8 * j.velocity).collect();
    let amax: Vec<f64> = chain.joints.iter().map(|j| 0.8 * j.acceleration).collect();
    let approach = JointTrajectory::plan(&start, &q_above, &vmax, &amax);
    let solve = |pose: &Iso3, prev: &[f64]| cell.ik.solve_nearest(pose, prev).map(|q| q.to_vec());
    let Ok(descend) = cartesian_line(&chain, &above, &grasp, &q_above, 0.005, cell.pipeline.grasp.line_speed_mps, cell.pipeline.grasp.line_accel_mps2, solve) else {
        return stop(record, &world, Outcome::Unreachable, "the straight descent onto the part is not reachable".into());
    };
    let q_grasp: Vec<f64> = descend.trajectory.end().map(<[f64]>::to_vec).unwrap_or_default();
    let Ok(lift) = cartesian_line(&chain, &grasp, &lifted, &q_grasp, 0.005, cell.pipeline.grasp.line_speed_mps, cell.pipeline.grasp.line_accel_mps2, solve) else {
        return stop(record, &world, Outcome::Unreachable, "the straight lift is not reachable".into());
    };
    let world_path: Vec<Point3> = std::iter::once(cell.world_from_base * Point3::from(chain.forward(&start).translation.vector))
        .chain(descend.poses.iter().chain(&lift.poses).map(|p| cell.world_from_base * Point3::from(p.translation.vector)))
        .collect();
    record.wall_profile.planning_s = clock.lap();
    observer.path("plan/tool_path", &world_path, [80, 160, 255]);
    observer.points("plan/grasp", &[cell.world_from_base * grasp_point], &["grasp".to_string()], [255, 80, 80]);
    record.wall_profile.observe_s += clock.lap();

    // Execute.
    world.command_joint(&robot, FINGER_JOINT, JointCommand::Position(opening)).map_err(|e| e.to_string())?;
    let finger = model.joint_index(FINGER_JOINT).ok_or("no finger joint")?;
    let mut drive = Drive::new(world, &robot, chain, tcp_link, &["finger_"], clock, observer);
    drive.faults = faults;
    // The fingers on the intended part are the grasp, not a collision.
    drive.grasped = Some(target_id);
    drive.follow(approach.duration_s(), &|t| approach.sample(t).0)?;
    let traj = &descend.trajectory;
    drive.follow(traj.duration_s(), &|t| traj.sample(t).0)?;
    // Close on the part with the force limit; wait until the fingers stop.
    drive.world.command_joint(&robot, FINGER_JOINT, JointCommand::Push { velocity: -cell.pipeline.grasp.close_speed_mps, effort: cell.pipeline.grasp.grip_force_n }).map_err(|e| e.to_string())?;
    let t_close = drive.world.time_s();
    let dt = drive.world.timestep_s();
    let mut still = 0.0;
    drive.wait(2.0, |w| {
        let v = w.joint_state(&robot).map(|(_, v)| v[finger]).unwrap_or(0.0);
        still = if v.abs() < 2e-3 { still + dt } else { 0.0 };
        w.time_s() - t_close > 0.2 && still > 0.15
    })?;
    // The jaws hold the part where they stopped: the drive watches that they stay there.
    let closed_at = drive.world.joint_state(&robot).map_err(|e| e.to_string())?.0[finger];
    let (velocity, effort) = (-cell.pipeline.grasp.close_speed_mps, cell.pipeline.grasp.grip_force_n);
    drive.grip = Some(crate::drive::Grip::Jaws { joint: finger, name: FINGER_JOINT.to_string(), closed_at, velocity, effort, tolerance: GRIP_LOST_M });
    let t_grip = drive.world.time_s();
    drive.faults.gripped(Some(t_grip));
    // From here the part is the robot's payload: what it strikes is a collision.
    drive.collisions.carry(&drive.world, Some(target_id));
    let traj = &lift.trajectory;
    drive.follow(traj.duration_s(), &|t| traj.sample(t).0)?;
    // Hold and watch the intended part.
    let z0 = truth.start[part_index].translation.vector.z;
    let target_z = |world: &SimWorld| world.parts().into_iter().find(|p| p.0 == target_id).map(|p| p.2.translation.vector.z).unwrap_or(f64::NEG_INFINITY);
    let mut max_lift: f64 = target_z(&drive.world) - z0;
    let mut held = 0.0;
    drive.wait(HOLD_S, |w| {
        let lift_now = target_z(w) - z0;
        max_lift = max_lift.max(lift_now);
        if lift_now >= LIFTED_M {
            held += dt;
        }
        false
    })?;
    let world = &drive.world;
    let final_lift = target_z(world) - z0;
    record.wall_profile.physics_s = drive.physics_s;
    record.wall_profile.observe_s += drive.observe_s;
    record.set_metric("lift_height_m", max_lift.max(0.0));
    record.set_metric("held_s", held);
    // What is in the gripper: any part raised well above where it lay.
    let raised: Vec<PartKind> = truth
        .ids
        .iter()
        .zip(&truth.start)
        .filter(|((id, _), start)| world.parts().into_iter().find(|p| p.0 == *id).is_some_and(|p| p.2.translation.vector.z - start.translation.vector.z >= 0.05))
        .map(|((_, k), _)| *k)
        .collect();
    detail.picked = raised.first().map(|k| k.name().to_string());
    record.collisions = drive.collisions.events;
    record.collision_pairs = drive.collisions.pairs();
    record.sim_time_s = world.time_s();
    let held_it = final_lift >= LIFTED_M && held >= HOLD_S - 2.0 * dt;
    record.faults = std::mem::take(&mut drive.faults.events);
    if !cell.faults.is_none() {
        record.set_metric("encoder_residual_max_deg", drive.encoder_residual_max_rad().to_degrees());
    }
    let (outcome, reason) = if let (Some((t, what)), false) = (&drive.grip_lost, held_it || record.collisions > 0) {
        // The cell saw the grip go: a detected drop (whatever the truth, which the test checks).
        record.set_metric("drop_detected_s", *t);
        (Outcome::Dropped, Some(format!("grip lost at {t:.2} s, detected: {what}")))
    } else if let (Some(why), false) = (&drive.stopped, held_it || record.collisions > 0) {
        (Outcome::Stopped, Some(why.clone()))
    } else if held_it && record.collisions == 0 {
        (Outcome::Success, None)
    } else if held_it {
        // The part is held, but a pick that struck something (the robot or the part it
        // carries) is not a success.
        (Outcome::Collision, Some(format!("held {target_kind}, but the robot struck {}", record.collision_pairs.join(", "))))
    } else if raised.iter().any(|k| *k != target_kind) {
        (Outcome::WrongPart, Some(format!("picked {} instead of {target_kind}", raised.iter().find(|k| **k != target_kind).map(|k| k.name()).unwrap_or("?"))))
    } else if max_lift >= LIFTED_M {
        (Outcome::Dropped, Some(format!("lifted {:.0} mm, then dropped during the hold", max_lift * 1000.0)))
    } else {
        (Outcome::Missed, Some(format!("the part rose only {:.0} mm", max_lift.max(0.0) * 1000.0)))
    };
    record.finish(outcome, reason);
    record.check_parts_lost(&drive.world);
    let time = drive.world.time_s();
    let observer = drive.observer();
    observer.time(time);
    observer.score("success", if outcome == Outcome::Success { 1.0 } else { 0.0 });
    observer.score("collisions", record.collisions as f64);
    if let Some(e) = record.metric("grasp_position_error_m") {
        observer.score("grasp_position_error_m", e);
    }
    observer.note(&format!("{:?}{}", outcome, record.failure_reason.as_ref().map(|r| format!(": {r}")).unwrap_or_default()));
    Ok(())
}

/// Shows the stereo pair, its depth, and what recognition made of each object.
#[allow(clippy::too_many_arguments)]
fn show_stereo(
    observer: &mut dyn Observer,
    cell: &Kr16Cell,
    frame: &ct_render::SensorFrame,
    pair: &ct_render::StereoImages,
    disparity: &ct_types::Image<f32>,
    observations: &[ct_vision::descriptor::Observation],
    predictions: &[Option<(usize, f32)>],
    chosen: Option<usize>,
) {
    let k = pair.calibration.intrinsics;
    let world_from_left = frame.ground_truth.world_from_camera;
    let world_from_right = world_from_left * Iso3::translation(pair.calibration.baseline_m, 0.0, 0.0);
    let left = format!("{}/left", cell.sensor.name);
    let right = format!("{}/right", cell.sensor.name);
    observer.camera(&left, &k, &world_from_left);
    observer.camera(&right, &k, &world_from_right);
    observer.image(&left, "image", crate::observer::ImageLayer::Gray(&pair.left));
    observer.image(&right, "image", crate::observer::ImageLayer::Gray(&pair.right));
    observer.image(&left, "true_depth", crate::observer::ImageLayer::Depth(&frame.ground_truth.depth));
    // Stereo depth from the measured disparity: z = f·b / d.
    let fb = pair.calibration.focal_baseline_px_m() as f32;
    let depth = disparity.map(|&v| if v > 0.0 && v.is_finite() { fb / v } else { 0.0 });
    observer.image(&left, "stereo_depth", crate::observer::ImageLayer::Depth(&depth));
    let labels: Vec<String> = observations
        .iter()
        .zip(predictions)
        .enumerate()
        .map(|(i, (_, p))| {
            let class = p.and_then(|p| cell.classes.get(p.0)).map(|k| k.short_name()).unwrap_or("?");
            let conf = p.map(|p| format!("{:.2}", p.1)).unwrap_or_default();
            format!("{class} {conf}{}", if chosen == Some(i) { " ← pick" } else { "" })
        })
        .collect();
    let contours = Overlay2D {
        contours: observations.iter().map(|o| o.blob.boundary.iter().map(|b| [b[0] as f32, b[1] as f32]).collect()).collect(),
        points: Vec::new(),
        labels: labels.clone(),
        rgb: [60, 220, 90],
    };
    observer.overlay(&left, "image", "contours", &contours);
    let centroids = Overlay2D { contours: Vec::new(), points: observations.iter().map(|o| [o.blob.centroid_px[0] as f32, o.blob.centroid_px[1] as f32]).collect(), labels, rgb: [250, 200, 40] };
    observer.overlay(&left, "image", "centroids", &centroids);
}
