//! Fuzzy ARTMAP (Carpenter et al. 1992; paper §6) for supervised classification.
//!
//! The network is the usual simplified Fuzzy ARTMAP: an ART_a module clusters the
//! complement-coded inputs into hyper-box categories, and the map field links each ART_a
//! category to one class. ART_b is the identity on one-hot class labels, so its categories
//! *are* the classes.
//!
//! # Equations (reference §4)
//! 1. Complement coding: `I = (a, 1 − a)`, `a ∈ [0, 1]^M`, so `|I| = M`.
//! 2. Choice: `T_j = |I ∧ w_j| / (α + |w_j|)` (`∧` = component-wise min, `|·|` = L1 norm).
//! 3. Resonance: `|I ∧ w_J| / |I| ≥ ρ_a`; otherwise category `J` is reset and the search goes
//!    on in order of decreasing `T_j` (ties: lower index first).
//! 4. Map field: `J` predicts class `c_J`. The map-field match is `|y ∧ w^ab_J| / |y|` with
//!    `y` the one-hot target, i.e. 1 if `c_J` is the target and 0 otherwise; it must reach
//!    `ρ_ab`. With one-hot targets and fast map-field learning any `ρ_ab ∈ (0, 1]` acts the
//!    same; the paper's 0.95 is the default.
//! 5. Match tracking on a map-field mismatch: `ρ_a ← |I ∧ w_J| / |I| + ε`, and the search
//!    continues. `ρ_a` returns to its baseline for each new input.
//! 6. Learning: `w_J ← β (I ∧ w_J) + (1 − β) w_J` (β = 1: fast learning). When no
//!    committed category resonates a new one is committed with `w = I`.
//!
//! Training presents the samples in the given order for `epochs` passes; there is no
//! randomness, so a trained network is a function of its data and configuration.
//! Models serialise to JSON with serde ([`FuzzyArtmap::to_json`], [`FuzzyArtmap::from_json`]).

use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError};

/// Class label of a training sample (e.g. an index into [`ct_types::PartKind::WORKPIECES`]).
pub type ClassId = usize;

/// Fuzzy ARTMAP parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FuzzyArtmapConfig {
    /// Choice parameter α > 0.
    pub alpha: f32,
    /// Baseline ART_a vigilance ρ̄_a ∈ [0, 1].
    pub rho_a_baseline: f32,
    /// Map-field vigilance ρ_ab ∈ [0, 1].
    pub rho_ab: f32,
    /// Learning rate β ∈ (0, 1] (1 = fast learning).
    pub beta: f32,
    /// Match-tracking increment ε ∈ [0, 0.1].
    pub epsilon: f32,
    /// Passes over the training set, ≥ 1.
    pub epochs: usize,
}

impl FuzzyArtmapConfig {
    /// The paper's §8 settings: α = 0.1, ρ_ab = 0.95, β = 1, three epochs; baseline
    /// vigilance 0 (not given in the paper; the usual choice for classification) and
    /// ε = 0.001.
    pub fn paper() -> Self {
        Self { alpha: 0.1, rho_a_baseline: 0.0, rho_ab: 0.95, beta: 1.0, epsilon: 0.001, epochs: 3 }
    }

    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        let check = |field: &'static str, v: f32, ok: bool, expected: &'static str| {
            if v.is_finite() && ok { Ok(()) } else { Err(VisionError::Config { field, value: v.to_string(), expected }) }
        };
        check("alpha", self.alpha, self.alpha > 0.0, "> 0")?;
        check("rho_a_baseline", self.rho_a_baseline, (0.0..=1.0).contains(&self.rho_a_baseline), "in [0, 1]")?;
        check("rho_ab", self.rho_ab, (0.0..=1.0).contains(&self.rho_ab), "in [0, 1]")?;
        check("beta", self.beta, self.beta > 0.0 && self.beta <= 1.0, "in (0, 1]")?;
        check("epsilon", self.epsilon, (0.0..=0.1).contains(&self.epsilon), "in [0, 0.1]")?;
        if self.epochs == 0 {
            return Err(VisionError::Config { field: "epochs", value: "0".into(), expected: ">= 1" });
        }
        Ok(())
    }
}

