//! The Shen–Castan ISEF edge detector (paper §4.1; fact sheet §3d).
//!
//! 1. **Smoothing** with the infinite symmetric exponential filter
//!    `f(x, y) ∝ b^(|x|+|y|)`, separable recursive passes (module `smooth`).
//! 2. **Band-limited Laplacian** `L = smoothed − original`; its **zero crossings** are the
//!    edge candidates: a pixel with `L > 0` that has a 4-neighbour with `L < 0` (the side of
//!    the crossing where the image is darker than its smoothed value, so every crossing is
//!    marked once, on one side).
//! 3. **Gradient magnitude** of the smoothed image at each candidate, by central
//!    differences.
//! 4. **Hysteresis** with thresholds chosen from the image ([`IsefThresholds::Auto`],
//!    scheme in [`threshold`]) or given ([`IsefThresholds::Fixed`]).
//! 5. **Thinning** to one-pixel, 8-connected lines (simple-point removal in raster order,
//!    which keeps every line's connectivity and every closed contour closed).
//!
//! **The scale parameter.** The paper sets "the scale parameter to 0.45" without saying
//! which of the filter's two usual parametrisations it means. This crate reads it as Shen
//! and Castan's own `a0` in `f[n] = a0/(2 − a0)·(1 − a0)^|n|`, the paper's citation
//! (Shen & Castan 1992), so the recursion's pole is `b = 1 − a0 = 0.55` (decay length
//! `1/ln(1/b)` = 1.67 px). The other reading, `b = 0.45` (Parker's smoothing factor, whose
//! customary value is 0.9), is `scale = 0.55` here. Light smoothing suits these images:
//! the segmentation input is already averaged over a stripe period and over two images.

mod smooth;
pub(crate) mod thin;
pub mod threshold;

use ct_types::{GrayImage, Image};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{BinVisionError, check_not_empty};
use crate::{EdgeMap, Result};
pub use threshold::LevelStats;

/// How the hysteresis thresholds are set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum IsefThresholds {
    /// Chosen from the image to minimise short segments (see [`threshold`]).
    Auto {
        /// Low threshold as a fraction of the high one (rounded to the ladder's
        /// quarter-octave steps).
        low_ratio: f64,
        /// Segments shorter than this (pixels) count as short.
        min_segment_px: usize,
        /// Largest fraction of the kept edge pixels that may lie in short segments.
        max_short_fraction: f64,
        /// Weak segments (no pixel above the high threshold) of at least this many pixels
        /// are kept too (see [`threshold`]); `0` keeps only segments with a strong pixel.
        #[serde(default = "d_long")]
        long_segment_px: usize,
    },
    /// Given thresholds on the gradient magnitude (grey levels per pixel).
    Fixed {
        /// Low threshold.
        low: f64,
        /// High threshold.
        high: f64,
    },
}

fn d_long() -> usize {
    40
}

impl Default for IsefThresholds {
    fn default() -> Self {
        IsefThresholds::Auto {
            low_ratio: 0.5,
            min_segment_px: 10,
            max_short_fraction: 0.01,
            long_segment_px: d_long(),
        }
    }
}

/// ISEF settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsefConfig {
    /// The paper's scale parameter (0.45), read as Shen & Castan's `a0`: the recursion's
    /// pole is `b = 1 − scale` (module doc). In `(0, 1)`; larger is less smoothing.
    pub scale: f64,
    /// Hysteresis thresholds.
    #[serde(default)]
    pub thresholds: IsefThresholds,
}

impl Default for IsefConfig {
    fn default() -> Self {
        Self {
            scale: 0.45,
            thresholds: IsefThresholds::default(),
        }
    }
}

fn config_error(
    field: &'static str,
    value: impl ToString,
    expected: &'static str,
) -> BinVisionError {
    BinVisionError::Config {
        field,
        value: value.to_string(),
        expected,
    }
}

