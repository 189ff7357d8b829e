//! Depth accuracy of the DFD on flat plates and tilted planes: the acceptance
//! numbers (paper: 3.4 % relative accuracy at 86 cm; aim ≤ 1 %).

use ct_vision_bin::dfd::{DfdConfig, depth_from_defocus};

use crate::common::*;

#[test]
fn bright_plate_and_tilted_plane_at_the_bin_floor_with_the_cells_exposure() {
    let cal = cell_calibration();
    let cfg = DfdConfig::default();
    for (name, scene) in [
        ("frontal plate 0.86 m", plate(0.86, 0.78)),
        ("plane tilted 20° through 0.86 m", tilted(0.86, 20.0, 0.78)),
    ] {
        let (near, far, frame) = render(&scene, CELL_EXPOSURE, 11);
        let depth = depth_from_defocus(&near, &far, cal, &cfg).expect("depth");
        let truth = &frame.ground_truth.depth;
        // Pixels whose true depth the calibration covers.
        let (lo, hi) = cal.depth_range_m();
        let (e, missing) = errors(&depth, truth, |x, y| {
            interior(x, y) && (lo..=hi).contains(&f64::from(*truth.get(x, y)))
        });
        let (mean, rms, max) = summary(&e);
        println!(
            "ACCEPT dfd exposure 200, {name}, albedo 0.78: {} px, mean {mean:+.3} %, RMS {rms:.3} %, max {max:.3} % (aim ≤ 1 %), {missing} without depth",
            e.len()
        );
        assert!(max <= 1.0, "{name}: max error {max:.3} %");
        assert!(
            missing * 100 < e.len(),
            "{name}: {missing} pixels without depth"
        );
    }
}

#[test]
fn plates_between_the_calibration_distances_over_the_heap() {
    let cal = safe_calibration();
    let cfg = DfdConfig::default();
    let mut worst: f64 = 0.0;
    // Half-way between the centimetre plates, bright and dark.
    for (d, albedo) in [
        (0.645, 0.78),
        (0.665, 0.78),
        (0.705, 0.3),
        (0.745, 0.78),
        (0.785, 0.3),
        (0.825, 0.78),
        (0.855, 0.3),
        (0.86, 0.78),
        (0.885, 0.78),
    ] {
        let (near, far, frame) = render(&plate(d, albedo), SAFE_EXPOSURE, 21);
        let depth = depth_from_defocus(&near, &far, cal, &cfg).expect("depth");
        let (e, missing) = errors(&depth, &frame.ground_truth.depth, interior);
        let (mean, rms, max) = summary(&e);
        println!(
            "ACCEPT dfd exposure 120, frontal plate {d} m, albedo {albedo}: mean {mean:+.3} %, RMS {rms:.3} %, max {max:.3} %, {missing} without depth"
        );
        assert!(
            max <= 1.0 && missing == 0,
            "plate {d} m albedo {albedo}: max {max:.3} %, {missing} missing"
        );
        worst = worst.max(max);
    }
    println!("ACCEPT dfd exposure 120, frontal plates 0.645–0.885 m: worst max error {worst:.3} %");
}

#[test]
fn tilted_planes_over_the_heap() {
    let cal = safe_calibration();
    let cfg = DfdConfig::default();
    for (d, tilt, albedo) in [
        (0.76, 30.0, 0.78),
        (0.80, 25.0, 0.3),
        (0.72, 15.0, 0.78),
        (0.82, 40.0, 0.78),
    ] {
        let (near, far, frame) = render(&tilted(d, tilt, albedo), SAFE_EXPOSURE, 31);
        let depth = depth_from_defocus(&near, &far, cal, &cfg).expect("depth");
        let truth = &frame.ground_truth.depth;
        let (lo, hi) = cal.depth_range_m();
        let (e, missing) = errors(&depth, truth, |x, y| {
            interior(x, y) && (lo..=hi).contains(&f64::from(*truth.get(x, y)))
        });
        let (mean, rms, max) = summary(&e);
        let (zmin, zmax) = truth
            .as_slice()
            .iter()
            .fold((f32::MAX, 0f32), |(a, b), &z| (a.min(z), b.max(z)));
        println!(
            "ACCEPT dfd exposure 120, plane tilted {tilt}° through {d} m (z {zmin:.3}–{zmax:.3} m), albedo {albedo}: mean {mean:+.3} %, RMS {rms:.3} %, max {max:.3} %, {missing} without depth"
        );
        assert!(max <= 1.0, "tilt {tilt}° at {d} m: max {max:.3} %");
        assert!(
            missing * 200 < e.len(),
            "tilt {tilt}° at {d} m: {missing} without depth"
        );
    }
}

