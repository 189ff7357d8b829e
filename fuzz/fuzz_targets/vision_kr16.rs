//! The KR16 stereo commands on files: `celltwin vision describe` (mode 0), `classify` (mode
//! 1) and `train` (mode 2, the pair labelled as two classes) on a rectified pair, its rig
//! calibration, the light calibration and, for `classify`, the network file.
//!
//! Input: a mode byte, then `rig.json`, `light.json` (empty: none given), the left PNG, the
//! right PNG, `net.json` (see `celltwin_fuzz::files`).
#![no_main]

use std::ffi::OsStr;
use std::sync::OnceLock;

use celltwin_fuzz::{Scratch, arg, celltwin, files};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    static SCRATCH: OnceLock<Scratch> = OnceLock::new();
    let s = SCRATCH.get_or_init(|| Scratch::new("vision_kr16"));
    let Some((&mode, rest)) = data.split_first() else { return };
    let f = files(rest, 5);
    s.reset();
    let light = (!f[1].is_empty()).then(|| s.write("light.json", f[1]));
    let light_args: Vec<&std::ffi::OsStr> = match &light {
        Some(p) => vec!["--light".as_ref(), arg(p)],
        None => vec![],
    };
    match mode % 3 {
        0 | 1 => {
            let rig = s.write("rig.json", f[0]);
            let (left, right) = (s.write("a_left.png", f[2]), s.write("a_right.png", f[3]));
            let mut args: Vec<&std::ffi::OsStr> = vec!["vision".as_ref()];
            let net = s.write("net.json", f[4]);
            if mode % 3 == 0 {
                args.extend([OsStr::new("describe"), OsStr::new("--all")]);
            } else {
                args.extend(["classify".as_ref(), "--json".as_ref(), "--net".as_ref(), arg(&net)]);
            }
            args.extend(["--left".as_ref(), arg(&left), "--right".as_ref(), arg(&right), "--calib".as_ref(), arg(&rig)]);
            args.extend(light_args);
            celltwin(&args);
        }
        _ => {
            // A labelled folder: the pair as class a and again as class b (the same view with
            // two labels: training must cope).
            s.write("pairs/rig.json", f[0]);
            for class in ["a", "b"] {
                s.write(&format!("pairs/{class}/v_left.png"), f[2]);
                s.write(&format!("pairs/{class}/v_right.png"), f[3]);
            }
            let (dir, out) = (s.path("pairs"), s.path("trained.json"));
            let mut args: Vec<&std::ffi::OsStr> = vec!["vision".as_ref(), "train".as_ref(), arg(&dir), "--out".as_ref(), arg(&out), "--voters".as_ref(), "2".as_ref()];
            args.extend(light_args);
            celltwin(&args);
        }
    }
});
