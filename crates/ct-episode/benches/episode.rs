//! Episode benchmark: wall time per KR16 episode, episodes per second on 1 and 2 threads, the
//! factor over real time, and where the wall time goes (the per-stage profile every episode
//! record carries).
//!
//! The cell is prepared once (light and hand–eye calibration, ARTMAP training; timed apart),
//! then the same seeded batch runs on one thread and on two. Episodes last seconds, so this is
//! a plain timed batch rather than a statistical sampler.
//!
//! Run: `cargo bench -p ct-episode --bench episode` (set `CT_BENCH_EPISODES`, default 12; and
//! `CT_BENCH_PARTS=all8` for the eight-workpiece layout).

use std::sync::Arc;
use std::time::Instant;

use ct_episode::kr16::{Kr16Cell, Kr16EpisodeConfig, run_episode};
use ct_episode::{EpisodeRecord, NoObserver, PartSet, WallProfile, run_batch};

fn main() {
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
    println!("{:>7} {:>9} {:>10} {:>12} {:>11} {:>10} {:>9}", "threads", "episodes", "batch s", "episodes/s", "wall/ep s", "sim/ep s", "× real");
    let mut serial: Option<Vec<EpisodeRecord>> = None;
    for threads in [1usize, 2] {
        let t = Instant::now();
        let records = run_batch(episodes, threads, |k| run_episode(&cell, &config, k, 2024, &mut NoObserver), |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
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
