//! `celltwin vision describe | train | classify | light | export`: the KR16 recognition stack
//! on rectified stereo pairs, real or exported from the twin (the classifier commands are in
//! `kr16_net`).
//!
//! - `describe --left L.png --right R.png --calib rig.json [--light light.json] [--all]`:
//!   the descriptor (BOF 180, SFS 175, Depth 176 values) of the largest object, as JSON.
//! - `train DIR --out net.json [--features bof+sfs+depth | --factored]`: a Fuzzy ARTMAP
//!   network from a folder of labelled pairs, or the factored classifier (one network
//!   learns the section from the BOF, one the top from the depth histogram; the class
//!   folders must be named after KR16 workpieces).
//! - `classify DIR --net net.json` or `classify --left L.png --right R.png --calib rig.json
//!   --net net.json`: the class of the largest object of each pair (and the accuracy when
//!   the folder is labelled).
//! - `light --image sphere.png`: the light calibration from an image of a matte sphere.
//! - `export DIR [WORLD]`: a folder of labelled pairs rendered by the twin (the
//!   recognition experiment's training views and some of its test views), to try the
//!   commands above end to end.
//!
//! # Files
//! - `rig.json`: the calibration of the **rectified** pair, the serde form of
//!   `ct_types::StereoCalibration` — `{"intrinsics": {"width": 640, "height": 480, "fx":
//!   513.5, "fy": 513.5, "cx": 319.5, "cy": 239.5, "distortion": {"k1": 0, "k2": 0, "p1": 0,
//!   "p2": 0, "k3": 0}}, "baseline_m": 0.12}` (pixels, metres; OpenCV conventions, pixel
//!   centres at integers; the left camera is the reference and the right one sits
//!   `baseline_m` along its +x). Non-zero distortion is refused: it means the images are not
//!   rectified.
//! - `light.json`: the serde form of `ct_vision::sfs::LightCalibration` —
//!   `{"direction_in_camera": [x, y, z], "albedo_grey": null, "ambient_grey": 20.0}`
//!   (unit vector toward the light in the left camera's frame, z < 0).
//! - Images: 8-bit grey PNGs (16-bit grey keeps its high byte; RGB only if every pixel is
//!   grey), `<name>_left.png` and `<name>_right.png`, both of the calibration's size, rows
//!   aligned (a pair whose matches lie on other rows is refused).
//! - A labelled folder: `DIR/rig.json`, optionally `DIR/light.json`, and
//!   `DIR/<class>/<name>_left.png` + `DIR/<class>/<name>_right.png`; the class is the
//!   subfolder's name.
//! - `net.json`: `{"format": "celltwin-kr16-classifier/2", "classes": [...], "features":
//!   {"bof", "sfs", "depth"}, "settings": {"pair_config": {...}, "threshold": {...}}, "net":
//!   <voting Fuzzy ARTMAP>}` (or `"factored": <factored classifier>`) — the networks with the recognition settings it was trained with, which
//!   `classify` uses again.
//!
//! Recognition settings default to the recognition experiment's: stereo search over
//! 0.40–1.2 m, and the left image binarised per image at the table's median grey plus twice
//! its spread (`--otsu` for Otsu's level).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use ct_episode::kr16::experiment::settings::ThresholdRule;
use ct_episode::kr16::experiment::{ExperimentConfig, export_views};
use ct_types::StereoCalibration;
use ct_vision::descriptor::{Kr16Descriptor, Observation, PairConfig, describe_pair};
use ct_vision::sfs::LightCalibration;
use serde::{Deserialize, Serialize};

use super::load;

/// Recognition settings shared by the commands that match pairs (the recognition
/// experiment's defaults).
#[derive(Debug, Args)]
pub struct RangeArgs {
    /// Nearest depth of the stereo search, metres.
    #[arg(long, default_value_t = 0.40)]
    pub near_m: f64,
    /// Farthest depth of the stereo search, metres.
    #[arg(long, default_value_t = 1.2)]
    pub far_m: f64,
    /// Binarise with Otsu's level instead of the level above the table.
    #[arg(long)]
    pub otsu: bool,
    /// The level above the table: median + SPREAD x (99th percentile - median) of the image.
    #[arg(long, default_value_t = 2.0, conflicts_with = "otsu")]
    pub spread: f64,
    /// Segment by the grey level alone, without the pixels that rise above the table.
    #[arg(long)]
    pub grey_only: bool,
}

