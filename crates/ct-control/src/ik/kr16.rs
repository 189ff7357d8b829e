//! Closed-form inverse kinematics of a KR16-type arm: three parallel-offset arm joints
//! (a1 about z, a2 and a3 about y) and a spherical wrist (a4 about x, a5 about y, a6 about x).
//!
//! The wrist centre fixes a1 (two branches: facing the target or reaching over the back),
//! a2 and a3 (elbow up or down: a planar two-link problem with the forearm's 35 mm offset as
//! a phase), and the wrist's X-Y-X Euler angles fix a4, a5, a6 (two branches: a5 positive or
//! negative). With a4 and a6 spanning ±350°, every angle also has a 2π twin. Every candidate
//! is checked by forward kinematics and against the joint limits.

use ct_types::{Iso3, Vec3};

use crate::chain::Chain;
use crate::error::ControlError;

/// The KR16 geometry read from a chain (base link → tool frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Kr16Ik {
    chain: Chain,
    d1: f64,
    a1: f64,
    a2: f64,
    a3: f64,
    c3: f64,
    /// Axis sign of each joint (+1 if the joint turns about +z/+y/+x, −1 if about the negative).
    sign: [f64; 6],
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

impl Kr16Ik {
    /// Reads the geometry from `chain`, checking that it has the KR16 structure.
    pub fn new(chain: &Chain) -> Result<Self, ControlError> {
        let bad = |why: String| ControlError::Model(format!("chain {} → {} is not a KR16-type arm: {why}", chain.base, chain.tip));
        if chain.dof() != 6 || chain.joints.iter().any(|j| j.prismatic) {
            return Err(bad(format!("{} joints, expected 6 revolute", chain.dof())));
        }
        let expected_axis = [Vec3::z(), Vec3::y(), Vec3::y(), Vec3::x(), Vec3::y(), Vec3::x()];
        let mut sign = [0.0; 6];
        for (k, j) in chain.joints.iter().enumerate() {
            let d = j.axis.dot(&expected_axis[k]);
            if !close(d.abs(), 1.0) {
                return Err(bad(format!("joint {} axis {:?}", j.name, j.axis.as_slice())));
            }
            sign[k] = d.signum();
            if j.prev_from_joint.rotation.angle() > 1e-9 {
                return Err(bad(format!("joint {} origin is rotated", j.name)));
            }
        }
        let t = |k: usize| chain.joints[k].prev_from_joint.translation.vector;
        let (t1, t2, t3, t4, t5, t6) = (t(0), t(1), t(2), t(3), t(4), t(5));
        let ok = close(t1.x, 0.0) && close(t1.y, 0.0) && close(t2.y, 0.0) && close(t2.z, 0.0) && close(t3.y, 0.0) && close(t3.z, 0.0) && close(t4.y, 0.0) && t5.norm() < 1e-9 && t6.norm() < 1e-9;
        if !ok {
            return Err(bad("joint offsets do not match (d1 along z, a1 and a2 along x, forearm in the x-z plane, spherical wrist)".into()));
        }
        Ok(Self { chain: chain.clone(), d1: t1.z + t2.z, a1: t2.x, a2: t3.x, a3: t4.x, c3: t4.z, sign })
    }

