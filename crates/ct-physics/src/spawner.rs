//! Objects spawned onto a conveyor at seeded times and positions, and removed once they have
//! fallen off its far end.

use ct_scene::SpawnerSpec;
use ct_types::{InstanceId, Iso3, UnitQuat, Vec3, na, stream_rng};
use rand::RngExt;

use crate::world::SimWorld;

/// The spawner's state.
#[derive(Clone, Debug)]
pub struct Spawner {
    spec: SpawnerSpec,
    rng: ct_types::SimRng,
    next_at_s: f64,
    spawned: usize,
    on_belt: Vec<InstanceId>,
}

impl Spawner {
    pub(crate) fn new(spec: &SpawnerSpec, seed: u64) -> Self {
        Self { spec: spec.clone(), rng: stream_rng(seed, "spawner"), next_at_s: spec.first_at_s, spawned: 0, on_belt: Vec::new() }
    }

    /// Objects spawned so far.
    pub fn spawned(&self) -> usize {
        self.spawned
    }

    pub(crate) fn update(&mut self, world: &mut SimWorld) {
        let conveyor = world.spec().conveyors[self.spec.conveyor].clone();
        // Despawn what has left the belt: past its far end and below its surface.
        let belt_z = conveyor.belt_height_m();
        let gone: Vec<InstanceId> = world
            .parts()
            .iter()
            .filter(|(id, _, pose, _)| {
                let local = conveyor.world_from_belt.inverse() * pose.translation.vector;
                self.on_belt.contains(id) && (local.x > conveyor.length_m / 2.0 + 0.05 || pose.translation.vector.z < belt_z - 0.3)
            })
            .map(|(id, ..)| *id)
            .collect();
        for id in gone {
            world.remove_part(id);
            self.on_belt.retain(|x| *x != id);
        }
        if world.time_s() + 1e-9 < self.next_at_s {
            return;
        }
        let total: f64 = self.spec.weights.iter().sum();
        let mut pick = self.rng.random_range(0.0..total);
        let mut kind = self.spec.kinds[0];
        for (k, w) in self.spec.kinds.iter().zip(&self.spec.weights) {
            if pick < *w {
                kind = *k;
                break;
            }
            pick -= w;
        }
        let lateral = if self.spec.lateral_m > 0.0 { self.rng.random_range(-self.spec.lateral_m..=self.spec.lateral_m) } else { 0.0 };
        let yaw = self.rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let [a, b] = self.spec.interval_s;
        let interval = if b > a { self.rng.random_range(a..=b) } else { a };
        self.next_at_s += interval;
        if self.on_belt.len() >= self.spec.max_objects {
            return;
        }
        let x = -conveyor.length_m / 2.0 + self.spec.start_offset_m;
        let pose = conveyor.world_from_belt * Iso3::from_parts(na::Translation3::new(x, lateral, 0.001), UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw));
        if let Ok(id) = world.add_part(kind, &pose, &format!("{}_{:03}", kind.name(), self.spawned)) {
            self.on_belt.push(id);
            self.spawned += 1;
        }
    }
}
