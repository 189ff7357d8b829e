//! Closed-form eigen-decomposition of symmetric 3×3 matrices (the covariance of a point's
//! neighbours): eigenvalues by the trigonometric solution of the characteristic cubic,
//! the eigenvector of the smallest one from cross products of the rows of `A − λI`.

use std::f64::consts::PI;

/// A symmetric 3×3 matrix by its upper triangle `[a00, a01, a02, a11, a12, a22]`.
pub type Sym3 = [f64; 6];

/// Eigenvalues in decreasing order.
pub fn eigenvalues(a: &Sym3) -> [f64; 3] {
    let [a00, a01, a02, a11, a12, a22] = *a;
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    let p2 = (a00 - q).powi(2) + (a11 - q).powi(2) + (a22 - q).powi(2) + 2.0 * p1;
    if p2 <= f64::MIN_POSITIVE {
        return [q; 3];
    }
    let p = (p2 / 6.0).sqrt();
    let (b00, b11, b22) = ((a00 - q) / p, (a11 - q) / p, (a22 - q) / p);
    let (b01, b02, b12) = (a01 / p, a02 / p, a12 / p);
    let det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02);
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let l1 = q + 2.0 * p * phi.cos();
    let l3 = q + 2.0 * p * (phi + 2.0 * PI / 3.0).cos();
    [l1, 3.0 * q - l1 - l3, l3]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm2(a: [f64; 3]) -> f64 {
    a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
}

/// The unit eigenvector of eigenvalue `lambda` (the null vector of `A − λI`), or `None` when
/// the eigenvalue is (nearly) repeated and its eigenvector undetermined.
pub fn eigenvector(a: &Sym3, lambda: f64) -> Option<[f64; 3]> {
    let [a00, a01, a02, a11, a12, a22] = *a;
    let r0 = [a00 - lambda, a01, a02];
    let r1 = [a01, a11 - lambda, a12];
    let r2 = [a02, a12, a22 - lambda];
    let c = [cross(r0, r1), cross(r0, r2), cross(r1, r2)];
    let n = c.map(norm2);
    let k = if n[0] >= n[1] && n[0] >= n[2] {
        0
    } else if n[1] >= n[2] {
        1
    } else {
        2
    };
    let scale = norm2(r0).max(norm2(r1)).max(norm2(r2));
    if n[k].is_nan() || n[k] <= 1e-18 * scale * scale || n[k] <= f64::MIN_POSITIVE {
        return None;
    }
    let s = 1.0 / n[k].sqrt();
    Some(c[k].map(|v| v * s))
}

/// The smallest eigenvalue of a positive semi-definite matrix by Newton's method on its
/// characteristic polynomial `λ³ − tr·λ² + c₂·λ − det`, started at 0 (left of every root,
/// where the iteration rises monotonically to the smallest); `None` if it does not settle.
pub fn smallest_eigenvalue_psd(a: &Sym3) -> Option<f64> {
    let [a00, a01, a02, a11, a12, a22] = *a;
    let tr = a00 + a11 + a22;
    let c2 = a00 * a11 + a00 * a22 + a11 * a22 - a01 * a01 - a02 * a02 - a12 * a12;
    let det = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02)
        + a02 * (a01 * a12 - a11 * a02);
    let mut l = 0.0f64;
    for _ in 0..40 {
        let p = ((l - tr) * l + c2) * l - det;
        let dp = (3.0 * l - 2.0 * tr) * l + c2;
        if dp.is_nan() || dp == 0.0 {
            break;
        }
        let step = p / dp;
        l -= step;
        if step.abs() <= 1e-9 * tr.abs() {
            // At a simple root the derivative is well away from 0; at a repeated one Newton
            // only crawls, and the closed form below is used instead.
            if dp.abs() > 1e-3 * tr * tr {
                return l.is_finite().then_some(l.max(0.0));
            }
            break;
        }
    }
    // Near a double root Newton slows down; the closed form is exact enough there.
    let l3 = eigenvalues(a)[2];
    l3.is_finite().then_some(l3)
}

/// Lanes of [`smallest_eigenvalues_psd`].
pub const LANES: usize = 4;

