//! `celltwin vision train` and `classify`: Fuzzy ARTMAP networks (or the factored
//! classifier) on the KR16 descriptors of labelled pairs, and the `net.json` file that holds
//! them (its format is described in `kr16`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use ct_episode::kr16::cell::attribute_values;
use ct_types::PartKind;
use ct_vision::artmap::FuzzyArtmapConfig;
use ct_vision::descriptor::{FeatureSet, Kr16Descriptor};
use ct_vision::factored::FactoredClassifier;
use ct_vision::voting::VotingArtmap;
use serde::{Deserialize, Serialize};

use super::kr16::{RangeArgs, Settings, largest, observe};
use super::load;

/// Format tag of the model file.
const MODEL_FORMAT: &str = "celltwin-kr16-classifier/2";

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



pub(super) fn train(args: &TrainArgs) -> Result<()> {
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
    crate::outln!(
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

pub(super) fn classify(args: &ClassifyArgs) -> Result<()> {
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
        crate::outln!(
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
            crate::outln!(
                "{:<60} {:<20} {:>6}  {verdict}",
                c.left.display(),
                predicted,
                confidence
            );
        }
        if !labelled.is_empty() {
            crate::outln!(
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
