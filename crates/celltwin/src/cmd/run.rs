//! `celltwin run [WORLD]`: a batch of closed-loop episodes, scored, logged to
//! `DIR/episodes.jsonl` as each ends, summarised, and recorded for Rerun.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use ct_episode::{CellOptions, EpisodeRecord, NoObserver, PartSet, Summary, run_batch};
use ct_recorder::{EpisodeRecorder, Recorder};
use ct_types::PartKind;

/// Which parts a KR16 episode lays out.
#[derive(Clone, Copy, Debug, ValueEnum)]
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
}

/// Runs `celltwin run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let target = args.target.as_deref().map(str::parse::<PartKind>).transpose().context("--target")?;
    let seed = args.seed.unwrap_or(spec.seed);
    if args.evaluation && ct_episode::seed_role(seed) != ct_episode::SeedRole::Evaluation {
        bail!("--evaluation: seed {seed} is a development seed (evaluation seeds are {}-{}, not among those looked at while tuning)", ct_episode::seeds::EVALUATION_MIN, ct_episode::seeds::EVALUATION_MAX);
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    if threads == 0 {
        bail!("--threads must be at least 1");
    }
    let out = crate::input::output_dir(&args.out)?;
    let world_name = spec.name.clone();
    let spec = Arc::new(spec);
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
    let kind = ct_episode::cell_kind(&spec).with_context(|| origin.clone())?;
    let pipeline = match &args.pipeline {
        Some(path) => {
            let p = ct_episode::load_pipeline(path)?;
            if p.cell() != kind {
                bail!("{}: a pipeline of the {} cell; {origin} is the {kind} cell", path.display(), p.cell());
            }
            p
        }
        None => ct_episode::default_pipeline(kind),
    };
    let condition_set = options.conditions.as_ref().map(|c| c.name.as_str()).unwrap_or("nominal");
    eprintln!("celltwin: {origin}: preparing the {kind} cell with pipeline {:?} ({}; calibrations, training), episodes under conditions {condition_set:?}", pipeline.name, pipeline.digest());
    let cell = ct_episode::prepare(spec.clone(), seed, &options, Some(&pipeline)).with_context(|| format!("{origin}: cannot prepare the cell"))?;
    eprintln!("celltwin: {}", cell.preparation_summary());
    let cell = cell.as_ref();

    let jsonl_path = out.join("episodes.jsonl");
    let jsonl = Mutex::new(std::fs::File::create(&jsonl_path).with_context(|| format!("{}: cannot create", jsonl_path.display()))?);
    let progress = indicatif::ProgressBar::new(args.episodes as u64);
    progress.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} episodes, {elapsed} elapsed, eta {eta} {msg}").unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()));
    let record = !args.no_record;
    let rrd_path = args.rrd.clone().unwrap_or_else(|| out.join(format!("{world_name}.rrd")));
    let connect = args.connect.clone();
    let mut write_error: Option<anyhow::Error> = None;
    let mut successes = 0;
    let results = run_batch(
        args.episodes,
        threads,
        |k| {
            if !record {
                return (cell.run_episode(k, seed, &mut NoObserver), None);
            }
            let id = format!("{world_name}-seed{seed}-episode{k:03}");
            let recorder = match &connect {
                Some(url) => Recorder::connect("celltwin", &id, url),
                None => Recorder::in_memory("celltwin", &id),
            };
            match recorder {
                Ok(rec) => {
                    let mut obs = EpisodeRecorder::new(rec);
                    let rec_out = cell.run_episode(k, seed, &mut obs);
                    (rec_out, obs.finish().ok().and_then(|(m, _)| m))
                }
                Err(_) => (cell.run_episode(k, seed, &mut NoObserver), None),
            }
        },
        |_, (rec, _): &(EpisodeRecord, Option<ct_recorder::MemorySinkStorage>)| {
            if rec.success {
                successes += 1;
            }
            progress.set_message(format!("{successes} succeeded"));
            progress.inc(1);
            let line = serde_json::to_string(rec).map(|s| s + "\n");
            let written = line.map_err(anyhow::Error::from).and_then(|l| {
                let mut f = jsonl.lock().map_err(|_| anyhow::anyhow!("episodes.jsonl lock poisoned"))?;
                f.write_all(l.as_bytes())?;
                f.flush()?;
                Ok(())
            });
            if let Err(e) = written
                && write_error.is_none()
            {
                write_error = Some(e.context(format!("{}: cannot append", jsonl_path.display())));
            }
        },
    )
    .map_err(anyhow::Error::msg)?;
    progress.finish_and_clear();
    if let Some(e) = write_error {
        return Err(e);
    }
    let (records, recordings): (Vec<EpisodeRecord>, Vec<Option<ct_recorder::MemorySinkStorage>>) = results.into_iter().unzip();
    // The batch is complete: rewrite the rows in episode order, so a complete run's file is a
    // function of its seed whatever the thread count.
    let mut sorted = String::new();
    for r in &records {
        sorted.push_str(&serde_json::to_string(r)?);
        sorted.push('\n');
    }
    let tmp = out.join("episodes.jsonl.tmp");
    std::fs::write(&tmp, sorted).with_context(|| format!("{}: cannot write", tmp.display()))?;
    std::fs::rename(&tmp, &jsonl_path).with_context(|| format!("{}: cannot replace", jsonl_path.display()))?;
    let summary = Summary::of(&world_name, seed, &records);
    let summary_path = out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)? + "\n").with_context(|| format!("{}: cannot write", summary_path.display()))?;
    print!("{}", summary.table());
    println!("episodes     {}", jsonl_path.display());
    println!("summary      {}", summary_path.display());
    if record && connect.is_none() {
        let storages: Vec<ct_recorder::MemorySinkStorage> = recordings.into_iter().flatten().collect();
        ct_recorder::write_rrd(&rrd_path, &storages)?;
        println!("recording    {} (open with: rerun {})", rrd_path.display(), rrd_path.display());
    }
    Ok(())
}
