//! A linear time-varying model predictive controller for an arm's tool point with hard
//! obstacle, joint-limit, velocity and acceleration constraints (Meka paper §4.3: the arm
//! follows a moving target at a stand-off and stays out of the conveyor's bounding box).
//!
//! Each control period of length `dt` it solves, over a horizon of `N` periods, the QP in the
//! joint velocities `v₀…v_{N−1}` (held over each period), carried as the joint positions
//! `q₁…q_N` they lead to (`q_{k+1} = q_k + dt·v_k`, `q₀` measured: an invertible change of
//! variables that leaves the QP without equality rows):
//!
//! ```text
//! min Σₖ wₖ‖p̂ₖ(q_k) − r_k‖² + w_v Σ‖v_k‖² + w_a Σ‖(v_k − v_{k−1})/dt‖² + w_n Σ‖N_k(q_k − q_rest)‖²
//! s.t. |v_k| ≤ v_max, |v_k − v_{k−1}| ≤ a_max·dt, q_lo ≤ q_k ≤ q_hi,
//!      n_f·ĉ_{ik}(q_k) ≥ b_f + ρ_i + margin   for every arm sphere i and obstacle
//! ```
//!
//! `p̂ₖ` and `ĉ_{ik}` are the tool point and the sphere centres linearised through their
//! Jacobians about `q̄_k`: the last plan shifted by one period (re-linearised every period;
//! the measured joints where no plan fits). `N_k` projects onto the Jacobian's null space, so
//! the posture pull toward `q_rest` (the first posture seen) never competes with tracking.
//! `v_{−1}` is the last command. The face `f` and its half-space are chosen per sphere and
//! obstacle (see *Outside a box* below). Rows that cannot bind within the horizon (a joint
//! or sphere farther from its bound than the velocity and acceleration limits let it move)
//! are left out, which changes no solution. The QP is solved with clarabel. When it is
//! infeasible, the obstacle and joint-limit rows are relaxed with priced
//! slacks and the least-violating solution is commanded ([`SolveStatus::Relaxed`]); if even
//! that fails the arm brakes ([`SolveStatus::Stopped`]). It never panics on its inputs.
//!
//! # Outside a box
//!
//! The outside of a box is not convex, so a QP cannot hold it. Each solve picks, per
//! constrained point, the face whose plane the point is farthest beyond (the largest of the
//! six face distances; with hysteresis, the face of the last solve unless another is better
//! by more than a set amount) and constrains the predicted point to the half-space beyond
//! that face, inflated by the point's radius and the margin. Every point of that half-space
//! is outside the inflated box, so the constraint is safe; it is also conservative. Failure
//! modes:
//! - **No way around.** A half-space is a wall as wide as the world: a point above the belt
//!   may slide over it but cannot, within one solve, go round its side, even where that is
//!   shorter. It can change side only when it has moved to where another face is best.
//! - **Chattering at edges.** Near an edge or corner two faces are nearly equally good; the
//!   choice can flip from one period to the next. The hysteresis damps this.
//! - **Between the points.** Only the listed spheres are held out; an edge of the box can
//!   still slip between two spheres if they do not overlap along the link.
//! - **Inside.** A point already inside the inflated box has no separating face; the face of
//!   least penetration is chosen and the bound ramps out from where the point is (see
//!   `MpcConfig::escape_speed_mps`) so the problem stays feasible.
//! - **Linearisation.** The constraint holds the *linearised* point; the executed point can
//!   differ by the second-order error of one period's motion (sub-millimetre at 20 Hz).

mod obstacle;
mod qp;

pub use obstacle::{BoxFace, BoxObstacle};

use ct_types::{Vec3, na};

use crate::arm::ArmModel;
use crate::error::ControlError;
use crate::tracker::{
    CommandLimits, ConstraintFace, SolveStatus, Tracker, TrackerStep, check_inputs,
    check_period_and_scales, limit_command,
};
use qp::Qp;

