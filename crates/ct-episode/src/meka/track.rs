//! The target's track: the positions perception reported, with the time each frame was taken,
//! fitted by a straight line in time (the belt moves it at constant velocity) and predicted
//! over the controller's horizon. A target not seen for a while is held where it was predicted
//! (not jumped to), then dropped.

use std::collections::VecDeque;

use ct_types::Vec3;

/// Observations older than this are forgotten, seconds.
const WINDOW_S: f64 = 1.5;
/// A detection farther than this from the prediction starts a new track, metres.
const JUMP_M: f64 = 0.08;
/// Unseen this long, the track is dropped, seconds.
const LOST_S: f64 = 1.5;
/// Largest speed believed, m/s (a belt moves parts at centimetres per second).
const MAX_SPEED_MPS: f64 = 0.3;

/// The tracked target unseen this long, another object's detections may take over, seconds.
const STALE_S: f64 = 0.7;
/// Detections far from the prediction in a row that start a new track.
const OUTLIERS_TO_SWITCH: usize = 3;

/// A target's track.
#[derive(Clone, Debug, Default)]
pub struct Track {
    seen: VecDeque<(f64, Vec3)>,
    /// Consecutive detections far from the prediction (another object, or a wrong one).
    outliers: Vec<(f64, Vec3)>,
}

impl Track {
    /// A frame taken at `t` saw the target at `p` (base frame), or saw none.
    pub fn update(&mut self, t: f64, p: Option<Vec3>) {
        if let Some(p) = p {
            match self.at(t) {
                Some(predicted) if (predicted - p).norm() > JUMP_M => {
                    // Far from the track: an outlier, unless several agree on another object.
                    if self.outliers.last().is_some_and(|(_, q)| (q - p).norm() > JUMP_M) {
                        self.outliers.clear();
                    }
                    self.outliers.push((t, p));
                    // Switch only once the tracked target has not been seen for a while: with
                    // two cylinders in view perception may report either, frame by frame.
                    let stale = self.seen.back().is_none_or(|(t0, _)| t - t0 > STALE_S);
                    if self.outliers.len() >= OUTLIERS_TO_SWITCH && stale {
                        self.seen = self.outliers.drain(..).collect();
                    }
                }
                _ => {
                    self.outliers.clear();
                    self.seen.push_back((t, p));
                }
            }
        }
        while self.seen.front().is_some_and(|(t0, _)| t - t0 > WINDOW_S) && self.seen.len() > 1 {
            self.seen.pop_front();
        }
        if self.seen.back().is_some_and(|(t0, _)| t - t0 > LOST_S) {
            self.seen.clear();
        }
    }

    /// The least-squares line through the observations: position at time `t`.
    fn at(&self, t: f64) -> Option<Vec3> {
        let (p, v, t0) = self.line()?;
        Some(p + v * (t - t0))
    }

    /// `(position at t0, velocity, t0)`.
    fn line(&self) -> Option<(Vec3, Vec3, f64)> {
        let n = self.seen.len();
        if n == 0 {
            return None;
        }
        let t0 = self.seen.iter().map(|s| s.0).sum::<f64>() / n as f64;
        let mean = self.seen.iter().fold(Vec3::zeros(), |a, s| a + s.1) / n as f64;
        let var: f64 = self.seen.iter().map(|s| (s.0 - t0).powi(2)).sum();
        let mut v = if n >= 3 && var > 1e-6 { self.seen.iter().fold(Vec3::zeros(), |a, s| a + (s.1 - mean) * (s.0 - t0)) / var } else { Vec3::zeros() };
        if v.norm() > MAX_SPEED_MPS {
            v *= MAX_SPEED_MPS / v.norm();
        }
        Some((mean, v, t0))
    }

    /// The predicted positions at `t + k·period` for `k = 1…steps`, or `None` without a track.
    pub fn predict(&self, t: f64, period: f64, steps: usize) -> Option<Vec<Vec3>> {
        let (p, v, t0) = self.line()?;
        Some((1..=steps).map(|k| p + v * (t + k as f64 * period - t0)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_target_at_constant_velocity_is_predicted_ahead_and_a_jump_restarts_the_track() {
        let mut track = Track::default();
        let v = Vec3::new(0.0, 0.05, 0.0);
        for k in 0..10 {
            let t = 0.1 * f64::from(k);
            track.update(t, Some(Vec3::new(0.5, -0.3, 1.0) + v * t));
        }
        let p = track.predict(0.9, 0.05, 4).expect("a track");
        let truth = Vec3::new(0.5, -0.3, 1.0) + v * (0.9 + 0.2);
        assert!((p[3] - truth).norm() < 1e-9, "{:?} vs {truth:?}", p[3]);
        // Unseen for a moment: held on its line; then dropped.
        track.update(1.5, None);
        assert!(track.predict(1.5, 0.05, 1).is_some());
        track.update(2.6, None);
        assert!(track.predict(2.6, 0.05, 1).is_none());
        // Another object far away starts a new track; one stray detection does not.
        track.update(3.0, Some(Vec3::new(0.5, 0.2, 1.0)));
        track.update(3.1, Some(Vec3::new(0.5, 0.2, 1.0)));
        track.update(3.2, Some(Vec3::new(0.5, -0.2, 1.0)));
        assert!((track.predict(3.2, 0.05, 1).expect("a track")[0] - Vec3::new(0.5, 0.2, 1.0)).norm() < 1e-9);
        for k in 0..8 {
            track.update(3.3 + 0.1 * f64::from(k), Some(Vec3::new(0.5, -0.2, 1.0)));
        }
        assert!((track.predict(4.0, 0.05, 1).expect("a track")[0] - Vec3::new(0.5, -0.2, 1.0)).norm() < 1e-9);
    }
}
