//! The obstacle (paper §3.1 end and §3.2 start): the conveyor belt's plane, its 3-D bounding
//! box, and the removal of the points inside it.
//!
//! **What the box encloses.** Axis 0 runs along the belt (the major in-plane direction of
//! the plane's inliers), axis 1 across it, axis 2 along the plane normal toward the camera
//! (up, out of the belt). In the plane the box spans the inliers (trimmed by 0.2 % at each
//! end against stray points) grown by `footprint_margin_m` on every side, so that it holds
//! the frame's rim beside the belt. Along the normal it runs from `clearance_above_m` above
//! the belt surface down to the lowest point seen below the surface inside that footprint
//! (the frame's sides, as far down as the range threshold let them be seen; never less than
//! `min_depth_m` below the surface, never more than `max_depth_m`). It is the region the hand
//! must not enter; objects standing on the belt lie above it except for their lowest
//! `clearance_above_m`.

use serde::{Deserialize, Serialize};

use crate::cloud::PointCloud;
use crate::error::{Result, check_range};
use crate::normals::Normals;
use crate::plane::{Plane, PlaneConfig, ransac_plane};

/// An oriented box in the camera frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrientedBox {
    /// Centre, metres.
    pub centre: [f64; 3],
    /// Unit axes (rows), right-handed.
    pub axes: [[f64; 3]; 3],
    /// Half extents along the axes, metres.
    pub half_extents: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl OrientedBox {
    /// Whether `p` lies inside the box grown by `tolerance_m` on every side.
    #[inline]
    pub fn contains(&self, p: [f64; 3], tolerance_m: f64) -> bool {
        let d = [
            p[0] - self.centre[0],
            p[1] - self.centre[1],
            p[2] - self.centre[2],
        ];
        (0..3).all(|k| dot(d, self.axes[k]).abs() <= self.half_extents[k] + tolerance_m)
    }

    /// The eight corners.
    pub fn corners(&self) -> [[f64; 3]; 8] {
        let mut out = [[0.0; 3]; 8];
        for (c, o) in out.iter_mut().enumerate() {
            let s = [
                (c & 1) as f64 * 2.0 - 1.0,
                ((c >> 1) & 1) as f64 * 2.0 - 1.0,
                ((c >> 2) & 1) as f64 * 2.0 - 1.0,
            ];
            for (k, ok) in o.iter_mut().enumerate() {
                *ok = self.centre[k]
                    + (0..3)
                        .map(|a| s[a] * self.half_extents[a] * self.axes[a][k])
                        .sum::<f64>();
            }
        }
        out
    }
}

/// Settings of the belt search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeltConfig {
    /// The RANSAC plane search.
    pub plane: PlaneConfig,
    /// Growth of the footprint beyond the plane's inliers, metres.
    pub footprint_margin_m: f64,
    /// Top of the box above the belt surface, metres.
    pub clearance_above_m: f64,
    /// Least depth of the box below the surface, metres.
    pub min_depth_m: f64,
    /// Most depth of the box below the surface, metres.
    pub max_depth_m: f64,
    /// Points within this distance outside the box are removed with it, metres.
    pub removal_tolerance_m: f64,
}

impl BeltConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.plane.validate()?;
        check_range(
            "belt.footprint_margin_m",
            self.footprint_margin_m,
            0.0..=1.0,
            "0 to 1 m",
        )?;
        check_range(
            "belt.clearance_above_m",
            self.clearance_above_m,
            0.0..=0.5,
            "0 to 0.5 m",
        )?;
        check_range(
            "belt.min_depth_m",
            self.min_depth_m,
            0.0..=10.0,
            "0 to 10 m",
        )?;
        check_range(
            "belt.max_depth_m",
            self.max_depth_m,
            self.min_depth_m..=10.0,
            "min_depth_m to 10 m",
        )?;
        check_range(
            "belt.removal_tolerance_m",
            self.removal_tolerance_m,
            0.0..=0.5,
            "0 to 0.5 m",
        )?;
        Ok(())
    }
}

