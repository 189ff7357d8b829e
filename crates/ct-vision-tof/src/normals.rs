//! Surface normals from the `k` nearest neighbours (paper §3.1): the covariance of each
//! point's neighbourhood, the eigenvector of its smallest eigenvalue, turned toward the camera.
//!
//! Two neighbour searches, selectable:
//! - [`NeighbourSearch::Tree`]: exact k-NN in an R*-tree (`rstar`), the paper's k-d tree
//!   step ("build a k-D tree space-partitioning data structure");
//! - [`NeighbourSearch::Grid`]: the cloud is organised, so the candidates are the points of
//!   the pixels within a `(2h + 1)²` window, and the `k` nearest of those (in 3-D) are kept.
//!   It is exact whenever the true k nearest project into the window.
//!
//! Each point counts as its own nearest neighbour (as in Open3D and PCL), so `k = 10` means
//! the point and nine others. Results do not depend on the number of threads.

use rayon::prelude::*;
use rstar::RTree;
use rstar::primitives::GeomWithData;
use serde::{Deserialize, Serialize};

use crate::cloud::PointCloud;
use crate::eigen::{
    LANES, Sym3, covariance_normal_with, smallest_eigenvalues_psd,
};
use crate::error::{Result, check_count};

/// How the neighbours of a point are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeighbourSearch {
    /// Exact k-NN in an R*-tree over all points.
    Tree,
    /// The k nearest among the points of a `(2·half_window + 1)²` pixel window.
    Grid {
        /// Half size of the window, pixels (3 → 7×7 candidates).
        half_window: usize,
    },
}

/// Settings of the normal estimation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalConfig {
    /// Neighbours per point, the point itself included (3..=64).
    pub k: usize,
    /// Neighbour search.
    pub search: NeighbourSearch,
}

impl NormalConfig {
    /// Checks `k` and the window.
    pub fn validate(&self) -> Result<()> {
        check_count("normals.k", self.k, 3..=64, "3 to 64 neighbours")?;
        if let NeighbourSearch::Grid { half_window } = self.search {
            check_count(
                "normals.search.half_window",
                half_window,
                1..=15,
                "a half window of 1 to 15 pixels",
            )?;
            check_count(
                "normals.k",
                self.k,
                3..=(2 * half_window + 1).pow(2),
                "at most as many neighbours as the window holds",
            )?;
        }
        Ok(())
    }
}

/// Unit normals (toward the camera), one per point of a cloud; `[0, 0, 0]` where fewer than
/// three neighbours were found or the neighbourhood is degenerate.
#[derive(Clone, Debug, PartialEq)]
pub struct Normals {
    /// `x` of each normal.
    pub x: Vec<f32>,
    /// `y` of each normal.
    pub y: Vec<f32>,
    /// `z` of each normal.
    pub z: Vec<f32>,
    /// Surface variation `λ₃ / (λ₁ + λ₂ + λ₃)` of each neighbourhood (0 on a plane, 1/3 for
    /// isotropic scatter).
    pub curvature: Vec<f32>,
}

impl Normals {
    /// Normal `i`.
    #[inline]
    pub fn at(&self, i: usize) -> [f32; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }

    /// Whether normal `i` was estimated.
    #[inline]
    pub fn is_valid(&self, i: usize) -> bool {
        self.x[i] != 0.0 || self.y[i] != 0.0 || self.z[i] != 0.0
    }

    /// The normals of the points whose `keep` flag is set (as [`PointCloud::subset`]).
    pub fn subset(&self, keep: &[bool]) -> Self {
        let pick = |v: &[f32]| {
            v.iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(x, _)| *x)
                .collect()
        };
        Self {
            x: pick(&self.x),
            y: pick(&self.y),
            z: pick(&self.z),
            curvature: pick(&self.curvature),
        }
    }
}

/// Normal and surface variation from neighbour indices, one point at a time (what
/// [`normals_of_chunk`] computes for [`LANES`] points at once).
///
/// The covariance is accumulated in `f32` about the query point (neighbourhoods span
/// centimetres, so the sums keep about six digits) and solved in `f64`.
#[cfg(test)]
fn normal_of(cloud: &PointCloud, i: usize, nb: &[u32]) -> ([f32; 3], f32) {
    match covariance_of(cloud, i, nb) {
        Some(c) => finish_normal(cloud.point(i), &c, crate::eigen::smallest_eigenvalue_psd(&c)),
        None => ([0.0; 3], 0.0),
    }
}

