//! `celltwin bench`: the speed figures, measured in this process on the same scenes as the
//! peer scripts in `shared/peers/` (PyBullet, OpenCV, Open3D), so that anyone can run them
//! beside the peers in one sitting and quote ratios.
//!
//! - `physics`: the bin heap of `pybullet_bin.py` (0.6 × 0.4 m bin, 0.25 m walls of 5 cm,
//!   N = 5, 20, 50 parts dropped in layers from 0.30 m) stepped 3 simulated seconds at
//!   240 Hz: ms per step and × real time; the drop (world build) timed apart, as the peer's
//!   `build_ms`. One thread (Rapier's island solver is serial here).
//! - `render`: the 20-part bin of `pybullet_render.py` at 640 × 480 and 176 × 144 (colour,
//!   depth and labels, no shadows, as TinyRenderer), and the full noisy Bumblebee2 pair (both
//!   cameras, shadows, noise) at 640 × 480, on one thread.
//! - `tof`: a complete noisy SR4000 frame (176 × 144: amplitude, distance, confidence) of the
//!   same bin, on one thread and on every core.
//! - `stereo`: our block matcher on the peer pair of `opencv_stereo.py` (`--stereo-dir`, the
//!   folder its `--save-dir` writes: `left.png`, `right.png`, `disp_gt.png`), on one thread
//!   and on every core, with density and bad-2 against the pair's ground truth.
//! - `episode`: `--episodes` episodes of a cell (`--cell`, its embedded world at the world's
//!   seed; the cell prepared first, timed apart) on one thread, with the Rerun recording on
//!   (in memory, as `celltwin run` records) and off: wall seconds, × real time, where the time
//!   goes, recording bytes per episode.
//!
//! Each timed job runs `--repeat` times after one untimed warm-up run; the table and
//! `--json` give the median, the fastest and the slowest run. Wall-clock figures vary from
//! run to run on a shared VM (the peers' README measured ±20–50 %): compare with a peer in
//! the same sitting, as `farm-bench --vs` does.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use serde::Serialize;
use serde_json::{Value, json};

use crate::outln;

/// `celltwin bench` arguments.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// What to time (default: physics, render, tof, episode, and stereo when the peer pair is
    /// found).
    #[arg(value_enum)]
    pub what: Vec<Bench>,
    /// Timed runs of each job (after one warm-up run); the median is reported.
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    pub json: bool,
    /// The peer stereo pair: the folder `shared/peers/opencv_stereo.py --save-dir DIR` writes
    /// (default: `$CT_SHARED/peers/data/stereo`, else `../shared/peers/data/stereo`).
    #[arg(long, value_name = "DIR")]
    pub stereo_dir: Option<PathBuf>,
    /// `episode`: the cell whose embedded world runs.
    #[arg(long, value_enum, default_value_t = BenchCell::Kr16)]
    pub cell: BenchCell,
    /// `episode`: episodes per timed batch (recording on, and again off).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub episodes: u32,
}

/// A job `celltwin bench` times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Bench {
    /// The peer's bin heap in physics.
    Physics,
    /// The peer's rendering job, and the full stereo pair.
    Render,
    /// A noisy SR4000 frame.
    Tof,
    /// Block matching on the peer pair.
    Stereo,
    /// Whole episodes of a cell.
    Episode,
}

/// The cell of `celltwin bench episode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BenchCell {
    /// The KR16 stereo cell (`worlds/kr16_stereo.toml`).
    Kr16,
    /// The bin-picking cell (`worlds/bin_picking.toml`).
    Bin,
    /// The Meka conveyor cell (`worlds/meka_conveyor.toml`).
    Meka,
}

/// One measured figure: a job, the threads it ran on, its run times, and what it produced.
#[derive(Clone, Debug, Serialize)]
struct Figure {
    bench: &'static str,
    job: String,
    threads: usize,
    runs: usize,
    median_ms: f64,
    min_ms: f64,
    max_ms: f64,
    /// Per-job figures (ms per step, × real time, density, ...), sorted by name.
    #[serde(flatten)]
    extra: std::collections::BTreeMap<String, Value>,
}

