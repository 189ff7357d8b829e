//! `celltwin run --sample-memory`: the process's resident set size (RSS) after every finished
//! episode, for soak runs. The samples go to `DIR/memory.jsonl` as episodes end and their fit
//! to `DIR/memory.json` (the slope by least squares over the batch's second half, after the
//! allocator and caches have warmed up). RSS is a fact of this process, not of the episodes:
//! it stays out of `episodes.jsonl` and `summary.json`, which do not depend on it.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

/// The samples, as episodes end.
pub const SAMPLES_FILE: &str = "memory.jsonl";
/// Their fit.
pub const FIT_FILE: &str = "memory.json";

/// One sample: after `finished` episodes (the last one `episode`), the RSS.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Sample {
    /// Episodes finished by this process so far.
    pub finished: usize,
    /// The episode that just ended.
    pub episode: usize,
    /// Resident set size, KiB.
    pub rss_kib: u64,
}

/// What the samples say: where RSS started and ended, its peak, and its growth per episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// Samples taken.
    pub samples: usize,
    /// RSS after the first episode, KiB.
    pub first_kib: u64,
    /// RSS after the last, KiB.
    pub last_kib: u64,
    /// The largest sample, KiB.
    pub max_kib: u64,
    /// Least-squares slope of RSS over finished episodes in the second half, KiB per episode
    /// (`None` below 4 samples there).
    pub slope_kib_per_episode: Option<f64>,
    /// The same slope times the second half's episodes: the growth it accounts for, KiB.
    pub growth_second_half_kib: Option<f64>,
}

/// The resident set size of this process now, KiB, from `/proc/self/status` (`None` where
/// there is no such file).
pub fn rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status.lines().find_map(|l| l.strip_prefix("VmRSS:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// Least-squares fit of `samples` (RSS against episodes finished) over their second half.
pub fn fit(samples: &[Sample]) -> Option<Fit> {
    let first = samples.first()?;
    let last = samples.last()?;
    let half = &samples[samples.len() / 2..];
    let slope = (half.len() >= 4).then(|| {
        let n = half.len() as f64;
        let mx = half.iter().map(|s| s.finished as f64).sum::<f64>() / n;
        let my = half.iter().map(|s| s.rss_kib as f64).sum::<f64>() / n;
        let sxy: f64 = half.iter().map(|s| (s.finished as f64 - mx) * (s.rss_kib as f64 - my)).sum();
        let sxx: f64 = half.iter().map(|s| (s.finished as f64 - mx).powi(2)).sum();
        if sxx > 0.0 { sxy / sxx } else { 0.0 }
    });
    let span = half.last().map_or(0, |l| l.finished) - half.first().map_or(0, |f| f.finished);
    Some(Fit {
        samples: samples.len(),
        first_kib: first.rss_kib,
        last_kib: last.rss_kib,
        max_kib: samples.iter().map(|s| s.rss_kib).max().unwrap_or(0),
        slope_kib_per_episode: slope,
        growth_second_half_kib: slope.map(|s| s * span as f64),
    })
}

/// The samples of a running batch, appended to `DIR/memory.jsonl` one by one.
pub struct MemoryLog {
    path: PathBuf,
    file: std::fs::File,
    samples: Vec<Sample>,
}

impl MemoryLog {
    /// Starts `dir/memory.jsonl`; fails where RSS cannot be read (not Linux).
    pub fn create(dir: &Path) -> Result<Self> {
        if rss_kib().is_none() {
            anyhow::bail!("--sample-memory: cannot read this process's resident set size (/proc/self/status has no VmRSS)");
        }
        let path = dir.join(SAMPLES_FILE);
        let file = std::fs::File::create(&path).with_context(|| format!("{}: cannot create", path.display()))?;
        Ok(Self { path, file, samples: Vec::new() })
    }

    /// Samples RSS now, after episode `episode` ended.
    pub fn sample(&mut self, episode: usize) -> Result<()> {
        let s = Sample { finished: self.samples.len() + 1, episode, rss_kib: rss_kib().unwrap_or(0) };
        self.samples.push(s);
        let line = serde_json::to_string(&s)? + "\n";
        self.file.write_all(line.as_bytes()).and_then(|()| self.file.flush()).with_context(|| format!("{}: cannot append", self.path.display()))
    }

    /// Writes the fit to `dir/memory.json` and returns it with its path.
    pub fn finish(self, dir: &Path) -> Result<Option<(Fit, PathBuf)>> {
        let Some(f) = fit(&self.samples) else { return Ok(None) };
        let path = dir.join(FIT_FILE);
        crate::batch_files::write_atomic(&path, (serde_json::to_string_pretty(&f)? + "\n").as_bytes())?;
        Ok(Some((f, path)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(rss: impl Fn(usize) -> u64, n: usize) -> Vec<Sample> {
        (1..=n).map(|k| Sample { finished: k, episode: k - 1, rss_kib: rss(k) }).collect()
    }

    #[test]
    fn a_flat_rss_has_no_slope_and_a_leak_has_its_own() {
        // Warm-up growth in the first half does not count.
        let flat = fit(&samples(|k| if k < 10 { 1000 + 100 * k as u64 } else { 2000 }, 40)).expect("fit");
        assert_eq!(flat.slope_kib_per_episode, Some(0.0));
        assert_eq!((flat.first_kib, flat.last_kib, flat.max_kib), (1100, 2000, 2000));
        let leak = fit(&samples(|k| 5000 + 3 * k as u64, 40)).expect("fit");
        assert!((leak.slope_kib_per_episode.expect("slope") - 3.0).abs() < 1e-9);
        assert!((leak.growth_second_half_kib.expect("growth") - 57.0).abs() < 1e-9);
        assert_eq!(fit(&samples(|_| 1, 3)).map(|f| f.slope_kib_per_episode), Some(None));
        assert_eq!(fit(&[]), None);
    }

    #[test]
    fn this_process_has_a_resident_set() {
        if Path::new("/proc/self/status").exists() {
            assert!(rss_kib().is_some_and(|k| k > 0));
        }
    }
}
