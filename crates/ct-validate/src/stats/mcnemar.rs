//! The exact McNemar test on discordant pairs, and the exact sign test (the same test on
//! the signs of paired differences).

use super::binomial::lower_tail;

/// Exact two-sided McNemar p-value for `b` and `c` discordant pairs (pairs where only the
/// baseline succeeded, and pairs where only the candidate did).
///
/// Under the null hypothesis a discordant pair goes either way with probability ½, so
/// `min(b, c)` is a `Binomial(b + c, ½)` tail: `p = min(1, 2 · P(X ≤ min(b, c)))`. With no
/// discordant pair there is no evidence either way: `p = 1`.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    (2.0 * lower_tail(b.min(c), n, 0.5)).min(1.0)
}

/// Exact two-sided sign test: `negative` and `positive` are the counts of paired
/// differences below and above zero (zeros are dropped beforehand). The same binomial test
/// as [`mcnemar_exact`].
pub fn sign_test(negative: u64, positive: u64) -> f64 {
    mcnemar_exact(negative, positive)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(b: u64, c: u64, expected: f64) {
        let p = mcnemar_exact(b, c);
        assert!((p - expected).abs() < 1e-12, "mcnemar({b}, {c}) = {p}, expected {expected}");
        assert_eq!(p, mcnemar_exact(c, b), "symmetric");
    }

    #[test]
    fn matches_known_values() {
        check(1, 9, 0.021_484_375);
        check(0, 0, 1.0);
        check(5, 5, 1.0);
        check(0, 6, 0.031_25);
        check(0, 5, 0.0625);
        check(2, 8, 0.109_375);
        check(0, 1, 1.0);
    }

    #[test]
    fn sign_test_is_the_same_binomial_test() {
        assert_eq!(sign_test(1, 9), mcnemar_exact(1, 9));
    }
}
