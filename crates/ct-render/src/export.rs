//! Turns a [`SensorFrame`] into named files in memory, so the caller only writes bytes.
//!
//! Every file name starts with the sensor name. For a sensor `S`:
//!
//! | file | content | encoding |
//! |---|---|---|
//! | `S_left.png`, `S_right.png` | stereo images | 8-bit grey PNG |
//! | `S_near.png`, `S_far.png` | defocus images | 8-bit grey PNG |
//! | `S_distance.png` | ToF measured radial distance | 16-bit PNG, 1 mm per LSB, 0 = none |
//! | `S_amplitude.png` | ToF amplitude | 16-bit PNG, 0.001 reference-wall amplitudes per LSB |
//! | `S_grey.png` | ToF amplitude for display | 8-bit PNG, per-frame gain (in the JSON) |
//! | `S_confidence.png` | ToF confidence | 8-bit PNG, 255 = 1.0 |
//! | `S_depth.png` | ground-truth depth along `+z` | 16-bit PNG, 1 mm per LSB, 0 = none |
//! | `S_instance.png` | ground-truth instance ids | 16-bit PNG, 0 = background |
//! | `S_disparity.png` | stereo ground-truth disparity | 16-bit PNG, 1/256 px per LSB, 0 = none |
//! | `S_blur_near.png`, `S_blur_far.png` | defocus ground-truth blur diameters | 16-bit PNG, 1/256 px per LSB |
//! | `S_range.png` | ToF ground-truth radial distance | 16-bit PNG, 1 mm per LSB, 0 = none |
//! | `S_camera.json` | camera info, see [`CameraInfo`] | JSON |
//!
//! 16-bit values that would overflow (depth beyond 65.535 m) are written as 0 (none). Every
//! 16-bit image's scale is repeated in the JSON, which also lists the files.

use ct_types::{CameraIntrinsics, GrayImage, Image, Iso3};
use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use serde::{Deserialize, Serialize};

use crate::error::RenderError;
use crate::sensor::{GroundTruth, InstancePose, SensorFrame, SensorOutput};

/// Format tag of [`CameraInfo`].
pub const CAMERA_INFO_FORMAT: &str = "celltwin-camera-info/1";

/// A pose as the JSON writes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseJson {
    /// Translation, metres.
    pub translation_m: [f64; 3],
    /// Rotation quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
    /// The homogeneous 4×4 matrix, row-major (`point_in_a = M · point_in_b` for `a_from_b`).
    pub matrix_row_major: [[f64; 4]; 4],
}

impl PoseJson {
    /// The JSON form of `iso`.
    pub fn of(iso: &Iso3) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation.coords;
        let m = iso.to_homogeneous();
        Self { translation_m: [t.x, t.y, t.z], rotation_xyzw: [q.x, q.y, q.z, q.w], matrix_row_major: [0, 1, 2, 3].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)], m[(i, 3)]]) }
    }
}

/// One file of the export, as the JSON lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImageEntry {
    /// File name.
    pub file: String,
    /// What it holds.
    pub content: String,
    /// `"png8"` or `"png16"`.
    pub encoding: String,
    /// Physical value of one LSB (`value = LSB · scale`), with `unit`; absent for images
    /// without a physical scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Unit of `scale` ("m", "px", "reference amplitude", "confidence").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// Raw value meaning "no measurement", if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub invalid: Option<u32>,
    /// Whether the image is ground truth (not available on the real cell).
    pub ground_truth: bool,
}

/// Stereo calibration in the JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StereoInfo {
    /// Baseline, metres.
    pub baseline_m: f64,
    /// `fx · baseline`, pixel·metres (`z = this / disparity`).
    pub focal_baseline_px_m: f64,
    /// Pose of the right camera in the world.
    pub world_from_right: PoseJson,
}

/// Defocus optics in the JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DefocusInfo {
    /// Lens-to-sensor distance of the near-focused image, metres.
    pub sensor_distance_near_m: f64,
    /// Lens-to-sensor distance of the far-focused image, metres.
    pub sensor_distance_far_m: f64,
    /// Intrinsics of the far image (the near image uses `intrinsics`).
    pub far_intrinsics: CameraIntrinsics,
}

/// Time-of-flight parameters in the JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TofInfo {
    /// Non-ambiguity range, metres (distances are wrapped into `[0, this)`).
    pub ambiguity_range_m: f64,
    /// Reference amplitudes per grey level of `S_grey.png`.
    pub grey_amplitude_per_level: f64,
    /// Distances are radial, along each pixel's ray (not depth along `+z`).
    pub distance_is_radial: bool,
}

