//! The statistics of a paired comparison, each in its own module, each usable alone.
//!
//! Everything here is a pure function of its inputs (the bootstrap takes its RNG as a
//! parameter), computed in a fixed order, so a report is the same bytes on every run.

pub mod binomial;
pub mod bootstrap;
pub mod holm;
pub mod mcnemar;
pub mod newcombe;
pub mod normal;
pub mod sprt;
pub mod wilson;

pub use bootstrap::{PairedBootstrap, paired_bootstrap};
pub use holm::holm_adjusted;
pub use mcnemar::{mcnemar_exact, sign_test};
pub use newcombe::{PairedTable, newcombe_paired_difference, newcombe_p_upper_below};
pub use normal::{two_sided_z, z_quantile};
pub use sprt::{Sprt, SprtDecision, SprtOptions, SprtResult, sprt};
pub use wilson::wilson;
