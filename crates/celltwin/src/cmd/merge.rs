//! `celltwin merge DIR...`: the shards of a batch (`celltwin run --shard I/N`, or a job array)
//! joined into exactly the files of the unsharded run — `episodes.jsonl`, `summary.json` and
//! the recording — written by the same code as `celltwin run` writes them.
//!
//! It refuses shards that are not of one batch (world files, pipeline, seed, episodes, shard
//! count, options or build differ; the build must also be this binary's, whose summary code
//! writes the result), an incomplete or overlapping set of shards, and rows that do not match
//! their manifest.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use ct_episode::{EpisodeRecord, Shard, episode_seed};

use crate::batch_files::{self, EPISODES_FILE};
use crate::build_id::BuildId;
use crate::shard::{MANIFEST_FILE, ShardManifest};

/// Arguments of `celltwin merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard directories (shard-IIII-of-NNNN), or directories holding them (the --out of the
    /// sharded runs).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where to write episodes.jsonl, summary.json and the recording (default: the directory
    /// holding the shards, when one such directory is given).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// A shard found on disk.
struct ShardDir {
    dir: PathBuf,
    manifest: ShardManifest,
}

/// Runs `celltwin merge`.
pub fn run(args: &MergeArgs) -> Result<()> {
    let (dirs, default_out) = find_shard_dirs(&args.dirs)?;
    let out = match (&args.out, default_out) {
        (Some(out), _) => out.clone(),
        (None, Some(parent)) => parent,
        (None, None) => bail!("--out DIR is needed when shard directories are given one by one (or give the one directory that holds them)"),
    };
    let shards = read_shards(&dirs)?;
    let first = &shards[0];
    let batch = &first.manifest.batch;
    let own = BuildId::current()?;
    if own != batch.build {
        bail!("the shards were run by {}, this is {}: merge with the binary that ran them (the summary is that build's)", batch.build, own);
    }
    let mut records: Vec<EpisodeRecord> = Vec::new();
    for s in &shards {
        records.extend(read_rows(s)?);
    }
    records.sort_by_key(|r| r.episode);
    // Every shard held exactly its episodes, so this is 0..episodes once each; checked anyway.
    if records.len() != batch.episodes || records.iter().enumerate().any(|(k, r)| r.episode != k) {
        bail!("the shards hold {} rows, not episodes 0 to {} once each", records.len(), batch.episodes.saturating_sub(1));
    }
    let out = crate::input::output_dir(&out)?;
    let files = batch_files::write_batch(&out, &batch.world, batch.seed, &records)?;
    let recording = merge_recordings(&shards, &out)?;
    crate::out!("{}", files.summary.table());
    crate::outln!("merged       {} shard(s) of {} ({})", shards.len(), batch.world, batch.build);
    crate::outln!("episodes     {}", files.episodes.display());
    crate::outln!("summary      {}", files.summary_path.display());
    if let Some(path) = recording {
        crate::outln!("recording    {} (open with: rerun {})", path.display(), path.display());
    }
    Ok(())
}

/// The shard directories `args` name: each is a shard directory (it has a `shard.json` or is
/// named `shard-IIII-of-NNNN`) or holds `shard-*` directories. Also returns the default
/// output directory: the one directory given, when it held the shards.
fn find_shard_dirs(args: &[PathBuf]) -> Result<(Vec<PathBuf>, Option<PathBuf>)> {
    let mut dirs = Vec::new();
    let mut parents = Vec::new();
    for dir in args {
        if !dir.is_dir() {
            bail!("{}: not a directory", dir.display());
        }
        if dir.join(MANIFEST_FILE).exists() || dir.file_name().and_then(|n| n.to_str()).and_then(parse_dir_name).is_some() {
            dirs.push(dir.clone());
            continue;
        }
        let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("{}: cannot list", dir.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_dir() && e.file_name().to_str().and_then(parse_dir_name).is_some())
            .map(|e| e.path())
            .collect();
        if found.is_empty() {
            bail!("{}: neither a shard directory (no {MANIFEST_FILE}) nor a directory holding shard-IIII-of-NNNN directories", dir.display());
        }
        found.sort();
        dirs.extend(found);
        parents.push(dir.clone());
    }
    let default_out = (args.len() == 1 && parents.len() == 1).then(|| parents[0].clone());
    Ok((dirs, default_out))
}

/// The shard a directory name `shard-IIII-of-NNNN` stands for.
fn parse_dir_name(name: &str) -> Option<Shard> {
    let (i, n) = name.strip_prefix("shard-")?.split_once("-of-")?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(i) && digits(n)).then(|| Shard::new(i.parse().ok()?, n.parse().ok()?).ok()).flatten()
}

