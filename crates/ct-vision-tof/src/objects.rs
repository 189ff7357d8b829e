//! The objects standing on the belt, as boxes: what is left above the belt once its box (and
//! the robot's own arm) is removed, split into depth clusters ([`depth_clusters`]), each
//! bounded by a box with the belt's axes from the belt's surface up to its highest point.
//! The arm's controller keeps out of every one but the target's, so a look-alike riding beside
//! the tracked cylinder is not struck (not in the paper, whose only obstacle is the belt).
//!
//! What a box encloses: the points the camera sees. The far side of an object is hidden, so a
//! box is short of the object along the viewing direction by up to the object's depth; the
//! controller's margin has to cover that. A cluster that does not reach down to the belt (a
//! part of the arm the self-filter missed, a hand over the belt) or whose footprint lies off
//! the belt is not an object on the belt and gets no box.

use serde::{Deserialize, Serialize};

use crate::belt::{BeltBox, OrientedBox};
use crate::cloud::PointCloud;
use crate::error::{Result, check_range};
use crate::geom::{add_scaled, dot, sub};
use crate::segment::depth_clusters;

/// How objects on the belt are boxed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObjectConfig {
    /// Neighbouring points closer than this are one object, metres.
    pub cluster_jump_m: f64,
    /// Fewest points of an object.
    pub min_points: usize,
    /// An object's lowest point is at most this far above the belt, metres.
    pub max_lift_m: f64,
    /// Points lower than this above the belt are not the object's, metres (belt noise).
    pub min_height_m: f64,
}

impl Default for ObjectConfig {
    fn default() -> Self {
        Self { cluster_jump_m: 0.02, min_points: 30, max_lift_m: 0.03, min_height_m: 0.01 }
    }
}

impl ObjectConfig {
    /// Checks every setting is in its range.
    pub fn validate(&self) -> Result<()> {
        check_range("objects.cluster_jump_m", self.cluster_jump_m, 1e-4..=0.5, "a jump between 0.1 mm and 50 cm")?;
        check_range("objects.min_points", self.min_points as f64, 1.0..=1e6, "at least one point")?;
        check_range("objects.max_lift_m", self.max_lift_m, 0.0..=1.0, "a height up to 1 m")?;
        check_range("objects.min_height_m", self.min_height_m, 0.0..=0.5, "a height up to 50 cm")
    }
}

/// One object on the belt.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeltObject {
    /// Its box in the camera frame (the belt's axes; the third is the belt's normal, up).
    pub bbox: OrientedBox,
    /// Points in it.
    pub points: usize,
}

