//! celltwin's scenario tests: one binary, one module per topic.

mod layering;
mod urdf_reference;