/// What [`FuzzyArtmap::predict`] found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// Predicted class.
    pub class: ClassId,
    /// The winning ART_a category.
    pub category: usize,
    /// Confidence in [0, 1]: the winner's match `|I ∧ w_J| / |I|` (1 = the input lies
    /// inside the category's hyper-box).
    pub confidence: f32,
    /// The winner's choice value `T_J`.
    pub activation: f32,
}

/// Summary of a training run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Committed categories after training.
    pub categories: usize,
    /// Passes made.
    pub epochs: usize,
    /// Categories created or weights changed during the last pass (0 = converged).
    pub changes_in_last_epoch: usize,
}

/// A Fuzzy ARTMAP classifier for inputs of a fixed length `M`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FuzzyArtmap {
    config: FuzzyArtmapConfig,
    input_len: usize,
    /// Category weights, `2M` per category, row-major.
    weights: Vec<f32>,
    /// `|w_j|` of each category.
    norms: Vec<f32>,
    /// Map field: the class each category predicts.
    classes: Vec<ClassId>,
}

/// Tolerance on the `[0, 1]` input range (values within it are clamped).
const RANGE_TOL: f32 = 1e-5;

impl FuzzyArtmap {
    /// An untrained network for inputs of `input_len` values in `[0, 1]`.
    pub fn new(config: FuzzyArtmapConfig, input_len: usize) -> Result<Self> {
        config.validate()?;
        if input_len == 0 {
            return Err(VisionError::Length { what: "artmap input", got: 0, expected: 1 });
        }
        Ok(Self { config, input_len, weights: Vec::new(), norms: Vec::new(), classes: Vec::new() })
    }

    /// The configuration.
    pub fn config(&self) -> &FuzzyArtmapConfig {
        &self.config
    }

    /// Input length `M`.
    pub fn input_len(&self) -> usize {
        self.input_len
    }

    /// Number of committed categories.
    pub fn categories(&self) -> usize {
        self.classes.len()
    }

    /// The class each category predicts.
    pub fn category_classes(&self) -> &[ClassId] {
        &self.classes
    }

    /// Complement-codes `a` after checking its length and range.
    fn complement(&self, a: &[f32]) -> Result<Vec<f32>> {
        if a.len() != self.input_len {
            return Err(VisionError::Length { what: "artmap input", got: a.len(), expected: self.input_len });
        }
        let mut i = Vec::with_capacity(2 * a.len());
        for (index, &v) in a.iter().enumerate() {
            if !(v.is_finite() && (-RANGE_TOL..=1.0 + RANGE_TOL).contains(&v)) {
                return Err(VisionError::BadValue { what: "artmap input", index, value: f64::from(v), expected: "a number in [0, 1]" });
            }
            i.push(v.clamp(0.0, 1.0));
        }
        for k in 0..a.len() {
            let c = 1.0 - i[k];
            i.push(c);
        }
        Ok(i)
    }

    fn weights_of(&self, j: usize) -> &[f32] {
        let n = 2 * self.input_len;
        &self.weights[j * n..(j + 1) * n]
    }

    /// `(|I ∧ w_j|, T_j)` of every category.
    fn activations(&self, i: &[f32]) -> Vec<(f32, f32)> {
        (0..self.categories())
            .map(|j| {
                let inter: f32 = i.iter().zip(self.weights_of(j)).map(|(a, b)| a.min(*b)).sum();
                (inter, inter / (self.config.alpha + self.norms[j]))
            })
            .collect()
    }

    /// Categories in search order: decreasing `T_j`, ties to the lower index.
    fn search_order(acts: &[(f32, f32)]) -> Vec<usize> {
        let mut order: Vec<usize> = (0..acts.len()).collect();
        order.sort_by(|&a, &b| acts[b].1.total_cmp(&acts[a].1).then(a.cmp(&b)));
        order
    }

    /// Presents one sample; returns whether anything changed.
    pub fn train_one(&mut self, a: &[f32], class: ClassId) -> Result<bool> {
        let i = self.complement(a)?;
        let m = self.input_len as f32; // |I|
        let acts = self.activations(&i);
        let mut rho = self.config.rho_a_baseline;
        for j in Self::search_order(&acts) {
            let matched = acts[j].0 / m;
            if matched < rho {
                continue; // reset
            }
            let map_match = if self.classes[j] == class { 1.0 } else { 0.0 };
            if map_match >= self.config.rho_ab {
                return Ok(self.learn(j, &i));
            }
            rho = matched + self.config.epsilon; // match tracking
        }
        self.weights.extend_from_slice(&i);
        self.norms.push(m);
        self.classes.push(class);
        Ok(true)
    }

