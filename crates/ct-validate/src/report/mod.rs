//! What a comparison found, as plain data ([`CompareReport`]), and its renderings: JSON,
//! Markdown, self-contained HTML, a stdout table and a PNG plot.

mod document;
mod format;
mod html;
mod markdown;
mod plot;
mod table;

use ct_episode::Outcome;
use serde::Serialize;

pub(crate) use format::{format_p, format_value};
pub use plot::{plot_png, render_png};

use crate::direction::Direction;
use crate::options::{CompareOptions, Correction};
use crate::pairing::GroupKey;
use crate::stats::{PairedTable, SprtResult};

/// The format tag written at the top of `compare.json`.
pub const FORMAT: &str = "celltwin-compare/1";

/// The result of [`crate::compare()`]: every group's statistics and the gate's verdict.
///
/// Contains no wall-clock time: two comparisons of the same files give the same report,
/// byte for byte, in every rendering.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CompareReport {
    /// [`FORMAT`].
    pub format: &'static str,
    /// The baseline batch.
    pub baseline: Side,
    /// The candidate batch.
    pub candidate: Side,
    /// The options the comparison ran with.
    pub options: CompareOptions,
    /// One entry per cell, world and condition set with at least one pair, in key order.
    pub groups: Vec<GroupReport>,
    /// Groups that only one side ran (no pair).
    pub unpaired_groups: Vec<UnpairedGroup>,
    /// The gate: which tests were run, which regressed.
    pub gate: Gate,
    /// What a reader should know to read the numbers right.
    pub notes: Vec<String>,
}

impl CompareReport {
    /// Whether anything regressed significantly (the comparison's exit status 1).
    pub fn regressed(&self) -> bool {
        self.gate.regressed
    }

    /// The report as pretty JSON (`compare.json`), ending with a newline.
    pub fn to_json(&self) -> String {
        // Every number in the report is finite (intervals and means of non-empty sets), so
        // serialisation cannot fail; an empty object would be a bug, not bad input.
        serde_json::to_string_pretty(self).map(|s| s + "\n").unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}\n"))
    }

    /// The report in Markdown (`compare.md`); the plot is referenced as `compare.png`.
    pub fn markdown(&self) -> String {
        markdown::render(self, Some("compare.png"))
    }

    /// The report as one self-contained HTML page (`compare.html`), the plot embedded.
    pub fn html(&self) -> String {
        html::render(self, render_png(self).ok().as_deref())
    }

    /// A short plain-text table for the terminal.
    pub fn table(&self) -> String {
        table::render(self)
    }
}

/// One side of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Side {
    /// Where its records came from.
    pub label: String,
    /// Its batch seed, when known and consistent with every record's seed.
    pub batch_seed: Option<u64>,
    /// Records read.
    pub records: usize,
    /// The pipelines its records name.
    pub pipelines: Vec<String>,
}

/// A group only one side ran.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UnpairedGroup {
    /// The group.
    pub key: GroupKey,
    /// Its name, `cell/condition_set`.
    pub group: String,
    /// Seeds the baseline ran in it.
    pub baseline_seeds: usize,
    /// Seeds the candidate ran in it.
    pub candidate_seeds: usize,
}

/// The comparison of one cell, world and condition set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupReport {
    /// The group.
    pub key: GroupKey,
    /// Its name, `cell/condition_set`.
    pub group: String,
    /// Seeds run by both sides.
    pub pairs: usize,
    /// Seeds only the baseline ran (not compared).
    pub baseline_only_seeds: usize,
    /// Seeds only the candidate ran (not compared).
    pub candidate_only_seeds: usize,
    /// Success rates and their paired difference.
    pub success: SuccessComparison,
    /// Every metric measured by both sides of at least one pair, by name.
    pub metrics: Vec<MetricComparison>,
    /// The seeds whose success flipped, in the order the baseline ran them.
    pub flips: Vec<Flip>,
    /// Wald's SPRT on the discordant pairs, when asked for.
    pub sprt: Option<SprtResult>,
}

/// A success rate with its Wilson interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub successes: usize,
    /// Episodes.
    pub episodes: usize,
    /// `successes / episodes`.
    pub rate: f64,
    /// Wilson score interval at the report's confidence.
    pub interval: [f64; 2],
}

