//! Trackers: controllers that, once per control period, turn measured arm joints and a
//! reference path for the tool point into joint-velocity commands. [`crate::MpcTracker`]
//! keeps the arm out of obstacle boxes; [`IkTracker`], the baseline, aims the tool point
//! straight at the reference with damped least squares and knows no obstacle. A cell picks
//! one by name with [`make_tracker`].
//!
//! # Driving a cell's position servos
//! Every control period (`period_s`, 50 ms by default: 12 physics steps at 240 Hz) the cell
//! passes the measured arm joints (`arm.chain.from_full(..)`), the tool positions wanted one,
//! two, … `horizon()` periods ahead in the robot's base frame (a target's stand-off point
//! predicted at constant velocity: [`constant_velocity_reference`]) and the obstacle boxes.
//! The command `velocity` is held for the period. For position servos, integrate it from the
//! last *commanded* positions (not the measured ones, so servo lag does not accumulate) into
//! a ramp `q_c(t) = q_c(t₀) + v·(t − t₀)`, and at each physics step command
//! `q_c(t) + v·|v|/(2·a) + v·h/2` (`a` the servo's acceleration limit, `h` the physics step):
//! a setpoint generator that plans to stop at its goal then moves at `v` instead of braking.
//! Commanding `next_q` once per period also works, with a few millimetres more lag.
use ct_types::{Vec3, na};

use crate::arm::ArmModel;
use crate::error::ControlError;
use crate::ik::{DlsConfig, solve_dls};
use crate::mpc::{BoxFace, BoxObstacle, MpcConfig, MpcTracker};

/// How a period's command was reached.
#[derive(Clone, Debug, PartialEq)]
pub enum SolveStatus {
    /// The problem was solved to full accuracy (IK: converged onto the reference).
    Solved,
    /// Solved to reduced accuracy (IK: the reference was out of reach; best effort).
    AlmostSolved,
    /// The hard problem was infeasible: the least-violating solution, whose worst soft
    /// constraint (obstacle clearance or joint limit) is violated by `max_violation`
    /// (metres or radians).
    Relaxed {
        /// Worst violation of a relaxed constraint.
        max_violation: f64,
    },
    /// No solution: the arm brakes at its acceleration limits toward rest.
    Stopped {
        /// Why (the solver's status).
        reason: String,
    },
}

impl SolveStatus {
    /// Whether the command satisfies every constraint (solved, to full or reduced accuracy).
    pub fn is_feasible(&self) -> bool {
        matches!(self, SolveStatus::Solved | SolveStatus::AlmostSolved)
    }
}

/// One obstacle constraint of a period: a sphere on the arm against a box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstraintFace {
    /// Index of the arm point ([`ArmModel::points`]).
    pub point: usize,
    /// Index of the obstacle.
    pub obstacle: usize,
    /// The face whose half-space the point was held in.
    pub face: BoxFace,
    /// The sphere's present clearance to the (not inflated) box, metres (negative: inside).
    pub clearance_m: f64,
    /// Whether the constraint binds somewhere on the horizon (within 0.1 mm).
    pub binding: bool,
}

/// What a tracker commands for one period.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackerStep {
    /// Joint velocities to hold over the next period, rad/s (chain order).
    pub velocity: Vec<f64>,
    /// The joint positions they lead to after one period.
    pub next_q: Vec<f64>,
    /// The tool point's predicted path, one point per period ahead (base frame; the MPC's
    /// whole horizon, the IK tracker's single next point).
    pub predicted_tcp: Vec<Vec3>,
    /// The obstacle constraints (empty for the IK tracker).
    pub constraints: Vec<ConstraintFace>,
    /// How the command was reached.
    pub status: SolveStatus,
    /// Solver iterations (interior-point iterations of the MPC, summed over a relaxed
    /// re-solve; DLS iterations of the IK tracker).
    pub iterations: u32,
}

/// A controller run once per control period.
pub trait Tracker: Send {
    /// `"mpc"` or `"ik"`.
    fn name(&self) -> &'static str;

    /// The control period, seconds.
    fn period_s(&self) -> f64;

    /// How many reference points a step uses (one per period ahead; a shorter reference is
    /// extended with its last point).
    fn horizon(&self) -> usize;