    /// The chain this solver was built from.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Every joint solution (chain order) reaching `base_from_tip` within the joint limits,
    /// including the 2π twins of angles whose range allows them.
    pub fn solve_all(&self, base_from_tip: &Iso3) -> Vec<[f64; 6]> {
        let link6_from_tip = self.chain.last_from_tip;
        let base_from_link6 = base_from_tip * link6_from_tip.inverse();
        let w = base_from_link6.translation.vector;
        let r6 = base_from_link6.rotation;
        let mut out = Vec::new();
        let rxy = (w.x * w.x + w.y * w.y).sqrt();
        let l3 = (self.a3 * self.a3 + self.c3 * self.c3).sqrt();
        let gamma = self.c3.atan2(self.a3);
        for &(theta1, r) in &[(w.y.atan2(w.x), rxy), (w.y.atan2(w.x) + std::f64::consts::PI, -rxy)] {
            let x = r - self.a1;
            let y = -(w.z - self.d1);
            let d = (x * x + y * y - self.a2 * self.a2 - l3 * l3) / (2.0 * self.a2 * l3);
            if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&d) {
                continue;
            }
            let d = d.clamp(-1.0, 1.0);
            for elbow in [1.0, -1.0] {
                let t2 = elbow * d.acos();
                let t1 = y.atan2(x) - (l3 * t2.sin()).atan2(self.a2 + l3 * t2.cos());
                let (theta2, theta3) = (t1, t2 + gamma);
                let r03 = ct_types::UnitQuat::from_axis_angle(&Vec3::z_axis(), theta1) * ct_types::UnitQuat::from_axis_angle(&Vec3::y_axis(), theta2 + theta3);
                let m = (r03.inverse() * r6).to_rotation_matrix();
                let m = m.matrix();
                // M = Rx(θ4)·Ry(θ5)·Rx(θ6).
                let b = m[(0, 0)].clamp(-1.0, 1.0).acos();
                let wrists: Vec<(f64, f64, f64)> = if b.sin().abs() < 1e-9 {
                    // Singular wrist: only θ4 + θ6 (or θ4 − θ6) is determined; put it all in θ6.
                    let sum = m[(2, 1)].atan2(m[(1, 1)]);
                    if m[(0, 0)] > 0.0 { vec![(0.0, 0.0, sum)] } else { vec![(0.0, std::f64::consts::PI, -sum)] }
                } else {
                    let a = m[(1, 0)].atan2(-m[(2, 0)]);
                    let c = m[(0, 1)].atan2(m[(0, 2)]);
                    vec![(a, b, c), (a + std::f64::consts::PI, -b, c + std::f64::consts::PI)]
                };
                for (theta4, theta5, theta6) in wrists {
                    let theta = [theta1, theta2, theta3, theta4, theta5, theta6];
                    let q: Vec<f64> = theta.iter().zip(self.sign).map(|(t, s)| s * t).collect();
                    self.push_with_twins(&q, base_from_tip, &mut out);
                }
            }
        }
        out
    }

    /// Adds `q` and its 2π twins that lie within the limits and reach the target.
    fn push_with_twins(&self, q: &[f64], target: &Iso3, out: &mut Vec<[f64; 6]>) {
        let tau = std::f64::consts::TAU;
        let mut options: Vec<Vec<f64>> = Vec::with_capacity(6);
        for (k, j) in self.chain.joints.iter().enumerate() {
            let base = (q[k] + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI;
            let cand: Vec<f64> = (-2..=2).map(|n| base + n as f64 * tau).filter(|v| *v >= j.lower - 1e-9 && *v <= j.upper + 1e-9).collect();
            if cand.is_empty() {
                return;
            }
            options.push(cand);
        }
        let mut idx = [0usize; 6];
        loop {
            let sol: [f64; 6] = std::array::from_fn(|k| options[k][idx[k]]);
            let fk = self.chain.forward(&sol);
            let err = crate::chain::pose_error(&fk, target);
            if err.norm() < 1e-6 && !out.iter().any(|o| o.iter().zip(&sol).all(|(a, b)| (a - b).abs() < 1e-9)) {
                out.push(sol);
            }
            // Next combination.
            let mut k = 0;
            while k < 6 {
                idx[k] += 1;
                if idx[k] < options[k].len() {
                    break;
                }
                idx[k] = 0;
                k += 1;
            }
            if k == 6 {
                break;
            }
        }
    }

    /// The solution nearest `current` (chain order) in joint space, weighting the wrist less
    /// than the arm.
    pub fn solve_nearest(&self, base_from_tip: &Iso3, current: &[f64]) -> Result<[f64; 6], ControlError> {
        let weights = [3.0, 3.0, 2.0, 1.0, 1.0, 1.0];
        self.solve_all(base_from_tip)
            .into_iter()
            .min_by(|a, b| {
                let cost = |s: &[f64; 6]| s.iter().zip(current).zip(weights).map(|((x, y), w)| w * (x - y).powi(2)).sum::<f64>();
                cost(a).total_cmp(&cost(b))
            })
            .ok_or_else(|| {
                let p = base_from_tip.translation.vector;
                ControlError::Unreachable(format!("no KR16 joint solution within the limits reaches ({:.3}, {:.3}, {:.3})", p.x, p.y, p.z))
            })
    }
}
