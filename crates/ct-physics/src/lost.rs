//! Parts lost through geometry: a part whose centre of mass lies inside a fixture (it tunnelled
//! into a wall, a bin floor, a table top) or below every fixture (it fell through them all).
//! A twin that loses parts this way scores picks of parts that are not there; the soak checks
//! that it never does.

use ct_types::{BodyClass, InstanceId};
use rapier3d::prelude::*;

use crate::world::SimWorld;

/// A part found where no part can be.
#[derive(Clone, Debug, PartialEq)]
pub struct LostPart {
    /// The part.
    pub id: InstanceId,
    /// Its name.
    pub name: String,
    /// Where it is: inside which fixture, or below them all.
    pub place: String,
    /// Its centre of mass, world frame.
    pub centre: [f64; 3],
}

/// How far below the lowest fixture a part's centre may be before it counts as fallen through
/// (metres): parts rest on fixtures, never under them.
const BELOW_ALL_M: f32 = 0.05;

impl SimWorld {
    /// The parts whose centre of mass is inside a fixture's collider or below every fixture,
    /// in the world's body order.
    pub fn parts_through_geometry(&self) -> Vec<LostPart> {
        let mut fixtures: Vec<(&str, Pose, &dyn rapier3d::parry::shape::Shape)> = Vec::new();
        let mut lowest = f32::INFINITY;
        for r in &self.records {
            if !matches!(r.class, BodyClass::Fixture { .. }) {
                continue;
            }
            let Some(rb) = self.bodies.get(r.handle) else { continue };
            for &c in rb.colliders() {
                let Some(co) = self.colliders.get(c) else { continue };
                let pose = self.collider_pose(co);
                lowest = lowest.min(co.shape().compute_aabb(&pose).mins.z);
                fixtures.push((r.name.as_str(), pose, co.shape()));
            }
        }
        let mut lost = Vec::new();
        for r in &self.records {
            if !matches!(r.class, BodyClass::Part { .. }) {
                continue;
            }
            let Some(rb) = self.bodies.get(r.handle) else { continue };
            let c = rb.center_of_mass();
            let place = if c.z < lowest - BELOW_ALL_M {
                Some("below every fixture".to_string())
            } else {
                fixtures.iter().find(|(_, pose, shape)| shape.contains_point(pose, c)).map(|(name, ..)| format!("inside {name}"))
            };
            if let Some(place) = place {
                lost.push(LostPart { id: r.id, name: r.name.clone(), place, centre: [f64::from(c.x), f64::from(c.y), f64::from(c.z)] });
            }
        }
        lost
    }
}

#[cfg(test)]
mod tests {
    use ct_types::Iso3;

    use crate::test_worlds::{TABLE_TOP, gantry_world};

    #[test]
    fn a_part_resting_on_the_table_is_not_lost_one_inside_it_or_under_everything_is() {
        let mut w = gantry_world(0.0, 15.0, "[[parts]]\nname = \"c\"\nkind = \"cube\"\non = \"table\"\n");
        w.step_for(0.5);
        assert_eq!(w.parts_through_geometry(), vec![], "resting on the table");
        let (id, ..) = w.parts()[0];
        // Its centre 2 cm under the table top: inside the top slab.
        assert!(w.place_part(id, &Iso3::translation(0.1, 0.0, TABLE_TOP - 0.02)));
        let lost = w.parts_through_geometry();
        assert_eq!(lost.len(), 1, "{lost:?}");
        assert!(lost[0].place.contains("table"), "{lost:?}");
        // Far under the floor level: below every fixture.
        assert!(w.place_part(id, &Iso3::translation(0.1, 0.0, -2.0)));
        let lost = w.parts_through_geometry();
        assert_eq!(lost.iter().map(|l| l.place.as_str()).collect::<Vec<_>>(), vec!["below every fixture"]);
    }
}
