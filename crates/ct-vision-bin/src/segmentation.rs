//! The scene segmentation of paper §4 on one DFD capture: the stripe-free intensity image
//! ([`intensity`](crate::intensity)), its ISEF edges ([`isef`](crate::isef)), optionally
//! joined by the depth-discontinuity edges ([`depth_edges`](crate::depth_edges)), edge
//! linking ([`linking`](crate::linking)) and the closed regions
//! ([`regions`](crate::regions)).
//!
//! [`EdgeSource`] chooses which edges go into linking; see its variants for what each
//! gives on rendered bin scenes.

use ct_types::GrayImage;
use serde::{Deserialize, Serialize};

use crate::depth_edges::{DepthEdgeConfig, depth_edges};
use crate::intensity::{IntensityConfig, segmentation_image};
use crate::isef::{IsefConfig, isef_edges};
use crate::linking::{LinkConfig, try_link_edges};
use crate::regions::{RegionConfig, closed_regions};
use crate::{BinVisionError, DepthMap, EdgeMap, RegionMap, Result};

/// Which edges the segmentation links.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EdgeSource {
    /// ISEF edges of the intensity image only (the paper's choice).
    Intensity,
    /// ISEF edges and depth-discontinuity edges together: also separates neighbouring
    /// faces of one albedo at different heights.
    IntensityAndDepth,
}

/// All settings of the segmentation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentationConfig {
    /// Which edges are linked.
    pub edges: EdgeSource,
    /// The intensity image.
    #[serde(default)]
    pub intensity: IntensityConfig,
    /// The ISEF detector.
    #[serde(default)]
    pub isef: IsefConfig,
    /// The depth-edge detector (used with [`EdgeSource::IntensityAndDepth`]).
    #[serde(default)]
    pub depth_edges: DepthEdgeConfig,
    /// Depth-edge pixels this close to a linked intensity edge are left out, pixels.
    #[serde(default = "d_near")]
    pub depth_near_intensity_px: usize,
    /// Edge linking.
    #[serde(default)]
    pub link: LinkConfig,
    /// Region extraction.
    #[serde(default)]
    pub regions: RegionConfig,
}

impl Default for SegmentationConfig {
    fn default() -> Self {
        Self {
            edges: EdgeSource::Intensity,
            intensity: IntensityConfig::default(),
            isef: IsefConfig::default(),
            depth_edges: DepthEdgeConfig::default(),
            depth_near_intensity_px: d_near(),
            link: LinkConfig::default(),
            regions: RegionConfig::default(),
        }
    }
}

fn d_near() -> usize {
    8
}

/// What each stage of the segmentation produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Segmentation {
    /// The stripe-free intensity image.
    pub image: GrayImage,
    /// The edges before linking (ISEF, and depth edges if chosen).
    pub edges: EdgeMap,
    /// The linked edges.
    pub linked: EdgeMap,
    /// The closed regions.
    pub regions: RegionMap,
}

/// The edges that go into linking (before linking), per `config.edges`.
pub fn segmentation_edges(
    near: &GrayImage,
    far: &GrayImage,
    depth: &DepthMap,
    config: &SegmentationConfig,
) -> Result<(GrayImage, EdgeMap)> {
    let image = segmentation_image(near, far, &config.intensity)?;
    let mut edges = isef_edges(&image, &config.isef)?;
    if config.edges == EdgeSource::IntensityAndDepth {
        if !depth.depth_m.same_size(near) {
            return Err(BinVisionError::SizeMismatch {
                what: "depth map",
                got_width: depth.depth_m.width(),
                got_height: depth.depth_m.height(),
                expected_from: "near image",
                expected_width: near.width(),
                expected_height: near.height(),
            });
        }
        let d = depth_edges(depth, &config.depth_edges)?;
        let (w, h) = (near.width(), near.height());
        // Depth edges only away from the boundaries the intensity edges already close (the
        // intensity edges after linking): near a boundary the DFD depth mixes the two
        // surfaces and its edges wander, and doubled lines would cut slivers off the faces.
        let closed = try_link_edges(&edges, &config.link)?;
        let near_px = config.depth_near_intensity_px as isize;
        let has_intensity_edge_near = |x: usize, y: usize| {
            (-near_px..=near_px).any(|dy| {
                (-near_px..=near_px).any(|dx| {
                    closed
                        .edges
                        .try_get(x as isize + dx, y as isize + dy)
                        .copied()
                        .unwrap_or(false)
                })
            })
        };
        let add: Vec<usize> = (0..w * h)
            .filter(|&i| d.edges.as_slice()[i] && !has_intensity_edge_near(i % w, i / w))
            .collect();
        for i in add {
            edges.edges.as_mut_slice()[i] = true;
        }
        let mut pixels: Vec<u32> = (0..w * h)
            .filter(|&i| edges.edges.as_slice()[i])
            .map(|i| i as u32)
            .collect();
        crate::isef::thin::thin(edges.edges.as_mut_slice(), &mut pixels, w, h);
    }
    Ok((image, edges))
}

/// The whole segmentation of one capture.
pub fn segment(
    near: &GrayImage,
    far: &GrayImage,
    depth: &DepthMap,
    config: &SegmentationConfig,
) -> Result<Segmentation> {
    let (image, edges) = segmentation_edges(near, far, depth, config)?;
    let linked = try_link_edges(&edges, &config.link)?;
    let regions = closed_regions(&linked, &config.regions);
    Ok(Segmentation {
        image,
        edges,
        linked,
        regions,
    })
}