    fn learn(&mut self, j: usize, i: &[f32]) -> bool {
        let n = 2 * self.input_len;
        let beta = self.config.beta;
        let w = &mut self.weights[j * n..(j + 1) * n];
        let mut changed = false;
        for (wk, &ik) in w.iter_mut().zip(i) {
            let new = beta * ik.min(*wk) + (1.0 - beta) * *wk;
            changed |= new != *wk;
            *wk = new;
        }
        self.norms[j] = w.iter().sum();
        changed
    }

    /// Trains on `samples` (input, class) for `config.epochs` passes in the given order.
    pub fn train(&mut self, samples: &[(Vec<f32>, ClassId)]) -> Result<TrainReport> {
        let mut changes = 0;
        for _ in 0..self.config.epochs {
            changes = 0;
            for (a, class) in samples {
                changes += usize::from(self.train_one(a, *class)?);
            }
        }
        Ok(TrainReport { categories: self.categories(), epochs: self.config.epochs, changes_in_last_epoch: changes })
    }

    /// Classifies `a`: the category with the largest choice value among those that pass the
    /// baseline vigilance. `Ok(None)` when the network is untrained or nothing passes.
    pub fn predict(&self, a: &[f32]) -> Result<Option<Prediction>> {
        let i = self.complement(a)?;
        let m = self.input_len as f32;
        let acts = self.activations(&i);
        let best = Self::search_order(&acts).into_iter().find(|&j| acts[j].0 / m >= self.config.rho_a_baseline);
        Ok(best.map(|j| Prediction { class: self.classes[j], category: j, confidence: acts[j].0 / m, activation: acts[j].1 }))
    }

