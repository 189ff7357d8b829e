//! The KR16 stereo cell: its pick episode and the paper's recognition experiment.

pub mod cell;
pub mod episode;
mod faults;
pub mod experiment;
pub mod grasp;
mod paths;

pub use cell::{Kr16Cell, Kr16Measured, Kr16Model, PreparationReport};
pub use episode::{Kr16EpisodeConfig, run_episode};
