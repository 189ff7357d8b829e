//! Rotation about the surface normal by PCA (paper §7–8).
//!
//! Per face of a part (the paper: per object), an eigenspace is made from training views of
//! the face lying flat at known angles (the paper: 24 images at 15° steps on a dark table;
//! here the aligned masks of those views, [`TrainingView`]). The training views are
//! projected into the eigenspace and `interpolation_steps` (30) projections are interpolated
//! linearly between every two neighbours around the circle (24 × 31 samples, 0.48° apart). A
//! recognised surface's aligned mask is projected into its face's eigenspace and the angle of
//! the nearest sample is its rotation.
//!
//! **Angles.** A view at angle `θ` is the face rotated by `θ` about the camera's `+z` axis
//! from the view at angle 0: in mask coordinates (`x` right, `y` down, the image's axes) a
//! point `(x, y)` moves to `(x cos θ − y sin θ, x sin θ + y cos θ)` — clockwise on the
//! screen. The estimate is expressed the same way, in the aligned frame of the surface
//! ([`crate::plane::AlignedSurface::camera_from_face`] turns it into a pose).
//!
//! **Masks.** Each mask (any metric resolution, centred on the surface's centroid as
//! [`crate::plane::align_region`] makes them) is resampled by area averaging onto the
//! eigenspace's own grid (default 96 × 96 cells of 1 mm, centred) and smoothed with a Gaussian
//! (σ = 1 cell): binary masks change abruptly with the rotation and the smoothing makes the
//! projections vary more linearly between the 15° samples.
//!
//! **PCA.** With `m` training vectors of `n ≫ m` cells, the covariance's eigenvectors are
//! obtained from the `m × m` Gram matrix `G = XᵀX` of the centred data `X` (`n × m`): if
//! `G·v = λ·v` then `u = X·v/√λ` is a unit eigenvector of `X·Xᵀ` with the same eigenvalue.
//! The `components` largest are kept (nalgebra's symmetric eigensolver on `G`).
//!
//! **Symmetry.** A face with `k`-fold rotational symmetry (the square: 4) looks the same at
//! `θ` and `θ + 2π/k`; the angle is only defined modulo `2π/k`, and the estimate is reported in
//! `[0, 2π/k)` ([`angle_difference_rad`] measures errors the same way). `k` is given with the
//! training set ([`Symmetry::Order`]) or detected from it ([`Symmetry::Auto`]): the largest
//! `k ≤ max_order` for which every training view, rotated by `2π/k` about the centre, overlaps
//! itself with a (soft) intersection over union of at least `min_iou`. Detection needs no
//! particular angular step (the star's 72° is no multiple of 15°).

use ct_types::Image;
use ct_types::na::{DMatrix, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::error::check_not_empty;
use crate::{BinVisionError, Result};

use std::f64::consts::TAU;

/// Version of the eigenspace's JSON form.
pub const EIGENSPACE_FORMAT: u32 = 1;

/// How the face's rotational symmetry is known.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// Detected from the training views.
    Auto,
    /// Given: the face looks the same after `2π/order`.
    Order(u32),
}

/// Settings of an eigenspace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EigenspaceConfig {
    /// Cell size of the eigenspace's grid, metres.
    pub metres_per_cell: f64,
    /// Side of the grid, cells.
    pub cells: usize,
    /// Gaussian smoothing of the resampled mask, cells (0: none).
    pub blur_sigma_cells: f64,
    /// Eigenvectors kept (at most the number of views − 1).
    pub components: usize,
    /// Projections interpolated between neighbouring views.
    pub interpolation_steps: usize,
    /// The face's symmetry.
    pub symmetry: Symmetry,
    /// Largest order [`Symmetry::Auto`] tries.
    pub symmetry_max_order: u32,
    /// Soft IoU a view must keep with itself rotated by `2π/k` for order `k`.
    pub symmetry_min_iou: f64,
}