/// Reads the manifests and checks they are one batch's complete, non-overlapping shards;
/// returns them in shard order.
fn read_shards(dirs: &[PathBuf]) -> Result<Vec<ShardDir>> {
    let mut shards: Vec<ShardDir> = Vec::new();
    for dir in dirs {
        if !dir.join(MANIFEST_FILE).exists() {
            let rows = std::fs::read_to_string(dir.join(EPISODES_FILE)).map(|t| t.lines().count()).unwrap_or(0);
            bail!("{}: no {MANIFEST_FILE}, so the shard has not finished ({rows} episode row(s) so far); run its index again", dir.display());
        }
        let manifest = crate::shard::read_manifest(dir)?;
        if let Some(named) = dir.file_name().and_then(|n| n.to_str()).and_then(parse_dir_name)
            && named != manifest.shard()?
        {
            bail!("{}: the directory's name says shard {named}, its {MANIFEST_FILE} says {}", dir.display(), manifest.shard()?);
        }
        shards.push(ShardDir { dir: dir.clone(), manifest });
    }
    let (reference, rest) = shards.split_first().context("no shard directories")?;
    for s in rest {
        let differences = reference.manifest.batch.differences(&s.manifest.batch);
        if !differences.is_empty() {
            bail!("{} and {} are shards of different batches: {} (remove shard directories left by other runs)", reference.dir.display(), s.dir.display(), differences.join(", "));
        }
    }
    let count = reference.manifest.batch.shards;
    let mut by_index: BTreeMap<usize, &ShardDir> = BTreeMap::new();
    for s in &shards {
        if let Some(other) = by_index.insert(s.manifest.index, s) {
            bail!("{} and {} are both shard {}/{count}", other.dir.display(), s.dir.display(), s.manifest.index);
        }
    }
    let missing: Vec<String> = (0..count).filter(|i| !by_index.contains_key(i)).map(|i| Shard { index: i, count }.dir_name()).collect();
    if !missing.is_empty() {
        bail!("the batch has {count} shards and {} are missing: {}", missing.len(), missing.join(", "));
    }
    shards.sort_by_key(|s| s.manifest.index);
    Ok(shards)
}

/// A shard's rows, checked against its manifest: the file it finished with, exactly its
/// episodes of the batch, with the batch's world, pipeline and episode seeds, and lines that
/// serialise back to themselves (so the merged file has the shard's bytes).
fn read_rows(s: &ShardDir) -> Result<Vec<EpisodeRecord>> {
    let path = s.dir.join(EPISODES_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))?;
    let digest = blake3::hash(text.as_bytes()).to_hex().to_string();
    if digest != s.manifest.episodes_blake3 {
        bail!("{}: not the file its {MANIFEST_FILE} was written with (blake3 {} vs {}); run the shard again", path.display(), &digest[..12], s.manifest.episodes_blake3.chars().take(12).collect::<String>());
    }
    let batch = &s.manifest.batch;
    let shard = s.manifest.shard()?;
    let expected = shard.episodes(batch.episodes);
    if s.manifest.episode_indices != expected {
        bail!("{}: lists episodes {:?}, shard {shard} of {} episodes is {:?}", s.dir.join(MANIFEST_FILE).display(), s.manifest.episode_indices, batch.episodes, expected);
    }
    let mut records = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let at = || format!("{}:{}", path.display(), n + 1);
        let r: EpisodeRecord = serde_json::from_str(line).with_context(|| format!("{}: not an episode record", at()))?;
        if serde_json::to_string(&r)? != line {
            bail!("{}: the row does not serialise back to itself (written by another build?)", at());
        }
        let k = r.episode;
        if expected.get(n) != Some(&k) {
            bail!("{}: episode {k}, expected {}", at(), expected.get(n).map_or("no more rows".to_string(), |e| format!("episode {e}")));
        }
        if r.world != batch.world || r.pipeline != batch.pipeline || r.seed != episode_seed(batch.seed, k) {
            bail!("{}: episode {k} of world {:?}, pipeline {:?}, seed {}; the batch is world {:?}, pipeline {:?}, whose episode {k} has seed {}", at(), r.world, r.pipeline, r.seed, batch.world, batch.pipeline, episode_seed(batch.seed, k));
        }
        records.push(r);
    }
    if records.len() != expected.len() {
        bail!("{}: {} rows, shard {shard} has {} episodes", path.display(), records.len(), expected.len());
    }
    Ok(records)
}

/// The shards' recordings as one file `out/<world>.rrd`, recordings in episode order; `None`
/// when the shards did not record. Shards that recorded and shards that did not do not mix.
fn merge_recordings(shards: &[ShardDir], out: &Path) -> Result<Option<PathBuf>> {
    let recorded: Vec<&ShardDir> = shards.iter().filter(|s| s.manifest.recording.is_some()).collect();
    let holding: Vec<&ShardDir> = shards.iter().filter(|s| !s.manifest.episode_indices.is_empty()).collect();
    if recorded.is_empty() {
        return Ok(None);
    }
    if let Some(bare) = holding.iter().find(|s| s.manifest.recording.is_none()) {
        bail!("{} has no recording and {} has one: run every shard with the same recording options", bare.dir.display(), recorded[0].dir.display());
    }
    let batch = &shards[0].manifest.batch;
    let order: BTreeMap<String, usize> = (0..batch.episodes).map(|k| (crate::cmd::run::recording_id(&batch.world, batch.seed, k), k)).collect();
    // Names from the manifests become paths: plain file names only, read and written inside
    // the shard and output directories.
    let paths: Vec<PathBuf> = recorded
        .iter()
        .filter_map(|s| s.manifest.recording.as_ref().map(|name| crate::input::file_in(&s.dir, name).with_context(|| format!("{}: recording", s.dir.join(crate::shard::MANIFEST_FILE).display()))))
        .collect::<Result<_>>()?;
    let inputs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    let bytes = ct_recorder::merge_rrd(&inputs, |id| order.get(id).copied().unwrap_or(usize::MAX))?;
    let path = crate::input::file_in(out, &format!("{}.rrd", batch.world)).with_context(|| format!("{}: batch.world", shards[0].dir.join(crate::shard::MANIFEST_FILE).display()))?;
    batch_files::write_atomic(&path, &bytes)?;
    Ok(Some(path))
}

#[cfg(test)]
mod tests;
