//! Recognition on settled heaps (bin-picking paper §8): one capture of a seeded heap with the
//! arm parked, perceived as an episode perceives it, then scored part by part against the
//! renderer's ground truth:
//!
//! - **Occlusion** of a part: `1 − visible / unoccluded`, its pixels in the capture's instance
//!   image against its pixels when it is rendered alone in the bin (same camera, bin and stand
//!   kept, the other parts removed). The bin walls hide nothing here that they would not hide
//!   alone; what is counted is what other parts cover. A part is **topmost** by the truth when
//!   at most [`TOPMOST_MAX_OCCLUSION`] of it is covered.
//! - **Identified**: a recognised part whose region lies on the part (most of the region's
//!   pixels are the part's) with the part's class and the face it shows there (the face of
//!   the part's model whose normal is nearest the true normals of those pixels). A recognised
//!   part on the part with another class or face is a **misidentification**.
//! - **z rotation** (identified parts with a pose): the estimated pose — the recognised face's
//!   frame times the trained face's part offset — against the true pose, through the nearest
//!   of the part's symmetries and of the face's turns by `2π / order` (the stack's angle is
//!   defined modulo those); the error is the twist about the true face normal. Binned by
//!   the face's true tilt from the optical axis.
//! - **A_x** (Fig. 6): for every region with a fitted plane that lies on one planar face of one
//!   part (90 % of its pixels the part's, 90 % of those within 5° of their mean rendered
//!   normal), the paper's `A_x` and `A_y` of the fitted plane against those of the exact
//!   normal of the model face it shows (the part's pose times the face's normal).
//!
//! Perception sees the two images and the cell's models only; this module alone holds its
//! output and the truth side by side.

use std::collections::BTreeMap;
use std::sync::Arc;

use ct_physics::SimWorld;
use ct_render::camera::Camera;
use ct_render::{Renderer, SensorFrame};
use ct_types::{Fnv64, InstanceId, Iso3, PartKind, SceneSnapshot, UnitQuat, Vec3};
use ct_vision_bin::pipeline::{BinScene, SurfaceStatus, perceive};
use ct_vision_bin::plane::Plane;
use serde::{Deserialize, Serialize};

use super::super::cell::BinCell;
use super::super::faces::{Face, distinct_faces, symmetry_rotations};
use super::super::training::capture;
use super::super::truth::parts_in;
use crate::error::EpisodeError;

/// A part with at most this share of it covered by other parts is topmost.
pub const TOPMOST_MAX_OCCLUSION: f64 = 0.02;

/// A region lies on a part when at least this share of its pixels are the part's.
const ON_PART_SHARE: f64 = 0.5;
/// For the `A_x` test: share of the region on one part, and of those pixels on one plane.
const AX_PART_SHARE: f64 = 0.9;
const AX_PLANAR_SHARE: f64 = 0.9;
const AX_PLANAR_DEG: f64 = 5.0;

/// One part of a heap, scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartObservation {
    /// Heap index (of its seed).
    pub heap: usize,
    /// Parts in the heap.
    pub heap_parts: usize,
    /// Body name.
    pub part: String,
    /// Kind.
    pub kind: String,
    /// Pixels of it the sensor sees.
    pub visible_px: u64,
    /// Pixels of it when alone in the bin.
    pub unoccluded_px: u64,
    /// `1 − visible / unoccluded`.
    pub occlusion: f64,
    /// At most [`TOPMOST_MAX_OCCLUSION`] covered.
    pub topmost: bool,
    /// Its face nearest to facing the sensor, and that face's tilt from the optical axis,
    /// degrees.
    pub upward_face: String,
    /// Tilt of [`Self::upward_face`], degrees.
    pub upward_tilt_deg: f64,
    /// Recognised as itself with the right face.
    pub identified: bool,
    /// Recognised, at its place, as another class or face (`class/face`).
    pub misidentified_as: Option<String>,
    /// Where perception stopped for the largest region on it (`recognised` when identified
    /// or misidentified; `no_region` when no region lies on it).
    pub status: String,
    /// The identified face and its true tilt, degrees.
    pub face: Option<String>,
    /// Tilt of the identified face from the optical axis, degrees.
    pub face_tilt_deg: Option<f64>,
    /// z-rotation error of an identified part, degrees (the twist about the face normal).
    pub z_error_deg: Option<f64>,
    /// The whole rotation error of an identified part through its nearest symmetry, degrees.
    pub rotation_error_deg: Option<f64>,
}

