//! A world file, parsed and checked (`ct_scene::load_world`), its robots' URDFs read from the
//! repository (the world lies at `worlds/fuzz.toml`, so `../robots/kr16/kr16.urdf` resolves).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let source = celltwin_fuzz::Overlay::new(&[("worlds/fuzz.toml", data)]);
    let _ = ct_scene::load_world(&source, "worlds/fuzz.toml".as_ref());
});
