use super::*;
use crate::plane::{PlaneConfig, align_region};
use crate::synth::{self, SynthOptions, polygon_mask};
use crate::testutil::{camera, outline, part_pose, region_of_face, thickness};
use ct_types::na::Rotation3;
use ct_types::{PartKind, Vec3};

const S: f64 = 0.5e-3;
const CELLS: usize = 192;

fn rect(w: f64, h: f64) -> Vec<[f64; 2]> {
    vec![[-w / 2.0, -h / 2.0], [w / 2.0, -h / 2.0], [w / 2.0, h / 2.0], [-w / 2.0, h / 2.0]]
}

fn views_of(poly: &[[f64; 2]]) -> Vec<TrainingView> {
    (0..24)
        .map(|k| f64::to_radians(15.0 * k as f64))
        .map(|a| TrainingView { mask: polygon_mask(poly, a, CELLS, S), metres_per_cell: S, angle_rad: a })
        .collect()
}

/// `(name, outline, symmetry order)` of the faces tested.
fn faces() -> Vec<(&'static str, Vec<[f64; 2]>, u32)> {
    vec![
        ("square", outline(PartKind::SquarePrism), 4),
        ("triangle", outline(PartKind::TrianglePrism), 3),
        ("cross", outline(PartKind::CrossPrism), 4),
        ("star", outline(PartKind::StarPrism), 5),
        ("cube face", outline(PartKind::Cube), 4),
        ("side 50x20", rect(0.05, 0.02), 2),
    ]
}

#[test]
fn symmetry_is_detected_from_the_training_views() {
    for (name, poly, order) in faces() {
        let e = Eigenspace::train("part", name, &views_of(&poly), &EigenspaceConfig::default()).expect("train");
        assert_eq!(e.symmetry_order(), order, "{name}");
    }
    // An L shape has no rotational symmetry.
    let l = vec![[-0.02, -0.02], [0.02, -0.02], [0.02, -0.005], [-0.005, -0.005], [-0.005, 0.02], [-0.02, 0.02]];
    let e = Eigenspace::train("part", "l", &views_of(&l), &EigenspaceConfig::default()).expect("train");
    assert_eq!(e.symmetry_order(), 1);
    // A given order is used as given.
    let e = Eigenspace::train(
        "part",
        "sq",
        &views_of(&outline(PartKind::SquarePrism)),
        &EigenspaceConfig { symmetry: Symmetry::Order(2), ..EigenspaceConfig::default() },
    )
    .expect("train");
    assert_eq!(e.symmetry_order(), 2);
    assert_eq!(e.samples().len(), 24 * 31);
}

#[test]
fn rotated_masks_are_estimated_within_two_degrees() {
    let tests = [3.7, 22.2, 47.9, 98.6, 131.3, 181.3, 226.1, 266.6, 300.1, 351.4];
    let mut line = String::new();
    for (name, poly, _) in faces() {
        let e = Eigenspace::train("part", name, &views_of(&poly), &EigenspaceConfig::default()).expect("train");
        let mut errs = Vec::new();
        for deg in tests {
            let a = f64::to_radians(deg);
            let est = e.estimate(&polygon_mask(&poly, a, CELLS, S), S).expect("estimate");
            assert!(est.angle_rad >= 0.0 && est.angle_rad < TAU / f64::from(e.symmetry_order()) + 1e-12);
            errs.push(angle_difference_rad(est.angle_rad, a, e.symmetry_order()).to_degrees());
        }
        let (mean, max) = (errs.iter().sum::<f64>() / errs.len() as f64, errs.iter().cloned().fold(0.0, f64::max));
        line.push_str(&format!(" {name}: mean {mean:.2}°, max {max:.2}°;"));
        assert!(max < 2.0, "{name}: errors {errs:?}");
    }
    println!("MEASURE z-rotation of flat masks (24 views, 30 interpolated):{line}");
}

