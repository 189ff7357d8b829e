//! The targets' tracks: the positions perception reported, with the time each frame was taken,
//! one track per object, each fitted by a straight line in time (the belt moves parts at
//! constant velocity) and predicted over the controller's horizon; and the one track the arm
//! follows. Perception reports one cylinder per frame, and with two in view it may report
//! either, frame by frame: each report goes to the track it continues (or starts one), so the
//! cylinder that is leaving reach cannot hide the one that is coming into it. A track not seen
//! for a while is held where it was predicted (not jumped to), then dropped.

use std::collections::VecDeque;

use ct_types::Vec3;

/// Observations older than this are forgotten, seconds.
const WINDOW_S: f64 = 1.5;
/// A detection within this of a track's prediction continues it, metres.
const JUMP_M: f64 = 0.08;
/// Unseen this long, a track is dropped, seconds.
const LOST_S: f64 = 1.5;
/// Largest speed believed, m/s (a belt moves parts at centimetres per second).
const MAX_SPEED_MPS: f64 = 0.3;
/// The followed track unseen this long, another (confirmed, wanted) track may take over,
/// seconds.
const STALE_S: f64 = 0.7;
/// Observations within the window before a track may be followed (one stray detection of a
/// look-alike does not move the arm).
const CONFIRMED: usize = 3;
/// Tracks kept at once (the least recently seen goes first).
const MAX_TRACKS: usize = 4;

/// One object's track: its recent observations and their straight line in time.
#[derive(Clone, Debug, Default)]
struct Track {
    seen: VecDeque<(f64, Vec3)>,
}

impl Track {
    fn push(&mut self, t: f64, p: Vec3) {
        self.seen.push_back((t, p));
    }

    /// Forgets observations older than the window (keeping the last); `false` once the track
    /// has not been seen for [`LOST_S`].
    fn prune(&mut self, t: f64) -> bool {
        while self.seen.front().is_some_and(|(t0, _)| t - t0 > WINDOW_S) && self.seen.len() > 1 {
            self.seen.pop_front();
        }
        self.last_seen().is_some_and(|t0| t - t0 <= LOST_S)
    }

    fn last_seen(&self) -> Option<f64> {
        self.seen.back().map(|s| s.0)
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
}

/// Every object's track and the one the arm follows.
#[derive(Clone, Debug, Default)]
pub struct Tracks {
    tracks: Vec<Track>,
    /// Index into `tracks` of the followed one.
    followed: Option<usize>,
}

impl Tracks {
    /// A frame taken at `t` saw a target at `p` (base frame), or saw none. `wanted(q, followed)`
    /// says whether a target at `q` is worth following (within reach; `followed` is true for
    /// the track already followed, so the caller can give it hysteresis).
    pub fn update(&mut self, t: f64, p: Option<Vec3>, wanted: impl Fn(Vec3, bool) -> bool) {
        if let Some(p) = p {
            let nearest = self
                .tracks
                .iter()
                .enumerate()
                .filter_map(|(k, tr)| tr.at(t).map(|q| (k, (q - p).norm())))
                .filter(|(_, d)| *d <= JUMP_M)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(k, _)| k);
            match nearest {
                Some(k) => self.tracks[k].push(t, p),
                None => {
                    let mut track = Track::default();
                    track.push(t, p);
                    self.tracks.push(track);
                }
            }
        }
        // Drop lost tracks (and the least recently seen beyond the limit), keeping `followed`
        // pointing at the same track.
        let followed = self.followed.take();
        let mut kept: Vec<(bool, Track)> = Vec::with_capacity(self.tracks.len());
        for (k, mut tr) in self.tracks.drain(..).enumerate() {
            if tr.prune(t) {
                kept.push((followed == Some(k), tr));
            }
        }
        while kept.len() > MAX_TRACKS {
            let oldest = kept
                .iter()
                .enumerate()
                .filter(|(_, (f, _))| !f)
                .min_by(|a, b| a.1.1.last_seen().unwrap_or(f64::NEG_INFINITY).total_cmp(&b.1.1.last_seen().unwrap_or(f64::NEG_INFINITY)))
                .map(|(k, _)| k);
            match oldest {
                Some(k) => {
                    kept.remove(k);
                }
                None => break,
            }
        }
        self.followed = kept.iter().position(|(f, _)| *f);
        self.tracks = kept.into_iter().map(|(_, tr)| tr).collect();
        self.choose(t, &wanted);
    }

    /// Keeps following the followed track while it is wanted and fresh; otherwise follows the
    /// confirmed, wanted track seen most often (ties: the one seen first), if any.
    fn choose(&mut self, t: f64, wanted: &impl Fn(Vec3, bool) -> bool) {
        let keep = self.followed.is_some_and(|k| {
            let tr = &self.tracks[k];
            let fresh = tr.last_seen().is_some_and(|t0| t - t0 <= STALE_S);
            fresh && tr.at(t).is_some_and(|q| wanted(q, true))
        });
        if keep {
            return;
        }
        let best = self
            .tracks
            .iter()
            .enumerate()
            .filter(|(k, tr)| Some(*k) != self.followed && tr.seen.len() >= CONFIRMED && tr.at(t).is_some_and(|q| wanted(q, false)))
            .max_by(|a, b| a.1.seen.len().cmp(&b.1.seen.len()).then(b.0.cmp(&a.0)))
            .map(|(k, _)| k);
        // Nothing better: hold on to the followed track (the arm goes home when it is out of
        // reach), or follow a confirmed track that is not wanted yet (it may come into reach).
        if best.is_some() {
            self.followed = best;
        } else if self.followed.is_none() {
            self.followed = self.tracks.iter().position(|tr| tr.seen.len() >= CONFIRMED);
        }
    }

