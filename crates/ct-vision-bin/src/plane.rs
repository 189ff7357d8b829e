//! Data formatting (paper §5): a plane through each surface's 3-D points and the orthographic
//! alignment that turns the surface perpendicular to the optical axis.
//!
//! Per region:
//! 1. **Points.** Every region pixel whose depth is valid and whose confidence is at least
//!    [`PlaneConfig::min_confidence`] gives a point `unproject(u, v, z)` in the camera frame.
//!    Only pixels at least [`PlaneConfig::fit_erosion_px`] pixels inside the region are used
//!    (depth from defocus mixes depths across discontinuities, so the boundary is the worst
//!    data); if too few remain, all region pixels are used. Regions with more than
//!    [`PlaneConfig::max_fit_points`] points are thinned by an even stride.
//! 2. **Plane** (eq. 2). The least-squares plane `z = a1·x + a2·y + a3` (vertical residuals),
//!    solved on centred coordinates. **Robust re-fitting:** a plain least-squares start is
//!    pulled towards outliers (a step of a neighbouring part's depth tilts it so that no
//!    residual stands out), so the robust rounds start from the least-median-of-squares plane
//!    of 48 deterministic pseudo-random point triples (tolerates up to half the points being
//!    outliers). Each round then computes the residuals of all points, the scale
//!    `σ = 1.4826·median|r|` of the current inliers (an even stride of at most 256), keeps
//!    the points with
//!    `|r| ≤ max(k·σ, min_gate_m)` and fits eq. 2 to them, up to
//!    [`PlaneConfig::robust_rounds`] times or until the inlier set no longer changes.
//! 3. **Angles.** `N = [a1, a2, −1]` points towards the camera. `A_x = tan⁻¹(n_y/n_z)`,
//!    `N_Rx = R_x(A_x)·N`, `A_y = −tan⁻¹(n_rx/n_rz)`, where `tan⁻¹` is the principal value: with
//!    `n_z < 0` the paper's four-quadrant form would give angles near ±180° and turn the
//!    surface over (mirror its mask), so the quadrant is chosen that keeps the rotated normal
//!    towards the camera. Then `R = R_y(A_y)·R_x(A_x)` maps `N̂` onto `(0, 0, −1)`; conversely
//!    `N̂ = R_x(−A_x)·R_y(−A_y)·(0, 0, −1)`.
//! 4. **Alignment** (eq. 3) `H = T⁻¹·R_y·R_x·T`, with `T` the translation of the surface's
//!    centroid to the origin. Aligned coordinates are `q = R·(p − c)`: `q_z = 0` on the plane,
//!    `(q_x, q_y)` metric in-plane coordinates with the image's orientation (`x` right, `y`
//!    down when the surface faces the camera).
//! 5. **Aligned surface.** The region's pixels are not used with their noisy depths: each
//!    pixel's ray is intersected with the fitted plane. The centroid `c` is the area-weighted
//!    mean of those intersections (a pixel covers `t²/(fx·fy·|N̂·r|)` square metres of the
//!    plane, `r = (x/z, y/z, 1)`). The mask is rasterised by inverse mapping: every cell of a
//!    fixed `mask_cells × mask_cells` grid of `metres_per_cell`, centred on `c`, is mapped back
//!    onto the plane, projected into the image and set if the bilinearly interpolated region
//!    indicator there is at least 0.5. The mask has no holes from the perspective sampling
//!    and its cells have the same metric size whatever the tilt and distance.

use ct_types::na::Rotation3;
use ct_types::{CameraIntrinsics, Image, Iso3, Mat3, Point3, UnitQuat, Vec3};
use serde::{Deserialize, Serialize};

use crate::crop::{RegionCrop, check_sizes};
use crate::{BinVisionError, DepthMap, Region, RegionMap, Result};

