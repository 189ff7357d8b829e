//! Macro features of an aligned surface (paper §6): area, perimeter, shape factor, and the
//! minimum and maximum radius from the centroid to the border, in metres on the aligned mask.
//!
//! Definitions, on a mask of `s × s` metre cells:
//! - **The surface** is the largest 8-connected component of the mask, with its holes filled
//!   (a part's face has none; a hole is a segmentation artefact). Other specks are ignored.
//! - **Area** `A`: its cell count times `s²`.
//! - **Perimeter** `P`: counting cell edges or chain-code steps gets slanted boundaries wrong
//!   (cell edges by up to 4/π; even the Vossepoel–Smeulders chain estimate by ±2 % depending
//!   on the orientation), which would make the feature depend on the z-rotation. Instead the
//!   mask is smoothed with a Gaussian of σ = 1 cell and the perimeter is the total variation
//!   `Σ|∇f|·s` of the smoothed indicator `f` (central differences): by the coarea formula it
//!   is the mean perimeter of `f`'s level sets, and across a straight border at any angle
//!   `|∇f|` integrates to exactly 1. Measured on 0.5 mm masks of the bin parts' outlines at
//!   12 rotations: the spread over rotations is below 1.3 %; the smoothing rounds corners, so
//!   the perimeter is short by 0.5 % (square) to 2.5 % (cross) and 5 % (the star's 36° tips) —
//!   a fixed offset per shape, the same in training and in the scene.
//! - **Shape factor** `4πA/P²`: 1 for a disc, π/4 for a square, lower for star-like outlines.
//! - **Radii**: distances from the area centroid to the centres of the border cells (cells
//!   with a 4-neighbour outside the surface), plus half a cell (a border cell's centre lies
//!   half a cell inside the border); the minimum and the maximum.

use ct_types::Image;
use serde::{Deserialize, Serialize};

use crate::error::check_not_empty;
use crate::{BinVisionError, Result};

/// The macro features of one surface, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MacroFeatures {
    /// Area, m².
    pub area_m2: f64,
    /// Perimeter, m.
    pub perimeter_m: f64,
    /// `4πA/P²`.
    pub shape_factor: f64,
    /// Smallest centroid-to-border distance, m.
    pub min_radius_m: f64,
    /// Largest centroid-to-border distance, m.
    pub max_radius_m: f64,
}

impl MacroFeatures {
    /// Number of features.
    pub const LEN: usize = 5;
    /// Their names, in [`Self::to_array`] order.
    pub const NAMES: [&'static str; Self::LEN] = ["area_m2", "perimeter_m", "shape_factor", "min_radius_m", "max_radius_m"];

    /// The features as a vector, in [`Self::NAMES`] order.
    pub fn to_array(&self) -> [f64; Self::LEN] {
        [self.area_m2, self.perimeter_m, self.shape_factor, self.min_radius_m, self.max_radius_m]
    }

    /// Checks that every feature is finite and positive and the radii are ordered.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in Self::NAMES.iter().zip(self.to_array()) {
            if !(v.is_finite() && v > 0.0) {
                return Err(BinVisionError::Model(format!("feature {name} = {v} (expected a finite number > 0)")));
            }
        }
        if self.min_radius_m > self.max_radius_m {
            return Err(BinVisionError::Model(format!("min_radius_m {} > max_radius_m {}", self.min_radius_m, self.max_radius_m)));
        }
        Ok(())
    }
}

/// Fewest cells a surface needs for its features to mean anything.
pub const MIN_CELLS: usize = 16;

/// The 8 neighbour offsets.
const DIRS: [(isize, isize); 8] = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];

