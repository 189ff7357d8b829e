//! RANSAC cylinder of known radius on the oriented cloud left after the belt (paper §3.2).
//!
//! **Hypothesis** from two oriented points `(p₁, n₁)`, `(p₂, n₂)`, the second drawn from the
//! first's pixel window (both on one object, most of the time): the axis is `n₁ × n₂`
//! (normals of a cylinder are perpendicular to its axis), each point proposes an axis point
//! `pᵢ − r·nᵢ` (normals face the camera, i.e. outward on the visible side); the two must agree
//! across the axis within `centre_agreement_m`.
//!
//! **Inliers** lie within `inlier_band_m` of the cylinder surface and have a normal within
//! `normal_angle_deg` of the outward radial direction.
//!
//! **Refinement** of the best hypothesis: the axis becomes the direction least represented in
//! the inliers' normals (smallest eigenvector of `Σ n nᵀ`), or the belt normal when
//! `upright_on_belt` is set and a belt was found, the centre the least-squares
//! circle of the known radius through the inliers projected across the axis; the inliers are
//! then recounted, twice.
//!
//! **Acceptance** (the cylinder is the target, not a look-alike): at least `min_inliers`;
//! at least `min_surface_fraction` of the points near the surface are inliers (a box edge is
//! fitted by a strip of each face only);
//! the inliers span at least `min_height_m` along the axis and the top is at most
//! `max_height_m` above the belt; a circle of *free* radius through
//! them has a radius within `radius_tolerance_m` of the known one (this rejects the bottle's
//! 34 mm body); few points lie within the radius just above the top (a bottle's neck); the
//! inliers cover at least `min_arc_deg` around the axis, and the border of the image (within
//! `border_px`) does not cut the cylinder's top (most inliers of its top centimetre away from
//! it: a side cut by the field of view leaves the arc seen, which the known radius fits, and the
//! full height, but a cut top would move the centre); with a belt, the axis is within `max_axis_tilt_deg` of its normal (the target
//! rides upright). A rejected best hypothesis has the points near its surface set aside and
//! the search runs again, up to `max_candidates` times, so a look-alike with more inliers
//! cannot hide the target.
//!
//! **Output.** With a belt, the cylinder stands on it: its height runs from the belt plane up
//! to the highest inlier (parts hidden low down by the hand still count), and its centre of
//! gravity is the axis point half way. Without a belt, the inliers' extent along the axis.

use ct_types::stream_rng;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cloud::PointCloud;
use crate::eigen::smallest_eigenvector;
use crate::error::{Result, check_count, check_range};
use crate::geom::{add_scaled, basis, circle_known_radius, cross, dot, norm, sub, unit};
use crate::normals::Normals;
use crate::plane::Plane;

mod accept;

use accept::judge;

/// Hypotheses drawn and scored together.
const BATCH: usize = 32;

/// Settings of the cylinder search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderConfig {
    /// The known radius of the target, metres.
    pub radius_m: f64,
    /// Largest distance of an inlier from the cylinder surface, metres.
    pub inlier_band_m: f64,
    /// Largest angle between an inlier's normal and the outward radial direction, degrees.
    pub normal_angle_deg: f64,
    /// Largest disagreement across the axis of the two axis points of a hypothesis, metres.
    pub centre_agreement_m: f64,
    /// Half size of the pixel window the second point of a pair is drawn from.
    pub pair_window_px: usize,
    /// Most hypotheses per search.
    pub max_iterations: usize,
    /// Probability of having drawn one all-inlier pair, for the adaptive stop (1 = never stop
    /// early).
    pub probability: f64,
    /// Fewest inliers of an accepted cylinder.
    pub min_inliers: usize,
    /// Least extent of the inliers along the axis, metres.
    pub min_height_m: f64,
    /// Greatest height from the belt (or the lowest inlier) to the top, metres: the target's
    /// known height with room for noise (a bottle's body is taller; its neck may be cut off
    /// by the image border).
    pub max_height_m: f64,
    /// Largest difference between the free-radius fit and the known radius, metres.
    pub radius_tolerance_m: f64,
    /// Largest angle between the axis and the belt normal, degrees (90 = no constraint).
    pub max_axis_tilt_deg: f64,
    /// Least fraction of the points near the surface (those within `[r − 2·band, r + 3 cm]`
    /// of the axis, along the inliers' extent) that are inliers: a box edge fits a cylinder
    /// with a strip of each face, a cylinder's side is nearly all inliers.
    pub min_surface_fraction: f64,
    /// Least arc around the axis covered by the inliers, degrees.
    pub min_arc_deg: f64,
    /// Reject a candidate whose top is cut by the image border: most of the inliers of its top
    /// centimetre within `border_px` of the border; 0 = keep such candidates.
    pub border_px: usize,
    /// Most points allowed within the radius from 1 to 10 cm above the inliers' top, as a
    /// fraction of the inliers (the target ends flat; a bottle goes on into its neck).
    pub max_points_above: f64,
    /// With a belt, refine the centre with the axis set to the belt normal (the target rides
    /// upright; the axis from noisy normals wanders by several degrees). The tilt limit then
    /// applies to the hypotheses.
    pub upright_on_belt: bool,
    /// Best hypotheses examined before giving up.
    pub max_candidates: usize,
    /// Seed of the hypothesis stream.
    pub seed: u64,
}

