//! Bad input, empty frames, JSON and determinism on rendered frames.

use ct_types::{Image, PartKind};
use ct_vision_tof::pipeline::{TofPipelineConfig, TofScene, perceive};
use ct_vision_tof::{TofCalibration, TofFrame, TofVisionError};

use super::scene::*;

fn frame() -> (TofFrame, TofCalibration) {
    let c = cell(
        &[
            Object {
                kind: PartKind::Cylinder,
                xy: [0.55, 0.0],
                yaw: 0.0,
            },
            Object {
                kind: PartKind::Cup,
                xy: [0.55, 0.15],
                yaw: 0.0,
            },
        ],
        None,
        None,
    );
    let (f, calib, _) = render(&c, 9);
    (f, calib)
}

#[test]
fn an_empty_or_saturated_frame_is_a_scene_with_nothing() {
    let (f, calib) = frame();
    let (w, h) = (f.distance.width(), f.distance.height());
    let cfg = TofPipelineConfig::meka_conveyor();
    for amplitude in [0.0f32, 40.0] {
        let empty = TofFrame {
            distance: Image::filled(w, h, 0.0),
            amplitude: Image::filled(w, h, amplitude),
            confidence: Image::filled(w, h, 0.0),
        };
        let scene = perceive(&empty, &calib, None, &cfg).expect("not an error");
        assert_eq!(scene.cloud.measured_pixels, 0);
        assert!(scene.belt.is_none() && scene.target.is_none() && scene.regions.is_empty());
    }
}

#[test]
fn wrong_sizes_non_finite_values_and_bad_calibrations_are_errors() {
    let (f, calib) = frame();
    let cfg = TofPipelineConfig::meka_conveyor();
    let mut small = f.clone();
    small.confidence = Image::filled(88, 72, 1.0);
    assert!(matches!(
        perceive(&small, &calib, None, &cfg),
        Err(TofVisionError::SizeMismatch {
            what: "confidence",
            ..
        })
    ));
    let mut nan = f.clone();
    nan.distance.set(10, 20, f32::NAN);
    let e = perceive(&nan, &calib, None, &cfg).expect_err("nan");
    assert!(e.to_string().contains("(10, 20)"), "{e}");
    let mut short = calib;
    short.ambiguity_range_m = 0.5;
    assert!(
        perceive(&f, &short, None, &cfg)
            .expect_err("range")
            .to_string()
            .contains("does not cover")
    );
    assert!(matches!(
        TofCalibration::from_json("{\"intrinsics\": {}}"),
        Err(TofVisionError::Json { .. })
    ));
    let mut bad_cfg = cfg;
    bad_cfg.max_range_m = -1.0;
    assert!(matches!(
        perceive(&f, &calib, None, &bad_cfg),
        Err(TofVisionError::Config {
            field: "max_range_m",
            ..
        })
    ));
}

#[test]
fn scenes_are_deterministic_on_any_thread_count_and_round_trip_through_json() {
    let (f, calib) = frame();
    let mut cfg = TofPipelineConfig::meka_conveyor();
    cfg.always_segment = true;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| perceive(&f, &calib, None, &cfg).expect("perceive"))
    };
    let one = run(1);
    let three = run(3);
    assert_eq!(one.to_json(), three.to_json());
    assert!(one.target.is_some() && !one.regions.is_empty());
    assert_eq!(TofScene::from_json(&one.to_json()).expect("parses"), one);
}
