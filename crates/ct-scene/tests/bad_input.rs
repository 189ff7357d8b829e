//! Malformed or inconsistent worlds and URDFs fail with an error that names the file, the
//! field and what was expected.

use std::path::Path;

use ct_scene::{MemorySource, SceneError, embedded, parse_robot, parse_world};

const WORLD: &str = "worlds/test.toml";

/// The embedded repository files plus `extra`.
fn source_with(extra: &[(&str, &str)]) -> MemorySource {
    let mut s = embedded::source();
    for (p, t) in extra {
        s.insert(p, t.as_bytes().to_vec());
    }
    s
}

fn world_error(text: &str) -> SceneError {
    let source = source_with(&[]);
    parse_world(&source, Path::new(WORLD), text).expect_err("the world must be rejected")
}

fn robot_error(urdf: &str, extra: &[(&str, &str)]) -> SceneError {
    let source = source_with(extra);
    parse_robot(&source, Path::new("robots/test/test.urdf"), urdf).expect_err("the URDF must be rejected")
}

/// Asserts that `err` names `file` and `field` and that its message contains `expected`.
fn check(err: &SceneError, file: &str, field: &str, expected: &str) {
    let text = err.to_string();
    assert_eq!(err.file, file, "{text}");
    assert!(err.field.as_deref().is_some_and(|f| f.contains(field)), "field {field:?} missing from: {text}");
    assert!(text.contains(expected), "{expected:?} missing from: {text}");
}

const MINIMAL: &str = r#"
[world]
name = "t"
"#;

#[test]
fn the_minimal_world_is_valid() {
    let source = source_with(&[]);
    let w = parse_world(&source, Path::new(WORLD), MINIMAL).expect("valid");
    assert_eq!(w.name, "t");
    assert!((w.physics.timestep_s - 1.0 / 240.0).abs() < 1e-12);
}

#[test]
fn unknown_part_lists_the_catalog() {
    let e = world_error(&format!("{MINIMAL}\n[[parts]]\nkind = \"rounded_hexagon\"\npose = {{ xyz = [0, 0, 0] }}\n"));
    check(&e, WORLD, "parts[0].kind", "unknown part \"rounded_hexagon\"");
    assert!(e.to_string().contains("pyramidal_star"), "{e}");
}

#[test]
fn negative_size_is_rejected() {
    let e = world_error(&format!("{MINIMAL}\n[[bins]]\nname = \"b\"\npose = {{ xyz = [0, 0, 0] }}\ninner_size_m = [0.6, -0.4, 0.25]\n"));
    check(&e, WORLD, "bins[0].inner_size_m[1]", "must be > 0, got -0.4");
}

#[test]
fn missing_robot_file_is_named() {
    let e = world_error(&format!("{MINIMAL}\n[[robots]]\nname = \"r\"\nurdf = \"../robots/nope/nope.urdf\"\n"));
    check(&e, WORLD, "robots[0].urdf", "robots/nope/nope.urdf not found");
}

#[test]
fn nan_in_a_pose_is_rejected() {
    let e = world_error(&format!("{MINIMAL}\n[[parts]]\nkind = \"cube\"\npose = {{ xyz = [0, nan, 0] }}\n"));
    check(&e, WORLD, "parts[0].pose", "finite");
}

#[test]
fn misspelt_field_is_an_error_with_its_line() {
    let e = world_error(&format!("{MINIMAL}\n[[tables]]\nname = \"t\"\npose = {{ xyz = [0, 0, 1] }}\nsize_m = [1, 1]\nslope_degrees = 10\n"));
    check(&e, WORLD, "tables[0]", "unknown field `slope_degrees`");
    assert_eq!(e.line, Some(9), "{e}");
}

#[test]
fn impossible_camera_is_rejected() {
    let e = world_error(&format!("{MINIMAL}\n[[sensors]]\nname = \"c\"\npose = {{ xyz = [0, 0, 1] }}\n[sensors.stereo]\nwidth = 0\n"));
    check(&e, WORLD, "sensors[0].stereo", "impossible");
    let e = world_error(&format!("{MINIMAL}\n[[sensors]]\nname = \"c\"\npose = {{ xyz = [0, 0, 1] }}\n[sensors.tof]\nhfov_deg = 190.0\n"));
    check(&e, WORLD, "sensors[0].tof.hfov_deg", "between 1° and 170°");
}

