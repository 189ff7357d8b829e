//! The support surface (the table) in a disparity map, and the pixels that rise above it:
//! segmentation that does not depend on the lighting.
//!
//! Binarising the grey image finds a part only where it is brighter than the table. Under a
//! low, one-sided light the facets turned away from the light are as dark as the table and
//! drop out of the mask, so the contour (BOF) and everything measured inside it change with
//! the time of day. The stereo pair knows better: every pixel of a part is nearer than the
//! table under it, however it is lit.
//!
//! A plane in the scene is an affine function of the pixel in a rectified disparity map,
//! `d(u, v) = a·u + b·v + c` (for `Z = p·X + q·Y + r`, `1/Z` is affine in `u, v`), so
//! [`fit_support`] fits that function robustly (start from the median disparity, then least
//! squares over the pixels within 3 σ, σ from the median absolute deviation, five rounds) on
//! a grid of valid disparities. [`raised_mask`] marks the pixels whose disparity exceeds the
//! plane by more than [`SupportConfig::min_rise_px`] and [`SupportConfig::sigmas`] σ, then
//! opens the mask with a 3×3 square to drop isolated mismatches.
//! [`segment_with_support`] joins that mask with the grey level's: an object is a connected
//! region of the union that holds at least one bright pixel, so a part counts as soon as any
//! of it is lit, and its dark flanks come with it.
//!
//! The union is a little larger than the silhouette (a block-matching window straddling the
//! edge takes the part's disparity: about half a window, 2 px for a 5×5 window) and is
//! larger the same way in training and in use.

use ct_types::{GrayImage, Image, StereoCalibration};
use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError, check_size};
use crate::segment::{Blob, SegmentConfig, binarize, blobs_from_mask, dilate3, erode3};
use crate::stereo::DisparityMap;

/// Parameters of [`raised_mask`] and [`segment_with_support`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SupportConfig {
    /// A pixel is raised when its disparity exceeds the support's by more than this, pixels
    /// (0.5 px is about 5 mm at 0.8 m with the Bumblebee2's f·b).
    pub min_rise_px: f32,
    /// … and by more than this many σ of the support's own disparity noise.
    pub sigmas: f32,
    /// Sample the support every this many pixels in x and y when fitting it.
    pub fit_stride: usize,
    /// Erode the raised mask by this many pixels after opening it: block matching gives a
    /// part's disparity to the support pixels within half a window of its edge, so the
    /// raised region overhangs the silhouette by about `block_size / 2`.
    #[serde(default)]
    pub shrink_px: usize,
}

impl Default for SupportConfig {
    /// 0.5 px, 4 σ, every 4th pixel, shrunk by 1 px.
    fn default() -> Self {
        Self { min_rise_px: 0.5, sigmas: 4.0, fit_stride: 4, shrink_px: 1 }
    }
}

/// The support plane in disparity space: `d(u, v) = a·u + b·v + c`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SupportPlane {
    /// Disparity change per pixel along x.
    pub a: f64,
    /// Disparity change per pixel along y.
    pub b: f64,
    /// Disparity at pixel (0, 0).
    pub c: f64,
    /// Robust standard deviation of the support's disparities about the plane, pixels.
    pub sigma_px: f64,
    /// Samples within 3 σ in the last round.
    pub inliers: usize,
}

impl SupportPlane {
    /// The support's disparity at pixel `(u, v)`.
    pub fn disparity_at(&self, u: f64, v: f64) -> f64 {
        self.a * u + self.b * v + self.c
    }

