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
        // Parts: size and albedo tolerances.
        w.part_scale = self.part_scale;
        w.part_albedo_scale = self.part_albedo_scale;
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
        // The stereo pair's residual rectification error: the right camera turned a little.
        match &mut sensor.model {
            SensorModel::Stereo(st) => st.rectification_error_rpy_deg = self.rectification_deg,
            _ => applied.rectification_deg = [0.0; 3],
        }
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
pub(crate) fn scale_noise(sensor: &mut SensorConfig, s: f64) {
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

    /// `set` applied to the KR16 world at seed 5, and the nominal application beside it.
    fn kr16_under(set: ConditionSet) -> (WorldSpec, Perturbed, Perturbed) {
        let w = world("kr16_stereo.toml");
        let sensor = w.sensors[0].clone();
        let est = Iso3::translation(0.1, 0.2, 0.3);
        let n = ConditionSet::default().draw(5).apply(CellKind::Kr16Stereo, &w, &sensor, &est, 5).expect("applies");
        let p = set.draw(5).apply(CellKind::Kr16Stereo, &w, &sensor, &est, 5).expect("applies");
        (w, n, p)
    }

    /// Everything but the parts' tolerances, the stereo rectification and the intrinsics.
    fn same_otherwise(a: &Perturbed, b: &Perturbed) {
        assert_eq!(a.base_from_camera, b.base_from_camera);
        assert_eq!(a.world.lighting, b.world.lighting);
        assert_eq!(a.world.tables, b.world.tables);
        assert_eq!(a.world.robots[0].model.joints, b.world.robots[0].model.joints);
        assert_eq!(a.sensor.mount_from_sensor, b.sensor.mount_from_sensor);
    }

    #[test]
    fn part_size_tolerance_scales_the_parts_and_only_them() {
        let (w, n, p) = kr16_under(ConditionSet { name: "big".into(), part_scale: [1.02, 1.02], ..ConditionSet::default() });
        assert_eq!((n.world.part_scale, p.world.part_scale, p.world.part_albedo_scale), (1.0, 1.02, 1.0));
        assert_eq!(p.sensor, n.sensor);
        same_otherwise(&n, &p);
        assert_eq!(p.applied.to_map().keys().collect::<Vec<_>>(), ["part_scale"]);
        // In physics: the part is 2 % larger, and still rests on the table.
        let size = |spec: Arc<WorldSpec>| {
            let mut sim = ct_physics::SimWorld::build(spec, 5).expect("world");
            let pose = w.tables[0].world_from_top * Iso3::translation(0.0, 0.0, 0.0005);
            let id = sim.add_part(ct_types::PartKind::Cube, &pose, "cube").expect("part");
            sim.step_for(0.3);
            let snap = sim.snapshot();
            let body = snap.body(id).expect("body");
            let ct_types::Shape::Mesh(m) = &body.visuals[0].shape else { panic!("a mesh") };
            (m.aabb().size()[0], (w.tables[0].world_from_top.inverse() * body.world_from_body).translation.z)
        };
        let ((a, za), (b, zb)) = (size(n.world.clone()), size(p.world.clone()));
        assert!((b / a - 1.02).abs() < 1e-5, "{a} -> {b}");
        assert!(za.abs() < 0.002 && zb.abs() < 0.002, "resting on the table: {za} {zb}");
    }

    #[test]
    fn part_albedo_tolerance_changes_the_parts_albedo_only() {
        let (_, n, p) = kr16_under(ConditionSet { name: "dark".into(), part_albedo_scale: [0.9, 0.9], ..ConditionSet::default() });
        assert_eq!((p.world.part_albedo_scale, p.world.part_scale), (0.9, 1.0));
        assert_eq!(p.world.tables[0].albedo, n.world.tables[0].albedo, "tables keep theirs (albedo_scale is theirs)");
        assert_eq!(p.sensor, n.sensor);
        same_otherwise(&n, &p);
        let mut sim = ct_physics::SimWorld::build(p.world.clone(), 5).expect("world");
        let id = sim.add_part(ct_types::PartKind::Cube, &Iso3::translation(0.0, 0.0, 2.0), "cube").expect("part");
        let albedo = sim.snapshot().body(id).expect("body").visuals[0].material.albedo;
        assert!((albedo - 0.9 * ct_types::PartKind::Cube.model().material.albedo).abs() < 1e-12);
    }

    #[test]
    fn rectification_error_turns_the_right_camera_only() {
        let (_, n, p) = kr16_under(ConditionSet { name: "rect".into(), rectification_error_deg: 0.05, ..ConditionSet::default() });
        let (SensorModel::Stereo(a), SensorModel::Stereo(b)) = (&n.sensor.model, &p.sensor.model) else { panic!("stereo") };
        assert!(b.rectification_error_rpy_deg.iter().all(|v| v.abs() <= 0.05) && b.rectification_error_rpy_deg != [0.0; 3]);
        assert_eq!(a.calibration(), b.calibration(), "perception is told the pair is rectified");
        assert_eq!(a.left_from_right().translation, b.left_from_right().translation);
        assert!(a.left_from_right().rotation.angle_to(&b.left_from_right().rotation) > 0.0);
        assert_eq!(p.world.sensors[0], p.sensor);
        assert_eq!((p.world.part_scale, p.world.part_albedo_scale), (1.0, 1.0));
        same_otherwise(&n, &p);
        // Rendered: the left image is the same bytes, the right one is not.
        let spec = Arc::new(ct_scene::WorldSpec { parts: Vec::new(), heap: None, ..(*n.world).clone() });
        let snap = ct_physics::SimWorld::build(spec, 5).expect("world").snapshot();
        let pair = |s: &SensorConfig| match ct_render::render_sensor(&snap, s, 5, 0).expect("frame").output {
            ct_render::SensorOutput::Stereo(st) => (st.left, st.right),
            _ => panic!("stereo"),
        };
        let ((l0, r0), (l1, r1)) = (pair(&n.sensor), pair(&p.sensor));
        assert_eq!(l0, l1);
        assert_ne!(r0, r1);
        let meka = world("meka_conveyor.toml");
        let q = ConditionSet { name: "rect".into(), rectification_error_deg: 0.05, ..ConditionSet::default() }.draw(5).apply(CellKind::MekaConveyor, &meka, &meka.sensors[0], &Iso3::identity(), 5).expect("applies");
        assert_eq!(q.applied.rectification_deg, [0.0; 3], "no stereo pair, no rectification");
        assert_eq!(q.sensor, meka.sensors[0]);
    }

    #[test]
    fn intrinsics_error_leaves_the_world_and_changes_the_believed_calibration() {
        let (_, n, p) = kr16_under(ConditionSet { name: "k".into(), focal_error: 0.01, principal_point_error_px: 3.0, ..ConditionSet::default() });
        assert_eq!(p.sensor, n.sensor, "the true camera is the installed one");
        assert_eq!(p.world.sensors, n.world.sensors);
        assert_eq!((p.world.part_scale, p.world.part_albedo_scale), (1.0, 1.0));
        same_otherwise(&n, &p);
        let e = p.applied.intrinsics;
        assert!(!e.is_none() && e.focal.abs() <= 0.01 && e.principal_point_px.iter().all(|v| v.abs() <= 3.0));
        let SensorModel::Stereo(st) = &p.sensor.model else { panic!("stereo") };
        let (k, b) = (st.intrinsics(), e.believed(&st.intrinsics()));
        assert!((b.fx / k.fx - 1.0 - e.focal).abs() < 1e-12 && (b.fy / k.fy - 1.0 - e.focal).abs() < 1e-12);
        assert!((b.cx - k.cx - e.principal_point_px[0]).abs() < 1e-9 && (b.cy - k.cy - e.principal_point_px[1]).abs() < 1e-9);
        assert_eq!((b.width, b.height, b.distortion), (k.width, k.height, k.distortion));
        assert!(ConditionSet::default().draw(5).intrinsics.is_none());
    }

    #[test]
    fn the_new_conditions_draw_from_their_own_streams() {
        let old = ConditionSet::named("shop-floor").expect("set");
        let without = ConditionSet { part_scale: [1.0, 1.0], part_albedo_scale: [1.0, 1.0], focal_error: 0.0, principal_point_error_px: 0.0, rectification_error_deg: 0.0, ..old.clone() };
        for seed in 0..20 {
            let (a, b) = (old.draw(seed), without.draw(seed));
            assert_eq!((a.light_scale, a.slope_deg, a.hand_eye_m, a.joint_offsets_deg.clone(), a.noise_scale), (b.light_scale, b.slope_deg, b.hand_eye_m, b.joint_offsets_deg.clone(), b.noise_scale));
            assert!((0.99..=1.01).contains(&a.part_scale) && (0.9..=1.1).contains(&a.part_albedo_scale));
        }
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
