//! A drawn condition applied: the world, the sensor and the cell's camera estimate of one
//! episode.

use std::sync::Arc;

use ct_scene::WorldSpec;
use ct_types::sensor::{CameraNoise, Mount, SensorConfig, SensorModel};
use ct_types::{Iso3, UnitQuat, Vec3, na};

use super::Drawn;
use crate::kr16::experiment::conditions::{TimeOfDay, axis_distance_m, sloped_table, time_of_day_lighting};
use crate::record::CellKind;

/// One episode's world, sensor and camera estimate under its drawn conditions.
#[derive(Clone, Debug)]
pub struct Perturbed {
    /// The world as it is in this episode.
    pub world: Arc<WorldSpec>,
    /// The sensor as it is in this episode.
    pub sensor: SensorConfig,
    /// The cell's estimate of the camera in the robot base frame (re-measured if the camera
    /// was moved; with the hand–eye error).
    pub base_from_camera: Iso3,
    /// The conditions that apply to this cell (a cell without a table is not sloped, a camera
    /// on the robot is not moved), for the record.
    pub applied: Drawn,
}

impl Drawn {
    /// The conditions applied to `cell`'s `world`, `sensor` and estimate `base_from_camera`
    /// with `seed` for the lighting's jitter.
    pub fn apply(&self, cell: CellKind, world: &WorldSpec, sensor: &SensorConfig, base_from_camera: &Iso3, seed: u64) -> Result<Perturbed, String> {
        let mut w = world.clone();
        let mut applied = self.clone();
        // Lighting.
        if let (Some(day), Some(time)) = (self.day, self.time) {
            let centre = w.tables.first().map(|t| t.world_from_top.translation.vector).unwrap_or_else(Vec3::zeros);
            w.lighting = time_of_day_lighting(&w.lighting, [centre.x, centre.y, centre.z], day, TimeOfDay::ALL[time.min(2)], seed);
        }
        w.lighting.ambient *= self.ambient_scale;
        for light in &mut w.lighting.lights {
            light.intensity *= self.light_scale;
        }
        // The table under the parts (the KR16 cell's; the bin and the belt stand on the floor).
        if cell == CellKind::Kr16Stereo && self.slope_deg != 0.0 {
            let t = w.tables.first().ok_or("a table slope needs a table")?;
            w.tables[0] = sloped_table(t, t.slope_deg + self.slope_deg);
        } else {
            applied.slope_deg = 0.0;
        }
        // Surfaces.
        for t in &mut w.tables {
            t.albedo = (t.albedo * self.albedo_scale).clamp(0.0, 1.0);
        }
        for b in &mut w.bins {
            b.albedo = (b.albedo * self.albedo_scale).clamp(0.0, 1.0);
        }
        for c in &mut w.conveyors {
            c.albedo = (c.albedo * self.albedo_scale).clamp(0.0, 1.0);
            c.frame_albedo = (c.frame_albedo * self.albedo_scale).clamp(0.0, 1.0);
            c.belt_speed_mps *= self.belt_speed_scale;
        }
        if w.conveyors.is_empty() {
            applied.belt_speed_scale = 1.0;
        }
        // The sensor: moved along its axis (re-measured), noisier.
        let mut sensor = sensor.clone();
        let mut estimate = *base_from_camera;
        if self.camera_closer != 0.0 && sensor.mount == Mount::World {
            let d = match cell {
                CellKind::Kr16Stereo => w.tables.first().and_then(|t| axis_distance_m(&sensor, t)),
                CellKind::BinPicking => w.heap.as_ref().and_then(|h| w.bins.get(h.bin)).map(|b| sensor.mount_from_sensor.translation.z - b.world_from_floor.translation.z),
                CellKind::MekaConveyor => None,
            }
            .ok_or("the camera cannot be moved closer: its axis meets nothing it looks at")?;
            let step = Iso3::translation(0.0, 0.0, self.camera_closer * d);
            sensor.mount_from_sensor *= step;
            estimate *= step;
        } else {
            applied.camera_closer = 0.0;
        }
        scale_noise(&mut sensor, self.noise_scale);
        for s in &mut w.sensors {
            if s.name == sensor.name {
                *s = sensor.clone();
            }
        }
        // The hand–eye estimate's error, in the camera frame.
        let [rx, ry, rz] = self.hand_eye_deg.map(f64::to_radians);
        let error = Iso3::from_parts(na::Translation3::new(self.hand_eye_m[0], self.hand_eye_m[1], self.hand_eye_m[2]), UnitQuat::from_euler_angles(rx, ry, rz));
        estimate *= error;
        // Joint encoder offsets: each moving joint sits this much off what it reports.
        if self.joint_offsets_deg.iter().any(|v| *v != 0.0)
            && let Some(robot) = w.robots.first_mut()
        {
            let mut model = (*robot.model).clone();
            let moving: Vec<usize> = model.joint_order.iter().copied().filter(|&j| matches!(model.joints[j].kind, ct_scene::JointKind::Revolute | ct_scene::JointKind::Continuous) && model.joints[j].mimic.is_none()).collect();
            for (k, &j) in moving.iter().enumerate() {
                let offset = self.joint_offsets_deg.get(k).copied().unwrap_or(0.0).to_radians();
                if offset == 0.0 {
                    continue;
                }
                let joint = &mut model.joints[j];
                let Some(axis) = na::Unit::try_new(joint.axis, 1e-9) else { continue };
                joint.parent_from_joint *= UnitQuat::from_axis_angle(&axis, offset);
                let name = joint.name.clone();
                let origin = joint.parent_from_joint;
                if let Some(u) = model.urdf.joints.iter_mut().find(|u| u.name == name) {
                    let (r, p, y) = origin.rotation.euler_angles();
                    u.origin.rpy = urdf_rs::Vec3([r, p, y]);
                }
            }
            robot.model = Arc::new(model);
        }
        Ok(Perturbed { world: Arc::new(w), sensor, base_from_camera: estimate, applied })
    }
}

