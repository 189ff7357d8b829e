//! `celltwin experiment ...`: the papers' experiments on the twin, printed beside the papers'
//! figures and written to JSON and CSV files in `--out`:
//! - `kr16-recognition [WORLD]`: the KR16 paper's recognition experiment (§8.1: Fig. 14,
//!   Tables 4 and 5), `DIR/kr16_recognition.json`;
//! - `bin-picking [WORLD]`: the bin-picking paper's §8 (DFD accuracy, identification by
//!   occlusion, z rotation by tilt, `A_x`) and the cell's picking, `DIR/bin_picking.json`;
//! - `meka-recognition [WORLD]`: the Meka paper's Fig. 3 (depth stage alone and with fusion,
//!   per object, with and without the hand in view), `DIR/meka_recognition.json`;
//! - `kr16-calibration [WORLD]`: the KR16 cell's hand–eye calibration over preparation seeds
//!   and the episodes each runs, `DIR/kr16_calibration.json`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use ct_episode::kr16::experiment::settings::ThresholdRule;
use ct_episode::kr16::experiment::{ExperimentConfig, ExperimentReport, run_experiment};

/// Arguments of `celltwin experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub which: Experiment,
}

/// The experiments.
#[derive(Debug, Subcommand)]
pub enum Experiment {
    /// The KR16 paper's recognition experiment: train on 3 views per workpiece, test under
    /// 3 days x 3 times of day, 6 locations, 4 scales and 5 slopes, for the six feature sets.
    Kr16Recognition(Kr16RecognitionArgs),
    /// The bin-picking paper's experiments: DFD relative accuracy at 86 cm, identification by
    /// occlusion, z-rotation error by tilt, A_x (Fig. 6), and pick success over seeded
    /// episodes, on evaluation seeds.
    BinPicking(BinPickingArgs),
    /// The Meka paper's Fig. 3: detection by the depth stage alone and with fusion, for the
    /// cylinder, block, bottle and cup, with and without the hand in view, on evaluation seeds.
    MekaRecognition(MekaRecognitionArgs),
    /// The KR16 cell's hand-eye calibration over preparation seeds: for each seed the views it
    /// took to meet the pipeline's [calibration] bounds (or its refusal), its residuals and
    /// its own error estimate beside the true error, and the square-pair episodes it then runs.
    Kr16Calibration(Kr16CalibrationArgs),
}

/// Arguments of `celltwin experiment kr16-calibration`.
#[derive(Debug, Args)]
pub struct Kr16CalibrationArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml).
    pub world: Option<PathBuf>,
    /// Pipeline file (default: the embedded pipelines/kr16_stereo.toml).
    #[arg(long)]
    pub pipeline: Option<PathBuf>,
    /// Output directory for kr16_calibration.json and .csv.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Preparation seeds, comma-separated, or FIRST-LAST (default 70001-70024, evaluation seeds).
    #[arg(long, value_delimiter = ',')]
    pub seed: Option<Vec<String>>,
    /// Square-pair episodes per seed (default 10).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Worker threads, one seed each (default: all cores; results do not depend on it).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Arguments of `celltwin experiment meka-recognition`.
#[derive(Debug, Args)]
pub struct MekaRecognitionArgs {
    /// World file (default: the embedded worlds/meka_conveyor.toml).
    pub world: Option<PathBuf>,
    /// Output directory for meka_recognition.json and the CSV files.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Evaluation seeds, comma-separated (default 54001,54002,54003; the first with --quick).
    #[arg(long, value_delimiter = ',')]
    pub seed: Option<Vec<u64>>,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long)]
    pub threads: Option<usize>,
    /// A small run (one seed, 3 frames per object and hand condition).
    #[arg(long)]
    pub quick: bool,
    /// Frames per object and hand condition per seed (default 40).
    #[arg(long)]
    pub frames: Option<usize>,
}

