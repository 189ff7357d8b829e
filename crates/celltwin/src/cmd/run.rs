//! `celltwin run [WORLD]`: a batch of closed-loop episodes, scored, logged to
//! `DIR/episodes.jsonl` as each ends, summarised, and recorded for Rerun; or one shard of
//! such a batch (`--shard I/N`, or a job array's environment) into `DIR/shard-IIII-of-NNNN/`
//! (see `crate::shard`), which `celltwin merge` joins into the unsharded batch's files.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use ct_episode::{Cell, CellOptions, EpisodeRecord, NoObserver, PartSet, Pipeline, Summary, run_batch};
use ct_recorder::{EpisodeRecorder, Recorder};
use ct_scene::WorldSpec;
use ct_types::PartKind;

use crate::batch_files::{self, EpisodeLog};
use crate::build_id::BuildId;
use crate::cell_cache::CacheKey as CellCacheKey;
use crate::resume::{self, RunManifest};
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
    /// Faults episodes run under, at seeded moments during each episode: none (default),
    /// dropped-frames, black-frames, lights-off, noise-x3, camera-bumped, encoder-offset,
    /// grip-loss, belt-speed-step, slip, or a TOML file defining a set (see
    /// ct_episode::faults::FaultSet).
    #[arg(long)]
    pub faults: Option<String>,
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
    /// Continue the interrupted batch whose --out was DIR: keep its finished episodes, run the
    /// rest. The other options must be those it was started with (stored in DIR/run.json).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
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
    /// Soak runs: sample this process's resident set size after every episode into
    /// DIR/memory.jsonl and fit its growth per episode into DIR/memory.json.
    #[arg(long)]
    pub sample_memory: bool,
    /// Keep the prepared cell (calibrations, trained classifiers) in DIR and reuse it when the
    /// world's files, the pipeline, the seed and the build are the same (default:
    /// $XDG_CACHE_HOME/celltwin, else ~/.cache/celltwin).
    #[arg(long, value_name = "DIR")]
    pub cache_dir: Option<PathBuf>,
    /// Prepare the cell without the cache: neither read nor write it (also
    /// CELLTWIN_NO_CACHE=1).
    #[arg(long, conflicts_with = "cache_dir")]
    pub no_cache: bool,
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
pub(crate) fn load_pipeline(path: Option<&std::path::Path>, spec: &WorldSpec, origin: &str) -> Result<Pipeline> {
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
    /// What `run.json` holds for this batch (or shard).
    manifest: RunManifest,
    /// `--resume`: continue the batch in `out`.
    resume: bool,
    /// The episodes an interrupted run finished (none for a fresh run).
    finished: resume::Finished,
    /// `--sample-memory`.
    sample_memory: bool,
    /// The prepared-cell cache's directory (`None`: off) and this batch's key in it.
    cache: Option<(PathBuf, CellCacheKey)>,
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
            faults: args.faults.as_deref().map(ct_episode::FaultSet::resolve).transpose().map_err(|e| anyhow::anyhow!("--faults {e}"))?,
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
        let (pipeline_name, pipeline_blake3) = pipeline_identity(&pipeline);
        let identity = BatchIdentity {
            world: spec.name.clone(),
            world_blake3,
            pipeline: pipeline_name,
            pipeline_blake3,
            seed,
            episodes: args.episodes,
            shards: shard.as_ref().map_or(1, |c| c.shard.count),
            options: RunOptions {
                parts: args.parts.and_then(|p| p.to_possible_value()).map(|v| v.get_name().to_string()),
                target: target.map(|t| t.to_string()),
                heap_parts: args.heap_parts,
                controller: args.controller.clone(),
                duration_s: args.duration,
                conditions: options.conditions.as_ref().map(|c| serde_json::to_string(c).unwrap_or_else(|_| c.name.clone())),
                faults: options.faults.as_ref().map(|f| serde_json::to_string(f).unwrap_or_else(|_| f.name.clone())),
            },
            build: BuildId::current()?,
        };
        let base = args.resume.as_ref().unwrap_or(&args.out);
        if let Some(dir) = &args.resume
            && !dir.is_dir()
        {
            bail!("--resume {}: not a directory (give the --out of the interrupted run)", dir.display());
        }
        let (out, indices, shard) = match shard {
            None => (crate::input::output_dir(base)?, (0..args.episodes).collect(), None),
            Some(choice) => {
                let dir = base.join(choice.shard.dir_name());
                if args.rrd.is_some() {
                    bail!("--rrd: a shard writes its recording into its shard directory ({}); leave --rrd out", dir.display());
                }
                let indices = choice.shard.episodes(args.episodes);
                (crate::input::output_dir(&dir)?, indices, Some((choice, identity.clone())))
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
        let manifest = RunManifest {
            format: resume::FORMAT.to_string(),
            batch: identity,
            shard_index: shard.as_ref().map(|(c, _)| c.shard.index),
            recording: match &recording {
                Recording::Off => "off".to_string(),
                Recording::File(p) if args.rrd.is_none() => format!("file {} in the output directory", p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()),
                Recording::File(p) => format!("file {}", p.display()),
                Recording::Live(url) => format!("live {url}"),
            },
            command: std::env::args().collect(),
        };
        let cache = match crate::cell_cache::location(args.no_cache, args.cache_dir.as_deref(), env) {
            Ok(dir) => dir.map(|d| (d, CellCacheKey::new(&manifest.batch.world_blake3, &pipeline, seed, &manifest.batch.build))),
            Err(why) => {
                eprintln!("celltwin: no cache for the prepared cell ({why}; --cache-dir DIR gives one)");
                None
            }
        };
        let resume = args.resume.is_some();
        let finished = if resume {
            resume::check_manifest(&out, &manifest)?;
            resume::read_finished(&out, &manifest.batch, &indices)?
        } else {
            resume::Finished::default()
        };
        Ok(Self { spec: Arc::new(spec), origin, seed, options, episodes: args.episodes, indices, threads, out, recording, shard, pipeline, manifest, resume, finished, sample_memory: args.sample_memory, cache })
    }

    /// The planned episodes that have not finished, in order.
    fn remaining(&self) -> Vec<usize> {
        let done = self.finished.episodes();
        self.indices.iter().copied().filter(|k| !done.contains(k)).collect()
    }

    /// Prepares the cell (calibrations, training); `None` for a shard that holds no episode.
    pub fn prepare(&self) -> Result<Option<Box<dyn Cell>>> {
        if self.remaining().is_empty() {
            return Ok(None);
        }
        let kind = ct_episode::cell_kind(&self.spec).with_context(|| self.origin.clone())?;
        let condition_set = self.options.conditions.as_ref().map(|c| c.name.as_str()).unwrap_or("nominal");
        eprintln!("celltwin: {}: preparing the {kind} cell with pipeline {:?} ({}; calibrations, training), episodes under conditions {condition_set:?}", self.origin, self.pipeline.name, self.pipeline.digest());
        let cell = match &self.cache {
            None => ct_episode::prepare(self.spec.clone(), self.seed, &self.options, Some(&self.pipeline)),
            Some((dir, key)) => crate::cell_cache::prepare(crate::cell_cache::Request { dir, key, world: self.spec.clone(), seed: self.seed, options: &self.options, pipeline: &self.pipeline }),
        }
        .with_context(|| format!("{}: cannot prepare the cell", self.origin))?;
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
        let parts = match &self.recording {
            Recording::File(path) => Some(resume::parts_dir(path)),
            Recording::Off | Recording::Live(_) => None,
        };
        if self.resume {
            let f = &self.finished;
            eprintln!(
                "celltwin: resuming {}: {} of its {} episodes finished{}, {} to run",
                self.out.display(),
                f.records.len(),
                self.indices.len(),
                if f.dropped_torn_line { " (a torn last row dropped: its episode runs again)" } else { "" },
                self.indices.len() - f.records.len()
            );
        } else {
            resume::write_manifest(&self.out, &self.manifest)?;
            if let Some(parts) = &parts {
                remove_dir_if_present(parts)?;
            }
        }
        // A finished batch resumed: its recording was joined and its parts removed.
        let joined = self.resume && self.remaining().is_empty() && parts.as_ref().is_some_and(|p| !p.exists());
        if let Some(parts) = parts.as_ref().filter(|_| !joined) {
            std::fs::create_dir_all(parts).with_context(|| format!("{}: cannot create the directory of the recording's parts", parts.display()))?;
        }
        let records = self.run_episodes(cell, parts.as_deref())?;
        let world = &self.spec.name;
        let recording = match (&self.recording, &parts) {
            (Recording::File(path), Some(_)) if joined => path.exists().then(|| path.clone()),
            (Recording::File(path), Some(parts)) => {
                self.join_recording(path, parts)?;
                Some(path.clone())
            }
            _ => None,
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

    /// Runs the episodes that have not finished, appending each row to `episodes.jsonl` as it
    /// ends (after its recording's part, in `parts`, when recording to a file); returns every
    /// record of the batch (or shard), finished before or now, in episode order.
    fn run_episodes(&self, cell: Option<&dyn Cell>, parts: Option<&std::path::Path>) -> Result<Vec<EpisodeRecord>> {
        let mut log = if self.resume { EpisodeLog::resume(&self.out, &self.finished.lines)? } else { EpisodeLog::create(&self.out)? };
        let remaining = self.remaining();
        let mut records = self.finished.records.clone();
        let Some(cell) = cell else {
            if !remaining.is_empty() {
                bail!("no prepared cell for {} episodes", remaining.len());
            }
            records.sort_by_key(|r| r.episode);
            return Ok(records);
        };
        let progress = indicatif::ProgressBar::new(remaining.len() as u64);
        progress.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} episodes, {elapsed} elapsed, eta {eta} {msg}").unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()));
        let (world, seed, recording) = (&self.spec.name, self.seed, &self.recording);
        let mut write_error: Option<anyhow::Error> = None;
        let mut successes = 0;
        let mut memory = if self.sample_memory { Some(crate::memory::MemoryLog::create(&self.out)?) } else { None };
        let results = run_batch(
            remaining.len(),
            self.threads,
            |j| {
                let k = remaining[j];
                let recorder = match recording {
                    Recording::Off => return (cell.run_episode(k, seed, &mut NoObserver), Ok(())),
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
                        // The part is on disk before the row: a finished row has its recording.
                        let written = match (memory, parts) {
                            (Some(m), Some(parts)) => ct_recorder::rrd_bytes(&[m]).map_err(anyhow::Error::from).and_then(|bytes| batch_files::write_atomic(&resume::part_path(parts, k), &bytes)),
                            _ => Ok(()),
                        };
                        (rec_out, written)
                    }
                    Err(e) => {
                        eprintln!("celltwin: warning: episode {k} is not recorded: {e}");
                        (cell.run_episode(k, seed, &mut NoObserver), Ok(()))
                    }
                }
            },
            |_, (rec, written): &(EpisodeRecord, Result<()>)| {
                if rec.success {
                    successes += 1;
                }
                progress.set_message(format!("{successes} succeeded"));
                progress.inc(1);
                let appended = match written {
                    Ok(()) => log.append(rec),
                    Err(e) => Err(anyhow::anyhow!("episode {}: cannot write its recording: {e:#}", rec.episode)),
                };
                let sampled = memory.as_mut().map_or(Ok(()), |m| m.sample(rec.episode));
                if let Err(e) = appended.and(sampled)
                    && write_error.is_none()
                {
                    write_error = Some(e);
                }
            },
        )
        .map_err(anyhow::Error::msg)?;
        progress.finish_and_clear();
        if let Some(m) = memory
            && let Some((f, path)) = m.finish(&self.out)?
        {
            let slope = f.slope_kib_per_episode.map_or("n/a (too few samples)".to_string(), |s| format!("{s:.1} KiB per episode over the second half"));
            eprintln!("celltwin: memory: RSS {} MiB after the first episode, {} MiB after the last, peak {} MiB; slope {slope} ({})", f.first_kib / 1024, f.last_kib / 1024, f.max_kib / 1024, path.display());
        }
        if let Some(e) = write_error {
            return Err(e);
        }
        records.extend(results.into_iter().map(|(r, _)| r));
        records.sort_by_key(|r| r.episode);
        Ok(records)
    }

    /// Joins the recording's parts (one per episode) into `path` in episode order, atomically,
    /// then removes them.
    fn join_recording(&self, path: &std::path::Path, parts: &std::path::Path) -> Result<()> {
        let (world, seed) = (&self.spec.name, self.seed);
        let files: Vec<PathBuf> = self.indices.iter().map(|&k| resume::part_path(parts, k)).filter(|p| p.exists()).collect();
        if files.len() != self.indices.len() {
            eprintln!("celltwin: warning: {} of the {} episodes have no recording in {} (a recorder failed); {} holds the others", self.indices.len() - files.len(), self.indices.len(), parts.display(), path.display());
        }
        let order: std::collections::BTreeMap<String, usize> = self.indices.iter().map(|&k| (recording_id(world, seed, k), k)).collect();
        let inputs: Vec<&std::path::Path> = files.iter().map(PathBuf::as_path).collect();
        let bytes = ct_recorder::merge_rrd(&inputs, |id| order.get(id).copied().unwrap_or(usize::MAX))?;
        batch_files::write_atomic(path, &bytes)?;
        remove_dir_if_present(parts)
    }
}

/// Removes `dir` and what it holds, if it exists.
fn remove_dir_if_present(dir: &std::path::Path) -> Result<()> {
    match std::fs::remove_dir_all(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("{}: cannot remove", dir.display())),
    }
}
