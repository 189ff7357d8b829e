//! One pick attempt: the suction grasp planned from a recognised surface (the cup along the
//! surface's normal, through the estimated sensor pose), executed in physics — over the bin,
//! down the normal, vacuum on, lift, over the tray, release — and scored.

use std::collections::BTreeMap;

use ct_control::{JointTrajectory, Kr16Ik, cartesian_line};
use ct_render::SensorFrame;
use ct_types::{InstanceId, Iso3, Point3, UnitQuat, Vec3, na};
use ct_vision_bin::pipeline::RecognisedPart;

use super::cell::BinCell;
use crate::path_check::{Checker, PathClearance, Payload};
use super::training::FaceModel;
use super::truth::{body_at, parts_in};
use crate::drive::Drive;
use crate::known_scene::{KnownScene, part_pieces};
use crate::kr16::grasp::top_down_grasp;
use crate::record::{Attempt, Outcome};

/// The cup stops this far short of the surface and the vacuum pulls the part in, metres.
const STANDOFF_M: f64 = 0.002;
/// Height above the bin's rim and the tray's rim at which the arm travels, metres.
const CLEAR_M: f64 = 0.12;
/// Straight moves: fast and slow (the last centimetres to the surface) speeds, acceleration.
pub(crate) const FAST_MPS: f64 = 0.25;
pub(crate) const SLOW_MPS: f64 = 0.06;
const ACCEL_MPS2: f64 = 1.0;

/// A planned pick.
#[derive(Clone, Debug)]
pub(crate) struct PickPlan {
    /// What perception saw.
    pub part: RecognisedPart,
    /// The cell's model of the face.
    pub face: FaceModel,
    /// The cup's pose at the surface (base frame; `+z` into the surface).
    pub grasp: Iso3,
    /// The joints above the surface (chain order).
    pub q_above: [f64; 6],
    /// Angle from the tool's `x` to the face frame's `x`, about the tool's `z`.
    pub tool_to_face_rad: f64,
    /// Where the lift out of the heap ends (base frame): along the normal, straight up, or
    /// up and away from what the part lies against; it first rises [`PRE_LIFT_M`] along the
    /// normal to `lift_via` (a part dragged sideways on the floor turns about the cup).
    pub lift_via: Iso3,
    pub lift: Iso3,
    /// Over the bin at travel height after the lift (base frame).
    pub high_out: Iso3,
    /// Over the tray at travel height, and the release pose (base frame).
    pub over_tray: Iso3,
    pub drop: Iso3,
    /// The least clearances of the checked paths.
    pub clearance: PathClearance,
}

fn tilted_tool(normal: &Vec3, yaw: f64) -> UnitQuat {
    let down = top_down_grasp(&Point3::origin(), &(UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw) * Vec3::x())).rotation;
    let tilt = UnitQuat::rotation_between(&(-Vec3::z()), &(-normal)).unwrap_or_else(UnitQuat::identity);
    tilt * down
}

/// Lift of the carried part out of the heap: the height gained, metres.
const LIFT_M: f64 = 0.06;
/// The lift's first, straight part along the normal, metres.
pub(crate) const PRE_LIFT_M: f64 = 0.012;
/// Sideways offsets of the lift tried when the straight ones would drag the part along what
/// it lies against, metres.
const LIFT_SHIFTS_M: [f64; 2] = [0.012, 0.024];
/// Travel heights above the rims tried after the lift, metres.
const TRAVEL_M: [f64; 2] = [CLEAR_M, CLEAR_M + 0.10];

/// The base-frame height of the bin's rim.
fn rim_z(cell: &BinCell) -> f64 {
    (cell.world_from_base.inverse() * cell.bin.world_from_floor * Point3::new(0.0, 0.0, cell.bin.inner_size_m[2])).z
}

/// The ends of the lift tried, in order: along the normal, straight up, then up and away in
/// eight directions at growing offsets.
fn lift_candidates(p: &Vec3, n: &Vec3, r: UnitQuat) -> Vec<Iso3> {
    let mut ends = vec![p + n * LIFT_M, p + Vec3::z() * LIFT_M];
    for shift in LIFT_SHIFTS_M {
        for k in 0..8 {
            let a = std::f64::consts::TAU * f64::from(k) / 8.0;
            ends.push(p + Vec3::z() * LIFT_M + Vec3::new(a.cos(), a.sin(), 0.0) * shift);
        }
    }
    ends.into_iter().map(|e| Iso3::from_parts(e.into(), r)).collect()
}

