//! Joint trajectories within velocity and acceleration limits.
//!
//! - [`JointTrajectory`]: a synchronised trapezoidal move from one joint vector to another;
//!   every joint starts and stops together, none exceeds its limits.
//! - [`WaypointTrajectory`]: densely sampled joint waypoints (a Cartesian line solved by IK)
//!   timed by a trapezoidal profile along the path and slowed wherever a joint would exceed
//!   its limits.

/// A synchronised trapezoidal joint move.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTrajectory {
    start: Vec<f64>,
    delta: Vec<f64>,
    duration_s: f64,
    accel_s: f64,
}

/// Shortest trapezoid (or triangle) time for a distance `d` at limits `v`, `a`.
fn min_time(d: f64, v: f64, a: f64) -> f64 {
    let d = d.abs();
    if d < 1e-12 {
        return 0.0;
    }
    if d > v * v / a { d / v + v / a } else { 2.0 * (d / a).sqrt() }
}

impl JointTrajectory {
    /// Plans from `start` to `goal` within per-joint velocity `vmax` and acceleration `amax`.
    pub fn plan(start: &[f64], goal: &[f64], vmax: &[f64], amax: &[f64]) -> Self {
        let delta: Vec<f64> = goal.iter().zip(start).map(|(g, s)| g - s).collect();
        let mut t = delta.iter().zip(vmax).zip(amax).map(|((d, v), a)| min_time(*d, *v, *a)).fold(0.0, f64::max);
        if t == 0.0 {
            return Self { start: start.to_vec(), delta, duration_s: 0.0, accel_s: 0.0 };
        }
        // The normalised profile s(t) ∈ [0, 1] peaks at velocity 1/(T − ta) and acceleration
        // 1/(ta (T − ta)); find the shortest T with a feasible ta for every joint.
        let need_a = delta.iter().zip(amax).map(|(d, a)| d.abs() / a).fold(0.0, f64::max);
        let need_v = delta.iter().zip(vmax).map(|(d, v)| d.abs() / v).fold(0.0, f64::max);
        loop {
            let disc = t * t - 4.0 * need_a;
            if disc >= 0.0 {
                let ta = (t - disc.sqrt()) / 2.0;
                if t - ta >= need_v - 1e-12 {
                    return Self { start: start.to_vec(), delta, duration_s: t, accel_s: ta.max(1e-9) };
                }
            }
            t *= 1.002;
        }
    }

    /// Duration, seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Normalised position, velocity of the profile at `t`.
    fn profile(&self, t: f64) -> (f64, f64) {
        let (big_t, ta) = (self.duration_s, self.accel_s);
        if big_t <= 0.0 || t >= big_t {
            return (1.0, 0.0);
        }
        if t <= 0.0 {
            return (0.0, 0.0);
        }
        let vp = 1.0 / (big_t - ta);
        let ap = vp / ta;
        if t < ta {
            (0.5 * ap * t * t, ap * t)
        } else if t <= big_t - ta {
            (0.5 * ap * ta * ta + vp * (t - ta), vp)
        } else {
            let r = big_t - t;
            (1.0 - 0.5 * ap * r * r, ap * r)
        }
    }

    /// Joint positions and velocities at time `t` (clamped to the ends).
    pub fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let (s, sd) = self.profile(t);
        (self.start.iter().zip(&self.delta).map(|(a, d)| a + d * s).collect(), self.delta.iter().map(|d| d * sd).collect())
    }
}

/// Time-stamped joint waypoints, interpolated linearly.
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointTrajectory {
    times_s: Vec<f64>,
    points: Vec<Vec<f64>>,
}

