//! Shape from shading (paper §4, reference §4): a needle map by the Worthington–Hancock
//! scheme, its Hessian, the shape-index map, and the paper's 175-element SFS vector.
//!
//! # Frames
//! The light direction is given in the **camera frame** (OpenCV: `x` right, `y` down, `z`
//! forward), pointing from the scene toward the light: a lamp at the camera is `(0, 0, −1)`.
//! Internally normals live in the *height frame*: `x` right, `y` down, `h` toward the camera
//! (the camera frame with `z` flipped), where a surface `h(x, y)` has the outward normal
//! `(−h_x, −h_y, 1)/‖·‖` and convex bumps (domes) have positive shape index.
//!
//! # Algorithm
//! 1. Irradiance `E = (I − ambient)/(albedo − ambient)`, clamped to `[0, 1]`; `albedo` is the
//!    grey level of a surface facing the light, from the calibration or, if absent, the
//!    brightest (99th percentile) pixel of the region.
//! 2. Initial normals (paper §4.1–4.2): the image as a topographic surface, `n ∝ (−g·p, −g·q, 1)`
//!    with `(p, q)` the Sobel gradient of `E` and `g` = [`SfsConfig::gradient_gain`], then
//!    put on the reflectance cone (below).
//! 3. `iterations` times: smooth the needle map (mean of the 3×3 neighbours inside the region,
//!    renormalised), then rotate every normal back onto its reflectance cone — the cone of
//!    axis `s` and half-angle `arccos E` — about `n̄ × s`, by `arccos(n̄·s) − arccos E`, so that
//!    `n·s = E` holds exactly (Worthington & Hancock 1999).
//! 4. Surface gradient `(h_x, h_y) = (−n_x/n_h, −n_y/n_h)`, smoothed by a Gaussian of
//!    [`SfsConfig::hessian_sigma`]; its derivatives are the Hessian of the recovered surface
//!    (no integration needed), whose eigenvalues give the shape index and curvedness.
//! 5. The histogram over the seven classes of Table 2, each value the fraction of the
//!    region's pixels in that class (planar pixels, curvedness below
//!    [`SfsConfig::plane_threshold`] relative to the region's size, are in no class), each
//!    repeated 25 times.
//!
//! # Limitations
//! One distant light and Lambertian reflectance are assumed (a point lamp near the parts
//! gives a direction that varies over the table). SFS is ill-posed: under a light along the
//! viewing direction a saddle and a dome give the same image, and the smoothing prior then
//! prefers the convex reading; an oblique light breaks the ambiguity (see the tests).

use ct_types::{GrayImage, Image};
use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError, check_nonempty};
use crate::segment::{BBox, Blob};
use crate::shape_index::{Border, ShapeClass, gaussian_blur, gradient, shape_index_from_hessian};

/// Elements of the SFS part of the descriptor: 7 classes × 25.
pub const SFS_LEN: usize = 175;
/// Repetitions of each class value.
pub const SFS_REPEAT: usize = 25;

/// The light the SFS assumes: a distant source.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightCalibration {
    /// Unit vector from the scene toward the light, camera frame (OpenCV axes).
    pub direction_in_camera: [f64; 3],
    /// Grey level of a surface facing the light (albedo × gain + ambient); `None` = take
    /// the 99th percentile of each region.
    pub albedo_grey: Option<f32>,
    /// Grey level of an unlit surface (ambient light and black level).
    pub ambient_grey: f32,
}

impl LightCalibration {
    /// A light along the camera's viewing direction, albedo from each region, no ambient.
    pub fn from_camera() -> Self {
        Self { direction_in_camera: [0.0, 0.0, -1.0], albedo_grey: None, ambient_grey: 0.0 }
    }