/// [`smallest_eigenvalue_psd`] of [`LANES`] matrices at once, with exactly its arithmetic in
/// each lane (the same results, bit for bit): the lanes' Newton iterations are independent
/// chains of divisions that the processor overlaps, where one matrix at a time waits on each.
pub fn smallest_eigenvalues_psd(a: &[Sym3; LANES]) -> [Option<f64>; LANES] {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Running,
        Done,
        ClosedForm,
    }
    let mut tr = [0.0f64; LANES];
    let mut c2 = [0.0f64; LANES];
    let mut det = [0.0f64; LANES];
    for k in 0..LANES {
        let [a00, a01, a02, a11, a12, a22] = a[k];
        tr[k] = a00 + a11 + a22;
        c2[k] = a00 * a11 + a00 * a22 + a11 * a22 - a01 * a01 - a02 * a02 - a12 * a12;
        det[k] = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02)
            + a02 * (a01 * a12 - a11 * a02);
    }
    let mut l = [0.0f64; LANES];
    let mut state = [State::Running; LANES];
    let mut out = [None; LANES];
    for _ in 0..40 {
        let mut running = false;
        for k in 0..LANES {
            if state[k] != State::Running {
                continue;
            }
            running = true;
            let p = ((l[k] - tr[k]) * l[k] + c2[k]) * l[k] - det[k];
            let dp = (3.0 * l[k] - 2.0 * tr[k]) * l[k] + c2[k];
            if dp.is_nan() || dp == 0.0 {
                state[k] = State::ClosedForm;
                continue;
            }
            let step = p / dp;
            l[k] -= step;
            if step.abs() <= 1e-9 * tr[k].abs() {
                if dp.abs() > 1e-3 * tr[k] * tr[k] {
                    out[k] = l[k].is_finite().then_some(l[k].max(0.0));
                    state[k] = State::Done;
                } else {
                    state[k] = State::ClosedForm;
                }
            }
        }
        if !running {
            break;
        }
    }
    for k in 0..LANES {
        if state[k] != State::Done {
            let l3 = eigenvalues(&a[k])[2];
            out[k] = l3.is_finite().then_some(l3);
        }
    }
    out
}

/// [`covariance_normal`] given the smallest eigenvalue `l` ([`smallest_eigenvalue_psd`]).
pub fn covariance_normal_with(a: &Sym3, l: Option<f64>) -> Option<([f64; 3], f64)> {
    let l = l?;
    if let Some(v) = eigenvector(a, l) {
        return Some((v, l));
    }
    smallest_eigenvector(a).map(|(v, ls)| (v, ls[2]))
}

/// The unit normal of a covariance (the eigenvector of its smallest eigenvalue) and that
/// eigenvalue, the fast way ([`smallest_eigenvalue_psd`]); falls back to
/// [`smallest_eigenvector`] when the eigenvector is undetermined.
pub fn covariance_normal(a: &Sym3) -> Option<([f64; 3], f64)> {
    covariance_normal_with(a, smallest_eigenvalue_psd(a))
}

