//! The trained target classifier: the feature settings it was trained with, the normaliser
//! and the network, saved and loaded as JSON.

use serde::{Deserialize, Serialize};

use crate::error::{Result, TofVisionError, check_range};
use crate::features::FeatureConfig;
use crate::mlp::{Mlp, Normaliser, TrainConfig, TrainReport};

/// One labelled feature vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelledFeatures {
    /// The raw (unnormalised) features: size, entropy, minimum radii.
    pub features: Vec<f64>,
    /// Whether the region is the target.
    pub target: bool,
}

/// Format version of [`TargetClassifier`] files.
pub const CLASSIFIER_VERSION: u32 = 1;

/// Target vs non-target, from region features (paper §3.2.2).
///
/// **Invariant** (checked by [`TargetClassifier::validate`], and so by
/// [`TargetClassifier::from_json`]): the normaliser and the network both have
/// `features.len()` inputs, and everything is finite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetClassifier {
    /// File format version ([`CLASSIFIER_VERSION`]).
    pub version: u32,
    /// How the features were computed; perception must compute them the same way.
    pub features: FeatureConfig,
    /// Normalisation learned from the training set.
    pub normaliser: Normaliser,
    /// The network.
    pub mlp: Mlp,
    /// Output above which a region is the target.
    pub threshold: f64,
}

impl TargetClassifier {
    /// Learns the normaliser from `samples` and trains a new network on them, the rarer
    /// class repeated to balance the classes.
    pub fn train(
        samples: &[LabelledFeatures],
        features: FeatureConfig,
        cfg: &TrainConfig,
    ) -> Result<(Self, TrainReport)> {
        features.validate()?;
        if samples.is_empty() {
            return Err(TofVisionError::Training("no samples".into()));
        }
        let targets = samples.iter().filter(|s| s.target).count();
        if targets == 0 || targets == samples.len() {
            return Err(TofVisionError::Training(format!(
                "{targets} target samples among {}: both classes are needed",
                samples.len()
            )));
        }
        if let Some(k) = samples
            .iter()
            .position(|s| s.features.len() != features.len())
        {
            return Err(TofVisionError::Training(format!(
                "sample {k} has {} features, the feature settings give {}",
                samples[k].features.len(),
                features.len()
            )));
        }
        let raw: Vec<Vec<f64>> = samples.iter().map(|s| s.features.clone()).collect();
        let normaliser = Normaliser::fit(&raw)?;
        // Balanced classes: each sample of the rarer class is presented ⌊n_common / n_rare⌋
        // times, right after itself, so the rare class (the target, usually) weighs as much in
        // the error as the common one.
        let rare_is_target = 2 * targets < samples.len();
        let rare = if rare_is_target {
            targets
        } else {
            samples.len() - targets
        };
        let repeat = ((samples.len() - rare) / rare).max(1);
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for (x, s) in raw.iter().zip(samples) {
            let n = if s.target == rare_is_target {
                repeat
            } else {
                1
            };
            for _ in 0..n {
                xs.push(normaliser.apply(x));
                ys.push(if s.target { 1.0 } else { 0.0 });
            }
        }
        let mut mlp = Mlp::new(features.len(), cfg.seed)?;
        let report = mlp.train(&xs, &ys, cfg)?;
        Ok((
            Self {
                version: CLASSIFIER_VERSION,
                features,
                normaliser,
                mlp,
                threshold: 0.5,
            },
            report,
        ))
    }