    /// Checks the direction (finite, non-zero, facing the scene side: `z < 0`) and levels.
    pub fn validate(&self) -> Result<()> {
        let d = self.direction_in_camera;
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if !(n.is_finite() && n > 1e-9) || d[2] >= 0.0 {
            return Err(VisionError::Config {
                field: "LightCalibration.direction_in_camera",
                value: format!("{d:?}"),
                expected: "a finite non-zero vector toward the camera side (z < 0)",
            });
        }
        if !self.ambient_grey.is_finite() || self.albedo_grey.is_some_and(|a| !(a.is_finite() && a > self.ambient_grey)) {
            return Err(VisionError::Config {
                field: "LightCalibration.albedo_grey",
                value: format!("{:?} (ambient {})", self.albedo_grey, self.ambient_grey),
                expected: "finite, albedo above ambient",
            });
        }
        Ok(())
    }

    /// The unit light direction in the height frame.
    pub fn direction_in_height_frame(&self) -> [f32; 3] {
        let d = self.direction_in_camera;
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [(d[0] / n) as f32, (d[1] / n) as f32, (-d[2] / n) as f32]
    }
}

/// Parameters of the SFS.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SfsConfig {
    /// Smoothing-and-rotation iterations.
    pub iterations: usize,
    /// Smoothing by integrability: per iteration, this many Gauss–Seidel sweeps of the
    /// least-squares surface fitted to the needle map, whose normals are the smoothed needle
    /// map. 0 = the plain 3×3 mean of Worthington & Hancock's simplest scheme.
    pub integrability_sweeps: usize,
    /// Weight of the integrable surface's normal against the 3×3 mean in the smoothing step.
    pub integrability_weight: f32,
    /// Fraction of the rotation onto the reflectance cone applied per iteration (1 = the
    /// full Worthington–Hancock rotation; smaller values damp the data term so that the
    /// smoothing can move normals around their cones).
    pub cone_step: f32,
    /// Gain `g` on the Sobel gradient of `E` in the initial normals `(−g·p, −g·q, 1)`.
    pub gradient_gain: f32,
    /// Pixels of the region's rim left out (the silhouette edge has meaningless gradients).
    pub border_erosion_px: usize,
    /// Gaussian σ (px) applied to the irradiance inside the region before anything else
    /// (0 = none): suppresses noise and fine texture, which SFS would read as shape.
    pub image_sigma: f32,
    /// Gaussian σ (px) applied to the recovered gradient field before differentiating.
    pub hessian_sigma: f32,
    /// Scale-free plane threshold: a pixel is planar when its curvedness (1/px) times the
    /// region's equivalent radius `√(area/π)` (px) is below this. A sphere filling the
    /// region scores 1; 0.7 is tuned on the synthetic KR16 scenes (the pyramidal facets'
    /// recovered curvature is not exactly zero).
    pub plane_threshold: f32,
}

impl SfsConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        let check = |field: &'static str, v: f32, ok: bool, expected: &'static str| {
            if v.is_finite() && ok { Ok(()) } else { Err(VisionError::Config { field, value: v.to_string(), expected }) }
        };
        check("SfsConfig.cone_step", self.cone_step, self.cone_step > 0.0 && self.cone_step <= 1.0, "in (0, 1]")?;
        check("SfsConfig.integrability_weight", self.integrability_weight, (0.0..=1.0).contains(&self.integrability_weight), "in [0, 1]")?;
        check("SfsConfig.gradient_gain", self.gradient_gain, self.gradient_gain >= 0.0, ">= 0")?;
        check("SfsConfig.image_sigma", self.image_sigma, (0.0..=20.0).contains(&self.image_sigma), "in [0, 20] px")?;
        check("SfsConfig.hessian_sigma", self.hessian_sigma, (0.0..=20.0).contains(&self.hessian_sigma), "in [0, 20] px")?;
        check("SfsConfig.plane_threshold", self.plane_threshold, self.plane_threshold >= 0.0, ">= 0")?;
        if self.iterations > 10_000 || self.integrability_sweeps > 1000 {
            return Err(VisionError::Config {
                field: "SfsConfig.iterations",
                value: format!("{} × {} sweeps", self.iterations, self.integrability_sweeps),
                expected: "at most 10000 iterations of at most 1000 sweeps",
            });
        }
        Ok(())
    }
}

