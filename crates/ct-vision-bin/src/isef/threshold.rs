//! Hysteresis thresholds chosen to minimise the incidence of short edge segments, and the
//! hysteresis itself.
//!
//! **Scheme.** Noise makes zero crossings everywhere, with small gradients; true edges are
//! long chains of zero crossings with larger ones. Over a ladder of high thresholds
//! `t_j = g_max·2^(−j/4)` (quarter-octave steps from the strongest candidate down), with the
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
//! **Cost.** One sweep over the candidates in decreasing gradient order with a union-find
//! (union by size, path halving) gives the statistics of every level at once: adding a
//! pixel merges its components, and lowering the high threshold marks the components it
//! reaches as kept; the totals of kept and of short kept pixels are updated on each event.

/// Ladder steps per octave.
pub(crate) const STEPS_PER_OCTAVE: f64 = 4.0;
/// Steps of the ladder.
pub(crate) const LEVELS: usize = 40;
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

/// Ladder level of a gradient `g` (the smallest `j` with `g ≥ t_j`), or [`NONE`].
#[inline]
pub(crate) fn level_of(g: f32, g_max: f32) -> u8 {
    if !(g > 0.0) || g_max <= 0.0 {
        return NONE;
    }
    let j = ((f64::from(g_max) / f64::from(g)).log2() * STEPS_PER_OCTAVE).ceil();
    // Rounding may put g exactly at a level boundary one step low; clamp to the ladder.
    if j < 0.0 { 0 } else if j >= LEVELS as f64 { NONE } else { j as u8 }
}

/// Threshold of ladder level `j`.
pub(crate) fn threshold(g_max: f32, j: f64) -> f64 {
    f64::from(g_max) * (-j / STEPS_PER_OCTAVE).exp2()
}

/// Offsets of the eight neighbours (the caller's one-pixel border of [`NONE`] keeps them
/// inside the image).
fn neighbours(w: usize) -> [isize; 8] {
    let w = w as isize;
    [-w - 1, -w, -w + 1, -1, 1, w - 1, w, w + 1]
}

struct UnionFind {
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
    fn add(&mut self, size: u32, min_len: u32, sign: isize) {
        let s = size as usize;
        let short = size < min_len;
        let apply = |v: &mut usize, d: usize| {
            if sign > 0 { *v += d } else { *v -= d }
        };
        apply(&mut self.kept_px, s);
        apply(&mut self.segments, 1);
        if short {
            apply(&mut self.short_px, s);
            apply(&mut self.short_segments, 1);
        }
    }
}

/// Statistics of every ladder level `j` (high `t_j`, low `t_{j+k}`) for the candidates of
/// `level` (`w × h`, [`NONE`] on the one-pixel border).
pub(crate) fn ladder(level: &[u8], w: usize, g_max: f32, k: usize, min_len: usize) -> Vec<LevelStats> {
    // Candidates by level.
    let mut by_level: Vec<Vec<u32>> = vec![Vec::new(); LEVELS];
    for (i, &l) in level.iter().enumerate() {
        if l != NONE {
            by_level[l as usize].push(i as u32);
        }
    }
    let n = level.len();
    let mut uf = UnionFind { parent: vec![0; n], size: vec![0; n], kept: vec![false; n] };
    let mut present = vec![false; n];
    let mut totals = Totals::default();
    let nb = neighbours(w);
    let min_len = min_len as u32;
    let mut stats = Vec::new();
    let add = |p: usize, uf: &mut UnionFind, present: &mut Vec<bool>, totals: &mut Totals| {
        present[p] = true;
        uf.parent[p] = p as u32;
        uf.size[p] = 1;
        uf.kept[p] = false;
        for &d in &nb {
            let q = (p as isize + d) as usize;
            if !present[q] {
                continue;
            }
            let (rp, rq) = (uf.find(p), uf.find(q));
            if rp == rq {
                continue;
            }
            let (big, small) = if uf.size[rp] >= uf.size[rq] { (rp, rq) } else { (rq, rp) };
            let kept = uf.kept[big] || uf.kept[small];
            if uf.kept[big] {
                totals.add(uf.size[big], min_len, -1);
            }
            if uf.kept[small] {
                totals.add(uf.size[small], min_len, -1);
            }
            uf.parent[small] = big as u32;
            uf.size[big] += uf.size[small];
            uf.kept[big] = kept;
            if kept {
                totals.add(uf.size[big], min_len, 1);
            }
        }
    };
    for l in 0..=k.min(LEVELS - 1) {
        for &p in &by_level[l] {
            add(p as usize, &mut uf, &mut present, &mut totals);
        }
    }
    for j in 0..LEVELS - k {
        if j > 0 && j + k < LEVELS {
            for &p in &by_level[j + k] {
                add(p as usize, &mut uf, &mut present, &mut totals);
            }
        }
        for &p in &by_level[j] {
            let r = uf.find(p as usize);
            if !uf.kept[r] {
                uf.kept[r] = true;
                totals.add(uf.size[r], min_len, 1);
            }
        }
        stats.push(LevelStats {
            high: threshold(g_max, j as f64),
            low: threshold(g_max, (j + k) as f64),
            kept_px: totals.kept_px,
            short_px: totals.short_px,
            segments: totals.segments,
            short_segments: totals.short_segments,
        });
    }
    stats
}

