//! Resuming an interrupted batch (`celltwin run ... --resume DIR`).
//!
//! Every `celltwin run` writes `run.json` into its output directory (the batch's, or the
//! shard's) before the first episode: the batch's identity (world files, pipeline, seed,
//! episodes, shards, the options that change episodes, the build), the shard and the
//! recording choice. Rows are appended to `episodes.jsonl` as episodes end, and when the batch
//! records to a file each episode's recording is first written, atomically, to
//! `<rrd>.parts/episode-KKKKKK.rrd`, so a row implies its recording exists.
//!
//! `--resume DIR` refuses options other than those `run.json` holds, keeps the rows that
//! finished (a torn last line, cut by a kill mid-write, is dropped and its episode runs
//! again), runs only the missing episodes, and ends with the files an uninterrupted run
//! writes: `episodes.jsonl` in episode order, `summary.json`, and the recording joined from
//! the parts in episode order. Only the wall-clock fields differ.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ct_episode::{EpisodeRecord, episode_seed};
use serde::{Deserialize, Serialize};

use crate::batch_files::EPISODES_FILE;
use crate::shard::BatchIdentity;

/// The manifest of a started batch.
pub const RUN_FILE: &str = "run.json";
/// Its format tag.
pub const FORMAT: &str = "celltwin-run/1";

/// `run.json`: what a batch (or shard) was started with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunManifest {
    /// [`FORMAT`].
    pub format: String,
    /// The batch (for an unsharded batch, `shards` is 1).
    pub batch: BatchIdentity,
    /// The shard's index, for a shard.
    pub shard_index: Option<usize>,
    /// Where episodes are recorded: `off`, `file <path>` or `live <url>`.
    pub recording: String,
    /// The command line it was started with, for messages.
    pub command: Vec<String>,
}

impl RunManifest {
    /// The fields in which `other` (this run's) differs from `self` (the stored one).
    fn differences(&self, other: &RunManifest) -> Vec<String> {
        let mut out = self.batch.differences(&other.batch);
        if self.shard_index != other.shard_index {
            out.push(format!("shard index {:?} vs {:?}", self.shard_index, other.shard_index));
        }
        if self.recording != other.recording {
            out.push(format!("recording {:?} vs {:?}", self.recording, other.recording));
        }
        out
    }
}

/// Writes `dir/run.json`, atomically (before the first episode of a fresh run).
pub fn write_manifest(dir: &Path, manifest: &RunManifest) -> Result<()> {
    crate::batch_files::write_atomic(&dir.join(RUN_FILE), (serde_json::to_string_pretty(manifest)? + "\n").as_bytes())
}

/// Reads `dir/run.json` and checks it against `ours`, the manifest this run would write.
pub fn check_manifest(dir: &Path, ours: &RunManifest) -> Result<()> {
    let path = dir.join(RUN_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            bail!("--resume {}: no {RUN_FILE} there, so no batch was started in it by this celltwin (give the --out of the interrupted run; a shard's is that --out with the same --shard)", dir.display())
        }
        Err(e) => return Err(e).with_context(|| format!("{}: cannot read", path.display())),
    };
    let stored: RunManifest = serde_json::from_str(&text).with_context(|| format!("{}: not a run manifest", path.display()))?;
    if stored.format != FORMAT {
        bail!("{}: format {:?}, this celltwin reads {FORMAT:?}", path.display(), stored.format);
    }
    let differences = stored.differences(ours);
    if !differences.is_empty() {
        bail!(
            "--resume {}: the batch was started with other options or another build ({}; stored first, this run second); resume it with the options it was started with: {}",
            dir.display(),
            differences.join(", "),
            stored.command.join(" ")
        );
    }
    Ok(())
}

/// The finished episodes of an interrupted batch.
#[derive(Debug, Default)]
pub struct Finished {
    /// Their records, in the order they were written.
    pub records: Vec<EpisodeRecord>,
    /// Their lines, as written (without the newline).
    pub lines: Vec<String>,
    /// Whether a torn last line was dropped.
    pub dropped_torn_line: bool,
}

impl Finished {
    /// The episodes that finished.
    pub fn episodes(&self) -> BTreeSet<usize> {
        self.records.iter().map(|r| r.episode).collect()
    }
}

/// Reads `dir/episodes.jsonl` of a batch of `batch` running `indices`: every complete row must
/// be one of those episodes, once, with the batch's world, pipeline and episode seed. The last
/// line may be torn (no newline, or not a record): it is dropped. A missing file is an empty
/// batch.
pub fn read_finished(dir: &Path, batch: &BatchIdentity, indices: &[usize]) -> Result<Finished> {
    let path = dir.join(EPISODES_FILE);
    let text = match std::fs::read(&path) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Finished::default()),
        Err(e) => return Err(e).with_context(|| format!("{}: cannot read", path.display())),
    };
    let planned: BTreeSet<usize> = indices.iter().copied().collect();
    let mut out = Finished::default();
    let pieces: Vec<&str> = text.split_inclusive('\n').collect();
    for (n, piece) in pieces.iter().enumerate() {
        let last = n + 1 == pieces.len();
        let at = || format!("{}:{}", path.display(), n + 1);
        let line = piece.strip_suffix('\n');
        let parsed = line.map(serde_json::from_str::<EpisodeRecord>);
        let r = match (line, parsed) {
            (Some(line), Some(Ok(r))) => {
                if serde_json::to_string(&r)? != line {
                    bail!("{}: the row does not serialise back to itself (written by another build?)", at());
                }
                r
            }
            // Cut by a kill mid-write: only the last line can be.
            _ if last => {
                out.dropped_torn_line = true;
                break;
            }
            (_, Some(Err(e))) => return Err(e).with_context(|| format!("{}: not an episode record", at())),
            _ => bail!("{}: not an episode record", at()),
        };
        let k = r.episode;
        if !planned.contains(&k) {
            bail!("{}: episode {k} is not one this batch runs ({} episodes{})", at(), batch.episodes, if batch.shards > 1 { format!(", shard of {}", batch.shards) } else { String::new() });
        }
        if out.records.iter().any(|x| x.episode == k) {
            bail!("{}: episode {k} a second time", at());
        }
        if r.world != batch.world || r.pipeline != batch.pipeline || r.seed != episode_seed(batch.seed, k) {
            bail!("{}: episode {k} of world {:?}, pipeline {:?}, seed {}; the batch is world {:?}, pipeline {:?}, whose episode {k} has seed {}", at(), r.world, r.pipeline, r.seed, batch.world, batch.pipeline, episode_seed(batch.seed, k));
        }
        out.lines.push(line.unwrap_or_default().to_string());
        out.records.push(r);
    }
    Ok(out)
}

