//! `celltwin run --resume DIR` on a real interrupted batch: the binary is started, killed
//! (SIGKILL) once some episodes are written, its last row torn as a kill mid-write leaves it,
//! and resumed; the resumed batch's `episodes.jsonl` and `summary.json` are an uninterrupted
//! run's apart from the wall-clock fields, and its recording holds every episode in order.
//! Options other than those the batch was started with are refused with exit 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::without_wall;

const EPISODES: usize = 8;

/// A short Meka batch: cheap to prepare, half a second an episode.
fn run_args(out_flag: &str, dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = ["run", "worlds/meka_conveyor.toml", "--duration", "2", "--seed", "7", "--threads", "1", "--episodes"].iter().map(|s| s.to_string()).collect();
    v.push(EPISODES.to_string());
    v.push(out_flag.to_string());
    v.push(dir.display().to_string());
    v
}

fn celltwin(args: &[String]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_celltwin")).args(args).env("CELLTWIN_NO_CACHE", "1").env_remove("JOB_COMPLETION_INDEX").env_remove("SLURM_ARRAY_TASK_ID").output().expect("celltwin runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).map(|t| t.lines().count()).unwrap_or(0)
}

/// `celltwin inspect --entities` of a recording, without its first line (the file's name)
/// and the chunk counts (how the Rerun SDK batches rows into chunks depends on wall time).
fn listing(rrd: &Path) -> String {
    let (code, stdout, stderr) = celltwin(&["inspect".to_string(), rrd.display().to_string(), "--entities".to_string()]);
    assert_eq!(code, 0, "inspect {}: {stderr}", rrd.display());
    // An entity line is `path: N chunk(s), M row(s), components` (components in chunk order).
    let without_chunks = |l: &str| match (l.find(": "), l.find(" chunk(s), "), l.find(" row(s), ")) {
        (Some(a), Some(b), Some(c)) if a < b && b < c => {
            let mut components: Vec<&str> = l[c + " row(s), ".len()..].split(", ").collect();
            components.sort_unstable();
            format!("{}{} row(s), {}", &l[..a + 2], &l[b + " chunk(s), ".len()..c], components.join(", "))
        }
        _ => l.to_string(),
    };
    stdout.lines().skip(1).map(without_chunks).collect::<Vec<_>>().join("\n")
}

#[test]
fn a_killed_batch_resumes_to_the_files_of_an_uninterrupted_run() {
    let base = std::env::temp_dir().join(format!("celltwin-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (killed, whole): (PathBuf, PathBuf) = (base.join("killed"), base.join("whole"));

    // Start the batch and kill it once three episodes are written.
    let mut child = Command::new(env!("CARGO_BIN_EXE_celltwin")).args(run_args("--out", &killed)).env("CELLTWIN_NO_CACHE", "1").stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("celltwin starts");
    let jsonl = killed.join("episodes.jsonl");
    let t0 = Instant::now();
    while rows(&jsonl) < 3 {
        assert!(child.try_wait().expect("polls").is_none(), "the batch ended before it could be killed");
        assert!(t0.elapsed() < Duration::from_secs(600), "no three episodes in 10 minutes");
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    let kept = rows(&jsonl);
    assert!((3..EPISODES).contains(&kept), "{kept} rows when killed");
    assert!(!killed.join("summary.json").exists(), "a killed batch has no summary");
    assert!(killed.join("run.json").exists(), "the batch's options are stored before its first episode");
    // A kill mid-write leaves a torn last row: half of the first row, no newline.
    let text = std::fs::read_to_string(&jsonl).expect("reads");
    let first = text.lines().next().expect("a row");
    std::fs::write(&jsonl, format!("{text}{}", &first[..first.len() / 2])).expect("tears the last row");

    // Other options are refused before any work, naming what differs.
    let mut other = run_args("--resume", &killed);
    other[9] = "9".to_string();
    let (code, _, stderr) = celltwin(&other);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("episodes 8 vs 9") && stderr.contains("resume it with the options it was started with"), "{stderr}");
    assert!(!stderr.contains("preparing"), "refused before preparing: {stderr}");
    let (code, _, stderr) = celltwin(&run_args("--resume", &base.join("nowhere")));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("not a directory"), "{stderr}");

    // Resume, then run the same batch uninterrupted.
    let (code, _, stderr) = celltwin(&run_args("--resume", &killed));
    assert_eq!(code, 0, "resume: {stderr}");
    assert!(stderr.contains(&format!("{kept} of its {EPISODES} episodes finished (a torn last row dropped")), "{stderr}");
    let (code, _, stderr) = celltwin(&run_args("--out", &whole));
    assert_eq!(code, 0, "uninterrupted: {stderr}");

    assert_eq!(rows(&jsonl), EPISODES);
    assert_eq!(without_wall(&jsonl), without_wall(&whole.join("episodes.jsonl")), "episodes.jsonl");
    assert_eq!(without_wall(&killed.join("summary.json")), without_wall(&whole.join("summary.json")), "summary.json");
    let (a, b) = (killed.join("meka_conveyor.rrd"), whole.join("meka_conveyor.rrd"));
    let la = listing(&a);
    assert_eq!(la.lines().filter(|l| l.starts_with("  ") && !l.starts_with("    ")).count(), EPISODES, "{la}");
    assert_eq!(la, listing(&b), "the recordings hold the same episodes and entities");
    assert!(!killed.join("meka_conveyor.rrd.parts").exists() && !whole.join("meka_conveyor.rrd.parts").exists(), "parts removed once joined");
    // Resuming a finished batch runs nothing and leaves the same files.
    let before = without_wall(&jsonl);
    let (code, _, stderr) = celltwin(&run_args("--resume", &killed));
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains(&format!("{EPISODES} of its {EPISODES} episodes finished, 0 to run")) && !stderr.contains("preparing"), "{stderr}");
    assert_eq!(without_wall(&jsonl), before);
    let _ = std::fs::remove_dir_all(&base);
}
