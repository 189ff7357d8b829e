//! The Boundary Object Function (paper §3.2): 180 centroid-to-contour distances, one every
//! 2°, normalised by their maximum, starting at the longest radius.
//!
//! # Conventions
//! - Angles are measured in image coordinates (`x` right, `y` down), so increasing angle
//!   turns **clockwise on screen**, the same sense as the traced boundary.
//! - The contour is the closed polygon through the centres of the boundary pixels.
//! - Sample 0 points at the boundary pixel farthest from the centroid (the paper's "longest
//!   middle part of the longest line through the centre"); ties go to the first such pixel
//!   in boundary order. Sample `k` points at `θ₀ + 2°·k`.
//!
//! # Concave shapes (the crossing rule)
//! On a cross or a star every ray from the centroid meets the *ideal* outline once, but on a
//! pixel contour, or on shapes that are not star-shaped about their centroid (a U, a C, a
//! spiral), a ray can cross the contour several times. [`CrossingRule::Farthest`] (the
//! default) takes the farthest crossing: the function is then the radius of the shape's
//! outer envelope seen from the centroid, which is stable under one-pixel staircase noise
//! and never drops into a notch the ray merely grazes. [`CrossingRule::Nearest`] takes the
//! first crossing instead (the free space around the centroid). A ray that meets no
//! contour at all (possible only when the centroid lies outside the object, e.g. in the
//! mouth of a U) gives 0.

use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError};
use crate::segment::Blob;

/// Number of BOF samples.
pub const BOF_LEN: usize = 180;

/// Which crossing of a ray with the contour gives the distance (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CrossingRule {
    /// The farthest crossing (outer envelope).
    #[default]
    Farthest,
    /// The nearest crossing.
    Nearest,
}

/// The BOF of `blob` with the default [`CrossingRule::Farthest`].
pub fn bof(blob: &Blob) -> Result<[f32; BOF_LEN]> {
    bof_with(blob, CrossingRule::Farthest)
}

/// The BOF of `blob` with an explicit crossing rule.
pub fn bof_with(blob: &Blob, rule: CrossingRule) -> Result<[f32; BOF_LEN]> {
    let contour: Vec<[f64; 2]> = blob.boundary.iter().map(|p| [f64::from(p[0]), f64::from(p[1])]).collect();
    let (values, _) = bof_of_contour(&contour, blob.centroid_px, rule)?;
    Ok(values)
}