impl CylinderConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "cylinder.radius_m",
            self.radius_m,
            1e-3..=1.0,
            "a radius between 1 mm and 1 m",
        )?;
        check_range(
            "cylinder.inlier_band_m",
            self.inlier_band_m,
            1e-5..=0.5,
            "a band between 10 µm and 0.5 m",
        )?;
        check_range(
            "cylinder.normal_angle_deg",
            self.normal_angle_deg,
            0.1..=90.0,
            "an angle between 0.1° and 90°",
        )?;
        check_range(
            "cylinder.centre_agreement_m",
            self.centre_agreement_m,
            1e-5..=1.0,
            "a distance between 10 µm and 1 m",
        )?;
        check_count(
            "cylinder.pair_window_px",
            self.pair_window_px,
            1..=50,
            "1 to 50 pixels",
        )?;
        check_count(
            "cylinder.max_iterations",
            self.max_iterations,
            1..=1_000_000,
            "1 to 10⁶ hypotheses",
        )?;
        check_range(
            "cylinder.probability",
            self.probability,
            0.5..=1.0,
            "a probability in [0.5, 1]",
        )?;
        check_count(
            "cylinder.min_inliers",
            self.min_inliers,
            5..=usize::MAX,
            "at least 5 inliers",
        )?;
        check_range(
            "cylinder.min_height_m",
            self.min_height_m,
            0.0..=10.0,
            "0 to 10 m",
        )?;
        check_range(
            "cylinder.max_height_m",
            self.max_height_m,
            self.min_height_m..=10.0,
            "at least min_height_m, at most 10 m",
        )?;
        check_range(
            "cylinder.radius_tolerance_m",
            self.radius_tolerance_m,
            0.0..=1.0,
            "0 to 1 m",
        )?;
        check_range(
            "cylinder.max_axis_tilt_deg",
            self.max_axis_tilt_deg,
            0.0..=90.0,
            "0° to 90°",
        )?;
        check_range(
            "cylinder.min_arc_deg",
            self.min_arc_deg,
            0.0..=360.0,
            "0° to 360°",
        )?;
        check_range(
            "cylinder.max_points_above",
            self.max_points_above,
            0.0..=10.0,
            "a fraction of the inliers in [0, 10]",
        )?;
        check_range(
            "cylinder.min_surface_fraction",
            self.min_surface_fraction,
            0.0..=1.0,
            "a fraction in [0, 1]",
        )?;
        check_count(
            "cylinder.max_candidates",
            self.max_candidates,
            1..=100,
            "1 to 100 candidates",
        )?;
        Ok(())
    }
}

