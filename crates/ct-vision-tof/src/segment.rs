//! Grey-scale preprocessing and region growing (paper §3.2.1).
//!
//! **Grey image.** The SR4000's amplitude falls as `1/d²`; the grey value of a pixel is its
//! amplitude times `d²` (an apparent reflectance, albedo × cos incidence up to a constant),
//! scaled so that `grey_full_scale` maps to 255 and clamped to `1..=255`. Pixels removed by the
//! depth stage (beyond reach, inside the belt box, unmeasured) are `0` (the paper's Fig. 2b, c).
//!
//! **Depth clusters.** The remaining points, 8-connected on the image grid where neighbours
//! are within `cluster_jump_m` in 3-D.
//!
//! **Region growing.** In each cluster a seed is set at the cluster pixel nearest the
//! cluster's pixel centroid; the region grows over 4-neighbours of the same cluster whose grey
//! value `z` satisfies `|z − S| < T` (eq. 1, `S` the seed's grey value, `T = grey_threshold`).
//! Pixels of the cluster left over seed further regions (nearest the centroid first) until
//! the cluster is partitioned: the regions are connected, disjoint and cover the clusters
//! (conditions 1–4). A region never leaves its depth cluster. Regions smaller than
//! `min_region_pixels` are dropped from the output.

use ct_types::Image;
use serde::{Deserialize, Serialize};

use crate::cloud::{NO_POINT, PointCloud};
use crate::error::{Result, check_count, check_range};
use crate::frame::TofFrame;

/// Settings of the grey image and the segmentation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentConfig {
    /// `amplitude · d²` (amplitude units × m²) that maps to grey 255.
    pub grey_full_scale: f64,
    /// `T` of eq. 1, grey levels.
    pub grey_threshold: u8,
    /// Largest 3-D step between 8-neighbours of one depth cluster, metres.
    pub cluster_jump_m: f64,
    /// Smallest region reported, pixels.
    pub min_region_pixels: usize,
}

impl SegmentConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "segment.grey_full_scale",
            self.grey_full_scale,
            1e-9..=1e9,
            "a positive full scale",
        )?;
        check_count(
            "segment.grey_threshold",
            usize::from(self.grey_threshold),
            1..=255,
            "1 to 255 grey levels",
        )?;
        check_range(
            "segment.cluster_jump_m",
            self.cluster_jump_m,
            1e-4..=1.0,
            "0.1 mm to 1 m",
        )?;
        check_count(
            "segment.min_region_pixels",
            self.min_region_pixels,
            1..=1_000_000,
            "at least 1 pixel",
        )?;
        Ok(())
    }
}

/// The grey image of the kept points of `cloud` (0 everywhere else).
pub fn grey_image(frame: &TofFrame, cloud: &PointCloud, cfg: &SegmentConfig) -> Image<u8> {
    let (w, h) = (cloud.width(), cloud.height());
    let (d, a) = (frame.distance.as_slice(), frame.amplitude.as_slice());
    let scale = 255.0 / cfg.grey_full_scale;
    let mut g = vec![0u8; w * h];
    for &px in &cloud.pixel {
        let i = px as usize;
        let v = f64::from(a[i]) * f64::from(d[i]) * f64::from(d[i]) * scale;
        g[i] = v.round().clamp(1.0, 255.0) as u8;
    }
    Image::from_vec(w, h, g).unwrap_or_else(|| Image::filled(w, h, 0))
}

/// One grown region.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Region {
    /// Row-major pixel indices, increasing.
    pub pixels: Vec<u32>,
    /// The seed pixel.
    pub seed: u32,
    /// `S`, the seed's grey value.
    pub seed_grey: u8,
    /// Index of the depth cluster it lies in.
    pub cluster: usize,
}

/// Labels the depth clusters of `cloud`: per pixel the cluster index or `u32::MAX`, and the
/// number of clusters.
pub fn depth_clusters(cloud: &PointCloud, jump_m: f64) -> (Vec<u32>, usize) {
    let (w, h) = (cloud.width(), cloud.height());
    let index = cloud.index_of_pixel();
    let mut label = vec![u32::MAX; w * h];
    let j2 = (jump_m * jump_m) as f32;
    let mut n = 0u32;
    let mut stack = Vec::new();
    for &start in &cloud.pixel {
        if label[start as usize] != u32::MAX {
            continue;
        }
        label[start as usize] = n;
        stack.push(start as usize);
        while let Some(px) = stack.pop() {
            let p = cloud.point(index[px] as usize);
            let (u, v) = ((px % w) as isize, (px / w) as isize);
            for dv in -1..=1isize {
                for du in -1..=1isize {
                    let (uu, vv) = (u + du, v + dv);
                    if (du == 0 && dv == 0)
                        || uu < 0
                        || vv < 0
                        || uu >= w as isize
                        || vv >= h as isize
                    {
                        continue;
                    }
                    let q = vv as usize * w + uu as usize;
                    if label[q] != u32::MAX || index[q] == NO_POINT {
                        continue;
                    }
                    let o = cloud.point(index[q] as usize);
                    let d2 = (o[0] - p[0]).powi(2) + (o[1] - p[1]).powi(2) + (o[2] - p[2]).powi(2);
                    if d2 < j2 {
                        label[q] = n;
                        stack.push(q);
                    }
                }
            }
        }
        n += 1;
    }
    (label, n as usize)
}

