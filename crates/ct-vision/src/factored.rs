//! A factored classifier: one Fuzzy ARTMAP network per attribute of the classes, each on
//! its own cue. This is not in the paper, which classifies the concatenated descriptor with
//! one network; the recognition experiment reports both.
//!
//! The KR16 workpieces are the products of two attributes: a cross-section (square,
//! triangle, cross, star) and a top (rounded or pyramidal). The paper motivates each cue by
//! one of them. The contour function (BOF) "considers only the object's contour" (§3), and
//! depth serves "to differentiate similar objects with different height" (§5). Trained on
//! its own attribute, each network only has to tell apart what its cue can see. In the twin
//! the BOF names the section in about 98 % of the views and the depth histogram the top in
//! about 99 %. The concatenated vector loses some of both, because the choice function adds
//! the differences of every element.
//!
//! [`FactoredClassifier::predict`] asks every attribute's network and returns the class
//! with all the predicted values, or `None` if a network abstains or no class has that
//! combination.

use serde::{Deserialize, Serialize};

use crate::artmap::{ClassId, FuzzyArtmapConfig};
use crate::descriptor::{FeatureSet, Kr16Descriptor};
use crate::error::{Result, VisionError};
use crate::voting::VotingArtmap;

/// One attribute: the cue it is read from and its network (which predicts the attribute's
/// value, `0..values`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Attribute {
    features: FeatureSet,
    net: VotingArtmap,
}

/// Classes described by attribute values, one network per attribute.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FactoredClassifier {
    attributes: Vec<Attribute>,
    /// Each class's value of every attribute, in attribute order.
    classes: Vec<Vec<usize>>,
}

impl FactoredClassifier {
    /// Trains one network per attribute: `features[a]` is the cue attribute `a` is read
    /// from, `class_values[c][a]` the value of attribute `a` for class `c`, and every sample
    /// is a descriptor with its class. Each attribute's network votes with `voters` orderings
    /// ([`VotingArtmap`], shuffled from `seed`).
    pub fn train(
        config: FuzzyArtmapConfig,
        features: &[FeatureSet],
        class_values: &[Vec<usize>],
        samples: &[(&Kr16Descriptor, ClassId)],
        voters: usize,
        seed: u64,
    ) -> Result<Self> {
        if features.is_empty() {
            return Err(VisionError::Length {
                what: "factored classifier attributes",
                got: 0,
                expected: 1,
            });
        }
        if let Some(v) = class_values.iter().find(|v| v.len() != features.len()) {
            return Err(VisionError::Length {
                what: "attribute values of a class",
                got: v.len(),
                expected: features.len(),
            });
        }
        if let Some(&(_, c)) = samples.iter().find(|s| s.1 >= class_values.len()) {
            return Err(VisionError::Config {
                field: "sample class",
                value: c.to_string(),
                expected: "one of the classes given attribute values",
            });
        }
        let attributes = features
            .iter()
            .enumerate()
            .map(|(a, &f)| {
                let labelled: Vec<(Vec<f32>, usize)> = samples
                    .iter()
                    .map(|(d, c)| (d.vector(f), class_values[*c][a]))
                    .collect();
                let net = VotingArtmap::train(config, f.len(), &labelled, voters, seed ^ a as u64)?;
                Ok(Attribute { features: f, net })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            attributes,
            classes: class_values.to_vec(),
        })
    }

    /// The class whose attribute values every network predicts, if any, with the mean of
    /// the attribute votes' matches as its confidence.
    pub fn predict(&self, d: &Kr16Descriptor) -> Result<Option<(ClassId, f32)>> {
        let mut values = Vec::with_capacity(self.attributes.len());
        let mut confidence = 0.0;
        for a in &self.attributes {
            match a.net.predict(&d.vector(a.features))? {
                Some(v) => {
                    values.push(v.class);
                    confidence += v.confidence / self.attributes.len() as f32;
                }
                None => return Ok(None),
            }
        }
        Ok(self.classes.iter().position(|v| *v == values).map(|c| (c, confidence)))
    }

    /// Number of classes.
    pub fn classes(&self) -> usize {
        self.classes.len()
    }

