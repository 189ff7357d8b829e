//! celltwin's Rerun recorder: it turns what an episode produces — scene snapshots, sensor
//! frames, recognition overlays, planned and executed tool paths, scores — into a Rerun
//! recording, kept in memory and written as an `.rrd` file, or streamed to a viewer.
//!
//! Only this crate (and the binary) depends on `rerun`.
//!
//! # Brief overview
//! - [`Recorder::in_memory`] / [`Recorder::connect`]: one recording per episode.
//! - [`Recorder::set_time`]: the `sim_time` timeline (seconds of simulated time).
//! - [`Recorder::log_scene`]: every body's mesh (once) and pose (every call), under `world/`.
//! - [`Recorder::log_camera`], [`Recorder::log_gray`], [`Recorder::log_depth`]: cameras with
//!   their pinhole models and images; [`Recorder::log_contours`], [`Recorder::log_path3d`],
//!   [`Recorder::log_scalar`], [`Recorder::log_text`] for the rest.
//! - [`write_rrd`]: several in-memory recordings into one `.rrd` file, in the given order.
//! - [`read_rrd`]: a file's recordings, entities, chunk counts and sim-time span.
//! - [`merge_rrd`]: the recordings of several files (a batch's shards) as one, in episode order.
//!
//! # Entity layout
//! `world/bodies/<body name>` (robot links are `world/bodies/<robot>/<link>`) carry a
//! `Transform3D` over time and a static `Mesh3D` child per visual; cameras live at
//! `world/sensors/<sensor>/<camera>` with a `Pinhole` and their images; 2-D overlays are
//! children of the image they annotate; scores are `scores/<name>` scalars.

mod episode_observer;
mod framing;
pub mod inspect;
mod layout;
mod merge;
mod rvl;
mod viewer;

use std::collections::{BTreeMap, BTreeSet};

use layout::{ImageKind, Logged};

pub use episode_observer::{EpisodeRecorder, PIECE_POINTS, TOOL_STEP_M};
pub use inspect::{RrdContents, read_rrd};
pub use merge::merge_rrd;
pub use viewer::{VIEWER_TIMEOUT, check_viewer, viewer_address};

use ct_types::{CameraIntrinsics, DepthImage, GrayImage, Iso3, Point3, SceneSnapshot, Shape};
use rerun::RecordingStream;
use thiserror::Error;

/// A recording that could not be made or written.
#[derive(Debug, Error)]
pub enum RecorderError {
    /// Rerun refused to create or stream the recording.
    #[error("rerun: {0}")]
    Rerun(String),
    /// The `.rrd` file could not be written.
    #[error("{path}: cannot write the recording: {message}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// `--connect`: not a viewer's address, or no viewer there.
    #[error("--connect {url}: {message}")]
    Viewer {
        /// The URL given.
        url: String,
        /// What is wrong.
        message: String,
    },
    /// An `.rrd` file could not be read back.
    #[error("{path}: cannot read the recording: {message}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

fn rr_err(e: impl std::fmt::Display) -> RecorderError {
    RecorderError::Rerun(e.to_string())
}

/// Name of the simulated-time timeline.
pub const SIM_TIME: &str = "sim_time";

/// One episode's recording.
pub struct Recorder {
    rec: RecordingStream,
    memory: Option<rerun::sink::MemorySinkStorage>,
    meshes_logged: BTreeSet<String>,
    /// Each body's pose as last logged: a pose that has not moved is not logged again.
    poses_logged: BTreeMap<String, Iso3>,
    logged: Logged,
}

/// A body that moved less than this since its pose was last logged keeps that pose in the
/// recording (metres; radians for the rotation): resting parts, fixtures and the robot's
/// base cost one row, not one per scene sample.
const POSE_EPSILON: f64 = 2e-5;

fn moved(from: &Iso3, to: &Iso3) -> bool {
    (from.translation.vector - to.translation.vector).norm() > POSE_EPSILON || from.rotation.angle_to(&to.rotation) > POSE_EPSILON
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").field("in_memory", &self.memory.is_some()).finish()
    }
}

fn position(iso: &Iso3) -> [f32; 3] {
    let t = iso.translation.vector;
    [t.x as f32, t.y as f32, t.z as f32]
}

fn transform(iso: &Iso3) -> rerun::Transform3D {
    let q = iso.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(position(iso), rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]))
}

