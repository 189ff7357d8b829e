//! A world file, parsed and checked, then built in physics (`ct_physics::SimWorld::build`:
//! robots, fixtures, parts, the heap's drop poses) and stepped a few times, as `celltwin world`
//! and `celltwin run` start.
#![no_main]

use std::sync::Arc;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let source = celltwin_fuzz::Overlay::new(&[("worlds/fuzz.toml", data)]);
    let Ok(spec) = ct_scene::load_world(&source, "worlds/fuzz.toml".as_ref()) else { return };
    let seed = spec.seed;
    let Ok(mut world) = ct_physics::SimWorld::build(Arc::new(spec), seed) else { return };
    for _ in 0..3 {
        world.step();
    }
    let _ = world.check_finite();
    let _ = world.snapshot();
});
