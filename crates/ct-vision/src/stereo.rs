//! Window-correlation block matching on a rectified pair (paper §5.1).
//!
//! [`block_match`] finds, for every left-image pixel, the disparity `d = x_left − x_right`
//! whose `block_size × block_size` window has the smallest sum of absolute differences
//! (SAD), then keeps it only if
//! - the window lies inside both images and the whole disparity range is searchable there
//!   (`x ≥ r + min_disparity`), as in OpenCV's StereoBM, except that pixels near the left
//!   border are matched over the part of the range that fits instead of being dropped;
//! - it is unique: no disparity outside `d ± 1` costs less than
//!   `(1 + uniqueness_percent / 100)` times the best;
//! - it passes the left-right check: the best left match of the right pixel `x − d` is within
//!   `left_right_max_diff` of `d`.
//!
//! Survivors are refined to subpixel precision by a parabola through the costs at
//! `d − 1, d, d + 1`.
//!
//! # Implementation
//! Costs are exact integers (`u16`): per row, the column sums of absolute differences over the
//! window's rows are updated incrementally (one row in, one row out) and the window sums are
//! running sums along the row, laid out `[x][d]` so that every inner loop runs over
//! contiguous disparities and vectorises. Rows are processed in bands in parallel with rayon;
//! since every cost is an exact integer sum, the result does not depend on the banding, and
//! the parallel and serial paths are bit-identical (tested).

use ct_types::{GrayImage, Image, StereoCalibration};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError, check_nonempty, check_size};

/// Image preprocessing before matching.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Prefilter {
    /// Match raw grey levels.
    None,
    /// Match the horizontal Sobel derivative clipped to `±cap` (OpenCV's `PREFILTER_XSOBEL`):
    /// insensitive to brightness offsets between the cameras.
    XSobel {
        /// Clipping level, 1..=63.
        cap: u8,
    },
}

/// How the integer disparity is refined from the costs at `d − 1, d, d + 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Subpixel {
    /// Integer disparities.
    Off,
    /// Vertex of the parabola through the three costs (OpenCV StereoBM).
    Parabola,
    /// Equiangular ("V") fit: two lines of opposite slope; less biased toward integers for
    /// SAD, whose cost is close to V-shaped near its minimum.
    Equiangular,
}

/// Parameters of [`block_match`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StereoMatchConfig {
    /// Smallest disparity searched, pixels.
    pub min_disparity: u32,
    /// Number of disparities searched: a multiple of 16 in 16..=256.
    pub num_disparities: u32,
    /// Window side, odd, 3..=15.
    pub block_size: u32,
    /// Preprocessing.
    pub prefilter: Prefilter,
    /// Uniqueness margin in percent (0 disables the test).
    pub uniqueness_percent: u32,
    /// Left-right consistency tolerance in pixels; `None` disables the check.
    pub left_right_max_diff: Option<u32>,
    /// Subpixel refinement.
    pub subpixel: Subpixel,
    /// Use rayon (results are identical either way).
    pub parallel: bool,
}

impl StereoMatchConfig {
    /// The settings benchmarked against OpenCV on the peer pair: 64 disparities from 0,
    /// 5×5 SAD on raw grey, 25 % uniqueness, left-right check at 1 px, equiangular subpixel,
    /// parallel.
    pub fn peer_default() -> Self {
        Self {
            min_disparity: 0,
            num_disparities: 64,
            block_size: 5,
            prefilter: Prefilter::None,
            uniqueness_percent: 25,
            left_right_max_diff: Some(1),
            subpixel: Subpixel::Equiangular,
            parallel: true,
        }
    }

    /// Settings for a rig: the disparity range covering depths `near_m..far_m`.
    pub fn for_depth_range(calibration: &StereoCalibration, near_m: f64, far_m: f64) -> Self {
        let fb = calibration.focal_baseline_px_m();
        let d_min = (fb / far_m.max(near_m)).floor().max(0.0) as u32;
        let d_max = (fb / near_m.min(far_m).max(1e-6)).ceil() as u32;
        let span = (d_max.saturating_sub(d_min) + 1).div_ceil(16).clamp(1, 16) * 16;
        Self { min_disparity: d_min, num_disparities: span, ..Self::peer_default() }
    }

    fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: u32, expected: &'static str| {
            Err(VisionError::Config { field, value: value.to_string(), expected })
        };
        if self.num_disparities == 0 || !self.num_disparities.is_multiple_of(16) || self.num_disparities > 256 {
            return bad("num_disparities", self.num_disparities, "a multiple of 16 in 16..=256");
        }
        if self.block_size.is_multiple_of(2) || !(3..=15).contains(&self.block_size) {
            return bad("block_size", self.block_size, "odd, 3..=15");
        }
        if self.min_disparity > 4096 {
            return bad("min_disparity", self.min_disparity, "at most 4096");
        }
        if let Prefilter::XSobel { cap } = self.prefilter
            && !(1..=63).contains(&cap)
        {
            return bad("prefilter cap", u32::from(cap), "1..=63");
        }
        Ok(())
    }
}

/// A disparity map in the left image's frame: `d = x_left − x_right` in pixels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DisparityMap {
    /// Disparities; [`DisparityMap::INVALID`] where no reliable match was found.
    pub disparity: Image<f32>,
}

impl DisparityMap {
    /// Marker of pixels without a disparity (every valid disparity is ≥ 0).
    pub const INVALID: f32 = -1.0;

    /// The disparity at `(x, y)`, `None` when invalid or outside the image.
    pub fn get(&self, x: usize, y: usize) -> Option<f32> {
        if x >= self.disparity.width() || y >= self.disparity.height() {
            return None;
        }
        let d = *self.disparity.get(x, y);
        (d >= 0.0).then_some(d)
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.disparity.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.disparity.height()
    }

    /// Fraction of pixels with a valid disparity.
    pub fn density(&self) -> f64 {
        let n = self.disparity.as_slice().iter().filter(|d| **d >= 0.0).count();
        n as f64 / self.disparity.as_slice().len().max(1) as f64
    }
}

/// Bad-pixel rates of a disparity map against a ground truth, as the peer benchmark
/// `opencv_stereo.py` computes them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StereoScore {
    /// Valid estimates among the ground-truth (non-occluded) pixels.
    pub density: f64,
    /// Fraction of valid estimates off by more than 1 px.
    pub bad1: f64,
    /// Fraction of valid estimates off by more than 2 px.
    pub bad2: f64,
    /// Mean absolute error of valid estimates, px.
    pub mae_px: f64,
}

/// Scores `map` against a ground-truth disparity image (`NaN` or `≤ 0` = no ground truth).
/// A benchmarking aid: the ground truth is an image, never world state.
pub fn score(map: &DisparityMap, truth: &Image<f32>) -> Result<StereoScore> {
    check_size("ground truth", truth, "the disparity map", map.width(), map.height())?;
    let (mut mask, mut valid, mut b1, mut b2, mut sum) = (0usize, 0usize, 0usize, 0usize, 0f64);
    for (&d, &t) in map.disparity.as_slice().iter().zip(truth.as_slice()) {
        if t.is_nan() || t <= 0.0 {
            continue;
        }
        mask += 1;
        if d >= 0.0 {
            valid += 1;
            let e = f64::from((d - t).abs());
            sum += e;
            b1 += usize::from(e > 1.0);
            b2 += usize::from(e > 2.0);
        }
    }
    let v = valid.max(1) as f64;
    Ok(StereoScore { density: valid as f64 / mask.max(1) as f64, bad1: b1 as f64 / v, bad2: b2 as f64 / v, mae_px: sum / v })
}

