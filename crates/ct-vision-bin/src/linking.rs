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
mod tests;