/// One region on one planar face, with the paper's angles measured and true.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxObservation {
    /// Heap index.
    pub heap: usize,
    /// The part's kind.
    pub kind: String,
    /// `A_x` of the true normal, degrees.
    pub ax_true_deg: f64,
    /// `A_x` of the fitted plane, degrees.
    pub ax_est_deg: f64,
    /// `A_y` of the true normal, degrees.
    pub ay_true_deg: f64,
    /// `A_y` of the fitted plane, degrees.
    pub ay_est_deg: f64,
    /// Angle between the fitted and the true normal, degrees.
    pub normal_error_deg: f64,
    /// Tilt of the true normal from the optical axis, degrees.
    pub tilt_deg: f64,
    /// Region pixels.
    pub pixels: usize,
    /// The region was recognised as a part (passed the topmost test, matched, posed).
    pub recognised: bool,
}

/// One heap, scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeapObservation {
    /// Heap index.
    pub heap: usize,
    /// Parts in the bin after settling.
    pub parts: usize,
    /// Every part.
    pub observations: Vec<PartObservation>,
    /// Every planar region.
    pub ax: Vec<AxObservation>,
    /// Recognised parts whose region lies on no part (the floor, a wall, several parts).
    pub recognitions_off_parts: usize,
    /// Recognised parts in all.
    pub recognitions: usize,
}

/// The seed of recognition heap `heap` of evaluation seed `seed`.
pub fn heap_seed(seed: u64, heap: usize) -> u64 {
    let mut h = Fnv64::new();
    h.write(b"celltwin-bin-recognition-heap");
    h.write_u64(seed);
    h.write_u64(heap as u64);
    h.finish()
}

/// The paper's `(A_x, A_y)` of a normal `n` (camera frame, either sense), radians: those of
/// the plane with that normal, computed as the vision stack computes them.
pub(crate) fn alignment_angles(n: &Vec3) -> (f64, f64) {
    let n = if n.z > 0.0 { -n } else { *n };
    Plane { a1: -n.x / n.z, a2: -n.y / n.z, a3: 0.0 }.alignment_angles()
}

/// Tilt of a camera-frame normal from facing the camera, degrees.
fn tilt_deg(n_in_camera: &Vec3) -> f64 {
    (-n_in_camera.z / n_in_camera.norm()).clamp(-1.0, 1.0).acos().to_degrees()
}

/// The face of `faces` (and the member normal, part frame) nearest to `n_in_part`.
fn nearest_face<'a>(faces: &'a [Face], n_in_part: &Vec3) -> Option<(&'a Face, Vec3, f64)> {
    let mut best: Option<(&Face, Vec3, f64)> = None;
    for f in faces {
        for m in &f.normals {
            let c = m.dot(n_in_part);
            if best.as_ref().is_none_or(|b| c > b.2) {
                best = Some((f, *m, c));
            }
        }
    }
    best
}

/// The z-rotation error and the whole rotation error, radians: `estimate` against `truth`
/// (camera from part) through the nearest symmetry, the twist about the face normal
/// `n_in_part`.
fn rotation_errors(estimate: &UnitQuat, truth: &UnitQuat, symmetries: &[UnitQuat], n_in_part: &Vec3) -> (f64, f64) {
    let q = symmetries.iter().map(|s| truth.inverse() * estimate * s).min_by(|a, b| a.angle().total_cmp(&b.angle())).unwrap_or_else(|| truth.inverse() * estimate);
    let twist = 2.0 * q.imag().dot(n_in_part).atan2(q.w);
    let twist = (twist + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    (twist.abs(), q.angle())
}

/// Short name of where a surface's processing stopped.
fn status_name(s: &SurfaceStatus) -> &'static str {
    match s {
        SurfaceStatus::Recognised => "recognised",
        SurfaceStatus::TooSmall => "too_small",
        SurfaceStatus::TouchesBorder => "touches_border",
        SurfaceStatus::Unaligned(_) => "unaligned",
        SurfaceStatus::TooLarge => "too_large",
        SurfaceStatus::NoFeatures(_) => "no_features",
        SurfaceStatus::Occluded => "occluded",
        SurfaceStatus::Rejected => "rejected",
        SurfaceStatus::Ambiguous => "ambiguous",
        SurfaceStatus::NoEigenspace => "no_eigenspace",
        SurfaceStatus::NoAngle(_) => "no_angle",
    }
}