impl Default for EigenspaceConfig {
    /// 96 cells of 1 mm (9.6 cm, the aligned mask's window), σ = 1 cell, 10 components, the
    /// paper's 30 interpolated projections, symmetry detected up to order 12 at IoU 0.9.
    fn default() -> Self {
        Self {
            metres_per_cell: 1e-3,
            cells: 96,
            blur_sigma_cells: 1.0,
            components: 10,
            interpolation_steps: 30,
            symmetry: Symmetry::Auto,
            symmetry_max_order: 12,
            symmetry_min_iou: 0.9,
        }
    }
}

impl EigenspaceConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: String, expected: &'static str| Err(BinVisionError::Config { field, value, expected });
        if !(self.metres_per_cell.is_finite() && (1e-5..=0.01).contains(&self.metres_per_cell)) {
            return bad("pose.metres_per_cell", self.metres_per_cell.to_string(), "in [1e-5, 0.01] m");
        }
        if !(8..=512).contains(&self.cells) {
            return bad("pose.cells", self.cells.to_string(), "in [8, 512]");
        }
        if !(self.blur_sigma_cells.is_finite() && (0.0..=8.0).contains(&self.blur_sigma_cells)) {
            return bad("pose.blur_sigma_cells", self.blur_sigma_cells.to_string(), "in [0, 8]");
        }
        if !(1..=64).contains(&self.components) {
            return bad("pose.components", self.components.to_string(), "in [1, 64]");
        }
        if self.interpolation_steps > 1000 {
            return bad("pose.interpolation_steps", self.interpolation_steps.to_string(), "<= 1000");
        }
        if let Symmetry::Order(k) = self.symmetry
            && !(1..=360).contains(&k)
        {
            return bad("pose.symmetry", k.to_string(), "an order in [1, 360]");
        }
        if !(1..=360).contains(&self.symmetry_max_order) {
            return bad("pose.symmetry_max_order", self.symmetry_max_order.to_string(), "in [1, 360]");
        }
        if !(self.symmetry_min_iou > 0.0 && self.symmetry_min_iou <= 1.0) {
            return bad("pose.symmetry_min_iou", self.symmetry_min_iou.to_string(), "in (0, 1]");
        }
        Ok(())
    }
}

/// One training view: the aligned mask of the face lying flat, rotated by `angle_rad`.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingView {
    /// Centred mask (see [`crate::plane::AlignedSurface::mask`]).
    pub mask: Image<bool>,
    /// Its cell size, metres.
    pub metres_per_cell: f64,
    /// The face's rotation in this view (module doc), radians.
    pub angle_rad: f64,
}

/// One point of the sampled pose manifold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSample {
    /// Rotation, radians in `[0, 2π)`.
    pub angle_rad: f64,
    /// Projection onto the eigenvectors.
    pub projection: Vec<f32>,
}

/// The rotation of one surface.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngleEstimate {
    /// Rotation about the normal, radians in `[0, 2π/symmetry_order)`.
    pub angle_rad: f64,
    /// The face's symmetry order.
    pub symmetry_order: u32,
    /// Distance of the projection to the nearest sample (eigenspace units).
    pub distance: f64,
    /// Distance of the smoothed mask from the eigenspace (reconstruction error), as a share
    /// of its distance from the mean (0: fully explained).
    pub residual: f64,
}

/// The difference of two rotations of a face with `order`-fold symmetry, radians in
/// `[0, π/order]`.
pub fn angle_difference_rad(a: f64, b: f64, order: u32) -> f64 {
    let period = TAU / f64::from(order.max(1));
    let d = (a - b).rem_euclid(period);
    d.min(period - d)
}

/// The eigenspace of one face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Eigenspace {
    format: u32,
    class: String,
    face: String,
    cells: usize,
    metres_per_cell: f64,
    blur_sigma_cells: f64,
    symmetry_order: u32,
    mean: Vec<f32>,
    basis: Vec<Vec<f32>>,
    eigenvalues: Vec<f64>,
    training_angles_rad: Vec<f64>,
    samples: Vec<PoseSample>,
}

