//! The prepared-cell cache of `celltwin run`, on the real binary: for each cell a run with a
//! cold cache (it prepares the cell and writes the entry) and a run from the cache (it
//! prepares nothing) give the same `episodes.jsonl` and `summary.json` apart from the
//! wall-clock fields, and the same recording; an entry cut short is refused with a warning and
//! rebuilt, and the run's results are unchanged; `--no-cache` neither reads nor writes it.
//! The same equality, episode digest by digest (images, physics states, drawings: what a
//! recording is made of), is checked in process by `tests/scenarios/golden.rs`. Every run here uses its own
//! `--cache-dir` in the temporary directory, never the user's cache.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{s, scratch_dir, without_wall};

/// Runs `celltwin run` with `args`, the cache in `cache`; returns stderr.
fn run(args: &[&str], cache: &Path, out: &Path) -> String {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_celltwin"));
    cmd.arg("run").args(args).args(["--threads", "1", "--cache-dir", s(cache), "--out", s(out)]);
    for var in ["CELLTWIN_NO_CACHE", "JOB_COMPLETION_INDEX", "SLURM_ARRAY_TASK_ID"] {
        cmd.env_remove(var);
    }
    let o = cmd.output().expect("celltwin runs");
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "celltwin run {args:?}: {stderr}");
    stderr
}

/// The two batches' files agree, wall-clock fields aside.
fn same_batch(a: &Path, b: &Path, what: &str) {
    for file in ["episodes.jsonl", "summary.json"] {
        assert_eq!(without_wall(&a.join(file)), without_wall(&b.join(file)), "{what}: {file} differs between {} and {}", a.display(), b.display());
    }
}

/// `celltwin inspect --entities` of a recording, without its first line (the file's name)
/// and the chunk counts (how the Rerun SDK batches rows into chunks depends on wall time).
fn listing(rrd: &Path) -> String {
    let o = common::celltwin(&["inspect", s(rrd), "--entities"]);
    assert!(o.status.success(), "inspect {}: {}", rrd.display(), String::from_utf8_lossy(&o.stderr));
    // An entity line is `path: N chunk(s), M row(s), components` (components in chunk order).
    let without_chunks = |l: &str| match (l.find(": "), l.find(" chunk(s), "), l.find(" row(s), ")) {
        (Some(a), Some(b), Some(c)) if a < b && b < c => {
            let mut components: Vec<&str> = l[c + " row(s), ".len()..].split(", ").collect();
            components.sort_unstable();
            format!("{}{} row(s), {}", &l[..a + 2], &l[b + " chunk(s), ".len()..c], components.join(", "))
        }
        _ => l.to_string(),
    };
    String::from_utf8_lossy(&o.stdout).lines().skip(1).map(without_chunks).collect::<Vec<_>>().join("\n")
}

/// The cache's entries.
fn entries(cache: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(cache).map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect()).unwrap_or_default();
    v.sort();
    v
}

/// A cold run, then a run from the cache: same results; the second says it used the entry.
fn cold_then_cached(name: &str, args: &[&str]) -> (PathBuf, PathBuf) {
    let dir = scratch_dir("cache", name);
    let cache = dir.join("cache");
    let cold = run(args, &cache, &dir.join("cold"));
    assert!(cold.contains("celltwin: prepared cell written to cache "), "{name}, cold: {cold}");
    assert!(!cold.contains("from cache"), "{name}, cold: {cold}");
    let files = entries(&cache);
    assert_eq!(files.len(), 1, "{name}: one entry, no temporary: {files:?}");
    let cached = run(args, &cache, &dir.join("cached"));
    assert!(cached.contains(&format!("celltwin: prepared cell from cache {} (key ", files[0].display())), "{name}, cached: {cached}");
    assert!(!cached.contains("written to cache"), "{name}, cached: {cached}");
    same_batch(&dir.join("cold"), &dir.join("cached"), name);
    (dir, files[0].clone())
}

#[test]
fn kr16_from_the_cache_runs_the_batch_a_cold_cache_runs_and_an_entry_cut_short_is_rebuilt() {
    let args = ["worlds/kr16_stereo.toml", "--episodes", "1"];
    let (dir, entry) = cold_then_cached("kr16", &args);
    // Recorded: the same entities and rows (the KR16 batch records by default).
    let listing = |out: &str| listing(&dir.join(out).join("kr16_stereo.rrd"));
    assert_eq!(listing("cold"), listing("cached"), "the recordings differ");

    // An entry cut short (a disk that filled up, a copy interrupted) is refused, rebuilt, and
    // the results stay the same (the reasons an entry is refused: the unit tests of
    // `cell_cache`).
    let good = std::fs::read(&entry).expect("reads the entry");
    std::fs::write(&entry, &good[..good.len() / 2]).expect("spoils the entry");
    let out = dir.join("rebuilt");
    let stderr = run(&args, &dir.join("cache"), &out);
    assert!(stderr.contains(&format!("celltwin: warning: cache entry {}: ", entry.display())) && stderr.contains("ignored, preparing the cell anew"), "{stderr}");
    assert!(stderr.contains("prepared cell written to cache"), "{stderr}");
    assert_eq!(std::fs::read(&entry).expect("reads the entry"), good, "the rebuilt entry is the first one");
    same_batch(&dir.join("cold"), &out, "rebuilt");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bin_picking_from_the_cache_runs_the_batch_a_cold_cache_runs() {
    let (dir, _) = cold_then_cached("bin", &["worlds/bin_picking.toml", "--episodes", "1", "--heap-parts", "2", "--no-record"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn meka_from_the_cache_runs_the_batch_a_cold_cache_runs_and_no_cache_leaves_it_alone() {
    let args = ["worlds/meka_conveyor.toml", "--episodes", "1", "--duration", "3", "--no-record"];
    let (dir, entry) = cold_then_cached("meka", &args);
    // --no-cache neither reads nor writes it.
    std::fs::remove_file(&entry).expect("removes the entry");
    let o = Command::new(env!("CARGO_BIN_EXE_celltwin")).arg("run").args(args).args(["--no-cache", "--out", s(&dir.join("uncached"))]).env_remove("CELLTWIN_NO_CACHE").output().expect("celltwin runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !stderr.contains("cache"), "{stderr}");
    assert!(entries(&dir.join("cache")).is_empty());
    same_batch(&dir.join("cold"), &dir.join("uncached"), "--no-cache");
    let _ = std::fs::remove_dir_all(&dir);
}
