//! Recognition for the KR16 stereo cell: the method of "Using Object's Contour, Form and
//! Depth to Embed Recognition Capability into Industrial Robots" (shared/papers/000_…),
//! working on any rectified stereo pair, rendered by celltwin or captured by a real
//! Bumblebee2.
//!
//! **Architecture invariant:** this crate depends on `ct-types` only (plus serde,
//! serde_json, rayon, thiserror, and rand for seeded shuffles; `tests/layering.rs` checks
//! it). It sees images and calibration, never ground truth: nothing that holds the world's
//! state is in its dependency graph.
//!
//! # Brief overview
//! The pipeline of the paper, one module per step:
//! - [`segment`]: binarisation (Otsu or a fixed level), objects in the paper's order (top to
//!   bottom, then left to right), clockwise 8-connected boundary, area, perimeter, centroid
//!   ([`segment::segment_objects`] → [`segment::Blob`]).
//! - [`bof`]: the Boundary Object Function, 180 normalised centroid-to-contour distances
//!   ([`bof::bof`]).
//! - [`sfs`]: shape from shading (Worthington–Hancock needle map, [`sfs::LightCalibration`]),
//!   the Hessian of the recovered surface, [`shape_index`] classes of Table 2, the
//!   175-element histogram ([`sfs::analyse_blob`]); [`light`] estimates the light from an
//!   image of a sphere.
//! - [`stereo`]: SAD block matching with left-right check and subpixel refinement
//!   ([`stereo::block_match`] → [`stereo::DisparityMap`]).
//! - [`depth`]: the 16 × 11 disparity histogram and the grasp facts (highest point, height
//!   above the support, centroid in 3-D: [`depth::object_depth`]).
//! - [`descriptor`]: the 531-element [`descriptor::Kr16Descriptor`], any
//!   [`descriptor::FeatureSet`], [`descriptor::describe_pair`], which observes every object
//!   of a pair, and [`descriptor::find_part`], which picks "part X" among them.
//! - [`artmap`]: Fuzzy ARTMAP ([`artmap::FuzzyArtmap`]) with JSON save/load;
//!   [`voting`]: several networks trained on shuffled orders, by majority (order
//!   robustness); [`factored`]: one network per attribute of the classes (section by BOF,
//!   top by depth), beside the paper's single network.
//! - [`synth`]: analytic test patterns (polygons, Lambertian surfaces, random-dot pairs, and
//!   a stand-in table scene of the eight workpieces for tests and benchmarks).
//!
//! # Example
//! ```
//! use ct_vision::artmap::{FuzzyArtmap, FuzzyArtmapConfig};
//! use ct_vision::descriptor::FeatureSet;
//! use ct_vision::segment::{SegmentConfig, segment_objects};
//! use ct_vision::{bof, synth};
//!
//! // Two parts on a dark table: a square (class 0) and a five-pointed star (class 1).
//! let parts = [synth::regular_polygon(60.0, 60.0, 40.0, 4, 0.3), synth::star(180.0, 70.0, 45.0, 20.0, 5, 0.0)];
//! let mut image = synth::polygon_image(240, 140, &parts[0], 210, 25);
//! let star = synth::polygon_image(240, 140, &parts[1], 210, 25);
//! for (p, s) in image.as_mut_slice().iter_mut().zip(star.as_slice()) {
//!     *p = (*p).max(*s);
//! }
//! // Objects come in the paper's order: the square's top corner is higher than the star's tip.
//! let blobs = segment_objects(&image, &SegmentConfig::default())?;
//! assert_eq!(blobs.len(), 2);
//! let samples: Vec<(Vec<f32>, usize)> =
//!     blobs.iter().enumerate().map(|(class, b)| Ok((bof::bof(b)?.to_vec(), class))).collect::<ct_vision::Result<_>>()?;
//! let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), FeatureSet::BOF.len())?;
//! net.train(&samples)?;
//! // A rotated star is still a star.
//! let turned = synth::polygon_image(240, 140, &synth::star(120.0, 70.0, 45.0, 20.0, 5, 0.5), 210, 25);
//! let blob = &segment_objects(&turned, &SegmentConfig::default())?[0];
//! assert_eq!(net.predict(&bof::bof(blob)?)?.map(|p| p.class), Some(1));
//! # Ok::<(), ct_vision::VisionError>(())
//! ```
//!
//! For a stereo pair, [`descriptor::describe_pair`] does all of it: it matches the pair,
//! segments the left image and returns, per object, the blob, its 531-element descriptor and
//! its 3-D facts for the grasp.
//!
//! # Design decisions
//! - **Sans IO, no panics on input.** Functions take images and calibrations and return
//!   [`VisionError`]s that name what was wrong (size mismatches against the calibration,
//!   empty images, NaN, out-of-range configs); there is no `unwrap` on input data.
//! - **Deterministic.** No clocks, no unseeded randomness; the parallel block matcher is
//!   bit-identical to the serial one because its costs are exact integers.
//! - **The left image is the reference**: disparities, segmentation and SFS are in its frame
//!   (the convention of [`ct_types::StereoConfig`]). The paper used the right camera; swap the
//!   roles only together with the sign of the disparity.
//! - **Descriptor scaling**: every element is a ratio in `[0, 1]` (see [`descriptor`]), as
//!   Fuzzy ARTMAP's complement coding needs.
//! - **Concave BOF rule**: the farthest crossing of each ray (see [`bof`]).
//! - **Depth histogram bins**: depth below the object's own top by default, which needs no
//!   matched support (celltwin's renders are untextured); height above the surrounding
//!   support is the option for textured tables (see [`depth`]). The paper does not say what
//!   its 16 bins span.
//!
//! # Limitations
//! - SFS assumes one distant light and Lambertian reflectance, and is ill-posed: with the
//!   light along the view a saddle looks like a dome (see [`sfs`]).
//! - Block matching needs texture: on uniform surfaces the disparity is sparse (uniqueness
//!   and left-right checks reject ambiguous matches). Uniform Lambertian parts still match on
//!   their shading and edges (29–81 % of their pixels in `tests/untextured.rs`), an
//!   untextured table hardly at all, so [`depth::ObjectDepth::height_m`] is then `None`;
//!   below 10 % valid pixels an object's depth histogram is refused.
//! - Heights above the support assume the camera looks roughly perpendicular onto it.
//! - SFS and stereo pull in opposite directions: stereo needs texture, SFS reads texture as
//!   shape. On the synthetic scenes (lightly textured parts) SFS is the weakest of the three
//!   cues; BOF + Depth carry the recognition.
//! - Costs: one 640×480 pair with 8 objects takes ~0.1 s on this VM, most of it SFS
//!   (≈ 28 ms per object at the default 100 iterations; fewer iterations trade saddle
//!   accuracy for speed).

pub mod artmap;
pub mod bof;
pub mod depth;
pub mod descriptor;
pub mod error;
pub mod factored;
pub mod light;
pub mod marker;
pub mod segment;
pub mod sfs;
pub mod shape_index;
pub mod stereo;
pub mod support;
pub mod synth;
pub mod voting;

pub use error::{Result, VisionError};