/// The covariance of the neighbours `nb` of point `i` (`None` for fewer than three).
#[inline]
fn covariance_of(cloud: &PointCloud, i: usize, nb: &[u32]) -> Option<Sym3> {
    if nb.len() < 3 {
        return None;
    }
    let p = cloud.point(i);
    let (mut s, mut ss) = ([0.0f32; 3], [0.0f32; 6]);
    for &j in nb {
        let j = j as usize;
        let d = [cloud.x[j] - p[0], cloud.y[j] - p[1], cloud.z[j] - p[2]];
        s[0] += d[0];
        s[1] += d[1];
        s[2] += d[2];
        ss[0] += d[0] * d[0];
        ss[1] += d[0] * d[1];
        ss[2] += d[0] * d[2];
        ss[3] += d[1] * d[1];
        ss[4] += d[1] * d[2];
        ss[5] += d[2] * d[2];
    }
    let n = nb.len() as f64;
    let m = s.map(|v| f64::from(v) / n);
    Some([
        f64::from(ss[0]) - n * m[0] * m[0],
        f64::from(ss[1]) - n * m[0] * m[1],
        f64::from(ss[2]) - n * m[0] * m[2],
        f64::from(ss[3]) - n * m[1] * m[1],
        f64::from(ss[4]) - n * m[1] * m[2],
        f64::from(ss[5]) - n * m[2] * m[2],
    ])
}

/// The normal at `p` (turned toward the camera) and the surface variation of covariance `c`
/// whose smallest eigenvalue is `l`.
#[inline]
fn finish_normal(p: [f32; 3], c: &Sym3, l: Option<f64>) -> ([f32; 3], f32) {
    let Some((v, l3)) = covariance_normal_with(c, l) else {
        return ([0.0; 3], 0.0);
    };
    let toward_camera =
        f64::from(p[0]) * v[0] + f64::from(p[1]) * v[1] + f64::from(p[2]) * v[2] <= 0.0;
    let sgn = if toward_camera { 1.0 } else { -1.0 };
    let total = c[0] + c[3] + c[5];
    let curvature = if total > 0.0 {
        (l3.max(0.0) / total) as f32
    } else {
        0.0
    };
    (
        [
            (sgn * v[0]) as f32,
            (sgn * v[1]) as f32,
            (sgn * v[2]) as f32,
        ],
        curvature,
    )
}

/// The normals of the points of one chunk, [`LANES`] at a time: their covariances first, then
/// their smallest eigenvalues together ([`smallest_eigenvalues_psd`]), then the normals.
fn normals_of_chunk(
    cloud: &PointCloud,
    first: usize,
    chunk: &mut [([f32; 3], f32)],
    mut neighbours: impl FnMut(usize, &mut Vec<u32>),
    nb: &mut Vec<u32>,
) {
    for (g, group) in chunk.chunks_mut(LANES).enumerate() {
        let base = first + g * LANES;
        let mut covs = [[0.0f64; 6]; LANES];
        let mut has = [false; LANES];
        for (o, (cov, h)) in covs.iter_mut().zip(&mut has).enumerate().take(group.len()) {
            neighbours(base + o, nb);
            if let Some(c) = covariance_of(cloud, base + o, nb) {
                *cov = c;
                *h = true;
            }
        }
        let ls = smallest_eigenvalues_psd(&covs);
        for (o, slot) in group.iter_mut().enumerate() {
            *slot = if has[o] {
                finish_normal(cloud.point(base + o), &covs[o], ls[o])
            } else {
                ([0.0; 3], 0.0)
            };
        }
    }
}

/// The `k` nearest points to point `i` among the pixels of its window (the point included),
/// written to `out` in no particular order.
pub fn grid_neighbours(
    cloud: &PointCloud,
    i: usize,
    k: usize,
    half_window: usize,
    out: &mut Vec<u32>,
) {
    let mut keys = Vec::new();
    grid_neighbours_with(cloud, i, k, half_window, out, &mut keys);
}

