//! Edges from depth discontinuities of a [`DepthMap`].
//!
//! The white parts all have one albedo, so where the top faces of two neighbouring parts
//! meet, or a part lies on another, the intensity may change little while the depth steps
//! by a part's thickness. The DFD depth map is smooth over its operator window, so a step
//! appears as a ramp about a window wide, and within the ramp the ratio of a mixed window
//! wobbles, so the local gradient has several ridges. The detector therefore measures the
//! **step across** each pixel, `D = z(p + r·n) − z(p − r·n)` for `n` along the rows, the
//! columns and the two diagonals, and `r = step_radius_px` (half the DFD window); the
//! direction with the largest `|D|` is the step's, and it has one maximum per step across
//! the ramp. The detector keeps the pixels where `|D|` is a maximum along `n`, and links
//! them by hysteresis between `low_step_m` and `high_step_m`. A plane tilted by `θ`
//! gives `|D| = 2r·tan θ` times the pixel footprint (0.7 mm at 0.86 m for the bin sensor:
//! 4.2 mm at 20°, 9.7 mm at 40°), so the default thresholds (12 and 6 mm) leave planes
//! tilted up to about 40° alone and mark steps of a part's thickness (20 mm). Pixels
//! whose step samples have no depth are skipped.

use ct_types::Image;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::BinVisionError;
use crate::isef::threshold;
use crate::{DepthMap, EdgeMap, Result};

/// Settings of the depth-edge detector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthEdgeConfig {
    /// Depth step that starts an edge, metres.
    pub high_step_m: f64,
    /// Depth step an edge may continue through, metres.
    pub low_step_m: f64,
    /// Distance on each side of a pixel at which the step is measured, pixels.
    pub step_radius_px: usize,
    /// Depths with a lower confidence count as missing.
    pub min_confidence: f32,
}

impl Default for DepthEdgeConfig {
    fn default() -> Self {
        Self {
            high_step_m: 0.012,
            low_step_m: 0.006,
            step_radius_px: 6,
            min_confidence: 0.05,
        }
    }
}

impl DepthEdgeConfig {
    /// `Err(Config)` naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        if !(self.low_step_m.is_finite() && self.low_step_m > 0.0) {
            return Err(BinVisionError::Config {
                field: "low_step_m",
                value: self.low_step_m.to_string(),
                expected: "a finite step > 0 m",
            });
        }
        if !(self.high_step_m.is_finite() && self.high_step_m >= self.low_step_m) {
            return Err(BinVisionError::Config {
                field: "high_step_m",
                value: self.high_step_m.to_string(),
                expected: "a finite step >= low_step_m",
            });
        }
        if !(1..=100).contains(&self.step_radius_px) {
            return Err(BinVisionError::Config {
                field: "step_radius_px",
                value: self.step_radius_px.to_string(),
                expected: "1 to 100 px",
            });
        }
        if !(0.0..=1.0).contains(&self.min_confidence) {
            return Err(BinVisionError::Config {
                field: "min_confidence",
                value: self.min_confidence.to_string(),
                expected: "a confidence in [0, 1]",
            });
        }
        Ok(())
    }
}

