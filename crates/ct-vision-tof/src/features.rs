//! Region features (paper §3.2.1): size, GLCM entropy of the grey values, and the RSD minimum
//! radius of a fixed number of the region's oriented points.
//!
//! **Size** is the region's pixel count.
//!
//! **Entropy.** The grey values are quantised to `glcm_levels` levels; the co-occurrence
//! matrix counts the pairs of region pixels one step apart horizontally, vertically and along
//! both diagonals, in both orders (symmetric); `P` is normalised to sum 1 and
//! `H = −Σ P(i, j) log₂ P(i, j)`. Eq. 2 of the paper prints the sum without the minus sign,
//! which is never positive; the text ("a low value for a homogeneous distribution") describes
//! the usual, non-negative entropy, which is what is computed. A region without pairs has
//! `H = 0`.
//!
//! **RSD minimum radius** (Marton et al.; fact sheet §4). For an oriented point, its
//! neighbours are the region's oriented points in a pixel window that lie within `radius_m`
//! in 3-D. Each neighbour's distance `d` falls into one of `subdivisions` bins over
//! `[0, radius_m]`; its normal angle `α` to the point's normal is folded into `[0, π/2]`
//! (orientation ignored). Each bin keeps its smallest and largest `α`; bin 0 is set to zero
//! and empty bins are skipped. With eq. 3, `d = √2·r·√(1 − cos α)` (the paper's `√(2r)` read
//! as `√2·r`, the chord of a circle of radius `r`), each line is fitted through the origin at
//! the bin centres `f = (i + ½)·radius_m / subdivisions`: `r = Σ gᵢ fᵢ / Σ gᵢ²` with
//! `g = √2·√(1 − cos α)`. The largest angles give the small radius, the smallest angles the
//! large one; both are clamped to `plane_radius_m`, corrected by ×0.9 and ×1.1 (PCL's
//! empirical factors for five bins) and ordered. The feature is the smaller one.
//!
//! **Which points.** The paper uses "the minimum radius for some of the oriented points".
//! Here: the `rsd_points` oriented points of the region nearest its pixel centroid (ties by
//! pixel index), their minimum radii sorted in increasing order (so the features are order
//! statistics and do not depend on where each point lies). A region with fewer oriented points
//! repeats `plane_radius_m` for the missing ones.

use ct_types::Image;
use serde::{Deserialize, Serialize};

use crate::cloud::PointCloud;
use crate::error::{Result, check_count, check_range};
use crate::normals::Normals;
use crate::segment::Region;

/// Settings of the RSD estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RsdConfig {
    /// Neighbourhood radius, metres.
    pub radius_m: f64,
    /// Distance bins.
    pub subdivisions: usize,
    /// The radius of a plane (the clamp), metres.
    pub plane_radius_m: f64,
    /// Half size of the pixel window searched for neighbours.
    pub window_px: usize,
}

/// Settings of the feature vector (stored with a trained classifier).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureConfig {
    /// RSD settings.
    pub rsd: RsdConfig,
    /// Oriented points per region whose minimum radius is a feature.
    pub rsd_points: usize,
    /// Grey levels of the co-occurrence matrix.
    pub glcm_levels: usize,
}

impl FeatureConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "features.rsd.radius_m",
            self.rsd.radius_m,
            1e-3..=1.0,
            "1 mm to 1 m",
        )?;
        check_count(
            "features.rsd.subdivisions",
            self.rsd.subdivisions,
            2..=64,
            "2 to 64 bins",
        )?;
        check_range(
            "features.rsd.plane_radius_m",
            self.rsd.plane_radius_m,
            1e-3..=100.0,
            "1 mm to 100 m",
        )?;
        check_count(
            "features.rsd.window_px",
            self.rsd.window_px,
            1..=50,
            "1 to 50 pixels",
        )?;
        check_count(
            "features.rsd_points",
            self.rsd_points,
            1..=256,
            "1 to 256 points",
        )?;
        check_count(
            "features.glcm_levels",
            self.glcm_levels,
            2..=256,
            "2 to 256 levels",
        )?;
        Ok(())
    }

    /// Length of the feature vector: size, entropy and the minimum radii.
    pub fn len(&self) -> usize {
        2 + self.rsd_points
    }

    /// Whether the vector is empty (never: size and entropy are always there).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// GLCM entropy (bits) of the grey values of `pixels` (row-major indices, a region of
