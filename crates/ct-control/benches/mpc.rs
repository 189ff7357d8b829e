//! One MPC period (linearisation, QP build, clarabel solve) for the Meka's 7-joint arm, at a
//! state where the belt box constraint binds (the bottom of the Fig. 7a dip), for a few
//! horizons. Prints the interior-point iterations of the benchmarked solve.

use criterion::{Criterion, criterion_group, criterion_main};
use ct_control::{ArmModel, BoxObstacle, MpcConfig, MpcTracker, Tracker};
use ct_types::Vec3;

fn setup(horizon: usize) -> (MpcTracker, Vec<f64>, Vec<Vec3>, BoxObstacle) {
    let model = ct_scene::load_robot(
        &ct_scene::embedded::source(),
        "robots/meka/meka.urdf".as_ref(),
    )
    .expect("meka");
    // As in tests/tracking.rs: the torso leans 10° forward so the arm reaches the belt's box.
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
    let yaw = ct_types::UnitQuat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
    let belt = BoxObstacle::new(
        Vec3::new(0.55, 0.0, 0.425),
        yaw,
        Vec3::new(0.80, 0.17, 0.425),
    )
    .expect("box");
    let mut mpc = MpcTracker::new(
        arm,
        MpcConfig {
            horizon,
            ..MpcConfig::default()
        },
    )
    .expect("mpc");
    let dt = mpc.period_s();
    let d = std::f64::consts::PI / 180.0;
    let mut q = vec![30.0 * d, 10.0 * d, 0.0, 60.0 * d, 0.0, 0.0, 0.0];
    let (a, m) = (Vec3::new(0.40, -0.40, 1.05), Vec3::new(0.42, -0.20, 0.84));
    let leg = (m - a).norm() / 0.05;
    let reference = |t: f64| a + (m - a) * ((t - 2.0).max(0.0) / leg).min(1.0);
    let refs = |t: f64| {
        (1..=horizon)
            .map(|k| reference(t + k as f64 * dt))
            .collect::<Vec<_>>()
    };
    // Drive to the bottom of the dip: the reference is inside the box, the hand rides on it.
    let periods = ((2.0 + leg) / dt) as usize;
    for i in 0..periods {
        q = mpc
            .step(&q, &refs(i as f64 * dt), &[belt])
            .expect("step")
            .next_q;
    }
    (mpc, q, refs(periods as f64 * dt), belt)
}

fn bench(c: &mut Criterion) {
    for horizon in [5, 10, 20, 30] {
        let (mpc, q, refs, belt) = setup(horizon);
        let probe = mpc.clone().step(&q, &refs, &[belt]).expect("step");
        println!(
            "horizon {horizon}: {} interior-point iterations, status {:?}, binding faces {}",
            probe.iterations,
            probe.status,
            probe.constraints.iter().filter(|c| c.binding).count()
        );
        c.bench_function(&format!("mpc_step_meka_h{horizon}"), |b| {
            b.iter_batched(
                || mpc.clone(),
                |mut m| m.step(&q, &refs, &[belt]).expect("step"),
                criterion::BatchSize::SmallInput,
            )
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
