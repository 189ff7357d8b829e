//! The three sensor models and what a rendered frame carries.
//!
//! - [`stereo`]: the Bumblebee2 rectified pair.
//! - [`defocus`]: active depth from defocus, two focus settings and a coaxial stripe
//!   projector.
//! - [`tof`]: the SR4000 amplitude-modulated time-of-flight camera.

pub mod defocus;
pub mod stereo;
pub mod tof;

use ct_types::{BodyClass, CameraIntrinsics, DepthImage, GrayImage, Image, InstanceId, Iso3, SceneSnapshot, StereoCalibration};
use serde::{Deserialize, Serialize};

/// One rendered frame of one sensor: what the sensor outputs, and the ground truth.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorFrame {
    /// Sensor name in the world file.
    pub sensor: String,
    /// Frame index the noise streams were drawn for.
    pub frame_index: u64,
    /// Run seed.
    pub seed: u64,
    /// Simulated time of the snapshot, seconds.
    pub time_s: f64,
    /// What the real sensor would deliver.
    pub output: SensorOutput,
    /// **Ground truth:** available in the simulation, not on the real cell.
    pub ground_truth: GroundTruth,
}

/// The images of each sensor model.
#[derive(Clone, Debug, PartialEq)]
pub enum SensorOutput {
    /// A rectified stereo pair.
    Stereo(StereoImages),
    /// Near- and far-focused images under the stripe projector.
    Defocus(DefocusImages),
    /// Distance, amplitude and confidence of a time-of-flight camera.
    Tof(TofImages),
}

impl SensorOutput {
    /// "stereo", "defocus" or "tof".
    pub fn kind_name(&self) -> &'static str {
        match self {
            SensorOutput::Stereo(_) => "stereo",
            SensorOutput::Defocus(_) => "defocus",
            SensorOutput::Tof(_) => "tof",
        }
    }
}

/// A rectified stereo pair, 8-bit grey.
#[derive(Clone, Debug, PartialEq)]
pub struct StereoImages {
    /// Left (reference) image; the sensor frame is the left camera's.
    pub left: GrayImage,
    /// Right image, `baseline_m` along the left camera's `+x`.
    pub right: GrayImage,
    /// The calibration a vision stack is given.
    pub calibration: StereoCalibration,
}

/// The two images of the depth-from-defocus sensor, 8-bit grey.
#[derive(Clone, Debug, PartialEq)]
pub struct DefocusImages {
    /// Image on the sensor plane focused at `focus_near_m`.
    pub near: GrayImage,
    /// Image on the sensor plane focused at `focus_far_m`.
    pub far: GrayImage,
    /// Intrinsics of the far image (equal to the near image's with telecentric optics).
    pub far_intrinsics: CameraIntrinsics,
    /// Lens-to-sensor distance of the near image, metres.
    pub sensor_distance_near_m: f64,
    /// Lens-to-sensor distance of the far image, metres.
    pub sensor_distance_far_m: f64,
}

/// The outputs of a time-of-flight camera.
#[derive(Clone, Debug, PartialEq)]
pub struct TofImages {
    /// Measured radial distance along each pixel's ray, metres, wrapped into
    /// `[0, ambiguity_range_m)`; `0` where nothing was detected or the pixel saturated.
    pub distance: Image<f32>,
    /// Measured amplitude relative to the noise-reference wall (`1.0` = a wall of the
    /// reference albedo at the reference distance and integration time).
    pub amplitude: Image<f32>,
    /// Confidence in `[0, 1]`: `0` for saturated or undetected pixels, lower for noisy or
    /// mixed (flying) pixels.
    pub confidence: Image<f32>,
    /// Non-ambiguity range `c / (2 f_mod)`, metres.
    pub ambiguity_range_m: f64,
}

/// Ground truth of a frame, for the reference camera of the sensor (the left camera of a
/// stereo pair, the near image of the defocus sensor).
#[derive(Clone, Debug, PartialEq)]
pub struct GroundTruth {
    /// Intrinsics of the reference camera.
    pub intrinsics: CameraIntrinsics,
    /// Pose of the reference camera in the world.
    pub world_from_camera: Iso3,
    /// Depth along `+z`, metres; `0` where no surface.
    pub depth: DepthImage,
    /// Instance id per pixel (`InstanceId.0`); `0` where no surface.
    pub instance: Image<u32>,
    /// Unit surface normal per pixel, camera frame; zero where no surface.
    pub normal: Image<[f32; 3]>,
    /// Every body of the snapshot with its pose and how many pixels of it are visible.
    pub instances: Vec<InstancePose>,
    /// Stereo: disparity `fx·b/z` of each left pixel, pixels; `0` where no surface.
    pub disparity_px: Option<Image<f32>>,
    /// Defocus: blur-circle diameters, pixels, of each near-image pixel's surface on the near
    /// and on the far sensor plane.
    pub blur_diameter_px: Option<[Image<f32>; 2]>,
    /// Time of flight: true radial distance along each ray (unwrapped), metres.
    pub range_m: Option<Image<f32>>,
}

impl GroundTruth {
    /// The ground truth of one view without the sensor-specific images: the pixel images,
    /// and every body of `snapshot` with its visible pixel count.
    pub(crate) fn of_view(snapshot: &SceneSnapshot, intrinsics: CameraIntrinsics, world_from_camera: &Iso3, depth: DepthImage, instance: Image<u32>, normal: Image<[f32; 3]>) -> Self {
        let instances = instance_poses(snapshot, world_from_camera, &instance);
        Self { intrinsics, world_from_camera: *world_from_camera, depth, instance, normal, instances, disparity_px: None, blur_diameter_px: None, range_m: None }
    }
}

/// One body as the ground truth reports it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstancePose {
    /// Instance id (as in the instance mask).
    pub id: InstanceId,
    /// Body name.
    pub name: String,
    /// What it is.
    pub class: BodyClass,
    /// Pose in the world.
    pub world_from_body: Iso3,
    /// Pose in the reference camera frame.
    pub camera_from_body: Iso3,
    /// Pixels of the instance mask showing it.
    pub visible_pixels: u64,
}

/// The ground-truth poses of every body of `snapshot` seen from `world_from_camera`.
pub(crate) fn instance_poses(snapshot: &SceneSnapshot, world_from_camera: &Iso3, instance: &Image<u32>) -> Vec<InstancePose> {
    // Count pixels per id with a direct table (ids are small and dense in practice).
    let max_id = snapshot.bodies.iter().map(|b| b.id.0).max().unwrap_or(0) as usize;
    let mut table = vec![0u64; (max_id + 1).min(1 << 20)];
    let mut others: Vec<u32> = Vec::new();
    for &id in instance.as_slice() {
        match table.get_mut(id as usize) {
            Some(c) => *c += 1,
            None => others.push(id),
        }
    }
    others.sort_unstable();
    let count = |id: u32| table.get(id as usize).copied().unwrap_or_else(|| others.iter().filter(|&&o| o == id).count() as u64);
    let camera_from_world = world_from_camera.inverse();
    snapshot
        .bodies
        .iter()
        .map(|b| InstancePose {
            id: b.id,
            name: b.name.clone(),
            class: b.class.clone(),
            world_from_body: b.world_from_body,
            camera_from_body: camera_from_world * b.world_from_body,
            visible_pixels: if b.id.0 == 0 { 0 } else { count(b.id.0) },
        })
        .collect()
}