/// The full pose error of a top face estimated from its aligned mask: the rotation angle
/// between the estimated and the true `camera_from_face`, the smallest over the face's
/// symmetric equivalents.
fn pose_error_deg(estimated: &ct_types::Iso3, truth: &ct_types::Iso3, order: u32) -> f64 {
    (0..order)
        .map(|k| {
            let sym = ct_types::UnitQuat::from_axis_angle(&Vec3::z_axis(), TAU * f64::from(k) / f64::from(order));
            estimated.rotation.angle_to(&(truth.rotation * sym)).to_degrees()
        })
        .fold(f64::MAX, f64::min)
}

#[test]
fn z_rotation_of_tilted_parts_after_alignment() {
    // Training: the part lying flat under the camera at 24 angles, through the same
    // alignment as the scene (the cell renders these views on a dark table).
    let k = camera();
    let plane = PlaneConfig::default();
    let train_options = SynthOptions::default();
    let mut report = String::new();
    for kind in [PartKind::SquarePrism, PartKind::StarPrism, PartKind::TrianglePrism] {
        let views: Vec<TrainingView> = (0..24)
            .map(|i| {
                let a = f64::to_radians(15.0 * i as f64);
                let faces = synth::prism_faces(&outline(kind), thickness(kind), &part_pose([0.0, 0.0, 0.84], 0.0, 0.0, a), 1);
                let cap = synth::render(&k, &faces, &train_options);
                let region = region_of_face(&cap, 1).expect("region");
                let s = align_region(&cap.depth, &cap.regions, &region, &k, &plane).expect("aligned");
                TrainingView { mask: s.mask, metres_per_cell: s.metres_per_cell, angle_rad: a }
            })
            .collect();
        let e = Eigenspace::train(kind.name(), "top", &views, &EigenspaceConfig::default()).expect("train");
        // Scene: tilted by (ax, ay) of the given magnitude in several directions, 2 mm depth
        // noise, depth smoothed over 5×5 pixels, on the bin floor.
        let options = SynthOptions { depth_noise_m: 0.002, depth_blur_px: 2, edge_band: true, seed: 21 };
        for tilt_deg in [0.0, 10.0, 25.0, 35.0, 45.0] {
            let mut errs = Vec::new();
            for (j, dir_deg) in [0.0f64, 135.0, 250.0].iter().enumerate() {
                let t = f64::to_radians(tilt_deg);
                let (ax, ay) = (t * dir_deg.to_radians().cos(), t * dir_deg.to_radians().sin());
                let theta = f64::to_radians(17.0 + 41.0 * j as f64);
                let truth = part_pose([0.03 * j as f64 - 0.06, 0.02, 0.80], ax, ay, theta);
                let mut faces = vec![synth::floor_face(0.86, 1.0, 100)];
                faces.extend(synth::prism_faces(&outline(kind), thickness(kind), &truth, 1));
                let cap = synth::render(&k, &faces, &SynthOptions { seed: options.seed + j as u64, ..options });
                let region = region_of_face(&cap, 1).expect("region");
                let s = align_region(&cap.depth, &cap.regions, &region, &k, &plane).expect("aligned");
                let est = e.estimate(&s.mask, s.metres_per_cell).expect("estimate");
                let pose = s.camera_from_face(est.angle_rad);
                errs.push(pose_error_deg(&pose, &truth, e.symmetry_order()));
            }
            let (mean, max) = (errs.iter().sum::<f64>() / errs.len() as f64, errs.iter().cloned().fold(0.0, f64::max));
            report.push_str(&format!(" {} tilt {tilt_deg:.0}°: mean {mean:.2}° max {max:.2}°;", kind.name()));
            if tilt_deg <= 25.0 {
                // The paper: 2.1° for tilts below 25°.
                assert!(mean <= 2.1 && max <= 4.0, "{} tilt {tilt_deg}°: rotation errors {errs:?}", kind.name());
            }
        }
    }
    println!("MEASURE full rotation error (z-rotation by PCA after alignment) vs tilt:{report}");
}