#[test]
fn saturated_white_surfaces_get_no_depth_rather_than_a_wrong_one() {
    // At the world's exposure a white plate at 0.70 m clips the bright stripes.
    let cal = cell_calibration();
    let mut cal = cal.clone();
    // A calibration that covers 0.70 m: the safe one's knots (same operator and size).
    cal.plates = safe_calibration().plates.clone();
    let (near, far, frame) = render(&plate(0.70, 0.78), CELL_EXPOSURE, 41);
    let saturated =
        near.as_slice().iter().filter(|&&v| v == 255).count() as f64 / near.as_slice().len() as f64;
    let depth = depth_from_defocus(&near, &far, &cal, &DfdConfig::default()).expect("depth");
    let (e, missing) = errors(&depth, &frame.ground_truth.depth, interior);
    println!(
        "ACCEPT dfd exposure 200, white plate 0.70 m: {:.0} % of near pixels at 255, {missing} px without depth, {} with",
        100.0 * saturated,
        e.len()
    );
    assert!(saturated > 0.2);
    assert!(e.len() * 100 < missing, "{} pixels got a depth", e.len());
    assert!(
        depth
            .confidence
            .as_slice()
            .iter()
            .zip(depth.depth_m.as_slice())
            .all(|(&c, &z)| (z == 0.0) == (c == 0.0))
    );
}

#[test]
fn a_global_curve_is_enough_no_stripe_phase_or_field_dependence() {
    // The mean error per stripe phase (column mod 6) and per 80 × 80 tile on a plate between
    // two knots: systematic differences would call for a per-phase or per-pixel calibration.
    let cal = safe_calibration();
    let (near, far, frame) = render(&plate(0.785, 0.6), SAFE_EXPOSURE, 51);
    let depth = depth_from_defocus(&near, &far, cal, &DfdConfig::default()).expect("depth");
    let truth = &frame.ground_truth.depth;
    let mut phase = [(0.0, 0usize); 6];
    let mut tiles = vec![(0.0, 0usize); 8 * 6];
    for y in 0..480 {
        for x in 0..640 {
            if !interior(x, y) {
                continue;
            }
            let e = (f64::from(*depth.depth_m.get(x, y)) - f64::from(*truth.get(x, y)))
                / f64::from(*truth.get(x, y));
            phase[x % 6].0 += e;
            phase[x % 6].1 += 1;
            tiles[(y / 80) * 8 + x / 80].0 += e;
            tiles[(y / 80) * 8 + x / 80].1 += 1;
        }
    }
    let mean = |v: &[(f64, usize)]| {
        v.iter()
            .map(|(s, n)| 100.0 * s / *n as f64)
            .collect::<Vec<_>>()
    };
    let (p, t) = (mean(&phase), mean(&tiles));
    let spread = |v: &[f64]| {
        v.iter().fold(f64::MIN, |a, &b| a.max(b)) - v.iter().fold(f64::MAX, |a, &b| a.min(b))
    };
    println!(
        "ACCEPT dfd calibration: mean error per stripe phase spread {:.3} %, per 80×80 tile spread {:.3} % (global curve)",
        spread(&p),
        spread(&t)
    );
    assert!(
        spread(&p) < 0.05 && spread(&t) < 0.1,
        "phase {p:?}, tiles {t:?}"
    );
}

#[test]
fn depth_does_not_depend_on_the_thread_count() {
    let cal = safe_calibration();
    let (near, far, _) = render(&tilted(0.78, 25.0, 0.6), SAFE_EXPOSURE, 61);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| depth_from_defocus(&near, &far, cal, &DfdConfig::default()).expect("depth"))
    };
    assert_eq!(run(1), run(3));
}
