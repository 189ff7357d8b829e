//! The scenes of a dataset export (`celltwin export bop`): frame `k` of an export with batch
//! seed `S` is the scene episode `k` of a batch with the same world, seed, options and
//! conditions starts from, as its sensor sees it at its first capture.
//!
//! - KR16: the parts laid out from the episode's seed, the arm at home after 0.25 s (the
//!   episode's own [`crate::kr16::episode`] lay-out), the stereo pair's noise of frame 0.
//! - Bin picking: the episode's heap dropped and settled, the arm parked (its first capture).
//! - Meka: the episode's world with the spawner running and the arm held at home, at a time
//!   drawn from the episode seed in [`MEKA_TIME_S`] (an episode would be tracking by then;
//!   the export holds the arm still because what it does depends on perception), with the
//!   SR4000 noise of the 10 Hz frame at that time.
//!
//! Conditions are drawn and applied exactly as [`crate::conditions`] does for the episode.
//! The export uses the scene's ground truth: it is a dataset, not perception.

use std::collections::BTreeMap;
use std::sync::Arc;

use ct_physics::SimWorld;
use ct_scene::WorldSpec;
use ct_types::sensor::SensorModel;
use ct_types::{Iso3, PartKind, SceneSnapshot, SensorConfig, stream_rng};
use rand::RngExt;

use crate::cell::{CellOptions, cell_kind};
use crate::conditions::ConditionSet;
use crate::error::EpisodeError;
use crate::placement::PartSet;
use crate::record::CellKind;

/// Meka frames are taken this many seconds after the world starts (uniform per frame).
pub const MEKA_TIME_S: [f64; 2] = [5.0, 25.0];
/// The SR4000's frame rate in the Meka episodes, Hz (the noise stream of frame `⌊t·10⌋`).
const MEKA_FRAME_HZ: f64 = 10.0;

/// What every frame of an export shares.
#[derive(Clone, Debug)]
pub struct DatasetScenes {
    /// Which cell.
    pub kind: CellKind,
    /// The world as installed.
    pub world: Arc<WorldSpec>,
    /// The cell's sensor as installed.
    pub sensor: SensorConfig,
    /// The batch seed.
    pub seed: u64,
    /// KR16: which parts are laid out.
    pub parts: PartSet,
    /// Bin picking: parts in the heap (`None`: the world's count).
    pub heap_parts: Option<usize>,
    /// The conditions frames are drawn under.
    pub conditions: ConditionSet,
}

/// One frame's scene, before rendering.
#[derive(Clone, Debug)]
pub struct SceneFrame {
    /// Frame (episode) index.
    pub index: usize,
    /// The episode seed: the sensor noise is drawn from it.
    pub episode_seed: u64,
    /// The frame index of the sensor's noise streams.
    pub noise_frame: u64,
    /// The scene.
    pub snapshot: SceneSnapshot,
    /// The sensor as it is in this frame (conditions applied).
    pub sensor: SensorConfig,
    /// The conditions drawn, by name (empty under `nominal`).
    pub conditions: BTreeMap<String, f64>,
}

impl DatasetScenes {
    /// The scenes of `world`'s cell with `options` (`parts`, `heap_parts`, `conditions`; the
    /// others do not change a scene and are refused) from batch seed `seed`.
    pub fn new(world: Arc<WorldSpec>, options: &CellOptions, seed: u64) -> Result<Self, EpisodeError> {
        let kind = cell_kind(&world)?;
        let wants = |m: &SensorModel| matches!((kind, m), (CellKind::Kr16Stereo, SensorModel::Stereo(_)) | (CellKind::BinPicking, SensorModel::Defocus(_)) | (CellKind::MekaConveyor, SensorModel::Tof(_)));
        let sensor = world.sensors.iter().find(|s| wants(&s.model)).cloned().ok_or_else(|| EpisodeError::World { world: world.name.clone(), message: "no sensor of its cell".into() })?;
        let refuse = |what: &str, cell: &str| Err(EpisodeError::Options(format!("{what} applies to the {cell} cell only, not to the {kind} cell of world {:?}", world.name)));
        if options.parts.is_some() && kind != CellKind::Kr16Stereo {
            return refuse("--parts", "KR16");
        }
        if options.heap_parts.is_some() && kind != CellKind::BinPicking {
            return refuse("--heap-parts", "bin-picking");
        }
        if options.target.is_some() || options.controller.is_some() || options.duration_s.is_some() {
            return Err(EpisodeError::Options("--target, --controller and --duration do not change a scene; an export does not take them".into()));
        }
        if let Some(n) = options.heap_parts
            && (n == 0 || n > 200)
        {
            return Err(EpisodeError::Options(format!("a heap of {n} parts: between 1 and 200")));
        }
        match kind {
            CellKind::Kr16Stereo if world.robots.is_empty() || world.tables.is_empty() => return Err(EpisodeError::World { world: world.name.clone(), message: "the KR16 cell needs a robot and a table".into() }),
            CellKind::BinPicking if world.heap.is_none() => return Err(EpisodeError::World { world: world.name.clone(), message: "the bin-picking cell needs a [heap]".into() }),
            CellKind::MekaConveyor if world.robots.is_empty() => return Err(EpisodeError::World { world: world.name.clone(), message: "the Meka cell needs a robot".into() }),
            _ => {}
        }
        Ok(Self { kind, world, sensor, seed, parts: options.parts.unwrap_or(PartSet::SquarePair), heap_parts: options.heap_parts, conditions: options.conditions.clone().unwrap_or_default() })
    }

