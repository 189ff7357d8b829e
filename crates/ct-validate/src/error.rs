//! What can go wrong before a comparison has anything to say.

/// Why two batches cannot be compared. Each message names the file (the batch's label).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// A line of `episodes.jsonl` is not an episode record.
    #[error("{file}:{line}: not an episode record: {message}")]
    Malformed {
        /// The batch's file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What the parser said.
        message: String,
    },
    /// A batch without any record.
    #[error("{file}: holds no episode records")]
    Empty {
        /// The batch's file.
        file: String,
    },
    /// The same seed twice in one batch (within one cell, world and condition set).
    #[error("{file}: seed {seed} appears twice in {group} (episodes {first} and {second}); a batch runs each seed once")]
    DuplicateSeed {
        /// The batch's file.
        file: String,
        /// The repeated seed.
        seed: u64,
        /// `cell/world/condition_set`.
        group: String,
        /// Episode index of the first occurrence.
        first: usize,
        /// Episode index of the second.
        second: usize,
    },
    /// The batches ran different cells or worlds.
    #[error("{baseline} and {candidate} are batches of different cells or worlds ({baseline_holds} vs {candidate_holds}): compare runs of the same world")]
    Mismatch {
        /// The baseline's file.
        baseline: String,
        /// The candidate's file.
        candidate: String,
        /// The baseline's `cell (world)` list.
        baseline_holds: String,
        /// The candidate's.
        candidate_holds: String,
    },
    /// No seed is in both batches.
    #[error("{baseline} and {candidate} share no seed ({baseline_seeds} and {candidate_seeds} seeds): nothing to pair; run both with the same --seed")]
    NoPairs {
        /// The baseline's file.
        baseline: String,
        /// The candidate's file.
        candidate: String,
        /// Seeds in the baseline.
        baseline_seeds: usize,
        /// Seeds in the candidate.
        candidate_seeds: usize,
    },
    /// An option out of its range.
    #[error("{0}")]
    Options(String),
    /// The plot could not be drawn or encoded.
    #[error("plot: {0}")]
    Plot(String),
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}
