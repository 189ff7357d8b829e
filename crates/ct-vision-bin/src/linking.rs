//! Morphological edge linking (paper §4.1, Fig. 3; after Ghita & Whelan 2002).
//!
//! Each iteration:
//! 1. **Endpoints**: edge pixels whose 3×3 neighbourhood holds one edge run (one 0→1
//!    transition around the ring) of one or two pixels — the end of a thin line.
//! 2. **Direction** of each endpoint: from the pixel `direction_px` steps back along its
//!    line (or the line's far end, if shorter) to the endpoint, pointing out of the line.
//! 3. **Search** of the `window × window` neighbourhood on the side the endpoint points to
//!    (the open half-plane in front of it) for edge pixels `ep`, each costed
//!    `k_d·dist(et, ep) + k_e + k_dir`:
//!    - `k_d` per pixel of Euclidean distance;
//!    - `k_e`, by what `ep` is: `0` for an endpoint (of another segment, or the far end of
//!      the same one: closing a gap end to end is the likeliest fix), `edge_cost` for a
//!      pixel inside another segment (a T-junction), `same_segment_cost` for a pixel
//!      inside the endpoint's own segment (a line curling back); own-segment pixels within
//!      `2·window` steps along the line are never candidates (they would make tiny loops);
//!    - `k_dir = dir_cost·(1 − cos θ)`, `θ` the angle between the endpoint's direction and
//!      `ep − et` (0 straight ahead, `dir_cost` at 90°), plus, for an endpoint `ep`,
//!      `dir_cost·(1 + cos φ)/2`, `φ` the angle between the two endpoints' directions (0
//!      when they face each other).
//!
//!    The cheapest candidate below `max_cost` is joined to the endpoint by a Bresenham
//!    line. Endpoints are taken in raster order; a line drawn counts for the later ones,
//!    and an endpoint that was joined to is not linked again from its own side.
//!
//! Lines are only ever drawn between two existing edge pixels. After the iterations
//! (the paper shows two), the map is thinned again and **unconnected segments are
//! removed**: endpoints are deleted until none is left, which removes open segments,
//! isolated noise and spurs, and keeps closed contours and the lines between them. Pixels
//! within `border_px` of the image edge are kept (a contour cut by the image border is
//! closed by it).

use serde::{Deserialize, Serialize};

use crate::isef::thin;
use crate::{BinVisionError, EdgeMap, Result};

/// Edge-linking settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkConfig {
    /// Side of the search neighbourhood, pixels (11).
    pub window: usize,
    /// Linking iterations (the paper shows two).
    #[serde(default = "d_iterations")]
    pub iterations: usize,
    /// Steps back along the line that fix an endpoint's direction.
    #[serde(default = "d_direction_px")]
    pub direction_px: usize,
    /// `k_d`: cost per pixel of gap length.
    #[serde(default = "d_k_d")]
    pub k_d: f64,
    /// `k_e` of a pixel inside another segment.
    #[serde(default = "d_edge_cost")]
    pub edge_cost: f64,
    /// `k_e` of a pixel inside the endpoint's own segment.
    #[serde(default = "d_same_cost")]
    pub same_segment_cost: f64,
    /// Weight of the direction terms `k_dir`.
    #[serde(default = "d_dir_cost")]
    pub dir_cost: f64,
    /// Candidates costing more are not linked.
    #[serde(default = "d_max_cost")]
    pub max_cost: f64,
    /// Edge pixels this close to the image edge are never removed as unconnected.
    #[serde(default = "d_border_px")]
    pub border_px: usize,
}

