//! Active depth from defocus (paper §3). INTERFACE STUB: the signatures below are fixed; the
//! bodies and the config fields are to be written.

use ct_types::GrayImage;
use serde::{Deserialize, Serialize};

use crate::{DepthMap, Result};

/// Focus operator and ratio settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DfdConfig {
    /// Period of the projected stripes on the sensor, pixels.
    pub stripe_period_px: f64,
}

impl Default for DfdConfig {
    fn default() -> Self {
        Self { stripe_period_px: 6.0 }
    }
}

/// One calibration capture: the near- and far-focused images of a flat plate perpendicular
/// to the optical axis at a known distance.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateView {
    /// Near-focused image.
    pub near: GrayImage,
    /// Far-focused image.
    pub far: GrayImage,
    /// Distance of the plate along the optical axis, metres.
    pub distance_m: f64,
}

/// The map from the normalised focus ratio to depth, made from plate views (what
/// `celltwin vision dfd --calib` reads, as JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DfdCalibration {
    /// Image width the calibration was made for, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
}

impl DfdCalibration {
    /// Builds the calibration from plate views at several distances.
    pub fn from_plates(views: &[PlateView], config: &DfdConfig) -> Result<Self> {
        let _ = (views, config);
        todo!("dfd calibration")
    }
}

/// Depth from the two images through `calibration`.
pub fn depth_from_defocus(near: &GrayImage, far: &GrayImage, calibration: &DfdCalibration, config: &DfdConfig) -> Result<DepthMap> {
    let _ = (near, far, calibration, config);
    todo!("depth from defocus")
}
