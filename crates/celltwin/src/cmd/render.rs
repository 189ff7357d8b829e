//! `celltwin render WORLD --out DIR`: build a world, let it settle, render what its sensors
//! see and write the images with their ground truth (PNG, 16-bit depth PNG in millimetres,
//! camera-info JSON; the files are listed in `ct_render::export`).

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::Args;
use ct_physics::SimWorld;

/// Arguments of `celltwin render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml).
    pub world: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Render only this sensor (default: every sensor of the world).
    #[arg(long)]
    pub sensor: Option<String>,
    /// Run seed (default: the world's own seed): heap drops and sensor noise.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Runs `celltwin render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    let sensors: Vec<_> = match &args.sensor {
        Some(name) => match spec.sensor(name) {
            Some(s) => vec![s.clone()],
            None => {
                let known: Vec<&str> = spec.sensors.iter().map(|s| s.name.as_str()).collect();
                bail!("{origin}: no sensor named {name:?} (the world has: {})", if known.is_empty() { "none".to_string() } else { known.join(", ") });
            }
        },
        None => spec.sensors.clone(),
    };
    if sensors.is_empty() {
        bail!("{origin}: the world has no sensors to render");
    }
    let out = crate::input::output_dir(&args.out)?;
    let seed = args.seed.unwrap_or(spec.seed);
    let mut world = SimWorld::build(Arc::new(spec), seed).with_context(|| format!("{origin}: cannot build the world"))?;
    for r in &world.spec().robots {
        for w in &r.model.warnings {
            eprintln!("celltwin: warning: robot {:?}: {w}", r.name);
        }
    }
    let settle = super::world::settle_checked(&mut world, &origin)?;
    let snapshot = world.snapshot();
    let mut renderer = ct_render::Renderer::new();
    for sensor in &sensors {
        let frame = renderer.render_sensor(&snapshot, sensor, seed, 0).with_context(|| format!("sensor {:?}", sensor.name))?;
        let files = ct_render::export::export_frame(&frame).with_context(|| format!("sensor {:?}: cannot encode the images", sensor.name))?;
        for (name, bytes) in files {
            let path = crate::input::file_in(&out, &name)?;
            std::fs::write(&path, bytes).with_context(|| format!("{}: cannot write", path.display()))?;
            crate::outln!("{}", path.display());
        }
    }
    eprintln!("celltwin: {origin}: rendered {} sensor(s) at t = {:.3} s (settled: {})", sensors.len(), snapshot.time_s, settle.settled);
    Ok(())
}