/// Plans the pick of `part` (camera frame) in attempt `attempt` from the arm's joints
/// `q_full`, checking every path against `known` (`target`: the part's own stand-in there).
/// `Err` says why not: the surface is too steep, no IK solution reaches it, or every
/// candidate path (12 tool yaws, 18 lifts, 2 travel heights) would bring the arm within the
/// pipeline's `pick.bin_clearance_m` of a known body, or the carried part within
/// `pick.payload_clearance_m` — naming what the last candidate would have struck.
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan_pick(cell: &BinCell, known: &KnownScene, target: Option<InstanceId>, part: &RecognisedPart, face: &FaceModel, q_full: &[f64], attempt: usize) -> Result<PickPlan, String> {
    let chain = cell.ik.chain();
    let p = cell.base_from_camera * Point3::from(part.centroid_in_camera);
    let n = (cell.base_from_camera.rotation * Vec3::from(part.normal_in_camera)).normalize();
    let tilt = n.z.acos().to_degrees();
    if tilt > cell.pick.max_tilt_deg {
        return Err(format!("its normal is {tilt:.0}° from vertical (at most {:.0}°)", cell.pick.max_tilt_deg));
    }
    let start = chain.from_full(q_full);
    let start6: [f64; 6] = start.clone().try_into().map_err(|_| "the arm is not a 6-joint chain".to_string())?;
    let checker = Checker { ik: &cell.ik, known, q_full, world_from_base: cell.world_from_base, target, arm_margin_m: cell.pick.bin_clearance_m, payload_margin_m: cell.pick.payload_clearance_m };
    let base_from_part = cell.base_from_camera * part.camera_from_face * face.face_from_part;
    let rim = rim_z(cell);
    // Tool yaws about the normal, nearest to the arm's posture first.
    let mut yaws: Vec<(f64, Iso3, Iso3, [f64; 6])> = Vec::new();
    for k in 0..12 {
        let r = tilted_tool(&n, std::f64::consts::TAU * f64::from(k) / 12.0);
        let grasp = Iso3::from_parts(na::Translation3::from(p.coords), r);
        let above = Iso3::from_parts(na::Translation3::from(p.coords + n * cell.pick.approach_m), r);
        let Ok(q_above) = cell.ik.solve_nearest(&above, &start) else { continue };
        let cost: f64 = q_above.iter().zip(&start).map(|(a, b)| (a - b).powi(2)).sum();
        yaws.push((cost, grasp, above, q_above));
    }
    yaws.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut why = if yaws.is_empty() { "no IK solution above the surface".to_string() } else { String::new() };
    for (_, grasp, above, q_above) in yaws {
        let mut found = PathClearance::default();
        // In: over the bin, down to the approach point, down the normal to the surface.
        let high_in = Iso3::from_parts(na::Translation3::new(above.translation.x, above.translation.y, above.translation.z.max(rim + CLEAR_M)), grasp.rotation);
        let approach = (|| {
            let q_high = cell.ik.solve_nearest(&high_in, &q_above).map_err(|_| "no IK solution over the bin".to_string())?;
            checker.joint_move(&start6, &q_high, None, &mut found, "the move over the bin")?;
            let q = checker.line(&high_in, &above, &q_high, None, None, &mut found, "the move down to the approach point")?;
            checker.line(&above, &grasp, &q, None, None, &mut found, "the descent along the normal")
        })();
        let q_grasp = match approach {
            Ok(q) => q,
            Err(e) => {
                why = e;
                continue;
            }
        };
        // Out: the part is the payload from here on.
        let payload = Payload { pieces: part_pieces(face.kind), tool_from_part: grasp.inverse() * base_from_part, label: format!("{}/{}", part.class, part.face) };
        let supports = match checker.supports(&grasp, &payload) {
            Ok(s) => s,
            Err(e) => return Err(e),
        };
        let provisional = PickPlan { part: part.clone(), face: face.clone(), grasp, q_above, tool_to_face_rad: tool_to_face(cell, part, &grasp), lift_via: grasp, lift: grasp, high_out: grasp, over_tray: grasp, drop: grasp, clearance: PathClearance::default() };
        let drop = tray_pose(cell, attempt, &provisional, drop_height(&provisional, attempt));
        let lift_via = Iso3::from_parts((p.coords + n * PRE_LIFT_M).into(), grasp.rotation);
        for lift in lift_candidates(&p.coords, &n, grasp.rotation) {
            let mut found_lift = found.clone();
            let mut s = supports.clone();
            let lifted = checker
                .line(&grasp, &lift_via, &q_grasp, Some(&payload), Some(&mut s), &mut found_lift, "the lift")
                .and_then(|q| checker.line(&lift_via, &lift, &q, Some(&payload), Some(&mut s), &mut found_lift, "the lift"))
                .and_then(|q| checker.left_supports(&s, &payload, "the lift").map(|()| q));
            let q_lift = match lifted {
                Ok(q) => q,
                Err(e) => {
                    why = e;
                    continue;
                }
            };
            for travel in TRAVEL_M {
                let mut found_out = found_lift.clone();
                let high_out = Iso3::from_parts(na::Translation3::new(lift.translation.x, lift.translation.y, lift.translation.z.max(rim + travel)), grasp.rotation);
                let over_tray = Iso3::from_parts(na::Translation3::new(drop.translation.x, drop.translation.y, tray_top_z(cell) + travel), drop.rotation);
                let out = (|| {
                    let q_high = checker.line(&lift, &high_out, &q_lift, Some(&payload), None, &mut found_out, "the move up out of the bin")?;
                    let q_tray = cell.ik.solve_nearest(&over_tray, &q_high).map_err(|_| "no IK solution over the tray".to_string())?;
                    checker.joint_move(&q_high, &q_tray, Some(&payload), &mut found_out, "the move over the tray")?;
                    checker.line(&over_tray, &drop, &q_tray, Some(&payload), None, &mut found_out, "the move down into the tray")
                })();
                match out {
                    Ok(_) => return Ok(PickPlan { lift_via, lift, high_out, over_tray, drop, clearance: found_out, ..provisional }),
                    Err(e) => why = e,
                }
            }
        }
    }
    Err(why)
}

