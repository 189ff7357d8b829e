//! An arm as a tracker sees it: the serial chain from a fixed link of the robot (the Meka's
//! `upper` torso link, the torso held still) to the tool point, placed in the robot's base
//! frame, and a list of points on the arm, each a sphere, whose positions and Jacobians the
//! obstacle constraints need.

use ct_scene::RobotModel;
use ct_types::{Iso3, Vec3, na};

use crate::chain::Chain;
use crate::error::ControlError;

/// A sphere on one link of the arm: the link's frame carries `offset`, and the sphere of
/// `radius` about it must stay clear of obstacles.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmPoint {
    /// Link name (a link of the chain, between its base and its tip).
    pub link: String,
    /// Centre in the link frame, metres.
    pub offset: Vec3,
    /// Radius, metres.
    pub radius: f64,
}

impl ArmPoint {
    /// A sphere of `radius` about `offset` on `link`.
    pub fn new(link: &str, offset: [f64; 3], radius: f64) -> Self {
        Self {
            link: link.to_string(),
            offset: Vec3::new(offset[0], offset[1], offset[2]),
            radius,
        }
    }
}

/// An [`ArmPoint`] resolved on the chain.
#[derive(Clone, Debug, PartialEq)]
struct ResolvedPoint {
    spec: ArmPoint,
    /// How many of the chain's joints (from the base) move the point.
    joints: usize,
    /// The centre in the frame of the last of those joints (the chain base if none).
    in_last: Vec3,
}

/// The arm: its chain, where the chain sits in the robot's base frame, and the points the
/// obstacle constraints hold. Positions are chain-ordered joint vectors; every Cartesian
/// quantity it returns is in the robot's base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmModel {
    /// The chain from the fixed link to the tool point.
    pub chain: Chain,
    /// Pose of the chain's base link in the robot's base frame (the fixed joints before it at
    /// the positions given to [`ArmModel::new`]).
    pub base_from_chain: Iso3,
    points: Vec<ResolvedPoint>,
}

/// Positions and positional Jacobians (3 × dof) of the tool point and the arm points at one
/// joint vector, base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmKinematics {
    /// Tool point.
    pub tcp: Vec3,
    /// d tcp / d q.
    pub tcp_jacobian: na::Matrix3xX<f64>,
    /// Arm point centres, in the order given.
    pub points: Vec<Vec3>,
    /// d point / d q, one per point.
    pub point_jacobians: Vec<na::Matrix3xX<f64>>,
}