/// [`grid_neighbours`] with a reusable buffer. Each candidate is one integer key, its squared
/// distance's bits above its index (non-negative floats order as their bits; the index breaks
/// ties, so the set is well defined), and the `k` smallest keys are selected (in linear time
/// beyond 32 candidates).
fn grid_neighbours_with(
    cloud: &PointCloud,
    i: usize,
    k: usize,
    half_window: usize,
    out: &mut Vec<u32>,
    keys: &mut Vec<u64>,
) {
    let (w, h) = (cloud.width(), cloud.height());
    let px = cloud.pixel[i] as usize;
    let (u, v) = (px % w, px / w);
    let p = cloud.point(i);
    let index = cloud.index_of_pixel();
    let (u0, u1) = (u.saturating_sub(half_window), (u + half_window).min(w - 1));
    keys.clear();
    for vv in v.saturating_sub(half_window)..=(v + half_window).min(h - 1) {
        for &j in &index[vv * w + u0..=vv * w + u1] {
            if j == crate::cloud::NO_POINT {
                continue;
            }
            let ju = j as usize;
            let (dx, dy, dz) = (cloud.x[ju] - p[0], cloud.y[ju] - p[1], cloud.z[ju] - p[2]);
            keys.push((u64::from((dx * dx + dy * dy + dz * dz).to_bits()) << 32) | u64::from(j));
        }
    }
    if keys.len() > k {
        // A small window is sorted outright (cheaper than selection at that size).
        if keys.len() <= 32 {
            keys.sort_unstable();
        } else {
            keys.select_nth_unstable(k - 1);
        }
        keys.truncate(k);
    }
    out.clear();
    out.extend(keys.iter().map(|&key| key as u32));
}

/// An R*-tree over the points of a cloud, for exact k-NN.
pub struct PointTree {
    tree: RTree<GeomWithData<[f32; 3], u32>>,
}

impl PointTree {
    /// Bulk-loads the tree.
    pub fn new(cloud: &PointCloud) -> Self {
        let items = (0..cloud.len())
            .map(|i| GeomWithData::new(cloud.point(i), i as u32))
            .collect();
        Self {
            tree: RTree::bulk_load(items),
        }
    }

    /// The `k` nearest points to `p` (nearest first), written to `out`.
    pub fn nearest(&self, p: [f32; 3], k: usize, out: &mut Vec<u32>) {
        out.clear();
        out.extend(self.tree.nearest_neighbor_iter(p).take(k).map(|g| g.data));
    }
}

