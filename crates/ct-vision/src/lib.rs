//! (crate doc is written at the end)
pub mod artmap;
pub mod bof;
pub mod depth;
pub mod error;
pub mod light;
pub mod segment;
pub mod sfs;
pub mod shape_index;
pub mod stereo;
pub mod synth;

pub use error::{Result, VisionError};
