//! Morphological edge linking (paper §4.1, Fig. 3). INTERFACE STUB: signatures fixed, bodies
//! and further config fields to be written.

use serde::{Deserialize, Serialize};

use crate::EdgeMap;

/// Edge-linking settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkConfig {
    /// Side of the search neighbourhood, pixels (11).
    pub window: usize,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self { window: 11 }
    }
}

/// The linked edge map: gaps bridged, unconnected segments removed.
pub fn link_edges(edges: &EdgeMap, config: &LinkConfig) -> EdgeMap {
    let _ = (edges, config);
    todo!("edge linking")
}
