//! Preparing the bin cell's vision sensor as the paper's would be prepared: the DFD range
//! calibration from a flat plate at known distances, and the recognition models (the macro
//! feature database and the pose eigenspaces) from views of every face of every part lying
//! flat on a dark table, 24 views at 15° for the large faces.

use std::collections::BTreeMap;
use std::sync::Arc;

use ct_physics::SimWorld;
use ct_render::{DefocusImages, Renderer, SensorOutput};
use ct_scene::WorldSpec;
use ct_types::sensor::SensorConfig;
use ct_types::{CameraIntrinsics, Iso3, PartKind, Section, Vec3};
use ct_vision_bin::dfd::{DfdCalibration, PlateView, depth_from_defocus};
use ct_vision_bin::pipeline::{BinPipelineConfig, RecognitionModels};
use ct_vision_bin::segmentation::segment;
use ct_vision_bin::training::{ModelTrainer, TrainingConfig, training_surface};
use serde::{Deserialize, Serialize};

use super::faces::{Face, distinct_faces, face_up_pose};
use super::scenes::{plate_world, training_world};
use crate::error::EpisodeError;

/// Distances of the calibration plate from the sensor, metres: every centimetre from 0.64 m
/// (nearer, the far image loses its stripes and the focus ratio folds) to 0.90 m, past the
/// bin floor at 0.86 m (2 cm steps leave interpolation biases of up to 0.34 %).
pub fn plate_distances_m() -> Vec<f64> {
    (0..=26).map(|k| 0.64 + 0.01 * f64::from(k)).collect()
}

/// Training views of a large face (the paper's 24 at 15°) and of a side face.
pub const TOP_VIEWS: usize = 24;
/// Side faces are narrow rectangles (2-fold symmetric): 12 views at 30° cover their turn with
/// room to spare (the eigenspace wants views at most 45° apart, and a part turns a little as it
/// settles).
pub const SIDE_VIEWS: usize = 12;

/// Renders the DFD pair of `sensor` in `world` after `settle_s` of physics.
pub(crate) fn capture(renderer: &mut Renderer, world: &SimWorld, sensor: &SensorConfig, seed: u64, frame: u64) -> Result<(ct_render::SensorFrame, DefocusImages), EpisodeError> {
    let f = renderer.render_sensor(&world.snapshot(), sensor, seed, frame).map_err(|e| EpisodeError::Render(e.to_string()))?;
    match &f.output {
        SensorOutput::Defocus(d) => {
            let d = d.clone();
            Ok((f, d))
        }
        other => Err(EpisodeError::Render(format!("sensor {:?} is a {} sensor, not depth from defocus", sensor.name, other.kind_name()))),
    }
}

/// The DFD calibration: the plate at [`plate_distances_m`].
pub(crate) fn calibrate_dfd(world: &WorldSpec, sensor: &SensorConfig, config: &BinPipelineConfig, renderer: &mut Renderer, seed: u64) -> Result<DfdCalibration, EpisodeError> {
    let mut views = Vec::new();
    for (k, d) in plate_distances_m().into_iter().enumerate() {
        let w = SimWorld::build(Arc::new(plate_world(world, sensor, d)), seed)?;
        let (_, images) = capture(renderer, &w, sensor, seed, 3_000_000 + k as u64)?;
        views.push(PlateView { near: images.near, far: images.far, distance_m: d });
    }
    DfdCalibration::from_plates(&views, &config.dfd).map_err(|e| EpisodeError::Calibration(format!("depth from defocus: {e}")))
}

/// What the cell knows of a trained face beyond the vision models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceModel {
    /// The part.
    pub kind: PartKind,
    /// The face's name in the database.
    pub face: String,
    /// Rotational symmetry order of the face.
    pub symmetry: u32,
    /// The part's frame in the frame of the face's angle-0 training view (as the vision
    /// stack reports it: origin at the face's centroid, `+z` into the part).
    pub face_from_part: Iso3,
    /// How far the part extends below the face (along `+z` of the face frame), metres.
    pub depth_below_m: f64,
    /// Training views that gave a surface.
    pub views: usize,
}

/// The symmetry order of `face` of `kind`: the section's for the large faces, 2 for the
/// rectangular sides.
fn symmetry_order(kind: PartKind, face: &Face) -> u32 {
    if face.name != "top" {
        return 2;
    }
    match kind {
        PartKind::Cube => 4,
        _ => match kind.section_and_top().map(|s| s.0) {
            Some(Section::Square) | Some(Section::Cross) => 4,
            Some(Section::Triangle) => 3,
            Some(Section::Star) => 5,
            None => 1,
        },
    }
}

