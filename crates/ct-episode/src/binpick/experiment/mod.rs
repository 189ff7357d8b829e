//! The bin-picking paper's experiments (§8) run on the twin, from evaluation seeds:
//! [`run_experiment`] → [`BinExperimentReport`].
//!
//! For each evaluation seed the cell is prepared afresh ([`BinCell::prepare`]: DFD plate
//! calibration, hand–eye, training, all with that seed's noise), then:
//!
//! 1. **DFD accuracy** ([`dfd`]): a flat plate at the paper's 86 cm and at distances between
//!    the calibration's knots, bright and matte (the parts' albedo 0.78) and the calibration
//!    plate's grey, captured [`DfdTestConfig::captures`] times with fresh noise.
//! 2. **Recognition on heaps** ([`heaps`]): [`BinExperimentConfig::heaps`] seeded heaps of
//!    [`BinExperimentConfig::heap_sizes`] parts (cycled), one capture each with the arm parked:
//!    identification by occlusion, z-rotation error by tilt, `A_x` accuracy (Fig. 6).
//! 3. **Tilted plate** ([`tilt`]): each part alone on a plate tilted by
//!    [`BinExperimentConfig::plate_tilts_deg`] about the camera's `x`: Fig. 6 and the
//!    z-rotation error at known tilts.
//! 4. **Picking**: [`BinExperimentConfig::episodes`] closed-loop episodes per heap size, exactly
//!    those of `celltwin run worlds/bin_picking.toml --seed S --heap-parts N` (the batch seed
//!    is the evaluation seed).
//!
//! Nothing here changes a perception or control constant: the cell is the one `celltwin run`
//! prepares. Ground truth scores; it never reaches perception.

pub mod dfd;
pub mod heaps;
pub mod report;
pub mod tilt;

use std::sync::Arc;

use ct_render::Renderer;
use ct_scene::WorldSpec;
use ct_types::PartKind;
use serde::{Deserialize, Serialize};

use self::dfd::{DfdMeasurement, measure_plate};
use self::heaps::{HeapObservation, observe_heap};
use self::tilt::{TiltObservation, observe_on_plate};
use super::cell::{BinCell, BinPreparation};
use crate::batch::run_batch;
use crate::clock::Lap;
use crate::error::EpisodeError;
use crate::observer::NoObserver;
use crate::record::{EpisodeDetail, Outcome};

pub use self::report::{BinExperimentReport, REPORT_FORMAT};

/// The development seeds of the bin cell: the ones its methods and constants were tuned on.
/// Never reported.
pub const DEVELOPMENT_SEEDS: [u64; 4] = [7, 1001, 4711, 20261217];
/// Seeds of earlier reports (README), not reused for this experiment's figures.
pub const EARLIER_REPORT_SEEDS: [u64; 3] = [52001, 52002, 52003];
/// The evaluation seeds reported by default.
pub const EVALUATION_SEEDS: [u64; 3] = [54001, 54002, 54003];

/// The DFD accuracy test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DfdTestConfig {
    /// The paper's distance, metres (the headline figure).
    pub paper_distance_m: f64,
    /// The sweep (the paper's distance is added if missing), metres.
    pub distances_m: Vec<f64>,
    /// Albedo of the bright, non-specular target (the parts' matte finish).
    pub bright_albedo: f64,
    /// Other albedos measured at the paper's distance only.
    pub other_albedos: Vec<f64>,
    /// Successive captures per distance and albedo.
    pub captures: usize,
    /// Pixels from the image border left out of the window.
    pub border_px: usize,
}

/// Episodes of one heap size.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSet {
    /// Parts in the heap.
    pub parts: usize,
    /// Episodes per evaluation seed.
    pub episodes: usize,
}

/// What the experiment runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BinExperimentConfig {
    /// Evaluation seeds: each prepares its own cell and draws its own heaps and noise.
    pub seeds: Vec<u64>,
    /// The DFD test.
    pub dfd: DfdTestConfig,
    /// Recognition heaps per seed.
    pub heaps: usize,
    /// Their sizes, cycled.
    pub heap_sizes: Vec<usize>,
    /// Tilts of the plate, degrees (the sign alternates between placements).
    pub plate_tilts_deg: Vec<f64>,
    /// Placements of each part kind per tilt per seed.
    pub plate_placements: usize,
    /// Picking episodes per seed.
    pub episodes: Vec<EpisodeSet>,
}

