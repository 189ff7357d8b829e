//! The back half of the bin-picking perception on one synthetic 640×480 capture: a heap of 24
//! parts of the five kinds (tilted up to 30°, stacked in layers, 2 mm depth noise, depth
//! smoothed over 5×5 pixels, one-pixel edge bands), the models trained from synthetic views
//! of every face. Measured: `interpret_regions` on the whole capture (all threads and one),
//! and each step on one surface.

use std::f64::consts::TAU;

use criterion::{Criterion, criterion_group, criterion_main};
use ct_types::na::{Rotation3, Translation3};
use ct_types::parts::section_polygon;
use ct_types::{CameraIntrinsics, DefocusConfig, Iso3, PartKind, Section, UnitQuat, Vec3};
use ct_vision_bin::features::macro_features;
use ct_vision_bin::pipeline::{BinPipelineConfig, RecognitionModels, SurfaceStatus, interpret_regions};
use ct_vision_bin::plane::{PlaneConfig, align_region};
use ct_vision_bin::synth::{self, SplitMix64, SynthOptions};
use ct_vision_bin::topmost::{TopmostConfig, occlusion_test};
use ct_vision_bin::training::{ModelTrainer, TrainingConfig, training_surface};

const KINDS: [PartKind; 5] = [PartKind::SquarePrism, PartKind::TrianglePrism, PartKind::CrossPrism, PartKind::StarPrism, PartKind::Cube];

fn outline(kind: PartKind) -> Vec<[f64; 2]> {
    match kind {
        PartKind::SquarePrism => section_polygon(Section::Square, true).0,
        PartKind::TrianglePrism => section_polygon(Section::Triangle, true).0,
        PartKind::CrossPrism => section_polygon(Section::Cross, true).0,
        PartKind::StarPrism => section_polygon(Section::Star, true).0,
        _ => vec![[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]],
    }
}

fn thickness(kind: PartKind) -> f64 {
    if kind == PartKind::Cube { 0.04 } else { 0.02 }
}

fn pose(xyz: [f64; 3], ax: f64, ay: f64, theta: f64) -> Iso3 {
    let r = Rotation3::from_axis_angle(&Vec3::x_axis(), -ax)
        * Rotation3::from_axis_angle(&Vec3::y_axis(), -ay)
        * Rotation3::from_axis_angle(&Vec3::z_axis(), theta);
    Iso3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuat::from_rotation_matrix(&r))
}

