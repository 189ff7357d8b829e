//! From disparity to depth over an object's region (paper §5, §8.2): the disparity
//! histogram of the descriptor and the 3-D facts a grasp needs.
//!
//! # The histogram
//! 16 bins over the region's valid disparities, each value the fraction of the region's
//! valid pixels in the bin (so the values are in `[0, 1]`), repeated 11 times → 176
//! elements. The paper does not say what the bins span; [`DepthBinning`] offers four
//! choices. The default is the depth below the object's own highest point, in metres:
//! invariant to where the part lies and to the camera height, independent of the support's
//! disparity, and it separates parts whose silhouettes agree but whose top profiles differ
//! (rounded vs pyramidal). The height above the surrounding support is the alternative when
//! the support is textured enough to match.
//!
//! # The surround
//! Pixels in a ring of [`DepthConfig::ring_px`] around the object's bounding box that are not
//! in the object; their median depth is the support surface under the object. Heights assume
//! the camera looks roughly perpendicular onto the support (height = surround depth − depth).

use ct_types::StereoCalibration;
use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError, check_size};
use crate::segment::Blob;
use crate::stereo::DisparityMap;

/// Bins of the disparity histogram.
pub const DEPTH_BINS: usize = 16;
/// Repetitions of each bin value.
pub const DEPTH_REPEAT: usize = 11;
/// Elements of the depth part of the descriptor.
pub const DEPTH_LEN: usize = DEPTH_BINS * DEPTH_REPEAT;

/// What the 16 histogram bins span.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum DepthBinning {
    /// Depth below the object's own highest point (see [`DepthConfig::highest_quantile`]),
    /// `[0, range_m)`, metres: the profile of the top, independent of the support (whose
    /// disparity is unreliable when it is untextured, as in celltwin's renders).
    DepthBelowTop {
        /// Top of the last bin, metres.
        range_m: f64,
    },
    /// Height above the plane of the surround ring, `[0, max_height_m)`, metres, measured
    /// along the plane's normal ([`crate::support::fit_plane`] on the ring's disparities):
    /// invariant to where the part lies, to the camera height and to the slope of the
    /// support. Falls back to [`DepthBinning::DepthBelowTop`] over the same range when the
    /// ring does not hold a plane (an untextured support).
    HeightAboveLocalPlane {
        /// Top of the last bin, metres.
        max_height_m: f64,
    },
    /// Height above the surround, `[0, max_height_m)`, metres (higher values go in the last
    /// bin, lower ones in the first).
    HeightAboveSurround {
        /// Top of the last bin, metres.
        max_height_m: f64,
    },
    /// Disparity minus the surround's disparity, `[0, range_px)`.
    RelativeDisparity {
        /// Top of the last bin, pixels.
        range_px: f64,
    },
    /// Raw disparity, `[min_px, max_px)`.
    Disparity {
        /// Bottom of the first bin.
        min_px: f64,
        /// Top of the last bin.
        max_px: f64,
    },
}

/// Parameters of the depth measurements.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthConfig {
    /// Histogram bins.
    pub binning: DepthBinning,
    /// Width of the surround ring, pixels.
    pub ring_px: usize,
    /// The "highest point" is this quantile of the region's depths (nearest first), so that
    /// a few wrong disparities do not make it.
    pub highest_quantile: f64,
    /// Fewer valid (and neighbour-supported) disparities than this fraction of the region is
    /// an error.
    pub min_valid_fraction: f64,
}

impl Default for DepthConfig {
    /// Depth below the top up to 4 cm (the KR16 workpieces are 3.5 cm tall), 6 px ring,
    /// highest point at the 2 % quantile, at least 10 % valid.
    fn default() -> Self {
        Self {
            binning: DepthBinning::DepthBelowTop { range_m: 0.04 },
            ring_px: 6,
            highest_quantile: 0.02,
            min_valid_fraction: 0.1,
        }
    }
}

/// 3-D facts about an object, in the reference (left) camera frame, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectDepth {
    /// Fraction of the region's pixels with a valid disparity.
    pub valid_fraction: f64,
    /// Mean depth of the region, metres along `+z`.
    pub mean_depth_m: f64,
    /// Median depth of the region.
    pub median_depth_m: f64,
    /// The highest point (nearest the camera, at [`DepthConfig::highest_quantile`]).
    pub highest_point_in_camera: [f64; 3],
    /// The region's centroid pixel unprojected at the median depth.
    pub centroid_in_camera: [f64; 3],
    /// Median depth of the surround ring (the support), if it had valid disparities.
    pub surround_depth_m: Option<f64>,
    /// Height of the highest point above the surround, if known.
    pub height_m: Option<f64>,
}

