//! Synthetic test images (tests and benches only): filled polygons, Gaussian blur, camera
//! noise from a seeded stream.

use ct_types::{GrayImage, Image, stream_rng};
use rand::RngExt;

/// A polygon (vertices in pixels, either orientation) with its grey level.
pub struct Polygon {
    /// Vertices `(x, y)`.
    pub vertices: Vec<[f64; 2]>,
    /// Grey level inside.
    pub grey: f64,
}

/// Whether `(x, y)` is inside `poly` (even–odd rule).
fn inside(poly: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut c = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0] {
            c = !c;
        }
    }
    c
}

/// `background` with the polygons painted in order, 4 × 4 samples per pixel (pixel
/// `(x, y)` covers `[x − ½, x + ½] × [y − ½, y + ½]`).
pub fn polygons(w: usize, h: usize, background: f64, polys: &[Polygon]) -> Image<f32> {
    Image::from_fn(w, h, |x, y| {
        let mut sum = 0.0;
        for sy in 0..4 {
            for sx in 0..4 {
                let (px, py) = (
                    x as f64 - 0.375 + 0.25 * f64::from(sx),
                    y as f64 - 0.375 + 0.25 * f64::from(sy),
                );
                let mut v = background;
                for p in polys {
                    if inside(&p.vertices, px, py) {
                        v = p.grey;
                    }
                }
                sum += v;
            }
        }
        (sum / 16.0) as f32
    })
}

/// Separable Gaussian blur, edges clamped.
pub fn blur(img: &Image<f32>, sigma: f64) -> Image<f32> {
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let ks: f64 = k.iter().sum();
    let (w, h) = (img.width() as isize, img.height() as isize);
    let pass = |src: &Image<f32>, dx: isize, dy: isize| {
        Image::from_fn(w as usize, h as usize, |x, y| {
            let mut s = 0.0;
            for (j, kj) in k.iter().enumerate() {
                let o = j as isize - r;
                let xx = (x as isize + o * dx).clamp(0, w - 1) as usize;
                let yy = (y as isize + o * dy).clamp(0, h - 1) as usize;
                s += kj * f64::from(*src.get(xx, yy));
            }
            (s / ks) as f32
        })
    };
    pass(&pass(img, 1, 0), 0, 1)
}

/// Adds Gaussian noise of `sigma` grey levels (stream `"synth/noise"` of `seed`) and
/// quantises to 8 bits.
pub fn noisy(img: &Image<f32>, sigma: f64, seed: u64) -> GrayImage {
    let mut rng = stream_rng(seed, "synth/noise");
    img.map(|&v| {
        // Box–Muller from two uniforms.
        let (u1, u2): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random_range(0.0..1.0));
        let n = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        (f64::from(v) + sigma * n).round().clamp(0.0, 255.0) as u8
    })
}

/// Convex hull (monotone chain) of `pts`.
fn hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut lower: Vec<[f64; 2]> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<[f64; 2]> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The kind of image the peer benchmark's Canny runs on (`skimage_features.py`): 30 convex
/// hulls of 3–6 random points with random grey levels on grey 100, Gaussian blur σ = 1,
/// noise σ = 3, 8 bits.
pub fn peer_like_image(w: usize, h: usize, seed: u64) -> GrayImage {
    let mut rng = stream_rng(seed, "synth/polygons");
    let polys: Vec<Polygon> = (0..30)
        .map(|_| {
            let n = rng.random_range(3..7);
            let pts = (0..n)
                .map(|_| {
                    [
                        rng.random_range(0.0..w as f64),
                        rng.random_range(0.0..h as f64),
                    ]
                })
                .collect();
            Polygon {
                vertices: hull(pts),
                grey: f64::from(rng.random_range(0u32..256)),
            }
        })
        .collect();
    noisy(&blur(&polygons(w, h, 100.0, &polys), 1.0), 3.0, seed)
}
