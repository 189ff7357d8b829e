//! Heap-and-settle benchmark, the same job as `../shared/peers/pybullet_bin.py`: a bin of
//! inner 0.6 × 0.4 m with 0.25 m walls (floor top at z = 0), N parts cycling through the
//! five peer shapes (50 g each), dropped on a jittered grid in layers 8 cm apart from
//! z = 0.30 m with uniformly random orientations, stepped for 3 simulated seconds.
//!
//! Reports wall seconds per simulated second for N = 5, 20, 50, at 240 Hz (the peer's step)
//! and at 120 Hz, with 1 cm walls (the peer's default) and 5 cm walls (our bin), and counts
//! parts that fell through the floor or left the bin.
//!
//! Run: `cargo bench -p ct-physics --bench heap` (criterion; `-- --quick` for a short pass).

use std::path::Path;
use std::sync::Arc;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ct_physics::SimWorld;

fn spec(n: usize, hz: f64, wall_m: f64) -> Arc<ct_scene::WorldSpec> {
    let text = format!(
        r#"
[world]
name = "bench_heap"
physics_hz = {hz}
floor = false

[[bins]]
name = "bin"
pose = {{ xyz = [0.0, 0.0, 0.0] }}
inner_size_m = [0.6, 0.4, 0.25]
wall_thickness_m = {wall_m}
friction = 0.5

[heap]
bin = "bin"
count = {n}
kinds = ["square_prism", "triangle_prism", "cross_prism", "star_prism", "cube"]
drop_height_m = 0.30
layer_spacing_m = 0.08
settle_max_s = 3.0
"#
    );
    Arc::new(ct_scene::parse_world(&ct_scene::MemorySource::new(), Path::new("bench_heap.toml"), &text).expect("bench world"))
}

/// Parts below the floor top or outside the inner footprint / above the rim after 3 s.
fn lost(world: &SimWorld) -> (usize, usize) {
    let mut below = 0;
    let mut outside = 0;
    for (_, kind, pose, _) in world.parts() {
        let centre = pose * ct_types::Point3::new(0.0, 0.0, kind.model().height_m / 2.0);
        if centre.z < -0.005 {
            below += 1;
        }
        if centre.x.abs() > 0.305 || centre.y.abs() > 0.205 || centre.z > 0.30 {
            outside += 1;
        }
    }
    (below, outside)
}

fn heap(c: &mut Criterion) {
    let mut group = c.benchmark_group("heap_settle_3s");
    group.sample_size(10);
    for &(hz, wall) in &[(240.0, 0.01), (240.0, 0.05), (120.0, 0.05)] {
        for &n in &[5usize, 20, 50] {
            let s = spec(n, hz, wall);
            // Lost-part check over the same 5 seeds each time, outside the timed loop.
            let mut worst = (0, 0);
            for seed in 0..5 {
                let mut w = SimWorld::build(s.clone(), seed).expect("builds");
                w.step_for(3.0);
                let l = lost(&w);
                worst = (worst.0.max(l.0), worst.1.max(l.1));
            }
            eprintln!("heap n={n} hz={hz} wall={wall}: worst of 5 drops: {} below floor, {} outside the bin", worst.0, worst.1);
            let mut seed = 0;
            group.bench_with_input(BenchmarkId::new(format!("{hz}hz_wall{wall}"), n), &n, |b, _| {
                b.iter(|| {
                    seed += 1;
                    let mut w = SimWorld::build(s.clone(), seed % 5).expect("builds");
                    w.step_for(3.0);
                    w.state_digest()
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, heap);
criterion_main!(benches);
