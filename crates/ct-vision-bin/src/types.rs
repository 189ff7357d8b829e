//! The data that passes between the stages: a depth map, an edge map, a region map.

use ct_types::Image;
use serde::{Deserialize, Serialize};

/// Depth from defocus of one capture, in the near image's pixel grid.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthMap {
    /// Distance along the camera's optical axis (`+z`), metres; `0.0` where there is no
    /// estimate.
    pub depth_m: Image<f32>,
    /// Confidence of each estimate in `[0, 1]` (`0` where there is none).
    pub confidence: Image<f32>,
}

/// A binary edge map: `true` on edge pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeMap {
    /// One flag per pixel.
    pub edges: Image<bool>,
}

/// One closed region of the linked edge map: a candidate object surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Its label in [`RegionMap::labels`] (from 1).
    pub label: u32,
    /// Pixels.
    pub area_px: usize,
    /// Centroid, pixels (x, y).
    pub centroid_px: [f64; 2],
    /// Bounding box `[x_min, y_min, x_max, y_max]`, inclusive.
    pub bbox: [usize; 4],
    /// Whether it touches the image border (not closed by edges there).
    pub touches_border: bool,
}

/// The closed regions of a capture.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionMap {
    /// Region label per pixel; `0` on edges and on what belongs to no region.
    pub labels: Image<u32>,
    /// The regions, in label order.
    pub regions: Vec<Region>,
}
