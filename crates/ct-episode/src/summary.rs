//! Batch summaries: `summary.json` and the table printed at the end of a run, the same for
//! every cell (they read the records' common fields and named metrics only).

use std::collections::BTreeMap;

use ct_types::human;
use serde::{Deserialize, Serialize};

use crate::record::{EpisodeRecord, WallProfile};
use crate::seeds::{SeedRole, seed_role};
use crate::stats::wilson_95;

fn development() -> SeedRole {
    SeedRole::Development
}

/// How one named metric spread over a batch.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricSummary {
    /// Episodes that measured it.
    pub count: usize,
    /// Mean over those episodes.
    pub mean: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Sum (for counts such as attempts or parts cleared).
    pub sum: f64,
}

/// A batch summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// World name.
    pub world: String,
    /// Batch seed.
    pub seed: u64,
    /// Whether the seed is a development or an evaluation seed ([`crate::seeds`]).
    #[serde(default = "development")]
    pub seed_role: SeedRole,
    /// The pipelines the episodes ran with (one, unless records of several were summarised).
    #[serde(default)]
    pub pipelines: Vec<String>,
    /// The condition sets the episodes were drawn under.
    #[serde(default)]
    pub condition_sets: Vec<String>,
    /// Episodes run.
    pub episodes: usize,
    /// Successful episodes.
    pub successes: usize,
    /// Success rate.
    pub success_rate: f64,
    /// 95 % Wilson interval of the success rate.
    pub success_rate_95ci: [f64; 2],
    /// Episodes per outcome.
    pub outcomes: BTreeMap<String, usize>,
    /// Failure reasons and how often.
    pub failure_reasons: BTreeMap<String, usize>,
    /// Episodes with at least one collision.
    pub episodes_with_collisions: usize,
    /// Sum of collisions.
    pub collisions: usize,
    /// Every metric the episodes measured.
    pub metrics: BTreeMap<String, MetricSummary>,
    /// Total simulated time, seconds.
    pub sim_time_s: f64,
    /// Total wall time of the episodes, seconds.
    pub wall_time_s: f64,
    /// Total wall time per stage, seconds.
    #[serde(default)]
    pub wall_profile: WallProfile,
}

impl Summary {
    /// Summarises `records` (any order).
    pub fn of(world: &str, seed: u64, records: &[EpisodeRecord]) -> Self {
        let n = records.len();
        let successes = records.iter().filter(|r| r.success).count();
        let (lo, hi) = wilson_95(successes, n);
        let mut outcomes = BTreeMap::new();
        let mut failure_reasons = BTreeMap::new();
        let mut metrics: BTreeMap<String, MetricSummary> = BTreeMap::new();
        // Records in episode order, so that sums are the same whatever order they came in.
        let mut ordered: Vec<&EpisodeRecord> = records.iter().collect();
        ordered.sort_by_key(|r| r.episode);
        for r in &ordered {
            *outcomes.entry(r.outcome.name().to_string()).or_insert(0) += 1;
            if let Some(reason) = &r.failure_reason {
                *failure_reasons.entry(reason.clone()).or_insert(0) += 1;
            }
            for (name, &v) in &r.metrics {
                let m = metrics.entry(name.clone()).or_insert(MetricSummary { count: 0, mean: 0.0, min: f64::INFINITY, max: f64::NEG_INFINITY, sum: 0.0 });
                m.count += 1;
                m.sum += v;
                m.min = m.min.min(v);
                m.max = m.max.max(v);
            }
        }
        for m in metrics.values_mut() {
            m.mean = m.sum / m.count as f64;
        }
        let set = |f: fn(&EpisodeRecord) -> &String| -> Vec<String> {
            let s: std::collections::BTreeSet<String> = ordered.iter().map(|r| f(r).clone()).collect();
            s.into_iter().collect()
        };
        Summary {
            world: world.to_string(),
            seed,
            seed_role: seed_role(seed),
            pipelines: set(|r| &r.pipeline),
            condition_sets: set(|r| &r.condition_set),
            episodes: n,
            successes,
            success_rate: if n > 0 { successes as f64 / n as f64 } else { 0.0 },
            success_rate_95ci: [lo, hi],
            outcomes,
            failure_reasons,
            episodes_with_collisions: records.iter().filter(|r| r.collisions > 0).count(),
            collisions: records.iter().map(|r| r.collisions).sum(),
            metrics,
            sim_time_s: ordered.iter().map(|r| r.sim_time_s).sum(),
            wall_time_s: ordered.iter().map(|r| r.wall_time_s).sum(),
            wall_profile: ordered.iter().fold(WallProfile::default(), |acc, r| acc.add(&r.wall_profile)),
        }
    }

