//! Hysteresis thresholds chosen to minimise the incidence of short edge segments, and the
//! hysteresis itself.
//!
//! **Scheme.** Noise makes zero crossings everywhere, with small gradients; true edges are
//! long chains of zero crossings with larger ones. Over a ladder of high thresholds
//! `t_j = t_0·2^(−j/4)` (quarter-octave steps down from `t_0 = 181` grey levels per pixel,
//! above any gradient of an 8-bit image; levels above the strongest edge are empty), with
//! the
//! low threshold a fixed number of steps below (`low_ratio`, default ½), the edges that
//! hysteresis keeps are measured: how many of their pixels lie in segments (8-connected
//! components) shorter than `min_segment_px`. Going down the ladder adds the weaker parts
//! of true contours (long segments, or pixels joining existing ones) until the thresholds
//! reach the noise, where the kept set suddenly fills with short fragments. The scheme
//! keeps the lowest level at which short segments still make up at most
//! `max_short_fraction` of the kept pixels, scanning down from the top and stopping at
//! the first level past the noise onset (the first level that breaks the bound once at
//! least one level has met it).
//!
//! **Long weak segments.** A component of weak pixels (between the two thresholds) with no
//! strong pixel is kept when it has at least `long_segment_px` pixels: noise does not make
//! long chains above the low threshold at the chosen level (that is what the scheme
//! checks), so such a chain is a real but faint boundary — for example between two faces
//! of one white part, or along the stripes, where the stripe removal spreads an edge
//! over a period.
//!
//! **Cost.** One sweep over the candidates in decreasing gradient order with a union-find
//! (union by size, path halving) gives the statistics of every level at once: adding a
//! pixel merges its components, and lowering the high threshold marks the components it
//! reaches as kept; the totals of kept and of short kept pixels are updated on each event.

/// Ladder steps per octave.
pub(crate) const STEPS_PER_OCTAVE: f64 = 4.0;
/// Steps of the ladder: 10 octaves down from `t_0 = 2^7.5 = 181`, which is above the
/// largest gradient of an 8-bit image (`½·255·√2 = 180.3` grey levels per pixel), to
/// 0.18, below the quantisation noise of the smoothed image.
pub(crate) const LEVELS: usize = 40;
/// `4·log2 t_0`.
const TOP: i32 = 30;
/// Marks a pixel that is not a candidate (or is below the ladder).
pub(crate) const NONE: u8 = u8::MAX;

/// What the edges kept at one level of the ladder look like.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelStats {
    /// High threshold of the level (gradient units: grey levels per pixel).
    pub high: f64,
    /// Low threshold.
    pub low: f64,
    /// Edge pixels hysteresis keeps.
    pub kept_px: usize,
    /// Of those, pixels in segments shorter than the minimum segment length.
    pub short_px: usize,
    /// Segments kept.
    pub segments: usize,
    /// Of those, short segments.
    pub short_segments: usize,
}

/// Mantissa bits of `2^(q/4)`, `q = 1, 2, 3`.
const QUARTER_MANTISSAS: [u32; 3] = [0x0018_37f0, 0x0035_04f3, 0x0057_44fd];

/// `floor(4·log2 g)` for a finite `g > 0`, from the bits of `g` (exponent and mantissa
/// against the quarter-octave mantissas; no division, no logarithm).
#[inline]
fn quarter_log2(g: f32) -> i32 {
    let bits = g.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    let m = bits & 0x7f_ffff;
    4 * e
        + i32::from(m >= QUARTER_MANTISSAS[0])
        + i32::from(m >= QUARTER_MANTISSAS[1])
        + i32::from(m >= QUARTER_MANTISSAS[2])
}

/// The threshold ladder: `t_j = 2^((TOP − j)/4)`, fixed in absolute gradient units, so the
/// level of a gradient is the integer `TOP − floor(4·log2 g)` and can be computed while
/// the gradients are (no pass to find the strongest one first).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Ladder;

impl Ladder {
    /// Level of gradient `g`: the smallest `j` with `g ≥ t_j`, or [`NONE`] (no candidate,
    /// `g = 0`, or below the ladder). Branch-free: most pixels are noise, and a branch on
    /// them mispredicts.
    #[inline]
    pub fn level_of(g: f32) -> u8 {
        // g = 0 has an exponent of −127 and lands far below the ladder.
        let j = TOP - quarter_log2(g);
        let on = (g > 0.0) & g.is_finite() & (j < LEVELS as i32);
        if on { j.max(0) as u8 } else { NONE }
    }

    /// Threshold of level `j`.
    pub fn threshold(j: f64) -> f64 {
        ((f64::from(TOP) - j) / STEPS_PER_OCTAVE).exp2()
    }
}