/// Tuning of the MPC. Weights are per period; distances in metres, angles in radians.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcConfig {
    /// Control period, seconds.
    pub period_s: f64,
    /// Horizon, in periods (≥ 1).
    pub horizon: usize,
    /// Weight of the squared tool-point error at each step, 1/m².
    pub tracking_weight: f64,
    /// Weight of the squared tool-point error at the last step, 1/m².
    pub terminal_weight: f64,
    /// Weight of squared joint velocities, s²/rad².
    pub velocity_weight: f64,
    /// Weight of squared joint accelerations (velocity change per period over `period_s`).
    pub acceleration_weight: f64,
    /// Weight of the null-space pull toward the rest posture, 1/rad².
    pub posture_weight: f64,
    /// The rest posture (chain order); `None`: the first measured posture.
    pub rest: Option<Vec<f64>>,
    /// Clearance kept between each arm sphere and every obstacle box, metres.
    pub margin_m: f64,
    /// Fraction of the URDF velocity limits the MPC may command.
    pub velocity_scale: f64,
    /// Fraction of the URDF acceleration limits the MPC may command.
    pub acceleration_scale: f64,
    /// Distance kept from the joint position limits, rad.
    pub joint_limit_margin_rad: f64,
    /// A sphere keeps last period's face unless another face's plane is farther behind it by
    /// more than this, metres.
    pub face_hysteresis_m: f64,
    /// A sphere that starts closer than `radius + margin` (or inside) is required to recede at
    /// this speed, not to jump clear at once, m/s.
    pub escape_speed_mps: f64,
    /// Interior-point iteration limit per solve.
    pub max_iterations: u32,
    /// Linear price of a relaxed constraint's violation (per metre or radian).
    pub relax_linear: f64,
    /// Quadratic price of a relaxed constraint's violation.
    pub relax_quadratic: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self {
            period_s: 0.05,
            horizon: 10,
            tracking_weight: 1.0,
            terminal_weight: 4.0,
            velocity_weight: 1e-4,
            acceleration_weight: 1e-5,
            posture_weight: 1e-3,
            rest: None,
            margin_m: 0.03,
            velocity_scale: 0.9,
            acceleration_scale: 0.9,
            joint_limit_margin_rad: 0.02,
            face_hysteresis_m: 0.01,
            escape_speed_mps: 0.05,
            max_iterations: 100,
            relax_linear: 1e3,
            relax_quadratic: 1e4,
        }
    }
}

/// The MPC tracker. State carried between periods: the last command, the last plan (for
/// re-linearisation) and the chosen faces.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcTracker {
    arm: ArmModel,
    cfg: MpcConfig,
    v_prev: Vec<f64>,
    plan: Option<Vec<Vec<f64>>>,
    faces: Vec<(usize, usize, BoxFace)>,
    rest: Option<Vec<f64>>,
}

/// An obstacle row of the QP, kept to report the constraint afterwards.
struct ObstacleRow {
    point: usize,
    obstacle: usize,
    row: usize,
}

/// A plan deviating from the measured joints by more than this (rad, any joint) is dropped
/// and the problem linearised about the measured joints instead.
const PLAN_MISMATCH_RAD: f64 = 0.05;

