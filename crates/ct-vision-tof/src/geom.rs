//! Small geometric helpers in `f64`: vector arithmetic, an orthonormal basis, circle fits.

use ct_types::na::{Matrix2, Matrix3, Vector2, Vector3};

/// `a · b`.
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a − b`.
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a + s·b`.
#[inline]
pub fn add_scaled(a: [f64; 3], s: f64, b: [f64; 3]) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// `|a|`.
#[inline]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// `a / |a|`, or `None` for a (nearly) zero vector.
#[inline]
pub fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let l = norm(a);
    (l > 1e-12).then(|| a.map(|x| x / l))
}

/// Two unit vectors completing `n` (unit) to a right-handed orthonormal basis.
pub fn basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let b1 = unit(cross(n, helper)).unwrap_or([0.0, 1.0, 0.0]);
    (b1, cross(n, b1))
}

/// The centre of the circle of known radius `r` through the 2-D points `q` (least squares on
/// the geometric residual `|q − c| − r`, Gauss–Newton from `start`), or `None` if it diverges.
pub fn circle_known_radius(q: &[[f64; 2]], r: f64, start: [f64; 2]) -> Option<[f64; 2]> {
    let mut c = Vector2::new(start[0], start[1]);
    for _ in 0..20 {
        let (mut jtj, mut jte) = (Matrix2::zeros(), Vector2::zeros());
        for p in q {
            let d = Vector2::new(p[0], p[1]) - c;
            let l = d.norm();
            if l < 1e-9 {
                continue;
            }
            let j = -d / l;
            jtj += j * j.transpose();
            jte += j * (l - r);
        }
        let step = jtj.try_inverse()? * jte;
        c -= step;
        if step.norm() < 1e-9 {
            break;
        }
    }
    (c.x.is_finite() && c.y.is_finite()).then_some([c.x, c.y])
}

/// The least-squares circle (centre, radius) through the 2-D points `q` (geometric residual,
/// Gauss–Newton from `start`), or `None` if it diverges.
pub fn circle_free_radius(q: &[[f64; 2]], start: [f64; 2], r0: f64) -> Option<([f64; 2], f64)> {
    let mut x = Vector3::new(start[0], start[1], r0);
    for _ in 0..30 {
        let (mut jtj, mut jte) = (Matrix3::zeros(), Vector3::zeros());
        for p in q {
            let d = Vector2::new(p[0] - x.x, p[1] - x.y);
            let l = d.norm();
            if l < 1e-9 {
                continue;
            }
            let j = Vector3::new(-d.x / l, -d.y / l, -1.0);
            jtj += j * j.transpose();
            jte += j * (l - x.z);
        }
        let step = jtj.try_inverse()? * jte;
        x -= step;
        if step.norm() < 1e-10 {
            break;
        }
    }
    (x.iter().all(|v| v.is_finite()) && x.z > 0.0).then_some(([x.x, x.y], x.z))
}

/// The centre of the sphere of known radius `r` through the points `p` (Gauss–Newton on
/// `|p − c| − r` from `start`), or `None` if it diverges.
pub fn sphere_known_radius(p: &[[f64; 3]], r: f64, start: [f64; 3]) -> Option<[f64; 3]> {
    let mut c = Vector3::new(start[0], start[1], start[2]);
    for _ in 0..30 {
        let (mut jtj, mut jte) = (Matrix3::zeros(), Vector3::zeros());
        for q in p {
            let d = Vector3::new(q[0], q[1], q[2]) - c;
            let l = d.norm();
            if l < 1e-9 {
                continue;
            }
            let j = -d / l;
            jtj += j * j.transpose();
            jte += j * (l - r);
        }
        let step = jtj.try_inverse()? * jte;
        c -= step;
        if step.norm() < 1e-10 {
            break;
        }
    }
    c.iter().all(|v| v.is_finite()).then_some([c.x, c.y, c.z])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_and_sphere_fits_recover_their_parameters_from_partial_arcs() {
        let arc: Vec<[f64; 2]> = (0..50)
            .map(|k| f64::from(k) * 0.04)
            .map(|a| [0.1 + 0.03 * a.cos(), -0.2 + 0.03 * a.sin()])
            .collect();
        let c = circle_known_radius(&arc, 0.03, [0.11, -0.19]).expect("fit");
        assert!((c[0] - 0.1).abs() < 1e-9 && (c[1] + 0.2).abs() < 1e-9);
        let (c, r) = circle_free_radius(&arc, [0.11, -0.19], 0.025).expect("fit");
        assert!((c[0] - 0.1).abs() < 1e-8 && (r - 0.03).abs() < 1e-8);
        let cap: Vec<[f64; 3]> = (0..100)
            .map(|k| {
                let (th, ph) = (
                    0.5 * f64::from(k % 10) / 10.0,
                    std::f64::consts::TAU * f64::from(k / 10) / 10.0,
                );
                [
                    0.2 + 0.04 * th.sin() * ph.cos(),
                    0.04 * th.sin() * ph.sin(),
                    0.7 - 0.04 * th.cos(),
                ]
            })
            .collect();
        // Started behind the surface, as the marker locator does (a cap also fits the mirrored
        // sphere in front of it).
        let s = sphere_known_radius(&cap, 0.04, [0.2, 0.0, 0.72]).expect("fit");
        assert!(norm(sub(s, [0.2, 0.0, 0.7])) < 1e-8, "{s:?}");
        let (b1, b2) = basis([0.0, 0.6, 0.8]);
        assert!(
            dot(b1, b2).abs() < 1e-12 && (dot(cross(b1, b2), [0.0, 0.6, 0.8]) - 1.0).abs() < 1e-12
        );
    }
}
