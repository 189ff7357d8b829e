//! Calibration markers: a bright ball found in both images of a rectified pair and
//! triangulated. The KR16 cell's hand–eye calibration shows such a ball, carried by the
//! gripper, to the camera at several robot poses.

use ct_types::{GrayImage, StereoCalibration};

use crate::segment::{Blob, Polarity, SegmentConfig, Threshold, segment_objects};

/// What a marker ball looks like in the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallConfig {
    /// Pixels brighter than this fraction of the image maximum belong to the ball.
    pub level: f64,
    /// Lowest grey level the ball may have.
    pub min_grey: u8,
    /// Area limits of the ball's image, pixels.
    pub area_px: (usize, usize),
    /// Smallest circularity `4π·area / perimeter²` (a disc is about 0.9 on a pixel grid).
    pub min_circularity: f64,
    /// Largest row difference between the two images, pixels (the pair is rectified).
    pub max_row_error_px: f64,
}

impl Default for BallConfig {
    fn default() -> Self {
        Self { level: 0.8, min_grey: 120, area_px: (30, 5000), min_circularity: 0.85, max_row_error_px: 2.0 }
    }
}

/// The most ball-like bright blob of `image` and its intensity-weighted centroid `(x, y)`.
pub fn find_ball(image: &GrayImage, config: &BallConfig) -> Option<[f64; 2]> {
    let max = image.as_slice().iter().copied().max()?;
    if max < config.min_grey {
        return None;
    }
    let level = ((f64::from(max) * config.level) as u8).max(config.min_grey.saturating_sub(1));
    let seg = SegmentConfig { threshold: Threshold::Fixed(level), polarity: Polarity::Bright, min_area_px: config.area_px.0, fill_holes: true, drop_border_touching: true, roi: None };
    let blobs = segment_objects(image, &seg).ok()?;
    let circularity = |b: &Blob| 4.0 * std::f64::consts::PI * b.area_px as f64 / b.perimeter_length_px.max(1.0).powi(2);
    let best = blobs
        .iter()
        .filter(|b| b.area_px <= config.area_px.1 && circularity(b) >= config.min_circularity)
        .max_by(|a, b| circularity(a).total_cmp(&circularity(b)))?;
    // The ball's shaded side is darker than the level that found it: re-threshold a window
    // around it halfway between the ball's brightest grey and the window's background, and
    // take the silhouette's area centroid (the projection of the ball's centre, to first
    // order), not a brightness-weighted one.
    let pad = best.bbox.width().max(best.bbox.height());
    let (x0, y0) = (best.bbox.x0.saturating_sub(pad), best.bbox.y0.saturating_sub(pad));
    let (x1, y1) = ((best.bbox.x1 + pad).min(image.width() - 1), (best.bbox.y1 + pad).min(image.height() - 1));
    let mut window: Vec<u8> = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        window.extend_from_slice(&image.row(y)[x0..=x1]);
    }
    window.sort_unstable();
    let background = f64::from(window[window.len() / 4]);
    let peak = f64::from(window[window.len() - 1]);
    let mid = (0.5 * (background + peak)) as u8;
    let seed = best.pixels().next()?;
    // Flood fill from a pixel of the first blob over pixels brighter than `mid`, inside the window.
    let w = x1 - x0 + 1;
    let mut seen = vec![false; w * (y1 - y0 + 1)];
    let mut stack = vec![seed];
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    while let Some((x, y)) = stack.pop() {
        if x < x0 || x > x1 || y < y0 || y > y1 {
            continue;
        }
        let k = (y - y0) * w + (x - x0);
        if seen[k] || *image.get(x, y) <= mid {
            continue;
        }
        seen[k] = true;
        sx += x as f64;
        sy += y as f64;
        n += 1;
        if x > 0 {
            stack.push((x - 1, y));
        }
        stack.push((x + 1, y));
        if y > 0 {
            stack.push((x, y - 1));
        }
        stack.push((x, y + 1));
    }
    (n > 0).then(|| [sx / n as f64, sy / n as f64])
}

/// The 3-D point (left camera frame) seen at `left_px` and `right_px` of a rectified pair.
pub fn triangulate(calibration: &StereoCalibration, left_px: [f64; 2], right_px: [f64; 2]) -> Option<[f64; 3]> {
    let d = left_px[0] - right_px[0];
    let z = calibration.depth_from_disparity(d)?;
    let k = &calibration.intrinsics;
    Some([(left_px[0] - k.cx) * z / k.fx, (left_px[1] - k.cy) * z / k.fy, z])
}

/// The marker ball's centre (approximately: the centroid of its visible cap) in the left
/// camera frame, if both images show it on the same row.
pub fn locate_ball(left: &GrayImage, right: &GrayImage, calibration: &StereoCalibration, config: &BallConfig) -> Option<[f64; 3]> {
    let l = find_ball(left, config)?;
    let r = find_ball(right, config)?;
    if (l[1] - r[1]).abs() > config.max_row_error_px {
        return None;
    }
    triangulate(calibration, l, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(w: usize, h: usize, cx: f64, cy: f64, r: f64) -> GrayImage {
        GrayImage::from_fn(w, h, |x, y| if ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt() <= r { 240 } else { 20 })
    }

    #[test]
    fn a_disc_pair_triangulates_to_its_depth() {
        let calib = StereoCalibration { intrinsics: ct_types::CameraIntrinsics::ideal(320, 240, 500.0), baseline_m: 0.12 };
        // At z = 0.6 m the disparity is 500·0.12/0.6 = 100 px.
        let left = disc(320, 240, 200.3, 120.7, 9.0);
        let right = disc(320, 240, 100.3, 120.7, 9.0);
        let p = locate_ball(&left, &right, &calib, &BallConfig::default()).expect("found");
        assert!((p[2] - 0.6).abs() < 1e-3, "{p:?}");
        assert!((p[0] - (200.3 - 159.5) * 0.6 / 500.0).abs() < 2e-4, "{p:?}");
    }

    #[test]
    fn no_ball_in_a_dark_image() {
        assert_eq!(find_ball(&GrayImage::filled(64, 48, 30), &BallConfig::default()), None);
    }
}
