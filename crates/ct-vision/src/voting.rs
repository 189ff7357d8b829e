//! Voting Fuzzy ARTMAP: several networks trained on different orderings of the same
//! samples, predicting by majority. Carpenter et al. (1992) describe this voting strategy
//! as the remedy for fast learning's dependence on the order of presentation.
//!
//! With fast learning (β = 1) and a few samples per class, the categories a network commits
//! depend on which sample comes first. An input that falls outside every hyper-box is
//! chosen by `T_j = |I ∧ w_j| / (α + |w_j|)`, which favours large boxes. So the same
//! training views in another order can move a test view to another class. In the twin,
//! reversing the class order of the KR16 training set changed the recognition rate by up
//! to 22 points. [`VotingArtmap`] trains voter 0 on the given order and the others on
//! seeded shuffles (ChaCha8, stream `"artmap/voter<k>"` of the seed), and lets them vote.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::artmap::{ClassId, FuzzyArtmap, FuzzyArtmapConfig, Prediction};
use crate::error::{Result, VisionError};

/// Networks trained on different orderings; see the module doc.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VotingArtmap {
    voters: Vec<FuzzyArtmap>,
}

/// What [`VotingArtmap::predict`] found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vote {
    /// The class most voters predicted (ties: the larger summed match, then the lower id).
    pub class: ClassId,
    /// Voters that predicted it.
    pub votes: usize,
    /// Voters that predicted anything.
    pub voters: usize,
    /// Mean match `|I ∧ w_J| / |I|` of the voters for `class`.
    pub confidence: f32,
}

impl VotingArtmap {
    /// Trains `voters` networks (at least 1) on `samples`: the first in the given order,
    /// the others in orders shuffled from `seed`.
    pub fn train(
        config: FuzzyArtmapConfig,
        input_len: usize,
        samples: &[(Vec<f32>, ClassId)],
        voters: usize,
        seed: u64,
    ) -> Result<Self> {
        if voters == 0 {
            return Err(VisionError::Config {
                field: "voters",
                value: "0".into(),
                expected: "at least 1",
            });
        }
        let voters = (0..voters)
            .map(|k| {
                let mut order: Vec<usize> = (0..samples.len()).collect();
                if k > 0 {
                    let mut rng = ct_types::stream_rng(seed, &format!("artmap/voter{k}"));
                    for i in (1..order.len()).rev() {
                        order.swap(i, rng.random_range(0..=i));
                    }
                }
                let ordered: Vec<(Vec<f32>, ClassId)> =
                    order.iter().map(|&i| samples[i].clone()).collect();
                let mut net = FuzzyArtmap::new(config, input_len)?;
                net.train(&ordered)?;
                Ok(net)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { voters })
    }

    /// The majority class of the voters, or `None` if none predicts anything.
    pub fn predict(&self, a: &[f32]) -> Result<Option<Vote>> {
        let predictions: Vec<Prediction> = self
            .voters
            .iter()
            .map(|v| v.predict(a))
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .flatten()
            .collect();
        let mut tally: std::collections::BTreeMap<ClassId, (usize, f32)> =
            std::collections::BTreeMap::new();
        for p in &predictions {
            let e = tally.entry(p.class).or_insert((0, 0.0));
            e.0 += 1;
            e.1 += p.confidence;
        }
        let best =
            tally
                .into_iter()
                .fold(
                    None,
                    |best: Option<(ClassId, usize, f32)>, (c, (n, m))| match best {
                        Some((_, bn, bm)) if bn > n || (bn == n && bm >= m) => best,
                        _ => Some((c, n, m)),
                    },
                );
        Ok(best.map(|(class, votes, sum)| Vote {
            class,
            votes,
            voters: predictions.len(),
            confidence: sum / votes as f32,
        }))
    }

    /// Input length.
    pub fn input_len(&self) -> usize {
        self.voters[0].input_len()
    }

    /// Committed categories of each voter.
    pub fn categories(&self) -> Vec<usize> {
        self.voters.iter().map(FuzzyArtmap::categories).collect()
    }

    /// The class every category of every voter predicts (for checks against a class list).
    pub fn category_classes(&self) -> impl Iterator<Item = ClassId> + '_ {
        self.voters
            .iter()
            .flat_map(|v| v.category_classes().iter().copied())
    }

    /// The voters as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads [`Self::to_json`]'s output, checked by [`Self::validate`].
    pub fn from_json(json: &str) -> Result<Self> {
        let v: Self = serde_json::from_str(json).map_err(|e| VisionError::Json(e.to_string()))?;
        v.validate()?;
        Ok(v)
    }

    /// Checks a deserialised model: at least one voter, each valid, all of one input length.
    pub fn validate(&self) -> Result<()> {
        let Some(first) = self.voters.first() else {
            return Err(VisionError::Length { what: "voters", got: 0, expected: 1 });
        };
        for net in &self.voters {
            net.validate()?;
            if net.input_len() != first.input_len() {
                return Err(VisionError::Length { what: "voter input", got: net.input_len(), expected: first.input_len() });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two classes on a line, the second's samples spread: one ordering lets class 1's box
    /// swallow the middle, another does not.
    fn samples() -> Vec<(Vec<f32>, ClassId)> {
        vec![
            (vec![0.1, 0.1], 0),
            (vec![0.2, 0.15], 0),
            (vec![0.9, 0.8], 1),
            (vec![0.5, 0.9], 1),
            (vec![0.8, 0.3], 1),
            (vec![0.15, 0.3], 0),
        ]
    }

    #[test]
    fn voters_are_trained_on_other_orders_and_agree_on_clear_cases() {
        let v =
            VotingArtmap::train(FuzzyArtmapConfig::paper(), 2, &samples(), 5, 7).expect("trains");
        assert_eq!(v.categories().len(), 5);
        assert_eq!(v.input_len(), 2);
        let near0 = v
            .predict(&[0.12, 0.12])
            .expect("predicts")
            .expect("a class");
        assert_eq!((near0.class, near0.votes, near0.voters), (0, 5, 5));
        let near1 = v.predict(&[0.85, 0.7]).expect("predicts").expect("a class");
        assert_eq!(near1.class, 1);
        assert!(
            near1.confidence > 0.5 && near1.confidence <= 1.0,
            "{near1:?}"
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_voters_and_one_voter_is_the_plain_network() {
        let a =
            VotingArtmap::train(FuzzyArtmapConfig::paper(), 2, &samples(), 3, 1).expect("trains");
        assert_eq!(
            a,
            VotingArtmap::train(FuzzyArtmapConfig::paper(), 2, &samples(), 3, 1).expect("trains")
        );
        let one =
            VotingArtmap::train(FuzzyArtmapConfig::paper(), 2, &samples(), 1, 1).expect("trains");
        let mut plain = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), 2).expect("net");
        plain.train(&samples()).expect("trains");
        for x in [[0.3, 0.3], [0.6, 0.5], [0.4, 0.8]] {
            assert_eq!(
                one.predict(&x).expect("predicts").map(|p| p.class),
                plain.predict(&x).expect("predicts").map(|p| p.class)
            );
        }
        assert_eq!(VotingArtmap::from_json(&a.to_json()).expect("reads"), a);
    }

    #[test]
    fn no_voters_is_an_error() {
        assert!(matches!(
            VotingArtmap::train(FuzzyArtmapConfig::paper(), 2, &samples(), 0, 1),
            Err(VisionError::Config {
                field: "voters",
                ..
            })
        ));
        assert!(matches!(
            VotingArtmap::from_json(r#"{"voters": []}"#),
            Err(VisionError::Length { .. })
        ));
    }
}
