//! The calibration marker: a bright sphere held by the hand, located in the camera frame.

use ct_vision_tof::marker::locate_marker;

use super::scene::*;

#[test]
fn the_marker_sphere_is_located_within_a_few_millimetres() {
    let r = 0.04;
    let mut errors = Vec::new();
    for (k, c) in [
        [0.40, 0.0, 1.05],
        [0.45, -0.15, 1.0],
        [0.35, 0.12, 1.15],
        [0.5, 0.2, 0.98],
        [0.42, -0.05, 1.1],
    ]
    .into_iter()
    .enumerate()
    {
        // The palm holds it from behind, touching it.
        let hand = Hand {
            centre: [c[0] + r + 0.035, c[1], c[2]],
            half: [0.035, 0.0535, 0.061],
        };
        let objects = [Object {
            kind: ct_types::PartKind::Cylinder,
            xy: [0.55, c[1] + 0.1],
            yaw: 0.0,
        }];
        let cell = cell(&objects, Some(hand), Some((c, r)));
        let (f, calib, sf) = render(&cell, k as u64);
        let found = locate_marker(&f, &calib, r)
            .expect("valid input")
            .expect("the marker is found");
        let e = dist(found, in_camera(&sf, c));
        errors.push(e);
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let max = errors.iter().copied().fold(0.0, f64::max);
    println!(
        "ACCEPT marker sphere (r = 4 cm, albedo 0.95) held by the palm at 5 poses: centre error mean {:.1} mm, max {:.1} mm",
        1e3 * mean,
        1e3 * max
    );
    assert!(max < 0.005, "errors {errors:?}");
}

#[test]
fn no_marker_in_view_is_none() {
    let cell = cell(&[], Some(Hand::palm([0.45, 0.0, 1.0])), None);
    let (f, calib, _) = render(&cell, 1);
    assert_eq!(
        locate_marker(&f, &calib, 0.04).expect("valid input"),
        None,
        "the palm's flat faces are not a sphere"
    );
}
