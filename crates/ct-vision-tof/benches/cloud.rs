//! Normals and RANSAC plane on the cloud of `shared/peers/open3d_cloud.py`, and whole-frame
//! perception of rendered SR4000 frames of the Meka cell.
//!
//! **The peer's cloud, reproduced.** A 176 × 144 camera (f = 141.4 px) 0.6 m above the plane
//! z = 0, looking down; a cylinder of radius 3 cm lies on the plane along y; every ray hits
//! (25 344 points, 2016 on the cylinder); Gaussian noise σ = 5 mm on x, y and z. The same
//! generation procedure with our seeded stream instead of numpy's (so the noise values
//! differ), expressed in the OpenCV camera frame (`x, −y, 0.6 − z` of the peer's frame, a
//! rigid change of frame that leaves the geometry and the isotropic noise as they are).
//! Before timing, the quality is printed: the median `|n_z|` of the normals (the peer prints
//! Open3D's, 0.7753), how often the grid search's neighbourhoods equal the exact k-NN, and the
//! plane's inliers.
//!
//! Run `cargo bench -p ct-vision-tof --bench cloud`; the peer beside it, in the same sitting:
//! `LD_LIBRARY_PATH=/tmp/peers-deb/root/usr/lib/x86_64-linux-gnu /tmp/peers-venv/bin/python
//! shared/peers/open3d_cloud.py`.

#[path = "../tests/rendered/scene.rs"]
mod scene;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ct_types::{PartKind, stream_rng};
use ct_vision_tof::classifier::TargetClassifier;
use ct_vision_tof::cloud::PointCloud;
use ct_vision_tof::mlp::TrainConfig;
use ct_vision_tof::normals::{
    NeighbourSearch, NormalConfig, PointTree, estimate_normals, grid_neighbours,
};
use ct_vision_tof::pipeline::{TofPipeline, TofPipelineConfig};
use ct_vision_tof::plane::{PlaneConfig, ransac_plane};
use ct_vision_tof::training::training_samples;
use rand::Rng;

const W: usize = 176;
const H: usize = 144;
const F: f64 = 141.4;
const CAM_Z: f64 = 0.6;
const R: f64 = 0.03;
const SIGMA: f64 = 0.005;