impl Default for SfsConfig {
    fn default() -> Self {
        Self { iterations: 100, integrability_sweeps: 10, integrability_weight: 0.3, cone_step: 1.0, gradient_gain: 1.0, border_erosion_px: 2, image_sigma: 0.0, hessian_sigma: 1.0, plane_threshold: 0.7 }
    }
}

/// A needle map over a rectangular window of the image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NeedleMap {
    /// The window in image coordinates.
    pub window: BBox,
    /// Unit normals in the height frame, row-major over the window (`[0, 0, 1]` outside the
    /// region).
    pub normals: Image<[f32; 3]>,
    /// Region pixels inside the window.
    pub mask: Image<bool>,
}

/// Shape-index analysis of a region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SfsResult {
    /// The recovered needle map.
    pub needle_map: NeedleMap,
    /// Shape index over the window (`NaN` outside the analysed region).
    pub shape_index: Image<f32>,
    /// Curvedness over the window, 1/px (`NaN` outside).
    pub curvedness: Image<f32>,
    /// Fraction of the analysed pixels in each class of [`ShapeClass::ALL`].
    pub class_fractions: [f32; 7],
    /// Fraction of analysed pixels that are planar.
    pub plane_fraction: f32,
    /// Pixels analysed.
    pub pixels: usize,
}

impl SfsResult {
    /// The 175-element SFS vector: each class fraction repeated 25 times. Values in [0, 1].
    pub fn vector(&self) -> [f32; SFS_LEN] {
        let mut v = [0f32; SFS_LEN];
        for (k, &f) in self.class_fractions.iter().enumerate() {
            v[k * SFS_REPEAT..(k + 1) * SFS_REPEAT].fill(f);
        }
        v
    }
}

/// Rotates `n` about `n × s` onto the cone `n·s = e`, returning the unit normal
/// `cos α · s + sin α · u` with `u` the unit part of `n` orthogonal to `s`; `fallback` is
/// used for `u` when `n` is parallel to `s`.
#[inline]
fn onto_cone(n: [f32; 3], s: [f32; 3], e: f32, fallback: [f32; 3]) -> [f32; 3] {
    let d = n[0] * s[0] + n[1] * s[1] + n[2] * s[2];
    let mut u = [n[0] - d * s[0], n[1] - d * s[1], n[2] - d * s[2]];
    let mut len = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    if len < 1e-6 {
        u = fallback;
        len = 1.0;
    }
    let (ca, sa) = (e, (1.0 - e * e).max(0.0).sqrt());
    [ca * s[0] + sa * u[0] / len, ca * s[1] + sa * u[1] / len, ca * s[2] + sa * u[2] / len]
}