impl ArmModel {
    /// The arm of `model` from link `chain_base` to link `tip`, with the joints between the
    /// robot's root and `chain_base` held at `full_positions` (URDF order; missing entries are
    /// zero, mimics follow), and obstacle points `points` (each on a link of the chain).
    pub fn new(
        model: &RobotModel,
        chain_base: &str,
        tip: &str,
        full_positions: &[f64],
        points: Vec<ArmPoint>,
    ) -> Result<Self, ControlError> {
        if let Some(bad) = full_positions.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::Model(format!(
                "{}: fixed joint position {bad} is not finite",
                model.file
            )));
        }
        let chain = Chain::new(model, chain_base, tip)?;
        let base_i = model.link_index(chain_base).ok_or_else(|| {
            ControlError::Model(format!("{}: no link named {chain_base:?}", model.file))
        })?;
        let base_from_chain = model.forward_kinematics(full_positions)[base_i];
        let mut resolved = Vec::with_capacity(points.len());
        for p in points {
            if !(p.radius.is_finite() && p.radius >= 0.0 && p.offset.iter().all(|v| v.is_finite()))
            {
                return Err(ControlError::Model(format!(
                    "arm point on {:?}: radius {} and offset {:?} must be finite (radius ≥ 0)",
                    p.link, p.radius, p.offset
                )));
            }
            let sub = Chain::new(model, chain_base, &p.link)?;
            let prefix = sub.joints.len() <= chain.joints.len()
                && sub
                    .joints
                    .iter()
                    .zip(&chain.joints)
                    .all(|(a, b)| a.urdf_index == b.urdf_index);
            if !prefix {
                return Err(ControlError::Model(format!(
                    "{}: arm point link {:?} is not on the chain {chain_base:?} → {tip:?}",
                    model.file, p.link
                )));
            }
            let in_last = sub.last_from_tip * na::Point3::from(p.offset);
            resolved.push(ResolvedPoint {
                joints: sub.joints.len(),
                in_last: in_last.coords,
                spec: p,
            });
        }
        Ok(Self {
            chain,
            base_from_chain,
            points: resolved,
        })
    }

    /// The Meka's right arm in `meka.urdf`: `upper` → `hand_tcp`, the torso at zero, with
    /// [`meka_arm_points`].
    pub fn meka_right_arm(model: &RobotModel) -> Result<Self, ControlError> {
        Self::new(model, "upper", "hand_tcp", &[], meka_arm_points())
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The obstacle points, in order.
    pub fn points(&self) -> impl Iterator<Item = &ArmPoint> {
        self.points.iter().map(|p| &p.spec)
    }

    /// Number of obstacle points.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// The tool point at `q`, base frame.
    pub fn tcp(&self, q: &[f64]) -> Vec3 {
        (self.base_from_chain * self.chain.forward(q))
            .translation
            .vector
    }

    /// Positions and Jacobians at `q` (chain order, `dof` entries).
    pub fn kinematics(&self, q: &[f64]) -> ArmKinematics {
        let (frames, tip) = self.chain.frames(q);
        let rot = self.base_from_chain.rotation;
        let n = self.dof();
        let axes: Vec<Vec3> = self
            .chain
            .joints
            .iter()
            .zip(&frames)
            .map(|(j, f)| f.rotation * j.axis)
            .collect();
        let prismatic: Vec<bool> = self.chain.joints.iter().map(|j| j.prismatic).collect();
        // Jacobian of a point moved by the first `m` joints, chain base frame, then rotated.
        let jacobian = |p: &Vec3, m: usize| {
            let mut jac = na::Matrix3xX::zeros(n);
            for k in 0..m {
                let col = if prismatic[k] {
                    axes[k]
                } else {
                    axes[k].cross(&(p - frames[k].translation.vector))
                };
                jac.set_column(k, &(rot * col));
            }
            jac
        };
        let tip_p = tip.translation.vector;
        let tcp_jacobian = jacobian(&tip_p, n);
        let mut points = Vec::with_capacity(self.points.len());
        let mut point_jacobians = Vec::with_capacity(self.points.len());
        for rp in &self.points {
            let frame = if rp.joints == 0 {
                Iso3::identity()
            } else {
                frames[rp.joints - 1]
            };
            let p = (frame * na::Point3::from(rp.in_last)).coords;
            point_jacobians.push(jacobian(&p, rp.joints));
            points.push((self.base_from_chain * na::Point3::from(p)).coords);
        }
        ArmKinematics {
            tcp: (self.base_from_chain * na::Point3::from(tip_p)).coords,
            tcp_jacobian,
            points,
            point_jacobians,
        }
    }

    /// Checks a chain-ordered joint vector: length and finiteness.
    pub fn check_positions(&self, q: &[f64], what: &'static str) -> Result<(), ControlError> {
        if q.len() != self.dof() {
            return Err(ControlError::Model(format!(
                "{what}: {} values for a {}-joint arm",
                q.len(),
                self.dof()
            )));
        }
        if q.iter().any(|v| !v.is_finite()) {
            return Err(ControlError::NotFinite(what));
        }
        Ok(())
    }
}

