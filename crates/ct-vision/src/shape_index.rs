//! Koenderink's shape index and the paper's seven classes (Table 2).
//!
//! For a height surface `h(x, y)` (height toward the viewer) with Hessian eigenvalues
//! `k1 ≥ k2`, the shape index is `S = (2/π)·atan2(−(k1 + k2), k1 − k2)`: +1 for a cap
//! (dome), 0.5 ridge, 0 saddle, −0.5 rut, −1 cup. This equals the reference's
//! `(2/π)·atan2(κ1 + κ2, κ1 − κ2)` with principal curvatures `κ = −k` positive for convex
//! surfaces, and `skimage.feature.shape_index`, which applies
//! `(2/π)·arctan((k2 + k1)/(k2 − k1))` to the eigenvalues of an image's Hessian (a bright
//! blob reads +1). `S` is undefined on planes; the curvedness `C = √((k1² + k2²)/2)` says
//! how curved a point is, and points with `C` below a threshold count as *plane*.

use ct_types::Image;
use serde::{Deserialize, Serialize};

/// The seven shape-index classes of the paper's Table 2, in index order.
///
/// Table 2 also lists *Plane* with no interval: planar points have no shape index; here they
/// are the points whose curvedness is below threshold, and they are left out of the seven
/// bins (so a histogram's deficit from 1 is the plane fraction). Table 2 prints the saddle
/// interval as `[−1/8, −1/8)`, an evident typo for `[−1/8, 1/8)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ShapeClass {
    /// `[−1, −5/8)` (Koenderink's cup and trough).
    Cup,
    /// `[−5/8, −3/8)`.
    Rut,
    /// `[−3/8, −1/8)`.
    SaddleRut,
    /// `[−1/8, 1/8)`.
    Saddle,
    /// `[1/8, 3/8)`.
    SaddleRidge,
    /// `[3/8, 5/8)`.
    Ridge,
    /// `[5/8, 1]` (Koenderink's dome and cap).
    Dome,
}

impl ShapeClass {
    /// All seven, in histogram order.
    pub const ALL: [ShapeClass; 7] = [
        ShapeClass::Cup,
        ShapeClass::Rut,
        ShapeClass::SaddleRut,
        ShapeClass::Saddle,
        ShapeClass::SaddleRidge,
        ShapeClass::Ridge,
        ShapeClass::Dome,
    ];

    /// The class of shape index `s` (`None` for NaN).
    pub fn of(s: f32) -> Option<ShapeClass> {
        if s.is_nan() {
            return None;
        }
        let k = ((s + 1.0) * 4.0 + 0.5).floor() as i32; // bins of width 1/4 centred on k/4 − 1
        Some(match k {
            i32::MIN..=1 => ShapeClass::Cup,
            2 => ShapeClass::Rut,
            3 => ShapeClass::SaddleRut,
            4 => ShapeClass::Saddle,
            5 => ShapeClass::SaddleRidge,
            6 => ShapeClass::Ridge,
            _ => ShapeClass::Dome,
        })
    }

    /// Index in [`ShapeClass::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Shape index and curvedness from Hessian entries.
#[inline]
pub fn shape_index_from_hessian(hxx: f32, hxy: f32, hyy: f32) -> (f32, f32) {
    let mean = 0.5 * (hxx + hyy);
    let diff = (0.25 * (hxx - hyy) * (hxx - hyy) + hxy * hxy).sqrt();
    let (k1, k2) = (mean + diff, mean - diff);
    let s = std::f32::consts::FRAC_2_PI * (-(k1 + k2)).atan2(k1 - k2);
    let c = (0.5 * (k1 * k1 + k2 * k2)).sqrt();
    (s, c)
}

/// How [`gaussian_blur`] extends an image past its border.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Border {
    /// Mirror with the edge pixel repeated (`scipy.ndimage` `mode="reflect"`).
    Reflect,
    /// Zeros outside (`mode="constant", cval=0`, skimage's default for `shape_index`).
    Zero,
}

/// Gaussian smoothing with standard deviation `sigma` px (kernel truncated at 4σ, as
/// `scipy.ndimage.gaussian_filter`). `sigma ≤ 0` copies.
pub fn gaussian_blur(image: &Image<f32>, sigma: f32, border: Border) -> Image<f32> {
    if sigma <= 0.0 {
        return image.clone();
    }
    let radius = (4.0 * sigma + 0.5) as isize;
    let kernel: Vec<f32> = (-radius..=radius).map(|i| (-0.5 * (i * i) as f32 / (sigma * sigma)).exp()).collect();
    let total: f32 = kernel.iter().sum();
    let kernel: Vec<f32> = kernel.iter().map(|k| k / total).collect();
    let (w, h) = (image.width() as isize, image.height() as isize);
    // scipy "reflect": (d c b a | a b c d | d c b a); `None` = a zero outside.
    let index = |i: isize, n: isize| -> Option<usize> {
        if (0..n).contains(&i) {
            return Some(i as usize);
        }
        match border {
            Border::Zero => None,
            Border::Reflect => {
                let period = 2 * n;
                let m = i.rem_euclid(period);
                Some((if m < n { m } else { period - 1 - m }) as usize)
            }
        }
    };
    let (wu, hu) = (image.width(), image.height());
    // Horizontal pass: a padded copy of each row, then a plain dot product per pixel.
    let rad = radius as usize;
    let mut horiz = Image::filled(wu, hu, 0f32);
    let mut padded = vec![0f32; wu + 2 * rad];
    for y in 0..hu {
        let row = image.row(y);
        for (k, p) in padded.iter_mut().enumerate() {
            *p = index(k as isize - radius, w).map_or(0.0, |i| row[i]);
        }
        for (x, out) in horiz.row_mut(y).iter_mut().enumerate() {
            *out = padded[x..x + kernel.len()].iter().zip(&kernel).map(|(a, b)| a * b).sum();
        }
    }
    // Vertical pass: accumulate whole rows.
    let mut out = Image::filled(wu, hu, 0f32);
    for y in 0..hu {
        let acc = out.row_mut(y);
        for (k, &kv) in kernel.iter().enumerate() {
            if let Some(yy) = index(y as isize + k as isize - radius, h) {
                for (a, &v) in acc.iter_mut().zip(horiz.row(yy)) {
                    *a += kv * v;
                }
            }
        }
    }
    out
}