/// Matches a rectified pair; see the module doc.
pub fn block_match(left: &GrayImage, right: &GrayImage, config: &StereoMatchConfig) -> Result<DisparityMap> {
    config.validate()?;
    check_nonempty("left image", left)?;
    check_size("right image", right, "the left image", left.width(), left.height())?;
    let (w, h) = (left.width(), left.height());
    let r = (config.block_size / 2) as usize;
    let mut out = Image::filled(w, h, DisparityMap::INVALID);
    if w < 2 * r + 2 || h < 2 * r + 1 {
        return Ok(DisparityMap { disparity: out });
    }
    let filtered;
    let (l, rr) = match config.prefilter {
        Prefilter::None => (left, right),
        Prefilter::XSobel { cap } => {
            filtered = (xsobel(left, cap), xsobel(right, cap));
            (&filtered.0, &filtered.1)
        }
    };
    let dd = config.num_disparities as usize;
    let guards: Vec<i16> =
        (0..dd * dd).map(|k| if (k % dd).abs_diff(k / dd) <= 1 { i16::MAX } else { i16::MIN }).collect();
    let rows: Vec<usize> = (r..h - r).collect();
    let band = if config.parallel { (rows.len() / (4 * rayon::current_num_threads().max(1))).max(16) } else { rows.len() };
    let ctx = Ctx { l, r: rr, cfg: config, radius: r, d_count: dd, lanes: (0..256).collect(), guards };
    let bands: Vec<&[usize]> = rows.chunks(band).collect();
    let results: Vec<Vec<f32>> = if config.parallel {
        bands.par_iter().map(|b| ctx.band(b[0], b[b.len() - 1] + 1)).collect()
    } else {
        bands.iter().map(|b| ctx.band(b[0], b[b.len() - 1] + 1)).collect()
    };
    for (b, res) in bands.iter().zip(results) {
        for (i, &y) in b.iter().enumerate() {
            out.row_mut(y).copy_from_slice(&res[i * w..(i + 1) * w]);
        }
    }
    Ok(DisparityMap { disparity: out })
}

/// The horizontal Sobel response clipped to `±cap`, shifted to `0..=2·cap`.
pub fn xsobel(image: &GrayImage, cap: u8) -> GrayImage {
    let (w, h) = (image.width() as isize, image.height() as isize);
    let at = |x: isize, y: isize| i32::from(*image.get(x.clamp(0, w - 1) as usize, y.clamp(0, h - 1) as usize));
    let c = i32::from(cap);
    GrayImage::from_fn(image.width(), image.height(), |x, y| {
        let (x, y) = (x as isize, y as isize);
        let g = (at(x + 1, y - 1) - at(x - 1, y - 1)) + 2 * (at(x + 1, y) - at(x - 1, y)) + (at(x + 1, y + 1) - at(x - 1, y + 1));
        (g.clamp(-c, c) + c) as u8
    })
}

struct Ctx<'a> {
    l: &'a GrayImage,
    r: &'a GrayImage,
    cfg: &'a StereoMatchConfig,
    radius: usize,
    d_count: usize,
    /// `0, 1, …, 255`: the disparity index of each lane.
    lanes: Vec<i16>,
    /// Row `d` (of `D` lanes): `i16::MAX` at lanes `d − 1, d, d + 1`, `i16::MIN` elsewhere.
    guards: Vec<i16>,
}

