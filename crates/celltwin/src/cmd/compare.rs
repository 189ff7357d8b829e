//! `celltwin compare BASELINE CANDIDATE`: a candidate batch against its baseline, seed by
//! seed, with the report written to `--out` and the gate's answer as the exit status
//! (0: nothing regressed significantly, 1: something did, 2: bad input).
//!
//! `celltwin compare --world WORLD --baseline-pipeline A --candidate-pipeline B`: runs both
//! first, on the same seeds and conditions (`OUT/baseline/`, `OUT/candidate/`, each exactly
//! what `celltwin run` writes), then compares them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use ct_validate::{Batch, CompareOptions, Correction, SprtOptions};

/// Multiplicity correction of the gate.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CorrectionArg {
    /// Holm's step-down method over every gated test (family-wise error at alpha).
    Holm,
    /// None: each test at alpha.
    None,
}

/// Arguments of `celltwin compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The baseline batch: a directory holding episodes.jsonl (and summary.json, for the
    /// batch seed), or the episodes.jsonl file itself. Leave both out with --world.
    #[arg(required_unless_present = "world")]
    pub baseline: Option<PathBuf>,
    /// The candidate batch, run on the same seeds (the same --seed).
    #[arg(required_unless_present = "world")]
    pub candidate: Option<PathBuf>,
    /// Run both batches first: this world (a file, or an embedded world's path).
    #[arg(long, conflicts_with_all = ["baseline", "candidate"])]
    pub world: Option<PathBuf>,
    /// With --world: the baseline's pipeline file (default: the cell's default pipeline).
    #[arg(long, requires = "world")]
    pub baseline_pipeline: Option<PathBuf>,
    /// With --world: the candidate's pipeline file.
    #[arg(long, requires = "world")]
    pub candidate_pipeline: Option<PathBuf>,
    /// With --world: `celltwin run` options for both batches, after `--` (e.g. `-- --episodes
    /// 40 --seed 61001 --conditions shop-floor --parts all-eight --evaluation`).
    #[arg(last = true, requires = "world")]
    pub run_args: Vec<String>,
    /// Output directory for compare.md, compare.html, compare.json and compare.png.
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
    /// Confidence of the reported intervals.
    #[arg(long, default_value_t = 0.95)]
    pub confidence: f64,
    /// Family-wise significance level of the gate (default: 1 - confidence).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Non-inferiority margin for the success rate, in rate points (0.05 = 5 points): the
    /// success rate regresses only when its paired interval lies entirely below -margin.
    #[arg(long, value_name = "M")]
    pub non_inferiority_margin: Option<f64>,
    /// Margin of a metric, in its own unit (metres for names ending in _m); repeatable.
    #[arg(long = "metric-margin", value_name = "NAME=VALUE")]
    pub metric_margins: Vec<String>,
    /// Multiplicity correction of the gate.
    #[arg(long, value_enum, default_value = "holm")]
    pub correction: CorrectionArg,
    /// Bootstrap resamples per metric.
    #[arg(long, default_value_t = 10_000)]
    pub bootstrap: usize,
    /// Metrics measured on fewer pairs are reported but not gated.
    #[arg(long, default_value_t = 5)]
    pub min_metric_pairs: usize,
    /// Report Wald's SPRT on the discordant seeds (where a run of both could have stopped).
    #[arg(long)]
    pub sprt: bool,
    /// SPRT H1: probability that the candidate wins a discordant seed (0.25: it loses 3 of 4).
    #[arg(long, default_value_t = 0.25, requires = "sprt")]
    pub sprt_p1: f64,
    /// SPRT type I error.
    #[arg(long, default_value_t = 0.05, requires = "sprt")]
    pub sprt_alpha: f64,
    /// SPRT type II error.
    #[arg(long, default_value_t = 0.10, requires = "sprt")]
    pub sprt_beta: f64,
}