fn d_iterations() -> usize {
    2
}
fn d_direction_px() -> usize {
    5
}
fn d_k_d() -> f64 {
    1.0
}
fn d_edge_cost() -> f64 {
    1.5
}
fn d_same_cost() -> f64 {
    3.0
}
fn d_dir_cost() -> f64 {
    4.0
}
fn d_max_cost() -> f64 {
    12.0
}
fn d_border_px() -> usize {
    2
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            window: 11,
            iterations: d_iterations(),
            direction_px: d_direction_px(),
            k_d: d_k_d(),
            edge_cost: d_edge_cost(),
            same_segment_cost: d_same_cost(),
            dir_cost: d_dir_cost(),
            max_cost: d_max_cost(),
            border_px: d_border_px(),
        }
    }
}

/// Ring order: E, NE, N, NW, W, SW, S, SE.
const RING: [(isize, isize); 8] = [
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Whether a neighbour mask (bit k = RING[k]) is the end of a thin line.
fn is_end(m: usize) -> bool {
    let n = (m as u32).count_ones();
    let transitions = (0..8)
        .filter(|&k| (m >> k) & 1 == 0 && (m >> ((k + 1) % 8)) & 1 == 1)
        .count();
    (n == 1 || n == 2) && transitions == 1
}

struct Map {
    w: usize,
    h: usize,
    edge: Vec<bool>,
}

impl Map {
    fn at(&self, x: isize, y: isize) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.w
            && (y as usize) < self.h
            && self.edge[y as usize * self.w + x as usize]
    }

    fn mask(&self, x: usize, y: usize) -> usize {
        let mut m = 0;
        for (k, (dx, dy)) in RING.iter().enumerate() {
            if self.at(x as isize + dx, y as isize + dy) {
                m |= 1 << k;
            }
        }
        m
    }

    fn neighbours(&self, p: usize) -> impl Iterator<Item = usize> + '_ {
        let (x, y) = ((p % self.w) as isize, (p / self.w) as isize);
        RING.iter()
            .filter(move |(dx, dy)| self.at(x + dx, y + dy))
            .map(move |(dx, dy)| (y + dy) as usize * self.w + (x + dx) as usize)
    }

    /// 8-connected segment label per pixel (`u32::MAX` off the edges), labels in raster
    /// order of first pixel.
    fn segments(&self) -> Vec<u32> {
        let mut label = vec![u32::MAX; self.edge.len()];
        let mut next = 0;
        let mut stack = Vec::new();
        for s in 0..self.edge.len() {
            if !self.edge[s] || label[s] != u32::MAX {
                continue;
            }
            label[s] = next;
            stack.push(s);
            while let Some(p) = stack.pop() {
                let (x, y) = ((p % self.w) as isize, (p / self.w) as isize);
                for (dx, dy) in RING {
                    if self.at(x + dx, y + dy) {
                        let q = (y + dy) as usize * self.w + (x + dx) as usize;
                        if label[q] == u32::MAX {
                            label[q] = next;
                            stack.push(q);
                        }
                    }
                }
            }
            next += 1;
        }
        label
    }

    /// Pixels reachable from `p` along the edges within `steps` steps, with their step
    /// count.
    fn near_along(&self, p: usize, steps: usize) -> Vec<(usize, usize)> {
        let mut seen = vec![(p, 0usize)];
        let mut frontier = vec![p];
        for s in 1..=steps {
            let mut next = Vec::new();
            for &f in &frontier {
                for q in self.neighbours(f) {
                    if !seen.iter().any(|&(v, _)| v == q) {
                        seen.push((q, s));
                        next.push(q);
                    }
                }
            }
            if next.is_empty() {
                break;
            }
            frontier = next;
        }
        seen
    }

    /// Direction out of the line at endpoint `p`: from the pixel `steps` back along it.
    fn direction(&self, p: usize, steps: usize) -> Option<[f64; 2]> {
        let (mut prev, mut cur) = (usize::MAX, p);
        for _ in 0..steps {
            let next: Vec<usize> = self
                .neighbours(cur)
                .filter(|&q| q != prev && q != p)
                .collect();
            // Prefer the 4-neighbour when a diagonal one is also adjacent (thin lines step
            // one pixel at a time); stop at junctions.
            let Some(&n) = next.first() else { break };
            if next.len() > 1 && !next.iter().all(|&q| self.adjacent(q, n)) {
                break;
            }
            prev = cur;
            cur = n;
        }
        if cur == p {
            return None;
        }
        let (dx, dy) = (
            (p % self.w) as f64 - (cur % self.w) as f64,
            (p / self.w) as f64 - (cur / self.w) as f64,
        );
        let n = dx.hypot(dy);
        Some([dx / n, dy / n])
    }

    fn adjacent(&self, a: usize, b: usize) -> bool {
        let (ax, ay, bx, by) = (
            (a % self.w) as isize,
            (a / self.w) as isize,
            (b % self.w) as isize,
            (b / self.w) as isize,
        );
        (ax - bx).abs() <= 1 && (ay - by).abs() <= 1
    }

    /// Draws a Bresenham line from `a` to `b` (both included).
    fn line(&mut self, a: usize, b: usize) {
        let (mut x0, mut y0) = ((a % self.w) as isize, (a / self.w) as isize);
        let (x1, y1) = ((b % self.w) as isize, (b / self.w) as isize);
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let mut err = dx + dy;
        loop {
            self.edge[y0 as usize * self.w + x0 as usize] = true;
            if x0 == x1 && y0 == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x0 += sx;
            }
            if e2 <= dx {
                err += dx;
                y0 += sy;
            }
        }
    }
}

