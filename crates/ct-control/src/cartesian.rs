//! Straight-line tool paths: poses interpolated along a line (orientation by slerp), solved
//! waypoint by waypoint with the branch nearest the previous one, and timed within the
//! joints' limits.

use ct_types::Iso3;

use crate::chain::Chain;
use crate::error::ControlError;
use crate::trajectory::WaypointTrajectory;

/// A planned straight-line move.
#[derive(Clone, Debug, PartialEq)]
pub struct CartesianLine {
    /// The timed joint path (chain order).
    pub trajectory: WaypointTrajectory,
    /// The tool poses of the waypoints, base frame (for display).
    pub poses: Vec<Iso3>,
}

/// Plans the straight move of the chain's tip from `start` to `end` (base frame), starting at
/// joints `q_start`, with waypoints at most `step_m` apart, a tip speed of `speed_mps` and an
/// acceleration of `accel_mps2`. `solve` maps (pose, previous joints) to joints.
pub fn cartesian_line(
    chain: &Chain,
    start: &Iso3,
    end: &Iso3,
    q_start: &[f64],
    step_m: f64,
    speed_mps: f64,
    accel_mps2: f64,
    mut solve: impl FnMut(&Iso3, &[f64]) -> Result<Vec<f64>, ControlError>,
) -> Result<CartesianLine, ControlError> {
    let length = (end.translation.vector - start.translation.vector).norm();
    let angle = start.rotation.angle_to(&end.rotation);
    let n = ((length / step_m).ceil() as usize).max((angle / 0.05).ceil() as usize).max(1);
    let mut points = vec![q_start.to_vec()];
    let mut poses = vec![*start];
    let mut arc = vec![0.0];
    for k in 1..=n {
        let u = k as f64 / n as f64;
        let pose = start.lerp_slerp(end, u);
        let prev = points.last().cloned().unwrap_or_default();
        let q = solve(&pose, &prev)?;
        // A branch flip between neighbouring waypoints is not a straight line.
        let jump = q.iter().zip(&prev).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        if jump > 0.5 {
            return Err(ControlError::Unreachable(format!("the straight path needs a {jump:.2} rad joint jump at {:.0} % of its length", u * 100.0)));
        }
        points.push(q);
        poses.push(pose);
        arc.push(length * u + angle * 0.05 * u);
    }
    let vmax: Vec<f64> = chain.joints.iter().map(|j| j.velocity * 0.9).collect();
    Ok(CartesianLine { trajectory: WaypointTrajectory::along_path(points, &arc, speed_mps, accel_mps2, &vmax), poses })
}
