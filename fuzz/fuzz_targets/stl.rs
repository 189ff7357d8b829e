//! An STL file (binary or ASCII), as a URDF's mesh is read (`ct_scene::mesh_file::parse_stl`),
//! and scaled as a `<mesh scale>` scales it.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = ct_scene::mesh_file::parse_stl(data) {
        let scaled = mesh.scaled([0.001, 0.001, 0.001]);
        let _ = scaled.check();
    }
});
