//! The Meka conveyor cell in closed loop: the ToF-to-robot calibration, and tracking episodes
//! — SR4000 frames, RANSAC and feature-fusion recognition, the MPC tracker driving the arm's
//! servos in physics — that never touch the belt.

use std::sync::{Arc, OnceLock};

use celltwin_scenarios::world;
use ct_episode::meka::MekaCell;
use ct_episode::{NoObserver, run_batch};

fn cell() -> &'static MekaCell {
    static CELL: OnceLock<MekaCell> = OnceLock::new();
    CELL.get_or_init(|| MekaCell::prepare(Arc::new(world("meka_conveyor.toml")), 3).unwrap_or_else(|e| panic!("{e}")))
}

#[test]
fn the_meka_cell_calibrates_its_camera_to_the_arm_within_millimetres() {
    let r = &cell().report;
    assert!(r.calibration_views >= 8, "{r:?}");
    assert!(r.calibration_rms_m < 0.002, "sphere residual RMS {} m", r.calibration_rms_m);
    assert!(r.calibration_position_error_m < 0.005 && r.calibration_rotation_error_deg < 0.5, "{r:?}");
    assert!(r.training_samples[0] > 10 && r.training_samples[1] > 10, "{r:?}");
}

#[test]
fn tracking_episodes_follow_the_cylinders_without_touching_the_belt() {
    let mut cell = cell().clone();
    cell.episode.duration_s = 40.0;
    let records = run_batch(2, 2, |k| ct_episode::meka::run_episode(&cell, &cell.episode, k, 99, &mut NoObserver), |_, _| {}).expect("batch");
    let (mut tracked, mut visible, mut detected) = (0, 0.0, 0.0);
    for r in &records {
        let m = |name: &str| r.metric(name).unwrap_or(f64::NAN);
        let report = format!("episode {}: {:?} {:?} {:?}", r.episode, r.outcome, r.failure_reason, r.metrics);
        assert_eq!(r.collisions, 0, "{report}: {:?}", r.collision_pairs);
        assert_eq!(m("time_inside_box_s"), 0.0, "{report}");
        assert!(m("min_clearance_m") > 0.03, "{report}");
        assert!(m("frames_target_visible") > 0.0, "{report}");
        visible += m("frames_target_visible");
        detected += m("frames_target_detected");
        if let Some(rms) = r.metric("tracking_rms_m") {
            tracked += 1;
            assert!(rms <= 0.025, "{report}");
        }
    }
    assert!(tracked >= 1, "no episode tracked a cylinder: {records:?}");
    // Detection over the frames that show a cylinder (95 % aimed at): 96.5 % (94.8–97.9) at
    // evaluation seeds 64201–64204 (24 x 30 s), 96.4 % at 63003 since the target is kept
    // through the hand's occlusion (ct_vision_tof::track); 85.3 % and 89.0 % before. This
    // gate, 5 points below the aim, catches a regression (2 episodes only).
    assert!(detected >= 0.90 * visible, "detection {detected}/{visible} of the frames showing a cylinder");
}

/// Fig. 7a's reference (as in `ct-control`'s kinematic test, `tests/tracking.rs`): from 20 cm
/// above the belt's near edge it dips in a V to 1 cm below the belt top, inside the
/// conveyor's box, and rises again, 0.2 m along the belt each way at about 5 cm/s (robot
/// base frame).
fn dip(t: f64) -> ct_types::Vec3 {
    use ct_types::Vec3;
    let (a, m, b) = (Vec3::new(0.40, -0.40, 1.05), Vec3::new(0.42, -0.20, 0.84), Vec3::new(0.40, 0.0, 1.05));
    let leg = (m - a).norm() / 0.05;
    let t = (t - 2.0).max(0.0);
    if t < leg {
        a + (m - a) * (t / leg)
    } else if t < 2.0 * leg {
        m + (b - m) * ((t - leg) / leg)
    } else {
        b
    }
}