/// Grows the regions of every depth cluster of `cloud` on `grey` (see the module docs).
pub fn grow_regions(grey: &Image<u8>, cloud: &PointCloud, cfg: &SegmentConfig) -> Vec<Region> {
    let (w, h) = (cloud.width(), cloud.height());
    let (label, n_clusters) = depth_clusters(cloud, cfg.cluster_jump_m);
    let g = grey.as_slice();
    // Pixels of each cluster, in increasing order.
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); n_clusters];
    for &px in &cloud.pixel {
        members[label[px as usize] as usize].push(px);
    }
    let mut assigned = vec![false; w * h];
    let mut out = Vec::new();
    let mut queue = std::collections::VecDeque::new();
    for (c, pixels) in members.iter().enumerate() {
        if pixels.len() < cfg.min_region_pixels {
            continue;
        }
        // Seeds in order of distance to the cluster's pixel centroid.
        let (su, sv) = pixels.iter().fold((0.0f64, 0.0f64), |(a, b), &p| {
            (a + (p as usize % w) as f64, b + (p as usize / w) as f64)
        });
        let (cu, cv) = (su / pixels.len() as f64, sv / pixels.len() as f64);
        let mut order: Vec<(f64, u32)> = pixels
            .iter()
            .map(|&p| {
                (
                    ((p as usize % w) as f64 - cu).powi(2) + ((p as usize / w) as f64 - cv).powi(2),
                    p,
                )
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, seed) in &order {
            if assigned[seed as usize] {
                continue;
            }
            let s = g[seed as usize];
            let mut region = vec![seed];
            assigned[seed as usize] = true;
            queue.push_back(seed as usize);
            while let Some(px) = queue.pop_front() {
                let (u, v) = (px % w, px / w);
                let neighbours = [
                    (u > 0).then(|| px - 1),
                    (u + 1 < w).then(|| px + 1),
                    (v > 0).then(|| px - w),
                    (v + 1 < h).then(|| px + w),
                ];
                for q in neighbours.into_iter().flatten() {
                    if !assigned[q] && label[q] == c as u32 && g[q].abs_diff(s) < cfg.grey_threshold
                    {
                        assigned[q] = true;
                        region.push(q as u32);
                        queue.push_back(q);
                    }
                }
            }
            if region.len() >= cfg.min_region_pixels {
                region.sort_unstable();
                out.push(Region {
                    pixels: region,
                    seed,
                    seed_grey: s,
                    cluster: c,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_grey_levels_on_one_surface_make_two_regions_and_a_depth_step_two_clusters() {
        let (w, h) = (30usize, 20usize);
        // A plane at 1 m; its right third 10 cm closer (another cluster); the left half of the
        // plane darker than the rest.
        let cloud = PointCloud::from_pixels(
            w,
            h,
            (0..w * h).map(|i| {
                let u = i % w;
                let z = if u >= 20 { 0.9 } else { 1.0 };
                (
                    i,
                    [
                        (u as f32 - 15.0) * 0.003 * z,
                        ((i / w) as f32 - 10.0) * 0.003 * z,
                        z,
                    ],
                )
            }),
        );
        let (label, n) = depth_clusters(&cloud, 0.02);
        assert_eq!(n, 2);
        assert_ne!(label[19], label[20]);
        let grey = Image::from_fn(w, h, |u, _| if u < 10 { 60u8 } else { 150 });
        let cfg = SegmentConfig {
            grey_full_scale: 2.0,
            grey_threshold: 20,
            cluster_jump_m: 0.02,
            min_region_pixels: 5,
        };
        let regions = grow_regions(&grey, &cloud, &cfg);
        assert_eq!(
            regions.len(),
            3,
            "{:?}",
            regions.iter().map(|r| r.pixels.len()).collect::<Vec<_>>()
        );
        let mut sizes: Vec<usize> = regions.iter().map(|r| r.pixels.len()).collect();
        sizes.sort_unstable();
        assert_eq!(sizes, vec![200, 200, 200]);
        let total: usize = regions.iter().map(|r| r.pixels.len()).sum();
        assert_eq!(total, w * h, "the regions partition the clusters");
    }
}
