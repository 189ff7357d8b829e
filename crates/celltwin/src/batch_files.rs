//! The files of a batch's output directory, written by one code path for `celltwin run` and
//! `celltwin merge`: `episodes.jsonl` (one record per line, in episode order) and
//! `summary.json`. While a batch runs, rows are appended as episodes end ([`EpisodeLog`]), so
//! an interrupted batch keeps what finished; the complete files replace it atomically
//! ([`write_atomic`]: a temporary file in the same directory, synced, then renamed).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use ct_episode::{EpisodeRecord, Summary};

/// One JSON record per line, as episodes end.
pub const EPISODES_FILE: &str = "episodes.jsonl";
/// The batch summary.
pub const SUMMARY_FILE: &str = "summary.json";

/// `episodes.jsonl` while a batch runs: rows in completion order, flushed one by one.
pub struct EpisodeLog {
    path: PathBuf,
    file: std::fs::File,
}

impl EpisodeLog {
    /// Starts `dir/episodes.jsonl` empty (a rerun starts over).
    pub fn create(dir: &Path) -> Result<Self> {
        let path = dir.join(EPISODES_FILE);
        let file = std::fs::File::create(&path).with_context(|| format!("{}: cannot create", path.display()))?;
        Ok(Self { path, file })
    }

    /// Continues `dir/episodes.jsonl` of an interrupted batch: the file is first replaced,
    /// atomically, by the rows kept (`lines`, a torn last line gone), then appended to.
    pub fn resume(dir: &Path, lines: &[String]) -> Result<Self> {
        let path = dir.join(EPISODES_FILE);
        let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
        write_atomic(&path, text.as_bytes())?;
        let file = std::fs::OpenOptions::new().append(true).open(&path).with_context(|| format!("{}: cannot open to append", path.display()))?;
        Ok(Self { path, file })
    }

    /// Appends one row.
    pub fn append(&mut self, record: &EpisodeRecord) -> Result<()> {
        let line = serde_json::to_string(record)? + "\n";
        self.file.write_all(line.as_bytes()).and_then(|()| self.file.flush()).with_context(|| format!("{}: cannot append", self.path.display()))
    }
}

/// The text of `episodes.jsonl` for `records`: one line each, in episode order.
pub fn episodes_text(records: &[EpisodeRecord]) -> Result<String> {
    let mut ordered: Vec<&EpisodeRecord> = records.iter().collect();
    ordered.sort_by_key(|r| r.episode);
    let mut text = String::new();
    for r in ordered {
        text.push_str(&serde_json::to_string(r)?);
        text.push('\n');
    }
    Ok(text)
}

/// Writes `dir/episodes.jsonl` for `records`, atomically; returns its path.
pub fn write_episodes(dir: &Path, records: &[EpisodeRecord]) -> Result<PathBuf> {
    let path = dir.join(EPISODES_FILE);
    write_atomic(&path, episodes_text(records)?.as_bytes())?;
    Ok(path)
}

/// What [`write_batch`] wrote.
pub struct BatchFiles {
    /// `episodes.jsonl`.
    pub episodes: PathBuf,
    /// `summary.json`.
    pub summary_path: PathBuf,
    /// The summary it holds.
    pub summary: Summary,
}

/// Writes the files of a complete batch of world `world` seeded `seed` into `dir`:
/// `episodes.jsonl` and `summary.json`, each atomically. `celltwin run` and `celltwin merge`
/// both write through here, so a merged batch is the unsharded batch's files.
pub fn write_batch(dir: &Path, world: &str, seed: u64, records: &[EpisodeRecord]) -> Result<BatchFiles> {
    let episodes = write_episodes(dir, records)?;
    let summary = Summary::of(world, seed, records);
    let summary_path = dir.join(SUMMARY_FILE);
    write_atomic(&summary_path, (serde_json::to_string_pretty(&summary)? + "\n").as_bytes())?;
    Ok(BatchFiles { episodes, summary_path, summary })
}

/// Writes `bytes` to `path` so that readers see the old file or the new one, never a part:
/// a temporary file beside it, synced to disk, renamed over it, and the directory synced.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    // The process and a counter: neither two processes nor two threads share a temporary.
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("{}: cannot write", tmp.display()));
    }
    std::fs::rename(&tmp, path).with_context(|| format!("{}: cannot replace with {}", path.display(), tmp.display()))?;
    // The rename is durable once the directory is; not every file system can sync one.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_episode::{CellKind, EpisodeDetail, PickDetail};

    #[test]
    fn records_round_trip_through_their_line_byte_for_byte() {
        // `celltwin merge` re-serialises parsed rows: that must give the bytes back, floats
        // included (serde_json's float_roundtrip parsing).
        let mut r = EpisodeRecord::new(2, 0x9e37_79b9_7f4a_7c15, "w", CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail::default()));
        for (i, v) in [0.1 + 0.2, 1.0 / 3.0, 2.0f64.sqrt() * 1e-7, std::f64::consts::PI * 1e5, f64::MIN_POSITIVE, 5e-324, 1e-4 / 7.0, 9_007_199_254_740_992.0, -0.0].into_iter().enumerate() {
            r.set_metric(&format!("m{i}_m"), v);
        }
        r.wall_time_s = 0.123_456_789_123;
        let line = serde_json::to_string(&r).expect("serialises");
        let back: EpisodeRecord = serde_json::from_str(&line).expect("parses");
        assert_eq!(serde_json::to_string(&back).expect("serialises"), line);
        assert_eq!(back, r);
    }

    #[test]
    fn an_atomic_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("celltwin-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("f.json");
        write_atomic(&path, b"one").expect("writes");
        write_atomic(&path, b"two").expect("rewrites");
        assert_eq!(std::fs::read(&path).expect("reads"), b"two");
        let names: Vec<String> = std::fs::read_dir(&dir).expect("lists").filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names, ["f.json"]);
        let err = write_atomic(Path::new("/nonexistent/dir/f.json"), b"x").expect_err("no such directory");
        assert!(format!("{err:#}").contains("/nonexistent/dir/.f.json.tmp-"), "{err:#}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
