//! Non-finite state: which body diverged, and when.
//!
//! Rapier contains NaN and infinite state itself: a body whose pose or velocity goes
//! non-finite during a step is rolled back to its last finite pose, zeroed and disabled, and
//! reported for that step only. The world keeps the first such report (the body would
//! otherwise hang frozen in mid-air with nothing saying why) and also scans the state it can
//! see, including every robot joint coordinate.

use ct_types::InstanceId;

use crate::error::PhysicsError;
use crate::world::SimWorld;

impl SimWorld {
    /// Records the first body or collider Rapier quarantined in the last step.
    pub(crate) fn note_quarantine(&mut self) {
        if self.divergence.is_some() {
            return;
        }
        let quarantine = self.pipeline.quarantine();
        let body = quarantine.bodies().first().copied().map(|h| {
            (
                h,
                "its pose or velocity became non-finite; Rapier froze it at its last finite pose",
            )
        });
        let collider = quarantine
            .colliders()
            .first()
            .and_then(|c| self.colliders.get(*c))
            .and_then(|c| c.parent())
            .map(|h| {
                (
                    h,
                    "its collision geometry became non-finite; Rapier disabled it",
                )
            });
        if let Some((handle, what)) = body.or(collider) {
            let record = self.record_of_body.get(&handle).map(|&i| &self.records[i]);
            let (id, name) = record
                .map(|r| (Some(r.id), r.name.clone()))
                .unwrap_or((None, format!("{handle:?}")));
            self.divergence = Some((
                id,
                PhysicsError::Diverged {
                    body: name,
                    time_s: self.time_s(),
                    what: what.to_string(),
                },
            ));
        }
    }

    /// Whether the world has diverged (recording the first divergence found): then it must
    /// not be stepped again.
    pub(crate) fn halted(&mut self) -> bool {
        if self.divergence.is_none() {
            self.divergence = self.first_divergence();
        }
        self.divergence.is_some()
    }

    /// `Ok` while every body's pose and velocity and every joint coordinate are finite and no
    /// body has diverged since the world was built; otherwise the first body found, with when
    /// and what.
    pub fn check_finite(&self) -> Result<(), PhysicsError> {
        match self.first_divergence() {
            Some((_, e)) => Err(e),
            None => Ok(()),
        }
    }

    /// The first diverged body (its id when it is one the world knows) and the error naming it.
    pub(crate) fn first_divergence(&self) -> Option<(Option<InstanceId>, PhysicsError)> {
        if let Some(d) = &self.divergence {
            return Some(d.clone());
        }
        let diverged = |body: String, what: String| PhysicsError::Diverged {
            body,
            time_s: self.time_s(),
            what,
        };
        for r in &self.records {
            let Some(rb) = self.bodies.get(r.handle) else {
                continue;
            };
            let p = rb.position();
            if !(p.translation.is_finite() && p.rotation.is_finite()) {
                return Some((
                    Some(r.id),
                    diverged(r.name.clone(), "its pose is not finite".into()),
                ));
            }
            if !(rb.linvel().is_finite() && rb.angvel().is_finite()) {
                return Some((
                    Some(r.id),
                    diverged(r.name.clone(), "its velocity is not finite".into()),
                ));
            }
        }
        for robot in &self.robots {
            let (q, v) = robot.joint_state(&self.multibodies);
            for (j, joint) in robot.model.joints.iter().enumerate() {
                if q[j].is_finite() && v[j].is_finite() {
                    continue;
                }
                let child = robot.link_bodies[joint.child]
                    .and_then(|h| self.record_of_body.get(&h))
                    .map(|&i| self.records[i].id);
                let what = format!("joint {:?} position {} velocity {}", joint.name, q[j], v[j]);
                return Some((
                    child,
                    diverged(
                        format!("{}/{}", robot.name, robot.model.links[joint.child].name),
                        what,
                    ),
                ));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use crate::PhysicsError;
    use crate::test_worlds::gantry_world;

    const PART: &str = "[[parts]]\nname = \"p\"\nkind = \"square_prism\"\non = \"table\"\n";

    #[test]
    fn a_healthy_world_is_finite_and_settles_without_a_divergence() {
        let mut w = gantry_world(0.0, 15.0, PART);
        w.step_for(0.2);
        assert_eq!(w.check_finite(), Ok(()));
        let report = w.settle();
        assert!(report.settled && report.diverged.is_none(), "{report:?}");
    }

    #[test]
    fn a_part_whose_velocity_goes_nan_is_named_and_stops_the_settling() {
        let mut w = gantry_world(0.0, 15.0, PART);
        w.step_for(0.1);
        let id = w.parts()[0].0;
        let handle = w
            .records
            .iter()
            .find(|r| r.id == id)
            .map(|r| r.handle)
            .expect("part");
        w.bodies[handle].set_linvel(rapier3d::math::Vector::new(f32::NAN, 0.0, 0.0), true);
        let report = w.settle();
        assert!(!report.settled, "{report:?}");
        assert_eq!(report.diverged, Some(id));
        let e = w.check_finite().expect_err("the part diverged");
        assert!(
            matches!(&e, PhysicsError::Diverged { body, .. } if body == "p"),
            "{e}"
        );
        assert!(
            e.to_string().starts_with("body \"p\" diverged at t = 0.1"),
            "{e}"
        );
        // Rapier froze it at its last finite pose; the report stays.
        w.step_for(0.1);
        assert_eq!(w.check_finite(), Err(e));
        assert!(
            w.parts()[0]
                .2
                .translation
                .vector
                .iter()
                .all(|x| x.is_finite())
        );
    }

    #[test]
    fn a_world_whose_joint_went_nan_is_frozen_not_stepped_into_a_panic() {
        let mut w = gantry_world(0.0, 15.0, "");
        w.step_for(0.05);
        let dof = w.robots[0].dofs.iter().flatten().next().copied().expect("a moving joint");
        if let Some((mb, _)) = w.multibodies.get_mut(dof.handle) {
            mb.generalized_velocity_mut()[0] = f32::NAN;
        }
        let steps = w.steps();
        // Rapier's joint motor clamps with NaN bounds and panics if this is stepped.
        w.step_for(0.1);
        assert_eq!(w.steps(), steps + 24, "time advances");
        let e = w.check_finite().expect_err("the joint diverged");
        assert!(e.to_string().contains("gantry/carriage_x") && e.to_string().contains("velocity NaN"), "{e}");
        let report = w.settle();
        assert!(!report.settled && report.diverged.is_some(), "{report:?}");
    }

    #[test]
    fn a_joint_velocity_gone_nan_names_the_robot_link() {
        let mut w = gantry_world(0.0, 15.0, "");
        let dof = w.robots[0]
            .dofs
            .iter()
            .flatten()
            .next()
            .copied()
            .expect("a moving joint");
        if let Some((mb, _)) = w.multibodies.get_mut(dof.handle) {
            mb.generalized_velocity_mut()[0] = f32::INFINITY;
        }
        let e = w.check_finite().expect_err("a joint velocity is infinite");
        assert!(
            matches!(&e, PhysicsError::Diverged { body, what, .. } if body == "gantry/carriage_x" && what.contains("joint \"x\"")),
            "{e}"
        );
    }
}
