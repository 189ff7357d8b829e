//! Hand–eye calibration of the bin cell's DFD sensor (eye to hand).
//!
//! The sensor looks straight down into the bin from 0.86 m, and an arm reaching into the bin
//! fills its view: the wrist is 0.34 m above the cup, a third of the way to the lens, so a
//! marker on the tool is hidden whenever the tool is over the bin. The cell is calibrated the
//! other way round: the operator hands the cup a calibration target — a white 4 cm cube,
//! centred on the lip — the robot places it on the bin floor, parks out of the sensor's view,
//! and the sensor locates the cube's top face (its bright square blob at its DFD depth); the
//! operator takes the cube away and hands over the next, a dozen times. The points where the
//! robot put the face (from its measured joints at the release) against the points the
//! sensor measured give the rigid transform. (Picking the same cube up again where it was put
//! does not work: every release moves it a little in the cup, and the offsets add up.)

use std::sync::Arc;

use ct_control::Kr16Ik;
use ct_physics::SimWorld;
use ct_render::Renderer;
use ct_scene::WorldSpec;
use ct_types::sensor::SensorConfig;
use ct_types::{CameraIntrinsics, Iso3, PartKind, Point3, UnitQuat, Vec3, na, stream_rng};
use ct_vision_bin::dfd::{DfdCalibration, depth_from_defocus};
use ct_vision_bin::marker::{DiscMarker, locate_disc};
use ct_vision_bin::pipeline::BinPipelineConfig;
use rand::RngExt;

use super::cell::TCP_LINK;
use super::pick::{FAST_MPS, SLOW_MPS, joint_move, line};
use super::scenes::empty_bin_world;
use super::training::capture;
use crate::calibration::{RigidFit, fit_rigid_robust};
use crate::clock::Lap;
use crate::drive::Drive;
use crate::error::EpisodeError;
use crate::kr16::grasp::top_down_grasp;
use crate::observer::NoObserver;

/// Placements of the target.
const VIEWS: usize = 12;
/// The target's edge, metres (a [`PartKind::Cube`]).
const CUBE_M: f64 = 0.04;
/// Gap under the held cube at the release, metres (it drops onto the floor).
const RELEASE_GAP_M: f64 = 0.002;

/// The held cube's pose for the cup at `world_from_tcp`: its top face centred on the lip.
fn cube_under(world_from_tcp: &Iso3) -> Iso3 {
    // The cube's frame has +z up out of its top face; the tool's +z points out of the cup.
    world_from_tcp * Iso3::from_parts(na::Translation3::new(0.0, 0.0, CUBE_M), UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI))
}

