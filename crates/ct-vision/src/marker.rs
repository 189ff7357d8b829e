//! The hand–eye calibration marker: a matte white ball (12 mm radius on the KR16 gripper,
//! `robots/kr16/kr16.urdf` link `calib_marker`) located in 3-D by the stereo pair.
//!
//! # Method
//! 1. Both images are thresholded at a descending series of grey levels. At each level the
//!    round blobs of plausible size are kept (roundness = the minimum of the blob's BOF, 1
//!    for a disc), and left and right candidates are paired on the same rows with a positive
//!    disparity. The lowest level that still gives a round pair wins: it holds the largest
//!    part of the ball's silhouette before the blob merges with the darker bracket or table.
//! 2. The pair's centroid disparity gives the depth and, with the left centroid, a point.
//! 3. A matte ball lit from above is darker toward its limb, so the blob may be a bright cap
//!    rather than the whole silhouette; the cap's rim lies `R·cos θ` in front of the centre,
//!    with `sin θ = r_blob / r_silhouette`. The point is moved back by that amount along the
//!    viewing ray, `r_silhouette = f·R / Z` being known from the ball's radius.
//!
//! The correction assumes the light comes roughly from the camera's side (a cap centred on
//! the point facing the camera), as with the KR16 cell's reflectors above the table.

use ct_types::{GrayImage, StereoCalibration};
use serde::{Deserialize, Serialize};

use crate::bof::bof;
use crate::error::{Result, check_nonempty, check_size};
use crate::segment::{Blob, Polarity, SegmentConfig, Threshold, segment_objects};

/// Parameters of [`locate_ball`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallConfig {
    /// Radius of the ball, metres.
    pub ball_radius_m: f64,
    /// Smallest blob equivalent radius considered, pixels.
    pub min_radius_px: f64,
    /// Largest blob equivalent radius considered, pixels.
    pub max_radius_px: f64,
    /// Minimum roundness (smallest BOF value; 1 = a perfect disc).
    pub min_roundness: f32,
    /// Largest difference of the left and right centroid rows, pixels.
    pub max_row_difference_px: f64,
    /// Grey levels tried, from the brightest down.
    pub levels: Vec<u8>,
}

impl Default for BallConfig {
    /// The KR16 gripper's 12 mm ball; blobs of 3–80 px radius; roundness 0.8; levels 250 down
    /// to 40 in steps of 10.
    fn default() -> Self {
        Self {
            ball_radius_m: 0.012,
            min_radius_px: 3.0,
            max_radius_px: 80.0,
            min_roundness: 0.8,
            max_row_difference_px: 2.0,
            levels: (4..=25).rev().map(|k| (k * 10) as u8).collect(),
        }
    }
}

/// A located ball.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallFix {
    /// The ball's centre in the left camera frame, metres.
    pub center_in_camera: [f64; 3],
    /// Left-image centroid of the chosen blob, pixels.
    pub left_px: [f64; 2],
    /// Disparity of the blob centroids, pixels.
    pub disparity_px: f64,
    /// Equivalent radius of the left blob, pixels.
    pub blob_radius_px: f64,
    /// Grey level at which the ball was segmented.
    pub level: u8,
}

struct Candidate {
    centroid: [f64; 2],
    radius: f64,
    roundness: f32,
}

fn round_blobs(image: &GrayImage, level: u8, config: &BallConfig) -> Result<Vec<Candidate>> {
    let seg = SegmentConfig {
        threshold: Threshold::Fixed(level),
        polarity: Polarity::Bright,
        min_area_px: (std::f64::consts::PI * config.min_radius_px * config.min_radius_px) as usize,
        fill_holes: true,
        drop_border_touching: true,
        roi: None,
    };
    Ok(segment_objects(image, &seg)?
        .iter()
        .filter_map(|b: &Blob| {
            let radius = (b.area_px as f64 / std::f64::consts::PI).sqrt();
            if radius > config.max_radius_px {
                return None;
            }
            let roundness = bof(b).ok()?.iter().copied().fold(1.0f32, f32::min);
            (roundness >= config.min_roundness).then_some(Candidate { centroid: b.centroid_px, radius, roundness })
        })
        .collect())
}