/// The objects on `belt` among the points `rest` (the cloud without the belt's box).
pub fn objects_on_belt(rest: &PointCloud, belt: &BeltBox, cfg: &ObjectConfig) -> Result<Vec<BeltObject>> {
    cfg.validate()?;
    let (label, n) = depth_clusters(rest, cfg.cluster_jump_m);
    let b = &belt.bbox;
    let [e0, e1, up] = b.axes;
    // Per cluster: min/max along the belt's two axes, lowest and highest height, points.
    let mut acc = vec![([f64::INFINITY; 2], [f64::NEG_INFINITY; 2], f64::INFINITY, f64::NEG_INFINITY, 0usize); n];
    for (i, &px) in rest.pixel.iter().enumerate() {
        let q = rest.point(i).map(f64::from);
        let h = belt.plane.distance(q);
        if h < cfg.min_height_m {
            continue;
        }
        let d = sub(q, b.centre);
        let (u, v) = (dot(d, e0), dot(d, e1));
        let a = &mut acc[label[px as usize] as usize];
        a.0 = [a.0[0].min(u), a.0[1].min(v)];
        a.1 = [a.1[0].max(u), a.1[1].max(v)];
        a.2 = a.2.min(h);
        a.3 = a.3.max(h);
        a.4 += 1;
    }
    // The belt's reference height: its box centre's height above the plane.
    let h_centre = belt.plane.distance(b.centre);
    Ok(acc
        .into_iter()
        .filter(|(lo, hi, low, _, count)| {
            *count >= cfg.min_points
                && *low <= cfg.max_lift_m
                // Its footprint's centre over the belt.
                && ((lo[0] + hi[0]) / 2.0).abs() <= b.half_extents[0]
                && ((lo[1] + hi[1]) / 2.0).abs() <= b.half_extents[1]
        })
        .map(|(lo, hi, _, top, count)| {
            let (mu, mv, mh) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, top / 2.0);
            let centre = add_scaled(add_scaled(add_scaled(b.centre, mu, e0), mv, e1), mh - h_centre, up);
            BeltObject {
                bbox: OrientedBox {
                    centre,
                    axes: b.axes,
                    half_extents: [((hi[0] - lo[0]) / 2.0).max(1e-3), ((hi[1] - lo[1]) / 2.0).max(1e-3), (top / 2.0).max(1e-3)],
                },
                points: count,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane::Plane;

    /// A belt plane z = 1 seen by a camera at the origin (its normal toward the camera), and
    /// objects as the faces the camera sees: each a grid of points 5 mm apart, `width` wide
    /// along x at `(x, y)`, from `low` to `high` above the belt, one image column per x step
    /// and one image row per height step, side by side in the image.
    fn scene(faces: &[([f32; 2], f32, f32, f32)]) -> (PointCloud, BeltBox) {
        let (w, h) = (160usize, 60usize);
        let mut points = Vec::new();
        let mut u0 = 0usize;
        for &(c, width, low, high) in faces {
            let (nu, nv) = ((width / 0.005) as usize + 1, ((high - low) / 0.005) as usize + 1);
            for v in 0..nv {
                for u in 0..nu {
                    let height = high - v as f32 * 0.005;
                    points.push(((h - 1 - v) * w + u0 + u, [c[0] - width / 2.0 + u as f32 * 0.005, c[1], 1.0 - height]));
                }
            }
            u0 += nu + 5;
        }
        points.sort_by_key(|p| p.0);
        let belt = BeltBox {
            plane: Plane { normal: [0.0, 0.0, -1.0], offset: 1.0 },
            bbox: OrientedBox { centre: [0.0, 0.0, 1.1], axes: [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]], half_extents: [0.4, 0.2, 0.1] },
            surface_points: 0,
            frame_points: 0,
            iterations: 0,
        };
        (PointCloud::from_pixels(w, h, points), belt)
    }

    #[test]
    fn an_object_standing_on_the_belt_gets_a_box_from_the_belt_to_its_top() {
        let (cloud, belt) = scene(&[([0.1, 0.05], 0.06, 0.0, 0.12)]);
        let objects = objects_on_belt(&cloud, &belt, &ObjectConfig::default()).expect("valid");
        assert_eq!(objects.len(), 1, "{objects:?}");
        let o = objects[0].bbox;
        assert!((o.centre[0] - 0.1).abs() < 1e-4 && (o.centre[1] - 0.05).abs() < 1e-4, "{o:?}");
        // From the belt (z = 1) up to the top (z = 0.88): centre z 0.94, half height 0.06.
        assert!((o.centre[2] - 0.94).abs() < 1e-4 && (o.half_extents[2] - 0.06).abs() < 1e-4, "{o:?}");
        assert!((o.half_extents[0] - 0.03).abs() < 1e-4, "{o:?}");
    }

    #[test]
    fn something_floating_over_the_belt_or_beside_it_is_no_object_on_it() {
        // A hand 8–12 cm over the belt, an object off the belt's footprint (y = 0.3), and a
        // speck of a few points.
        let (cloud, belt) = scene(&[([0.0, 0.0], 0.06, 0.08, 0.12), ([-0.2, 0.3], 0.06, 0.0, 0.1), ([0.3, 0.0], 0.01, 0.0, 0.01)]);
        let objects = objects_on_belt(&cloud, &belt, &ObjectConfig::default()).expect("valid");
        assert!(objects.is_empty(), "{objects:?}");
        assert!(ObjectConfig { cluster_jump_m: 0.0, ..ObjectConfig::default() }.validate().is_err());
    }
}
