//! Timing of the benchmark scene on one thread (a development aid; the benchmark proper is
//! `benches/render.rs`). `timing [view640|view176|tof|stereo|defocus] [N]` renders N frames;
//! run it under `perf stat -e task-clock` for CPU time that ignores other processes.

use ct_render::{fixtures, Camera, RenderOptions, Renderer};
use ct_types::{CameraIntrinsics, DefocusConfig, SensorModel, StereoConfig, TofConfig};

fn main() {
    let mut args = std::env::args().skip(1);
    let what = args.next().unwrap_or_else(|| "view640".into());
    let n: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    pool.install(|| {
        let snapshot = fixtures::bin_scene(20, 1);
        let pose = *snapshot.sensor_pose("top").expect("top");
        let mut r = Renderer::with_options(RenderOptions::default().without_shadows().without_view_normals());
        let t = std::time::Instant::now();
        match what.as_str() {
            "view640" | "view176" => {
                let (w, h) = if what == "view640" { (640u32, 480u32) } else { (176, 144) };
                let k = CameraIntrinsics::ideal(w, h, 514.0 * f64::from(h) / 480.0);
                let cam = Camera::new("top", k, pose).expect("camera");
                for _ in 0..n {
                    std::hint::black_box(r.render_view(&snapshot, &cam).expect("view"));
                }
            }
            "into640" => {
                let k = CameraIntrinsics::ideal(640, 480, 514.0);
                let cam = Camera::new("top", k, pose).expect("camera");
                let mut view = r.render_view(&snapshot, &cam).expect("view");
                for _ in 0..n {
                    r.render_view_into(&snapshot, &cam, &mut view).expect("view");
                    std::hint::black_box(&view);
                }
            }
            sensor => {
                let model = match sensor {
                    "tof" => SensorModel::Tof(TofConfig::default()),
                    "tof-noiseless" => SensorModel::Tof(TofConfig { noise_enabled: false, ..TofConfig::default() }),
                    "stereo" => SensorModel::Stereo(StereoConfig::default()),
                    _ => SensorModel::Defocus(DefocusConfig::default()),
                };
                let s = fixtures::sensor("top", model);
                let mut r = Renderer::new();
                for i in 0..n {
                    std::hint::black_box(r.render_sensor(&snapshot, &s, 1, i).expect("frame"));
                }
            }
        }
        eprintln!("{what}: {:.3} ms/frame wall", t.elapsed().as_secs_f64() * 1e3 / n as f64);
    });
}
