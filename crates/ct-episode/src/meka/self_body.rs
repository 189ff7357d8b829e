//! The robot's own body as the cell's perception is told it: every visual shape of the arm's
//! links (everything that moves with the arm's first joint, hand and calibration marker
//! included) covered by a few spheres, placed each frame by forward kinematics at the joint
//! readings and through the *estimated* camera-to-robot transform. Perception removes the
//! points inside them (`ct_vision_tof::self_filter`); nothing here reads where the arm really
//! is.

use ct_scene::RobotModel;
use ct_types::{Iso3, Point3, Shape, Vec3};
use ct_vision_tof::self_filter::BodySphere;

/// A sphere fixed to one link.
#[derive(Clone, Debug, PartialEq)]
struct LinkSphere {
    link: usize,
    centre: Vec3,
    radius_m: f64,
}

/// The spheres covering the arm.
#[derive(Clone, Debug, PartialEq)]
pub struct SelfBody {
    spheres: Vec<LinkSphere>,
}

/// Spheres covering a shape's bounding box in the shape frame: along its longest axis, spaced
/// by at most the cross-section's half diagonal.
fn cover(shape: &Shape) -> Vec<(Vec3, f64)> {
    let (centre, half) = match shape {
        Shape::Cuboid { half_extents } => (Vec3::zeros(), Vec3::from(*half_extents)),
        Shape::Cylinder { radius, half_length } => (Vec3::zeros(), Vec3::new(*radius, *radius, *half_length)),
        Shape::Sphere { radius } => return vec![(Vec3::zeros(), *radius)],
        Shape::Capsule { radius, half_length } => (Vec3::zeros(), Vec3::new(*radius, *radius, half_length + radius)),
        Shape::Mesh(m) => {
            if m.positions.is_empty() {
                return Vec::new();
            }
            let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
            for p in &m.positions {
                let p = Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
            ((lo + hi) / 2.0, (hi - lo) / 2.0)
        }
    };
    let long = half.imax();
    let (a, b) = match long {
        0 => (half.y, half.z),
        1 => (half.x, half.z),
        _ => (half.x, half.y),
    };
    let cross = (a * a + b * b).sqrt().max(1e-3);
    let length = 2.0 * half[long];
    let n = ((length / cross).ceil() as usize).clamp(1, 64);
    let step = length / n as f64;
    let radius = (cross * cross + (step / 2.0) * (step / 2.0)).sqrt();
    (0..n)
        .map(|i| {
            let mut c = centre;
            c[long] += -half[long] + step * (i as f64 + 0.5);
            (c, radius)
        })
        .collect()
}

impl SelfBody {
    /// The links of `model` that move with joint `first_joint` (by name), each visual shape
    /// covered by spheres.
    pub fn of_arm(model: &RobotModel, first_joint: &str) -> Option<Self> {
        let j = model.joint_index(first_joint)?;
        let mut moving = vec![false; model.links.len()];
        moving[model.joints[j].child] = true;
        for &k in &model.joint_order {
            let joint = &model.joints[k];
            if moving[joint.parent] {
                moving[joint.child] = true;
            }
        }
        let mut spheres = Vec::new();
        for (link, l) in model.links.iter().enumerate().filter(|(i, _)| moving[*i]) {
            for v in &l.visuals {
                for (c, radius_m) in cover(&v.shape) {
                    let centre = (v.body_from_shape * Point3::from(c)).coords;
                    spheres.push(LinkSphere { link, centre, radius_m });
                }
            }
        }
        Some(Self { spheres })
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.spheres.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.spheres.is_empty()
    }

    /// The spheres in the camera frame at joint readings `q_full` (URDF order), the camera at
    /// `base_from_camera` (the estimate) in the robot's base frame.
    pub fn in_camera(&self, model: &RobotModel, q_full: &[f64], base_from_camera: &Iso3) -> Vec<BodySphere> {
        let links = model.forward_kinematics(q_full);
        let camera_from_base = base_from_camera.inverse();
        self.spheres
            .iter()
            .map(|s| {
                let c = camera_from_base * (links[s.link] * Point3::from(s.centre));
                BodySphere { centre: [c.x, c.y, c.z], radius_m: s.radius_m }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cylinder_is_covered_by_spheres_that_contain_its_surface() {
        let shape = Shape::Cylinder { radius: 0.02, half_length: 0.1 };
        let spheres = cover(&shape);
        assert!(spheres.len() >= 4, "{spheres:?}");
        // Points on the surface, including the rims, are inside some sphere.
        for k in 0..=20 {
            let z = -0.1 + 0.01 * k as f64;
            for a in 0..8 {
                let t = a as f64 * std::f64::consts::FRAC_PI_4;
                let p = Vec3::new(0.02 * t.cos(), 0.02 * t.sin(), z);
                assert!(spheres.iter().any(|(c, r)| (p - c).norm() <= r + 1e-9), "{p:?}");
            }
        }
        // And no sphere is much fatter than the cross-section.
        assert!(spheres.iter().all(|(_, r)| *r < 0.035), "{spheres:?}");
    }

    #[test]
    fn the_meka_arm_is_covered_from_the_shoulder_to_the_marker() {
        let model = ct_scene::load_robot(&ct_scene::embedded::source(), "robots/meka/meka.urdf".as_ref()).expect("meka");
        let body = SelfBody::of_arm(&model, super::super::cell::FIRST_ARM_JOINT).expect("the arm's first joint");
        let links: std::collections::BTreeSet<&str> = body.spheres.iter().map(|s| model.links[s.link].name.as_str()).collect();
        for name in ["wrist_RIGHT", "palm", "hand_finger_left", "calib_marker"] {
            assert!(links.contains(name), "{name} not covered: {links:?}");
        }
        assert!(!links.iter().any(|l| l.contains("LEFT")), "the left arm is not the right arm: {links:?}");
    }
}
