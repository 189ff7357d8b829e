//! Classifier, model, calibration and settings files, each read the way the command that takes
//! it reads it. The first byte picks the file, the rest is its content:
//!
//! | mode | file | read by |
//! |---|---|---|
//! | 0 | KR16 classifier (`net.json`) | `celltwin vision classify --net` |
//! | 1 | rig calibration (`rig.json`) | `celltwin vision describe --calib` |
//! | 2 | light calibration (`light.json`) | `celltwin vision describe --light` |
//! | 3 | ToF calibration (`calib.json`) | `celltwin vision tof --calib` |
//! | 4 | ToF target classifier (`mlp.json`) | `celltwin vision tof --net`, then `TofPipeline::new` |
//! | 5 | DFD calibration (`dfd.json`) | `celltwin vision dfd --calib` |
//! | 6 | bin recognition models (`models.json`) | `RecognitionModels::from_json` (`vision dfd --models`) |
//! | 7 | bin pipeline settings (`pipeline.json`) | `BinPipelineConfig::from_json` (`vision dfd --config`) |
//! | 8 | pipeline file (TOML) | `celltwin pipeline check` |
//! | 9 | condition set (TOML) | `ConditionSet::parse` (`run --conditions`) |
//! | 10 | fault set (TOML) | `FaultSet::parse` (`run --faults`) |
//!
//! The other files a command needs are fixed and valid, or missing where the command reads
//! the fuzzed file first and then stops at the missing one (the images; `vision_kr16`,
//! `vision_dfd` and `vision_tof` fuzz everything together).
#![no_main]

use std::sync::OnceLock;

use celltwin_fuzz::{Scratch, arg, celltwin};
use libfuzzer_sys::fuzz_target;

const RIG: &str = r#"{"intrinsics":{"width":64,"height":48,"fx":60.0,"fy":60.0,"cx":31.5,"cy":23.5,"distortion":{"k1":0.0,"k2":0.0,"p1":0.0,"p2":0.0,"k3":0.0}},"baseline_m":0.12}"#;
const TOF_CALIB: &str = r#"{"format":"celltwin-tof-calibration/1","camera":{"intrinsics":{"width":176,"height":144,"fx":250.0,"fy":250.0,"cx":87.5,"cy":71.5,"distortion":{"k1":0.0,"k2":0.0,"p1":0.0,"p2":0.0,"k3":0.0}},"ambiguity_range_m":4.997}}"#;

/// A 32×32 near/far pair with something in it (the DFD command refuses empty images before
/// it reads the calibration).
fn dfd_pair() -> (Vec<u8>, Vec<u8>) {
    let near = ct_types::GrayImage::from_fn(32, 32, |x, y| ((x * 7 + y * 3) % 256) as u8);
    let far = ct_types::GrayImage::from_fn(32, 32, |x, y| ((x * 5 + y * 11) % 256) as u8);
    (ct_render::export::png8("near", &near).expect("png"), ct_render::export::png8("far", &far).expect("png"))
}

fuzz_target!(|data: &[u8]| {
    static SCRATCH: OnceLock<Scratch> = OnceLock::new();
    static DFD: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();
    let s = SCRATCH.get_or_init(|| Scratch::new("model_files"));
    let Some((&mode, file)) = data.split_first() else { return };
    s.reset();
    let text = std::str::from_utf8(file);
    let (missing_l, missing_r) = (s.path("missing_left.png"), s.path("missing_right.png"));
    let out = s.path("out");
    match mode % 11 {
        0 => {
            let (net, rig) = (s.write("net.json", file), s.write("rig.json", RIG.as_bytes()));
            celltwin(&["vision".as_ref(), "classify".as_ref(), "--net".as_ref(), arg(&net), "--left".as_ref(), arg(&missing_l), "--right".as_ref(), arg(&missing_r), "--calib".as_ref(), arg(&rig)]);
        }
        1 => {
            let rig = s.write("rig.json", file);
            celltwin(&["vision".as_ref(), "describe".as_ref(), "--calib".as_ref(), arg(&rig), "--left".as_ref(), arg(&missing_l), "--right".as_ref(), arg(&missing_r)]);
        }
        2 => {
            let (light, rig) = (s.write("light.json", file), s.write("rig.json", RIG.as_bytes()));
            celltwin(&["vision".as_ref(), "describe".as_ref(), "--calib".as_ref(), arg(&rig), "--light".as_ref(), arg(&light), "--left".as_ref(), arg(&missing_l), "--right".as_ref(), arg(&missing_r)]);
        }
        3 => {
            let calib = s.write("calib.json", file);
            celltwin(&["vision".as_ref(), "tof".as_ref(), "--calib".as_ref(), arg(&calib), "--distance".as_ref(), arg(&missing_l), "--amplitude".as_ref(), arg(&missing_r), "--out".as_ref(), arg(&out)]);
        }
        4 => {
            let (net, calib) = (s.write("mlp.json", file), s.write("calib.json", TOF_CALIB.as_bytes()));
            celltwin(&["vision".as_ref(), "tof".as_ref(), "--calib".as_ref(), arg(&calib), "--net".as_ref(), arg(&net), "--distance".as_ref(), arg(&missing_l), "--amplitude".as_ref(), arg(&missing_r), "--out".as_ref(), arg(&out)]);
            if let Ok(t) = text
                && let Ok(classifier) = ct_vision_tof::classifier::TargetClassifier::from_json(t)
            {
                let camera = ct_vision_tof::TofCalibration { intrinsics: ct_types::CameraIntrinsics::ideal(176, 144, 250.0), ambiguity_range_m: 4.997 };
                let _ = ct_vision_tof::TofPipeline::new(&camera, &ct_vision_tof::TofPipelineConfig::meka_conveyor(), Some(&classifier));
            }
        }
        5 => {
            let (near, far) = DFD.get_or_init(dfd_pair);
            let (near, far, calib) = (s.write("near.png", near), s.write("far.png", far), s.write("dfd.json", file));
            let models = s.path("missing_models.json");
            celltwin(&[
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
            ]);
        }
        6 => {
            if let Ok(t) = text {
                let _ = ct_vision_bin::pipeline::RecognitionModels::from_json(t);
            }
        }
        7 => {
            if let Ok(t) = text {
                let _ = ct_vision_bin::pipeline::BinPipelineConfig::from_json(t);
            }
        }
        8 => {
            let p = s.write("pipeline.toml", file);
            celltwin(&["pipeline".as_ref(), "check".as_ref(), arg(&p)]);
        }
        9 => {
            if let Ok(t) = text {
                let _ = ct_episode::conditions::ConditionSet::parse("conditions.toml", t);
            }
        }
        _ => {
            if let Ok(t) = text {
                let _ = ct_episode::faults::FaultSet::parse("faults.toml", t);
            }
        }
    }
});