/// The camera-info JSON (`S_camera.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraInfo {
    /// [`CAMERA_INFO_FORMAT`].
    pub format: String,
    /// Sensor name.
    pub sensor: String,
    /// "stereo", "defocus" or "tof".
    pub kind: String,
    /// Frame index.
    pub frame_index: u64,
    /// Run seed.
    pub seed: u64,
    /// Simulated time, seconds.
    pub time_s: f64,
    /// The axis convention, in words.
    pub convention: String,
    /// Intrinsics of the reference camera (OpenCV pinhole + plumb-bob distortion).
    pub intrinsics: CameraIntrinsics,
    /// Extrinsics: pose of the reference camera in the world.
    pub world_from_camera: PoseJson,
    /// The files of the export.
    pub images: Vec<ImageEntry>,
    /// Stereo calibration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stereo: Option<StereoInfo>,
    /// Defocus optics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub defocus: Option<DefocusInfo>,
    /// Time-of-flight parameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tof: Option<TofInfo>,
    /// Ground truth: every body with its pose in the world and in the camera.
    pub instances: Vec<InstanceJson>,
}

/// One body in the JSON (ground truth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstanceJson {
    /// Instance id, as in `S_instance.png`.
    pub id: u32,
    /// Body name.
    pub name: String,
    /// What it is.
    pub class: ct_types::BodyClass,
    /// Pose in the world.
    pub world_from_body: PoseJson,
    /// Pose in the reference camera.
    pub camera_from_body: PoseJson,
    /// Visible pixels.
    pub visible_pixels: u64,
}

impl InstanceJson {
    fn of(p: &InstancePose) -> Self {
        Self {
            id: p.id.0,
            name: p.name.clone(),
            class: p.class.clone(),
            world_from_body: PoseJson::of(&p.world_from_body),
            camera_from_body: PoseJson::of(&p.camera_from_body),
            visible_pixels: p.visible_pixels,
        }
    }
}

fn encode_error(file: &str, e: impl std::fmt::Display) -> RenderError {
    RenderError::Encode { file: file.to_string(), message: e.to_string() }
}

/// An 8-bit grey PNG.
pub fn png8(file: &str, image: &GrayImage) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    PngEncoder::new(&mut out)
        .write_image(image.as_slice(), image.width() as u32, image.height() as u32, image::ExtendedColorType::L8)
        .map_err(|e| encode_error(file, e))?;
    Ok(out)
}

/// A 16-bit grey PNG.
pub fn png16(file: &str, image: &Image<u16>) -> Result<Vec<u8>, RenderError> {
    let bytes: Vec<u8> = image.as_slice().iter().flat_map(|v| v.to_ne_bytes()).collect();
    let mut out = Vec::new();
    PngEncoder::new(&mut out)
        .write_image(&bytes, image.width() as u32, image.height() as u32, image::ExtendedColorType::L16)
        .map_err(|e| encode_error(file, e))?;
    Ok(out)
}

/// `value / scale` rounded into a 16-bit code; 0 for values ≤ 0, non-finite or too large.
fn quantize16(value: f32, scale: f64) -> u16 {
    let q = (f64::from(value) / scale).round();
    if q.is_finite() && q > 0.0 && q <= 65535.0 { q as u16 } else { 0 }
}

struct Export<'a> {
    prefix: &'a str,
    files: Vec<(String, Vec<u8>)>,
    entries: Vec<ImageEntry>,
}

impl Export<'_> {
    fn gray8(&mut self, suffix: &str, content: &str, image: &GrayImage, scale: Option<(f64, &str)>, ground_truth: bool) -> Result<(), RenderError> {
        let file = format!("{}_{suffix}.png", self.prefix);
        self.files.push((file.clone(), png8(&file, image)?));
        self.entries.push(ImageEntry {
            file,
            content: content.to_string(),
            encoding: "png8".into(),
            scale: scale.map(|s| s.0),
            unit: scale.map(|s| s.1.to_string()),
            invalid: None,
            ground_truth,
        });
        Ok(())
    }

    fn scaled16(&mut self, suffix: &str, content: &str, image: &Image<f32>, scale: f64, unit: &str, ground_truth: bool) -> Result<(), RenderError> {
        let file = format!("{}_{suffix}.png", self.prefix);
        let img = image.map(|&v| quantize16(v, scale));
        self.files.push((file.clone(), png16(&file, &img)?));
        self.entries.push(ImageEntry { file, content: content.into(), encoding: "png16".into(), scale: Some(scale), unit: Some(unit.into()), invalid: Some(0), ground_truth });
        Ok(())
    }

    fn common(&mut self, gt: &GroundTruth) -> Result<(), RenderError> {
        self.scaled16("depth", "ground-truth depth along the camera +z axis", &gt.depth, 0.001, "m", true)?;
        let file = format!("{}_instance.png", self.prefix);
        let ids = gt.instance.map(|&id| u16::try_from(id).unwrap_or(u16::MAX));
        if gt.instance.as_slice().iter().any(|&id| id > u32::from(u16::MAX)) {
            return Err(encode_error(&file, "instance ids above 65535 do not fit a 16-bit PNG"));
        }
        self.files.push((file.clone(), png16(&file, &ids)?));
        self.entries.push(ImageEntry {
            file,
            content: "ground-truth instance id per pixel (0 = background), as in `instances`".into(),
            encoding: "png16".into(),
            scale: None,
            unit: None,
            invalid: None,
            ground_truth: true,
        });
        Ok(())
    }
}