    /// The arm it drives.
    fn arm(&self) -> &ArmModel;

    /// One period: measured joints `q` (chain order), the reference tool positions at one,
    /// two, … periods ahead (base frame), and the obstacles (base frame).
    fn step(
        &mut self,
        q: &[f64],
        reference: &[Vec3],
        obstacles: &[BoxObstacle],
    ) -> Result<TrackerStep, ControlError>;

    /// Forgets the state carried between periods (last command, last plan, chosen faces).
    fn reset(&mut self);
}

/// The tool positions a target moving at constant velocity calls for: `position + standoff
/// + velocity·k·period` for `k = 1…steps` (all base frame).
pub fn constant_velocity_reference(
    position: Vec3,
    velocity: Vec3,
    standoff: Vec3,
    period_s: f64,
    steps: usize,
) -> Vec<Vec3> {
    (1..=steps)
        .map(|k| position + standoff + velocity * (k as f64 * period_s))
        .collect()
}

/// Tuning of the IK baseline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkTrackerConfig {
    /// Control period, seconds.
    pub period_s: f64,
    /// Fraction of the URDF velocity limits commanded at most.
    pub velocity_scale: f64,
    /// Fraction of the URDF acceleration limits commanded at most.
    pub acceleration_scale: f64,
    /// Distance kept from the joint limits, rad.
    pub joint_limit_margin_rad: f64,
    /// The DLS solver's tuning.
    pub dls: DlsConfig,
}

impl Default for IkTrackerConfig {
    fn default() -> Self {
        Self {
            period_s: 0.05,
            velocity_scale: 0.9,
            acceleration_scale: 0.9,
            joint_limit_margin_rad: 0.02,
            dls: DlsConfig {
                max_iterations: 100,
                position_tolerance: 1e-5,
                ..DlsConfig::default()
            },
        }
    }
}

/// The baseline: each period, damped least-squares IK from the measured joints onto the
/// first reference point (position only, a null-space pull toward the first posture seen),
/// the joint step turned into velocities and limited (velocity by uniform scaling, then
/// acceleration and joint limits per joint). It knows no obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct IkTracker {
    arm: ArmModel,
    cfg: IkTrackerConfig,
    v_prev: Vec<f64>,
    rest: Option<Vec<f64>>,
}

impl IkTracker {
    /// A tracker for `arm`.
    pub fn new(arm: ArmModel, cfg: IkTrackerConfig) -> Result<Self, ControlError> {
        check_period_and_scales(
            cfg.period_s,
            cfg.velocity_scale,
            cfg.acceleration_scale,
            cfg.joint_limit_margin_rad,
        )?;
        let n = arm.dof();
        Ok(Self {
            arm,
            cfg,
            v_prev: vec![0.0; n],
            rest: None,
        })
    }
}

/// Checks the settings every tracker shares.
pub(crate) fn check_period_and_scales(
    period_s: f64,
    velocity_scale: f64,
    acceleration_scale: f64,
    margin: f64,
) -> Result<(), ControlError> {
    let ok = period_s.is_finite()
        && period_s > 0.0
        && velocity_scale > 0.0
        && velocity_scale <= 1.0
        && acceleration_scale > 0.0
        && acceleration_scale <= 1.0
        && margin.is_finite()
        && margin >= 0.0;
    if ok {
        Ok(())
    } else {
        Err(ControlError::Model(format!(
            "tracker settings: period {period_s} s (> 0), velocity scale {velocity_scale} and acceleration scale {acceleration_scale} (in (0, 1]), joint-limit margin {margin} rad (≥ 0)"
        )))
    }
}

/// Checks a step's inputs.
pub(crate) fn check_inputs(
    arm: &ArmModel,
    q: &[f64],
    reference: &[Vec3],
    obstacles: &[BoxObstacle],
) -> Result<(), ControlError> {
    arm.check_positions(q, "measured joint positions")?;
    if reference.is_empty() {
        return Err(ControlError::Model("tracker reference: no points".into()));
    }
    if reference.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(ControlError::NotFinite("tracker reference point"));
    }
    for (i, o) in obstacles.iter().enumerate() {
        let finite = o
            .base_from_box
            .translation
            .vector
            .iter()
            .chain(o.base_from_box.rotation.coords.iter())
            .all(|v| v.is_finite());
        if !finite || !o.half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(ControlError::Model(format!(
                "obstacle {i}: pose or half extents {:?} not finite and positive",
                o.half_extents
            )));
        }
    }
    Ok(())
}