/// The directory of a recording's per-episode parts: `<rrd>.parts/`.
pub fn parts_dir(rrd: &Path) -> PathBuf {
    let mut name = rrd.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".parts");
    rrd.with_file_name(name)
}

/// The part of episode `k` in `parts`.
pub fn part_path(parts: &Path, k: usize) -> PathBuf {
    parts.join(format!("episode-{k:06}.rrd"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build_id::BuildId;
    use crate::shard::RunOptions;
    use ct_episode::{CellKind, EpisodeDetail, PickDetail};

    fn batch() -> BatchIdentity {
        BatchIdentity {
            world: "w".into(),
            world_blake3: "b".into(),
            pipeline: "default".into(),
            pipeline_blake3: "p".into(),
            seed: 5,
            episodes: 4,
            shards: 1,
            options: RunOptions::default(),
            build: BuildId { version: "0".into(), commit: "c".into(), binary_blake3: "x".into() },
        }
    }

    fn row(k: usize) -> String {
        let mut r = EpisodeRecord::new(k, episode_seed(5, k), "w", CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail::default()));
        r.pipeline = "default".into();
        serde_json::to_string(&r).expect("serialises")
    }

    fn dir_with(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("celltwin-resume-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        std::fs::write(dir.join(EPISODES_FILE), text).expect("writes");
        dir
    }

    #[test]
    fn finished_rows_are_kept_and_a_torn_last_line_is_dropped() {
        let (a, b, c) = (row(2), row(0), row(3));
        let torn = &c[..c.len() / 2];
        let dir = dir_with("torn", &format!("{a}\n{b}\n{torn}"));
        let f = read_finished(&dir, &batch(), &[0, 1, 2, 3]).expect("reads");
        assert_eq!(f.episodes(), BTreeSet::from([0, 2]));
        assert_eq!(f.lines, [a.clone(), b.clone()]);
        assert!(f.dropped_torn_line);
        // A complete last row without its newline is torn too: the kill may have come between.
        let _ = std::fs::remove_dir_all(&dir);
        let dir = dir_with("nonewline", &format!("{a}\n{c}"));
        let f = read_finished(&dir, &batch(), &[0, 1, 2, 3]).expect("reads");
        assert_eq!(f.episodes(), BTreeSet::from([2]));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn rows_that_are_not_this_batchs_are_refused_naming_the_line() {
        let err = |text: String, indices: &[usize]| format!("{:#}", read_finished(&dir_with("bad", &text), &batch(), indices).expect_err("refused"));
        assert!(err(format!("{}\nnot json\n{}\n", row(0), row(1)), &[0, 1, 2]).contains("episodes.jsonl:2: not an episode record"));
        assert!(err(format!("{}\n{}\n", row(1), row(1)), &[0, 1, 2]).contains(":2: episode 1 a second time"));
        assert!(err(format!("{}\n", row(3)), &[0, 2]).contains(":1: episode 3 is not one this batch runs"));
        let mut other = batch();
        other.seed = 6;
        let e = format!("{:#}", read_finished(&dir_with("seed", &format!("{}\n", row(0))), &other, &[0]).expect_err("refused"));
        assert!(e.contains("whose episode 0 has seed"), "{e}");
        for name in ["bad", "seed"] {
            let _ = std::fs::remove_dir_all(std::env::temp_dir().join(format!("celltwin-resume-{name}-{}", std::process::id())));
        }
    }

    #[test]
    fn a_manifest_with_other_options_is_refused_naming_them() {
        let dir = std::env::temp_dir().join(format!("celltwin-resume-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let stored = RunManifest { format: FORMAT.into(), batch: batch(), shard_index: None, recording: "off".into(), command: vec!["celltwin".into(), "run".into(), "--episodes".into(), "4".into()] };
        let e = format!("{:#}", check_manifest(&dir, &stored).expect_err("no run.json"));
        assert!(e.contains("no run.json there"), "{e}");
        write_manifest(&dir, &stored).expect("writes");
        check_manifest(&dir, &stored).expect("the same options resume");
        let mut ours = stored.clone();
        ours.batch.episodes = 5;
        ours.batch.options.heap_parts = Some(3);
        let e = format!("{:#}", check_manifest(&dir, &ours).expect_err("other options"));
        assert!(e.contains("episodes 4 vs 5") && e.contains("options.heap_parts null vs 3") && e.contains("celltwin run --episodes 4"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn parts_sit_beside_the_recording() {
        assert_eq!(parts_dir(Path::new("out/w.rrd")), Path::new("out/w.rrd.parts"));
        assert_eq!(part_path(Path::new("p"), 7), Path::new("p/episode-000007.rrd"));
    }
}
