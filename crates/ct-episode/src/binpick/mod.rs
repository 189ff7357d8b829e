//! The bin-picking cell: the KR16 with a vacuum cup empties a bin of heaped polyhedra located
//! by active depth from defocus (the bin-picking paper): DFD range, ISEF edges and edge
//! linking, orthographic alignment of each surface, macro-feature matching of the topmost
//! surfaces, PCA rotation about the normal; the pick of the nearest recognised part that the
//! cup can seal on; placement in an out-tray.

pub mod cell;
pub mod episode;
pub mod experiment;
pub mod faces;
mod handeye;
mod pick;
pub mod scenes;
pub mod training;
pub mod truth;

pub use cell::{BinCell, BinMeasured, BinPreparation};
pub use episode::{BinEpisodeConfig, run_episode};
