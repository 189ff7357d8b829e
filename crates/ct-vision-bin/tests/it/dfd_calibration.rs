//! The calibration procedure and its errors, on synthetic plate views (stripes of known
//! amplitude in each image), and the calibration file.

use ct_types::{GrayImage, Image};
use ct_vision_bin::BinVisionError;
use ct_vision_bin::dfd::{DfdCalibration, DfdConfig, PlateView, depth_from_defocus};

/// Vertical stripes `120 + a·cos(2πx/6)`, `w × h`.
fn stripes(w: usize, h: usize, a: f64) -> GrayImage {
    Image::from_fn(w, h, |x, _| {
        (120.0 + a * (std::f64::consts::TAU * x as f64 / 6.0).cos()).round() as u8
    })
}

/// A synthetic plate view: the near amplitude falls and the far one rises with distance.
fn view(d: f64) -> PlateView {
    let t = (d - 0.6) / 0.3;
    PlateView {
        near: stripes(96, 64, 60.0 - 40.0 * t),
        far: stripes(96, 64, 20.0 + 40.0 * t),
        distance_m: d,
    }
}

fn calibration() -> DfdCalibration {
    DfdCalibration::from_plates(&[0.6, 0.7, 0.8, 0.9].map(view), &DfdConfig::default())
        .expect("calibration")
}

#[test]
fn knots_follow_the_plates_and_depth_interpolates_between_them() {
    let cal = calibration();
    assert_eq!((cal.width, cal.height, cal.plates.len()), (96, 64, 4));
    assert!(
        cal.plates.windows(2).all(|p| p[1].ratio < p[0].ratio),
        "q falls with distance"
    );
    // A pair between two plates gets a depth between them, at every interior pixel.
    let v = view(0.75);
    let depth = depth_from_defocus(&v.near, &v.far, &cal, &DfdConfig::default()).expect("depth");
    let b = DfdConfig::default().border_px;
    for y in b..64 - b {
        for x in b..96 - b {
            let z = f64::from(*depth.depth_m.get(x, y));
            assert!(z > 0.7 && z < 0.8, "({x}, {y}): {z}");
            assert!(*depth.confidence.get(x, y) > 0.5);
        }
    }
    // Beyond the plates: no depth.
    let far_away = PlateView {
        near: stripes(96, 64, 5.0),
        far: stripes(96, 64, 70.0),
        distance_m: 0.0,
    };
    let depth = depth_from_defocus(&far_away.near, &far_away.far, &cal, &DfdConfig::default())
        .expect("depth");
    assert!(
        depth.depth_m.as_slice().iter().all(|&z| z == 0.0)
            && depth.confidence.as_slice().iter().all(|&c| c == 0.0)
    );
    // No stripes (a dark or shadowed surface): no depth.
    let flat = GrayImage::filled(96, 64, 30);
    let depth = depth_from_defocus(&flat, &flat, &cal, &DfdConfig::default()).expect("depth");
    assert!(depth.depth_m.as_slice().iter().all(|&z| z == 0.0));
}

#[test]
fn calibration_file_round_trips_and_bad_files_are_errors() {
    let cal = calibration();
    let json = cal.to_json();
    assert_eq!(DfdCalibration::from_json(&json).expect("parses"), cal);
    assert!(matches!(
        DfdCalibration::from_json("{ not json"),
        Err(BinVisionError::Calibration(_))
    ));
    let mut bad = cal.clone();
    bad.plates[2].ratio = bad.plates[0].ratio;
    assert!(
        matches!(DfdCalibration::from_json(&bad.to_json()), Err(BinVisionError::Calibration(m)) if m.contains("monotonic"))
    );
    let mut one = cal.clone();
    one.plates.truncate(1);
    assert!(matches!(
        DfdCalibration::from_json(&one.to_json()),
        Err(BinVisionError::Calibration(_))
    ));
}