impl Eigenspace {
    /// Builds the eigenspace of face `face` of `class` from its training views.
    pub fn train(class: &str, face: &str, views: &[TrainingView], config: &EigenspaceConfig) -> Result<Self> {
        config.validate()?;
        if class.trim().is_empty() || face.trim().is_empty() {
            return Err(BinVisionError::Model("eigenspace: class and face names must not be empty".into()));
        }
        let fail = |m: String| BinVisionError::Model(format!("eigenspace {class}/{face}: {m}"));
        if views.len() < 3 {
            return Err(fail(format!("{} training views, at least 3 needed", views.len())));
        }
        // Sort the views by angle in [0, 2π) and check that they sample the whole turn.
        let mut order: Vec<(f64, usize)> = Vec::with_capacity(views.len());
        for (i, v) in views.iter().enumerate() {
            if !v.angle_rad.is_finite() {
                return Err(fail(format!("view {i}: angle {} is not finite", v.angle_rad)));
            }
            order.push((v.angle_rad.rem_euclid(TAU), i));
        }
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for k in 0..order.len() {
            let next = if k + 1 < order.len() { order[k + 1].0 } else { order[0].0 + TAU };
            let gap = next - order[k].0;
            if gap < 1e-6 {
                return Err(fail(format!("views {} and {} have the same angle", order[k].1, order[(k + 1) % order.len()].1)));
            }
            if gap > MAX_VIEW_GAP_RAD + 1e-9 {
                return Err(fail(format!(
                    "no view between {:.1}° and {:.1}° (at most 45° apart)",
                    order[k].0.to_degrees(),
                    next.to_degrees()
                )));
            }
        }
        let grid = Grid { cells: config.cells, metres_per_cell: config.metres_per_cell, blur_sigma_cells: config.blur_sigma_cells };
        let mut raw = Vec::with_capacity(views.len());
        for &(_, i) in &order {
            raw.push(grid.resample(&views[i].mask, views[i].metres_per_cell).map_err(|e| fail(format!("view {i}: {e}")))?);
        }
        let symmetry_order = match config.symmetry {
            Symmetry::Order(k) => k,
            Symmetry::Auto => detect_symmetry(&raw, config.cells, config.symmetry_max_order, config.symmetry_min_iou),
        };
        let data: Vec<Vec<f64>> = raw.iter().map(|r| grid.smooth(r)).collect();
        let (m, n) = (data.len(), config.cells * config.cells);
        let mean: Vec<f64> = (0..n).map(|p| data.iter().map(|d| d[p]).sum::<f64>() / m as f64).collect();
        let centred: Vec<Vec<f64>> = data.iter().map(|d| d.iter().zip(&mean).map(|(a, b)| a - b).collect()).collect();
        let gram = DMatrix::from_fn(m, m, |i, j| centred[i].iter().zip(&centred[j]).map(|(a, b)| a * b).sum::<f64>());
        let eig = SymmetricEigen::new(gram);
        let mut idx: Vec<usize> = (0..m).collect();
        idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]).then(a.cmp(&b)));
        let top = eig.eigenvalues[idx[0]];
        let energy: f64 = data.iter().flatten().map(|v| v * v).sum();
        if top.is_nan() || top <= 1e-12 * energy {
            return Err(fail("the training views are all the same (no variance)".into()));
        }
        let keep: Vec<usize> = idx.into_iter().filter(|&i| eig.eigenvalues[i] > 1e-9 * top).take(config.components.min(m - 1)).collect();
        let mut basis = Vec::with_capacity(keep.len());
        let mut eigenvalues = Vec::with_capacity(keep.len());
        for &i in &keep {
            let lambda = eig.eigenvalues[i];
            let v = eig.eigenvectors.column(i);
            let mut u = vec![0.0f64; n];
            for (j, c) in centred.iter().enumerate() {
                let w = v[j] / lambda.sqrt();
                for (a, b) in u.iter_mut().zip(c) {
                    *a += w * b;
                }
            }
            basis.push(u.iter().map(|&x| x as f32).collect::<Vec<f32>>());
            eigenvalues.push(lambda);
        }
        let mut space = Self {
            format: EIGENSPACE_FORMAT,
            class: class.to_string(),
            face: face.to_string(),
            cells: config.cells,
            metres_per_cell: config.metres_per_cell,
            blur_sigma_cells: config.blur_sigma_cells,
            symmetry_order,
            mean: mean.iter().map(|&x| x as f32).collect(),
            basis,
            eigenvalues,
            training_angles_rad: order.iter().map(|o| o.0).collect(),
            samples: Vec::new(),
        };
        let projections: Vec<Vec<f64>> = data.iter().map(|d| space.project(d).0).collect();
        let steps = config.interpolation_steps;
        for k in 0..m {
            let (a0, a1) = (order[k].0, if k + 1 < m { order[k + 1].0 } else { order[0].0 + TAU });
            let (p0, p1) = (&projections[k], &projections[(k + 1) % m]);
            for s in 0..=steps {
                let t = s as f64 / (steps + 1) as f64;
                let projection = p0.iter().zip(p1).map(|(a, b)| ((1.0 - t) * a + t * b) as f32).collect();
                space.samples.push(PoseSample { angle_rad: (a0 + t * (a1 - a0)).rem_euclid(TAU), projection });
            }
        }
        Ok(space)
    }

    /// The class.
    pub fn class(&self) -> &str {
        &self.class
    }

    /// The face.
    pub fn face(&self) -> &str {
        &self.face
    }

    /// The face's rotational symmetry order.
    pub fn symmetry_order(&self) -> u32 {
        self.symmetry_order
    }

    /// Eigenvalues kept, largest first.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// The samples of the pose manifold (training and interpolated).
    pub fn samples(&self) -> &[PoseSample] {
        &self.samples
    }

    /// `(projection, residual share)` of a smoothed vector.
    fn project(&self, x: &[f64]) -> (Vec<f64>, f64) {
        let centred: Vec<f64> = x.iter().zip(&self.mean).map(|(a, &m)| a - f64::from(m)).collect();
        let norm2: f64 = centred.iter().map(|v| v * v).sum();
        let y: Vec<f64> = self.basis.iter().map(|u| u.iter().zip(&centred).map(|(&a, b)| f64::from(a) * b).sum()).collect();
        let explained: f64 = y.iter().map(|v| v * v).sum();
        let residual = if norm2 > 0.0 { ((norm2 - explained).max(0.0) / norm2).sqrt() } else { 0.0 };
        (y, residual)
    }

    /// The rotation of a surface's aligned mask (`metres_per_cell` per cell, centred).
    pub fn estimate(&self, mask: &Image<bool>, metres_per_cell: f64) -> Result<AngleEstimate> {
        let grid = Grid { cells: self.cells, metres_per_cell: self.metres_per_cell, blur_sigma_cells: self.blur_sigma_cells };
        let x = grid.smooth(&grid.resample(mask, metres_per_cell)?);
        let (y, residual) = self.project(&x);
        let mut best: Option<(f64, f64)> = None;
        for s in &self.samples {
            let d: f64 = s.projection.iter().zip(&y).map(|(&a, b)| (f64::from(a) - b).powi(2)).sum();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, s.angle_rad));
            }
        }
        let Some((d2, angle)) = best else {
            return Err(BinVisionError::Model(format!("eigenspace {}/{} has no samples", self.class, self.face)));
        };
        let period = TAU / f64::from(self.symmetry_order);
        Ok(AngleEstimate { angle_rad: angle.rem_euclid(period), symmetry_order: self.symmetry_order, distance: d2.sqrt(), residual })
    }

    /// The eigenspace as JSON.
    pub fn to_json(&self) -> String {
        // Plain numbers and strings: serialising cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// An eigenspace from [`Self::to_json`] output, checked.
    pub fn from_json(json: &str) -> Result<Self> {
        let e: Self = serde_json::from_str(json).map_err(|e| BinVisionError::Json { what: "eigenspace", message: e.to_string() })?;
        e.validate()?;
        Ok(e)
    }

    /// Checks a deserialised eigenspace: format, sizes, finite values, orthonormal basis,
    /// ordered eigenvalues and sample angles.
    pub fn validate(&self) -> Result<()> {
        let fail = |m: String| Err(BinVisionError::Model(format!("eigenspace {}/{}: {m}", self.class, self.face)));
        if self.format != EIGENSPACE_FORMAT {
            return fail(format!("format {} (this build reads {EIGENSPACE_FORMAT})", self.format));
        }
        if self.class.trim().is_empty() || self.face.trim().is_empty() {
            return fail("empty class or face name".into());
        }
        let config = EigenspaceConfig {
            metres_per_cell: self.metres_per_cell,
            cells: self.cells,
            blur_sigma_cells: self.blur_sigma_cells,
            components: self.basis.len().max(1),
            symmetry: Symmetry::Order(self.symmetry_order),
            ..EigenspaceConfig::default()
        };
        config.validate()?;
        let n = self.cells * self.cells;
        let k = self.basis.len();
        if k == 0 || self.mean.len() != n || self.basis.iter().any(|u| u.len() != n) || self.eigenvalues.len() != k {
            return fail(format!(
                "inconsistent sizes: {} cells², mean {}, {} basis vectors, {} eigenvalues",
                n,
                self.mean.len(),
                k,
                self.eigenvalues.len()
            ));
        }
        if self.mean.iter().chain(self.basis.iter().flatten()).any(|v| !v.is_finite()) {
            return fail("a non-finite mean or basis value".into());
        }
        if self.eigenvalues.iter().any(|l| !(l.is_finite() && *l > 0.0)) || self.eigenvalues.windows(2).any(|w| w[1] > w[0]) {
            return fail("eigenvalues must be positive and decreasing".into());
        }
        for i in 0..k {
            for j in i..k {
                let dot: f64 = self.basis[i].iter().zip(&self.basis[j]).map(|(&a, &b)| f64::from(a) * f64::from(b)).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                if (dot - want).abs() > 1e-3 {
                    return fail(format!("basis vectors {i} and {j} are not orthonormal (dot {dot})"));
                }
            }
        }
        if self.samples.is_empty() || self.samples.iter().any(|s| s.projection.len() != k || s.projection.iter().any(|v| !v.is_finite())) {
            return fail(format!("samples must be non-empty with {k} finite coordinates each"));
        }
        if self.samples.iter().any(|s| !(s.angle_rad.is_finite() && (0.0..TAU).contains(&s.angle_rad))) {
            return fail("sample angles must be in [0, 2π)".into());
        }
        if self.training_angles_rad.len() < 3 || self.training_angles_rad.iter().any(|a| !(a.is_finite() && (0.0..TAU).contains(a))) {
            return fail("at least 3 training angles in [0, 2π) expected".into());
        }
        Ok(())
    }
}