/// Drops heap `heap` of `parts` parts (seeded from `seed`), captures and perceives it, and
/// scores it.
pub(crate) fn observe_heap(cell: &BinCell, renderer: &mut Renderer, seed: u64, heap: usize, parts: usize) -> Result<HeapObservation, EpisodeError> {
    let mut spec = (*cell.world).clone();
    if let Some(h) = spec.heap.as_mut() {
        h.count = parts;
    }
    let hs = heap_seed(seed, heap);
    let mut world = SimWorld::build(Arc::new(spec), hs)?;
    if let Some(id) = world.settle().diverged {
        return Err(EpisodeError::Vision(format!("recognition heap {heap}: the heap diverged while settling (body {id:?})")));
    }
    let (frame, images) = capture(renderer, &world, &cell.sensor, hs, 0)?;
    let scene = perceive(&images.near, &images.far, &cell.models, &cell.config).map_err(|e| EpisodeError::Vision(format!("recognition heap {heap}: {e}")))?;
    let in_bin = parts_in(&world, &cell.bin, 0.05);
    let (observations, ax, recognitions_off_parts) = score_capture(cell, renderer, &scene, &frame, &world.snapshot(), &in_bin, heap)?;
    Ok(HeapObservation { heap, parts: in_bin.len(), observations, ax, recognitions_off_parts, recognitions: scene.parts.len() })
}

