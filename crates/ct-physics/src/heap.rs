//! Heaps: parts dropped into a bin from seeded random poses, then settled.

use ct_scene::HeapSpec;
use ct_types::{Iso3, UnitQuat, na, stream_rng};
use rand::RngExt;

use crate::error::PhysicsError;
use crate::world::SimWorld;

/// How settling went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleReport {
    /// Whether every part came below the speed threshold.
    pub settled: bool,
    /// Simulated time spent settling, seconds.
    pub time_s: f64,
    /// Fastest part at the end (linear speed, or angular speed × 3 cm for tumbling), m/s.
    pub max_speed_mps: f64,
    /// Parts considered.
    pub parts: usize,
    /// The body whose state went non-finite, if one did (settling then stops at once;
    /// [`SimWorld::check_finite`] says what and when). Every body of a world is registered, so
    /// this is never [`ct_types::InstanceId::BACKGROUND`] in practice.
    pub diverged: Option<ct_types::InstanceId>,
    /// The fastest part at the end, if there is a part (what a world that did not settle
    /// names).
    pub fastest: Option<ct_types::InstanceId>,
}

/// Diameter of the smallest sphere about the model's origin region that holds it: twice the
/// largest distance of a vertex from the centre of its bounding box.
fn bounding_diameter(mesh: &ct_types::TriMesh) -> f64 {
    let b = mesh.aabb();
    let c = [(b.min[0] + b.max[0]) / 2.0, (b.min[1] + b.max[1]) / 2.0, (b.min[2] + b.max[2]) / 2.0];
    2.0 * mesh.positions.iter().map(|p| ((f64::from(p[0]) - c[0]).powi(2) + (f64::from(p[1]) - c[1]).powi(2) + (f64::from(p[2]) - c[2]).powi(2)).sqrt()).fold(0.0, f64::max)
}

/// A uniformly random rotation (Shoemake's method).
fn random_rotation(rng: &mut ct_types::SimRng) -> UnitQuat {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let tau = std::f64::consts::TAU;
    UnitQuat::from_quaternion(na::Quaternion::new(b * (tau * u3).cos(), a * (tau * u2).sin(), a * (tau * u2).cos(), b * (tau * u3).sin()))
}

/// Adds the heap's parts above its bin: a jittered grid per layer whose cells are just wide
/// enough that no two parts of a layer can touch whatever their orientation (the largest
/// part's bounding-sphere diameter plus twice the jitter), layers `layer_spacing_m` apart from
/// `drop_height_m` above the bin floor, uniformly random orientations. Draws come from the
/// run's "heap" stream.
pub(crate) fn drop_heap(world: &mut SimWorld, heap: &HeapSpec) -> Result<(), PhysicsError> {
    let bin = world.spec.bins[heap.bin].clone();
    let [x, y, _] = bin.inner_size_m;
    let jitter = 0.01;
    let diameter = heap.kinds.iter().map(|k| bounding_diameter(&k.model().mesh)).fold(0.0, f64::max);
    let cell = diameter + 2.0 * jitter + 0.002;
    let nx = ((x / cell).floor() as usize).max(1);
    let ny = ((y / cell).floor() as usize).max(1);
    let (dx, dy) = (x / nx as f64, y / ny as f64);
    let mut rng = stream_rng(world.seed(), "heap");
    for i in 0..heap.count {
        let (layer, cell) = (i / (nx * ny), i % (nx * ny));
        let (gx, gy) = (cell / ny, cell % ny);
        let jitter = jitter.min(0.25 * dx.min(dy));
        let px = -x / 2.0 + dx * (gx as f64 + 0.5) + rng.random_range(-jitter..=jitter);
        let py = -y / 2.0 + dy * (gy as f64 + 0.5) + rng.random_range(-jitter..=jitter);
        let pz = heap.drop_height_m + heap.layer_spacing_m * layer as f64 + rng.random_range(0.0..0.01);
        let rotation = random_rotation(&mut rng);
        let kind = heap.kinds[i % heap.kinds.len()];
        // The grid point is the centre of the part's bounding box, so that rotated parts keep
        // their cells.
        let b = kind.model().mesh.aabb();
        let centre = na::Vector3::new((b.min[0] + b.max[0]) / 2.0, (b.min[1] + b.max[1]) / 2.0, (b.min[2] + b.max[2]) / 2.0);
        let pose = bin.world_from_floor * Iso3::from_parts(na::Translation3::new(px, py, pz), rotation) * Iso3::translation(-centre.x, -centre.y, -centre.z);
        world.add_part(kind, &pose, &format!("{}_{i:02}", kind.name()))?;
    }
    Ok(())
}

impl SimWorld {
    /// Steps until every part moves slower than the heap's settle speed (1 cm/s by default),
    /// or the heap's longest settling time (3 s by default) has passed, or a body's state goes
    /// non-finite (then `settled` is false and `diverged` names it).
    pub fn settle(&mut self) -> SettleReport {
        let (speed, max_s) = self.spec.heap.as_ref().map(|h| (h.settle_speed_mps, h.settle_max_s)).unwrap_or((0.01, 3.0));
        let start = self.time_s();
        let fastest = |w: &SimWorld| {
            w.parts()
                .iter()
                .filter_map(|(id, ..)| w.body_speed(*id).map(|(v, omega)| (*id, v.max(omega * 0.03))))
                .fold((None, 0.0), |best: (Option<ct_types::InstanceId>, f64), (id, v)| if best.0.is_none() || v > best.1 { (Some(id), v) } else { best })
        };
        loop {
            self.step();
            let elapsed = self.time_s() - start;
            if let Some((id, _)) = self.first_divergence() {
                return SettleReport { settled: false, time_s: elapsed, max_speed_mps: f64::NAN, parts: self.parts().len(), diverged: Some(id.unwrap_or(ct_types::InstanceId::BACKGROUND)), fastest: None };
            }
            let (fastest_id, max) = fastest(self);
            if elapsed >= 0.1 && max < speed {
                return SettleReport { settled: true, time_s: elapsed, max_speed_mps: max, parts: self.parts().len(), diverged: None, fastest: fastest_id };
            }
            if elapsed >= max_s {
                return SettleReport { settled: false, time_s: elapsed, max_speed_mps: max, parts: self.parts().len(), diverged: None, fastest: fastest_id };
            }
        }
    }
}
