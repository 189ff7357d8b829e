//! celltwin's renderer: a CPU software rasterizer and the three sensor models of the cells
//! (Bumblebee2 stereo, active depth from defocus with a stripe projector, SR4000 time of
//! flight), each a pure function of a scene snapshot, a sensor config, a seed and a frame
//! index.
//!
//! **Architecture invariant:** among celltwin's crates this one depends on `ct-types` only.
//! It knows nothing of physics, worlds or files: it renders whatever poses a
//! [`ct_types::SceneSnapshot`] holds, and [`export`] hands back bytes for the caller to write.
//!
//! # Brief overview
//! - [`Renderer`] keeps tessellated meshes between frames (keyed by the `Arc` a running world
//!   shares between snapshots). [`Renderer::render_sensor`], or the free [`render_sensor`],
//!   renders one [`SensorFrame`] of a [`ct_types::SensorConfig`] posed at
//!   `snapshot.sensor_pose(&sensor.name)`: the sensor's images ([`SensorOutput`]:
//!   [`StereoImages`], [`DefocusImages`], [`TofImages`]) and its [`GroundTruth`] (depth,
//!   instance mask, normals, per-instance poses, intrinsics and extrinsics, plus disparity,
//!   blur diameters or true range).
//! - [`Renderer::render_view`] renders a plain [`View`] of a [`Camera`] (OpenCV intrinsics
//!   with optional radial-tangential distortion, and `world_from_camera`): shaded intensity,
//!   metric depth, normals and instance ids, without a sensor model.
//!   [`Renderer::render_view_into`] reuses the buffers of a previous view;
//!   [`Renderer::render_view_projected`] adds a posed [`shading::PatternProjector`].
//! - [`export::export_frame`] turns a frame into named PNG and JSON files in memory (the file
//!   names and JSON fields are listed there).
//! - [`fixtures`] builds hand-made snapshots: planes, boxes, the benchmark bin.
//! - [`RenderError`] names what was wrong with the input; nothing in the crate panics on bad
//!   input.
//!
//! The pipeline stages are small modules: [`camera`] (posed pinholes, the plan of a
//! distorted view), `scene` (mesh cache, crease-angle normals), `simplify` (merging coplanar
//! triangles), `raster` (setup, clipping, fixed-point edge functions, bands), `gbuffer`
//! (perspective-correct resolve), [`shading`] (lights, projectors), `shadow` (shadow maps),
//! [`psf`] (defocus blur), [`noise`] (seeded sensor noise), [`sensor`] (`stereo`, `defocus`,
//! `tof`) and [`export`].
//!
//! # Example
//! ```
//! use ct_render::{fixtures, render_sensor, SensorOutput};
//! use ct_types::{SensorModel, StereoConfig};
//!
//! let snapshot = fixtures::bin_scene(5, 7);
//! let bb2 = fixtures::sensor("top", SensorModel::Stereo(StereoConfig::default()));
//! let frame = render_sensor(&snapshot, &bb2, 42, 0).expect("renders");
//! let SensorOutput::Stereo(pair) = &frame.output else { unreachable!() };
//! assert_eq!((pair.left.width(), pair.left.height()), (640, 480));
//! // The floor of the bin is 0.9 m below the camera: its disparity is f·b/z.
//! let centre = 240 * 640 + 320;
//! let z = frame.ground_truth.depth.as_slice()[centre];
//! let d = frame.ground_truth.disparity_px.as_ref().unwrap().as_slice()[centre];
//! assert!((d - 61.62 / z).abs() < 0.01);
//! let files = ct_render::export::export_frame(&frame).expect("encodes");
//! assert!(files.iter().any(|(name, _)| name == "top_left.png"));
//! ```
//!
//! # Design decisions
//! - **Exact, deterministic coverage.** Vertices snap to 1/256 px and coverage uses integer
//!   edge functions with a tie rule, so shared edges never crack or double-draw. The image is
//!   rasterized in bands of 16 rows that stay in cache and run in parallel; each pixel sees
//!   the same triangles in the same order whatever the thread count, and every noise row
//!   seeks to a fixed offset of its stream (`"<sensor>/<image>/<frame>"`), so any number of
//!   threads gives the bytes of one thread.
//! - **Attributes along the true ray.** Each triangle stores `1/z` and `n/z` as planes over
//!   normalised image coordinates; depth and normals are evaluated exactly along each output
//!   pixel's ray. That makes depth perspective-correct, and lets a distorted camera be drawn
//!   as an undistorted cover and resolved along its distorted rays with exact silhouettes.
//! - **Physical units end to end.** Lights are irradiances at 1 m and surfaces Lambertian with
//!   a per-part albedo (optional Blinn–Phong lobe); cameras turn light into electrons (shot
//!   and read noise, full well, ADC); the time-of-flight camera into four-phase samples with
//!   shot noise calibrated on the SR4000's measured 4 mm at 1.3 m.
//! - **Occlusion-aware defocus.** The depth-dependent disc PSF is a normalised gather in which
//!   a source farther than the receiving surface is hidden by it (see [`psf`]).
//! - **Fewer, larger triangles.** Flat faces tessellated into many triangles are merged back
//!   to their outlines when a mesh is first seen, without creating T-junctions.
//!
//! # Limitations
//! - No transparency, textures or interreflections (except the time-of-flight multipath
//!   option); camera pixels are point-sampled (the ToF camera supersamples to mix phasors).
//! - A distorted camera can miss a sliver of geometry narrower than one pixel of its
//!   undistorted cover.
//! - The defocus projector's own blur, diffraction, and the SR4000's lens scattering and
//!   systematic ("wiggling") errors are not modelled.
//! - Geometry nearer than [`RenderOptions::near_m`] (1 cm) is clipped.

pub mod camera;
mod error;
pub mod export;
pub mod fixtures;
mod gbuffer;
pub mod noise;
pub mod psf;
mod raster;
mod renderer;
mod scene;
pub mod sensor;
pub mod shading;
mod shadow;
mod simplify;
mod view;

pub use camera::Camera;
pub use error::RenderError;
pub use renderer::{RenderOptions, Renderer, render_sensor};
pub use scene::CREASE_ANGLE_DEG;
pub use sensor::{DefocusImages, GroundTruth, InstancePose, SensorFrame, SensorOutput, StereoImages, TofImages};
pub use view::View;
