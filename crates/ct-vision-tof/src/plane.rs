//! RANSAC plane (paper §3.1): the conveyor belt is the largest plane whose points' normals
//! agree with it.
//!
//! Hypotheses are planes through three points drawn from a seeded stream, scored by the points
//! within `distance_m` (on every `score_stride`-th point; with `score_with_normals`, only
//! those whose normal is also within `normal_angle_deg` of the plane's). The plane's inliers
//! are the points within `distance_m` whose normals, if normals are given, are within
//! `normal_angle_deg` of the plane's (either sign). Hypotheses are drawn in batches of
//! [`BATCH`] in sequence and scored in parallel; the best of a batch is the one with the most
//! inliers, ties to the earlier one, so results do not depend on threads. Iteration stops
//! after `max_iterations` or, adaptively, once `log(1 − p) / log(1 − w³)` hypotheses have been
//! tried for the best inlier ratio `w` so far (`probability = 1` forces every iteration).
//! The winner is refined by [`REFITS`] least-squares planes, each through the inliers of the
//! last within [`REFIT_BAND`]` · distance_m`, and the inliers are counted again.

use ct_types::stream_rng;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cloud::PointCloud;
use crate::eigen::smallest_eigenvector;
use crate::error::{Result, check_count, check_range};
use crate::normals::Normals;

fn one() -> usize {
    1
}

/// Hypotheses drawn and scored together.
pub const BATCH: usize = 32;

/// Least-squares refits of the winning plane.
pub const REFITS: usize = 5;

/// The refits use the points within this fraction of `distance_m` (and the normal test):
/// a band as wide as the noise takes in the top rows of faces meeting the plane at an edge
/// (a belt's front side) and tilts the fit.
pub const REFIT_BAND: f64 = 0.5;

/// Settings of the plane search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneConfig {
    /// Largest point-to-plane distance of an inlier, metres.
    pub distance_m: f64,
    /// Largest angle between an inlier's normal and the plane's, degrees (used when normals
    /// are given).
    pub normal_angle_deg: f64,
    /// Most hypotheses tried.
    pub max_iterations: usize,
    /// Probability of having drawn one all-inlier sample, for the adaptive stop (1 = never
    /// stop early).
    pub probability: f64,
    /// Fewest inliers of an accepted plane.
    pub min_inliers: usize,
    /// Hypotheses are scored on every `score_stride`-th point (1 = all); the winner's
    /// refits and inliers use all.
    #[serde(default = "one")]
    pub score_stride: usize,
    /// Whether the normal test applies when scoring hypotheses too (otherwise only to the
    /// refits and the final inliers). Noisy normals leave few points to score and make the
    /// adaptive stop late.
    #[serde(default)]
    pub score_with_normals: bool,
    /// Seed of the hypothesis stream.
    pub seed: u64,
}

impl PlaneConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "plane.distance_m",
            self.distance_m,
            1e-5..=1.0,
            "a distance between 10 µm and 1 m",
        )?;
        check_range(
            "plane.normal_angle_deg",
            self.normal_angle_deg,
            0.1..=90.0,
            "an angle between 0.1° and 90°",
        )?;
        check_count(
            "plane.max_iterations",
            self.max_iterations,
            1..=1_000_000,
            "1 to 10⁶ hypotheses",
        )?;
        check_range(
            "plane.probability",
            self.probability,
            0.5..=1.0,
            "a probability in [0.5, 1]",
        )?;
        check_count(
            "plane.min_inliers",
            self.min_inliers,
            3..=usize::MAX,
            "at least 3 inliers",
        )?;
        check_count(
            "plane.score_stride",
            self.score_stride,
            1..=64,
            "a stride of 1 to 64 points",
        )?;
        Ok(())
    }
}

/// A plane `normal · p + offset = 0` in the camera frame, its unit normal turned toward the
/// camera (so `offset > 0` for a plane in front of it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// Unit normal, toward the camera.
    pub normal: [f64; 3],
    /// Offset: the camera lies at signed distance `offset` from the plane.
    pub offset: f64,
}

