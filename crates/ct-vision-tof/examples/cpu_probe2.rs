//! CPU-time probe (temporary).
#[path = "../tests/rendered/scene.rs"]
mod scene;
use scene::*;
use ct_vision_tof::pipeline::*;
fn main() {
    let o = Object { kind: ct_types::PartKind::Cylinder, xy: [0.55, 0.0], yaw: 0.0 };
    let others = [Object { kind: ct_types::PartKind::Bottle, xy: [0.53, -0.17], yaw: 0.0 }, Object { kind: ct_types::PartKind::Cup, xy: [0.57, 0.16], yaw: 0.0 }];
    let c = cell(&[o, others[0], others[1]], None, None);
    let (f, calib, _) = render(&c, 1);
    let p = TofPipeline::new(&calib, &TofPipelineConfig::meka_conveyor(), None).unwrap();
    let n: usize = std::env::args().nth(1).and_then(|v| v.parse().ok()).unwrap_or(20);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let t0 = std::time::Instant::now();
    let mut k = 0;
    for _ in 0..n { let s = pool.install(|| p.perceive(&f).unwrap()); k += s.cloud.after_belt; }
    println!("{k} {:?}", t0.elapsed() / n as u32);
}
