//! The hand–eye calibration marker seen by the DFD sensor: a bright matte disc carried by the
//! robot, facing the sensor. Its centre in the camera frame is the centroid of its bright,
//! round image blob unprojected at the median depth the DFD measured over the blob's inner
//! part, moved half the disc's thickness away from the camera (the measured surface is the
//! disc's face; the marker frame is its centre).

use ct_types::{CameraIntrinsics, GrayImage};
use serde::{Deserialize, Serialize};

use crate::error::check_not_empty;
use crate::{BinVisionError, DepthMap, Result};

/// What the marker looks like.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscMarker {
    /// Disc radius, metres.
    pub radius_m: f64,
    /// Disc thickness, metres.
    pub thickness_m: f64,
    /// Smallest ratio of the blob's area to the disc's expected image area (at the measured
    /// depth) that is accepted, and the largest.
    pub area_ratio: [f64; 2],
}

impl Default for DiscMarker {
    fn default() -> Self {
        Self { radius_m: 0.015, thickness_m: 0.002, area_ratio: [0.6, 1.5] }
    }
}

/// The marker's centre in the camera frame, metres, or `None` when no blob looks like it.
/// `intensity` is the destriped intensity image, `depth` the DFD depth map of the same view.
pub fn locate_disc(intensity: &GrayImage, depth: &DepthMap, intrinsics: &CameraIntrinsics, marker: &DiscMarker) -> Result<Option<[f64; 3]>> {
    check_not_empty("intensity image", intensity.width(), intensity.height())?;
    let (w, h) = (intensity.width(), intensity.height());
    if depth.depth_m.width() != w || depth.depth_m.height() != h {
        return Err(BinVisionError::SizeMismatch { what: "depth map", got_width: depth.depth_m.width(), got_height: depth.depth_m.height(), expected_from: "the intensity image", expected_width: w, expected_height: h });
    }
    if !(marker.radius_m.is_finite() && marker.radius_m > 0.0 && marker.thickness_m.is_finite() && marker.thickness_m >= 0.0) {
        return Err(BinVisionError::Config { field: "marker.radius_m", value: marker.radius_m.to_string(), expected: "a finite radius > 0 and thickness >= 0" });
    }
    // The disc is the brightest thing: threshold halfway between the median and the 99.9th
    // percentile of the grey levels.
    let mut hist = [0usize; 256];
    for &v in intensity.as_slice() {
        hist[v as usize] += 1;
    }
    let n = w * h;
    let level = |q: f64| {
        let target = (q * n as f64) as usize;
        let mut acc = 0;
        for (v, &c) in hist.iter().enumerate() {
            acc += c;
            if acc > target {
                return v as u8;
            }
        }
        255
    };
    let (median, top) = (level(0.5), level(0.999));
    if top <= median.saturating_add(20) {
        return Ok(None);
    }
    let threshold = ((u16::from(median) + u16::from(top)) / 2) as u8;
    // Connected components (4-connected) of the bright pixels.
    let mut label = vec![0u32; n];
    let mut best: Option<(f64, [f64; 3])> = None;
    let mut next = 0u32;
    let mut stack = Vec::new();
    for start in 0..n {
        if label[start] != 0 || intensity.as_slice()[start] < threshold {
            continue;
        }
        next += 1;
        label[start] = next;
        stack.push(start);
        let mut pixels = Vec::new();
        while let Some(i) = stack.pop() {
            pixels.push(i);
            let (x, y) = (i % w, i / w);
            let mut visit = |j: usize| {
                if label[j] == 0 && intensity.as_slice()[j] >= threshold {
                    label[j] = next;
                    stack.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        if pixels.len() < 30 {
            continue;
        }
        let (sx, sy) = pixels.iter().fold((0.0, 0.0), |(a, b), &i| (a + (i % w) as f64, b + (i / w) as f64));
        let (cx, cy) = (sx / pixels.len() as f64, sy / pixels.len() as f64);
        let r_max = pixels.iter().map(|&i| (((i % w) as f64 - cx).powi(2) + ((i / w) as f64 - cy).powi(2)).sqrt()).fold(0.0, f64::max);
        // Depth over the inner half of the blob.
        let mut z: Vec<f32> = pixels
            .iter()
            .filter(|&&i| (((i % w) as f64 - cx).powi(2) + ((i / w) as f64 - cy).powi(2)).sqrt() <= 0.6 * r_max)
            .filter_map(|&i| {
                let d = depth.depth_m.as_slice()[i];
                (d > 0.0 && depth.confidence.as_slice()[i] > 0.3).then_some(d)
            })
            .collect();
        if z.len() < 10 {
            continue;
        }
        z.sort_by(f32::total_cmp);
        let z_face = f64::from(z[z.len() / 2]);
        let expected_px = std::f64::consts::PI * (marker.radius_m * intrinsics.fx / z_face).powi(2);
        let ratio = pixels.len() as f64 / expected_px;
        let roundness = pixels.len() as f64 / (std::f64::consts::PI * r_max * r_max);
        if ratio < marker.area_ratio[0] || ratio > marker.area_ratio[1] || roundness < 0.6 {
            continue;
        }
        let face = intrinsics.unproject(cx, cy, z_face);
        let ray = face.coords.normalize();
        let centre = face.coords + ray * (marker.thickness_m / 2.0);
        let score = (ratio - 1.0).abs() + (1.0 - roundness);
        if best.as_ref().is_none_or(|b| score < b.0) {
            best = Some((score, [centre.x, centre.y, centre.z]));
        }
    }
    Ok(best.map(|b| b.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::Image;

    #[test]
    fn a_bright_disc_is_found_at_its_depth_and_other_blobs_are_not() {
        let k = CameraIntrinsics::ideal(320, 240, 600.0);
        let z = 0.7f32;
        let r_px = 0.015 * 600.0 / 0.7;
        let (cx, cy) = (200.3, 110.7);
        let intensity = GrayImage::from_fn(320, 240, |x, y| {
            let d = ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt();
            // A bright square elsewhere is not round.
            if d <= r_px || (x < 40 && y < 40 && x > 10 && y > 10 && (x + y) % 7 == 0) { 220 } else { 60 }
        });
        let depth = DepthMap { depth_m: Image::filled(320, 240, z), confidence: Image::filled(320, 240, 1.0) };
        let p = locate_disc(&intensity, &depth, &k, &DiscMarker::default()).expect("valid").expect("found");
        let truth = k.unproject(cx, cy, f64::from(z));
        assert!((p[0] - truth.x).abs() < 5e-4 && (p[1] - truth.y).abs() < 5e-4 && (p[2] - 0.701).abs() < 1e-3, "{p:?} vs {truth:?}");
        // Nothing bright: nothing found.
        let dark = GrayImage::filled(320, 240, 60);
        assert_eq!(locate_disc(&dark, &depth, &k, &DiscMarker::default()).expect("valid"), None);
        // A depth map of another size is an error.
        let small = DepthMap { depth_m: Image::filled(10, 10, z), confidence: Image::filled(10, 10, 1.0) };
        assert!(locate_disc(&intensity, &small, &k, &DiscMarker::default()).is_err());
    }
}
