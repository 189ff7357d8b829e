//! The KR16 stereo cell: its pick episode, the paper's recognition experiment, and the study
//! of its hand–eye calibration over preparation seeds.

pub mod calibration_study;
pub mod cell;
pub mod episode;
mod faults;
pub mod experiment;
pub mod grasp;
mod paths;

pub use cell::{Kr16Cell, Kr16Measured, Kr16Model, PreparationReport};
pub use episode::{Kr16EpisodeConfig, run_episode};