/// The largest gap between neighbouring training angles, radians.
pub const MAX_VIEW_GAP_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// The eigenspace's grid and smoothing.
struct Grid {
    cells: usize,
    metres_per_cell: f64,
    blur_sigma_cells: f64,
}

impl Grid {
    /// Area-averaged resampling of a centred mask onto the grid (values in `[0, 1]`).
    fn resample(&self, mask: &Image<bool>, metres_per_cell: f64) -> Result<Vec<f64>> {
        check_not_empty("aligned mask", mask.width(), mask.height())?;
        if !(metres_per_cell.is_finite() && metres_per_cell > 0.0) {
            return Err(BinVisionError::Config {
                field: "metres_per_cell",
                value: metres_per_cell.to_string(),
                expected: "a finite number > 0",
            });
        }
        let (n, d, s) = (self.cells, self.metres_per_cell, metres_per_cell);
        if let Some(out) = self.resample_by_blocks(mask, s) {
            return Ok(out);
        }
        let (hx, hy) = ((mask.width() as f64 - 1.0) / 2.0, (mask.height() as f64 - 1.0) / 2.0);
        let h = (n as f64 - 1.0) / 2.0;
        let sub = ((d / s).ceil() as usize).clamp(1, 4);
        let src = mask.as_slice();
        let (w, ht) = (mask.width() as isize, mask.height() as isize);
        let at = |x: isize, y: isize| -> f64 {
            if x >= 0 && y >= 0 && x < w && y < ht && src[y as usize * w as usize + x as usize] { 1.0 } else { 0.0 }
        };
        let bilinear = |fx: f64, fy: f64| -> f64 {
            let (x0, y0) = (fx.floor(), fy.floor());
            let (tx, ty) = (fx - x0, fy - y0);
            let (x0, y0) = (x0 as isize, y0 as isize);
            (1.0 - ty) * ((1.0 - tx) * at(x0, y0) + tx * at(x0 + 1, y0)) + ty * ((1.0 - tx) * at(x0, y0 + 1) + tx * at(x0 + 1, y0 + 1))
        };
        let mut out = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                let (qx, qy) = ((i as f64 - h) * d, (j as f64 - h) * d);
                let mut acc = 0.0;
                for b in 0..sub {
                    for a in 0..sub {
                        let ox = ((a as f64 + 0.5) / sub as f64 - 0.5) * d;
                        let oy = ((b as f64 + 0.5) / sub as f64 - 0.5) * d;
                        acc += bilinear((qx + ox) / s + hx, (qy + oy) / s + hy);
                    }
                }
                out[j * n + i] = acc / (sub * sub) as f64;
            }
        }
        Ok(out)
    }

    /// The exact case of [`Self::resample`]: a grid cell is `k × k` mask cells (`k` an
    /// integer) and the centres line up (`mask side − k·cells` even), so area averaging is a
    /// block mean. `None` otherwise.
    fn resample_by_blocks(&self, mask: &Image<bool>, s: f64) -> Option<Vec<f64>> {
        let ratio = self.metres_per_cell / s;
        let k = ratio.round();
        if !(k >= 1.0 && (ratio - k).abs() < 1e-9 * ratio) {
            return None;
        }
        let k = k as usize;
        let n = self.cells;
        let (w, h) = (mask.width() as isize, mask.height() as isize);
        let (dx, dy) = (w - (k * n) as isize, h - (k * n) as isize);
        if dx % 2 != 0 || dy % 2 != 0 {
            return None;
        }
        let (ox, oy) = (dx / 2, dy / 2);
        let src = mask.as_slice();
        let norm = 1.0 / (k * k) as f64;
        let mut out = vec![0.0; n * n];
        for j in 0..n {
            for b in 0..k {
                let y = (j * k + b) as isize + oy;
                if y < 0 || y >= h {
                    continue;
                }
                let row = &src[y as usize * w as usize..(y as usize + 1) * w as usize];
                for i in 0..n {
                    let mut acc = 0usize;
                    for a in 0..k {
                        let x = (i * k + a) as isize + ox;
                        if x >= 0 && x < w && row[x as usize] {
                            acc += 1;
                        }
                    }
                    out[j * n + i] += acc as f64 * norm;
                }
            }
        }
        Some(out)
    }

    /// Separable Gaussian smoothing (zero outside), over the bounding box of the nonzero
    /// values grown by the kernel's radius (everything else stays zero).
    fn smooth(&self, field: &[f64]) -> Vec<f64> {
        let n = self.cells;
        let sigma = self.blur_sigma_cells;
        if sigma <= 0.0 {
            return field.to_vec();
        }
        let r = (3.0 * sigma).ceil() as usize;
        let kernel: Vec<f64> = (0..=2 * r).map(|i| (-0.5 * ((i as f64 - r as f64) / sigma).powi(2)).exp()).collect();
        let ksum: f64 = kernel.iter().sum();
        let kernel: Vec<f64> = kernel.iter().map(|k| k / ksum).collect();
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for (k, _) in field.iter().enumerate().filter(|(_, v)| **v != 0.0) {
            let (x, y) = (k % n, k / n);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        let mut out = vec![0.0; n * n];
        if x0 > x1 {
            return out;
        }
        let (gx0, gx1, gy0, gy1) = (x0.saturating_sub(r), (x1 + r).min(n - 1), y0.saturating_sub(r), (y1 + r).min(n - 1));
        // Horizontal pass on the rows that hold values, through a zero-padded row buffer.
        let mut tmp = vec![0.0; n * n];
        let mut buf = vec![0.0; n + 2 * r];
        for y in y0..=y1 {
            buf[r..r + n].copy_from_slice(&field[y * n..(y + 1) * n]);
            for x in gx0..=gx1 {
                tmp[y * n + x] = kernel.iter().zip(&buf[x..x + 2 * r + 1]).map(|(k, v)| k * v).sum();
            }
        }
        // Vertical pass: output row y gathers input rows y − r ..= y + r that exist.
        for y in gy0..=gy1 {
            let (t0, t1) = (r.saturating_sub(y), (2 * r).min(n - 1 + r - y));
            let dst = &mut out[y * n..(y + 1) * n];
            for t in t0..=t1 {
                let k = kernel[t];
                let src = &tmp[(y + t - r) * n..(y + t - r + 1) * n];
                for x in gx0..=gx1 {
                    dst[x] += k * src[x];
                }
            }
        }
        out
    }
}