/// Whether the disparity at `(x, y)` is supported by at least [`MIN_SUPPORT`] of its 8
/// neighbours within 1 px: isolated matches on untextured surfaces are mostly wrong.
fn supported(disparity: &DisparityMap, x: usize, y: usize, d: f32) -> bool {
    let mut n = 0;
    for dy in -1isize..=1 {
        for dx in -1isize..=1 {
            if (dx, dy) == (0, 0) {
                continue;
            }
            let (xx, yy) = (x as isize + dx, y as isize + dy);
            if xx >= 0 && yy >= 0 && disparity.get(xx as usize, yy as usize).is_some_and(|e| (e - d).abs() <= 1.0) {
                n += 1;
            }
        }
    }
    n >= MIN_SUPPORT
}

/// Neighbours that must agree with a disparity for it to count (see [`supported`]).
const MIN_SUPPORT: usize = 3;

/// Valid, supported `(x, y, disparity)` of the blob's pixels and the surround's disparities.
fn samples(blob: &Blob, disparity: &DisparityMap, ring: usize) -> (Vec<(usize, usize, f32)>, Vec<(usize, usize, f32)>) {
    let inside: Vec<(usize, usize, f32)> = blob
        .pixels()
        .filter_map(|(x, y)| disparity.get(x, y).filter(|&d| supported(disparity, x, y, d)).map(|d| (x, y, d)))
        .collect();
    let b = blob.bbox;
    let (x0, y0) = (b.x0.saturating_sub(ring), b.y0.saturating_sub(ring));
    let x1 = (b.x1 + ring).min(disparity.width().saturating_sub(1));
    let y1 = (b.y1 + ring).min(disparity.height().saturating_sub(1));
    let mut around = Vec::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            if !b.contains(x, y)
                && let Some(d) = disparity.get(x, y)
            {
                around.push((x, y, d));
            }
        }
    }
    (inside, around)
}

/// Pixels of the surround ring (valid or not).
fn ring_pixels(blob: &Blob, disparity: &DisparityMap, ring: usize) -> usize {
    let b = blob.bbox;
    let (x0, y0) = (b.x0.saturating_sub(ring), b.y0.saturating_sub(ring));
    let x1 = (b.x1 + ring).min(disparity.width().saturating_sub(1));
    let y1 = (b.y1 + ring).min(disparity.height().saturating_sub(1));
    (x1 + 1 - x0) * (y1 + 1 - y0) - b.width() * b.height()
}

fn median(v: &mut [f32]) -> Option<f32> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f32::total_cmp);
    Some(v[v.len() / 2])
}

fn check_inputs(blob: &Blob, disparity: &DisparityMap, calibration: &StereoCalibration) -> Result<()> {
    calibration.validate()?;
    let (w, h) = (calibration.intrinsics.width as usize, calibration.intrinsics.height as usize);
    check_size("disparity map", &disparity.disparity, "the calibration", w, h)?;
    if blob.bbox.x1 >= w || blob.bbox.y1 >= h {
        return Err(VisionError::Config { field: "blob.bbox", value: format!("{:?}", blob.bbox), expected: "inside the image" });
    }
    Ok(())
}