/// One linking iteration: returns how many gaps were bridged.
fn link_once(map: &mut Map, config: &LinkConfig) -> usize {
    let (w, h) = (map.w, map.h);
    let label = map.segments();
    let ends: Vec<usize> = (0..w * h)
        .filter(|&p| map.edge[p] && is_end(map.mask(p % w, p / w)))
        .collect();
    let mut is_endpoint = vec![false; w * h];
    for &e in &ends {
        is_endpoint[e] = true;
    }
    let dirs: Vec<Option<[f64; 2]>> = ends
        .iter()
        .map(|&e| map.direction(e, config.direction_px))
        .collect();
    let dir_of = |p: usize| ends.binary_search(&p).ok().and_then(|i| dirs[i]);
    let r = (config.window / 2) as isize;
    let mut used = vec![false; w * h];
    let mut links = 0;
    for (i, &e) in ends.iter().enumerate() {
        let Some(d) = dirs[i] else { continue };
        if used[e] {
            continue;
        }
        let (ex, ey) = ((e % w) as isize, (e / w) as isize);
        let near: Vec<usize> = map
            .near_along(e, 2 * config.window)
            .into_iter()
            .map(|(p, _)| p)
            .collect();
        let mut best: Option<(f64, usize)> = None;
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (ex + dx, ey + dy);
                if !map.at(x, y) {
                    continue;
                }
                let (fx, fy) = (dx as f64, dy as f64);
                let dist = fx.hypot(fy);
                let cos = (fx * d[0] + fy * d[1]) / dist.max(1e-12);
                if cos <= 1e-9 {
                    continue;
                }
                let q = y as usize * w + x as usize;
                let same = label[q] == label[e];
                if same && near.contains(&q) {
                    continue;
                }
                let mut cost = config.k_d * dist + config.dir_cost * (1.0 - cos);
                if is_endpoint[q] {
                    if used[q] {
                        continue;
                    }
                    if let Some(dq) = dir_of(q) {
                        cost += config.dir_cost * (1.0 + d[0] * dq[0] + d[1] * dq[1]) / 2.0;
                    }
                } else {
                    cost += if same {
                        config.same_segment_cost
                    } else {
                        config.edge_cost
                    };
                }
                // Ties: the first in raster order of the window.
                if cost <= config.max_cost && best.is_none_or(|(c, _)| cost < c) {
                    best = Some((cost, q));
                }
            }
        }
        if let Some((_, q)) = best {
            map.line(e, q);
            used[e] = true;
            used[q] = true;
            links += 1;
        }
    }
    links
}