/// The conveyor belt: its plane and bounding box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeltBox {
    /// The belt surface, normal toward the camera.
    pub plane: Plane,
    /// The obstacle box (see the module docs).
    pub bbox: OrientedBox,
    /// Points on the belt surface (the plane's inliers).
    pub surface_points: usize,
    /// Points below the surface inside the footprint (the frame as seen).
    pub frame_points: usize,
    /// RANSAC hypotheses tried.
    pub iterations: usize,
}

/// The value at fraction `q` of the sorted `v`.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Finds the belt (the largest plane with normals consistent with it) and its box.
pub fn find_belt(
    cloud: &PointCloud,
    normals: &Normals,
    cfg: &BeltConfig,
) -> Result<Option<BeltBox>> {
    cfg.validate()?;
    let Some(fit) = ransac_plane(cloud, Some(normals), &cfg.plane)? else {
        return Ok(None);
    };
    let n = fit.plane.normal;
    let p = |i: usize| cloud.point(i).map(f64::from);
    let c = cloud
        .centroid(fit.inliers.iter().map(|&i| i as usize))
        .unwrap_or([0.0; 3]);
    // In-plane principal direction of the inliers.
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = {
        let v = cross(n, helper);
        let l = dot(v, v).sqrt();
        v.map(|x| x / l)
    };
    let t2 = cross(n, t1);
    let (mut s11, mut s12, mut s22) = (0.0, 0.0, 0.0);
    for &i in &fit.inliers {
        let q = p(i as usize);
        let d = [q[0] - c[0], q[1] - c[1], q[2] - c[2]];
        let (a, b) = (dot(d, t1), dot(d, t2));
        s11 += a * a;
        s12 += a * b;
        s22 += b * b;
    }
    let theta = 0.5 * (2.0 * s12).atan2(s11 - s22);
    let e0 = [0, 1, 2].map(|k| theta.cos() * t1[k] + theta.sin() * t2[k]);
    let e1 = cross(n, e0);
    let along = |e: [f64; 3]| -> Vec<f64> {
        fit.inliers
            .iter()
            .map(|&i| {
                let q = p(i as usize);
                dot([q[0] - c[0], q[1] - c[1], q[2] - c[2]], e)
            })
            .collect()
    };
    let (mut a0, mut a1) = (along(e0), along(e1));
    let trim = 0.002;
    let lo = [
        quantile(&mut a0, trim) - cfg.footprint_margin_m,
        quantile(&mut a1, trim) - cfg.footprint_margin_m,
    ];
    let hi = [
        quantile(&mut a0, 1.0 - trim) + cfg.footprint_margin_m,
        quantile(&mut a1, 1.0 - trim) + cfg.footprint_margin_m,
    ];
    // The frame: points below the surface inside the footprint.
    let mut bottom = -cfg.min_depth_m;
    let mut frame_points = 0;
    for i in 0..cloud.len() {
        let q = p(i);
        let h = fit.plane.distance(q);
        if h >= -cfg.plane.distance_m || h < -cfg.max_depth_m {
            continue;
        }
        let d = [q[0] - c[0], q[1] - c[1], q[2] - c[2]];
        let (u, v) = (dot(d, e0), dot(d, e1));
        if u >= lo[0] && u <= hi[0] && v >= lo[1] && v <= hi[1] {
            frame_points += 1;
            bottom = f64::min(bottom, h);
        }
    }
    let top = cfg.clearance_above_m;
    // The centroid lies on the plane up to noise; put the box's reference exactly on it.
    let c_on = {
        let h = fit.plane.distance(c);
        [c[0] - h * n[0], c[1] - h * n[1], c[2] - h * n[2]]
    };
    let (m0, m1, m2) = (
        (lo[0] + hi[0]) / 2.0,
        (lo[1] + hi[1]) / 2.0,
        (top + bottom) / 2.0,
    );
    let centre = [0, 1, 2].map(|k| c_on[k] + m0 * e0[k] + m1 * e1[k] + m2 * n[k]);
    let bbox = OrientedBox {
        centre,
        axes: [e0, e1, n],
        half_extents: [
            (hi[0] - lo[0]) / 2.0,
            (hi[1] - lo[1]) / 2.0,
            (top - bottom) / 2.0,
        ],
    };
    Ok(Some(BeltBox {
        plane: fit.plane,
        bbox,
        surface_points: fit.inliers.len(),
        frame_points,
        iterations: fit.iterations,
    }))
}

