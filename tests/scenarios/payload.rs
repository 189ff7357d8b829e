//! A part the robot carries is its payload: when it strikes the table or another part while
//! the gripper holds it, that is a collision of the robot (`robot/payload part - body`), as
//! the cells' scoring needs (issue 12, item 1). What it lay on when the lift began is not a
//! strike, and a clean lift books nothing.
//!
//! A small gantry with a vacuum cup (x, y, z carriages, the cup pointing down) over a table,
//! driven joint by joint in physics; `ct_episode::contacts::Collisions` books its contacts
//! with the same `allowed` rule `Drive` uses (the cup on the part it holds is the grasp).

use std::path::Path;
use std::sync::Arc;

use ct_episode::contacts::Collisions;
use ct_physics::SimWorld;
use ct_scene::MemorySource;
use ct_types::InstanceId;

const URDF: &str = r#"<?xml version="1.0"?>
<robot name="gantry">
  <link name="base_link">
    <inertial><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="cx"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="cy"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="cz">
    <inertial><origin xyz="0 0 -0.1"/><mass value="1"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0001"/></inertial>
    <collision><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.006" length="0.2"/></geometry></collision>
  </link>
  <link name="suction_cup">
    <inertial><origin xyz="0 0 -0.01"/><mass value="0.02"/><inertia ixx="1.2e-6" ixy="0" ixz="0" iyy="1.2e-6" iyz="0" izz="1e-6"/></inertial>
    <collision><origin xyz="0 0 -0.01"/><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision>
  </link>
  <joint name="x" type="prismatic"><origin xyz="0 0 1.0"/><parent link="base_link"/><child link="cx"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" velocity="0.5" effort="300" acceleration="3"/></joint>
  <joint name="y" type="prismatic"><parent link="cx"/><child link="cy"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="0.5" effort="300" acceleration="3"/></joint>
  <joint name="z" type="prismatic"><parent link="cy"/><child link="cz"/><axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.2" velocity="0.3" effort="300" acceleration="3"/></joint>
  <joint name="cup" type="fixed"><origin xyz="0 0 -0.22" rpy="3.141592653589793 0 0"/><parent link="cz"/><child link="suction_cup"/></joint>
</robot>
"#;

/// The cup face's height at `q_z = 0` (1.0 − 0.22), and the table top, metres.
const FACE_Z0: f64 = 0.78;
const TABLE_TOP: f64 = 0.40;
/// A square prism's height.
const PRISM_H: f64 = 0.020;

/// The gantry over a table with a square prism `a` at the origin and `b` 8 cm along x.
fn world() -> (SimWorld, InstanceId, InstanceId) {
    let text = format!(
        r#"
[world]
name = "payload_test"
physics_hz = 240

[[robots]]
name = "gantry"
urdf = "gantry.urdf"

[robots.suction]
link = "suction_cup"
cup_radius_m = 0.010
vacuum_kpa = 60.0
seal_distance_m = 0.004
seal_angle_deg = 15.0
rim_points = 12

[[tables]]
name = "table"
pose = {{ xyz = [0.0, 0.0, {TABLE_TOP}] }}
size_m = [1.4, 1.4]

[[parts]]
name = "a"
kind = "square_prism"
on = "table"

[[parts]]
name = "b"
kind = "square_prism"
on = "table"
xy_m = [0.08, 0.0]
"#
    );
    let mut source = MemorySource::new();
    source.insert("tests/gantry.urdf", URDF.as_bytes().to_vec());
    let spec = ct_scene::parse_world(&source, Path::new("tests/payload.toml"), &text).unwrap_or_else(|e| panic!("{e}"));
    let mut w = SimWorld::build(Arc::new(spec), 1).unwrap_or_else(|e| panic!("{e}"));
    let id = |w: &SimWorld, name: &str| w.snapshot().bodies.iter().find(|b| b.name == name).map(|b| b.id).expect("part");
    let (a, b) = (id(&w, "a"), id(&w, "b"));
    // Park the cup just above a.
    let q = [0.0, 0.0, TABLE_TOP + PRISM_H + 0.002 - FACE_Z0, 0.0];
    w.set_robot_positions("gantry", &q).expect("teleport");
    w.command_positions("gantry", &q).expect("hold");
    (w, a, b)
}

