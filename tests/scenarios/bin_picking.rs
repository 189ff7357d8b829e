//! The bin-picking cell in closed loop: its preparation (DFD calibration on a plate, hand–eye
//! from placed calibration cubes, training on every face), recognition of each part lying
//! flat, the topmost rule on a covered part, and pick episodes on small heaps — sensor
//! frames, recognition, suction picks and placing, all in physics.

use std::sync::{Arc, OnceLock};

use celltwin_scenarios::world;
use ct_episode::binpick::BinCell;
use ct_episode::{EpisodeDetail, NoObserver, Outcome, run_batch};
use ct_physics::SimWorld;
use ct_render::{Renderer, SensorOutput};
use ct_types::{InstanceId, Iso3, PartKind, Point3, UnitQuat, Vec3, na};
use ct_vision_bin::pipeline::perceive;

/// The cell, prepared once for every test of this module.
fn cell() -> &'static BinCell {
    static CELL: OnceLock<BinCell> = OnceLock::new();
    CELL.get_or_init(|| BinCell::prepare(Arc::new(world("bin_picking.toml")), 7).unwrap_or_else(|e| panic!("{e}")))
}

/// The cell's world with an empty bin, plus `parts` at their poses, settled a little; and the
/// perception of one capture of it with the instance at each recognised part's centroid.
fn look(parts: &[(PartKind, Iso3)]) -> (Vec<(ct_vision_bin::pipeline::RecognisedPart, Option<InstanceId>)>, Vec<InstanceId>, SimWorld) {
    let cell = cell();
    let mut spec = (*cell.world).clone();
    spec.heap = None;
    let mut w = SimWorld::build(Arc::new(spec), 3).expect("builds");
    let ids: Vec<InstanceId> = parts.iter().enumerate().map(|(k, (kind, pose))| w.add_part(*kind, pose, &format!("p{k}")).expect("part")).collect();
    w.step_for(0.5);
    let f = Renderer::new().render_sensor(&w.snapshot(), &cell.sensor, 3, 0).expect("frame");
    let SensorOutput::Defocus(d) = &f.output else { panic!("a DFD frame") };
    let scene = perceive(&d.near, &d.far, &cell.models, &cell.config).expect("perceives");
    let seen = scene
        .parts
        .iter()
        .map(|p| {
            let at = cell.intrinsics.project(&Point3::from(p.centroid_in_camera)).and_then(|[u, v]| {
                let id = *f.ground_truth.instance.get(u.round() as usize, v.round() as usize);
                (id != 0).then_some(InstanceId(id))
            });
            (p.clone(), at)
        })
        .collect();
    (seen, ids, w)
}

/// A pose on the bin floor at `(x, y)` (floor frame), face `up` up, turned `yaw`.
fn on_floor(kind: PartKind, x: f64, y: f64, yaw: f64) -> Iso3 {
    let cell = cell();
    let face = ct_episode::binpick::faces::distinct_faces(kind, 3e-4).into_iter().next().expect("a top face");
    ct_episode::binpick::faces::face_up_pose(kind, &face, &cell.bin.world_from_floor, [x, y], yaw)
}

#[test]
fn the_bin_cell_calibrates_its_sensor_to_the_robot_within_millimetres() {
    let r = &cell().report;
    assert!(r.hand_eye_views >= 8, "{r:?}");
    assert!(r.hand_eye_rms_m < 0.002, "residual RMS {} m", r.hand_eye_rms_m);
    assert!(r.hand_eye_position_error_m < 0.003 && r.hand_eye_rotation_error_deg < 0.3, "{r:?}");
    // Every part's large face got its 24 views' eigenspace.
    for kind in ["square_prism", "triangle_prism", "cross_prism", "star_prism", "cube"] {
        let views = r.faces.get(&format!("{kind}/top")).copied().unwrap_or(0);
        assert!(views >= 20, "{kind}/top trained on {views} views: {:?}", r.faces);
    }
}