/// The median of `values` (sorted in place; not empty).
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) }
}

/// Run times in ms, as a figure without extras.
fn figure(bench: &'static str, job: impl Into<String>, threads: usize, mut times_ms: Vec<f64>) -> Figure {
    let median_ms = median(&mut times_ms);
    let n = times_ms.len();
    Figure { bench, job: job.into(), threads, runs: n, median_ms, min_ms: times_ms[0], max_ms: times_ms[n - 1], extra: Default::default() }
}

impl Figure {
    fn with(mut self, key: &str, value: impl Into<Value>) -> Self {
        self.extra.insert(key.to_string(), value.into());
        self
    }
}

/// Times `job` `repeat` times after one warm-up run, in ms.
fn time_runs<T>(repeat: u32, mut job: impl FnMut(u32) -> Result<T>) -> Result<Vec<f64>> {
    job(0)?;
    (1..=repeat)
        .map(|k| {
            let t = Instant::now();
            std::hint::black_box(job(k)?);
            Ok(t.elapsed().as_secs_f64() * 1000.0)
        })
        .collect()
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start a thread pool for the benchmark")
}

/// Runs `celltwin bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    let stereo_dir = match &args.stereo_dir {
        Some(dir) => {
            check_stereo_dir(dir)?;
            Some(dir.clone())
        }
        None => default_stereo_dir(),
    };
    let what: Vec<Bench> = if args.what.is_empty() {
        let mut all = vec![Bench::Physics, Bench::Render, Bench::Tof, Bench::Episode];
        if stereo_dir.is_some() {
            all.insert(3, Bench::Stereo);
        }
        all
    } else {
        let mut w = args.what.clone();
        w.dedup();
        w
    };
    let mut figures = Vec::new();
    for bench in what {
        let found = match bench {
            Bench::Physics => physics(args.repeat)?,
            Bench::Render => render(args.repeat)?,
            Bench::Tof => tof(args.repeat)?,
            Bench::Stereo => {
                let Some(dir) = &stereo_dir else {
                    bail!("bench stereo: the peer pair is not found (looked in $CT_SHARED/peers/data/stereo and ../shared/peers/data/stereo); write it with `shared/peers/opencv_stereo.py --save-dir DIR` and pass --stereo-dir DIR");
                };
                stereo(args.repeat, dir)?
            }
            Bench::Episode => episode(args.cell, args.episodes as usize, args.repeat.min(3))?,
        };
        if !args.json {
            for f in &found {
                print_figure(f);
            }
        }
        figures.extend(found);
    }
    if args.json {
        let doc = json!({ "celltwin": env!("CARGO_PKG_VERSION"), "commit": env!("CELLTWIN_GIT_COMMIT"), "cores": crate::input::threads(None)?, "figures": figures });
        outln!("{}", serde_json::to_string_pretty(&doc).context("cannot write the figures as JSON")?);
    }
    Ok(())
}

fn print_figure(f: &Figure) {
    let extra: Vec<String> = f.extra.iter().map(|(k, v)| format!("{k} {}", if let Some(x) = v.as_f64() { ct_types::human::fixed(x, 3) } else { v.to_string() })).collect();
    outln!(
        "{:<8} {:<44} {} thread{}  median {} ms (min {}, max {}, {} runs)  {}",
        f.bench,
        f.job,
        f.threads,
        if f.threads == 1 { " " } else { "s" },
        ct_types::human::fixed(f.median_ms, 3),
        ct_types::human::fixed(f.min_ms, 3),
        ct_types::human::fixed(f.max_ms, 3),
        f.runs,
        extra.join(", ")
    );
}

