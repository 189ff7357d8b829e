//! A cell as typed, checked data, read from a world file (`worlds/*.toml`, documented field
//! by field in `worlds/README.md`).
//!
//! [`load_world`] reads the file and the robots it names; [`parse_world`] does the same from
//! text. Either returns a [`WorldSpec`] in which every number has been checked, every name
//! resolved (parts, tables, regions, bins, conveyors, sensor mounts, joints) and every pose
//! converted to a transform, or a [`SceneError`] naming the file, the field and what was
//! expected.

mod file;
pub mod names;
mod spec;
mod suction;

pub use spec::{
    BinSpec, ConveyorSpec, HeapSpec, PartPlacement, PhysicsSettings, RegionSpec, RobotSpec, ServoGains, SpawnerSpec,
    TableSpec, WorldSpec, load_world, parse_world,
};
pub use suction::SuctionSpec;