/// Offsets of the eight neighbours (the caller's one-pixel border of [`NONE`] keeps them
/// inside the image).
fn neighbours(w: usize) -> [isize; 8] {
    let w = w as isize;
    [-w - 1, -w, -w + 1, -1, 1, w - 1, w, w + 1]
}

/// The candidates by level, each level's pixels in raster order.
#[derive(Default)]
pub(crate) struct Candidates {
    /// Level per pixel ([`NONE`] where none).
    pub level: Vec<u8>,
    /// Pixel indices of each level.
    pub by_level: Vec<Vec<u32>>,
}

impl Candidates {
    /// Rebuilds the buckets from `self.level` (reusing their storage). Most pixels are no
    /// candidate, so eight at a time are skipped when all are [`NONE`].
    pub fn bucket(&mut self) {
        self.by_level.resize_with(LEVELS, Vec::new);
        for b in &mut self.by_level {
            b.clear();
        }
        let chunks = self.level.chunks_exact(8);
        let tail = chunks.remainder().len();
        for (c, chunk) in chunks.enumerate() {
            let mut word = [0u8; 8];
            word.copy_from_slice(chunk);
            if u64::from_le_bytes(word) == u64::MAX {
                continue;
            }
            for (k, &l) in chunk.iter().enumerate() {
                if l != NONE {
                    self.by_level[l as usize].push((c * 8 + k) as u32);
                }
            }
        }
        let n = self.level.len();
        for i in n - tail..n {
            let l = self.level[i];
            if l != NONE {
                self.by_level[l as usize].push(i as u32);
            }
        }
    }

    #[cfg(test)]
    pub fn of(level: Vec<u8>) -> Self {
        let mut c = Self {
            level,
            by_level: Vec::new(),
        };
        c.bucket();
        c
    }
}

/// Union-find over pixels (reused between calls).
#[derive(Default)]
pub(crate) struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
    kept: Vec<bool>,
}

impl UnionFind {
    fn find(&mut self, mut p: usize) -> usize {
        while self.parent[p] as usize != p {
            let gp = self.parent[self.parent[p] as usize];
            self.parent[p] = gp;
            p = gp as usize;
        }
        p
    }
}

/// Running totals over the kept components.
#[derive(Default)]
struct Totals {
    kept_px: usize,
    short_px: usize,
    segments: usize,
    short_segments: usize,
}

impl Totals {
    fn add(&mut self, size: u32, min_len: u32) {
        self.kept_px += size as usize;
        self.segments += 1;
        if size < min_len {
            self.short_px += size as usize;
            self.short_segments += 1;
        }
    }

    fn remove(&mut self, size: u32, min_len: u32) {
        self.kept_px -= size as usize;
        self.segments -= 1;
        if size < min_len {
            self.short_px -= size as usize;
            self.short_segments -= 1;
        }
    }
}

/// Whether level statistics meet the short-segment bound.
fn meets(s: &LevelStats, max_short_fraction: f64) -> bool {
    s.kept_px > 0 && (s.short_px as f64) <= max_short_fraction * s.kept_px as f64
}

