//! The scenes the bin cell is prepared in, made from its world the way the real cell would be
//! set up: the sensor on its own over a flat plate at known distances (the DFD calibration),
//! the cell with an empty bin (hand–eye calibration), and single parts lying flat on a dark
//! table under the sensor (the model database and the pose eigenspaces).

use ct_scene::WorldSpec;
use ct_scene::world::TableSpec;
use ct_types::sensor::SensorConfig;
use ct_types::{Iso3, UnitQuat, Vec3};

/// Albedo of the calibration plate: a matte grey target, bright enough for strong stripes,
/// not so bright that they saturate at the cell's exposure.
pub const PLATE_ALBEDO: f64 = 0.4;

/// Albedo of the dark worktable the training views are taken on.
pub const TRAINING_TABLE_ALBEDO: f64 = 0.12;

/// The world without robots, furniture, parts or heap: only its lights and sensors.
pub(crate) fn bare(world: &WorldSpec) -> WorldSpec {
    let mut w = world.clone();
    w.robots.clear();
    w.tables.clear();
    w.regions.clear();
    w.bins.clear();
    w.conveyors.clear();
    w.parts.clear();
    w.heap = None;
    w.spawner = None;
    w.floor_albedo = None;
    w
}

/// A flat plate perpendicular to the optical axis of `sensor` (mounted on the world),
/// `distance_m` in front of it, large enough to fill its view.
pub fn plate_world(world: &WorldSpec, sensor: &SensorConfig, distance_m: f64) -> WorldSpec {
    plate_world_of_albedo(world, sensor, distance_m, PLATE_ALBEDO)
}

/// [`plate_world`] with a plate of another albedo (a test target: bright parts are 0.78).
pub fn plate_world_of_albedo(world: &WorldSpec, sensor: &SensorConfig, distance_m: f64, albedo: f64) -> WorldSpec {
    let mut w = bare(world);
    // The plate's top faces the camera: its +z is the camera's −z.
    let world_from_top = sensor.mount_from_sensor * Iso3::from_parts(ct_types::na::Translation3::new(0.0, 0.0, distance_m), UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI));
    w.tables.push(TableSpec {
        name: "calibration_plate".into(),
        world_from_top,
        world_from_level_top: world_from_top,
        size_m: [1.2, 1.2],
        thickness_m: 0.01,
        slope_deg: 0.0,
        albedo,
        friction: 0.5,
    });
    w
}

/// The cell with its bin emptied (robots, furniture and lights as in the world).
pub fn empty_bin_world(world: &WorldSpec) -> WorldSpec {
    let mut w = world.clone();
    w.heap = None;
    w.parts.clear();
    w
}

/// A dark worktable whose top lies where the bin floor is, and nothing else: where single
/// parts are laid for training. Returns the world and the table top's pose.
pub fn training_world(world: &WorldSpec) -> (WorldSpec, Iso3) {
    let floor = world.bins.first().map(|b| b.world_from_floor).unwrap_or_else(Iso3::identity);
    let mut w = bare(world);
    w.tables.push(TableSpec {
        name: "worktable".into(),
        world_from_top: floor,
        world_from_level_top: floor,
        size_m: [1.0, 1.0],
        thickness_m: 0.03,
        slope_deg: 0.0,
        albedo: TRAINING_TABLE_ALBEDO,
        friction: 0.6,
    });
    (w, floor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plate_faces_the_camera_at_the_distance_asked() {
        let world = ct_scene::load_world(&ct_scene::embedded::source(), "worlds/bin_picking.toml".as_ref()).expect("world");
        let sensor = world.sensors[0].clone();
        let w = plate_world(&world, &sensor, 0.8);
        let top = w.tables[0].world_from_top;
        let camera_from_top = sensor.mount_from_sensor.inverse() * top;
        assert!((camera_from_top.translation.vector - Vec3::new(0.0, 0.0, 0.8)).norm() < 1e-12);
        assert!((camera_from_top.rotation * Vec3::z() + Vec3::z()).norm() < 1e-12);
        assert!(w.robots.is_empty() && w.bins.is_empty() && w.heap.is_none());
    }
}