/// Estimates the normal of every point of `cloud`.
pub fn estimate_normals(cloud: &PointCloud, cfg: &NormalConfig) -> Result<Normals> {
    cfg.validate()?;
    let n = cloud.len();
    let mut out = vec![([0.0f32; 3], 0.0f32); n];
    const CHUNK: usize = 512;
    match cfg.search {
        NeighbourSearch::Grid { half_window } => {
            out.par_chunks_mut(CHUNK)
                .enumerate()
                .for_each(|(c, chunk)| {
                    let mut nb = Vec::with_capacity(cfg.k);
                    let mut keys = Vec::with_capacity((2 * half_window + 1).pow(2));
                    normals_of_chunk(
                        cloud,
                        c * CHUNK,
                        chunk,
                        |i, nb| grid_neighbours_with(cloud, i, cfg.k, half_window, nb, &mut keys),
                        &mut nb,
                    );
                });
        }
        NeighbourSearch::Tree => {
            let tree = PointTree::new(cloud);
            out.par_chunks_mut(CHUNK)
                .enumerate()
                .for_each(|(c, chunk)| {
                    let mut nb = Vec::with_capacity(cfg.k);
                    normals_of_chunk(
                        cloud,
                        c * CHUNK,
                        chunk,
                        |i, nb| tree.nearest(cloud.point(i), cfg.k, nb),
                        &mut nb,
                    );
                });
        }
    }
    Ok(Normals {
        x: out.iter().map(|o| o.0[0]).collect(),
        y: out.iter().map(|o| o.0[1]).collect(),
        z: out.iter().map(|o| o.0[2]).collect(),
        curvature: out.iter().map(|o| o.1).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tilted plane seen by a 40×30 grid, with a little deterministic jitter.
    fn plane_cloud() -> PointCloud {
        let (w, h) = (40usize, 30usize);
        PointCloud::from_pixels(
            w,
            h,
            (0..w * h).map(|i| {
                let (u, v) = ((i % w) as f32, (i / w) as f32);
                let (x, y) = ((u - 20.0) * 0.004, (v - 15.0) * 0.004);
                let jitter = (((i * 7919) % 13) as f32 - 6.0) * 2e-4;
                (i, [x, y, 1.0 + 0.3 * x + 0.1 * y + jitter])
            }),
        )
    }

    #[test]
    fn both_searches_find_the_plane_normal_toward_the_camera() {
        let cloud = plane_cloud();
        let truth = {
            let n = [-0.3f32, -0.1, 1.0];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            n.map(|v| -v / l)
        };
        for search in [
            NeighbourSearch::Tree,
            NeighbourSearch::Grid { half_window: 3 },
        ] {
            let normals =
                estimate_normals(&cloud, &NormalConfig { k: 10, search }).expect("normals");
            let mut worst = 1.0f32;
            for i in 0..cloud.len() {
                let n = normals.at(i);
                worst = worst.min(n[0] * truth[0] + n[1] * truth[1] + n[2] * truth[2]);
            }
            assert!(worst > 0.95, "{search:?}: worst cosine {worst}");
        }
    }

    #[test]
    fn chunked_normals_equal_one_point_at_a_time_bit_for_bit() {
        // A noisy plane with a gap (points without enough neighbours) and a ridge.
        let (w, h) = (45usize, 31usize);
        let cloud = PointCloud::from_pixels(
            w,
            h,
            (0..w * h)
                .filter(|i| i % 97 != 5 && !(300..340).contains(i))
                .map(|i| {
                    let (u, v) = ((i % w) as f32, (i / w) as f32);
                    let (x, y) = ((u - 22.0) * 0.004, (v - 15.0) * 0.004);
                    let jitter = (((i * 7919) % 13) as f32 - 6.0) * 3e-4;
                    (i, [x, y, 1.0 + 0.3 * x.abs() + jitter])
                }),
        );
        for search in [
            NeighbourSearch::Tree,
            NeighbourSearch::Grid { half_window: 2 },
            NeighbourSearch::Grid { half_window: 3 },
        ] {
            let cfg = NormalConfig { k: 10, search };
            let normals = estimate_normals(&cloud, &cfg).expect("normals");
            let tree = PointTree::new(&cloud);
            let mut nb = Vec::new();
            for i in 0..cloud.len() {
                match search {
                    NeighbourSearch::Tree => tree.nearest(cloud.point(i), 10, &mut nb),
                    NeighbourSearch::Grid { half_window } => {
                        grid_neighbours(&cloud, i, 10, half_window, &mut nb)
                    }
                }
                let (n, c) = normal_of(&cloud, i, &nb);
                assert_eq!(
                    normals.at(i).map(f32::to_bits),
                    n.map(f32::to_bits),
                    "{search:?}: point {i}"
                );
                assert_eq!(
                    normals.curvature[i].to_bits(),
                    c.to_bits(),
                    "{search:?}: point {i}"
                );
            }
        }
    }

    #[test]
    fn the_grid_search_equals_exact_knn_where_the_window_covers_it() {
        let cloud = plane_cloud();
        let tree = PointTree::new(&cloud);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut same = 0;
        for i in 0..cloud.len() {
            grid_neighbours(&cloud, i, 10, 3, &mut a);
            tree.nearest(cloud.point(i), 10, &mut b);
            a.sort_unstable();
            b.sort_unstable();
            same += usize::from(a == b);
        }
        assert!(
            same * 100 >= cloud.len() * 95,
            "{same} of {} neighbourhoods identical",
            cloud.len()
        );
    }

    #[test]
    fn bad_settings_are_errors() {
        let cloud = plane_cloud();
        assert!(
            estimate_normals(
                &cloud,
                &NormalConfig {
                    k: 2,
                    search: NeighbourSearch::Tree
                }
            )
            .is_err()
        );
        assert!(
            estimate_normals(
                &cloud,
                &NormalConfig {
                    k: 30,
                    search: NeighbourSearch::Grid { half_window: 2 }
                }
            )
            .is_err()
        );
    }
}