    /// The summary of metric `name`, if any episode measured it.
    pub fn metric(&self, name: &str) -> Option<&MetricSummary> {
        self.metrics.get(name)
    }

    /// The summary as a text table.
    pub fn table(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write as _;
        let _ = writeln!(s, "world        {}", self.world);
        let _ = writeln!(s, "episodes     {} (seed {}: {})", self.episodes, self.seed, self.seed_role);
        let _ = writeln!(s, "pipeline     {}; conditions {}", self.pipelines.join(", "), self.condition_sets.join(", "));
        let _ = writeln!(
            s,
            "success      {}/{} = {:.1} % (95 % CI {:.1}–{:.1} %)",
            self.successes,
            self.episodes,
            100.0 * self.success_rate,
            100.0 * self.success_rate_95ci[0],
            100.0 * self.success_rate_95ci[1]
        );
        let _ = match self.episodes_with_collisions {
            0 => writeln!(s, "collisions   none"),
            n => writeln!(s, "collisions   {} in {}", self.collisions, human::count(n, "episode")),
        };
        let _ = writeln!(s, "outcomes     {}", self.outcomes.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", "));
        for (reason, count) in &self.failure_reasons {
            let _ = writeln!(s, "  {count} × {reason}");
        }
        if !self.metrics.is_empty() {
            let _ = writeln!(s, "metrics      (mean, and min to max where they differ, over the episodes that measured them)");
            for (name, m) in &self.metrics {
                let range = human::metric_range(name, m.min, m.max, 1).map_or(String::new(), |r| format!(" ({r})"));
                let some = if m.count < self.episodes { format!(" in {}", human::count(m.count, "episode")) } else { String::new() };
                let _ = writeln!(s, "  {name:<34} {}{range}{some}", human::metric(name, m.mean, 1));
            }
        }
        if self.wall_time_s > 0.0 {
            let speed = self.sim_time_s / self.wall_time_s;
            let _ = writeln!(s, "time         {} s simulated in {} s of episode wall time ({}× real time)", human::fixed(self.sim_time_s, 1), human::fixed(self.wall_time_s, 2), human::significant(speed, 2));
            let stages: Vec<String> = self.wall_profile.stages().iter().map(|(name, t)| format!("{name} {:.0} %", 100.0 * t / self.wall_time_s)).collect();
            let _ = writeln!(s, "  wall time  {}", stages.join(", "));
        }
        s
    }
}

/// A metric value in the unit its name ends with, scaled for reading: metres as mm with
/// `mm_decimals` decimals, `_deg` in degrees, `_s` in seconds, counts without decimals, never
/// "-0" (`ct_types::human::metric`).
pub fn format_metric(name: &str, v: f64, mm_decimals: usize) -> String {
    human::metric(name, v, mm_decimals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_that_round_to_zero_have_no_sign() {
        assert_eq!(format_metric("grasp_error_z_m", -0.00001, 1), "0.0 mm");
        assert_eq!(format_metric("grasp_error_z_m", -0.0021, 1), "-2.1 mm");
        assert_eq!(format_metric("tilt_deg", -0.001, 1), "0.00°");
        assert_eq!(format_metric("count", -0.0, 1), "0");
    }
    use crate::record::{CellKind, EpisodeDetail, Outcome, PickDetail};

    fn record(k: usize, success: bool, error_m: Option<f64>) -> EpisodeRecord {
        let mut r = EpisodeRecord::new(k, k as u64, "w", CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail::default()));
        r.finish(if success { Outcome::Success } else { Outcome::Missed }, (!success).then(|| "missed".to_string()));
        if let Some(e) = error_m {
            r.set_metric("grasp_position_error_m", e);
        }
        r
    }

    #[test]
    fn metrics_are_summarised_over_the_episodes_that_measured_them() {
        let records = [record(0, true, Some(0.001)), record(1, false, None), record(2, true, Some(0.003))];
        let s = Summary::of("w", 1, &records);
        assert_eq!((s.successes, s.episodes), (2, 3));
        let m = s.metric("grasp_position_error_m").expect("measured");
        assert_eq!(m.count, 2);
        assert!((m.mean - 0.002).abs() < 1e-12 && m.min == 0.001 && m.max == 0.003);
        assert_eq!(s.outcomes.get("missed"), Some(&1));
        assert!(s.table().contains("2.0 mm (1.0 to 3.0 mm) in 2 episodes"), "{}", s.table());
    }

    #[test]
    fn the_summary_does_not_depend_on_record_order() {
        let a = [record(0, true, Some(0.1)), record(1, true, Some(0.2)), record(2, false, Some(0.3))];
        let b = [a[2].clone(), a[0].clone(), a[1].clone()];
        assert_eq!(Summary::of("w", 1, &a), Summary::of("w", 1, &b));
    }
}
