//! `celltwin run [WORLD]`: a batch of closed-loop episodes, scored, logged to
//! `DIR/episodes.jsonl` as each ends, summarised, and recorded for Rerun; or one shard of
//! such a batch (`--shard I/N`, or a job array's environment) into `DIR/shard-IIII-of-NNNN/`
//! (see `crate::shard`), which `celltwin merge` joins into the unsharded batch's files.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use ct_episode::{Cell, CellOptions, EpisodeRecord, NoObserver, PartSet, Pipeline, Summary, run_batch};
use ct_recorder::{EpisodeRecorder, MemorySinkStorage, Recorder};
use ct_scene::WorldSpec;
use ct_types::PartKind;

use crate::batch_files::{self, EpisodeLog};
use crate::build_id::BuildId;
use crate::shard::{BatchIdentity, RunOptions, ShardArgs, ShardChoice, ShardManifest};

/// Which parts a KR16 episode lays out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Parts {
    /// The paper's §8.2 test: a rounded and a pyramidal square.
    SquarePair,
    /// All eight workpieces.
    AllEight,
}

/// Arguments of `celltwin run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml). The world's sensor says
    /// which cell it is: stereo (KR16), depth from defocus (bin picking), time of flight (Meka).
    pub world: Option<PathBuf>,
    /// Number of episodes.
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Pipeline file: the cell's tunables (default: the embedded pipelines/<cell>.toml; see
    /// `celltwin pipeline show CELL`).
    #[arg(long)]
    pub pipeline: Option<PathBuf>,
    /// Conditions episodes are drawn under: nominal (default), paper-table-3, shop-floor, or
    /// a TOML file defining a set (see ct_episode::conditions::ConditionSet).
    #[arg(long)]
    pub conditions: Option<String>,
    /// Batch seed (default: the world's own seed, a development seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Refuse a development seed: this batch is for a report or a gate (evaluation seeds are
    /// 50000-999999; see ct_episode::seeds).
    #[arg(long)]
    pub evaluation: bool,
    /// Output directory for episodes.jsonl, summary.json and the recording.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Write the Rerun recording to this .rrd file (default: DIR/<world>.rrd).
    #[arg(long, conflicts_with = "connect")]
    pub rrd: Option<PathBuf>,
    /// Stream to a running Rerun viewer instead (e.g. rerun+http://127.0.0.1:9876/proxy).
    #[arg(long)]
    pub connect: Option<String>,
    /// Do not record at all.
    #[arg(long, conflicts_with_all = ["rrd", "connect"])]
    pub no_record: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// KR16 cell: parts laid out in each episode (default: square-pair).
    #[arg(long, value_enum)]
    pub parts: Option<Parts>,
    /// KR16 cell: the part to pick (default: drawn per episode among those laid out).
    #[arg(long)]
    pub target: Option<String>,
    /// Bin-picking cell: parts in each episode's heap (default: the world's [heap] count).
    #[arg(long)]
    pub heap_parts: Option<usize>,
    /// Meka cell: the controller, mpc or ik (the baseline that knows no obstacle).
    #[arg(long)]
    pub controller: Option<String>,
    /// Meka cell: simulated seconds per episode (default 30).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sharding: run one slice of the batch.
    #[command(flatten)]
    pub sharding: ShardArgs,
}

/// The pipeline episodes run with, as shards record it: its name and the digest of its
/// settings (not of its text: comments and layout do not make another pipeline).
fn pipeline_identity(pipeline: &Pipeline) -> (String, String) {
    (pipeline.name.clone(), pipeline.digest())
}

/// The pipeline `--pipeline` names (checked against the world's cell), or the cell's default.
fn load_pipeline(path: Option<&std::path::Path>, spec: &WorldSpec, origin: &str) -> Result<Pipeline> {
    let kind = ct_episode::cell_kind(spec).with_context(|| origin.to_string())?;
    match path {
        Some(path) => {
            let p = ct_episode::load_pipeline(path)?;
            if p.cell() != kind {
                bail!("{}: a pipeline of the {} cell; {origin} is the {kind} cell", path.display(), p.cell());
            }
            Ok(p)
        }
        None => Ok(ct_episode::default_pipeline(kind)),
    }
}

/// The id of episode `k`'s recording (what `celltwin merge` orders recordings by).
pub fn recording_id(world: &str, seed: u64, k: usize) -> String {
    format!("{world}-seed{seed}-episode{k:03}")
}

/// Where episodes are recorded.
#[derive(Clone, Debug, PartialEq)]
enum Recording {
    Off,
    File(PathBuf),
    Live(String),
}

/// A batch, or one shard of it, checked and ready to prepare and run.
pub struct BatchPlan {
    spec: Arc<WorldSpec>,
    origin: String,
    seed: u64,
    options: CellOptions,
    /// Episodes of the whole batch.
    episodes: usize,
    /// The episodes this process runs, in order.
    indices: Vec<usize>,
    threads: usize,
    /// The batch's directory, or the shard's.
    out: PathBuf,
    recording: Recording,
    shard: Option<(ShardChoice, BatchIdentity)>,
    pipeline: Pipeline,
}

