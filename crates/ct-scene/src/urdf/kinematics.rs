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

    /// `uᵀ M(q) u`: twice the kinetic energy of the robot moving with joint velocities `u`
    /// (one per joint, URDF order; mimic entries are taken as given) at positions `values`.
    pub fn joint_space_inertia(&self, values: &[f64], u: &[f64]) -> f64 {
        let poses = self.forward_kinematics(values);
        let q = self.complete_positions(values);
        self.inertia_at(&poses, &q, &self.children(), u)
    }

    /// The child links of every link.
    fn children(&self) -> Vec<Vec<usize>> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); self.links.len()];
        for j in &self.joints {
            children[j.parent].push(j.child);
        }
        children
    }

    /// [`Self::joint_space_inertia`] at link poses `poses` and complete positions `q`: links
    /// that do not move contribute exactly zero and are skipped.
    fn inertia_at(&self, poses: &[Iso3], q: &[f64], children: &[Vec<usize>], u: &[f64]) -> f64 {
        // Twist (angular velocity, linear velocity of the root origin point) of every link.
        let mut omega = vec![ct_types::Vec3::zeros(); self.links.len()];
        let mut v0 = vec![ct_types::Vec3::zeros(); self.links.len()];
        let mut moved = vec![false; self.links.len()];
        for (k, joint) in self.joints.iter().enumerate() {
            let uk = u.get(k).copied().unwrap_or(0.0);
            if uk == 0.0 || !joint.kind.is_moving() {
                continue;
            }
            let root_from_joint = poses[joint.parent] * joint.parent_from_child(q[k]);
            let axis = root_from_joint.rotation * joint.axis;
            let origin = root_from_joint.translation.vector;
            let mut stack = vec![joint.child];
            while let Some(l) = stack.pop() {
                stack.extend(children[l].iter().copied());
                moved[l] = true;
                if joint.kind == super::JointKind::Prismatic {
                    v0[l] += axis * uk;
                } else {
                    // Velocity of the point at the root origin rigidly attached to link l.
                    omega[l] += axis * uk;
                    v0[l] += (axis * uk).cross(&(-origin));
                }
            }
        }
        let mut total = 0.0;
        for (l, link) in self.links.iter().enumerate() {
            let Some(inertial) = link.inertial.filter(|_| moved[l]) else { continue };
            let root_from_com = poses[l] * inertial.link_from_com;
            let c = root_from_com.translation.vector;
            let v = v0[l] + omega[l].cross(&c);
            let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
            let i_com = ct_types::Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            let w = root_from_com.rotation.inverse() * omega[l];
            total += inertial.mass_kg * v.norm_squared() + w.dot(&(i_com * w));
        }
        total
    }

    /// For every actuated joint, the inertia its drive accelerates with every other actuated
    /// joint held and its mimic followers moving with it (kg·m² or kg); zero for fixed and
    /// mimic joints.
    pub fn drive_inertias(&self, values: &[f64]) -> Vec<f64> {
        // One forward kinematics for all joints (the same numbers as one per joint).
        let poses = self.forward_kinematics(values);
        let q = self.complete_positions(values);
        let children = self.children();
        let mut out = vec![0.0; self.joints.len()];
        for j in self.actuated_joints() {
            out[j] = self.inertia_at(&poses, &q, &children, &self.drive_velocity(j));
        }
        out
    }

    /// Joint velocities (one per joint) of joint `j` moving at unit speed with its mimic
    /// followers moving with it and every other joint held.
    fn drive_velocity(&self, j: usize) -> Vec<f64> {
        let mut u = vec![0.0; self.joints.len()];
        u[j] = 1.0;
        for (f, follower) in self.joints.iter().enumerate() {
            if let Some(m) = follower.mimic
                && m.joint == j
            {
                u[f] = m.multiplier;
            }
        }
        u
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

#[cfg(test)]
mod tests {
    /// `drive_inertias` shares one forward kinematics between joints and skips links that do
    /// not move: the numbers must be exactly those of one `joint_space_inertia` per joint.
    #[test]
    fn drive_inertias_equal_one_joint_space_inertia_per_joint() {
        let source = crate::embedded::source();
        for urdf in ["robots/meka/meka.urdf", "robots/kr16/kr16.urdf"] {
            let Ok(model) = crate::load_robot(&source, urdf.as_ref()) else { continue };
            let q: Vec<f64> = (0..model.joints.len()).map(|j| 0.1 + 0.07 * j as f64).collect();
            let fast = model.drive_inertias(&q);
            let mut checked = 0;
            for j in model.actuated_joints() {
                let u = model.drive_velocity(j);
                assert_eq!(fast[j].to_bits(), model.joint_space_inertia(&q, &u).to_bits(), "{urdf}: joint {j}");
                assert!(fast[j] > 0.0, "{urdf}: joint {j} has inertia {}", fast[j]);
                checked += 1;
            }
            assert!(checked > 0, "{urdf}: no actuated joint");
        }
    }
}