/// Settings of the plane fit and the aligned mask.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneConfig {
    /// Depth pixels with a lower confidence are not used, in `[0, 1]`.
    pub min_confidence: f32,
    /// Only pixels this far inside the region (8-neighbour erosion) are fitted, pixels.
    pub fit_erosion_px: usize,
    /// Fewest points a plane is fitted to.
    pub min_points: usize,
    /// Robust re-fitting rounds (0: plain least squares on every point).
    pub robust_rounds: usize,
    /// Outlier gate in robust standard deviations.
    pub outlier_k: f64,
    /// The outlier gate is never tighter than this, metres (keeps noise-free data intact).
    pub min_gate_m: f64,
    /// Surfaces tilted more than this from facing the camera are refused, radians.
    pub max_tilt_rad: f64,
    /// Metric size of a mask cell, metres.
    pub metres_per_cell: f64,
    /// Side of the square aligned mask, cells.
    pub mask_cells: usize,
    /// At most this many points are fitted (an even stride through larger regions).
    pub max_fit_points: usize,
    /// The region is grown this many pixels into unlabelled (edge) pixels before
    /// rasterising its mask (0: the region as segmented).
    pub grow_px: usize,
}

impl Default for PlaneConfig {
    /// 0.5 mm cells on a 192-cell (9.6 cm) window: the largest face, the square prism's 5 cm
    /// square, reaches 3.6 cm from its centroid. Fit erosion 2 px, at most 2048 points, three
    /// robust rounds at 3σ (gate at least 1.5 mm), at most 70° of tilt.
    fn default() -> Self {
        Self {
            min_confidence: 0.25,
            fit_erosion_px: 2,
            min_points: 30,
            robust_rounds: 3,
            outlier_k: 3.0,
            min_gate_m: 1.5e-3,
            max_tilt_rad: 70f64.to_radians(),
            metres_per_cell: 0.5e-3,
            mask_cells: 192,
            max_fit_points: 2048,
            grow_px: 0,
        }
    }
}

impl PlaneConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: String, expected: &'static str| Err(BinVisionError::Config { field, value, expected });
        if !(0.0..=1.0).contains(&self.min_confidence) {
            return bad("plane.min_confidence", self.min_confidence.to_string(), "in [0, 1]");
        }
        if self.min_points < 3 {
            return bad("plane.min_points", self.min_points.to_string(), ">= 3");
        }
        if self.max_fit_points < self.min_points {
            return bad("plane.max_fit_points", self.max_fit_points.to_string(), ">= min_points");
        }
        if !(self.outlier_k.is_finite() && self.outlier_k >= 1.0) {
            return bad("plane.outlier_k", self.outlier_k.to_string(), "a finite number >= 1");
        }
        if !(self.min_gate_m.is_finite() && self.min_gate_m >= 0.0) {
            return bad("plane.min_gate_m", self.min_gate_m.to_string(), "a finite number >= 0");
        }
        if !(self.max_tilt_rad.is_finite() && self.max_tilt_rad > 0.0 && self.max_tilt_rad < 89f64.to_radians()) {
            return bad("plane.max_tilt_rad", self.max_tilt_rad.to_string(), "in (0, 89°)");
        }
        if !(self.metres_per_cell.is_finite() && self.metres_per_cell >= 1e-5 && self.metres_per_cell <= 0.01) {
            return bad("plane.metres_per_cell", self.metres_per_cell.to_string(), "in [1e-5, 0.01] m");
        }
        if !(8..=2048).contains(&self.mask_cells) {
            return bad("plane.mask_cells", self.mask_cells.to_string(), "in [8, 2048]");
        }
        if self.fit_erosion_px > 32 || self.grow_px > 32 {
            return bad("plane.fit_erosion_px / grow_px", format!("{} / {}", self.fit_erosion_px, self.grow_px), "<= 32");
        }
        Ok(())
    }
}

/// The plane `z = a1·x + a2·y + a3` in the camera frame (metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// `∂z/∂x`.
    pub a1: f64,
    /// `∂z/∂y`.
    pub a2: f64,
    /// `z` at `x = y = 0`, metres.
    pub a3: f64,
}

