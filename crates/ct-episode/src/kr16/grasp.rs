//! Where and how to grasp a recognised object: the paper's grasp (§8.2: the centroid from the
//! image, the height from stereo's highest point, plus an offset), and the gripper's closing
//! direction across the object's narrowest width.

use ct_types::{Iso3, Point3, UnitQuat, Vec3, na};

/// How far below the highest point the tool centre point goes, metres, when the support
/// around the part could not be measured (the paper's rule: the highest point plus an offset).
pub const GRASP_BELOW_TOP_M: f64 = 0.016;

/// Height of the tool centre point above the support the part rests on, metres: the finger
/// tips (1 cm below the TCP) stop 5 mm above the table and grip the part's wall low, where
/// it is vertical (at 2 cm, 8 of 30 all-eight episodes at seed 3 slipped on crosses and
/// triangles).
pub const GRASP_ABOVE_SUPPORT_M: f64 = 0.015;

/// The narrowest width of a 2-D point set (pixels) and the unit direction across it.
pub fn min_width(points: &[[f64; 2]]) -> Option<(f64, [f64; 2])> {
    let hull = convex_hull(points);
    if hull.len() < 3 {
        return None;
    }
    let mut best: Option<(f64, [f64; 2])> = None;
    for i in 0..hull.len() {
        let a = hull[i];
        let b = hull[(i + 1) % hull.len()];
        let e = [b[0] - a[0], b[1] - a[1]];
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        if len < 1e-9 {
            continue;
        }
        let n = [-e[1] / len, e[0] / len];
        let width = hull.iter().map(|p| ((p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1]).abs()).fold(0.0, f64::max);
        if best.is_none_or(|(w, _)| width < w) {
            best = Some((width, n));
        }
    }
    best
}

/// Andrew's monotone chain.
fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut lower: Vec<[f64; 2]> = Vec::new();
    for &q in &p {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0 {
            lower.pop();
        }
        lower.push(q);
    }
    let mut upper: Vec<[f64; 2]> = Vec::new();
    for &q in p.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0 {
            upper.pop();
        }
        upper.push(q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The tool pose that grasps at `point_in_base` with the tool pointing straight down and the
/// fingers closing along the horizontal direction `closing_in_base`.
pub fn top_down_grasp(point_in_base: &Point3, closing_in_base: &Vec3) -> Iso3 {
    let z = -Vec3::z();
    let mut y = Vec3::new(closing_in_base.x, closing_in_base.y, 0.0);
    if y.norm() < 1e-9 {
        y = Vec3::y();
    }
    let y = y.normalize();
    let x = y.cross(&z);
    let r = na::Rotation3::from_matrix_unchecked(na::Matrix3::from_columns(&[x, y, z]));
    Iso3::from_parts(na::Translation3::from(point_in_base.coords), UnitQuat::from_rotation_matrix(&r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrowest_width_of_a_rotated_rectangle() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let rect: Vec<[f64; 2]> = [[-20.0, -5.0], [20.0, -5.0], [20.0, 5.0], [-20.0, 5.0]].iter().map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]]).collect();
        let (w, n) = min_width(&rect).expect("width");
        assert!((w - 10.0).abs() < 1e-9, "{w}");
        // Across the short side: the rotated y axis.
        assert!((n[0] * -s + n[1] * c).abs() > 1.0 - 1e-9, "{n:?}");
    }

    #[test]
    fn top_down_grasp_points_the_tool_down() {
        let g = top_down_grasp(&Point3::new(1.0, 0.2, 0.6), &Vec3::new(1.0, 1.0, 0.3));
        assert!((g.rotation * Vec3::z() + Vec3::z()).norm() < 1e-12);
        let y = g.rotation * Vec3::y();
        assert!((y - Vec3::new(1.0, 1.0, 0.0).normalize()).norm() < 1e-12);
    }
}