/// Entity path of a body (names may contain `/` for robot links).
pub fn body_path(name: &str) -> String {
    format!("world/bodies/{name}")
}

impl Recorder {
    /// A recording kept in memory (write it with [`write_rrd`]). `recording_id` names it in
    /// the viewer's recording list.
    pub fn in_memory(application: &'static str, recording_id: &str) -> Result<Self, RecorderError> {
        // Chunks cut by size only, not by the wall clock's 200 ms tick: an episode's chunks
        // are the same whatever the machine's speed, and few and large (every chunk carries
        // its own schema, which cost more than the data for the scene's small rows).
        let batching = rerun::log::ChunkBatcherConfig { flush_tick: std::time::Duration::from_secs(24 * 3600), flush_num_bytes: 8 << 20, ..rerun::log::ChunkBatcherConfig::DEFAULT };
        let (rec, storage) = rerun::RecordingStreamBuilder::new(application).recording_id(recording_id.to_string()).recording_name(recording_id.to_string()).batcher_config(batching).memory().map_err(rr_err)?;
        let r = Self { rec, memory: Some(storage), meshes_logged: BTreeSet::new(), poses_logged: BTreeMap::new(), logged: Logged::default() };
        r.log_header(recording_id)?;
        Ok(r)
    }

    /// A recording streamed to a running viewer at `url` (e.g. `rerun+http://127.0.0.1:9876/proxy`).
    pub fn connect(application: &'static str, recording_id: &str, url: &str) -> Result<Self, RecorderError> {
        let rec = rerun::RecordingStreamBuilder::new(application).recording_id(recording_id.to_string()).recording_name(recording_id.to_string()).connect_grpc_opts(url).map_err(rr_err)?;
        let r = Self { rec, memory: None, meshes_logged: BTreeSet::new(), poses_logged: BTreeMap::new(), logged: Logged::default() };
        r.log_header(recording_id)?;
        Ok(r)
    }

    /// The recording's name (an explicit recording id stops the builder from sending its
    /// properties, so the viewer listed every episode as `<unknown>`) and the world's axes.
    fn log_header(&self, name: &str) -> Result<(), RecorderError> {
        self.rec.send_recording_name(name).map_err(rr_err)?;
        self.rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(rr_err)
    }

    /// Moves the `sim_time` timeline to `t` seconds.
    pub fn set_time(&self, sim_time_s: f64) {
        self.rec.set_duration_secs(SIM_TIME, sim_time_s);
    }

    /// Logs every body of `snapshot`: its meshes the first time a body is seen (static), its
    /// pose at the current time if it moved since it was last logged (the viewer holds a
    /// pose until the next one).
    pub fn log_scene(&mut self, snapshot: &SceneSnapshot) -> Result<(), RecorderError> {
        for body in &snapshot.bodies {
            let path = body_path(&body.name);
            if self.meshes_logged.insert(body.name.clone()) {
                for (k, visual) in body.visuals.iter().enumerate() {
                    let mesh = match &visual.shape {
                        Shape::Mesh(m) => m.clone(),
                        other => other.to_trimesh(),
                    };
                    let local = mesh.transformed(&visual.body_from_shape);
                    let [r, g, b] = visual.material.display_rgb;
                    let m = rerun::Mesh3D::new(local.positions.clone())
                        .with_triangle_indices(local.triangles.iter().map(|t| rerun::datatypes::UVec3D::new(t[0], t[1], t[2])))
                        .with_albedo_factor(rerun::Rgba32::from_rgb(r, g, b));
                    self.rec.log_static(format!("{path}/visual_{k}"), &m).map_err(rr_err)?;
                }
            }
            if self.poses_logged.get(&body.name).is_none_or(|last| moved(last, &body.world_from_body)) {
                self.rec.log(path, &transform(&body.world_from_body)).map_err(rr_err)?;
                self.poses_logged.insert(body.name.clone(), body.world_from_body);
            }
        }
        Ok(())
    }

