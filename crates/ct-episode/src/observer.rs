//! What an episode shows as it runs, for a recorder (or anything else) to watch.
//!
//! The hooks are a small drawing vocabulary — cameras and their images, 2-D overlays on
//! them, 3-D points, paths and boxes in the world frame, scalars and notes — so that a cell
//! decides what to show and a recorder needs no change for a new cell. Every hook has a
//! default that does nothing.
//!
//! Names are entity paths below the recording's roots: cameras and their images under
//! `world/sensors/<camera>/…`, 3-D items under `world/<name>`, scalars under
//! `scores/<name>`.

use ct_types::{CameraIntrinsics, GrayImage, Image, Iso3, Point3, SceneSnapshot};

/// An image a camera produced or that perception made from it.
#[derive(Clone, Copy, Debug)]
pub enum ImageLayer<'a> {
    /// 8-bit grey.
    Gray(&'a GrayImage),
    /// Depth along the camera's `+z`, metres (0 = none).
    Depth(&'a Image<f32>),
    /// A scalar image shown with a colour map (amplitude, confidence, ratios).
    Scalar(&'a Image<f32>),
    /// Region or class labels (0 = none), shown as a segmentation.
    Labels(&'a Image<u32>),
    /// A binary mask (edges), shown as a segmentation of one class.
    Mask(&'a Image<bool>),
}

/// Closed 2-D contours or points drawn over a camera's image, with labels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlay2D {
    /// Closed polylines, pixel coordinates.
    pub contours: Vec<Vec<[f32; 2]>>,
    /// Points (centroids), pixel coordinates.
    pub points: Vec<[f32; 2]>,
    /// One label per contour (or per point when there are no contours).
    pub labels: Vec<String>,
    /// Colour.
    pub rgb: [u8; 3],
}

/// Oriented boxes in the world frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Boxes3D {
    /// Pose of each box's centre.
    pub poses: Vec<Iso3>,
    /// Half extents of each box, metres.
    pub half_extents: Vec<[f64; 3]>,
    /// One label per box.
    pub labels: Vec<String>,
    /// Colour.
    pub rgb: [u8; 3],
}

/// Episode events.
pub trait Observer {
    /// The simulated time of what follows.
    fn time(&mut self, _sim_time_s: f64) {}
    /// The world now (ground truth: bodies and their poses).
    fn scene(&mut self, _snapshot: &SceneSnapshot) {}
    /// A camera `camera` (e.g. `bumblebee2/left`) with its pinhole model and pose.
    fn camera(&mut self, _camera: &str, _intrinsics: &CameraIntrinsics, _world_from_camera: &Iso3) {}
    /// An image `name` of camera `camera`.
    fn image(&mut self, _camera: &str, _name: &str, _image: ImageLayer<'_>) {}
    /// A 2-D overlay `name` on image `image` of camera `camera`.
    fn overlay(&mut self, _camera: &str, _image: &str, _name: &str, _overlay: &Overlay2D) {}
    /// 3-D points `name` (world frame) with labels.
    fn points(&mut self, _name: &str, _points: &[Point3], _labels: &[String], _rgb: [u8; 3]) {}
    /// A 3-D polyline `name` (world frame).
    fn path(&mut self, _name: &str, _points: &[Point3], _rgb: [u8; 3]) {}
    /// Oriented boxes `name` (world frame).
    fn boxes(&mut self, _name: &str, _boxes: &Boxes3D) {}
    /// Coordinate axes `name` at poses (world frame), `length_m` long.
    fn axes(&mut self, _name: &str, _poses: &[Iso3], _length_m: f64) {}
    /// The tool centre point now (world frame): the recorder draws the executed tool path.
    fn tool(&mut self, _tcp: &Iso3) {}
    /// A named scalar at the current time.
    fn score(&mut self, _name: &str, _value: f64) {}
    /// A line of narration.
    fn note(&mut self, _text: &str) {}
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}