#[test]
fn bad_plate_views_are_errors() {
    let cfg = DfdConfig::default();
    let err =
        |views: &[PlateView]| DfdCalibration::from_plates(views, &cfg).expect_err("should fail");
    assert!(matches!(err(&[view(0.7)]), BinVisionError::Calibration(m) if m.contains("2 or more")));
    // The same ratio twice: not monotonic.
    let mut twin = view(0.8);
    twin.distance_m = 0.85;
    assert!(
        matches!(err(&[view(0.7), view(0.8), twin]), BinVisionError::Calibration(m) if m.contains("monotonic"))
    );
    // Ratios that rise again (plates past a focal plane).
    let mut back = view(0.7);
    back.distance_m = 0.95;
    assert!(
        matches!(err(&[view(0.7), view(0.8), back]), BinVisionError::Calibration(m) if m.contains("monotonic"))
    );
    let mut dup = view(0.8);
    dup.distance_m = 0.7;
    assert!(
        matches!(err(&[view(0.7), dup]), BinVisionError::Calibration(m) if m.contains("distinct"))
    );
    let mut nan = view(0.8);
    nan.distance_m = f64::NAN;
    assert!(matches!(
        err(&[view(0.7), nan]),
        BinVisionError::Calibration(_)
    ));
    let mut small = view(0.8);
    small.near = stripes(90, 64, 30.0);
    small.far = stripes(90, 64, 30.0);
    assert!(matches!(
        err(&[view(0.7), small]),
        BinVisionError::SizeMismatch { .. }
    ));
    let mut odd = view(0.8);
    odd.far = stripes(96, 60, 30.0);
    assert!(matches!(
        err(&[view(0.7), odd]),
        BinVisionError::SizeMismatch { .. }
    ));
    let empty = PlateView {
        near: GrayImage::filled(0, 0, 0),
        far: GrayImage::filled(0, 0, 0),
        distance_m: 0.8,
    };
    assert!(matches!(
        err(&[view(0.7), empty]),
        BinVisionError::EmptyImage { .. }
    ));
    // A plate without the projector: no stripes to measure.
    let dark = PlateView {
        near: GrayImage::filled(96, 64, 80),
        far: GrayImage::filled(96, 64, 80),
        distance_m: 0.8,
    };
    assert!(
        matches!(err(&[view(0.7), dark]), BinVisionError::Calibration(m) if m.contains("stripes"))
    );
    // Images smaller than the operator's window.
    let tiny = |d| PlateView {
        near: stripes(8, 8, 30.0),
        far: stripes(8, 8, 30.0),
        distance_m: d,
    };
    assert!(matches!(
        err(&[tiny(0.7), tiny(0.8)]),
        BinVisionError::ImageTooSmall { .. }
    ));
}

#[test]
fn bad_captures_and_configs_are_errors() {
    let cal = calibration();
    let cfg = DfdConfig::default();
    let v = view(0.75);
    let other = stripes(100, 64, 30.0);
    assert!(matches!(
        depth_from_defocus(&other, &other, &cal, &cfg),
        Err(BinVisionError::SizeMismatch {
            expected_from: "the calibration",
            ..
        })
    ));
    assert!(matches!(
        depth_from_defocus(&v.near, &other, &cal, &cfg),
        Err(BinVisionError::SizeMismatch { .. })
    ));
    let empty = GrayImage::filled(0, 5, 0);
    assert!(matches!(
        depth_from_defocus(&empty, &empty, &cal, &cfg),
        Err(BinVisionError::EmptyImage { .. })
    ));
    // The operator must be the calibration's.
    let wider = DfdConfig {
        window_periods: 3,
        ..cfg.clone()
    };
    assert!(
        matches!(depth_from_defocus(&v.near, &v.far, &cal, &wider), Err(BinVisionError::Calibration(m)) if m.contains("operator"))
    );
    for bad in [
        DfdConfig {
            stripe_period_px: 2.0,
            ..cfg.clone()
        },
        DfdConfig {
            stripe_period_px: f64::NAN,
            ..cfg.clone()
        },
        DfdConfig {
            window_periods: 0,
            ..cfg.clone()
        },
        DfdConfig {
            window_along_px: 400,
            ..cfg.clone()
        },
        DfdConfig {
            min_amplitude: -1.0,
            ..cfg.clone()
        },
        DfdConfig {
            full_amplitude: 2.0,
            ..cfg.clone()
        },
        DfdConfig {
            max_saturated_fraction: 1.5,
            ..cfg.clone()
        },
    ] {
        assert!(
            matches!(
                depth_from_defocus(&v.near, &v.far, &cal, &bad),
                Err(BinVisionError::Config { .. })
            ),
            "{bad:?}"
        );
    }
    // A calibration edited into nonsense is refused too.
    let mut broken = cal.clone();
    broken.plates[1].distance_m = -0.7;
    assert!(matches!(
        depth_from_defocus(&v.near, &v.far, &broken, &cfg),
        Err(BinVisionError::Calibration(_))
    ));
}