/// The BOF of a closed `contour` seen from `centre`; also returns the start angle θ₀ in
/// radians (image coordinates).
pub fn bof_of_contour(contour: &[[f64; 2]], centre: [f64; 2], rule: CrossingRule) -> Result<([f32; BOF_LEN], f64)> {
    if contour.len() < 3 {
        return Err(VisionError::TooFewPixels { what: "bof contour", got: contour.len(), need: 3 });
    }
    let rel: Vec<[f64; 2]> = contour.iter().map(|p| [p[0] - centre[0], p[1] - centre[1]]).collect();
    let mut far = 0usize;
    let mut far_d2 = -1.0f64;
    for (i, p) in rel.iter().enumerate() {
        let d2 = p[0] * p[0] + p[1] * p[1];
        if d2 > far_d2 + 1e-9 {
            far_d2 = d2;
            far = i;
        }
    }
    if far_d2 <= 0.0 {
        return Err(VisionError::TooFewPixels { what: "bof contour (all points at the centroid)", got: 1, need: 3 });
    }
    let theta0 = rel[far][1].atan2(rel[far][0]);
    let n = rel.len();
    let mut out = [0f32; BOF_LEN];
    for (k, slot) in out.iter_mut().enumerate() {
        let theta = theta0 + (2.0 * k as f64).to_radians();
        let (uy, ux) = theta.sin_cos();
        let mut best: Option<f64> = None;
        for i in 0..n {
            let a = rel[i];
            let b = rel[(i + 1) % n];
            let e = [b[0] - a[0], b[1] - a[1]];
            // Solve t·u = a + s·e for t > 0, s ∈ [0, 1].
            let den = ux * (-e[1]) + uy * e[0];
            if den.abs() < 1e-12 {
                continue;
            }
            let t = (a[0] * (-e[1]) + a[1] * e[0]) / den;
            let s = (ux * a[1] - uy * a[0]) / den;
            if t > 1e-9 && (-1e-9..=1.0 + 1e-9).contains(&s) {
                best = Some(match (best, rule) {
                    (None, _) => t,
                    (Some(b), CrossingRule::Farthest) => b.max(t),
                    (Some(b), CrossingRule::Nearest) => b.min(t),
                });
            }
        }
        // The ray toward the farthest vertex may touch it exactly; fall back to its radius.
        let mut d = best.unwrap_or(0.0);
        if k == 0 {
            d = d.max(far_d2.sqrt());
        }
        *slot = d as f32;
    }
    let max = out.iter().copied().fold(0.0f32, f32::max);
    if max <= 0.0 {
        return Err(VisionError::TooFewPixels { what: "bof (no ray meets the contour)", got: 0, need: 1 });
    }
    for v in &mut out {
        *v /= max;
    }
    Ok((out, theta0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::{SegmentConfig, segment_objects};
    use crate::synth;

    fn blob_of(polygon: &[[f64; 2]]) -> Blob {
        let img = synth::polygon_image(240, 240, polygon, 220, 20);
        let mut blobs = segment_objects(&img, &SegmentConfig::default()).expect("segments");
        assert_eq!(blobs.len(), 1);
        blobs.remove(0)
    }

    /// Indices of maxima above `level` over a circular ±5-sample (±10°) window; the first
    /// index of a plateau counts once, so one-pixel staircase wiggles are not peaks.
    fn peaks(v: &[f32; BOF_LEN], level: f32) -> Vec<usize> {
        let n = v.len();
        (0..n)
            .filter(|&i| {
                v[i] >= level
                    && (1..=5).all(|k| v[i] > v[(i + n - k) % n] && v[i] >= v[(i + k) % n])
            })
            .collect()
    }

    #[test]
    fn circle_is_flat() {
        let b = blob_of(&synth::regular_polygon(120.0, 120.0, 60.0, 720, 0.0));
        let v = bof(&b).expect("bof");
        let min = v.iter().copied().fold(1.0f32, f32::min);
        assert!(min > 0.97, "min {min}");
        assert!((v[0] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn square_has_four_peaks_ninety_degrees_apart() {
        for phase in [0.0f64, 0.3, 0.7] {
            let b = blob_of(&synth::regular_polygon(120.0, 120.0, 70.0, 4, phase));
            let v = bof(&b).expect("bof");
            // Corners at samples 0, 45, 90, 135 (2° per sample), sides' midpoints at 1/√2.
            for k in [0usize, 45, 90, 135] {
                let local = (k.saturating_sub(2)..=(k + 2).min(179)).map(|i| v[i]).fold(0.0f32, f32::max);
                assert!(local > 0.97, "phase {phase} corner {k}: {local}");
            }
            for k in [22usize, 67, 112, 157] {
                let local = (k..=k + 1).map(|i| v[i]).fold(1.0f32, f32::min);
                assert!((local - std::f32::consts::FRAC_1_SQRT_2).abs() < 0.03, "phase {phase} side {k}: {local}");
            }
            assert_eq!(peaks(&v, 0.9).len(), 4, "phase {phase}: {:?}", peaks(&v, 0.9));
        }
    }

    #[test]
    fn rotation_invariance() {
        let a = bof(&blob_of(&synth::regular_polygon(120.0, 120.0, 70.0, 3, 0.1))).expect("bof");
        let b = bof(&blob_of(&synth::regular_polygon(120.0, 120.0, 70.0, 3, 1.3))).expect("bof");
        let mad: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f32>() / BOF_LEN as f32;
        assert!(mad < 0.02, "mean abs diff {mad}");
        assert_eq!(peaks(&a, 0.9), vec![0, 60, 120]);
    }

    #[test]
    fn cross_has_eight_tips_and_inner_corners_at_45_degrees() {
        // Paper cross proportions: half length 26, half width 9 (scaled ×3.5 to pixels).
        let (l, w) = (91.0, 31.5);
        let b = blob_of(&synth::cross(120.0, 120.0, l, w, 0.2));
        let v = bof(&b).expect("bof");
        // The minima sit at the 4 inner corners, radius w·√2 of the max radius √(l²+w²).
        let expected_min = (w * std::f64::consts::SQRT_2 / (l * l + w * w).sqrt()) as f32;
        let min = v.iter().copied().fold(1.0f32, f32::min);
        assert!((min - expected_min).abs() < 0.03, "min {min} vs {expected_min}");
        // Two tip corners per arm: 8 maxima.
        assert_eq!(peaks(&v, 0.95).len(), 8, "{:?}", peaks(&v, 0.95));
    }

    #[test]
    fn star_has_five_tips_seventy_two_degrees_apart() {
        let b = blob_of(&synth::star(120.0, 120.0, 100.0, 43.0, 5, 0.4));
        let v = bof(&b).expect("bof");
        let p = peaks(&v, 0.9);
        assert_eq!(p.len(), 5, "{p:?}");
        for (i, &k) in p.iter().enumerate() {
            assert!((k as i64 - 36 * i as i64).abs() <= 1, "peak {i} at {k}");
        }
        let min = v.iter().copied().fold(1.0f32, f32::min);
        assert!((min - 0.43).abs() < 0.03, "min {min}");
    }

    #[test]
    fn crossing_rules_differ_on_a_u_shape() {
        // Outer square 0..100 minus a notch 30..70 × 0..70 open at the top; centroid
        // (50, 55.8) lies in the notch.
        let contour: Vec<[f64; 2]> =
            vec![[0.0, 0.0], [30.0, 0.0], [30.0, 70.0], [70.0, 70.0], [70.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]];
        let c = [50.0, 55.8];
        let (far, theta0) = bof_of_contour(&contour, c, CrossingRule::Farthest).expect("bof");
        let (near, _) = bof_of_contour(&contour, c, CrossingRule::Nearest).expect("bof");
        // Straight down (+y, θ = 90°): farthest crossing at y = 100, nearest at the notch floor.
        let k = (((90f64.to_radians() - theta0).rem_euclid(std::f64::consts::TAU)).to_degrees() / 2.0).round() as usize % BOF_LEN;
        let max_r = ((50.0f64).powi(2) + (55.8f64).powi(2)).sqrt();
        assert!((far[k] as f64 - 44.2 / max_r).abs() < 0.02, "far {}", far[k]);
        assert!((near[k] as f64 - 14.2 / max_r).abs() < 0.02, "near {}", near[k]);
        // Straight up through the mouth: no crossing at all.
        let k_up = (((-90f64.to_radians() - theta0).rem_euclid(std::f64::consts::TAU)).to_degrees() / 2.0).round() as usize % BOF_LEN;
        assert_eq!(far[k_up], 0.0);
    }

    #[test]
    fn degenerate_contours_are_errors() {
        assert!(bof_of_contour(&[[0.0, 0.0], [1.0, 0.0]], [0.0, 0.0], CrossingRule::Farthest).is_err());
        assert!(bof_of_contour(&[[1.0, 1.0]; 4], [1.0, 1.0], CrossingRule::Farthest).is_err());
    }
}
