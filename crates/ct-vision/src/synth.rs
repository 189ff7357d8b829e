//! Synthetic test patterns drawn from analytic descriptions: filled polygons, Lambertian
//! renderings of height functions, random-dot stereo pairs with known disparity.
//!
//! The perception path never calls this module; it exists so that tests, benchmarks and
//! calibration checks (e.g. the light-direction estimator's sphere) can make inputs whose
//! right answer is known. Everything is deterministic: randomness comes from
//! [`SplitMix64`] with an explicit seed.

use ct_types::{GrayImage, Image};

/// A tiny seeded generator (SplitMix64) for test patterns.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Approximately standard normal (sum of 4 uniforms, rescaled).
    pub fn normal(&mut self) -> f64 {
        let s: f64 = (0..4).map(|_| self.unit()).sum();
        (s - 2.0) * (3.0f64).sqrt()
    }
}

/// A regular `n`-gon of circumradius `r` centred at `(cx, cy)`, first vertex at angle
/// `phase_rad` (image coordinates, `y` down).
pub fn regular_polygon(cx: f64, cy: f64, r: f64, n: usize, phase_rad: f64) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let a = phase_rad + std::f64::consts::TAU * k as f64 / n as f64;
            [cx + r * a.cos(), cy + r * a.sin()]
        })
        .collect()
}

/// A star with `points` tips of radius `outer` and notches of radius `inner`.
pub fn star(cx: f64, cy: f64, outer: f64, inner: f64, points: usize, phase_rad: f64) -> Vec<[f64; 2]> {
    (0..2 * points)
        .map(|k| {
            let a = phase_rad + std::f64::consts::PI * k as f64 / points as f64;
            let r = if k % 2 == 0 { outer } else { inner };
            [cx + r * a.cos(), cy + r * a.sin()]
        })
        .collect()
}

/// A plus-shaped cross of half length `l` and half width `w`, rotated by `phase_rad`.
pub fn cross(cx: f64, cy: f64, l: f64, w: f64, phase_rad: f64) -> Vec<[f64; 2]> {
    let p = [[l, -w], [l, w], [w, w], [w, l], [-w, l], [-w, w], [-l, w], [-l, -w], [-w, -w], [-w, -l], [w, -l], [w, -w]];
    let (s, c) = phase_rad.sin_cos();
    p.iter().map(|q| [cx + c * q[0] - s * q[1], cy + s * q[0] + c * q[1]]).collect()
}

/// Whether `(x, y)` is inside `polygon` (even-odd rule).
pub fn inside(polygon: &[[f64; 2]], x: f64, y: f64) -> bool {
    let n = polygon.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + n - 1) % n]);
        if (a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
    }
    inside
}

/// `fg` inside `polygon` (tested at pixel centres), `bg` elsewhere.
pub fn polygon_image(width: usize, height: usize, polygon: &[[f64; 2]], fg: u8, bg: u8) -> GrayImage {
    Image::from_fn(width, height, |x, y| if inside(polygon, x as f64, y as f64) { fg } else { bg })
}

/// An analytic height patch: height `h` (toward the camera) and its gradient at a pixel, or
/// `None` off the object.
pub type HeightFn<'a> = dyn Fn(f64, f64) -> Option<(f64, f64, f64)> + 'a;

/// Renders a Lambertian surface of unit albedo seen orthographically from above.
///
/// `height(x, y)` gives `(h, ∂h/∂x, ∂h/∂y)` in pixel units with `h` toward the camera (the
/// SFS height frame, see [`crate::sfs`]); `light_in_camera` points from the surface toward the
/// light in the OpenCV camera frame. Grey = `ambient + gain · max(0, n·s)`, rounded; pixels
/// where `height` is `None` get `background`.
pub fn lambertian(
    width: usize,
    height: usize,
    surface: &HeightFn<'_>,
    light_in_camera: [f64; 3],
    gain: f64,
    ambient: f64,
    background: u8,
) -> GrayImage {
    let n = (light_in_camera[0].powi(2) + light_in_camera[1].powi(2) + light_in_camera[2].powi(2)).sqrt();
    // Height frame = camera frame with z flipped (toward the camera).
    let s = [light_in_camera[0] / n, light_in_camera[1] / n, -light_in_camera[2] / n];
    Image::from_fn(width, height, |x, y| match surface(x as f64, y as f64) {
        None => background,
        Some((_, hx, hy)) => {
            let norm = (hx * hx + hy * hy + 1.0).sqrt();
            let e = ((-hx * s[0] - hy * s[1] + s[2]) / norm).max(0.0);
            (ambient + gain * e).round().clamp(0.0, 255.0) as u8
        }
    })
}

