//! `celltwin render WORLD --out DIR`: build a world, let it settle, render what its sensors
//! see and write the images with their ground truth (PNG, 16-bit depth PNG in millimetres,
//! camera-info JSON; the files are listed in `ct_render::export`). `--at SECONDS` captures
//! later: the world is settled, then stepped (physics and spawner, the robots holding their
//! initial positions) to that simulated time, so a conveyor shows the objects it has carried in.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::Args;
use ct_physics::SimWorld;
use ct_types::human;

/// Arguments of `celltwin render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml).
    pub world: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Render only this sensor (default: every sensor of the world).
    #[arg(long)]
    pub sensor: Option<String>,
    /// Run seed (default: the world's own seed): heap drops and sensor noise.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Capture at this simulated time, in seconds since the world was built (default: as soon
    /// as it has settled). The world settles first, then steps on to this time.
    #[arg(long, value_name = "SECONDS", value_parser = capture_time)]
    pub at: Option<f64>,
}

/// The longest `--at`: ten minutes of simulated time (a Meka conveyor's spawner has long
/// finished by then; more would only make the command slow).
pub const MAX_CAPTURE_TIME_S: f64 = 600.0;

/// `--at`: a finite time in [0, MAX_CAPTURE_TIME_S] seconds.
fn capture_time(text: &str) -> Result<f64, String> {
    let t: f64 = text.trim().parse().map_err(|_| format!("{text:?} is not a number of seconds"))?;
    if !t.is_finite() || !(0.0..=MAX_CAPTURE_TIME_S).contains(&t) {
        return Err(format!("the capture time must be a finite number of seconds from 0 to {MAX_CAPTURE_TIME_S}"));
    }
    Ok(t)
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
    if let Some(at) = args.at {
        step_to(&mut world, at, &origin)?;
    }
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
    let parts = snapshot.parts().count();
    eprintln!(
        "celltwin: {origin}: rendered {} at t = {} s ({} in the world; settled: {} after {} s)",
        human::count(sensors.len(), "sensor"),
        human::fixed(snapshot.time_s, 3),
        human::count(parts, "part"),
        if settle.settled { "yes" } else { "no" },
        human::fixed(settle.time_s, 3)
    );
    Ok(())
}

/// Steps a settled `world` on to simulated time `at` (whole steps, the first at or after it).
/// A time the settling has already passed is an error naming when the world settled.
fn step_to(world: &mut SimWorld, at: f64, origin: &str) -> Result<()> {
    let now = world.time_s();
    if at + 1e-9 < now {
        bail!("{origin}: --at {at} s: the world has settled only at {} s; capture at that time or later", human::fixed(now, 3));
    }
    let steps = ((at - now) / world.timestep_s() - 1e-9).ceil().max(0.0) as u64;
    for _ in 0..steps {
        world.step();
    }
    world.check_finite().with_context(|| format!("{origin}: the physics diverged before t = {at} s"))?;
    Ok(())
}
