//! Damped least-squares inverse kinematics for any chain, with joint limits and, for
//! redundant arms (the Meka's 7 joints), a null-space pull toward a rest posture.

use ct_types::{Iso3, na};

use crate::chain::{Chain, pose_error};
use crate::error::ControlError;

/// Tuning of the damped least-squares solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DlsConfig {
    /// Damping λ (m): keeps steps bounded near singularities.
    pub damping: f64,
    /// Largest joint step per iteration, rad.
    pub max_step: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Position tolerance, m.
    pub position_tolerance: f64,
    /// Orientation tolerance, rad.
    pub rotation_tolerance: f64,
    /// Weight of orientation against position errors (1 m ≙ 1/weight rad).
    pub rotation_weight: f64,
    /// Gain of the null-space pull toward the rest posture.
    pub null_space_gain: f64,
}

impl Default for DlsConfig {
    fn default() -> Self {
        Self { damping: 0.02, max_step: 0.2, max_iterations: 300, position_tolerance: 1e-6, rotation_tolerance: 1e-5, rotation_weight: 0.3, null_space_gain: 0.05 }
    }
}

/// What a DLS solve reached.
#[derive(Clone, Debug, PartialEq)]
pub struct DlsSolution {
    /// Joint positions, chain order.
    pub q: Vec<f64>,
    /// Remaining position error, m.
    pub position_error_m: f64,
    /// Remaining orientation error, rad.
    pub rotation_error_rad: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// Solves for `base_from_tip` from `start`, pulling redundant arms toward `rest` (chain order).
/// `position_only` ignores orientation (a 3-DoF target for any arm).
pub fn solve_dls(chain: &Chain, target: &Iso3, start: &[f64], rest: Option<&[f64]>, position_only: bool, cfg: &DlsConfig) -> Result<DlsSolution, ControlError> {
    let n = chain.dof();
    let mut q: Vec<f64> = start.to_vec();
    chain.clamp(&mut q);
    let rows = if position_only { 3 } else { 6 };
    let mut iterations = 0;
    loop {
        let fk = chain.forward(&q);
        let e6 = pose_error(&fk, target);
        let (pe, re) = (e6.fixed_rows::<3>(0).norm(), e6.fixed_rows::<3>(3).norm());
        if pe <= cfg.position_tolerance && (position_only || re <= cfg.rotation_tolerance) {
            return Ok(DlsSolution { q, position_error_m: pe, rotation_error_rad: re, iterations });
        }
        if iterations >= cfg.max_iterations {
            return Err(ControlError::Unreachable(format!("damped least squares stopped {pe:.2e} m and {re:.2e} rad from the target after {iterations} iterations")));
        }
        iterations += 1;
        let j_full = chain.jacobian(&q);
        let mut j = j_full.rows(0, rows).into_owned();
        let mut e = na::DVector::from_iterator(rows, e6.iter().take(rows).copied());
        if !position_only {
            for r in 3..6 {
                e[r] *= cfg.rotation_weight;
                for c in 0..n {
                    j[(r, c)] *= cfg.rotation_weight;
                }
            }
        }
        let jjt = &j * j.transpose() + na::DMatrix::identity(rows, rows) * (cfg.damping * cfg.damping);
        let Some(inv) = jjt.try_inverse() else { return Err(ControlError::Unreachable("singular damped Jacobian".into())) };
        let j_pinv = j.transpose() * inv;
        let mut dq = &j_pinv * &e;
        if let Some(rest) = rest {
            // The damped projector leaks into the task, so the pull fades out near the target
            // and the final iterations converge on the task alone.
            let fade = (e.norm() / 0.01).min(1.0);
            let null = na::DMatrix::identity(n, n) - &j_pinv * &j;
            let pull = na::DVector::from_iterator(n, rest.iter().zip(&q).map(|(r, v)| r - v));
            dq += null * pull * (cfg.null_space_gain * fade);
        }
        let biggest = dq.amax();
        if biggest > cfg.max_step {
            dq *= cfg.max_step / biggest;
        }
        for (v, d) in q.iter_mut().zip(dq.iter()) {
            *v += d;
        }
        chain.clamp(&mut q);
        if q.iter().any(|v| !v.is_finite()) {
            return Err(ControlError::NotFinite("joint position"));
        }
    }
}
