//! `celltwin vision dfd`: the bin-picking cell's perception on a near/far pair with the DFD
//! calibration, the recognition models and, when given, the face table and pipeline settings.
//!
//! Input: the near PNG, the far PNG, `dfd.json`, `models.json`, `faces.json` (empty: not
//! given), `pipeline.json` (empty: not given) (see `celltwin_fuzz::files`).
#![no_main]

use std::sync::OnceLock;

use celltwin_fuzz::{Scratch, arg, celltwin, files};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    static SCRATCH: OnceLock<Scratch> = OnceLock::new();
    let s = SCRATCH.get_or_init(|| Scratch::new("vision_dfd"));
    let f = files(data, 6);
    s.reset();
    let (near, far) = (s.write("near.png", f[0]), s.write("far.png", f[1]));
    let (calib, models) = (s.write("dfd.json", f[2]), s.write("models.json", f[3]));
    let faces = (!f[4].is_empty()).then(|| s.write("faces.json", f[4]));
    let config = (!f[5].is_empty()).then(|| s.write("pipeline.json", f[5]));
    let out = s.path("out");
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "vision".as_ref(),
        "dfd".as_ref(),
        "--near".as_ref(),
        arg(&near),
        "--far".as_ref(),
        arg(&far),
        "--calib".as_ref(),
        arg(&calib),
        "--models".as_ref(),
        arg(&models),
        "--out".as_ref(),
        arg(&out),
    ];
    if let Some(p) = &faces {
        args.extend(["--faces".as_ref(), arg(p)]);
    }
    if let Some(p) = &config {
        args.extend(["--config".as_ref(), arg(p)]);
    }
    celltwin(&args);
});
