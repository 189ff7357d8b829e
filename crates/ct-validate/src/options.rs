//! The knobs of a comparison.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::CompareError;
use crate::stats::SprtOptions;

/// How the family of gated tests is corrected for multiplicity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Correction {
    /// Holm's step-down method: the family-wise error rate stays at `alpha`.
    #[default]
    Holm,
    /// None: each test at `alpha` (more false alarms when many metrics are gated).
    None,
}

/// What a comparison computes and how strict its gate is.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CompareOptions {
    /// Confidence of every reported interval (Wilson, Newcombe, bootstrap), in (0, 1).
    pub confidence: f64,
    /// Family-wise significance level of the gate, in (0, 1); `1 − confidence` keeps the
    /// gate and the intervals in step.
    pub alpha: f64,
    /// Non-inferiority margin for the success rate, in rate points (0.05 = 5 points):
    /// with it, the success rate regresses only when the upper bound of the paired
    /// difference is below `−margin` (see [`crate::compare()`]).
    pub success_margin: Option<f64>,
    /// Margins for metrics, by name, in the metric's own unit (metres for `_m`): a metric
    /// regresses only when it is worse by more than its margin.
    pub metric_margins: BTreeMap<String, f64>,
    /// Multiplicity correction of the gate.
    pub correction: Correction,
    /// Bootstrap resamples per metric.
    pub bootstrap_resamples: usize,
    /// Seed of the bootstrap streams (one stream per cell, world, condition set and metric).
    pub bootstrap_seed: u64,
    /// Metrics measured on fewer pairs than this are reported but not gated (the bootstrap
    /// is unreliable on a handful of pairs).
    pub min_metric_pairs: usize,
    /// Wald's SPRT on the discordant pairs, reported when set.
    pub sprt: Option<SprtOptions>,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            confidence: 0.95,
            alpha: 0.05,
            success_margin: None,
            metric_margins: BTreeMap::new(),
            correction: Correction::Holm,
            bootstrap_resamples: 10_000,
            bootstrap_seed: 0x00c0_ffee_ce11_7a1e,
            min_metric_pairs: 5,
            sprt: None,
        }
    }
}

impl CompareOptions {
    /// Checks the ranges; the message names the option.
    pub fn check(&self) -> Result<(), CompareError> {
        let bad = |m: String| Err(CompareError::Options(m));
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return bad(format!("confidence must be in (0, 1), got {}", self.confidence));
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return bad(format!("alpha must be in (0, 1), got {}", self.alpha));
        }
        if let Some(m) = self.success_margin
            && !(0.0..1.0).contains(&m)
        {
            return bad(format!("non-inferiority margin must be in [0, 1) rate points, got {m}"));
        }
        for (name, m) in &self.metric_margins {
            if !(m.is_finite() && *m >= 0.0) {
                return bad(format!("margin of {name} must be a finite number >= 0, got {m}"));
            }
        }
        if self.bootstrap_resamples < 100 {
            return bad(format!("bootstrap resamples must be at least 100, got {}", self.bootstrap_resamples));
        }
        if self.min_metric_pairs == 0 {
            return bad("min metric pairs must be at least 1".to_string());
        }
        if let Some(s) = &self.sprt {
            s.check().map_err(CompareError::Options)?;
        }
        Ok(())
    }
}
