//! One bin-picking episode: a seeded heap settles in the bin; then the cell repeats capture →
//! recognise → choose the topmost recognised part → plan a suction grasp along the surface's
//! normal (through the estimated sensor pose) → pick in physics → place in the out-tray, until
//! its sensor shows the bin empty, nothing it recognises can be picked, or picks fail three
//! times in a row. Every attempt and the episode are scored against the ground truth.
//!
//! Perception gets the two DFD images and the cell's models only; the ground truth (which
//! part lies under a grasp, where the parts went) is read by the scoring code in this module
//! and in [`super::truth`].

use std::sync::Arc;

use ct_physics::SimWorld;
use ct_render::Renderer;
use ct_types::{Iso3, Vec3};
use ct_vision_bin::pipeline::{BinScene, RecognisedPart, SurfaceResult, SurfaceStatus, perceive};
use serde::{Deserialize, Serialize};

use super::cell::{BinCell, TCP_LINK};
use super::training::FaceModel;
use super::pick::{PickPlan, execute_pick, plan_pick};
use super::training::capture;
use super::truth::parts_in;
use crate::clock::Lap;
use crate::drive::Drive;
use crate::known_scene::KnownScene;
use crate::observer::{ImageLayer, Observer, Overlay2D};
use crate::record::{Attempt, BinDetail, CellKind, EpisodeDetail, EpisodeRecord, Outcome};

/// What an episode does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BinEpisodeConfig {
    /// Parts in the heap (default: the world's `[heap] count`).
    pub parts: Option<usize>,
}

impl Default for BinEpisodeConfig {
    fn default() -> Self {
        Self { parts: None }
    }
}

/// Pixels of a capture nearer than the bin floor by this much are something in the bin.
const ABOVE_FLOOR_M: f64 = 0.012;
/// Fewer such pixels than this (away from the image border, where the walls show) and the
/// cell takes the bin for empty.
const EMPTY_BELOW_PX: usize = 250;
/// Pixels from the image border not looked at for the empty test (the bin walls).
const BORDER_PX: usize = 40;

/// Runs episode `index` of a batch seeded with `seed`.
pub fn run_episode(cell: &BinCell, config: &BinEpisodeConfig, index: usize, seed: u64, observer: &mut dyn Observer) -> EpisodeRecord {
    let mut wall = Lap::start();
    let episode_seed = crate::batch::episode_seed(seed, index);
    let mut record = EpisodeRecord::new(index, episode_seed, &cell.world.name, CellKind::BinPicking, EpisodeDetail::Bin(BinDetail::default()));
    let mut detail = BinDetail::default();
    if let Err(reason) = run(cell, config, episode_seed, observer, &mut record, &mut detail) {
        record.finish(Outcome::Error, Some(reason));
    }
    record.detail = EpisodeDetail::Bin(detail);
    if !cell.faults.is_none() {
        record.fault_set = Some(cell.faults.name.clone());
    }
    record.wall_time_s = wall.lap();
    record
}

/// The scene an episode of `world` seeded `seed` starts from: its heap (of `parts` parts, or
/// the world's count) dropped and settled. Shared with dataset export ([`crate::dataset`]).
pub(crate) fn settled_heap(world: &ct_scene::WorldSpec, parts: Option<usize>, seed: u64) -> Result<SimWorld, String> {
    let mut spec = world.clone();
    if let (Some(n), Some(h)) = (parts, spec.heap.as_mut()) {
        h.count = n;
    }
    let mut sim = SimWorld::build(Arc::new(spec), seed).map_err(|e| e.to_string())?;
    let settle = sim.settle();
    if let Some(id) = settle.diverged {
        return Err(format!("the heap diverged while settling (body {id:?})"));
    }
    Ok(sim)
}