/// Deletes line ends until none is left, except within `border` of the image edge.
fn remove_unconnected(map: &mut Map, border: usize) {
    let (w, h) = (map.w, map.h);
    let anchored = |p: usize| {
        let (x, y) = (p % w, p / w);
        x < border || y < border || x + border >= w || y + border >= h
    };
    let removable = |map: &Map, p: usize| {
        let m = map.mask(p % w, p / w);
        map.edge[p] && !anchored(p) && (m == 0 || is_end(m))
    };
    let mut stack: Vec<usize> = (0..w * h).filter(|&p| removable(map, p)).collect();
    stack.reverse();
    while let Some(p) = stack.pop() {
        if !removable(map, p) {
            continue;
        }
        map.edge[p] = false;
        let ns: Vec<usize> = map.neighbours(p).collect();
        for q in ns {
            if removable(map, q) {
                stack.push(q);
            }
        }
    }
}

impl LinkConfig {
    /// `Err(Config)` naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: String, expected: &'static str| {
            Err(BinVisionError::Config {
                field,
                value,
                expected,
            })
        };
        if !(3..=101).contains(&self.window) {
            return bad(
                "window",
                self.window.to_string(),
                "a search window of 3 to 101 px",
            );
        }
        if self.iterations > 100 {
            return bad(
                "iterations",
                self.iterations.to_string(),
                "at most 100 iterations",
            );
        }
        if !(1..=100).contains(&self.direction_px) {
            return bad("direction_px", self.direction_px.to_string(), "1 to 100 px");
        }
        for (field, v) in [
            ("k_d", self.k_d),
            ("edge_cost", self.edge_cost),
            ("same_segment_cost", self.same_segment_cost),
            ("dir_cost", self.dir_cost),
            ("max_cost", self.max_cost),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, v.to_string(), "a finite cost >= 0");
            }
        }
        if self.border_px > 1000 {
            return bad("border_px", self.border_px.to_string(), "at most 1000 px");
        }
        Ok(())
    }
}

/// The linked edge map: gaps bridged, unconnected segments removed. With a config that
/// [`LinkConfig::validate`] rejects, the edges are returned unchanged (use
/// [`try_link_edges`] to get the error).
pub fn link_edges(edges: &EdgeMap, config: &LinkConfig) -> EdgeMap {
    try_link_edges(edges, config).unwrap_or_else(|_| edges.clone())
}

