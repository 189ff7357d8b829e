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

/// What a calibration from point pairs must reach before its cell runs, and how long it may
/// look: a real cell that sees a bad fit takes more views instead of running on it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationBounds {
    /// Views gathered before the first fit, and the fewest a fit may keep.
    pub min_views: usize,
    /// Poses tried at most (those whose marker is not found count too).
    pub max_poses: usize,
    /// Largest residual of a view kept, metres: a view beyond it is dropped as mislocated
    /// (the worst first, refitting after each), unless dropping it would leave fewer than
    /// `min_views` views or a set spread less than `min_spread_m`.
    pub max_residual_m: f64,
    /// Largest RMS residual of the views kept, metres.
    pub max_rms_m: f64,
    /// Least spread of the kept points: their smallest principal standard deviation, metres
    /// (points near a plane or a line leave the rotation about it poorly determined).
    pub min_spread_m: f64,
    /// Largest jackknife standard error of the fit at the working point (the table's centre
    /// in the KR16 cell), metres: noise and geometry together, what the cell can know of its
    /// calibration's error without the truth.
    pub max_working_error_m: f64,
}

impl Default for CalibrationBounds {
    fn default() -> Self {
        Self { min_views: 12, max_poses: 72, max_residual_m: 0.003, max_rms_m: 0.0015, min_spread_m: 0.03, max_working_error_m: 0.00075 }
    }
}

impl CalibrationBounds {
    /// Range checks: `Err((field, message))`, the field under `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<(), (String, String)> {
        let field = |name: &str| format!("{prefix}.{name}");
        if !(4..=200).contains(&self.min_views) {
            return Err((field("min_views"), format!("{}: between 4 and 200", self.min_views)));
        }
        if !(self.min_views..=1000).contains(&self.max_poses) {
            return Err((field("max_poses"), format!("{}: between min_views ({}) and 1000", self.max_poses, self.min_views)));
        }
        for (name, value, hi) in [("max_residual_m", self.max_residual_m, 0.1), ("max_rms_m", self.max_rms_m, 0.1), ("min_spread_m", self.min_spread_m, 1.0), ("max_working_error_m", self.max_working_error_m, 0.1)] {
            if !(value.is_finite() && value > 0.0 && value <= hi) {
                return Err((field(name), format!("{value}: above 0 and at most {hi}")));
            }
        }
        Ok(())
    }
}

/// A fit made within [`CalibrationBounds`], and how good it is.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundedFit {
    /// The fit of the views kept.
    pub fit: RigidFit,
    /// Indices of the views kept, ascending.
    pub kept: Vec<usize>,
    /// Indices of the views dropped as mislocated, in the order dropped.
    pub dropped: Vec<usize>,
    /// Smallest principal standard deviation of the kept points, metres.
    pub spread_m: f64,
    /// Jackknife standard error of where the fit puts `probe`, metres: how far the estimate
    /// of a working point would move with other views of the same quality.
    pub probe_error_m: f64,
}

impl BoundedFit {
    /// Which bound the fit misses, if any.
    pub fn shortfall(&self, bounds: &CalibrationBounds) -> Option<String> {
        let mm = |m: f64| format!("{} mm", ct_types::human::fixed(m * 1000.0, 2));
        if self.kept.len() < bounds.min_views {
            Some(format!("{} views kept, need {}", self.kept.len(), bounds.min_views))
        } else if self.spread_m < bounds.min_spread_m {
            Some(format!("the views spread {} (smallest principal deviation), need {}", mm(self.spread_m), mm(bounds.min_spread_m)))
        } else if self.fit.max_m > bounds.max_residual_m {
            Some(format!("largest residual {}, bound {}", mm(self.fit.max_m), mm(bounds.max_residual_m)))
        } else if self.fit.rms_m > bounds.max_rms_m {
            Some(format!("RMS residual {}, bound {}", mm(self.fit.rms_m), mm(bounds.max_rms_m)))
        } else if self.probe_error_m.is_nan() || self.probe_error_m > bounds.max_working_error_m {
            Some(format!("standard error at the working point {}, bound {}", mm(self.probe_error_m), mm(bounds.max_working_error_m)))
        } else {
            None
        }
    }
}