impl RangeArgs {
    pub(super) fn settings(&self, cal: &StereoCalibration) -> Result<Settings> {
        if !(self.near_m.is_finite()
            && self.far_m.is_finite()
            && 0.0 < self.near_m
            && self.near_m < self.far_m)
        {
            bail!(
                "--near-m {} --far-m {}: not a depth range",
                self.near_m,
                self.far_m
            );
        }
        if !(self.spread.is_finite() && self.spread > 0.0) {
            bail!("--spread {}: must be a positive number", self.spread);
        }
        let threshold = if self.otsu {
            ThresholdRule::Otsu
        } else {
            ThresholdRule::AboveBackground {
                spread: self.spread,
            }
        };
        let mut experiment = ExperimentConfig {
            near_m: self.near_m,
            far_m: self.far_m,
            ..ExperimentConfig::paper(0)
        };
        if self.grey_only {
            experiment.support = None;
        }
        Ok(Settings {
            pair_config: experiment.pair_config(cal),
            threshold,
        })
    }
}

/// How pairs are recognised: the pair configuration and the per-image binarisation rule.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(super) struct Settings {
    pub(super) pair_config: PairConfig,
    pub(super) threshold: ThresholdRule,
}

/// Arguments of `celltwin vision describe`.
#[derive(Debug, Args)]
pub struct DescribeArgs {
    /// Left (reference) image of the rectified pair.
    #[arg(long)]
    pub left: PathBuf,
    /// Right image.
    #[arg(long)]
    pub right: PathBuf,
    /// The rectified pair's calibration (StereoCalibration JSON).
    #[arg(long)]
    pub calib: PathBuf,
    /// Light calibration (LightCalibration JSON; default: a light along the view).
    #[arg(long)]
    pub light: Option<PathBuf>,
    /// Every object, not only the largest.
    #[arg(long)]
    pub all: bool,
    #[command(flatten)]
    pub range: RangeArgs,
}


/// Arguments of `celltwin vision light`.
#[derive(Debug, Args)]
pub struct LightArgs {
    /// Grey image of one matte white sphere on a darker background.
    #[arg(long)]
    pub image: PathBuf,
    /// Also write the calibration here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `celltwin vision export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml).
    pub world: Option<PathBuf>,
    /// Output folder (train/, test/, rig.json, light.json, calibration_sphere_left.png).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed (default: the world's own seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Test pairs to write (from the experiment's base set).
    #[arg(long, default_value_t = 24)]
    pub test_views: usize,
    /// Worker threads.
    #[arg(long)]
    pub threads: Option<usize>,
}


/// The largest object of a pair (each labelled pair shows one part) and its descriptor.
pub(super) fn largest(observations: &[Observation], file: &Path) -> Result<(Observation, Kr16Descriptor)> {
    let obs = observations
        .iter()
        .max_by_key(|o| o.blob.area_px)
        .ok_or_else(|| anyhow!("{}: no object segmented", file.display()))?;
    let d = obs.descriptor.clone().map_err(|e| {
        anyhow!(
            "{}: the largest object has no descriptor: {e}",
            file.display()
        )
    })?;
    Ok((obs.clone(), d))
}

/// Reads, checks and describes one pair.
pub(super) fn observe(
    left: &Path,
    right: &Path,
    cal: &StereoCalibration,
    light: &LightCalibration,
    settings: &Settings,
) -> Result<Vec<Observation>> {
    let (l, r) = load::pair(left, right, cal, &settings.pair_config.stereo)?;
    let config = PairConfig {
        segment: settings
            .threshold
            .segment_config(&l, &settings.pair_config.segment),
        ..settings.pair_config
    };
    let (_, observations) = describe_pair(&l, &r, cal, light, &config)
        .map_err(|e| anyhow!("{}: {e}", left.display()))?;
    Ok(observations)
}

