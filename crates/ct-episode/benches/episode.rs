//! Episode benchmark: wall time per KR16 episode, episodes per second on 1 and 2 threads, the
//! factor over real time, and where the wall time goes (the per-stage profile every episode
//! record carries).
//!
//! The cell is prepared once (light and hand–eye calibration, ARTMAP training; timed apart),
//! then the same seeded batch runs on one thread and on two. Episodes last seconds, so this is
//! a plain timed batch rather than a statistical sampler.
//!
//! Run: `cargo bench -p ct-episode --bench episode` (set `CT_BENCH_EPISODES`, default 12; and
//! `CT_BENCH_PARTS=all8` for the eight-workpiece layout). `CT_BENCH_CELL=meka` runs Meka
//! tracking episodes instead (`CT_BENCH_DURATION` simulated seconds each, default 30; batch
//! seed `CT_BENCH_SEED`, default 54001, an evaluation seed), with the same table.

use std::sync::Arc;
use std::time::Instant;

use ct_episode::kr16::{Kr16Cell, Kr16EpisodeConfig, run_episode};
use ct_episode::meka::{MekaCell, MekaEpisodeConfig};
use ct_episode::{EpisodeRecord, NoObserver, PartSet, WallProfile, run_batch};

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn main() {
    if std::env::var("CT_BENCH_CELL").as_deref() == Ok("meka") {
        return meka();
    }
    let episodes: usize = std::env::var("CT_BENCH_EPISODES").ok().and_then(|v| v.parse().ok()).unwrap_or(12);
    let parts = match std::env::var("CT_BENCH_PARTS").as_deref() {
        Ok("all8") => PartSet::AllEight,
        _ => PartSet::SquarePair,
    };
    let source = ct_scene::embedded::source();
    let world = ct_scene::load_world(&source, "worlds/kr16_stereo.toml".as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let t = Instant::now();
    let cell = Kr16Cell::prepare(Arc::new(world), 16).unwrap_or_else(|e| panic!("{e}"));
    println!("kr16_stereo, {parts:?}: cell prepared in {:.2} s (calibrations + training)", t.elapsed().as_secs_f64());
    let config = Kr16EpisodeConfig { parts, target: None };
    table(episodes, |k| run_episode(&cell, &config, k, 2024, &mut NoObserver));
}

/// Runs the batch on one thread and on two, and prints the table and the per-stage profile.
fn table(episodes: usize, run: impl Fn(usize) -> EpisodeRecord + Sync) {
    println!("{:>7} {:>9} {:>10} {:>12} {:>11} {:>10} {:>9}", "threads", "episodes", "batch s", "episodes/s", "wall/ep s", "sim/ep s", "× real");
    let mut serial: Option<Vec<EpisodeRecord>> = None;
    for threads in [1usize, 2] {
        let t = Instant::now();
        let records = run_batch(episodes, threads, &run, |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
        let batch_s = t.elapsed().as_secs_f64();
        let n = records.len() as f64;
        let wall: f64 = records.iter().map(|r| r.wall_time_s).sum::<f64>() / n;
        let sim: f64 = records.iter().map(|r| r.sim_time_s).sum::<f64>() / n;
        let successes = records.iter().filter(|r| r.success).count();
        println!("{threads:>7} {episodes:>9} {batch_s:>10.2} {:>12.2} {wall:>11.3} {sim:>10.2} {:>9.1}   ({successes}/{episodes} succeeded)", n / batch_s, sim / wall);
        let profile = records.iter().fold(WallProfile::default(), |acc, r| acc.add(&r.wall_profile));
        let total: f64 = records.iter().map(|r| r.wall_time_s).sum();
        let stages: Vec<String> = profile.stages().iter().map(|(name, s)| format!("{name} {:.1} ms ({:.0} %)", 1000.0 * s / n, 100.0 * s / total)).collect();
        println!("        per episode: {}", stages.join(", "));
        match &serial {
            None => serial = Some(records),
            Some(first) => {
                let same = first.iter().zip(&records).all(|(a, b)| a.deterministic() == b.deterministic());
                println!("        results identical to the 1-thread batch: {same}");
            }
        }
    }
}

/// Meka tracking episodes of the default pipeline (MPC).
fn meka() {
    let episodes: usize = env("CT_BENCH_EPISODES", 4);
    let duration: f64 = env("CT_BENCH_DURATION", 30.0);
    let seed: u64 = env("CT_BENCH_SEED", 54001);
    let source = ct_scene::embedded::source();
    let world = ct_scene::load_world(&source, "worlds/meka_conveyor.toml".as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let t = Instant::now();
    let cell = MekaCell::prepare(Arc::new(world), seed).unwrap_or_else(|e| panic!("{e}"));
    println!("meka_conveyor, {duration} s episodes, seed {seed}: cell prepared in {:.2} s (calibration + training)", t.elapsed().as_secs_f64());
    let config = MekaEpisodeConfig { duration_s: duration, ..MekaEpisodeConfig::default() };
    table(episodes, |k| ct_episode::meka::run_episode(&cell, &config, k, seed, &mut NoObserver));
}
