//! The gate an algorithm change must pass: the committed baseline of each cell — per-seed
//! outcomes of an evaluation batch, `tests/baselines/<cell>/episodes.jsonl` — rerun with the
//! code as it is now, and compared seed by seed (`ct_validate::compare`: exact McNemar on the
//! seeds that flipped, collisions beside it). A significant regression fails the test and
//! names the seeds that flipped; a change that alters results without making them worse
//! passes, and is made the new baseline on purpose:
//!
//! ```sh
//! cargo run --release -- run worlds/kr16_stereo.toml --episodes 80 --seed 63001 --evaluation \
//!     --no-record --out tests/baselines/kr16_stereo
//! ```
//!
//! Sizing: 80 square-pair episodes. A candidate whose success rate is 10 points lower than
//! the baseline's breaks ~8 of the 80 seeds; the exact two-sided McNemar test at α = 0.05
//! rejects when at least 6 seeds flip to failure and none to success, which happens with
//! probability 0.82 (binomial, n = 80, p = 0.10). Flips both ways lower that power; a
//! regression of 15 points is detected with probability 0.99.

use std::sync::Arc;

use celltwin_scenarios::world;
use ct_episode::{CellOptions, EpisodeRecord, NoObserver, run_batch};
use ct_validate::{Batch, CompareOptions};

/// Reruns the batch `dir` holds (its world, seed and episode count from its summary) and
/// compares it with the committed records.
fn rerun_and_compare(dir: &str, world_file: &str) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/baselines/");
    let text = std::fs::read_to_string(format!("{root}{dir}/episodes.jsonl")).unwrap_or_else(|e| panic!("{dir}: {e}"));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(format!("{root}{dir}/summary.json")).unwrap_or_else(|e| panic!("{dir}: {e}"))).unwrap_or_else(|e| panic!("{dir}: {e}"));
    let seed = summary["seed"].as_u64().unwrap_or_else(|| panic!("{dir}: summary.json has no seed"));
    assert_eq!(summary["seed_role"], "evaluation", "{dir}: a baseline is on an evaluation seed");
    let baseline = Batch::from_jsonl(format!("{dir} (committed)"), &text).unwrap_or_else(|e| panic!("{e}")).with_batch_seed(seed);
    let episodes = baseline.records.len();
    let spec = Arc::new(world(world_file));
    let cell = ct_episode::prepare(spec, seed, &CellOptions::default(), None).unwrap_or_else(|e| panic!("{e}"));
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let records: Vec<EpisodeRecord> = run_batch(episodes, threads, |k| cell.run_episode(k, seed, &mut NoObserver), |_, _| {}).expect("batch");
    let candidate = Batch::new(format!("{dir} (rerun)"), records).with_batch_seed(seed);
    // The gate: success and collisions (metrics such as grasp error are reported by
    // `celltwin compare`; here they would only widen the family the gate corrects for).
    let strip = |b: &Batch| Batch::new(b.label.clone(), b.records.iter().map(|r| EpisodeRecord { metrics: Default::default(), ..r.clone() }).collect()).with_batch_seed(seed);
    let report = ct_validate::compare(&strip(&baseline), &strip(&candidate), &CompareOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(!report.regressed(), "{dir}: the rerun regressed against the committed baseline:\n{}", report.table());
    let same = baseline.records.iter().zip(&candidate.records).filter(|(a, b)| a.deterministic() == b.deterministic()).count();
    eprintln!("{dir}: {same}/{episodes} records as committed; {}", report.table().lines().next().unwrap_or_default());
}

#[test]
fn the_kr16_cell_does_not_regress_against_its_baseline() {
    rerun_and_compare("kr16_stereo", "kr16_stereo.toml");
}