#[test]
fn fig_7a_in_physics_the_mpc_keeps_the_hand_out_of_the_belt_box_where_the_ik_baseline_enters_it() {
    use ct_episode::meka::scripted::follow_reference;
    // The cell without its spawner, the torso leaned 10° forward (as in the kinematic test)
    // so that the arm can reach into the box.
    let mut spec = world("meka_conveyor.toml");
    spec.spawner = None;
    spec.parts.clear();
    let robot = &mut spec.robots[0];
    let j = robot.model.joint_index("m3joint_mt3_j1").expect("the torso's pitch joint");
    robot.initial_positions[j] = 10f64.to_radians();
    robot.initial_positions = robot.model.complete_positions(&robot.initial_positions);
    let spec = Arc::new(spec);
    let cfg = ct_control::MpcConfig::default();
    // Tracking is counted after a 3 s acquisition, where the reference leaves the hand room:
    // 10 cm above the belt top.
    let belt_top = spec.conveyors[0].world_from_belt.translation.z;
    let count = |t: f64, r: ct_types::Vec3| t >= 3.0 && r.z >= belt_top + 0.10;
    let mpc = follow_reference(spec.clone(), 3, "mpc", cfg.clone(), 16.0, &dip, &count).unwrap_or_else(|e| panic!("{e}"));
    let ik = follow_reference(spec.clone(), 3, "ik", cfg.clone(), 16.0, &dip, &count).unwrap_or_else(|e| panic!("{e}"));
    let lowest = |r: &ct_episode::meka::scripted::ScriptedRun| r.executed.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    println!(
        "Fig. 7a in physics (margin {} m): MPC sphere clearance {:.4} m, shape clearance {:.4} m, hand {:.2} s in the box, lowest hand {:.3} m, {} belt contacts, tracking RMS {:.4} m over {} periods; IK sphere clearance {:.4} m, shape clearance {:.4} m, hand {:.2} s in the box, lowest hand {:.3} m, {} belt contacts (belt top {belt_top} m)",
        cfg.margin_m,
        mpc.min_sphere_clearance_m,
        mpc.min_shape_clearance_m,
        mpc.time_inside_box_s,
        lowest(&mpc),
        mpc.belt_contacts,
        mpc.tracking_rms_m,
        mpc.tracked_periods,
        ik.min_sphere_clearance_m,
        ik.min_shape_clearance_m,
        ik.time_inside_box_s,
        lowest(&ik),
        ik.belt_contacts
    );
    assert_eq!(mpc.time_inside_box_s, 0.0, "the MPC's hand entered the box");
    assert_eq!(mpc.belt_contacts, 0, "the MPC's arm touched the belt");
    assert!(mpc.min_sphere_clearance_m >= cfg.margin_m - 0.002, "the MPC's arm spheres came within {} m of the box", mpc.min_sphere_clearance_m);
    assert!(mpc.min_shape_clearance_m >= cfg.margin_m, "the MPC's arm came within {} m of the belt", mpc.min_shape_clearance_m);
    assert!(mpc.tracking_rms_m <= 0.02 && mpc.tracked_periods > 50, "MPC tracking RMS {} m over {} periods", mpc.tracking_rms_m, mpc.tracked_periods);
    // The baseline drives its arm into the box until the belt stops it.
    assert!(ik.min_sphere_clearance_m < 0.0 && (ik.belt_contacts > 0 || ik.time_inside_box_s > 0.0), "the IK baseline was expected to enter the box: sphere clearance {} m, {} belt contacts", ik.min_sphere_clearance_m, ik.belt_contacts);
}

#[test]
fn a_quick_meka_recognition_experiment_runs_and_reports_both_stages() {
    use ct_episode::meka::experiment::{MekaRecognitionConfig, MekaRecognitionReport, run_seed};
    let cell = cell();
    // The prepared cell's own (development) seed: a check that the experiment runs.
    let config = MekaRecognitionConfig { seeds: vec![3], ..MekaRecognitionConfig::quick() };
    let frames = run_seed(cell, 3, &config, 2).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(frames.len(), 4 * 2 * config.frames);
    let report = MekaRecognitionReport::new(&config, frames, vec![]);
    let json = serde_json::to_value(&report).expect("serialises");
    for key in ["fig3", "cylinder_detection_rate", "lookalike_false_target_rate", "seeds"] {
        assert!(json.get(key).is_some(), "no {key} in {json}");
    }
    assert_eq!(report.fig3.len(), 8);
    assert!(report.fig3.iter().all(|r| r.frames == config.frames));
    assert!(json["cylinder_detection_rate"]["fusion"][1].get("percent").is_some());
    assert!(report.tables().contains("with fusion"));
}
