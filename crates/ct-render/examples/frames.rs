//! Renders one frame of each sensor model of a bin scene and writes the exported files.
//!
//! `cargo run --release -p ct-render --example frames -- OUT_DIR [SEED]`

use std::path::PathBuf;

use ct_render::{export, fixtures, Renderer};
use ct_types::{DefocusConfig, SensorModel, StereoConfig, TofConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "/tmp/ct-render-frames".into()));
    let seed: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(1);
    std::fs::create_dir_all(&out)?;
    let mut snapshot = fixtures::bin_scene(20, seed);
    // The DFD sensor of the bin-picking cell is 86 cm above the bin floor.
    snapshot.sensors.push(ct_types::snapshot::SensorPose { name: "dfd".into(), world_from_sensor: fixtures::looking_at([0.0, 0.0, 0.86], [0.0, 0.0, 0.0]) });
    snapshot.sensors.push(ct_types::snapshot::SensorPose { name: "sr4000".into(), world_from_sensor: fixtures::looking_at([0.0, 0.0, 0.9], [0.0, 0.0, 0.0]) });
    let sensors = [
        fixtures::sensor("top", SensorModel::Stereo(StereoConfig::default())),
        fixtures::sensor("dfd", SensorModel::Defocus(DefocusConfig::default())),
        fixtures::sensor("sr4000", SensorModel::Tof(TofConfig::default())),
    ];
    let mut renderer = Renderer::new();
    for s in &sensors {
        let t = std::time::Instant::now();
        let frame = renderer.render_sensor(&snapshot, s, seed, 0)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        for (name, bytes) in export::export_frame(&frame)? {
            std::fs::write(out.join(&name), bytes)?;
        }
        println!("{}: {:.1} ms", s.name, ms);
    }
    Ok(())
}