#[test]
fn each_part_lying_flat_is_recognised_where_it_lies() {
    let cell = cell();
    for (k, kind) in [PartKind::SquarePrism, PartKind::TrianglePrism, PartKind::CrossPrism, PartKind::StarPrism, PartKind::Cube].into_iter().enumerate() {
        let (x, y, yaw) = (0.03 * (k as f64 - 2.0), -0.05 + 0.025 * k as f64, 0.4 + 0.9 * k as f64);
        let (seen, ids, w) = look(&[(kind, on_floor(kind, x, y, yaw))]);
        let ours: Vec<_> = seen.iter().filter(|(_, at)| *at == Some(ids[0])).collect();
        assert_eq!(ours.len(), 1, "{kind}: {:?}", seen.iter().map(|(p, at)| (p.class.clone(), p.face.clone(), *at)).collect::<Vec<_>>());
        let (part, _) = ours[0];
        assert_eq!((part.class.as_str(), part.face.as_str()), (kind.name(), "top"), "{kind}");
        // The recognised face's centre, through the hand–eye estimate, is the true one.
        let pose = w.parts()[0].2;
        let face = ct_episode::binpick::faces::distinct_faces(kind, 3e-4).into_iter().next().expect("top");
        let truth = pose * face.centroid;
        let seen_at = cell.world_from_camera() * Point3::from(part.centroid_in_camera);
        assert!((seen_at - truth).norm() < 0.003, "{kind}: face centre {seen_at:?} vs {truth:?}");
    }
}

#[test]
fn a_part_more_than_half_covered_is_not_taken_for_itself() {
    // A square prism on the floor, a second one lying across it covering more than half its top.
    let lower = on_floor(PartKind::SquarePrism, 0.0, 0.02, 0.3);
    let t = lower.translation.vector + Vec3::new(0.012, 0.01, 0.0205);
    let upper = Iso3::from_parts(na::Translation3::from(t), UnitQuat::from_axis_angle(&Vec3::z_axis(), 0.9) * lower.rotation);
    let (seen, ids, w) = look(&[(PartKind::SquarePrism, lower), (PartKind::SquarePrism, upper)]);
    // The upper one did stay on top.
    let z: Vec<f64> = w.parts().iter().map(|p| p.2.translation.z).collect();
    assert!(z[1] > z[0] + 0.015, "the upper part slid off: {z:?}");
    assert!(seen.iter().all(|(_, at)| *at != Some(ids[0])), "the covered part was recognised: {:?}", seen.iter().map(|(p, at)| (p.class.clone(), *at)).collect::<Vec<_>>());
    assert!(seen.iter().any(|(p, at)| *at == Some(ids[1]) && p.class == "square_prism"), "the part on top was not recognised: {seen:?}");
}

#[test]
fn small_heaps_are_picked_into_the_tray_without_collisions() {
    let mut cell = cell().clone();
    cell.episode.parts = Some(5);
    let records = run_batch(3, 2, |k| ct_episode::binpick::run_episode(&cell, &cell.episode, k, 4711, &mut NoObserver), |_, _| {}).expect("batch");
    let mut attempts = 0;
    let mut succeeded = 0;
    let mut cleared = 0;
    let mut at_start = 0;
    for r in &records {
        let EpisodeDetail::Bin(d) = &r.detail else { panic!("a bin episode reports its attempts") };
        let reasons: Vec<&str> = d.attempts.iter().filter_map(|a| a.failure_reason.as_deref()).collect();
        assert_eq!(r.collisions, 0, "episode {}: {:?}; attempts: {reasons:?}", r.episode, r.collision_pairs);
        assert_ne!(r.outcome, Outcome::Error, "episode {}: {:?}", r.episode, r.failure_reason);
        attempts += d.attempts.iter().filter(|a| !matches!(a.outcome, Outcome::Refused | Outcome::Unreachable)).count();
        succeeded += d.attempts.iter().filter(|a| a.outcome == Outcome::Success).count();
        cleared += d.parts_cleared;
        at_start += d.parts_at_start;
        // What is left stands on edge (a suction cup from above has nothing to seal on).
        for left in &d.left_in_bin {
            let tilt: f64 = left.rsplit("tilt ").next().and_then(|t| t.trim_end_matches("°)").parse().ok()).unwrap_or(0.0);
            assert!(tilt > 45.0, "episode {}: {left} was left lying flat: {:?}", r.episode, d.attempts);
        }
    }
    eprintln!("small heaps: {succeeded} of {attempts} attempts succeeded, {cleared} of {at_start} parts cleared");
    assert!(attempts > 0 && succeeded * 10 >= attempts * 9, "{succeeded} of {attempts} attempts succeeded");
    assert!(cleared * 10 >= at_start * 6, "{cleared} of {at_start} parts cleared");
}