impl IsefConfig {
    /// `Err(Config)` naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        if !(self.scale > 0.0 && self.scale < 1.0) {
            return Err(config_error(
                "scale",
                self.scale,
                "a value in (0, 1): the filter's a0",
            ));
        }
        match self.thresholds {
            IsefThresholds::Auto {
                low_ratio,
                min_segment_px,
                max_short_fraction,
                long_segment_px,
            } => {
                if long_segment_px > 0 && long_segment_px <= min_segment_px {
                    return Err(config_error(
                        "thresholds.long_segment_px",
                        long_segment_px,
                        "0 or more than min_segment_px",
                    ));
                }
                if !(low_ratio > 0.0 && low_ratio <= 1.0) {
                    return Err(config_error(
                        "thresholds.low_ratio",
                        low_ratio,
                        "a fraction in (0, 1]",
                    ));
                }
                if min_segment_px == 0 || min_segment_px > 100_000 {
                    return Err(config_error(
                        "thresholds.min_segment_px",
                        min_segment_px,
                        "1 to 100000 px",
                    ));
                }
                if !(0.0..=1.0).contains(&max_short_fraction) {
                    return Err(config_error(
                        "thresholds.max_short_fraction",
                        max_short_fraction,
                        "a fraction in [0, 1]",
                    ));
                }
            }
            IsefThresholds::Fixed { low, high } => {
                if !(low.is_finite() && low >= 0.0) {
                    return Err(config_error(
                        "thresholds.low",
                        low,
                        "a finite gradient >= 0",
                    ));
                }
                if !(high.is_finite() && high >= low) {
                    return Err(config_error(
                        "thresholds.high",
                        high,
                        "a finite gradient >= low",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// What the detector found and how it set its thresholds.
#[derive(Clone, Debug, PartialEq)]
pub struct IsefResult {
    /// The thin edges.
    pub edges: EdgeMap,
    /// The hysteresis thresholds used, `(low, high)`, grey levels per pixel (`None` when
    /// no level of the automatic scheme met its bound, as in an image without edges: then
    /// there are no edges).
    pub thresholds: Option<(f64, f64)>,
    /// The automatic scheme's statistics per ladder level (empty with fixed thresholds).
    pub ladder: Vec<LevelStats>,
}

/// Edges of `image`.
pub fn isef_edges(image: &GrayImage, config: &IsefConfig) -> Result<EdgeMap> {
    Ok(isef_detect(image, config)?.edges)
}

/// Edges of `image` with the thresholds chosen and the automatic scheme's statistics.
pub fn isef_detect(image: &GrayImage, config: &IsefConfig) -> Result<IsefResult> {
    config.validate()?;
    let (w, h) = (image.width(), image.height());
    check_not_empty("isef image", w, h)?;
    if w < 3 || h < 3 {
        return Ok(no_edges(w, h, Vec::new()));
    }
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut scratch) => detect(image, config, &mut scratch),
        // Called again on this thread while it runs (a rayon worker that stole a job):
        // fresh buffers.
        Err(_) => detect(image, config, &mut Scratch::default()),
    })
}

fn no_edges(w: usize, h: usize, ladder: Vec<LevelStats>) -> IsefResult {
    IsefResult {
        edges: EdgeMap {
            edges: Image::filled(w, h, false),
        },
        thresholds: None,
        ladder,
    }
}

/// Buffers reused between calls on a thread (their size is the image's; reusing them
/// spares the allocator and the kernel a few megabytes of fresh pages per call).
#[derive(Default)]
struct Scratch {
    strips: Vec<Vec<f32>>,
    smooth: Vec<f32>,
    candidates: threshold::Candidates,
    union_find: threshold::UnionFind,
    edge: Vec<bool>,
    pixels: Vec<u32>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

fn detect(image: &GrayImage, config: &IsefConfig, sc: &mut Scratch) -> Result<IsefResult> {
    let (w, h) = (image.width(), image.height());
    let x = image.as_slice();
    smooth::isef_2d(
        x,
        w,
        h,
        (1.0 - config.scale) as f32,
        &mut sc.strips,
        &mut sc.smooth,
    );
    let (thresholds, ladder) = match config.thresholds {
        IsefThresholds::Fixed { low, high } => {
            // Levels: 0 = strong, 1 = weak, NONE = below both (branch-free).
            let (low32, high32) = (low as f32, high as f32);
            candidates(x, &sc.smooth, w, h, &mut sc.candidates.level, |g| {
                let weak = (g > 0.0) & (g >= low32);
                let strong = u8::from(g >= high32);
                if weak { 1 - strong } else { threshold::NONE }
            });
            sc.candidates.bucket();
            threshold::hysteresis(&sc.candidates, w, 0, 1, None, &mut sc.edge, &mut sc.pixels);
            (Some((low, high)), Vec::new())
        }
        IsefThresholds::Auto {
            low_ratio,
            min_segment_px,
            max_short_fraction,
            long_segment_px,
        } => {
            let long = (long_segment_px > 0).then_some(long_segment_px);
            let k = ((-low_ratio.log2() * threshold::STEPS_PER_OCTAVE)
                .round()
                .max(0.0) as usize)
                .min(threshold::LEVELS - 1);
            candidates(
                x,
                &sc.smooth,
                w,
                h,
                &mut sc.candidates.level,
                threshold::Ladder::level_of,
            );
            sc.candidates.bucket();
            let ladder = threshold::ladder(
                &sc.candidates,
                &mut sc.union_find,
                w,
                k,
                min_segment_px,
                long,
                Some(max_short_fraction),
            );
            let Some(j) = threshold::choose(&ladder, max_short_fraction) else {
                return Ok(no_edges(w, h, ladder));
            };
            let t = (ladder[j].low, ladder[j].high);
            threshold::hysteresis(
                &sc.candidates,
                w,
                j as u8,
                (j + k) as u8,
                long,
                &mut sc.edge,
                &mut sc.pixels,
            );
            (Some(t), ladder)
        }
    };
    thin::thin(&mut sc.edge, &mut sc.pixels, w, h);
    let edges = Image::from_vec(w, h, sc.edge.clone()).ok_or_else(|| BinVisionError::Config {
        field: "internal",
        value: "edge buffer".into(),
        expected: "w × h",
    })?;
    Ok(IsefResult {
        edges: EdgeMap { edges },
        thresholds,
        ladder,
    })
}

/// The ladder level (`level_of` of the gradient magnitude of `s`) of each zero crossing of
/// `s − x`; [`threshold::NONE`] elsewhere and on the one-pixel border.
fn candidates(
    x: &[u8],
    s: &[f32],
    w: usize,
    h: usize,
    level: &mut Vec<u8>,
    level_of: impl Fn(f32) -> u8 + Sync,
) {
    // Every pixel is written below: no clearing.
    level.resize(w * h, threshold::NONE);
    let lap_row = |yy: usize, out: &mut [f32]| {
        for ((o, &a), &b) in out
            .iter_mut()
            .zip(&s[yy * w..(yy + 1) * w])
            .zip(&x[yy * w..(yy + 1) * w])
        {
            *o = a - f32::from(b);
        }
    };
    level
        .par_chunks_mut(BAND_ROWS * w)
        .enumerate()
        .for_each(|(band, out_band)| {
            // The band's rows of L = s − x, with one row above and below: a ring of three.
            let mut ring = [vec![0f32; w], vec![0f32; w], vec![0f32; w]];
            let mut grad = vec![0f32; w];
            let y0 = band * BAND_ROWS;
            for (r, out) in out_band.chunks_mut(w).enumerate() {
                let y = y0 + r;
                if y == 0 || y + 1 == h {
                    out.fill(threshold::NONE);
                    continue;
                }
                if r == 0 || y == 1 {
                    lap_row(y - 1, &mut ring[(y - 1) % 3]);
                    lap_row(y, &mut ring[y % 3]);
                }
                let (a, rest) = ring.split_at_mut(1);
                let (b, c) = rest.split_at_mut(1);
                let rows: [&mut Vec<f32>; 3] = [&mut a[0], &mut b[0], &mut c[0]];
                lap_row(y + 1, rows[(y + 1) % 3]);
                let (lu, lm, ld) = (&*rows[(y - 1) % 3], &*rows[y % 3], &*rows[(y + 1) % 3]);
                row_candidates(
                    lu,
                    lm,
                    ld,
                    &s[(y - 1) * w..y * w],
                    &s[y * w..(y + 1) * w],
                    &s[(y + 1) * w..(y + 2) * w],
                    &mut grad,
                );
                for (o, &g) in out.iter_mut().zip(&grad) {
                    *o = level_of(g);
                }
            }
        });
}

/// Rows of bands of [`candidates`].
const BAND_ROWS: usize = 16;

/// One row of [`candidates`]: `l*` the Laplacian rows above, at and below, `s*` the
/// smoothed rows.
fn row_candidates(
    lu: &[f32],
    lm: &[f32],
    ld: &[f32],
    su: &[f32],
    sm: &[f32],
    sd: &[f32],
    out: &mut [f32],
) {
    let w = out.len();
    out[0] = 0.0;
    out[w - 1] = 0.0;
    let n = w - 2;
    // Shifted views: centre, west, east, north, south.
    let (l0, lw, le, ln, ls) = (&lm[1..=n], &lm[..n], &lm[2..n + 2], &lu[1..=n], &ld[1..=n]);
    let (s0, sw, se, sn, ss) = (&sm[1..=n], &sm[..n], &sm[2..n + 2], &su[1..=n], &sd[1..=n]);
    let o = &mut out[1..=n];
    for i in 0..n {
        // A crossing to a negative neighbour counts only where the smoothed image rises
        // towards that neighbour: positive `L` is the darker side of a true edge, and the
        // opposite crossings are the Laplacian's "false" zero crossings.
        let c = s0[i];
        let real = ((lw[i] < 0.0) & (sw[i] > c))
            | ((le[i] < 0.0) & (se[i] > c))
            | ((ln[i] < 0.0) & (sn[i] > c))
            | ((ls[i] < 0.0) & (ss[i] > c));
        let gx = se[i] - sw[i];
        let gy = ss[i] - sn[i];
        let g = 0.5 * (gx * gx + gy * gy).sqrt();
        o[i] = if real & (l0[i] > 0.0) { g } else { 0.0 };
    }
}

#[cfg(test)]
mod tests;
