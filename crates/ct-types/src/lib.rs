//! The vocabulary every celltwin crate speaks: poses and frames, images, camera models,
//! triangle meshes and primitive shapes, the part catalog, scene snapshots, sensor and light
//! configurations, seeded random streams and stable digests.
//!
//! This crate depends on nothing of ours and knows nothing about physics, rendering, vision
//! or files. Every type here is plain data that a real cell would also have: a camera's
//! calibration, a part's CAD model, an image. Ground truth enters the picture only as a
//! [`SceneSnapshot`], which the physics crate produces and only the renderer and the scorer
//! consume.
//!
//! # Brief overview
//! - [`math`]: nalgebra aliases ([`Iso3`], [`Vec3`], [`Point3`]) and the URDF
//!   roll-pitch-yaw convention ([`iso_from_xyz_rpy`]). Transforms are named
//!   `a_from_b`, so `point_in_a = a_from_b * point_in_b` reads right to left.
//! - [`image`]: [`Image<T>`], row-major, with [`GrayImage`] and [`DepthImage`] aliases.
//! - [`camera`]: [`CameraIntrinsics`] (OpenCV pinhole + radial-tangential distortion) and
//!   [`StereoCalibration`] for a rectified pair.
//! - [`mesh`] and [`shape`]: [`TriMesh`] and the primitive [`Shape`]s bodies are made of.
//! - [`parts`]: the [`PartKind`] catalog of all three cells and their generated geometry.
//! - [`snapshot`]: [`SceneSnapshot`], the read-only view of a world at one instant.
//! - [`sensor`] and [`light`]: typed sensor and light entries of a world.
//! - [`rng`] and [`digest`]: [`SimRng`] streams and the [`Fnv64`] digest used for
//!   determinism checks.
//! - [`human`]: numbers as the commands print them for people (fixed decimals, never `-0.0`,
//!   significant digits, counts with their noun).
//!
//! # Example
//! ```
//! use ct_types::{iso_from_xyz_rpy, Point3};
//! let world_from_camera = iso_from_xyz_rpy([0.0, 0.0, 1.0], [std::f64::consts::PI, 0.0, 0.0]);
//! let point_in_world = world_from_camera * Point3::new(0.0, 0.0, 0.5);
//! assert!((point_in_world.z - 0.5).abs() < 1e-12);
//! ```

pub mod camera;
pub mod digest;
pub mod human;
pub mod image;
pub mod light;
pub mod math;
pub mod mesh;
pub mod parts;
pub mod rng;
pub mod sensor;
pub mod shape;
pub mod snapshot;

pub use camera::{CameraError, CameraIntrinsics, Distortion, StereoCalibration};
pub use digest::Fnv64;
pub use image::{DepthImage, GrayImage, Image};
pub use light::{Light, LightKind, Lighting};
pub use math::{Iso3, Mat3, Point3, UnitQuat, Vec3, iso_from_xyz_rpy, rpy_from_rotation};
pub use mesh::{Aabb, TriMesh};
pub use parts::{PartFamily, PartKind, PartModel, Section, Top};
pub use rng::{SimRng, stream_rng};
pub use sensor::{
    DefocusConfig, Mount, PoseSpec, SensorConfig, SensorModel, StereoConfig, TofConfig,
};
pub use shape::{Material, Shape, Visual};
pub use snapshot::{BodyClass, BodyView, InstanceId, SceneSnapshot};

/// Re-export of nalgebra, so that downstream crates use exactly our version.
pub use nalgebra as na;