/// Calibrates: returns the fit (`a_from_b` = base from camera) and the placements used.
#[allow(clippy::too_many_arguments)]
pub(crate) fn calibrate(
    world: &WorldSpec,
    robot: &str,
    ik: &Kr16Ik,
    sensor: &SensorConfig,
    intrinsics: &CameraIntrinsics,
    calibration: &DfdCalibration,
    config: &BinPipelineConfig,
    renderer: &mut Renderer,
    seed: u64,
) -> Result<(RigidFit, usize), EpisodeError> {
    let fail = |m: String| EpisodeError::Calibration(format!("hand-eye: {m}"));
    let spec = Arc::new(empty_bin_world(world));
    let mut w = SimWorld::build(spec.clone(), seed)?;
    let model = w.robot(robot)?.model.clone();
    let tcp = model.link_index(TCP_LINK).ok_or_else(|| fail(format!("robot {robot:?} has no {TCP_LINK} link")))?;
    let bin = spec.bins.first().ok_or_else(|| fail("no bin".into()))?.clone();
    let world_from_base = spec.robots[0].world_from_base;
    let base_from_world = world_from_base.inverse();
    let home = ik.chain().from_full(&spec.robots[0].initial_positions);
    let floor_z = (base_from_world * bin.world_from_floor).translation.z;
    let down = top_down_grasp(&Point3::origin(), &Vec3::x()).rotation;
    let over = |x: f64, y: f64, z: f64| Iso3::from_parts(na::Translation3::new(x, y, z), down);
    // The robot takes each cube over the bin's centre.
    let centre = base_from_world * bin.world_from_floor * Point3::new(0.0, 0.0, 0.0);
    let handover = over(centre.x, centre.y, floor_z + 0.25);
    let q_handover = ik.solve_nearest(&handover, &home).map_err(|e| fail(format!("cannot reach over the bin: {e}")))?;
    let mut full = spec.robots[0].initial_positions.clone();
    ik.chain().into_full(&q_handover, &mut full);
    w.set_robot_positions(robot, &full)?;
    w.command_positions(robot, &full)?;
    w.step_for(0.2);
    let mut observer = NoObserver;
    let mut drive = Drive::new(w, robot, ik.chain().clone(), tcp, &["suction_cup"], Lap::start(), &mut observer);
    let mut rng = stream_rng(seed, "bin-hand-eye");
    let [bx, by, _] = bin.inner_size_m;
    let (mut in_base, mut in_camera) = (Vec::new(), Vec::new());
    let marker = DiscMarker { radius_m: CUBE_M / std::f64::consts::PI.sqrt(), thickness_m: 0.0, ..DiscMarker::default() };
    let mut frame = 5_000_000u64;
    let mut cube: Option<ct_types::InstanceId> = None;
    for view in 0..VIEWS {
        // The operator takes the last cube away and hands over a new one, centred on the lip.
        joint_move(ik, &mut drive, &q_handover).map_err(fail)?;
        if let Some(old) = cube.take() {
            drive.world.remove_part(old);
        }
        let q_full = drive.world.joint_state(robot)?.0;
        let lip = world_from_base * model.forward_kinematics(&q_full)[tcp];
        let id = drive.world.add_part(PartKind::Cube, &cube_under(&lip), &format!("calibration_cube_{view}"))?;
        cube = Some(id);
        drive.world.set_suction(robot, true)?;
        drive.grasped = Some(id);
        drive.wait(0.3, |_| false).map_err(fail)?;
        if !drive.world.suction_state(robot)?.sealed {
            return Err(fail("the cup did not take the calibration cube".into()));
        }
        let p = bin.world_from_floor * Point3::new(rng.random_range(-0.32 * bx..0.32 * bx), rng.random_range(-0.32 * by..0.32 * by), 0.0);
        let p = base_from_world * p;
        let sink = drive.world.suction_state(robot)?.max_gap_m.unwrap_or(0.0).min(0.0);
        let release = over(p.x, p.y, floor_z + CUBE_M + RELEASE_GAP_M + sink);
        let above = over(p.x, p.y, floor_z + 0.25);
        let Ok(q_above) = ik.solve_nearest(&above, &home) else { continue };
        joint_move(ik, &mut drive, &q_above).map_err(fail)?;
        if !line(ik, &mut drive, &release, SLOW_MPS).map_err(fail)? {
            continue;
        }
        // Where the robot put the cube's top face (base frame): the lip from the measured
        // joints, the face held `sink` into the cup (tool +z points out of the cup), then the
        // drop.
        let q_full = drive.world.joint_state(robot)?.0;
        let placed = model.forward_kinematics(&q_full)[tcp] * Point3::new(0.0, 0.0, sink + RELEASE_GAP_M);
        drive.world.set_suction(robot, false)?;
        drive.grasped = None;
        drive.wait(0.4, |_| false).map_err(fail)?;
        line(ik, &mut drive, &above, FAST_MPS).map_err(fail)?;
        joint_move(ik, &mut drive, &home).map_err(fail)?;
        drive.wait(0.2, |_| false).map_err(fail)?;
        frame += 1;
        let (_, images) = capture(renderer, &drive.world, sensor, seed, frame)?;
        let depth = depth_from_defocus(&images.near, &images.far, calibration, &config.dfd).map_err(|e| fail(e.to_string()))?;
        let intensity = ct_vision_bin::intensity::segmentation_image(&images.near, &images.far, &config.segmentation.intensity).map_err(|e| fail(e.to_string()))?;
        if let Some(m) = locate_disc(&intensity, &depth, intrinsics, &marker).map_err(|e| fail(e.to_string()))? {
            in_base.push(placed);
            in_camera.push(Point3::new(m[0], m[1], m[2]));
        }
    }
    let n = in_base.len();
    if n < 6 {
        return Err(fail(format!("the sensor found the calibration cube in only {n} of its placements (need 6)")));
    }
    let (fit, kept) = fit_rigid_robust(&in_base, &in_camera).ok_or_else(|| fail("the placements are degenerate".into()))?;
    Ok((fit, kept.len()))
}
