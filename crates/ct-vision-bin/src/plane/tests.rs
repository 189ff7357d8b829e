use super::*;
use crate::synth::{self, SplitMix64, SynthOptions};
use crate::testutil::{camera, outline, part_pose, region_of_face, thickness};
use ct_types::PartKind;

fn grid_points(plane: Plane, n: usize) -> Vec<Point3> {
    let mut pts = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (-0.03 + 0.06 * i as f64 / n as f64, -0.02 + 0.05 * j as f64 / n as f64);
            pts.push(Point3::new(x, y, plane.z_at(x, y)));
        }
    }
    pts
}

#[test]
fn fit_recovers_an_exact_plane() {
    let truth = Plane { a1: 0.3, a2: -0.45, a3: 0.8 };
    let fit = fit_plane(&grid_points(truth, 20), &PlaneConfig::default()).expect("fit");
    assert!(
        (fit.plane.a1 - truth.a1).abs() < 1e-9 && (fit.plane.a2 - truth.a2).abs() < 1e-9 && (fit.plane.a3 - truth.a3).abs() < 1e-9,
        "{:?}",
        fit.plane
    );
    assert_eq!(fit.inliers, 400);
    assert!(fit.rms_residual_m < 1e-9);
}

#[test]
fn robust_refit_drops_points_of_a_neighbouring_surface() {
    // 80 % of the points on the surface with 1 mm noise, 20 % (one side) 25 mm nearer: the
    // depth of a part lying next to it, mixed in at the boundary.
    let truth = Plane { a1: 0.2, a2: 0.1, a3: 0.8 };
    let mut rng = SplitMix64(3);
    let pts: Vec<Point3> = grid_points(truth, 30)
        .into_iter()
        .map(|p| {
            let lift = if p.x > 0.018 { -0.025 } else { 0.0 };
            Point3::new(p.x, p.y, p.z + lift + 0.001 * rng.normal())
        })
        .collect();
    let robust = fit_plane(&pts, &PlaneConfig::default()).expect("robust fit");
    let plain = fit_plane(&pts, &PlaneConfig { robust_rounds: 0, ..PlaneConfig::default() }).expect("plain fit");
    let slope_err = |p: &Plane| (p.a1 - truth.a1).hypot(p.a2 - truth.a2);
    println!(
        "MEASURE robust plane: slope error {:.2e} (plain least squares {:.2e}), inliers {}/{}",
        slope_err(&robust.plane),
        slope_err(&plain.plane),
        robust.inliers,
        robust.points
    );
    assert!(slope_err(&robust.plane) < 0.005, "robust slope error {}", slope_err(&robust.plane));
    assert!(slope_err(&plain.plane) > 0.05, "the outliers should spoil a plain fit (slope error {})", slope_err(&plain.plane));
    assert!(robust.inliers < robust.points && robust.rms_residual_m < 0.0015);
}

#[test]
fn degenerate_point_sets_are_errors() {
    let config = PlaneConfig::default();
    let line: Vec<Point3> = (0..50).map(|i| Point3::new(0.001 * i as f64, 0.002 * i as f64, 0.8)).collect();
    assert!(matches!(fit_plane(&line, &config), Err(BinVisionError::Surface { .. })));
    assert!(matches!(fit_plane(&line[..5], &config), Err(BinVisionError::Surface { .. })));
    let mut nan = grid_points(Plane { a1: 0.0, a2: 0.0, a3: 0.8 }, 10);
    nan[7].z = f64::NAN;
    let err = fit_plane(&nan, &config).expect_err("NaN point");
    assert!(err.to_string().contains("point 7"), "{err}");
    assert!(fit_plane(&line, &PlaneConfig { min_points: 1, ..config.clone() }).is_err());
}

