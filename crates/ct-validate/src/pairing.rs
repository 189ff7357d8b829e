//! Pairing: the same seed, run by the baseline and by the candidate, within one cell, world
//! and condition set.
//!
//! An episode's seed (derived from its batch seed and index) fixes its world: the parts, the
//! heap, the belt, the sensor noise. Two pipelines run on the same seed face the same
//! situation, so comparing them seed by seed removes the situation's variance from the
//! difference.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use ct_episode::{CellKind, EpisodeRecord};
use serde::Serialize;

use crate::batch::Batch;
use crate::error::CompareError;

/// What a comparison is grouped by.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct GroupKey {
    /// The cell.
    pub cell: CellKind,
    /// The world's name.
    pub world: String,
    /// The condition set its worlds were drawn under.
    pub condition_set: String,
}

impl fmt::Display for GroupKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.world == self.cell.name() {
            write!(f, "{}/{}", self.cell, self.condition_set)
        } else {
            write!(f, "{} ({})/{}", self.cell, self.world, self.condition_set)
        }
    }
}

impl GroupKey {
    /// The key of a record.
    pub fn of(r: &EpisodeRecord) -> Self {
        Self { cell: r.cell, world: r.world.clone(), condition_set: r.condition_set.clone() }
    }
}

/// One seed run by both sides.
#[derive(Clone, Copy, Debug)]
pub struct Pair<'a> {
    /// The baseline's record.
    pub baseline: &'a EpisodeRecord,
    /// The candidate's record.
    pub candidate: &'a EpisodeRecord,
}

impl Pair<'_> {
    /// The shared seed.
    pub fn seed(&self) -> u64 {
        self.baseline.seed
    }
}

/// The pairs of one group, and the seeds only one side ran.
#[derive(Clone, Debug)]
pub struct PairedGroup<'a> {
    /// The group.
    pub key: GroupKey,
    /// The pairs in the order the baseline ran them (episode index, then seed).
    pub pairs: Vec<Pair<'a>>,
    /// Seeds only the baseline ran, ascending.
    pub baseline_only: Vec<u64>,
    /// Seeds only the candidate ran, ascending.
    pub candidate_only: Vec<u64>,
}

/// Pairs `baseline` with `candidate` seed by seed, group by group (groups in key order).
///
/// Refuses batches without records, batches of different cells or worlds, a seed twice in
/// one group of a batch, and batches without a single shared seed.
pub fn pair<'a>(baseline: &'a Batch, candidate: &'a Batch) -> Result<Vec<PairedGroup<'a>>, CompareError> {
    for b in [baseline, candidate] {
        if b.records.is_empty() {
            return Err(CompareError::Empty { file: b.label.clone() });
        }
    }
    let (hb, hc) = (holds(baseline), holds(candidate));
    if hb != hc {
        let list = |h: &BTreeSet<(CellKind, String)>| h.iter().map(|(c, w)| format!("{c} (world {w})")).collect::<Vec<_>>().join(", ");
        return Err(CompareError::Mismatch { baseline: baseline.label.clone(), candidate: candidate.label.clone(), baseline_holds: list(&hb), candidate_holds: list(&hc) });
    }
    let (ib, ic) = (index(baseline)?, index(candidate)?);
    let keys: BTreeSet<&GroupKey> = ib.keys().chain(ic.keys()).collect();
    let empty = BTreeMap::new();
    let mut groups = Vec::new();
    for key in keys {
        let (sb, sc) = (ib.get(key).unwrap_or(&empty), ic.get(key).unwrap_or(&empty));
        let mut pairs: Vec<Pair<'a>> = sb.iter().filter_map(|(seed, &b)| sc.get(seed).map(|&c| Pair { baseline: b, candidate: c })).collect();
        pairs.sort_by_key(|p| (p.baseline.episode, p.seed()));
        let baseline_only = sb.keys().filter(|s| !sc.contains_key(s)).copied().collect();
        let candidate_only = sc.keys().filter(|s| !sb.contains_key(s)).copied().collect();
        groups.push(PairedGroup { key: key.clone(), pairs, baseline_only, candidate_only });
    }
    if groups.iter().all(|g| g.pairs.is_empty()) {
        let seeds = |i: &BTreeMap<GroupKey, BTreeMap<u64, &EpisodeRecord>>| i.values().map(BTreeMap::len).sum();
        return Err(CompareError::NoPairs { baseline: baseline.label.clone(), candidate: candidate.label.clone(), baseline_seeds: seeds(&ib), candidate_seeds: seeds(&ic) });
    }
    Ok(groups)
}

fn holds(b: &Batch) -> BTreeSet<(CellKind, String)> {
    b.records.iter().map(|r| (r.cell, r.world.clone())).collect()
}

type Index<'a> = BTreeMap<GroupKey, BTreeMap<u64, &'a EpisodeRecord>>;

fn index(b: &Batch) -> Result<Index<'_>, CompareError> {
    let mut index: Index<'_> = BTreeMap::new();
    for r in &b.records {
        let key = GroupKey::of(r);
        let seeds = index.entry(key.clone()).or_default();
        if let Some(first) = seeds.insert(r.seed, r) {
            let (first, second) = (first.episode.min(r.episode), first.episode.max(r.episode));
            return Err(CompareError::DuplicateSeed { file: b.label.clone(), seed: r.seed, group: key.to_string(), first, second });
        }
    }
    Ok(index)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{batch, record};

    #[test]
    fn pairs_by_seed_within_condition_sets() {
        let mut b = vec![record(0, true), record(1, true), record(2, false)];
        b[2].condition_set = "dim".into();
        let mut c = vec![record(1, false), record(0, true), record(3, true)];
        c[0].condition_set = "nominal".into();
        let (b, c) = (batch("b", b), batch("c", c));
        let groups = pair(&b, &c).expect("pairs");
        assert_eq!(groups.len(), 2);
        assert_eq!(groups[0].key.condition_set, "dim");
        assert_eq!((groups[0].pairs.len(), groups[0].baseline_only.len()), (0, 1));
        let nominal = &groups[1];
        assert_eq!(nominal.pairs.iter().map(|p| p.baseline.episode).collect::<Vec<_>>(), vec![0, 1]);
        assert_eq!(nominal.candidate_only, vec![record(3, true).seed]);
    }

    #[test]
    fn refuses_what_cannot_be_compared() {
        let b = batch("base/episodes.jsonl", vec![record(0, true), record(1, true)]);
        let mut other_world = vec![record(0, true)];
        other_world[0].world = "elsewhere".into();
        let e = pair(&b, &batch("cand/episodes.jsonl", other_world)).expect_err("different worlds");
        assert!(e.to_string().contains("base/episodes.jsonl") && e.to_string().contains("cand/episodes.jsonl"), "{e}");

        let mut dup = vec![record(0, true), record(1, true)];
        dup[1].seed = dup[0].seed;
        let e = pair(&b, &batch("dup.jsonl", dup)).expect_err("duplicate");
        assert!(matches!(e, CompareError::DuplicateSeed { first: 0, second: 1, .. }) && e.to_string().starts_with("dup.jsonl:"), "{e}");

        let disjoint = batch("far.jsonl", vec![record(7, true)]);
        assert!(matches!(pair(&b, &disjoint), Err(CompareError::NoPairs { .. })));
        assert!(matches!(pair(&b, &batch("none.jsonl", vec![])), Err(CompareError::Empty { .. })));
    }
}