impl WaypointTrajectory {
    /// Times `points` (joint vectors a short distance apart along a path whose lengths are
    /// `arc`, metres, with `arc[0] = 0`) with a trapezoidal profile of `speed` and `accel`
    /// along the path, then stretches every segment in which a joint would exceed `vmax`.
    pub fn along_path(points: Vec<Vec<f64>>, arc: &[f64], speed: f64, accel: f64, vmax: &[f64]) -> Self {
        let total = arc.last().copied().unwrap_or(0.0);
        let profile = JointTrajectory::plan(&[0.0], &[total], &[speed], &[accel]);
        // Time at which the profile reaches each arc length (the profile is monotonic).
        let time_at = |s: f64| {
            let (mut lo, mut hi) = (0.0, profile.duration_s());
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if profile.sample(mid).0[0] < s { lo = mid } else { hi = mid }
            }
            hi
        };
        let mut times = vec![0.0];
        for k in 1..points.len() {
            let nominal = time_at(arc[k]) - time_at(arc[k - 1]);
            let needed = points[k].iter().zip(&points[k - 1]).zip(vmax).map(|((a, b), v)| (a - b).abs() / v).fold(0.0, f64::max);
            times.push(times[k - 1] + nominal.max(needed));
        }
        Self { times_s: times, points }
    }

    /// Duration, seconds.
    pub fn duration_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(0.0)
    }

    /// The last waypoint.
    pub fn end(&self) -> Option<&[f64]> {
        self.points.last().map(Vec::as_slice)
    }

    /// Joint positions and velocities at `t`.
    pub fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.points.first().map(Vec::len).unwrap_or(0);
        if self.points.len() < 2 || t <= 0.0 {
            return (self.points.first().cloned().unwrap_or_default(), vec![0.0; n]);
        }
        if t >= self.duration_s() {
            return (self.points.last().cloned().unwrap_or_default(), vec![0.0; n]);
        }
        let k = self.times_s.partition_point(|&x| x <= t).clamp(1, self.points.len() - 1);
        let (t0, t1) = (self.times_s[k - 1], self.times_s[k]);
        let u = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
        let (a, b) = (&self.points[k - 1], &self.points[k]);
        let q = a.iter().zip(b).map(|(x, y)| x + u * (y - x)).collect();
        let qd = a.iter().zip(b).map(|(x, y)| if t1 > t0 { (y - x) / (t1 - t0) } else { 0.0 }).collect();
        (q, qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synchronised_move_respects_every_limit_and_ends_together() {
        let (start, goal) = ([0.0, 1.0, -0.5], [2.0, 0.5, -0.5]);
        let (v, a) = ([1.0, 0.2, 1.0], [2.0, 0.5, 1.0]);
        let traj = JointTrajectory::plan(&start, &goal, &v, &a);
        let dt = 1e-3;
        let mut prev = traj.sample(0.0).1;
        let mut t = 0.0;
        while t <= traj.duration_s() + 2.0 * dt {
            let (q, qd) = traj.sample(t);
            for k in 0..3 {
                assert!(qd[k].abs() <= v[k] + 1e-9, "joint {k} velocity {} at t {t}", qd[k]);
                assert!((qd[k] - prev[k]).abs() / dt <= a[k] * 1.001 + 1e-6, "joint {k} acceleration at t {t}");
                assert!(q[k].is_finite());
            }
            prev = qd;
            t += dt;
        }
        assert_eq!(traj.sample(traj.duration_s() + 1.0).0, goal.to_vec());
        // Joint 1 (0.5 rad at 0.2 rad/s, 0.5 rad/s²) needs 0.5/0.2 + 0.2/0.5 = 2.9 s, the
        // longest of the three; the others stretch to match.
        assert!((traj.duration_s() - 2.9).abs() < 0.01, "{}", traj.duration_s());
    }

    #[test]
    fn waypoints_slow_down_where_a_joint_would_be_too_fast() {
        let points = vec![vec![0.0], vec![0.5], vec![0.6]];
        let arc = [0.0, 0.01, 0.02];
        let traj = WaypointTrajectory::along_path(points, &arc, 1.0, 10.0, &[1.0]);
        // The first segment moves the joint 0.5 rad: at 1 rad/s it takes at least 0.5 s.
        assert!(traj.duration_s() >= 0.6 - 1e-9, "{}", traj.duration_s());
        let (q, _) = traj.sample(0.25);
        assert!((q[0] - 0.25).abs() < 1e-9);
    }
}