    /// A camera at `path` (e.g. `world/sensors/bumblebee2/left`): its pose and pinhole model
    /// (OpenCV axes: right, down, forward).
    pub fn log_camera(&self, path: &str, intrinsics: &CameraIntrinsics, world_from_camera: &Iso3) -> Result<(), RecorderError> {
        self.rec.log(path, &transform(world_from_camera)).map_err(rr_err)?;
        let pinhole = rerun::Pinhole::from_focal_length_and_resolution([intrinsics.fx as f32, intrinsics.fy as f32], [intrinsics.width as f32, intrinsics.height as f32])
            .with_principal_point([intrinsics.cx as f32 + 0.5, intrinsics.cy as f32 + 0.5])
            .with_camera_xyz(rerun::components::ViewCoordinates::RDF)
            .with_image_plane_distance(0.2);
        self.rec.log(path, &pinhole).map_err(rr_err)
    }

    /// An 8-bit grey image, recorded as a PNG (lossless; the fastest compression, which on
    /// a noisy sensor image keeps about two thirds of the bytes where the recording's own
    /// LZ4 keeps nearly all).
    pub fn log_gray(&mut self, path: &str, image: &GrayImage) -> Result<(), RecorderError> {
        self.logged.image(path, ImageKind::Flat);
        let mut png = Vec::new();
        let encoder = image::codecs::png::PngEncoder::new_with_quality(&mut png, image::codecs::png::CompressionType::Fast, image::codecs::png::FilterType::Adaptive);
        image::ImageEncoder::write_image(encoder, image.as_slice(), image.width() as u32, image.height() as u32, image::ExtendedColorType::L8).map_err(|e| rr_err(format!("{path}: cannot encode the image as PNG: {e}")))?;
        self.rec.log(path, &rerun::EncodedImage::from_file_contents(png).with_media_type(rerun::components::MediaType::PNG)).map_err(rr_err)
    }

    /// A depth image in metres (0 = no data), recorded in whole millimetres (up to 65.5 m)
    /// compressed without loss by [`rvl`] (a smooth surface costs about half a byte a pixel,
    /// a 32-bit float image four), with its colour map stretched over the depths it holds
    /// ([`depth_range`]), so that parts stand out from what they lie on.
    pub fn log_depth(&mut self, path: &str, depth: &DepthImage) -> Result<(), RecorderError> {
        self.logged.image(path, ImageKind::Depth);
        let mm: Vec<u16> = depth.as_slice().iter().map(|&v| depth_mm(v)).collect();
        let blob = rvl::encode(depth.width() as u32, depth.height() as u32, &mm);
        let mut img = rerun::EncodedDepthImage::new(blob).with_media_type(rerun::components::MediaType::RVL).with_meter(1000.0).with_colormap(rerun::components::Colormap::Turbo);
        if let Some((lo, hi)) = depth_range(&mm) {
            img = img.with_depth_range(rerun::components::ValueRange::new(lo, hi));
        }
        self.rec.log(path, &img).map_err(rr_err)
    }

    /// A scalar image (amplitude, confidence), shown with the viewer's colour map; recorded
    /// as half-precision floats (three significant digits: nothing the view shows is lost,
    /// and half the bytes).
    pub fn log_scalar_image(&mut self, path: &str, image: &ct_types::Image<f32>) -> Result<(), RecorderError> {
        self.logged.image(path, ImageKind::Flat);
        let halves: Vec<half::f16> = image.as_slice().iter().map(|&v| half::f16::from_f32(v)).collect();
        let img = rerun::Image::from_elements(&halves, [image.width() as u32, image.height() as u32], rerun::ColorModel::L);
        self.rec.log(path, &img).map_err(rr_err)
    }

    /// A label image (0 = none): regions or classes, one colour per label. Eight bits per
    /// pixel when every label fits, sixteen otherwise.
    pub fn log_labels(&mut self, path: &str, labels: &ct_types::Image<u32>) -> Result<(), RecorderError> {
        self.logged.image(path, ImageKind::Flat);
        let size = [labels.width() as u32, labels.height() as u32];
        let (bytes, datatype) = if labels.as_slice().iter().all(|&l| l <= u32::from(u8::MAX)) {
            (labels.as_slice().iter().map(|&l| l as u8).collect::<Vec<u8>>(), rerun::datatypes::ChannelDatatype::U8)
        } else {
            // Rerun's class ids are 16-bit; labels beyond are folded (they only colour the view).
            (labels.as_slice().iter().flat_map(|&l| (if l == 0 { 0 } else { (((l - 1) % 65535) + 1) as u16 }).to_le_bytes()).collect(), rerun::datatypes::ChannelDatatype::U16)
        };
        let format = rerun::datatypes::ImageFormat::segmentation(size, datatype);
        self.rec.log(path, &rerun::SegmentationImage::new(bytes, format)).map_err(rr_err)
    }