impl MpcTracker {
    /// An MPC for `arm`.
    pub fn new(arm: ArmModel, cfg: MpcConfig) -> Result<Self, ControlError> {
        check_period_and_scales(
            cfg.period_s,
            cfg.velocity_scale,
            cfg.acceleration_scale,
            cfg.joint_limit_margin_rad,
        )?;
        let weights = [
            cfg.tracking_weight,
            cfg.terminal_weight,
            cfg.velocity_weight,
            cfg.acceleration_weight,
            cfg.posture_weight,
            cfg.margin_m,
            cfg.face_hysteresis_m,
            cfg.escape_speed_mps,
            cfg.relax_linear,
            cfg.relax_quadratic,
        ];
        if cfg.horizon == 0
            || cfg.max_iterations == 0
            || weights.iter().any(|w| !w.is_finite() || *w < 0.0)
        {
            return Err(ControlError::Model(format!(
                "MPC settings: horizon {} and iteration limit {} must be ≥ 1, weights, margin and speeds finite and ≥ 0",
                cfg.horizon, cfg.max_iterations
            )));
        }
        if let Some(rest) = &cfg.rest {
            arm.check_positions(rest, "MPC rest posture")?;
        }
        let n = arm.dof();
        Ok(Self {
            rest: cfg.rest.clone(),
            arm,
            cfg,
            v_prev: vec![0.0; n],
            plan: None,
            faces: Vec::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &MpcConfig {
        &self.cfg
    }

    /// Joint limits the MPC holds, with the margin, widened to include `q` where it already
    /// lies beyond them (so the arm may stay but never go further).
    fn position_bounds(&self, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let m = self.cfg.joint_limit_margin_rad;
        let lo = self
            .arm
            .chain
            .joints
            .iter()
            .zip(q)
            .map(|(j, &x)| (j.lower + m).min(x))
            .collect();
        let hi = self
            .arm
            .chain
            .joints
            .iter()
            .zip(q)
            .map(|(j, &x)| (j.upper - m).max(x))
            .collect();
        (lo, hi)
    }

    /// Linearisation points q̄₁…q̄_N: the last plan shifted by one period, moved by the
    /// difference between the measured joints and its first step.
    fn linearisation_points(&self, q: &[f64], lo: &[f64], hi: &[f64]) -> Vec<Vec<f64>> {
        let nh = self.cfg.horizon;
        let Some(plan) = self.plan.as_ref().filter(|p| p.len() == nh) else {
            return vec![q.to_vec(); nh];
        };
        let off: Vec<f64> = q.iter().zip(&plan[0]).map(|(a, b)| a - b).collect();
        if off.iter().any(|d| d.abs() > PLAN_MISMATCH_RAD) {
            return vec![q.to_vec(); nh];
        }
        (0..nh)
            .map(|k| {
                let src = &plan[(k + 1).min(nh - 1)];
                src.iter()
                    .zip(&off)
                    .enumerate()
                    .map(|(j, (s, d))| (s + d).clamp(lo[j], hi[j]))
                    .collect()
            })
            .collect()
    }

    /// The face each (sphere, obstacle) pair is held beyond this period, with hysteresis.
    fn choose_face(&self, point: usize, obstacle: usize, o: &BoxObstacle, c: &Vec3) -> BoxFace {
        let (best, best_d) = o.best_face(c);
        let prev = self
            .faces
            .iter()
            .find(|f| f.0 == point && f.1 == obstacle)
            .map(|f| f.2);
        match prev {
            Some(f) if f != best => {
                let d = o.face_distances(c)[BoxFace::ALL.iter().position(|x| *x == f).unwrap_or(0)];
                if d >= best_d - self.cfg.face_hysteresis_m {
                    f
                } else {
                    best
                }
            }
            _ => best,
        }
    }

    /// Braking at the acceleration limits toward rest, within the joint limits.
    fn brake(&self, q: &[f64]) -> Vec<f64> {
        let mut v = vec![0.0; q.len()];
        let lim = CommandLimits {
            dt: self.cfg.period_s,
            velocity_scale: self.cfg.velocity_scale,
            acceleration_scale: self.cfg.acceleration_scale,
            margin: self.cfg.joint_limit_margin_rad,
        };
        limit_command(&self.arm, q, &mut v, &self.v_prev, lim);
        v
    }
}

impl Tracker for MpcTracker {
    fn name(&self) -> &'static str {
        "mpc"
    }

    fn period_s(&self) -> f64 {
        self.cfg.period_s
    }

    fn horizon(&self) -> usize {
        self.cfg.horizon
    }

    fn arm(&self) -> &ArmModel {
        &self.arm
    }

    fn step(
        &mut self,
        q0: &[f64],
        reference: &[Vec3],
        obstacles: &[BoxObstacle],
    ) -> Result<TrackerStep, ControlError> {
        check_inputs(&self.arm, q0, reference, obstacles)?;
        let (n, nh, dt) = (self.arm.dof(), self.cfg.horizon, self.cfg.period_s);
        let cfg = self.cfg.clone();
        let rest = self.rest.get_or_insert_with(|| q0.to_vec()).clone();
        let (lo, hi) = self.position_bounds(q0);
        let vmax: Vec<f64> = self
            .arm
            .chain
            .joints
            .iter()
            .map(|j| j.velocity * cfg.velocity_scale)
            .collect();
        let dvmax: Vec<f64> = self
            .arm
            .chain
            .joints
            .iter()
            .map(|j| j.acceleration * cfg.acceleration_scale * dt)
            .collect();
        // The last command, within today's velocity limit (it always is unless settings changed).
        let v_prev: Vec<f64> = self
            .v_prev
            .iter()
            .zip(&vmax)
            .map(|(v, m)| v.clamp(-m, *m))
            .collect();
        let bars = self.linearisation_points(q0, &lo, &hi);
        let now = self.arm.kinematics(q0);
        let lin: Vec<_> = bars.iter().map(|qb| self.arm.kinematics(qb)).collect();
        let radii: Vec<f64> = self.arm.points().map(|p| p.radius).collect();

        // How far each joint can have moved after k periods (k = 0…N) under the velocity and
        // acceleration limits: rows that cannot bind within that reach are left out, which
        // changes no solution and keeps the problem small.
        let mut travel = vec![vec![0.0; n]; nh + 1];
        for k in 1..=nh {
            for j in 0..n {
                let speed = (v_prev[j].abs() + k as f64 * dvmax[j]).min(vmax[j]);
                travel[k][j] = travel[k - 1][j] + speed * dt;
            }
        }

        // Variables: the joint velocities v₀…v_{N−1}, carried as the positions q₁…q_N they
        // reach (q_{k+1} = q_k + dt·v_k with q₀ measured, an invertible change of variables that
        // needs no equality rows): q_k at (k − 1)·n + j. v_k is the expression `vel(k, j)`.
        let qi = |k: usize, j: usize| (k - 1) * n + j;
        let vel = |k: usize, j: usize| -> (Vec<(usize, f64)>, f64) {
            if k == 0 {
                (vec![(qi(1, j), 1.0 / dt)], -q0[j] / dt)
            } else {
                (vec![(qi(k + 1, j), 1.0 / dt), (qi(k, j), -1.0 / dt)], 0.0)
            }
        };
        // v_k − v_{k−1} (v_{−1} the last command).
        let dvel = |k: usize, j: usize| -> (Vec<(usize, f64)>, f64) {
            let (mut t, c) = vel(k, j);
            if k == 0 {
                return (t, c - v_prev[j]);
            }
            let (t1, c1) = vel(k - 1, j);
            for (col, a) in t1 {
                match t.iter_mut().find(|e| e.0 == col) {
                    Some(e) => e.1 -= a,
                    None => t.push((col, -a)),
                }
            }
            (t, c - c1)
        };
        let neg = |t: &[(usize, f64)]| t.iter().map(|&(c, a)| (c, -a)).collect::<Vec<_>>();
        let mut qp = Qp::new(n * nh);
        let qcols = |k: usize| (0..n).map(|j| qi(k, j)).collect::<Vec<_>>();
        for k in 1..=nh {
            // Tracking: w‖J q_k + (p̄ − J q̄) − r‖².
            let l = &lin[k - 1];
            let jac = na::DMatrix::from_iterator(3, n, l.tcp_jacobian.iter().copied());
            let qb = na::DVector::from_column_slice(&bars[k - 1]);
            let r = reference[(k - 1).min(reference.len() - 1)];
            let target = na::DVector::from_column_slice((r - l.tcp).as_slice()) + &jac * &qb;
            let w = if k == nh {
                cfg.terminal_weight
            } else {
                cfg.tracking_weight
            };
            qp.add_least_squares(&jac, &qcols(k), &target, w);
            // Null-space posture: w‖N (q_k − rest)‖², N = I − J⁺J (damped).
            if cfg.posture_weight > 0.0 {
                let jjt = &jac * jac.transpose() + na::DMatrix::identity(3, 3) * 1e-6;
                if let Some(inv) = jjt.try_inverse() {
                    let null = na::DMatrix::identity(n, n) - jac.transpose() * inv * &jac;
                    let t = &null * na::DVector::from_column_slice(&rest);
                    qp.add_least_squares(&null, &qcols(k), &t, cfg.posture_weight);
                }
            }
        }
        let wa = cfg.acceleration_weight / (dt * dt);
        for k in 0..nh {
            for j in 0..n {
                // Effort and smoothness.
                let (tv, cv) = vel(k, j);
                let (ta, ca) = dvel(k, j);
                qp.add_square(&tv, cv, cfg.velocity_weight);
                qp.add_square(&ta, ca, wa);
                // Velocity and acceleration (hard: v_k = v_{k−1} always meets them). The
                // velocity rows only where the acceleration rows let the joint reach the limit.
                if v_prev[j].abs() + (k + 1) as f64 * dvmax[j] > vmax[j] {
                    qp.le(tv.clone(), vmax[j] - cv, false);
                    qp.le(neg(&tv), vmax[j] + cv, false);
                }
                qp.le(ta.clone(), dvmax[j] - ca, false);
                qp.le(neg(&ta), dvmax[j] + ca, false);
                // Joint limits (soft: relaxed only when the hard problem is infeasible), where
                // the joint can reach them by step k + 1 (elsewhere the row could never bind).
                if q0[j] + travel[k + 1][j] >= hi[j] {
                    qp.le(vec![(qi(k + 1, j), 1.0)], hi[j], true);
                }
                if q0[j] - travel[k + 1][j] <= lo[j] {
                    qp.le(vec![(qi(k + 1, j), -1.0)], -lo[j], true);
                }
            }
        }
        // Obstacles: n·(c̄ + J (q_k − q̄_k)) ≥ b + ρ + margin (ramped out from a start inside).
        let mut rows = Vec::new();
        let mut faces = Vec::new();
        for (oi, o) in obstacles.iter().enumerate() {
            for (pi, c_now) in now.points.iter().enumerate() {
                let face = self.choose_face(pi, oi, o, c_now);
                faces.push((pi, oi, face));
                let (normal, b) = o.face_plane(face);
                let need = b + radii[pi] + cfg.margin_m;
                let s0 = normal.dot(c_now) - need;
                for k in 1..=nh {
                    let l = &lin[k - 1];
                    let jac = &l.point_jacobians[pi];
                    let bound = need + (s0 + k as f64 * dt * cfg.escape_speed_mps).min(0.0);
                    let qb = &bars[k - 1];
                    // The linearised centre ĉ = c̄ + J̄ (q_k − q̄) lies within `reach` of c₀.
                    let reach = (l.points[pi] - c_now).norm()
                        + (0..n)
                            .map(|j| jac.column(j).norm() * (travel[k][j] + (qb[j] - q0[j]).abs()))
                            .sum::<f64>();
                    if normal.dot(c_now) - reach >= bound {
                        continue;
                    }
                    let nj = jac.transpose() * normal;
                    let constant = normal.dot(&l.points[pi])
                        - nj.iter().zip(qb).map(|(a, x)| a * x).sum::<f64>();
                    let terms: Vec<(usize, f64)> = (0..n)
                        .filter(|&j| nj[j] != 0.0)
                        .map(|j| (qi(k, j), -nj[j]))
                        .collect();
                    let row = qp.le(terms, constant - bound, true);
                    rows.push(ObstacleRow {
                        point: pi,
                        obstacle: oi,
                        row,
                    });
                }
            }
        }
        self.faces = faces.clone();

        let (solution, status, iterations) = if !qp.is_finite() {
            (
                None,
                SolveStatus::Stopped {
                    reason: "non-finite problem data".into(),
                },
                0,
            )
        } else {
            match qp.solve(None, cfg.max_iterations) {
                Ok(s) => {
                    let status = if s.full_accuracy {
                        SolveStatus::Solved
                    } else {
                        SolveStatus::AlmostSolved
                    };
                    let it = s.iterations;
                    (Some(s.x), status, it)
                }
                Err(hard) => match qp.solve(
                    Some((cfg.relax_linear, cfg.relax_quadratic)),
                    cfg.max_iterations,
                ) {
                    Ok(s) => {
                        let it = hard.iterations + s.iterations;
                        (
                            Some(s.x),
                            SolveStatus::Relaxed {
                                max_violation: s.max_violation,
                            },
                            it,
                        )
                    }
                    Err(soft) => (
                        None,
                        SolveStatus::Stopped {
                            reason: format!(
                                "hard problem {}, relaxed problem {}",
                                hard.status, soft.status
                            ),
                        },
                        hard.iterations + soft.iterations,
                    ),
                },
            }
        };
        let (velocity, plan, binding) = match &solution {
            Some(x) => {
                let mut v: Vec<f64> = (0..n).map(|j| (x[qi(1, j)] - q0[j]) / dt).collect();
                // Interior-point solutions sit a hair inside or outside their bounds: clip
                // the command onto the limits it was solved under.
                for j in 0..n {
                    v[j] = v[j]
                        .clamp(v_prev[j] - dvmax[j], v_prev[j] + dvmax[j])
                        .clamp(-vmax[j], vmax[j]);
                    v[j] = v[j].clamp((lo[j] - q0[j]) / dt, (hi[j] - q0[j]) / dt);
                }
                let plan: Vec<Vec<f64>> = (1..=nh)
                    .map(|k| (0..n).map(|j| x[qi(k, j)]).collect())
                    .collect();
                let binding: Vec<bool> = rows
                    .iter()
                    .map(|r| qp.le_residual(r.row, x) > -1e-4)
                    .collect();
                (v, Some(plan), binding)
            }
            None => (self.brake(q0), None, vec![false; rows.len()]),
        };
        let next_q: Vec<f64> = q0.iter().zip(&velocity).map(|(a, b)| a + b * dt).collect();
        let predicted_tcp = match &plan {
            Some(p) => p.iter().map(|qk| self.arm.tcp(qk)).collect(),
            None => vec![self.arm.tcp(&next_q)],
        };
        let constraints = faces
            .iter()
            .map(|&(pi, oi, face)| ConstraintFace {
                point: pi,
                obstacle: oi,
                face,
                clearance_m: obstacles[oi].signed_distance(&now.points[pi]) - radii[pi],
                binding: rows
                    .iter()
                    .zip(&binding)
                    .any(|(r, b)| *b && r.point == pi && r.obstacle == oi),
            })
            .collect();
        self.v_prev = velocity.clone();
        self.plan = plan;
        Ok(TrackerStep {
            velocity,
            next_q,
            predicted_tcp,
            constraints,
            status,
            iterations,
        })
    }

    fn reset(&mut self) {
        self.v_prev.iter_mut().for_each(|v| *v = 0.0);
        self.plan = None;
        self.faces.clear();
        self.rest = self.cfg.rest.clone();
    }
}
