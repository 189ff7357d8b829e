//! Paired validation for celltwin: does a candidate (a changed algorithm, a new build) do
//! worse than its baseline on the same seeds? The statistics behind `celltwin compare`.
//!
//! Both sides run the same episodes: the same derived seeds, so the same parts, heaps, belts
//! and sensor noise. [`compare()`] pairs their [`EpisodeRecord`]s seed by seed within each
//! cell, world and condition set and reports, per group:
//!
//! - each side's success rate with its Wilson interval, the paired difference with
//!   Newcombe's interval and the exact McNemar test on the seeds that flipped;
//! - every metric both sides measured (and the collision count): means, the paired mean
//!   difference with a seeded bootstrap interval, an exact sign test;
//! - the seeds that flipped, with each side's outcome and a command line to replay them;
//! - optionally Wald's SPRT on the discordant seeds: when a run of both could have stopped.
//!
//! A gate turns that into one answer, [`CompareReport::regressed`]: something regressed when
//! its test says "worse" (beyond its margin, if one is given) at the family-wise level
//! `alpha` after Holm's correction over every gated test of every group.
//!
//! # Brief overview
//! - [`Batch`]: one side's records, label and batch seed; [`Batch::from_jsonl`] parses an
//!   `episodes.jsonl`, naming file and line on error.
//! - [`compare()`]: `compare(&baseline, &candidate, &options)` with [`CompareOptions`] →
//!   [`CompareReport`], or a [`CompareError`] (different cells or worlds, duplicate seeds,
//!   no shared seed...).
//! - [`CompareReport::to_json`], [`CompareReport::markdown`], [`CompareReport::html`],
//!   [`CompareReport::table`], [`plot_png`] / [`render_png`]: the renderings.
//! - [`mod@direction`]: the one table of which way is better for each metric.
//! - [`stats`]: Wilson, exact binomial tails, McNemar and sign tests, Newcombe's paired
//!   interval, the paired bootstrap, Holm, SPRT — each usable alone; [`Sprt`] takes one
//!   pair at a time, for a run of both sides that stops when the test decides.
//!
//! # Example
//! ```
//! use ct_episode::{CellKind, EpisodeDetail, EpisodeRecord, Outcome, PickDetail};
//! use ct_validate::{Batch, CompareOptions, compare};
//!
//! let record = |k: usize, success: bool| {
//!     let mut r = EpisodeRecord::new(k, ct_episode::episode_seed(7, k), "kr16_stereo", CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail::default()));
//!     r.finish(if success { Outcome::Success } else { Outcome::Missed }, None);
//!     r
//! };
//! let baseline = Batch::new("base", (0..20).map(|k| record(k, true)).collect()).with_batch_seed(7);
//! let candidate = Batch::new("cand", (0..20).map(|k| record(k, k % 2 == 0)).collect()).with_batch_seed(7);
//! let report = compare(&baseline, &candidate, &CompareOptions::default())?;
//! assert!(report.regressed()); // ten seeds lost, none gained: McNemar p = 0.002
//! assert_eq!(report.groups[0].flips.len(), 10);
//! # Ok::<(), ct_validate::CompareError>(())
//! ```
//!
//! # Design decisions
//! - Pairs, not two samples: the seed fixes the situation, so the paired tests (McNemar,
//!   paired bootstrap) see only the pipeline's effect and need far fewer episodes.
//! - The gate uses p-values so that Holm's correction can be applied: with a dozen metrics
//!   per cell, uncorrected 95 % intervals would raise a false alarm on many harmless
//!   changes. Tests where no pair differs cannot reject and are left out of the family
//!   (Tarone's argument); the report says how many tests the family had.
//! - With a non-inferiority margin the success gate asks "is the candidate worse by more
//!   than the margin?" (Newcombe interval entirely below −margin). Whether non-inferiority
//!   is *shown* (interval entirely above −margin) is reported beside it, not gated: on a few
//!   dozen episodes it almost never is.
//! - Determinism: ordered maps only, one seeded bootstrap stream per group and metric, no
//!   wall-clock time in any output.
//!
//! # Limitations
//! - Only recorded batches are compared; running both pipelines (and stopping early on the
//!   SPRT) is for the caller, which hands [`compare()`] the two record sets.
//! - A metric measured only on some episodes (grasp error when the part was reached) is
//!   compared on the pairs where both sides measured it, which favours a side that fails
//!   more; the report says so.
//! - The bootstrap is anti-conservative on a handful of pairs: metrics measured on fewer
//!   than [`CompareOptions::min_metric_pairs`] pairs are reported, not gated.

pub mod batch;
pub mod compare;
pub mod direction;
pub mod error;
pub mod options;
pub mod pairing;
pub mod report;
pub mod stats;
#[cfg(test)]
mod testing;

pub use batch::Batch;
pub use compare::{compare, replay_command};
pub use direction::{Direction, direction};
pub use error::CompareError;
pub use options::{CompareOptions, Correction};
pub use report::{CompareReport, Verdict, plot_png, render_png};
pub use stats::{Sprt, SprtDecision, SprtOptions};

#[doc(no_inline)]
pub use ct_episode::EpisodeRecord;
