//! The Wilson score interval of a success rate.

/// The Wilson score interval `(low, high)` for `successes` out of `n` at the two-sided
/// normal quantile `z` (1.959964 for 95 %, see [`super::two_sided_z`]). `n = 0` gives (0, 1).
///
/// At 0 and `n` successes the bound on that side is exactly 0 or 1.
pub fn wilson(successes: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = successes as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    let lo = if successes == 0 { 0.0 } else { (centre - half).max(0.0) };
    let hi = if successes >= n { 1.0 } else { (centre + half).min(1.0) };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::super::two_sided_z;
    use super::*;

    fn check(successes: usize, n: usize, confidence: f64, expected: (f64, f64)) {
        let (lo, hi) = wilson(successes, n, two_sided_z(confidence));
        assert!((lo - expected.0).abs() < 5e-5 && (hi - expected.1).abs() < 5e-5, "wilson({successes}/{n}, {confidence}) = ({lo}, {hi}), expected {expected:?}");
    }

    #[test]
    fn matches_reference_values() {
        check(9, 10, 0.95, (0.5958, 0.9821));
        check(10, 10, 0.95, (0.7225, 1.0));
        check(0, 10, 0.95, (0.0, 0.2775));
        check(8, 10, 0.95, (0.4902, 0.9433));
        check(81, 263, 0.95, (0.2553, 0.3662));
        check(81, 263, 0.90, (0.2633, 0.3566));
        check(0, 0, 0.95, (0.0, 1.0));
    }

    #[test]
    fn agrees_with_the_batch_summary() {
        for (s, n) in [(0, 1), (1, 1), (3, 7), (50, 100), (99, 100)] {
            let (a, b) = (wilson(s, n, two_sided_z(0.95)), ct_episode::stats::wilson_95(s, n));
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12, "{s}/{n}: {a:?} vs {b:?}");
        }
    }
}