/// Scores one perceived capture against its ground truth: every part of `parts` (id, kind,
/// pose) observed, every planar region on one face, and the recognitions that lie on no part
/// of `parts`.
pub(crate) fn score_capture(
    cell: &BinCell,
    renderer: &mut Renderer,
    scene: &BinScene,
    frame: &SensorFrame,
    snapshot: &SceneSnapshot,
    in_bin: &[(InstanceId, PartKind, Iso3)],
    heap: usize,
) -> Result<(Vec<PartObservation>, Vec<AxObservation>, usize), EpisodeError> {
    // Ground truth, for scoring only.
    let gt = &frame.ground_truth;
    let camera_from_world = gt.world_from_camera.inverse();
    let camera = Camera::new(&cell.sensor.name, gt.intrinsics, gt.world_from_camera).map_err(|e| EpisodeError::Render(e.to_string()))?;
    let names: BTreeMap<InstanceId, String> = snapshot.bodies.iter().map(|b| (b.id, b.name.clone())).collect();
    // Each region's pixels by instance: its majority instance and that instance's share.
    let (w, h) = (gt.instance.width(), gt.instance.height());
    let mut by_region: BTreeMap<u32, BTreeMap<u32, usize>> = BTreeMap::new();
    for y in 0..h {
        for x in 0..w {
            let label = *scene.regions.labels.get(x, y);
            if label != 0 {
                *by_region.entry(label).or_default().entry(*gt.instance.get(x, y)).or_default() += 1;
            }
        }
    }
    let majority = |label: u32| -> Option<(InstanceId, f64, usize)> {
        let counts = by_region.get(&label)?;
        let total: usize = counts.values().sum();
        let (&id, &n) = counts.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))?;
        (id != 0).then_some((InstanceId(id), n as f64 / total.max(1) as f64, n))
    };
    // The mean true normal (camera frame) of `label`'s pixels of instance `id`, and the share
    // of them within AX_PLANAR_DEG of it.
    let region_normal = |label: u32, id: InstanceId| -> Option<(Vec3, f64)> {
        let r = scene.regions.regions.iter().find(|r| r.label == label)?;
        let mut normals = Vec::new();
        for y in r.bbox[1]..=r.bbox[3] {
            for x in r.bbox[0]..=r.bbox[2] {
                if *scene.regions.labels.get(x, y) == label && *gt.instance.get(x, y) == id.0 {
                    let n = gt.normal.get(x, y);
                    let n = Vec3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2]));
                    if n.norm() > 0.5 {
                        normals.push(n.normalize());
                    }
                }
            }
        }
        let mean = normals.iter().sum::<Vec3>().try_normalize(1e-9)?;
        let cos = AX_PLANAR_DEG.to_radians().cos();
        let planar = normals.iter().filter(|n| n.dot(&mean) >= cos).count() as f64 / normals.len() as f64;
        Some((mean, planar))
    };
    let mut faces_of: BTreeMap<PartKind, (Vec<Face>, Vec<UnitQuat>)> = BTreeMap::new();
    for (_, kind, _) in in_bin {
        faces_of.entry(*kind).or_insert_with(|| (distinct_faces(*kind, 3e-4), symmetry_rotations(*kind)));
    }
    // Recognised parts by the part they lie on.
    let mut recognitions_off_parts = 0;
    let mut on_part: BTreeMap<InstanceId, Vec<&ct_vision_bin::pipeline::RecognisedPart>> = BTreeMap::new();
    for p in &scene.parts {
        match majority(p.region_label) {
            Some((id, share, _)) if share >= ON_PART_SHARE && in_bin.iter().any(|b| b.0 == id) => on_part.entry(id).or_default().push(p),
            _ => recognitions_off_parts += 1,
        }
    }
    let mut observations = Vec::new();
    for (id, kind, pose) in in_bin {
        let (faces, symmetries) = &faces_of[kind];
        let camera_from_part = camera_from_world * pose;
        let visible = gt.instances.iter().find(|b| b.id == *id).map_or(0, |b| b.visible_pixels);
        let unoccluded = unoccluded_pixels(renderer, snapshot, &camera, *id)?;
        let occlusion = if unoccluded == 0 { 1.0 } else { (1.0 - visible as f64 / unoccluded as f64).clamp(0.0, 1.0) };
        // The face nearest to facing the sensor.
        let up_in_part = camera_from_part.rotation.inverse() * -Vec3::z();
        let (upward_face, upward_tilt_deg) = nearest_face(faces, &up_in_part).map_or((String::new(), 90.0), |(f, n, _)| (f.name.clone(), tilt_deg(&(camera_from_part.rotation * n))));
        let mut o = PartObservation {
            heap,
            heap_parts: in_bin.len(),
            part: names.get(id).cloned().unwrap_or_default(),
            kind: kind.name().to_string(),
            visible_px: visible,
            unoccluded_px: unoccluded,
            occlusion,
            topmost: occlusion <= TOPMOST_MAX_OCCLUSION,
            upward_face,
            upward_tilt_deg,
            identified: false,
            misidentified_as: None,
            status: "no_region".into(),
            face: None,
            face_tilt_deg: None,
            z_error_deg: None,
            rotation_error_deg: None,
        };
        for p in on_part.get(id).into_iter().flatten() {
            let Some((n_cam, _)) = region_normal(p.region_label, *id) else { continue };
            let n_in_part = camera_from_part.rotation.inverse() * n_cam;
            let Some((face, member, _)) = nearest_face(faces, &n_in_part) else { continue };
            o.status = "recognised".into();
            if p.class == kind.name() && p.face == face.name {
                o.identified = true;
                o.misidentified_as = None;
                o.face = Some(face.name.clone());
                o.face_tilt_deg = Some(tilt_deg(&(camera_from_part.rotation * member)));
                if let Some(model) = cell.faces.get(&format!("{}/{}", p.class, p.face)) {
                    // The stack's angle is defined modulo a turn over the face's symmetry order:
                    // every such turn of the face frame is the same estimate.
                    let order = p.symmetry_order.max(1);
                    let (z, whole) = (0..order)
                        .map(|k| {
                            let turn = Iso3::rotation(Vec3::z() * (std::f64::consts::TAU * f64::from(k) / f64::from(order)));
                            let estimate = (p.camera_from_face * turn * model.face_from_part).rotation;
                            rotation_errors(&estimate, &camera_from_part.rotation, symmetries, &member)
                        })
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .unwrap_or((f64::NAN, f64::NAN));
                    o.z_error_deg = Some(z.to_degrees());
                    o.rotation_error_deg = Some(whole.to_degrees());
                }
                break;
            }
            o.misidentified_as = Some(format!("{}/{}", p.class, p.face));
        }
        if o.status == "no_region" {
            // The largest region on the part says where perception stopped.
            let largest = scene.surfaces.iter().filter_map(|s| majority(s.region.label).filter(|m| m.0 == *id && m.1 >= ON_PART_SHARE).map(|m| (m.2, s))).max_by_key(|(n, s)| (*n, std::cmp::Reverse(s.region.label)));
            if let Some((_, s)) = largest {
                o.status = status_name(&s.status).into();
            }
        }
        observations.push(o);
    }
    // A_x on every planar region on one part.
    let mut ax = Vec::new();
    for s in &scene.surfaces {
        let Some(fit) = &s.plane else { continue };
        let Some((id, share, n)) = majority(s.region.label) else { continue };
        let Some((_, kind, pose)) = in_bin.iter().find(|b| b.0 == id) else { continue };
        if share < AX_PART_SHARE {
            continue;
        }
        let Some((n_mean, planar)) = region_normal(s.region.label, id) else { continue };
        if planar < AX_PLANAR_SHARE {
            continue;
        }
        // The exact normal of the model face the region shows (the rendered normals are
        // smoothed at the face's edges).
        let camera_from_part = camera_from_world * pose;
        let Some((_, member, _)) = nearest_face(&faces_of[kind].0, &(camera_from_part.rotation.inverse() * n_mean)) else { continue };
        let n_true = camera_from_part.rotation * member;
        if n_true.dot(&n_mean) < AX_PLANAR_DEG.to_radians().cos() {
            continue;
        }
        let (ax_t, ay_t) = alignment_angles(&n_true);
        let (ax_e, ay_e) = fit.plane.alignment_angles();
        let n_est = fit.plane.normal();
        let n_true_toward = if n_true.z > 0.0 { -n_true } else { n_true };
        ax.push(AxObservation {
            heap,
            kind: kind.name().to_string(),
            ax_true_deg: ax_t.to_degrees(),
            ax_est_deg: ax_e.to_degrees(),
            ay_true_deg: ay_t.to_degrees(),
            ay_est_deg: ay_e.to_degrees(),
            normal_error_deg: n_est.dot(&n_true_toward).clamp(-1.0, 1.0).acos().to_degrees(),
            tilt_deg: tilt_deg(&n_true_toward),
            pixels: n,
            recognised: s.status == SurfaceStatus::Recognised,
        });
    }
    Ok((observations, ax, recognitions_off_parts))
}

