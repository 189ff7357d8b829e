//! The calibration curve: depth as a monotone function of the focus ratio.
//!
//! Knots `(q_k, 1/z_k)` from the plate views are joined by a monotone cubic Hermite
//! interpolant (Fritsch–Carlson tangents), so the curve passes through every plate, never
//! overshoots between them and stays monotone where the data are. Inverse depth is
//! interpolated rather than depth because the blur-circle diameter of a thin lens is affine
//! in `1/z`, so `1/z(q)` is the smoother of the two. For speed, [`DenseCurve`] tabulates the
//! interpolant on a uniform grid of `q` once per call.

/// Number of samples of the dense table.
const DENSE_SAMPLES: usize = 2048;

/// Monotone cubic Hermite interpolant through `(x_k, y_k)`, `x` strictly increasing.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Monotone {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl Monotone {
    /// The interpolant through the knots (`x` strictly increasing, at least two knots; the
    /// caller checks).
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        let n = x.len();
        let d: Vec<f64> = (0..n - 1)
            .map(|k| (y[k + 1] - y[k]) / (x[k + 1] - x[k]))
            .collect();
        let h: Vec<f64> = (0..n - 1).map(|k| x[k + 1] - x[k]).collect();
        // Three-point tangents (exact for quadratics), one-sided at the ends.
        let mut m = vec![0.0; n];
        if n == 2 {
            m = vec![d[0]; 2];
        } else {
            m[0] = ((2.0 * h[0] + h[1]) * d[0] - h[0] * d[1]) / (h[0] + h[1]);
            let (a, b) = (h[n - 2], h[n - 3]);
            m[n - 1] = ((2.0 * a + b) * d[n - 2] - a * d[n - 3]) / (a + b);
            for k in 1..n - 1 {
                m[k] = if d[k - 1] * d[k] <= 0.0 {
                    0.0
                } else {
                    (h[k] * d[k - 1] + h[k - 1] * d[k]) / (h[k - 1] + h[k])
                };
            }
            // An end tangent against the data's direction would overshoot.
            for (k, dk) in [(0, d[0]), (n - 1, d[n - 2])] {
                if m[k] * dk < 0.0 {
                    m[k] = 0.0;
                }
            }
        }
        // Fritsch–Carlson: limit the tangents so that each cubic piece stays monotone.
        for k in 0..n - 1 {
            if d[k] == 0.0 {
                m[k] = 0.0;
                m[k + 1] = 0.0;
                continue;
            }
            let (a, b) = (m[k] / d[k], m[k + 1] / d[k]);
            let r = a * a + b * b;
            if r > 9.0 {
                let t = 3.0 / r.sqrt();
                m[k] = t * a * d[k];
                m[k + 1] = t * b * d[k];
            }
        }
        Self { x, y, m }
    }

    /// Range of `x` covered.
    pub fn domain(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// The interpolant at `t` (clamped to the domain).
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        let t = t.clamp(self.x[0], self.x[n - 1]);
        let k = self.x.partition_point(|&v| v <= t).clamp(1, n - 1) - 1;
        let h = self.x[k + 1] - self.x[k];
        let s = (t - self.x[k]) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        h00 * self.y[k] + h10 * h * self.m[k] + h01 * self.y[k + 1] + h11 * h * self.m[k + 1]
    }
}

/// A uniform table of depth over the covered range of `q`, linearly interpolated (each
/// entry holds its value and the step to the next).
#[derive(Clone, Debug)]
pub(crate) struct DenseCurve {
    q0: f32,
    q1: f32,
    scale: f32,
    table: Vec<[f32; 2]>,
}

impl DenseCurve {
    /// Tabulates `z = 1 / inverse_depth(q)`.
    pub fn of(inverse_depth: &Monotone) -> Self {
        let (q0, q1) = inverse_depth.domain();
        let step = (q1 - q0) / (DENSE_SAMPLES - 1) as f64;
        let depth: Vec<f32> = (0..DENSE_SAMPLES)
            .map(|i| (1.0 / inverse_depth.eval(q0 + step * i as f64)) as f32)
            .collect();
        let table = (0..DENSE_SAMPLES)
            .map(|i| {
                [
                    depth[i],
                    if i + 1 < DENSE_SAMPLES {
                        depth[i + 1] - depth[i]
                    } else {
                        0.0
                    },
                ]
            })
            .collect();
        Self {
            q0: q0 as f32,
            q1: q1 as f32,
            scale: (1.0 / step) as f32,
            table,
        }
    }

    /// Depth at `q`, or `None` outside the covered range.
    #[inline]
    pub fn depth(&self, q: f32) -> Option<f32> {
        if !(q >= self.q0 && q <= self.q1) {
            return None;
        }
        let t = (q - self.q0) * self.scale;
        // t ∈ [0, DENSE_SAMPLES − 1]: the 32-bit conversion is the cheap one.
        let i = (t as i32).clamp(0, DENSE_SAMPLES as i32 - 2) as usize;
        let f = t - i as f32;
        let [d, step] = self.table[i];
        Some(d + f * step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_the_knots_and_stays_monotone() {
        let x = vec![-0.5, -0.2, 0.0, 0.1, 0.6];
        let y = vec![1.0, 1.1, 1.5, 1.52, 2.0];
        let c = Monotone::new(x.clone(), y.clone());
        for (a, b) in x.iter().zip(&y) {
            assert!((c.eval(*a) - b).abs() < 1e-12);
        }
        let mut last = f64::NEG_INFINITY;
        for i in 0..=1000 {
            let v = c.eval(-0.5 + 1.1 * f64::from(i) / 1000.0);
            assert!(v >= last - 1e-12, "not monotone at step {i}");
            last = v;
        }
    }

    #[test]
    fn reproduces_a_smooth_curve_between_the_knots() {
        // 1/z against q sampled at 8 knots: a cubic piece reproduces it to 1e-4 relative.
        let f = |q: f64| 1.2 + 0.3 * q + 0.1 * q * q;
        let x: Vec<f64> = (0..8).map(|k| -0.6 + 0.17 * f64::from(k)).collect();
        let c = Monotone::new(x.clone(), x.iter().map(|&q| f(q)).collect());
        let dense = DenseCurve::of(&c);
        for i in 0..100 {
            let q = -0.6 + 1.19 * f64::from(i) / 99.0;
            assert!(((c.eval(q) - f(q)) / f(q)).abs() < 1e-4);
            let z = f64::from(dense.depth(q as f32).expect("in range"));
            assert!((z * f(q) - 1.0).abs() < 2e-4, "q {q}: z {z}");
        }
        assert_eq!(dense.depth(0.7), None);
        assert_eq!(dense.depth(f32::NAN), None);
    }

    #[test]
    fn decreasing_data_give_a_decreasing_curve() {
        let c = Monotone::new(vec![0.0, 1.0, 2.0, 3.0], vec![4.0, 3.0, 2.9, 0.0]);
        let v: Vec<f64> = (0..=30).map(|i| c.eval(f64::from(i) / 10.0)).collect();
        assert!(v.windows(2).all(|p| p[1] <= p[0] + 1e-12));
    }
}