/// The limits a command is clipped to: one period `dt`, the shares of the URDF velocity and
/// acceleration limits, and the distance kept from the joint limits.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CommandLimits {
    pub dt: f64,
    pub velocity_scale: f64,
    pub acceleration_scale: f64,
    pub margin: f64,
}

/// Limits a velocity command per joint: acceleration from `v_prev`, the velocity limit, and
/// the joint limits (shrunk by the margin) after one period.
pub(crate) fn limit_command(
    arm: &ArmModel,
    q: &[f64],
    v: &mut [f64],
    v_prev: &[f64],
    lim: CommandLimits,
) {
    for (k, j) in arm.chain.joints.iter().enumerate() {
        let (vmax, dv) = (
            j.velocity * lim.velocity_scale,
            j.acceleration * lim.acceleration_scale * lim.dt,
        );
        let mut x = v[k]
            .clamp(v_prev[k] - dv, v_prev[k] + dv)
            .clamp(-vmax, vmax);
        // Never further past a limit than the joint already is.
        let (lo, hi) = (
            (j.lower + lim.margin).min(q[k]),
            (j.upper - lim.margin).max(q[k]),
        );
        x = x.clamp((lo - q[k]) / lim.dt, (hi - q[k]) / lim.dt);
        v[k] = x;
    }
}

impl Tracker for IkTracker {
    fn name(&self) -> &'static str {
        "ik"
    }

    fn period_s(&self) -> f64 {
        self.cfg.period_s
    }

    fn horizon(&self) -> usize {
        1
    }

    fn arm(&self) -> &ArmModel {
        &self.arm
    }

    fn step(
        &mut self,
        q: &[f64],
        reference: &[Vec3],
        obstacles: &[BoxObstacle],
    ) -> Result<TrackerStep, ControlError> {
        check_inputs(&self.arm, q, reference, obstacles)?;
        let dt = self.cfg.period_s;
        let rest = self.rest.get_or_insert_with(|| q.to_vec()).clone();
        // The target in the chain's base frame.
        let target_c = self
            .arm
            .base_from_chain
            .inverse_transform_point(&na::Point3::from(reference[0]));
        let target = ct_types::Iso3::from_parts(
            na::Translation3::from(target_c.coords),
            ct_types::UnitQuat::identity(),
        );
        let (q_goal, status, iterations) = match solve_dls(
            &self.arm.chain,
            &target,
            q,
            Some(&rest),
            true,
            &self.cfg.dls,
        ) {
            Ok(s) => (s.q, SolveStatus::Solved, s.iterations as u32),
            Err(_) => {
                // Out of reach (or not converged): one damped step toward it, best effort.
                let k = self.arm.kinematics(q);
                let e = reference[0] - k.tcp;
                let j = &k.tcp_jacobian;
                let lambda2 = self.cfg.dls.damping * self.cfg.dls.damping;
                let jjt = j * j.transpose() + na::Matrix3::identity() * lambda2;
                let dq = jjt
                    .try_inverse()
                    .map(|inv| j.transpose() * (inv * e))
                    .unwrap_or_else(|| na::DVector::zeros(q.len()));
                (
                    q.iter().zip(dq.iter()).map(|(a, b)| a + b).collect(),
                    SolveStatus::AlmostSolved,
                    self.cfg.dls.max_iterations as u32,
                )
            }
        };
        let mut v: Vec<f64> = q_goal.iter().zip(q).map(|(g, x)| (g - x) / dt).collect();
        // Velocity limit by uniform scaling (keeps the direction), then per joint.
        let scale = self
            .arm
            .chain
            .joints
            .iter()
            .zip(&v)
            .map(|(j, x)| {
                if x.abs() > 0.0 {
                    (j.velocity * self.cfg.velocity_scale / x.abs()).min(1.0)
                } else {
                    1.0
                }
            })
            .fold(1.0, f64::min);
        v.iter_mut().for_each(|x| *x *= scale);
        limit_command(
            &self.arm,
            q,
            &mut v,
            &self.v_prev,
            CommandLimits {
                dt,
                velocity_scale: self.cfg.velocity_scale,
                acceleration_scale: self.cfg.acceleration_scale,
                margin: self.cfg.joint_limit_margin_rad,
            },
        );
        self.v_prev = v.clone();
        let next_q: Vec<f64> = q.iter().zip(&v).map(|(a, b)| a + b * dt).collect();
        Ok(TrackerStep {
            predicted_tcp: vec![self.arm.tcp(&next_q)],
            velocity: v,
            next_q,
            constraints: Vec::new(),
            status,
            iterations,
        })
    }

    fn reset(&mut self) {
        self.v_prev.iter_mut().for_each(|v| *v = 0.0);
        self.rest = None;
    }
}

