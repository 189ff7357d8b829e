//! Sharded batches: which shard this process runs (`--shard I/N`, or a job array's
//! environment), and the manifest, `shard.json`, that a finished shard leaves beside its
//! `episodes.jsonl` for `celltwin merge` to check.
//!
//! A shard of the batch `celltwin run WORLD --out DIR` writes into
//! `DIR/shard-IIII-of-NNNN/`. It first removes a `shard.json` left by an earlier try, appends
//! rows as episodes end, then replaces `episodes.jsonl` (and the recording) atomically and
//! writes `shard.json` last, atomically: a directory with a `shard.json` is a finished shard,
//! and a retried index overwrites the same files safely.

use std::path::Path;

use anyhow::{Context, Result, bail};
use clap::Args;
use ct_episode::Shard;
use serde::{Deserialize, Serialize};

use crate::build_id::BuildId;

/// The manifest of a finished shard.
pub const MANIFEST_FILE: &str = "shard.json";
/// The manifest's format tag.
pub const FORMAT: &str = "celltwin-shard/1";

/// Sharding options of `celltwin run`.
#[derive(Debug, Default, Args)]
pub struct ShardArgs {
    /// Run shard I of N: the episodes k with k % N == I, into DIR/shard-IIII-of-NNNN/ (default:
    /// from JOB_COMPLETION_INDEX, or SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// The number of shards, for an index from JOB_COMPLETION_INDEX (default: $CELLTWIN_SHARDS).
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// Run the whole batch even inside a job array (ignore its environment).
    #[arg(long, conflicts_with_all = ["shard", "shards"])]
    pub no_shard: bool,
}

/// The shard a process runs and where that was decided.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardChoice {
    /// The shard.
    pub shard: Shard,
    /// Where it came from, for messages: `--shard 1/3`, `SLURM_ARRAY_TASK_ID=5 ...`.
    pub from: String,
}

/// Decides the shard from the options and, when `--shard` is not given, the environment
/// `env` (a Kubernetes Indexed Job's `JOB_COMPLETION_INDEX` with `--shards` or
/// `CELLTWIN_SHARDS`, then a Slurm array's `SLURM_ARRAY_TASK_*`). `None`: the whole batch.
pub fn resolve(args: &ShardArgs, env: &dyn Fn(&str) -> Option<String>) -> Result<Option<ShardChoice>> {
    if args.no_shard {
        return Ok(None);
    }
    if let Some(shard) = args.shard {
        if let Some(n) = args.shards
            && n != shard.count
        {
            bail!("--shards {n} disagrees with --shard {shard}");
        }
        return Ok(Some(ShardChoice { shard, from: format!("--shard {shard}") }));
    }
    let var = |name: &str| env(name).map(|v| v.trim().to_string()).filter(|v| !v.is_empty());
    let number = |name: &str, value: &str| value.parse::<usize>().map_err(|_| anyhow::anyhow!("{name}={value:?}: not a non-negative integer"));
    if let Some(index) = var("JOB_COMPLETION_INDEX") {
        let i = number("JOB_COMPLETION_INDEX", &index)?;
        let (count, count_from) = match (args.shards, var("CELLTWIN_SHARDS")) {
            (Some(n), _) => (n, format!("--shards {n}")),
            (None, Some(v)) => (number("CELLTWIN_SHARDS", &v)?, format!("CELLTWIN_SHARDS={v}")),
            (None, None) => bail!("JOB_COMPLETION_INDEX={index} is set (a Kubernetes Indexed Job) but not the number of shards: pass --shards N or set CELLTWIN_SHARDS to the Job's completions"),
        };
        let shard = Shard::new(i, count).with_context(|| format!("JOB_COMPLETION_INDEX={index} with {count_from}"))?;
        return Ok(Some(ShardChoice { shard, from: format!("JOB_COMPLETION_INDEX={index}, {count_from}") }));
    }
    if let Some(id) = var("SLURM_ARRAY_TASK_ID") {
        let need = |name: &str| var(name).ok_or_else(|| anyhow::anyhow!("SLURM_ARRAY_TASK_ID={id} is set but {name} is not"));
        let (min, count) = (need("SLURM_ARRAY_TASK_MIN")?, need("SLURM_ARRAY_TASK_COUNT")?);
        let step = var("SLURM_ARRAY_TASK_STEP").unwrap_or_else(|| "1".to_string());
        let (id_n, min_n, count_n, step_n) = (number("SLURM_ARRAY_TASK_ID", &id)?, number("SLURM_ARRAY_TASK_MIN", &min)?, number("SLURM_ARRAY_TASK_COUNT", &count)?, number("SLURM_ARRAY_TASK_STEP", &step)?.max(1));
        let from = format!("SLURM_ARRAY_TASK_ID={id}, SLURM_ARRAY_TASK_MIN={min}, SLURM_ARRAY_TASK_COUNT={count}");
        if id_n < min_n || (id_n - min_n) % step_n != 0 {
            bail!("{from}, SLURM_ARRAY_TASK_STEP={step}: the task is not on the array's range min + k·step; shard arrays are ranges such as --array=0-7");
        }
        let shard = Shard::new((id_n - min_n) / step_n, count_n).with_context(|| format!("{from}: shard arrays are ranges such as --array=0-7"))?;
        if let Some(n) = args.shards
            && n != count_n
        {
            bail!("--shards {n} disagrees with SLURM_ARRAY_TASK_COUNT={count}");
        }
        return Ok(Some(ShardChoice { shard, from }));
    }
    if let Some(n) = args.shards {
        bail!("--shards {n} needs a shard index: --shard I/{n}, or JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID in the environment");
    }
    Ok(None)
}