/// Depth facts of `blob` from a left-referenced disparity map.
pub fn object_depth(blob: &Blob, disparity: &DisparityMap, calibration: &StereoCalibration, config: &DepthConfig) -> Result<ObjectDepth> {
    check_inputs(blob, disparity, calibration)?;
    let (mut inside, around) = samples(blob, disparity, config.ring_px);
    let mut around: Vec<f32> = around.into_iter().map(|s| s.2).collect();
    let valid_fraction = inside.len() as f64 / blob.area_px.max(1) as f64;
    let need = ((config.min_valid_fraction * blob.area_px as f64).ceil() as usize).max(1);
    if inside.len() < need {
        return Err(VisionError::TooFewPixels { what: "valid disparities in the object", got: inside.len(), need });
    }
    let fb = calibration.focal_baseline_px_m();
    let depth = |d: f32| fb / f64::from(d).max(1e-3);
    // Nearest first = largest disparity first.
    inside.sort_by(|a, b| b.2.total_cmp(&a.2).then((a.1, a.0).cmp(&(b.1, b.0))));
    let k = ((config.highest_quantile.clamp(0.0, 1.0) * (inside.len() - 1) as f64).round()) as usize;
    let (hx, hy, hd) = inside[k];
    let cam = &calibration.intrinsics;
    let hz = depth(hd);
    let top = cam.unproject(hx as f64, hy as f64, hz);
    let mean_depth_m = inside.iter().map(|s| depth(s.2)).sum::<f64>() / inside.len() as f64;
    let median_depth_m = depth(inside[inside.len() / 2].2);
    let c = cam.unproject(blob.centroid_px[0], blob.centroid_px[1], median_depth_m);
    // The support counts only if enough of the ring matched (an untextured table does not).
    let ring_ok = around.len() >= (ring_pixels(blob, disparity, config.ring_px) / 4).max(1);
    let surround_depth_m = if ring_ok { median(&mut around).map(depth) } else { None };
    Ok(ObjectDepth {
        valid_fraction,
        mean_depth_m,
        median_depth_m,
        highest_point_in_camera: [top.x, top.y, top.z],
        centroid_in_camera: [c.x, c.y, c.z],
        surround_depth_m,
        height_m: surround_depth_m.map(|s| s - hz),
    })
}

/// The 16-bin disparity histogram of `blob` (fractions of its valid pixels).
pub fn disparity_histogram(
    blob: &Blob,
    disparity: &DisparityMap,
    calibration: &StereoCalibration,
    config: &DepthConfig,
) -> Result<[f32; DEPTH_BINS]> {
    check_inputs(blob, disparity, calibration)?;
    let (inside, ring) = samples(blob, disparity, config.ring_px);
    let mut around: Vec<f32> = ring.iter().map(|s| s.2).collect();
    let need = ((config.min_valid_fraction * blob.area_px as f64).ceil() as usize).max(1);
    if inside.len() < need {
        return Err(VisionError::TooFewPixels { what: "valid disparities in the object", got: inside.len(), need });
    }
    let fb = calibration.focal_baseline_px_m();
    // Without a surround, the object's own farthest decile stands in for the support.
    let base_disparity = median(&mut around).unwrap_or_else(|| {
        let mut v: Vec<f32> = inside.iter().map(|s| s.2).collect();
        v.sort_by(f32::total_cmp);
        v[v.len() / 10]
    });
    let below_top = |range_m: f64| -> (Box<dyn Fn(usize, usize, f32) -> f64>, f64, f64) {
        let mut v: Vec<f32> = inside.iter().map(|s| s.2).collect();
        v.sort_by(|a, b| b.total_cmp(a));
        let k = ((config.highest_quantile.clamp(0.0, 1.0) * (v.len() - 1) as f64).round()) as usize;
        let z_top = fb / f64::from(v[k]).max(1e-3);
        (Box::new(move |_, _, d: f32| fb / f64::from(d).max(1e-3) - z_top), 0.0, range_m)
    };
    let (value, lo, hi): (Box<dyn Fn(usize, usize, f32) -> f64>, f64, f64) = match config.binning {
        DepthBinning::DepthBelowTop { range_m } => below_top(range_m),
        DepthBinning::HeightAboveLocalPlane { max_height_m } => {
            let ring: Vec<(f64, f64, f64)> = ring.iter().map(|s| (s.0 as f64, s.1 as f64, f64::from(s.2))).collect();
            match crate::support::fit_plane(&ring) {
                Ok(plane) => {
                    let cal = *calibration;
                    (Box::new(move |x, y, d: f32| plane.height_m(x as f64, y as f64, f64::from(d), &cal)), 0.0, max_height_m)
                }
                // Max height measured from the top down: the same profile, upside down.
                Err(_) => {
                    let (f, _, hi) = below_top(max_height_m);
                    (Box::new(move |x, y, d| max_height_m - f(x, y, d)), 0.0, hi)
                }
            }
        }
        DepthBinning::HeightAboveSurround { max_height_m } => {
            let z0 = fb / f64::from(base_disparity).max(1e-3);
            (Box::new(move |_, _, d: f32| z0 - fb / f64::from(d).max(1e-3)), 0.0, max_height_m)
        }
        DepthBinning::RelativeDisparity { range_px } => (Box::new(move |_, _, d: f32| f64::from(d - base_disparity)), 0.0, range_px),
        DepthBinning::Disparity { min_px, max_px } => (Box::new(|_, _, d: f32| f64::from(d)), min_px, max_px),
    };
    if !(hi > lo && lo.is_finite() && hi.is_finite()) {
        return Err(VisionError::Config { field: "DepthConfig.binning", value: format!("{:?}", config.binning), expected: "a finite, non-empty range" });
    }
    let mut hist = [0f32; DEPTH_BINS];
    for s in &inside {
        let t = (value(s.0, s.1, s.2) - lo) / (hi - lo);
        let bin = ((t * DEPTH_BINS as f64).floor().max(0.0) as usize).min(DEPTH_BINS - 1);
        hist[bin] += 1.0;
    }
    let n = inside.len() as f32;
    Ok(hist.map(|c| c / n))
}

