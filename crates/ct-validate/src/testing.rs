//! Synthetic records for the unit tests.

use ct_episode::{CellKind, EpisodeDetail, EpisodeRecord, Outcome, PickDetail};

use crate::batch::Batch;

/// The batch seed of the synthetic batches.
pub const BATCH_SEED: u64 = 61001;

/// KR16 episode `k` of batch [`BATCH_SEED`]: a success with a 3 mm grasp error (varying a
/// little with `k`), or a miss.
pub fn record(k: usize, success: bool) -> EpisodeRecord {
    let mut r = EpisodeRecord::new(k, ct_episode::episode_seed(BATCH_SEED, k), "kr16_stereo", CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail::default()));
    r.task = "pick rounded_square".into();
    if success {
        r.finish(Outcome::Success, None);
    } else {
        r.finish(Outcome::Missed, Some("the gripper closed on nothing".into()));
    }
    r.set_metric("grasp_position_error_m", 0.003 + 0.0005 * ((k * 7 % 5) as f64));
    r.set_metric("recognition_confidence", 0.76 + 0.002 * ((k * 3 % 4) as f64));
    r.set_metric("grasp_error_x_m", 0.001 * ((k % 3) as f64 - 1.0));
    r.wall_time_s = 0.3 + k as f64 * 0.01;
    r
}

/// A batch of `records` labelled `label`, with the batch seed.
pub fn batch(label: &str, records: Vec<EpisodeRecord>) -> Batch {
    Batch::new(label, records).with_batch_seed(BATCH_SEED)
}

/// `n` episodes, all successes but those in `failures`.
pub fn episodes(n: usize, failures: &[usize]) -> Vec<EpisodeRecord> {
    (0..n).map(|k| record(k, !failures.contains(&k))).collect()
}