/// Tops at 24 angles, one side per prism at 8 (a side shown by turning its normal to the camera).
fn train(k: &CameraIntrinsics) -> RecognitionModels {
    let plane = PlaneConfig::default();
    let mut trainer = ModelTrainer::new();
    for kind in KINDS {
        let o = outline(kind);
        let mut faces: Vec<(&str, Option<usize>, usize)> = vec![(if kind == PartKind::Cube { "face" } else { "top" }, None, 24)];
        if kind != PartKind::Cube {
            faces.push(("side", Some(0), 8));
        }
        for (face, edge, n) in faces {
            for v in 0..n {
                let theta = TAU * v as f64 / n as f64;
                let camera_from_part = match edge {
                    None => pose([0.0, 0.0, 0.84], 0.0, 0.0, theta),
                    Some(i) => {
                        let (a, b) = (o[i], o[(i + 1) % o.len()]);
                        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                        let n = Vec3::new((b[1] - a[1]) / len, -(b[0] - a[0]) / len, 0.0);
                        let r = UnitQuat::from_axis_angle(&Vec3::z_axis(), theta)
                            * UnitQuat::rotation_between(&n, &-Vec3::z()).unwrap_or_else(UnitQuat::identity);
                        let centre = Vec3::new((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, thickness(kind) / 2.0);
                        Iso3::from_parts(Translation3::from(Vec3::new(0.0, 0.0, 0.84) - r * centre), r)
                    }
                };
                let cap = synth::render(k, &synth::prism_faces(&o, thickness(kind), &camera_from_part, 1), &SynthOptions::default());
                let s = training_surface(&cap.depth, &cap.regions, k, &plane).expect("training surface");
                trainer.add_view(kind.name(), face, &s, Some(theta)).expect("view");
            }
        }
    }
    trainer.finish(&TrainingConfig::default()).expect("models")
}

fn heap(k: &CameraIntrinsics, n: usize) -> synth::SynthCapture {
    let mut rng = SplitMix64(42);
    let mut centres: Vec<[f64; 2]> = Vec::new();
    let mut faces = vec![synth::floor_face(0.86, 1.0, 1)];
    for i in 0..n {
        let kind = KINDS[i % 5];
        let xy = [-0.17 + 0.34 * rng.unit(), -0.12 + 0.24 * rng.unit()];
        let below = centres.iter().filter(|c| (c[0] - xy[0]).hypot(c[1] - xy[1]) < 0.055).count();
        let tilt = if rng.unit() < 0.4 { 0.0 } else { 0.52 * rng.unit() };
        let dir = TAU * rng.unit();
        let p = pose([xy[0], xy[1], 0.86 - thickness(kind) - 0.022 * below as f64], tilt * dir.cos(), tilt * dir.sin(), TAU * rng.unit());
        faces.extend(synth::prism_faces(&outline(kind), thickness(kind), &p, 100 * (i as u32 + 1)));
        centres.push(xy);
    }
    synth::render(k, &faces, &SynthOptions { depth_noise_m: 0.002, depth_blur_px: 2, edge_band: true, seed: 3 })
}

fn back_half(c: &mut Criterion) {
    let k = DefocusConfig { focal_length_m: 0.012, ..DefocusConfig::default() }.intrinsics();
    let models = train(&k);
    let cap = heap(&k, 24);
    let config = BinPipelineConfig::default();
    let out = interpret_regions(&cap.depth, &cap.regions, &k, &models, &config).expect("interpret");
    let aligned = out.surfaces.iter().filter(|s| s.surface.is_some()).count();
    println!("{} regions, {} aligned, {} parts recognised", out.surfaces.len(), aligned, out.parts.len());
    let one = out.surfaces.iter().find(|s| s.status == SurfaceStatus::Recognised).expect("a recognised surface");
    let region = one.region.clone();
    let surface = one.surface.clone().expect("surface");
    let features = one.features.expect("features");
    let m = one.matched.clone().expect("match");
    let space = models.eigenspace(&m.class, &m.face).expect("eigenspace");
    let serial = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");

    let mut group = c.benchmark_group("back_half_640x480");
    group.sample_size(20);
    group.bench_function("interpret_regions (24-part heap)", |b| {
        b.iter(|| interpret_regions(&cap.depth, &cap.regions, &k, &models, &config).expect("interpret"))
    });
    group.bench_function("interpret_regions (24-part heap, 1 thread)", |b| {
        b.iter(|| serial.install(|| interpret_regions(&cap.depth, &cap.regions, &k, &models, &config).expect("interpret")))
    });
    group.bench_function("align_region (one face)", |b| {
        b.iter(|| align_region(&cap.depth, &cap.regions, &region, &k, &config.plane).expect("align"))
    });
    group.bench_function("macro_features (one face)", |b| {
        b.iter(|| macro_features(&surface.mask, surface.metres_per_cell).expect("features"))
    });
    group.bench_function("occlusion_test (one face)", |b| {
        b.iter(|| occlusion_test(&cap.depth, &cap.regions, &region, &surface.plane, &k, &TopmostConfig::default()).expect("occlusion"))
    });
    group.bench_function("match_features (one face)", |b| b.iter(|| models.database.match_features(&features).expect("match")));
    group.bench_function("eigenspace estimate (one face)", |b| {
        b.iter(|| space.estimate(&surface.mask, surface.metres_per_cell).expect("angle"))
    });
    group.finish();
}

criterion_group!(benches, back_half);
criterion_main!(benches);
