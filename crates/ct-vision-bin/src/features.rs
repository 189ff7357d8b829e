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

/// Background cells around the working copy of the surface.
const PAD: usize = TV_RADIUS + 2;

/// Half width of the smoothing kernel, cells (3σ).
const TV_RADIUS: usize = 3;

/// A run of set cells in one row: `y`, `x0 ..= x1`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Run {
    y: usize,
    x0: usize,
    x1: usize,
}

impl Run {
    fn len(&self) -> usize {
        self.x1 - self.x0 + 1
    }
}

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
    let runs = row_runs(mask);
    if runs.is_empty() {
        return Err(BinVisionError::Surface { label: 0, reason: "the aligned mask is empty".into() });
    }
    let surface = fill_holes(&largest_component(&runs));
    let count: usize = surface.iter().map(Run::len).sum();
    if count < MIN_CELLS {
        return Err(BinVisionError::Surface {
            label: 0,
            reason: format!("the aligned mask has {count} cells, at least {MIN_CELLS} needed"),
        });
    }
    let (mut sx, mut sy) = (0.0, 0.0);
    for r in &surface {
        let n = r.len() as f64;
        sx += n * (r.x0 + r.x1) as f64 / 2.0;
        sy += n * r.y as f64;
    }
    // A working copy of the surface on its bounding box, padded with background so that no
    // lookup needs a bounds check.
    let (bx0, bx1) = (surface.iter().map(|r| r.x0).min().unwrap_or(0), surface.iter().map(|r| r.x1).max().unwrap_or(0));
    let (by0, by1) = (surface.first().map_or(0, |r| r.y), surface.last().map_or(0, |r| r.y));
    let (w, h) = (bx1 - bx0 + 1 + 2 * PAD, by1 - by0 + 1 + 2 * PAD);
    let mut grid = vec![false; w * h];
    for r in &surface {
        let row = (r.y - by0 + PAD) * w;
        grid[row + r.x0 - bx0 + PAD..=row + r.x1 - bx0 + PAD].fill(true);
    }
    let (cx, cy) = (sx / count as f64 - bx0 as f64 + PAD as f64, sy / count as f64 - by0 as f64 + PAD as f64);
    let (mut r2min, mut r2max) = (f64::MAX, 0.0f64);
    for r in &surface {
        let y = r.y - by0 + PAD;
        for x in r.x0 - bx0 + PAD..=r.x1 - bx0 + PAD {
            let k = y * w + x;
            if !(grid[k - 1] && grid[k + 1] && grid[k - w] && grid[k + w]) {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                let r2 = dx * dx + dy * dy;
                r2min = r2min.min(r2);
                r2max = r2max.max(r2);
            }
        }
    }
    let (rmin, rmax) = (r2min.sqrt(), r2max.sqrt());
    let perimeter = metres_per_cell * total_variation(&grid, w, h);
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

/// The runs of set cells, in raster order.
fn row_runs(mask: &Image<bool>) -> Vec<Run> {
    let mut runs = Vec::new();
    for y in 0..mask.height() {
        let row = mask.row(y);
        let mut x = 0;
        while x < row.len() {
            if !row[x] {
                x += 1;
                continue;
            }
            let x0 = x;
            while x < row.len() && row[x] {
                x += 1;
            }
            runs.push(Run { y, x0, x1: x - 1 });
        }
    }
    runs
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        // The smaller index stays the root: roots are the first run of their component.
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi] = lo;
    }
}

/// Index ranges of the runs of each row in `runs` (raster order): `(y, start, end)`.
fn rows_of(runs: &[Run]) -> Vec<(usize, usize, usize)> {
    let mut rows = Vec::new();
    let mut i = 0;
    while i < runs.len() {
        let y = runs[i].y;
        let start = i;
        while i < runs.len() && runs[i].y == y {
            i += 1;
        }
        rows.push((y, start, i));
    }
    rows
}