/// Scales a sensor's noise by `s`: the full well by 1/s² and the read noise by 1/s leave the
/// grey levels where they were and multiply both noise terms by `s`.
fn scale_noise(sensor: &mut SensorConfig, s: f64) {
    if s == 1.0 {
        return;
    }
    let camera = |n: &mut CameraNoise| {
        if s <= 1e-3 {
            n.enabled = false;
        } else {
            n.full_well_e = (n.full_well_e / (s * s)).max(1.0);
            n.read_noise_e /= s;
        }
    };
    match &mut sensor.model {
        SensorModel::Stereo(st) => camera(&mut st.noise),
        SensorModel::Defocus(d) => camera(&mut d.noise),
        SensorModel::Tof(t) => {
            if s <= 1e-3 {
                t.noise_enabled = false;
            } else {
                t.noise_reference.sigma_m *= s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::ConditionSet;
    use super::*;

    fn world(name: &str) -> WorldSpec {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/");
        ct_scene::load_world(&ct_scene::FsSource, std::path::Path::new(&format!("{root}{name}"))).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn nominal_changes_nothing_and_shop_floor_changes_what_it_says() {
        let w = world("kr16_stereo.toml");
        let sensor = w.sensors[0].clone();
        let est = Iso3::translation(0.1, 0.2, 0.3);
                let n = ConditionSet::default().draw(5).apply(CellKind::Kr16Stereo, &w, &sensor, &est, 5).expect("applies");
        assert_eq!(n.sensor, sensor);
        assert_eq!(n.base_from_camera, est);
        assert_eq!(n.world.lighting, w.lighting);
        assert_eq!(n.world.tables, w.tables);
        let d = ConditionSet::named("shop-floor").expect("set").draw(5);
        let p = d.apply(CellKind::Kr16Stereo, &w, &sensor, &est, 5).expect("applies");
        assert_ne!(p.base_from_camera, est);
        let moved = (p.sensor.mount_from_sensor.translation.vector - sensor.mount_from_sensor.translation.vector).norm();
        let remeasured = (p.base_from_camera.translation.vector - est.translation.vector).norm();
        assert!(moved > 0.0 && remeasured > 0.0);
        assert!((p.world.tables[0].slope_deg - d.slope_deg).abs() < 1e-9);
        assert_ne!(p.world.robots[0].model.joints, w.robots[0].model.joints, "encoder offsets move the joint frames");
    }

    #[test]
    fn the_belt_speeds_up_and_a_robot_camera_stays() {
        let w = world("meka_conveyor.toml");
        let sensor = w.sensors[0].clone();
        let set = ConditionSet { name: "fast".into(), belt_speed_scale: [1.5, 1.5], camera_closer: [0.1, 0.1], ..ConditionSet::default() };
        let p = set.draw(1).apply(CellKind::MekaConveyor, &w, &sensor, &Iso3::identity(), 1).expect("applies");
        assert!((p.world.conveyors[0].belt_speed_mps - 1.5 * w.conveyors[0].belt_speed_mps).abs() < 1e-12);
        assert_eq!(p.applied.camera_closer, 0.0, "the ToF camera rides on the robot");
        assert_eq!(p.sensor.mount_from_sensor, sensor.mount_from_sensor);
    }
}