impl Plane {
    /// Signed distance of `p` (positive on the camera's side).
    #[inline]
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        self.normal[0] * p[0] + self.normal[1] * p[1] + self.normal[2] * p[2] + self.offset
    }

    /// The plane through three points, `None` if they are (nearly) collinear.
    pub fn through(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Option<Self> {
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let scale =
            (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if l.is_nan() || l <= 1e-6 * scale.sqrt() {
            return None;
        }
        Some(Self::oriented(n.map(|x| x / l), a))
    }

    /// The plane with unit normal `n` through `p`, turned toward the camera.
    fn oriented(n: [f64; 3], p: [f64; 3]) -> Self {
        let offset = -(n[0] * p[0] + n[1] * p[1] + n[2] * p[2]);
        if offset >= 0.0 {
            Self { normal: n, offset }
        } else {
            Self {
                normal: n.map(|x| -x),
                offset: -offset,
            }
        }
    }

    /// The least-squares plane through the points `ids` of `cloud`.
    pub fn fit(cloud: &PointCloud, ids: &[u32]) -> Option<Self> {
        let c = cloud.centroid(ids.iter().map(|&i| i as usize))?;
        let mut m = [0.0f64; 6];
        for &i in ids {
            let p = cloud.point(i as usize);
            let d = [
                f64::from(p[0]) - c[0],
                f64::from(p[1]) - c[1],
                f64::from(p[2]) - c[2],
            ];
            m[0] += d[0] * d[0];
            m[1] += d[0] * d[1];
            m[2] += d[0] * d[2];
            m[3] += d[1] * d[1];
            m[4] += d[1] * d[2];
            m[5] += d[2] * d[2];
        }
        let (n, _) = smallest_eigenvector(&m)?;
        Some(Self::oriented(n, c))
    }
}

/// A plane found by RANSAC.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneFit {
    /// The refined plane.
    pub plane: Plane,
    /// Indices of its inliers (increasing).
    pub inliers: Vec<u32>,
    /// Hypotheses tried.
    pub iterations: usize,
}

/// Inlier count of `plane` over every `stride`-th point of the cloud (vectorisable loops,
/// f32).
fn count(
    cloud: &PointCloud,
    normals: Option<&Normals>,
    plane: &Plane,
    t: f32,
    cos_min: f32,
    stride: usize,
) -> usize {
    let [a, b, c] = plane.normal.map(|v| v as f32);
    let d = plane.offset as f32;
    let n = cloud.x.len();
    let (x, y, z) = (&cloud.x[..], &cloud.y[..n], &cloud.z[..n]);
    if stride > 1 {
        return (0..n)
            .step_by(stride)
            .filter(|&i| {
                (a * x[i] + b * y[i] + c * z[i] + d).abs() < t
                    && normals
                        .is_none_or(|nr| (a * nr.x[i] + b * nr.y[i] + c * nr.z[i]).abs() >= cos_min)
            })
            .count()
            * stride;
    }
    match normals {
        None => x
            .iter()
            .zip(y)
            .zip(z)
            .map(|((x, y), z)| u32::from((a * x + b * y + c * z + d).abs() < t))
            .sum::<u32>() as usize,
        Some(nr) => {
            let (nx, ny, nz) = (&nr.x[..n], &nr.y[..n], &nr.z[..n]);
            let mut k = 0u32;
            for i in 0..n {
                let dist = (a * x[i] + b * y[i] + c * z[i] + d).abs();
                let cos = (a * nx[i] + b * ny[i] + c * nz[i]).abs();
                k += u32::from(dist < t && cos >= cos_min);
            }
            k as usize
        }
    }
}

/// The inliers of `plane`.
///
/// Two passes: a branch-free (vectorisable) pass flags every point in blocks of [`CHUNK`],
/// then the flagged indices are gathered; the set and its order are those of a plain filter.
pub fn inliers(
    cloud: &PointCloud,
    normals: Option<&Normals>,
    plane: &Plane,
    distance_m: f64,
    normal_angle_deg: f64,
) -> Vec<u32> {
    let [a, b, c] = plane.normal.map(|v| v as f32);
    let (d, t, cos_min) = (
        plane.offset as f32,
        distance_m as f32,
        normal_angle_deg.to_radians().cos() as f32,
    );
    let n = cloud.len();
    let (x, y, z) = (&cloud.x[..n], &cloud.y[..n], &cloud.z[..n]);
    let mut out = Vec::with_capacity(n);
    let mut flags = [0u8; CHUNK];
    for start in (0..n).step_by(CHUNK) {
        let end = (start + CHUNK).min(n);
        let m = end - start;
        let (xs, ys, zs) = (&x[start..end], &y[start..end], &z[start..end]);
        match normals {
            None => {
                for i in 0..m {
                    let dist = (a * xs[i] + b * ys[i] + c * zs[i] + d).abs();
                    flags[i] = u8::from(dist < t);
                }
            }
            Some(nr) => {
                let (nx, ny, nz) = (&nr.x[start..end], &nr.y[start..end], &nr.z[start..end]);
                for i in 0..m {
                    let dist = (a * xs[i] + b * ys[i] + c * zs[i] + d).abs();
                    let cos = (a * nx[i] + b * ny[i] + c * nz[i]).abs();
                    flags[i] = u8::from(dist < t) & u8::from(cos >= cos_min);
                }
            }
        }
        for (i, &f) in flags[..m].iter().enumerate() {
            if f != 0 {
                out.push((start + i) as u32);
            }
        }
    }
    out
}

