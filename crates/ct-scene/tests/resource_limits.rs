//! A world or URDF cannot make the twin allocate without bound: list lengths, sensor sizes,
//! spawned objects, URDF nesting — each refused with an error
//! that names the file and the field (`ct_scene::bounds`).

use std::path::Path;

use ct_scene::{MemorySource, SceneError, embedded, load_world, parse_world};

const WORLD: &str = "worlds/test.toml";
const MINIMAL: &str = "[world]\nname = \"t\"\n";

fn world_error(text: &str) -> SceneError {
    parse_world(&embedded::source(), Path::new(WORLD), text).expect_err("the world must be rejected")
}

fn check(err: &SceneError, field: &str, expected: &str) {
    let text = err.to_string();
    assert!(err.field.as_deref().is_some_and(|f| f.contains(field)), "field {field:?} missing from: {text}");
    assert!(text.contains(expected), "{expected:?} missing from: {text}");
}

#[test]
fn lists_longer_than_a_cell_has_are_refused() {
    let lights: String = (0..65).map(|k| format!("[[lighting.lights]]\nname = \"l{k}\"\nposition = [0, 0, 2]\nintensity = 1.0\n")).collect();
    check(&world_error(&format!("{MINIMAL}{lights}")), "lighting.lights", "65 entries, more than the 64 a world may have");
    let parts: String = (0..1001).map(|k| format!("[[parts]]\nname = \"p{k}\"\nkind = \"cube\"\npose = {{ xyz = [0, 0, 0] }}\n")).collect();
    check(&world_error(&format!("{MINIMAL}{parts}")), "parts", "1001 entries, more than the 1000");
}

#[test]
fn sensors_rendering_more_than_16_mpx_are_refused() {
    let stereo = format!("{MINIMAL}[[sensors]]\nname = \"c\"\npose = {{ xyz = [0, 0, 1] }}\n[sensors.stereo]\nwidth = 8192\nheight = 4096\n");
    check(&world_error(&stereo), "sensors[0].stereo", "renders 8192x4096 pixels, more than the 16 Mpx");
    // 1024 × 1024 pixels of 8 × 8 sub-samples is 64 Mpx rasterised.
    let tof = format!("{MINIMAL}[[sensors]]\nname = \"c\"\npose = {{ xyz = [0, 0, 1] }}\n[sensors.tof]\nwidth = 1024\nheight = 1024\nsupersample = 8\n");
    check(&world_error(&tof), "sensors[0].tof", "1024x1024 pixels of 64 sub-samples each");
}

#[test]
fn a_spawner_keeps_at_most_1000_objects() {
    let world = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../worlds/meka_conveyor.toml")).expect("meka world");
    assert!(world.contains("max_objects = 5"));
    let e = parse_world(&embedded::source(), Path::new("worlds/meka_conveyor.toml"), &world.replace("max_objects = 5", "max_objects = 1000000")).expect_err("refused");
    check(&e, "spawner.max_objects", "between 1 and 1000, got 1000000");
}

/// A world naming `robots/big/big.urdf`, with that URDF.
fn robot_world(urdf: &str) -> Result<ct_scene::WorldSpec, SceneError> {
    let mut s: MemorySource = embedded::source();
    s.insert("worlds/big.toml", format!("{MINIMAL}[[robots]]\nname = \"r\"\nurdf = \"../robots/big/big.urdf\"\n"));
    s.insert("robots/big/big.urdf", urdf.as_bytes().to_vec());
    load_world(&s, Path::new("worlds/big.toml"))
}

#[test]
fn a_urdf_nested_30000_deep_is_an_error_not_a_stack_overflow() {
    // Found while writing the fuzz targets (fuzz/README.md): `celltwin world` on such a URDF
    // aborted with a stack overflow.
    let urdf = format!("<robot name=\"r\"><link name=\"a\">{}{}</link></robot>", "<x>".repeat(30_000), "</x>".repeat(30_000));
    let e = robot_world(&urdf).expect_err("refused");
    assert_eq!(e.file, "robots/big/big.urdf", "{e}");
    assert!(e.to_string().contains("nested more than 64 deep"), "{e}");
}

// Mesh triangle counts (per file and per robot) and the file-size cap are unit-tested with
// small limits beside their code: `mesh_file`, `urdf::limits`, `source`.