/// The options of `celltwin run` that change what episodes do, as the manifest records them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunOptions {
    /// `--parts`.
    pub parts: Option<String>,
    /// `--target`.
    pub target: Option<String>,
    /// `--heap-parts`.
    pub heap_parts: Option<usize>,
    /// `--controller`.
    pub controller: Option<String>,
    /// `--duration`.
    pub duration_s: Option<f64>,
    /// `--conditions`: the condition set, every field (a file's set is known by its content).
    #[serde(default)]
    pub conditions: Option<String>,
    /// `--faults`: the fault set, every field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<String>,
}

/// What every shard of one batch shares: shards merge only if these are equal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BatchIdentity {
    /// World name.
    pub world: String,
    /// BLAKE3 of the files the world was read from (world file, URDFs, meshes).
    pub world_blake3: String,
    /// Pipeline name (the cell's tunables); `default` until pipelines are files.
    pub pipeline: String,
    /// BLAKE3 of the pipeline's file; of the empty string for `default`.
    pub pipeline_blake3: String,
    /// Batch seed.
    pub seed: u64,
    /// Episodes in the whole batch.
    pub episodes: usize,
    /// Shards the batch is cut into.
    pub shards: usize,
    /// Options that change the episodes.
    pub options: RunOptions,
    /// The build that ran the shard.
    pub build: BuildId,
}

impl BatchIdentity {
    /// The fields in which `other` differs from `self`, as `name: ours vs theirs`.
    pub fn differences(&self, other: &BatchIdentity) -> Vec<String> {
        let (a, b) = (flatten(self), flatten(other));
        a.iter().zip(&b).filter(|((_, x), (_, y))| x != y).map(|((name, x), (_, y))| format!("{name} {x} vs {y}")).collect()
    }
}

/// The identity's fields as `(dotted.name, JSON value)`, sorted by name.
fn flatten(id: &BatchIdentity) -> Vec<(String, String)> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
        match v {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    walk(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, v, out);
                }
            }
            other => out.push((prefix.to_string(), other.to_string())),
        }
    }
    let mut out = Vec::new();
    walk("", &serde_json::to_value(id).unwrap_or_default(), &mut out);
    out
}

/// `shard.json`: a finished shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// [`FORMAT`].
    pub format: String,
    /// This shard's index.
    pub index: usize,
    /// The batch it is a shard of.
    pub batch: BatchIdentity,
    /// The episodes it ran, in order.
    pub episode_indices: Vec<usize>,
    /// BLAKE3 of its `episodes.jsonl`.
    pub episodes_blake3: String,
    /// Its recording's file name in the shard directory, if it recorded to a file.
    pub recording: Option<String>,
}

impl ShardManifest {
    /// The shard, from its index and the batch's shard count.
    pub fn shard(&self) -> Result<Shard> {
        Ok(Shard::new(self.index, self.batch.shards)?)
    }
}

/// Prepares `dir` for a (re)run of a shard: a manifest from an earlier try is removed first,
/// so the directory does not claim to be finished until this run is.
pub fn begin(dir: &Path) -> Result<()> {
    let path = dir.join(MANIFEST_FILE);
    match std::fs::remove_file(&path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("{}: cannot remove the manifest of an earlier try", path.display())),
    }
}

/// Writes `dir/shard.json`, atomically (last of a shard's files).
pub fn write_manifest(dir: &Path, manifest: &ShardManifest) -> Result<()> {
    crate::batch_files::write_atomic(&dir.join(MANIFEST_FILE), (serde_json::to_string_pretty(manifest)? + "\n").as_bytes())
}