/// The episode body; `Err` is a set-up failure (the record says `error`).
fn run(cell: &BinCell, config: &BinEpisodeConfig, seed: u64, observer: &mut dyn Observer, record: &mut EpisodeRecord, detail: &mut BinDetail) -> Result<(), String> {
    let mut clock = Lap::start();
    let world = settled_heap(&cell.world, config.parts, seed)?;
    let model = world.robot(&cell.robot).map_err(|e| e.to_string())?.model.clone();
    let tcp = model.link_index(TCP_LINK).ok_or("no tcp link")?;
    detail.parts_at_start = parts_in(&world, &cell.bin, 0.05).len();
    record.task = format!("empty a heap of {} parts", detail.parts_at_start);
    observer.time(world.time_s());
    observer.scene(&world.snapshot());
    observer.note(&record.task);
    record.wall_profile.setup_s = clock.lap();
    let mut drive = Drive::new(world, &cell.robot, cell.ik.chain().clone(), tcp, &["suction_cup"], clock, observer);
    drive.faults = crate::faults::FaultPlan::draw(&cell.faults, seed);
    // What the cell knows of its workspace: the fixtures of its world file; each capture's
    // recognised parts are added to it.
    let mut known = KnownScene::new(&cell.world, &cell.robot)?;
    let mut renderer = Renderer::new();
    let max_attempts = ((detail.parts_at_start as f64 * cell.pick.attempts_per_part).ceil() as usize).max(1);
    let mut failures_in_a_row = 0;
    // Where picks failed since the last success (base frame): the cell tries elsewhere first.
    let mut failed_at: Vec<Vec3> = Vec::new();
    let mut stop_reason: Option<String> = None;
    let mut least_planned = f64::INFINITY;
    for attempt in 0..max_attempts {
        // Look (the arm is parked out of the sensor's view).
        let (frame, images) = match look(cell, &mut renderer, &mut drive, seed, attempt)? {
            Ok(look) => look,
            Err(reason) => {
                stop_reason = Some(reason.clone());
                detail.attempts.push(refusal(attempt, reason, drive.world.time_s()));
                break;
            }
        };
        record.wall_profile.render_s += drive.lap();
        // A frame perception refuses (black, saturated, without stripes) is not acted on.
        let scene = match perceive(&images.near, &images.far, &cell.models, &cell.config) {
            Ok(scene) => scene,
            Err(e) => {
                let reason = format!("the capture was refused: {e}");
                stop_reason = Some(reason.clone());
                detail.attempts.push(refusal(attempt, reason, drive.world.time_s()));
                break;
            }
        };
        record.wall_profile.perception_s += drive.lap();
        let occupied = above_floor_pixels(cell, &scene);
        let (plan, why) = if occupied < EMPTY_BELOW_PX { (None, None) } else { choose(cell, &scene, &drive, &failed_at, &mut known, attempt)? };
        record.wall_profile.planning_s += drive.lap();
        show_capture(drive.observer(), cell, &frame, &images, &scene, plan.as_ref().map(|p| p.part.region_label));
        record.wall_profile.observe_s += drive.lap();
        if occupied < EMPTY_BELOW_PX {
            stop_reason = Some(format!("the sensor shows the bin empty ({occupied} px above the floor)"));
            break;
        }
        let Some(plan) = plan else {
            let n = scene.parts.len();
            let refused = Attempt {
                attempt,
                outcome: if n == 0 { Outcome::Refused } else { Outcome::Unreachable },
                failure_reason: Some(if n == 0 {
                    format!("no surface recognised well enough to pick among {} regions", scene.regions.regions.len())
                } else {
                    format!("none of the {n} recognised parts has a face the cup can seal on and a collision-free path to reach it along its normal and carry it to the tray ({})", why.unwrap_or_else(|| "no face large enough for the cup".into()))
                }),
                recognized: None,
                intended: None,
                picked: None,
                metrics: Default::default(),
                end_time_s: drive.world.time_s(),
            };
            stop_reason = refused.failure_reason.clone();
            detail.attempts.push(refused);
            break;
        };
        let events_before = drive.collisions.events;
        let mut result = execute_pick(cell, &plan, &frame, attempt, &mut drive)?;
        least_planned = least_planned.min(plan.clearance.min_m());
        // A lost seal is seen by the cup's vacuum sensor: the cell lets go, backs off and
        // looks again (the part fell back into the heap, or out of it: the score says which).
        if let Some((t, what)) = drive.take_grip_loss() {
            result.outcome = Outcome::Dropped;
            result.failure_reason = Some(format!("grip lost at {t:.2} s, detected: {what}; the cell let go, backed off and looked again"));
            detail.drops_detected += 1;
            if drive.stopped.is_none() {
                super::pick::back_off(cell, &mut drive)?;
            }
        }
        if let Some(why) = drive.stopped.clone() {
            detail.attempts.push(result);
            stop_reason = Some(why);
            break;
        }
        // Where to try next follows where the part went, as before.
        let failed = result.outcome != Outcome::Success;
        let struck = drive.collisions.events - events_before;
        if !failed && struck > 0 {
            // Placed, but an attempt that struck something is not a success.
            result.outcome = Outcome::Collision;
            let what: Vec<String> = drive.collisions.log[drive.collisions.log.len() - struck..].iter().map(|(phase, pair)| format!("{pair} during the {phase}")).collect();
            result.failure_reason = Some(format!("placed the part, but the robot or the part it carried struck something: {}", what.join("; ")));
        }
        if failed {
            failed_at.push(plan.grasp.translation.vector);
        } else {
            failed_at.clear();
        }
        detail.attempts.push(result);
        failures_in_a_row = if failed { failures_in_a_row + 1 } else { 0 };
        if failures_in_a_row >= cell.pick.max_failures_in_a_row {
            stop_reason = Some(format!("{failures_in_a_row} picks failed in a row"));
            break;
        }
        if attempt + 1 == max_attempts {
            stop_reason = Some(format!("{max_attempts} attempts made"));
        }
    }
    // Score the episode.
    let world = &drive.world;
    let remaining = parts_in(world, &cell.bin, 0.05);
    let left = remaining.len();
    detail.left_in_bin = remaining
        .iter()
        .map(|(id, _, pose)| format!("{} (tilt {:.0}°)", world.body_info(*id).map(|b| b.0).unwrap_or("?"), (pose.rotation * Vec3::z()).z.clamp(-1.0, 1.0).acos().to_degrees()))
        .collect();
    detail.parts_cleared = parts_in(world, &cell.tray, 0.05).len();
    record.wall_profile.physics_s = drive.physics_s;
    record.wall_profile.observe_s += drive.observe_s;
    record.collisions = drive.collisions.events;
    record.collision_pairs = drive.collisions.pairs();
    record.sim_time_s = world.time_s();
    let attempts = detail.attempts.iter().filter(|a| !matches!(a.outcome, Outcome::Refused | Outcome::Unreachable)).count();
    let succeeded = detail.attempts.iter().filter(|a| a.outcome == Outcome::Success).count();
    record.set_metric("parts_at_start", detail.parts_at_start as f64);
    record.set_metric("parts_cleared", detail.parts_cleared as f64);
    record.set_metric("parts_left_in_bin", left as f64);
    record.set_metric("attempts", attempts as f64);
    record.set_metric("attempts_succeeded", succeeded as f64);
    if attempts > 0 {
        record.set_metric("attempt_success_rate", succeeded as f64 / attempts as f64);
    }
    if least_planned.is_finite() {
        record.set_metric("min_planned_clearance_m", least_planned);
    }
    if detail.parts_cleared > 0 {
        record.set_metric("attempts_per_part", attempts as f64 / detail.parts_cleared as f64);
        record.set_metric("sim_time_per_part_s", world.time_s() / detail.parts_cleared as f64);
    }
    for name in ["grasp_position_error_m", "normal_error_deg", "z_rotation_error_deg"] {
        let v: Vec<f64> = detail.attempts.iter().filter_map(|a| a.metrics.get(name).copied()).collect();
        if !v.is_empty() {
            record.set_metric(&format!("mean_{name}"), v.iter().sum::<f64>() / v.len() as f64);
        }
    }
    record.faults = std::mem::take(&mut drive.faults.events);
    if !cell.faults.is_none() {
        record.set_metric("encoder_residual_max_deg", drive.encoder_residual_max_rad().to_degrees());
    }
    // Parts neither in the bin nor in the tray were dropped on the way (on the table, the floor).
    let lost = detail.parts_at_start.saturating_sub(left + detail.parts_cleared);
    record.set_metric("parts_dropped_outside", lost as f64);
    record.set_metric("drops_detected", detail.drops_detected as f64);
    let (outcome, reason) = if record.collisions > 0 {
        (Outcome::Collision, Some(format!("{} collisions: {}", record.collisions, record.collision_pairs.join(", "))))
    } else if let Some(why) = &drive.stopped {
        (Outcome::Stopped, Some(why.clone()))
    } else if lost > 0 {
        (Outcome::Dropped, Some(format!("{lost} of {} parts ended outside the bin and the tray ({} drops detected)", detail.parts_at_start, detail.drops_detected)))
    } else if left == 0 {
        (Outcome::Success, None)
    } else {
        (Outcome::Incomplete, Some(format!("{left} parts left in the bin: {}", stop_reason.unwrap_or_default())))
    };
    record.finish(outcome, reason);
    record.check_parts_lost(world);
    let time = world.time_s();
    let observer = drive.observer();
    observer.time(time);
    observer.score("parts_cleared", detail.parts_cleared as f64);
    observer.score("collisions", record.collisions as f64);
    observer.note(&format!("{outcome:?}: {} of {} parts cleared in {attempts} attempts", detail.parts_cleared, detail.parts_at_start));
    Ok(())
}

