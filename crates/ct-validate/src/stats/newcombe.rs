//! Newcombe's hybrid score interval for the difference of two paired success rates
//! (Newcombe 1998, method 10), and the p-value of the non-inferiority gate built on it.
//!
//! The difference is *candidate − baseline*: negative when the candidate succeeds less.

use serde::Serialize;

use super::normal::{two_sided_z, z_quantile};
use super::wilson::wilson;

/// The paired 2×2 table of successes over the same seeds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct PairedTable {
    /// Both succeeded.
    pub both: usize,
    /// Only the baseline succeeded (the candidate lost the seed).
    pub baseline_only: usize,
    /// Only the candidate succeeded (the candidate gained the seed).
    pub candidate_only: usize,
    /// Both failed.
    pub neither: usize,
}

impl PairedTable {
    /// Number of pairs.
    pub fn pairs(&self) -> usize {
        self.both + self.baseline_only + self.candidate_only + self.neither
    }

    /// Baseline successes.
    pub fn baseline_successes(&self) -> usize {
        self.both + self.baseline_only
    }

    /// Candidate successes.
    pub fn candidate_successes(&self) -> usize {
        self.both + self.candidate_only
    }

    /// The observed difference of the rates, candidate − baseline (0 with no pairs).
    pub fn difference(&self) -> f64 {
        let n = self.pairs();
        if n == 0 {
            return 0.0;
        }
        (self.candidate_only as f64 - self.baseline_only as f64) / n as f64
    }
}

/// Newcombe's method-10 interval `(low, high)` for candidate − baseline at `confidence`.
///
/// It combines the Wilson intervals of the two marginal rates, square-and-add, with the
/// correlation of the pairs (the phi coefficient, with Newcombe's continuity correction
/// when it is positive; 0 when a margin is empty). No pairs give (−1, 1).
pub fn newcombe_paired_difference(t: &PairedTable, confidence: f64) -> (f64, f64) {
    newcombe_at_z(t, two_sided_z(confidence))
}

/// [`newcombe_paired_difference`] at the two-sided normal quantile `z`.
fn newcombe_at_z(t: &PairedTable, z: f64) -> (f64, f64) {
    let n = t.pairs();
    if n == 0 {
        return (-1.0, 1.0);
    }
    let n_f = n as f64;
    let (sb, sc) = (t.baseline_successes(), t.candidate_successes());
    let (pb, pc) = (sb as f64 / n_f, sc as f64 / n_f);
    let (lb, ub) = wilson(sb, n, z);
    let (lc, uc) = wilson(sc, n, z);
    let phi = phi(t);
    let d = pc - pb;
    let lower = d - ((pc - lc).powi(2) - 2.0 * phi * (pc - lc) * (ub - pb) + (ub - pb).powi(2)).max(0.0).sqrt();
    let upper = d + ((uc - pc).powi(2) - 2.0 * phi * (uc - pc) * (pb - lb) + (pb - lb).powi(2)).max(0.0).sqrt();
    (lower.max(-1.0), upper.min(1.0))
}

/// The correlation of the paired outcomes as Newcombe corrects it.
fn phi(t: &PairedTable) -> f64 {
    let n = t.pairs() as f64;
    let (a, b, c, d) = (t.both as f64, t.baseline_only as f64, t.candidate_only as f64, t.neither as f64);
    let margins = (a + b) * (c + d) * (a + c) * (b + d);
    if margins == 0.0 {
        return 0.0;
    }
    let cross = a * d - b * c;
    let corrected = if cross > n / 2.0 {
        cross - n / 2.0
    } else if cross >= 0.0 {
        0.0
    } else {
        cross
    };
    corrected / margins.sqrt()
}

/// The smallest `α` for which the two-sided `1 − α` Newcombe interval lies entirely below
/// `threshold` (its upper bound < `threshold`): the p-value of "candidate − baseline is
/// below `threshold`". 1 when the observed difference is not below it.
///
/// Found by bisection on `α` (the upper bound grows as `α` shrinks), to 1e-15.
pub fn newcombe_p_upper_below(t: &PairedTable, threshold: f64) -> f64 {
    if t.pairs() == 0 || t.difference() >= threshold {
        return 1.0;
    }
    // z from α directly (not through 1 − α, which rounds to 1 for tiny α).
    let upper_at = |alpha: f64| newcombe_at_z(t, -z_quantile(alpha / 2.0)).1;
    // upper_at(α) is the difference at α = 1 and grows to 1 as α → 0; α = 0 is never
    // evaluated (z = ∞).
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if upper_at(mid) < threshold {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(both: usize, baseline_only: usize, candidate_only: usize, neither: usize) -> PairedTable {
        PairedTable { both, baseline_only, candidate_only, neither }
    }

    #[test]
    fn matches_the_textbook_example() {
        // Fagerland, Lydersen & Laake, "Statistical Analysis of Contingency Tables", ch. 8
        // (Cavo et al. 2012): rows 59 6 / 16 80, p1 − p2 = −0.0621 (−0.1186 to −0.0046).
        // Here rows are the baseline, so candidate − baseline is its mirror image.
        let t = table(59, 6, 16, 80);
        let (lo, hi) = newcombe_paired_difference(&t, 0.95);
        assert!((t.difference() - 0.0621).abs() < 1e-4);
        assert!((lo - 0.0046).abs() < 1e-4 && (hi - 0.1186).abs() < 1e-4, "({lo}, {hi})");
    }

    #[test]
    fn no_difference_is_centred_on_zero() {
        let t = table(7, 0, 0, 3);
        let (lo, hi) = newcombe_paired_difference(&t, 0.95);
        assert!(lo < 0.0 && hi > 0.0, "({lo}, {hi})");
        assert_eq!(newcombe_paired_difference(&PairedTable::default(), 0.95), (-1.0, 1.0));
    }

    #[test]
    fn p_value_inverts_the_interval() {
        // Candidate loses 8 of 20 seeds it used to win.
        let t = table(10, 8, 0, 2);
        let p = newcombe_p_upper_below(&t, -0.05);
        assert!(p > 0.0 && p < 0.05, "{p}");
        // At exactly that level the upper bound sits on the threshold.
        let (_, hi) = newcombe_paired_difference(&t, 1.0 - p);
        assert!((hi + 0.05).abs() < 1e-9, "{hi}");
        // Not below the threshold at all: p = 1.
        assert_eq!(newcombe_p_upper_below(&table(10, 0, 0, 2), -0.05), 1.0);
    }
}