/// Which tracker a cell runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackerKind {
    /// [`MpcTracker`].
    Mpc,
    /// [`IkTracker`].
    Ik,
}

impl std::str::FromStr for TrackerKind {
    type Err = ControlError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "mpc" => Ok(TrackerKind::Mpc),
            "ik" => Ok(TrackerKind::Ik),
            other => Err(ControlError::Model(format!(
                "unknown tracker {other:?} (expected \"mpc\" or \"ik\")"
            ))),
        }
    }
}

/// The tracker named `name` (`"mpc"` or `"ik"`) for `arm`; each uses its own settings.
pub fn make_tracker(
    name: &str,
    arm: ArmModel,
    mpc: MpcConfig,
    ik: IkTrackerConfig,
) -> Result<Box<dyn Tracker>, ControlError> {
    Ok(match name.parse::<TrackerKind>()? {
        TrackerKind::Mpc => Box::new(MpcTracker::new(arm, mpc)?),
        TrackerKind::Ik => Box::new(IkTracker::new(arm, ik)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_constant_velocity_references() {
        assert_eq!("mpc".parse::<TrackerKind>(), Ok(TrackerKind::Mpc));
        assert_eq!("ik".parse::<TrackerKind>(), Ok(TrackerKind::Ik));
        assert!("MPC".parse::<TrackerKind>().is_err());
        let r = constant_velocity_reference(
            Vec3::new(0.5, -0.4, 0.9),
            Vec3::new(0.0, 0.05, 0.0),
            Vec3::new(-0.1, 0.0, 0.15),
            0.05,
            4,
        );
        assert_eq!(r.len(), 4);
        assert!(
            (r[0] - Vec3::new(0.4, -0.3975, 1.05)).norm() < 1e-12
                && (r[3] - Vec3::new(0.4, -0.39, 1.05)).norm() < 1e-12
        );
    }

    #[test]
    fn commands_are_limited_per_joint() {
        let model = ct_scene::load_robot(
            &ct_scene::embedded::source(),
            "robots/meka/meka.urdf".as_ref(),
        )
        .expect("meka");
        let arm = ArmModel::meka_right_arm(&model).expect("arm");
        let j = &arm.chain.joints;
        // j3's lower limit is −0.0049 rad: from 0.01 rad a fast move down stops at the margin.
        let q = [0.5, 0.2, 0.0, 0.01, 0.0, 0.0, 0.0];
        let mut v = vec![10.0, -10.0, 0.0, -10.0, 0.0, 0.0, 0.0];
        let v_prev = vec![j[0].velocity, 0.0, 0.0, -j[3].velocity * 0.9, 0.0, 0.0, 0.0];
        limit_command(
            &arm,
            &q,
            &mut v,
            &v_prev,
            CommandLimits {
                dt: 0.05,
                velocity_scale: 0.9,
                acceleration_scale: 0.9,
                margin: 0.0,
            },
        );
        assert!((v[0] - 0.9 * j[0].velocity).abs() < 1e-12, "velocity limit");
        assert!(
            (v[1] + 0.9 * j[1].acceleration * 0.05).abs() < 1e-12,
            "acceleration limit"
        );
        assert!(
            (q[3] + v[3] * 0.05 - j[3].lower).abs() < 1e-12,
            "joint limit: {}",
            q[3] + v[3] * 0.05
        );
    }
}
