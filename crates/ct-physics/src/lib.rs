//! celltwin's physics: a cell's Rapier world built from a checked [`ct_scene::WorldSpec`].
//!
//! Robots are Rapier multibodies (reduced coordinates) built from their URDF with
//! `rapier3d-urdf`, with joint limits, effort limits and mimic couplings applied and every
//! moving joint driven by a [`JointServo`] (velocity- and acceleration-limited setpoints, PI
//! control on Rapier's implicit motor). Parts are dynamic bodies made of exact convex pieces;
//! bins, tables, floors and conveyors are fixed bodies; conveyor belts move what rests on them
//! through a contact-modification hook ([`ConveyorHooks`]). Heaps are dropped from seeded poses
//! and settled; spawners put objects on belts at seeded times. A robot may carry a vacuum
//! suction cup, modelled as forces: a seal test by ray casts every step, and while sealed the
//! vacuum's pull `ΔP·π·r²` on the part and its reaction on the cup link (never a joint).
//!
//! Nothing of Rapier leaves this crate: callers read a [`ct_types::SceneSnapshot`] (plain data,
//! ground truth), joint states, [`Contact`] reports, [`SuctionState`]s and [`Clearance`]s.
//!
//! # Brief overview
//! - [`SimWorld::build`], [`SimWorld::step`], [`SimWorld::settle`], [`SimWorld::snapshot`],
//!   [`SimWorld::state_digest`].
//! - [`SimWorld::command_joint`] with a [`JointCommand`] (a position, or a force-limited push
//!   for grippers), [`SimWorld::joint_state`], [`SimWorld::link_poses`].
//! - [`SimWorld::set_suction`] and [`SimWorld::suction_state`] (a [`SuctionState`]: on, sealed,
//!   the part held, the force, why a seal failed as a [`Seal`]).
//! - Exact clearance queries (parry's GJK/EPA; negative = penetration depth):
//!   [`SimWorld::min_distance`] and [`SimWorld::min_distance_at`] (a robot's links, chosen by a
//!   [`LinkFilter`], against bodies chosen by a [`BodyFilter`]) give a [`Clearance`];
//!   [`SimWorld::shape_clearance`] and [`SimWorld::distance_to_fixtures`] (any
//!   [`ct_types::Shape`] at a pose) give a [`ShapeClearance`].
//! - [`SimWorld::check_finite`]: the first body whose state went NaN or infinite (Rapier
//!   freezes such a body; [`SettleReport::diverged`] flags it too).
//!
//! # Example
//! ```
//! use std::sync::Arc;
//! let source = ct_scene::embedded::source();
//! let spec = ct_scene::load_world(&source, "worlds/bin_picking.toml".as_ref()).expect("valid world");
//! let mut world = ct_physics::SimWorld::build(Arc::new(spec), 1).expect("builds");
//! let report = world.settle();
//! assert_eq!(report.parts, 30);
//! ```
//!
//! # Determinism
//! A world is a function of its spec and seed: every random draw comes from a named
//! [`ct_types::stream_rng`] stream, Rapier runs single-threaded, and nothing reads the clock.
//! [`SimWorld::state_digest`] hashes the exact bits of the dynamic state.
//!
//! # Limitations
//! - URDF `<dynamics damping>` is not applied to the multibody (the servo's damping dominates).
//! - A mesh collision shape is its convex hull.
//! - Self-collisions within a robot are disabled.
//! - The suction seal test finds its candidates in the broad phase as of the last step: a part
//!   added or teleported far since is found one step late. The vacuum switches off instantly
//!   (no blow-off delay) and only seals on parts, not on fixtures. A held part sinks about
//!   4 mm into the cup's collision shape under the vacuum's pull (the contacts' compliance;
//!   read it as the bellows contracting).
//! - parry's GJK ray casts on hulls and cylinders are wrong at the centimetre scale; the
//!   crate casts its own (`raycast`). Distance queries (GJK/EPA) are exact at that scale
//!   (tested against analytic distances).

mod clearance;
mod conveyor;
mod disturb;
mod convert;
mod error;
mod finite;
mod fixtures;
mod heap;
mod lost;
mod overlap;
mod raycast;
mod robot;
mod servo;
mod shapes;
mod spawner;
mod suction;
#[cfg(test)]
mod test_worlds;
mod tolerance;
mod world;

pub use clearance::{BodyFilter, Clearance, LinkFilter, ShapeClearance};
pub use conveyor::ConveyorHooks;
pub use convert::{from_pose, to_pose};
pub use error::PhysicsError;
pub use heap::SettleReport;
pub use lost::LostPart;
pub use overlap::MAX_START_PENETRATION_M;
pub use robot::RobotInstance;
pub use servo::{JointCommand, JointServo, VELOCITY_MARGIN};
pub use spawner::Spawner;
pub use suction::{Seal, SuctionState};
pub use world::{Contact, SimWorld};
