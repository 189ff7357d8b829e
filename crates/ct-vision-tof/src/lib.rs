//! Perception for the Meka conveyor cell (WIP).

pub mod belt;
pub mod classifier;
pub mod cloud;
pub mod cylinder;
pub mod eigen;
mod error;
pub mod features;
pub mod frame;
pub mod geom;
pub mod marker;
pub mod mlp;
pub mod normals;
pub mod pipeline;
pub mod plane;
pub mod segment;
pub mod training;

pub use error::{Result, TofVisionError};
pub use frame::{TofCalibration, TofFrame};
pub use pipeline::{TofPipeline, TofPipelineConfig, TofScene, perceive};