/// Reads `dir/shard.json`.
pub fn read_manifest(dir: &Path) -> Result<ShardManifest> {
    let path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))?;
    let manifest: ShardManifest = serde_json::from_str(&text).with_context(|| format!("{}: not a shard manifest", path.display()))?;
    if manifest.format != FORMAT {
        bail!("{}: format {:?}, this celltwin reads {FORMAT:?}", path.display(), manifest.format);
    }
    manifest.shard().with_context(|| format!("{}: index and shards", path.display()))?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(args: ShardArgs, env: &[(&str, &str)], expected: Result<Option<(usize, usize)>, &str>) {
        let lookup = |k: &str| env.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string());
        let got = resolve(&args, &lookup).map(|c| c.map(|c| (c.shard.index, c.shard.count))).map_err(|e| format!("{e:#}"));
        match (&got, expected) {
            (Ok(g), Ok(e)) if *g == e => {}
            (Err(g), Err(e)) if g.contains(e) => {}
            _ => panic!("{env:?}: got {got:?}, expected {expected:?}"),
        }
    }

    fn none() -> ShardArgs {
        ShardArgs::default()
    }

    #[test]
    fn the_shard_comes_from_the_options_then_the_job_array() {
        let shard = |s: &str| ShardArgs { shard: Some(s.parse().expect("valid")), ..none() };
        check(none(), &[], Ok(None));
        check(shard("1/3"), &[("SLURM_ARRAY_TASK_ID", "0")], Ok(Some((1, 3))));
        check(ShardArgs { no_shard: true, ..none() }, &[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_COUNT", "3")], Ok(None));
        check(none(), &[("JOB_COMPLETION_INDEX", "2"), ("CELLTWIN_SHARDS", "4")], Ok(Some((2, 4))));
        check(ShardArgs { shards: Some(5), ..none() }, &[("JOB_COMPLETION_INDEX", "4"), ("CELLTWIN_SHARDS", "4")], Ok(Some((4, 5))));
        check(none(), &[("SLURM_ARRAY_TASK_ID", "12"), ("SLURM_ARRAY_TASK_MIN", "10"), ("SLURM_ARRAY_TASK_COUNT", "3")], Ok(Some((2, 3))));
        check(none(), &[("SLURM_ARRAY_TASK_ID", "14"), ("SLURM_ARRAY_TASK_MIN", "10"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_STEP", "2")], Ok(Some((2, 3))));
        check(none(), &[("CELLTWIN_SHARDS", "4")], Ok(None));
    }

    #[test]
    fn bad_values_name_the_variable() {
        check(none(), &[("JOB_COMPLETION_INDEX", "2")], Err("JOB_COMPLETION_INDEX=2 is set (a Kubernetes Indexed Job) but not the number of shards"));
        check(none(), &[("JOB_COMPLETION_INDEX", "x"), ("CELLTWIN_SHARDS", "4")], Err("JOB_COMPLETION_INDEX=\"x\": not a non-negative integer"));
        check(none(), &[("JOB_COMPLETION_INDEX", "4"), ("CELLTWIN_SHARDS", "4")], Err("JOB_COMPLETION_INDEX=4 with CELLTWIN_SHARDS=4: shard index 4 is out of range for 4 shard(s)"));
        check(none(), &[("JOB_COMPLETION_INDEX", "0"), ("CELLTWIN_SHARDS", "0")], Err("CELLTWIN_SHARDS=0: the number of shards must be at least 1"));
        check(none(), &[("SLURM_ARRAY_TASK_ID", "3")], Err("SLURM_ARRAY_TASK_ID=3 is set but SLURM_ARRAY_TASK_MIN is not"));
        check(none(), &[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_COUNT", "-1")], Err("SLURM_ARRAY_TASK_COUNT=\"-1\": not a non-negative integer"));
        check(none(), &[("SLURM_ARRAY_TASK_ID", "5"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_COUNT", "3")], Err("shard arrays are ranges such as --array=0-7: shard index 5 is out of range for 3 shard(s)"));
        check(none(), &[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "2"), ("SLURM_ARRAY_TASK_COUNT", "3")], Err("the task is not on the array's range"));
        check(ShardArgs { shards: Some(3), ..none() }, &[], Err("--shards 3 needs a shard index"));
        check(ShardArgs { shard: Some("0/2".parse().expect("valid")), shards: Some(3), ..none() }, &[], Err("--shards 3 disagrees with --shard 0/2"));
    }
}
