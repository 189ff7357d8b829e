//! Clearance queries at control rate: the Meka arm (shoulder to finger tips, 10 links) against
//! the conveyor belt and its frame, as a cell would score it every control period, in the
//! start posture (arm 0.41 m above the belt) and reaching over it (wrist 3 cm above it);
//! the same for a planned posture (forward kinematics first); and one free box against every
//! fixture.
//!
//! Run: `cargo bench -p ct-physics --bench clearance` (criterion; `-- --quick` for a short pass).

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use ct_physics::{BodyFilter, LinkFilter, SimWorld};
use ct_types::{Iso3, Shape};

fn clearance(c: &mut Criterion) {
    let source = ct_scene::embedded::source();
    let mut spec =
        ct_scene::load_world(&source, "worlds/meka_conveyor.toml".as_ref()).expect("world");
    spec.spawner = None;
    let mut w = SimWorld::build(Arc::new(spec), 1).expect("builds");
    let model = w.robot("meka").expect("meka").model.clone();
    let arm = LinkFilter::Subtree("shoulderupper_RIGHT".into());
    let belt = BodyFilter::Named(vec!["belt".into()]);
    let start = w.joint_state("meka").expect("meka").0;
    let reach = model
        .positions_from_names([
            ("m3joint_ma10_j0", 1.2),
            ("m3joint_ma10_j1", 0.17),
            ("m3joint_ma10_j3", 0.0),
            ("m3joint_mt3_j1", 0.6),
        ])
        .expect("joints");
    let mut group = c.benchmark_group("clearance");
    for (name, q) in [("start", &start), ("reaching", &reach)] {
        w.set_robot_positions("meka", q).expect("teleport");
        let d = w
            .min_distance("meka", &arm, &belt)
            .expect("query")
            .expect("a pair");
        eprintln!(
            "meka arm – belt, {name}: {:.4} m ({} – {})",
            d.distance_m, d.link, d.body_name
        );
        group.bench_function(format!("meka_arm_vs_conveyor_{name}"), |b| {
            b.iter(|| black_box(w.min_distance("meka", &arm, &belt)))
        });
        group.bench_function(format!("meka_arm_vs_conveyor_planned_{name}"), |b| {
            b.iter(|| black_box(w.min_distance_at("meka", q, &arm, &belt)))
        });
    }
    group.bench_function("meka_whole_robot_vs_all_fixtures", |b| {
        b.iter(|| black_box(w.min_distance("meka", &LinkFilter::All, &BodyFilter::Fixtures)))
    });
    let cube = Shape::Cuboid {
        half_extents: [0.03, 0.03, 0.03],
    };
    let at = Iso3::translation(0.5, -0.2, 1.0);
    group.bench_function("box_vs_fixtures", |b| {
        b.iter(|| black_box(w.distance_to_fixtures(&cube, &at)))
    });
    group.finish();
}

criterion_group!(benches, clearance);
criterion_main!(benches);