#[test]
fn a_sensor_needs_exactly_one_model() {
    let e = world_error(&format!("{MINIMAL}\n[[sensors]]\nname = \"c\"\npose = {{ xyz = [0, 0, 1] }}\n"));
    check(&e, WORLD, "sensors[0]", "exactly one model");
}

#[test]
fn unknown_joint_and_out_of_limit_start_are_rejected() {
    let base = format!("{MINIMAL}\n[[robots]]\nname = \"kr16\"\nurdf = \"../robots/kr16/kr16.urdf\"\n");
    let e = world_error(&format!("{base}initial_positions_deg = {{ joint_a9 = 10.0 }}\n"));
    check(&e, WORLD, "robots[0].initial_positions_deg.joint_a9", "no such joint");
    let e = world_error(&format!("{base}initial_positions_deg = {{ joint_a2 = 60.0 }}\n"));
    check(&e, WORLD, "robots[0].initial_positions_deg.joint_a2", "outside the joint's limits");
}

#[test]
fn dangling_references_are_rejected() {
    let e = world_error(&format!("{MINIMAL}\n[heap]\nbin = \"nowhere\"\ncount = 3\nkinds = [\"cube\"]\n"));
    check(&e, WORLD, "heap.bin", "no bin named \"nowhere\"");
    let e = world_error(&format!("{MINIMAL}\n[[sensors]]\nname = \"c\"\nmount = \"ghost/link\"\npose = {{ xyz = [0, 0, 1] }}\n[sensors.tof]\n"));
    check(&e, WORLD, "sensors[0].mount", "no robot named \"ghost\"");
}

#[test]
fn duplicate_names_are_rejected() {
    let t = "[[tables]]\nname = \"t\"\npose = { xyz = [0, 0, 1] }\nsize_m = [1, 1]\n";
    let e = world_error(&format!("{MINIMAL}\n{t}{t}"));
    check(&e, WORLD, "tables[1].name", "used twice");
}

const URDF_HEAD: &str = r#"<?xml version="1.0"?>
<robot name="test">
  <link name="base"/>
  <link name="arm"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
"#;

#[test]
fn joint_naming_a_missing_link_is_named_with_its_line() {
    let urdf = format!(
        "{URDF_HEAD}  <joint name=\"j1\" type=\"revolute\">\n    <parent link=\"base\"/>\n    <child link=\"elbow\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/>\n  </joint>\n</robot>\n"
    );
    let e = robot_error(&urdf, &[]);
    check(&e, "robots/test/test.urdf", "joint \"j1\": <child>", "names link \"elbow\", which does not exist");
    assert_eq!(e.line, Some(5), "{e}");
}

#[test]
fn reversed_limits_and_zero_axis_are_rejected() {
    let joint = |axis: &str, limit: &str| {
        format!("{URDF_HEAD}  <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/><axis xyz=\"{axis}\"/>{limit}</joint>\n</robot>\n")
    };
    let e = robot_error(&joint("0 0 1", "<limit lower=\"1\" upper=\"-1\" velocity=\"1\" effort=\"1\"/>"), &[]);
    check(&e, "robots/test/test.urdf", "joint \"j1\": <limit>", "lower (1) > upper (-1)");
    let e = robot_error(&joint("0 0 0", "<limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/>"), &[]);
    check(&e, "robots/test/test.urdf", "joint \"j1\": <axis>", "non-zero");
    let e = robot_error(&joint("0 0 1", "<limit lower=\"-1\" upper=\"1\" velocity=\"0\" effort=\"1\"/>"), &[]);
    check(&e, "robots/test/test.urdf", "joint \"j1\": <limit>", "velocity must be > 0");
}

#[test]
fn a_mesh_path_escaping_the_package_is_refused_before_reading() {
    let mesh = |path: &str| {
        format!("<?xml version=\"1.0\"?>\n<robot name=\"t\">\n  <link name=\"base\"><collision><geometry><mesh filename=\"{path}\"/></geometry></collision></link>\n</robot>\n")
    };
    // The target exists, so only the package check can refuse it.
    let secret = [("robots/other/secret.stl", "solid x\nendsolid x\n"), ("robots/test/package.xml", "<package><name>test_pkg</name></package>")];
    let e = robot_error(&mesh("../other/secret.stl"), &secret);
    check(&e, "robots/test/test.urdf", "link \"base\": <collision> #0", "outside the robot's package");
    let e = robot_error(&mesh("package://other_pkg/secret.stl"), &secret);
    check(&e, "robots/test/test.urdf", "link \"base\": <collision> #0", "names package \"other_pkg\"");
    let e = robot_error(&mesh("package://test_pkg/../other/secret.stl"), &secret);
    check(&e, "robots/test/test.urdf", "link \"base\": <collision> #0", "outside the robot's package");
}