/// The macro features of the surface in `mask` (cells of `metres_per_cell`).
pub fn macro_features(mask: &Image<bool>, metres_per_cell: f64) -> Result<MacroFeatures> {
    check_not_empty("aligned mask", mask.width(), mask.height())?;
    if !(metres_per_cell.is_finite() && metres_per_cell > 0.0) {
        return Err(BinVisionError::Config {
            field: "metres_per_cell",
            value: metres_per_cell.to_string(),
            expected: "a finite number > 0",
        });
    }
    let (w, h) = (mask.width(), mask.height());
    let surface = largest_component_filled(mask);
    let count = surface.iter().filter(|&&b| b).count();
    if count < MIN_CELLS {
        return Err(BinVisionError::Surface {
            label: 0,
            reason: format!("the aligned mask has {count} cells, at least {MIN_CELLS} needed"),
        });
    }
    let (mut sx, mut sy) = (0.0, 0.0);
    for (k, _) in surface.iter().enumerate().filter(|(_, b)| **b) {
        sx += (k % w) as f64;
        sy += (k / w) as f64;
    }
    let (cx, cy) = (sx / count as f64, sy / count as f64);
    let perimeter = metres_per_cell * total_variation(&surface, w, h);
    let (mut rmin, mut rmax) = (f64::MAX, 0.0f64);
    for (k, _) in surface.iter().enumerate().filter(|(_, b)| **b) {
        let (x, y) = (k % w, k / w);
        let border =
            x == 0 || y == 0 || x + 1 == w || y + 1 == h || !surface[k - 1] || !surface[k + 1] || !surface[k - w] || !surface[k + w];
        if border {
            let r = (x as f64 - cx).hypot(y as f64 - cy);
            rmin = rmin.min(r);
            rmax = rmax.max(r);
        }
    }
    let area = count as f64 * metres_per_cell * metres_per_cell;
    let features = MacroFeatures {
        area_m2: area,
        perimeter_m: perimeter,
        shape_factor: 4.0 * std::f64::consts::PI * area / (perimeter * perimeter),
        min_radius_m: (rmin + 0.5) * metres_per_cell,
        max_radius_m: (rmax + 0.5) * metres_per_cell,
    };
    features.validate().map_err(|e| BinVisionError::Surface { label: 0, reason: format!("degenerate outline: {e}") })?;
    Ok(features)
}

