//! Pinhole camera models in the OpenCV convention.
//!
//! **Convention (OpenCV):** the camera frame has `+x` to the right of the image, `+y` down
//! the image and `+z` forward along the optical axis. Pixel coordinates `(u, v)` are
//! continuous, with the centre of pixel `(0, 0)` at `(0.5, 0.5)`... no: OpenCV puts the
//! centre of pixel `(0, 0)` at `(0, 0)`, and so do we. A point `(x, y, z)` in the camera frame
//! projects to `u = fx·x'/z + cx`, `v = fy·y'/z + cy` where `(x', y')` are the distorted
//! normalised coordinates of the radial-tangential ("plumb bob") model.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::math::{Iso3, Point3, Vec3};

/// Radial-tangential (Brown–Conrady, OpenCV "plumb bob") distortion coefficients.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distortion {
    /// Radial, r².
    #[serde(default)]
    pub k1: f64,
    /// Radial, r⁴.
    #[serde(default)]
    pub k2: f64,
    /// Tangential.
    #[serde(default)]
    pub p1: f64,
    /// Tangential.
    #[serde(default)]
    pub p2: f64,
    /// Radial, r⁶.
    #[serde(default)]
    pub k3: f64,
}

impl Distortion {
    /// Whether every coefficient is zero.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }

    /// Distorts normalised image coordinates.
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
        (xd, yd)
    }

    /// Undistorts normalised image coordinates by fixed-point iteration (as OpenCV's
    /// `undistortPoints`), exact to about 1e-12 for the mild distortions of real lenses.
    pub fn remove(&self, xd: f64, yd: f64) -> (f64, f64) {
        if self.is_none() {
            return (xd, yd);
        }
        let (mut x, mut y) = (xd, yd);
        for _ in 0..30 {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
            let dx = 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
            let dy = self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
            x = (xd - dx) / radial;
            y = (yd - dy) / radial;
        }
        (x, y)
    }
}

/// What is wrong with a camera model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CameraError {
    /// Width or height is zero or absurdly large.
    #[error("image size {width}x{height} is impossible (expected 1..=16384 pixels per side)")]
    Size {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A parameter is NaN, infinite or out of range.
    #[error("{field} = {value} is impossible ({expected})")]
    Parameter {
        /// Field name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
}

/// A pinhole camera: image size, focal lengths and principal point in pixels, distortion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (OpenCV: pixel centres at integers).
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Lens distortion; zero for an ideal (or rectified) camera.
    #[serde(default)]
    pub distortion: Distortion,
}

impl CameraIntrinsics {
    /// An ideal camera with square pixels and the principal point at the image centre.
    pub fn ideal(width: u32, height: u32, focal_px: f64) -> Self {
        Self {
            width,
            height,
            fx: focal_px,
            fy: focal_px,
            cx: (f64::from(width) - 1.0) / 2.0,
            cy: (f64::from(height) - 1.0) / 2.0,
            distortion: Distortion::default(),
        }
    }

    /// An ideal camera from a focal length and pixel pitch in metres (e.g. 3.8 mm, 7.4 µm).
    pub fn from_lens(width: u32, height: u32, focal_length_m: f64, pixel_pitch_m: f64) -> Self {
        Self::ideal(width, height, focal_length_m / pixel_pitch_m)
    }

    /// Checks that the model can exist: finite positive focal lengths, a principal point
    /// inside the image, a field of view below 180°, sane sizes and finite distortion.
    pub fn validate(&self) -> Result<(), CameraError> {
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            return Err(CameraError::Size { width: self.width, height: self.height });
        }
        let check = |field: &'static str, value: f64, ok: bool, expected: &'static str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(CameraError::Parameter { field, value, expected })
            }
        };
        check("fx", self.fx, self.fx > 0.5, "a focal length > 0.5 px")?;
        check("fy", self.fy, self.fy > 0.5, "a focal length > 0.5 px")?;
        check("cx", self.cx, self.cx >= -0.5 && self.cx <= f64::from(self.width) - 0.5, "inside the image")?;
        check("cy", self.cy, self.cy >= -0.5 && self.cy <= f64::from(self.height) - 0.5, "inside the image")?;
        let d = self.distortion;
        for (field, value) in [("distortion.k1", d.k1), ("distortion.k2", d.k2), ("distortion.p1", d.p1), ("distortion.p2", d.p2), ("distortion.k3", d.k3)] {
            check(field, value, value.abs() < 10.0, "a finite coefficient of magnitude < 10")?;
        }
        Ok(())
    }

    /// Horizontal field of view of the undistorted model, radians.
    pub fn hfov_rad(&self) -> f64 {
        2.0 * (f64::from(self.width) / (2.0 * self.fx)).atan()
    }

    /// Vertical field of view of the undistorted model, radians.
    pub fn vfov_rad(&self) -> f64 {
        2.0 * (f64::from(self.height) / (2.0 * self.fy)).atan()
    }

    /// Projects a point in the camera frame to pixel coordinates; `None` behind the camera.
    pub fn project(&self, point_in_camera: &Point3) -> Option<[f64; 2]> {
        if point_in_camera.z <= 1e-9 {
            return None;
        }
        let x = point_in_camera.x / point_in_camera.z;
        let y = point_in_camera.y / point_in_camera.z;
        let (xd, yd) = self.distortion.apply(x, y);
        Some([self.fx * xd + self.cx, self.fy * yd + self.cy])
    }

    /// The unit ray through pixel coordinates `(u, v)`, in the camera frame.
    pub fn ray(&self, u: f64, v: f64) -> Vec3 {
        let (x, y) = self.distortion.remove((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        Vec3::new(x, y, 1.0).normalize()
    }

    /// The point at depth `z` (along `+z`, metres) seen at pixel coordinates `(u, v)`.
    pub fn unproject(&self, u: f64, v: f64, z: f64) -> Point3 {
        let (x, y) = self.distortion.remove((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        Point3::new(x * z, y * z, z)
    }

    /// The same camera with its image scaled by `factor` (both axes).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            width: (f64::from(self.width) * factor).round() as u32,
            height: (f64::from(self.height) * factor).round() as u32,
            fx: self.fx * factor,
            fy: self.fy * factor,
            cx: (self.cx + 0.5) * factor - 0.5,
            cy: (self.cy + 0.5) * factor - 0.5,
            distortion: self.distortion,
        }
    }
}

/// A rectified stereo pair: identical, undistorted intrinsics and the right camera displaced
/// by `baseline_m` along the left camera's `+x`. A point at depth `z` has disparity
/// `d = u_left − u_right = fx·baseline_m / z` pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StereoCalibration {
    /// Intrinsics of both rectified images.
    pub intrinsics: CameraIntrinsics,
    /// Distance between the optical centres, metres.
    pub baseline_m: f64,
}

