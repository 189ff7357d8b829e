//! Holm's step-down correction for a family of tests.

/// Holm-adjusted p-values, in the order of `p`: sort ascending, multiply the `j`-th
/// smallest (from 0) by `m − j`, carry the running maximum, cap at 1. A test is rejected at
/// family-wise level `α` when its adjusted p-value is below `α`.
///
/// Ties keep their input order, so the result does not depend on sorting details.
pub fn holm_adjusted(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let mut adjusted = vec![1.0; m];
    let mut running = 0.0_f64;
    for (j, &i) in order.iter().enumerate() {
        running = running.max(((m - j) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_worked_example() {
        // p = 0.01, 0.04, 0.03, 0.005 → sorted 0.005 0.01 0.03 0.04 × 4 3 2 1
        // = 0.02 0.03 0.06 0.04 → running max 0.02 0.03 0.06 0.06.
        let adj = holm_adjusted(&[0.01, 0.04, 0.03, 0.005]);
        let expected = [0.03, 0.06, 0.06, 0.02];
        for (a, e) in adj.iter().zip(expected) {
            assert!((a - e).abs() < 1e-12, "{adj:?}");
        }
        assert!(holm_adjusted(&[]).is_empty());
        assert_eq!(holm_adjusted(&[0.7]), vec![0.7]);
        assert_eq!(holm_adjusted(&[0.6, 0.9]), vec![1.0, 1.0]);
    }
}
