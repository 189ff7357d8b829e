//! The KR16 stereo cell's pick episode.

pub mod cell;
pub mod episode;
pub mod grasp;

pub use cell::{Kr16Cell, PreparationReport};
pub use episode::{Kr16EpisodeConfig, run_episode};
