//! Disturbances an episode's fault schedule applies to a running world: a belt's speed
//! changed in a step, an impulse on a part (pulled out of a grasp). The vacuum's loss is
//! `SimWorld::set_suction_force_scale` (in `suction.rs`).

use ct_types::InstanceId;
use rapier3d::prelude::*;

use crate::error::PhysicsError;
use crate::world::SimWorld;

impl SimWorld {
    /// Sets the factor on every belt's surface speed from the next step on (1: as built).
    pub fn set_belt_speed_scale(&mut self, factor: f64) -> Result<(), PhysicsError> {
        if !(factor.is_finite() && (0.0..=10.0).contains(&factor)) {
            return Err(PhysicsError::Unknown { what: "belt speed factor in [0, 10]".into(), name: format!("{factor}") });
        }
        self.hooks.set_speed_scale(factor as f32);
        Ok(())
    }

    /// Moves sensor `name` on its mount to `mount_from_sensor` (a camera knocked): snapshots
    /// and so renders see it there from now on.
    pub fn set_sensor_mount(&mut self, name: &str, mount_from_sensor: ct_types::Iso3) -> Result<(), PhysicsError> {
        let s = self.sensors.iter_mut().find(|s| s.name == name).ok_or_else(|| PhysicsError::Unknown { what: "sensor".into(), name: name.to_string() })?;
        s.mount_from_sensor = mount_from_sensor;
        Ok(())
    }

    /// Adds `impulse` (N·s, world frame) to part or body `id` at its centre of mass, waking it.
    pub fn apply_impulse(&mut self, id: InstanceId, impulse: [f64; 3]) -> Result<(), PhysicsError> {
        let handle = self.records.iter().find(|r| r.id == id).map(|r| r.handle).ok_or_else(|| PhysicsError::Unknown { what: "body".into(), name: format!("{id:?}") })?;
        let rb = self.bodies.get_mut(handle).ok_or_else(|| PhysicsError::Unknown { what: "body".into(), name: format!("{id:?}") })?;
        rb.apply_impulse(Vector::new(impulse[0] as f32, impulse[1] as f32, impulse[2] as f32), true);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use ct_types::{Iso3, PartKind};

    #[test]
    fn an_impulse_moves_a_part_and_a_bad_belt_factor_is_refused() {
        let mut spec = ct_scene::load_world(&ct_scene::embedded::source(), "worlds/meka_conveyor.toml".as_ref()).expect("world");
        spec.spawner = None;
        let mut w = crate::SimWorld::build(Arc::new(spec), 1).expect("world");
        let id = w.add_part(PartKind::Cube, &Iso3::translation(3.0, 3.0, 2.0), "cube").expect("part");
        w.step();
        let z0 = w.parts()[0].2.translation.z;
        let mut free = crate::SimWorld::build(Arc::new(w.spec().clone()), 1).expect("world");
        free.add_part(PartKind::Cube, &Iso3::translation(3.0, 3.0, 2.0), "cube").expect("part");
        free.step();
        w.apply_impulse(id, [0.0, 0.0, 1.0]).expect("impulse");
        w.step_for(0.05);
        free.step_for(0.05);
        assert!(w.parts()[0].2.translation.z > free.parts()[0].2.translation.z + 0.05, "pushed up from {z0}");
        assert!(w.set_belt_speed_scale(f64::NAN).is_err());
        assert!(w.set_belt_speed_scale(2.0).is_ok());
    }
}
