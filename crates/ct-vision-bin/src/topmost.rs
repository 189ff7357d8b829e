//! Topmost selection (paper §6, last paragraph): only surfaces that nothing lies on are
//! matched, chosen from the range data.
//!
//! **Rule.** Take the ring of pixels just outside the region: those whose chessboard distance
//! to it is between [`TopmostConfig::ring_inner_px`] and [`TopmostConfig::ring_outer_px`]
//! (skipping the edge band and the depth the range sensor smears across the border). For each
//! ring pixel with a confident depth, intersect its ray with the surface's fitted plane. If the
//! measured depth is nearer to the camera than the plane by more than
//! [`TopmostConfig::height_tolerance_m`], something rises above the surface's plane right
//! next to its border: the surface continues under it (or is walled in by it). The
//! **occluded fraction** is the share of such pixels among the ring's valid pixels; a surface
//! is **topmost** when it is at most [`TopmostConfig::max_occluded_fraction`] and the ring has
//! at least [`TopmostConfig::min_ring_samples`] valid pixels (otherwise nothing is known and
//! the surface is not called topmost).
//!
//! Why it works: a face's own part is convex behind the face (a prism's sides and the floor
//! around it lie behind its plane as seen from the camera), so an unoccluded face has nothing
//! in front of its plane around it. A part lying across it is in front of the plane exactly
//! where it covers the face's border. The fraction of the border that is covered estimates how
//! much is hidden; the area deficit against the matched model face
//! (`pipeline::RecognisedPart`) is the second estimate.
//!
//! Limitations: a face at the bottom of a step of its own part (the concave faces of the cross
//! or star lying on a side) is walled in by its own part and called occluded — a refusal, not
//! an error; a thin part lying flat across a large one within the height tolerance is not
//! seen.

use ct_types::CameraIntrinsics;
use serde::{Deserialize, Serialize};

use crate::crop::{RegionCrop, check_sizes};
use crate::plane::Plane;
use crate::{BinVisionError, DepthMap, Region, RegionMap, Result};

/// Settings of the topmost test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TopmostConfig {
    /// The ring starts this many pixels outside the region.
    pub ring_inner_px: usize,
    /// And ends this many pixels outside it.
    pub ring_outer_px: usize,
    /// A ring pixel nearer to the camera than the surface's plane by more than this is above
    /// the surface, metres.
    pub height_tolerance_m: f64,
    /// Largest occluded fraction of a topmost surface, in `[0, 1]`.
    pub max_occluded_fraction: f64,
    /// Fewest valid ring pixels for a verdict.
    pub min_ring_samples: usize,
    /// Ring pixels with a lower depth confidence are not used.
    pub min_confidence: f32,
    /// Ring pixels inside the region's convex hull (a cross's or a star's notches) are not
    /// used: there the DFD focus window mixes the notch with the arms on both sides of it,
    /// which reads as something above the surface.
    #[serde(default = "d_true")]
    pub skip_concavities: bool,
}

fn d_true() -> bool {
    true
}

impl Default for TopmostConfig {
    /// Ring 6–10 px outside (4–7 mm at 0.86 m): beyond the half-width of the DFD focus
    /// window (12 px along the stripes), within which the depth mixes the surface with what
    /// lies around it (with a ring 2–5 px out, a star's notches, filled by that mixing, read
    /// as occluding it); 6 mm height tolerance (three times a 2 mm depth noise; the thinnest
    /// part is 20 mm), at most 5 % of the ring above the plane.
    fn default() -> Self {
        Self {
            ring_inner_px: 6,
            ring_outer_px: 10,
            height_tolerance_m: 0.006,
            max_occluded_fraction: 0.05,
            min_ring_samples: 20,
            min_confidence: 0.25,
            skip_concavities: true,
        }
    }
}

impl TopmostConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: String, expected: &'static str| Err(BinVisionError::Config { field, value, expected });
        if self.ring_inner_px == 0 || self.ring_inner_px > self.ring_outer_px || self.ring_outer_px > 64 {
            return bad(
                "topmost.ring_inner_px / ring_outer_px",
                format!("{} / {}", self.ring_inner_px, self.ring_outer_px),
                "1 <= inner <= outer <= 64",
            );
        }
        if !(self.height_tolerance_m.is_finite() && self.height_tolerance_m >= 0.0) {
            return bad("topmost.height_tolerance_m", self.height_tolerance_m.to_string(), "a finite number >= 0");
        }
        if !(0.0..=1.0).contains(&self.max_occluded_fraction) {
            return bad("topmost.max_occluded_fraction", self.max_occluded_fraction.to_string(), "in [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.min_confidence) {
            return bad("topmost.min_confidence", self.min_confidence.to_string(), "in [0, 1]");
        }
        Ok(())
    }
}

