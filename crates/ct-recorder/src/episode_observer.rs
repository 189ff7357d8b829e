//! An episode observer that records what it is shown.

use ct_episode::{Boxes3D, ImageLayer, Observer, Overlay2D};
use ct_types::{CameraIntrinsics, Iso3, Point3, SceneSnapshot};

use crate::Recorder;

/// Records an episode: the scene at the observer's rate, cameras with their images and
/// overlays, 3-D points, paths, boxes and axes, the executed tool path, and the scores.
///
/// The executed tool path is kept as pieces of up to [`PIECE_POINTS`] points under
/// `world/executed/tool_path/<piece>`, each logged as it grows (with a point each
/// [`TOOL_STEP_M`] the tool moves), so that the viewer shows the path up to the time cursor
/// and a long episode costs rows in proportion to its length, not to its square.
pub struct EpisodeRecorder {
    recorder: Recorder,
    piece: Vec<Point3>,
    pieces: usize,
    errors: usize,
}

/// Points of one piece of the executed tool path (each piece starts at the last point of
/// the one before).
pub const PIECE_POINTS: usize = 128;

/// The tool path gains a point when the tool has moved this far from the last one, metres.
pub const TOOL_STEP_M: f64 = 1e-3;

impl std::fmt::Debug for EpisodeRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EpisodeRecorder").field("tool_path_pieces", &self.pieces).field("errors", &self.errors).finish()
    }
}

/// Entity path of camera `camera`.
fn camera_path(camera: &str) -> String {
    format!("world/sensors/{camera}")
}

impl EpisodeRecorder {
    /// Records into `recorder`.
    pub fn new(recorder: Recorder) -> Self {
        Self { recorder, piece: Vec::new(), pieces: 0, errors: 0 }
    }

    /// The recording, and how many log calls failed (a failed call drops that entry, it does
    /// not stop the episode).
    pub fn finish(self) -> Result<(Option<crate::MemorySinkStorage>, usize), crate::RecorderError> {
        let errors = self.errors;
        Ok((self.recorder.finish()?, errors))
    }

    fn check(&mut self, r: Result<(), crate::RecorderError>) {
        if r.is_err() {
            self.errors += 1;
        }
    }
}

impl Observer for EpisodeRecorder {
    fn time(&mut self, sim_time_s: f64) {
        self.recorder.set_time(sim_time_s);
    }

    fn scene(&mut self, snapshot: &SceneSnapshot) {
        let r = self.recorder.log_scene(snapshot);
        self.check(r);
    }

    fn camera(&mut self, camera: &str, intrinsics: &CameraIntrinsics, world_from_camera: &Iso3) {
        let r = self.recorder.log_camera(&camera_path(camera), intrinsics, world_from_camera);
        self.check(r);
    }

    fn image(&mut self, camera: &str, name: &str, image: ImageLayer<'_>) {
        let path = format!("{}/{name}", camera_path(camera));
        let r = match image {
            ImageLayer::Gray(g) => self.recorder.log_gray(&path, g),
            ImageLayer::Depth(d) => self.recorder.log_depth(&path, d),
            ImageLayer::Scalar(s) => self.recorder.log_scalar_image(&path, s),
            ImageLayer::Labels(l) => self.recorder.log_labels(&path, l),
            ImageLayer::Mask(m) => self.recorder.log_labels(&path, &m.map(|&b| u32::from(b))),
        };
        self.check(r);
    }

    fn overlay(&mut self, camera: &str, image: &str, name: &str, overlay: &Overlay2D) {
        let path = format!("{}/{image}/{name}", camera_path(camera));
        let r = if overlay.contours.is_empty() {
            self.recorder.log_points2d(&path, &overlay.points, &overlay.labels, overlay.rgb)
        } else {
            self.recorder.log_contours(&path, &overlay.contours, &overlay.labels, overlay.rgb)
        };
        self.check(r);
    }

    fn points(&mut self, name: &str, points: &[Point3], labels: &[String], rgb: [u8; 3]) {
        let r = self.recorder.log_points3d(&format!("world/{name}"), points, labels, rgb);
        self.check(r);
    }

    fn path(&mut self, name: &str, points: &[Point3], rgb: [u8; 3]) {
        let r = self.recorder.log_path3d(&format!("world/{name}"), points, rgb);
        self.check(r);
    }

    fn boxes(&mut self, name: &str, boxes: &Boxes3D) {
        let r = self.recorder.log_boxes3d(&format!("world/{name}"), &boxes.poses, &boxes.half_extents, &boxes.labels, boxes.rgb);
        self.check(r);
    }

    fn axes(&mut self, name: &str, poses: &[Iso3], length_m: f64) {
        let r = self.recorder.log_axes(&format!("world/{name}"), poses, length_m);
        self.check(r);
    }

    fn tool(&mut self, tcp: &Iso3) {
        let p = Point3::from(tcp.translation.vector);
        if self.piece.last().is_some_and(|last| (p - last).norm() < TOOL_STEP_M) {
            return;
        }
        if self.piece.len() == PIECE_POINTS {
            let last = self.piece[PIECE_POINTS - 1];
            self.piece.clear();
            self.piece.push(last);
            self.pieces += 1;
        }
        self.piece.push(p);
        let r = self.recorder.log_path3d(&format!("world/executed/tool_path/{:04}", self.pieces), &self.piece, [255, 160, 40]);
        self.check(r);
    }

    fn score(&mut self, name: &str, value: f64) {
        let r = self.recorder.log_scalar(&format!("scores/{name}"), value);
        self.check(r);
    }

    fn note(&mut self, text: &str) {
        let r = self.recorder.log_text("log", text);
        self.check(r);
    }
}
