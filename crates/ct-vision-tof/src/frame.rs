//! The input: one SR4000 frame and the camera's calibration.

use ct_types::{CameraIntrinsics, Image};
use serde::{Deserialize, Serialize};

use crate::error::{Result, TofVisionError};

/// One frame of an AMCW time-of-flight camera, as the SR4000 delivers it.
///
/// All three images have the calibration's size. `distance` is the **radial** distance along
/// each pixel's ray in metres (not the depth `z`), wrapped into `[0, ambiguity_range_m)`, with
/// `0` meaning no measurement (undetected or saturated). `amplitude` is the modulation
/// amplitude in the camera's own units (the renderer's: relative to its noise-reference wall),
/// `confidence` is in `[0, 1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TofFrame {
    /// Radial distance along each pixel's ray, metres; `0` = none.
    pub distance: Image<f32>,
    /// Modulation amplitude (the grey-scale image), `>= 0`.
    pub amplitude: Image<f32>,
    /// Confidence in `[0, 1]`; `0` where nothing was measured.
    pub confidence: Image<f32>,
}

/// What a real camera's calibration file (`C.json`) holds: the pinhole model of its optics and
/// the non-ambiguity range of its modulation frequency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TofCalibration {
    /// Pinhole model (OpenCV convention, radial-tangential distortion).
    pub intrinsics: CameraIntrinsics,
    /// `c / (2 f_mod)`, metres (4.997 m at 30 MHz): every measured distance lies below it.
    pub ambiguity_range_m: f64,
}

impl TofCalibration {
    /// Checks the intrinsics and that the ambiguity range is a length between 10 cm and 1 km.
    pub fn validate(&self) -> Result<()> {
        self.intrinsics
            .validate()
            .map_err(|e| TofVisionError::Calibration(e.to_string()))?;
        if !(self.ambiguity_range_m.is_finite() && (0.1..=1000.0).contains(&self.ambiguity_range_m))
        {
            return Err(TofVisionError::Calibration(format!(
                "ambiguity_range_m = {} is impossible (expected 0.1..=1000 m)",
                self.ambiguity_range_m
            )));
        }
        Ok(())
    }

    /// Parses and validates a calibration from JSON.
    pub fn from_json(text: &str) -> Result<Self> {
        let calib: Self = serde_json::from_str(text).map_err(|e| TofVisionError::Json {
            what: "tof calibration",
            message: e.to_string(),
        })?;
        calib.validate()?;
        Ok(calib)
    }

    /// The calibration as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Image width and height, pixels.
    pub fn size(&self) -> (usize, usize) {
        (
            self.intrinsics.width as usize,
            self.intrinsics.height as usize,
        )
    }
}

