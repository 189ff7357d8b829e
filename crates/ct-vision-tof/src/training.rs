//! Labelled feature vectors for training the target classifier from exported frames.
//!
//! The exporter (the twin, or a person labelling a real camera's frames) supplies, beside each
//! frame, an instance image (an id per pixel, `0` for none) and the label of each instance id.
//! [`training_samples`] runs the depth stage and the region growing exactly as
//! [`crate::TofPipeline::perceive_excluding`] does (on every frame, whether or not RANSAC finds
//! the cylinder; with the robot's own body removed as the cell removes it, when the frame comes
//! with the body's spheres), gives each region the label of the instance most of its pixels belong to (if at
//! least `min_purity` of them do and the instance is labelled), and returns its features.
//! [`train_classifier`] is the one path from labelled frames to a trained
//! [`TargetClassifier`]: the Meka cell's preparation calls it on frames in memory, `celltwin
//! vision train-tof` on frames read from files. Labels are used here only, never inside
//! perception.

use ct_types::Image;
use serde::{Deserialize, Serialize};

use crate::classifier::{LabelledFeatures, TargetClassifier};
use crate::error::{Result, TofVisionError};
use crate::frame::TofFrame;
use crate::mlp::{TrainConfig, TrainReport};
use crate::pipeline::TofPipeline;
use crate::self_filter::BodySphere;

/// What a labelled instance is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegionLabel {
    /// The target cylinder.
    Target,
    /// The hand, the arm, a look-alike.
    NonTarget,
}

/// The label of one instance id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceLabel {
    /// Id in the instance image.
    pub instance: u32,
    /// Its label.
    pub label: RegionLabel,
}

/// The labels of one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingLabels {
    /// Instance id per pixel (`0` = none), the frame's size.
    pub instance: Image<u32>,
    /// Labels of the instances to learn from (others are ignored: belt, floor).
    pub labels: Vec<InstanceLabel>,
    /// Least fraction of a region's pixels that must belong to its majority instance.
    pub min_purity: f64,
}

/// One region's features with the instance it was labelled from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingSample {
    /// Features and label.
    pub sample: LabelledFeatures,
    /// The majority instance.
    pub instance: u32,
    /// Its share of the region's pixels.
    pub purity: f64,
}

/// The labelled regions of `frame`, the robot's own `body` (camera frame, where the robot
/// puts it: joint readings and the estimated camera pose; empty for none) removed first (see
/// the module docs).
pub fn training_samples(
    pipeline: &TofPipeline,
    frame: &TofFrame,
    body: &[BodySphere],
    labels: &TrainingLabels,
) -> Result<Vec<TrainingSample>> {
    let depth = pipeline.depth_stage_excluding(frame, body)?;
    if !labels.instance.same_size(&frame.distance) {
        return Err(TofVisionError::Training(format!(
            "the instance image is {}x{} but the frame is {}x{}",
            labels.instance.width(),
            labels.instance.height(),
            frame.distance.width(),
            frame.distance.height()
        )));
    }
    if !(labels.min_purity.is_finite() && (0.0..=1.0).contains(&labels.min_purity)) {
        return Err(TofVisionError::Training(format!(
            "min_purity = {} (expected a fraction in [0, 1])",
            labels.min_purity
        )));
    }
    let (_, regions, features) = pipeline.regions(frame, &depth);
    let ids = labels.instance.as_slice();
    let mut out = Vec::new();
    for (r, f) in regions.iter().zip(features) {
        // Majority instance (ties to the smaller id), ignoring 0.
        let mut counts: Vec<(u32, usize)> = Vec::new();
        for &p in &r.pixels {
            let id = ids[p as usize];
            if id == 0 {
                continue;
            }
            match counts.binary_search_by_key(&id, |c| c.0) {
                Ok(k) => counts[k].1 += 1,
                Err(k) => counts.insert(k, (id, 1)),
            }
        }
        let Some(&(id, n)) = counts
            .iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        else {
            continue;
        };
        let purity = n as f64 / r.pixels.len() as f64;
        if purity < labels.min_purity {
            continue;
        }
        let Some(label) = labels.labels.iter().find(|l| l.instance == id) else {
            continue;
        };
        out.push(TrainingSample {
            sample: LabelledFeatures {
                features: f,
                target: label.label == RegionLabel::Target,
            },
            instance: id,
            purity,
        });
    }
    Ok(out)
}

/// One labelled frame: what the camera measured and what its pixels show.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledFrame {
    /// The frame.
    pub frame: TofFrame,
    /// The robot's own body when it was taken, as perception is told it per frame (see
    /// [`crate::self_filter`]); empty when not known.
    pub body: Vec<BodySphere>,
    /// Its labels.
    pub labels: TrainingLabels,
}

/// A classifier trained from labelled frames, and how the training went.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassifierTraining {
    /// The classifier.
    pub classifier: TargetClassifier,
    /// Epochs and final error.
    pub report: TrainReport,
    /// Region samples learned from: `[targets, non-targets]`.
    pub samples: [usize; 2],
}

/// Trains the target classifier on the labelled regions of `frames` ([`training_samples`],
/// frame by frame in the order given; a frame with the robot's body twice, with the body
/// removed and whole), with the features `pipeline` computes. Errors name the
/// frame by its index.
pub fn train_classifier(
    pipeline: &TofPipeline,
    frames: &[LabelledFrame],
    cfg: &TrainConfig,
) -> Result<ClassifierTraining> {
    let mut samples = Vec::new();
    for (k, f) in frames.iter().enumerate() {
        // With the body known, the frame is learnt from twice: as the loop sees it (the body
        // removed) and whole, so that the network also learns the arm's own regions as
        // non-targets, for perception without the self-filter (the paper's, Fig. 3).
        let bodies: &[&[BodySphere]] = if f.body.is_empty() {
            &[&[]]
        } else {
            &[&f.body, &[]]
        };
        for body in bodies {
            let s = training_samples(pipeline, &f.frame, body, &f.labels)
                .map_err(|e| TofVisionError::Training(format!("frame {k}: {e}")))?;
            samples.extend(s.into_iter().map(|s| s.sample));
        }
    }
    let targets = samples.iter().filter(|s| s.target).count();
    let (classifier, report) = TargetClassifier::train(&samples, pipeline.feature_config(), cfg)?;
    Ok(ClassifierTraining {
        classifier,
        report,
        samples: [targets, samples.len() - targets],
    })
}