/// Runs `celltwin compare`: exit status 0 (no regression) or 1 (a regression); errors are
/// bad input (status 2, in `main`).
pub fn run(args: &CompareArgs) -> Result<ExitCode> {
    let mut metric_margins = BTreeMap::new();
    for m in &args.metric_margins {
        let Some((name, value)) = m.split_once('=') else { bail!("--metric-margin {m}: expected NAME=VALUE") };
        let value: f64 = value.trim().parse().with_context(|| format!("--metric-margin {m}: not a number"))?;
        metric_margins.insert(name.trim().to_string(), value);
    }
    let options = CompareOptions {
        confidence: args.confidence,
        // 1 − 0.95 is 0.050000000000000044 in binary: rounded, so reports say 0.05.
        alpha: args.alpha.unwrap_or(((1.0 - args.confidence) * 1e12).round() / 1e12),
        success_margin: args.non_inferiority_margin,
        metric_margins,
        correction: match args.correction {
            CorrectionArg::Holm => Correction::Holm,
            CorrectionArg::None => Correction::None,
        },
        bootstrap_resamples: args.bootstrap,
        min_metric_pairs: args.min_metric_pairs,
        sprt: args.sprt.then_some(SprtOptions { p1: args.sprt_p1, alpha: args.sprt_alpha, beta: args.sprt_beta }),
        ..CompareOptions::default()
    };
    options.check()?;
    let out = crate::input::output_dir(&args.out)?;
    let (baseline, candidate) = match (&args.world, &args.baseline, &args.candidate) {
        (Some(world), _, _) => {
            let base_dir = run_side(world, args.baseline_pipeline.as_deref(), &args.run_args, &out.join("baseline"))?;
            let cand_dir = run_side(world, args.candidate_pipeline.as_deref(), &args.run_args, &out.join("candidate"))?;
            (base_dir, cand_dir)
        }
        (None, Some(b), Some(c)) => (b.clone(), c.clone()),
        _ => bail!("give BASELINE and CANDIDATE batches, or --world to run both"),
    };
    let baseline = load_batch(&baseline)?;
    let candidate = load_batch(&candidate)?;
    let report = ct_validate::compare(&baseline, &candidate, &options)?;
    let write = |name: &str, text: String| -> Result<PathBuf> {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
        Ok(path)
    };
    let png_path = out.join("compare.png");
    let png = ct_validate::render_png(&report)?;
    std::fs::write(&png_path, &png).with_context(|| format!("{}: cannot write", png_path.display()))?;
    let md = write("compare.md", report.markdown())?;
    let html = write("compare.html", report.html())?;
    let json = write("compare.json", report.to_json())?;
    crate::out!("{}", report.table());
    crate::outln!("report       {} ({}, {}, {})", md.display(), html.display(), json.display(), png_path.display());
    Ok(if report.regressed() { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

/// Runs one side of a comparison as `celltwin run WORLD [--pipeline P] RUN_ARGS --out DIR
/// --no-shard --no-record` would, and returns its directory.
fn run_side(world: &Path, pipeline: Option<&Path>, run_args: &[String], dir: &Path) -> Result<PathBuf> {
    #[derive(clap::Parser)]
    #[command(name = "celltwin compare -- ")]
    struct RunOnly {
        #[command(flatten)]
        run: super::run::RunArgs,
    }
    for forbidden in ["--out", "--resume", "--pipeline", "--shard", "--shards", "--rrd", "--connect"] {
        if run_args.iter().any(|a| a == forbidden || a.starts_with(&format!("{forbidden}="))) {
            bail!("compare --world: {forbidden} is set by compare itself (use --out, --baseline-pipeline, --candidate-pipeline)");
        }
    }
    let mut argv: Vec<std::ffi::OsString> = vec!["celltwin-run".into(), world.as_os_str().to_owned()];
    if let Some(p) = pipeline {
        argv.push("--pipeline".into());
        argv.push(p.as_os_str().to_owned());
    }
    argv.extend(run_args.iter().map(std::ffi::OsString::from));
    if !run_args.iter().any(|a| a == "--no-record") {
        argv.push("--no-record".into());
    }
    argv.extend(["--no-shard".into(), "--out".into(), dir.as_os_str().to_owned()]);
    let parsed = <RunOnly as clap::Parser>::try_parse_from(argv).map_err(|e| anyhow::anyhow!("compare --world: the run options: {e}"))?;
    eprintln!("celltwin: compare: running the {} ({})", dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(), pipeline.map(|p| p.display().to_string()).unwrap_or_else(|| "the default pipeline".into()));
    super::run::run(&parsed.run)?;
    Ok(dir.to_path_buf())
}

/// A batch from a directory (its episodes.jsonl, and the batch seed from its summary.json)
/// or from an episodes.jsonl file (the summary beside it).
fn load_batch(path: &Path) -> Result<Batch> {
    let jsonl = if path.is_dir() { path.join("episodes.jsonl") } else { path.to_path_buf() };
    let text = std::fs::read_to_string(&jsonl).with_context(|| format!("{}: cannot read the episodes", jsonl.display()))?;
    let batch = Batch::from_jsonl(jsonl.display().to_string(), &text)?;
    let summary = jsonl.with_file_name("summary.json");
    match batch_seed(&summary) {
        Ok(Some(seed)) => Ok(batch.with_batch_seed(seed)),
        Ok(None) => Ok(batch),
        Err(e) => {
            eprintln!("celltwin: {}: {e:#}; the batch seed is unknown (no replay lines)", summary.display());
            Ok(batch)
        }
    }
}

/// The `seed` of a summary.json, `None` when there is no such file.
fn batch_seed(summary: &Path) -> Result<Option<u64>> {
    if !summary.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(summary).context("cannot read")?;
    let value: serde_json::Value = serde_json::from_str(&text).context("not JSON")?;
    let seed = value.get("seed").and_then(serde_json::Value::as_u64).context("no \"seed\" field")?;
    Ok(Some(seed))
}