impl Plane {
    /// `z` of the plane above camera-frame `(x, y)`.
    pub fn z_at(&self, x: f64, y: f64) -> f64 {
        self.a1 * x + self.a2 * y + self.a3
    }

    /// Unit normal `N̂ = [a1, a2, −1]/|N|`, towards the camera.
    pub fn normal(&self) -> Vec3 {
        Vec3::new(self.a1, self.a2, -1.0).normalize()
    }

    /// Angle between the normal and the optical axis, radians.
    pub fn tilt_rad(&self) -> f64 {
        (1.0 / self.a1.hypot(self.a2).hypot(1.0)).clamp(-1.0, 1.0).acos()
    }

    /// The depth `z` at which the ray `(xn, yn, 1)` meets the plane; `None` if it does not
    /// meet it in front of the camera.
    pub fn ray_depth(&self, xn: f64, yn: f64) -> Option<f64> {
        let denom = 1.0 - self.a1 * xn - self.a2 * yn;
        let z = self.a3 / denom;
        (denom.abs() > 1e-9 && z.is_finite() && z > 0.0).then_some(z)
    }

    /// The paper's `(A_x, A_y)`, radians (see the module doc).
    pub fn alignment_angles(&self) -> (f64, f64) {
        let n = Vec3::new(self.a1, self.a2, -1.0);
        let ax = (n.y / n.z).atan();
        let nr = Rotation3::from_axis_angle(&Vec3::x_axis(), ax) * n;
        let ay = -(nr.x / nr.z).atan();
        (ax, ay)
    }
}

/// `R = R_y(A_y)·R_x(A_x)`: aligned coordinates are `R·(p − c)`.
pub fn alignment_rotation(ax_rad: f64, ay_rad: f64) -> Mat3 {
    (Rotation3::from_axis_angle(&Vec3::y_axis(), ay_rad) * Rotation3::from_axis_angle(&Vec3::x_axis(), ax_rad)).into_inner()
}

/// A robust plane fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneFit {
    /// The plane.
    pub plane: Plane,
    /// Points offered.
    pub points: usize,
    /// Points kept by the last round.
    pub inliers: usize,
    /// RMS vertical residual of the inliers, metres.
    pub rms_residual_m: f64,
}

/// The robust least-squares plane of `points` (camera frame, metres). Errors carry label 0.
pub fn fit_plane(points: &[Point3], config: &PlaneConfig) -> Result<PlaneFit> {
    config.validate()?;
    fit_plane_for(0, points, config)
}

fn fit_plane_for(label: u32, points: &[Point3], config: &PlaneConfig) -> Result<PlaneFit> {
    let fail = |reason: String| BinVisionError::Surface { label, reason };
    if points.len() < config.min_points {
        return Err(fail(format!("{} valid depth points, at least {} needed", points.len(), config.min_points)));
    }
    if let Some(i) = points.iter().position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())) {
        return Err(fail(format!("point {i} is not finite")));
    }
    // A least-squares start is pulled towards the outliers (a step of another surface's depth
    // tilts it), so the robust rounds start from the least-median-of-squares plane.
    let start = if config.robust_rounds > 0 { least_median_plane(points) } else { None };
    let (mut plane, mut inlier) = match start {
        Some(p) => (p, Vec::new()),
        None => {
            let all = vec![true; points.len()];
            (least_squares(points, &all).ok_or_else(|| fail("points are collinear (no plane)".into()))?, all)
        }
    };
    let mut abs_res = Vec::with_capacity(points.len());
    for _ in 0..config.robust_rounds {
        abs_res.clear();
        let current_all = inlier.is_empty();
        // The scale from an even stride of at most LMEDS_EVAL_POINTS current inliers.
        let stride = points.len().div_ceil(LMEDS_EVAL_POINTS).max(1);
        abs_res.extend(
            points
                .iter()
                .enumerate()
                .filter(|(i, _)| current_all || inlier[*i])
                .step_by(stride)
                .map(|(_, p)| (p.z - plane.z_at(p.x, p.y)).abs()),
        );
        let sigma = 1.4826 * median(&mut abs_res);
        let gate = (config.outlier_k * sigma).max(config.min_gate_m);
        let next: Vec<bool> = points.iter().map(|p| (p.z - plane.z_at(p.x, p.y)).abs() <= gate).collect();
        if next == inlier || next.iter().filter(|k| **k).count() < config.min_points {
            break;
        }
        match least_squares(points, &next) {
            Some(p) => {
                plane = p;
                inlier = next;
            }
            None => break,
        }
    }
    if inlier.is_empty() {
        // The robust start was never refined: fall back to least squares on everything.
        inlier = vec![true; points.len()];
        plane = least_squares(points, &inlier).ok_or_else(|| fail("points are collinear (no plane)".into()))?;
    }
    let (mut ss, mut n) = (0.0, 0usize);
    for (p, _) in points.iter().zip(&inlier).filter(|(_, k)| **k) {
        ss += (p.z - plane.z_at(p.x, p.y)).powi(2);
        n += 1;
    }
    Ok(PlaneFit { plane, points: points.len(), inliers: n, rms_residual_m: (ss / n.max(1) as f64).sqrt() })
}