impl Ctx<'_> {
    /// Fills `rev[k] = right[y][w − 1 − k]`, replicated past the left border, so that
    /// `right[x − dmin − d]` is `rev[w − 1 − x + dmin + d]`, contiguous in d.
    fn reversed_right_row(&self, y: usize, rev: &mut [u8]) {
        let w = self.l.width();
        let right = self.r.row(y);
        for (k, v) in rev.iter_mut().enumerate() {
            *v = if k < w { right[w - 1 - k] } else { right[0] };
        }
    }

    /// Adds the absolute differences of image row `y` to the column sums `col[x·D + d]`.
    fn add_row(&self, y: usize, col: &mut [u16], rev: &mut [u8]) {
        let w = self.l.width();
        let dd = self.d_count;
        let dmin = self.cfg.min_disparity as usize;
        self.reversed_right_row(y, rev);
        for (x, (&lv, c)) in self.l.row(y).iter().zip(col.chunks_exact_mut(dd)).enumerate() {
            let base = w - 1 - x + dmin;
            for (ci, &rv) in c.iter_mut().zip(&rev[base..base + dd]) {
                *ci = ci.wrapping_add(u16::from(lv.saturating_sub(rv) | rv.saturating_sub(lv)));
            }
        }
    }

    /// Moves the column sums down one row: adds row `y_in`, subtracts row `y_out`.
    fn slide_rows(&self, y_in: usize, y_out: usize, col: &mut [u16], rev_in: &mut [u8], rev_out: &mut [u8]) {
        let w = self.l.width();
        let dd = self.d_count;
        let dmin = self.cfg.min_disparity as usize;
        self.reversed_right_row(y_in, rev_in);
        self.reversed_right_row(y_out, rev_out);
        let (l_in, l_out) = (self.l.row(y_in), self.l.row(y_out));
        for (x, c) in col.chunks_exact_mut(dd).enumerate() {
            let base = w - 1 - x + dmin;
            let (a, b) = (l_in[x], l_out[x]);
            let (ri, ro) = (&rev_in[base..base + dd], &rev_out[base..base + dd]);
            for ((ci, &p), &q) in c.iter_mut().zip(ri).zip(ro) {
                let add = u16::from(a.saturating_sub(p) | p.saturating_sub(a));
                let sub = u16::from(b.saturating_sub(q) | q.saturating_sub(b));
                *ci = ci.wrapping_add(add).wrapping_sub(sub);
            }
        }
    }

    /// Disparities of rows `y0..y1` (all inside `[r, h − r)`), row-major.
    fn band(&self, y0: usize, y1: usize) -> Vec<f32> {
        let w = self.l.width();
        let dd = self.d_count;
        let r = self.radius;
        let dmin = self.cfg.min_disparity as usize;
        let mut col = vec![0u16; w * dd];
        let mut rev = vec![0u8; w + dmin + dd];
        let mut rev_out = vec![0u8; w + dmin + dd];
        let mut scratch = RowScratch {
            sum: vec![0i16; dd],
            rmin: vec![i16::MAX; w + dmin + dd],
            rarg: vec![-1i16; w + dmin + dd],
            best_d: vec![-1i16; w],
            frac: vec![0f32; w],
            c_minus: vec![0f32; w],
            c_best: vec![0f32; w],
            c_plus: vec![0f32; w],
        };
        let mut out = vec![DisparityMap::INVALID; (y1 - y0) * w];
        for yy in y0 - r..=y0 + r {
            self.add_row(yy, &mut col, &mut rev);
        }
        for y in y0..y1 {
            if y > y0 {
                self.slide_rows(y + r, y - r - 1, &mut col, &mut rev, &mut rev_out);
            }
            self.row(&col, &mut scratch, &mut out[(y - y0) * w..(y - y0 + 1) * w]);
        }
        out
    }

    /// Window sums, left and right winners and the checks for one row, in one pass over x.
    ///
    /// Window sums are kept **biased** as `i16`: `S − 32768` (exact, since `S ≤ 255·15² =
    /// 57375 < 65536`), so that comparisons and minima are signed 16-bit operations, which
    /// every x86-64 vector unit has (SSE2 lacks unsigned 16-bit min and compare).
    fn row(&self, col: &[u16], scratch: &mut RowScratch, out: &mut [f32]) {
        let w = self.l.width();
        let dd = self.d_count;
        let r = self.radius;
        let dmin = self.cfg.min_disparity as usize;
        let uniq = i32::from(self.cfg.uniqueness_percent.min(1000) as u16);
        let lanes = &self.lanes[..dd];
        let RowScratch { sum, rmin, rarg, best_d, frac, c_minus, c_best, c_plus } = scratch;
        rmin.fill(i16::MAX);
        rarg.fill(-1);
        best_d.fill(-1);
        c_minus.fill(0.0);
        c_best.fill(0.0);
        c_plus.fill(0.0);
        // Window sum at x = r.
        sum.fill(i16::MIN);
        for xc in 0..=2 * r {
            add_u16(sum, &col[xc * dd..(xc + 1) * dd]);
        }
        for x in r..w - r {
            // Searchable disparities: the window at x − dmin − d must start at column ≥ 0.
            let nd = if x < r + dmin { 0 } else { (x - r - dmin + 1).min(dd) };
            let lr = self.cfg.left_right_max_diff.is_some();
            let base = (w - 1 - x + dmin).min(rmin.len() - dd);
            let fused_min = if x > r && nd == dd && lr {
                // The common case in one pass: slide the window sums, update the right-image
                // winners, and take the minimum.
                Some(slide_update_min(
                    sum,
                    &col[(x + r) * dd..(x + r + 1) * dd],
                    &col[(x - r - 1) * dd..(x - r) * dd],
                    &mut rmin[base..base + dd],
                    &mut rarg[base..base + dd],
                    lanes,
                ))
            } else {
                if x > r {
                    slide(sum, &col[(x + r) * dd..(x + r + 1) * dd], &col[(x - r - 1) * dd..(x - r) * dd]);
                }
                None
            };
            if nd == 0 {
                continue;
            }
            let s = &sum[..nd];
            // Right-image winners: right pixel xr = x − dmin − d collects S[x][d]; indexed
            // reversed, k = w − 1 − xr = (w − 1 − x + dmin) + d, contiguous in d.
            if lr && fused_min.is_none() {
                update_min(&mut rmin[base..base + nd], &mut rarg[base..base + nd], s, &lanes[..nd]);
            }
            // Left winner.
            let (best_b, d) = match fused_min {
                Some(m) => (m, first_index_of(s, m)),
                None => argmin(s),
            };
            let (cm_b, cp_b) = (if d > 0 { s[d - 1] } else { i16::MAX }, s.get(d + 1).copied().unwrap_or(i16::MAX));
            if uniq > 0 {
                let second_b = min_outside(s, &self.guards[d * dd..d * dd + nd]);
                // With no alternative outside d ± 1 the match cannot be called unique.
                let (best, second) = (i32::from(best_b) + 32768, i32::from(second_b) + 32768);
                if (d < 2 && d + 2 >= nd) || second * 100 <= best * (100 + uniq) {
                    continue;
                }
            }
            // Subpixel refinement needs the neighbours inside the searched range; the
            // arithmetic is done for the whole row at once below.
            let refine = self.cfg.subpixel != Subpixel::Off && d > 0 && d + 1 < nd;
            best_d[x] = d as i16;
            let (cm, cp) = if refine { (f32::from(cm_b), f32::from(cp_b)) } else { (0.0, 0.0) };
            c_minus[x] = cm;
            c_best[x] = if refine { f32::from(best_b) } else { 0.0 };
            c_plus[x] = cp;
        }
        // Subpixel offsets, branch-free over the row (vectorises). Where `refine` was false
        // all three costs are 0, so the offset is 0.
        let parabola = self.cfg.subpixel == Subpixel::Parabola;
        for (((f, &cm), &c0), &cp) in frac.iter_mut().zip(c_minus.iter()).zip(c_best.iter()).zip(c_plus.iter()) {
            let den = if parabola { 2.0 * (cm - 2.0 * c0 + cp) } else { 2.0 * (cm.max(cp) - c0) };
            let off = (cm - cp) / den;
            *f = if den > 0.0 { off.clamp(-0.5, 0.5) } else { 0.0 };
        }
        // Left-right check, now that every right winner is final.
        for x in r + dmin..w - r {
            let d = best_d[x];
            if d < 0 {
                continue;
            }
            if let Some(max_diff) = self.cfg.left_right_max_diff {
                let rd = rarg[w - 1 - x + dmin + d as usize];
                if rd < 0 || (i32::from(rd) - i32::from(d)).unsigned_abs() > max_diff {
                    continue;
                }
            }
            out[x] = (dmin as f32 + f32::from(d)) + frac[x];
        }
    }
}