/// Flags (per point) the points outside the belt's box grown by the removal tolerance.
pub fn outside_box(cloud: &PointCloud, belt: &BeltBox, tolerance_m: f64) -> Vec<bool> {
    (0..cloud.len())
        .map(|i| {
            !belt
                .bbox
                .contains(cloud.point(i).map(f64::from), tolerance_m)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normals::{NeighbourSearch, NormalConfig, estimate_normals};

    #[test]
    fn a_slab_seen_from_above_gives_a_box_around_its_top_and_sides() {
        // Camera at the origin looking along +z at a belt top z = 1 (|x| ≤ 0.3, |y| ≤ 0.15),
        // with its front side (y = 0.15 face) not visible; a "frame" strip below it seen at
        // z = 1.1 beside the belt (0.15 < y < 0.185) and the background beyond reach.
        let (w, h) = (120usize, 80usize);
        let f = 100.0;
        let pts = (0..w * h).filter_map(|i| {
            let (u, v) = ((i % w) as f32 - 59.5, (i / w) as f32 - 39.5);
            let (rx, ry) = (u / f, v / f);
            let (x, y) = (rx, ry);
            if x.abs() <= 0.3 && y.abs() <= 0.15 {
                return Some((i, [x, y, 1.0]));
            }
            let (x2, y2) = (rx * 1.1, ry * 1.1);
            (x2.abs() <= 0.3 && y2 > 0.15 && y2 < 0.185).then_some((i, [x2, y2, 1.1]))
        });
        let cloud = PointCloud::from_pixels(w, h, pts);
        let normals = estimate_normals(
            &cloud,
            &NormalConfig {
                k: 10,
                search: NeighbourSearch::Grid { half_window: 3 },
            },
        )
        .expect("normals");
        let cfg = BeltConfig {
            plane: PlaneConfig {
                distance_m: 0.01,
                normal_angle_deg: 25.0,
                max_iterations: 200,
                probability: 0.999,
                min_inliers: 100,
                score_stride: 1,
                score_with_normals: false,
                seed: 2,
            },
            footprint_margin_m: 0.03,
            clearance_above_m: 0.01,
            min_depth_m: 0.03,
            max_depth_m: 1.0,
            removal_tolerance_m: 0.01,
        };
        let belt = find_belt(&cloud, &normals, &cfg)
            .expect("ok")
            .expect("belt");
        let b = &belt.bbox;
        assert!(
            b.axes[0][0].abs() > 0.99,
            "axis 0 along the belt's length: {:?}",
            b.axes[0]
        );
        assert!(
            (b.half_extents[0] - 0.33).abs() < 0.01 && (b.half_extents[1] - 0.18).abs() < 0.01,
            "{:?}",
            b.half_extents
        );
        assert!(
            (b.half_extents[2] - 0.055).abs() < 0.002,
            "from 1 cm above to the frame 10 cm below: {:?}",
            b.half_extents
        );
        assert!(b.contains([0.0, 0.0, 1.0], 0.0) && b.contains([0.0, 0.16, 1.1], 0.0));
        assert!(
            !b.contains([0.0, 0.0, 0.95], 0.0),
            "5 cm above the belt is free"
        );
        let keep = outside_box(&cloud, &belt, cfg.removal_tolerance_m);
        assert!(
            keep.iter().all(|k| !k),
            "every point of belt and frame is removed"
        );
        for c in b.corners() {
            let d = [c[0] - b.centre[0], c[1] - b.centre[1], c[2] - b.centre[2]];
            assert!((dot(d, d).sqrt() - dot(b.half_extents, b.half_extents).sqrt()).abs() < 1e-9);
        }
    }
}
