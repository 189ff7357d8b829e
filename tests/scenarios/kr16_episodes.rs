//! The gate an algorithm change must pass: seeded KR16 episodes in closed loop — stereo frames,
//! recognition, grasp, motion and the lift in physics — must pick the right part at least 90 %
//! of the time, with no collision.

use std::sync::{Arc, OnceLock};

use celltwin_scenarios::world;
use ct_episode::kr16::{Kr16Cell, Kr16EpisodeConfig, run_episode};
use ct_episode::{EpisodeDetail, NoObserver, Outcome, PartSet, run_batch};

/// The cell, prepared once for every test of this module (calibrations and training).
fn cell() -> &'static Kr16Cell {
    static CELL: OnceLock<Kr16Cell> = OnceLock::new();
    CELL.get_or_init(|| Kr16Cell::prepare(Arc::new(world("kr16_stereo.toml")), 16).unwrap_or_else(|e| panic!("{e}")))
}

#[test]
fn the_cell_calibrates_the_camera_to_the_robot_within_millimetres() {
    let r = &cell().report;
    assert!(r.hand_eye_views >= 8, "{r:?}");
    assert!(r.hand_eye_rms_m < 0.003, "marker residual RMS {} m", r.hand_eye_rms_m);
    assert!(r.hand_eye_position_error_m < 0.005 && r.hand_eye_rotation_error_deg < 0.5, "{r:?}");
}

#[test]
fn ten_square_pair_episodes_pick_the_right_part_without_collisions() {
    let cell = cell();
    let config = Kr16EpisodeConfig { parts: PartSet::SquarePair, target: None };
    let records = run_batch(10, 2, |k| run_episode(cell, &config, k, 2024, &mut NoObserver), |_, _| {}).expect("batch");
    let successes = records.iter().filter(|r| r.outcome == Outcome::Success).count();
    let report: Vec<String> = records.iter().map(|r| format!("#{} {} {:?} {:?} collisions {:?}", r.episode, r.task, r.outcome, r.failure_reason, r.collision_pairs)).collect();
    assert!(successes >= 9, "{successes}/10 succeeded:\n{}", report.join("\n"));
    assert!(records.iter().all(|r| r.collisions == 0), "collisions:\n{}", report.join("\n"));
    // Both look-alikes were asked for: the test exercises recognition, not luck.
    let targets: std::collections::BTreeSet<&str> = records
        .iter()
        .map(|r| match &r.detail {
            EpisodeDetail::Pick(p) => p.target.as_str(),
            other => panic!("a KR16 episode reports a pick, not {other:?}"),
        })
        .collect();
    assert_eq!(targets.len(), 2, "{targets:?}");
}

#[test]
fn an_episode_is_a_function_of_its_seed_whatever_the_threads() {
    let cell = cell();
    let config = Kr16EpisodeConfig { parts: PartSet::SquarePair, target: None };
    let one = run_batch(3, 1, |k| run_episode(cell, &config, k, 77, &mut NoObserver).deterministic(), |_, _| {}).expect("batch");
    let two = run_batch(3, 2, |k| run_episode(cell, &config, k, 77, &mut NoObserver).deterministic(), |_, _| {}).expect("batch");
    assert_eq!(one, two);
}