/// The unit eigenvector of the smallest eigenvalue and the eigenvalues (decreasing). When
/// the two smallest are repeated, any unit vector perpendicular to the largest one's
/// eigenvector; `None` for an isotropic (or zero) matrix.
pub fn smallest_eigenvector(a: &Sym3) -> Option<([f64; 3], [f64; 3])> {
    let l = eigenvalues(a);
    if let Some(v) = eigenvector(a, l[2]) {
        return Some((v, l));
    }
    let e1 = eigenvector(a, l[0])?;
    // Any vector perpendicular to e1.
    let helper = if e1[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let v = cross(e1, helper);
    let s = 1.0 / norm2(v).sqrt();
    Some((v.map(|x| x * s), l))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::na::{Matrix3, SymmetricEigen};

    fn check(a: Sym3) {
        let m = Matrix3::new(a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5]);
        let eig = SymmetricEigen::new(m);
        let mut ref_l: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        ref_l.sort_by(|x, y| y.total_cmp(x));
        let (v, l) = smallest_eigenvector(&a).expect("defined");
        let scale = ref_l[0].abs().max(1e-30);
        // The trigonometric solution loses half the digits at a repeated root (acos near ±1).
        for k in 0..3 {
            assert!(
                (l[k] - ref_l[k]).abs() < 1e-7 * scale,
                "{a:?}: {l:?} vs {ref_l:?}"
            );
        }
        let mv = m * ct_types::na::Vector3::new(v[0], v[1], v[2]);
        let residual = (mv - ct_types::na::Vector3::new(v[0], v[1], v[2]) * l[2]).norm();
        assert!(residual < 1e-7 * scale, "{a:?}: residual {residual}");
    }

    #[test]
    fn newton_gives_the_smallest_eigenvalue_of_covariances() {
        for a in [
            [1.0, 0.0, 0.0, 2.0, 0.0, 3.0],
            [4e-5, 1e-6, -2e-8, 3e-5, 5e-8, 1e-7],
            [2.0, 1.0, 0.5, 2.0, 0.3, 1.0],
            [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-8],
            [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4],
        ] {
            let l = smallest_eigenvalue_psd(&a).expect("psd");
            let r = eigenvalues(&a)[2];
            assert!(
                (l - r).abs() < 1e-7 * (a[0] + a[3] + a[5]),
                "{a:?}: {l} vs {r}"
            );
            match covariance_normal(&a) {
                Some((v, _)) => assert!((norm2(v) - 1.0).abs() < 1e-9),
                None => assert!(
                    a == [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4],
                    "only the isotropic matrix has no normal"
                ),
            }
        }
    }

    #[test]
    fn four_lanes_give_the_scalar_results_bit_for_bit() {
        // Covariances of every kind: planes, lines, isotropic, zero, repeated roots, noisy.
        let mut mats: Vec<Sym3> = vec![
            [1.0, 0.0, 0.0, 2.0, 0.0, 3.0],
            [4e-5, 1e-6, -2e-8, 3e-5, 5e-8, 1e-7],
            [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-8],
            [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4],
            [0.0; 6],
            [1e-4, 0.0, 0.0, 0.0, 0.0, 0.0],
            [f64::NAN, 0.0, 0.0, 1.0, 0.0, 1.0],
        ];
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut r = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..400 {
            // B·Bᵀ scaled: positive semi-definite, some nearly singular.
            let b: Vec<f64> = (0..9).map(|_| r()).collect();
            let thin = if r() > 0.0 { 1e-3 } else { 1.0 };
            let col = |i: usize, j: usize| {
                b[3 * i] * b[3 * j]
                    + b[3 * i + 1] * b[3 * j + 1]
                    + thin * b[3 * i + 2] * b[3 * j + 2]
            };
            mats.push(
                [
                    col(0, 0),
                    col(0, 1),
                    col(0, 2),
                    col(1, 1),
                    col(1, 2),
                    col(2, 2),
                ]
                .map(|v| v * 1e-4),
            );
        }
        while mats.len() % LANES != 0 {
            mats.push([2.0, 1.0, 0.5, 2.0, 0.3, 1.0]);
        }
        for group in mats.chunks(LANES) {
            let lanes: [Sym3; LANES] = [group[0], group[1], group[2], group[3]];
            let got = smallest_eigenvalues_psd(&lanes);
            for k in 0..LANES {
                let want = smallest_eigenvalue_psd(&lanes[k]);
                assert_eq!(
                    got[k].map(f64::to_bits),
                    want.map(f64::to_bits),
                    "{:?}",
                    lanes[k]
                );
            }
        }
    }

    #[test]
    fn agrees_with_nalgebra_on_covariances() {
        check([1.0, 0.0, 0.0, 2.0, 0.0, 3.0]);
        check([4e-5, 1e-6, -2e-6, 3e-5, 5e-7, 1e-7]);
        check([2.0, 1.0, 0.5, 2.0, 0.3, 1.0]);
        check([1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-8]);
        // A plane z = 0 sampled on a grid: the normal is z.
        let (v, _) = smallest_eigenvector(&[1e-4, 0.0, 0.0, 1e-4, 0.0, 0.0]).expect("plane");
        assert!((v[2].abs() - 1.0).abs() < 1e-12);
        // A line along x: any normal perpendicular to x.
        let (v, _) = smallest_eigenvector(&[1e-4, 0.0, 0.0, 0.0, 0.0, 0.0]).expect("line");
        assert!(v[0].abs() < 1e-9);
        assert!(smallest_eigenvector(&[0.0; 6]).is_none());
    }
}
