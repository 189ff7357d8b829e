//! The classifier of the feature fusion (paper §3.2.2): features normalised to `[0, 1]` and a
//! multilayer perceptron with one hidden layer of `(a + b)/2` sigmoid units (Yei's formula,
//! rounded up; `a` inputs, `b = 1` output) and one sigmoid output, `≈ 1` for the target.
//!
//! Training is plain gradient-descent back-propagation on the mean squared error: in
//! [`TrainMode::Batch`] (MATLAB's `traingd`) one step per epoch on the gradient over all
//! samples, in [`TrainMode::Online`] one step per sample in the given order. It stops when the
//! MSE reaches `target_mse` (the paper: 0.01) or after `max_epochs` (1000). The weights start
//! uniform in `±1/√fan_in` from the stream `"tof/mlp"` of the seed, so training is
//! deterministic.

use ct_types::stream_rng;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::error::{Result, TofVisionError, check_count, check_range};

/// How the gradient steps are taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainMode {
    /// One step per epoch, on the mean gradient over all samples.
    Batch,
    /// One step per sample, in order.
    Online,
}

/// Settings of the training.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Learning rate.
    pub learning_rate: f64,
    /// Stop after this many epochs.
    pub max_epochs: usize,
    /// Stop once the mean squared error is at most this.
    pub target_mse: f64,
    /// Batch or online steps.
    pub mode: TrainMode,
    /// Seed of the initial weights.
    pub seed: u64,
}

impl TrainConfig {
    /// The paper's criteria (MSE 0.01 or 1000 epochs), online steps at rate 0.5.
    pub fn paper(seed: u64) -> Self {
        Self {
            learning_rate: 0.5,
            max_epochs: 1000,
            target_mse: 0.01,
            mode: TrainMode::Online,
            seed,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "train.learning_rate",
            self.learning_rate,
            1e-9..=100.0,
            "a rate in (0, 100]",
        )?;
        check_count(
            "train.max_epochs",
            self.max_epochs,
            1..=10_000_000,
            "1 to 10⁷ epochs",
        )?;
        check_range(
            "train.target_mse",
            self.target_mse,
            0.0..=1.0,
            "an MSE in [0, 1]",
        )?;
        Ok(())
    }
}

/// How training ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Epochs run.
    pub epochs: usize,
    /// Mean squared error after the last epoch.
    pub mse: f64,
    /// Whether the MSE criterion stopped it (rather than the epoch limit).
    pub converged: bool,
}

/// A one-hidden-layer perceptron with sigmoid units and one sigmoid output.
///
/// **Invariant** (checked by [`Mlp::validate`]): `w1` holds `hidden × (inputs + 1)` weights
/// (each unit's input weights, then its bias), `w2` holds `hidden + 1` (then the bias), all
/// finite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mlp {
    /// Input nodes `a`.
    pub inputs: usize,
    /// Hidden units.
    pub hidden: usize,
    /// Hidden-layer weights, row per unit, bias last.
    pub w1: Vec<f64>,
    /// Output weights, bias last.
    pub w2: Vec<f64>,
}

#[inline]
fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

impl Mlp {
    /// Hidden units for `inputs` inputs and one output: `⌈(a + 1) / 2⌉`.
    pub fn hidden_for(inputs: usize) -> usize {
        (inputs + 1).div_ceil(2)
    }

    /// A network with seeded initial weights.
    pub fn new(inputs: usize, seed: u64) -> Result<Self> {
        check_count("mlp.inputs", inputs, 1..=10_000, "1 to 10⁴ inputs")?;
        let hidden = Self::hidden_for(inputs);
        let mut rng = stream_rng(seed, "tof/mlp");
        let b1 = 1.0 / ((inputs + 1) as f64).sqrt();
        let b2 = 1.0 / ((hidden + 1) as f64).sqrt();
        let w1 = (0..hidden * (inputs + 1))
            .map(|_| rng.random_range(-b1..b1))
            .collect();
        let w2 = (0..=hidden).map(|_| rng.random_range(-b2..b2)).collect();
        Ok(Self {
            inputs,
            hidden,
            w1,
            w2,
        })
    }

