//! The Meka conveyor cell: the Meka's 7-DOF right arm tracks a cylinder riding a conveyor,
//! seen by the SR4000 on its trunk (the Meka paper): the belt found by RANSAC is an obstacle
//! box the hand must stay out of, the cylinder is found by RANSAC or, failing that, by the
//! grey/depth feature MLP; an MPC tracker follows it at a stand-off.

pub mod cell;
pub mod episode;
pub mod experiment;
mod memory;
pub mod scripted;
pub mod self_body;
mod track;

pub use cell::{MekaCell, MekaMeasured, MekaPreparation};
pub use episode::{MekaEpisodeConfig, run_episode};