    /// The followed track's predicted positions at `t + k·period` for `k = 1…steps`, or `None`
    /// when no track is followed.
    pub fn predict(&self, t: f64, period: f64, steps: usize) -> Option<Vec<Vec3>> {
        let (p, v, t0) = self.tracks.get(self.followed?)?.line()?;
        Some((1..=steps).map(|k| p + v * (t + k as f64 * period - t0)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn everywhere(_: Vec3, _: bool) -> bool {
        true
    }

    #[test]
    fn a_target_at_constant_velocity_is_predicted_ahead_and_held_then_dropped_when_unseen() {
        let mut tracks = Tracks::default();
        let v = Vec3::new(0.0, 0.05, 0.0);
        for k in 0..10 {
            let t = 0.1 * f64::from(k);
            tracks.update(t, Some(Vec3::new(0.5, -0.3, 1.0) + v * t), everywhere);
        }
        let p = tracks.predict(0.9, 0.05, 4).expect("a track");
        let truth = Vec3::new(0.5, -0.3, 1.0) + v * (0.9 + 0.2);
        assert!((p[3] - truth).norm() < 1e-9, "{:?} vs {truth:?}", p[3]);
        // Unseen for a moment: held on its line; then dropped.
        tracks.update(1.5, None, everywhere);
        assert!(tracks.predict(1.5, 0.05, 1).is_some());
        tracks.update(2.6, None, everywhere);
        assert!(tracks.predict(2.6, 0.05, 1).is_none());
    }

    #[test]
    fn one_stray_detection_does_not_move_the_arm_but_a_fresh_track_is_not_given_up() {
        let mut tracks = Tracks::default();
        let (a, b) = (Vec3::new(0.5, 0.2, 1.0), Vec3::new(0.5, -0.2, 1.0));
        for k in 0..3 {
            tracks.update(3.0 + 0.1 * f64::from(k), Some(a), everywhere);
        }
        // A stray detection elsewhere, then several of another object while `a` is still seen:
        // the followed track stays `a` (both wanted, `a` fresh).
        tracks.update(3.3, Some(b), everywhere);
        assert!((tracks.predict(3.3, 0.05, 1).expect("a track")[0] - a).norm() < 1e-9);
        for k in 0..4 {
            let t = 3.4 + 0.2 * f64::from(k);
            tracks.update(t, Some(b), everywhere);
            tracks.update(t + 0.1, Some(a), everywhere);
        }
        assert!((tracks.predict(4.2, 0.05, 1).expect("a track")[0] - a).norm() < 1e-9);
        // `a` no longer seen: after STALE_S the other, confirmed track takes over.
        for k in 0..8 {
            tracks.update(4.3 + 0.1 * f64::from(k), Some(b), everywhere);
        }
        assert!((tracks.predict(5.0, 0.05, 1).expect("a track")[0] - b).norm() < 1e-9);
    }

    #[test]
    fn a_target_leaving_reach_hands_over_to_one_coming_into_it_even_when_both_are_reported() {
        // Two cylinders ride the belt along +y at 5 cm/s, 30 cm apart; reach is |y| < 0.2.
        // Perception reports the leading one (leaving reach) two frames in three.
        let v = Vec3::new(0.0, 0.05, 0.0);
        let lead = |t: f64| Vec3::new(0.5, 0.1, 1.0) + v * t;
        let trail = |t: f64| Vec3::new(0.5, -0.2, 1.0) + v * t;
        let in_reach = |q: Vec3, followed: bool| q.y.abs() < 0.2 + if followed { 0.03 } else { 0.0 };
        let mut tracks = Tracks::default();
        let mut followed_trail_at = None;
        for k in 0..60 {
            let t = 0.1 * f64::from(k);
            let p = if k % 3 == 2 { trail(t) } else { lead(t) };
            tracks.update(t, Some(p), in_reach);
            let Some(now) = tracks.predict(t, 0.05, 1).map(|p| p[0]) else {
                assert!(k < 3, "a track is followed once confirmed, t = {t}");
                continue;
            };
            if k < 10 {
                assert!((now - lead(t + 0.05)).norm() < 1e-6, "follows the lead while it is in reach, t = {t}");
            }
            if followed_trail_at.is_none() && (now - trail(t + 0.05)).norm() < 0.01 {
                followed_trail_at = Some(t);
            }
        }
        // The lead leaves reach (with hysteresis) at t = 2.6 s; the trailing one is in reach
        // from t = 0 and confirmed by then.
        let at = followed_trail_at.expect("the trailing cylinder is followed");
        assert!((2.5..=2.9).contains(&at), "handed over at {at} s");
    }
}
