//! `celltwin compare` end to end on synthetic batches: the exit status is the gate's answer
//! (0 no regression, 1 regression, 2 bad input) and the four report files are written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ct_episode::{CellKind, EpisodeDetail, EpisodeRecord, Outcome, PickDetail, Summary};

const SEED: u64 = 61001;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("celltwin-compare-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A batch directory: 30 KR16 episodes, those in `lost` failed, grasp error shifted by
/// `extra_m`.
fn write_batch(dir: &Path, lost: &[usize], extra_m: f64) {
    let records: Vec<EpisodeRecord> = (0..30)
        .map(|k| {
            let mut r = EpisodeRecord::new(k, ct_episode::episode_seed(SEED, k), "kr16_stereo", CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail::default()));
            if lost.contains(&k) {
                r.finish(Outcome::NotFound, Some("no object recognised".into()));
            } else {
                r.finish(Outcome::Success, None);
            }
            r.set_metric("grasp_position_error_m", 0.003 + 0.0001 * (k % 7) as f64 + extra_m);
            r
        })
        .collect();
    std::fs::create_dir_all(dir).expect("batch dir");
    let jsonl: String = records.iter().map(|r| serde_json::to_string(r).expect("serialises") + "\n").collect();
    std::fs::write(dir.join("episodes.jsonl"), jsonl).expect("writes");
    let summary = Summary::of("kr16_stereo", SEED, &records);
    std::fs::write(dir.join("summary.json"), serde_json::to_string_pretty(&summary).expect("serialises")).expect("writes");
}

fn compare(base: &Path, cand: &Path, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_celltwin")).arg("compare").arg(base).arg(cand).arg("--out").arg(out).arg("--sprt").output().expect("celltwin runs")
}

#[test]
fn exit_status_is_the_gates_answer() {
    let dir = scratch("gate");
    write_batch(&dir.join("base"), &[4], 0.0);
    write_batch(&dir.join("weak"), &[1, 4, 7, 10, 13, 16, 19, 22, 25], 0.002);

    let same = compare(&dir.join("base"), &dir.join("base/episodes.jsonl"), &dir.join("same"));
    let stdout = String::from_utf8_lossy(&same.stdout);
    assert_eq!(same.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&same.stderr));
    assert!(stdout.contains("result: no significant regression"), "{stdout}");
    for file in ["compare.md", "compare.html", "compare.json", "compare.png"] {
        assert!(dir.join("same").join(file).is_file(), "{file} written");
    }

    let weak = compare(&dir.join("base"), &dir.join("weak"), &dir.join("weak-out"));
    let stdout = String::from_utf8_lossy(&weak.stdout);
    assert_eq!(weak.status.code(), Some(1), "{stdout}{}", String::from_utf8_lossy(&weak.stderr));
    assert!(stdout.contains("result: REGRESSED") && stdout.contains("success rate") && stdout.contains("grasp_position_error_m"), "{stdout}");
    let md = std::fs::read_to_string(dir.join("weak-out/compare.md")).expect("report");
    assert!(md.contains(&format!("celltwin run worlds/kr16_stereo.toml --seed {SEED} --episodes 2")), "replay line for episode 1");
    // The same inputs give the same bytes.
    let again = compare(&dir.join("base"), &dir.join("weak"), &dir.join("weak-again"));
    assert_eq!(again.status.code(), Some(1));
    for file in ["compare.md", "compare.html", "compare.json", "compare.png"] {
        assert_eq!(std::fs::read(dir.join("weak-out").join(file)).expect("first"), std::fs::read(dir.join("weak-again").join(file)).expect("second"), "{file}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_exits_2_naming_the_file_and_line() {
    let dir = scratch("bad");
    write_batch(&dir.join("base"), &[], 0.0);
    let bad = dir.join("bad/episodes.jsonl");
    std::fs::create_dir_all(bad.parent().expect("parent")).expect("dir");
    let text = std::fs::read_to_string(dir.join("base/episodes.jsonl")).expect("reads");
    let mut lines: Vec<&str> = text.lines().collect();
    lines[2] = "{\"episode\": 2, \"truncated";
    std::fs::write(&bad, lines.join("\n")).expect("writes");
    let out = compare(&dir.join("base"), &bad, &dir.join("out"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!("{}:3: not an episode record", bad.display())), "{stderr}");
    let missing = compare(&dir.join("base"), &dir.join("nowhere"), &dir.join("out"));
    assert_eq!(missing.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
