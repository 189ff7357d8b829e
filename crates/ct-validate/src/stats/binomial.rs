//! Exact binomial tails, summed in log space so that large `n` neither overflows nor
//! underflows.

/// `P(X ≤ k)` for `X ~ Binomial(n, p)`.
///
/// The terms `C(n, i) pⁱ (1-p)ⁿ⁻ⁱ` are built by the ratio of successive terms in log space
/// and added with a running log-sum-exp, so the result is exact to rounding for any `n`.
pub fn lower_tail(k: u64, n: u64, p: f64) -> f64 {
    if k >= n {
        return 1.0;
    }
    if p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return 0.0;
    }
    let ln_ratio = (p / (1.0 - p)).ln();
    let mut ln_term = n as f64 * (1.0 - p).ln();
    let mut ln_sum = ln_term;
    for i in 0..k {
        ln_term += ((n - i) as f64 / (i + 1) as f64).ln() + ln_ratio;
        ln_sum = log_add(ln_sum, ln_term);
    }
    ln_sum.exp().min(1.0)
}

/// `P(X ≥ k)` for `X ~ Binomial(n, p)`.
pub fn upper_tail(k: u64, n: u64, p: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n {
        return 0.0;
    }
    // X ≥ k  ⇔  n − X ≤ n − k, and n − X ~ Binomial(n, 1 − p).
    lower_tail(n - k, n, 1.0 - p)
}

/// `ln(eᵃ + eᵇ)` without overflow.
fn log_add(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if lo == f64::NEG_INFINITY {
        return hi;
    }
    hi + (lo - hi).exp().ln_1p()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(k: u64, n: u64, p: f64, expected: f64) {
        let got = lower_tail(k, n, p);
        assert!((got - expected).abs() <= 1e-12 * expected.max(1e-300) + 1e-300, "P(X <= {k} | n={n}, p={p}) = {got:e}, expected {expected:e}");
    }

    #[test]
    fn matches_exact_fractions() {
        check(1, 10, 0.5, 11.0 / 1024.0);
        check(0, 6, 0.5, 1.0 / 64.0);
        check(5, 10, 0.5, 638.0 / 1024.0);
        check(10, 10, 0.5, 1.0);
        check(2, 5, 0.25, (243.0 + 405.0 + 270.0) / 1024.0);
    }

    #[test]
    fn large_n_stays_finite_and_accurate() {
        // P(X <= 0 | n = 2000, 1/2) = 2^-2000 underflows a double but the tail near the
        // middle must still be right: P(X <= 1000 | 2000) = 1/2 + P(X = 1000)/2.
        let mid = lower_tail(1000, 2000, 0.5);
        let pmf_mid = (0..1000).fold(0.0_f64, |acc, i| acc + ((2000 - i) as f64 / (i + 1) as f64).ln()) - 2000.0 * 2f64.ln();
        assert!((mid - (0.5 + pmf_mid.exp() / 2.0)).abs() < 1e-10, "{mid}");
        assert_eq!(lower_tail(0, 2000, 0.5), 0.0);
    }

    #[test]
    fn upper_tail_mirrors_the_lower() {
        assert!((upper_tail(9, 10, 0.5) - 11.0 / 1024.0).abs() < 1e-15);
        assert_eq!(upper_tail(0, 10, 0.3), 1.0);
        assert_eq!(upper_tail(11, 10, 0.3), 0.0);
    }
}