#[test]
fn alignment_angles_undo_the_tilt() {
    for (ax, ay) in [(0.0, 0.0), (0.3, 0.0), (0.0, -0.4), (0.5, 0.35), (-0.7, 0.2)] {
        let n =
            Rotation3::from_axis_angle(&Vec3::x_axis(), -ax) * Rotation3::from_axis_angle(&Vec3::y_axis(), -ay) * Vec3::new(0.0, 0.0, -1.0);
        let plane = Plane { a1: -n.x / n.z, a2: -n.y / n.z, a3: 0.8 };
        let (gx, gy) = plane.alignment_angles();
        assert!((gx - ax).abs() < 1e-12 && (gy - ay).abs() < 1e-12, "({ax}, {ay}) -> ({gx}, {gy})");
        let aligned = alignment_rotation(gx, gy) * plane.normal();
        assert!((aligned - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }
}

/// Aligns the top face of a square prism posed with `(ax, ay, theta)`.
fn aligned_square(ax: f64, ay: f64, theta: f64, options: &SynthOptions, config: &PlaneConfig) -> AlignedSurface {
    let k = camera();
    let mut faces = vec![synth::floor_face(0.86, 1.0, 100)];
    faces.extend(synth::prism_faces(
        &outline(PartKind::SquarePrism),
        thickness(PartKind::SquarePrism),
        &part_pose([0.01, -0.02, 0.8], ax, ay, theta),
        1,
    ));
    let cap = synth::render(&k, &faces, options);
    let region = region_of_face(&cap, 1).expect("top face region");
    align_region(&cap.depth, &cap.regions, &region, &k, config).expect("aligned")
}

fn mask_area_m2(s: &AlignedSurface) -> f64 {
    s.mask.as_slice().iter().filter(|&&b| b).count() as f64 * s.metres_per_cell.powi(2)
}

#[test]
fn a_tilted_square_is_recovered_with_its_metric_size_and_tilt() {
    // Noise-free depth, no edge band: the geometry alone.
    let options = SynthOptions { edge_band: false, ..SynthOptions::default() };
    let config = PlaneConfig::default();
    for (ax_deg, ay_deg, theta_deg) in [(0.0, 0.0, 0.0), (20.0, 0.0, 10.0), (0.0, -30.0, 40.0), (35.0, 25.0, 70.0), (-50.0, 10.0, 5.0)] {
        let (ax, ay) = (f64::to_radians(ax_deg), f64::to_radians(ay_deg));
        let s = aligned_square(ax, ay, f64::to_radians(theta_deg), &options, &config);
        let area = mask_area_m2(&s);
        assert!(
            (s.ax_rad - ax).abs() < 1e-3 && (s.ay_rad - ay).abs() < 1e-3,
            "tilt ({ax_deg}, {ay_deg}): got ({:.3}°, {:.3}°)",
            s.ax_rad.to_degrees(),
            s.ay_rad.to_degrees()
        );
        assert!((area / 0.0025 - 1.0).abs() < 0.02, "tilt ({ax_deg}, {ay_deg}): area {:.1} mm² instead of 2500", area * 1e6);
        // The mask is the square rotated by theta: its aligned extent is the rotated square's.
        let t = f64::to_radians(theta_deg);
        let half_extent = 0.025 * (t.cos().abs() + t.sin().abs());
        let got = (s.extent_m[2] - s.extent_m[0]) / 2.0;
        assert!((got - half_extent).abs() < 2e-3, "tilt ({ax_deg}, {ay_deg}): half extent {got} instead of {half_extent}");
        assert!(!s.clipped);
        // The centroid is the square's centre.
        let centre = part_pose([0.01, -0.02, 0.8], ax, ay, t) * Point3::origin();
        assert!((Point3::from(s.centroid_in_camera) - centre).norm() < 5e-4, "centroid {:?} vs {centre}", s.centroid_in_camera);
    }
}

#[test]
fn alignment_accuracy_versus_tilt_with_noisy_depth() {
    // The paper's Fig. 6 for A_x: error of the recovered A_x against the tilt, with 2 mm depth
    // noise and depth smoothed over 5×5 pixels (mixing across the face's boundary).
    let options = SynthOptions { depth_noise_m: 0.002, depth_blur_px: 2, edge_band: true, seed: 11 };
    let config = PlaneConfig::default();
    let mut worst: f64 = 0.0;
    let mut table = String::new();
    for ax_deg in [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0] {
        let mut errs = Vec::new();
        let mut area_err: f64 = 0.0;
        for (k, theta) in [0.1, 0.7, 1.3].iter().enumerate() {
            let ay = if k == 1 { 0.1 } else { -0.05 };
            let s =
                aligned_square(f64::to_radians(ax_deg), ay, *theta, &SynthOptions { seed: options.seed + k as u64, ..options }, &config);
            errs.push((s.ax_rad.to_degrees() - ax_deg).abs());
            area_err = area_err.max((mask_area_m2(&s) / 0.0025 - 1.0).abs());
        }
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        worst = worst.max(errs.iter().cloned().fold(0.0, f64::max));
        table.push_str(&format!(" {ax_deg:.0}°: {mean:.3}° (area {:.1} %);", area_err * 100.0));
        // A one-pixel edge band costs the face a column and a row of pixels: at most ~4 % of
        // its area at 0.8 m, more when tilted (fewer pixels per metre).
        assert!(area_err < 0.06, "A_x {ax_deg}°: area off by {:.1} %", area_err * 100.0);
    }
    println!("MEASURE alignment |A_x error| vs A_x (2 mm noise, 5x5 depth blur):{table}");
    assert!(worst < 1.0, "worst A_x error {worst}°");
}

#[test]
fn the_mask_is_centred_on_the_surface_centroid() {
    let s = aligned_square(0.4, -0.2, 0.5, &SynthOptions::default(), &PlaneConfig::default());
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for j in 0..s.mask.height() {
        for i in 0..s.mask.width() {
            if *s.mask.get(i, j) {
                sx += i as f64;
                sy += j as f64;
                n += 1.0;
            }
        }
    }
    let h = (s.mask.width() as f64 - 1.0) / 2.0;
    assert!((sx / n - h).abs() < 0.5 && (sy / n - h).abs() < 0.5, "mask centroid ({}, {}) vs centre {h}", sx / n, sy / n);
}

#[test]
fn bad_regions_and_sizes_are_errors() {
    let k = camera();
    let faces = synth::prism_faces(&outline(PartKind::SquarePrism), 0.02, &part_pose([0.0, 0.0, 0.8], 0.0, 0.0, 0.0), 1);
    let cap = synth::render(&k, &faces, &SynthOptions::default());
    let region = region_of_face(&cap, 1).expect("region");
    let config = PlaneConfig::default();
    // Wrong camera size.
    let small = CameraIntrinsics::ideal(320, 240, 600.0);
    assert!(matches!(align_region(&cap.depth, &cap.regions, &region, &small, &config), Err(BinVisionError::SizeMismatch { .. })));
    // A label that is not in the map.
    let ghost = Region { label: 77, ..region.clone() };
    assert!(matches!(align_region(&cap.depth, &cap.regions, &ghost, &k, &config), Err(BinVisionError::Surface { label: 77, .. })));
    // A bounding box outside the image.
    let outside = Region { bbox: [600, 400, 700, 500], ..region.clone() };
    assert!(align_region(&cap.depth, &cap.regions, &outside, &k, &config).is_err());
    // No confident depth.
    let mut blind = cap.depth.clone();
    blind.confidence = blind.confidence.map(|_| 0.0);
    assert!(matches!(align_region(&blind, &cap.regions, &region, &k, &config), Err(BinVisionError::Surface { .. })));
    // Bad configuration.
    assert!(matches!(
        align_region(&cap.depth, &cap.regions, &region, &k, &PlaneConfig { metres_per_cell: f64::NAN, ..config.clone() }),
        Err(BinVisionError::Config { .. })
    ));
    // Too steep.
    let steep = PlaneConfig { max_tilt_rad: 0.2, ..config };
    let faces = synth::prism_faces(&outline(PartKind::SquarePrism), 0.02, &part_pose([0.0, 0.0, 0.8], 0.5, 0.0, 0.0), 1);
    let cap = synth::render(&k, &faces, &SynthOptions::default());
    let region = region_of_face(&cap, 1).expect("region");
    let err = align_region(&cap.depth, &cap.regions, &region, &k, &steep).expect_err("steep");
    assert!(err.to_string().contains("tilted"), "{err}");
}
