//! `celltwin vision light --image SPHERE.png`: the light direction from an image of a matte
//! sphere. Input: the PNG.
#![no_main]

use std::sync::OnceLock;

use celltwin_fuzz::{Scratch, arg, celltwin};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    static SCRATCH: OnceLock<Scratch> = OnceLock::new();
    let s = SCRATCH.get_or_init(|| Scratch::new("vision_light"));
    s.reset();
    let image = s.write("sphere.png", data);
    let out = s.path("light.json");
    celltwin(&["vision".as_ref(), "light".as_ref(), "--image".as_ref(), arg(&image), "--out".as_ref(), arg(&out)]);
});
