//! An episode observer that records what it sees.

use ct_episode::{Observer, SeenObject};
use ct_render::{SensorFrame, SensorOutput};
use ct_types::{Image, Iso3, Point3, SceneSnapshot};

use crate::Recorder;

/// Records an episode: the scene at the observer's rate, the stereo pair with its disparity,
/// depth and recognition overlays, the planned and the executed tool paths, and the scores.
pub struct EpisodeRecorder {
    recorder: Recorder,
    executed: Vec<Point3>,
    errors: usize,
}

impl std::fmt::Debug for EpisodeRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EpisodeRecorder").field("executed_points", &self.executed.len()).field("errors", &self.errors).finish()
    }
}

impl EpisodeRecorder {
    /// Records into `recorder`.
    pub fn new(recorder: Recorder) -> Self {
        Self { recorder, executed: Vec::new(), errors: 0 }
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

    fn stereo(&mut self, sensor: &str, frame: &SensorFrame, disparity: Option<&Image<f32>>, objects: &[SeenObject]) {
        let SensorOutput::Stereo(pair) = &frame.output else { return };
        let base = format!("world/sensors/{sensor}");
        let k = pair.calibration.intrinsics;
        let world_from_left = frame.ground_truth.world_from_camera;
        let world_from_right = world_from_left * Iso3::translation(pair.calibration.baseline_m, 0.0, 0.0);
        let left = format!("{base}/left");
        let right = format!("{base}/right");
        let mut results = vec![
            self.recorder.log_camera(&left, &k, &world_from_left),
            self.recorder.log_camera(&right, &k, &world_from_right),
            self.recorder.log_gray(&format!("{left}/image"), &pair.left),
            self.recorder.log_gray(&format!("{right}/image"), &pair.right),
            self.recorder.log_depth(&format!("{left}/true_depth"), &frame.ground_truth.depth),
        ];
        if let Some(d) = disparity {
            // Stereo depth from the measured disparity: z = f·b / d.
            let fb = pair.calibration.focal_baseline_px_m() as f32;
            let depth = d.map(|&v| if v > 0.0 && v.is_finite() { fb / v } else { 0.0 });
            results.push(self.recorder.log_depth(&format!("{left}/stereo_depth"), &depth));
        }
        let contours: Vec<Vec<[f32; 2]>> = objects.iter().map(|o| o.contour_px.clone()).collect();
        let labels: Vec<String> = objects
            .iter()
            .map(|o| format!("{} {}{}", o.class.as_deref().unwrap_or("?"), o.confidence.map(|c| format!("{c:.2}")).unwrap_or_default(), if o.chosen { " ← pick" } else { "" }))
            .collect();
        results.push(self.recorder.log_contours(&format!("{left}/image/contours"), &contours, &labels, [60, 220, 90]));
        let centroids: Vec<[f32; 2]> = objects.iter().map(|o| o.centroid_px).collect();
        results.push(self.recorder.log_points2d(&format!("{left}/image/centroids"), &centroids, &labels, [250, 200, 40]));
        for r in results {
            self.check(r);
        }
    }

    fn plan(&mut self, tool_path: &[Point3], grasp: &Iso3) {
        let r1 = self.recorder.log_path3d("world/plan/tool_path", tool_path, [80, 160, 255]);
        let g = Point3::from(grasp.translation.vector);
        let r2 = self.recorder.log_points3d("world/plan/grasp", &[g], &["grasp".to_string()], [255, 80, 80]);
        self.check(r1);
        self.check(r2);
    }

    fn tool(&mut self, tcp: &Iso3) {
        self.executed.push(Point3::from(tcp.translation.vector));
        let r = self.recorder.log_path3d("world/executed/tool_path", &self.executed.clone(), [255, 160, 40]);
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