/// Runs the SFS on `image` over the pixels of `mask` (image-sized), restricted to `window`.
pub fn needle_map(
    image: &GrayImage,
    region: &dyn Fn(usize, usize) -> bool,
    window: BBox,
    light: &LightCalibration,
    config: &SfsConfig,
) -> Result<NeedleMap> {
    check_nonempty("image", image)?;
    light.validate()?;
    config.validate()?;
    if window.x1 >= image.width() || window.y1 >= image.height() || window.x0 > window.x1 || window.y0 > window.y1 {
        return Err(VisionError::Config { field: "window", value: format!("{window:?}"), expected: "inside the image" });
    }
    let (w, h) = (window.width(), window.height());
    let mask = Image::from_fn(w, h, |x, y| region(x + window.x0, y + window.y0));
    let s = light.direction_in_height_frame();
    // Irradiance.
    let grey = |x: usize, y: usize| f32::from(*image.get(x + window.x0, y + window.y0));
    let albedo = match light.albedo_grey {
        Some(a) => a,
        None => {
            let mut v: Vec<f32> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| *mask.get(x, y)).map(|(x, y)| grey(x, y)).collect();
            if v.is_empty() {
                return Err(VisionError::TooFewPixels { what: "sfs region", got: 0, need: 1 });
            }
            v.sort_by(f32::total_cmp);
            v[((v.len() - 1) as f32 * 0.99) as usize].max(light.ambient_grey + 1.0)
        }
    };
    let span = albedo - light.ambient_grey;
    let e = Image::from_fn(w, h, |x, y| ((grey(x, y) - light.ambient_grey) / span).clamp(0.0, 1.0));
    // Optional pre-smoothing against sensor noise and fine albedo texture, inside the region
    // only (normalised convolution, so the dark background does not bleed in).
    let e = if config.image_sigma > 0.0 {
        let weight = mask.map(|&m| if m { 1.0f32 } else { 0.0 });
        let masked = Image::from_fn(w, h, |x, y| if *mask.get(x, y) { *e.get(x, y) } else { 0.0 });
        let num = gaussian_blur(&masked, config.image_sigma, Border::Zero);
        let den = gaussian_blur(&weight, config.image_sigma, Border::Zero);
        Image::from_fn(w, h, |x, y| if *den.get(x, y) > 1e-6 { (*num.get(x, y) / *den.get(x, y)).clamp(0.0, 1.0) } else { *e.get(x, y) })
    } else {
        e
    };
    // Sobel of E (÷8: a unit ramp has gradient 1), replicated borders.
    let at = |x: isize, y: isize| *e.get(x.clamp(0, w as isize - 1) as usize, y.clamp(0, h as isize - 1) as usize);
    let g = config.gradient_gain;
    // Fallback direction for `u`: the viewer's direction orthogonalised, or x.
    let fallback = {
        let z = [0.0f32, 0.0, 1.0];
        let d = s[2];
        let u = [-d * s[0], -d * s[1], 1.0 - d * s[2]];
        let l = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        if l > 1e-3 { [u[0] / l, u[1] / l, u[2] / l] } else { [1.0, 0.0, z[2] * 0.0] }
    };
    let mut normals = Image::from_fn(w, h, |x, y| {
        if !*mask.get(x, y) {
            return [0.0, 0.0, 1.0];
        }
        let (xi, yi) = (x as isize, y as isize);
        let p = (at(xi + 1, yi - 1) - at(xi - 1, yi - 1) + 2.0 * (at(xi + 1, yi) - at(xi - 1, yi)) + at(xi + 1, yi + 1) - at(xi - 1, yi + 1)) / 8.0;
        let q = (at(xi - 1, yi + 1) - at(xi - 1, yi - 1) + 2.0 * (at(xi, yi + 1) - at(xi, yi - 1)) + at(xi + 1, yi + 1) - at(xi + 1, yi - 1)) / 8.0;
        onto_cone([-g * p, -g * q, 1.0], s, *e.get(x, y), fallback)
    });
    // Smoothing and rotation back onto the cones.
    let mut height = Image::filled(w, h, 0f32);
    let mut next = normals.clone();
    for _ in 0..config.iterations {
        if config.integrability_sweeps > 0 {
            fit_surface(&normals, &mask, &mut height, config.integrability_sweeps);
        }
        let m = mask.as_slice();
        let nm = normals.as_slice();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if !m[i] {
                    continue;
                }
                let mut acc = [0f32; 3];
                for yy in y.saturating_sub(1)..(y + 2).min(h) {
                    for xx in x.saturating_sub(1)..(x + 2).min(w) {
                        let j = yy * w + xx;
                        if m[j] {
                            let n = nm[j];
                            acc = [acc[0] + n[0], acc[1] + n[1], acc[2] + n[2]];
                        }
                    }
                }
                let smooth = if config.integrability_sweeps > 0 {
                    // The neighbourhood mean pulled toward the integrable surface's normal.
                    let l = (acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]).sqrt().max(1e-9);
                    let sn = surface_normal(&height, &mask, x, y);
                    let k = config.integrability_weight;
                    [(1.0 - k) * acc[0] / l + k * sn[0], (1.0 - k) * acc[1] / l + k * sn[1], (1.0 - k) * acc[2] / l + k * sn[2]]
                } else {
                    acc
                };
                let on = onto_cone(smooth, s, *e.get(x, y), nm[i]);
                let k = config.cone_step;
                let len = (smooth[0] * smooth[0] + smooth[1] * smooth[1] + smooth[2] * smooth[2]).sqrt().max(1e-9);
                let mv = [
                    (1.0 - k) * smooth[0] / len + k * on[0],
                    (1.0 - k) * smooth[1] / len + k * on[1],
                    (1.0 - k) * smooth[2] / len + k * on[2],
                ];
                let ml = (mv[0] * mv[0] + mv[1] * mv[1] + mv[2] * mv[2]).sqrt().max(1e-9);
                next.set(x, y, [mv[0] / ml, mv[1] / ml, mv[2] / ml]);
            }
        }
        std::mem::swap(&mut normals, &mut next);
    }
    Ok(NeedleMap { window, normals, mask })
}

