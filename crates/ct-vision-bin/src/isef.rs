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
mod tests {
    use super::*;
    use crate::synth::{Polygon, blur, noisy, polygons};

    /// A square, a triangle and a concave arrow on a darker ground, blurred and noisy; the
    /// true contour pixels (the pixels the polygon boundaries pass within half a pixel of).
    fn scene(noise: f64, seed: u64) -> (GrayImage, Vec<[f64; 2]>) {
        let polys = vec![
            Polygon {
                vertices: vec![[30.0, 30.0], [110.0, 36.0], [104.0, 116.0], [24.0, 110.0]],
                grey: 170.0,
            },
            Polygon {
                vertices: vec![[150.0, 40.0], [230.0, 60.0], [170.0, 130.0]],
                grey: 130.0,
            },
            Polygon {
                vertices: vec![
                    [60.0, 150.0],
                    [140.0, 150.0],
                    [140.0, 130.0],
                    [190.0, 170.0],
                    [140.0, 210.0],
                    [140.0, 190.0],
                    [60.0, 190.0],
                ],
                grey: 200.0,
            },
        ];
        let img = noisy(&blur(&polygons(260, 230, 80.0, &polys), 1.0), noise, seed);
        // Sample the boundaries densely.
        let mut contour = Vec::new();
        for p in &polys {
            let n = p.vertices.len();
            for i in 0..n {
                let (a, b) = (p.vertices[i], p.vertices[(i + 1) % n]);
                let steps = ((b[0] - a[0]).hypot(b[1] - a[1]) * 2.0) as usize;
                for s in 0..steps {
                    let t = s as f64 / steps as f64;
                    contour.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                }
            }
        }
        (img, contour)
    }

    fn edge_pixels(e: &EdgeMap) -> Vec<[f64; 2]> {
        let w = e.edges.width();
        e.edges
            .as_slice()
            .iter()
            .enumerate()
            .filter(|(_, b)| **b)
            .map(|(i, _)| [(i % w) as f64, (i / w) as f64])
            .collect()
    }