/// A cylinder found by RANSAC.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CylinderFit {
    /// Centre of gravity in the camera frame, metres.
    pub centre: [f64; 3],
    /// Unit axis (away from the belt when there is one, else toward image up).
    pub axis: [f64; 3],
    /// The known radius it was searched with, metres.
    pub radius_m: f64,
    /// Radius of the free-radius least-squares fit, metres.
    pub fitted_radius_m: f64,
    /// Height (see the module docs), metres.
    pub height_m: f64,
    /// Extent of the inliers along the axis, metres.
    pub visible_height_m: f64,
    /// Fraction of the points near the surface that are inliers.
    pub surface_fraction: f64,
    /// Arc covered by the inliers around the axis, degrees.
    pub arc_deg: f64,
    /// Indices of the inliers in the cloud searched.
    pub inliers: Vec<u32>,
    /// Hypotheses tried over all candidates.
    pub iterations: usize,
}

/// Why the best hypothesis of a search was not the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// Fewer than `min_inliers`.
    TooFewInliers,
    /// The inliers span less than `min_height_m`.
    TooShort,
    /// Taller than `max_height_m` from the belt.
    TooTall,
    /// The free-radius fit is off the known radius.
    WrongRadius,
    /// The axis leans away from the belt normal.
    Tilted,
    /// Too few of the points near the surface are inliers (a box edge, not a cylinder).
    NotRound,
    /// The object continues above the cylinder's top within its radius (a bottle's neck).
    ContinuesAbove,
    /// The image border cuts the top: the height, and so the centre, is not seen.
    AtBorder,
    /// The inliers cover too narrow an arc around the axis to tell the radius (an object cut
    /// by the image border, a strip of a larger curve).
    NarrowArc,
}

/// A candidate examined and rejected (for diagnostics and the report).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RejectedCandidate {
    /// Why.
    pub reason: Rejection,
    /// Inliers.
    pub inliers: usize,
    /// Extent along the axis, metres.
    pub visible_height_m: f64,
    /// Free-radius fit, metres (0 if it failed).
    pub fitted_radius_m: f64,
    /// Tilt from the belt normal, degrees (0 without a belt).
    pub tilt_deg: f64,
    /// Fraction of the points near the surface that are inliers.
    pub surface_fraction: f64,
    /// Points within the radius above the top (see [`CylinderConfig::max_points_above`]).
    pub points_above: usize,
    /// Arc covered by the inliers around the axis, degrees.
    pub arc_deg: f64,
    /// A point of its axis, camera frame, metres.
    #[serde(default)]
    pub axis_point: [f64; 3],
    /// Its unit axis (away from the belt when there is one).
    #[serde(default)]
    pub axis: [f64; 3],
}

/// A cylinder model: axis point, unit axis, radius.
#[derive(Clone, Copy, Debug)]
pub(super) struct Model {
    pub(super) origin: [f64; 3],
    pub(super) axis: [f64; 3],
}

/// Inlier test of one point against a model.
#[inline]
fn is_inlier(m: &Model, r: f64, band: f64, cos_min: f64, p: [f64; 3], n: [f64; 3]) -> bool {
    let v = sub(p, m.origin);
    let t = dot(v, m.axis);
    let w = add_scaled(v, -t, m.axis);
    let rho = norm(w);
    if (rho - r).abs() >= band || rho < 1e-9 {
        return false;
    }
    dot(w, n) >= cos_min * rho
}

pub(super) struct Search<'a> {
    pub(super) cloud: &'a PointCloud,
    pub(super) normals: &'a Normals,
    pub(super) cfg: &'a CylinderConfig,
    pub(super) belt: Option<&'a Plane>,
    pub(super) cos_min: f64,
    pub(super) cos_tilt: f64,
}

/// The inlier count of a model over the active points in `f32`, without square roots and
/// without branches (it only ranks hypotheses; the inliers themselves are found in `f64`).
fn fast_count(s: &Search<'_>, m: &Model, active: &[u8]) -> usize {
    let (c, nr) = (s.cloud, s.normals);
    let n = c.len();
    let (x, y, z) = (&c.x[..n], &c.y[..n], &c.z[..n]);
    let (nx, ny, nz, act) = (&nr.x[..n], &nr.y[..n], &nr.z[..n], &active[..n]);
    let [ox, oy, oz] = m.origin.map(|v| v as f32);
    let [ax, ay, az] = m.axis.map(|v| v as f32);
    let (r, band) = (s.cfg.radius_m as f32, s.cfg.inlier_band_m as f32);
    let (lo2, hi2) = ((r - band).max(0.0).powi(2), (r + band).powi(2));
    let c2 = (s.cos_min as f32).powi(2);
    let mut count = 0u32;
    for i in 0..n {
        let (vx, vy, vz) = (x[i] - ox, y[i] - oy, z[i] - oz);
        let t = vx * ax + vy * ay + vz * az;
        let (wx, wy, wz) = (vx - t * ax, vy - t * ay, vz - t * az);
        let rho2 = wx * wx + wy * wy + wz * wz;
        let wn = wx * nx[i] + wy * ny[i] + wz * nz[i];
        let ok = (rho2 > lo2) & (rho2 < hi2) & (wn > 0.0) & (wn * wn >= c2 * rho2) & (act[i] != 0);
        count += u32::from(ok);
    }
    count as usize
}

