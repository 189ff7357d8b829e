//! The depth stage on rendered frames: belt plane and box, the cylinder and its centre,
//! look-alikes and partial occlusion.

use ct_types::PartKind;
use ct_vision_tof::pipeline::{TargetSource, TofPipelineConfig, perceive};

use super::scene::*;

fn objects_at(kinds: &[PartKind], seed: u64) -> Vec<Object> {
    use rand::RngExt;
    let mut rng = ct_types::stream_rng(seed, "test/objects");
    kinds
        .iter()
        .enumerate()
        .map(|(k, &kind)| Object {
            kind,
            xy: [
                BELT_X_M + rng.random_range(-0.06..0.06),
                -0.22 + 0.15 * k as f64 + rng.random_range(-0.03..0.03),
            ],
            yaw: rng.random_range(0.0..std::f64::consts::TAU),
        })
        .collect()
}

#[test]
fn the_belt_plane_and_its_box_are_found() {
    let c = cell(
        &objects_at(
            &[
                PartKind::Cylinder,
                PartKind::Block,
                PartKind::Bottle,
                PartKind::Cup,
            ],
            1,
        ),
        None,
        None,
    );
    let (f, calib, sf) = render(&c, 1);
    let scene = perceive(&f, &calib, None, &TofPipelineConfig::meka_conveyor()).expect("perceive");
    let belt = scene.belt.expect("the belt is found");
    // World up in the camera frame is the belt's normal.
    let up = sf
        .ground_truth
        .world_from_camera
        .inverse_transform_vector(&ct_types::Vec3::z());
    let n = belt.plane.normal;
    let angle = (n[0] * up.x + n[1] * up.y + n[2] * up.z)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    let on_top = in_camera(&sf, [BELT_X_M, 0.0, BELT_TOP_M]);
    let height = belt.plane.distance(on_top);
    println!(
        "ACCEPT belt normal {angle:.2}° from world up, belt top point {:.1} mm off the plane; box half extents {:?} m, {} surface and {} frame points",
        1e3 * height,
        belt.bbox
            .half_extents
            .map(|v| (v * 1000.0).round() / 1000.0),
        belt.surface_points,
        belt.frame_points
    );
    assert!(
        angle < 2.0 && height.abs() < 0.005,
        "plane {angle}°, {height} m"
    );
    let b = &belt.bbox;
    // The belt top across its width and along the visible length, the frame's rim beside it
    // and its front face below: all inside. 4 cm above the belt: outside.
    for y in [-0.25, 0.0, 0.25] {
        for x in [BELT_X_M - 0.14, BELT_X_M, BELT_X_M + 0.14] {
            assert!(
                b.contains(in_camera(&sf, [x, y, BELT_TOP_M]), 0.0),
                "belt top ({x}, {y}) is inside the box"
            );
            assert!(
                !b.contains(in_camera(&sf, [x, y, BELT_TOP_M + 0.04]), 0.0),
                "4 cm above ({x}, {y}) is free"
            );
        }
        assert!(
            b.contains(
                in_camera(&sf, [BELT_X_M - 0.165, y, BELT_TOP_M - 0.035]),
                0.0
            ),
            "the frame's rim at y = {y}"
        );
        assert!(
            b.contains(in_camera(&sf, [BELT_X_M - 0.17, y, BELT_TOP_M - 0.07]), 0.0),
            "the frame's front face at y = {y}"
        );
    }
    assert!(
        b.half_extents[1] > 0.15 && b.half_extents[1] < 0.21,
        "across the belt: {:?}",
        b.half_extents
    );
    assert!(
        b.half_extents[0] > 0.25,
        "along the visible belt: {:?}",
        b.half_extents
    );
}

