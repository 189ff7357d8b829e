//! Posed cameras, and how an output image maps onto the ideal pinhole the rasterizer draws.
//!
//! **Convention (OpenCV):** the camera frame has `+x` right, `+y` down the image and `+z`
//! forward; the centre of pixel `(x, y)` is at continuous coordinates `(x, y)`. Points are
//! named by frame (`point_in_camera`), transforms `a_from_b`.
//!
//! The rasterizer only draws ideal pinholes, where straight lines stay straight. A distorted
//! camera is rendered as a larger undistorted view that covers every ray of the distorted
//! image. Each distorted pixel's ray crosses that view at a fractional position; of the
//! triangles drawn at the four samples around it, the nearest whose edge functions contain
//! the crossing is the surface, evaluated exactly along the pixel's own ray (see
//! `PixelMap`). Silhouettes, depth and normals are therefore exact for distorted cameras
//! too; only a sliver narrower than a sample spacing can slip between the four samples.

use ct_types::{CameraIntrinsics, Iso3};

use crate::error::{RenderError, check_pose};

/// A camera in the world: intrinsics (OpenCV pinhole plus radial-tangential distortion) and
/// its pose `world_from_camera`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Pinhole intrinsics and distortion.
    pub intrinsics: CameraIntrinsics,
    /// Pose of the camera frame (OpenCV axes) in the world.
    pub world_from_camera: Iso3,
}

impl Camera {
    /// A camera, after checking that the intrinsics can exist and the pose is finite; `name`
    /// is used in error messages.
    pub fn new(name: &str, intrinsics: CameraIntrinsics, world_from_camera: Iso3) -> Result<Self, RenderError> {
        intrinsics.validate().map_err(|source| RenderError::Camera { sensor: name.to_string(), source })?;
        check_pose(|| format!("sensor {name:?}"), &world_from_camera)?;
        Ok(Self { intrinsics, world_from_camera })
    }

    /// `camera_from_world`.
    pub fn camera_from_world(&self) -> Iso3 {
        self.world_from_camera.inverse()
    }
}

/// An undistorted pinhole with its own image size: what the rasterizer draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Pinhole {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl Pinhole {
    /// The pinhole part of `k`, ignoring distortion.
    pub fn of(k: &CameraIntrinsics) -> Self {
        Self { width: k.width as usize, height: k.height as usize, fx: k.fx, fy: k.fy, cx: k.cx, cy: k.cy }
    }

    /// Normalised image coordinates (`x/z`, `y/z`) of pixel coordinates `(u, v)`.
    #[inline]
    pub fn normalized(&self, u: f64, v: f64) -> [f64; 2] {
        [(u - self.cx) / self.fx, (v - self.cy) / self.fy]
    }

    /// The normalised rays of its pixel grid, for hot loops.
    #[inline]
    pub fn rays(&self) -> RayGrid {
        RayGrid { ax: (1.0 / self.fx) as f32, bx: (-self.cx / self.fx) as f32, ay: (1.0 / self.fy) as f32, by: (-self.cy / self.fy) as f32 }
    }

    /// Pixel coordinates of normalised image coordinates.
    #[inline]
    pub fn pixel(&self, x: f64, y: f64) -> [f64; 2] {
        [self.fx * x + self.cx, self.fy * y + self.cy]
    }
}

/// Normalised rays of a pixel grid: pixel `(u, v)` looks along `(u·ax + bx, v·ay + by, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RayGrid {
    pub ax: f32,
    pub bx: f32,
    pub ay: f32,
    pub by: f32,
}

impl RayGrid {
    /// The ray of pixel `(u, v)`.
    #[inline]
    pub fn at(&self, u: usize, v: usize) -> [f32; 2] {
        [u as u32 as f32 * self.ax + self.bx, v as u32 as f32 * self.ay + self.by]
    }
}

/// How the pixels of an output image sample the raster of a [`Pinhole`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum PixelMap {
    /// Output pixel `(x, y)` is raster pixel `(x, y)`, along the pinhole's own ray.
    Identity,
    /// Output pixel `i` looks along normalised ray `ray[i]`, which crosses the raster at
    /// `position[i]`; the triangles drawn at the raster pixels around that point are
    /// candidates, and the nearest one containing it wins.
    Table {
        /// Continuous raster coordinates per output pixel (outside the raster: negative).
        position: Vec<[f32; 2]>,
        /// Normalised ray (`x/z`, `y/z`) per output pixel.
        ray: Vec<[f32; 2]>,
    },
}

/// The raster an output camera needs and how its pixels sample it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ViewPlan {
    /// Output image width.
    pub width: usize,
    /// Output image height.
    pub height: usize,
    /// The undistorted view to rasterize.
    pub raster: Pinhole,
    /// Output pixel → raster pixel and ray.
    pub map: PixelMap,
}

impl ViewPlan {
    /// The normalised ray of output pixel `(x, y)`.
    #[cfg(test)]
    pub fn ray(&self, x: usize, y: usize) -> [f32; 2] {
        match &self.map {
            PixelMap::Identity => {
                let r = self.raster.normalized(x as f64, y as f64);
                [r[0] as f32, r[1] as f32]
            }
            PixelMap::Table { ray, .. } => ray[y * self.width + x],
        }
    }