/// The success rates of the two sides over the pairs of a group.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SuccessComparison {
    /// The baseline's rate over the pairs.
    pub baseline: Rate,
    /// The candidate's rate over the same seeds.
    pub candidate: Rate,
    /// The paired table (concordant and discordant seeds).
    pub table: PairedTable,
    /// Candidate − baseline, rate points.
    pub difference: f64,
    /// Newcombe's paired interval of the difference at the report's confidence.
    pub difference_interval: [f64; 2],
    /// Exact two-sided McNemar p on the discordant seeds (1 when there are none).
    pub mcnemar_p: f64,
    /// The non-inferiority margin, when given.
    pub margin: Option<f64>,
    /// With a margin: whether non-inferiority is shown (the interval's lower bound is above
    /// `−margin`). Information only; the gate asks the weaker question of a regression
    /// beyond the margin.
    pub non_inferiority_shown: Option<bool>,
    /// The gate's test of this rate.
    pub test: Test,
}

/// How one metric changed over the pairs that measured it on both sides.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricComparison {
    /// The metric's name (`collisions` is the records' collision count).
    pub name: String,
    /// Which way is better.
    pub direction: Direction,
    /// Pairs where both sides measured it.
    pub pairs: usize,
    /// Baseline mean over those pairs.
    pub baseline_mean: f64,
    /// Candidate mean over the same pairs.
    pub candidate_mean: f64,
    /// Mean of the paired differences, candidate − baseline.
    pub mean_difference: f64,
    /// Paired bootstrap percentile interval of the mean difference.
    pub interval: [f64; 2],
    /// Pairs where the candidate's value is higher.
    pub candidate_higher: usize,
    /// Pairs where it is lower.
    pub candidate_lower: usize,
    /// Exact sign test on those (two-sided; ties dropped).
    pub sign_test_p: f64,
    /// The margin the gate allows this metric, in its unit (0 when none was given).
    pub margin: f64,
    /// The gate's test of this metric.
    pub test: Test,
}

/// One test of the gate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Test {
    /// Whether it is part of the gate's family.
    pub gated: bool,
    /// Why not, when it is not.
    pub not_gated_because: Option<String>,
    /// Its p-value for "worse (beyond the margin)", before correction.
    pub p: f64,
    /// After the family's correction (gated tests only).
    pub adjusted_p: Option<f64>,
    /// What it says.
    pub verdict: Verdict,
}

/// What a test says about the candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Significantly worse (beyond the margin), after correction: fails the gate.
    Regressed,
    /// Worse on average, not significantly (or within the margin).
    Worse,
    /// No difference on any pair (or none on average).
    Unchanged,
    /// Better on average, not significantly.
    Better,
    /// Significantly better (uncorrected, on at least the gated number of pairs; information
    /// only).
    Improved,
    /// A metric without a better direction.
    Informational,
}

impl Verdict {
    /// The verdict as written in tables.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Regressed => "REGRESSED",
            Verdict::Worse => "worse (n.s.)",
            Verdict::Unchanged => "unchanged",
            Verdict::Better => "better (n.s.)",
            Verdict::Improved => "improved",
            Verdict::Informational => "info",
        }
    }
}

/// A seed whose success flipped.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Flip {
    /// The shared seed.
    pub seed: u64,
    /// `lost` (success → failure) or `gained` (failure → success).
    pub change: FlipChange,
    /// The baseline's episode.
    pub baseline: FlipSide,
    /// The candidate's episode.
    pub candidate: FlipSide,
}

/// Which way a seed flipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FlipChange {
    /// The baseline succeeded, the candidate failed.
    Lost,
    /// The baseline failed, the candidate succeeded.
    Gained,
}

/// One side of a flipped seed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlipSide {
    /// Episode index in its batch.
    pub episode: usize,
    /// How it ended.
    pub outcome: Outcome,
    /// Why it failed.
    pub failure_reason: Option<String>,
    /// Its pipeline.
    pub pipeline: String,
    /// A command line that reruns it (with that side's build), when the batch seed is known.
    pub replay: Option<String>,
}

/// The gate: the family of tests and its verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gate {
    /// The correction applied.
    pub correction: Correction,
    /// Family-wise level.
    pub alpha: f64,
    /// Tests in the family.
    pub tests: usize,
    /// Directional tests left out because the two sides did not differ on any pair (such a
    /// test cannot reject).
    pub without_difference: usize,
    /// Directional metrics left out for too few pairs.
    pub too_few_pairs: usize,
    /// What regressed.
    pub regressions: Vec<Regression>,
    /// Whether anything did.
    pub regressed: bool,
}

/// One significant regression.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Regression {
    /// `cell/condition_set`.
    pub group: String,
    /// `success rate` or the metric's name.
    pub what: String,
    /// The numbers behind it, in words.
    pub detail: String,
}
