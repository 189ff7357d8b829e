//! KR16 episodes in closed loop — stereo frames, recognition, grasp, motion and the lift in
//! physics: the cell's calibration, and episodes that are a function of their seed. The gate an
//! algorithm change must pass (success against the committed baseline) is in `baselines.rs`.

use std::sync::{Arc, OnceLock};

use celltwin_scenarios::world;
use ct_episode::kr16::{Kr16Cell, Kr16EpisodeConfig, run_episode};
use ct_episode::{NoObserver, PartSet, run_batch};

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
fn an_episode_is_a_function_of_its_seed_whatever_the_threads() {
    let cell = cell();
    let config = Kr16EpisodeConfig { parts: PartSet::SquarePair, target: None };
    let one = run_batch(3, 1, |k| run_episode(cell, &config, k, 77, &mut NoObserver).deterministic(), |_, _| {}).expect("batch");
    let two = run_batch(3, 2, |k| run_episode(cell, &config, k, 77, &mut NoObserver).deterministic(), |_, _| {}).expect("batch");
    assert_eq!(one, two);
}