    /// Committed categories of each attribute's first voter.
    pub fn categories(&self) -> Vec<usize> {
        self.attributes
            .iter()
            .map(|a| a.net.categories()[0])
            .collect()
    }

    /// The classifier as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads [`Self::to_json`]'s output, checked by [`Self::validate`].
    pub fn from_json(json: &str) -> Result<Self> {
        let c: Self = serde_json::from_str(json).map_err(|e| VisionError::Json(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }

    /// Checks a deserialised classifier: every network is valid and fits its cue, and every
    /// class has a value for every attribute.
    pub fn validate(&self) -> Result<()> {
        for a in &self.attributes {
            a.net.validate()?;
            if a.net.input_len() != a.features.len() {
                return Err(VisionError::Length { what: "attribute network input", got: a.net.input_len(), expected: a.features.len() });
            }
        }
        if let Some(v) = self.classes.iter().find(|v| v.len() != self.attributes.len()) {
            return Err(VisionError::Length { what: "attribute values of a class", got: v.len(), expected: self.attributes.len() });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A descriptor whose BOF says the section (0 or 1) and whose depth says the top (0 or
    /// 1), both with `noise`, and an SFS that says nothing.
    fn descriptor(section: usize, top: usize, noise: f32) -> Kr16Descriptor {
        Kr16Descriptor {
            bof: (0..180)
                .map(|i| {
                    (0.3 + 0.4 * section as f32 + noise * ((i % 7) as f32 / 7.0 - 0.5))
                        .clamp(0.0, 1.0)
                })
                .collect(),
            sfs: vec![0.5; 175],
            depth: (0..176)
                .map(|i| {
                    (0.3 + 0.4 * top as f32 + noise * ((i % 5) as f32 / 5.0 - 0.5)).clamp(0.0, 1.0)
                })
                .collect(),
        }
    }

    fn classifier() -> FactoredClassifier {
        let values = vec![vec![0, 0], vec![0, 1], vec![1, 0], vec![1, 1]];
        let train: Vec<(Kr16Descriptor, ClassId)> =
            (0..4).map(|c| (descriptor(c / 2, c % 2, 0.0), c)).collect();
        let samples: Vec<(&Kr16Descriptor, ClassId)> = train.iter().map(|(d, c)| (d, *c)).collect();
        FactoredClassifier::train(
            FuzzyArtmapConfig::paper(),
            &[FeatureSet::BOF, FeatureSet::DEPTH],
            &values,
            &samples,
            3,
            1,
        )
        .expect("trains")
    }

    #[test]
    fn each_network_reads_its_attribute_and_the_class_is_their_combination() {
        let c = classifier();
        assert_eq!(c.classes(), 4);
        assert_eq!(c.categories(), vec![2, 2]);
        for class in 0..4 {
            let (p, confidence) = c.predict(&descriptor(class / 2, class % 2, 0.1)).expect("predicts").expect("a class");
            assert_eq!(p, class);
            assert!(confidence > 0.0 && confidence <= 1.0);
        }
    }

    #[test]
    fn a_json_round_trip_keeps_the_predictions() {
        let c = classifier();
        let back = FactoredClassifier::from_json(&c.to_json()).expect("reads");
        assert_eq!(back, c);
        assert!(matches!(
            FactoredClassifier::from_json("{}"),
            Err(VisionError::Json(_))
        ));
    }

    #[test]
    fn inconsistent_attribute_values_are_errors() {
        let d = descriptor(0, 0, 0.0);
        let short = FactoredClassifier::train(
            FuzzyArtmapConfig::paper(),
            &[FeatureSet::BOF, FeatureSet::DEPTH],
            &[vec![0]],
            &[(&d, 0)],
            1,
            1,
        );
        assert!(
            matches!(short, Err(VisionError::Length { .. })),
            "{short:?}"
        );
        let unknown = FactoredClassifier::train(
            FuzzyArtmapConfig::paper(),
            &[FeatureSet::BOF],
            &[vec![0]],
            &[(&d, 3)],
            1,
            1,
        );
        assert!(
            matches!(unknown, Err(VisionError::Config { .. })),
            "{unknown:?}"
        );
    }
}
