//! Perception for the Meka conveyor cell (WIP).

pub mod belt;
pub mod cloud;
pub mod cylinder;
pub mod eigen;
mod error;
pub mod frame;
pub mod geom;
pub mod normals;
pub mod plane;

pub use error::{Result, TofVisionError};
pub use frame::{TofCalibration, TofFrame};
