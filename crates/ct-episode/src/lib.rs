//! celltwin's closed loop: episodes that wire physics, sensors, recognition and motion
//! together, score them against ground truth, and run them in batches.
//!
//! Every cell implements one interface, [`Cell`]: [`prepare`] sets up the cell a world
//! describes (calibrations, training), and [`Cell::run_episode`] runs and scores one episode
//! into an [`EpisodeRecord`], the same record type for every cell. Batches
//! ([`run_batch`]), summaries ([`Summary`]), recordings (through [`Observer`]) and the
//! command line work on any cell through it.
//!
//! Data flow of one KR16 episode: the world ([`ct_physics::SimWorld`]) → a stereo pair
//! ([`ct_render`]) → recognition ([`ct_vision`]: contour, form and depth, Fuzzy ARTMAP) → a
//! grasp through the hand–eye estimate → motion ([`ct_control`]: IK, trajectories) → the
//! world, stepped in physics until the part is lifted and held → an [`EpisodeRecord`].
//! Observers ([`Observer`]) watch it all; the recorder crate is one.
//!
//! **Architecture invariant:** the scoring code of each cell's episode (and the scoring
//! helpers it calls) is the only place where perception's output and the ground truth meet. Recognition is handed
//! images and calibrations; the controller is handed recognition's output and measured joint
//! positions.
//!
//! # Brief overview
//! - [`prepare`] → `Box<dyn Cell>`; [`Cell::run_episode`] → [`EpisodeRecord`]. [`prepare`]
//!   is [`measure`] (the slow part, as data: [`Measured`]) and [`assemble`].
//! - [`drive::Drive`]: an arm moved in physics along trajectories, collisions booked,
//!   the scene observed; [`contacts::Collisions`].
//! - [`kr16::Kr16Cell::prepare`]: light calibration, hand–eye calibration, classifier
//!   training — once per batch.
//! - [`kr16::run_episode`]: one episode → [`EpisodeRecord`].
//! - [`run_batch`]: many episodes on a thread pool, results independent of the threads.
//! - [`Shard`]: the slice of a batch one job of a job array runs (`k % N == I`).
//! - [`Summary`]: success rate with its 95 % interval, outcomes, failure reasons.

pub mod batch;
pub mod binpick;
pub mod calibration;
pub mod cell;
mod clock;
pub mod conditions;
pub mod faults;
pub mod contacts;
pub mod dataset;
pub mod drive;
mod error;
pub mod kr16;
pub mod known_scene;
pub mod measured;
pub mod meka;
pub mod observer;
mod path_check;
pub mod pipeline;
pub mod placement;
pub mod record;
pub mod seeds;
pub mod shard;
pub mod stats;
pub mod summary;

pub use batch::{episode_seed, run_batch};
pub use cell::{Cell, CellOptions, cell_kind, check_options, prepare};
pub use clock::Lap;
pub use conditions::ConditionSet;
pub use faults::{FaultKind, FaultSet};
pub use measured::{Measured, assemble, measure};
pub use error::EpisodeError;
pub use observer::{Boxes3D, ImageLayer, NoObserver, Observer, Overlay2D};
pub use pipeline::{Pipeline, PipelineError, default_for as default_pipeline, load_pipeline};
pub use placement::PartSet;
pub use record::{Attempt, BinDetail, CellKind, EpisodeDetail, EpisodeRecord, Outcome, PickDetail, TargetInReach, TrackingDetail, WallProfile};
pub use seeds::{SeedRole, seed_role};
pub use shard::{Shard, ShardError};
pub use summary::{MetricSummary, Summary};