/// Runs `celltwin run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let plan = BatchPlan::new(args, &|name| std::env::var(name).ok())?;
    let cell = plan.prepare()?;
    plan.execute(cell.as_deref())
}

impl BatchPlan {
    /// Checks `args` (and, for the shard, the job-array variables `env` gives) and creates the
    /// output directory.
    pub fn new(args: &RunArgs, env: &dyn Fn(&str) -> Option<String>) -> Result<Self> {
        let shard = crate::shard::resolve(&args.sharding, env)?;
        let (spec, origin, world_blake3) = crate::input::load_world_with_digest(args.world.as_deref())?;
        if args.episodes == 0 {
            bail!("--episodes must be at least 1");
        }
        let target = args.target.as_deref().map(str::parse::<PartKind>).transpose().context("--target")?;
        let seed = args.seed.unwrap_or(spec.seed);
        if args.evaluation && ct_episode::seed_role(seed) != ct_episode::SeedRole::Evaluation {
            bail!("--evaluation: seed {seed} is a development seed (evaluation seeds are {}-{}, not among those looked at while tuning)", ct_episode::seeds::EVALUATION_MIN, ct_episode::seeds::EVALUATION_MAX);
        }
        let pipeline = load_pipeline(args.pipeline.as_deref(), &spec, &origin)?;
        let threads = crate::input::threads(args.threads)?;
        let options = CellOptions {
            parts: args.parts.map(|p| match p {
                Parts::SquarePair => PartSet::SquarePair,
                Parts::AllEight => PartSet::AllEight,
            }),
            target,
            heap_parts: args.heap_parts,
            controller: args.controller.clone(),
            duration_s: args.duration,
            conditions: args.conditions.as_deref().map(ct_episode::ConditionSet::resolve).transpose().map_err(|e| anyhow::anyhow!("--conditions {e}"))?,
        };
        // Everything that can be wrong with the options is found now, not after preparing.
        ct_episode::check_options(&spec, &options).with_context(|| origin.clone())?;
        // A world that cannot be built (a robot inside a bin) fails in milliseconds here.
        ct_physics::SimWorld::build(Arc::new(spec.clone()), seed).with_context(|| format!("{origin}: cannot build the world"))?;
        if let Some(url) = &args.connect {
            ct_recorder::check_viewer(url, ct_recorder::VIEWER_TIMEOUT)?;
        }
        if let Some(rrd) = &args.rrd {
            crate::input::output_file(rrd, "--rrd")?;
        }
        let (out, indices, shard) = match shard {
            None => (crate::input::output_dir(&args.out)?, (0..args.episodes).collect(), None),
            Some(choice) => {
                let dir = args.out.join(choice.shard.dir_name());
                if args.rrd.is_some() {
                    bail!("--rrd: a shard writes its recording into its shard directory ({}); leave --rrd out", dir.display());
                }
                let (pipeline_name, pipeline_blake3) = pipeline_identity(&pipeline);
                let identity = BatchIdentity {
                    world: spec.name.clone(),
                    world_blake3,
                    pipeline: pipeline_name,
                    pipeline_blake3,
                    seed,
                    episodes: args.episodes,
                    shards: choice.shard.count,
                    options: RunOptions {
                        parts: args.parts.and_then(|p| p.to_possible_value()).map(|v| v.get_name().to_string()),
                        target: target.map(|t| t.to_string()),
                        heap_parts: args.heap_parts,
                        controller: args.controller.clone(),
                        duration_s: args.duration,
                        conditions: options.conditions.as_ref().map(|c| serde_json::to_string(c).unwrap_or_else(|_| c.name.clone())),
                    },
                    build: BuildId::current()?,
                };
                let indices = choice.shard.episodes(args.episodes);
                (crate::input::output_dir(&dir)?, indices, Some((choice, identity)))
            }
        };
        let recording = match (&args.connect, args.no_record) {
            (_, true) => Recording::Off,
            (Some(url), false) => Recording::Live(url.clone()),
            (None, false) => Recording::File(match &args.rrd {
                Some(rrd) => rrd.clone(),
                None => crate::input::file_in(&out, &format!("{}.rrd", spec.name))?,
            }),
        };
        Ok(Self { spec: Arc::new(spec), origin, seed, options, episodes: args.episodes, indices, threads, out, recording, shard, pipeline })
    }

    /// Prepares the cell (calibrations, training); `None` for a shard that holds no episode.
    pub fn prepare(&self) -> Result<Option<Box<dyn Cell>>> {
        if self.indices.is_empty() {
            return Ok(None);
        }
        let kind = ct_episode::cell_kind(&self.spec).with_context(|| self.origin.clone())?;
        let condition_set = self.options.conditions.as_ref().map(|c| c.name.as_str()).unwrap_or("nominal");
        eprintln!("celltwin: {}: preparing the {kind} cell with pipeline {:?} ({}; calibrations, training), episodes under conditions {condition_set:?}", self.origin, self.pipeline.name, self.pipeline.digest());
        let cell = ct_episode::prepare(self.spec.clone(), self.seed, &self.options, Some(&self.pipeline)).with_context(|| format!("{}: cannot prepare the cell", self.origin))?;
        eprintln!("celltwin: {}", cell.preparation_summary());
        Ok(Some(cell))
    }