/// The capture of attempt `attempt`, with the faults due now (the true sensor, the lights, a
/// dropped or black frame): `Ok(Err(reason))` when no frame arrived.
fn look(cell: &BinCell, renderer: &mut Renderer, drive: &mut Drive<'_>, seed: u64, attempt: usize) -> Result<Result<(ct_render::SensorFrame, ct_render::DefocusImages), String>, String> {
    let t = drive.world.time_s();
    let sensor = if drive.faults.is_none() {
        cell.sensor.clone()
    } else {
        if let Some(l) = drive.faults.lighting(&drive.world.lighting().clone(), t) {
            drive.world.set_lighting(l);
        }
        let s = drive.faults.sensor(&cell.sensor, t);
        drive.world.set_sensor_mount(&s.name, s.mount_from_sensor).map_err(|e| e.to_string())?;
        s
    };
    let fault = if drive.faults.is_none() { None } else { drive.faults.frame_fault(t) };
    if fault == Some(crate::faults::FaultKind::DroppedFrames) {
        return Ok(Err("no frame arrived from the DFD camera".into()));
    }
    let (frame, mut images) = capture(renderer, &drive.world, &sensor, seed, attempt as u64).map_err(|e| e.to_string())?;
    if fault == Some(crate::faults::FaultKind::BlackFrames) {
        images.near.as_mut_slice().fill(0);
        images.far.as_mut_slice().fill(0);
    }
    // A black capture is no capture (it would look like an empty bin).
    for (image, what) in [(&images.near, "near"), (&images.far, "far")] {
        let mean = crate::faults::GrayStats::of(image).mean;
        if mean < 0.5 {
            return Ok(Err(format!("the {what}-focused DFD image is black (mean grey level {mean:.2})")));
        }
    }
    Ok(Ok((frame, images)))
}