impl Search<'_> {
    pub(super) fn p(&self, i: usize) -> [f64; 3] {
        self.cloud.point(i).map(f64::from)
    }

    pub(super) fn n(&self, i: usize) -> [f64; 3] {
        self.normals.at(i).map(f64::from)
    }

    fn inliers(&self, m: &Model, active: &[bool]) -> Vec<u32> {
        let (r, band) = (self.cfg.radius_m, self.cfg.inlier_band_m);
        (0..self.cloud.len())
            .filter(|&i| active[i] && is_inlier(m, r, band, self.cos_min, self.p(i), self.n(i)))
            .map(|i| i as u32)
            .collect()
    }

    /// The hypothesis of a pair, if it passes the cheap checks.
    fn hypothesis(&self, i: usize, j: usize) -> Option<Model> {
        let (n1, n2) = (self.n(i), self.n(j));
        let a = cross(n1, n2);
        if norm(a) < 0.17 {
            return None; // normals within 10° of each other: the axis is noise
        }
        let a = unit(a)?;
        if let Some(b) = self.belt
            && dot(a, b.normal).abs() < self.cos_tilt
        {
            return None;
        }
        let r = self.cfg.radius_m;
        let c1 = add_scaled(self.p(i), -r, n1);
        let c2 = add_scaled(self.p(j), -r, n2);
        let d = sub(c1, c2);
        let across = add_scaled(d, -dot(d, a), a);
        if norm(across) > self.cfg.centre_agreement_m {
            return None;
        }
        Some(Model {
            origin: [0, 1, 2].map(|k| 0.5 * (c1[k] + c2[k])),
            axis: a,
        })
    }

    /// Axis from the inliers' normals and centre from the known-radius circle.
    fn refine(&self, m: &Model, inliers: &[u32]) -> Option<Model> {
        let mut s = [0.0f64; 6];
        for &i in inliers {
            let n = self.n(i as usize);
            s[0] += n[0] * n[0];
            s[1] += n[0] * n[1];
            s[2] += n[0] * n[2];
            s[3] += n[1] * n[1];
            s[4] += n[1] * n[2];
            s[5] += n[2] * n[2];
        }
        let (mut a, _) = match self.belt {
            Some(b) if self.cfg.upright_on_belt => (b.normal, [0.0; 3]),
            _ => smallest_eigenvector(&s)?,
        };
        if dot(a, m.axis) < 0.0 {
            a = a.map(|x| -x);
        }
        let (b1, b2) = basis(a);
        let q: Vec<[f64; 2]> = inliers
            .iter()
            .map(|&i| self.p(i as usize))
            .map(|p| [dot(p, b1), dot(p, b2)])
            .collect();
        let c = circle_known_radius(
            &q,
            self.cfg.radius_m,
            [dot(m.origin, b1), dot(m.origin, b2)],
        )?;
        let t = dot(m.origin, a);
        Some(Model {
            origin: [0, 1, 2].map(|k| c[0] * b1[k] + c[1] * b2[k] + t * a[k]),
            axis: a,
        })
    }

    /// RANSAC over the active points: the best model and its inlier count.
    fn ransac(
        &self,
        rng: &mut ct_types::SimRng,
        active: &[bool],
        iterations: &mut usize,
    ) -> Option<(Model, usize)> {
        let mask: &[u8] = &active.iter().map(|&a| u8::from(a)).collect::<Vec<u8>>();
        let candidates: Vec<usize> = (0..self.cloud.len())
            .filter(|&i| active[i] && self.normals.is_valid(i))
            .collect();
        if candidates.len() < self.cfg.min_inliers {
            return None;
        }
        let (w, h) = (self.cloud.width(), self.cloud.height());
        let win = self.cfg.pair_window_px as i32;
        let mut best: Option<(Model, usize)> = None;
        let (mut tried, mut needed) = (0usize, self.cfg.max_iterations);
        while tried < needed.min(self.cfg.max_iterations) {
            let m = BATCH.min(self.cfg.max_iterations - tried);
            let mut pairs = Vec::with_capacity(m);
            for _ in 0..m {
                let i = candidates[rng.random_range(0..candidates.len())];
                let px = self.cloud.pixel[i] as usize;
                let (u, v) = (
                    (px % w) as i32 + rng.random_range(-win..=win),
                    (px / w) as i32 + rng.random_range(-win..=win),
                );
                let j = (u >= 0 && v >= 0 && (u as usize) < w && (v as usize) < h)
                    .then(|| self.cloud.index_at(u as usize, v as usize))
                    .flatten()
                    .filter(|&j| j != i && active[j] && self.normals.is_valid(j));
                pairs.push(j.map(|j| (i, j)));
            }
            tried += m;
            let scored: Vec<Option<(Model, usize)>> = pairs
                .par_iter()
                .map(|p| {
                    p.and_then(|(i, j)| self.hypothesis(i, j))
                        .map(|h| (h, fast_count(self, &h, mask)))
                })
                .collect();
            for (h, s) in scored.into_iter().flatten() {
                if best.as_ref().is_none_or(|(_, bs)| s > *bs) {
                    best = Some((h, s));
                }
            }
            if let Some((_, s)) = best
                && self.cfg.probability < 1.0
            {
                // A pair succeeds when its first point is an inlier and its second lands on
                // the same surface (taken as one chance in two).
                let wr = 0.5 * s as f64 / candidates.len() as f64;
                if wr > 0.0 {
                    needed = ((1.0 - self.cfg.probability).ln() / (1.0 - wr).ln())
                        .ceil()
                        .clamp(1.0, self.cfg.max_iterations as f64)
                        as usize;
                }
            }
        }
        *iterations += tried;
        best
    }
}

