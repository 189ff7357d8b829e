//! Batch statistics, and the seeds an experiment reports on.

use serde::{Deserialize, Serialize};

/// Wilson score interval for `successes` out of `n` at 95 % confidence: `(low, high)`.
pub fn wilson_95(successes: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let n_f = n as f64;
    let p = successes as f64 / n_f;
    let denom = 1.0 + z * z / n_f;
    let centre = (p + z * z / (2.0 * n_f)) / denom;
    let half = z * ((p * (1.0 - p) / n_f) + z * z / (4.0 * n_f * n_f)).sqrt() / denom;
    // At p = 0 and p = 1 the bound on that side is exactly 0 or 1 (rounding would miss it).
    let lo = if successes == 0 { 0.0 } else { (centre - half).max(0.0) };
    let hi = if successes >= n { 1.0 } else { (centre + half).min(1.0) };
    (lo, hi)
}

/// Two-sided 97.5 % quantiles of Student's t for 1..=30 degrees of freedom.
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
];

/// The mean of `values` with its 95 % t interval: `(mean, low, high)`; the interval is the
/// mean itself for one value and `NaN`s for none.
pub fn mean_t_95(values: &[f64]) -> (f64, f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, mean, mean);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let t = T_975.get(n - 2).copied().unwrap_or(1.96 + 2.4 / n as f64);
    let half = t * (var / n as f64).sqrt();
    (mean, mean - half, mean + half)
}

/// The root mean square of `values` with a 95 % percentile-bootstrap interval (`resamples`
/// resamples drawn from `rng`): `(rms, low, high)`; `NaN`s for no values.
pub fn rms_bootstrap_95(values: &[f64], resamples: usize, rng: &mut ct_types::SimRng) -> (f64, f64, f64) {
    use rand::RngExt;
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let value = (values.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    let mut boots: Vec<f64> = (0..resamples.max(1)).map(|_| ((0..n).map(|_| values[rng.random_range(0..n)].powi(2)).sum::<f64>() / n as f64).sqrt()).collect();
    boots.sort_by(f64::total_cmp);
    let at = |p: f64| boots[((p * (boots.len() - 1) as f64).round() as usize).min(boots.len() - 1)];
    (value, at(0.025), at(0.975))
}

/// A rate with its 95 % Wilson interval.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RateCi {
    /// Successes.
    pub k: usize,
    /// Trials.
    pub n: usize,
    /// `100 k / n` (0 when nothing was tried).
    pub percent: f64,
    /// 95 % Wilson interval, percent.
    pub ci95_percent: [f64; 2],
}

impl RateCi {
    /// `k` of `n`.
    pub fn of(k: usize, n: usize) -> Self {
        let (lo, hi) = wilson_95(k, n);
        Self { k, n, percent: if n == 0 { 0.0 } else { 100.0 * k as f64 / n as f64 }, ci95_percent: [100.0 * lo, 100.0 * hi] }
    }

    /// `k/n = p % (lo–hi)`.
    pub fn text(&self) -> String {
        if self.n == 0 {
            return "— (none)".into();
        }
        format!("{}/{} = {:.1} % ({:.1}–{:.1})", self.k, self.n, self.percent, self.ci95_percent[0], self.ci95_percent[1])
    }
}

/// The seeds and what they were used for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedUse {
    /// The seeds every reported figure comes from.
    pub evaluation: Vec<u64>,
    /// The seeds methods and constants were tuned on (not used here).
    pub development: Vec<u64>,
    /// Seeds of earlier reports (not used here).
    pub earlier_reports: Vec<u64>,
    /// Evaluation seeds that are development or earlier-report seeds (their figures are not
    /// out of sample).
    pub warnings: Vec<String>,
}

impl SeedUse {
    /// The use of `evaluation` beside the cell's development and earlier-report seeds.
    pub fn of(evaluation: &[u64], development: &[u64], earlier: &[u64]) -> Self {
        let mut warnings = Vec::new();
        for s in evaluation {
            if development.contains(s) {
                warnings.push(format!("seed {s} is a development seed: its figures are in-sample, not an evaluation"));
            } else if earlier.contains(s) {
                warnings.push(format!("seed {s} was used for an earlier report"));
            }
        }
        Self { evaluation: evaluation.to_vec(), development: development.to_vec(), earlier_reports: earlier.to_vec(), warnings }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_reference_values() {
        // 9 of 10: (0.596, 0.982), a standard textbook value.
        let (lo, hi) = wilson_95(9, 10);
        assert!((lo - 0.5958).abs() < 1e-3 && (hi - 0.9821).abs() < 1e-3, "{lo} {hi}");
        let (lo, hi) = wilson_95(10, 10);
        assert!((lo - 0.7225).abs() < 1e-3 && hi == 1.0, "{lo} {hi}");
        let (lo, hi) = wilson_95(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-3, "{lo} {hi}");
    }

    #[test]
    fn t_interval_and_bootstrap() {
        let (m, lo, hi) = mean_t_95(&[1.0, 2.0, 3.0, 4.0]);
        // s = 1.291, t(3) = 3.182: half-width 2.054.
        assert!((m - 2.5).abs() < 1e-12 && (lo - 0.446).abs() < 1e-3 && (hi - 4.554).abs() < 1e-3, "{lo} {hi}");
        let mut rng = ct_types::stream_rng(1, "test");
        let (r, lo, hi) = rms_bootstrap_95(&[3.0, 4.0, 3.0, 4.0], 200, &mut rng);
        assert!((r - 12.5f64.sqrt()).abs() < 1e-12 && lo <= r && r <= hi && lo >= 3.0 && hi <= 4.0, "{r} {lo} {hi}");
    }
}