/// A refused attempt: nothing was done.
fn refusal(attempt: usize, reason: String, t: f64) -> Attempt {
    Attempt { attempt, outcome: Outcome::Refused, failure_reason: Some(reason), recognized: None, intended: None, picked: None, metrics: Default::default(), end_time_s: t }
}

/// Pixels the DFD measured well above the bin floor, away from the image border.
fn above_floor_pixels(cell: &BinCell, scene: &BinScene) -> usize {
    // The bin floor's distance along the optical axis, from the cell layout and the sensor's
    // estimated pose.
    let camera_from_world = cell.world_from_camera().inverse();
    let floor = camera_from_world * cell.bin.world_from_floor;
    let normal = floor.rotation * Vec3::z();
    let origin = floor.translation.vector;
    let k = &cell.intrinsics;
    let d = &scene.depth;
    let (w, h) = (d.depth_m.width(), d.depth_m.height());
    let mut count = 0;
    for y in BORDER_PX..h.saturating_sub(BORDER_PX) {
        for x in BORDER_PX..w.saturating_sub(BORDER_PX) {
            let z = f64::from(*d.depth_m.get(x, y));
            if z <= 0.0 || *d.confidence.get(x, y) < 0.3 {
                continue;
            }
            // Depth of the floor plane along this pixel's ray.
            let ray = k.unproject(x as f64, y as f64, 1.0).coords;
            let denom = normal.dot(&ray);
            if denom.abs() < 1e-9 {
                continue;
            }
            let floor_z = normal.dot(&origin) / denom;
            if z < floor_z - ABOVE_FLOOR_M {
                count += 1;
            }
        }
    }
    count
}