impl TofFrame {
    /// Checks the frame against its calibration: three non-empty images of the calibrated
    /// size; finite distances in `[0, ambiguity_range_m]`, finite amplitudes `>= 0` and
    /// confidences in `[0, 1]`. The first offending pixel is named.
    pub fn validate(&self, calib: &TofCalibration) -> Result<()> {
        let (w, h) = calib.size();
        for (what, img) in [
            ("distance", &self.distance),
            ("amplitude", &self.amplitude),
            ("confidence", &self.confidence),
        ] {
            if img.width() == 0 || img.height() == 0 {
                return Err(TofVisionError::EmptyImage {
                    what,
                    width: img.width(),
                    height: img.height(),
                });
            }
            if img.width() != w || img.height() != h {
                return Err(TofVisionError::SizeMismatch {
                    what,
                    got_width: img.width(),
                    got_height: img.height(),
                    expected_width: w,
                    expected_height: h,
                });
            }
        }
        let range = calib.ambiguity_range_m as f32 * (1.0 + 1e-5);
        let checks: [(&'static str, &Image<f32>, f32, f32, &'static str); 3] = [
            (
                "distance",
                &self.distance,
                0.0,
                range,
                "a finite distance in [0, ambiguity_range_m]: the calibration does not cover it",
            ),
            (
                "amplitude",
                &self.amplitude,
                0.0,
                f32::MAX,
                "a finite amplitude >= 0",
            ),
            (
                "confidence",
                &self.confidence,
                0.0,
                1.0,
                "a confidence in [0, 1]",
            ),
        ];
        for (what, img, lo, hi, expected) in checks {
            if let Some(i) = img
                .as_slice()
                .iter()
                .position(|v| !(v.is_finite() && *v >= lo && *v <= hi))
            {
                return Err(TofVisionError::BadPixel {
                    what,
                    x: i % w,
                    y: i / w,
                    value: img.as_slice()[i],
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// The unit ray of every pixel in the camera frame (row-major), undistorted once.
#[derive(Clone, Debug, PartialEq)]
pub struct Rays {
    width: usize,
    height: usize,
    rays: Vec<[f32; 3]>,
}

impl Rays {
    /// The rays of a (validated) calibration.
    pub fn new(calib: &TofCalibration) -> Self {
        let (w, h) = calib.size();
        let k = &calib.intrinsics;
        let mut rays = Vec::with_capacity(w * h);
        for v in 0..h {
            for u in 0..w {
                let r = k.ray(u as f64, v as f64);
                rays.push([r.x as f32, r.y as f32, r.z as f32]);
            }
        }
        Self {
            width: w,
            height: h,
            rays,
        }
    }

    /// Width of the image the rays belong to.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the image the rays belong to.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The unit ray of pixel index `i` (row-major).
    #[inline]
    pub fn at(&self, i: usize) -> [f32; 3] {
        self.rays[i]
    }

    /// A frame's radial distance image as depth along `+z` (`z = d·r̂_z`; `0` stays none),
    /// e.g. for a viewer that draws depth images. `distance` has the rays' size.
    pub fn depth_along_z(&self, distance: &Image<f32>) -> Image<f32> {
        debug_assert!(distance.width() == self.width && distance.height() == self.height);
        let z = distance
            .as_slice()
            .iter()
            .zip(&self.rays)
            .map(|(&d, r)| if d > 0.0 { d * r[2] } else { 0.0 })
            .collect();
        Image::from_vec(self.width, self.height, z).expect("the rays' size")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calib() -> TofCalibration {
        TofCalibration {
            intrinsics: CameraIntrinsics::ideal(8, 6, 5.0),
            ambiguity_range_m: 4.997,
        }
    }

    fn frame(w: usize, h: usize) -> TofFrame {
        TofFrame {
            distance: Image::filled(w, h, 1.0),
            amplitude: Image::filled(w, h, 0.5),
            confidence: Image::filled(w, h, 0.9),
        }
    }

    #[test]
    fn a_range_image_of_a_wall_becomes_the_walls_constant_depth() {
        let c = TofCalibration {
            intrinsics: CameraIntrinsics::ideal(40, 30, 25.0),
            ambiguity_range_m: 4.997,
        };
        let k = c.intrinsics;
        // A wall at z = 2 m: each pixel's range is 2 / r̂_z; one pixel has no return.
        let mut range = Image::from_fn(40, 30, |x, y| (2.0 / k.ray(x as f64, y as f64).z) as f32);
        range.set(5, 5, 0.0);
        let z = Rays::new(&c).depth_along_z(&range);
        assert!(*range.get(0, 0) > 2.5, "the corner's ray is long");
        for y in 0..30 {
            for x in 0..40 {
                let expected = if (x, y) == (5, 5) { 0.0 } else { 2.0 };
                assert!(
                    (z.get(x, y) - expected).abs() < 1e-5,
                    "({x}, {y}): {}",
                    z.get(x, y)
                );
            }
        }
    }

    #[test]
    fn a_good_frame_passes_and_bad_ones_name_what_is_wrong() {
        let c = calib();
        frame(8, 6).validate(&c).expect("valid");
        assert!(matches!(
            frame(8, 5).validate(&c),
            Err(TofVisionError::SizeMismatch {
                what: "distance",
                ..
            })
        ));
        assert!(matches!(
            frame(0, 0).validate(&c),
            Err(TofVisionError::EmptyImage { .. })
        ));
        let mut f = frame(8, 6);
        f.amplitude.set(3, 2, f32::NAN);
        let e = f.validate(&c).expect_err("nan");
        assert!(
            matches!(
                e,
                TofVisionError::BadPixel {
                    what: "amplitude",
                    x: 3,
                    y: 2,
                    ..
                }
            ),
            "{e}"
        );
        let mut f = frame(8, 6);
        f.distance.set(1, 1, 7.0);
        assert!(
            f.validate(&c)
                .expect_err("beyond the range")
                .to_string()
                .contains("does not cover")
        );
        let mut f = frame(8, 6);
        f.confidence.set(0, 0, 1.5);
        assert!(matches!(
            f.validate(&c),
            Err(TofVisionError::BadPixel {
                what: "confidence",
                ..
            })
        ));
    }

    #[test]
    fn calibration_json_round_trips_and_malformed_json_is_an_error() {
        let c = calib();
        assert_eq!(
            TofCalibration::from_json(&c.to_json()).expect("round trip"),
            c
        );
        assert!(matches!(
            TofCalibration::from_json("{\"intrinsics\": 3}"),
            Err(TofVisionError::Json { .. })
        ));
        let bad = c.to_json().replace("4.997", "-1.0");
        assert!(matches!(
            TofCalibration::from_json(&bad),
            Err(TofVisionError::Calibration(_))
        ));
        let mut c2 = c;
        c2.intrinsics.fx = f64::NAN;
        assert!(c2.validate().is_err());
    }

    #[test]
    fn rays_are_unit_and_the_centre_looks_forward() {
        let c = TofCalibration {
            intrinsics: CameraIntrinsics::ideal(9, 7, 5.0),
            ambiguity_range_m: 5.0,
        };
        let r = Rays::new(&c);
        let centre = r.at(3 * 9 + 4);
        assert!((centre[2] - 1.0).abs() < 1e-6);
        for i in 0..63 {
            let v = r.at(i);
            assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) - 1.0).abs() < 1e-5);
        }
    }
}