/// Candidate planes tried by [`least_median_plane`].
const LMEDS_SAMPLES: usize = 48;
/// Points the median of each candidate is taken over (an even stride through the set).
const LMEDS_EVAL_POINTS: usize = 256;

/// The least-median-of-squares plane (Rousseeuw): of planes through deterministic
/// pseudo-random point triples, the one with the smallest median absolute residual. It
/// tolerates up to half the points being outliers; `None` if every triple is degenerate.
fn least_median_plane(points: &[Point3]) -> Option<Plane> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in points {
        (x0, y0, x1, y1) = (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y));
    }
    let min_det = 1e-3 * (x1 - x0).max(y1 - y0).powi(2);
    let stride = n.div_ceil(LMEDS_EVAL_POINTS).max(1);
    let mut rng = crate::synth::SplitMix64(0x1f0e_5eed ^ n as u64);
    let mut pick = || (rng.next_u64() % n as u64) as usize;
    let mut best: Option<(f64, Plane)> = None;
    let mut res = Vec::with_capacity(n / stride + 1);
    for _ in 0..LMEDS_SAMPLES {
        let (a, b, c) = (points[pick()], points[pick()], points[pick()]);
        let (ux, uy, uz) = (b.x - a.x, b.y - a.y, b.z - a.z);
        let (vx, vy, vz) = (c.x - a.x, c.y - a.y, c.z - a.z);
        let det = ux * vy - uy * vx;
        if det.abs() <= min_det {
            continue;
        }
        let a1 = (uz * vy - vz * uy) / det;
        let a2 = (vz * ux - uz * vx) / det;
        let plane = Plane { a1, a2, a3: a.z - a1 * a.x - a2 * a.y };
        res.clear();
        res.extend(points.iter().step_by(stride).map(|p| (p.z - plane.z_at(p.x, p.y)).abs()));
        let med = median(&mut res);
        if best.is_none_or(|(m, _)| med < m) {
            best = Some((med, plane));
        }
    }
    best.map(|(_, p)| p)
}

/// Median of `v` (reordered); 0 for an empty slice.
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// Eq. 2 on the selected points, in centred coordinates; `None` if degenerate.
fn least_squares(points: &[Point3], keep: &[bool]) -> Option<Plane> {
    let (mut n, mut mx, mut my, mut mz) = (0.0, 0.0, 0.0, 0.0);
    for (p, _) in points.iter().zip(keep).filter(|(_, k)| **k) {
        n += 1.0;
        mx += p.x;
        my += p.y;
        mz += p.z;
    }
    if n < 3.0 {
        return None;
    }
    (mx, my, mz) = (mx / n, my / n, mz / n);
    let (mut sxx, mut sxy, mut syy, mut sxz, mut syz) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, _) in points.iter().zip(keep).filter(|(_, k)| **k) {
        let (dx, dy, dz) = (p.x - mx, p.y - my, p.z - mz);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
        sxz += dx * dz;
        syz += dy * dz;
    }
    let det = sxx * syy - sxy * sxy;
    if det.is_nan() || det <= 1e-9 * sxx * syy || sxx * syy <= 0.0 {
        return None;
    }
    let a1 = (sxz * syy - syz * sxy) / det;
    let a2 = (syz * sxx - sxz * sxy) / det;
    let plane = Plane { a1, a2, a3: mz - a1 * mx - a2 * my };
    (a1.is_finite() && a2.is_finite() && plane.a3.is_finite()).then_some(plane)
}