/// Statistics of the ladder levels `j` (high `t_j`, low `t_{j+k}`) for `c` (`w` wide, no
/// candidate on the one-pixel border). With `stop = Some(ε)` the sweep ends at the first
/// level that breaks the bound `ε` after one has met it (the scheme's choice is then the
/// level before the last).
pub(crate) fn ladder(
    c: &Candidates,
    uf: &mut UnionFind,
    w: usize,
    k: usize,
    min_len: usize,
    long: Option<usize>,
    stop: Option<f64>,
) -> Vec<LevelStats> {
    let long = long.map_or(u32::MAX, |l| l as u32);
    let n = c.level.len();
    // Every pixel's union-find entry is set when its level is added; a neighbour is
    // present when its level has been added (`≤ added`), so nothing needs clearing.
    uf.parent.resize(n, 0);
    uf.size.resize(n, 0);
    uf.kept.resize(n, false);
    let mut totals = Totals::default();
    let nb = neighbours(w);
    let min_len = min_len as u32;
    let mut stats = Vec::new();
    let add_level = |l: usize, uf: &mut UnionFind, totals: &mut Totals| {
        for &p in &c.by_level[l] {
            let p = p as usize;
            uf.parent[p] = p as u32;
            uf.size[p] = 1;
            uf.kept[p] = false;
        }
        for &p in &c.by_level[l] {
            let p = p as usize;
            for &d in &nb {
                let q = (p as isize + d) as usize;
                if c.level[q] as usize > l {
                    continue;
                }
                let (rp, rq) = (uf.find(p), uf.find(q));
                if rp == rq {
                    continue;
                }
                let (big, small) = if uf.size[rp] >= uf.size[rq] {
                    (rp, rq)
                } else {
                    (rq, rp)
                };
                let kept = uf.kept[big] || uf.kept[small] || uf.size[big] + uf.size[small] >= long;
                if uf.kept[big] {
                    totals.remove(uf.size[big], min_len);
                }
                if uf.kept[small] {
                    totals.remove(uf.size[small], min_len);
                }
                uf.parent[small] = big as u32;
                uf.size[big] += uf.size[small];
                uf.kept[big] = kept;
                if kept {
                    totals.add(uf.size[big], min_len);
                }
            }
        }
    };
    for l in 0..=k.min(LEVELS - 1) {
        add_level(l, uf, &mut totals);
    }
    let mut met = false;
    for j in 0..LEVELS - k {
        if j > 0 {
            add_level(j + k, uf, &mut totals);
        }
        for &p in &c.by_level[j] {
            let r = uf.find(p as usize);
            if !uf.kept[r] {
                uf.kept[r] = true;
                totals.add(uf.size[r], min_len);
            }
        }
        let s = LevelStats {
            high: Ladder::threshold(j as f64),
            low: Ladder::threshold((j + k) as f64),
            kept_px: totals.kept_px,
            short_px: totals.short_px,
            segments: totals.segments,
            short_segments: totals.short_segments,
        };
        stats.push(s);
        if let Some(eps) = stop {
            if meets(&s, eps) {
                met = true;
            } else if met {
                break;
            }
        }
    }
    stats
}

/// The level the scheme keeps (see the module doc), or `None` if no level meets the bound.
pub(crate) fn choose(stats: &[LevelStats], max_short_fraction: f64) -> Option<usize> {
    let mut best = None;
    for (j, s) in stats.iter().enumerate() {
        if meets(s, max_short_fraction) {
            best = Some(j);
        } else if best.is_some() {
            break;
        }
    }
    best
}

