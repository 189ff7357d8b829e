//! The Meka cell's commands on SR4000 frames: `celltwin vision tof` (mode 0: one frame, its
//! calibration and, when given, the target classifier) and `train-tof` (mode 1: a labelled
//! folder of that one frame).
//!
//! Input: a mode byte, then the distance PNG, the amplitude PNG, the confidence PNG (empty:
//! none), `calib.json`, `mlp.json` (empty: none), the instance PNG and `labels.json` (the last
//! two for mode 1) (see `celltwin_fuzz::files`).
#![no_main]

use std::sync::OnceLock;

use celltwin_fuzz::{Scratch, arg, celltwin, files};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    static SCRATCH: OnceLock<Scratch> = OnceLock::new();
    let s = SCRATCH.get_or_init(|| Scratch::new("vision_tof"));
    let Some((&mode, rest)) = data.split_first() else { return };
    let f = files(rest, 7);
    s.reset();
    if mode % 2 == 0 {
        let (distance, amplitude) = (s.write("d.png", f[0]), s.write("a.png", f[1]));
        let confidence = (!f[2].is_empty()).then(|| s.write("c.png", f[2]));
        let calib = s.write("calib.json", f[3]);
        let net = (!f[4].is_empty()).then(|| s.write("mlp.json", f[4]));
        let out = s.path("out");
        let mut args: Vec<&std::ffi::OsStr> =
            vec!["vision".as_ref(), "tof".as_ref(), "--distance".as_ref(), arg(&distance), "--amplitude".as_ref(), arg(&amplitude), "--calib".as_ref(), arg(&calib), "--out".as_ref(), arg(&out)];
        if let Some(p) = &confidence {
            args.extend(["--confidence".as_ref(), arg(p)]);
        }
        if let Some(p) = &net {
            args.extend(["--net".as_ref(), arg(p)]);
        }
        celltwin(&args);
    } else {
        s.write("frames/calib.json", f[3]);
        s.write("frames/f_distance.png", f[0]);
        s.write("frames/f_amplitude.png", f[1]);
        if !f[2].is_empty() {
            s.write("frames/f_confidence.png", f[2]);
        }
        s.write("frames/f_instance.png", f[5]);
        s.write("frames/f_labels.json", f[6]);
        let (dir, out) = (s.path("frames"), s.path("trained.json"));
        celltwin(&["vision".as_ref(), "train-tof".as_ref(), arg(&dir), "--out".as_ref(), arg(&out)]);
    }
});