/// The verdict of the topmost test for one surface.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Occlusion {
    /// Ring pixels with a valid, confident depth.
    pub ring_samples: usize,
    /// Of those, the ones above the surface's plane.
    pub above: usize,
    /// `above / ring_samples` (1 when there are no samples).
    pub occluded_fraction: f64,
    /// The largest height above the plane in the ring (along the rays' depth), metres; 0 if
    /// none is above.
    pub max_height_above_m: f64,
    /// The verdict.
    pub topmost: bool,
}

/// Runs the topmost test of `region`, whose fitted plane is `plane`.
pub fn occlusion_test(
    depth: &DepthMap,
    regions: &RegionMap,
    region: &Region,
    plane: &Plane,
    intrinsics: &CameraIntrinsics,
    config: &TopmostConfig,
) -> Result<Occlusion> {
    config.validate()?;
    check_sizes(depth, regions, intrinsics)?;
    occlusion_checked(depth, regions, region, plane, intrinsics, config)
}

/// [`occlusion_test`] without re-checking the configuration and sizes.
pub(crate) fn occlusion_checked(
    depth: &DepthMap,
    regions: &RegionMap,
    region: &Region,
    plane: &Plane,
    intrinsics: &CameraIntrinsics,
    config: &TopmostConfig,
) -> Result<Occlusion> {
    let crop = RegionCrop::new(regions, region, config.ring_outer_px + 1, 0)?;
    let dist = chessboard_distance(&crop.inside, crop.w, crop.h);
    let hull = if config.skip_concavities { convex_hull(&crop.inside, crop.w, crop.h) } else { Vec::new() };
    let (mut samples, mut above, mut max_above) = (0usize, 0usize, 0.0f64);
    for y in 0..crop.h {
        for x in 0..crop.w {
            let d = dist[y * crop.w + x] as usize;
            if d < config.ring_inner_px || d > config.ring_outer_px {
                continue;
            }
            if hull.len() >= 3 && inside_convex(&hull, [x as f64, y as f64]) {
                continue;
            }
            let (u, v) = (crop.x0 + x, crop.y0 + y);
            let z = f64::from(*depth.depth_m.get(u, v));
            let c = *depth.confidence.get(u, v);
            if !(z.is_finite() && z > 0.0 && c >= config.min_confidence) {
                continue;
            }
            let ray = intrinsics.unproject(u as f64, v as f64, 1.0);
            let Some(zp) = plane.ray_depth(ray.x, ray.y) else { continue };
            samples += 1;
            let h = zp - z;
            if h > config.height_tolerance_m {
                above += 1;
                max_above = max_above.max(h);
            }
        }
    }
    let occluded_fraction = if samples == 0 { 1.0 } else { above as f64 / samples as f64 };
    let topmost = samples >= config.min_ring_samples && occluded_fraction <= config.max_occluded_fraction;
    Ok(Occlusion { ring_samples: samples, above, occluded_fraction, max_height_above_m: max_above, topmost })
}

/// The convex hull (counter-clockwise in pixel coordinates) of the `inside` pixels' centres.
fn convex_hull(inside: &[u8], w: usize, h: usize) -> Vec<[f64; 2]> {
    // The leftmost and rightmost inside pixel of each row suffice.
    let mut pts: Vec<[f64; 2]> = Vec::new();
    for y in 0..h {
        let row = &inside[y * w..(y + 1) * w];
        if let (Some(a), Some(b)) = (row.iter().position(|&v| v == 1), row.iter().rposition(|&v| v == 1)) {
            pts.push([a as f64, y as f64]);
            if b != a {
                pts.push([b as f64, y as f64]);
            }
        }
    }
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
        for &p in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Whether `p` lies strictly inside the counter-clockwise convex polygon `hull`.
fn inside_convex(hull: &[[f64; 2]], p: [f64; 2]) -> bool {
    (0..hull.len()).all(|i| {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) > 0.0
    })
}