    /// Checks the invariant.
    pub fn validate(&self) -> Result<()> {
        if self.version != CLASSIFIER_VERSION {
            return Err(TofVisionError::Classifier(format!(
                "version {} (this build reads {CLASSIFIER_VERSION})",
                self.version
            )));
        }
        self.features.validate()?;
        self.normaliser.validate()?;
        self.mlp.validate()?;
        let n = self.features.len();
        if self.normaliser.min.len() != n || self.mlp.inputs != n {
            return Err(TofVisionError::Classifier(format!(
                "the feature settings give {n} features but the normaliser has {} and the network {} inputs",
                self.normaliser.min.len(),
                self.mlp.inputs
            )));
        }
        check_range(
            "classifier.threshold",
            self.threshold,
            0.0..=1.0,
            "a threshold in [0, 1]",
        )
        .map_err(|e| TofVisionError::Classifier(e.to_string()))
    }

    /// The network's output (`≈ 1` for the target) for raw features.
    pub fn score(&self, features: &[f64]) -> Result<f64> {
        if features.len() != self.mlp.inputs {
            return Err(TofVisionError::Classifier(format!(
                "{} features for a network of {} inputs",
                features.len(),
                self.mlp.inputs
            )));
        }
        self.mlp.forward(&self.normaliser.apply(features))
    }

    /// Parses and validates a classifier.
    pub fn from_json(text: &str) -> Result<Self> {
        let c: Self = serde_json::from_str(text).map_err(|e| TofVisionError::Json {
            what: "target classifier",
            message: e.to_string(),
        })?;
        c.validate()?;
        Ok(c)
    }

    /// The classifier as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::RsdConfig;
    use crate::mlp::TrainMode;

    fn features() -> FeatureConfig {
        FeatureConfig {
            rsd: RsdConfig {
                radius_m: 0.03,
                subdivisions: 5,
                plane_radius_m: 0.2,
                window_px: 8,
            },
            rsd_points: 3,
            glcm_levels: 16,
        }
    }

    fn samples() -> Vec<LabelledFeatures> {
        (0..40)
            .map(|k| {
                let target = k % 2 == 0;
                let r = if target { 0.03 } else { 0.12 } + f64::from(k % 5) * 0.002;
                LabelledFeatures {
                    features: vec![300.0 + f64::from(k), 3.0, r, r + 0.01, r + 0.02],
                    target,
                }
            })
            .collect()
    }

    #[test]
    fn trains_separates_and_round_trips_through_json() {
        let cfg = TrainConfig {
            learning_rate: 1.0,
            max_epochs: 1000,
            target_mse: 0.01,
            mode: TrainMode::Online,
            seed: 2,
        };
        let (c, report) = TargetClassifier::train(&samples(), features(), &cfg).expect("train");
        assert!(report.converged, "{report:?}");
        assert_eq!(c.mlp.hidden, 3, "(5 + 1) / 2");
        for s in samples() {
            assert_eq!(c.score(&s.features).expect("score") > c.threshold, s.target);
        }
        let back = TargetClassifier::from_json(&c.to_json()).expect("round trip");
        assert_eq!(back, c);
    }

    #[test]
    fn malformed_classifiers_are_errors() {
        let cfg = TrainConfig::paper(1);
        let (c, _) = TargetClassifier::train(&samples(), features(), &cfg).expect("train");
        assert!(matches!(
            TargetClassifier::from_json("{"),
            Err(TofVisionError::Json { .. })
        ));
        let mut bad = c.clone();
        bad.features.rsd_points = 4;
        assert!(matches!(
            TargetClassifier::from_json(&bad.to_json()),
            Err(TofVisionError::Classifier(_))
        ));
        let mut bad = c.clone();
        bad.mlp.w1[0] = f64::INFINITY;
        // Infinity does not survive JSON; check the in-memory validation.
        assert!(bad.validate().is_err());
        let text = c
            .to_json()
            .replacen("\"threshold\": 0.5", "\"threshold\": 3.0", 1);
        assert!(TargetClassifier::from_json(&text).is_err());
        let only_targets: Vec<LabelledFeatures> =
            samples().into_iter().filter(|s| s.target).collect();
        assert!(matches!(
            TargetClassifier::train(&only_targets, features(), &cfg),
            Err(TofVisionError::Training(_))
        ));
    }
}