/// `grey`), quantised to `levels`.
pub fn glcm_entropy(grey: &Image<u8>, pixels: &[u32], levels: usize) -> f64 {
    let (w, h) = (grey.width(), grey.height());
    let g = grey.as_slice();
    let mut inside = vec![false; w * h];
    for &p in pixels {
        inside[p as usize] = true;
    }
    let q = |px: usize| (usize::from(g[px]) * levels) / 256;
    let mut counts = vec![0u64; levels * levels];
    let mut total = 0u64;
    for &p in pixels {
        let px = p as usize;
        let (u, v) = (px % w, px / w);
        // Right, down, down-right, down-left; both orders.
        let offsets = [
            (u + 1 < w).then(|| px + 1),
            (v + 1 < h).then(|| px + w),
            (u + 1 < w && v + 1 < h).then(|| px + w + 1),
            (u > 0 && v + 1 < h).then(|| px + w - 1),
        ];
        for o in offsets.into_iter().flatten() {
            if inside[o] {
                let (a, b) = (q(px), q(o));
                counts[a * levels + b] += 1;
                counts[b * levels + a] += 1;
                total += 2;
            }
        }
    }
    if total == 0 {
        return 0.0;
    }
    let t = total as f64;
    -counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| c as f64 / t)
        .map(|p| p * p.log2())
        .sum::<f64>()
}

/// The RSD radii `(r_min, r_max)` of oriented point `i` from the neighbours for which
/// `member(pixel)` holds.
pub fn rsd_radii(
    cloud: &PointCloud,
    normals: &Normals,
    i: usize,
    member: impl Fn(usize) -> bool,
    cfg: &RsdConfig,
) -> (f64, f64) {
    let (w, h) = (cloud.width(), cloud.height());
    let px = cloud.pixel[i] as usize;
    let (u, v) = (px % w, px / w);
    let p = cloud.point(i).map(f64::from);
    let n = normals.at(i).map(f64::from);
    let bins = cfg.subdivisions;
    let mut min_a = vec![f64::INFINITY; bins];
    let mut max_a = vec![0.0f64; bins];
    let win = cfg.window_px;
    let r2 = cfg.radius_m * cfg.radius_m;
    for vv in v.saturating_sub(win)..=(v + win).min(h - 1) {
        for uu in u.saturating_sub(win)..=(u + win).min(w - 1) {
            let q = vv * w + uu;
            if q == px || !member(q) {
                continue;
            }
            let Some(j) = cloud.index_at(uu, vv) else {
                continue;
            };
            if !normals.is_valid(j) {
                continue;
            }
            let o = cloud.point(j).map(f64::from);
            let d2 = (o[0] - p[0]).powi(2) + (o[1] - p[1]).powi(2) + (o[2] - p[2]).powi(2);
            if d2 > r2 {
                continue;
            }
            let m = normals.at(j).map(f64::from);
            let cos = (n[0] * m[0] + n[1] * m[1] + n[2] * m[2]).clamp(-1.0, 1.0);
            let mut alpha = cos.acos();
            if alpha > std::f64::consts::FRAC_PI_2 {
                alpha = std::f64::consts::PI - alpha;
            }
            let b = ((d2.sqrt() / cfg.radius_m * bins as f64) as usize).min(bins - 1);
            min_a[b] = min_a[b].min(alpha);
            max_a[b] = max_a[b].max(alpha);
        }
    }
    min_a[0] = 0.0;
    max_a[0] = 0.0;
    let g = |a: f64| std::f64::consts::SQRT_2 * (1.0 - a.cos()).max(0.0).sqrt();
    let bin = cfg.radius_m / bins as f64;
    let (mut gg_min, mut gf_min, mut gg_max, mut gf_max) = (0.0, 0.0, 0.0, 0.0);
    for k in 1..bins {
        if !min_a[k].is_finite() {
            continue; // empty bin
        }
        let f = (k as f64 + 0.5) * bin;
        let (a, b) = (g(min_a[k]), g(max_a[k]));
        gg_min += a * a;
        gf_min += a * f;
        gg_max += b * b;
        gf_max += b * f;
    }
    let plane = cfg.plane_radius_m;
    let large = if gg_min > 0.0 {
        (gf_min / gg_min).min(plane)
    } else {
        plane
    } * 1.1;
    let small = if gg_max > 0.0 {
        (gf_max / gg_max).min(plane)
    } else {
        plane
    } * 0.9;
    if small <= large {
        (small, large)
    } else {
        (large, small)
    }
}