/// Per-band scratch buffers of [`Ctx::row`].
struct RowScratch {
    sum: Vec<i16>,
    rmin: Vec<i16>,
    rarg: Vec<i16>,
    best_d: Vec<i16>,
    frac: Vec<f32>,
    c_minus: Vec<f32>,
    c_best: Vec<f32>,
    c_plus: Vec<f32>,
}

/// `sum += col` (wrapping).
#[inline(always)]
fn add_u16(sum: &mut [i16], col: &[u16]) {
    for (s, &c) in sum.iter_mut().zip(col) {
        *s = s.wrapping_add(c as i16);
    }
}

/// `sum += add − sub` (wrapping).
#[inline(always)]
fn slide(sum: &mut [i16], add: &[u16], sub: &[u16]) {
    let n = sum.len().min(add.len()).min(sub.len());
    let (sum, add, sub) = (&mut sum[..n], &add[..n], &sub[..n]);
    for j in 0..n {
        sum[j] = sum[j].wrapping_add(add[j] as i16).wrapping_sub(sub[j] as i16);
    }
}

/// The smallest of `s[j]` over `j ∉ {d − 1, d, d + 1}` (`i16::MAX` if none): `guard` is
/// `i16::MAX` on those three lanes and `i16::MIN` elsewhere, so `max(s, guard)` hides them
/// (two vector operations per lane group, no stores).
#[inline(always)]
fn min_outside(s: &[i16], guard: &[i16]) -> i16 {
    s.iter().zip(guard).map(|(&c, &g)| c.max(g)).fold(i16::MAX, i16::min)
}

