//! Slices of a batch: shard `I` of `N` runs the episodes `k` with `k % N == I`.
//!
//! Episode `k` is a function of the world, the pipeline, the batch seed and `k` only (see
//! [`crate::episode_seed`]), so any slicing gives the records of the unsharded batch; the
//! strided slice keeps shards within one episode of each other in size. A shard may hold no
//! episode at all (more shards than episodes): it is still a shard, and merges as one.

use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards the batch is cut into (at least 1).
    pub count: usize,
}

/// Why a shard cannot be.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not of the form `I/N` with two non-negative integers.
    #[error("{0:?}: expected I/N, the shard index and the number of shards (e.g. 0/4)")]
    Syntax(String),
    /// `N` is 0.
    #[error("the number of shards must be at least 1, got 0")]
    NoShards,
    /// `I` is not below `N`.
    #[error("shard index {index} is out of range for {count} shard(s) (indices run from 0 to {})", count - 1)]
    OutOfRange {
        /// The index asked for.
        index: usize,
        /// The number of shards.
        count: usize,
    },
}

impl Shard {
    /// Shard `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 {
            return Err(ShardError::NoShards);
        }
        if index >= count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Self { index, count })
    }

    /// The episodes of a batch of `episodes` that this shard runs, in episode order.
    pub fn episodes(&self, episodes: usize) -> Vec<usize> {
        (self.index..episodes).step_by(self.count).collect()
    }

    /// Whether episode `k` belongs to this shard.
    pub fn holds(&self, k: usize) -> bool {
        k % self.count == self.index
    }

    /// The shard's directory name under a batch's output directory: `shard-0002-of-0008`.
    pub fn dir_name(&self) -> String {
        format!("shard-{:04}-of-{:04}", self.index, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let syntax = || ShardError::Syntax(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(syntax)?;
        let parse = |t: &str| t.trim().parse::<usize>().map_err(|_| syntax());
        Shard::new(parse(i)?, parse(n)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_batch_and_stay_balanced() {
        for episodes in 0..12 {
            for count in 1..6 {
                let mut all: Vec<usize> = Vec::new();
                let sizes: Vec<usize> = (0..count)
                    .map(|i| {
                        let s = Shard::new(i, count).expect("valid");
                        let e = s.episodes(episodes);
                        assert!(e.iter().all(|&k| s.holds(k)));
                        all.extend(&e);
                        e.len()
                    })
                    .collect();
                all.sort_unstable();
                assert_eq!(all, (0..episodes).collect::<Vec<_>>(), "{episodes} episodes in {count} shards");
                assert!(sizes.iter().max().unwrap_or(&0) - sizes.iter().min().unwrap_or(&0) <= 1, "{sizes:?}");
            }
        }
    }

    #[test]
    fn parsing_names_what_is_wrong() {
        let check = |s: &str, expected: Result<Shard, ShardError>| assert_eq!(s.parse::<Shard>(), expected, "{s}");
        check("2/5", Ok(Shard { index: 2, count: 5 }));
        check(" 0 / 1 ", Ok(Shard { index: 0, count: 1 }));
        check("5/5", Err(ShardError::OutOfRange { index: 5, count: 5 }));
        check("0/0", Err(ShardError::NoShards));
        check("3", Err(ShardError::Syntax("3".into())));
        check("-1/4", Err(ShardError::Syntax("-1/4".into())));
        check("a/b", Err(ShardError::Syntax("a/b".into())));
        assert_eq!(Shard::new(5, 5).map_err(|e| e.to_string()), Err("shard index 5 is out of range for 5 shard(s) (indices run from 0 to 4)".to_string()));
        assert_eq!(Shard { index: 3, count: 12 }.dir_name(), "shard-0003-of-0012");
    }
}
