//! The physics of the three cells: heaps settle inside their bin, belts carry what rests on
//! them at belt speed, robots hold and follow joint commands, and a run is a function of its
//! world and seed.

use std::sync::Arc;

use celltwin_scenarios::world;
use ct_physics::{JointCommand, SimWorld, VELOCITY_MARGIN};
use ct_types::{PartKind, iso_from_xyz_rpy};

fn build(name: &str, seed: u64) -> SimWorld {
    SimWorld::build(Arc::new(world(name)), seed).unwrap_or_else(|e| panic!("{e}"))
}

/// The world without its conveyor spawner, for tests of the robot alone.
fn build_robot_only(name: &str, seed: u64) -> SimWorld {
    let mut spec = world(name);
    spec.spawner = None;
    SimWorld::build(Arc::new(spec), seed).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs `f` for every seed on two threads and returns the results in seed order.
fn for_seeds<T: Send>(seeds: std::ops::Range<u64>, f: impl Fn(u64) -> T + Sync) -> Vec<T> {
    let seeds: Vec<u64> = seeds.collect();
    let (a, b) = seeds.split_at(seeds.len() / 2);
    std::thread::scope(|s| {
        let h = s.spawn(|| a.iter().map(|&k| f(k)).collect::<Vec<_>>());
        let mut out: Vec<T> = b.iter().map(|&k| f(k)).collect();
        let mut first = h.join().expect("worker thread");
        first.append(&mut out);
        first
    })
}

#[test]
fn a_thirty_part_heap_settles_inside_the_bin_within_three_seconds_over_twenty_seeds() {
    let spec = Arc::new(world("bin_picking.toml"));
    let bin = spec.bins[0].clone();
    let results = for_seeds(0..20, |seed| {
        let mut w = SimWorld::build(spec.clone(), seed).expect("builds");
        let report = w.settle();
        let mut outside = Vec::new();
        for (id, kind, pose, _) in w.parts() {
            let local = bin.world_from_floor.inverse() * pose;
            let [x, y, h] = bin.inner_size_m;
            // The part's origin lies on its base face, which may rest against a wall; its
            // centre is inside the bin whatever face it lies on.
            let centre = local * ct_types::Point3::new(0.0, 0.0, kind.model().height_m / 2.0);
            let inside = centre.x.abs() <= x / 2.0 && centre.y.abs() <= y / 2.0 && centre.z <= h;
            if !inside || centre.z < 0.0 {
                outside.push(format!("{id:?} {kind} centred at {:.3?}", centre.coords));
            }
        }
        (seed, report, outside)
    });
    for (seed, report, outside) in results {
        assert_eq!(report.parts, 30, "seed {seed}");
        assert!(report.settled && report.time_s <= 3.0, "seed {seed}: {report:?}");
        assert!(outside.is_empty(), "seed {seed}: parts outside the bin or below its floor: {outside:?}");
    }
}

#[test]
fn a_cylinder_on_the_belt_travels_at_belt_speed() {
    let mut w = build("meka_conveyor.toml", 1);
    // No spawner interference: remove what it may spawn and place our own cylinder.
    w.step();
    for (id, ..) in w.parts() {
        w.remove_part(id);
    }
    let belt = w.spec().conveyors[0].clone();
    let start = belt.world_from_belt * iso_from_xyz_rpy([-0.5, 0.0, 0.001], [0.0; 3]);
    let id = w.add_part(PartKind::Cylinder, &start, "probe").expect("adds");
    w.step_for(1.0); // pick up speed
    let pos = |w: &SimWorld| w.parts().into_iter().find(|p| p.0 == id).expect("still there").2.translation.vector;
    let (p0, t0) = (pos(&w), w.time_s());
    w.step_for(4.0);
    let (p1, t1) = (pos(&w), w.time_s());
    let direction = belt.world_from_belt.rotation * ct_types::Vec3::x();
    let speed = (p1 - p0).dot(&direction) / (t1 - t0);
    let sideways = ((p1 - p0) - direction * (p1 - p0).dot(&direction)).norm();
    assert!((speed - belt.belt_speed_mps).abs() <= 0.05 * belt.belt_speed_mps, "cylinder speed {speed} m/s for a {} m/s belt", belt.belt_speed_mps);
    assert!(sideways < 0.01, "drifted {sideways} m sideways");
}

/// Largest joint error from the commanded position, degrees, over `seconds` of holding.
fn hold_error_deg(w: &mut SimWorld, robot: &str, seconds: f64) -> (f64, String) {
    let (q0, _) = w.joint_state(robot).expect("robot");
    let model = w.robot(robot).expect("robot").model.clone();
    w.command_positions(robot, &q0).expect("command");
    let mut worst = (0.0, String::new());
    let steps = (seconds / w.timestep_s()) as usize;
    for k in 0..steps {
        w.step();
        let touching = robot_contacts(w, robot);
        assert!(touching.is_empty(), "{robot} must hold its pose in free space, but touches {touching:?}");
        if k * 4 < steps {
            continue; // let the integral action settle first
        }
        let (q, _) = w.joint_state(robot).expect("robot");
        for j in model.actuated_joints() {
            if matches!(model.joints[j].kind, ct_scene::JointKind::Prismatic) {
                continue;
            }
            let e = (q[j] - q0[j]).abs().to_degrees();
            if e > worst.0 {
                worst = (e, model.joints[j].name.clone());
            }
        }
    }
    worst
}

/// Names of the bodies robot `robot` touches (other than itself).
fn robot_contacts(w: &SimWorld, robot: &str) -> Vec<String> {
    let is_robot = |id| matches!(w.body_info(id), Some((_, ct_types::BodyClass::RobotLink { robot: r, .. })) if r == robot);
    w.contacts()
        .iter()
        .filter(|c| is_robot(c.a) != is_robot(c.b))
        .map(|c| format!("{} - {}", w.body_info(c.a).map(|i| i.0).unwrap_or("?"), w.body_info(c.b).map(|i| i.0).unwrap_or("?")))
        .collect()
}

#[test]
fn each_robot_holds_a_commanded_pose_under_gravity() {
    // The KR16 stretched out horizontally (worst case for gravity on A2 and A3).
    let mut w = build("kr16_stereo.toml", 1);
    let model = w.robot("kr16").expect("kr16").model.clone();
    let q = model.positions_from_names([("joint_a2", -0.3), ("joint_a3", 0.3), ("joint_a5", 0.5)]).expect("joints");
    w.set_robot_positions("kr16", &q).expect("set");
    let (err, joint) = hold_error_deg(&mut w, "kr16", 3.0);
    assert!(err < 0.5, "KR16 {joint} sagged {err:.3}° under gravity");

    let mut w = build_robot_only("meka_conveyor.toml", 1);
    let model = w.robot("meka").expect("meka").model.clone();
    // Torso pitched forward, arm swung back and out with the elbow bent: clear of the belt.
    let q = model.positions_from_names([("m3joint_ma10_j0", -0.5), ("m3joint_ma10_j1", 0.4), ("m3joint_ma10_j3", 0.6), ("m3joint_mt3_j1", 0.25)]).expect("joints");
    w.set_robot_positions("meka", &q).expect("set");
    let (err, joint) = hold_error_deg(&mut w, "meka", 3.0);
    assert!(err < 0.5, "Meka {joint} sagged {err:.3}° under gravity");
}

#[test]
fn each_robot_follows_a_joint_step_within_its_velocity_limits() {
    for (world_name, robot, joint, step_rad) in [("kr16_stereo.toml", "kr16", "joint_a1", 2.0), ("kr16_stereo.toml", "kr16", "joint_a3", -1.5), ("meka_conveyor.toml", "meka", "m3joint_ma10_j0", 0.8), ("meka_conveyor.toml", "meka", "m3joint_mt3_j1", 0.25)] {
        let mut w = build_robot_only(world_name, 2);
        let model = w.robot(robot).expect("robot").model.clone();
        let j = model.joint_index(joint).expect("joint");
        let limit = model.joints[j].limits.expect("limits").velocity;
        let (q0, _) = w.joint_state(robot).expect("state");
        w.command_positions(robot, &q0).expect("hold");
        let goal = q0[j] + step_rad;
        w.command_joint(robot, joint, JointCommand::Position(goal)).expect("command");
        let mut peak: f64 = 0.0;
        let mut peak_all = (0.0f64, String::new());
        for _ in 0..(12.0 / w.timestep_s()) as usize {
            w.step();
            let touching = robot_contacts(&w, robot);
            assert!(touching.is_empty(), "{robot} {joint}: the step must stay in free space, but the robot touches {touching:?}");
            let (_, v) = w.joint_state(robot).expect("state");
            peak = peak.max(v[j].abs());
            for k in model.actuated_joints() {
                let lim = model.joints[k].limits.expect("limits").velocity;
                if v[k].abs() / lim > peak_all.0 {
                    peak_all = (v[k].abs() / lim, model.joints[k].name.clone());
                }
            }
        }
        let (q, _) = w.joint_state(robot).expect("state");
        assert!((q[j] - goal).abs().to_degrees() < 0.5, "{robot} {joint}: reached {:.4} for goal {goal:.4}", q[j]);
        assert!(peak <= limit, "{robot} {joint}: peak velocity {peak:.4} rad/s above the limit {limit:.4}");
        assert!(peak >= 0.9 * VELOCITY_MARGIN * limit, "{robot} {joint}: the step should be taken near the limit, peak {peak:.4} of {limit:.4}");
        assert!(peak_all.0 <= 1.0, "{robot}: {} moved at {:.2} of its velocity limit", peak_all.1, peak_all.0);
    }
}

#[test]
fn mimic_joints_follow_their_leader() {
    let mut w = build("kr16_stereo.toml", 3);
    w.command_joint("kr16", "gripper_finger_left", JointCommand::Position(0.045)).expect("command");
    assert!(w.command_joint("kr16", "gripper_finger_right", JointCommand::Position(0.0)).is_err(), "a mimic follower cannot be commanded");
    w.step_for(1.5);
    let model = w.robot("kr16").expect("kr16").model.clone();
    let (q, _) = w.joint_state("kr16").expect("state");
    let (l, r) = (q[model.joint_index("gripper_finger_left").expect("l")], q[model.joint_index("gripper_finger_right").expect("r")]);
    assert!((l - 0.045).abs() < 5e-4 && (r - 0.045).abs() < 5e-4, "fingers at {l} and {r}");
}

#[test]
fn link_bodies_sit_where_forward_kinematics_puts_them() {
    let mut w = build("kr16_stereo.toml", 4);
    w.step_for(0.5);
    let fk = w.link_poses("kr16").expect("kr16");
    let r = w.robot("kr16").expect("kr16");
    for (l, body) in r.body_poses(&w).iter().enumerate() {
        if let Some(body) = body {
            let (dt, dr) = celltwin_scenarios::pose_error(body, &fk[l]);
            assert!(dt < 1e-4 && dr < 1e-4, "{}: {dt} m, {dr} rad", r.model.links[l].name);
        }
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_heap() {
    let run = |seed: u64| {
        let mut w = build("bin_picking.toml", seed);
        w.step_for(1.0);
        (w.state_digest(), w.snapshot())
    };
    let (a, snap_a) = run(11);
    let (b, snap_b) = run(11);
    let (c, _) = run(12);
    assert_eq!(a, b, "two runs of the same seed differ");
    assert_eq!(serde_json::to_string(&snap_a).expect("json"), serde_json::to_string(&snap_b).expect("json"));
    assert_ne!(a, c, "another seed must give another heap");
}
