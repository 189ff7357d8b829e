//! A URDF and one STL mesh, in a package of their own (`robots/fuzz/`: `package.xml`,
//! `robot.urdf`, `meshes/mesh.stl`), loaded through a world that names the robot, and built
//! in physics (multibody, convex hulls of the meshes). Input: the URDF text, then the STL
//! bytes (see `celltwin_fuzz::files`).
#![no_main]

use std::sync::Arc;

use libfuzzer_sys::fuzz_target;

const PACKAGE: &[u8] = b"<?xml version=\"1.0\"?>\n<package format=\"3\"><name>fuzz</name><version>0.0.0</version><description>fuzzed</description><maintainer email=\"dev@celltwin.invalid\">celltwin</maintainer><license>MIT</license></package>\n";
const WORLD: &[u8] = b"[world]\nname = \"fuzz\"\n\n[[robots]]\nname = \"robot\"\nurdf = \"../robots/fuzz/robot.urdf\"\n";

fuzz_target!(|data: &[u8]| {
    let f = celltwin_fuzz::files(data, 2);
    let source = celltwin_fuzz::Overlay::new(&[
        ("worlds/fuzz.toml", WORLD),
        ("robots/fuzz/package.xml", PACKAGE),
        ("robots/fuzz/robot.urdf", f[0]),
        ("robots/fuzz/meshes/mesh.stl", f[1]),
    ]);
    let Ok(spec) = ct_scene::load_world(&source, "worlds/fuzz.toml".as_ref()) else { return };
    let Ok(mut world) = ct_physics::SimWorld::build(Arc::new(spec), 0) else { return };
    world.step();
    let _ = world.check_finite();
});
