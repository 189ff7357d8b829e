//! Parts lying on a plate tilted by known angles about the camera's `x` axis (the paper's
//! `A_x`), one at a time: what Fig. 6 plots (estimated against true rotation about `x`) and
//! what the z-rotation error's dependence on tilt needs — a settled heap leaves few faces
//! between 10° and 25°.
//!
//! The plate is the training worktable's dark top (albedo 0.12), centred where the optical
//! axis meets the bin floor, tilted about the horizontal direction of the camera's `x` axis by
//! `±tilt` (the sign alternates between placements), high-friction so that a part stays where
//! it is put. Each part lies on its large face at a random place within 4 cm of the plate's
//! centre and a random turn, is left 0.5 s to settle, and is captured once; a part that slid
//! more than a centimetre is counted and left out. Scoring is the heaps' ([`super::heaps`]).

use std::sync::Arc;

use ct_physics::SimWorld;
use ct_render::Renderer;
use ct_scene::WorldSpec;
use ct_scene::world::TableSpec;
use ct_types::{Fnv64, Iso3, PartKind, UnitQuat, Vec3, na, stream_rng};
use ct_vision_bin::pipeline::perceive;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::super::cell::BinCell;
use super::super::faces::{distinct_faces, face_up_pose};
use super::super::scenes::{TRAINING_TABLE_ALBEDO, bare};
use super::super::training::capture;
use super::heaps::{AxObservation, PartObservation, alignment_angles, score_capture};
use crate::error::EpisodeError;

/// One part on the tilted plate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltObservation {
    /// The plate's tilt about the camera's `x` axis, degrees (signed).
    pub plate_tilt_deg: f64,
    /// The part.
    pub kind: String,
    /// Placement index.
    pub placement: usize,
    /// It slid more than a centimetre while settling (not scored).
    pub slid: bool,
    /// The part, scored.
    pub part: Option<PartObservation>,
    /// The planar regions on its large face.
    pub ax: Vec<AxObservation>,
}

/// The world with only its lights and sensor and the plate tilted by `tilt_deg`; and the
/// plate top's pose.
pub fn tilted_plate_world(cell: &BinCell, tilt_deg: f64) -> (WorldSpec, Iso3) {
    let mut w = bare(&cell.world);
    let camera = cell.sensor.mount_from_sensor;
    let floor = cell.bin.world_from_floor;
    // Where the optical axis meets the bin floor's plane.
    let axis = camera.rotation * Vec3::z();
    let up = floor.rotation * Vec3::z();
    let t = up.dot(&(floor.translation.vector - camera.translation.vector)) / up.dot(&axis);
    let centre = camera.translation.vector + axis * t;
    // The level frame's x along the camera's x, flattened onto the floor.
    let x = camera.rotation * Vec3::x();
    let x = (x - up * up.dot(&x)).normalize();
    let level_rotation = UnitQuat::from_rotation_matrix(&na::Rotation3::from_basis_unchecked(&[x, up.cross(&x), up]));
    let level = Iso3::from_parts(na::Translation3::from(centre), level_rotation);
    let top = level * Iso3::from_parts(na::Translation3::identity(), UnitQuat::from_axis_angle(&Vec3::x_axis(), tilt_deg.to_radians()));
    w.tables.push(TableSpec { name: "tilt_plate".into(), world_from_top: top, world_from_level_top: level, size_m: [0.4, 0.4], thickness_m: 0.02, slope_deg: tilt_deg, albedo: TRAINING_TABLE_ALBEDO, friction: 1.0 });
    (w, top)
}

fn placement_seed(seed: u64, tilt_deg: f64, kind: PartKind, k: usize) -> u64 {
    let mut h = Fnv64::new();
    h.write(b"celltwin-bin-tilt-plate");
    h.write_u64(seed);
    h.write_u64(tilt_deg.to_bits());
    h.write(kind.name().as_bytes());
    h.write_u64(k as u64);
    h.finish()
}

/// Places `kind` on the plate tilted by `tilt_deg` (placement `k` of seed `seed`), captures,
/// perceives and scores it.
pub(crate) fn observe_on_plate(cell: &BinCell, renderer: &mut Renderer, seed: u64, tilt_deg: f64, kind: PartKind, k: usize) -> Result<TiltObservation, EpisodeError> {
    let signed = if k.is_multiple_of(2) { tilt_deg } else { -tilt_deg };
    let (spec, top) = tilted_plate_world(cell, signed);
    let ps = placement_seed(seed, tilt_deg, kind, k);
    let mut rng = stream_rng(ps, "placement");
    let mut world = SimWorld::build(Arc::new(spec), ps)?;
    let face = distinct_faces(kind, 3e-4).into_iter().next().ok_or_else(|| EpisodeError::Vision(format!("{kind} has no face")))?;
    let xy = [rng.random_range(-0.04..0.04), rng.random_range(-0.04..0.04)];
    let pose = face_up_pose(kind, &face, &top, xy, rng.random_range(0.0..std::f64::consts::TAU));
    let id = world.add_part(kind, &pose, &format!("{}_on_plate", kind.name()))?;
    world.step_for(0.5);
    let settled = world.parts().into_iter().find(|p| p.0 == id).map_or(pose, |p| p.2);
    let moved = (settled * face.centroid - pose * face.centroid).norm();
    let mut out = TiltObservation { plate_tilt_deg: signed, kind: kind.name().to_string(), placement: k, slid: moved > 0.01, part: None, ax: Vec::new() };
    if out.slid {
        return Ok(out);
    }
    let (frame, images) = capture(renderer, &world, &cell.sensor, ps, 0)?;
    let scene = perceive(&images.near, &images.far, &cell.models, &cell.config).map_err(|e| EpisodeError::Vision(format!("tilted plate: {e}")))?;
    let (mut parts, ax, _) = score_capture(cell, renderer, &scene, &frame, &world.snapshot(), &[(id, kind, settled)], k)?;
    out.part = parts.pop();
    // The regions of the large face: their true angles within 5° of the plate's (the sides
    // a tilted part shows are other faces).
    let n_plate = frame.ground_truth.world_from_camera.inverse().rotation * (top.rotation * Vec3::z());
    let (ax_p, ay_p) = alignment_angles(&n_plate);
    out.ax = ax.into_iter().filter(|a| (a.ax_true_deg - ax_p.to_degrees()).abs() < 5.0 && (a.ay_true_deg - ay_p.to_degrees()).abs() < 5.0).collect();
    Ok(out)
}