/// [`slide`], then [`update_min`] with the new sums, returning their minimum: one pass.
#[inline(always)]
fn slide_update_min(sum: &mut [i16], add: &[u16], sub: &[u16], rm: &mut [i16], ra: &mut [i16], lanes: &[i16]) -> i16 {
    let n = sum.len().min(add.len()).min(sub.len()).min(rm.len()).min(ra.len()).min(lanes.len());
    let (sum, add, sub, rm, ra, lanes) = (&mut sum[..n], &add[..n], &sub[..n], &mut rm[..n], &mut ra[..n], &lanes[..n]);
    let mut best = i16::MAX;
    for j in 0..n {
        let c = sum[j].wrapping_add(add[j] as i16).wrapping_sub(sub[j] as i16);
        sum[j] = c;
        best = best.min(c);
        let m = rm[j];
        let mask = c.saturating_sub(m) >> 15;
        rm[j] = c.min(m);
        ra[j] = (lanes[j] & mask) | (ra[j] & !mask);
    }
    best
}

/// The first index of `m` in `s` (0 if absent), searched 16 lanes at a time.
#[inline(always)]
fn first_index_of(s: &[i16], m: i16) -> usize {
    let mut base = 0;
    for chunk in s.chunks(16) {
        if chunk.iter().fold(false, |acc, &c| acc | (c == m)) {
            return base + chunk.iter().position(|&c| c == m).unwrap_or(0);
        }
        base += chunk.len();
    }
    0
}

/// `rm = min(rm, s)` elementwise, and `ra = lanes` where `s` was strictly smaller.
fn update_min(rm: &mut [i16], ra: &mut [i16], s: &[i16], lanes: &[i16]) {
    let n = s.len().min(rm.len()).min(ra.len()).min(lanes.len());
    let (rm, ra, s, lanes) = (&mut rm[..n], &mut ra[..n], &s[..n], &lanes[..n]);
    for j in 0..n {
        let (c, m) = (s[j], rm[j]);
        // All-ones where c < m: the sign of the saturating difference (SSE2 psubsw, psraw).
        let mask = c.saturating_sub(m) >> 15;
        rm[j] = c.min(m);
        ra[j] = (lanes[j] & mask) | (ra[j] & !mask);
    }
}