/// Outcome of a cylinder search: the target if found, and the candidates rejected on the way.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CylinderSearch {
    /// The accepted cylinder.
    pub found: Option<CylinderFit>,
    /// Candidates rejected before it (or before giving up), best first.
    pub rejected: Vec<RejectedCandidate>,
    /// Hypotheses tried.
    pub iterations: usize,
}

/// Searches `cloud` for a cylinder of the known radius (see the module docs). `belt` is the
/// belt plane when one was found.
pub fn ransac_cylinder(
    cloud: &PointCloud,
    normals: &Normals,
    belt: Option<&Plane>,
    cfg: &CylinderConfig,
) -> Result<CylinderSearch> {
    cfg.validate()?;
    let s = Search {
        cloud,
        normals,
        cfg,
        belt,
        cos_min: cfg.normal_angle_deg.to_radians().cos(),
        cos_tilt: if belt.is_some() {
            cfg.max_axis_tilt_deg.to_radians().cos()
        } else {
            0.0
        },
    };
    let mut out = CylinderSearch::default();
    let mut rng = stream_rng(cfg.seed, "tof/ransac/cylinder");
    let mut active = vec![true; cloud.len()];
    for _ in 0..cfg.max_candidates {
        let Some((model, _)) = s.ransac(&mut rng, &active, &mut out.iterations) else {
            break;
        };
        let mut m = model;
        let mut inl = s.inliers(&m, &active);
        for _ in 0..2 {
            let Some(r) = s.refine(&m, &inl) else { break };
            let again = s.inliers(&r, &active);
            if again.len() < inl.len() / 2 {
                break;
            }
            (m, inl) = (r, again);
        }
        let verdict = judge(&s, &m, &inl);
        match verdict {
            Ok(fit) => {
                out.found = Some(CylinderFit {
                    iterations: out.iterations,
                    ..fit
                });
                return Ok(out);
            }
            Err(rejected) => {
                out.rejected.push(rejected);
                // Set aside every point near this surface (a wider band, any normal).
                let band = 2.0 * cfg.inlier_band_m + 0.01;
                for (i, a) in active.iter_mut().enumerate() {
                    let v = sub(s.p(i), m.origin);
                    let t = dot(v, m.axis);
                    if norm(add_scaled(v, -t, m.axis)) < cfg.radius_m + band {
                        *a = false;
                    }
                }
                for &i in &inl {
                    active[i as usize] = false;
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normals::{NeighbourSearch, NormalConfig, estimate_normals};

    /// A camera at the origin looking along +z at an upright cylinder (axis −y, image up)
    /// of radius `r`, 12 cm tall, standing on a floor plane y = 0.06 (not in the cloud).
    fn cylinder_cloud(r: f32) -> PointCloud {
        let (w, h) = (160usize, 120usize);
        let f = 220.0f32;
        let (cz, top, bottom) = (0.8f32, -0.06f32, 0.06f32);
        PointCloud::from_pixels(
            w,
            h,
            (0..w * h).filter_map(|i| {
                let (rx, ry) = (((i % w) as f32 - 79.5) / f, ((i / w) as f32 - 59.5) / f);
                // Ray (rx, ry, 1)·t meets x² + (z − cz)² = r².
                let (a, b, c) = (rx * rx + 1.0, -2.0 * cz, cz * cz - r * r);
                let disc = b * b - 4.0 * a * c;
                if disc < 0.0 {
                    return None;
                }
                let t = (-b - disc.sqrt()) / (2.0 * a);
                let y = ry * t;
                (y >= top && y <= bottom).then_some((i, [rx * t, y, t]))
            }),
        )
    }

    fn cfg() -> CylinderConfig {
        CylinderConfig {
            radius_m: 0.03,
            inlier_band_m: 0.004,
            normal_angle_deg: 25.0,
            centre_agreement_m: 0.01,
            pair_window_px: 6,
            max_iterations: 400,
            probability: 0.999,
            min_inliers: 50,
            min_height_m: 0.08,
            max_height_m: 0.135,
            radius_tolerance_m: 0.002,
            max_axis_tilt_deg: 15.0,
            min_surface_fraction: 0.6,
            max_points_above: 0.1,
            min_arc_deg: 80.0,
            border_px: 2,
            upright_on_belt: true,
            max_candidates: 3,
            seed: 4,
        }
    }

    #[test]
    fn finds_an_upright_cylinder_of_the_known_radius_and_rejects_a_wider_one() {
        let cloud = cylinder_cloud(0.03);
        let normals = estimate_normals(
            &cloud,
            &NormalConfig {
                k: 10,
                search: NeighbourSearch::Grid { half_window: 3 },
            },
        )
        .expect("normals");
        let belt = Plane {
            normal: [0.0, -1.0, 0.0],
            offset: 0.06,
        };
        let s = ransac_cylinder(&cloud, &normals, Some(&belt), &cfg()).expect("ok");
        let fit = s.found.expect("found");
        let err = norm(sub(fit.centre, [0.0, 0.0, 0.8]));
        assert!(err < 0.002, "centre {:?}, error {err}", fit.centre);
        assert!(fit.axis[1] < -0.99, "axis up (−y): {:?}", fit.axis);
        assert!(
            (fit.height_m - 0.12).abs() < 0.01 && (fit.fitted_radius_m - 0.03).abs() < 0.001,
            "{fit:?}"
        );
        assert_eq!(
            ransac_cylinder(&cloud, &normals, Some(&belt), &cfg())
                .expect("ok")
                .found,
            Some(fit)
        );

        let wide = cylinder_cloud(0.034);
        let normals = estimate_normals(
            &wide,
            &NormalConfig {
                k: 10,
                search: NeighbourSearch::Grid { half_window: 3 },
            },
        )
        .expect("normals");
        let s = ransac_cylinder(&wide, &normals, Some(&belt), &cfg()).expect("ok");
        assert!(
            s.found.is_none(),
            "a 34 mm cylinder is not the 30 mm target: {:?}",
            s.found
        );
        assert!(
            s.rejected
                .iter()
                .any(|r| r.reason == Rejection::WrongRadius),
            "{:?}",
            s.rejected
        );
    }
}