#[test]
fn json_round_trip_and_validation() {
    let e =
        Eigenspace::train("square_prism", "top", &views_of(&outline(PartKind::SquarePrism)), &EigenspaceConfig::default()).expect("train");
    let json = e.to_json();
    let back = Eigenspace::from_json(&json).expect("round trip");
    let mask = polygon_mask(&outline(PartKind::SquarePrism), 0.4, CELLS, S);
    let (a, b) = (e.estimate(&mask, S).expect("estimate"), back.estimate(&mask, S).expect("estimate"));
    assert!((a.angle_rad - b.angle_rad).abs() < 1e-9 && (a.distance - b.distance).abs() < 1e-6, "{a:?} vs {b:?}");
    assert!(matches!(Eigenspace::from_json("[1, 2"), Err(BinVisionError::Json { .. })));
    let tamper = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
        f(&mut v);
        Eigenspace::from_json(&v.to_string())
    };
    assert!(tamper(&|v| v["format"] = serde_json::json!(2)).is_err());
    assert!(tamper(&|v| v["mean"].as_array_mut().expect("mean").truncate(10)).is_err());
    assert!(tamper(&|v| v["basis"][0][5] = serde_json::json!(3.0)).is_err(), "not orthonormal");
    assert!(tamper(&|v| v["eigenvalues"][0] = serde_json::json!(-1.0)).is_err());
    assert!(tamper(&|v| v["samples"][3]["angle_rad"] = serde_json::json!(7.0)).is_err());
    assert!(tamper(&|v| v["samples"][3]["projection"] = serde_json::json!([1.0])).is_err());
    assert!(tamper(&|v| v["symmetry_order"] = serde_json::json!(0)).is_err());
    assert!(tamper(&|v| v["class"] = serde_json::json!("")).is_err());
}

#[test]
fn bad_training_sets_are_refused() {
    let poly = outline(PartKind::CrossPrism);
    let views = views_of(&poly);
    let config = EigenspaceConfig::default();
    assert!(Eigenspace::train("c", "top", &views[..2], &config).is_err(), "two views");
    let mut dup = views.clone();
    dup[3].angle_rad = dup[2].angle_rad;
    assert!(Eigenspace::train("c", "top", &dup, &config).is_err(), "duplicate angle");
    assert!(Eigenspace::train("c", "top", &views[..12], &config).is_err(), "half a turn only");
    let mut nan = views.clone();
    nan[0].angle_rad = f64::NAN;
    assert!(Eigenspace::train("c", "top", &nan, &config).is_err());
    let same: Vec<TrainingView> = views.iter().map(|v| TrainingView { mask: views[0].mask.clone(), ..v.clone() }).collect();
    assert!(Eigenspace::train("c", "top", &same, &config).is_err(), "no variance");
    assert!(Eigenspace::train("", "top", &views, &config).is_err());
    assert!(Eigenspace::train("c", "top", &views, &EigenspaceConfig { components: 0, ..config.clone() }).is_err());
    let mut empty = views.clone();
    empty[5].mask = Image::filled(0, 0, false);
    assert!(Eigenspace::train("c", "top", &empty, &config).is_err());
    let e = Eigenspace::train("c", "top", &views, &config).expect("train");
    assert!(e.estimate(&views[0].mask, f64::NAN).is_err());
    assert!(e.estimate(&Image::filled(0, 3, false), S).is_err());
    // Views need not come in order.
    let mut shuffled = views.clone();
    shuffled.reverse();
    let f = Eigenspace::train("c", "top", &shuffled, &config).expect("train");
    let m = polygon_mask(&poly, 0.3, CELLS, S);
    assert_eq!(e.estimate(&m, S).expect("a"), f.estimate(&m, S).expect("b"));
    let _ = Rotation3::<f64>::identity();
}