impl StereoCalibration {
    /// Checks the intrinsics, that they are undistorted (rectified) and that the baseline is a
    /// positive finite length.
    pub fn validate(&self) -> Result<(), CameraError> {
        self.intrinsics.validate()?;
        if !self.intrinsics.distortion.is_none() {
            return Err(CameraError::Parameter {
                field: "distortion",
                value: self.intrinsics.distortion.k1,
                expected: "zero distortion in a rectified pair",
            });
        }
        if !(self.baseline_m.is_finite() && self.baseline_m > 1e-4 && self.baseline_m < 10.0) {
            return Err(CameraError::Parameter { field: "baseline_m", value: self.baseline_m, expected: "a baseline between 0.1 mm and 10 m" });
        }
        Ok(())
    }

    /// `fx · baseline` in pixel·metres: depth = this / disparity.
    pub fn focal_baseline_px_m(&self) -> f64 {
        self.intrinsics.fx * self.baseline_m
    }

    /// Depth in metres of disparity `d` pixels (`None` for `d ≤ 0`).
    pub fn depth_from_disparity(&self, disparity_px: f64) -> Option<f64> {
        (disparity_px > 0.0).then(|| self.focal_baseline_px_m() / disparity_px)
    }

    /// Disparity in pixels of depth `z` metres.
    pub fn disparity_from_depth(&self, depth_m: f64) -> f64 {
        self.focal_baseline_px_m() / depth_m
    }

    /// `left_from_right`: the right camera sits at `+baseline` along the left camera's x.
    pub fn left_from_right(&self) -> Iso3 {
        Iso3::translation(self.baseline_m, 0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bumblebee() -> CameraIntrinsics {
        CameraIntrinsics::from_lens(640, 480, 3.8e-3, 7.4e-6)
    }

    #[test]
    fn bumblebee_focal_length() {
        let cam = bumblebee();
        assert!((cam.fx - 513.5135).abs() < 1e-3);
        assert!((cam.hfov_rad().to_degrees() - 63.9).abs() < 0.1);
        cam.validate().expect("valid");
    }

    #[test]
    fn project_unproject_round_trip_with_distortion() {
        let mut cam = bumblebee();
        cam.distortion = Distortion { k1: -0.15, k2: 0.05, p1: 0.001, p2: -0.002, k3: 0.0 };
        for &(u, v) in &[(0.0, 0.0), (320.0, 240.0), (639.0, 479.0), (100.5, 400.25)] {
            let p = cam.unproject(u, v, 0.8);
            let uv = cam.project(&p).expect("in front");
            assert!((uv[0] - u).abs() < 1e-6 && (uv[1] - v).abs() < 1e-6, "{uv:?} vs {u},{v}");
        }
    }

    #[test]
    fn impossible_cameras_are_rejected() {
        let mut cam = bumblebee();
        cam.fx = f64::NAN;
        assert!(matches!(cam.validate(), Err(CameraError::Parameter { field: "fx", .. })));
        let mut cam = bumblebee();
        cam.width = 0;
        assert!(matches!(cam.validate(), Err(CameraError::Size { .. })));
        let mut cam = bumblebee();
        cam.cx = 900.0;
        assert!(matches!(cam.validate(), Err(CameraError::Parameter { field: "cx", .. })));
    }

    #[test]
    fn stereo_disparity_depth() {
        let rig = StereoCalibration { intrinsics: bumblebee(), baseline_m: 0.12 };
        rig.validate().expect("valid");
        assert!((rig.focal_baseline_px_m() - 61.62).abs() < 0.01);
        let d = rig.disparity_from_depth(1.0);
        assert!((rig.depth_from_disparity(d).expect("positive") - 1.0).abs() < 1e-12);
    }
}