/// The runs of the largest 8-connected component (ties: the first in raster order).
fn largest_component(runs: &[Run]) -> Vec<Run> {
    let mut parent: Vec<usize> = (0..runs.len()).collect();
    let rows = rows_of(runs);
    for pair in rows.windows(2) {
        let ((ya, a0, a1), (yb, b0, b1)) = (pair[0], pair[1]);
        if yb != ya + 1 {
            continue;
        }
        let (mut i, mut j) = (a0, b0);
        while i < a1 && j < b1 {
            let (a, b) = (runs[i], runs[j]);
            if a.x0 <= b.x1 + 1 && b.x0 <= a.x1 + 1 {
                union(&mut parent, i, j);
            }
            if a.x1 < b.x1 { i += 1 } else { j += 1 }
        }
    }
    let mut size = vec![0usize; runs.len()];
    for (i, run) in runs.iter().enumerate() {
        let r = find(&mut parent, i);
        size[r] += run.len();
    }
    // The first maximum: the component whose first run comes first.
    let best = (0..runs.len()).fold(0, |b, i| if size[i] > size[b] { i } else { b });
    (0..runs.len()).filter(|&i| find(&mut parent, i) == best).map(|i| runs[i]).collect()
}

/// The runs with the holes (background not 4-connected to the outside) filled.
fn fill_holes(runs: &[Run]) -> Vec<Run> {
    let rows = rows_of(runs);
    // Gaps between consecutive runs of a row; node `gaps.len()` is the outside.
    let mut gaps: Vec<Run> = Vec::new();
    let mut row_gaps: Vec<(usize, usize)> = Vec::with_capacity(rows.len());
    for &(y, a, b) in &rows {
        let start = gaps.len();
        for i in a + 1..b {
            gaps.push(Run { y, x0: runs[i - 1].x1 + 1, x1: runs[i].x0 - 1 });
        }
        row_gaps.push((start, gaps.len()));
    }
    if gaps.is_empty() {
        return runs.to_vec();
    }
    let outside = gaps.len();
    let mut parent: Vec<usize> = (0..=outside).collect();
    for (ri, &(y, _, _)) in rows.iter().enumerate() {
        for gi in row_gaps[ri].0..row_gaps[ri].1 {
            let g = gaps[gi];
            for (dy, other) in [(-1isize, ri.checked_sub(1)), (1, Some(ri + 1).filter(|&k| k < rows.len()))] {
                let neighbour_y = y as isize + dy;
                match other.filter(|&k| rows[k].0 as isize == neighbour_y) {
                    // No run in that row: everything there is outside.
                    None => union(&mut parent, gi, outside),
                    Some(k) => {
                        let (_, a, b) = rows[k];
                        let (first, last) = (runs[a], runs[b - 1]);
                        if g.x0 < first.x0 || g.x1 > last.x1 {
                            union(&mut parent, gi, outside);
                        }
                        for (gj, o) in gaps.iter().enumerate().take(row_gaps[k].1).skip(row_gaps[k].0) {
                            if g.x0 <= o.x1 && o.x0 <= g.x1 {
                                union(&mut parent, gi, gj);
                            }
                        }
                    }
                }
            }
        }
    }
    let out_root = find(&mut parent, outside);
    let mut filled = Vec::with_capacity(runs.len());
    for (ri, &(_, a, b)) in rows.iter().enumerate() {
        let mut cur = runs[a];
        for (k, i) in (a + 1..b).enumerate() {
            let gi = row_gaps[ri].0 + k;
            if find(&mut parent, gi) != out_root {
                cur.x1 = runs[i].x1; // A hole: the runs join.
            } else {
                filled.push(cur);
                cur = runs[i];
            }
        }
        filled.push(cur);
    }
    filled
}