    fn nearest(p: [f64; 2], set: &[[f64; 2]]) -> f64 {
        set.iter()
            .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Sizes of the 8-connected edge segments.
    fn segments(e: &EdgeMap) -> Vec<usize> {
        let (w, h) = (e.edges.width(), e.edges.height());
        let mut seen = vec![false; w * h];
        let mut sizes = Vec::new();
        for start in 0..w * h {
            if !e.edges.as_slice()[start] || seen[start] {
                continue;
            }
            seen[start] = true;
            let mut stack = vec![start];
            let mut n = 0;
            while let Some(p) = stack.pop() {
                n += 1;
                let (x, y) = ((p % w) as isize, (p / w) as isize);
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        if let Some(&true) = e.edges.try_get(x + dx, y + dy) {
                            let q = (y + dy) as usize * w + (x + dx) as usize;
                            if !seen[q] {
                                seen[q] = true;
                                stack.push(q);
                            }
                        }
                    }
                }
            }
            sizes.push(n);
        }
        sizes
    }

    struct Quality {
        recall: f64,
        false_px: usize,
        edge_px: usize,
        short: usize,
        short_px: usize,
        segments: usize,
    }

    fn quality(img: &GrayImage, contour: &[[f64; 2]], cfg: &IsefConfig) -> (Quality, IsefResult) {
        let r = isef_detect(img, cfg).expect("edges");
        let e = edge_pixels(&r.edges);
        let recall = contour.iter().filter(|&&c| nearest(c, &e) <= 1.5).count() as f64
            / contour.len() as f64;
        let false_px = e.iter().filter(|&&p| nearest(p, contour) > 2.0).count();
        let seg = segments(&r.edges);
        let short = seg.iter().filter(|&&n| n < 10).count();
        let short_px = seg.iter().filter(|&&n| n < 10).sum();
        (
            Quality {
                recall,
                false_px,
                edge_px: e.len(),
                short,
                short_px,
                segments: seg.len(),
            },
            r,
        )
    }

    #[test]
    fn automatic_thresholds_keep_the_outlines_and_few_short_segments() {
        for (noise, seed) in [(2.0, 3), (4.0, 1)] {
            let (img, contour) = scene(noise, seed);
            let (q, r) = quality(&img, &contour, &IsefConfig::default());
            println!(
                "ISEF noise σ = {noise}: thresholds {:?}, recall {:.3}, {} edge px ({} beyond 2 px of a contour), {} segments ({} shorter than 10 px)",
                r.thresholds, q.recall, q.edge_px, q.false_px, q.segments, q.short
            );
            assert!(q.recall > 0.98, "recall {}", q.recall);
            assert!(
                q.false_px * 50 < q.edge_px,
                "{} false of {}",
                q.false_px,
                q.edge_px
            );
            assert!(q.short <= 4, "{} short segments", q.short);
            // The scheme sits just above the noise: lower thresholds let it in as short
            // segments.
            let (lo, hi) = r.thresholds.expect("thresholds");
            let fixed = |f: f64| IsefConfig {
                thresholds: IsefThresholds::Fixed {
                    low: lo * f,
                    high: hi * f,
                },
                ..IsefConfig::default()
            };
            let (low, _) = quality(&img, &contour, &fixed(0.6));
            println!("  thresholds × 0.6: {} short segments", low.short);
            assert!(
                low.short >= 4 * q.short.max(3),
                "{} short segments at lower thresholds",
                low.short
            );
        }
        // Heavy noise (σ = 8 on a contrast of 50): reported; asserted only that most of the
        // outline is found and that short segments hold at most what the scheme allows (1 %
        // of the edge pixels before thinning; 2 % after it).
        let (img, contour) = scene(8.0, 2);
        let (q, r) = quality(&img, &contour, &IsefConfig::default());
        println!(
            "ISEF noise σ = 8: thresholds {:?}, recall {:.3}, {} short segments of {} ({} of {} px)",
            r.thresholds, q.recall, q.short, q.segments, q.short_px, q.edge_px
        );
        assert!(q.recall > 0.5 && q.short_px * 50 <= q.edge_px);
    }

    #[test]
    fn edges_are_thin() {
        let (img, _) = scene(4.0, 1);
        let e = isef_edges(&img, &IsefConfig::default()).expect("edges");
        let (w, h) = (e.edges.width(), e.edges.height());
        let at = |x: usize, y: usize| *e.edges.get(x, y);
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                assert!(
                    !(at(x, y) && at(x + 1, y) && at(x, y + 1) && at(x + 1, y + 1)),
                    "2×2 block at ({x}, {y})"
                );
                // No staircase corner: a pixel with a right angle of 4-neighbours whose
                // removal would keep the line connected.
                if at(x, y) && x > 0 && y > 0 {
                    let m = thin::mask(e.edges.as_slice(), w, h, x, y);
                    let n = m & 1 != 0 && m & 4 != 0 && m & 2 == 0 && (m as u32).count_ones() == 2;
                    assert!(!n, "staircase corner at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn same_edges_on_one_and_two_threads() {
        let img = crate::synth::peer_like_image(320, 240, 4);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| isef_detect(&img, &IsefConfig::default()).expect("edges"))
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn bad_input_is_an_error() {
        let img = GrayImage::filled(10, 10, 5);
        for scale in [0.0, 1.0, f64::NAN, -0.2] {
            assert!(matches!(
                isef_edges(
                    &img,
                    &IsefConfig {
                        scale,
                        ..IsefConfig::default()
                    }
                ),
                Err(BinVisionError::Config { field: "scale", .. })
            ));
        }
        let bad = IsefConfig {
            thresholds: IsefThresholds::Fixed {
                low: 5.0,
                high: 1.0,
            },
            ..IsefConfig::default()
        };
        assert!(matches!(
            isef_edges(&img, &bad),
            Err(BinVisionError::Config {
                field: "thresholds.high",
                ..
            })
        ));
        assert!(matches!(
            isef_edges(&GrayImage::filled(0, 7, 0), &IsefConfig::default()),
            Err(BinVisionError::EmptyImage { .. })
        ));
        // A flat image has no edges, a tiny one neither.
        assert!(
            !isef_edges(&img, &IsefConfig::default())
                .expect("flat")
                .edges
                .as_slice()
                .contains(&true)
        );
        assert!(
            !isef_edges(&GrayImage::filled(2, 2, 9), &IsefConfig::default())
                .expect("tiny")
                .edges
                .as_slice()
                .contains(&true)
        );
    }
}