/// Hysteresis: the candidates with level `≤ low` that are 8-connected through such
/// candidates to one with level `≤ high` — or, with `long = Some(n)`, that form a
/// component of at least `n` pixels — into `edge`, and its pixels (raster order) into
/// `pixels`.
pub(crate) fn hysteresis(
    c: &Candidates,
    w: usize,
    high: u8,
    low: u8,
    long: Option<usize>,
    edge: &mut Vec<bool>,
    pixels: &mut Vec<u32>,
) {
    edge.clear();
    edge.resize(c.level.len(), false);
    pixels.clear();
    let nb = neighbours(w);
    let mut stack: Vec<usize> = Vec::new();
    for l in 0..=usize::from(high).min(LEVELS - 1) {
        for &seed in &c.by_level[l] {
            let seed = seed as usize;
            if edge[seed] {
                continue;
            }
            edge[seed] = true;
            pixels.push(seed as u32);
            stack.push(seed);
            while let Some(p) = stack.pop() {
                for &d in &nb {
                    let q = (p as isize + d) as usize;
                    if !edge[q] && c.level[q] <= low {
                        edge[q] = true;
                        pixels.push(q as u32);
                        stack.push(q);
                    }
                }
            }
        }
    }
    if let Some(long) = long {
        // Weak components without a strong pixel: kept if long enough.
        let mut seen = vec![false; c.level.len()];
        let mut component = Vec::new();
        for l in usize::from(high) + 1..=usize::from(low).min(LEVELS - 1) {
            for &seed in &c.by_level[l] {
                let seed = seed as usize;
                if edge[seed] || seen[seed] {
                    continue;
                }
                seen[seed] = true;
                component.clear();
                stack.push(seed);
                while let Some(p) = stack.pop() {
                    component.push(p);
                    for &d in &nb {
                        let q = (p as isize + d) as usize;
                        if !seen[q] && !edge[q] && c.level[q] <= low {
                            seen[q] = true;
                            stack.push(q);
                        }
                    }
                }
                if component.len() >= long {
                    for &p in &component {
                        edge[p] = true;
                        pixels.push(p as u32);
                    }
                }
            }
        }
    }
    pixels.sort_unstable();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w × h` level image with a one-pixel border of NONE.
    fn image(rows: &[&str]) -> (Vec<u8>, usize) {
        let w = rows[0].len() + 2;
        let mut v = vec![NONE; w];
        for r in rows {
            v.push(NONE);
            v.extend(r.bytes().map(|c| if c == b'.' { NONE } else { c - b'0' }));
            v.push(NONE);
        }
        v.extend(std::iter::repeat_n(NONE, w));
        (v, w)
    }

    #[test]
    fn levels_follow_quarter_octaves() {
        assert_eq!(Ladder::threshold(0.0), 2f64.powf(7.5));
        assert_eq!(Ladder::level_of(200.0), 0);
        // 100 lies between t_3 = 2^6.75 = 107.6 and t_4 = 2^6.5 = 90.5.
        assert_eq!(Ladder::level_of(100.0), 4);
        assert_eq!(Ladder::level_of(50.0), 8);
        assert_eq!(Ladder::level_of(64.0), 6, "exactly on t_6 = 64");
        assert_eq!(Ladder::level_of(0.0), NONE);
        assert_eq!(Ladder::level_of(f32::NAN), NONE);
        assert_eq!(Ladder::level_of(0.1), NONE, "below the ladder");
        for j in 0..LEVELS {
            let t = Ladder::threshold(j as f64) as f32;
            assert_eq!(Ladder::level_of(t * 1.001), j as u8, "just above t_{j}");
            if j + 1 < LEVELS {
                assert_eq!(
                    Ladder::level_of(t * 0.999),
                    (j + 1) as u8,
                    "just below t_{j}"
                );
            }
        }
    }

    #[test]
    fn ladder_counts_kept_and_short_segments_per_level() {
        // A long segment of levels 0..3, a weak tail of level 5, a short strong segment, and
        // an isolated weak dot.
        let (lv, w) = image(&[
            "0123555......",
            ".............",
            "..........00.",
            "....7........",
        ]);
        let c = Candidates::of(lv);
        let mut uf = UnionFind::default();
        let stats = ladder(&c, &mut uf, w, 2, 4, None, None);
        // j = 0, low level 2: "012" (3 px, short) and "00" (short): 5 px, all short.
        assert_eq!(
            (stats[0].kept_px, stats[0].short_px, stats[0].segments),
            (5, 5, 2)
        );
        // j = 1, low 3: "0123" (4 px, not short) and "00".
        assert_eq!((stats[1].kept_px, stats[1].short_px), (6, 2));
        // j = 3, low 5: the tail joins: 7 + 2 px.
        assert_eq!(
            (stats[3].kept_px, stats[3].short_px, stats[3].short_segments),
            (9, 2, 1)
        );
        // j = 5, low 7: the dot has level 7 but reaches no strong pixel until j = 7.
        assert_eq!(stats[5].kept_px, 9);
        assert_eq!((stats[7].kept_px, stats[7].segments), (10, 3));
        // Hysteresis at j = 3 gives the same pixels.
        let (mut edge, mut pixels) = (Vec::new(), Vec::new());
        hysteresis(&c, w, 3, 5, None, &mut edge, &mut pixels);
        assert_eq!((edge.iter().filter(|&&e| e).count(), pixels.len()), (9, 9));
        assert!(pixels.windows(2).all(|p| p[0] < p[1]));
        // With ε = 0.25: levels 0–2 break the bound before any met it (5/5, 2/6), 3–6 meet
        // it (2/9), and 7 breaks it again (3/10): the sweep stops there, the choice is 6.
        let stopped = ladder(&c, &mut uf, w, 2, 4, None, Some(0.25));
        assert_eq!(stopped.len(), 8);
        assert_eq!(stopped[..], stats[..8]);
        assert_eq!(choose(&stopped, 0.25), Some(6));
        // Long weak segments count as kept without a strong pixel: with `long = 3` a weak
        // line "555" far from any strong pixel is kept once its level is in (j = 3).
        let (lv2, w2) = image(&["555......", ".........", ".......0."]);
        let c2 = Candidates::of(lv2);
        let with_long = ladder(&c2, &mut uf, w2, 2, 2, Some(3), None);
        assert_eq!((with_long[2].kept_px, with_long[3].kept_px), (1, 4));
        let (mut e2, mut p2) = (Vec::new(), Vec::new());
        hysteresis(&c2, w2, 3, 5, Some(3), &mut e2, &mut p2);
        assert_eq!(p2.len(), 4);
        hysteresis(&c2, w2, 3, 5, None, &mut e2, &mut p2);
        assert_eq!(p2.len(), 1);
    }

    #[test]
    fn chooses_the_lowest_level_before_the_short_segments_take_over() {
        let s = |kept_px, short_px| LevelStats {
            high: 0.0,
            low: 0.0,
            kept_px,
            short_px,
            segments: 0,
            short_segments: 0,
        };
        let stats = [s(10, 10), s(100, 4), s(200, 8), s(300, 40), s(5000, 100)];
        assert_eq!(choose(&stats, 0.05), Some(2));
        assert_eq!(choose(&[s(10, 10)], 0.05), None);
    }
}
