//! The `celltwin` binary on bad sharding input: exit status 2 and a message naming what is
//! wrong, before any cell is prepared.

use std::process::Command;

fn celltwin(args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_celltwin"));
    cmd.args(args);
    for var in ["JOB_COMPLETION_INDEX", "CELLTWIN_SHARDS", "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_STEP"] {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied());
    let out = cmd.output().expect("celltwin runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn check(args: &[&str], env: &[(&str, &str)], expected: &str) {
    let (code, stderr) = celltwin(args, env);
    assert_eq!(code, 2, "{args:?} {env:?}: {stderr}");
    assert!(stderr.contains(expected), "{args:?} {env:?}: expected {expected:?} in {stderr:?}");
    assert!(!stderr.contains("preparing"), "refused before preparing: {stderr}");
}

#[test]
fn bad_shards_exit_2_naming_the_variable() {
    let out = std::env::temp_dir().join(format!("celltwin-cli-{}", std::process::id()));
    let out = out.to_string_lossy().into_owned();
    let run = ["run", "worlds/kr16_stereo.toml", "--episodes", "2", "--no-record", "--out", out.as_str()];
    check(&run, &[("JOB_COMPLETION_INDEX", "1")], "celltwin: JOB_COMPLETION_INDEX=1 is set (a Kubernetes Indexed Job) but not the number of shards");
    check(&run, &[("JOB_COMPLETION_INDEX", "3"), ("CELLTWIN_SHARDS", "3")], "JOB_COMPLETION_INDEX=3 with CELLTWIN_SHARDS=3: shard index 3 is out of range for 3 shard(s)");
    check(&run, &[("SLURM_ARRAY_TASK_ID", "4"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_COUNT", "three")], "SLURM_ARRAY_TASK_COUNT=\"three\": not a non-negative integer");
    check(&[&run[..], &["--shard", "2/2"]].concat(), &[], "invalid value '2/2' for '--shard <I/N>': shard index 2 is out of range for 2 shard(s)");
    check(&["run", "worlds/kr16_stereo.toml", "--out", out.as_str(), "--shard", "0/2", "--rrd", "x.rrd"], &[], "--rrd: a shard writes its recording into its shard directory");
    check(&["merge", "/nonexistent/batch"], &[], "celltwin: /nonexistent/batch: not a directory");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn absurd_thread_counts_are_refused_before_any_work() {
    let out = std::env::temp_dir().join(format!("celltwin-cli-threads-{}", std::process::id()));
    let out = out.to_string_lossy().into_owned();
    check(&["run", "--threads", "100000", "--no-record", "--out", out.as_str()], &[], "--threads 100000: at most 256");
    check(&["run", "--threads", "0", "--no-record", "--out", out.as_str()], &[], "--threads must be at least 1");
    check(&["vision", "export", out.as_str(), "--threads", "0"], &[], "--threads must be at least 1");
}
