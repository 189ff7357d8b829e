//! The paired bootstrap of a mean difference.
//!
//! The pairs (one seed, baseline and candidate) are resampled with replacement, so the
//! correlation between the two sides of a seed is kept. Resampling draws from the RNG it is
//! handed, in a fixed order, and sums in index order: the same seed gives the same bits.

use rand::{Rng, RngExt};

/// The bootstrap distribution of the mean of paired differences.
#[derive(Clone, Debug, PartialEq)]
pub struct PairedBootstrap {
    /// Number of pairs.
    pub pairs: usize,
    /// The observed mean difference.
    pub mean_difference: f64,
    /// The resampled means, sorted.
    means: Vec<f64>,
}

impl PairedBootstrap {
    /// Number of resamples.
    pub fn resamples(&self) -> usize {
        self.means.len()
    }

    /// The percentile interval `(low, high)` at `confidence` (two-sided, quantiles by linear
    /// interpolation between order statistics).
    pub fn interval(&self, confidence: f64) -> (f64, f64) {
        let tail = (1.0 - confidence) / 2.0;
        (self.quantile(tail), self.quantile(1.0 - tail))
    }

    /// Two-sided-equivalent p-value that the mean difference lies above `boundary`:
    /// `2 · (1 + #{resampled means ≤ boundary}) / (B + 1)`, at most 1. It is below `α` when
    /// the `1 − α` percentile interval lies above `boundary`.
    pub fn p_above(&self, boundary: f64) -> f64 {
        let not_above = self.means.partition_point(|&m| m <= boundary);
        self.p_of(not_above)
    }

    /// Two-sided-equivalent p-value that the mean difference lies below `boundary` (the
    /// mirror of [`PairedBootstrap::p_above`]).
    pub fn p_below(&self, boundary: f64) -> f64 {
        let not_below = self.means.len() - self.means.partition_point(|&m| m < boundary);
        self.p_of(not_below)
    }

    fn p_of(&self, count_on_the_other_side: usize) -> f64 {
        (2.0 * (1.0 + count_on_the_other_side as f64) / (self.means.len() as f64 + 1.0)).min(1.0)
    }

    fn quantile(&self, q: f64) -> f64 {
        let b = self.means.len();
        if b == 1 {
            return self.means[0];
        }
        let h = (b - 1) as f64 * q.clamp(0.0, 1.0);
        let i = h.floor() as usize;
        let j = (i + 1).min(b - 1);
        self.means[i] + (h - i as f64) * (self.means[j] - self.means[i])
    }
}

/// Resamples the paired `differences` (candidate − baseline, one per seed) `resamples`
/// times. `None` when there is no difference to resample or `resamples` is 0.
pub fn paired_bootstrap<R: Rng + ?Sized>(differences: &[f64], resamples: usize, rng: &mut R) -> Option<PairedBootstrap> {
    let n = differences.len();
    if n == 0 || resamples == 0 {
        return None;
    }
    let mean_difference = differences.iter().sum::<f64>() / n as f64;
    let mut means = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        let mut sum = 0.0;
        for _ in 0..n {
            sum += differences[rng.random_range(0..n)];
        }
        means.push(sum / n as f64);
    }
    means.sort_by(f64::total_cmp);
    Some(PairedBootstrap { pairs: n, mean_difference, means })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::stream_rng;

    fn boot(d: &[f64], seed: u64) -> PairedBootstrap {
        paired_bootstrap(d, 10_000, &mut stream_rng(seed, "test")).expect("differences")
    }

    #[test]
    fn is_deterministic_for_a_seed() {
        let d = [0.1, -0.2, 0.3, 0.05, 0.0, 0.4, -0.1];
        let (a, b) = (boot(&d, 7), boot(&d, 7));
        assert_eq!(a.interval(0.95).0.to_bits(), b.interval(0.95).0.to_bits());
        assert_eq!(a, b);
        assert_ne!(a, boot(&d, 8), "another seed, other resamples");
    }

    #[test]
    fn a_constant_shift_is_significant_and_no_shift_is_not() {
        let shifted = boot(&[0.002; 10], 1);
        assert!(shifted.p_above(0.0) < 0.001, "{}", shifted.p_above(0.0));
        assert_eq!(shifted.p_below(0.0), 1.0);
        // Beyond a margin larger than the shift it is not.
        assert_eq!(shifted.p_above(0.003), 1.0);
        let none = boot(&[0.0; 10], 1);
        assert_eq!((none.p_above(0.0), none.p_below(0.0)), (1.0, 1.0));
        assert_eq!(none.interval(0.95), (0.0, 0.0));
    }

    #[test]
    fn interval_covers_the_mean_of_noisy_differences() {
        let d: Vec<f64> = (0..40).map(|i| ((i * 37 % 17) as f64 - 8.0) * 0.01).collect();
        let b = boot(&d, 3);
        let (lo, hi) = b.interval(0.95);
        assert!(lo < b.mean_difference && b.mean_difference < hi, "({lo}, {hi}) around {}", b.mean_difference);
        assert!(b.p_above(0.0) > 0.05 && b.p_below(0.0) > 0.05);
        assert!(paired_bootstrap(&[], 10, &mut stream_rng(1, "x")).is_none());
    }
}