impl BinExperimentConfig {
    /// The reported run: three evaluation seeds; DFD at 86 cm and eight distances between
    /// the calibration knots, ten captures each; 12 heaps of 8, 15 and 30 parts per seed;
    /// each part 4 times on the plate at 0, 6, ... 30°; 10 episodes of 8 parts and 7 of 30
    /// parts per seed.
    pub fn paper() -> Self {
        Self {
            seeds: EVALUATION_SEEDS.to_vec(),
            dfd: DfdTestConfig {
                paper_distance_m: 0.86,
                distances_m: vec![0.665, 0.705, 0.745, 0.785, 0.825, 0.855, 0.86, 0.865, 0.895],
                bright_albedo: 0.78,
                other_albedos: vec![0.4],
                captures: 10,
                border_px: 40,
            },
            heaps: 12,
            heap_sizes: vec![8, 15, 30],
            plate_tilts_deg: vec![0.0, 6.0, 12.0, 18.0, 24.0, 30.0],
            plate_placements: 4,
            episodes: vec![EpisodeSet { parts: 8, episodes: 10 }, EpisodeSet { parts: 30, episodes: 7 }],
        }
    }

    /// A first look in seconds once the cell is prepared: one seed, DFD at 86 cm twice, one
    /// heap of 5 parts, each part once on the plate at 12°, one episode of 3 parts.
    pub fn quick() -> Self {
        Self {
            seeds: vec![EVALUATION_SEEDS[0]],
            dfd: DfdTestConfig { distances_m: vec![0.86], other_albedos: vec![], captures: 2, ..Self::paper().dfd },
            heaps: 1,
            heap_sizes: vec![5],
            plate_tilts_deg: vec![12.0],
            plate_placements: 1,
            episodes: vec![EpisodeSet { parts: 3, episodes: 1 }],
        }
    }

    /// The DFD test's `(distance, albedo)` pairs, the headline first.
    pub fn dfd_conditions(&self) -> Vec<(f64, f64)> {
        let d = &self.dfd;
        let mut out = vec![(d.paper_distance_m, d.bright_albedo)];
        for &a in &d.other_albedos {
            out.push((d.paper_distance_m, a));
        }
        for &x in &d.distances_m {
            if (x - d.paper_distance_m).abs() > 1e-9 {
                out.push((x, d.bright_albedo));
            }
        }
        out
    }

    /// Checks the numbers.
    pub fn validate(&self) -> Result<(), EpisodeError> {
        let bad = |m: &str| Err(EpisodeError::Options(m.to_string()));
        if self.seeds.is_empty() {
            return bad("the experiment needs at least one seed");
        }
        if self.heaps > 0 && (self.heap_sizes.is_empty() || self.heap_sizes.contains(&0)) {
            return bad("heap sizes must be at least 1 part");
        }
        if self.episodes.iter().any(|e| e.parts == 0) {
            return bad("episode heaps must hold at least 1 part");
        }
        let positive = |d: f64| d.is_finite() && d > 0.0;
        if !positive(self.dfd.paper_distance_m) || !self.dfd.distances_m.iter().all(|d| positive(*d)) {
            return bad("DFD distances must be positive");
        }
        Ok(())
    }
}

/// One picking episode, as the report keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Parts asked for.
    pub heap_parts: usize,
    /// Episode index in its batch.
    pub episode: usize,
    /// Its seed.
    pub seed: u64,
    /// Outcome.
    pub outcome: Outcome,
    /// Parts in the bin at the start.
    pub parts_at_start: usize,
    /// Parts in the tray at the end.
    pub parts_cleared: usize,
    /// Pick attempts made (refusals not counted).
    pub attempts: usize,
    /// Attempts that placed the intended part in the tray.
    pub attempts_succeeded: usize,
    /// Failed attempts by outcome.
    pub failures: std::collections::BTreeMap<String, usize>,
    /// Robot collisions.
    pub collisions: usize,
    /// Simulated seconds.
    pub sim_time_s: f64,
    /// Wall seconds (reported, never used).
    pub wall_time_s: f64,
    /// Why it stopped, when it did not empty the bin.
    pub failure_reason: Option<String>,
}

/// Wall seconds of each stage of one seed (reported, never used).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    /// Preparation.
    pub prepare_s: f64,
    /// DFD test.
    pub dfd_s: f64,
    /// Recognition heaps.
    pub heaps_s: f64,
    /// Tilted plate.
    pub plate_s: f64,
    /// Picking episodes.
    pub episodes_s: f64,
}

/// Everything measured at one evaluation seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRun {
    /// The seed.
    pub seed: u64,
    /// How the cell was prepared.
    pub preparation: BinPreparation,
    /// Every plate capture.
    pub dfd: Vec<DfdMeasurement>,
    /// Every recognition heap.
    pub heaps: Vec<HeapObservation>,
    /// Every part on the tilted plate.
    pub plate: Vec<TiltObservation>,
    /// Every picking episode.
    pub episodes: Vec<EpisodeRow>,
    /// Wall time by stage.
    pub wall: StageTimes,
}