/// Smallest principal standard deviation of `points`, metres.
pub fn spread(points: &[Point3]) -> f64 {
    if points.len() < 2 {
        return 0.0;
    }
    let n = points.len() as f64;
    let c = points.iter().fold(na::Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut cov = na::Matrix3::zeros();
    for p in points {
        let d = p.coords - c;
        cov += d * d.transpose() / n;
    }
    cov.symmetric_eigenvalues().iter().copied().fold(f64::INFINITY, f64::min).max(0.0).sqrt()
}

/// The rigid fit of `in_b` onto `in_a` with mislocated views dropped within `bounds` (see
/// [`CalibrationBounds::max_residual_m`]) and its quality, `probe` (in frame a) the working
/// point whose error is estimated. `None` when the points are degenerate.
pub fn fit_bounded(in_a: &[Point3], in_b: &[Point3], bounds: &CalibrationBounds, probe: &Point3) -> Option<BoundedFit> {
    let pick = |idx: &[usize], pts: &[Point3]| idx.iter().map(|&i| pts[i]).collect::<Vec<_>>();
    let mut kept: Vec<usize> = (0..in_a.len().min(in_b.len())).collect();
    let mut dropped = Vec::new();
    let mut fit = fit_rigid(&pick(&kept, in_a), &pick(&kept, in_b))?;
    loop {
        let (worst, residual) = fit.residuals_m.iter().copied().enumerate().fold((0, f64::NEG_INFINITY), |best, (k, r)| if r > best.1 { (k, r) } else { best });
        if residual <= bounds.max_residual_m || kept.len() <= bounds.min_views {
            break;
        }
        let mut fewer = kept.clone();
        let view = fewer.remove(worst);
        if spread(&pick(&fewer, in_b)) < bounds.min_spread_m {
            break;
        }
        let Some(refit) = fit_rigid(&pick(&fewer, in_a), &pick(&fewer, in_b)) else { break };
        (kept, fit) = (fewer, refit);
        dropped.push(view);
    }
    let spread_m = spread(&pick(&kept, in_b));
    // Jackknife: the probe mapped by each leave-one-out fit.
    let probe_b = fit.a_from_b.inverse() * probe;
    let estimates: Vec<na::Vector3<f64>> = (0..kept.len())
        .filter_map(|leave| {
            let rest: Vec<usize> = kept.iter().enumerate().filter(|(k, _)| *k != leave).map(|(_, &i)| i).collect();
            fit_rigid(&pick(&rest, in_a), &pick(&rest, in_b)).map(|f| (f.a_from_b * probe_b).coords)
        })
        .collect();
    let probe_error_m = if estimates.len() == kept.len() && kept.len() > 1 {
        let n = estimates.len() as f64;
        let mean = estimates.iter().fold(na::Vector3::zeros(), |s, e| s + e) / n;
        ((n - 1.0) / n * estimates.iter().map(|e| (e - mean).norm_squared()).sum::<f64>()).sqrt()
    } else {
        f64::INFINITY
    };
    Some(BoundedFit { fit, kept, dropped, spread_m, probe_error_m })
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

    /// Twelve-plus marker points over a 40 × 50 × 16 cm volume, seen through `truth` with
    /// uniform noise of ±`noise_m` per axis.
    fn views(n: usize, noise_m: f64, seed: u64) -> (Iso3, Vec<Point3>, Vec<Point3>) {
        let truth = ct_types::iso_from_xyz_rpy([1.2, -0.1, 1.25], [3.1, 0.05, 1.6]);
        let mut rng = ct_types::stream_rng(seed, "bounded");
        use rand::RngExt;
        let in_a: Vec<Point3> = (0..n).map(|_| Point3::new(rng.random_range(0.8..1.2), rng.random_range(-0.25..0.25), rng.random_range(0.04..0.2))).collect();
        let in_b: Vec<Point3> = in_a
            .iter()
            .map(|p| truth.inverse() * p + na::Vector3::new(rng.random_range(-noise_m..=noise_m), rng.random_range(-noise_m..=noise_m), rng.random_range(-noise_m..=noise_m)))
            .collect();
        (truth, in_a, in_b)
    }

    #[test]
    fn a_mislocated_view_is_dropped_and_the_rest_meet_the_bounds() {
        let (truth, in_a, mut in_b) = views(14, 3e-4, 2);
        in_b[5].z += 0.02;
        let bounds = CalibrationBounds::default();
        let first = fit_rigid(&in_a, &in_b).unwrap();
        assert!(first.rms_m > bounds.max_rms_m, "the outlier spoils the plain fit: {}", first.rms_m);
        let probe = Point3::new(1.0, 0.0, 0.0);
        let f = fit_bounded(&in_a, &in_b, &bounds, &probe).unwrap();
        assert_eq!(f.dropped, vec![5]);
        assert_eq!(f.kept.len(), 13);
        assert_eq!(f.shortfall(&bounds), None);
        let error = (f.fit.a_from_b * (truth.inverse() * probe) - probe).norm();
        assert!(error < 1e-3, "{error}");
    }

    #[test]
    fn views_are_not_dropped_below_the_least_number() {
        let (_, in_a, mut in_b) = views(12, 3e-4, 3);
        in_b[2].z += 0.02;
        let bounds = CalibrationBounds::default();
        let f = fit_bounded(&in_a, &in_b, &bounds, &Point3::new(1.0, 0.0, 0.0)).unwrap();
        assert!(f.dropped.is_empty());
        assert!(f.shortfall(&bounds).unwrap().contains("largest residual"), "{:?}", f.shortfall(&bounds));
        // Two more good views, and the bad one can go.
        let (_, more_a, more_b) = views(14, 3e-4, 3);
        let (a, b): (Vec<Point3>, Vec<Point3>) = (in_a.iter().chain(&more_a[12..]).copied().collect(), in_b.iter().chain(&more_b[12..]).copied().collect());
        let f = fit_bounded(&a, &b, &bounds, &Point3::new(1.0, 0.0, 0.0)).unwrap();
        assert_eq!(f.dropped, vec![2]);
        assert_eq!(f.shortfall(&bounds), None);
    }

    #[test]
    fn dropping_cannot_leave_a_flat_set() {
        // Thirteen views in one plane and one above it with a large residual: without it the
        // fit would rest on a flat set, so it is kept (and the bounds are not met).
        let (_, mut in_a, mut in_b) = views(14, 3e-4, 4);
        let truth = ct_types::iso_from_xyz_rpy([1.2, -0.1, 1.25], [3.1, 0.05, 1.6]);
        for k in 0..13 {
            in_a[k].z = 0.1;
            in_b[k] = truth.inverse() * in_a[k];
        }
        in_a[13].z = 0.3;
        in_b[13] = truth.inverse() * in_a[13] + na::Vector3::new(0.0, 0.0, 0.01);
        let bounds = CalibrationBounds::default();
        let f = fit_bounded(&in_a, &in_b, &bounds, &Point3::new(1.0, 0.0, 0.0)).unwrap();
        assert!(f.dropped.is_empty(), "{:?}", f.dropped);
        assert!(spread(&in_b[..13]) < bounds.min_spread_m && f.spread_m >= bounds.min_spread_m);
        // The cell then gathers more views instead of running on the bad one.
        assert!(f.shortfall(&bounds).unwrap().contains("largest residual"), "{:?}", f.shortfall(&bounds));
    }

    #[test]
    fn the_probe_error_follows_the_noise_and_covers_the_true_error() {
        let probe = Point3::new(1.0, 0.0, 0.0);
        let mut errors = Vec::new();
        for noise in [2e-4, 2e-3] {
            let (mut below, mut n) = (0, 0);
            let mut se = 0.0;
            for seed in 0..40 {
                let (truth, in_a, in_b) = views(16, noise, 100 + seed);
                let f = fit_bounded(&in_a, &in_b, &CalibrationBounds { max_residual_m: 1.0, max_rms_m: 1.0, ..CalibrationBounds::default() }, &probe).unwrap();
                let error = (f.fit.a_from_b * (truth.inverse() * probe) - probe).norm();
                below += usize::from(error <= 3.0 * f.probe_error_m);
                n += 1;
                se += f.probe_error_m / 40.0;
            }
            assert!(below >= n * 9 / 10, "noise {noise}: the true error within 3 SE in {below}/{n}");
            errors.push(se);
        }
        let ratio = errors[1] / errors[0];
        assert!((7.0..13.0).contains(&ratio), "10× the noise, {ratio}× the probe error");
    }

    #[test]
    fn bounds_are_checked_by_name() {
        assert!(CalibrationBounds::default().validate("calibration").is_ok());
        let e = CalibrationBounds { max_poses: 3, ..CalibrationBounds::default() }.validate("calibration").unwrap_err();
        assert_eq!(e.0, "calibration.max_poses");
        let e = CalibrationBounds { max_rms_m: f64::NAN, ..CalibrationBounds::default() }.validate("calibration").unwrap_err();
        assert_eq!(e.0, "calibration.max_rms_m");
    }

    #[test]
    fn collinear_points_are_refused() {
        let pts: Vec<Point3> = (0..5).map(|k| Point3::new(k as f64, 0.0, 0.0)).collect();
        assert!(fit_rigid(&pts, &pts).is_none());
    }
}