/// The level the scheme keeps (see the module doc), or `None` if no level meets the bound.
pub(crate) fn choose(stats: &[LevelStats], max_short_fraction: f64) -> Option<usize> {
    let mut best = None;
    for (j, s) in stats.iter().enumerate() {
        let ok = s.kept_px > 0 && (s.short_px as f64) <= max_short_fraction * s.kept_px as f64;
        if ok {
            best = Some(j);
        } else if best.is_some() {
            break;
        }
    }
    best
}

/// Hysteresis: the candidates with level `≤ low` that are 8-connected through such
/// candidates to one with level `≤ high`.
pub(crate) fn hysteresis(level: &[u8], w: usize, high: u8, low: u8) -> Vec<bool> {
    let mut edge = vec![false; level.len()];
    let nb = neighbours(w);
    let mut stack: Vec<usize> = Vec::new();
    for (i, &l) in level.iter().enumerate() {
        if l <= high && !edge[i] {
            edge[i] = true;
            stack.push(i);
            while let Some(p) = stack.pop() {
                for &d in &nb {
                    let q = (p as isize + d) as usize;
                    if !edge[q] && level[q] <= low {
                        edge[q] = true;
                        stack.push(q);
                    }
                }
            }
        }
    }
    edge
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
        assert_eq!(level_of(100.0, 100.0), 0);
        assert_eq!(level_of(50.0, 100.0), 4);
        assert_eq!(level_of(49.0, 100.0), 5);
        assert_eq!(level_of(0.0, 100.0), NONE);
        assert_eq!(level_of(1e-9, 100.0), NONE);
    }

    #[test]
    fn ladder_counts_kept_and_short_segments_per_level() {
        // A long segment of levels 0..3, a weak tail of level 5, a short strong segment, and
        // an isolated weak dot.
        let (lv, w) = image(&["0123555......", ".............", "..........00.", "....7........"]);
        let stats = ladder(&lv, w, 100.0, 2, 4);
        // j = 0, low level 2: "012" (3 px, short) and "00" (short): 5 px, all short.
        assert_eq!((stats[0].kept_px, stats[0].short_px, stats[0].segments), (5, 5, 2));
        // j = 1, low 3: "0123" (4 px, not short) and "00".
        assert_eq!((stats[1].kept_px, stats[1].short_px), (6, 2));
        // j = 3, low 5: the tail joins: 7 + 2 px.
        assert_eq!((stats[3].kept_px, stats[3].short_px, stats[3].short_segments), (9, 2, 1));
        // j = 5, low 7: the dot has level 7 but reaches no strong pixel until j = 7.
        assert_eq!(stats[5].kept_px, 9);
        assert_eq!((stats[7].kept_px, stats[7].segments), (10, 3));
        // Hysteresis at j = 3 gives the same pixels.
        assert_eq!(hysteresis(&lv, w, 3, 5).iter().filter(|&&e| e).count(), 9);
    }

    #[test]
    fn chooses_the_lowest_level_before_the_short_segments_take_over() {
        let s = |kept_px, short_px| LevelStats { high: 0.0, low: 0.0, kept_px, short_px, segments: 0, short_segments: 0 };
        let stats = [s(10, 10), s(100, 4), s(200, 8), s(300, 40), s(5000, 100)];
        assert_eq!(choose(&stats, 0.05), Some(2));
        assert_eq!(choose(&[s(10, 10)], 0.05), None);
    }
}
