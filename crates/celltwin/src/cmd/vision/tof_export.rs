//! `celltwin vision export-tof [WORLD] --out DIR [--frames N] [--seed S]` and `celltwin vision
//! train-tof DIR --out mlp.json [--seed S]`: labelled SR4000 frames made by the twin, and the
//! target classifier trained on a folder of them.
//!
//! `export-tof` renders the frames the Meka cell of WORLD (default: the embedded
//! `worlds/meka_conveyor.toml`) trains its MLP on — one to three objects on the still belt, the
//! hand among them; frame `k` is the cell's frame `k` — with their labels from the scene they
//! were made of, and calibrates the camera to the robot as the cell does (the palm's sphere).
//! `train-tof` trains on such a folder through the same function the cell's preparation calls
//! on frames in memory (`ct_vision_tof::training::train_classifier`); the only difference is
//! the files' quantisation (1 mm, 0.001 amplitude, 1/255 confidence), that of a real camera's
//! frames. With `--seed` the world's seed (the default of `export-tof`), the network starts from
//! the cell's initial weights.
//!
//! # A labelled folder
//! - `calib.json`: the camera (format in `tof`), with `base_from_camera` from the calibration.
//! - `NAME_distance.png` (16-bit, 1 mm), `NAME_amplitude.png` (16-bit, 0.001 reference
//!   amplitudes), `NAME_confidence.png` (8-bit, optional): the frame, as `tof` reads it.
//! - `NAME_instance.png`: 16-bit, the instance id each pixel shows (0 = none).
//! - `NAME_labels.json`: `{"format": "celltwin-tof-labels/1", "min_purity": 0.8, "instances":
//!   [{"id", "label": "target" | "non_target", ...}], "body": [{"centre": [x, y, z],
//!   "radius_m"}]}`; a region is a training sample when at least `min_purity` of its pixels
//!   show one labelled instance. `body` (optional) is the robot's own arm as the robot puts it
//!   when the frame was taken — spheres in the camera frame, from the joint readings through
//!   `base_from_camera` — removed before regions are grown, as the cell removes it in the
//!   loop. The twin also writes each instance's `name`, `what` (the part kind or the robot
//!   link), `visible_pixels`, `camera_from_body` and `centre_in_camera_m` (the centre of its
//!   bounding box), and the `belt` (`camera_from_belt`: the centre of its top surface, `+z`
//!   up; `length_m`, `width_m`): ground truth, which `train-tof` ignores. Instances not listed (belt, floor)
//!   are not learnt from.
//!
//! Any folder laid out so — frames of a real SR4000 labelled by hand — trains the same way.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use ct_episode::meka::cell::{TRAINING_FRAMES, calibrate_to_robot, labelled_frames};
use ct_render::Renderer;
use ct_render::export::PoseJson;
use ct_types::sensor::SensorModel;
use ct_types::{BodyClass, Image, Point3};
use ct_vision_tof::mlp::TrainConfig;
use ct_vision_tof::self_filter::BodySphere;
use ct_vision_tof::training::{InstanceLabel, LabelledFrame, RegionLabel, TrainingLabels, train_classifier};
use ct_vision_tof::{TofCalibration, TofPipeline, TofPipelineConfig};
use serde::Deserialize;

use super::files::{Grey, PoseIn, quantize16, read_grey, read_json, write, write_json, write_png8, write_png16};
use super::tof::{CALIB_FORMAT, FrameFiles, TofCalibFile, read_calibration, read_frame};

/// Format tag of the labels files.
const LABELS_FORMAT: &str = "celltwin-tof-labels/1";