/// The part to pick: the nearest recognised part whose face the cup can seal on (trained,
/// large enough for the lip) and whose pick has a collision-free plan (every path checked
/// against the fixtures and the other recognised parts, [`super::paths`]), with its plan.
/// When no recognised part can be picked, the nearest topmost surface that matched a model
/// face but could not be told apart from another part's (the 2 × 5 cm sides that square and
/// triangle prisms share, a side without a pose eigenspace) is picked instead, as an
/// unidentified part: emptying the bin does not need its identity, and the record says it was
/// not identified. Without a plan, the second value says why the last candidate failed.
fn choose(cell: &BinCell, scene: &BinScene, drive: &Drive<'_>, failed_at: &[Vec3], known: &mut KnownScene, attempt: usize) -> Result<(Option<PickPlan>, Option<String>), String> {
    let q_now = drive.world.joint_state(&cell.robot).map_err(|e| e.to_string())?.0;
    let tried = |c: &[f64; 3]| {
        let p = (cell.base_from_camera * ct_types::Point3::from(*c)).coords;
        failed_at.iter().any(|f| (f - p).norm() < cell.pick.retry_elsewhere_m)
    };
    let fits = |s: &SurfaceResult| s.features.as_ref().is_some_and(|f| f.min_radius_m >= cell.suction.cup_radius_m + cell.pick.lip_margin_m);
    // The recognised parts, at their recognised poses, are what the paths must clear.
    known.clear_parts();
    let world_from_camera = cell.world_from_base * cell.base_from_camera;
    let mut stand_ins = Vec::new();
    for part in &scene.parts {
        let key = format!("{}/{}", part.class, part.face);
        let Some(face) = cell.faces.get(&key) else {
            stand_ins.push(None);
            continue;
        };
        stand_ins.push(Some(known.add_part(face.kind, &(world_from_camera * part.camera_from_face * face.face_from_part), &format!("recognised {key}"))?));
    }
    let mut why = None;
    for (part, stand_in) in scene.parts.iter().zip(&stand_ins) {
        let key = format!("{}/{}", part.class, part.face);
        let Some(face) = cell.faces.get(&key) else { continue };
        let Some(surface) = scene.surfaces.iter().find(|s| s.region.label == part.region_label) else { continue };
        if !fits(surface) || tried(&part.centroid_in_camera) {
            continue;
        }
        match plan_pick(cell, known, *stand_in, part, face, &q_now, attempt) {
            Ok(plan) => return Ok((Some(plan), None)),
            Err(e) => why = Some(format!("{key}: {e}")),
        }
    }
    let mut unidentified: Vec<(f64, RecognisedPart, &FaceModel)> = Vec::new();
    for s in &scene.surfaces {
        if !matches!(s.status, SurfaceStatus::Ambiguous | SurfaceStatus::NoEigenspace) || !fits(s) {
            continue;
        }
        let (Some(surface), Some(m)) = (&s.surface, &s.matched) else { continue };
        if tried(&surface.centroid_in_camera) {
            continue;
        }
        let Some(face) = cell.faces.get(&format!("{}/{}", m.class, m.face)) else { continue };
        let part = RecognisedPart {
            region_label: s.region.label,
            class: m.class.clone(),
            face: format!("{}?", m.face),
            distance: m.distance,
            margin: m.margin,
            second_class: m.second.as_ref().map(|x| x.0.clone()),
            centroid_in_camera: surface.centroid_in_camera,
            normal_in_camera: surface.normal_in_camera,
            ax_rad: surface.ax_rad,
            ay_rad: surface.ay_rad,
            z_angle_rad: 0.0,
            symmetry_order: 1,
            camera_from_face: surface.camera_from_face(0.0),
            occluded_fraction: s.occlusion.map(|o| o.occluded_fraction).unwrap_or(0.0),
            area_ratio: 1.0,
            pose_distance: f64::NAN,
        };
        unidentified.push((surface.centroid_in_camera[2], part, face));
    }
    unidentified.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.region_label.cmp(&b.1.region_label)));
    for (_, part, face) in unidentified {
        // Its pose about the normal is unknown: it is not a stand-in, and its carried shape is
        // the matched model at yaw 0.
        match plan_pick(cell, known, None, &part, face, &q_now, attempt) {
            Ok(plan) => return Ok((Some(plan), None)),
            Err(e) => why = Some(format!("{}/{}: {e}", part.class, part.face)),
        }
    }
    Ok((None, why))
}

