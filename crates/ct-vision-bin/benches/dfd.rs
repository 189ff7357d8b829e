//! Depth from defocus of one 640 × 480 near/far pair rendered with the bin cell's sensor
//! (a plane tilted 25° about the image x axis, 0.74–0.88 m away).

use criterion::{Criterion, criterion_group, criterion_main};
use ct_render::fixtures::{self, SceneBuilder};
use ct_render::{Renderer, SensorOutput};
use ct_types::na::Translation3;
use ct_types::sensor::StripeProjector;
use ct_types::{
    BodyClass, DefocusConfig, GrayImage, Iso3, Material, SensorModel, Shape, UnitQuat, Visual,
};
use ct_vision_bin::dfd::{DfdCalibration, DfdConfig, PlateView, depth_from_defocus};

fn sensor() -> DefocusConfig {
    DefocusConfig {
        width: 640,
        height: 480,
        pixel_pitch_m: 9.9e-6,
        focal_length_m: 0.012,
        aperture_m: 0.010,
        focus_near_m: 0.70,
        focus_far_m: 0.95,
        telecentric: true,
        exposure: 120.0,
        projector: StripeProjector {
            period_px: 6.0,
            duty: 0.5,
            irradiance: 1.0,
            horizontal: false,
        },
        ..DefocusConfig::default()
    }
}

fn render(b: SceneBuilder) -> (GrayImage, GrayImage) {
    let snapshot = b.ambient(0.25).sensor("dfd", Iso3::identity()).build();
    let frame = Renderer::new()
        .render_sensor(
            &snapshot,
            &fixtures::sensor("dfd", SensorModel::Defocus(sensor())),
            1,
            0,
        )
        .expect("render");
    let SensorOutput::Defocus(d) = frame.output else {
        panic!("defocus output")
    };
    (d.near, d.far)
}

fn bench(c: &mut Criterion) {
    let cfg = DfdConfig::default();
    let views: Vec<PlateView> = (0..14)
        .map(|k| {
            let distance_m = 0.64 + 0.02 * f64::from(k);
            let (near, far) = render(fixtures::plane_facing_camera(distance_m, 0.4));
            PlateView {
                near,
                far,
                distance_m,
            }
        })
        .collect();
    let calibration = DfdCalibration::from_plates(&views, &cfg).expect("calibration");
    let mut b = SceneBuilder::new();
    let pose = Iso3::from_parts(
        Translation3::new(0.0, 0.0, 0.8),
        UnitQuat::from_euler_angles(25f64.to_radians(), 0.0, 0.0),
    );
    let visuals = std::sync::Arc::new(vec![Visual {
        body_from_shape: Iso3::identity(),
        shape: Shape::Cuboid {
            half_extents: [0.5, 0.5, 0.005],
        },
        material: Material::matte(0.6),
    }]);
    b.add_body(
        "plane",
        BodyClass::Fixture {
            fixture: "plane".into(),
        },
        pose,
        visuals,
    );
    let (near, far) = render(b);
    let threads = rayon::current_num_threads();
    c.bench_function(
        &format!("depth_from_defocus 640x480 ({threads} threads)"),
        |bench| {
            bench.iter(|| {
                depth_from_defocus(std::hint::black_box(&near), &far, &calibration, &cfg)
                    .expect("depth")
            })
        },
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(60).measurement_time(std::time::Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
