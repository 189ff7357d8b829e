//! An `.rrd` recording read back as `celltwin inspect` reads it (`ct_recorder::read_rrd`:
//! every message decoded, every chunk's entity, components and rows counted).
#![no_main]

use std::sync::OnceLock;

use celltwin_fuzz::Scratch;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    static SCRATCH: OnceLock<Scratch> = OnceLock::new();
    let s = SCRATCH.get_or_init(|| Scratch::new("rrd"));
    let path = s.write("recording.rrd", data);
    let _ = ct_recorder::read_rrd(&path);
});