/// The largest 8-connected component of `mask` (ties: the first in raster order) with its
/// holes (background not 4-connected to the border) filled.
fn largest_component_filled(mask: &Image<bool>) -> Vec<bool> {
    let (w, h) = (mask.width(), mask.height());
    let src = mask.as_slice();
    let mut comp = vec![0u32; w * h];
    let mut stack = Vec::new();
    let (mut best, mut best_size, mut next) = (0u32, 0usize, 0u32);
    for k in 0..w * h {
        if !src[k] || comp[k] != 0 {
            continue;
        }
        next += 1;
        comp[k] = next;
        stack.push(k);
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = ((i % w) as isize, (i / w) as isize);
            for (dx, dy) in DIRS {
                let (xx, yy) = (x + dx, y + dy);
                if xx >= 0 && yy >= 0 && (xx as usize) < w && (yy as usize) < h {
                    let j = yy as usize * w + xx as usize;
                    if src[j] && comp[j] == 0 {
                        comp[j] = next;
                        stack.push(j);
                    }
                }
            }
        }
        if size > best_size {
            (best, best_size) = (next, size);
        }
    }
    let mut out: Vec<bool> = comp.iter().map(|&c| c == best && best != 0).collect();
    // Background reachable from the border (4-connected) stays background.
    let mut outside = vec![false; w * h];
    for k in 0..w * h {
        let (x, y) = (k % w, k / w);
        if (x == 0 || y == 0 || x + 1 == w || y + 1 == h) && !out[k] && !outside[k] {
            outside[k] = true;
            stack.push(k);
        }
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % w, i / w);
        let mut visit = |j: usize| {
            if !out[j] && !outside[j] {
                outside[j] = true;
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
    for k in 0..w * h {
        if !outside[k] {
            out[k] = true;
        }
    }
    out
}

/// Half width of the smoothing kernel, cells (3σ).
const TV_RADIUS: usize = 3;

/// `Σ|∇f|` (cells) of `f`, the indicator of `fg` smoothed with a Gaussian of σ = 1 cell,
/// over the surface's bounding box with a margin (outside the mask counts as background).
fn total_variation(fg: &[bool], w: usize, h: usize) -> f64 {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (k, _) in fg.iter().enumerate().filter(|(_, b)| **b) {
        let (x, y) = (k % w, k / w);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    if x0 > x1 {
        return 0.0;
    }
    let m = TV_RADIUS + 1;
    // Field coordinates: cell (x, y) of the mask is (x - x0 + m, y - y0 + m).
    let (fw, fh) = (x1 - x0 + 1 + 2 * m, y1 - y0 + 1 + 2 * m);
    let kernel: Vec<f64> = {
        let k: Vec<f64> = (0..=2 * TV_RADIUS).map(|i| (-0.5 * (i as f64 - TV_RADIUS as f64).powi(2)).exp()).collect();
        let sum: f64 = k.iter().sum();
        k.into_iter().map(|v| v / sum).collect()
    };
    let at = |fx: usize, fy: usize| -> f64 {
        let (x, y) = (fx as isize + x0 as isize - m as isize, fy as isize + y0 as isize - m as isize);
        if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && fg[y as usize * w + x as usize] { 1.0 } else { 0.0 }
    };
    let mut tmp = vec![0.0; fw * fh];
    for fy in 0..fh {
        for fx in TV_RADIUS..fw - TV_RADIUS {
            tmp[fy * fw + fx] = kernel.iter().enumerate().map(|(i, k)| k * at(fx + i - TV_RADIUS, fy)).sum();
        }
    }
    let mut f = vec![0.0; fw * fh];
    for fy in TV_RADIUS..fh - TV_RADIUS {
        for fx in 0..fw {
            f[fy * fw + fx] = kernel.iter().enumerate().map(|(i, k)| k * tmp[(fy + i - TV_RADIUS) * fw + fx]).sum();
        }
    }
    let mut tv = 0.0;
    for fy in 1..fh - 1 {
        for fx in 1..fw - 1 {
            let gx = 0.5 * (f[fy * fw + fx + 1] - f[fy * fw + fx - 1]);
            let gy = 0.5 * (f[(fy + 1) * fw + fx] - f[(fy - 1) * fw + fx]);
            tv += gx.hypot(gy);
        }
    }
    tv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::polygon_mask;
    use std::f64::consts::PI;

    const S: f64 = 0.5e-3;

    fn regular(n: usize, r: f64, phase: f64) -> Vec<[f64; 2]> {
        (0..n).map(|k| phase + 2.0 * PI * k as f64 / n as f64).map(|a| [r * a.cos(), r * a.sin()]).collect()
    }

    fn star() -> Vec<[f64; 2]> {
        (0..10)
            .map(|k| (if k % 2 == 0 { 0.030 } else { 0.012 }, PI / 2.0 + PI * k as f64 / 5.0))
            .map(|(r, a)| [r * f64::cos(a), r * f64::sin(a)])
            .collect()
    }

    fn cross() -> Vec<[f64; 2]> {
        let (l, w) = (0.025, 0.008);
        vec![[l, -w], [l, w], [w, w], [w, l], [-w, l], [-w, w], [-l, w], [-l, -w], [-w, -w], [-w, -l], [w, -l], [w, -w]]
    }

    /// `(name, polygon, area, perimeter, min radius, max radius)`.
    fn shapes() -> Vec<(&'static str, Vec<[f64; 2]>, f64, f64, f64, f64)> {
        let side = 0.05;
        let star_edge = (0.030f64.powi(2) + 0.012f64.powi(2) - 2.0 * 0.030 * 0.012 * (PI / 5.0).cos()).sqrt();
        let star_area = 10.0 * 0.5 * 0.030 * 0.012 * (PI / 5.0).sin();
        vec![
            ("disc r=20 mm", regular(720, 0.02, 0.0), PI * 0.02 * 0.02, 2.0 * PI * 0.02, 0.02, 0.02),
            (
                "square 50 mm",
                vec![[-0.025, -0.025], [0.025, -0.025], [0.025, 0.025], [-0.025, 0.025]],
                side * side,
                4.0 * side,
                0.025,
                0.025 * 2f64.sqrt(),
            ),
            (
                "triangle 50 mm",
                regular(3, side / 3f64.sqrt(), PI / 2.0),
                3f64.sqrt() / 4.0 * side * side,
                3.0 * side,
                side / (2.0 * 3f64.sqrt()),
                side / 3f64.sqrt(),
            ),
            (
                "cross 50x16 mm",
                cross(),
                2.0 * 0.05 * 0.016 - 0.016 * 0.016,
                8.0 * 0.017 + 4.0 * 0.016,
                0.008 * 2f64.sqrt(),
                0.025f64.hypot(0.008),
            ),
            ("star 30/12 mm", star(), star_area, 10.0 * star_edge, 0.012, 0.030),
            (
                "rectangle 50x20 mm",
                vec![[-0.025, -0.01], [0.025, -0.01], [0.025, 0.01], [-0.025, 0.01]],
                0.001,
                0.14,
                0.01,
                0.025f64.hypot(0.01),
            ),
        ]
    }

    #[test]
    fn features_of_known_shapes_at_several_rotations() {
        for (name, poly, area, perim, rmin, rmax) in shapes() {
            let mut perimeters = Vec::new();
            for angle_deg in [0.0, 13.0, 30.0, 45.0, 71.0] {
                let mask = polygon_mask(&poly, f64::to_radians(angle_deg), 192, S);
                let f = macro_features(&mask, S).expect("features");
                let what = format!("{name} at {angle_deg}°");
                assert!((f.area_m2 / area - 1.0).abs() < 0.01, "{what}: area {:.1} mm² vs {:.1}", f.area_m2 * 1e6, area * 1e6);
                // Corner rounding (see the module doc): at most 6 % short, for the star.
                assert!(
                    (f.perimeter_m / perim - 1.0).abs() < 0.06,
                    "{what}: perimeter {:.2} mm vs {:.2}",
                    f.perimeter_m * 1e3,
                    perim * 1e3
                );
                let sf = 4.0 * PI * area / (perim * perim);
                assert!((f.shape_factor / sf - 1.0).abs() < 0.13, "{what}: shape factor {:.3} vs {sf:.3}", f.shape_factor);
                perimeters.push(f.perimeter_m);
                assert!((f.min_radius_m - rmin).abs() < 0.6e-3, "{what}: min radius {:.2} mm vs {:.2}", f.min_radius_m * 1e3, rmin * 1e3);
                assert!((f.max_radius_m - rmax).abs() < 0.6e-3, "{what}: max radius {:.2} mm vs {:.2}", f.max_radius_m * 1e3, rmax * 1e3);
            }
            // What matters for recognition: the perimeter does not depend on the rotation.
            let (lo, hi) = (perimeters.iter().cloned().fold(f64::MAX, f64::min), perimeters.iter().cloned().fold(0.0, f64::max));
            assert!(hi / lo - 1.0 < 0.015, "{name}: perimeter varies by {:.2} % with the rotation", (hi / lo - 1.0) * 100.0);
        }
    }

    #[test]
    fn holes_are_filled_and_specks_ignored() {
        let square = vec![[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]];
        let clean = polygon_mask(&square, 0.2, 128, S);
        let mut dirty = clean.clone();
        for (x, y) in [(64, 64), (65, 64), (64, 65), (70, 60)] {
            dirty.set(x, y, false); // Holes.
        }
        dirty.set(2, 3, true); // A speck.
        dirty.set(120, 125, true);
        assert_eq!(macro_features(&clean, S).expect("clean"), macro_features(&dirty, S).expect("dirty"));
    }

    #[test]
    fn tiny_empty_or_badly_scaled_masks_are_errors() {
        let mut tiny = Image::filled(10, 10, false);
        tiny.set(3, 3, true);
        assert!(matches!(macro_features(&tiny, S), Err(BinVisionError::Surface { .. })));
        assert!(matches!(macro_features(&Image::filled(10, 10, false), S), Err(BinVisionError::Surface { .. })));
        assert!(matches!(macro_features(&Image::filled(0, 10, false), S), Err(BinVisionError::EmptyImage { .. })));
        assert!(matches!(macro_features(&Image::filled(10, 10, true), -1.0), Err(BinVisionError::Config { .. })));
        // A full mask is a square of the whole window.
        let f = macro_features(&Image::filled(40, 40, true), 1.0).expect("full");
        assert!((f.area_m2 - 1600.0).abs() < 1e-9 && (f.perimeter_m / 160.0 - 1.0).abs() < 0.03, "{f:?}");
    }
}