    /// Runs the episodes on `cell` (prepared by [`Self::prepare`]) and writes the batch's
    /// files, or the shard's.
    pub fn execute(&self, cell: Option<&dyn Cell>) -> Result<()> {
        if let Some((choice, _)) = &self.shard {
            crate::shard::begin(&self.out)?;
            eprintln!("celltwin: shard {} ({}): {} of the {} episodes (k % {} == {}) into {}", choice.shard, choice.from, self.indices.len(), self.episodes, choice.shard.count, choice.shard.index, self.out.display());
        }
        let (records, recordings) = self.run_episodes(cell)?;
        let world = &self.spec.name;
        let recording = match &self.recording {
            Recording::File(path) => {
                batch_files::write_atomic(path, &ct_recorder::rrd_bytes(&recordings)?)?;
                Some(path.clone())
            }
            Recording::Off | Recording::Live(_) => None,
        };
        match &self.shard {
            None => {
                let files = batch_files::write_batch(&self.out, world, self.seed, &records)?;
                crate::out!("{}", files.summary.table());
                crate::outln!("episodes     {}", files.episodes.display());
                crate::outln!("summary      {}", files.summary_path.display());
            }
            Some((choice, identity)) => {
                let episodes = batch_files::write_episodes(&self.out, &records)?;
                let manifest = ShardManifest {
                    format: crate::shard::FORMAT.to_string(),
                    index: choice.shard.index,
                    batch: identity.clone(),
                    episode_indices: self.indices.clone(),
                    episodes_blake3: crate::build_id::file_blake3(&episodes).with_context(|| format!("{}: cannot read back", episodes.display()))?,
                    recording: recording.as_ref().and_then(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()),
                };
                crate::shard::write_manifest(&self.out, &manifest)?;
                crate::outln!("shard        {} of the batch ({})", choice.shard, choice.from);
                crate::out!("{}", Summary::of(world, self.seed, &records).table());
                crate::outln!("episodes     {}", episodes.display());
                crate::outln!("manifest     {}", self.out.join(crate::shard::MANIFEST_FILE).display());
            }
        }
        if let Some(path) = recording {
            crate::outln!("recording    {} (open with: rerun {})", path.display(), path.display());
        }
        Ok(())
    }

    /// Runs the planned episodes, appending each row to `episodes.jsonl` as it ends; returns
    /// the records in episode order and the in-memory recordings.
    fn run_episodes(&self, cell: Option<&dyn Cell>) -> Result<(Vec<EpisodeRecord>, Vec<MemorySinkStorage>)> {
        let mut log = EpisodeLog::create(&self.out)?;
        let Some(cell) = cell else {
            if !self.indices.is_empty() {
                bail!("no prepared cell for {} episodes", self.indices.len());
            }
            return Ok((Vec::new(), Vec::new()));
        };
        let progress = indicatif::ProgressBar::new(self.indices.len() as u64);
        progress.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} episodes, {elapsed} elapsed, eta {eta} {msg}").unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()));
        let (world, seed, recording) = (&self.spec.name, self.seed, &self.recording);
        let mut write_error: Option<anyhow::Error> = None;
        let mut successes = 0;
        let results = run_batch(
            self.indices.len(),
            self.threads,
            |j| {
                let k = self.indices[j];
                let recorder = match recording {
                    Recording::Off => return (cell.run_episode(k, seed, &mut NoObserver), None),
                    Recording::Live(url) => Recorder::connect("celltwin", &recording_id(world, seed, k), url),
                    Recording::File(_) => Recorder::in_memory("celltwin", &recording_id(world, seed, k)),
                };
                match recorder {
                    Ok(rec) => {
                        let mut obs = EpisodeRecorder::new(rec);
                        let rec_out = cell.run_episode(k, seed, &mut obs);
                        let memory = match obs.finish() {
                            Ok((memory, _)) => memory,
                            Err(e) => {
                                eprintln!("celltwin: warning: episode {k}'s recording is incomplete: {e}");
                                None
                            }
                        };
                        (rec_out, memory)
                    }
                    Err(e) => {
                        eprintln!("celltwin: warning: episode {k} is not recorded: {e}");
                        (cell.run_episode(k, seed, &mut NoObserver), None)
                    }
                }
            },
            |_, (rec, _): &(EpisodeRecord, Option<MemorySinkStorage>)| {
                if rec.success {
                    successes += 1;
                }
                progress.set_message(format!("{successes} succeeded"));
                progress.inc(1);
                if let Err(e) = log.append(rec)
                    && write_error.is_none()
                {
                    write_error = Some(e);
                }
            },
        )
        .map_err(anyhow::Error::msg)?;
        progress.finish_and_clear();
        if let Some(e) = write_error {
            return Err(e);
        }
        let (records, recordings): (Vec<EpisodeRecord>, Vec<Option<MemorySinkStorage>>) = results.into_iter().unzip();
        Ok((records, recordings.into_iter().flatten().collect()))
    }
}
