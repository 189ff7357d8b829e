//! Closed regions of a linked edge map. INTERFACE STUB: signatures fixed, bodies and further
//! config fields to be written.

use serde::{Deserialize, Serialize};

use crate::{EdgeMap, RegionMap};

/// Region extraction settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionConfig {
    /// Regions smaller than this are dropped, pixels.
    pub min_area_px: usize,
}

impl Default for RegionConfig {
    fn default() -> Self {
        Self { min_area_px: 150 }
    }
}

/// The closed regions of `edges`.
pub fn closed_regions(edges: &EdgeMap, config: &RegionConfig) -> RegionMap {
    let _ = (edges, config);
    todo!("closed regions")
}
