//! The robot's own body removed from the cloud ("self-filtering"): a robot knows where its arm
//! is from its joint encoders and the camera-to-robot calibration, so points on the arm are
//! taken out before the belt, the cylinder and the regions are looked for.
//!
//! The body comes in as spheres in the camera frame (the tracker's own collision spheres,
//! placed by forward kinematics at the frame's joint readings and the *estimated*
//! camera-to-robot transform); a point within a sphere's radius plus
//! [`crate::TofPipelineConfig::self_filter_margin_m`] is removed. Nothing here knows where
//! the arm really is: an error in the encoders or the calibration leaves arm points in (or
//! takes object points out), as it would on the real cell.
//!
//! This is not in the paper, which leaves the hand in the cloud and tells it from the target
//! with the fusion stage's classifier; it is the standard practice of robot perception stacks
//! and is switched off with a margin below zero (`self_filter_margin_m = -1`) or by passing
//! no spheres.

use serde::{Deserialize, Serialize};

use crate::cloud::PointCloud;

/// A sphere of the robot's own body, camera frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodySphere {
    /// Centre, metres, camera frame (OpenCV axes).
    pub centre: [f64; 3],
    /// Radius, metres.
    pub radius_m: f64,
}

/// Per point of `cloud`: `true` if it lies outside every sphere grown by `margin_m` (a
/// negative margin keeps every point).
pub fn outside_body(cloud: &PointCloud, body: &[BodySphere], margin_m: f64) -> Vec<bool> {
    if margin_m < 0.0 || body.is_empty() {
        return vec![true; cloud.len()];
    }
    let spheres: Vec<([f32; 3], f32)> = body
        .iter()
        .filter(|s| s.centre.iter().all(|v| v.is_finite()) && s.radius_m.is_finite())
        .map(|s| {
            let r = (s.radius_m + margin_m).max(0.0) as f32;
            (s.centre.map(|v| v as f32), r * r)
        })
        .collect();
    (0..cloud.len())
        .map(|i| {
            let (x, y, z) = (cloud.x[i], cloud.y[i], cloud.z[i]);
            spheres.iter().all(|(c, r2)| {
                let (dx, dy, dz) = (x - c[0], y - c[1], z - c[2]);
                dx * dx + dy * dy + dz * dz > *r2
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> PointCloud {
        PointCloud::from_pixels(10, 1, (0..10).map(|i| (i, [i as f32 * 0.1, 0.0, 1.0])))
    }

    #[test]
    fn points_inside_a_grown_sphere_are_removed_and_the_rest_kept() {
        let cloud = line();
        let body = [BodySphere { centre: [0.3, 0.0, 1.0], radius_m: 0.1 }];
        let keep = outside_body(&cloud, &body, 0.01);
        // 0.2, 0.3 and 0.4 are within 0.11 of 0.3.
        let removed: Vec<usize> = (0..10).filter(|&i| !keep[i]).collect();
        assert_eq!(removed, vec![2, 3, 4]);
        assert!(keep[1] && keep[5]);
    }

    #[test]
    fn a_negative_margin_or_no_body_keeps_every_point() {
        let cloud = line();
        let body = [BodySphere { centre: [0.3, 0.0, 1.0], radius_m: 0.1 }];
        assert!(outside_body(&cloud, &body, -1.0).iter().all(|k| *k));
        assert!(outside_body(&cloud, &[], 0.05).iter().all(|k| *k));
    }
}