/// Slope limit of recovered surfaces (normals within ~87° of the view).
const MAX_SLOPE: f32 = 20.0;

/// The surface gradient `(h_x, h_y)` of a unit normal in the height frame.
#[inline]
fn slope_of(n: &[f32; 3]) -> (f32, f32) {
    let nz = n[2].max(1.0 / MAX_SLOPE);
    ((-n[0] / nz).clamp(-MAX_SLOPE, MAX_SLOPE), (-n[1] / nz).clamp(-MAX_SLOPE, MAX_SLOPE))
}

/// Least-squares surface for a needle map: `sweeps` Gauss–Seidel (SOR) sweeps, warm-started
/// from `height`, on `Σ_edges (h_j − h_i − ĝ_ij)²` over 4-neighbour edges inside `mask`, with
/// `ĝ_ij` the mean of the two pixels' slopes along the edge.
fn fit_surface(normals: &Image<[f32; 3]>, mask: &Image<bool>, height: &mut Image<f32>, sweeps: usize) {
    const OMEGA: f32 = 1.7;
    let (w, h) = (mask.width(), mask.height());
    let slopes: Vec<(f32, f32)> = normals.as_slice().iter().map(slope_of).collect();
    // Steep normals (the limb of a sphere) carry unreliable, huge slopes: edges are weighted
    // by the product of their pixels' cos(slant).
    let weight: Vec<f32> = normals.as_slice().iter().map(|n| n[2].max(0.0)).collect();
    let m = mask.as_slice();
    // Per region pixel, in raster order: its index, 4 neighbours (weight 0 when absent), the
    // constant part of its update and 1/Σw. The sweep is then h_i ← h_i + ω((Σ w_ij h_j + c_i)/Σw − h_i).
    struct Row {
        i: usize,
        j: [usize; 4],
        wj: [f32; 4],
        c: f32,
        inv: f32,
    }
    let mut rows: [Vec<Row>; 2] = [Vec::new(), Vec::new()];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !m[i] {
                continue;
            }
            let (px, qy) = slopes[i];
            let mut r = Row { i, j: [i; 4], wj: [0.0; 4], c: 0.0, inv: 0.0 };
            let mut deg = 0f32;
            let neighbours = [
                (x + 1 < w, i + 1, true, 1.0f32),
                (x > 0, i.wrapping_sub(1), true, -1.0),
                (y + 1 < h, i + w, false, 1.0),
                (y > 0, i.wrapping_sub(w), false, -1.0),
            ];
            for (k, &(ok, j, along_x, sign)) in neighbours.iter().enumerate() {
                if ok && m[j] {
                    let g = if along_x { 0.5 * (px + slopes[j].0) } else { 0.5 * (qy + slopes[j].1) };
                    let wij = weight[i] * weight[j] + 1e-4;
                    r.j[k] = j;
                    r.wj[k] = wij;
                    r.c -= wij * sign * g;
                    deg += wij;
                }
            }
            if deg > 0.0 {
                r.inv = 1.0 / deg;
                rows[(x + y) % 2].push(r);
            }
        }
    }
    // Red-black ordering: pixels of one colour only read the other's, so each half-sweep has
    // no dependency chain.
    let hs = height.as_mut_slice();
    for _ in 0..sweeps {
        for colour in &rows {
            for r in colour {
                let sum = r.wj[0] * hs[r.j[0]] + r.wj[1] * hs[r.j[1]] + r.wj[2] * hs[r.j[2]] + r.wj[3] * hs[r.j[3]] + r.c;
                let old = hs[r.i];
                hs[r.i] = old + OMEGA * (sum * r.inv - old);
            }
        }
    }
}