    /// The part kinds frames can show, in catalog order.
    pub fn kinds(&self) -> Vec<PartKind> {
        let mut kinds: Vec<PartKind> = match self.kind {
            CellKind::Kr16Stereo => self.parts.kinds(),
            CellKind::BinPicking => self.world.heap.as_ref().map(|h| h.kinds.clone()).unwrap_or_default(),
            CellKind::MekaConveyor => self.world.spawner.as_ref().map(|s| s.kinds.clone()).unwrap_or_default(),
        };
        kinds.extend(self.world.parts.iter().filter(|_| self.kind != CellKind::Kr16Stereo).map(|p| p.kind));
        kinds.sort_by_key(|k| PartKind::ALL.iter().position(|a| a == k));
        kinds.dedup();
        kinds
    }

    /// The scene of frame `index`.
    pub fn frame(&self, index: usize) -> Result<SceneFrame, EpisodeError> {
        let episode_seed = crate::batch::episode_seed(self.seed, index);
        let fail = |m: String| EpisodeError::World { world: self.world.name.clone(), message: format!("frame {index}: {m}") };
        let (world, sensor, conditions) = if self.conditions.is_nominal() {
            (self.world.clone(), self.sensor.clone(), BTreeMap::new())
        } else {
            let drawn = self.conditions.draw(episode_seed);
            let p = drawn.apply(self.kind, &self.world, &self.sensor, &Iso3::identity(), episode_seed).map_err(|e| fail(format!("conditions {:?}: {e}", self.conditions.name)))?;
            (p.world, p.sensor, p.applied.to_map())
        };
        let robot = world.robots.first().map(|r| (r.name.clone(), r.initial_positions.clone()));
        let (sim, noise_frame) = match self.kind {
            CellKind::Kr16Stereo => {
                let (name, home) = robot.ok_or_else(|| fail("no robot".into()))?;
                (crate::kr16::episode::lay_out(&world, &name, &home, self.parts, episode_seed).map_err(fail)?.0, 0)
            }
            CellKind::BinPicking => (crate::binpick::episode::settled_heap(&world, self.heap_parts, episode_seed).map_err(fail)?, 0),
            CellKind::MekaConveyor => {
                let (name, home) = robot.ok_or_else(|| fail("no robot".into()))?;
                let mut sim = SimWorld::build(world.clone(), episode_seed)?;
                sim.command_positions(&name, &home)?;
                let t = stream_rng(episode_seed, "export/time").random_range(MEKA_TIME_S[0]..=MEKA_TIME_S[1]);
                let steps = (t / sim.timestep_s()).round() as u64;
                for _ in 0..steps {
                    sim.step();
                }
                let noise_frame = (steps as f64 * world.physics.timestep_s * MEKA_FRAME_HZ).floor() as u64;
                (sim, noise_frame)
            }
        };
        Ok(SceneFrame { index, episode_seed, noise_frame, snapshot: sim.snapshot(), sensor, conditions })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(name: &str) -> Arc<WorldSpec> {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/");
        Arc::new(ct_scene::load_world(&ct_scene::FsSource, std::path::Path::new(&format!("{root}{name}"))).unwrap_or_else(|e| panic!("{e}")))
    }

    #[test]
    fn a_kr16_frame_is_its_episodes_layout_and_a_function_of_the_seed() {
        let scenes = DatasetScenes::new(world("kr16_stereo.toml"), &CellOptions::default(), 51234).expect("scenes");
        assert_eq!(scenes.kinds(), vec![PartKind::RoundedSquare, PartKind::PyramidalSquare]);
        let a = scenes.frame(1).expect("frame");
        let b = scenes.frame(1).expect("frame");
        assert_eq!(a.snapshot, b.snapshot);
        let placed = crate::placement::place(&scenes.world, PartSet::SquarePair, a.episode_seed).expect("placed");
        let parts: Vec<_> = a.snapshot.parts().collect();
        assert_eq!(parts.len(), placed.len());
        for ((body, kind), p) in parts.iter().zip(&placed) {
            assert_eq!(*kind, p.kind);
            let moved = (body.world_from_body.translation.vector - p.world_from_part.translation.vector).norm();
            assert!(moved < 0.005, "{kind} moved {moved} m while the arm went home");
        }
        assert_ne!(scenes.frame(2).expect("frame").snapshot, a.snapshot);
    }

    #[test]
    fn options_that_do_not_apply_are_refused() {
        let w = world("kr16_stereo.toml");
        let e = DatasetScenes::new(w.clone(), &CellOptions { heap_parts: Some(3), ..Default::default() }, 1).expect_err("refused");
        assert!(e.to_string().contains("--heap-parts"), "{e}");
        let e = DatasetScenes::new(w, &CellOptions { controller: Some("ik".into()), ..Default::default() }, 1).expect_err("refused");
        assert!(e.to_string().contains("--controller"), "{e}");
    }
}
