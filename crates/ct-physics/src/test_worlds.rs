//! Small worlds for the unit tests: a three-axis gantry carrying a 20 mm suction cup over a
//! table, with parts placed by the caller.

use std::path::Path;
use std::sync::Arc;

use ct_scene::{MemorySource, WorldSpec};

use crate::world::SimWorld;

/// A Cartesian gantry: x, y, z carriages (prismatic, 6 m/s² on x and y) and a suction cup
/// pointing down at the end of a slim lance. The cup face is at `z = 0.78 + q_z` over
/// `(q_x, q_y)`.
pub(crate) const GANTRY_URDF: &str = r#"<?xml version="1.0"?>
<robot name="gantry">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="carriage_x">
    <inertial><origin xyz="0 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="carriage_y">
    <inertial><origin xyz="0 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="carriage_z">
    <inertial><origin xyz="0 0 -0.1"/><mass value="1"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0001"/></inertial>
    <collision><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.008" length="0.2"/></geometry></collision>
  </link>
  <link name="suction_cup">
    <inertial><origin xyz="0 0 -0.01"/><mass value="0.02"/><inertia ixx="1.2e-6" ixy="0" ixz="0" iyy="1.2e-6" iyz="0" izz="1e-6"/></inertial>
    <collision><origin xyz="0 0 -0.01"/><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision>
  </link>
  <gazebo reference="suction_cup"><mu1>1.0</mu1><mu2>1.0</mu2></gazebo>
  <joint name="x" type="prismatic">
    <origin xyz="0 0 1.0"/><parent link="base_link"/><child link="carriage_x"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" velocity="1.0" effort="300" acceleration="6"/>
  </joint>
  <joint name="y" type="prismatic">
    <parent link="carriage_x"/><child link="carriage_y"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="1.0" effort="300" acceleration="6"/>
  </joint>
  <joint name="z" type="prismatic">
    <parent link="carriage_y"/><child link="carriage_z"/><axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.2" velocity="0.5" effort="300" acceleration="4"/>
  </joint>
  <joint name="cup" type="fixed">
    <origin xyz="0 0 -0.22" rpy="3.141592653589793 0 0"/><parent link="carriage_z"/><child link="suction_cup"/>
  </joint>
</robot>
"#;

/// Height of the cup face at `q_z = 0`, metres.
pub(crate) const FACE_Z0: f64 = 0.78;
/// Height of the table top, metres.
pub(crate) const TABLE_TOP: f64 = 0.40;

/// The gantry over a 1.4 × 1.4 m table (top at 0.40 m, tilted by `slope_deg` about x) with
/// `parts` (extra TOML `[[parts]]` entries), and the cup's seal angle set to `seal_angle_deg`.
pub(crate) fn gantry_spec(slope_deg: f64, seal_angle_deg: f64, parts: &str) -> WorldSpec {
    let text = format!(
        r#"
[world]
name = "gantry_test"
physics_hz = 240

[[robots]]
name = "gantry"
urdf = "gantry.urdf"

[robots.suction]
link = "suction_cup"
cup_radius_m = 0.010
vacuum_kpa = 60.0
seal_distance_m = 0.004
seal_angle_deg = {seal_angle_deg}
rim_points = 12

[[tables]]
name = "table"
pose = {{ xyz = [0.0, 0.0, {TABLE_TOP}] }}
size_m = [1.4, 1.4]
slope_deg = {slope_deg}
{parts}
"#
    );
    let mut source = MemorySource::new();
    source.insert("tests/gantry.urdf", GANTRY_URDF.as_bytes().to_vec());
    ct_scene::parse_world(&source, Path::new("tests/gantry.toml"), &text)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The world of [`gantry_spec`], built.
pub(crate) fn gantry_world(slope_deg: f64, seal_angle_deg: f64, parts: &str) -> SimWorld {
    SimWorld::build(Arc::new(gantry_spec(slope_deg, seal_angle_deg, parts)), 1)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// [`gantry_world`], or why it cannot be built.
pub(crate) fn gantry_world_result(slope_deg: f64, seal_angle_deg: f64, extra: &str) -> Result<SimWorld, crate::PhysicsError> {
    SimWorld::build(Arc::new(gantry_spec(slope_deg, seal_angle_deg, extra)), 1)
}

/// Gantry joint positions (x, y, z, fixed cup joint) putting the cup face at `(x, y, face_z)`.
pub(crate) fn gantry_q(x: f64, y: f64, face_z: f64) -> Vec<f64> {
    vec![x, y, face_z - FACE_Z0, 0.0]
}