/// The feature vector of `region`: `[pixels, entropy, r_min(1) ≤ … ≤ r_min(N)]`.
pub fn region_features(
    grey: &Image<u8>,
    cloud: &PointCloud,
    normals: &Normals,
    region: &Region,
    cfg: &FeatureConfig,
) -> Vec<f64> {
    let w = cloud.width();
    let mut out = Vec::with_capacity(cfg.len());
    out.push(region.pixels.len() as f64);
    out.push(glcm_entropy(grey, &region.pixels, cfg.glcm_levels));
    let mut member = vec![false; w * cloud.height()];
    for &p in &region.pixels {
        member[p as usize] = true;
    }
    let (su, sv) = region.pixels.iter().fold((0.0f64, 0.0f64), |(a, b), &p| {
        (a + (p as usize % w) as f64, b + (p as usize / w) as f64)
    });
    let (cu, cv) = (
        su / region.pixels.len().max(1) as f64,
        sv / region.pixels.len().max(1) as f64,
    );
    let mut oriented: Vec<(f64, u32, usize)> = region
        .pixels
        .iter()
        .filter_map(|&p| {
            let i = cloud.index_of_pixel()[p as usize];
            (i != crate::cloud::NO_POINT && normals.is_valid(i as usize)).then(|| {
                (
                    ((p as usize % w) as f64 - cu).powi(2) + ((p as usize / w) as f64 - cv).powi(2),
                    p,
                    i as usize,
                )
            })
        })
        .collect();
    oriented.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut radii: Vec<f64> = oriented
        .iter()
        .take(cfg.rsd_points)
        .map(|&(_, _, i)| rsd_radii(cloud, normals, i, |q| member[q], &cfg.rsd).0)
        .collect();
    radii.resize(cfg.rsd_points, cfg.rsd.plane_radius_m * 0.9);
    radii.sort_by(f64::total_cmp);
    out.extend(radii);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normals::{NeighbourSearch, NormalConfig, estimate_normals};

    #[test]
    fn glcm_entropy_is_zero_for_a_flat_region_and_grows_with_texture() {
        let flat = Image::filled(10, 10, 100u8);
        let all: Vec<u32> = (0..100).collect();
        assert_eq!(glcm_entropy(&flat, &all, 16), 0.0);
        let checker = Image::from_fn(10, 10, |u, v| if (u + v) % 2 == 0 { 20u8 } else { 220 });
        let two = glcm_entropy(&checker, &all, 16);
        let noise = Image::from_fn(10, 10, |u, v| ((u * 37 + v * 91 + u * v * 13) % 256) as u8);
        let many = glcm_entropy(&noise, &all, 16);
        assert!(two > 0.5 && many > two + 1.0, "checker {two}, noise {many}");
    }

    /// A cylinder of radius `r` (axis along image y) seen at 0.7 m, and a plane beside it.
    fn cylinder_and_plane(r: f32) -> (PointCloud, Normals) {
        let (w, h) = (120usize, 60usize);
        let f = 220.0f32;
        let cloud = PointCloud::from_pixels(
            w,
            h,
            (0..w * h).filter_map(|i| {
                let (rx, ry) = (((i % w) as f32 - 40.0) / f, ((i / w) as f32 - 30.0) / f);
                if i % w >= 80 {
                    return Some((i, [rx * 0.75, ry * 0.75, 0.75]));
                }
                let cz = 0.7f32;
                let (a, b, c) = (rx * rx + 1.0, -2.0 * cz, cz * cz - r * r);
                let disc = b * b - 4.0 * a * c;
                (disc >= 0.0).then(|| {
                    let t = (-b - disc.sqrt()) / (2.0 * a);
                    (i, [rx * t, ry * t, t])
                })
            }),
        );
        let normals = estimate_normals(
            &cloud,
            &NormalConfig {
                k: 10,
                search: NeighbourSearch::Grid { half_window: 3 },
            },
        )
        .expect("normals");
        (cloud, normals)
    }

    #[test]
    fn rsd_gives_the_cylinder_radius_as_minimum_and_the_clamp_on_a_plane() {
        let cfg = RsdConfig {
            radius_m: 0.03,
            subdivisions: 5,
            plane_radius_m: 0.2,
            window_px: 10,
        };
        for r in [0.03f32, 0.05] {
            let (cloud, normals) = cylinder_and_plane(r);
            let i = cloud.index_at(40, 30).expect("centre of the cylinder");
            let (small, large) = rsd_radii(&cloud, &normals, i, |q| q % 120 < 80, &cfg);
            assert!(
                (small - f64::from(r)).abs() < 0.25 * f64::from(r),
                "r = {r}: r_min {small}"
            );
            assert!(
                large > 0.15,
                "along the axis the surface is straight: r_max {large}"
            );
            let j = cloud.index_at(100, 30).expect("plane");
            let (small, _) = rsd_radii(&cloud, &normals, j, |q| q % 120 >= 80, &cfg);
            assert!(
                small > 0.15,
                "a plane's minimum radius is near the clamp: {small}"
            );
        }
    }
}