/// Arguments of `celltwin experiment bin-picking`.
#[derive(Debug, Args)]
pub struct BinPickingArgs {
    /// World file (default: the embedded worlds/bin_picking.toml).
    pub world: Option<PathBuf>,
    /// Output directory for bin_picking.json and the CSV files.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Evaluation seeds, comma-separated (default 54001,54002,54003; the first with --quick).
    #[arg(long, value_delimiter = ',')]
    pub seed: Option<Vec<u64>>,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long)]
    pub threads: Option<usize>,
    /// A small run (one seed, two plate captures, one heap of 5, each part once on a 12° plate,
    /// one episode of 3 parts).
    #[arg(long)]
    pub quick: bool,
    /// Picking episodes per heap size per seed (default 10 of 8 parts and 7 of 30).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Heap sizes of the picking episodes, comma-separated (default 8,30).
    #[arg(long, value_delimiter = ',')]
    pub heap_parts: Option<Vec<usize>>,
    /// Recognition heaps per seed (default 12).
    #[arg(long)]
    pub heaps: Option<usize>,
    /// Sizes of the recognition heaps, cycled, comma-separated (default 8,15,30).
    #[arg(long, value_delimiter = ',')]
    pub heap_sizes: Option<Vec<usize>>,
    /// Plate captures per distance and albedo (default 10).
    #[arg(long)]
    pub captures: Option<usize>,
    /// Tilts of the plate the parts lie on one at a time, degrees, comma-separated (default
    /// 0,6,12,18,24,30).
    #[arg(long, value_delimiter = ',')]
    pub plate_tilts: Option<Vec<f64>>,
    /// Placements of each part per plate tilt per seed (default 4).
    #[arg(long)]
    pub plate_placements: Option<usize>,
}

/// Arguments of `celltwin experiment kr16-recognition`.
#[derive(Debug, Args)]
pub struct Kr16RecognitionArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml).
    pub world: Option<PathBuf>,
    /// Output directory for kr16_recognition.json and the CSV files.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Seed (default: the world's own seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long)]
    pub threads: Option<usize>,
    /// A small run (1 day, 3 locations, one lighting per slope and scale) for a first look.
    #[arg(long)]
    pub quick: bool,
    /// Test days (default 3; 1 with --quick).
    #[arg(long)]
    pub days: Option<usize>,
    /// Locations (regions) tested (default 6; 3 with --quick).
    #[arg(long)]
    pub locations: Option<usize>,
    /// Table slopes, degrees, comma-separated (default 5,10,15,20,25).
    #[arg(long, value_delimiter = ',')]
    pub slopes: Option<Vec<f64>>,
    /// Camera approaches, percent closer (1 to 89), comma-separated (default 10,20,30,40).
    #[arg(long, value_delimiter = ',')]
    pub scales: Option<Vec<f64>>,
    /// Lightings per slope and scale row (default 3; 1 with --quick).
    #[arg(long)]
    pub robustness_lightings: Option<usize>,
    /// Binarise with Otsu's level (the paper's) instead of the level above the table.
    #[arg(long)]
    pub otsu: bool,
    /// The level above the table: median + SPREAD x (99th percentile - median) of the image.
    #[arg(long, conflicts_with = "otsu")]
    pub spread: Option<f64>,
    /// Keep the world's camera exposure instead of setting it from the calibration sphere.
    #[arg(long)]
    pub installed_exposure: bool,
    /// Redo the exposure and light calibrations from the sphere under each test lighting.
    #[arg(long)]
    pub recalibrate: bool,
    /// Baseline vigilance of the Fuzzy ARTMAP networks, 0..1 (default 0: categories as large
    /// as the map field allows).
    #[arg(long)]
    pub rho_a: Option<f32>,
    /// Networks per classifier, trained on shuffled orders and voting (default 5; 1 = the
    /// paper's single network).
    #[arg(long)]
    pub voters: Option<usize>,
    /// Segment by the grey level alone (the paper's), without the pixels that rise above the
    /// table in the disparity map.
    #[arg(long)]
    pub grey_only: bool,
    /// The calibration sphere's brightest grey the exposure is set for (default 200).
    #[arg(long, conflicts_with = "installed_exposure")]
    pub sphere_grey: Option<f64>,
}