/// The smallest cost and its first index; vectorised min, then a chunked search.
#[inline]
fn argmin(s: &[i16]) -> (i16, usize) {
    let m = s.iter().copied().fold(i16::MAX, i16::min);
    let mut base = 0;
    for chunk in s.chunks(16) {
        if chunk.iter().fold(false, |acc, &c| acc | (c == m)) {
            let i = chunk.iter().position(|&c| c == m).unwrap_or(0);
            return (m, base + i);
        }
        base += chunk.len();
    }
    (m, 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth;

    fn cfg() -> StereoMatchConfig {
        StereoMatchConfig { num_disparities: 32, ..StereoMatchConfig::peer_default() }
    }

    #[test]
    fn random_dots_recover_known_disparities() {
        let (l, r, truth) = synth::random_dot_pair(160, 120, [50, 110, 30, 90], 8.0, 20.0, 3, 1.0);
        let map = block_match(&l, &r, &cfg()).expect("match");
        let s = score(&map, &truth).expect("score");
        assert!(s.density > 0.8, "{s:?}");
        assert!(s.bad1 < 0.02, "{s:?}");
        // The foreground square's centre is at 20 px to subpixel accuracy.
        let d = map.get(80, 60).expect("valid");
        assert!((d - 20.0).abs() < 0.2, "d = {d}");
    }

    #[test]
    fn subpixel_disparity_is_recovered() {
        let (l, r, truth) = synth::random_dot_pair(160, 100, [40, 120, 20, 80], 10.0, 17.4, 5, 0.5);
        let map = block_match(&l, &r, &cfg()).expect("match");
        let mut errs = Vec::new();
        for y in 30..70 {
            for x in 55..110 {
                if let Some(d) = map.get(x, y) {
                    errs.push((d - *truth.get(x, y)).abs());
                }
            }
        }
        let mean = errs.iter().sum::<f32>() / errs.len() as f32;
        assert!(errs.len() > 1500 && mean < 0.15, "n {} mean {mean}", errs.len());
    }

    #[test]
    fn parallel_equals_serial_and_prefilter_works() {
        let (l, r, truth) = synth::random_dot_pair(200, 150, [60, 140, 40, 110], 6.0, 15.0, 9, 1.0);
        let par = block_match(&l, &r, &cfg()).expect("match");
        let ser = block_match(&l, &r, &StereoMatchConfig { parallel: false, ..cfg() }).expect("match");
        assert!(par.disparity.as_slice().iter().zip(ser.disparity.as_slice()).all(|(a, b)| a.to_bits() == b.to_bits()));
        // A brightness offset in one camera: raw SAD suffers, the x-Sobel prefilter does not.
        let brighter = r.map(|&v| v.saturating_add(25));
        let sob = StereoMatchConfig { prefilter: Prefilter::XSobel { cap: 31 }, ..cfg() };
        let s = score(&block_match(&l, &brighter, &sob).expect("match"), &truth).expect("score");
        assert!(s.density > 0.75 && s.bad1 < 0.03, "{s:?}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let a = GrayImage::filled(64, 48, 0);
        let b = GrayImage::filled(63, 48, 0);
        assert!(matches!(block_match(&a, &b, &cfg()), Err(VisionError::SizeMismatch { .. })));
        let bad = StereoMatchConfig { num_disparities: 40, ..cfg() };
        assert!(matches!(block_match(&a, &a, &bad), Err(VisionError::Config { field: "num_disparities", .. })));
        let bad = StereoMatchConfig { block_size: 8, ..cfg() };
        assert!(matches!(block_match(&a, &a, &bad), Err(VisionError::Config { field: "block_size", .. })));
        let empty = GrayImage::from_vec(0, 0, vec![]).expect("empty");
        assert!(matches!(block_match(&empty, &empty, &cfg()), Err(VisionError::EmptyImage { .. })));
        // A uniform pair has no texture: nothing survives the uniqueness test.
        let flat = block_match(&a, &a, &cfg()).expect("match");
        assert_eq!(flat.density(), 0.0);
    }

    #[test]
    fn depth_range_config_covers_the_range() {
        let cal = StereoCalibration { intrinsics: ct_types::CameraIntrinsics::ideal(640, 480, 513.5), baseline_m: 0.12 };
        let c = StereoMatchConfig::for_depth_range(&cal, 0.6, 1.2);
        let fb = cal.focal_baseline_px_m();
        assert!(f64::from(c.min_disparity) <= fb / 1.2);
        assert!(f64::from(c.min_disparity + c.num_disparities) >= fb / 0.6);
        assert_eq!(c.num_disparities % 16, 0);
    }
}
