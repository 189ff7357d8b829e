//! Rendering benchmarks on the scene of the peer benchmark `pybullet_render.py`: the bin of
//! `pybullet_bin.py` with 20 parts, seen from 0.9 m above the floor with f = 514 px at
//! 640×480 (and the same view at 176×144).
//!
//! `cargo bench -p ct-render --bench render` (add `-- --quick` for a short run). Every
//! benchmark runs in a one-thread rayon pool unless its name says otherwise.
//!
//! - `view/640x480`, `view/176x144`: intensity + metric depth + instance ids, no shadows,
//!   no normals: the outputs PyBullet's `getCameraImage` returns (rgb + depth + seg, shadows
//!   off), fresh images every frame.
//! - `view_reused/640x480`: the same into the buffers of the previous frame.
//! - `view_shadows/640x480`: with the point light's shadow map (six 512² faces).
//! - `tof/176x144`: a complete noisy SR4000 frame (3×3 sub-samples, distance, amplitude,
//!   confidence and ground truth), one and two threads.
//! - `stereo/640x480`: a noisy Bumblebee2 pair with shadows and ground truth.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ct_render::{Camera, RenderOptions, Renderer, fixtures};
use ct_types::{CameraIntrinsics, SensorModel, StereoConfig, TofConfig};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool")
}

fn views(c: &mut Criterion) {
    let snapshot = fixtures::bin_scene(20, 1);
    let pose = *snapshot.sensor_pose("top").expect("top camera");
    let one = pool(1);
    let mut group = c.benchmark_group("view");
    for (w, h) in [(640u32, 480u32), (176, 144)] {
        let k = CameraIntrinsics::ideal(w, h, 514.0 * f64::from(h) / 480.0);
        let camera = Camera::new("top", k, pose).expect("camera");
        let mut renderer = Renderer::with_options(RenderOptions::default().without_shadows().without_view_normals());
        group.throughput(Throughput::Elements(u64::from(w * h)));
        group.bench_function(BenchmarkId::from_parameter(format!("{w}x{h}")), |b| one.install(|| b.iter(|| renderer.render_view(&snapshot, &camera).expect("view"))));
    }
    group.finish();
    let k = CameraIntrinsics::ideal(640, 480, 514.0);
    let camera = Camera::new("top", k, pose).expect("camera");
    let mut renderer = Renderer::with_options(RenderOptions::default().without_shadows().without_view_normals());
    let mut view = renderer.render_view(&snapshot, &camera).expect("view");
    c.bench_function("view_reused/640x480", |b| one.install(|| b.iter(|| renderer.render_view_into(&snapshot, &camera, &mut view).expect("view"))));
    let mut shadows = Renderer::with_options(RenderOptions::default().without_view_normals());
    c.bench_function("view_shadows/640x480", |b| one.install(|| b.iter(|| shadows.render_view(&snapshot, &camera).expect("view"))));
}

fn sensors(c: &mut Criterion) {
    let snapshot = fixtures::bin_scene(20, 1);
    let tof = fixtures::sensor("top", SensorModel::Tof(TofConfig::default()));
    for threads in [1, 2] {
        let p = pool(threads);
        let mut renderer = Renderer::new();
        let mut frame = 0;
        let name = if threads == 1 { "tof/176x144".to_string() } else { format!("tof/176x144/{threads}_threads") };
        c.bench_function(&name, |b| {
            p.install(|| {
                b.iter(|| {
                    frame += 1;
                    renderer.render_sensor(&snapshot, &tof, 7, frame).expect("tof")
                })
            })
        });
    }
    let stereo = fixtures::sensor("top", SensorModel::Stereo(StereoConfig::default()));
    let one = pool(1);
    let mut renderer = Renderer::new();
    let mut group = c.benchmark_group("stereo");
    group.sample_size(20);
    group.bench_function("640x480", |b| one.install(|| b.iter(|| renderer.render_sensor(&snapshot, &stereo, 7, 0).expect("stereo"))));
    group.finish();
}

criterion_group!(benches, views, sensors);
criterion_main!(benches);
