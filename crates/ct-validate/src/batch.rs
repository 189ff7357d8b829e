//! One side of a comparison: the episode records of a batch, and where they came from.

use ct_episode::EpisodeRecord;

use crate::error::CompareError;

/// The records of one batch (a baseline or a candidate).
#[derive(Clone, Debug, PartialEq)]
pub struct Batch {
    /// Where the records came from, as the user should read it in messages and reports
    /// (a path to `episodes.jsonl`, or "candidate pipeline fast.toml").
    pub label: String,
    /// The batch seed the episodes' seeds were derived from, if known (from
    /// `summary.json`): it makes the replay command lines of flipped seeds.
    pub batch_seed: Option<u64>,
    /// The records, in any order.
    pub records: Vec<EpisodeRecord>,
}

impl Batch {
    /// A batch of `records` labelled `label`, batch seed unknown.
    pub fn new(label: impl Into<String>, records: Vec<EpisodeRecord>) -> Self {
        Self { label: label.into(), batch_seed: None, records }
    }

    /// Parses the text of an `episodes.jsonl` (one record per line; blank lines are
    /// skipped). Errors name `label` and the 1-based line.
    pub fn from_jsonl(label: impl Into<String>, text: &str) -> Result<Self, CompareError> {
        let label = label.into();
        let mut records = Vec::new();
        for (i, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let record = serde_json::from_str::<EpisodeRecord>(line).map_err(|e| CompareError::Malformed { file: label.clone(), line: i + 1, message: e.to_string() })?;
            records.push(record);
        }
        if records.is_empty() {
            return Err(CompareError::Empty { file: label });
        }
        Ok(Self { label, batch_seed: None, records })
    }

    /// The same batch with its batch seed.
    pub fn with_batch_seed(mut self, seed: u64) -> Self {
        self.batch_seed = Some(seed);
        self
    }

    /// The batch seed, if it is known and really derives every record's seed
    /// (`ct_episode::episode_seed(batch_seed, episode) == seed`).
    pub fn verified_batch_seed(&self) -> Option<u64> {
        let seed = self.batch_seed?;
        self.records.iter().all(|r| ct_episode::episode_seed(seed, r.episode) == r.seed).then_some(seed)
    }
}