/// Chessboard distance of every pixel to the nearest `inside` pixel (0 inside), two passes.
fn chessboard_distance(inside: &[u8], w: usize, h: usize) -> Vec<u32> {
    let far = u32::MAX / 2;
    let mut d: Vec<u32> = inside.iter().map(|&v| if v == 1 { 0 } else { far }).collect();
    for y in 0..h {
        for x in 0..w {
            let mut m = d[y * w + x];
            if x > 0 {
                m = m.min(d[y * w + x - 1] + 1);
            }
            if y > 0 {
                m = m.min(d[(y - 1) * w + x] + 1);
                if x > 0 {
                    m = m.min(d[(y - 1) * w + x - 1] + 1);
                }
                if x + 1 < w {
                    m = m.min(d[(y - 1) * w + x + 1] + 1);
                }
            }
            d[y * w + x] = m;
        }
    }
    for y in (0..h).rev() {
        for x in (0..w).rev() {
            let mut m = d[y * w + x];
            if x + 1 < w {
                m = m.min(d[y * w + x + 1] + 1);
            }
            if y + 1 < h {
                m = m.min(d[(y + 1) * w + x] + 1);
                if x + 1 < w {
                    m = m.min(d[(y + 1) * w + x + 1] + 1);
                }
                if x > 0 {
                    m = m.min(d[(y + 1) * w + x - 1] + 1);
                }
            }
            d[y * w + x] = m;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane::{PlaneConfig, align_region};
    use crate::synth::{self, SynthFace, SynthOptions};
    use crate::testutil::{camera, outline, part_pose, region_of_face};
    use ct_types::PartKind;

    /// A square prism at 0.82 m and, over part of it, a cross prism lying on it (or leaning),
    /// on the floor at 0.86 m.
    fn stacked(offset_x: f64, lean: f64, options: &SynthOptions) -> (synth::SynthCapture, Occlusion, Occlusion) {
        let k = camera();
        let mut faces: Vec<SynthFace> = vec![synth::floor_face(0.86, 1.0, 100)];
        faces.extend(synth::prism_faces(&outline(PartKind::SquarePrism), 0.02, &part_pose([0.0, 0.0, 0.84], 0.0, 0.0, 0.2), 1));
        faces.extend(synth::prism_faces(&outline(PartKind::CrossPrism), 0.02, &part_pose([offset_x, 0.01, 0.82], lean, 0.0, 0.5), 20));
        let cap = synth::render(&k, &faces, options);
        let test = |id: u32| {
            let region = region_of_face(&cap, id).expect("region");
            let s = align_region(&cap.depth, &cap.regions, &region, &k, &PlaneConfig::default()).expect("aligned");
            occlusion_test(&cap.depth, &cap.regions, &region, &s.plane, &k, &TopmostConfig::default()).expect("test")
        };
        let (lower, upper) = (test(1), test(20));
        (cap, lower, upper)
    }

    #[test]
    fn a_partly_covered_surface_is_not_topmost_and_its_cover_is() {
        for (name, options) in [
            ("clean", SynthOptions { edge_band: true, ..SynthOptions::default() }),
            ("2 mm noise, 5x5 depth blur", SynthOptions { depth_noise_m: 0.002, depth_blur_px: 2, edge_band: true, seed: 4 }),
        ] {
            for (offset, lean) in [(0.035, 0.0), (0.045, 0.0), (0.03, 0.15)] {
                let (_, lower, upper) = stacked(offset, lean, &options);
                println!(
                    "MEASURE topmost ({name}, cross offset {offset} m, lean {lean} rad): covered square fraction {:.2} (topmost {}), cross {:.3} (topmost {})",
                    lower.occluded_fraction, lower.topmost, upper.occluded_fraction, upper.topmost
                );
                assert!(
                    !lower.topmost && lower.occluded_fraction > TopmostConfig::default().max_occluded_fraction,
                    "{name}, {offset}: the covered square: {lower:?}"
                );
                assert!(lower.max_height_above_m > 0.01, "{name}: the cross is 2 cm above: {lower:?}");
                assert!(upper.topmost, "{name}, {offset}: the cross on top: {upper:?}");
            }
        }
    }

    #[test]
    fn an_uncovered_surface_is_topmost_and_more_cover_means_a_larger_fraction() {
        let options = SynthOptions::default();
        // Far apart: both topmost.
        let (_, lower, upper) = stacked(0.12, 0.0, &options);
        assert!(lower.topmost && upper.topmost && lower.occluded_fraction == 0.0, "{lower:?} {upper:?}");
        let (_, a, _) = stacked(0.05, 0.0, &options);
        let (_, b, _) = stacked(0.03, 0.0, &options);
        assert!(b.occluded_fraction > a.occluded_fraction, "more overlap should cover more of the border: {a:?} vs {b:?}");
    }

    #[test]
    fn no_ring_data_is_no_verdict() {
        let (cap, _, _) = stacked(0.12, 0.0, &SynthOptions::default());
        let k = camera();
        let region = region_of_face(&cap, 1).expect("region");
        let s = align_region(&cap.depth, &cap.regions, &region, &k, &PlaneConfig::default()).expect("aligned");
        let mut blind = cap.depth.clone();
        // Only the region itself keeps its depth.
        for y in 0..480 {
            for x in 0..640 {
                if *cap.regions.labels.get(x, y) != region.label {
                    blind.confidence.set(x, y, 0.0);
                }
            }
        }
        let o = occlusion_test(&blind, &cap.regions, &region, &s.plane, &k, &TopmostConfig::default()).expect("test");
        assert!(!o.topmost && o.ring_samples == 0, "{o:?}");
        let bad = TopmostConfig { ring_inner_px: 4, ring_outer_px: 2, ..TopmostConfig::default() };
        assert!(matches!(occlusion_test(&cap.depth, &cap.regions, &region, &s.plane, &k, &bad), Err(BinVisionError::Config { .. })));
        let ghost = Region { label: 999, ..region.clone() };
        assert!(occlusion_test(&cap.depth, &cap.regions, &ghost, &s.plane, &k, &TopmostConfig::default()).is_err());
    }
}
