//! Recognition for the bin-picking cell: the vision sensor of "A Systems Engineering Approach
//! to Robotic Bin Picking" (Ghita & Whelan; shared/papers/001_…), working on the two images of
//! an active depth-from-defocus sensor, rendered by celltwin or captured by a real one.
//!
//! **Architecture invariant:** this crate depends on `ct-types` only (plus serde, thiserror
//! and rayon). It sees the near- and far-focused images and the sensor's calibration, never
//! ground truth; `tests/scenarios/layering.rs` checks it.
//!
//! # Brief overview
//! The pipeline of the paper (its Fig. 1), one module per step:
//! - [`dfd`]: active depth from defocus — a Gabor operator tuned to the projected stripes
//!   (box envelope, coherent accumulation), the normalised ratio of the two focus measures,
//!   depth through a calibration made from images of a flat plate at known distances
//!   ([`dfd::DfdCalibration`], JSON) → [`DepthMap`] with a confidence.
//! - [`intensity`]: the stripe-free intensity image the segmentation works on, from the two
//!   DFD images alone; [`depth_edges`]: edges from depth steps of the [`DepthMap`].
//! - [`isef`]: the Shen–Castan ISEF edge detector with hysteresis thresholds chosen to
//!   minimise short spurious segments ([`EdgeMap`]).
//! - [`linking`]: the paper's morphological edge linking (endpoints, their direction, an
//!   11×11 search on that side, cost `k_d·dist + k_e + k_dir`, Bresenham gaps, removal of
//!   unconnected segments).
//! - [`regions`]: the closed regions of the linked edge map, the candidate surfaces
//!   ([`RegionMap`]); [`segmentation`]: intensity image → edges → linking → regions in one
//!   call ([`segmentation::segment`]).
//! - [`plane`]: per surface, the least-squares plane `z = a1·x + a2·y + a3`, the angles
//!   `A_x`, `A_y` and the orthographic alignment `H = T⁻¹·R_y·R_x·T`.
//! - [`features`]: macro features of an aligned surface (area, perimeter, shape factor,
//!   minimum and maximum radius).
//! - [`database`]: the model database (z-scored features, Euclidean nearest neighbour with a
//!   rejection threshold).
//! - [`topmost`]: the surfaces that pass the 3-D occlusion test, from the range data.
//! - [`pose`]: rotation about the optical axis by PCA (24 training views at 15°, 30
//!   interpolated projections between neighbours).
//! - [`marker`]: the hand–eye calibration disc located in a DFD capture.
//! - [`pipeline`]: all of the above on one capture ([`pipeline::perceive`] →
//!   [`pipeline::BinScene`] with [`pipeline::RecognisedPart`]s; the back half alone is
//!   [`pipeline::interpret_regions`]); the sensor's model file [`pipeline::BinModels`] and
//!   every tunable in [`pipeline::BinPipelineConfig`].
//! - [`training`]: the recognition models from training captures of every face lying flat
//!   ([`training::ModelTrainer`]).
//! - [`synth`]: synthetic range data (planar faces of prisms rendered into a depth map and an
//!   ideal region map) for tests and benchmarks; no algorithm uses it.

mod crop;
pub mod database;
pub mod depth_edges;
pub mod dfd;
mod error;
pub mod features;
pub mod intensity;
pub mod isef;
pub mod linking;
pub mod marker;
pub mod pipeline;
pub mod plane;
pub mod pose;
pub mod regions;
pub mod segmentation;
pub mod synth;
#[cfg(test)]
pub(crate) mod synth_image;
#[cfg(test)]
mod testutil;
pub mod topmost;
pub mod training;
mod types;

pub use error::{BinVisionError, Result};
pub use types::{DepthMap, EdgeMap, Region, RegionMap};
