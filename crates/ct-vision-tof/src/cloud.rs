//! The organised point cloud of a frame (paper §3.1: the global threshold at the arm's reach,
//! then the points through the intrinsics).
//!
//! The SR4000 measures the **radial** distance `d` along each pixel's ray, so a pixel with
//! unit ray `r̂` sees the point `d·r̂` (not `(x/z·z, y/z·z, z)` with `z = d`). Points keep the
//! pixel they came from, so that neighbour search can run on the image grid and removed points
//! can be blanked in the grey image.

use crate::frame::{Rays, TofFrame};

/// Marks a pixel without a point in [`PointCloud::index_of_pixel`].
pub const NO_POINT: u32 = u32::MAX;

/// An organised point cloud in the camera frame (OpenCV axes), structure of arrays.
///
/// **Invariant:** `x`, `y`, `z` and `pixel` have one entry per point, in increasing pixel
/// order; `index[pixel[i]] == i` and every other entry of `index` is [`NO_POINT`].
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud {
    width: usize,
    height: usize,
    /// `x` of each point, metres.
    pub x: Vec<f32>,
    /// `y` of each point, metres.
    pub y: Vec<f32>,
    /// `z` of each point, metres.
    pub z: Vec<f32>,
    /// Row-major pixel index of each point.
    pub pixel: Vec<u32>,
    index: Vec<u32>,
}

impl PointCloud {
    /// The points of `frame` measured (distance `> 0`) within `max_range_m` along their rays
    /// and with a confidence of at least `min_confidence`.
    pub fn from_frame(
        frame: &TofFrame,
        rays: &Rays,
        max_range_m: f32,
        min_confidence: f32,
    ) -> Self {
        let (w, h) = (rays.width(), rays.height());
        let d = frame.distance.as_slice();
        let c = frame.confidence.as_slice();
        Self::from_pixels(
            w,
            h,
            (0..w * h)
                .filter(|&i| d[i] > 0.0 && d[i] <= max_range_m && c[i] >= min_confidence)
                .map(|i| {
                    let r = rays.at(i);
                    (i, [r[0] * d[i], r[1] * d[i], r[2] * d[i]])
                }),
        )
    }

    /// A cloud from `(pixel index, point)` pairs in increasing pixel order on a
    /// `width × height` grid (pairs out of order or outside the grid are skipped).
    pub fn from_pixels(
        width: usize,
        height: usize,
        points: impl IntoIterator<Item = (usize, [f32; 3])>,
    ) -> Self {
        let mut cloud = Self {
            width,
            height,
            x: Vec::new(),
            y: Vec::new(),
            z: Vec::new(),
            pixel: Vec::new(),
            index: vec![NO_POINT; width * height],
        };
        for (i, p) in points {
            if i >= width * height || cloud.pixel.last().is_some_and(|&last| last as usize >= i) {
                continue;
            }
            cloud.index[i] = cloud.x.len() as u32;
            cloud.x.push(p[0]);
            cloud.y.push(p[1]);
            cloud.z.push(p[2]);
            cloud.pixel.push(i as u32);
        }
        cloud
    }

    /// The points whose `keep` flag is set, still organised on the same grid.
    pub fn subset(&self, keep: &[bool]) -> Self {
        Self::from_pixels(
            self.width,
            self.height,
            (0..self.len())
                .filter(|&i| keep.get(i).copied().unwrap_or(false))
                .map(|i| (self.pixel[i] as usize, self.point(i))),
        )
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the cloud has no point.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Grid width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Grid height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Point `i`.
    #[inline]
    pub fn point(&self, i: usize) -> [f32; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }

    /// The point seen at pixel `(u, v)`, if any.
    #[inline]
    pub fn index_at(&self, u: usize, v: usize) -> Option<usize> {
        let i = *self.index.get(v * self.width + u)?;
        (i != NO_POINT).then_some(i as usize)
    }

    /// Per pixel (row-major): the index of its point or [`NO_POINT`].
    pub fn index_of_pixel(&self) -> &[u32] {
        &self.index
    }

    /// Centroid of the points `ids`, or `None` for none.
    pub fn centroid(&self, ids: impl IntoIterator<Item = usize>) -> Option<[f64; 3]> {
        let (mut s, mut n) = ([0.0f64; 3], 0usize);
        for i in ids {
            s[0] += f64::from(self.x[i]);
            s[1] += f64::from(self.y[i]);
            s[2] += f64::from(self.z[i]);
            n += 1;
        }
        (n > 0).then(|| s.map(|v| v / n as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::TofCalibration;
    use ct_types::{CameraIntrinsics, Image};

    #[test]
    fn radial_distance_becomes_a_point_at_that_distance_along_the_ray() {
        let calib = TofCalibration {
            intrinsics: CameraIntrinsics::ideal(20, 10, 10.0),
            ambiguity_range_m: 5.0,
        };
        let rays = Rays::new(&calib);
        let mut distance = Image::filled(20, 10, 1.0f32);
        distance.set(0, 0, 0.0);
        distance.set(5, 5, 3.0);
        let frame = TofFrame {
            distance,
            amplitude: Image::filled(20, 10, 1.0),
            confidence: Image::filled(20, 10, 1.0),
        };
        let cloud = PointCloud::from_frame(&frame, &rays, 2.0, 0.5);
        assert_eq!(
            cloud.len(),
            200 - 2,
            "no return and beyond reach are dropped"
        );
        assert_eq!(cloud.index_at(0, 0), None);
        assert_eq!(cloud.index_at(5, 5), None);
        let i = cloud.index_at(19, 9).expect("corner");
        let p = cloud.point(i);
        let norm = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((norm - 1.0).abs() < 1e-6, "radial 1 m, got |p| = {norm}");
        assert!(
            p[2] < 0.75,
            "a corner pixel's z is well below its radial distance: {}",
            p[2]
        );
        let keep: Vec<bool> = (0..cloud.len()).map(|i| i % 2 == 0).collect();
        let half = cloud.subset(&keep);
        assert_eq!(half.len(), cloud.len().div_ceil(2));
        for i in 0..half.len() {
            assert_eq!(half.index_of_pixel()[half.pixel[i] as usize] as usize, i);
        }
    }
}