/// A surface aligned perpendicular to the optical axis: its plane, the paper's angles and
/// its orthographic metric mask.
#[derive(Clone, Debug, PartialEq)]
pub struct AlignedSurface {
    /// The region's label.
    pub label: u32,
    /// `mask_cells × mask_cells`; cell `(i, j)` is at aligned `q = ((i − h)·s, (j − h)·s)`,
    /// `h = (mask_cells − 1)/2`, `s` = [`Self::metres_per_cell`]: the centroid is at the
    /// centre, column `i` grows along aligned `+x`, row `j` along aligned `+y`.
    pub mask: Image<bool>,
    /// Metric size of a cell, metres.
    pub metres_per_cell: f64,
    /// Region pixels rasterised (after growing).
    pub area_px: usize,
    /// Area-weighted centroid on the fitted plane, camera frame, metres.
    pub centroid_in_camera: [f64; 3],
    /// Unit normal towards the camera (`n_z < 0`), camera frame.
    pub normal_in_camera: [f64; 3],
    /// The paper's `A_x`, radians.
    pub ax_rad: f64,
    /// The paper's `A_y`, radians.
    pub ay_rad: f64,
    /// `R = R_y(A_y)·R_x(A_x)`: `q = R·(p − c)`.
    pub aligned_from_camera: Mat3,
    /// The fitted plane.
    pub plane: Plane,
    /// RMS vertical residual of the fit's inliers, metres.
    pub rms_residual_m: f64,
    /// Points fitted (after erosion and the confidence threshold).
    pub fit_points: usize,
    /// Points kept by the robust fit.
    pub inliers: usize,
    /// Aligned bounding box of the surface about its centroid, `[x_min, y_min, x_max, y_max]`,
    /// metres.
    pub extent_m: [f64; 4],
    /// The surface reaches beyond the mask window (too large to be a part's face); its mask
    /// is cut off.
    pub clipped: bool,
}

impl AlignedSurface {
    /// Tilt of the surface from facing the camera, radians.
    pub fn tilt_rad(&self) -> f64 {
        self.plane.tilt_rad()
    }

    /// The point at aligned in-plane coordinates `(qx, qy)`, camera frame.
    pub fn point_in_camera(&self, qx: f64, qy: f64) -> Point3 {
        Point3::from(self.centroid_in_camera) + self.aligned_from_camera.transpose() * Vec3::new(qx, qy, 0.0)
    }

    /// The pose of the surface's frame rotated by `angle_rad` about its normal: origin at the
    /// centroid, `+z` along `−N̂` (into the part), `+x`/`+y` the aligned axes rotated by
    /// `angle_rad` (`R_z`, right-handed about `+z`). With no tilt and angle 0 its axes are the
    /// camera's.
    pub fn camera_from_face(&self, angle_rad: f64) -> Iso3 {
        let rz = Rotation3::from_axis_angle(&Vec3::z_axis(), angle_rad).into_inner();
        let r = self.aligned_from_camera.transpose() * rz;
        let rotation = UnitQuat::from_matrix(&r);
        Iso3::from_parts(Point3::from(self.centroid_in_camera).coords.into(), rotation)
    }
}