/// The unit normal of `height` at `(x, y)` from central differences inside `mask`
/// (one-sided at its edge).
fn surface_normal(height: &Image<f32>, mask: &Image<bool>, x: usize, y: usize) -> [f32; 3] {
    let inside = |xx: isize, yy: isize| matches!(mask.try_get(xx, yy), Some(true));
    let (xi, yi) = (x as isize, y as isize);
    let hv = |xx: isize, yy: isize| *height.get(xx as usize, yy as usize);
    let diff = |dx: isize, dy: isize| -> f32 {
        match (inside(xi + dx, yi + dy), inside(xi - dx, yi - dy)) {
            (true, true) => 0.5 * (hv(xi + dx, yi + dy) - hv(xi - dx, yi - dy)),
            (true, false) => hv(xi + dx, yi + dy) - hv(xi, yi),
            (false, true) => hv(xi, yi) - hv(xi - dx, yi - dy),
            (false, false) => 0.0,
        }
    };
    let (p, q) = (diff(1, 0), diff(0, 1));
    let l = (p * p + q * q + 1.0).sqrt();
    [-p / l, -q / l, 1.0 / l]
}

/// Shape index and curvedness of a needle map, over `analysed` (window-sized) pixels.
pub fn shape_index_map(map: &NeedleMap, analysed: &Image<bool>, config: &SfsConfig) -> (Image<f32>, Image<f32>) {
    let grad = |axis: usize| map.normals.map(|n| if axis == 0 { slope_of(n).0 } else { slope_of(n).1 });
    // Outside the region the gradient is taken as 0 before smoothing; only analysed pixels
    // (eroded away from the rim by more than the blur) are reported.
    let p = gaussian_blur(&grad(0), config.hessian_sigma, Border::Reflect);
    let q = gaussian_blur(&grad(1), config.hessian_sigma, Border::Reflect);
    let (px, py, qx, qy) = (gradient(&p, 0), gradient(&p, 1), gradient(&q, 0), gradient(&q, 1));
    let (w, h) = (map.normals.width(), map.normals.height());
    let mut si = Image::filled(w, h, f32::NAN);
    let mut cv = Image::filled(w, h, f32::NAN);
    for y in 0..h {
        for x in 0..w {
            if *analysed.get(x, y) {
                let (s, c) = shape_index_from_hessian(*px.get(x, y), 0.5 * (*py.get(x, y) + *qx.get(x, y)), *qy.get(x, y));
                si.set(x, y, s);
                cv.set(x, y, c);
            }
        }
    }
    (si, cv)
}

