//! celltwin's scenario tests: one binary, one module per topic.

mod baselines;
mod faults;
mod bin_picking;
mod build_units;
mod golden;
mod hash_order;
mod kr16_episodes;
mod kr16_recognition;
mod layering;
mod meka_tracking;
mod payload;
mod physics;
mod urdf_reference;