    /// Height above the plane, metres (positive towards the camera), of the point seen at
    /// pixel `(u, v)` with disparity `d` by the rectified rig `calibration`. In the camera
    /// frame the plane is `a·fx·X + b·fy·Y + (a·cx + b·cy + c)·Z = fx·B`.
    pub fn height_m(&self, u: f64, v: f64, d: f64, calibration: &StereoCalibration) -> f64 {
        let k = &calibration.intrinsics;
        let fb = calibration.focal_baseline_px_m();
        let n = [self.a * k.fx, self.b * k.fy, self.a * k.cx + self.b * k.cy + self.c];
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let z = fb / d.max(1e-6);
        let p = [(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z];
        (fb - (n[0] * p[0] + n[1] * p[1] + n[2] * p[2])) / norm
    }
}

/// Fewest samples a support fit accepts.
const MIN_SAMPLES: usize = 50;

/// Fits the support plane to the valid disparities of `disparity` on a grid of `stride`,
/// leaving out the pixels where `exclude` is `true` (e.g. the bright objects).
pub fn fit_support(disparity: &DisparityMap, exclude: Option<&Image<bool>>, stride: usize) -> Result<SupportPlane> {
    let (w, h) = (disparity.width(), disparity.height());
    if let Some(ex) = exclude {
        check_size("exclusion mask", ex, "the disparity map", w, h)?;
    }
    if stride == 0 {
        return Err(VisionError::Config { field: "SupportConfig.fit_stride", value: "0".into(), expected: "at least 1" });
    }
    let samples: Vec<(f64, f64, f64)> = (0..h)
        .step_by(stride)
        .flat_map(|y| (0..w).step_by(stride).map(move |x| (x, y)))
        .filter(|&(x, y)| !exclude.is_some_and(|m| *m.get(x, y)))
        .filter_map(|(x, y)| disparity.get(x, y).map(|d| (x as f64, y as f64, f64::from(d))))
        .collect();
    fit_plane(&samples)
}

/// Robust plane `d = a·u + b·v + c` through `(u, v, d)` samples (see the module doc).
pub fn fit_plane(samples: &[(f64, f64, f64)]) -> Result<SupportPlane> {
    if samples.len() < MIN_SAMPLES {
        return Err(VisionError::TooFewPixels { what: "valid disparities on the support", got: samples.len(), need: MIN_SAMPLES });
    }
    let mut ds: Vec<f64> = samples.iter().map(|s| s.2).collect();
    let mut plane = SupportPlane { a: 0.0, b: 0.0, c: median(&mut ds), sigma_px: 0.0, inliers: 0 };
    for _ in 0..5 {
        let (res, sigma) = residuals(samples, &plane);
        let inliers: Vec<&(f64, f64, f64)> = samples.iter().zip(&res).filter(|(_, r)| **r <= 3.0 * sigma).map(|(s, _)| s).collect();
        let Some((a, b, c)) = least_squares_plane(&inliers) else { break };
        plane = SupportPlane { a, b, c, sigma_px: sigma, inliers: inliers.len() };
    }
    plane.sigma_px = residuals(samples, &plane).1;
    if plane.inliers < MIN_SAMPLES {
        return Err(VisionError::TooFewPixels { what: "disparities on one support plane", got: plane.inliers, need: MIN_SAMPLES });
    }
    Ok(plane)
}

/// The samples' absolute residuals from `plane`, and their robust σ: 1.4826 × the median
/// absolute deviation (σ for Gaussian noise), at least 0.02 px so that a noise-free map
/// stays usable.
fn residuals(samples: &[(f64, f64, f64)], plane: &SupportPlane) -> (Vec<f64>, f64) {
    let res: Vec<f64> = samples.iter().map(|s| (s.2 - plane.disparity_at(s.0, s.1)).abs()).collect();
    let mut sorted = res.clone();
    let sigma = (1.4826 * median(&mut sorted)).max(0.02);
    (res, sigma)
}

fn median(v: &mut [f64]) -> f64 {
    let k = v.len() / 2;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

/// Least-squares `d = a·u + b·v + c` over `samples`, centred for conditioning; `None` when
/// the samples do not span a plane.
fn least_squares_plane(samples: &[&(f64, f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = samples.len() as f64;
    if samples.len() < 3 {
        return None;
    }
    let (mu, mv, md) = samples.iter().fold((0.0, 0.0, 0.0), |acc, s| (acc.0 + s.0 / n, acc.1 + s.1 / n, acc.2 + s.2 / n));
    let (mut suu, mut suv, mut svv, mut sud, mut svd) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for s in samples {
        let (u, v, d) = (s.0 - mu, s.1 - mv, s.2 - md);
        suu += u * u;
        suv += u * v;
        svv += v * v;
        sud += u * d;
        svd += v * d;
    }
    let det = suu * svv - suv * suv;
    if det.abs() <= 1e-9 * (suu * svv).max(1e-300) {
        return None;
    }
    let a = (sud * svv - svd * suv) / det;
    let b = (svd * suu - sud * suv) / det;
    Some((a, b, md - a * mu - b * mv))
}

/// Pixels whose disparity rises above `plane` by more than
/// `max(config.min_rise_px, config.sigmas · σ)`, closed then opened with a 3×3 square and eroded by
/// [`SupportConfig::shrink_px`].
pub fn raised_mask(disparity: &DisparityMap, plane: &SupportPlane, config: &SupportConfig) -> Image<bool> {
    let rise = f64::from(config.min_rise_px).max(f64::from(config.sigmas) * plane.sigma_px);
    let raw = Image::from_fn(disparity.width(), disparity.height(), |x, y| {
        disparity.get(x, y).is_some_and(|d| f64::from(d) - plane.disparity_at(x as f64, y as f64) > rise)
    });
    // Close the gaps of sparse matches on dark flanks, then drop isolated mismatches.
    let mut mask = dilate3(&erode3(&erode3(&dilate3(&raw))));
    for _ in 0..config.shrink_px {
        mask = erode3(&mask);
    }
    mask
}

/// Segments `left` as [`crate::segment::segment_objects`] does, with the raised pixels of
/// `disparity` (left-referenced) joined to the grey level's objects: the connected regions
/// of the union that hold a bright pixel, in the paper's order. Returns the blobs and the
/// support plane. Falls back to the grey level alone (and `None`) when no support plane
/// can be fitted.
pub fn segment_with_support(
    left: &GrayImage,
    disparity: &DisparityMap,
    segment: &SegmentConfig,
    config: &SupportConfig,
) -> Result<(Vec<Blob>, Option<SupportPlane>)> {
    let (bright, _) = binarize(left, segment)?;
    check_size("disparity map", &disparity.disparity, "the left image", left.width(), left.height())?;
    let roi = segment.roi.unwrap_or(crate::segment::BBox { x0: 0, y0: 0, x1: left.width() - 1, y1: left.height() - 1 });
    let plane = match fit_support(disparity, Some(&bright), config.fit_stride) {
        Ok(p) => p,
        Err(VisionError::TooFewPixels { .. }) => return Ok((blobs_from_mask(&bright, roi, segment), None)),
        Err(e) => return Err(e),
    };
    let raised = raised_mask(disparity, &plane, config);
    let union = Image::from_fn(left.width(), left.height(), |x, y| roi.contains(x, y) && (*bright.get(x, y) || *raised.get(x, y)));
    let mut blobs: Vec<Blob> = blobs_from_mask(&union, roi, segment).into_iter().filter(|b| b.pixels().any(|(x, y)| *bright.get(x, y))).collect();
    for (i, b) in blobs.iter_mut().enumerate() {
        b.index = i;
    }
    Ok((blobs, Some(plane)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::{Polarity, Threshold};

    /// A tilted table (disparity 70 + 0.01·u − 0.02·v with ±0.1 px alternating noise) and a
    /// square part rising 3 px above it at (40..60, 30..50), bright only on its left half.
    fn scene() -> (GrayImage, DisparityMap) {
        let (w, h) = (120, 90);
        let part = |x: usize, y: usize| (40..60).contains(&x) && (30..50).contains(&y);
        let disp = Image::from_fn(w, h, |x, y| {
            let table = 70.0 + 0.01 * x as f32 - 0.02 * y as f32 + if (x + y) % 2 == 0 { 0.1 } else { -0.1 };
            if x < 8 {
                DisparityMap::INVALID
            } else if part(x, y) {
                table + 3.0
            } else {
                table
            }
        });
        let left = Image::from_fn(w, h, |x, y| if part(x, y) && x < 50 { 200 } else { 30 });
        (left, DisparityMap { disparity: disp })
    }

    fn bright() -> SegmentConfig {
        SegmentConfig { threshold: Threshold::Fixed(100), polarity: Polarity::Bright, ..SegmentConfig::default() }
    }

    #[test]
    fn the_support_plane_is_recovered_with_the_part_as_outliers() {
        let (_, disp) = scene();
        let plane = fit_support(&disp, None, 1).expect("fits");
        assert!((plane.a - 0.01).abs() < 1e-3 && (plane.b + 0.02).abs() < 1e-3, "{plane:?}");
        assert!((plane.disparity_at(60.0, 45.0) - (70.0 + 0.6 - 0.9)).abs() < 0.05, "{plane:?}");
        assert!(plane.sigma_px < 0.2, "{plane:?}");
    }

    #[test]
    fn the_dark_half_of_a_part_joins_its_bright_half() {
        let (left, disp) = scene();
        let grey_only = crate::segment::segment_objects(&left, &bright()).expect("segments");
        assert_eq!(grey_only.len(), 1);
        assert_eq!(grey_only[0].area_px, 10 * 20, "the grey level sees the lit half only");
        // An ideal matcher: nothing overhangs, nothing to shrink.
        let exact = SupportConfig { shrink_px: 0, ..SupportConfig::default() };
        let (blobs, plane) = segment_with_support(&left, &disp, &bright(), &exact).expect("segments");
        assert!(plane.is_some());
        assert_eq!(blobs.len(), 1);
        assert_eq!(blobs[0].area_px, 20 * 20, "the whole part");
        assert_eq!(blobs[0].bbox, crate::segment::BBox { x0: 40, y0: 30, x1: 59, y1: 49 });
    }

    #[test]
    fn a_raised_region_without_a_lit_pixel_is_not_an_object() {
        let (_, disp) = scene();
        let dark = Image::filled(120, 90, 30u8);
        let (blobs, _) = segment_with_support(&dark, &disp, &bright(), &SupportConfig::default()).expect("segments");
        assert!(blobs.is_empty());
    }

    #[test]
    fn without_a_support_the_grey_level_alone_segments() {
        let (left, _) = scene();
        let empty = DisparityMap { disparity: Image::filled(120, 90, DisparityMap::INVALID) };
        let (blobs, plane) = segment_with_support(&left, &empty, &bright(), &SupportConfig::default()).expect("segments");
        assert!(plane.is_none());
        assert_eq!(blobs.len(), 1);
        assert_eq!(blobs[0].area_px, 200);
    }

    #[test]
    fn heights_above_a_tilted_plane_are_perpendicular_distances() {
        // A table tilted 25° about the camera's x axis, 0.8 m away at the optical axis, and
        // points 3.5 cm above it along its normal.
        let cal = StereoCalibration { intrinsics: ct_types::CameraIntrinsics::ideal(640, 480, 513.5), baseline_m: 0.12 };
        let k = cal.intrinsics;
        let fb = cal.focal_baseline_px_m();
        let t = 25f64.to_radians();
        let normal = [0.0, t.sin(), -t.cos()]; // towards the camera
        let origin = [0.0, 0.0, 0.8];
        let disparity_of = |p: [f64; 3]| (k.fx * p[0] / p[2] + k.cx, k.fy * p[1] / p[2] + k.cy, fb / p[2]);
        let on_plane = |x: f64, y: f64| {
            let (e1, e2) = ([1.0, 0.0, 0.0], [0.0, t.cos(), t.sin()]);
            [origin[0] + x * e1[0] + y * e2[0], origin[1] + x * e1[1] + y * e2[1], origin[2] + x * e1[2] + y * e2[2]]
        };
        let samples: Vec<(f64, f64, f64)> =
            (0..400).map(|i| disparity_of(on_plane(f64::from(i % 20) * 0.02 - 0.2, f64::from(i / 20) * 0.02 - 0.2))).collect();
        let plane = fit_plane(&samples).expect("fits");
        for (x, y) in [(0.0, 0.0), (0.1, -0.1), (-0.15, 0.12)] {
            let q = on_plane(x, y);
            let p = [q[0] + 0.035 * normal[0], q[1] + 0.035 * normal[1], q[2] + 0.035 * normal[2]];
            let (u, v, d) = disparity_of(p);
            let h = plane.height_m(u, v, d, &cal);
            assert!((h - 0.035).abs() < 1e-6, "height {h} at ({x}, {y})");
            let (u, v, d) = disparity_of(q);
            assert!(plane.height_m(u, v, d, &cal).abs() < 1e-6);
        }
    }

    #[test]
    fn a_zero_stride_is_a_config_error() {
        let (_, disp) = scene();
        assert!(matches!(fit_support(&disp, None, 0), Err(VisionError::Config { field: "SupportConfig.fit_stride", .. })));
    }
}
