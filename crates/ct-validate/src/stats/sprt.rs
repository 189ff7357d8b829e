//! Wald's sequential probability ratio test on the discordant pairs.
//!
//! Only the pairs where exactly one side succeeded carry information about which side is
//! better. Among those, let `q` be the probability that the *candidate* is the one that
//! succeeded. H0: `q = ½` (no difference); H1: `q = q₁ < ½` (the candidate loses more, e.g.
//! `q₁ = ¼`: it loses three discordant pairs in four). The log-likelihood ratio moves by
//! `ln(q₁/½)` on a candidate win and `ln((1 − q₁)/½)` on a loss; the test stops when it
//! crosses `ln((1 − β)/α)` (accept H1: the candidate is worse) or `ln(β/(1 − α))` (accept H0).

use serde::Serialize;

/// The parameters of the test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SprtOptions {
    /// `q₁`: probability that the candidate wins a discordant pair under H1, in (0, ½).
    pub p1: f64,
    /// Type I error (declaring a regression that is not there), in (0, ½).
    pub alpha: f64,
    /// Type II error (missing a regression of size `p1`), in (0, ½).
    pub beta: f64,
}

impl Default for SprtOptions {
    fn default() -> Self {
        Self { p1: 0.25, alpha: 0.05, beta: 0.10 }
    }
}

impl SprtOptions {
    /// Why the options are not usable, if they are not.
    pub fn check(&self) -> Result<(), String> {
        let open = |x: f64| x > 0.0 && x < 0.5;
        if !open(self.p1) {
            return Err(format!("SPRT p1 must be in (0, 0.5) (the candidate loses more under H1), got {}", self.p1));
        }
        if !open(self.alpha) || !open(self.beta) {
            return Err(format!("SPRT alpha and beta must be in (0, 0.5), got {} and {}", self.alpha, self.beta));
        }
        Ok(())
    }
}

/// What the test decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SprtDecision {
    /// Accepted H1: the candidate loses discordant pairs at rate `1 − p1` or worse.
    CandidateWorse,
    /// Accepted H0: no regression as large as H1's.
    NoRegression,
    /// Neither bound was crossed by the last pair.
    Undecided,
}

/// The outcome of the test over a sequence of pairs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SprtResult {
    /// The decision.
    pub decision: SprtDecision,
    /// 1-based index, among all pairs in order, of the pair at which it stopped (`None`
    /// when undecided).
    pub stopped_at_pair: Option<usize>,
    /// Discordant pairs seen up to the stop (or in all, when undecided).
    pub discordant_seen: usize,
    /// Of those, the ones the candidate won.
    pub candidate_wins: usize,
    /// The log-likelihood ratio at the stop (or at the end).
    pub llr: f64,
    /// The bound that accepts H1, `ln((1 − β)/α)`.
    pub upper_bound: f64,
    /// The bound that accepts H0, `ln(β/(1 − α))`.
    pub lower_bound: f64,
}

/// The test run one pair at a time, for a caller that runs both sides and stops when it
/// decides.
#[derive(Clone, Debug, PartialEq)]
pub struct Sprt {
    win: f64,
    loss: f64,
    pairs: usize,
    result: SprtResult,
}

impl Sprt {
    /// A test that has seen no pair.
    pub fn new(options: &SprtOptions) -> Self {
        let upper_bound = ((1.0 - options.beta) / options.alpha).ln();
        let lower_bound = (options.beta / (1.0 - options.alpha)).ln();
        Self {
            win: (options.p1 / 0.5).ln(),
            loss: ((1.0 - options.p1) / 0.5).ln(),
            pairs: 0,
            result: SprtResult { decision: SprtDecision::Undecided, stopped_at_pair: None, discordant_seen: 0, candidate_wins: 0, llr: 0.0, upper_bound, lower_bound },
        }
    }

    /// Adds the next pair (`None` concordant, `Some(candidate_won)` discordant) and returns
    /// the decision so far. Once decided, later pairs change nothing.
    pub fn push(&mut self, pair: Option<bool>) -> SprtDecision {
        if self.result.decision != SprtDecision::Undecided {
            return self.result.decision;
        }
        self.pairs += 1;
        let Some(candidate_won) = pair else { return SprtDecision::Undecided };
        let r = &mut self.result;
        r.discordant_seen += 1;
        if candidate_won {
            r.candidate_wins += 1;
            r.llr += self.win;
        } else {
            r.llr += self.loss;
        }
        if r.llr >= r.upper_bound {
            r.decision = SprtDecision::CandidateWorse;
        } else if r.llr <= r.lower_bound {
            r.decision = SprtDecision::NoRegression;
        }
        if r.decision != SprtDecision::Undecided {
            r.stopped_at_pair = Some(self.pairs);
        }
        r.decision
    }

    /// Where the test stands.
    pub fn result(&self) -> SprtResult {
        self.result
    }
}

/// Runs the test over `pairs` in order; each item is `None` for a concordant pair and
/// `Some(candidate_won)` for a discordant one.
pub fn sprt(pairs: impl IntoIterator<Item = Option<bool>>, options: &SprtOptions) -> SprtResult {
    let mut test = Sprt::new(options);
    for pair in pairs {
        if test.push(pair) != SprtDecision::Undecided {
            break;
        }
    }
    test.result()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_for_a_candidate_that_keeps_losing() {
        // Each loss adds ln 1.5 = 0.405; the bound ln(0.9/0.05) = 2.89 needs 8 losses.
        let pairs = (0..20).map(|i| if i % 2 == 0 { Some(false) } else { None });
        let r = sprt(pairs, &SprtOptions::default());
        assert_eq!(r.decision, SprtDecision::CandidateWorse);
        assert_eq!((r.discordant_seen, r.stopped_at_pair), (8, Some(15)));
    }

    #[test]
    fn accepts_no_regression_when_the_candidate_wins() {
        // Each win adds ln 0.5 = −0.693; the bound ln(0.1/0.95) = −2.25 needs 4 wins.
        let r = sprt([Some(true); 10], &SprtOptions::default());
        assert_eq!((r.decision, r.stopped_at_pair), (SprtDecision::NoRegression, Some(4)));
    }

    #[test]
    fn no_discordant_pair_decides_nothing() {
        let mut one_by_one = Sprt::new(&SprtOptions::default());
        assert_eq!(one_by_one.push(Some(true)), SprtDecision::Undecided);
        let r = sprt([None; 50], &SprtOptions::default());
        assert_eq!((r.decision, r.stopped_at_pair, r.llr), (SprtDecision::Undecided, None, 0.0));
        assert!(SprtOptions { p1: 0.6, ..Default::default() }.check().is_err());
        assert!(SprtOptions::default().check().is_ok());
    }
}