/// Fits the plane of `region` and aligns it (the module doc gives the steps).
pub fn align_region(
    depth: &DepthMap,
    regions: &RegionMap,
    region: &Region,
    intrinsics: &CameraIntrinsics,
    config: &PlaneConfig,
) -> Result<AlignedSurface> {
    config.validate()?;
    check_sizes(depth, regions, intrinsics)?;
    align_checked(depth, regions, region, intrinsics, config)
}

/// [`align_region`] without re-checking the configuration and sizes.
pub(crate) fn align_checked(
    depth: &DepthMap,
    regions: &RegionMap,
    region: &Region,
    intrinsics: &CameraIntrinsics,
    config: &PlaneConfig,
) -> Result<AlignedSurface> {
    let fitted = fit_region(depth, regions, region, intrinsics, config)?;
    rasterise(&fitted, intrinsics, config)
}

/// A region's crop and fitted plane: the first half of [`align_region`].
pub(crate) struct FittedRegion {
    /// The region's label.
    pub label: u32,
    /// Its crop (grown as configured).
    pub crop: RegionCrop,
    /// The robust plane.
    pub fit: PlaneFit,
}

/// Steps 1–2 of the module doc: the region's points and their robust plane, refused when too
/// steep.
pub(crate) fn fit_region(
    depth: &DepthMap,
    regions: &RegionMap,
    region: &Region,
    intrinsics: &CameraIntrinsics,
    config: &PlaneConfig,
) -> Result<FittedRegion> {
    let label = region.label;
    let crop = RegionCrop::new(regions, region, config.grow_px + 1, config.grow_px)?;
    // 1. Points.
    let gather = |mask: &[u8]| -> Vec<Point3> {
        let mut pts = Vec::new();
        for y in 0..crop.h {
            for x in 0..crop.w {
                if mask[y * crop.w + x] == 0 {
                    continue;
                }
                let (u, v) = (crop.x0 + x, crop.y0 + y);
                // Only the region's own pixels carry its depth (not the grown edge band).
                if *regions.labels.get(u, v) != label {
                    continue;
                }
                let z = f64::from(*depth.depth_m.get(u, v));
                let c = *depth.confidence.get(u, v);
                if z.is_finite() && z > 0.0 && c >= config.min_confidence && c.is_finite() {
                    pts.push(intrinsics.unproject(u as f64, v as f64, z));
                }
            }
        }
        pts
    };
    let mut points = gather(&crop.eroded(config.fit_erosion_px));
    if points.len() < config.min_points {
        points = gather(&crop.inside);
    }
    if points.len() > config.max_fit_points {
        // An even stride through the region (row-major order keeps its spread).
        let stride = points.len().div_ceil(config.max_fit_points);
        points = points.into_iter().step_by(stride).collect();
    }
    // 2. Plane.
    let fit = fit_plane_for(label, &points, config)?;
    let tilt = fit.plane.tilt_rad();
    if tilt > config.max_tilt_rad {
        return Err(BinVisionError::Surface {
            label,
            reason: format!(
                "plane tilted {:.1}° from the optical axis (at most {:.1}°)",
                tilt.to_degrees(),
                config.max_tilt_rad.to_degrees()
            ),
        });
    }
    Ok(FittedRegion { label, crop, fit })
}

