//! Hand–eye calibration of a fixed camera (eye-to-hand): the robot shows a marker at several
//! poses, the camera measures each marker position, forward kinematics gives the same points
//! in the robot base frame, and the rigid transform between the two point sets (Kabsch /
//! Umeyama, by SVD) is the camera's pose in the base frame.

use ct_types::{Iso3, Point3, UnitQuat, na};

/// An estimated transform and how well it fits.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidFit {
    /// `a_from_b` such that `point_in_a ≈ a_from_b · point_in_b`.
    pub a_from_b: Iso3,
    /// RMS of the residuals, metres.
    pub rms_m: f64,
    /// Largest residual, metres.
    pub max_m: f64,
    /// Residual of every point pair, metres.
    pub residuals_m: Vec<f64>,
}

/// The least-squares rigid transform mapping `in_b` onto `in_a` (same length, at least three
/// points not on a line). `None` when the points are degenerate.
pub fn fit_rigid(in_a: &[Point3], in_b: &[Point3]) -> Option<RigidFit> {
    if in_a.len() != in_b.len() || in_a.len() < 3 {
        return None;
    }
    let n = in_a.len() as f64;
    let ca = in_a.iter().fold(na::Vector3::zeros(), |s, p| s + p.coords) / n;
    let cb = in_b.iter().fold(na::Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut h = na::Matrix3::zeros();
    for (a, b) in in_a.iter().zip(in_b) {
        h += (b.coords - cb) * (a.coords - ca).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    // Rank check: the second singular value must not vanish (points on a line).
    let mut s = svd.singular_values;
    s.as_mut_slice().sort_by(|x, y| y.total_cmp(x));
    if s[1] < 1e-9 * s[0].max(1e-12) {
        return None;
    }
    let mut d = na::Matrix3::identity();
    if (v_t.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = v_t.transpose() * d * u.transpose();
    let rotation = UnitQuat::from_matrix(&r);
    let t = ca - rotation * cb;
    let a_from_b = Iso3::from_parts(na::Translation3::from(t), rotation);
    let residuals: Vec<f64> = in_a.iter().zip(in_b).map(|(a, b)| (a - a_from_b * b).norm()).collect();
    let rms_m = (residuals.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    let max_m = residuals.iter().copied().fold(0.0, f64::max);
    Some(RigidFit { a_from_b, rms_m, max_m, residuals_m: residuals })
}

/// [`fit_rigid`], then again without the pairs whose residual exceeds three times the
/// median (a marker mislocated in one view must not tilt the whole calibration). Returns the
/// fit and the indices of the pairs kept.
pub fn fit_rigid_robust(in_a: &[Point3], in_b: &[Point3]) -> Option<(RigidFit, Vec<usize>)> {
    let first = fit_rigid(in_a, in_b)?;
    let mut sorted = first.residuals_m.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let keep: Vec<usize> = (0..in_a.len()).filter(|&i| first.residuals_m[i] <= (3.0 * median).max(1e-4)).collect();
    if keep.len() == in_a.len() || keep.len() < 4 {
        let all = (0..in_a.len()).collect();
        return Some((first, all));
    }
    let a: Vec<Point3> = keep.iter().map(|&i| in_a[i]).collect();
    let b: Vec<Point3> = keep.iter().map(|&i| in_b[i]).collect();
    fit_rigid(&a, &b).map(|f| (f, keep))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_known_transform_from_noisy_points() {
        let truth = ct_types::iso_from_xyz_rpy([1.2, -0.1, 1.25], [3.1, 0.05, 1.6]);
        let mut rng = ct_types::stream_rng(1, "kabsch");
        use rand::RngExt;
        let in_b: Vec<Point3> = (0..12).map(|_| Point3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.2..0.2), rng.random_range(0.4..0.8))).collect();
        let in_a: Vec<Point3> = in_b.iter().map(|p| truth * p + na::Vector3::new(rng.random_range(-1e-3..1e-3), rng.random_range(-1e-3..1e-3), rng.random_range(-1e-3..1e-3))).collect();
        let fit = fit_rigid(&in_a, &in_b).expect("fit");
        assert!((fit.a_from_b.translation.vector - truth.translation.vector).norm() < 3e-3);
        assert!(fit.a_from_b.rotation.angle_to(&truth.rotation) < 5e-3);
        assert!(fit.rms_m < 2e-3);
    }

    #[test]
    fn collinear_points_are_refused() {
        let pts: Vec<Point3> = (0..5).map(|k| Point3::new(k as f64, 0.0, 0.0)).collect();
        assert!(fit_rigid(&pts, &pts).is_none());
    }
}