/// Moves the cup face to `(x, face_z)` in physics, booking collisions every step.
fn move_to(w: &mut SimWorld, c: &mut Collisions, held: InstanceId, x: f64, face_z: f64, seconds: f64) {
    w.command_positions("gantry", &[x, 0.0, face_z - FACE_Z0, 0.0]).expect("command");
    for _ in 0..(seconds / w.timestep_s()).round() as usize {
        w.step();
        c.update(w, |link, other| other == held && link.starts_with("suction_cup"));
    }
}

/// The contacts now, named, with their distances (for failure messages).
fn contacts(w: &SimWorld) -> String {
    let name = |id| w.body_info(id).map(|(n, _)| n.to_string()).unwrap_or_default();
    let parts: Vec<String> = w.parts().iter().map(|p| format!("{} at z {:.4}", name(p.0), p.2.translation.vector.z)).collect();
    let q = w.joint_state("gantry").map(|(q, _)| q).unwrap_or_default();
    let list: Vec<String> = w.contacts().iter().map(|c| format!("{} - {} at {:.4} m", name(c.a), name(c.b), c.distance_m)).collect();
    format!("{}; parts {}; joints {q:?}", list.join("; "), parts.join(", "))
}

/// Seals on `a` and lifts it 4 cm clear of the table; returns the bookkeeping.
fn pick(w: &mut SimWorld, a: InstanceId) -> Collisions {
    let mut c = Collisions::new("gantry");
    w.set_suction("gantry", true).expect("cup");
    move_to(w, &mut c, a, 0.0, TABLE_TOP + PRISM_H, 0.5);
    assert!(w.suction_state("gantry").expect("cup").sealed, "the cup sealed on a");
    c.carry(w, Some(a));
    move_to(w, &mut c, a, 0.0, TABLE_TOP + PRISM_H + 0.04, 1.0);
    let lifted = w.parts().into_iter().find(|p| p.0 == a).map(|p| p.2.translation.vector.z).expect("a");
    assert!(lifted > TABLE_TOP + 0.035, "a was lifted: its centre at {lifted:.3} m");
    assert!(contacts(w).contains("suction_cup - a") || contacts(w).contains("a - gantry/suction_cup"), "the cup touches a: {}", contacts(w));
    c
}

#[test]
fn a_clean_lift_books_no_collision_and_the_support_is_not_a_strike() {
    let (mut w, a, _) = world();
    let mut c = pick(&mut w, a);
    move_to(&mut w, &mut c, a, 0.0, TABLE_TOP + PRISM_H + 0.04, 1.0);
    assert_eq!((c.events, c.pairs()), (0, Vec::<String>::new()));
    assert_eq!(c.payload(), Some(a));
}

#[test]
fn a_held_part_put_back_onto_the_table_strikes_it() {
    let (mut w, a, _) = world();
    let mut c = pick(&mut w, a);
    // Down until the part meets the table again (the cup still holds it).
    move_to(&mut w, &mut c, a, 0.0, TABLE_TOP + PRISM_H - 0.01, 1.0);
    assert!(w.suction_state("gantry").expect("cup").sealed, "still held when it struck");
    assert_eq!(c.events, 1, "{:?}; contacts: {}", c.pairs(), contacts(&w));
    assert_eq!(c.pairs(), ["gantry/payload a - table"]);
}

#[test]
fn a_held_part_carried_into_another_part_strikes_it() {
    let (mut w, a, _) = world();
    let mut c = Collisions::new("gantry");
    w.set_suction("gantry", true).expect("cup");
    move_to(&mut w, &mut c, a, 0.0, TABLE_TOP + PRISM_H, 0.5);
    c.carry(&w, Some(a));
    // Lifted 1 cm only (lower than b's top), then carried sideways into b.
    move_to(&mut w, &mut c, a, 0.0, TABLE_TOP + PRISM_H + 0.01, 0.5);
    assert_eq!(c.events, 0, "{:?}", c.pairs());
    move_to(&mut w, &mut c, a, 0.075, TABLE_TOP + PRISM_H + 0.01, 1.0);
    assert!(c.pairs().contains(&"gantry/payload a - b".to_string()), "{:?}; contacts: {}", c.pairs(), contacts(&w));
    // Once released, the part is no longer the robot's: its fall is not a collision.
    let before = c.events;
    w.set_suction("gantry", false).expect("cup");
    c.carry(&w, None);
    move_to(&mut w, &mut c, a, 0.075, TABLE_TOP + PRISM_H + 0.05, 1.0);
    assert_eq!(c.events, before, "{:?}", c.pairs());
}