/// Points flagged per block by [`inliers`].
const CHUNK: usize = 256;

/// The largest plane of `cloud` (see the module docs), or `None` when no hypothesis reaches
/// `min_inliers`.
pub fn ransac_plane(
    cloud: &PointCloud,
    normals: Option<&Normals>,
    cfg: &PlaneConfig,
) -> Result<Option<PlaneFit>> {
    cfg.validate()?;
    let n = cloud.len();
    if n < 3 || n < cfg.min_inliers {
        return Ok(None);
    }
    let mut rng = stream_rng(cfg.seed, "tof/ransac/plane");
    let (t, cos_min) = (
        cfg.distance_m as f32,
        cfg.normal_angle_deg.to_radians().cos() as f32,
    );
    let point = |i: usize| cloud.point(i).map(f64::from);
    let mut best: Option<(usize, Plane)> = None;
    let mut tried = 0usize;
    let mut needed = cfg.max_iterations;
    while tried < needed.min(cfg.max_iterations) {
        let m = BATCH.min(cfg.max_iterations - tried);
        let hypotheses: Vec<Option<Plane>> = (0..m)
            .map(|_| {
                let a = rng.random_range(0..n);
                let b = rng.random_range(0..n);
                let c = rng.random_range(0..n);
                if a == b || b == c || a == c {
                    return None;
                }
                Plane::through(point(a), point(b), point(c))
            })
            .collect();
        tried += m;
        let scoring = if cfg.score_with_normals {
            normals
        } else {
            None
        };
        let scores: Vec<usize> = hypotheses
            .par_iter()
            .map(|h| {
                h.as_ref().map_or(0, |p| {
                    count(cloud, scoring, p, t, cos_min, cfg.score_stride)
                })
            })
            .collect();
        for (h, s) in hypotheses.iter().zip(&scores) {
            if let Some(p) = h
                && best.as_ref().is_none_or(|(bs, _)| s > bs)
            {
                best = Some((*s, *p));
            }
        }
        if let Some((s, _)) = best
            && cfg.probability < 1.0
        {
            let w = s as f64 / n as f64;
            let w3 = w * w * w;
            if w3 >= 1.0 - 1e-12 {
                break;
            }
            if w3 > 0.0 {
                needed = ((1.0 - cfg.probability).ln() / (1.0 - w3).ln())
                    .ceil()
                    .max(1.0)
                    .min(cfg.max_iterations as f64) as usize;
            }
        }
    }
    let Some((score, plane)) = best else {
        return Ok(None);
    };
    if score < cfg.min_inliers {
        return Ok(None);
    }
    // The least-squares refit uses every point within the distance band: the normal test
    // prefers points whose noise tilts their normals toward the hypothesis, which biases the
    // fit by degrees on noisy surfaces.
    // Iterated in a narrower band (see REFIT_BAND).
    let mut refined = plane;
    for _ in 0..REFITS {
        let near = inliers(
            cloud,
            normals,
            &refined,
            REFIT_BAND * cfg.distance_m,
            cfg.normal_angle_deg,
        );
        match Plane::fit(cloud, &near) {
            Some(p) => refined = p,
            None => break,
        }
    }
    let (plane, inliers) = (
        refined,
        inliers(
            cloud,
            normals,
            &refined,
            cfg.distance_m,
            cfg.normal_angle_deg,
        ),
    );
    if inliers.len() < cfg.min_inliers {
        return Ok(None);
    }
    Ok(Some(PlaneFit {
        plane,
        inliers,
        iterations: tried,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> PlaneConfig {
        PlaneConfig {
            distance_m: 0.01,
            normal_angle_deg: 30.0,
            max_iterations: 500,
            probability: 0.999,
            min_inliers: 50,
            score_stride: 1,
            score_with_normals: false,
            seed: 1,
        }
    }

    #[test]
    fn finds_the_dominant_plane_among_clutter_deterministically() {
        let (w, h) = (50usize, 40usize);
        // A floor z = 1.2 − 0.2·y and, on the left third, a box face at z = 0.8.
        let cloud = PointCloud::from_pixels(
            w,
            h,
            (0..w * h).map(|i| {
                let (u, v) = ((i % w) as f32, (i / w) as f32);
                let (x, y) = ((u - 25.0) * 0.01, (v - 20.0) * 0.01);
                let z = if u < 16.0 { 0.8 } else { 1.2 - 0.2 * y };
                (i, [x * z, y * z, z])
            }),
        );
        let a = ransac_plane(&cloud, None, &cfg())
            .expect("ok")
            .expect("found");
        let b = ransac_plane(&cloud, None, &cfg())
            .expect("ok")
            .expect("found");
        assert_eq!(a, b);
        assert!(
            a.inliers.len() > 1300 && a.inliers.len() <= 34 * 40,
            "{} inliers",
            a.inliers.len()
        );
        assert!(
            a.plane.normal[2] < -0.9,
            "toward the camera: {:?}",
            a.plane.normal
        );
        assert!(
            a.iterations < 500,
            "the adaptive stop ended early: {}",
            a.iterations
        );
        let forced = ransac_plane(
            &cloud,
            None,
            &PlaneConfig {
                probability: 1.0,
                ..cfg()
            },
        )
        .expect("ok")
        .expect("found");
        assert_eq!(forced.iterations, 500);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool")
            .install(|| ransac_plane(&cloud, None, &cfg()));
        assert_eq!(one.expect("ok").expect("found"), a);
    }

    #[test]
    fn blocked_inliers_equal_a_plain_filter() {
        // 1000 points (not a multiple of the block) scattered about z = 1, normals of all tilts.
        let h = |i: usize, k: usize| ((i * 7919 + k * 104_729) % 1000) as f32 / 1000.0 - 0.5;
        let cloud = PointCloud::from_pixels(
            40,
            25,
            (0..1000).map(|i| (i, [h(i, 0), h(i, 1), 1.0 + 0.05 * h(i, 2)])),
        );
        let normals = Normals {
            x: (0..1000).map(|i| h(i, 3)).collect(),
            y: (0..1000).map(|i| h(i, 4)).collect(),
            z: (0..1000).map(|i| -1.0 + 0.2 * h(i, 5)).collect(),
            curvature: vec![0.0; 1000],
        };
        let plane =
            Plane::through([0.0, 0.0, 1.0], [1.0, 0.0, 1.01], [0.0, 1.0, 0.99]).expect("plane");
        for nr in [None, Some(&normals)] {
            let got = inliers(&cloud, nr, &plane, 0.01, 20.0);
            let [a, b, c] = plane.normal.map(|v| v as f32);
            let (d, cos_min) = (plane.offset as f32, 20f64.to_radians().cos() as f32);
            let want: Vec<u32> = (0..cloud.len())
                .filter(|&i| {
                    (a * cloud.x[i] + b * cloud.y[i] + c * cloud.z[i] + d).abs() < 0.01
                        && nr
                            .is_none_or(|n| (a * n.x[i] + b * n.y[i] + c * n.z[i]).abs() >= cos_min)
                })
                .map(|i| i as u32)
                .collect();
            assert!(
                !want.is_empty() && want.len() < 1000,
                "{} inliers",
                want.len()
            );
            assert_eq!(got, want);
        }
    }

    #[test]
    fn too_few_points_find_nothing_and_bad_settings_are_errors() {
        let cloud = PointCloud::from_pixels(4, 4, (0..5).map(|i| (i, [i as f32, 0.0, 1.0])));
        assert_eq!(ransac_plane(&cloud, None, &cfg()).expect("ok"), None);
        assert!(
            ransac_plane(
                &cloud,
                None,
                &PlaneConfig {
                    distance_m: f64::NAN,
                    ..cfg()
                }
            )
            .is_err()
        );
    }
}