/// Shows a capture: both images, the DFD depth, the edges, the regions, and the recognised
/// parts (contours of their regions, labels, pose axes), the chosen one marked.
fn show_capture(observer: &mut dyn Observer, cell: &BinCell, frame: &ct_render::SensorFrame, images: &ct_render::DefocusImages, scene: &BinScene, chosen: Option<u32>) {
    let camera = format!("{}/camera", cell.sensor.name);
    observer.camera(&camera, &cell.intrinsics, &frame.ground_truth.world_from_camera);
    observer.image(&camera, "near", ImageLayer::Gray(&images.near));
    observer.image(&camera, "far", ImageLayer::Gray(&images.far));
    observer.image(&camera, "intensity", ImageLayer::Gray(&scene.image));
    observer.image(&camera, "dfd_depth", ImageLayer::Depth(&scene.depth.depth_m));
    observer.image(&camera, "true_depth", ImageLayer::Depth(&frame.ground_truth.depth));
    observer.image(&camera, "edges", ImageLayer::Mask(&scene.linked.edges));
    observer.image(&camera, "regions", ImageLayer::Labels(&scene.regions.labels));
    let mut contours = Vec::new();
    let mut labels = Vec::new();
    let mut centroids = Vec::new();
    for s in &scene.surfaces {
        if s.status != SurfaceStatus::Recognised {
            continue;
        }
        let Some(p) = scene.parts.iter().find(|p| p.region_label == s.region.label) else { continue };
        let b = s.region.bbox;
        contours.push(vec![[b[0] as f32, b[1] as f32], [b[2] as f32, b[1] as f32], [b[2] as f32, b[3] as f32], [b[0] as f32, b[3] as f32]]);
        labels.push(format!("{}/{} d={:.2}{}", p.class, p.face, p.distance, if chosen == Some(p.region_label) { " ← pick" } else { "" }));
        centroids.push([s.region.centroid_px[0] as f32, s.region.centroid_px[1] as f32]);
    }
    observer.overlay(&camera, "near", "parts", &Overlay2D { contours, points: Vec::new(), labels: labels.clone(), rgb: [60, 220, 90] });
    observer.overlay(&camera, "near", "centroids", &Overlay2D { contours: Vec::new(), points: centroids, labels, rgb: [250, 200, 40] });
    let world_from_camera = cell.world_from_camera();
    let poses: Vec<Iso3> = scene.parts.iter().map(|p| world_from_camera * p.camera_from_face).collect();
    observer.axes("perception/parts", &poses, 0.03);
}