/// [`link_edges`], or the config's error.
pub fn try_link_edges(edges: &EdgeMap, config: &LinkConfig) -> Result<EdgeMap> {
    config.validate()?;
    let (w, h) = (edges.edges.width(), edges.edges.height());
    if w == 0 || h == 0 {
        return Ok(edges.clone());
    }
    let mut map = Map {
        w,
        h,
        edge: edges.edges.as_slice().to_vec(),
    };
    for _ in 0..config.iterations {
        if link_once(&mut map, config) == 0 {
            break;
        }
    }
    let mut pixels: Vec<u32> = (0..w * h)
        .filter(|&p| map.edge[p])
        .map(|p| p as u32)
        .collect();
    thin::thin(&mut map.edge, &mut pixels, w, h);
    remove_unconnected(&mut map, config.border_px);
    let edges =
        ct_types::Image::from_vec(w, h, map.edge).ok_or_else(|| BinVisionError::Config {
            field: "internal",
            value: "edge buffer".into(),
            expected: "w × h",
        })?;
    Ok(EdgeMap { edges })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::Image;

    fn map(w: usize, h: usize) -> Map {
        Map {
            w,
            h,
            edge: vec![false; w * h],
        }
    }

    fn edge_map(m: &Map) -> EdgeMap {
        EdgeMap {
            edges: Image::from_vec(m.w, m.h, m.edge.clone()).expect("size"),
        }
    }

    /// The outline of a polygon drawn with Bresenham lines, with the pixels of `gaps`
    /// (index ranges along the outline) left out.
    fn outline(w: usize, h: usize, corners: &[(usize, usize)], gaps: &[(usize, usize)]) -> EdgeMap {
        let mut order: Vec<usize> = Vec::new();
        for i in 0..corners.len() {
            let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
            let mut seg = map(w, h);
            seg.line(a.1 * w + a.0, b.1 * w + b.0);
            // Pixels of the segment ordered by distance from its start.
            let mut px: Vec<usize> = (0..w * h).filter(|&p| seg.edge[p]).collect();
            let d = |p: usize| ((p % w) as f64 - a.0 as f64).hypot((p / w) as f64 - a.1 as f64);
            px.sort_by(|&p, &q| d(p).total_cmp(&d(q)));
            order.extend(px.into_iter().skip(usize::from(i > 0)));
        }
        let mut m = map(w, h);
        for &p in &order {
            m.edge[p] = true;
        }
        for &(a, b) in gaps {
            for &p in &order[a..b] {
                m.edge[p] = false;
            }
        }
        edge_map(&m)
    }

    /// Rows of `#` and `.` for failure messages.
    fn show(e: &EdgeMap) -> String {
        e.edges
            .as_slice()
            .chunks(e.edges.width())
            .map(|r| {
                r.iter()
                    .map(|&b| if b { '#' } else { '.' })
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// Whether the 4-connected background region of `inside` avoids the image border.
    fn enclosed(e: &EdgeMap, inside: (usize, usize)) -> bool {
        let (w, h) = (e.edges.width(), e.edges.height());
        let mut seen = vec![false; w * h];
        let mut stack = vec![inside.1 * w + inside.0];
        while let Some(p) = stack.pop() {
            if seen[p] || e.edges.as_slice()[p] {
                continue;
            }
            seen[p] = true;
            let (x, y) = (p % w, p / w);
            if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                return false;
            }
            stack.extend([p - 1, p + 1, p - w, p + w]);
        }
        true
    }

    fn count(e: &EdgeMap) -> usize {
        e.edges.as_slice().iter().filter(|&&b| b).count()
    }

    #[test]
    fn endpoints_are_line_ends() {
        // Bit order E, NE, N, NW, W, SW, S, SE.
        assert!(is_end(0b0000_0001));
        assert!(is_end(0b0000_0011), "E and NE: one run");
        assert!(!is_end(0b0001_0001), "E and W: a line through");
        assert!(!is_end(0), "isolated pixel: no line");
        assert!(!is_end(0b0000_0111));
    }

    #[test]
    fn closes_a_polygon_outline_with_gaps() {
        let corners = [(20, 15), (70, 20), (80, 60), (45, 75), (15, 55)];
        // Gaps of 2 to 4 pixels: the 11 × 11 window reaches 5 px, so at most 4 are missing.
        let broken = outline(
            100,
            90,
            &corners,
            &[(10, 13), (60, 64), (120, 124), (170, 172)],
        );
        assert!(!enclosed(&broken, (45, 45)), "the gaps let the inside out");
        let linked = link_edges(&broken, &LinkConfig::default());
        assert!(
            enclosed(&linked, (45, 45)),
            "outline not closed:\n{}",
            show(&linked)
        );
        // Only the gaps were filled: a few pixels more than the broken outline, not a
        // scribble.
        let added = count(&linked) as i64 - count(&broken) as i64;
        assert!((8..=20).contains(&added), "added {added} px");
    }

    #[test]
    fn a_gap_wider_than_the_window_stays_open_and_the_open_outline_goes() {
        let corners = [(20, 15), (70, 20), (80, 60), (45, 75), (15, 55)];
        let broken = outline(100, 90, &corners, &[(30, 42)]);
        let linked = link_edges(&broken, &LinkConfig::default());
        assert_eq!(
            count(&linked),
            0,
            "an open outline is an unconnected segment"
        );
    }

    #[test]
    fn removes_isolated_noise_and_spurs() {
        let corners = [(20, 15), (70, 20), (80, 60), (45, 75), (15, 55)];
        let mut m = map(100, 90);
        for i in 0..corners.len() {
            let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
            m.line(a.1 * 100 + a.0, b.1 * 100 + b.0);
        }
        let clean = edge_map(&m);
        // Noise: short segments and dots far from the outline, and a spur sticking out of it
        // (pointing away, so that linking has nothing to join it to).
        m.line(84 * 100 + 8, 82 * 100 + 12);
        m.line(5 * 100 + 88, 8 * 100 + 90);
        m.edge[40 * 100 + 45] = true;
        m.edge[80 * 100 + 90] = true;
        m.line(17 * 100 + 45, 10 * 100 + 45);
        let noisy = edge_map(&m);
        let linked = link_edges(&noisy, &LinkConfig::default());
        // What is left is the outline (less a few staircase pixels thinning takes), closed.
        let stray: Vec<usize> = (0..100 * 90)
            .filter(|&p| linked.edges.as_slice()[p] && !clean.edges.as_slice()[p])
            .collect();
        assert!(stray.is_empty(), "left over: {stray:?}\n{}", show(&linked));
        assert!(enclosed(&linked, (45, 45)));
        assert!(
            count(&linked) + 8 >= count(&clean),
            "{} of {} outline pixels left",
            count(&linked),
            count(&clean)
        );
    }

    #[test]
    fn joins_a_line_that_stops_short_of_another_and_never_draws_into_nothing() {
        // A box, and a line from its left side that stops 4 px short of the right side:
        // linked, it splits the box in two. A line ending in the open gets nothing.
        let mut m = map(60, 40);
        m.line(5 * 60 + 5, 5 * 60 + 50);
        m.line(5 * 60 + 50, 35 * 60 + 50);
        m.line(35 * 60 + 50, 35 * 60 + 5);
        m.line(35 * 60 + 5, 5 * 60 + 5);
        m.line(20 * 60 + 6, 20 * 60 + 46);
        let e = edge_map(&m);
        let linked = link_edges(&e, &LinkConfig::default());
        assert!(enclosed(&linked, (25, 10)) && enclosed(&linked, (25, 30)));
        let r = crate::regions::closed_regions(
            &linked,
            &crate::regions::RegionConfig { min_area_px: 50 },
        );
        assert_eq!(r.regions.iter().filter(|g| !g.touches_border).count(), 2);
        // Every added pixel lies on the 3-px gap.
        for (i, (&a, &b)) in linked
            .edges
            .as_slice()
            .iter()
            .zip(e.edges.as_slice())
            .enumerate()
        {
            if a && !b {
                assert!(
                    i / 60 == 20 && (47..50).contains(&(i % 60)),
                    "pixel ({}, {}) drawn",
                    i % 60,
                    i / 60
                );
            }
        }
        // A lone line: nothing is drawn (the line itself is then removed).
        let mut lone = map(60, 40);
        lone.line(20 * 60 + 10, 20 * 60 + 30);
        let out = try_link_edges(
            &edge_map(&lone),
            &LinkConfig {
                border_px: 0,
                ..LinkConfig::default()
            },
        )
        .expect("config");
        assert_eq!(count(&out), 0);
    }

    #[test]
    fn bad_config_is_an_error_and_leaves_the_edges() {
        let mut m = map(20, 20);
        m.line(20 * 5 + 5, 20 * 5 + 12);
        let e = edge_map(&m);
        for cfg in [
            LinkConfig {
                window: 1,
                ..LinkConfig::default()
            },
            LinkConfig {
                k_d: f64::NAN,
                ..LinkConfig::default()
            },
            LinkConfig {
                max_cost: -1.0,
                ..LinkConfig::default()
            },
        ] {
            assert!(matches!(
                try_link_edges(&e, &cfg),
                Err(BinVisionError::Config { .. })
            ));
            assert_eq!(link_edges(&e, &cfg), e);
        }
    }
}
