//! What an episode reports as it runs, for a recorder (or anything else) to watch. The
//! episode calls these hooks; the default implementations do nothing.

use ct_types::{Iso3, Point3, SceneSnapshot};

/// One object the camera saw, as recognition judged it.
#[derive(Clone, Debug, PartialEq)]
pub struct SeenObject {
    /// Contour in left-image pixels.
    pub contour_px: Vec<[f32; 2]>,
    /// Centroid in left-image pixels.
    pub centroid_px: [f32; 2],
    /// Predicted class name, if any.
    pub class: Option<String>,
    /// Confidence of the prediction.
    pub confidence: Option<f64>,
    /// Whether this is the object the robot will pick.
    pub chosen: bool,
}

/// Episode events.
pub trait Observer {
    /// The simulated time of what follows.
    fn time(&mut self, _sim_time_s: f64) {}
    /// The world now.
    fn scene(&mut self, _snapshot: &SceneSnapshot) {}
    /// A stereo pair and what recognition made of it.
    fn stereo(&mut self, _sensor: &str, _frame: &ct_render::SensorFrame, _disparity: Option<&ct_types::Image<f32>>, _objects: &[SeenObject]) {}
    /// The planned tool path (world frame) and the grasp target.
    fn plan(&mut self, _tool_path: &[Point3], _grasp: &Iso3) {}
    /// The tool centre point now (world frame).
    fn tool(&mut self, _tcp: &Iso3) {}
    /// A named score at the current time.
    fn score(&mut self, _name: &str, _value: f64) {}
    /// A line of narration.
    fn note(&mut self, _text: &str) {}
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}
