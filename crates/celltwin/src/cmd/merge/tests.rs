//! A batch run whole and as shards, in process: the merged files are the unsharded run's,
//! byte for byte apart from the wall-clock fields; and merge refuses what is not one batch.
//! The KR16 cell is prepared once and shared by every run (preparation is a function of the
//! world and seed; separate processes are what `deploy/slurm/test-local-cluster.sh` tests).

use std::path::{Path, PathBuf};

use clap::Parser;

use super::MergeArgs;
use crate::cmd::run::{BatchPlan, RunArgs};

#[derive(Parser)]
struct RunCli {
    #[command(flatten)]
    args: RunArgs,
}

#[derive(Parser)]
struct MergeCli {
    #[command(flatten)]
    args: MergeArgs,
}

/// A plan for `celltwin run worlds/kr16_stereo.toml --no-record ARGS`, with no job-array
/// variables in its environment.
fn plan(args: &[&str]) -> BatchPlan {
    let argv = ["celltwin", "worlds/kr16_stereo.toml", "--no-record", "--threads", "2"].iter().chain(args);
    let cli = RunCli::try_parse_from(argv).expect("valid arguments");
    BatchPlan::new(&cli.args, &|_| None).expect("a valid plan")
}

fn merge(args: &[&str]) -> anyhow::Result<()> {
    let cli = MergeCli::try_parse_from(std::iter::once("merge").chain(args.iter().copied())).expect("valid arguments");
    super::run(&cli.args)
}

/// The file's JSON documents (one per line, or the whole file) without the wall-clock fields.
fn without_wall(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let docs: Vec<&str> = if path.extension().is_some_and(|e| e == "jsonl") { text.lines().collect() } else { vec![text.as_str()] };
    docs.into_iter()
        .map(|d| {
            let mut v: serde_json::Value = serde_json::from_str(d).expect("JSON");
            if let Some(map) = v.as_object_mut() {
                map.remove("wall_time_s");
                map.remove("wall_profile");
            }
            v.to_string()
        })
        .collect()
}

/// `text` with the values of the wall-clock fields blanked, for a byte comparison.
fn blank_wall(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(at) = rest.find("\"wall_") {
        let (before, from) = rest.split_at(at);
        out.push_str(before);
        // Up to the end of the value: a number, or an object of numbers.
        let colon = from.find(':').map_or(from.len(), |c| c + 1);
        let value = &from[colon..];
        let end = if value.trim_start().starts_with('{') { value.find('}').map_or(value.len(), |e| e + 1) } else { value.find([',', '\n', '}']).unwrap_or(value.len()) };
        out.push_str(&from[..colon]);
        out.push('_');
        rest = &value[end..];
    }
    out.push_str(rest);
    out
}