/// The depth-discontinuity edges of `depth` (thin, one pixel).
pub fn depth_edges(depth: &DepthMap, config: &DepthEdgeConfig) -> Result<EdgeMap> {
    config.validate()?;
    let (w, h) = (depth.depth_m.width(), depth.depth_m.height());
    if !depth.confidence.same_size(&depth.depth_m) {
        return Err(BinVisionError::SizeMismatch {
            what: "depth confidence",
            got_width: depth.confidence.width(),
            got_height: depth.confidence.height(),
            expected_from: "depth map",
            expected_width: w,
            expected_height: h,
        });
    }
    let r = config.step_radius_px;
    if w <= 2 * r + 2 || h <= 2 * r + 2 {
        return Ok(EdgeMap {
            edges: Image::filled(w, h, false),
        });
    }
    let z = depth.depth_m.as_slice();
    let c = depth.confidence.as_slice();
    let ok = |i: usize| z[i] > 0.0 && z[i].is_finite() && c[i] >= config.min_confidence;
    // The four directions: E, SE, S, SW as index steps, and their lengths.
    let dirs: [isize; 4] = [1, w as isize + 1, w as isize, w as isize - 1];
    // Step |D| and its direction (0..4) per pixel; 0 where undefined.
    let mut step = vec![(0f32, 0u8); w * h];
    step.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        if y < r + 1 || y + r + 1 >= h {
            return;
        }
        for (x, out) in row.iter_mut().enumerate().take(w - r - 1).skip(r + 1) {
            let i = y * w + x;
            if !(ok(i) && ok(i - 1) && ok(i + 1) && ok(i - w) && ok(i + w)) {
                continue;
            }
            // The direction of the largest step (E, SE, S, SW).
            let mut best = (0f32, 0u8);
            for (k, &dk) in dirs.iter().enumerate() {
                let o = dk * r as isize;
                let (a, b) = ((i as isize + o) as usize, (i as isize - o) as usize);
                if ok(a) && ok(b) {
                    let d = (z[a] - z[b]).abs();
                    if d > best.0 {
                        best = (d, k as u8);
                    }
                }
            }
            *out = best;
        }
    });
    let (high, low) = (config.high_step_m as f32, config.low_step_m as f32);
    // Maxima of |D| along the direction; levels 0 (strong), 1 (weak), NONE.
    let mut level = vec![threshold::NONE; w * h];
    level.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        if y < r + 1 || y + r + 1 >= h {
            return;
        }
        for (x, l) in row.iter_mut().enumerate().take(w - r - 1).skip(r + 1) {
            let i = y * w + x;
            let (m, d) = step[i];
            // `m` is finite here (a difference of two positive finite depths).
            if m < low {
                continue;
            }
            let o = dirs[d as usize];
            let (a, b) = (
                step[(i as isize - o) as usize].0,
                step[(i as isize + o) as usize].0,
            );
            if a <= m && b < m {
                *l = if m >= high { 0 } else { 1 };
            }
        }
    });
    let mut cands = threshold::Candidates {
        level,
        by_level: Vec::new(),
    };
    cands.bucket();
    let (mut edge, mut pixels) = (Vec::new(), Vec::new());
    threshold::hysteresis(&cands, w, 0, 1, None, &mut edge, &mut pixels);
    crate::isef::thin::thin(&mut edge, &mut pixels, w, h);
    let edges = Image::from_vec(w, h, edge).ok_or_else(|| BinVisionError::Config {
        field: "internal",
        value: "edge buffer".into(),
        expected: "w × h",
    })?;
    Ok(EdgeMap { edges })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A depth map: a tilted plane with a raised square (a 2 cm step smoothed into a
    /// ramp about 10 pixels wide, as the DFD window smooths it), a hole of missing depth.
    fn scene() -> DepthMap {
        let (w, h) = (120, 100);
        let ramp = |d: f64| 0.5 * (1.0 + (d / 3.0).tanh());
        let z = Image::from_fn(w, h, |x, y| {
            let plane = 0.85 + 0.0004 * x as f64;
            let inside = signed_distance(x, y);
            let v = plane - 0.02 * ramp(inside);
            if (5..10).contains(&x) && (5..10).contains(&y) {
                0.0
            } else {
                v as f32
            }
        });
        let c = z.map(|&v| if v > 0.0 { 1.0 } else { 0.0 });
        DepthMap {
            depth_m: z,
            confidence: c,
        }
    }

    /// Signed distance to the boundary of the square `[40, 80] × [30, 70]` (positive inside).
    fn signed_distance(x: usize, y: usize) -> f64 {
        let (x, y) = (x as f64, y as f64);
        let inside = (x - 40.0).min(80.0 - x).min(y - 30.0).min(70.0 - y);
        if inside >= 0.0 {
            inside
        } else {
            let dx = (40.0 - x).max(x - 80.0).max(0.0);
            let dy = (30.0 - y).max(y - 70.0).max(0.0);
            -dx.hypot(dy)
        }
    }

    #[test]
    fn marks_the_step_around_the_raised_square_only() {
        let e = depth_edges(&scene(), &DepthEdgeConfig::default()).expect("edges");
        let (w, h) = (120usize, 100usize);
        let mut dist = Vec::new();
        for y in 0..h {
            for x in 0..w {
                if *e.edges.get(x, y) {
                    dist.push(signed_distance(x, y).abs());
                }
            }
        }
        // On the step: most within 2 px of it; the rest are spurs along the diagonals out of
        // the corners (where the diagonal samples still straddle the step), which linking
        // removes. The square's outline is about 160 px long.
        let within = dist.iter().filter(|&&d| d <= 2.0).count();
        assert!(
            within * 100 >= dist.len() * 85 && dist.iter().all(|&d| d <= 10.0),
            "{dist:?}"
        );
        assert!(dist.len() > 130, "{} edge px", dist.len());
        // And it closes the square.
        let r = crate::regions::closed_regions(
            &crate::linking::link_edges(&e, &crate::linking::LinkConfig::default()),
            &crate::regions::RegionConfig { min_area_px: 200 },
        );
        assert!(
            r.regions.iter().any(|g| !g.touches_border
                && (g.centroid_px[0] - 60.0).abs() < 2.0
                && g.area_px > 1200),
            "{:?}",
            r.regions
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        let d = scene();
        let bad = DepthEdgeConfig {
            low_step_m: 0.02,
            ..DepthEdgeConfig::default()
        };
        assert!(matches!(
            depth_edges(&d, &bad),
            Err(BinVisionError::Config {
                field: "high_step_m",
                ..
            })
        ));
        let odd = DepthMap {
            depth_m: d.depth_m.clone(),
            confidence: Image::filled(3, 3, 1.0),
        };
        assert!(matches!(
            depth_edges(&odd, &DepthEdgeConfig::default()),
            Err(BinVisionError::SizeMismatch { .. })
        ));
    }
}
