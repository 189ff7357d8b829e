//! Plain-data scene descriptions: world files and robot URDFs, read, checked and turned into
//! typed values, with errors that name the file, the line, the field and what was expected.
//!
//! This crate knows nothing about physics or rendering. It reads text through a [`Source`]
//! (the file system, or the copies of `worlds/` and `robots/` embedded in the binary) and
//! returns a [`WorldSpec`]: robots as [`RobotModel`]s (links, joints, limits, mimic
//! couplings, meshes loaded and kept inside their package) with their suction cups
//! ([`SuctionSpec`]), tables, bins, conveyors, parts, heaps, spawners, lights and sensors, all
//! validated.
//!
//! # Brief overview
//! - [`load_world`] / [`parse_world`]: a world file into a [`WorldSpec`].
//! - [`load_robot`] / [`parse_robot`]: a URDF into a [`RobotModel`], with
//!   [`RobotModel::forward_kinematics`].
//! - [`SceneError`]: `file:line: field: message`; [`SceneWarning`] for what was tolerated.
//! - [`embedded`]: the repository's worlds and robots compiled in.
//!
//! # Example
//! ```
//! let source = ct_scene::embedded::source();
//! let world = ct_scene::load_world(&source, "worlds/kr16_stereo.toml".as_ref()).expect("valid world");
//! assert_eq!(world.robots[0].model.name, "kr16");
//! ```
//!
//! # Limitations
//! - Meshes are STL only. A visual mesh in another format (`.dae`, `.obj`) is skipped with a
//!   warning; a collision mesh in another format is an error, because the physics needs it.
//! - `floating`, `planar` and `spherical` joints are rejected, and mimic chains (a mimic of
//!   a mimic) are not supported.

pub mod bounds;
pub mod embedded;
pub mod error;
pub mod mesh_file;
pub mod source;
pub mod urdf;
pub mod world;

pub use error::{SceneError, SceneWarning};
pub use source::{FsSource, MemorySource, Source};
pub use urdf::{
    CollisionModel, InertialModel, JointKind, JointLimits, JointModel, LinkModel, Mimic, RobotModel, load_robot,
    parse_robot,
};
pub use world::{
    BinSpec, ConveyorSpec, HeapSpec, PartPlacement, PhysicsSettings, RegionSpec, RobotSpec, ServoGains, SpawnerSpec,
    SuctionSpec, TableSpec, WorldSpec, load_world, parse_world,
};