/// Runs the experiment on `world`: for each seed, prepares the cell and runs [`run_seed`].
/// `progress` hears what is being done.
pub fn run_experiment(world: &Arc<WorldSpec>, config: &BinExperimentConfig, threads: usize, mut progress: impl FnMut(&str)) -> Result<BinExperimentReport, EpisodeError> {
    config.validate()?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build().map_err(|e| EpisodeError::Options(format!("cannot start {threads} worker threads: {e}")))?;
    let mut runs = Vec::new();
    for &seed in &config.seeds {
        progress(&format!("seed {seed}: preparing the cell (DFD calibration, hand-eye, training)"));
        let mut lap = Lap::start();
        let cell = pool.install(|| BinCell::prepare(world.clone(), seed))?;
        let prepare_s = lap.lap();
        let mut run = run_seed(&cell, seed, config, threads, &mut progress)?;
        run.wall.prepare_s = prepare_s;
        runs.push(run);
    }
    Ok(BinExperimentReport::new(config, runs))
}

/// Runs the DFD test, the recognition heaps and the picking episodes of one seed on a
/// prepared cell.
pub fn run_seed(cell: &BinCell, seed: u64, config: &BinExperimentConfig, threads: usize, progress: &mut dyn FnMut(&str)) -> Result<SeedRun, EpisodeError> {
    config.validate()?;
    let mut wall = StageTimes::default();
    let mut lap = Lap::start();
    // 1. DFD accuracy.
    let conditions = config.dfd_conditions();
    let captures = config.dfd.captures;
    progress(&format!("seed {seed}: DFD accuracy, {} plate captures", conditions.len() * captures));
    let jobs: Vec<(usize, usize)> = (0..conditions.len()).flat_map(|c| (0..captures).map(move |k| (c, k))).collect();
    let dfd = run_batch(
        jobs.len(),
        threads,
        |j| {
            let (c, k) = jobs[j];
            let (d, a) = conditions[c];
            let mut renderer = Renderer::new();
            measure_plate(cell, &mut renderer, d, a, k, config.dfd.border_px, seed, 8_000_000 + 1000 * c as u64 + k as u64)
        },
        |_, _| {},
    )
    .map_err(EpisodeError::Options)?
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;
    wall.dfd_s = lap.lap();
    // 2. Recognition heaps.
    progress(&format!("seed {seed}: recognition on {} heaps", config.heaps));
    let heaps = run_batch(
        config.heaps,
        threads,
        |k| {
            let mut renderer = Renderer::new();
            observe_heap(cell, &mut renderer, seed, k, config.heap_sizes[k % config.heap_sizes.len()])
        },
        |_, _| {},
    )
    .map_err(EpisodeError::Options)?
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;
    wall.heaps_s = lap.lap();
    // 3. The tilted plate.
    let kinds = cell.kinds();
    let jobs: Vec<(f64, PartKind, usize)> = config.plate_tilts_deg.iter().flat_map(|&t| kinds.iter().flat_map(move |&kind| (0..config.plate_placements).map(move |k| (t, kind, k)))).collect();
    progress(&format!("seed {seed}: {} parts on the tilted plate", jobs.len()));
    let plate = run_batch(
        jobs.len(),
        threads,
        |j| {
            let (t, kind, k) = jobs[j];
            observe_on_plate(cell, &mut Renderer::new(), seed, t, kind, k)
        },
        |_, _| {},
    )
    .map_err(EpisodeError::Options)?
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;
    wall.plate_s = lap.lap();
    // 4. Picking episodes.
    let mut episodes = Vec::new();
    for set in &config.episodes {
        progress(&format!("seed {seed}: {} picking episodes of {} parts", set.episodes, set.parts));
        let mut c = cell.clone();
        c.episode.parts = Some(set.parts);
        let records = run_batch(set.episodes, threads, |k| super::episode::run_episode(&c, &c.episode, k, seed, &mut NoObserver), |_, _| {}).map_err(EpisodeError::Options)?;
        for r in records {
            let EpisodeDetail::Bin(d) = &r.detail else { continue };
            let made: Vec<_> = d.attempts.iter().filter(|a| !matches!(a.outcome, Outcome::Refused | Outcome::Unreachable)).collect();
            let mut failures = std::collections::BTreeMap::new();
            for a in made.iter().filter(|a| a.outcome != Outcome::Success) {
                let name = serde_json::to_value(a.outcome).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
                *failures.entry(name).or_insert(0) += 1;
            }
            episodes.push(EpisodeRow {
                heap_parts: set.parts,
                episode: r.episode,
                seed: r.seed,
                outcome: r.outcome,
                parts_at_start: d.parts_at_start,
                parts_cleared: d.parts_cleared,
                attempts: made.len(),
                attempts_succeeded: made.iter().filter(|a| a.outcome == Outcome::Success).count(),
                failures,
                collisions: r.collisions,
                sim_time_s: r.sim_time_s,
                wall_time_s: r.wall_time_s,
                failure_reason: r.failure_reason.clone(),
            });
        }
    }
    wall.episodes_s = lap.lap();
    Ok(SeedRun { seed, preparation: cell.report.clone(), dfd, heaps, plate, episodes, wall })
}
