//! Worlds that start with a robot inside something: a bin placed over the robot, a table
//! through its base. Rapier resolves such an overlap with an impulse large enough to send
//! the arm's joints to NaN (and then panics inside its multibody code), so a world is checked
//! before its first step and refused with both bodies named.

use crate::clearance::{BodyFilter, LinkFilter};
use crate::error::PhysicsError;
use crate::world::SimWorld;

/// Deepest overlap a robot may start with, metres: links resting on the floor or on their
/// stand touch it, they are not inside it.
pub const MAX_START_PENETRATION_M: f64 = 0.005;

impl SimWorld {
    /// `Err` naming the robot link and the body when a robot, at its initial joint positions,
    /// starts inside a fixture, a part or another robot by more than
    /// [`MAX_START_PENETRATION_M`].
    pub(crate) fn check_start_overlaps(&self) -> Result<(), PhysicsError> {
        // Fixtures first: a bin over the robot is named as the bin, not as a part of its heap.
        for (r, others) in self.spec.robots.iter().flat_map(|r| [(r, BodyFilter::Fixtures), (r, BodyFilter::AllOthers)]) {
            let Some(c) = self.min_distance_at(&r.name, &r.initial_positions, &LinkFilter::All, &others)? else { continue };
            if c.distance_m < -MAX_START_PENETRATION_M {
                return Err(PhysicsError::Overlap {
                    body: format!("{}/{}", r.name, c.link),
                    other: c.body_name,
                    depth_m: -c.distance_m,
                    at: c.point_on_link,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::PhysicsError;
    use crate::test_worlds::gantry_world_result;

    #[test]
    fn a_bin_over_the_robot_is_refused_before_the_first_step() {
        // A shelf through which the gantry's lance (x = y = 0, z 0.78-1.0 m) passes.
        let shelf = "[[tables]]\nname = \"crate\"\npose = { xyz = [0.0, 0.0, 0.9] }\nsize_m = [0.5, 0.5]\n";
        let e = gantry_world_result(0.0, 15.0, shelf).expect_err("the lance passes through the shelf");
        assert!(matches!(&e, PhysicsError::Overlap { other, .. } if other == "crate"), "{e}");
        assert!(e.to_string().contains("starts inside \"crate\""), "{e}");
    }

    #[test]
    fn the_gantry_on_its_own_starts_clear() {
        gantry_world_result(0.0, 15.0, "").expect("nothing overlaps");
    }
}