/// Arguments of `celltwin vision export-tof`.
#[derive(Debug, Args)]
pub struct ExportTofArgs {
    /// World file (default: the embedded worlds/meka_conveyor.toml).
    pub world: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Labelled frames to write (the cell trains on 48).
    #[arg(long, default_value_t = TRAINING_FRAMES)]
    pub frames: usize,
    /// Seed (default: the world's own seed, as the cell's preparation).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Arguments of `celltwin vision train-tof`.
#[derive(Debug, Args)]
pub struct TrainTofArgs {
    /// Folder of labelled frames (NAME_distance.png, NAME_amplitude.png, NAME_instance.png, NAME_labels.json).
    pub dir: PathBuf,
    /// Where to write the classifier.
    #[arg(long)]
    pub out: PathBuf,
    /// The camera's calibration (default: DIR/calib.json).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Seed of the network's initial weights (the Meka cell uses its world's seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `celltwin vision export-tof`.
pub fn export(args: &ExportTofArgs) -> Result<()> {
    let world = args.world.clone().unwrap_or_else(|| PathBuf::from("worlds/meka_conveyor.toml"));
    let (spec, origin) = crate::input::load_world(Some(&world))?;
    let seed = args.seed.unwrap_or(spec.seed);
    let sensor = spec.sensors.iter().find(|s| matches!(s.model, SensorModel::Tof(_))).cloned().ok_or_else(|| anyhow!("{origin}: no time-of-flight sensor: not a Meka world"))?;
    let SensorModel::Tof(tof) = &sensor.model else { bail!("{origin}: no time-of-flight sensor") };
    let camera = TofCalibration { intrinsics: tof.intrinsics(), ambiguity_range_m: tof.ambiguity_range_m() };
    let dir = crate::input::output_dir(&args.out)?;
    let mut renderer = Renderer::new();
    eprintln!("celltwin: {origin}: calibrating the camera to the robot, rendering {} labelled frames", args.frames);
    let (fit, views) = calibrate_to_robot(&spec, &sensor, &mut renderer, seed).with_context(|| format!("{origin}: ToF-to-robot calibration"))?;
    let p = PoseJson::of(&fit.a_from_b);
    let calib = TofCalibFile {
        format: CALIB_FORMAT.into(),
        camera,
        distance_per_lsb_m: 0.001,
        amplitude_per_lsb: 0.001,
        reach_m: Some(TofPipelineConfig::meka_conveyor().max_range_m),
        base_from_camera: Some(PoseIn { translation_m: p.translation_m, rotation_xyzw: p.rotation_xyzw }),
    };
    write_json(&dir.join("calib.json"), &calib)?;
    let frames = labelled_frames(&spec, &sensor, &mut renderer, seed, args.frames, Some(&fit.a_from_b)).with_context(|| format!("{origin}: labelled frames"))?;
    let mut targets = 0;
    for (k, (f, labelled)) in frames.iter().enumerate() {
        let name = format!("frame_{k:03}");
        let fr = &labelled.frame;
        write_png16(&dir.join(format!("{name}_distance.png")), &fr.distance.map(|&d| quantize16(f64::from(d), calib.distance_per_lsb_m)))?;
        write_png16(&dir.join(format!("{name}_amplitude.png")), &fr.amplitude.map(|&a| quantize16(f64::from(a), calib.amplitude_per_lsb)))?;
        write_png8(&dir.join(format!("{name}_confidence.png")), &fr.confidence.map(|&c| (c * 255.0).round().clamp(0.0, 255.0) as u8))?;
        let ids = &labelled.labels.instance;
        if let Some(&big) = ids.as_slice().iter().find(|&&id| id > u32::from(u16::MAX)) {
            bail!("{name}: instance id {big} does not fit a 16-bit PNG");
        }
        write_png16(&dir.join(format!("{name}_instance.png")), &ids.map(|&id| id as u16))?;
        let instances: Vec<serde_json::Value> = labelled
            .labels
            .labels
            .iter()
            .map(|l| {
                let body = f.ground_truth.instances.iter().find(|b| b.id.0 == l.instance);
                let what = body.map(|b| match &b.class {
                    BodyClass::Part { kind } => kind.name().to_string(),
                    BodyClass::RobotLink { link, .. } => format!("robot link {link}"),
                    BodyClass::Fixture { fixture } => fixture.clone(),
                });
                let centre = body.and_then(|b| match b.class {
                    BodyClass::Part { kind } => {
                        let bb = kind.model().mesh.aabb();
                        let c = b.camera_from_body * Point3::new((bb.min[0] + bb.max[0]) / 2.0, (bb.min[1] + bb.max[1]) / 2.0, (bb.min[2] + bb.max[2]) / 2.0);
                        Some([c.x, c.y, c.z])
                    }
                    _ => None,
                });
                if l.label == RegionLabel::Target && body.is_some_and(|b| b.visible_pixels > 0) {
                    targets += 1;
                }
                serde_json::json!({
                    "id": l.instance,
                    "label": l.label,
                    "name": body.map(|b| b.name.clone()),
                    "what": what,
                    "visible_pixels": body.map(|b| b.visible_pixels),
                    "camera_from_body": body.map(|b| PoseJson::of(&b.camera_from_body)),
                    "centre_in_camera_m": centre,
                })
            })
            .collect();
        let belt = spec.conveyors.first().map(|c| {
            serde_json::json!({
                "name": c.name,
                "camera_from_belt": PoseJson::of(&(f.ground_truth.world_from_camera.inverse() * c.world_from_belt)),
                "length_m": c.length_m,
                "width_m": c.width_m,
            })
        });
        let labels = serde_json::json!({ "format": LABELS_FORMAT, "min_purity": labelled.labels.min_purity, "instances": instances, "body": labelled.body, "belt": belt });
        write_json(&dir.join(format!("{name}_labels.json")), &labels)?;
    }
    crate::outln!(
        "calib.json (ToF-to-robot from {views} views, RMS {:.2} mm) and {} labelled frames ({targets} views of targets) in {}",
        fit.rms_m * 1e3,
        frames.len(),
        dir.display()
    );
    crate::outln!("try: celltwin vision train-tof {0} --out {0}/mlp.json --seed {seed} && celltwin vision tof --distance {0}/frame_000_distance.png --amplitude {0}/frame_000_amplitude.png --confidence {0}/frame_000_confidence.png --calib {0}/calib.json --net {0}/mlp.json --out {0}/frame_000", dir.display());
    Ok(())
}

/// The parts of a labels file `train-tof` reads.
#[derive(Debug, Deserialize)]
struct LabelsIn {
    format: String,
    min_purity: f64,
    instances: Vec<InstanceIn>,
    #[serde(default)]
    body: Vec<BodySphere>,
}

#[derive(Debug, Deserialize)]
struct InstanceIn {
    id: u32,
    label: RegionLabel,
}

/// The labelled frames of a folder: the stems of its `*_labels.json` files, sorted.
fn labelled_stems(dir: &Path) -> Result<Vec<String>> {
    if !dir.is_dir() {
        bail!("{}: not a folder", dir.display());
    }
    let mut stems = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("{}: cannot list the folder", dir.display()))? {
        let path = entry.with_context(|| format!("{}: cannot list the folder", dir.display()))?.path();
        if let Some(stem) = path.file_name().and_then(|n| n.to_str()).and_then(|n| n.strip_suffix("_labels.json")) {
            stems.push(stem.to_string());
        }
    }
    stems.sort();
    if stems.is_empty() {
        bail!("{}: no labelled frames (NAME_labels.json beside NAME_distance.png, NAME_amplitude.png, NAME_instance.png)", dir.display());
    }
    Ok(stems)
}

/// Reads one labelled frame of `dir`.
fn read_labelled(dir: &Path, stem: &str, calib: &TofCalibFile) -> Result<LabelledFrame> {
    let file = |suffix: &str| dir.join(format!("{stem}_{suffix}"));
    let (distance, amplitude, confidence) = (file("distance.png"), file("amplitude.png"), file("confidence.png"));
    for p in [&distance, &amplitude] {
        if !p.is_file() {
            bail!("{}: no {} beside it", file("labels.json").display(), p.display());
        }
    }
    let files = FrameFiles { distance: &distance, amplitude: &amplitude, confidence: confidence.is_file().then_some(confidence.as_path()) };
    let frame = read_frame(&files, calib, None)?;
    let instance_path = file("instance.png");
    let instance: Image<u32> = match read_grey(&instance_path)? {
        Grey::Sixteen(i) => i.map(|&v| u32::from(v)),
        Grey::Eight(i) => i.map(|&v| u32::from(v)),
    };
    if !instance.same_size(&frame.distance) {
        bail!("{}: the instance image is {}x{} but the frame is {}x{}", instance_path.display(), instance.width(), instance.height(), frame.distance.width(), frame.distance.height());
    }
    let labels_path = file("labels.json");
    let labels: LabelsIn = read_json(&labels_path, "labels file")?;
    if labels.format != LABELS_FORMAT {
        bail!("{}: format {:?}, expected {LABELS_FORMAT:?}", labels_path.display(), labels.format);
    }
    if !(labels.min_purity.is_finite() && (0.0..=1.0).contains(&labels.min_purity)) {
        bail!("{}: min_purity = {}: expected a fraction in [0, 1]", labels_path.display(), labels.min_purity);
    }
    if let Some(k) = labels.body.iter().position(|b| !(b.centre.iter().all(|v| v.is_finite() && v.abs() <= 100.0) && (0.0..=1.0).contains(&b.radius_m))) {
        bail!("{}: body sphere {k}: centre {:?} m, radius {} m: expected a centre within 100 m of the camera and a radius from 0 to 1 m", labels_path.display(), labels.body[k].centre, labels.body[k].radius_m);
    }
    let body = labels.body;
    let labels = TrainingLabels { instance, labels: labels.instances.iter().map(|i| InstanceLabel { instance: i.id, label: i.label }).collect(), min_purity: labels.min_purity };
    Ok(LabelledFrame { frame, body, labels })
}

/// Runs `celltwin vision train-tof`.
pub fn train(args: &TrainTofArgs) -> Result<()> {
    let calib_path = args.calib.clone().unwrap_or_else(|| args.dir.join("calib.json"));
    if !calib_path.is_file() {
        bail!("{}: no calibration (calib.json); give one with --calib", calib_path.display());
    }
    let calib = read_calibration(&calib_path)?;
    let stems = labelled_stems(&args.dir)?;
    let frames = stems.iter().map(|s| read_labelled(&args.dir, s, &calib)).collect::<Result<Vec<_>>>()?;
    let pipeline = TofPipeline::new(&calib.camera, &calib.pipeline_config(), None).map_err(|e| anyhow!("{}: {e}", calib_path.display()))?;
    let t = train_classifier(&pipeline, &frames, &TrainConfig::paper(args.seed)).map_err(|e| {
        // The function names frames by index; name the files.
        let message = e.to_string();
        let named = stems.iter().enumerate().fold(message, |m, (k, s)| m.replace(&format!("frame {k}:"), &format!("{}:", args.dir.join(format!("{s}_labels.json")).display())));
        anyhow!("{}: {named}", args.dir.display())
    })?;
    write(&args.out, (t.classifier.to_json() + "\n").as_bytes())?;
    crate::outln!(
        "trained the target classifier on {} target and {} other regions from {} frames (MSE {:.3} after {} epochs{}) -> {}",
        t.samples[0],
        t.samples[1],
        frames.len(),
        t.report.mse,
        t.report.epochs,
        if t.report.converged { ", converged" } else { "" },
        args.out.display()
    );
    Ok(())
}