#[test]
fn the_cylinder_is_found_among_look_alikes_with_a_small_centre_error() {
    let cfg = TofPipelineConfig::meka_conveyor();
    let mut errors = Vec::new();
    let n = 10;
    for seed in 0..n {
        let mut kinds = vec![PartKind::Block, PartKind::Bottle, PartKind::Cup];
        kinds.insert((seed % 4) as usize, PartKind::Cylinder);
        let objects = objects_at(&kinds, seed);
        let c = cell(&objects, None, None);
        let (f, calib, sf) = render(&c, seed);
        let scene = perceive(&f, &calib, None, &cfg).expect("perceive");
        let cyl = objects
            .iter()
            .find(|o| o.kind == PartKind::Cylinder)
            .expect("cylinder");
        let Some(t) = scene.target else {
            println!(
                "seed {seed}: not found; rejected {:?}",
                scene.cylinder_rejections
            );
            continue;
        };
        assert_eq!(t.source, TargetSource::Ransac);
        let e = dist(t.centre, cylinder_centre_in_camera(&sf, cyl));
        assert!(
            e < 0.02,
            "seed {seed}: the target found is {e} m from the cylinder (a look-alike?)"
        );
        assert!(
            (t.height_m - 0.12).abs() < 0.015,
            "seed {seed}: height {}",
            t.height_m
        );
        errors.push(e);
    }
    errors.sort_by(f64::total_cmp);
    let mean = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
    println!(
        "ACCEPT cylinder among block, bottle and cup: found {}/{n}, centre error mean {:.1} mm, max {:.1} mm",
        errors.len(),
        1e3 * mean,
        1e3 * errors.last().copied().unwrap_or(0.0)
    );
    assert!(
        errors.len() as u64 >= n - 1,
        "found in {}/{n} frames",
        errors.len()
    );
    assert!(mean < 0.005 && errors.last().copied().unwrap_or(1.0) < 0.01);
}

#[test]
fn look_alikes_alone_are_not_taken_for_the_cylinder() {
    let cfg = TofPipelineConfig::meka_conveyor();
    let (mut false_targets, mut frames) = (0, 0);
    for seed in 0..8u64 {
        let objects = objects_at(
            &[
                PartKind::Block,
                PartKind::Bottle,
                PartKind::Cup,
                PartKind::Bottle,
            ],
            100 + seed,
        );
        let c = cell(&objects, None, None);
        let (f, calib, _) = render(&c, seed);
        let scene = perceive(&f, &calib, None, &cfg).expect("perceive");
        frames += 1;
        if scene.target.is_some() {
            false_targets += 1;
            println!(
                "seed {seed}: a look-alike taken for the cylinder: {:?}",
                scene.target
            );
        }
    }
    println!(
        "ACCEPT look-alikes (block, 2 bottles, cup per frame) taken for the cylinder by RANSAC: {false_targets}/{frames} frames"
    );
    assert!(false_targets <= 1, "{false_targets}/{frames}");
}

#[test]
fn the_cylinder_partly_hidden_by_the_hand_is_still_found() {
    // The paper's Fig. 3a: the arm hides part of the target. Here the palm hides its lowest
    // 5 cm, or stands beside it hiding one side.
    let cfg = TofPipelineConfig::meka_conveyor();
    let o = Object {
        kind: PartKind::Cylinder,
        xy: [0.55, 0.02],
        yaw: 0.0,
    };
    for (hidden, lateral) in [(0.05, 0.0), (0.09, 0.085)] {
        let c = cell(
            &[
                o,
                Object {
                    kind: PartKind::Bottle,
                    xy: [0.53, -0.2],
                    yaw: 0.0,
                },
            ],
            Some(Hand::occluding(o.xy, 0.035, hidden, 0.05, lateral)),
            None,
        );
        let (f, calib, sf) = render(&c, 3);
        let scene = perceive(&f, &calib, None, &cfg).expect("perceive");
        let t = scene.target.expect("found despite the hand");
        let e = dist(t.centre, cylinder_centre_in_camera(&sf, &o));
        println!(
            "ACCEPT cylinder behind the palm (lowest {hidden} m hidden, palm shifted {lateral} m): {:?}, centre error {:.1} mm, height {:.3} m",
            t.source,
            1e3 * e,
            t.height_m
        );
        assert!(e < 0.01, "centre error {e}");
    }
}
