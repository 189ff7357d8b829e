//! The repository's worlds load and hold what their cells need.

use std::path::Path;

use ct_scene::{embedded, load_world, FsSource};
use ct_types::PartKind;

#[test]
fn every_embedded_world_loads_and_matches_the_files_on_disk() {
    let embedded = embedded::source();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for name in embedded::worlds() {
        let from_memory = load_world(&embedded, Path::new(name)).unwrap_or_else(|e| panic!("{e}"));
        let from_disk = load_world(&FsSource, &repo.join(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(from_memory.name, from_disk.name);
        assert_eq!(from_memory.sensors, from_disk.sensors, "{name}");
        assert!(!from_memory.robots.is_empty(), "{name}");
        for r in &from_memory.robots {
            assert!(r.model.warnings.is_empty(), "{name}: our own URDFs load without warnings: {:?}", r.model.warnings);
        }
    }
}

#[test]
fn kr16_world_has_the_paper_setup() {
    let w = load_world(&embedded::source(), Path::new("worlds/kr16_stereo.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.regions.len(), 6);
    assert_eq!(w.lighting.lights.len(), 4);
    assert_eq!(w.parts.iter().map(|p| p.kind).collect::<Vec<_>>(), vec![PartKind::RoundedSquare, PartKind::PyramidalSquare]);
    assert_eq!(w.sensors[0].model.kind_name(), "stereo");
    // The robot weighs about 235 kg.
    let mass = w.robots[0].model.total_mass_kg();
    assert!((220.0..250.0).contains(&mass), "{mass}");
}

#[test]
fn bin_world_puts_the_dfd_sensor_86_cm_above_the_bin_floor() {
    let w = load_world(&embedded::source(), Path::new("worlds/bin_picking.toml")).unwrap_or_else(|e| panic!("{e}"));
    let floor_z = w.bins[0].world_from_floor.translation.vector.z;
    let sensor_z = w.sensors[0].mount_from_sensor.translation.vector.z;
    assert!((sensor_z - floor_z - 0.86).abs() < 1e-9);
    let heap = w.heap.as_ref().expect("a heap");
    assert_eq!(heap.count, 30);
    assert_eq!(heap.kinds.len(), 5);
}

#[test]
fn bin_world_has_a_suction_kr16_and_an_out_tray() {
    let w = load_world(&embedded::source(), Path::new("worlds/bin_picking.toml")).unwrap_or_else(|e| panic!("{e}"));
    let robot = &w.robots[0];
    let suction = robot.suction.as_ref().expect("the KR16 carries a suction cup");
    assert_eq!(robot.model.links[suction.link_index].name, "suction_cup");
    // A 16 mm cup at 60 kPa: about 12 N, far more than a 50 g part weighs.
    let force = suction.holding_force_n();
    assert!((force - 60e3 * std::f64::consts::PI * 0.008 * 0.008).abs() < 1e-9 && force > 12.0, "{force}");
    assert!(robot.model.link_index("tcp").is_some());
    // The arm is the KR16's: same joints as the parallel-jaw variant's arm.
    let pj = load_world(&embedded::source(), Path::new("worlds/kr16_stereo.toml")).unwrap_or_else(|e| panic!("{e}"));
    for name in ["joint_a1", "joint_a2", "joint_a3", "joint_a4", "joint_a5", "joint_a6"] {
        let a = &robot.model.joints[robot.model.joint_index(name).expect("joint")];
        let b = &pj.robots[0].model.joints[pj.robots[0].model.joint_index(name).expect("joint")];
        assert_eq!((a.parent_from_joint, a.axis, a.limits), (b.parent_from_joint, b.axis, b.limits), "{name}");
    }
    assert_eq!(w.bins.len(), 2, "the heap's bin and the out-tray");
    assert_eq!(w.bins[1].name, "out_tray");
    assert_eq!(w.heap.as_ref().map(|h| h.bin), Some(0));
}
