//! Shared fixtures: the cell's sensor, plate and plane scenes, calibrations made once.

use std::sync::{Arc, OnceLock};

use ct_render::fixtures::{self, SceneBuilder};
use ct_render::{Renderer, SensorFrame, SensorOutput};
use ct_types::na::Translation3;
use ct_types::sensor::StripeProjector;
use ct_types::{
    BodyClass, DefocusConfig, GrayImage, Image, Iso3, Material, SceneSnapshot, SensorModel, Shape,
    UnitQuat, Visual,
};
use ct_vision_bin::DepthMap;
use ct_vision_bin::dfd::{DfdCalibration, DfdConfig, PlateView};

/// Ambient light of the bin cell (`worlds/bin_picking.toml`, `[lighting]`).
pub const AMBIENT: f64 = 0.25;

/// The bin cell's DFD sensor (`worlds/bin_picking.toml`, `[sensors.defocus]`) with the
/// given exposure (the world's is 200).
pub fn sensor(exposure: f64) -> DefocusConfig {
    DefocusConfig {
        width: 640,
        height: 480,
        pixel_pitch_m: 9.9e-6,
        focal_length_m: 0.012,
        aperture_m: 0.010,
        focus_near_m: 0.70,
        focus_far_m: 0.95,
        telecentric: true,
        exposure,
        projector: StripeProjector {
            period_px: 6.0,
            duty: 0.5,
            irradiance: 1.0,
            horizontal: false,
        },
        ..DefocusConfig::default()
    }
}

/// The world's exposure.
pub const CELL_EXPOSURE: f64 = 200.0;
/// The exposure that keeps white parts below full scale over the whole heap.
pub const SAFE_EXPOSURE: f64 = 120.0;

/// Renders `snapshot` (sensor `"dfd"`) with the cell's sensor at `exposure`.
pub fn render(
    snapshot: &SceneSnapshot,
    exposure: f64,
    seed: u64,
) -> (GrayImage, GrayImage, SensorFrame) {
    let frame = Renderer::new()
        .render_sensor(
            snapshot,
            &fixtures::sensor("dfd", SensorModel::Defocus(sensor(exposure))),
            seed,
            0,
        )
        .expect("render");
    let SensorOutput::Defocus(d) = &frame.output else {
        panic!("defocus output")
    };
    (d.near.clone(), d.far.clone(), frame)
}

/// A frontal plate filling the view at `distance_m` (camera at the origin looking along
/// `+z`).
pub fn plate(distance_m: f64, albedo: f64) -> SceneSnapshot {
    fixtures::plane_facing_camera(distance_m, albedo)
        .ambient(AMBIENT)
        .sensor("dfd", Iso3::identity())
        .build()
}

/// A plane through `(0, 0, distance_m)` tilted by `tilt_deg` about the camera's `x` axis.
pub fn tilted(distance_m: f64, tilt_deg: f64, albedo: f64) -> SceneSnapshot {
    let mut b = SceneBuilder::new().ambient(AMBIENT);
    let pose = Iso3::from_parts(
        Translation3::new(0.0, 0.0, distance_m),
        UnitQuat::from_euler_angles(tilt_deg.to_radians(), 0.0, 0.0),
    );
    let visuals = Arc::new(vec![Visual {
        body_from_shape: Iso3::translation(0.0, 0.0, 0.005),
        shape: Shape::Cuboid {
            half_extents: [0.6, 0.6, 0.005],
        },
        material: Material::matte(albedo),
    }]);
    b.add_body(
        "plane",
        BodyClass::Fixture {
            fixture: "plane".into(),
        },
        pose,
        visuals,
    );
    b.sensor("dfd", Iso3::identity()).build()
}

/// The calibration procedure the cell follows: a mid-grey plate (albedo 0.4) at
/// `from_m, from_m + step, … ≤ to_m`.
pub fn calibrate(exposure: f64, from_m: f64, to_m: f64, step_m: f64) -> DfdCalibration {
    let n = ((to_m - from_m) / step_m).round() as u64 + 1;
    let views: Vec<PlateView> = (0..n)
        .map(|k| {
            let distance_m = from_m + step_m * k as f64;
            let (near, far, _) = render(&plate(distance_m, 0.4), exposure, 1000 + k);
            PlateView {
                near,
                far,
                distance_m,
            }
        })
        .collect();
    DfdCalibration::from_plates(&views, &DfdConfig::default()).expect("calibration")
}

/// The calibration at the safe exposure: plates 0.64–0.90 m every centimetre.
pub fn safe_calibration() -> &'static DfdCalibration {
    static C: OnceLock<DfdCalibration> = OnceLock::new();
    C.get_or_init(|| calibrate(SAFE_EXPOSURE, 0.64, 0.90, 0.01))
}

/// The calibration at the world's exposure, around the bin floor: 0.78–0.90 m.
pub fn cell_calibration() -> &'static DfdCalibration {
    static C: OnceLock<DfdCalibration> = OnceLock::new();
    C.get_or_init(|| calibrate(CELL_EXPOSURE, 0.78, 0.90, 0.01))
}

/// Relative depth errors `(z − truth)/truth` over the pixels of `mask` that have a depth,
/// and how many of them have none.
pub fn errors(
    depth: &DepthMap,
    truth: &Image<f32>,
    mask: impl Fn(usize, usize) -> bool,
) -> (Vec<f64>, usize) {
    let (w, h) = (truth.width(), truth.height());
    let (mut e, mut missing) = (Vec::new(), 0);
    for y in 0..h {
        for x in 0..w {
            if !mask(x, y) {
                continue;
            }
            let (z, t) = (
                f64::from(*depth.depth_m.get(x, y)),
                f64::from(*truth.get(x, y)),
            );
            if z == 0.0 {
                missing += 1;
            } else {
                e.push((z - t) / t);
            }
        }
    }
    (e, missing)
}

/// `(mean, rms, max |e|)` in percent.
pub fn summary(e: &[f64]) -> (f64, f64, f64) {
    let n = e.len().max(1) as f64;
    let mean = e.iter().sum::<f64>() / n;
    let rms = (e.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    let max = e.iter().fold(0f64, |a, v| a.max(v.abs()));
    (100.0 * mean, 100.0 * rms, 100.0 * max)
}

/// Inside the image by more than the DFD's border.
pub fn interior(x: usize, y: usize) -> bool {
    let b = DfdConfig::default().border_px;
    x >= b && y >= b && x + b < 640 && y + b < 480
}
