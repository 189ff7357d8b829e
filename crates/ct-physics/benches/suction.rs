//! What a suction cup costs per physics step, in the bin-picking world with its 30-part heap
//! settled and the KR16's cup over a prism lying in the out-tray: vacuum off; vacuum on but
//! not sealed (13 ray casts a step); sealed and holding the prism 5 cm up (the held part's
//! island also runs 8 extra solver iterations).
//!
//! Run: `cargo bench -p ct-physics --bench suction` (criterion; `-- --quick` for a short pass).

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use ct_control::{Chain, Kr16Ik};
use ct_physics::SimWorld;
use ct_types::{Iso3, PartKind, UnitQuat, Vec3, na};

/// The bin world with the KR16's cup `height` above the top of a prism in the tray, vacuum as
/// given; from a height under 1 cm the cup seals and lifts the prism 5 cm.
fn world(height: f64, vacuum: bool) -> SimWorld {
    let spec = Arc::new(
        ct_scene::load_world(
            &ct_scene::embedded::source(),
            "worlds/bin_picking.toml".as_ref(),
        )
        .expect("world"),
    );
    let mut w = SimWorld::build(spec.clone(), 1).expect("builds");
    w.settle();
    // A prism in the tray, away from the heap.
    let tray = spec.bins[1].world_from_floor;
    w.add_part(
        PartKind::SquarePrism,
        &(tray * Iso3::translation(0.0, 0.0, 0.0005)),
        "probe",
    )
    .expect("adds");
    w.step_for(0.3);
    let top = tray.translation.vector + Vec3::new(0.0, 0.0, 0.02);
    let model = &spec.robots[0].model;
    let ik = Kr16Ik::new(&Chain::new(model, "base_link", "tcp").expect("chain")).expect("KR16");
    let down = UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI);
    let (q0, _) = w.joint_state("kr16").expect("kr16");
    let at = |z: f64, from: &[f64]| {
        let q = ik
            .solve_nearest(
                &Iso3::from_parts(na::Translation3::from(top + Vec3::new(0.0, 0.0, z)), down),
                &ik.chain().from_full(from),
            )
            .expect("reachable");
        let mut full = from.to_vec();
        ik.chain().into_full(&q, &mut full);
        full
    };
    let start = at(height.max(0.002), &q0);
    w.set_robot_positions("kr16", &start).expect("teleport");
    w.command_positions("kr16", &start).expect("hold");
    w.set_suction("kr16", vacuum).expect("cup");
    w.step_for(0.5);
    if height < 0.01 {
        let lift = at(0.05, &start);
        w.command_positions("kr16", &lift).expect("lift");
        w.step_for(1.0);
        assert!(
            w.suction_state("kr16").expect("cup").sealed,
            "the bench must hold the prism"
        );
    }
    w
}

fn suction(c: &mut Criterion) {
    let mut group = c.benchmark_group("bin_world_step");
    group.sample_size(20);
    for (name, height, vacuum) in [
        ("vacuum_off", 0.05, false),
        ("vacuum_on_unsealed", 0.05, true),
        ("holding_a_part", 0.002, true),
    ] {
        let mut w = world(height, vacuum);
        group.bench_function(name, |b| b.iter(|| w.step()));
    }
    group.finish();
}

criterion_group!(benches, suction);
criterion_main!(benches);
