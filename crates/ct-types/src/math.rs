//! Linear-algebra aliases and the frame conventions used across celltwin.
//!
//! All lengths are metres and all angles radians, in `f64`. A rigid transform that maps
//! coordinates in frame `b` to coordinates in frame `a` is named `a_from_b`, so that
//! `point_in_a = a_from_b * point_in_b` and `a_from_c = a_from_b * b_from_c` read right to left.

use nalgebra as na;

/// A rigid transform (rotation + translation), `f64`.
pub type Iso3 = na::Isometry3<f64>;
/// A 3-vector, `f64`.
pub type Vec3 = na::Vector3<f64>;
/// A 3-D point, `f64`.
pub type Point3 = na::Point3<f64>;
/// A unit quaternion, `f64`.
pub type UnitQuat = na::UnitQuaternion<f64>;
/// A 3×3 matrix, `f64`.
pub type Mat3 = na::Matrix3<f64>;

/// The URDF / ROS convention: `rpy` are fixed-axis roll, pitch, yaw, so the rotation is
/// `Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn iso_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Iso3 {
    Iso3::from_parts(
        na::Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuat::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Inverse of the rotation part of [`iso_from_xyz_rpy`]: `(roll, pitch, yaw)` in radians.
pub fn rpy_from_rotation(rotation: &UnitQuat) -> [f64; 3] {
    let (r, p, y) = rotation.euler_angles();
    [r, p, y]
}

/// The rotation that turns the `+z` axis onto `direction` (any unit vector), choosing the
/// smallest rotation. Used to aim cameras, spot lights and cylinders.
pub fn rotation_z_to(direction: &Vec3) -> UnitQuat {
    UnitQuat::rotation_between(&Vec3::z(), direction).unwrap_or_else(|| {
        // Antiparallel: half a turn about x.
        UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
    })
}

/// A camera pose that looks from `eye` at `target`, in the OpenCV convention
/// (`+z` forward, `+x` right, `+y` down in the image); `up_hint` is the world direction that
/// should appear upward in the image. Returns `world_from_camera`.
pub fn look_at_opencv(eye: Point3, target: Point3, up_hint: Vec3) -> Iso3 {
    let z = (target - eye).normalize();
    let mut up = up_hint - z * up_hint.dot(&z);
    if up.norm() < 1e-9 {
        up = Vec3::x() - z * z.x;
    }
    // Image +y points down, away from `up`; +x = y × z completes a right-handed frame.
    let y = -up.normalize();
    let x = y.cross(&z);
    let m = Mat3::from_columns(&[x, y, z]);
    let rotation = UnitQuat::from_matrix(&m);
    Iso3::from_parts(na::Translation3::from(eye.coords), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trips() {
        let rpy = [0.3, -0.7, 2.1];
        let iso = iso_from_xyz_rpy([1.0, 2.0, 3.0], rpy);
        let back = rpy_from_rotation(&iso.rotation);
        for k in 0..3 {
            assert!((back[k] - rpy[k]).abs() < 1e-12, "{back:?} vs {rpy:?}");
        }
    }

    #[test]
    fn rpy_is_fixed_axis_zyx() {
        // Yaw of 90° maps x onto y.
        let iso = iso_from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = iso * Vec3::x();
        assert!((v - Vec3::y()).norm() < 1e-12);
        // Roll then yaw: Rz · Rx, so x stays on the yawed x.
        let iso = iso_from_xyz_rpy([0.0; 3], [0.5, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = iso * Vec3::x();
        assert!((v - Vec3::y()).norm() < 1e-12);
    }

    #[test]
    fn look_at_points_z_at_target_and_y_down() {
        let cam = look_at_opencv(Point3::new(0.0, 0.0, 2.0), Point3::origin(), Vec3::y());
        let z = cam.rotation * Vec3::z();
        assert!((z + Vec3::z()).norm() < 1e-12);
        // World +y should appear up in the image, i.e. camera +y (down) is world -y.
        let y = cam.rotation * Vec3::y();
        assert!((y + Vec3::y()).norm() < 1e-12, "{y}");
    }
}