    /// Checks the invariant.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(TofVisionError::Classifier(m));
        if self.inputs == 0 || self.hidden == 0 {
            return bad(format!(
                "network with {} inputs and {} hidden units",
                self.inputs, self.hidden
            ));
        }
        if self.w1.len() != self.hidden * (self.inputs + 1) {
            return bad(format!(
                "w1 has {} weights, expected hidden × (inputs + 1) = {}",
                self.w1.len(),
                self.hidden * (self.inputs + 1)
            ));
        }
        if self.w2.len() != self.hidden + 1 {
            return bad(format!(
                "w2 has {} weights, expected hidden + 1 = {}",
                self.w2.len(),
                self.hidden + 1
            ));
        }
        if let Some(k) = self.w1.iter().chain(&self.w2).position(|w| !w.is_finite()) {
            return bad(format!("weight {k} is not finite"));
        }
        Ok(())
    }

    /// Hidden activations into `h` and the output, for an input of length `inputs`.
    fn forward_into(&self, x: &[f64], h: &mut [f64]) -> f64 {
        let stride = self.inputs + 1;
        for (k, hk) in h.iter_mut().enumerate() {
            let row = &self.w1[k * stride..(k + 1) * stride];
            let s: f64 = row[..self.inputs]
                .iter()
                .zip(x)
                .map(|(w, v)| w * v)
                .sum::<f64>()
                + row[self.inputs];
            *hk = sigmoid(s);
        }
        sigmoid(
            self.w2[..self.hidden]
                .iter()
                .zip(h.iter())
                .map(|(w, v)| w * v)
                .sum::<f64>()
                + self.w2[self.hidden],
        )
    }

    /// The output for input `x` (normalised features).
    pub fn forward(&self, x: &[f64]) -> Result<f64> {
        if x.len() != self.inputs {
            return Err(TofVisionError::Classifier(format!(
                "input of length {} for a network of {} inputs",
                x.len(),
                self.inputs
            )));
        }
        let mut h = vec![0.0; self.hidden];
        Ok(self.forward_into(x, &mut h))
    }

    /// Mean squared error over a sample set.
    fn mse(&self, xs: &[Vec<f64>], ys: &[f64]) -> f64 {
        let mut h = vec![0.0; self.hidden];
        xs.iter()
            .zip(ys)
            .map(|(x, y)| (self.forward_into(x, &mut h) - y).powi(2))
            .sum::<f64>()
            / xs.len() as f64
    }

    /// Accumulates the gradient of `½(o − y)²` for one sample into `g1`, `g2`.
    fn gradient(&self, x: &[f64], y: f64, h: &mut [f64], g1: &mut [f64], g2: &mut [f64]) {
        let o = self.forward_into(x, h);
        let delta_o = (o - y) * o * (1.0 - o);
        let stride = self.inputs + 1;
        for k in 0..self.hidden {
            g2[k] += delta_o * h[k];
            let delta_h = delta_o * self.w2[k] * h[k] * (1.0 - h[k]);
            let row = &mut g1[k * stride..(k + 1) * stride];
            for (g, v) in row[..self.inputs].iter_mut().zip(x) {
                *g += delta_h * v;
            }
            row[self.inputs] += delta_h;
        }
        g2[self.hidden] += delta_o;
    }

    /// Trains on `xs` (normalised features) with targets `ys` in `[0, 1]`.
    pub fn train(&mut self, xs: &[Vec<f64>], ys: &[f64], cfg: &TrainConfig) -> Result<TrainReport> {
        cfg.validate()?;
        self.validate()?;
        if xs.is_empty() || xs.len() != ys.len() {
            return Err(TofVisionError::Training(format!(
                "{} samples and {} targets",
                xs.len(),
                ys.len()
            )));
        }
        if let Some(k) = xs
            .iter()
            .position(|x| x.len() != self.inputs || x.iter().any(|v| !v.is_finite()))
        {
            return Err(TofVisionError::Training(format!(
                "sample {k} has {} values or a non-finite one, expected {} finite",
                xs[k].len(),
                self.inputs
            )));
        }
        if let Some(k) = ys.iter().position(|y| !(0.0..=1.0).contains(y)) {
            return Err(TofVisionError::Training(format!(
                "target {k} = {} is outside [0, 1]",
                ys[k]
            )));
        }
        let mut h = vec![0.0; self.hidden];
        let (mut g1, mut g2) = (vec![0.0; self.w1.len()], vec![0.0; self.w2.len()]);
        let mut mse = self.mse(xs, ys);
        let mut epochs = 0;
        while epochs < cfg.max_epochs && mse > cfg.target_mse {
            match cfg.mode {
                TrainMode::Batch => {
                    g1.fill(0.0);
                    g2.fill(0.0);
                    for (x, y) in xs.iter().zip(ys) {
                        self.gradient(x, *y, &mut h, &mut g1, &mut g2);
                    }
                    let s = cfg.learning_rate / xs.len() as f64;
                    self.w1.iter_mut().zip(&g1).for_each(|(w, g)| *w -= s * g);
                    self.w2.iter_mut().zip(&g2).for_each(|(w, g)| *w -= s * g);
                }
                TrainMode::Online => {
                    for (x, y) in xs.iter().zip(ys) {
                        g1.fill(0.0);
                        g2.fill(0.0);
                        self.gradient(x, *y, &mut h, &mut g1, &mut g2);
                        self.w1
                            .iter_mut()
                            .zip(&g1)
                            .for_each(|(w, g)| *w -= cfg.learning_rate * g);
                        self.w2
                            .iter_mut()
                            .zip(&g2)
                            .for_each(|(w, g)| *w -= cfg.learning_rate * g);
                    }
                }
            }
            epochs += 1;
            mse = self.mse(xs, ys);
        }
        Ok(TrainReport {
            epochs,
            mse,
            converged: mse <= cfg.target_mse,
        })
    }
}

/// Per-feature min–max normalisation to `[0, 1]`, learned from a training set (values outside
/// the training range are clamped).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normaliser {
    /// Smallest training value of each feature.
    pub min: Vec<f64>,
    /// Largest training value of each feature.
    pub max: Vec<f64>,
}