/// The peer's cloud (see the module docs) and the number of cylinder points.
fn peer_cloud() -> (PointCloud, usize) {
    let mut rng = stream_rng(0, "bench/open3d_cloud");
    let mut uniform = move || (f64::from(rng.next_u32()) + 0.5) / 4_294_967_296.0;
    let mut normal = move || {
        let (a, b) = (uniform(), uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let mut on_cylinder = 0;
    let mut points = Vec::with_capacity(W * H);
    for row in 0..H {
        for col in 0..W {
            let (u, v) = (
                col as f64 - (W as f64 - 1.0) / 2.0,
                row as f64 - (H as f64 - 1.0) / 2.0,
            );
            let d = [u / F, v / F, -1.0];
            let mut t = CAM_Z;
            let a = d[0] * d[0] + d[2] * d[2];
            let b = 2.0 * d[2] * (CAM_Z - R);
            let c = (CAM_Z - R).powi(2) - R * R;
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                on_cylinder += 1;
                t = t.min((-b - disc.sqrt()) / (2.0 * a));
            }
            let p = [
                t * d[0] + normal() * SIGMA,
                t * d[1] + normal() * SIGMA,
                CAM_Z + t * d[2] + normal() * SIGMA,
            ];
            points.push((
                row * W + col,
                [p[0] as f32, -p[1] as f32, (CAM_Z - p[2]) as f32],
            ));
        }
    }
    (PointCloud::from_pixels(W, H, points), on_cylinder)
}

fn median_abs_nz(cloud: &PointCloud, cfg: &NormalConfig) -> f64 {
    let n = estimate_normals(cloud, cfg).expect("normals");
    let mut z: Vec<f32> = n.z.iter().map(|v| v.abs()).collect();
    z.sort_by(f32::total_cmp);
    f64::from(z[z.len() / 2])
}

fn open3d_plane(probability: f64) -> PlaneConfig {
    // Open3D's segment_plane(distance_threshold = 0.01, ransac_n = 3, num_iterations = 1000).
    PlaneConfig {
        distance_m: 0.01,
        normal_angle_deg: 90.0,
        max_iterations: 1000,
        probability,
        min_inliers: 3,
        score_stride: 1,
        score_with_normals: false,
        seed: 0,
    }
}

fn peer(c: &mut Criterion) {
    let (cloud, on_cylinder) = peer_cloud();
    let grid = NormalConfig {
        k: 10,
        search: NeighbourSearch::Grid { half_window: 3 },
    };
    let tree = NormalConfig {
        k: 10,
        search: NeighbourSearch::Tree,
    };
    let (mut a, mut b, mut same) = (Vec::new(), Vec::new(), 0);
    let t = PointTree::new(&cloud);
    for i in 0..cloud.len() {
        grid_neighbours(&cloud, i, 10, 3, &mut a);
        t.nearest(cloud.point(i), 10, &mut b);
        a.sort_unstable();
        b.sort_unstable();
        same += usize::from(a == b);
    }
    let adaptive = ransac_plane(&cloud, None, &open3d_plane(0.999_999_99))
        .expect("ok")
        .expect("plane");
    let forced = ransac_plane(&cloud, None, &open3d_plane(1.0))
        .expect("ok")
        .expect("plane");
    let wide = |h| NormalConfig {
        k: 10,
        search: NeighbourSearch::Grid { half_window: h },
    };
    println!(
        "peer cloud: median |n_z| k = 10 with the grid window 9×9: {:.4}, 11×11: {:.4}",
        median_abs_nz(&cloud, &wide(4)),
        median_abs_nz(&cloud, &wide(5))
    );
    println!(
        "peer cloud: {} points ({on_cylinder} on the cylinder); median |n_z| k = 10: grid {:.4}, tree {:.4} (Open3D 0.7753); grid neighbourhoods equal to exact k-NN: {:.1} %; plane adaptive: {} inliers after {} hypotheses, forced: {} inliers after {}; rayon threads {}",
        cloud.len(),
        median_abs_nz(&cloud, &grid),
        median_abs_nz(&cloud, &tree),
        100.0 * same as f64 / cloud.len() as f64,
        adaptive.inliers.len(),
        adaptive.iterations,
        forced.inliers.len(),
        forced.iterations,
        rayon::current_num_threads()
    );
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let mut g = c.benchmark_group("peer_cloud");
    g.bench_function("normals_k10_grid", |bch| {
        bch.iter(|| estimate_normals(black_box(&cloud), &grid).expect("normals"))
    });
    g.bench_function("normals_k10_grid_1thread", |bch| {
        bch.iter(|| one.install(|| estimate_normals(black_box(&cloud), &grid).expect("normals")))
    });
    g.bench_function("normals_k10_grid_9x9", |bch| {
        bch.iter(|| estimate_normals(black_box(&cloud), &wide(4)).expect("normals"))
    });
    g.bench_function("normals_k10_grid_11x11", |bch| {
        bch.iter(|| estimate_normals(black_box(&cloud), &wide(5)).expect("normals"))
    });
    g.bench_function("normals_k10_tree", |bch| {
        bch.iter(|| estimate_normals(black_box(&cloud), &tree).expect("normals"))
    });
    g.bench_function("ransac_plane_adaptive", |bch| {
        bch.iter(|| ransac_plane(black_box(&cloud), None, &open3d_plane(0.999_999_99)).expect("ok"))
    });
    g.bench_function("ransac_plane_forced_1000", |bch| {
        bch.iter(|| ransac_plane(black_box(&cloud), None, &open3d_plane(1.0)).expect("ok"))
    });
    g.bench_function("ransac_plane_forced_1000_1thread", |bch| {
        bch.iter(|| {
            one.install(|| ransac_plane(black_box(&cloud), None, &open3d_plane(1.0)).expect("ok"))
        })
    });
    g.bench_function("normals_grid_plus_ransac_adaptive", |bch| {
        bch.iter(|| {
            let n = estimate_normals(black_box(&cloud), &grid).expect("normals");
            (
                n.x.len(),
                ransac_plane(&cloud, None, &open3d_plane(0.999_999_99)).expect("ok"),
            )
        })
    });
    g.finish();
}

fn meka(c: &mut Criterion) {
    use scene::*;
    let cfg = TofPipelineConfig::meka_conveyor();
    // A classifier from 20 rendered layouts, for the fusion frames.
    let mut samples = Vec::new();
    for seed in 0..20 {
        let cell = random_cell(seed);
        let (f, calib, sf) = render(&cell, seed);
        let p = TofPipeline::new(&calib, &cfg, None).expect("pipeline");
        samples.extend(
            training_samples(&p, &f, &[], &labels_of(&cell, &sf))
                .expect("samples")
                .into_iter()
                .map(|s| s.sample),
        );
    }
    let (classifier, _) =
        TargetClassifier::train(&samples, cfg.features, &TrainConfig::paper(7)).expect("train");
    let o = Object {
        kind: PartKind::Cylinder,
        xy: [0.55, 0.0],
        yaw: 0.0,
    };
    let others = [
        Object {
            kind: PartKind::Bottle,
            xy: [0.53, -0.17],
            yaw: 0.0,
        },
        Object {
            kind: PartKind::Cup,
            xy: [0.57, 0.16],
            yaw: 0.0,
        },
        Object {
            kind: PartKind::Block,
            xy: [0.55, 0.28],
            yaw: 0.4,
        },
    ];
    let clear = cell(&[o, others[0], others[1], others[2]], None, None);
    let hidden = cell(
        &[o, others[0], others[1], others[2]],
        Some(Hand::occluding(o.xy, 0.035, 0.095, 0.05, 0.0)),
        None,
    );
    let mut g = c.benchmark_group("meka_frame");
    for (name, cell) in [("ransac", &clear), ("fusion", &hidden)] {
        let (f, calib, _) = render(cell, 1);
        let p = TofPipeline::new(&calib, &cfg, Some(&classifier)).expect("pipeline");
        let scene = p.perceive(&f).expect("perceive");
        println!(
            "meka frame '{name}': {:?} within reach {}, after the belt {}, target {:?}, {} regions",
            scene.cloud,
            scene.cloud.within_reach,
            scene.cloud.after_belt,
            scene.target.as_ref().map(|t| t.source),
            scene.regions.len()
        );
        g.bench_function(format!("perceive_{name}"), |bch| {
            bch.iter(|| p.perceive(black_box(&f)).expect("perceive"))
        });
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        g.bench_function(format!("perceive_{name}_1thread"), |bch| {
            bch.iter(|| one.install(|| p.perceive(black_box(&f)).expect("perceive")))
        });
        g.bench_function(format!("depth_stage_{name}"), |bch| {
            bch.iter(|| p.depth_stage(black_box(&f)).expect("depth"))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = peer, meka
}
criterion_main!(benches);
