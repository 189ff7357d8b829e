//! Helpers the binary's integration tests share: run `celltwin`, expect a refusal, scratch
//! directories, paths as arguments, JSON files.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

/// Runs the binary with `args`.
pub fn celltwin(args: &[&str]) -> Output {
    // The prepared-cell cache is off: these tests never read or write the user's cache.
    Command::new(env!("CARGO_BIN_EXE_celltwin")).args(args).env("CELLTWIN_NO_CACHE", "1").output().expect("celltwin runs")
}

/// Runs `args`, which must fail with status 2 and a message starting `celltwin: `; returns
/// stderr.
pub fn refused(args: &[&str]) -> String {
    let out = celltwin(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "celltwin {} should be refused: {err}", args.join(" "));
    assert!(err.starts_with("celltwin: "), "{err}");
    err
}

/// `<tmp>/celltwin-<suite>-<pid>-<name>`, emptied (not created).
pub fn scratch_path(suite: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("celltwin-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// [`scratch_path`], created empty.
pub fn scratch_dir(suite: &str, name: &str) -> PathBuf {
    let dir = scratch_path(suite, name);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A JSON file, parsed; panics naming the file.
pub fn json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A batch file's JSON documents (one per line, or the whole file) without the wall-clock
/// fields, which differ from run to run.
pub fn without_wall(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let docs: Vec<&str> = if path.extension().is_some_and(|e| e == "jsonl") { text.lines().collect() } else { vec![text.as_str()] };
    docs.into_iter()
        .map(|d| {
            let mut v: serde_json::Value = serde_json::from_str(d).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            if let Some(map) = v.as_object_mut() {
                map.remove("wall_time_s");
                map.remove("wall_profile");
            }
            v.to_string()
        })
        .collect()
}