impl Normaliser {
    /// The ranges of `xs` (all of one length, finite).
    pub fn fit(xs: &[Vec<f64>]) -> Result<Self> {
        let Some(first) = xs.first() else {
            return Err(TofVisionError::Training("no samples to normalise".into()));
        };
        let mut min = first.clone();
        let mut max = first.clone();
        for (k, x) in xs.iter().enumerate() {
            if x.len() != first.len() || x.iter().any(|v| !v.is_finite()) {
                return Err(TofVisionError::Training(format!(
                    "sample {k} has {} values or a non-finite one, expected {} finite",
                    x.len(),
                    first.len()
                )));
            }
            for (j, v) in x.iter().enumerate() {
                min[j] = min[j].min(*v);
                max[j] = max[j].max(*v);
            }
        }
        Ok(Self { min, max })
    }

    /// Checks that the ranges are finite and ordered.
    pub fn validate(&self) -> Result<()> {
        if self.min.len() != self.max.len() || self.min.is_empty() {
            return Err(TofVisionError::Classifier(format!(
                "normaliser with {} minima and {} maxima",
                self.min.len(),
                self.max.len()
            )));
        }
        if let Some(k) = (0..self.min.len()).find(|&k| {
            !(self.min[k].is_finite() && self.max[k].is_finite() && self.min[k] <= self.max[k])
        }) {
            return Err(TofVisionError::Classifier(format!(
                "normaliser range {k} [{}, {}] is not finite and ordered",
                self.min[k], self.max[k]
            )));
        }
        Ok(())
    }

    /// `x` mapped to `[0, 1]` (a constant feature maps to 0).
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.min.iter().zip(&self.max))
            .map(|(v, (lo, hi))| {
                if hi > lo {
                    ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xor_like() -> (Vec<Vec<f64>>, Vec<f64>) {
        // Target when both features are high or both low.
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for i in 0..8 {
            for j in 0..8 {
                let (a, b) = (f64::from(i) / 7.0, f64::from(j) / 7.0);
                xs.push(vec![a, b]);
                ys.push(if (a > 0.5) == (b > 0.5) { 1.0 } else { 0.0 });
            }
        }
        (xs, ys)
    }

    #[test]
    fn online_training_learns_a_nonlinear_boundary_and_is_deterministic() {
        let (xs, ys) = xor_like();
        let cfg = TrainConfig {
            learning_rate: 2.0,
            max_epochs: 3000,
            target_mse: 0.01,
            mode: TrainMode::Online,
            seed: 1,
        };
        let mut a = Mlp::new(2, cfg.seed).expect("net");
        assert_eq!(a.hidden, 2);
        let mut wide = Mlp::new(2, cfg.seed).expect("net");
        // Two hidden units learn xor slowly; check learning with the formula's size on an
        // easier split, and the nonlinear one with four units.
        let (xs_lin, ys_lin): (Vec<Vec<f64>>, Vec<f64>) = xs
            .iter()
            .map(|x| (x.clone(), if x[0] + x[1] > 1.0 { 1.0 } else { 0.0 }))
            .unzip();
        let r = a.train(&xs_lin, &ys_lin, &cfg).expect("train");
        assert!(r.mse < 0.05, "{r:?}");
        wide.hidden = 4;
        let mut rng = stream_rng(3, "test");
        wide.w1 = (0..12).map(|_| rng.random_range(-1.0..1.0)).collect();
        wide.w2 = (0..5).map(|_| rng.random_range(-1.0..1.0)).collect();
        let r = wide.train(&xs, &ys, &cfg).expect("train");
        let correct = xs
            .iter()
            .zip(&ys)
            .filter(|(x, y)| (wide.forward(x).expect("fwd") > 0.5) == (**y > 0.5))
            .count();
        assert!(correct >= 60, "{correct}/64 after {r:?}");
        let mut again = Mlp::new(2, cfg.seed).expect("net");
        again.train(&xs_lin, &ys_lin, &cfg).expect("train");
        assert_eq!(again, a);
    }

    #[test]
    fn bad_networks_and_samples_are_errors() {
        let mut m = Mlp::new(3, 0).expect("net");
        m.w2.pop();
        assert!(m.validate().is_err());
        let m = Mlp::new(3, 0).expect("net");
        assert!(m.forward(&[0.0; 2]).is_err());
        let mut m2 = m.clone();
        assert!(
            m2.train(&[vec![0.0; 3]], &[2.0], &TrainConfig::paper(0))
                .is_err()
        );
        assert!(
            m2.train(&[vec![f64::NAN; 3]], &[1.0], &TrainConfig::paper(0))
                .is_err()
        );
        assert!(
            Normaliser {
                min: vec![1.0],
                max: vec![0.0]
            }
            .validate()
            .is_err()
        );
        let n = Normaliser::fit(&[vec![0.0, 5.0], vec![2.0, 5.0]]).expect("fit");
        assert_eq!(n.apply(&[1.0, 5.0]), vec![0.5, 0.0]);
        assert_eq!(n.apply(&[9.0, 5.0]), vec![1.0, 0.0]);
    }
}
