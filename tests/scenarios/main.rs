//! celltwin's scenario tests: one binary, one module per topic.

mod layering;
mod physics;
mod urdf_reference;
