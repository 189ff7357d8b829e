//! Conversions between our `f64` nalgebra poses and Rapier's `f32` glam poses.

use ct_types::{Iso3, UnitQuat, na};
use rapier3d::math::{Pose, Rotation, Vector};

/// Our pose as Rapier's.
pub fn to_pose(iso: &Iso3) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(Vector::new(t.x as f32, t.y as f32, t.z as f32), Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize())
}

/// Rapier's pose as ours.
pub fn from_pose(pose: &Pose) -> Iso3 {
    let t = pose.translation;
    let q = pose.rotation;
    Iso3::from_parts(
        na::Translation3::new(f64::from(t.x), f64::from(t.y), f64::from(t.z)),
        UnitQuat::from_quaternion(na::Quaternion::new(f64::from(q.w), f64::from(q.x), f64::from(q.y), f64::from(q.z))),
    )
}

/// A Rapier vector as an array.
pub fn to_array(v: Vector) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

/// An array as a Rapier vector.
pub fn to_vector(v: [f64; 3]) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_to_f32() {
        let iso = ct_types::iso_from_xyz_rpy([1.0, -2.0, 0.5], [0.3, -0.2, 2.5]);
        let back = from_pose(&to_pose(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-6);
        // Point mapping agrees.
        let p = ct_types::Point3::new(0.1, 0.2, 0.3);
        let a = iso * p;
        let b = to_pose(&iso).transform_point(Vector::new(0.1, 0.2, 0.3));
        assert!((a.x - f64::from(b.x)).abs() < 1e-6 && (a.z - f64::from(b.z)).abs() < 1e-6);
    }
}