/// The recognition models and the cell's face table, trained on views of each face of each
/// of `kinds` alone on the dark table. `camera_from_world` is the camera's pose as the cell
/// knows it (through hand–eye calibration); ground truth places the training parts, as an
/// engineer would lay them out.
#[allow(clippy::too_many_arguments)]
pub(crate) fn train_models(
    world: &WorldSpec,
    sensor: &SensorConfig,
    intrinsics: &CameraIntrinsics,
    dfd: &DfdCalibration,
    config: &BinPipelineConfig,
    kinds: &[PartKind],
    world_from_camera: &Iso3,
    renderer: &mut Renderer,
    seed: u64,
) -> Result<(RecognitionModels, BTreeMap<String, FaceModel>), EpisodeError> {
    let (spec, world_from_top) = training_world(world);
    let spec = Arc::new(spec);
    // The point of the table under the camera's optical axis.
    let axis = world_from_camera.rotation * Vec3::z();
    let origin = world_from_camera.translation.vector;
    let top_from_world = world_from_top.inverse();
    let o = top_from_world * ct_types::Point3::from(origin);
    let a = top_from_world.rotation * axis;
    let t = -o.z / a.z;
    let under = [o.x + t * a.x, o.y + t * a.y];
    let mut trainer = ModelTrainer::new();
    let mut faces: BTreeMap<String, FaceModel> = BTreeMap::new();
    let mut frame = 4_000_000u64;
    for &kind in kinds {
        for face in distinct_faces(kind, 3e-4) {
            let views = if face.name == "top" { TOP_VIEWS } else { SIDE_VIEWS };
            let symmetry = symmetry_order(kind, &face);
            let key = format!("{}/{}", kind.name(), face.name);
            let mut face_from_part: Option<Iso3> = None;
            let mut captured: Vec<(ct_vision_bin::plane::AlignedSurface, f64)> = Vec::new();
            for v in 0..views {
                frame += 1;
                let yaw = std::f64::consts::TAU * v as f64 / views as f64;
                let mut w = SimWorld::build(spec.clone(), seed)?;
                let pose = face_up_pose(kind, &face, &world_from_top, under, yaw);
                let id = w.add_part(kind, &pose, &format!("train_{key}"))?;
                w.step_for(0.3);
                // A part that fell over shows another face: the view is not of this one.
                let settled = w.parts().into_iter().find(|p| p.0 == id).map(|p| p.2).unwrap_or(pose);
                if (settled.rotation * face.normal).z < 0.98 {
                    continue;
                }
                let (_, images) = capture(renderer, &w, sensor, seed, frame)?;
                let depth = depth_from_defocus(&images.near, &images.far, dfd, &config.dfd).map_err(|e| EpisodeError::Vision(format!("training view {key} #{v}: {e}")))?;
                let seg = segment(&images.near, &images.far, &depth, &config.segmentation).map_err(|e| EpisodeError::Vision(format!("training view {key} #{v}: {e}")))?;
                let Ok(surface) = training_surface(&depth, &seg.regions, intrinsics, &config.plane) else { continue };
                if surface.clipped || ct_vision_bin::features::macro_features(&surface.mask, surface.metres_per_cell).is_err() {
                    continue;
                }
                // The vision stack's angle is about the camera's +z: the part's in-face
                // reference direction seen from the camera, from the first view's.
                let camera_from_part = world_from_camera.inverse() * settled;
                let reference = world_from_camera.inverse() * face_up_pose(kind, &face, &world_from_top, under, 0.0);
                let angle = (camera_angle(&camera_from_part) - camera_angle(&reference)).rem_euclid(std::f64::consts::TAU);
                if v == 0 {
                    // The face frame of the angle-0 view, as the stack reports it.
                    face_from_part = Some(surface.camera_from_face(0.0).inverse() * camera_from_part);
                }
                captured.push((surface, angle));
            }
            let Some(face_from_part) = face_from_part else { continue };
            if captured.len() < views / 2 {
                continue;
            }
            // An eigenspace needs views around the whole turn, at most 45° apart; a face
            // without them enters the database only (its rotation cannot be estimated).
            let mut angles: Vec<f64> = captured.iter().map(|c| c.1).collect();
            angles.sort_by(f64::total_cmp);
            let widest = angles.windows(2).map(|a| a[1] - a[0]).chain(std::iter::once(std::f64::consts::TAU - angles[angles.len() - 1] + angles[0])).fold(0.0, f64::max);
            let with_angles = widest < std::f64::consts::FRAC_PI_4;
            let mut used = 0;
            for (surface, angle) in &captured {
                if trainer.add_view(kind.name(), &face.name, surface, with_angles.then_some(*angle)).is_ok() {
                    used += 1;
                }
            }
            if with_angles {
                trainer.set_symmetry(kind.name(), &face.name, symmetry);
            }
            let depth_below_m = kind.model().mesh.positions.iter().map(|p| (face_from_part * ct_types::Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).z).fold(0.0, f64::max);
            faces.insert(key, FaceModel { kind, face: face.name.clone(), symmetry, face_from_part, depth_below_m, views: used });
        }
    }
    let models = trainer.finish(&TrainingConfig::default()).map_err(|e| EpisodeError::Vision(format!("training: {e}")))?;
    Ok((models, faces))
}

/// The rotation of a part about the camera's `+z`, in the stack's convention: the angle of
/// the part's in-face reference direction (its `x`, or its `y` for a face whose normal is
/// along `x`) seen from the camera.
fn camera_angle(camera_from_part: &Iso3) -> f64 {
    let x = camera_from_part.rotation * Vec3::x();
    let y = camera_from_part.rotation * Vec3::y();
    let d = if x.z.abs() > 0.9 { y } else { x };
    d.y.atan2(d.x)
}