/// Steps 3–5 of the module doc: angles, alignment and the aligned mask.
pub(crate) fn rasterise(fitted: &FittedRegion, intrinsics: &CameraIntrinsics, config: &PlaneConfig) -> Result<AlignedSurface> {
    let FittedRegion { label, crop, fit } = fitted;
    let label = *label;
    let fail = |reason: String| BinVisionError::Surface { label, reason };
    let plane = fit.plane;
    // 3. Angles and the alignment rotation.
    let (ax, ay) = plane.alignment_angles();
    let r = alignment_rotation(ax, ay);
    let normal = plane.normal();
    // 5. Ray–plane intersections: centroid and aligned extent.
    let (mut sw, mut sp) = (0.0, Vec3::zeros());
    let (mut qx0, mut qy0, mut qx1, mut qy1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    let mut area_px = 0usize;
    let mut max_footprint: f64 = 0.0;
    for y in 0..crop.h {
        for x in 0..crop.w {
            if crop.inside[y * crop.w + x] == 0 {
                continue;
            }
            let ray = intrinsics.unproject((crop.x0 + x) as f64, (crop.y0 + y) as f64, 1.0).coords;
            let t = plane
                .ray_depth(ray.x, ray.y)
                .ok_or_else(|| fail("a pixel's ray does not meet the fitted plane in front of the camera".into()))?;
            let cos = normal.dot(&ray).abs();
            let weight = t * t / cos.max(1e-9);
            let p = ray * t;
            sw += weight;
            sp += p * weight;
            let q = r * p;
            (qx0, qy0, qx1, qy1) = (qx0.min(q.x), qy0.min(q.y), qx1.max(q.x), qy1.max(q.y));
            max_footprint = max_footprint.max(t * ray.norm() / (intrinsics.fx.min(intrinsics.fy) * (cos / ray.norm()).max(1e-3)));
            area_px += 1;
        }
    }
    let c = sp / sw;
    let qc = r * c;
    let margin = max_footprint;
    let extent_m = [qx0 - qc.x - margin, qy0 - qc.y - margin, qx1 - qc.x + margin, qy1 - qc.y + margin];
    // Rasterise by inverse mapping.
    let n = config.mask_cells;
    let s = config.metres_per_cell;
    let half = (n as f64 - 1.0) / 2.0;
    let window = half * s;
    let clipped = extent_m[0] < -window || extent_m[1] < -window || extent_m[2] > window || extent_m[3] > window;
    let cell_range = |lo: f64, hi: f64| -> (usize, usize) {
        let a = ((lo / s + half).floor() - 1.0).clamp(0.0, n as f64 - 1.0) as usize;
        let b = ((hi / s + half).ceil() + 1.0).clamp(0.0, n as f64 - 1.0) as usize;
        (a, b)
    };
    let (i0, i1) = cell_range(extent_m[0], extent_m[2]);
    let (j0, j1) = cell_range(extent_m[1], extent_m[3]);
    let rt = r.transpose();
    let (ex, ey) = (rt.column(0).into_owned(), rt.column(1).into_owned());
    let mut mask = Image::filled(n, n, false);
    // Without distortion the plane-to-image map is a homography: the homogeneous image point
    // of cell (i, j) is K·c + K·e_x·q_x + K·e_y·q_y.
    let k_of = |p: &Vec3| Vec3::new(intrinsics.fx * p.x + intrinsics.cx * p.z, intrinsics.fy * p.y + intrinsics.cy * p.z, p.z);
    let (kc, kx, ky) = (k_of(&c), k_of(&ex), k_of(&ey));
    let ideal = intrinsics.distortion.is_none();
    for j in j0..=j1 {
        let qy = (j as f64 - half) * s;
        let row = mask.row_mut(j);
        if ideal {
            let step = kx * s;
            let mut h = kc + kx * ((i0 as f64 - half) * s) + ky * qy;
            for cell in &mut row[i0..=i1] {
                if h.z > 1e-9 {
                    let inv = 1.0 / h.z;
                    *cell = crop.covers(h.x * inv, h.y * inv);
                }
                h += step;
            }
        } else {
            for (i, cell) in row.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                let qx = (i as f64 - half) * s;
                if let Some([u, v]) = intrinsics.project(&Point3::from(c + ex * qx + ey * qy)) {
                    *cell = crop.covers(u, v);
                }
            }
        }
    }
    Ok(AlignedSurface {
        label,
        mask,
        metres_per_cell: s,
        area_px,
        centroid_in_camera: [c.x, c.y, c.z],
        normal_in_camera: [normal.x, normal.y, normal.z],
        ax_rad: ax,
        ay_rad: ay,
        aligned_from_camera: r,
        plane,
        rms_residual_m: fit.rms_residual_m,
        fit_points: fit.points,
        inliers: fit.inliers,
        extent_m,
        clipped,
    })
}

#[cfg(test)]
mod tests;