/// `field` (an `n × n` grid centred on the rotation centre) rotated by `angle` (bilinear).
fn rotate_field(field: &[f64], n: usize, angle: f64) -> Vec<f64> {
    let h = (n as f64 - 1.0) / 2.0;
    let (s, c) = angle.sin_cos();
    let at = |x: isize, y: isize| -> f64 {
        if x >= 0 && y >= 0 && (x as usize) < n && (y as usize) < n { field[y as usize * n + x as usize] } else { 0.0 }
    };
    let mut out = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f64 - h, j as f64 - h);
            // The value that the rotation carries to (x, y) comes from R⁻¹·(x, y).
            let (sx, sy) = (c * x + s * y + h, -s * x + c * y + h);
            let (x0, y0) = (sx.floor(), sy.floor());
            let (tx, ty) = (sx - x0, sy - y0);
            let (x0, y0) = (x0 as isize, y0 as isize);
            out[j * n + i] =
                (1.0 - ty) * ((1.0 - tx) * at(x0, y0) + tx * at(x0 + 1, y0)) + ty * ((1.0 - tx) * at(x0, y0 + 1) + tx * at(x0 + 1, y0 + 1));
        }
    }
    out
}

/// The largest order `k ≤ max_order` for which every view overlaps itself rotated by `2π/k`
/// with a soft IoU `Σmin/Σmax` of at least `min_iou`; 1 if none.
fn detect_symmetry(views: &[Vec<f64>], n: usize, max_order: u32, min_iou: f64) -> u32 {
    let iou = |a: &[f64], b: &[f64]| {
        let (mut lo, mut hi) = (0.0, 0.0);
        for (x, y) in a.iter().zip(b) {
            lo += x.min(*y);
            hi += x.max(*y);
        }
        if hi > 0.0 { lo / hi } else { 1.0 }
    };
    (2..=max_order).rev().find(|&k| views.iter().all(|v| iou(v, &rotate_field(v, n, TAU / f64::from(k))) >= min_iou)).unwrap_or(1)
}

#[cfg(test)]
mod tests;