/// The peer's heap world: N parts of the five peer shapes in a 0.6 × 0.4 × 0.25 m bin.
fn heap_world(n: usize) -> Result<Arc<ct_scene::WorldSpec>> {
    let text = format!(
        "[world]\nname = \"bench_heap\"\nphysics_hz = 240\nfloor = false\n\n[[bins]]\nname = \"bin\"\npose = {{ xyz = [0.0, 0.0, 0.0] }}\ninner_size_m = [0.6, 0.4, 0.25]\nwall_thickness_m = 0.05\nfriction = 0.5\n\n[heap]\nbin = \"bin\"\ncount = {n}\nkinds = [\"square_prism\", \"triangle_prism\", \"cross_prism\", \"star_prism\", \"cube\"]\ndrop_height_m = 0.30\nlayer_spacing_m = 0.08\nsettle_max_s = 3.0\n"
    );
    Ok(Arc::new(ct_scene::parse_world(&ct_scene::MemorySource::new(), Path::new("bench_heap.toml"), &text).context("the benchmark's heap world")?))
}

fn physics(repeat: u32) -> Result<Vec<Figure>> {
    const SIM_S: f64 = 3.0;
    let one = pool(1)?;
    let mut figures = Vec::new();
    for n in [5usize, 20, 50] {
        let spec = heap_world(n)?;
        let (mut build_ms, mut lost, mut parts, mut fastest) = (Vec::new(), 0usize, usize::MAX, 0.0f64);
        let times = one.install(|| {
            time_runs(repeat, |k| {
                let t = Instant::now();
                let mut w = ct_physics::SimWorld::build(spec.clone(), u64::from(k % 5)).context("the benchmark's heap world")?;
                build_ms.push(t.elapsed().as_secs_f64() * 1000.0);
                let t = Instant::now();
                w.step_for(SIM_S);
                let stepped = t.elapsed().as_secs_f64() * 1000.0;
                lost = lost.max(w.parts_through_geometry().len());
                let ids: Vec<_> = w.parts().iter().map(|p| p.0).collect();
                parts = parts.min(ids.len());
                fastest = ids.iter().filter_map(|&id| w.body_speed(id)).fold(fastest, |m, (v, _)| m.max(v));
                Ok(stepped)
            })
        })?;
        let steps = (SIM_S * 240.0).round();
        let f = figure("physics", format!("bin heap, {n} parts, 240 Hz, 3 s"), 1, times);
        let median_build = median(&mut build_ms);
        figures.push(
            f.clone()
                .with("ms_per_step", f.median_ms / steps)
                .with("realtime_factor", SIM_S * 1000.0 / f.median_ms)
                .with("build_ms", median_build)
                .with("parts", parts as u64)
                .with("max_speed_end_mps", fastest)
                .with("parts_lost_through_geometry_max", lost as u64),
        );
    }
    Ok(figures)
}

fn render(repeat: u32) -> Result<Vec<Figure>> {
    use ct_render::{Camera, RenderOptions, Renderer, fixtures};
    use ct_types::{CameraIntrinsics, SensorModel, StereoConfig};
    let snapshot = fixtures::bin_scene(20, 1);
    let pose = *snapshot.sensor_pose("top").context("the benchmark bin has no top camera")?;
    let one = pool(1)?;
    let mut figures = Vec::new();
    for (w, h) in [(640u32, 480u32), (176, 144)] {
        let k = CameraIntrinsics::ideal(w, h, 514.0 * f64::from(h) / 480.0);
        let camera = Camera::new("top", k, pose).context("the benchmark camera")?;
        let mut renderer = Renderer::with_options(RenderOptions::default().without_shadows().without_view_normals());
        let times = one.install(|| time_runs(repeat, |_| renderer.render_view(&snapshot, &camera).context("rendering the benchmark bin")))?;
        figures.push(figure("render", format!("bin, 20 parts, {w}x{h}, colour+depth+labels"), 1, times).with("pixels", u64::from(w * h)));
    }
    let stereo = fixtures::sensor("top", SensorModel::Stereo(StereoConfig::default()));
    let mut renderer = Renderer::new();
    let times = one.install(|| time_runs(repeat, |k| renderer.render_sensor(&snapshot, &stereo, 7, u64::from(k)).context("rendering the benchmark stereo pair")))?;
    figures.push(figure("render", "Bumblebee2 pair 640x480, shadows, noise", 1, times));
    Ok(figures)
}