/// The full SFS analysis of one blob of `image`.
pub fn analyse_blob(image: &GrayImage, blob: &Blob, light: &LightCalibration, config: &SfsConfig) -> Result<SfsResult> {
    let margin = 2;
    let b = blob.bbox;
    let window = BBox {
        x0: b.x0.saturating_sub(margin),
        y0: b.y0.saturating_sub(margin),
        x1: (b.x1 + margin).min(image.width().saturating_sub(1)),
        y1: (b.y1 + margin).min(image.height().saturating_sub(1)),
    };
    let map = needle_map(image, &|x, y| blob.contains(x, y), window, light, config)?;
    let eroded = blob.eroded_mask(config.border_erosion_px);
    let analysed = Image::from_fn(window.width(), window.height(), |x, y| {
        let (ix, iy) = (x + window.x0, y + window.y0);
        b.contains(ix, iy) && *eroded.get(ix - b.x0, iy - b.y0)
    });
    let (si, cv) = shape_index_map(&map, &analysed, config);
    let mut counts = [0usize; 7];
    let (mut plane, mut total) = (0usize, 0usize);
    let equivalent_radius = (blob.area_px as f32 / std::f32::consts::PI).sqrt();
    for (&s, &c) in si.as_slice().iter().zip(cv.as_slice()) {
        if s.is_nan() {
            continue;
        }
        total += 1;
        if c * equivalent_radius < config.plane_threshold {
            plane += 1;
        } else if let Some(class) = ShapeClass::of(s) {
            counts[class.index()] += 1;
        }
    }
    if total == 0 {
        return Err(VisionError::TooFewPixels { what: "sfs (region after erosion)", got: 0, need: 1 });
    }
    let t = total as f32;
    Ok(SfsResult {
        needle_map: map,
        shape_index: si,
        curvedness: cv,
        class_fractions: counts.map(|c| c as f32 / t),
        plane_fraction: plane as f32 / t,
        pixels: total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::{SegmentConfig, segment_objects};
    use crate::synth;

    fn analyse(img: &GrayImage, light: [f64; 3]) -> SfsResult {
        analyse_with(img, light, None)
    }

    fn analyse_with(img: &GrayImage, light: [f64; 3], albedo_grey: Option<f32>) -> SfsResult {
        let seg = SegmentConfig { threshold: crate::segment::Threshold::Fixed(5), polarity: crate::segment::Polarity::Bright, ..SegmentConfig::default() };
        let blobs = segment_objects(img, &seg).expect("segments");
        assert_eq!(blobs.len(), 1);
        let cal = LightCalibration { direction_in_camera: light, albedo_grey, ambient_grey: 10.0 };
        // A low plane threshold: these tests check the shape-index classes, and the mild
        // saddle (curvedness × radius ≈ 0.37) must not count as planar.
        analyse_blob(img, &blobs[0], &cal, &SfsConfig { plane_threshold: 0.1, ..SfsConfig::default() }).expect("sfs")
    }

    fn dominant(r: &SfsResult) -> (ShapeClass, f32) {
        let (k, f) = r.class_fractions.iter().enumerate().fold((0, 0.0f32), |b, (k, &f)| if f > b.1 { (k, f) } else { b });
        (ShapeClass::ALL[k], f)
    }

    fn mean_index(r: &SfsResult) -> f32 {
        let v: Vec<f32> = r.shape_index.as_slice().iter().copied().filter(|s| !s.is_nan()).collect();
        v.iter().sum::<f32>() / v.len() as f32
    }

    #[test]
    fn sphere_reads_dome() {
        let surf = synth::sphere(80.0, 80.0, 50.0);
        let img = synth::lambertian(160, 160, &surf, [0.0, 0.0, -1.0], 230.0, 10.0, 0);
        let r = analyse(&img, [0.0, 0.0, -1.0]);
        let (class, f) = dominant(&r);
        println!("sphere: mean S {:.3}, fractions {:?}", mean_index(&r), r.class_fractions);
        assert_eq!(class, ShapeClass::Dome);
        assert!(f > 0.8 && mean_index(&r) > 0.7, "{:?}", r.class_fractions);
    }

    #[test]
    fn cylinder_reads_ridge() {
        let (cx, rad) = (80.0, 40.0);
        let surf = move |x: f64, y: f64| -> Option<(f64, f64, f64)> {
            let dx = x - cx;
            let h2 = rad * rad - dx * dx;
            (h2 > 0.02 * rad * rad && (20.0..140.0).contains(&y)).then(|| (h2.sqrt(), -dx / h2.sqrt(), 0.0))
        };
        let img = synth::lambertian(160, 160, &surf, [0.0, 0.0, -1.0], 230.0, 10.0, 0);
        let r = analyse(&img, [0.0, 0.0, -1.0]);
        println!("cylinder: mean S {:.3}, fractions {:?}", mean_index(&r), r.class_fractions);
        let (class, f) = dominant(&r);
        assert_eq!(class, ShapeClass::Ridge);
        assert!(f > 0.7, "{:?}", r.class_fractions);
    }

    #[test]
    fn saddle_reads_saddle_under_oblique_light() {
        // h = (x² − y²)/(2R), slopes up to 0.37, lit from 45° azimuth (between the principal
        // axes) and 45° elevation: under a light along the view, or along an axis, the image
        // of a saddle is also that of a dome or a cup (the text's ambiguity).
        let (c, rad) = (80.0, 150.0);
        let surf = move |x: f64, y: f64| -> Option<(f64, f64, f64)> {
            let (dx, dy) = (x - c, y - c);
            (dx * dx + dy * dy < 55.0 * 55.0).then(|| {
                let h = (dx * dx - dy * dy) / (2.0 * rad);
                (h, dx / rad, -dy / rad)
            })
        };
        let light = [0.5, 0.5, -0.71];
        let img = synth::lambertian(160, 160, &surf, light, 200.0, 10.0, 0);
        // No point of this saddle faces the light, so the albedo must come from calibration.
        let r = analyse_with(&img, light, Some(210.0));
        println!("saddle: mean S {:.3}, fractions {:?}", mean_index(&r), r.class_fractions);
        let (class, f) = dominant(&r);
        assert_eq!(class, ShapeClass::Saddle);
        assert!(f > 0.7 && mean_index(&r).abs() < 0.1, "{:?}", r.class_fractions);
    }

    #[test]
    fn onto_cone_satisfies_the_brightness() {
        let s = [0.3f32, -0.2, 0.93];
        let l = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        let s = [s[0] / l, s[1] / l, s[2] / l];
        for n in [[0.0f32, 0.0, 1.0], [0.5, 0.5, 0.7], [-0.9, 0.1, 0.2]] {
            for e in [0.1f32, 0.5, 0.99] {
                let m = onto_cone(n, s, e, [1.0, 0.0, 0.0]);
                let dot = m[0] * s[0] + m[1] * s[1] + m[2] * s[2];
                let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
                assert!((dot - e).abs() < 1e-5 && (len - 1.0).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn bad_config_is_an_error() {
        let img = GrayImage::filled(20, 20, 100);
        let window = BBox { x0: 0, y0: 0, x1: 19, y1: 19 };
        let cfg = SfsConfig { hessian_sigma: f32::NAN, ..SfsConfig::default() };
        let err = needle_map(&img, &|_, _| true, window, &LightCalibration::from_camera(), &cfg);
        assert!(matches!(err, Err(VisionError::Config { field: "SfsConfig.hessian_sigma", .. })));
        let outside = BBox { x0: 0, y0: 0, x1: 20, y1: 19 };
        assert!(needle_map(&img, &|_, _| true, outside, &LightCalibration::from_camera(), &SfsConfig::default()).is_err());
    }

    #[test]
    fn bad_light_is_an_error() {
        let bad = LightCalibration { direction_in_camera: [0.0, 0.0, 1.0], albedo_grey: None, ambient_grey: 0.0 };
        assert!(bad.validate().is_err());
        let nan = LightCalibration { direction_in_camera: [f64::NAN, 0.0, -1.0], ..LightCalibration::from_camera() };
        assert!(nan.validate().is_err());
    }
}