    /// The model as JSON.
    pub fn to_json(&self) -> String {
        // Serialising plain numbers and vectors cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// A model from [`FuzzyArtmap::to_json`] output, checked for consistency.
    pub fn from_json(json: &str) -> Result<Self> {
        let net: Self = serde_json::from_str(json).map_err(|e| VisionError::Json(e.to_string()))?;
        net.validate()?;
        Ok(net)
    }

    /// Checks a deserialised model: its parameters, that its weights fit its input length and
    /// categories, and that every weight is in `[0, 1]`.
    pub fn validate(&self) -> Result<()> {
        let net = self;
        net.config.validate()?;
        let n = 2 * net.input_len;
        if net.input_len == 0 || net.weights.len() != n * net.classes.len() || net.norms.len() != net.classes.len() {
            return Err(VisionError::Json(format!(
                "inconsistent model: input_len {}, {} weights, {} norms, {} categories",
                net.input_len,
                net.weights.len(),
                net.norms.len(),
                net.classes.len()
            )));
        }
        if let Some(index) = net.weights.iter().position(|w| !(w.is_finite() && (0.0..=1.0).contains(w))) {
            return Err(VisionError::BadValue { what: "artmap weights", index, value: f64::from(net.weights[index]), expected: "in [0, 1]" });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::SplitMix64;

    #[test]
    fn learns_xor_exactly() {
        let data = vec![(vec![0.0, 0.0], 0), (vec![1.0, 1.0], 0), (vec![0.0, 1.0], 1), (vec![1.0, 0.0], 1)];
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), 2).expect("net");
        let report = net.train(&data).expect("train");
        assert_eq!(report.changes_in_last_epoch, 0);
        for (a, c) in &data {
            assert_eq!(net.predict(a).expect("ok").expect("trained").class, *c, "{a:?}");
        }
        // Match tracking had to split the classes: at least one category per corner pair.
        assert!(net.categories() >= 2);
    }

    #[test]
    fn xor_like_quadrants_generalise() {
        let mut rng = SplitMix64(11);
        let mut sample = |n: usize| -> Vec<(Vec<f32>, ClassId)> {
            (0..n)
                .map(|_| {
                    let (x, y) = (rng.unit() as f32, rng.unit() as f32);
                    let class = usize::from((x > 0.5) != (y > 0.5));
                    (vec![x, y], class)
                })
                .filter(|(a, _)| (a[0] - 0.5).abs() > 0.05 && (a[1] - 0.5).abs() > 0.05)
                .collect()
        };
        let (train, test) = (sample(400), sample(400));
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), 2).expect("net");
        net.train(&train).expect("train");
        let train_acc = train.iter().filter(|(a, c)| net.predict(a).expect("ok").map(|p| p.class) == Some(*c)).count();
        assert_eq!(train_acc, train.len(), "training set must be learned to 100 %");
        let test_acc = test.iter().filter(|(a, c)| net.predict(a).expect("ok").map(|p| p.class) == Some(*c)).count();
        assert!(test_acc as f64 / test.len() as f64 > 0.9, "test accuracy {test_acc}/{}", test.len());
    }

    #[test]
    fn gaussian_clusters_in_many_dimensions() {
        // Four well-separated clusters in 20-D, 5 training samples each, as in the paper's
        // "3 patterns per piece" regime; then 50 fresh samples per cluster.
        let mut rng = SplitMix64(5);
        let centres: Vec<Vec<f32>> = (0..4).map(|_| (0..20).map(|_| 0.15 + 0.7 * rng.unit() as f32).collect()).collect();
        let draw = |c: usize, rng: &mut SplitMix64| -> Vec<f32> {
            centres[c].iter().map(|&m| (m + 0.02 * rng.normal() as f32).clamp(0.0, 1.0)).collect()
        };
        let train: Vec<(Vec<f32>, ClassId)> = (0..20).map(|k| (draw(k % 4, &mut rng), k % 4)).collect();
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), 20).expect("net");
        net.train(&train).expect("train");
        for k in 0..200 {
            let c = k % 4;
            let p = net.predict(&draw(c, &mut rng)).expect("ok").expect("trained");
            assert_eq!(p.class, c, "sample {k}");
        }
    }

    #[test]
    fn json_round_trip_and_validation() {
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), 3).expect("net");
        net.train(&[(vec![0.1, 0.2, 0.3], 2), (vec![0.9, 0.8, 0.7], 5)]).expect("train");
        let json = net.to_json();
        let back = FuzzyArtmap::from_json(&json).expect("load");
        assert_eq!(back, net);
        assert_eq!(back.predict(&[0.1, 0.2, 0.3]).expect("ok").map(|p| p.class), Some(2));
        assert!(matches!(FuzzyArtmap::from_json("{"), Err(VisionError::Json(_))));
        let broken = json.replacen("\"input_len\":3", "\"input_len\":4", 1);
        assert!(matches!(FuzzyArtmap::from_json(&broken), Err(VisionError::Json(_))));
    }

    #[test]
    fn bad_inputs_and_configs_are_errors() {
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), 2).expect("net");
        assert_eq!(net.predict(&[0.5, 0.5]).expect("ok"), None);
        assert!(matches!(net.train_one(&[0.5], 0), Err(VisionError::Length { .. })));
        assert!(matches!(net.train_one(&[0.5, f32::NAN], 0), Err(VisionError::BadValue { index: 1, .. })));
        assert!(matches!(net.train_one(&[1.5, 0.0], 0), Err(VisionError::BadValue { index: 0, .. })));
        let bad = FuzzyArtmapConfig { alpha: 0.0, ..FuzzyArtmapConfig::paper() };
        assert!(matches!(FuzzyArtmap::new(bad, 2), Err(VisionError::Config { field: "alpha", .. })));
        let bad = FuzzyArtmapConfig { epochs: 0, ..FuzzyArtmapConfig::paper() };
        assert!(FuzzyArtmap::new(bad, 2).is_err());
    }

    #[test]
    fn vigilance_controls_granularity() {
        let mut rng = SplitMix64(2);
        let data: Vec<(Vec<f32>, ClassId)> = (0..60).map(|_| (vec![rng.unit() as f32, rng.unit() as f32], 0)).collect();
        let coarse = {
            let mut n = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), 2).expect("net");
            n.train(&data).expect("train");
            n.categories()
        };
        let fine = {
            let cfg = FuzzyArtmapConfig { rho_a_baseline: 0.9, ..FuzzyArtmapConfig::paper() };
            let mut n = FuzzyArtmap::new(cfg, 2).expect("net");
            n.train(&data).expect("train");
            n.categories()
        };
        // One class and no vigilance: a single box. High vigilance: boxes of side ≤ 0.2.
        assert_eq!(coarse, 1);
        assert!(fine >= 10, "fine {fine}");
    }
}
