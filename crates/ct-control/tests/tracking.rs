//! The trackers on the Meka's right arm, kinematically (each period the joints become the
//! commanded `next_q`): the MPC keeps the arm's spheres out of the conveyor's bounding box
//! where the IK baseline drives into it (Meka paper Fig. 7a), tracks a target riding the belt
//! (Fig. 7b), stays within every joint limit, and survives infeasible problems.

use ct_control::{
    ArmModel, BoxObstacle, IkTrackerConfig, MpcConfig, SolveStatus, Tracker, TrackerStep,
    constant_velocity_reference, make_tracker,
};
use ct_scene::RobotModel;
use ct_types::{Shape, Vec3, na};

fn meka() -> RobotModel {
    ct_scene::load_robot(
        &ct_scene::embedded::source(),
        "robots/meka/meka.urdf".as_ref(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn arm() -> ArmModel {
    ArmModel::meka_right_arm(&meka()).expect("arm")
}

/// The conveyor's bounding box in `worlds/meka_conveyor.toml`, in its own frame (yawed 90°:
/// its length runs along world y): 1.6 m long, the 0.30 m belt on a frame 2 cm wider each side
/// (as ct-physics builds it), from the floor to the belt top at 0.85 m, centred 0.55 m ahead.
fn belt() -> BoxObstacle {
    let yaw = ct_types::UnitQuat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
    BoxObstacle::new(
        Vec3::new(0.55, 0.0, 0.425),
        yaw,
        Vec3::new(0.80, 0.17, 0.425),
    )
    .expect("box")
}

/// The world's ready pose: j0 = 30°, j1 = 10°, j3 = 60°.
fn ready() -> Vec<f64> {
    let d = std::f64::consts::PI / 180.0;
    vec![30.0 * d, 10.0 * d, 0.0, 60.0 * d, 0.0, 0.0, 0.0]
}

fn tracker(name: &str) -> Box<dyn Tracker> {
    make_tracker(
        name,
        arm(),
        MpcConfig::default(),
        IkTrackerConfig::default(),
    )
    .expect("tracker")
}

/// What a run did, period by period.
struct Run {
    q: Vec<Vec<f64>>,
    steps: Vec<TrackerStep>,
    /// The reference point each period aimed at (one period ahead).
    aims: Vec<Vec3>,
}

/// Runs `periods` periods from `q0`; `reference(t)` is the tool position wanted at time `t`.
fn run(
    tracker: &mut dyn Tracker,
    q0: Vec<f64>,
    periods: usize,
    obstacles: &[BoxObstacle],
    reference: impl Fn(f64) -> Vec3,
) -> Run {
    let dt = tracker.period_s();
    let mut q = q0;
    let mut out = Run {
        q: vec![q.clone()],
        steps: Vec::new(),
        aims: Vec::new(),
    };
    for i in 0..periods {
        let t = i as f64 * dt;
        let refs: Vec<Vec3> = (1..=tracker.horizon())
            .map(|k| reference(t + k as f64 * dt))
            .collect();
        let step = tracker
            .step(&q, &refs, obstacles)
            .unwrap_or_else(|e| panic!("period {i}: {e}"));
        q = step.next_q.clone();
        out.aims.push(refs[0]);
        out.q.push(q.clone());
        out.steps.push(step);
    }
    out
}

/// Smallest clearance of any arm sphere to `obstacle` over the run (executed positions).
fn min_clearance(arm: &ArmModel, run: &Run, obstacle: &BoxObstacle) -> f64 {
    let radii: Vec<f64> = arm.points().map(|p| p.radius).collect();
    run.q
        .iter()
        .map(|q| {
            arm.kinematics(q)
                .points
                .iter()
                .zip(&radii)
                .map(|(c, r)| obstacle.signed_distance(c) - r)
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Smallest clearance of the hand's, wrist's and forearm's collision shapes (their surfaces
/// sampled every 4 mm, so at most about 3 mm too large) to `obstacle` over the run.
/// `full` holds the positions of the joints outside the arm (URDF order).
fn min_shape_clearance(
    model: &RobotModel,
    full: &[f64],
    arm: &ArmModel,
    run: &Run,
    obstacle: &BoxObstacle,
) -> f64 {
    let links = [
        "elbowclevis_RIGHT",
        "wrist_RIGHT",
        "w_differential_RIGHT",
        "handmount_RIGHT",
        "palm",
        "hand_finger_left",
        "hand_finger_right",
    ];
    // Surface samples of every collision shape of those links, in their link frames.
    let mut samples: Vec<(usize, Vec<Vec3>)> = Vec::new();
    for name in links {
        let li = model.link_index(name).expect("link");
        for c in &model.links[li].collisions {
            let local = surface_samples(&c.shape, 0.004);
            samples.push((
                li,
                local
                    .iter()
                    .map(|p| (c.link_from_shape * na::Point3::from(*p)).coords)
                    .collect(),
            ));
        }
    }
    let mut worst = f64::INFINITY;
    for q in &run.q {
        let mut full = model.complete_positions(full);
        arm.chain.into_full(q, &mut full);
        let fk = model.forward_kinematics(&full);
        for (li, pts) in &samples {
            for p in pts {
                worst =
                    worst.min(obstacle.signed_distance(&(fk[*li] * na::Point3::from(*p)).coords));
            }
        }
    }
    worst
}

/// Points on the surface of a box or cylinder, about `step` apart.
fn surface_samples(shape: &Shape, step: f64) -> Vec<Vec3> {
    let grid = |a: f64, b: f64| {
        let n = ((b - a) / step).ceil().max(1.0) as usize;
        (0..=n).map(move |i| a + (b - a) * i as f64 / n as f64)
    };
    let mut out = Vec::new();
    match *shape {
        Shape::Cuboid { half_extents: h } => {
            for axis in 0..3 {
                let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                for s in [-1.0, 1.0] {
                    for a in grid(-h[u], h[u]) {
                        for b in grid(-h[w], h[w]) {
                            let mut p = Vec3::zeros();
                            (p[axis], p[u], p[w]) = (s * h[axis], a, b);
                            out.push(p);
                        }
                    }
                }
            }
        }
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            let n = ((std::f64::consts::TAU * radius / step).ceil() as usize).max(8);
            for z in grid(-half_length, half_length) {
                for k in 0..n {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    out.push(Vec3::new(radius * t.cos(), radius * t.sin(), z));
                }
            }
            for r in grid(0.0, radius) {
                for k in 0..n {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    out.push(Vec3::new(r * t.cos(), r * t.sin(), half_length));
                    out.push(Vec3::new(r * t.cos(), r * t.sin(), -half_length));
                }
            }
        }
        _ => panic!("the Meka's arm has boxes and cylinders only"),
    }
    out
}

/// Every command within the velocity and acceleration limits (the trackers' 0.9 share of the
/// URDF's) and every position within the joint limits.
fn assert_within_limits(arm: &ArmModel, run: &Run, dt: f64) {
    let mut v_prev = vec![0.0; arm.dof()];
    for (i, s) in run.steps.iter().enumerate() {
        for (k, j) in arm.chain.joints.iter().enumerate() {
            let (v, q) = (s.velocity[k], run.q[i + 1][k]);
            assert!(
                v.abs() <= 0.9 * j.velocity + 1e-9,
                "period {i}: {} at {v} rad/s (limit {})",
                j.name,
                j.velocity
            );
            assert!(
                (v - v_prev[k]).abs() <= 0.9 * j.acceleration * dt + 1e-9,
                "period {i}: {} changes by {} rad/s in one period",
                j.name,
                v - v_prev[k]
            );
            assert!(
                q >= j.lower && q <= j.upper,
                "period {i}: {} at {q} outside [{}, {}]",
                j.name,
                j.lower,
                j.upper
            );
        }
        v_prev.clone_from(&s.velocity);
    }
}

/// RMS tool-point error against the aimed reference from period `from` on, over the periods
/// where `count` says so.
fn rms_error(arm: &ArmModel, run: &Run, from: usize, count: impl Fn(Vec3) -> bool) -> (f64, usize) {
    let errs: Vec<f64> = (from..run.steps.len())
        .filter(|&i| count(run.aims[i]))
        .map(|i| (arm.tcp(&run.q[i + 1]) - run.aims[i]).norm())
        .collect();
    (
        (errs.iter().map(|e| e * e).sum::<f64>() / errs.len().max(1) as f64).sqrt(),
        errs.len(),
    )
}

/// Fig. 7a: from above the belt's near edge the reference dips in a V to 1 cm below the belt
/// top, 2 cm in from the belt's edge (inside the conveyor's box), and rises again, 0.2 m along
/// the belt each way at about 5 cm/s.
fn dip(t: f64) -> Vec3 {
    let (a, m, b) = (
        Vec3::new(0.40, -0.40, 1.05),
        Vec3::new(0.42, -0.20, 0.84),
        Vec3::new(0.40, 0.0, 1.05),
    );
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
fn the_mpc_keeps_the_arm_out_of_the_belt_box_where_ik_enters_it() {
    // Upright, no part of the arm reaches the belt's box (its near top edge is 0.82 m from the
    // shoulder, the finger tips 0.80 m at most): the torso leans forward 10° (the slave joint
    // doubles it at the shoulders) for the arm to reach into it.
    let model = meka();
    let torso = model
        .positions_from_names([("m3joint_mt3_j1", 10f64.to_radians())])
        .expect("torso");
    let arm = ArmModel::new(
        &model,
        "upper",
        "hand_tcp",
        &torso,
        ct_control::meka_arm_points(),
    )
    .expect("arm");
    let belt = belt();
    let cfg = MpcConfig::default();
    let periods = 300;
    let mut mpc =
        make_tracker("mpc", arm.clone(), cfg.clone(), IkTrackerConfig::default()).expect("mpc");
    let with_mpc = run(mpc.as_mut(), ready(), periods, &[belt], dip);
    let mut ik =
        make_tracker("ik", arm.clone(), cfg.clone(), IkTrackerConfig::default()).expect("ik");
    let with_ik = run(ik.as_mut(), ready(), periods, &[belt], dip);

    let (c_mpc, c_ik) = (
        min_clearance(&arm, &with_mpc, &belt),
        min_clearance(&arm, &with_ik, &belt),
    );
    let (s_mpc, s_ik) = (
        min_shape_clearance(&model, &torso, &arm, &with_mpc, &belt),
        min_shape_clearance(&model, &torso, &arm, &with_ik, &belt),
    );
    let tcp_r = arm.points().next().map(|p| p.radius).unwrap_or(0.0);
    // Where the reference leaves the hand's sphere room (clearance ≥ margin + 1 cm), after a
    // 2 s acquisition, the MPC tracks it.
    let feasible = |r: Vec3| belt.signed_distance(&r) - tcp_r >= cfg.margin_m + 0.01;
    let (rms, counted) = rms_error(&arm, &with_mpc, 40, feasible);
    let (rms_ik, _) = rms_error(&arm, &with_ik, 40, feasible);
    let worst_status = with_mpc
        .steps
        .iter()
        .filter(|s| !s.status.is_feasible())
        .count();
    let iters = with_mpc
        .steps
        .iter()
        .map(|s| s.iterations)
        .max()
        .unwrap_or(0);
    let bound = with_mpc
        .steps
        .iter()
        .filter(|s| s.constraints.iter().any(|c| c.binding))
        .count();
    println!(
        "Fig. 7a dip: min sphere clearance MPC {c_mpc:.4} m (margin {}), IK {c_ik:.4} m; min collision-shape clearance MPC {s_mpc:.4} m, IK {s_ik:.4} m; tracking RMS where feasible MPC {rms:.4} m over {counted} periods (IK {rms_ik:.4} m); {bound} periods with a binding face; {worst_status} infeasible periods; at most {iters} iterations",
        cfg.margin_m
    );
    assert!(
        c_mpc >= cfg.margin_m - 1e-3,
        "the MPC's arm came within {c_mpc} m of the belt box"
    );
    assert!(
        s_mpc > 0.0,
        "the MPC's hand or forearm collision shapes touched the belt box ({s_mpc} m)"
    );
    assert!(
        c_ik < 0.0 && s_ik < 0.0,
        "the IK baseline was expected to enter the box, its clearances stayed {c_ik} m (spheres) and {s_ik} m (shapes)"
    );
    assert!(bound > 0, "the box constraint never bound");
    assert!(
        rms <= 0.02 && counted > 50,
        "tracking RMS {rms} m over {counted} periods"
    );
    assert_eq!(worst_status, 0);
    assert_within_limits(&arm, &with_mpc, cfg.period_s);
    assert_within_limits(&arm, &with_ik, cfg.period_s);
}

#[test]
fn the_mpc_follows_a_target_riding_the_belt_at_five_centimetres_per_second() {
    let arm = arm();
    let belt = belt();
    let cfg = MpcConfig::default();
    // A target on the belt's centre line, 5 cm above its top, moving along +y at 5 cm/s; the
    // hand keeps 0.10 m in front (toward the robot) and 0.15 m above it.
    let (start, vel, standoff) = (
        Vec3::new(0.55, -0.45, 0.90),
        Vec3::new(0.0, 0.05, 0.0),
        Vec3::new(-0.10, 0.0, 0.15),
    );
    let mut mpc = tracker("mpc");
    let dt = mpc.period_s();
    let mut q = ready();
    let mut errs = Vec::new();
    let mut qs = vec![q.clone()];
    let mut steps = Vec::new();
    for i in 0..240 {
        let t = i as f64 * dt;
        // The caller predicts the target at constant velocity from its present position.
        let refs = constant_velocity_reference(start + vel * t, vel, standoff, dt, mpc.horizon());
        let step = mpc.step(&q, &refs, &[belt]).expect("step");
        q = step.next_q.clone();
        if t >= 3.0 {
            errs.push((arm.tcp(&q) - refs[0]).norm());
        }
        qs.push(q.clone());
        steps.push(step);
    }
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    let worst = errs.iter().copied().fold(0.0, f64::max);
    let run = Run {
        q: qs,
        steps,
        aims: Vec::new(),
    };
    let clearance = min_clearance(&arm, &run, &belt);
    println!(
        "Fig. 7b belt target at 5 cm/s: RMS {rms:.4} m, worst {worst:.4} m over {} periods after 3 s; min sphere clearance {clearance:.3} m",
        errs.len()
    );
    assert!(rms <= 0.02, "RMS tracking error {rms} m");
    assert!(clearance >= cfg.margin_m - 1e-3, "clearance {clearance} m");
    assert_within_limits(&arm, &run, dt);
}

#[test]
fn an_infeasible_squeeze_is_relaxed_or_stopped_never_a_panic() {
    let arm = arm();
    let q0 = ready();
    let z = arm.tcp(&q0).z;
    // Two slabs 14 cm apart about the hand: its 6 cm sphere plus the 3 cm margin fits neither.
    let below = BoxObstacle::from_corners(
        Vec3::new(-2.0, -2.0, z - 1.0),
        Vec3::new(2.0, 2.0, z - 0.07),
    )
    .expect("box");
    let above =
        BoxObstacle::from_corners(Vec3::new(0.5, -2.0, z + 0.07), Vec3::new(2.0, 2.0, z + 1.0))
            .expect("box");
    let mut mpc = tracker("mpc");
    let r = run(mpc.as_mut(), q0, 20, &[below, above], |_| {
        Vec3::new(0.6, -0.3, 1.3)
    });
    let not_feasible: Vec<&SolveStatus> = r
        .steps
        .iter()
        .map(|s| &s.status)
        .filter(|s| !s.is_feasible())
        .collect();
    println!(
        "squeeze: {} of 20 periods not feasible, e.g. {:?}",
        not_feasible.len(),
        not_feasible.first()
    );
    assert!(
        !not_feasible.is_empty(),
        "the squeeze was expected to be infeasible"
    );
    assert_within_limits(&arm, &r, MpcConfig::default().period_s);
}

#[test]
fn bad_inputs_are_errors() {
    let mut mpc = tracker("mpc");
    let q = ready();
    let p = Vec3::new(0.5, -0.3, 1.2);
    assert!(mpc.step(&q[..6], &[p], &[]).is_err());
    assert!(mpc.step(&q, &[], &[]).is_err());
    assert!(mpc.step(&q, &[Vec3::new(f64::NAN, 0.0, 1.0)], &[]).is_err());
    let mut nan_q = q.clone();
    nan_q[2] = f64::INFINITY;
    assert!(mpc.step(&nan_q, &[p], &[]).is_err());
    let mut bad = belt();
    bad.half_extents.x = -1.0;
    assert!(mpc.step(&q, &[p], &[bad]).is_err());
    assert!(
        make_tracker(
            "pid",
            arm(),
            MpcConfig::default(),
            IkTrackerConfig::default()
        )
        .is_err()
    );
    assert!(
        make_tracker(
            "mpc",
            arm(),
            MpcConfig {
                horizon: 0,
                ..MpcConfig::default()
            },
            IkTrackerConfig::default()
        )
        .is_err()
    );
    // A short reference is extended with its last point.
    let s = mpc.step(&q, &[p], &[]).expect("one point is enough");
    assert_eq!(s.predicted_tcp.len(), mpc.horizon());
}