/// Angle from the tool's `x` to the recognised face frame's `x`, about the tool's `z`.
fn tool_to_face(cell: &BinCell, part: &RecognisedPart, grasp: &Iso3) -> f64 {
    let face_x = cell.base_from_camera.rotation * (part.camera_from_face.rotation * Vec3::x());
    let in_tool = grasp.rotation.inverse() * face_x;
    in_tool.y.atan2(in_tool.x)
}

/// The base-frame height of the tray's rim.
fn tray_top_z(cell: &BinCell) -> f64 {
    (cell.world_from_base.inverse() * cell.tray.world_from_floor).translation.z + cell.tray.inner_size_m[2]
}

/// Height of the cup above the tray floor at the release: the part's depth below the face
/// plus a gap, a layer higher for every nine parts already placed.
fn drop_height(plan: &PickPlan, attempt: usize) -> f64 {
    plan.face.depth_below_m + 0.012 + 0.025 * (attempt / 9) as f64
}

/// Moves the tool of `ik`'s chain along a straight line from where it is to `to` (base
/// frame); `false` if the line is not reachable.
pub(crate) fn line(ik: &Kr16Ik, drive: &mut Drive<'_>, to: &Iso3, speed: f64) -> Result<bool, String> {
    let chain = ik.chain();
    let q_full = drive.world.joint_state(&drive.robot).map_err(|e| e.to_string())?.0;
    let q = chain.from_full(&q_full);
    let from = chain.forward(&q);
    let solve = |pose: &Iso3, prev: &[f64]| ik.solve_nearest(pose, prev).map(|q| q.to_vec());
    let Ok(l) = cartesian_line(chain, &from, to, &q, 0.005, speed, ACCEL_MPS2, solve) else { return Ok(false) };
    let traj = &l.trajectory;
    drive.follow(traj.duration_s(), &|t| traj.sample(t).0)?;
    Ok(true)
}

/// Moves the arm of `ik`'s chain in joint space to `q` (chain order).
pub(crate) fn joint_move(ik: &Kr16Ik, drive: &mut Drive<'_>, q: &[f64]) -> Result<(), String> {
    let chain = ik.chain();
    let q_full = drive.world.joint_state(&drive.robot).map_err(|e| e.to_string())?.0;
    let start = chain.from_full(&q_full);
    let vmax: Vec<f64> = chain.joints.iter().map(|j| 0.8 * j.velocity).collect();
    let amax: Vec<f64> = chain.joints.iter().map(|j| 0.8 * j.acceleration).collect();
    let traj = JointTrajectory::plan(&start, q, &vmax, &amax);
    drive.follow(traj.duration_s(), &|t| traj.sample(t).0)
}