fn temp_root(name: &str) -> PathBuf {
    let root = std::env::temp_dir().join(format!("celltwin-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).expect("temp dir");
    root
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("dir");
    for e in std::fs::read_dir(from).expect("lists").filter_map(|e| e.ok()) {
        std::fs::copy(e.path(), to.join(e.file_name())).expect("copies");
    }
}

fn edit_manifest(dir: &Path, edit: impl Fn(&mut serde_json::Value)) {
    let path = dir.join("shard.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("reads")).expect("JSON");
    edit(&mut v);
    std::fs::write(&path, v.to_string()).expect("writes");
}

fn refused(args: &[&str], expected: &str) {
    let err = merge(args).map(|()| "merged".to_string()).map_err(|e| format!("{e:#}"));
    assert!(err.as_ref().is_err_and(|e| e.contains(expected)), "merge {args:?}: expected an error containing {expected:?}, got {err:?}");
}

#[test]
fn merged_shards_are_the_unsharded_batch_and_mismatches_are_refused() {
    let root = temp_root("shards");
    let (full, sharded) = (root.join("full"), root.join("sharded"));
    let (full_s, sharded_s) = (full.to_string_lossy().into_owned(), sharded.to_string_lossy().into_owned());
    let whole = plan(&["--episodes", "4", "--out", &full_s, "--no-shard"]);
    let cell = whole.prepare().expect("prepares");
    let cell = cell.as_deref();
    whole.execute(cell).expect("the unsharded batch runs");
    for i in 0..3 {
        plan(&["--episodes", "4", "--out", &sharded_s, "--shard", &format!("{i}/3")]).execute(cell).expect("a shard runs");
    }
    let shard_dir = |i: usize| sharded.join(format!("shard-{i:04}-of-0003"));
    assert_eq!(std::fs::read_to_string(shard_dir(0).join("episodes.jsonl")).expect("reads").lines().count(), 2, "shard 0/3 of 4 runs episodes 0 and 3");

    // A retried index overwrites its shard: run shard 2/3 again.
    std::fs::write(shard_dir(2).join("episodes.jsonl"), "a half-written row").expect("writes");
    plan(&["--episodes", "4", "--out", &sharded_s, "--shard", "2/3"]).execute(cell).expect("a retried shard runs");

    merge(&[&sharded_s]).expect("merges into the directory holding the shards");
    for file in ["episodes.jsonl", "summary.json"] {
        let (a, b) = (full.join(file), sharded.join(file));
        assert_eq!(without_wall(&a), without_wall(&b), "{file}: merged and unsharded differ beyond wall-clock fields");
        let (ta, tb) = (std::fs::read_to_string(&a).expect("reads"), std::fs::read_to_string(&b).expect("reads"));
        assert_eq!(blank_wall(&ta), blank_wall(&tb), "{file}: not byte for byte");
        assert!(ta.contains("\"wall_time_s\""), "{file} has wall-clock fields to blank");
    }

    // Any slicing gives the same records: a batch of 1 episode cut in 2 (shard 1/2 is empty,
    // and runs without a cell) holds episode 0 of the 4-episode batch.
    let small = root.join("small");
    let small_s = small.to_string_lossy().into_owned();
    plan(&["--episodes", "1", "--out", &small_s, "--shard", "1/2"]).execute(None).expect("an empty shard runs without a cell");
    plan(&["--episodes", "1", "--out", &small_s, "--shard", "0/2"]).execute(cell).expect("a shard runs");
    merge(&[&small_s]).expect("merges");
    assert_eq!(without_wall(&small.join("episodes.jsonl")), without_wall(&full.join("episodes.jsonl"))[..1]);

    // Refusals, on copies of the shards.
    let case = |name: &str, shards: &[usize]| {
        let dir = root.join(name);
        for &i in shards {
            copy_dir(&shard_dir(i), &dir.join(format!("shard-{i:04}-of-0003")));
        }
        dir
    };
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let missing = case("missing", &[0, 2]);
    refused(&[&s(&missing)], "the batch has 3 shards and 1 are missing: shard-0001-of-0003");

    let unfinished = case("unfinished", &[0, 1, 2]);
    std::fs::remove_file(unfinished.join("shard-0001-of-0003/shard.json")).expect("removes");
    refused(&[&s(&unfinished)], "shard-0001-of-0003: no shard.json, so the shard has not finished (1 episode row(s) so far)");

    let other_seed = case("other-seed", &[0, 1, 2]);
    edit_manifest(&other_seed.join("shard-0002-of-0003"), |v| v["batch"]["seed"] = 99.into());
    refused(&[&s(&other_seed)], "are shards of different batches: seed");

    let other_world = case("other-world", &[0, 1, 2]);
    edit_manifest(&other_world.join("shard-0001-of-0003"), |v| v["batch"]["world_blake3"] = "00".into());
    refused(&[&s(&other_world)], "are shards of different batches: world_blake3");

    let other_build = case("other-build", &[0, 1, 2]);
    for i in 0..3 {
        edit_manifest(&other_build.join(format!("shard-{i:04}-of-0003")), |v| v["batch"]["build"]["binary_blake3"] = "0123456789abcdef".into());
    }
    refused(&[&s(&other_build)], &format!("the shards were run by celltwin {} (commit", env!("CARGO_PKG_VERSION")));

    let tampered = case("tampered", &[0, 1, 2]);
    let rows = tampered.join("shard-0000-of-0003/episodes.jsonl");
    std::fs::write(&rows, format!(" {}", std::fs::read_to_string(&rows).expect("reads"))).expect("writes");
    refused(&[&s(&tampered)], "episodes.jsonl: not the file its shard.json was written with");

    let twice = case("twice", &[0, 1]);
    copy_dir(&shard_dir(1), &twice.join("again"));
    refused(&[&s(&twice.join("shard-0000-of-0003")), &s(&twice.join("shard-0001-of-0003")), &s(&twice.join("again")), "--out", &s(&twice)], "are both shard 1/3");

    refused(&[&s(&twice.join("shard-0000-of-0003")), &s(&twice.join("shard-0001-of-0003"))], "--out DIR is needed");
    refused(&[&s(&root.join("full"))], "neither a shard directory");
    let _ = std::fs::remove_dir_all(&root);
}
