//! The Shen–Castan ISEF edge detector (paper §4.1). INTERFACE STUB: signatures fixed, bodies
//! and further config fields to be written.

use ct_types::GrayImage;
use serde::{Deserialize, Serialize};

use crate::{EdgeMap, Result};

/// ISEF settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IsefConfig {
    /// The paper's scale parameter (0.45).
    pub scale: f64,
}

impl Default for IsefConfig {
    fn default() -> Self {
        Self { scale: 0.45 }
    }
}

/// Edges of `image`.
pub fn isef_edges(image: &GrayImage, config: &IsefConfig) -> Result<EdgeMap> {
    let _ = (image, config);
    todo!("isef")
}
