//! Perception for the Meka conveyor cell: the 3-D object recognition of "3D object recognition
//! for anthropomorphic robots performing tracking tasks" (shared/papers/003_…, §3) on the
//! frames of a SwissRanger SR4000 time-of-flight camera, rendered by celltwin or captured by a
//! real one.
//!
//! **Architecture invariant:** this crate depends on `ct-types` only (plus serde, thiserror,
//! rayon, rstar and rand). It sees the distance, amplitude and confidence images and the
//! camera's calibration, never ground truth; `tests/scenarios/layering.rs` checks it. Labels
//! enter only through [`training::training_samples`], which turns labelled regions into
//! feature vectors for training and is not called by perception.
//!
//! # Brief overview
//! The input is a [`TofFrame`] (radial distance, amplitude, confidence) and a
//! [`TofCalibration`] (intrinsics and ambiguity range, JSON like a real camera's `C.json`).
//! The paper's Fig. 1, one module per step:
//! - [`cloud`]: the global threshold at the arm's reach and the organised [`cloud::PointCloud`]
//!   (distance along each pixel's unit ray, not `z`).
//! - [`normals`]: k-nearest-neighbour normals (covariance, smallest eigenvector via
//!   [`eigen`], turned toward the camera), with neighbours from an R*-tree (`rstar`,
//!   exact) or from the image grid (a pixel window, then the k nearest in 3-D).
//! - [`plane`] and [`belt`]: RANSAC plane, the conveyor belt, its [`belt::OrientedBox`] (the
//!   obstacle; what it encloses is documented there) and the removal of the points inside.
//! - [`cylinder`]: RANSAC cylinder of the known radius from pairs of oriented points, with the
//!   tests that keep look-alikes out (radius, height, arc, surface coverage, bottle necks).
//! - [`segment`]: the grey image with removed points zeroed, depth clusters, region growing
//!   `|z − S| < T` from seeds in each cluster.
//! - [`features`]: pixel count, GLCM entropy, RSD minimum radii of a fixed number of oriented
//!   points.
//! - [`mlp`] and [`classifier`]: min–max normalisation and the one-hidden-layer sigmoid MLP
//!   trained by gradient-descent back-propagation; [`classifier::TargetClassifier`] is saved
//!   as JSON with its feature settings.
//! - [`pipeline`]: the whole frame, [`perceive`] → [`TofScene`] (belt box, target from
//!   RANSAC or fusion, regions with features and classes), and [`TofPipeline`] to reuse a
//!   calibration's rays.
//! - [`training`]: labelled regions of exported frames → feature vectors, and
//!   [`training::train_classifier`]: labelled frames → a trained classifier (the Meka cell's
//!   preparation and `celltwin vision train-tof` both train through it).
//! - [`objects`]: the objects standing on the belt as boxes (depth clusters of what is left
//!   above it), for the controller to keep out of (not in the paper).
//! - [`self_filter`]: the robot's own body (spheres from its joint readings and the
//!   camera-to-robot calibration) removed from the cloud before the rest (not in the paper).
//! - [`track`]: the target kept through the hand's occlusion while the arm follows it, from
//!   the previous frame's target (not in the paper).
//! - [`marker`]: the bright calibration sphere held by the hand, for the ToF-to-robot
//!   calibration.
//!
//! # Example
//! ```
//! use ct_types::{CameraIntrinsics, Image};
//! use ct_vision_tof::{perceive, TofCalibration, TofFrame, TofPipelineConfig};
//!
//! let calib = TofCalibration { intrinsics: CameraIntrinsics::ideal(176, 144, 220.0), ambiguity_range_m: 4.997 };
//! // A saturated frame: nothing measured is a scene with nothing in it, not an error.
//! let frame = TofFrame { distance: Image::filled(176, 144, 0.0), amplitude: Image::filled(176, 144, 0.0), confidence: Image::filled(176, 144, 0.0) };
//! let scene = perceive(&frame, &calib, None, &TofPipelineConfig::meka_conveyor()).unwrap();
//! assert!(scene.belt.is_none() && scene.target.is_none());
//! ```
//!
//! # Design decisions
//! - **Seeded, thread-independent.** RANSAC draws its hypotheses from `stream_rng(seed, …)`
//!   in batches, scores them in parallel and keeps the best with ties to the earlier one;
//!   normals are per point. Any number of threads gives the same scene.
//! - **The target stands on the belt.** With a belt, the cylinder's axis is set to the belt
//!   normal for the centre fit and its height runs from the belt plane to its highest point,
//!   so a hand hiding its lower part does not move the centre of gravity.
//! - **Settings for the cell** in [`TofPipelineConfig::meka_conveyor`]: reach 1.1 m along the
//!   rays (the belt lies 0.73–0.94 m from the trunk camera, the floor beyond 1.5 m), normals
//!   from the 16 nearest of a 5 × 5 window, belt band 2 cm (the dark belt's noise is about
//!   9 mm), cylinder band 5 mm, radius tolerance 2.5 mm (the bottle's body is 34 mm), region
//!   threshold `T` = 100 grey levels (an object stays one region; regions never leave their
//!   depth cluster), eight RSD points.
//!
//! # Limitations
//! - The RSD radii are dominated by the SR4000's normal noise at these distances (the target's
//!   minimum radius reads about 12 mm for its 30 mm); the classifier learns the pattern but
//!   not the true radius.
//! - An object whose top is cut by the image border is not accepted by RANSAC (its height
//!   and centre are not seen); the fusion stage may still find it. One cut at the side is.
//! - Multipath, lens scattering and motion between the four samples are not compensated.
//! - A distorted calibration undistorts every ray once per [`TofPipeline`]; [`perceive`]
//!   builds a new one per call.

pub mod belt;
pub mod classifier;
pub mod cloud;
pub mod cylinder;
pub mod eigen;
mod error;
pub mod features;
pub mod frame;
pub mod geom;
pub mod marker;
pub mod mlp;
pub mod normals;
pub mod objects;
pub mod pipeline;
pub mod plane;
pub mod segment;
pub mod self_filter;
pub mod track;
pub mod training;

pub use error::{Result, TofVisionError};
pub use frame::{TofCalibration, TofFrame};
pub use pipeline::{Target, TargetSource, TofPipeline, TofPipelineConfig, TofScene, perceive};
