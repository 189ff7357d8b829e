//! `celltwin world [WORLD]`: build a world, settle it, print what it holds.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::Args;
use ct_physics::SimWorld;
use ct_types::{BodyClass, human, rpy_from_rotation};

/// Arguments of `celltwin world`.
#[derive(Debug, Args)]
pub struct WorldArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml).
    pub world: Option<PathBuf>,
    /// Run seed (default: the world's own seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print the settled scene snapshot as JSON instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// Settles `world`: a body that diverged is an error naming it; a world still moving when
/// the settling time is up is a warning naming the fastest part (its state is what it is).
pub(crate) fn settle_checked(world: &mut SimWorld, origin: &str) -> Result<ct_physics::SettleReport> {
    let report = world.settle();
    world.check_finite().with_context(|| format!("{origin}: the physics diverged while the world settled (bodies overlapping, or forces out of range)"))?;
    if !report.settled {
        let fastest = report.fastest.and_then(|id| world.body_info(id)).map(|(name, _)| format!("part {name:?}")).unwrap_or_else(|| "a part".into());
        eprintln!(
            "celltwin: warning: {origin}: the world did not settle: after {} s {fastest} still moves at {} m/s (parts overlapping, or not supported by anything?)",
            human::fixed(report.time_s, 2),
            human::fixed(report.max_speed_mps, 3)
        );
    }
    Ok(report)
}

/// Runs `celltwin world`.
pub fn run(args: &WorldArgs) -> Result<()> {
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    let seed = args.seed.unwrap_or(spec.seed);
    let spec = Arc::new(spec);
    let mut world = SimWorld::build(spec.clone(), seed).with_context(|| format!("{origin}: cannot build the world"))?;
    let report = settle_checked(&mut world, &origin)?;
    let snapshot = world.snapshot();
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&snapshot)?);
        return Ok(());
    }
    crate::outln!("world     {} — {}", spec.name, spec.description);
    crate::outln!("file      {origin}");
    crate::outln!("seed      {seed}");
    crate::outln!("physics   {} Hz, {} solver iterations, gravity {} m/s²", human::significant(1.0 / spec.physics.timestep_s, 4), spec.physics.solver_iterations, human::list(&spec.physics.gravity, 2));
    crate::outln!(
        "settled   {} after {} s simulated ({}), fastest part {} m/s",
        if report.settled { "yes" } else { "NO" },
        human::fixed(report.time_s, 3),
        human::count(world.steps() as usize, "step"),
        human::fixed(report.max_speed_mps, 4)
    );
    for r in &spec.robots {
        let (q, _) = world.joint_state(&r.name)?;
        let model = &r.model;
        let joints: Vec<String> = model
            .actuated_joints()
            .iter()
            .map(|&j| match model.joints[j].kind {
                ct_scene::JointKind::Prismatic => format!("{} {} mm", model.joints[j].name, human::fixed(q[j] * 1000.0, 1)),
                _ => format!("{} {}°", model.joints[j].name, human::fixed(q[j].to_degrees(), 1)),
            })
            .collect();
        crate::outln!("robot     {} ({}): {} links, {} actuated joints, {} kg", r.name, model.file, model.links.len(), joints.len(), human::fixed(model.total_mass_kg(), 1));
        crate::outln!("          {}", joints.join(", "));
        for w in &model.warnings {
            crate::outln!("          warning: {w}");
        }
    }
    let fixtures: Vec<&str> = snapshot.bodies.iter().filter(|b| matches!(b.class, BodyClass::Fixture { .. })).map(|b| b.name.as_str()).collect();
    crate::outln!("fixtures  {}", fixtures.join(", "));
    let parts: Vec<_> = snapshot.parts().collect();
    crate::outln!("parts     {}", parts.len());
    for (body, kind) in parts {
        let t = body.world_from_body.translation.vector;
        let rpy = rpy_from_rotation(&body.world_from_body.rotation).map(f64::to_degrees);
        crate::outln!("          #{:<3} {:<20} {:<20} at {} m, rpy {}°", body.id.0, body.name, kind.name(), human::point(t.as_slice(), 3), human::point(&rpy, 1));
    }
    for s in &spec.sensors {
        let pose = snapshot.sensor_pose(&s.name).copied().unwrap_or_default();
        let t = pose.translation.vector;
        crate::outln!("sensor    {} ({}) at {} m", s.name, s.model.kind_name(), human::point(t.as_slice(), 3));
    }
    for l in &snapshot.lighting.lights {
        crate::outln!("light     {} at {} m, intensity {} × dimmer {}", l.name, human::point(&l.position, 3), human::significant(l.intensity, 4), human::significant(l.dimmer, 4));
    }
    crate::outln!("digest    {:016x}", world.state_digest());
    Ok(())
}
