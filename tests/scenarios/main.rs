//! celltwin's scenario tests: one binary, one module per topic.

mod baselines;
mod bin_picking;
mod kr16_episodes;
mod kr16_recognition;
mod layering;
mod meka_tracking;
mod physics;
mod urdf_reference;