    /// Oriented 3-D boxes in the world frame.
    pub fn log_boxes3d(&self, path: &str, centres: &[Iso3], half_extents: &[[f64; 3]], labels: &[String], rgb: [u8; 3]) -> Result<(), RecorderError> {
        let b = rerun::Boxes3D::from_centers_and_half_sizes(centres.iter().map(position), half_extents.iter().map(|h| [h[0] as f32, h[1] as f32, h[2] as f32]))
            .with_quaternions(centres.iter().map(|c| {
                let q = c.rotation.quaternion();
                rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
            }))
            .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
            .with_labels(labels.iter().map(String::as_str));
        self.rec.log(path, &b).map_err(rr_err)
    }

    /// Coordinate axes (x red, y green, z blue) at poses in the world frame.
    pub fn log_axes(&self, path: &str, poses: &[Iso3], length_m: f64) -> Result<(), RecorderError> {
        let mut origins = Vec::new();
        let mut vectors = Vec::new();
        let mut colors = Vec::new();
        for p in poses {
            for (k, rgb) in [[230u8, 60, 60], [60, 200, 60], [60, 110, 240]].iter().enumerate() {
                let v = p.rotation * ct_types::Vec3::ith(k, length_m);
                origins.push(position(p));
                vectors.push([v.x as f32, v.y as f32, v.z as f32]);
                colors.push(rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2]));
            }
        }
        let a = rerun::Arrows3D::from_vectors(vectors).with_origins(origins).with_colors(colors);
        self.rec.log(path, &a).map_err(rr_err)
    }

    /// Closed 2-D contours (pixel coordinates of the image at the parent path), with labels.
    pub fn log_contours(&self, path: &str, contours: &[Vec<[f32; 2]>], labels: &[String], rgb: [u8; 3]) -> Result<(), RecorderError> {
        let strips: Vec<Vec<[f32; 2]>> = contours
            .iter()
            .map(|c| {
                let mut c = c.clone();
                if let Some(first) = c.first().copied() {
                    c.push(first);
                }
                c
            })
            .collect();
        let s = rerun::LineStrips2D::new(strips).with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])]).with_labels(labels.iter().map(String::as_str));
        self.rec.log(path, &s).map_err(rr_err)
    }

    /// 2-D points with labels (centroids on an image).
    pub fn log_points2d(&self, path: &str, points: &[[f32; 2]], labels: &[String], rgb: [u8; 3]) -> Result<(), RecorderError> {
        let p = rerun::Points2D::new(points.iter().copied()).with_radii([4.0]).with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])]).with_labels(labels.iter().map(String::as_str));
        self.rec.log(path, &p).map_err(rr_err)
    }

    /// A 3-D polyline in the world frame (a tool path).
    pub fn log_path3d(&self, path: &str, points: &[Point3], rgb: [u8; 3]) -> Result<(), RecorderError> {
        let strip: Vec<[f32; 3]> = points.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
        let s = rerun::LineStrips3D::new([strip]).with_radii([0.003]).with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])]);
        self.rec.log(path, &s).map_err(rr_err)
    }

    /// 3-D points in the world frame (grasp targets, ground truth).
    pub fn log_points3d(&self, path: &str, points: &[Point3], labels: &[String], rgb: [u8; 3]) -> Result<(), RecorderError> {
        let p = rerun::Points3D::new(points.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]))
            .with_radii([0.008])
            .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
            .with_labels(labels.iter().map(String::as_str));
        self.rec.log(path, &p).map_err(rr_err)
    }

    /// A scalar time series sample at the current time.
    pub fn log_scalar(&mut self, path: &str, value: f64) -> Result<(), RecorderError> {
        self.logged.score();
        self.rec.log(path, &rerun::Scalars::single(value)).map_err(rr_err)
    }

    /// A line of text at the current time.
    pub fn log_text(&mut self, path: &str, text: &str) -> Result<(), RecorderError> {
        self.logged.text();
        self.rec.log(path, &rerun::TextLog::new(text)).map_err(rr_err)
    }

    /// Sends the viewer layout made from what was logged ([`layout`]), flushes and closes
    /// the recording; returns the in-memory storage, if any.
    pub fn finish(self) -> Result<Option<rerun::sink::MemorySinkStorage>, RecorderError> {
        if !self.logged.is_empty() {
            self.logged.blueprint().send(&self.rec, rerun::blueprint::BlueprintActivation { make_active: true, make_default: true }).map_err(rr_err)?;
        }
        if self.memory.is_some() {
            self.rec.flush_blocking().map_err(rr_err)?;
        } else {
            // A viewer that went away would otherwise keep the batch waiting forever.
            self.rec.flush_with_timeout(VIEWER_TIMEOUT).map_err(|e| rr_err(format!("the viewer did not take the recording within {} s: {e}", VIEWER_TIMEOUT.as_secs())))?;
        }
        Ok(self.memory)
    }
}