#[test]
fn a_quick_bin_picking_experiment_runs_and_reports_the_issues_keys() {
    use ct_episode::binpick::experiment::{BinExperimentConfig, BinExperimentReport, run_seed};
    let cell = cell();
    // The prepared cell's own (development) seed: a check that the experiment runs, not a
    // figure to report.
    let config = BinExperimentConfig { seeds: vec![7], ..BinExperimentConfig::quick() };
    let run = run_seed(cell, 7, &config, 2, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let report = BinExperimentReport::new(&config, vec![run]);
    let json = serde_json::to_value(&report).expect("serialises");
    for key in ["dfd_relative_accuracy_pct", "dfd_rms_error_pct", "identification_by_occlusion", "identification_topmost", "z_rotation_error_deg_by_tilt", "ax_error_deg_by_ax", "fig6_ax_by_plate_tilt", "picking", "seeds"] {
        assert!(json.get(key).is_some(), "no {key} in {json}");
    }
    for bin in ["0-10", "10-20", "20-30", "30+"] {
        assert!(json["identification_by_occlusion"].get(bin).is_some(), "no occlusion bin {bin}");
    }
    assert!(json["seeds"]["warnings"][0].as_str().is_some_and(|w| w.contains("development")), "seed 7 not flagged as a development seed");
    // The plate at 86 cm is measured to well within the paper's 3.4 %.
    let dfd = report.dfd_relative_accuracy_pct;
    assert!(dfd > 0.0 && dfd < 3.4, "DFD relative accuracy {dfd} %");
    assert_eq!(report.picking[0].episodes, 1);
    assert!(report.tables().contains("z-rotation error, tilt < 25°"));
    assert!(report.parts_csv().lines().count() > 1 && report.plate_csv().lines().count() > 1);
}

/// A cube lying 2 mm from the bin wall: lifted straight up, the carried cube would slide up
/// the wall within the payload clearance; the planner lifts it up and away from the wall
/// instead, and the pick strikes nothing.
#[test]
fn a_part_against_the_bin_wall_is_lifted_away_from_it_before_it_is_carried() {
    let mut cell = cell().clone();
    let mut spec = (*cell.world).clone();
    spec.heap = None;
    let half = PartKind::Cube.model().height_m / 2.0;
    let y = cell.bin.inner_size_m[1] / 2.0 - half - 0.002;
    spec.parts = vec![ct_scene::PartPlacement { name: "cube_wall".into(), kind: PartKind::Cube, world_from_part: on_floor(PartKind::Cube, 0.0, y, 0.0) }];
    cell.world = Arc::new(spec);
    let r = ct_episode::binpick::run_episode(&cell, &cell.episode, 0, 4711, &mut NoObserver);
    let EpisodeDetail::Bin(d) = &r.detail else { panic!("a bin episode reports its attempts") };
    let first = d.attempts.first().unwrap_or_else(|| panic!("no attempt: {:?}", r.failure_reason));
    eprintln!("wall cube: {:?} {:?}, attempt {:?}: {:?}, metrics {:?}", r.outcome, r.collision_pairs, first.outcome, first.failure_reason, first.metrics);
    assert_eq!(r.collisions, 0, "{:?}", r.collision_pairs);
    assert_eq!(first.outcome, Outcome::Success, "{:?}", first.failure_reason);
    assert_eq!(d.parts_cleared, 1);
    // The wall is at +y of the floor frame: the lift moved the cube towards -y.
    let away = (cell.bin.world_from_floor.rotation.inverse() * Vec3::new(first.metrics["planned_lift_shift_x_m"], first.metrics["planned_lift_shift_y_m"], 0.0)).y;
    assert!(away < -0.005, "lift shift along the floor's y: {away} m");
    assert!(first.metrics["planned_payload_clearance_m"] >= cell.pick.payload_clearance_m);
}
