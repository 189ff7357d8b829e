//! `celltwin vision ...`: the KR16 recognition stack on image files, real or exported from
//! the twin.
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

mod load;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::{Args, Subcommand};
use ct_episode::kr16::experiment::settings::ThresholdRule;
use ct_episode::kr16::cell::attribute_values;
use ct_episode::kr16::experiment::{ExperimentConfig, export_views};
use ct_types::{PartKind, StereoCalibration};
use ct_vision::artmap::FuzzyArtmapConfig;
use ct_vision::descriptor::{FeatureSet, Kr16Descriptor, Observation, PairConfig, describe_pair};
use ct_vision::factored::FactoredClassifier;
use ct_vision::sfs::LightCalibration;
use ct_vision::voting::VotingArtmap;
use serde::{Deserialize, Serialize};

/// Format tag of the model file.
const MODEL_FORMAT: &str = "celltwin-kr16-classifier/2";

/// Arguments of `celltwin vision`.
#[derive(Debug, Args)]
pub struct VisionArgs {
    #[command(subcommand)]
    pub which: Vision,
}

/// The vision commands.
#[derive(Debug, Subcommand)]
pub enum Vision {
    /// Print the descriptor of the largest object of a rectified stereo pair as JSON.
    Describe(DescribeArgs),
    /// Train a Fuzzy ARTMAP network on a folder of labelled pairs (DIR/<class>/<name>_left.png + _right.png, DIR/rig.json).
    Train(TrainArgs),
    /// Classify the largest object of a pair, or of every pair of a folder.
    Classify(ClassifyArgs),
    /// Measure the light direction from an image of a matte sphere (for shape from shading).
    Light(LightArgs),
    /// Write labelled pairs rendered by the twin (the recognition experiment's views).
    Export(ExportArgs),
}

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
    fn settings(&self, cal: &StereoCalibration) -> Result<Settings> {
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
struct Settings {
    pair_config: PairConfig,
    threshold: ThresholdRule,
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

/// Arguments of `celltwin vision train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Folder of labelled pairs.
    pub dir: PathBuf,
    /// Where to write the network.
    #[arg(long)]
    pub out: PathBuf,
    /// Descriptor parts: bof, sfs, depth joined by '+', or all.
    #[arg(long, default_value = "all")]
    pub features: String,
    /// Train the factored classifier instead (section by BOF, top by depth; class folders
    /// named after KR16 workpieces).
    #[arg(long, conflicts_with = "features")]
    pub factored: bool,
    /// Networks trained on shuffled orders of the pairs, voting (1 = the paper's single
    /// network).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u16).range(1..=100))]
    pub voters: u16,
    /// Seed of the shuffled orders.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Calibration (default: DIR/rig.json).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Light calibration (default: DIR/light.json if present, else a light along the view).
    #[arg(long)]
    pub light: Option<PathBuf>,
    #[command(flatten)]
    pub range: RangeArgs,
}

/// Arguments of `celltwin vision classify`.
#[derive(Debug, Args)]
pub struct ClassifyArgs {
    /// Folder of pairs (labelled or not); or give --left and --right.
    #[arg(conflicts_with_all = ["left", "right"], required_unless_present = "left")]
    pub dir: Option<PathBuf>,
    /// Left image of one pair.
    #[arg(long, requires = "right")]
    pub left: Option<PathBuf>,
    /// Right image of one pair.
    #[arg(long, requires = "left")]
    pub right: Option<PathBuf>,
    /// The network (from `celltwin vision train`).
    #[arg(long)]
    pub net: PathBuf,
    /// Calibration (default: DIR/rig.json; required with --left/--right).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Light calibration (default: DIR/light.json if present, else a light along the view).
    #[arg(long)]
    pub light: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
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
    /// Output folder (train/, test/, rig.json, light.json, calibration_sphere_left.png).
    pub dir: PathBuf,
    /// World file (default: the embedded worlds/kr16_stereo.toml).
    pub world: Option<PathBuf>,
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

/// Runs `celltwin vision ...`.
pub fn run(args: &VisionArgs) -> Result<()> {
    match &args.which {
        Vision::Describe(a) => describe(a),
        Vision::Train(a) => train(a),
        Vision::Classify(a) => classify(a),
        Vision::Light(a) => light(a),
        Vision::Export(a) => export(a),
    }
}

/// The model file: either one network on `features`, or a factored classifier.
#[derive(Debug, Serialize, Deserialize)]
struct Model {
    format: String,
    classes: Vec<String>,
    features: FeatureSet,
    settings: Settings,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    net: Option<VotingArtmap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    factored: Option<FactoredClassifier>,
}

/// What a model file classifies with.
enum Classifier {
    /// Fuzzy ARTMAP on the model's feature set (the paper's), voting over orderings.
    Net(VotingArtmap),
    /// The section from the BOF, the top from the depth histogram.
    Factored(FactoredClassifier),
}

impl Classifier {
    /// The class of `d` and, for a single network, the winner's match.
    fn predict(
        &self,
        d: &Kr16Descriptor,
        features: FeatureSet,
    ) -> Result<Option<(usize, Option<f32>)>> {
        Ok(match self {
            Classifier::Net(net) => net
                .predict(&d.vector(features))?
                .map(|v| (v.class, Some(v.confidence))),
            Classifier::Factored(f) => f.predict(d)?.map(|(c, m)| (c, Some(m))),
        })
    }
}

/// Each class's section and top, from its folder name (a catalog part name).
fn class_attributes(classes: &[String], dir: &Path) -> Result<Vec<Vec<usize>>> {
    let attrs = classes
        .iter()
        .map(|c| {
            c.parse::<PartKind>().ok().and_then(PartKind::section_and_top).ok_or_else(|| {
                anyhow!("{}: --factored needs class folders named after KR16 workpieces (rounded_square, pyramidal_star, ...), found {c:?}", dir.display())
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(attribute_values(&attrs))
}

/// `bof`, `sfs`, `depth` joined by `+` (any case), or `all`.
fn parse_features(s: &str) -> Result<FeatureSet> {
    if s.eq_ignore_ascii_case("all") {
        return Ok(FeatureSet::ALL);
    }
    let mut f = FeatureSet {
        bof: false,
        sfs: false,
        depth: false,
    };
    for part in s.split('+') {
        match part.trim().to_ascii_lowercase().as_str() {
            "bof" => f.bof = true,
            "sfs" => f.sfs = true,
            "depth" => f.depth = true,
            other => bail!(
                "--features {s}: unknown part {other:?} (expected bof, sfs, depth joined by '+', or all)"
            ),
        }
    }
    Ok(f)
}

/// The largest object of a pair (each labelled pair shows one part) and its descriptor.
fn largest(observations: &[Observation], file: &Path) -> Result<(Observation, Kr16Descriptor)> {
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
fn observe(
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

fn describe(args: &DescribeArgs) -> Result<()> {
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
    println!("{}", serde_json::to_string_pretty(&value)?);
    Ok(())
}

fn train(args: &TrainArgs) -> Result<()> {
    let features = parse_features(&args.features)?;
    let cal = load::calibration_in(args.calib.as_deref(), &args.dir)?;
    let light = load::light_or_default(args.light.as_deref(), Some(&args.dir))?;
    let config = args.range.settings(&cal)?;
    let pairs = load::folder(&args.dir)?;
    if let Some(p) = pairs.iter().find(|p| p.class.is_none()) {
        bail!(
            "{}: training needs labelled pairs in class subfolders (DIR/<class>/<name>_left.png), found {} directly in the folder",
            args.dir.display(),
            p.left.display()
        );
    }
    let mut classes: Vec<String> = pairs.iter().filter_map(|p| p.class.clone()).collect();
    classes.dedup();
    let mut samples: Vec<(Kr16Descriptor, usize)> = Vec::new();
    let mut skipped = 0;
    for p in &pairs {
        let class = classes
            .iter()
            .position(|c| Some(c) == p.class.as_ref())
            .unwrap_or(0);
        match observe(&p.left, &p.right, &cal, &light, &config).and_then(|o| largest(&o, &p.left)) {
            Ok((_, d)) => samples.push((d, class)),
            Err(e) => {
                skipped += 1;
                eprintln!("celltwin: {e:#}; skipped");
            }
        }
    }
    for (k, c) in classes.iter().enumerate() {
        if !samples.iter().any(|s| s.1 == k) {
            bail!("{}: no usable pair of class {c:?}", args.dir.display());
        }
    }
    let (model, what, categories) = if args.factored {
        let values = class_attributes(&classes, &args.dir)?;
        let refs: Vec<(&Kr16Descriptor, usize)> = samples.iter().map(|(d, c)| (d, *c)).collect();
        let f = FactoredClassifier::train(
            FuzzyArtmapConfig::paper(),
            &[FeatureSet::BOF, FeatureSet::DEPTH],
            &values,
            &refs,
            usize::from(args.voters),
            args.seed,
        )?;
        let features = FeatureSet::BOF | FeatureSet::DEPTH;
        let categories = format!("{:?} categories", f.categories());
        let model = Model {
            format: MODEL_FORMAT.into(),
            classes: classes.clone(),
            features,
            settings: config,
            net: None,
            factored: Some(f),
        };
        (
            model,
            "the factored classifier (section by BOF, top by Depth)".to_string(),
            categories,
        )
    } else {
        let net = VotingArtmap::train(
            FuzzyArtmapConfig::paper(),
            features.len(),
            &samples
                .iter()
                .map(|(d, c)| (d.vector(features), *c))
                .collect::<Vec<_>>(),
            usize::from(args.voters),
            args.seed,
        )?;
        let categories = format!("{:?} categories", net.categories());
        let model = Model {
            format: MODEL_FORMAT.into(),
            classes: classes.clone(),
            features,
            settings: config,
            net: Some(net),
            factored: None,
        };
        (model, features.name(), categories)
    };
    std::fs::write(&args.out, serde_json::to_string(&model)? + "\n")
        .with_context(|| format!("{}: cannot write", args.out.display()))?;
    println!(
        "trained {what} on {} pairs of {} classes ({skipped} skipped): {categories} -> {}",
        samples.len(),
        classes.len(),
        args.out.display()
    );
    Ok(())
}

fn read_model(path: &Path) -> Result<(Model, Classifier)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the network", path.display()))?;
    let mut model: Model = serde_json::from_str(&text)
        .map_err(|e| anyhow!("{}: not a celltwin classifier file: {e}", path.display()))?;
    if model.format != MODEL_FORMAT {
        bail!(
            "{}: format {:?}, expected {MODEL_FORMAT:?}",
            path.display(),
            model.format
        );
    }
    let classifier = match (model.net.take(), model.factored.take()) {
        (Some(net), None) => {
            net.validate().map_err(|e| anyhow!("{}: {e}", path.display()))?;
            if net.input_len() != model.features.len() {
                bail!(
                    "{}: the network takes {} values but {} has {}",
                    path.display(),
                    net.input_len(),
                    model.features.name(),
                    model.features.len()
                );
            }
            if let Some(c) = net.category_classes().find(|c| *c >= model.classes.len()) {
                bail!(
                    "{}: a category predicts class {c}, but only {} classes are named",
                    path.display(),
                    model.classes.len()
                );
            }
            Classifier::Net(net)
        }
        (None, Some(f)) => {
            f.validate().map_err(|e| anyhow!("{}: {e}", path.display()))?;
            if f.classes() != model.classes.len() {
                bail!(
                    "{}: the factored classifier knows {} classes, but {} are named",
                    path.display(),
                    f.classes(),
                    model.classes.len()
                );
            }
            Classifier::Factored(f)
        }
        _ => bail!(
            "{}: expected exactly one of \"net\" and \"factored\"",
            path.display()
        ),
    };
    Ok((model, classifier))
}

/// One classified pair.
#[derive(Debug, Serialize)]
struct Classified {
    left: PathBuf,
    truth: Option<String>,
    predicted: Option<String>,
    confidence: Option<f32>,
    error: Option<String>,
}

fn classify(args: &ClassifyArgs) -> Result<()> {
    let (model, net) = read_model(&args.net)?;
    let (pairs, cal, light) = match (&args.dir, &args.left, &args.right) {
        (Some(dir), _, _) => (
            load::folder(dir)?,
            load::calibration_in(args.calib.as_deref(), dir)?,
            load::light_or_default(args.light.as_deref(), Some(dir))?,
        ),
        (None, Some(l), Some(r)) => {
            let calib = args
                .calib
                .as_deref()
                .ok_or_else(|| anyhow!("--calib is needed with --left/--right"))?;
            let pair = load::PairFiles {
                stem: String::new(),
                class: None,
                left: l.clone(),
                right: r.clone(),
            };
            (
                vec![pair],
                load::calibration(calib)?,
                load::light_or_default(args.light.as_deref(), None)?,
            )
        }
        _ => bail!("give a folder, or --left and --right"),
    };
    let mut out = Vec::new();
    for p in &pairs {
        let result = observe(&p.left, &p.right, &cal, &light, &model.settings)
            .and_then(|o| largest(&o, &p.left))
            .and_then(|(_, d)| net.predict(&d, model.features));
        out.push(match result {
            Ok(pred) => Classified {
                left: p.left.clone(),
                truth: p.class.clone(),
                predicted: pred.and_then(|p| model.classes.get(p.0).cloned()),
                confidence: pred.and_then(|p| p.1),
                error: None,
            },
            Err(e) => Classified {
                left: p.left.clone(),
                truth: p.class.clone(),
                predicted: None,
                confidence: None,
                error: Some(format!("{e:#}")),
            },
        });
    }
    let labelled: Vec<&Classified> = out.iter().filter(|c| c.truth.is_some()).collect();
    let correct = labelled
        .iter()
        .filter(|c| c.predicted.is_some() && c.predicted == c.truth)
        .count();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "features": model.features.name(), "pairs": out, "labelled": labelled.len(), "correct": correct })
            )?
        );
    } else {
        for c in &out {
            let predicted = c.predicted.as_deref().unwrap_or("-");
            let confidence = c
                .confidence
                .map(|x| format!("{x:.3}"))
                .unwrap_or_else(|| "-".into());
            let verdict = match (&c.truth, &c.error) {
                (_, Some(e)) => format!("error: {e}"),
                (Some(t), None) if c.predicted.as_ref() == Some(t) => format!("ok ({t})"),
                (Some(t), None) => format!("WRONG (is {t})"),
                (None, None) => String::new(),
            };
            println!(
                "{:<60} {:<20} {:>6}  {verdict}",
                c.left.display(),
                predicted,
                confidence
            );
        }
        if !labelled.is_empty() {
            println!(
                "{correct}/{} correct ({:.1} %) with {}",
                labelled.len(),
                100.0 * correct as f64 / labelled.len() as f64,
                model.features.name()
            );
        }
    }
    let errors: Vec<&Classified> = out.iter().filter(|c| c.error.is_some()).collect();
    if !errors.is_empty() {
        for c in &errors {
            eprintln!("celltwin: {}", c.error.as_deref().unwrap_or_default());
        }
        bail!(
            "{} of {} pairs could not be classified",
            errors.len(),
            out.len()
        );
    }
    Ok(())
}

fn light(args: &LightArgs) -> Result<()> {
    let image = load::grey_png(&args.image)?;
    let light = ct_vision::light::estimate_from_sphere(
        &image,
        &ct_vision::segment::SegmentConfig::default(),
    )
    .map_err(|e| anyhow!("{}: {e}", args.image.display()))?;
    let json = serde_json::to_string_pretty(&light)? + "\n";
    print!("{json}");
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

fn export(args: &ExportArgs) -> Result<()> {
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    let seed = args.seed.unwrap_or(spec.seed);
    let threads = args
        .threads
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1);
    let dir = crate::input::output_dir(&args.dir)?;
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
    println!(
        "{} training and {} test pairs, rig.json, light.json and calibration_sphere_left.png in {}",
        views.training.len(),
        views.test.len(),
        dir.display()
    );
    println!(
        "try: celltwin vision train {0}/train --out {0}/net.json && celltwin vision classify {0}/test --net {0}/net.json",
        dir.display()
    );
    Ok(())
}