/// A sphere cap of radius `r` px centred at `(cx, cy)`: `h = √(r² − ρ²)`.
pub fn sphere(cx: f64, cy: f64, r: f64) -> impl Fn(f64, f64) -> Option<(f64, f64, f64)> {
    move |x, y| {
        let (dx, dy) = (x - cx, y - cy);
        let h2 = r * r - dx * dx - dy * dy;
        (h2 > 1e-6 * r * r).then(|| {
            let h = h2.sqrt();
            (h, -dx / h, -dy / h)
        })
    }
}

/// A smooth random texture: sum of `octaves` value-noise layers, mean 128, on a
/// `width × height` grid, sampled with bilinear interpolation at any real `x`.
pub struct Texture {
    cells: Vec<Vec<f64>>,
    sizes: Vec<usize>,
    width: usize,
    height: usize,
    contrast: f64,
}

impl Texture {
    /// A texture of the given size, seed and contrast (grey levels of standard deviation).
    pub fn new(width: usize, height: usize, seed: u64, contrast: f64) -> Self {
        let mut rng = SplitMix64(seed);
        let sizes = vec![1usize, 2, 4, 8];
        let cells = sizes
            .iter()
            .map(|&s| (0..(width / s + 2) * (height / s + 2)).map(|_| rng.normal()).collect())
            .collect();
        Self { cells, sizes, width, height, contrast }
    }

    /// Grey value at real `(x, y)`.
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        let mut v = 0.0;
        for (cells, &s) in self.cells.iter().zip(&self.sizes) {
            let gw = self.width / s + 2;
            let gh = self.height / s + 2;
            let (fx, fy) = ((x / s as f64).rem_euclid((gw - 1) as f64), (y / s as f64).clamp(0.0, (gh - 2) as f64));
            let (x0, y0) = (fx.floor() as usize, fy.floor() as usize);
            let (tx, ty) = (fx - x0 as f64, fy - y0 as f64);
            let x1 = (x0 + 1).min(gw - 1);
            let y1 = (y0 + 1).min(gh - 1);
            let at = |xx: usize, yy: usize| cells[yy * gw + xx];
            v += (at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx) * (1.0 - ty) + (at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx) * ty;
        }
        128.0 + self.contrast * v / 2.0
    }
}

/// A random-dot stereo pair: a background plane at disparity `d_bg` and a rectangle
/// `[x0, x1) × [y0, y1)` (left-image coordinates) at disparity `d_fg > d_bg`, each with its
/// own texture. Returns `(left, right, ground truth)`; the ground truth is the left-image
/// disparity, `NaN` where the left pixel is occluded in the right view.
pub fn random_dot_pair(
    width: usize,
    height: usize,
    rect: [usize; 4],
    d_bg: f64,
    d_fg: f64,
    seed: u64,
    noise: f64,
) -> (GrayImage, GrayImage, Image<f32>) {
    let bg = Texture::new(width + 128, height, seed, 40.0);
    let fg = Texture::new(width + 128, height, seed ^ 0xABCD, 40.0);
    let in_fg = |x: f64, y: usize| x >= rect[0] as f64 && x < rect[1] as f64 && y >= rect[2] && y < rect[3];
    let mut rng = SplitMix64(seed.wrapping_mul(31) + 7);
    let mut noisy = |v: f64| (v + noise * rng.normal()).round().clamp(0.0, 255.0) as u8;
    let left_f = Image::from_fn(width, height, |x, y| {
        let xf = x as f64;
        if in_fg(xf, y) { fg.sample(xf, y as f64) } else { bg.sample(xf, y as f64) }
    });
    let right_f = Image::from_fn(width, height, |x, y| {
        let xf = x as f64;
        if in_fg(xf + d_fg, y) { fg.sample(xf + d_fg, y as f64) } else { bg.sample(xf + d_bg, y as f64) }
    });
    let left = left_f.map(|&v| noisy(v));
    let right = right_f.map(|&v| noisy(v));
    let truth = Image::from_fn(width, height, |x, y| {
        let xf = x as f64;
        if in_fg(xf, y) {
            if xf - d_fg < 0.0 { f32::NAN } else { d_fg as f32 }
        } else if xf - d_bg < 0.0 || in_fg(xf - d_bg + d_fg, y) {
            f32::NAN
        } else {
            d_bg as f32
        }
    });
    (left, right, truth)
}

/// A KR16 workpiece lying upright on the table of [`table_scene`].
#[derive(Clone, Debug)]
pub struct TablePart {
    /// Cross-section (counter-clockwise, centroid at the origin), metres.
    pub section: Vec<[f64; 2]>,
    /// Rounded (dome) or pyramidal (planar facets) top.
    pub rounded: bool,
    /// Position of the centroid on the table, metres, in the camera's `x`/`y` axes.
    pub centre_m: [f64; 2],
    /// Rotation about the vertical, radians.
    pub yaw_rad: f64,
}