/// `Σ|∇f|` (cells) of `f`, the indicator of `fg` (a `w × h` grid with at least
/// `TV_RADIUS + 2` background cells around the surface) smoothed with a Gaussian of σ = 1 cell,
/// with central differences. Computed from the cracks: across a crack between cells `c` and
/// `c + 1` the indicator jumps by `D = ±1`, and the smoothed central difference is
/// `gx(X) = ½·Σ_c D(c)·(G(X − c) + G(X − c − 1))` (times `G` across), so each crack adds a
/// small kernel to `gx` (or `gy`) near the border only.
fn total_variation(fg: &[bool], w: usize, h: usize) -> f64 {
    let r = TV_RADIUS as isize;
    let g: Vec<f64> = {
        let k: Vec<f64> = (-r..=r).map(|i| (-0.5 * (i as f64).powi(2)).exp()).collect();
        let sum: f64 = k.iter().sum();
        k.into_iter().map(|v| v / sum).collect()
    };
    let gat = |t: isize| if (-r..=r).contains(&t) { g[(t + r) as usize] } else { 0.0 };
    // Along the difference: t = X − c in −r ..= r + 1.
    let along: Vec<f64> = (-r..=r + 1).map(|t| 0.5 * (gat(t) + gat(t - 1))).collect();
    let (mut gx, mut gy) = (vec![0.0f64; w * h], vec![0.0f64; w * h]);
    let ru = TV_RADIUS;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let k = y * w + x;
            let here = fg[k];
            if here != fg[k + 1] {
                let d = if here { -1.0 } else { 1.0 };
                for (ty, gyv) in g.iter().enumerate() {
                    let row = (y + ty - ru) * w;
                    for (tx, a) in along.iter().enumerate() {
                        gx[row + x + tx - ru] += d * a * gyv;
                    }
                }
            }
            if here != fg[k + w] {
                let d = if here { -1.0 } else { 1.0 };
                for (ty, a) in along.iter().enumerate() {
                    let row = (y + ty - ru) * w;
                    for (tx, gxv) in g.iter().enumerate() {
                        gy[row + x + tx - ru] += d * a * gxv;
                    }
                }
            }
        }
    }
    gx.iter().zip(&gy).filter(|(a, b)| **a != 0.0 || **b != 0.0).map(|(a, b)| (a * a + b * b).sqrt()).sum()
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
    type Shape = (&'static str, Vec<[f64; 2]>, f64, f64, f64, f64);

    fn shapes() -> Vec<Shape> {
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
    fn rings_are_filled_but_open_notches_are_not() {
        let disc = regular(360, 0.02, 0.0);
        let full = macro_features(&polygon_mask(&disc, 0.0, 128, S), S).expect("disc");
        // A ring: the disc with a 1 cm hole.
        let mut ring = polygon_mask(&disc, 0.0, 128, S);
        let hole = polygon_mask(&regular(360, 0.01, 0.0), 0.0, 128, S);
        for (r, h) in ring.as_mut_slice().iter_mut().zip(hole.as_slice()) {
            *r &= !*h;
        }
        assert_eq!(macro_features(&ring, S).expect("ring"), full);
        // A notch cut from the border to the centre is not a hole.
        let mut notched = polygon_mask(&disc, 0.0, 128, S);
        for y in 62..66 {
            for x in 64..128 {
                notched.set(x, y, false);
            }
        }
        let n = macro_features(&notched, S).expect("notched");
        assert!(n.area_m2 < full.area_m2 - 100.0 * S * S && n.perimeter_m > full.perimeter_m + 0.03, "{n:?} vs {full:?}");
        // Two pieces: the larger one is the surface.
        let mut two = polygon_mask(&regular(4, 0.01, 0.3), 0.0, 128, S);
        for y in 0..10 {
            for x in 0..10 {
                two.set(x, y, true);
            }
        }
        assert_eq!(
            macro_features(&two, S).expect("two"),
            macro_features(&polygon_mask(&regular(4, 0.01, 0.3), 0.0, 128, S), S).expect("one")
        );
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