/// Spheres covering the Meka's hand, wrist and forearm in `meka.urdf` (whose collision shapes
/// envelope the real A2 arm and H2 hand, fingers closed and straight): the finger tips about
/// the tool point, the palm's upper and lower half, the thumb, the wrist joint and the middle
/// and elbow end of the forearm. Every point of those links' collision shapes lies within
/// 18 mm of a sphere (a test holds it under 25 mm), less than the default MPC margin. The upper arm is not listed: it stays
/// well above the belt.
pub fn meka_arm_points() -> Vec<ArmPoint> {
    vec![
        ArmPoint::new("hand_tcp", [0.0, 0.0, -0.005], 0.055),
        ArmPoint::new("palm", [0.0, 0.0, -0.095], 0.065),
        ArmPoint::new("palm", [0.0, 0.0, -0.035], 0.065),
        ArmPoint::new("palm", [-0.065, 0.028, -0.03], 0.045),
        ArmPoint::new("wrist_RIGHT", [0.0, 0.0, 0.0], 0.055),
        ArmPoint::new("wrist_RIGHT", [0.0, 0.0, 0.11], 0.05),
        ArmPoint::new("wrist_RIGHT", [0.0, 0.0, 0.22], 0.05),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meka() -> RobotModel {
        ct_scene::load_robot(
            &ct_scene::embedded::source(),
            "robots/meka/meka.urdf".as_ref(),
        )
        .expect("meka")
    }

    #[test]
    fn point_jacobians_match_finite_differences() {
        let model = meka();
        let arm = ArmModel::meka_right_arm(&model).expect("arm");
        let q = [0.5, 0.2, -0.3, 1.0, 0.4, 0.2, -0.1];
        let k = arm.kinematics(&q);
        let h = 1e-6;
        for j in 0..7 {
            let mut qp = q;
            qp[j] += h;
            let kp = arm.kinematics(&qp);
            let d_tcp = (kp.tcp - k.tcp) / h;
            assert!(
                (d_tcp - k.tcp_jacobian.column(j)).norm() < 1e-5,
                "tcp column {j}"
            );
            for (i, (p, pp)) in k.points.iter().zip(&kp.points).enumerate() {
                let d = (pp - p) / h;
                assert!(
                    (d - k.point_jacobians[i].column(j)).norm() < 1e-5,
                    "point {i} column {j}"
                );
            }
        }
        // The tool point equals the chain's forward kinematics, placed in the base frame.
        let fk = model.forward_kinematics(&[])[model.link_index("upper").expect("upper")]
            * arm.chain.forward(&q);
        assert!((fk.translation.vector - k.tcp).norm() < 1e-12);
    }

    /// Every point of the collision shapes of the Meka's forearm, wrist and hand (fingers
    /// closed) lies within 25 mm of one of [`meka_arm_points`]' spheres, so spheres kept 30 mm
    /// (the MPC's default margin) from an obstacle keep the shapes out of it.
    #[test]
    fn the_meka_spheres_cover_the_hand_and_forearm_shapes() {
        let model = meka();
        let arm = ArmModel::meka_right_arm(&model).expect("arm");
        let q = [0.3, 0.2, 0.1, 0.9, 0.4, 0.3, -0.2];
        let mut full = vec![0.0; model.joints.len()];
        arm.chain.into_full(&q, &mut full);
        let fk = model.forward_kinematics(&full);
        let k = arm.kinematics(&q);
        let radii: Vec<f64> = arm.points().map(|p| p.radius).collect();
        let mut worst = (0.0f64, "");
        for link in [
            "wrist_RIGHT",
            "w_differential_RIGHT",
            "handmount_RIGHT",
            "palm",
            "hand_finger_left",
            "hand_finger_right",
        ] {
            let li = model.link_index(link).expect("link");
            for c in &model.links[li].collisions {
                // The shape's corners and rim points are where it reaches farthest.
                let mesh = c.shape.to_trimesh();
                for p in &mesh.positions {
                    let x = fk[li]
                        * c.link_from_shape
                        * na::Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
                    let d = k
                        .points
                        .iter()
                        .zip(&radii)
                        .map(|(c, r)| (x.coords - c).norm() - r)
                        .fold(f64::INFINITY, f64::min);
                    if d > worst.0 {
                        worst = (d, link);
                    }
                }
            }
        }
        println!(
            "farthest shape point outside the spheres: {:.1} mm ({})",
            worst.0 * 1e3,
            worst.1
        );
        assert!(
            worst.0 <= 0.025,
            "a point of {} lies {:.1} mm outside every sphere",
            worst.1,
            worst.0 * 1e3
        );
    }

    #[test]
    fn points_off_the_chain_are_refused() {
        let model = meka();
        let err = ArmModel::new(
            &model,
            "upper",
            "hand_tcp",
            &[],
            vec![ArmPoint::new("head_shell", [0.0; 3], 0.1)],
        );
        assert!(matches!(err, Err(ControlError::Model(m)) if m.contains("head_shell")));
        let err = ArmModel::new(
            &model,
            "upper",
            "hand_tcp",
            &[],
            vec![ArmPoint::new("palm", [0.0; 3], f64::NAN)],
        );
        assert!(err.is_err());
    }
}
