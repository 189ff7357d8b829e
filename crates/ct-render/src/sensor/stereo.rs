//! Bumblebee2 stereo: a rectified pair of 8-bit grey images with seeded sensor noise, and
//! the ground-truth disparity `fx·b/z` of the left image.
//!
//! Both cameras share the undistorted intrinsics of the rectified images (640×480,
//! `f = 3.8 mm / 7.4 µm ≈ 513.5 px` by default); the right camera sits `baseline_m` along the
//! left camera's `+x`. Each image is the scene under the cell's lights (with shadows),
//! multiplied by the exposure and passed through [`crate::noise`] with the streams
//! `"<sensor>/left/<frame>"` and `"<sensor>/right/<frame>"`.

use ct_types::{Iso3, StereoConfig};

use crate::camera::Camera;
use crate::error::{RenderError, check_range};
use crate::noise::{camera_image, validate_camera_noise};
use crate::gbuffer::{GBuffer, Keep};
use crate::renderer::Frame;
use crate::sensor::{GroundTruth, SensorOutput, StereoImages};
use crate::shading::{Shader, light_shadow_maps};
use crate::view::{self, image_of};

/// Renders a stereo frame.
pub(crate) fn render(frame: &mut Frame<'_>, cfg: &StereoConfig, world_from_sensor: &Iso3) -> Result<(SensorOutput, GroundTruth), RenderError> {
    let name = frame.name;
    let calibration = cfg.calibration();
    calibration.validate().map_err(|source| RenderError::Camera { sensor: name.to_string(), source })?;
    check_range(&format!("{name}.exposure"), cfg.exposure, 0.0..=1e9, "a finite exposure >= 0")?;
    validate_camera_noise(&cfg.noise, &format!("{name}.noise"))?;
    let k = calibration.intrinsics;
    let left = Camera::new(name, k, *world_from_sensor)?;
    let right = Camera::new(name, k, world_from_sensor * cfg.left_from_right())?;
    let plan = frame.plan(&k)?;
    let lighting = &frame.snapshot.lighting;
    let maps = light_shadow_maps(&frame.scene, lighting, frame.options.shadow());
    let exposure = cfg.exposure as f32;
    let mut view_of = |camera: &Camera, image: &str, keep: Keep| {
        let shader = Shader::new(lighting, &camera.world_from_camera, &maps, &frame.scene.materials, None).with_textures(crate::shading::texture_frames(&frame.scene, &camera.world_from_camera));
        let mut g = view::draw(&frame.scene, &plan, camera, frame.options.raster(), Some(&shader), keep, frame.scratch, GBuffer::empty());
        let ideal = g.take_intensity().map(|v| v * exposure);
        let grey = camera_image(&ideal, &cfg.noise, frame.seed, &crate::noise::stream_name(name, image, frame.frame_index));
        (g, grey)
    };
    let (g, left_image) = view_of(&left, "left", Keep { normal: true, material: false });
    let (_, right_image) = view_of(&right, "right", Keep { normal: false, material: false });
    let fb = calibration.focal_baseline_px_m() as f32;
    let (w, h) = (g.width, g.height);
    let disparity = image_of(w, h, g.depth.iter().map(|&z| if z > 0.0 { fb / z } else { 0.0 }).collect());
    let (depth, instance, normal) = g.into_images();
    let ground_truth = GroundTruth { disparity_px: Some(disparity), ..GroundTruth::of_view(frame.snapshot, k, world_from_sensor, depth, instance, normal) };
    Ok((SensorOutput::Stereo(StereoImages { left: left_image, right: right_image, calibration }), ground_truth))
}