fn tof(repeat: u32) -> Result<Vec<Figure>> {
    use ct_render::{Renderer, fixtures};
    use ct_types::{SensorModel, TofConfig};
    let snapshot = fixtures::bin_scene(20, 1);
    let sensor = fixtures::sensor("top", SensorModel::Tof(TofConfig::default()));
    let mut figures = Vec::new();
    for threads in thread_counts()? {
        let p = pool(threads)?;
        let mut renderer = Renderer::new();
        let times = p.install(|| time_runs(repeat.max(50), |k| renderer.render_sensor(&snapshot, &sensor, 7, u64::from(k)).context("rendering the benchmark ToF frame")))?;
        figures.push(figure("tof", "SR4000 frame 176x144, amplitude+distance+confidence, noisy", threads, times));
    }
    Ok(figures)
}

/// 1 and every core (just 1 on a one-core machine).
fn thread_counts() -> Result<Vec<usize>> {
    let n = crate::input::threads(None)?;
    Ok(if n > 1 { vec![1, n] } else { vec![1] })
}

fn default_stereo_dir() -> Option<PathBuf> {
    let mut candidates = Vec::new();
    if let Ok(s) = std::env::var("CT_SHARED") {
        candidates.push(PathBuf::from(s));
    }
    candidates.push(PathBuf::from("../shared"));
    candidates.into_iter().map(|c| c.join("peers/data/stereo")).find(|d| check_stereo_dir(d).is_ok())
}

fn check_stereo_dir(dir: &Path) -> Result<()> {
    for f in ["left.png", "right.png", "disp_gt.png"] {
        if !dir.join(f).is_file() {
            bail!("{}: no {f} (the folder `shared/peers/opencv_stereo.py --save-dir DIR` writes)", dir.display());
        }
    }
    Ok(())
}

/// A uint16 PNG of disparity × 256, `NaN` where 0 (the peer's format).
fn load_disparity(path: &Path) -> Result<ct_types::Image<f32>> {
    let img = image::open(path).with_context(|| format!("{}: cannot read the disparity image", path.display()))?.into_luma16();
    let (w, h) = img.dimensions();
    let data = img.into_raw().into_iter().map(|v| if v == 0 { f32::NAN } else { f32::from(v) / 256.0 }).collect();
    ct_types::Image::from_vec(w as usize, h as usize, data).with_context(|| format!("{}: bad image size", path.display()))
}

fn stereo(repeat: u32, dir: &Path) -> Result<Vec<Figure>> {
    use ct_vision::stereo::{StereoMatchConfig, block_match, score};
    let grey = crate::cmd::vision::load::grey_png;
    let (left, right, truth) = (grey(&dir.join("left.png"))?, grey(&dir.join("right.png"))?, load_disparity(&dir.join("disp_gt.png"))?);
    let config = StereoMatchConfig::peer_default();
    let map = block_match(&left, &right, &config).with_context(|| format!("{}: block matching the peer pair", dir.display()))?;
    let s = score(&map, &truth).with_context(|| format!("{}: scoring against disp_gt.png", dir.display()))?;
    let mut figures = Vec::new();
    for threads in thread_counts()? {
        let p = pool(threads)?;
        let cfg = StereoMatchConfig { parallel: threads > 1, ..config.clone() };
        let times = p.install(|| time_runs(repeat.max(11), |_| block_match(&left, &right, &cfg).context("block matching")))?;
        figures.push(
            figure("stereo", format!("block match {}x{}, 64 disparities, 5x5", left.width(), left.height()), threads, times)
                .with("density", s.density)
                .with("bad1", s.bad1)
                .with("bad2", s.bad2)
                .with("mae_px", s.mae_px),
        );
    }
    Ok(figures)
}