/// The files of `frame` (names and bytes), in a fixed order ending with the camera JSON.
pub fn export_frame(frame: &SensorFrame) -> Result<Vec<(String, Vec<u8>)>, RenderError> {
    let gt = &frame.ground_truth;
    let mut ex = Export { prefix: &frame.sensor, files: Vec::new(), entries: Vec::new() };
    let (mut stereo, mut defocus, mut tof) = (None, None, None);
    match &frame.output {
        SensorOutput::Stereo(s) => {
            ex.gray8("left", "left (reference) rectified image", &s.left, None, false)?;
            ex.gray8("right", "right rectified image", &s.right, None, false)?;
            stereo = Some(StereoInfo {
                baseline_m: s.calibration.baseline_m,
                focal_baseline_px_m: s.calibration.focal_baseline_px_m(),
                world_from_right: PoseJson::of(&(gt.world_from_camera * s.calibration.left_from_right())),
            });
        }
        SensorOutput::Defocus(d) => {
            ex.gray8("near", "image focused near", &d.near, None, false)?;
            ex.gray8("far", "image focused far", &d.far, None, false)?;
            defocus = Some(DefocusInfo { sensor_distance_near_m: d.sensor_distance_near_m, sensor_distance_far_m: d.sensor_distance_far_m, far_intrinsics: d.far_intrinsics });
        }
        SensorOutput::Tof(t) => {
            ex.scaled16("distance", "measured radial distance along each ray, wrapped at the ambiguity range", &t.distance, 0.001, "m", false)?;
            ex.scaled16("amplitude", "measured amplitude relative to the noise-reference wall", &t.amplitude, 0.001, "reference amplitude", false)?;
            // Display gain: the 99th percentile of the detected amplitudes maps to grey 230.
            let mut amps: Vec<f32> = t.amplitude.as_slice().iter().copied().filter(|a| *a > 0.0).collect();
            amps.sort_by(f32::total_cmp);
            let p99 = amps.get(amps.len().saturating_sub(1) * 99 / 100).copied().unwrap_or(1.0).max(1e-6);
            let per_level = f64::from(p99) / 230.0;
            let grey = t.amplitude.map(|&a| (f64::from(a) / per_level).round().clamp(0.0, 255.0) as u8);
            ex.gray8("grey", "amplitude for display (grey image)", &grey, Some((per_level, "reference amplitude")), false)?;
            let conf = t.confidence.map(|&c| (c * 255.0).round().clamp(0.0, 255.0) as u8);
            ex.gray8("confidence", "confidence", &conf, Some((1.0 / 255.0, "confidence")), false)?;
            tof = Some(TofInfo { ambiguity_range_m: t.ambiguity_range_m, grey_amplitude_per_level: per_level, distance_is_radial: true });
        }
    }
    ex.common(gt)?;
    if let Some(d) = &gt.disparity_px {
        ex.scaled16("disparity", "ground-truth disparity of the left image (fx·b/z)", d, 1.0 / 256.0, "px", true)?;
    }
    if let Some([near, far]) = &gt.blur_diameter_px {
        ex.scaled16("blur_near", "ground-truth blur-circle diameter in the near image", near, 1.0 / 256.0, "px", true)?;
        ex.scaled16("blur_far", "ground-truth blur-circle diameter in the far image", far, 1.0 / 256.0, "px", true)?;
    }
    if let Some(r) = &gt.range_m {
        ex.scaled16("range", "ground-truth radial distance along each ray (unwrapped)", r, 0.001, "m", true)?;
    }
    let info = CameraInfo {
        format: CAMERA_INFO_FORMAT.into(),
        sensor: frame.sensor.clone(),
        kind: frame.output.kind_name().into(),
        frame_index: frame.frame_index,
        seed: frame.seed,
        time_s: frame.time_s,
        convention: "OpenCV: x right, y down, z forward; the centre of pixel (0, 0) is at (0, 0); world_from_camera maps camera to world coordinates".into(),
        intrinsics: gt.intrinsics,
        world_from_camera: PoseJson::of(&gt.world_from_camera),
        images: ex.entries,
        stereo,
        defocus,
        tof,
        instances: gt.instances.iter().map(InstanceJson::of).collect(),
    };
    let file = format!("{}_camera.json", frame.sensor);
    let json = serde_json::to_vec_pretty(&info).map_err(|e| encode_error(&file, e))?;
    ex.files.push((file, json));
    Ok(ex.files)
}