    /// The raster pixel that output pixel `(x, y)` looks up, if any.
    #[cfg(test)]
    pub fn source(&self, x: usize, y: usize) -> Option<usize> {
        match &self.map {
            PixelMap::Identity => Some(y * self.raster.width + x),
            PixelMap::Table { position, .. } => {
                let [u, v] = position[y * self.width + x];
                (u >= 0.0 && v >= 0.0).then(|| (v.round() as usize) * self.raster.width + u.round() as usize)
            }
        }
    }
}

/// Largest side of the undistorted view drawn for a distorted camera, as a multiple of the
/// output size.
const MAX_UNDISTORTED_SCALE: f64 = 3.0;

/// The plan for a camera: the identity for an undistorted one, an undistorted cover for a
/// distorted one.
pub(crate) fn plan_view(name: &str, k: &CameraIntrinsics) -> Result<ViewPlan, RenderError> {
    let (width, height) = (k.width as usize, k.height as usize);
    if k.distortion.is_none() {
        return Ok(ViewPlan { width, height, raster: Pinhole::of(k), map: PixelMap::Identity });
    }
    let out = Pinhole::of(k);
    let mut ray = Vec::with_capacity(width * height);
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for v in 0..height {
        for u in 0..width {
            let [xd, yd] = out.normalized(u as f64, v as f64);
            let (x, y) = k.distortion.remove(xd, yd);
            if !(x.is_finite() && y.is_finite()) {
                return Err(RenderError::DistortionTooStrong { sensor: name.to_string(), width: u64::MAX, height: u64::MAX });
            }
            x_min = x_min.min(x);
            x_max = x_max.max(x);
            y_min = y_min.min(y);
            y_max = y_max.max(y);
            ray.push([x, y]);
        }
    }
    // One pixel of margin on every side keeps nearest lookups inside the raster.
    let raster_w = ((x_max - x_min) * k.fx).ceil() + 3.0;
    let raster_h = ((y_max - y_min) * k.fy).ceil() + 3.0;
    if raster_w > MAX_UNDISTORTED_SCALE * width as f64 || raster_h > MAX_UNDISTORTED_SCALE * height as f64 {
        return Err(RenderError::DistortionTooStrong { sensor: name.to_string(), width: raster_w as u64, height: raster_h as u64 });
    }
    let raster = Pinhole {
        width: raster_w as usize,
        height: raster_h as usize,
        fx: k.fx,
        fy: k.fy,
        cx: 1.0 - x_min * k.fx,
        cy: 1.0 - y_min * k.fy,
    };
    let position = ray
        .iter()
        .map(|&[x, y]| {
            let [u, v] = raster.pixel(x, y);
            // One pixel of margin keeps every 2×2 neighbourhood inside the raster.
            if u >= 0.0 && v >= 0.0 && u <= raster.width as f64 - 2.0 && v <= raster.height as f64 - 2.0 { [u as f32, v as f32] } else { [-1.0, -1.0] }
        })
        .collect();
    let ray = ray.into_iter().map(|[x, y]| [x as f32, y as f32]).collect();
    Ok(ViewPlan { width, height, raster, map: PixelMap::Table { position, ray } })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::{Distortion, Point3};

    #[test]
    fn undistorted_cameras_map_to_themselves() {
        let k = CameraIntrinsics::ideal(64, 48, 50.0);
        let plan = plan_view("cam", &k).expect("plan");
        assert_eq!(plan.map, PixelMap::Identity);
        assert_eq!(plan.source(3, 2), Some(2 * 64 + 3));
    }

    #[test]
    fn distorted_rays_reproject_onto_their_pixels_and_fit_in_the_raster() {
        let mut k = CameraIntrinsics::ideal(160, 120, 120.0);
        k.distortion = Distortion { k1: -0.25, k2: 0.08, p1: 0.002, p2: -0.001, k3: 0.0 };
        let plan = plan_view("cam", &k).expect("plan");
        for &(u, v) in &[(0usize, 0usize), (159, 0), (80, 60), (159, 119)] {
            let [x, y] = plan.ray(u, v);
            let uv = k.project(&Point3::new(f64::from(x), f64::from(y), 1.0)).expect("in front");
            assert!((uv[0] - u as f64).abs() < 1e-3 && (uv[1] - v as f64).abs() < 1e-3, "{uv:?} vs {u},{v}");
            assert!(plan.source(u, v).is_some(), "pixel {u},{v} falls outside the undistorted raster");
        }
    }

    #[test]
    fn absurd_distortion_is_an_error_not_a_huge_allocation() {
        let mut k = CameraIntrinsics::ideal(160, 120, 60.0);
        k.distortion.k1 = 9.0;
        k.distortion.k2 = -9.0;
        assert!(matches!(plan_view("cam", &k), Err(RenderError::DistortionTooStrong { .. })));
    }
}
