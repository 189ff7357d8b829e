//! Closed regions of a linked edge map: the connected components of the non-edge pixels
//! (4-connected, so an 8-connected edge line separates the regions on its two sides),
//! small ones dropped.
//!
//! Labels run from 1 in raster order of each kept region's first pixel; dropped regions
//! and edges are `0`. A region that reaches the image border is kept and flagged
//! [`Region::touches_border`] (the border, not an edge, closes it there).

use ct_types::Image;
use serde::{Deserialize, Serialize};

use crate::{EdgeMap, Region, RegionMap};

/// Region extraction settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionConfig {
    /// Regions smaller than this are dropped, pixels.
    pub min_area_px: usize,
}

impl Default for RegionConfig {
    fn default() -> Self {
        Self { min_area_px: 150 }
    }
}

/// The closed regions of `edges`.
pub fn closed_regions(edges: &EdgeMap, config: &RegionConfig) -> RegionMap {
    let (w, h) = (edges.edges.width(), edges.edges.height());
    let edge = edges.edges.as_slice();
    let mut labels = vec![0u32; w * h];
    let mut regions = Vec::new();
    let mut stack = Vec::new();
    let mut pixels = Vec::new();
    // Provisional marks: u32::MAX while a component is being filled.
    const FILLING: u32 = u32::MAX;
    for start in 0..w * h {
        if edge[start] || labels[start] != 0 {
            continue;
        }
        pixels.clear();
        labels[start] = FILLING;
        stack.push(start);
        while let Some(p) = stack.pop() {
            pixels.push(p);
            let (x, y) = (p % w, p / w);
            let mut visit = |q: usize| {
                if !edge[q] && labels[q] == 0 {
                    labels[q] = FILLING;
                    stack.push(q);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < w {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - w);
            }
            if y + 1 < h {
                visit(p + w);
            }
        }
        if pixels.len() < config.min_area_px {
            // Dropped: label 0, but remember it is done (u32::MAX − 1 until the end).
            for &p in &pixels {
                labels[p] = FILLING - 1;
            }
            continue;
        }
        let label = regions.len() as u32 + 1;
        let (mut sx, mut sy) = (0.0, 0.0);
        let mut bbox = [usize::MAX, usize::MAX, 0, 0];
        for &p in &pixels {
            labels[p] = label;
            let (x, y) = (p % w, p / w);
            sx += x as f64;
            sy += y as f64;
            bbox = [
                bbox[0].min(x),
                bbox[1].min(y),
                bbox[2].max(x),
                bbox[3].max(y),
            ];
        }
        let n = pixels.len() as f64;
        let touches_border = bbox[0] == 0 || bbox[1] == 0 || bbox[2] + 1 == w || bbox[3] + 1 == h;
        regions.push(Region {
            label,
            area_px: pixels.len(),
            centroid_px: [sx / n, sy / n],
            bbox,
            touches_border,
        });
    }
    for l in &mut labels {
        if *l == FILLING - 1 {
            *l = 0;
        }
    }
    RegionMap {
        labels: Image::from_vec(w, h, labels).unwrap_or_else(|| Image::filled(w, h, 0)),
        regions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edges(rows: &[&str]) -> EdgeMap {
        let (w, h) = (rows[0].len(), rows.len());
        EdgeMap {
            edges: Image::from_fn(w, h, |x, y| rows[y].as_bytes()[x] == b'#'),
        }
    }

    #[test]
    fn regions_in_raster_order_with_their_facts() {
        let e = edges(&[
            "..........", //
            ".####.....",
            ".#..#.###.",
            ".####.#.#.",
            "......###.",
            "#.........",
            ".#........",
        ]);
        let r = closed_regions(&e, &RegionConfig { min_area_px: 1 });
        // The outside (first pixel (0, 0)), the 2×1 inside of the left box, the 1-pixel
        // inside of the right box, and the corner pixel (0, 6) that the diagonal line
        // (0, 5)–(1, 6) cuts off (regions are 4-connected).
        let areas: Vec<usize> = r.regions.iter().map(|g| g.area_px).collect();
        assert_eq!(r.regions.len(), 4, "{areas:?}");
        assert_eq!(r.regions[0].label, 1);
        assert!(r.regions[0].touches_border);
        assert_eq!(
            (
                r.regions[1].area_px,
                r.regions[1].bbox,
                r.regions[1].touches_border
            ),
            (2, [2, 2, 3, 2], false)
        );
        assert_eq!(r.regions[1].centroid_px, [2.5, 2.0]);
        assert_eq!(
            (r.regions[2].area_px, r.regions[2].centroid_px),
            (1, [7.0, 3.0])
        );
        assert_eq!(
            (
                r.regions[3].area_px,
                r.regions[3].bbox,
                r.regions[3].touches_border
            ),
            (1, [0, 6, 0, 6], true)
        );
        assert_eq!(*r.labels.get(7, 3), 3);
        assert_eq!(*r.labels.get(1, 1), 0);
        // Small regions dropped; the others renumbered in order.
        let big = closed_regions(&e, &RegionConfig { min_area_px: 2 });
        assert_eq!(
            big.regions
                .iter()
                .map(|g| (g.label, g.area_px))
                .collect::<Vec<_>>(),
            vec![(1, areas[0]), (2, 2)]
        );
        assert_eq!(*big.labels.get(7, 3), 0);
        assert_eq!(*big.labels.get(0, 6), 0);
    }

    #[test]
    fn no_edges_one_region_and_an_empty_map_none() {
        let r = closed_regions(&edges(&["....", "...."]), &RegionConfig::default());
        assert!(r.regions.is_empty(), "8 px is below the default minimum");
        let r = closed_regions(&edges(&["....", "...."]), &RegionConfig { min_area_px: 0 });
        assert_eq!(r.regions.len(), 1);
        let empty = closed_regions(
            &EdgeMap {
                edges: Image::filled(0, 0, false),
            },
            &RegionConfig::default(),
        );
        assert!(empty.regions.is_empty());
    }
}
