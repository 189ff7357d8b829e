//! Forward kinematics over the link tree.

use ct_types::Iso3;

use super::{JointKind, RobotModel};

impl RobotModel {
    /// Joint positions of every joint (URDF order) with mimic joints set from their leaders
    /// and fixed joints zero. `values` holds one value per joint; mimic entries are ignored.
    pub fn complete_positions(&self, values: &[f64]) -> Vec<f64> {
        let mut q: Vec<f64> = (0..self.joints.len()).map(|j| values.get(j).copied().unwrap_or(0.0)).collect();
        // Mimics may chain; resolve in root-to-leaf order, then once more for forward references.
        for _ in 0..2 {
            for j in 0..self.joints.len() {
                if let Some(m) = self.joints[j].mimic {
                    q[j] = m.multiplier * q[m.joint] + m.offset;
                }
                if self.joints[j].kind == JointKind::Fixed {
                    q[j] = 0.0;
                }
            }
        }
        q
    }

    /// The pose of every link in the robot's base frame (the root link frame) for joint
    /// positions `values` (one per joint, URDF order; see [`Self::complete_positions`]).
    pub fn forward_kinematics(&self, values: &[f64]) -> Vec<Iso3> {
        let q = self.complete_positions(values);
        let mut root_from_link = vec![Iso3::identity(); self.links.len()];
        for &j in &self.joint_order {
            let joint = &self.joints[j];
            root_from_link[joint.child] = root_from_link[joint.parent] * joint.parent_from_child(q[j]);
        }
        root_from_link
    }

    /// The pose of link `link` in the root frame for joint positions `values`.
    pub fn link_pose(&self, values: &[f64], link: usize) -> Iso3 {
        self.forward_kinematics(values)[link]
    }

    /// Joint positions (one per joint) from `(name, value)` pairs; unnamed joints are zero.
    /// Returns the first unknown name as an error.
    pub fn positions_from_names<'a>(&self, named: impl IntoIterator<Item = (&'a str, f64)>) -> Result<Vec<f64>, String> {
        let mut q = vec![0.0; self.joints.len()];
        for (name, value) in named {
            let j = self.joint_index(name).ok_or_else(|| format!("no joint named {name:?}"))?;
            q[j] = value;
        }
        Ok(self.complete_positions(&q))
    }
}