#[test]
fn missing_collision_mesh_and_malformed_xml_are_named() {
    let urdf = "<?xml version=\"1.0\"?>\n<robot name=\"t\">\n  <link name=\"base\"><collision><geometry><mesh filename=\"meshes/gone.stl\"/></geometry></collision></link>\n</robot>\n";
    let e = robot_error(urdf, &[]);
    check(&e, "robots/test/test.urdf", "link \"base\": <collision> #0", "file not found");
    let e = robot_error("<robot name=\"t\"><link name=\"a\"></robot>", &[]);
    assert!(e.to_string().starts_with("robots/test/test.urdf: malformed XML"), "{e}");
}

#[test]
fn negative_mass_and_two_roots_are_rejected() {
    let urdf = "<robot name=\"t\"><link name=\"a\"><inertial><mass value=\"-1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>";
    let e = robot_error(urdf, &[]);
    check(&e, "robots/test/test.urdf", "link \"a\": <inertial><mass>", "must be >= 0");
    let e = robot_error("<robot name=\"t\"><link name=\"a\"/><link name=\"b\"/></robot>", &[]);
    assert!(e.to_string().contains("found 2 roots: a, b"), "{e}");
}

#[test]
fn suction_cups_are_checked_against_the_urdf_and_physics() {
    let base = format!("{MINIMAL}\n[[robots]]\nname = \"kr16\"\nurdf = \"../robots/kr16/kr16_suction.urdf\"\n[robots.suction]\n");
    let e = world_error(&format!("{base}link = \"suction_lip\"\n"));
    check(&e, WORLD, "robots[0].suction.link", "no link \"suction_lip\"");
    // `tcp` is an empty frame: no body to hold a part against.
    let e = world_error(&format!("{base}link = \"tcp\"\n"));
    check(&e, WORLD, "robots[0].suction.link", "needs an <inertial> and a <collision>");
    let e = world_error(&format!("{base}link = \"suction_cup\"\nvacuum_kpa = 150.0\n"));
    check(&e, WORLD, "robots[0].suction.vacuum_kpa", "no vacuum exceeds one atmosphere");
    let e = world_error(&format!("{base}link = \"suction_cup\"\ncup_radius_m = nan\n"));
    check(&e, WORLD, "robots[0].suction.cup_radius_m", "got NaN");
    let e = world_error(&format!("{base}link = \"suction_cup\"\nseal_angle_deg = 95.0\n"));
    check(&e, WORLD, "robots[0].suction.seal_angle_deg", "got 95");
    let e = world_error(&format!("{base}link = \"suction_cup\"\nrim_points = 2\n"));
    check(&e, WORLD, "robots[0].suction.rim_points", "between 3 and 64, got 2");
    let e = world_error(&format!("{base}link = \"suction_cup\"\nseal_distance = 0.004\n"));
    check(&e, WORLD, "robots[0].suction.seal_distance", "unknown field");
}