/// Locates the ball; `Ok(None)` when no level gives a round left-right pair.
pub fn try_locate_ball(left: &GrayImage, right: &GrayImage, calibration: &StereoCalibration, config: &BallConfig) -> Result<Option<BallFix>> {
    calibration.validate()?;
    check_nonempty("left image", left)?;
    let (w, h) = (calibration.intrinsics.width as usize, calibration.intrinsics.height as usize);
    check_size("left image", left, "the calibration", w, h)?;
    check_size("right image", right, "the calibration", w, h)?;
    let cam = calibration.intrinsics;
    let fb = calibration.focal_baseline_px_m();
    let mut best: Option<(BallFix, f32)> = None;
    for &level in &config.levels {
        let (ls, rs) = (round_blobs(left, level, config)?, round_blobs(right, level, config)?);
        let mut found: Option<(BallFix, f32)> = None;
        for l in &ls {
            for r in &rs {
                let d = l.centroid[0] - r.centroid[0];
                let same_size = (l.radius - r.radius).abs() <= 0.25 * l.radius.max(r.radius) + 1.0;
                if d <= 0.0 || (l.centroid[1] - r.centroid[1]).abs() > config.max_row_difference_px || !same_size {
                    continue;
                }
                let score = l.roundness.min(r.roundness);
                if found.as_ref().is_none_or(|f| score > f.1) {
                    let fix = BallFix { center_in_camera: [0.0; 3], left_px: l.centroid, disparity_px: d, blob_radius_px: l.radius, level };
                    found = Some((fix, score));
                }
            }
        }
        match found {
            // Keep going down while a round pair exists: lower levels see more of the ball.
            Some(f) => best = Some(f),
            None if best.is_some() => break,
            None => {}
        }
    }
    let Some((mut fix, _)) = best else { return Ok(None) };
    let z_blob = fb / fix.disparity_px;
    let blob_point = cam.unproject(fix.left_px[0], fix.left_px[1], z_blob);
    let ray = blob_point.coords.normalize();
    let radius = config.ball_radius_m;
    // Move back along the ray by R·cos θ, sin θ = r_blob / r_silhouette (two fixed-point steps).
    let mut centre = blob_point;
    for _ in 0..3 {
        let r_silhouette = cam.fx * radius / centre.z.max(1e-6);
        let sin = (fix.blob_radius_px / r_silhouette).min(1.0);
        let back = radius * (1.0 - sin * sin).sqrt();
        centre = blob_point + ray * back;
    }
    fix.center_in_camera = [centre.x, centre.y, centre.z];
    Ok(Some(fix))
}

/// The ball's centre in the left camera frame, or `None` if it was not found (or the inputs
/// are invalid; [`try_locate_ball`] says which).
pub fn locate_ball(left: &GrayImage, right: &GrayImage, calibration: &StereoCalibration, config: &BallConfig) -> Option<[f64; 3]> {
    try_locate_ball(left, right, calibration, config).ok().flatten().map(|f| f.center_in_camera)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth;
    use ct_types::CameraIntrinsics;

    fn rig() -> StereoCalibration {
        StereoCalibration { intrinsics: CameraIntrinsics::from_lens(640, 480, 3.8e-3, 7.4e-6), baseline_m: 0.12 }
    }

    #[test]
    fn locates_the_ball_within_two_millimetres() {
        let cal = rig();
        for (centre, light) in [
            ([0.03, -0.02, 0.45], [0.0, 0.0, -1.0]),
            ([-0.10, 0.06, 0.55], [0.2, -0.1, -0.97]),
            ([0.12, 0.10, 0.40], [-0.15, 0.1, -0.98]),
        ] {
            let (left, right) = synth::ball_pair(&cal, centre, 0.012, light, 0.7, 7);
            let fix = try_locate_ball(&left, &right, &cal, &BallConfig::default()).expect("valid").expect("found");
            let c = fix.center_in_camera;
            let err = ((c[0] - centre[0]).powi(2) + (c[1] - centre[1]).powi(2) + (c[2] - centre[2]).powi(2)).sqrt();
            println!("ball at {centre:?}: {:.2} mm off (level {}, blob radius {:.1} px)", err * 1e3, fix.level, fix.blob_radius_px);
            assert!(err < 0.002, "centre {centre:?}: found {c:?} ({:.2} mm off), {fix:?}", err * 1e3);
        }
    }

    #[test]
    fn no_ball_and_bad_sizes() {
        let cal = rig();
        let empty = GrayImage::filled(640, 480, 30);
        assert_eq!(locate_ball(&empty, &empty, &cal, &BallConfig::default()), None);
        let small = GrayImage::filled(320, 240, 30);
        assert!(try_locate_ball(&small, &small, &cal, &BallConfig::default()).is_err());
    }
}