fn episode(cell_kind: BenchCell, episodes: usize, repeat: u32) -> Result<Vec<Figure>> {
    let (file, name) = match cell_kind {
        BenchCell::Kr16 => ("worlds/kr16_stereo.toml", "kr16"),
        BenchCell::Bin => ("worlds/bin_picking.toml", "bin"),
        BenchCell::Meka => ("worlds/meka_conveyor.toml", "meka"),
    };
    let (spec, _) = crate::input::load_world(Some(Path::new(file)))?;
    let seed = spec.seed;
    let t = Instant::now();
    let cell = ct_episode::prepare(Arc::new(spec), seed, &ct_episode::CellOptions::default(), None).with_context(|| format!("{file}: preparing the cell"))?;
    let prepare_ms = t.elapsed().as_secs_f64() * 1000.0;
    let one = pool(1)?;
    let mut figures = Vec::new();
    for record in [true, false] {
        let (mut sim_s, mut bytes, mut profile) = (0.0, 0usize, ct_episode::WallProfile::default());
        let times = one.install(|| {
            time_runs(repeat, |k| {
                let (mut sim, mut size, mut prof) = (0.0, 0usize, ct_episode::WallProfile::default());
                for i in 0..episodes {
                    let r = if record {
                        let recorder = ct_recorder::Recorder::in_memory("celltwin", &format!("bench_{i}")).context("starting the in-memory recording")?;
                        let mut observer = ct_recorder::EpisodeRecorder::new(recorder);
                        let r = cell.run_episode(i, seed, &mut observer);
                        let (storage, _) = observer.finish().context("finishing the recording")?;
                        if let Some(s) = storage {
                            size += ct_recorder::rrd_bytes(&[s]).context("encoding the recording")?.len();
                        }
                        r
                    } else {
                        cell.run_episode(i, seed, &mut ct_episode::NoObserver)
                    };
                    sim += r.sim_time_s;
                    prof = prof.add(&r.wall_profile);
                }
                if k == 1 {
                    (sim_s, bytes, profile) = (sim, size, prof);
                }
                Ok(())
            })
        })?;
        let f = figure("episode", format!("{name}: {episodes} episode(s), recording {}", if record { "on" } else { "off" }), 1, times);
        let total: f64 = profile.stages().iter().map(|(_, s)| s).sum();
        let mut f = f.clone().with("sim_s", sim_s).with("realtime_factor", sim_s * 1000.0 / f.median_ms).with("prepare_ms", prepare_ms);
        for (stage, s) in profile.stages() {
            f = f.with(&format!("share_{stage}"), if total > 0.0 { s / total } else { 0.0 });
        }
        if record {
            f = f.with("recording_bytes_per_episode", (bytes / episodes) as u64);
        }
        figures.push(f);
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_of_an_even_count_is_the_mean_of_the_middle_two() {
        let f = figure("x", "y", 1, vec![4.0, 1.0, 3.0, 2.0]);
        assert_eq!((f.median_ms, f.min_ms, f.max_ms, f.runs), (2.5, 1.0, 4.0, 4));
        assert_eq!(figure("x", "y", 1, vec![5.0, 1.0, 3.0]).median_ms, 3.0);
    }

    #[test]
    fn a_stereo_folder_without_its_files_is_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("ct-bench-stereo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        std::fs::write(dir.join("left.png"), b"x").expect("write");
        let e = check_stereo_dir(&dir).expect_err("no right.png").to_string();
        assert!(e.contains("right.png") && e.contains(&dir.display().to_string()), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_heap_world_is_the_peers() {
        let w = heap_world(20).expect("world");
        assert!((w.physics.timestep_s - 1.0 / 240.0).abs() < 1e-12);
        assert_eq!(w.heap.as_ref().map(|h| h.count), Some(20));
    }
}
