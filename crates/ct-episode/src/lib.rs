//! celltwin's closed loop: episodes that wire physics, sensors, recognition and motion
//! together, score them against ground truth, and run them in batches.
//!
//! Data flow of one KR16 episode: the world ([`ct_physics::SimWorld`]) → a stereo pair
//! ([`ct_render`]) → recognition ([`ct_vision`]: contour, form and depth, Fuzzy ARTMAP) → a
//! grasp through the hand–eye estimate → motion ([`ct_control`]: IK, trajectories) → the
//! world, stepped in physics until the part is lifted and held → an [`EpisodeRecord`].
//! Observers ([`Observer`]) watch it all; the recorder crate is one.
//!
//! **Architecture invariant:** `score` (with the scoring code at the end of an episode) is
//! the only place where perception's output and the ground truth meet. Recognition is handed
//! images and calibrations; the controller is handed recognition's output and measured joint
//! positions.
//!
//! # Brief overview
//! - [`kr16::Kr16Cell::prepare`]: light calibration, hand–eye calibration, classifier
//!   training — once per batch.
//! - [`kr16::run_episode`]: one episode → [`EpisodeRecord`].
//! - [`run_batch`]: many episodes on a thread pool, results independent of the threads.
//! - [`Summary`]: success rate with its 95 % interval, outcomes, failure reasons.

pub mod batch;
pub mod calibration;
mod error;
pub mod kr16;
pub mod observer;
pub mod placement;
pub mod score;
pub mod stats;

pub use batch::{episode_seed, run_batch};
pub use error::EpisodeError;
pub use observer::{NoObserver, Observer, SeenObject};
pub use placement::PartSet;
pub use score::{EpisodeRecord, Outcome, Summary, WallProfile};