#[test]
fn huge_finite_numbers_in_a_world_are_refused() {
    let table = |extra: &str, pose: &str| format!("{MINIMAL}\n[[tables]]\nname = \"t\"\npose = {{ xyz = {pose} }}\nsize_m = [1, 1]\n{extra}");
    check(&world_error(&table("", "[1e308, 0, 0.4]")), WORLD, "tables[0].pose.xyz[0]", "within ±100 m, got 1e308");
    check(&world_error(&table("thickness_m = 1e39\n", "[1, 0, 0.4]")), WORLD, "tables[0].thickness_m", "must be a length in (0, 100] m, got 1e39");
    check(&world_error(&format!("{MINIMAL}gravity = [0, 0, 1e30]\n")), WORLD, "world.gravity[2]", "must be in [-100, 100] m/s²");
    check(&world_error(&format!("{MINIMAL}\n[lighting]\nambient = 1e300\n")), WORLD, "lighting.ambient", "magnitude at most");
    check(
        &world_error(&format!("{MINIMAL}\n[[robots]]\nname = \"kr16\"\nurdf = \"../robots/kr16/kr16.urdf\"\nservo = {{ bandwidth_hz = 1000 }}\n")),
        WORLD,
        "robots[0].servo.bandwidth_hz",
        "an eighth of world.physics_hz",
    );
    check(
        &world_error(&format!("{MINIMAL}\n[[bins]]\nname = \"b\"\npose = {{ xyz = [0, 0, 0] }}\ninner_size_m = [0.3, 0.3, 0.2]\n[heap]\nbin = \"b\"\ncount = 3\nkinds = [\"cube\"]\nsettle_max_s = 1e4\n")),
        WORLD,
        "heap.settle_max_s",
        "at most 600 s",
    );
}

#[test]
fn names_that_are_paths_are_refused() {
    let e = world_error("[world]\nname = \"../x\"\n");
    check(&e, WORLD, "world.name", "\"../x\" is not a valid name");
    let sensor = |name: &str| format!("{MINIMAL}\n[[sensors]]\nname = \"{name}\"\npose = {{ xyz = [0, 0, 1] }}\n[sensors.stereo]\n");
    check(&world_error(&sensor("../escaped")), WORLD, "sensors[0].name", "not a valid name");
    check(&world_error(&sensor("a/b c")), WORLD, "sensors[0].name", "not a valid name");
}

#[test]
fn huge_numbers_in_a_urdf_are_refused() {
    let joint = |origin: &str| format!("{URDF_HEAD}  <joint name=\"j1\" type=\"revolute\"><origin {origin}/><parent link=\"base\"/><child link=\"arm\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint>\n</robot>\n");
    check(&robot_error(&joint("xyz=\"0 0 1e308\""), &[]), "robots/test/test.urdf", "joint \"j1\": <origin>", "xyz[2] must be a coordinate within ±100 m");
    check(&robot_error(&joint("xyz=\"0 0 0\" rpy=\"-1e308 0 0\""), &[]), "robots/test/test.urdf", "joint \"j1\": <origin>", "rpy[0] must be an angle");
    let inertial = |ixx: &str, mass: &str| format!("<robot name=\"t\"><link name=\"a\"><inertial><mass value=\"{mass}\"/><inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>");
    check(&robot_error(&inertial("1e308", "1"), &[]), "robots/test/test.urdf", "link \"a\": <inertia>", "magnitude at most 100000 kg·m², got 1e308");
    check(&robot_error(&inertial("1", "1e30"), &[]), "robots/test/test.urdf", "link \"a\": <inertial><mass>", "at most 100000 kg");
    let far = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1e30 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    let mesh = "<robot name=\"t\"><link name=\"a\"><collision><geometry><mesh filename=\"far.stl\"/></geometry></collision></link></robot>";
    check(&robot_error(mesh, &[("robots/test/far.stl", far)]), "robots/test/test.urdf", "link \"a\": <collision> #0", "a vertex lies");
    let big = "<robot name=\"t\"><link name=\"a\"><collision><geometry><box size=\"1e39 1 1\"/></geometry></collision></link></robot>";
    check(&robot_error(big, &[]), "robots/test/test.urdf", "link \"a\": <collision> #0", "at most 100 m");
}

#[test]
fn a_link_whose_visuals_cannot_be_loaded_is_drawn_with_its_collision_geometry() {
    let urdf = "<robot name=\"t\"><link name=\"a\"><visual><geometry><mesh filename=\"a.obj\"/></geometry></visual><collision><geometry><box size=\"0.1 0.2 0.3\"/></geometry></collision></link></robot>";
    let source = source_with(&[]);
    let model = parse_robot(&source, Path::new("robots/test/test.urdf"), urdf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.links[0].visuals.len(), 1, "the collision box stands in");
    assert_eq!(model.links[0].visuals[0].shape, model.links[0].collisions[0].shape);
    assert!(model.warnings.iter().any(|w| w.message.contains(".obj meshes are not supported")), "{:?}", model.warnings);
    assert!(model.warnings.iter().any(|w| w.message.contains("drawn with its collision geometry")), "{:?}", model.warnings);
}