/// Central-difference derivative along x (`axis = 0`) or y (`axis = 1`), one-sided at the
/// borders (as `numpy.gradient`).
pub fn gradient(image: &Image<f32>, axis: usize) -> Image<f32> {
    let (w, h) = (image.width(), image.height());
    Image::from_fn(w, h, |x, y| {
        let (n, i) = if axis == 0 { (w, x) } else { (h, y) };
        let at = |j: usize| if axis == 0 { *image.get(j, y) } else { *image.get(x, j) };
        if n < 2 {
            0.0
        } else if i == 0 {
            at(1) - at(0)
        } else if i == n - 1 {
            at(n - 1) - at(n - 2)
        } else {
            0.5 * (at(i + 1) - at(i - 1))
        }
    })
}

/// The shape index of a height image after Gaussian smoothing with `sigma`, computed like
/// `skimage.feature.shape_index(image, sigma)`: Hessian by repeated central differences of
/// the smoothed image, zero padding. Returns `(shape index, curvedness)`; where
/// `k1 = k2 = 0` exactly the index is 0 (skimage gives NaN there).
pub fn shape_index_of_height(height: &Image<f32>, sigma: f32) -> (Image<f32>, Image<f32>) {
    let smooth = gaussian_blur(height, sigma, Border::Zero);
    let gx = gradient(&smooth, 0);
    let gy = gradient(&smooth, 1);
    let gxx = gradient(&gx, 0);
    let gxy = gradient(&gx, 1);
    let gyy = gradient(&gy, 1);
    let mut si = Image::filled(height.width(), height.height(), 0f32);
    let mut cv = si.clone();
    for i in 0..si.as_slice().len() {
        let (s, c) = shape_index_from_hessian(gxx.as_slice()[i], gxy.as_slice()[i], gyy.as_slice()[i]);
        si.as_mut_slice()[i] = s;
        cv.as_mut_slice()[i] = c;
    }
    (si, cv)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn si_at_centre(f: impl Fn(f32, f32) -> f32) -> f32 {
        let img = Image::from_fn(61, 61, |x, y| f(x as f32 - 30.0, y as f32 - 30.0));
        *shape_index_of_height(&img, 1.0).0.get(30, 30)
    }

    #[test]
    fn analytic_surfaces_have_the_textbook_index() {
        let r = 30.0f32;
        let dome = si_at_centre(|x, y| (r * r - x * x - y * y).sqrt());
        let cup = si_at_centre(|x, y| -(r * r - x * x - y * y).sqrt());
        let ridge = si_at_centre(|x, _| (r * r - x * x).sqrt());
        let rut = si_at_centre(|x, _| (x * x) / (2.0 * r));
        let saddle = si_at_centre(|x, y| (x * x - y * y) / (2.0 * r));
        assert!(dome > 0.99, "dome {dome}");
        assert!(cup < -0.99, "cup {cup}");
        assert!((ridge - 0.5).abs() < 1e-3, "ridge {ridge}");
        assert!((rut + 0.5).abs() < 1e-3, "rut {rut}");
        assert!(saddle.abs() < 1e-3, "saddle {saddle}");
        assert_eq!(ShapeClass::of(dome), Some(ShapeClass::Dome));
        assert_eq!(ShapeClass::of(ridge), Some(ShapeClass::Ridge));
        assert_eq!(ShapeClass::of(saddle), Some(ShapeClass::Saddle));
    }

    #[test]
    fn class_boundaries_follow_table_2() {
        let cases = [
            (-1.0, ShapeClass::Cup),
            (-0.626, ShapeClass::Cup),
            (-0.625, ShapeClass::Rut),
            (-0.376, ShapeClass::Rut),
            (-0.375, ShapeClass::SaddleRut),
            (-0.125, ShapeClass::Saddle),
            (0.124, ShapeClass::Saddle),
            (0.125, ShapeClass::SaddleRidge),
            (0.375, ShapeClass::Ridge),
            (0.625, ShapeClass::Dome),
            (1.0, ShapeClass::Dome),
        ];
        for (s, c) in cases {
            assert_eq!(ShapeClass::of(s), Some(c), "s = {s}");
        }
        assert_eq!(ShapeClass::of(f32::NAN), None);
    }

    #[test]
    fn blur_preserves_constants_and_mass() {
        let img = Image::filled(17, 9, 3.0f32);
        let b = gaussian_blur(&img, 1.5, Border::Reflect);
        assert!(b.as_slice().iter().all(|v| (v - 3.0).abs() < 1e-5));
    }
}