/// Metres as whole millimetres; no data (0, negative, not a number) stays 0 and depths past
/// 65.535 m are clamped.
fn depth_mm(v: f32) -> u16 {
    if v.is_finite() && v > 0.0 { (v * 1000.0).round().clamp(1.0, f32::from(u16::MAX)) as u16 } else { 0 }
}

/// The 0.1st and 99.9th percentiles of the valid (non-zero) depths, millimetres, widened to
/// at least 1 cm; `None` when the image holds no depth. Parts that cover a hundredth of the
/// image stay inside the range; a measured image's few wild pixels fall outside it.
fn depth_range(mm: &[u16]) -> Option<(f64, f64)> {
    let mut valid: Vec<u16> = mm.iter().copied().filter(|&v| v > 0).collect();
    if valid.is_empty() {
        return None;
    }
    let n = valid.len();
    let lo = *valid.select_nth_unstable(n / 1000).1;
    let hi = *valid.select_nth_unstable((n - 1) - n / 1000).1;
    let (lo, hi) = (f64::from(lo), f64::from(hi).max(f64::from(lo) + 10.0));
    Some((lo, hi))
}

/// Writes in-memory recordings to `path` as one `.rrd` file, in the order given.
pub fn write_rrd(path: &std::path::Path, recordings: &[rerun::sink::MemorySinkStorage]) -> Result<(), RecorderError> {
    let bytes = rrd_bytes(recordings)?;
    std::fs::write(path, bytes).map_err(|e| RecorderError::Write { path: path.display().to_string(), message: e.to_string() })
}

/// In-memory recordings as the bytes of one `.rrd` file, in the order given (for callers
/// that write the file themselves, e.g. atomically).
pub fn rrd_bytes(recordings: &[rerun::sink::MemorySinkStorage]) -> Result<Vec<u8>, RecorderError> {
    let refs: Vec<&rerun::sink::MemorySinkStorage> = recordings.iter().collect();
    rerun::sink::MemorySinkStorage::concat_memory_sinks_as_bytes(&refs).map_err(rr_err)
}

/// Re-export of the storage type, so callers need not depend on `rerun`.
pub use rerun::sink::MemorySinkStorage;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_is_whole_millimetres_and_no_data_stays_none() {
        assert_eq!(depth_mm(1.2344), 1234);
        assert_eq!(depth_mm(1.2346), 1235);
        assert_eq!(depth_mm(0.0), 0);
        assert_eq!(depth_mm(-1.0), 0);
        assert_eq!(depth_mm(f32::NAN), 0);
        assert_eq!(depth_mm(1e-4), 1, "a depth is never read as no data");
        assert_eq!(depth_mm(100.0), u16::MAX);
    }

    #[test]
    fn the_depth_range_spans_small_parts_on_a_plane_but_not_a_few_wild_pixels() {
        // A table at 1 m, a part 3 cm closer over 1 % of the image, two wild pixels.
        let mut mm = vec![1000u16; 10_000];
        mm[..100].fill(970);
        mm[5000] = 60;
        mm[5001] = 9000;
        mm[6000] = 0;
        assert_eq!(depth_range(&mm), Some((970.0, 1000.0)));
        assert_eq!(depth_range(&[0, 0]), None);
        assert_eq!(depth_range(&[1000; 4]), Some((1000.0, 1010.0)), "at least a centimetre");
    }
}