/// The tool pose (base frame) that puts the held part in slot `slot` of the tray with the
/// face frame's `x` along the tray's `x`, the cup `height_m` above the tray floor.
fn tray_pose(cell: &BinCell, slot: usize, plan: &PickPlan, height_m: f64) -> Iso3 {
    let [x, y, _] = cell.tray.inner_size_m;
    let (col, row) = (slot % 3, (slot / 3) % 3);
    let u = -x / 2.0 + 0.05 + (x - 0.10) * col as f64 / 2.0;
    let v = -y / 2.0 + 0.05 + (y - 0.10) * row as f64 / 2.0;
    let down = UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI);
    let r = cell.tray.world_from_floor.rotation * down * UnitQuat::from_axis_angle(&Vec3::z_axis(), -plan.tool_to_face_rad);
    let world = Iso3::from_parts((cell.tray.world_from_floor * Point3::new(u, v, height_m)).coords.into(), r);
    cell.world_from_base.inverse() * world
}

/// Executes `plan` in `drive`'s world and scores it. `frame` is the capture it was planned
/// from (its ground truth names the part under the grasp).
pub(crate) fn execute_pick(cell: &BinCell, plan: &PickPlan, frame: &SensorFrame, attempt: usize, drive: &mut Drive<'_>) -> Result<Attempt, String> {
    let robot = cell.robot.clone();
    let mut metrics = BTreeMap::new();
    // Ground truth at the grasp pixel: the body, its surface point and normal.
    let c = Point3::from(plan.part.centroid_in_camera);
    let pixel = cell.intrinsics.project(&c);
    let intended: Option<InstanceId> = pixel.and_then(|[u, v]| body_at(frame, u, v));
    if let Some([u, v]) = pixel {
        let (x, y) = (u.round() as usize, v.round() as usize);
        let gt = &frame.ground_truth;
        if x < gt.depth.width() && y < gt.depth.height() {
            let z = f64::from(*gt.depth.get(x, y));
            if z > 0.0 {
                let true_point = gt.world_from_camera * gt.intrinsics.unproject(u, v, z);
                let planned = cell.world_from_base * Point3::from(plan.grasp.translation.vector);
                let e = planned - true_point;
                metrics.insert("grasp_position_error_m".to_string(), e.norm());
                metrics.insert("grasp_error_x_m".to_string(), e.x);
                metrics.insert("grasp_error_y_m".to_string(), e.y);
                metrics.insert("grasp_error_z_m".to_string(), e.z);
                let n_true = gt.world_from_camera.rotation * Vec3::from(gt.normal.get(x, y).map(f64::from));
                let n_est = cell.world_from_base.rotation * (plan.grasp.rotation * -Vec3::z());
                if n_true.norm() > 0.5 {
                    let cos = n_true.normalize().dot(&n_est).abs().min(1.0);
                    metrics.insert("normal_error_deg".to_string(), cos.acos().to_degrees());
                }
            }
        }
    }
    let intended_name = intended.and_then(|id| drive.world.body_info(id).map(|(n, _)| n.to_string()));
    let tray_before: Vec<InstanceId> = parts_in(&drive.world, &cell.tray, 0.05).into_iter().map(|p| p.0).collect();
    drive.grasped = intended;
    let n = plan.grasp.rotation * -Vec3::z();
    let p = plan.grasp.translation.vector;
    let rim = rim_z(cell);
    let above = Iso3::from_parts((p + n * cell.pick.approach_m).into(), plan.grasp.rotation);
    let high = Iso3::from_parts(na::Translation3::new(above.translation.x, above.translation.y, above.translation.z.max(rim + CLEAR_M)), plan.grasp.rotation);
    metrics.insert("planned_clearance_m".to_string(), plan.clearance.min_m());
    metrics.insert("planned_arm_clearance_m".to_string(), plan.clearance.arm_m);
    metrics.insert("planned_payload_clearance_m".to_string(), plan.clearance.payload_m);
    // How far the planned lift moves the part sideways (world frame): 0 straight up.
    let shift = cell.world_from_base.rotation * (plan.lift.translation.vector - plan.grasp.translation.vector);
    metrics.insert("planned_lift_shift_x_m".to_string(), shift.x);
    metrics.insert("planned_lift_shift_y_m".to_string(), shift.y);
    let end = |outcome: Outcome, reason: Option<String>, picked: Option<String>, metrics: BTreeMap<String, f64>, drive: &Drive<'_>| Attempt {
        attempt,
        outcome,
        failure_reason: reason,
        recognized: Some(format!("{}/{}", plan.part.class, plan.part.face)),
        intended: intended_name.clone(),
        picked,
        metrics,
        end_time_s: drive.world.time_s(),
    };
    // Over the bin, then down the normal.
    let q_high = cell.ik.solve_nearest(&high, &plan.q_above).map_err(|e| e.to_string());
    let Ok(q_high) = q_high else { return Ok(end(Outcome::Unreachable, Some("no IK solution over the bin".into()), None, metrics, drive)) };
    drive.collisions.phase = "approach".into();
    joint_move(&cell.ik, drive, &q_high)?;
    if !line(&cell.ik, drive, &above, FAST_MPS)? {
        return Ok(end(Outcome::Unreachable, Some("the move down to the approach point is not reachable".into()), None, metrics, drive));
    }
    drive.collisions.phase = "descent".into();
    // What the part lies on before the vacuum comes on is its support when the lift begins:
    // the vacuum pulls it a millimetre or so off the floor first, and that gap is no strike.
    let lying_on = intended.map(|i| drive.collisions.touching(&drive.world, i)).unwrap_or_default();
    drive.world.set_suction(&robot, true).map_err(|e| e.to_string())?;
    let standoff = Iso3::from_parts((p + n * STANDOFF_M).into(), plan.grasp.rotation);
    if !line(&cell.ik, drive, &standoff, SLOW_MPS)? {
        drive.world.set_suction(&robot, false).map_err(|e| e.to_string())?;
        joint_move(&cell.ik, drive, &cell.ik.chain().from_full(&cell.home))?;
        return Ok(end(Outcome::Unreachable, Some("the straight move down the normal onto the surface is not reachable".into()), None, metrics, drive));
    }
    let sealed_on = |drive: &Drive<'_>| drive.world.suction_state(&robot).ok().filter(|s| s.sealed).and_then(|s| s.body);
    let mut held = None;
    drive.wait(0.5, |w| w.suction_state(&robot).is_ok_and(|s| s.sealed))?;
    if let Some(b) = sealed_on(drive) {
        held = Some(b);
    } else {
        let press = Iso3::from_parts((p - n * cell.pick.press_m).into(), plan.grasp.rotation);
        line(&cell.ik, drive, &press, SLOW_MPS)?;
        drive.wait(0.4, |w| w.suction_state(&robot).is_ok_and(|s| s.sealed))?;
        held = held.or(sealed_on(drive));
    }
    let Some(body) = held else {
        drive.world.set_suction(&robot, false).map_err(|e| e.to_string())?;
        let seal = drive.world.suction_state(&robot).map(|s| format!("{:?}, {} of {} lip rays on a surface", s.seal, s.rays_hit, s.rays)).unwrap_or_default();
        let q = drive.world.joint_state(&robot).map_err(|e| e.to_string())?.0;
        let tcp_now = cell.ik.chain().forward(&cell.ik.chain().from_full(&q));
        metrics.insert("cup_to_surface_m".to_string(), (tcp_now.translation.vector - p).dot(&n));
        line(&cell.ik, drive, &high, FAST_MPS)?;
        joint_move(&cell.ik, drive, &cell.ik.chain().from_full(&cell.home))?;
        return Ok(end(Outcome::Missed, Some(format!("the cup did not seal ({seal})")), None, metrics, drive));
    };
    drive.grasped = Some(body);
    drive.grip = Some(crate::drive::Grip::Vacuum { body });
    drive.faults.gripped(Some(drive.world.time_s()));
    // From the lift on the part is the robot's payload: what it strikes is a collision.
    drive.collisions.carry(&drive.world, Some(body));
    if intended == Some(body) {
        drive.collisions.add_supports(&lying_on);
    }
    let held_name = drive.world.body_info(body).map(|(n, _)| n.to_string());
    // The arm stopped on the way (the seal lost, an encoder jump): the attempt ends where it
    // is, the part it held still counted as held, for the cell to back off from.
    let halted = |drive: &Drive<'_>| {
        drive.stopped.as_ref().map(|why| {
            let outcome = if drive.grip_lost.is_some() { Outcome::Dropped } else { Outcome::Stopped };
            (outcome, Some(why.clone()))
        })
    };
    // Lift out of the heap as planned, then up over the rim.
    drive.collisions.phase = "lift".into();
    line(&cell.ik, drive, &plan.lift_via, SLOW_MPS)?;
    line(&cell.ik, drive, &plan.lift, FAST_MPS)?;
    drive.collisions.phase = "move out of the bin".into();
    line(&cell.ik, drive, &plan.high_out, FAST_MPS)?;
    if let Some((outcome, why)) = halted(drive) {
        return Ok(end(outcome, why, held_name, metrics, drive));
    }
    // Over the tray, down, release.
    let over_tray = plan.over_tray;
    drive.collisions.phase = "move over the tray".into();
    joint_move(&cell.ik, drive, &{
        let q_now = cell.ik.chain().from_full(&drive.world.joint_state(&robot).map_err(|e| e.to_string())?.0);
        cell.ik.solve_nearest(&over_tray, &q_now).map_err(|e| format!("over the tray: {e}"))?.to_vec()
    })?;
    drive.collisions.phase = "move down into the tray".into();
    line(&cell.ik, drive, &plan.drop, FAST_MPS)?;
    if let Some((outcome, why)) = halted(drive) {
        return Ok(end(outcome, why, held_name, metrics, drive));
    }
    drive.collisions.phase = "release and return".into();
    let was_held = sealed_on(drive) == Some(body);
    drive.grip = None;
    drive.faults.gripped(None);
    drive.world.set_suction(&robot, false).map_err(|e| e.to_string())?;
    drive.collisions.carry(&drive.world, None);
    drive.wait(0.5, |_| false)?;
    line(&cell.ik, drive, &over_tray, FAST_MPS)?;
    drive.grasped = None;
    joint_move(&cell.ik, drive, &cell.ik.chain().from_full(&cell.home))?;
    // Where did the parts go?
    let placed: Vec<InstanceId> = parts_in(&drive.world, &cell.tray, 0.05).into_iter().map(|p| p.0).filter(|id| !tray_before.contains(id)).collect();
    let placed_names: Vec<String> = placed.iter().filter_map(|id| drive.world.body_info(*id).map(|(n, _)| n.to_string())).collect();
    let picked = placed_names.first().cloned().or(held_name.clone());
    let (outcome, reason) = if intended.is_some_and(|i| placed.contains(&i)) && placed.len() == 1 {
        (Outcome::Success, None)
    } else if !placed.is_empty() {
        (Outcome::WrongPart, Some(format!("placed {} instead of {}", placed_names.join(", "), intended_name.clone().unwrap_or_else(|| "the surface under the grasp".into()))))
    } else if was_held {
        (Outcome::Dropped, Some("the part was released outside the tray".into()))
    } else {
        (Outcome::Dropped, Some(format!("{} was lifted, then lost before the tray", held_name.unwrap_or_default())))
    };
    Ok(end(outcome, reason, picked, metrics, drive))
}

/// After a detected grip loss (the arm stopped where it was): the cup off, the tool straight
/// up to clear the rim as it is oriented now, then home, ready to look again.
/// The part that slipped from the cup may still lean on it as the tool rises: its contacts
/// with the cup stay allowed until the tool is up (it is no longer the robot's payload).
pub(crate) fn back_off(cell: &BinCell, drive: &mut Drive<'_>) -> Result<(), String> {
    drive.world.set_suction(&cell.robot, false).map_err(|e| e.to_string())?;
    drive.collisions.carry(&drive.world, None);
    drive.faults.gripped(None);
    drive.collisions.phase = "back off after the grip was lost".into();
    let q = cell.ik.chain().from_full(&drive.world.joint_state(&cell.robot).map_err(|e| e.to_string())?.0);
    let now = cell.ik.chain().forward(&q);
    let up = Iso3::from_parts(na::Translation3::new(now.translation.x, now.translation.y, now.translation.z.max(rim_z(cell) + CLEAR_M)), now.rotation);
    line(&cell.ik, drive, &up, SLOW_MPS)?;
    drive.grasped = None;
    joint_move(&cell.ik, drive, &cell.ik.chain().from_full(&cell.home))
}