impl TablePart {
    /// A catalog workpiece (`ct_types::PartKind::WORKPIECES`) at a pose.
    pub fn workpiece(kind: ct_types::PartKind, centre_m: [f64; 2], yaw_rad: f64) -> Option<Self> {
        let (section, top) = kind.section_and_top()?;
        Some(Self {
            section: ct_types::parts::section_polygon(section, false).0,
            rounded: top == ct_types::Top::Rounded,
            centre_m,
            yaw_rad,
        })
    }

    /// Height above the table at table point `(x, y)`, or `None` off the part.
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let (dx, dy) = (x - self.centre_m[0], y - self.centre_m[1]);
        let reach2 = self.section.iter().map(|p| p[0] * p[0] + p[1] * p[1]).fold(0.0, f64::max);
        if dx * dx + dy * dy > reach2 {
            return None;
        }
        let (s, c) = self.yaw_rad.sin_cos();
        let local = [c * dx + s * dy, -s * dx + c * dy];
        let g = ct_types::parts::gauge(&self.section, local);
        (g < 1.0).then(|| {
            let profile = if self.rounded { (1.0 - g * g).max(0.0).sqrt() } else { 1.0 - g };
            ct_types::parts::WORKPIECE_WALL_M + ct_types::parts::WORKPIECE_TOP_M * profile
        })
    }
}

/// A rectified pair of a camera looking straight down from `camera_height_m` onto a
/// textured dark table (grey 35 ± 12) with the given parts (grey `70 + 160·max(0, n·s)`,
/// lightly textured, lit by a distant light `light_in_camera`), with σ = 1 grey-level noise. A stand-in for the
/// renderer, for tests and benchmarks.
pub fn table_scene(
    calibration: &ct_types::StereoCalibration,
    camera_height_m: f64,
    parts: &[TablePart],
    light_in_camera: [f64; 3],
    seed: u64,
) -> (GrayImage, GrayImage) {
    let cam = calibration.intrinsics;
    let (w, h) = (cam.width as usize, cam.height as usize);
    let ln = (light_in_camera[0].powi(2) + light_in_camera[1].powi(2) + light_in_camera[2].powi(2)).sqrt();
    let s = [light_in_camera[0] / ln, light_in_camera[1] / ln, -light_in_camera[2] / ln];
    let table_tex = Texture::new(1024, 1024, seed ^ 0x7AB1E, 12.0);
    let part_tex = Texture::new(1024, 1024, seed ^ 0x9A27, 5.0);
    let texel_per_m = 1500.0;
    let height_of = |x: f64, y: f64| parts.iter().filter_map(|p| p.height_at(x, y)).fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))));
    let render = |camera_x: f64, noise_seed: u64| {
        let mut rng = SplitMix64(noise_seed);
        Image::from_fn(w, h, |u, v| {
            let (rx, ry) = ((u as f64 - cam.cx) / cam.fx, (v as f64 - cam.cy) / cam.fy);
            // Fixed-point search for the depth of the first surface along the ray.
            let mut z = camera_height_m;
            let mut hit = None;
            for _ in 0..6 {
                let (x, y) = (camera_x + rx * z, ry * z);
                hit = height_of(x, y);
                z = camera_height_m - hit.unwrap_or(0.0);
            }
            let (x, y) = (camera_x + rx * z, ry * z);
            let grey = match hit {
                None => 35.0 + table_tex.sample(x * texel_per_m + 512.0, (y * texel_per_m + 512.0).rem_euclid(1000.0)) - 128.0,
                Some(hz) => {
                    let e = 1e-4;
                    let hx = (height_of(x + e, y).unwrap_or(hz) - height_of(x - e, y).unwrap_or(hz)) / (2.0 * e);
                    let hy = (height_of(x, y + e).unwrap_or(hz) - height_of(x, y - e).unwrap_or(hz)) / (2.0 * e);
                    let n = (hx * hx + hy * hy + 1.0).sqrt();
                    let shade = ((-hx * s[0] - hy * s[1] + s[2]) / n).max(0.0);
                    let t = part_tex.sample(x * texel_per_m + 512.0, (y * texel_per_m + 512.0).rem_euclid(1000.0)) - 128.0;
                    70.0 + 160.0 * shade + t
                }
            };
            (grey + rng.normal()).round().clamp(0.0, 255.0) as u8
        })
    };
    (render(0.0, seed.wrapping_mul(3) + 1), render(calibration.baseline_m, seed.wrapping_mul(5) + 2))
}