/// Runs `celltwin experiment ...`.
pub fn run(args: &ExperimentArgs) -> Result<()> {
    match &args.which {
        Experiment::Kr16Recognition(a) => kr16_recognition(a),
        Experiment::BinPicking(a) => bin_picking(a),
        Experiment::MekaRecognition(a) => meka_recognition(a),
        Experiment::Kr16Calibration(a) => kr16_calibration(a),
    }
}

/// Writes `files` (name, what, text) into `out`; prints and returns what was written.
fn write_all(out: &std::path::Path, files: Vec<(&str, &'static str, String)>) -> Result<()> {
    for (name, what, text) in files {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
        crate::outln!("{:<12} {}", what, path.display());
    }
    Ok(())
}

fn bin_picking(args: &BinPickingArgs) -> Result<()> {
    use ct_episode::binpick::experiment::{BinExperimentConfig, EpisodeSet, run_experiment};
    let path = args
        .world
        .clone()
        .unwrap_or_else(|| PathBuf::from("worlds/bin_picking.toml"));
    let (spec, origin) = crate::input::load_world(Some(&path))?;
    let threads = crate::input::threads(args.threads)?;
    let mut config = if args.quick {
        BinExperimentConfig::quick()
    } else {
        BinExperimentConfig::paper()
    };
    if let Some(s) = &args.seed {
        config.seeds = s.clone();
    }
    if args.episodes.is_some() || args.heap_parts.is_some() {
        let sizes = args
            .heap_parts
            .clone()
            .unwrap_or_else(|| config.episodes.iter().map(|e| e.parts).collect());
        config.episodes = sizes
            .iter()
            .enumerate()
            .map(|(i, &parts)| EpisodeSet {
                parts,
                episodes: args
                    .episodes
                    .unwrap_or_else(|| config.episodes.get(i).map_or(1, |e| e.episodes)),
            })
            .collect();
    }
    if let Some(h) = args.heaps {
        config.heaps = h;
    }
    if let Some(h) = &args.heap_sizes {
        config.heap_sizes = h.clone();
    }
    if let Some(c) = args.captures {
        config.dfd.captures = c;
    }
    if let Some(t) = &args.plate_tilts {
        config.plate_tilts_deg = t.clone();
    }
    if let Some(p) = args.plate_placements {
        config.plate_placements = p;
    }
    let out = crate::input::output_dir(&args.out)?;
    let started = std::time::Instant::now();
    let report = run_experiment(&std::sync::Arc::new(spec), &config, threads, |what| {
        eprintln!(
            "celltwin: [{:>5.0} s] {what}",
            started.elapsed().as_secs_f64()
        );
    })
    .with_context(|| format!("{origin}: the bin-picking experiment failed"))?;
    crate::out!("{}", report.tables());
    crate::outln!();
    write_all(
        &out,
        vec![
            (
                "bin_picking.json",
                "report",
                serde_json::to_string_pretty(&report)? + "\n",
            ),
            ("bin_picking_dfd.csv", "DFD", report.dfd_csv()),
            ("bin_picking_parts.csv", "parts", report.parts_csv()),
            ("bin_picking_ax.csv", "fig. 6", report.ax_csv()),
            ("bin_picking_plate.csv", "plate", report.plate_csv()),
            (
                "bin_picking_episodes.csv",
                "episodes",
                report.episodes_csv(),
            ),
        ],
    )?;
    eprintln!(
        "celltwin: bin-picking experiment in {:.0} s on {threads} threads",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn meka_recognition(args: &MekaRecognitionArgs) -> Result<()> {
    use ct_episode::meka::experiment::{MekaRecognitionConfig, run_experiment};
    let path = args
        .world
        .clone()
        .unwrap_or_else(|| PathBuf::from("worlds/meka_conveyor.toml"));
    let (spec, origin) = crate::input::load_world(Some(&path))?;
    let threads = crate::input::threads(args.threads)?;
    let mut config = if args.quick {
        MekaRecognitionConfig::quick()
    } else {
        MekaRecognitionConfig::paper()
    };
    if let Some(s) = &args.seed {
        config.seeds = s.clone();
    }
    if let Some(f) = args.frames {
        config.frames = f;
    }
    let out = crate::input::output_dir(&args.out)?;
    let started = std::time::Instant::now();
    let report = run_experiment(&std::sync::Arc::new(spec), &config, threads, |what| {
        eprintln!(
            "celltwin: [{:>5.0} s] {what}",
            started.elapsed().as_secs_f64()
        );
    })
    .with_context(|| format!("{origin}: the Meka recognition experiment failed"))?;
    crate::out!("{}", report.tables());
    crate::outln!();
    write_all(
        &out,
        vec![
            (
                "meka_recognition.json",
                "report",
                serde_json::to_string_pretty(&report)? + "\n",
            ),
            ("meka_recognition_fig3.csv", "fig. 3", report.fig3_csv()),
            ("meka_recognition_frames.csv", "frames", report.frames_csv()),
        ],
    )?;
    eprintln!(
        "celltwin: Meka recognition experiment in {:.0} s on {threads} threads",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `3,5,9` or `70001-70024` (or both, comma-separated) into seeds.
fn parse_seeds(items: &[String]) -> Result<Vec<u64>> {
    let mut seeds = Vec::new();
    for item in items {
        let number = |s: &str| s.trim().parse::<u64>().with_context(|| format!("--seed {item:?}: not a seed (a whole number, or FIRST-LAST)"));
        match item.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (number(a)?, number(b)?);
                anyhow::ensure!(a <= b && b - a < 10_000, "--seed {item:?}: FIRST-LAST with FIRST <= LAST and fewer than 10000 seeds");
                seeds.extend(a..=b);
            }
            None => seeds.push(number(item)?),
        }
    }
    anyhow::ensure!(!seeds.is_empty(), "--seed: no seeds given");
    anyhow::ensure!(seeds.len() <= 10_000, "--seed: {} seeds; at most 10000", seeds.len());
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        anyhow::bail!("--seed: seed {} is given twice", w[0]);
    }
    Ok(seeds)
}

fn kr16_calibration(args: &Kr16CalibrationArgs) -> Result<()> {
    use ct_episode::kr16::calibration_study::{CalibrationStudyConfig, run_study};
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    let threads = crate::input::threads(args.threads)?;
    let settings = super::run::load_pipeline(args.pipeline.as_deref(), &spec, &origin)?;
    let pipeline = settings.kr16().with_context(|| format!("{origin}: the calibration study is the KR16 cell's"))?.clone();
    let name = settings.name.clone();
    let mut config = CalibrationStudyConfig::evaluation();
    if let Some(s) = &args.seed {
        config.seeds = parse_seeds(s)?;
    }
    if let Some(e) = args.episodes {
        anyhow::ensure!((1..=10_000).contains(&e), "--episodes {e}: between 1 and 10000");
        config.episodes = e;
    }
    let out = crate::input::output_dir(&args.out)?;
    eprintln!("celltwin: {origin}: preparing the KR16 cell at {} seeds and running {} episodes each, on {threads} threads", config.seeds.len(), config.episodes);
    let started = std::time::Instant::now();
    let study = run_study(&std::sync::Arc::new(spec), &pipeline, &name, &config, threads, |row| {
        eprintln!("celltwin: [{:>5.0} s] seed {} {}", started.elapsed().as_secs_f64(), row.seed, if row.refused.is_some() { "refused" } else { "done" });
    })
    .with_context(|| format!("{origin}: the KR16 calibration study failed"))?;
    crate::out!("{}", study.table());
    crate::outln!();
    write_all(
        &out,
        vec![
            ("kr16_calibration.json", "report", serde_json::to_string_pretty(&study)? + "\n"),
            ("kr16_calibration.csv", "per seed", study.csv()),
        ],
    )?;
    eprintln!("celltwin: KR16 calibration study in {:.0} s on {threads} threads", started.elapsed().as_secs_f64());
    Ok(())
}

fn kr16_recognition(args: &Kr16RecognitionArgs) -> Result<()> {
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    let seed = args.seed.unwrap_or(spec.seed);
    let threads = crate::input::threads(args.threads)?;
    let config = config_of(args, seed)?;
    let out = crate::input::output_dir(&args.out)?;
    eprintln!(
        "celltwin: {origin}: light calibration and training (3 views per workpiece), then the test views on {threads} threads"
    );
    let started = std::time::Instant::now();
    let progress = indicatif::ProgressBar::new(0);
    progress.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} test views, {elapsed} elapsed, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let report = run_experiment(&spec, &config, threads, |done, total| {
        progress.set_length(total as u64);
        progress.set_position(done as u64);
    })
    .with_context(|| format!("{origin}: the recognition experiment failed"))?;
    progress.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    crate::out!("{}", report.tables());
    let t = &report.training;
    crate::outln!(
        "\ntraining: {} of {} views gave a descriptor; light from the sphere {}; categories per feature set {:?}",
        t.samples,
        t.views,
        ct_types::human::point(&t.light_direction_in_camera, 3),
        t.categories
    );
    match t.sphere_grey_at_installed_exposure {
        Some(g) => crate::outln!(
            "camera exposure {:.1} (set up from the calibration sphere, which read {g:.0} at the world's exposure)",
            t.exposure
        ),
        None => crate::outln!("camera exposure {:.1} (the world's)", t.exposure),
    }
    for (path, text) in write_files(&out, &report)? {
        crate::outln!("{:<12} {}", text, path.display());
    }
    eprintln!(
        "celltwin: {} test views in {elapsed:.0} s",
        report.views.len()
    );
    Ok(())
}

/// The experiment's configuration from the arguments; `--scales` are percentages (1 to 89:
/// `0.3` would be 0.3 %, not 30 %, and 100 would put the camera on the table).
fn config_of(args: &Kr16RecognitionArgs, seed: u64) -> Result<ExperimentConfig> {
    if let Some(bad) = args.scales.iter().flatten().find(|p| !(1.0..90.0).contains(*p)) {
        anyhow::bail!("--scales {bad}: each is the percent the camera moves closer, 1 to 89 (e.g. 10,20,30,40), not a fraction");
    }
    let mut c = if args.quick {
        ExperimentConfig::quick(seed)
    } else {
        ExperimentConfig::paper(seed)
    };
    if let Some(d) = args.days {
        c.days = d;
    }
    if let Some(l) = args.locations {
        c.locations = l;
    }
    if let Some(s) = &args.slopes {
        c.slopes_deg = s.clone();
    }
    if let Some(s) = &args.scales {
        c.closer = s.iter().map(|p| p / 100.0).collect();
    }
    if let Some(r) = args.robustness_lightings {
        c.robustness_lightings = r;
    }
    if args.otsu {
        c.threshold = ThresholdRule::Otsu;
    }
    if let Some(spread) = args.spread {
        c.threshold = ThresholdRule::AboveBackground { spread };
    }
    if args.installed_exposure {
        c.sphere_grey = None;
    }
    if args.recalibrate {
        c.recalibrate_per_lighting = true;
    }
    if let Some(rho) = args.rho_a {
        c.artmap.rho_a_baseline = rho;
    }
    if let Some(v) = args.voters {
        c.voters = v;
    }
    if args.grey_only {
        c.support = None;
    }
    if let Some(g) = args.sphere_grey {
        c.sphere_grey = Some(g);
    }
    Ok(c)
}

/// Writes the report's JSON and CSV files into `out`; returns what was written.
fn write_files(
    out: &std::path::Path,
    report: &ExperimentReport,
) -> Result<Vec<(PathBuf, &'static str)>> {
    let files: [(&str, &'static str, String); 6] = [
        (
            "kr16_recognition.json",
            "report",
            serde_json::to_string_pretty(report)? + "\n",
        ),
        ("kr16_recognition_fig14.csv", "fig. 14", report.fig14_csv()),
        (
            "kr16_recognition_slope.csv",
            "table 4",
            ExperimentReport::table_csv("slope_deg", &report.full_vector_by_slope),
        ),
        (
            "kr16_recognition_scale.csv",
            "table 5",
            ExperimentReport::table_csv("closer_percent", &report.full_vector_by_scale),
        ),
        (
            "kr16_recognition_conditions.csv",
            "conditions",
            report.conditions_csv(),
        ),
        ("kr16_recognition_views.csv", "views", report.views_csv()),
    ];
    let mut written = Vec::new();
    for (name, what, text) in files {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
        written.push((path, what));
    }
    Ok(written)
}