/// Pixels of body `id` in a view of `snapshot` from `camera` with the other parts removed.
fn unoccluded_pixels(renderer: &mut Renderer, snapshot: &SceneSnapshot, camera: &Camera, id: InstanceId) -> Result<u64, EpisodeError> {
    let mut alone = snapshot.clone();
    alone.bodies.retain(|b| b.id == id || !matches!(b.class, ct_types::BodyClass::Part { .. }));
    let view = renderer.render_view(&alone, camera).map_err(|e| EpisodeError::Render(e.to_string()))?;
    Ok(view.instance.as_slice().iter().filter(|&&v| v == id.0).count() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_true_angles_are_the_stacks_for_the_same_plane() {
        let plane = Plane { a1: 0.3, a2: -0.2, a3: 0.8 };
        let (ax, ay) = alignment_angles(&plane.normal());
        let (ex, ey) = plane.alignment_angles();
        assert!((ax - ex).abs() < 1e-12 && (ay - ey).abs() < 1e-12);
        // Either sense of the normal.
        let (ax2, ay2) = alignment_angles(&-plane.normal());
        assert!((ax2 - ex).abs() < 1e-12 && (ay2 - ey).abs() < 1e-12);
    }

    #[test]
    fn a_rotation_about_the_normal_is_its_twist_and_symmetries_are_no_error() {
        let n = Vec3::z();
        let truth = UnitQuat::from_axis_angle(&Vec3::x_axis(), 0.3);
        let g = symmetry_rotations(PartKind::SquarePrism);
        // 5° about the face normal, then a quarter turn (a symmetry of the square).
        let est = truth * UnitQuat::from_axis_angle(&Vec3::z_axis(), 5f64.to_radians() + std::f64::consts::FRAC_PI_2);
        let (z, whole) = rotation_errors(&est, &truth, &g, &n);
        assert!((z.to_degrees() - 5.0).abs() < 1e-9 && (whole.to_degrees() - 5.0).abs() < 1e-9, "{z} {whole}");
        // Upside down (a flip about x) is a symmetry too.
        let flipped = truth * UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI);
        let (z, _) = rotation_errors(&flipped, &truth, &g, &n);
        assert!(z < 1e-9);
    }
}
