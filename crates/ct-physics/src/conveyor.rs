//! Conveyor belts as a contact-modification hook: the belt collider is static, and every
//! contact with it asks the solver for a tangential relative velocity equal to the belt
//! speed, so friction carries whatever rests on it (Rapier's
//! `PhysicsHooks::modify_solver_contacts`, `SolverContact::tangent_velocity`).

use std::collections::HashMap;

use rapier3d::prelude::*;

/// The belts of a world.
#[derive(Clone, Debug)]
pub struct ConveyorHooks {
    /// Belt collider → belt surface velocity in the world frame, m/s.
    belts: HashMap<ColliderHandle, Vector>,
    /// Factor on every belt's speed (1 as built; a belt speed step changes it).
    speed_scale: f32,
}

impl Default for ConveyorHooks {
    fn default() -> Self {
        Self { belts: HashMap::new(), speed_scale: 1.0 }
    }
}

impl ConveyorHooks {
    /// Registers a belt collider moving at `velocity` (world frame).
    pub fn add_belt(&mut self, collider: ColliderHandle, velocity: Vector) {
        self.belts.insert(collider, velocity);
    }

    /// Whether there are no belts.
    pub fn is_empty(&self) -> bool {
        self.belts.is_empty()
    }

    /// The surface velocity of `collider`, if it is a belt.
    pub fn belt_velocity(&self, collider: ColliderHandle) -> Option<Vector> {
        self.belts.get(&collider).map(|v| *v * self.speed_scale)
    }

    /// Sets the factor on every belt's speed (1: as built).
    pub fn set_speed_scale(&mut self, factor: f32) {
        self.speed_scale = factor;
    }
}

impl PhysicsHooks for ConveyorHooks {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        // The tangent velocity is the target velocity of the first collider's surface
        // relative to the second's at the contact.
        let v = match (self.belts.get(&context.collider1), self.belts.get(&context.collider2)) {
            (Some(v), None) => *v * self.speed_scale,
            (None, Some(v)) => -*v * self.speed_scale,
            _ => return,
        };
        if let Some(rigid) = context.rigid_mut() {
            for contact in rigid.solver_contacts.iter_mut() {
                contact.tangent_velocity = v;
            }
        }
    }
}
