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
//! cargo run --release -- run worlds/bin_picking.toml --heap-parts 8 --episodes 20 --seed 63002 \
//!     --evaluation --no-record --out tests/baselines/bin_picking
//! cargo run --release -- run worlds/meka_conveyor.toml --duration 20 --episodes 12 --seed 63003 \
//!     --evaluation --no-record --out tests/baselines/meka_conveyor
//! ```
//!
//! The options in these commands are the ones the tests below rerun with (`CellOptions`).
//!
//! Sizing, KR16: 80 square-pair episodes. A candidate whose success rate is 10 points lower than
//! the baseline's breaks ~8 of the 80 seeds; the exact two-sided McNemar test at α = 0.05
//! rejects when at least 6 seeds flip to failure and none to success, which happens with
//! probability 0.82 (binomial, n = 80, p = 0.10). Flips both ways lower that power; a
//! regression of 15 points is detected with probability 0.99.
//!
//! The bin-picking and Meka baselines are smaller (an episode costs 10–20× a KR16 pick): 20
//! heaps of 8 parts and 12 tracking episodes of 20 s. An episode of either rarely "succeeds"
//! as a whole (a bin emptied, every target tracked), so their gates are also on the metrics
//! that say how well the cell did — attempt success and parts cleared; tracking RMS,
//! detection, clearance, time in the box and belt contacts — compared pair by pair with the
//! seeded bootstrap and Holm's correction. Their power is not computed; a regression they
//! miss is one `celltwin compare` on more episodes finds.

use std::sync::Arc;

use celltwin_scenarios::world;
use ct_episode::{CellOptions, EpisodeRecord, NoObserver, run_batch};
use ct_validate::{Batch, CompareOptions};

/// Reruns the batch `dir` holds (its world, seed and episode count from its summary, the
/// options it was run with) and compares it with the committed records on success,
/// collisions and the metrics `gated`.
fn rerun_and_compare(dir: &str, world_file: &str, options: &CellOptions, gated: &[&str]) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/baselines/");
    let text = std::fs::read_to_string(format!("{root}{dir}/episodes.jsonl")).unwrap_or_else(|e| panic!("{dir}: {e}"));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(format!("{root}{dir}/summary.json")).unwrap_or_else(|e| panic!("{dir}: {e}"))).unwrap_or_else(|e| panic!("{dir}: {e}"));
    let seed = summary["seed"].as_u64().unwrap_or_else(|| panic!("{dir}: summary.json has no seed"));
    assert_eq!(summary["seed_role"], "evaluation", "{dir}: a baseline is on an evaluation seed");
    let baseline = Batch::from_jsonl(format!("{dir} (committed)"), &text).unwrap_or_else(|e| panic!("{e}")).with_batch_seed(seed);
    let episodes = baseline.records.len();
    let spec = Arc::new(world(world_file));
    let cell = ct_episode::prepare(spec, seed, options, None).unwrap_or_else(|e| panic!("{e}"));
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let records: Vec<EpisodeRecord> = run_batch(episodes, threads, |k| cell.run_episode(k, seed, &mut NoObserver), |_, _| {}).expect("batch");
    let candidate = Batch::new(format!("{dir} (rerun)"), records).with_batch_seed(seed);
    // The gate: success, collisions and the metrics named (the others are reported by
    // `celltwin compare`; here they would only widen the family the gate corrects for).
    let keep = |r: &EpisodeRecord| EpisodeRecord { metrics: r.metrics.iter().filter(|(k, _)| gated.contains(&k.as_str())).map(|(k, v)| (k.clone(), *v)).collect(), ..r.clone() };
    let strip = |b: &Batch| Batch::new(b.label.clone(), b.records.iter().map(keep).collect()).with_batch_seed(seed);
    let report = ct_validate::compare(&strip(&baseline), &strip(&candidate), &CompareOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(!report.regressed(), "{dir}: the rerun regressed against the committed baseline:\n{}", report.table());
    let same = baseline.records.iter().zip(&candidate.records).filter(|(a, b)| a.deterministic() == b.deterministic()).count();
    eprintln!("{dir}: {same}/{episodes} records as committed; {}", report.table().lines().next().unwrap_or_default());
}

#[test]
fn the_kr16_cell_does_not_regress_against_its_baseline() {
    rerun_and_compare("kr16_stereo", "kr16_stereo.toml", &CellOptions::default(), &[]);
}

#[test]
fn the_bin_picking_cell_does_not_regress_against_its_baseline() {
    let options = CellOptions { heap_parts: Some(8), ..CellOptions::default() };
    rerun_and_compare("bin_picking", "bin_picking.toml", &options, &["attempt_success_rate", "parts_cleared"]);
}

#[test]
fn the_meka_cell_does_not_regress_against_its_baseline() {
    let options = CellOptions { duration_s: Some(20.0), ..CellOptions::default() };
    rerun_and_compare("meka_conveyor", "meka_conveyor.toml", &options, &["tracking_rms_m", "detection_rate", "min_clearance_m", "time_inside_box_s", "belt_contacts"]);
}
