//! Active depth from defocus (bin-picking cell, §3 of its paper; fact sheet §3c).
//!
//! **Optics.** A thin lens of focal length `f` and aperture `D` images the scene onto two
//! sensor planes behind a beam splitter, at `s_near = f·u_near/(u_near − f)` and
//! `s_far = f·u_far/(u_far − f)`, so that objects at `u_near` and `u_far` are in focus. The
//! defaults of [`DefocusConfig`] are `f = 25 mm`, `f/2` (`D = 12.5 mm`), 9.9 µm pixels and
//! focus at 0.70 m and 0.95 m: the bin floor 0.86 m below the sensor and the parts on it lie
//! between the focal planes, where the two blur curves cross. A point at depth `u` is
//! blurred into a disc of diameter `b(u) = D·s·|1/f − 1/u − 1/s|` on a sensor at `s`
//! (about 8.7 px in the near image and 3.6 px in the far one at 0.86 m). The optics are
//! telecentric by default, so both images share one magnification (`fx = s_near / pitch`)
//! and differ only in blur; without telecentricity the far image is rendered with
//! `fx = s_far / pitch`.
//!
//! **Projector.** Evenly spaced bright and dark stripes are projected along the camera's own
//! optical path, so the pattern is fixed in image coordinates (vertical stripes of
//! `period_px`, bright for `duty` of each period) and every surface the camera sees is lit
//! by it (no projector shadows). Its irradiance falls as `cos θ / d²`. The cell's lights add
//! to it.
//!
//! **Pipeline.** The all-in-focus image is shaded, then blurred twice with the
//! depth-dependent disc PSF of [`crate::psf`] (one blur diameter map per sensor plane), then
//! passed through the camera noise model with streams `"<sensor>/near/<frame>"` and
//! `"<sensor>/far/<frame>"`.
//!
//! **Not modelled:** the projector's own defocus (the pattern is imaged as if in focus on
//! every surface, so the only blur is the camera's), diffraction, and the change of blur
//! size with field position.

use ct_types::{CameraIntrinsics, DefocusConfig, Iso3};

use crate::camera::{Camera, Pinhole};
use crate::gbuffer::{GBuffer, Keep};
use crate::error::{RenderError, check_range};
use crate::noise::{camera_image, validate_camera_noise};
use crate::psf;
use crate::renderer::Frame;
use crate::sensor::{DefocusImages, GroundTruth, SensorOutput};
use crate::shading::{Projector, ProjectorMount, Shader, StripePattern, light_shadow_maps};
use crate::view::{self, image_of};

fn validate(cfg: &DefocusConfig, name: &str) -> Result<(), RenderError> {
    let field = |f: &str| format!("{name}.{f}");
    check_range(&field("focal_length_m"), cfg.focal_length_m, 1e-4..=10.0, "a focal length between 0.1 mm and 10 m")?;
    check_range(&field("aperture_m"), cfg.aperture_m, 1e-6..=10.0, "an aperture diameter > 0")?;
    check_range(&field("pixel_pitch_m"), cfg.pixel_pitch_m, 1e-7..=1e-3, "a pixel pitch between 0.1 µm and 1 mm")?;
    let f = cfg.focal_length_m;
    check_range(&field("focus_near_m"), cfg.focus_near_m, f * 1.001..=1e6, "a focus distance beyond the focal length")?;
    check_range(&field("focus_far_m"), cfg.focus_far_m, cfg.focus_near_m * 1.000_001..=1e6, "a focus distance beyond focus_near_m")?;
    check_range(&field("exposure"), cfg.exposure, 0.0..=1e9, "a finite exposure >= 0")?;
    validate_camera_noise(&cfg.noise, &field("noise"))?;
    Ok(())
}

/// Intrinsics of the image on the sensor plane at `s` metres.
fn intrinsics_at(cfg: &DefocusConfig, s: f64) -> CameraIntrinsics {
    CameraIntrinsics::ideal(cfg.width, cfg.height, s / cfg.pixel_pitch_m)
}

/// Renders a defocus frame.
pub(crate) fn render(frame: &mut Frame<'_>, cfg: &DefocusConfig, world_from_sensor: &Iso3) -> Result<(SensorOutput, GroundTruth), RenderError> {
    let name = frame.name;
    validate(cfg, name)?;
    let pattern = StripePattern::of(&cfg.projector, &format!("{name}.projector"))?;
    let (s_near, s_far) = (cfg.sensor_distance_near_m(), cfg.sensor_distance_far_m());
    let k_near = cfg.intrinsics();
    let k_far = if cfg.telecentric { k_near } else { intrinsics_at(cfg, s_far) };
    let lighting = &frame.snapshot.lighting;
    let maps = light_shadow_maps(&frame.scene, lighting, frame.options.shadow());
    let projector = Projector { irradiance: cfg.projector.irradiance as f32, pattern, pinhole: Pinhole::of(&k_near), mount: ProjectorMount::Coaxial };
    let plan_near = frame.plan(&k_near)?;
    let plan_far = frame.plan(&k_far)?;
    let exposure = cfg.exposure as f32;
    let blur_px = |depth: &[f32], s: f64| -> Vec<f32> {
        depth
            .iter()
            .map(|&z| {
                let u = if z > 0.0 { f64::from(z) } else { f64::INFINITY };
                (cfg.blur_diameter_m(u, s) / cfg.pixel_pitch_m) as f32
            })
            .collect()
    };
    let shader = Shader::new(lighting, world_from_sensor, &maps, &frame.scene.materials, Some(projector)).with_textures(crate::shading::texture_frames(&frame.scene, world_from_sensor));
    // Blurs a shaded view with the blur-diameter map `blur` and adds the camera noise.
    let image = |g: &GBuffer, blur: &[f32], stream: &str| {
        let blurred = psf::defocus(&g.intensity, &g.depth, blur, g.width, g.height);
        let ideal = image_of(g.width, g.height, blurred.into_iter().map(|v| v * exposure).collect());
        camera_image(&ideal, &cfg.noise, frame.seed, stream)
    };
    let camera_near = Camera::new(name, k_near, *world_from_sensor)?;
    let keep = Keep { normal: true, material: false };
    let g = view::draw(&frame.scene, &plan_near, &camera_near, frame.options.raster(), Some(&shader), keep, frame.scratch, GBuffer::empty());
    let (blur_near, blur_far) = (blur_px(&g.depth, s_near), blur_px(&g.depth, s_far));
    let near = image(&g, &blur_near, &frame.stream("near"));
    let far = if cfg.telecentric {
        image(&g, &blur_far, &frame.stream("far"))
    } else {
        let camera_far = Camera::new(name, k_far, *world_from_sensor)?;
        let g_far = view::draw(&frame.scene, &plan_far, &camera_far, frame.options.raster(), Some(&shader), Keep { normal: false, material: false }, frame.scratch, GBuffer::empty());
        image(&g_far, &blur_px(&g_far.depth, s_far), &frame.stream("far"))
    };
    let (w, h) = (g.width, g.height);
    let (blur_near, blur_far) = (image_of(w, h, blur_near), image_of(w, h, blur_far));
    let (depth, instance, normal) = g.into_images();
    let ground_truth = GroundTruth { blur_diameter_px: Some([blur_near, blur_far]), ..GroundTruth::of_view(frame.snapshot, k_near, world_from_sensor, depth, instance, normal) };
    let images = DefocusImages { near, far, far_intrinsics: k_far, sensor_distance_near_m: s_near, sensor_distance_far_m: s_far };
    Ok((SensorOutput::Defocus(images), ground_truth))
}