/// The 176-element depth vector: each histogram value repeated 11 times. Values in [0, 1].
pub fn depth_vector(histogram: &[f32; DEPTH_BINS]) -> [f32; DEPTH_LEN] {
    let mut v = [0f32; DEPTH_LEN];
    for (k, &h) in histogram.iter().enumerate() {
        v[k * DEPTH_REPEAT..(k + 1) * DEPTH_REPEAT].fill(h);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::{SegmentConfig, segment_objects};
    use crate::synth;
    use ct_types::{CameraIntrinsics, Image};

    fn rig() -> StereoCalibration {
        StereoCalibration { intrinsics: CameraIntrinsics::ideal(120, 100, 500.0), baseline_m: 0.1 }
    }

    /// A square part on a table at 1 m, seen by an ideal matcher: a pyramid rising 4 cm.
    fn scene() -> (Blob, DisparityMap) {
        let cal = rig();
        let fb = cal.focal_baseline_px_m();
        let img = synth::polygon_image(120, 100, &synth::regular_polygon(60.0, 50.0, 28.0, 4, std::f64::consts::FRAC_PI_4), 200, 30);
        let blob = segment_objects(&img, &SegmentConfig::default()).expect("segments").remove(0);
        let disp = Image::from_fn(120, 100, |x, y| {
            if blob.contains(x, y) {
                let g = ((x as f64 - 60.0).abs().max((y as f64 - 50.0).abs()) / 20.0).min(1.0);
                (fb / (1.0 - 0.04 * (1.0 - g))) as f32
            } else {
                (fb / 1.0) as f32
            }
        });
        (blob, DisparityMap { disparity: disp })
    }

    #[test]
    fn highest_point_and_height() {
        let (blob, map) = scene();
        let apex = DepthConfig { highest_quantile: 0.0, ..DepthConfig::default() };
        let d = object_depth(&blob, &map, &rig(), &apex).expect("depth");
        assert!((d.surround_depth_m.expect("surround") - 1.0).abs() < 1e-9);
        assert!((d.highest_point_in_camera[2] - 0.96).abs() < 1e-6, "{d:?}");
        assert!((d.height_m.expect("height") - 0.04).abs() < 1e-6, "{d:?}");
        // The default 2 % quantile sits a little below the one-pixel apex: 31 of ~1570
        // pixels, a 5×5 patch, g ≈ 0.11, 3.55 cm.
        let d = object_depth(&blob, &map, &rig(), &DepthConfig::default()).expect("depth");
        assert!((d.height_m.expect("height") - 0.0355).abs() < 0.002, "{d:?}");
        assert!(d.valid_fraction > 0.99);
        // The apex is over the centroid.
        assert!(d.centroid_in_camera[0].abs() < 0.01 && d.centroid_in_camera[1].abs() < 0.01);
    }

    #[test]
    fn histogram_of_a_pyramid() {
        let (blob, map) = scene();
        let above = DepthConfig { binning: DepthBinning::HeightAboveSurround { max_height_m: 0.05 }, ..DepthConfig::default() };
        let h = disparity_histogram(&blob, &map, &rig(), &above).expect("hist");
        assert!((h.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        // Heights 0..4 cm over bins of 5/16 cm: bins 0..12 hold the pyramid, nothing above.
        assert!(h[13..].iter().all(|&v| v == 0.0), "{h:?}");
        // The pyramid's outer ring (g = 1, the flat rim out to the square corners) is at 0.
        assert!(h[0] > h[6], "{h:?}");
        // Below the top (default): a pyramid's area grows with the depth below its apex, down
        // to ~3.4 cm at the outermost pixels (bins of 2.5 mm).
        let below = disparity_histogram(&blob, &map, &rig(), &DepthConfig::default()).expect("hist");
        assert!((below.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        let (near, far): (f32, f32) = (below[..8].iter().sum(), below[8..].iter().sum());
        assert!(far > near && below[13..].iter().all(|&v| v == 0.0), "{below:?}");
        let v = depth_vector(&h);
        assert_eq!(v.len(), 176);
        assert_eq!(v[11 * 3], h[3]);
        assert!(v.iter().all(|x| (0.0..=1.0).contains(x)));
    }

    /// [`scene`]'s pyramid on a table tilted by `tilt_deg` about the camera's x axis
    /// through the point 1 m ahead: each pixel's height above the table is the level
    /// scene's, measured along the table's normal.
    fn tilted_scene(tilt_deg: f64) -> (Blob, DisparityMap) {
        let (blob, _) = scene();
        let cal = rig();
        let (fb, k) = (cal.focal_baseline_px_m(), cal.intrinsics);
        let t = tilt_deg.to_radians();
        let n = [0.0, t.sin(), -t.cos()];
        let disp = Image::from_fn(120, 100, |x, y| {
            let h = if blob.contains(x, y) { 0.04 * (1.0 - ((x as f64 - 60.0).abs().max((y as f64 - 50.0).abs()) / 20.0).min(1.0)) } else { 0.0 };
            let r = [(x as f64 - k.cx) / k.fx, (y as f64 - k.cy) / k.fy, 1.0];
            let z = (h - t.cos()) / (n[0] * r[0] + n[1] * r[1] + n[2] * r[2]);
            (fb / z) as f32
        });
        (blob, DisparityMap { disparity: disp })
    }

    #[test]
    fn heights_above_the_local_plane_do_not_change_with_the_slope() {
        let l1 = |a: &[f32; DEPTH_BINS], b: &[f32; DEPTH_BINS]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f32>();
        let plane = DepthConfig { binning: DepthBinning::HeightAboveLocalPlane { max_height_m: 0.05 }, ..DepthConfig::default() };
        let surround = DepthConfig { binning: DepthBinning::HeightAboveSurround { max_height_m: 0.05 }, ..DepthConfig::default() };
        let (blob, level) = tilted_scene(0.0);
        let (_, tilted) = tilted_scene(25.0);
        let hist = |map: &DisparityMap, c: &DepthConfig| disparity_histogram(&blob, map, &rig(), c).expect("hist");
        // On a level table the local plane is the surround.
        assert!(l1(&hist(&level, &plane), &hist(&level, &surround)) < 1e-3);
        // Tilted 25°: the heights above the local plane stay; the depth below the top and
        // the height above the surround's median do not.
        let kept = l1(&hist(&level, &plane), &hist(&tilted, &plane));
        assert!(kept < 0.05, "local plane moved by {kept}");
        let below = DepthConfig::default();
        let moved = l1(&hist(&level, &below), &hist(&tilted, &below));
        assert!(moved > 0.5, "depth below the top moved by only {moved}");
        let moved = l1(&hist(&level, &surround), &hist(&tilted, &surround));
        assert!(moved > 0.5, "height above the surround moved by only {moved}");
    }

    #[test]
    fn an_unmatched_support_gives_no_height() {
        let (blob, mut map) = scene();
        for (i, d) in map.disparity.as_mut_slice().iter_mut().enumerate() {
            let (x, y) = (i % 120, i / 120);
            if !blob.contains(x, y) && (x + y) % 10 != 0 {
                *d = DisparityMap::INVALID;
            }
        }
        let d = object_depth(&blob, &map, &rig(), &DepthConfig::default()).expect("depth");
        assert_eq!(d.surround_depth_m, None);
        assert_eq!(d.height_m, None);
        assert!((d.highest_point_in_camera[2] - 0.9645).abs() < 0.002, "{d:?}");
    }

    #[test]
    fn mismatched_sizes_and_empty_regions_are_errors() {
        let (blob, map) = scene();
        let other = StereoCalibration { intrinsics: CameraIntrinsics::ideal(640, 480, 500.0), baseline_m: 0.1 };
        assert!(matches!(object_depth(&blob, &map, &other, &DepthConfig::default()), Err(VisionError::SizeMismatch { .. })));
        let empty = DisparityMap { disparity: Image::filled(120, 100, DisparityMap::INVALID) };
        assert!(matches!(disparity_histogram(&blob, &empty, &rig(), &DepthConfig::default()), Err(VisionError::TooFewPixels { .. })));
    }
}