fn object_json(o: &Observation) -> serde_json::Value {
    serde_json::json!({
        "index": o.blob.index,
        "area_px": o.blob.area_px,
        "perimeter_px": o.blob.perimeter_px,
        "centroid_px": o.blob.centroid_px,
        "bbox": o.blob.bbox,
        "descriptor": match &o.descriptor { Ok(d) => serde_json::to_value(d).unwrap_or_default(), Err(_) => serde_json::Value::Null },
        "descriptor_error": o.descriptor.as_ref().err().map(|e| e.to_string()),
        "depth": o.depth,
    })
}

pub(super) fn describe(args: &DescribeArgs) -> Result<()> {
    let cal = load::calibration(&args.calib)?;
    let light = load::light_or_default(args.light.as_deref(), None)?;
    let config = args.range.settings(&cal)?;
    let observations = observe(&args.left, &args.right, &cal, &light, &config)?;
    let value = if args.all {
        serde_json::json!({ "left": args.left, "right": args.right, "objects": observations.iter().map(object_json).collect::<Vec<_>>() })
    } else {
        let (obs, _) = largest(&observations, &args.left)?;
        let mut v = object_json(&obs);
        if let serde_json::Value::Object(m) = &mut v {
            m.insert("left".into(), serde_json::json!(args.left));
            m.insert("right".into(), serde_json::json!(args.right));
            m.insert("objects_seen".into(), serde_json::json!(observations.len()));
        }
        v
    };
    crate::outln!("{}", serde_json::to_string_pretty(&value)?);
    Ok(())
}


pub(super) fn light(args: &LightArgs) -> Result<()> {
    let image = load::grey_png(&args.image)?;
    let light = ct_vision::light::estimate_from_sphere(
        &image,
        &ct_vision::segment::SegmentConfig::default(),
    )
    .map_err(|e| anyhow!("{}: {e}", args.image.display()))?;
    let json = serde_json::to_string_pretty(&light)? + "\n";
    crate::out!("{json}");
    if let Some(out) = &args.out {
        std::fs::write(out, &json).with_context(|| format!("{}: cannot write", out.display()))?;
    }
    Ok(())
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("{}: cannot create the folder", parent.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}

fn png(path: &Path, image: &ct_types::GrayImage) -> Result<()> {
    let bytes = ct_render::export::png8(&path.display().to_string(), image)?;
    write(path, &bytes)
}

pub(super) fn export(args: &ExportArgs) -> Result<()> {
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    let seed = args.seed.unwrap_or(spec.seed);
    let threads = crate::input::threads(args.threads)?;
    let dir = crate::input::output_dir(&args.out)?;
    eprintln!(
        "celltwin: {origin}: rendering the experiment's training views and {} test views",
        args.test_views
    );
    let views = export_views(
        &spec,
        &ExperimentConfig::paper(seed),
        args.test_views,
        threads,
    )
    .with_context(|| format!("{origin}: cannot render the views"))?;
    let rig = serde_json::to_string_pretty(&views.calibration)? + "\n";
    let light = serde_json::to_string_pretty(&views.light)? + "\n";
    for sub in [dir.clone(), dir.join("train"), dir.join("test")] {
        write(&sub.join("rig.json"), rig.as_bytes())?;
        write(&sub.join("light.json"), light.as_bytes())?;
    }
    png(&dir.join("calibration_sphere_left.png"), &views.sphere_left)?;
    for (sub, set) in [("train", &views.training), ("test", &views.test)] {
        for v in set {
            let base = dir.join(sub).join(v.kind.name());
            png(&base.join(format!("{}_left.png", v.name)), &v.pair.left)?;
            png(&base.join(format!("{}_right.png", v.name)), &v.pair.right)?;
        }
    }
    crate::outln!(
        "{} training and {} test pairs, rig.json, light.json and calibration_sphere_left.png in {}",
        views.training.len(),
        views.test.len(),
        dir.display()
    );
    crate::outln!(
        "try: celltwin vision train {0}/train --out {0}/net.json && celltwin vision classify {0}/test --net {0}/net.json",
        dir.display()
    );
    Ok(())
}
