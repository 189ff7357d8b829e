//! Per-episode scores and batch summaries. This is the one module that holds perception's
//! output and the ground truth side by side.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::stats::wilson_95;

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The intended part was lifted at least 10 cm and held for 2 s.
    Success,
    /// Another part was picked.
    WrongPart,
    /// The gripper closed on nothing, or the part was not lifted.
    Missed,
    /// The part was lifted, then slipped out during the hold.
    Dropped,
    /// Recognition did not find the requested part.
    NotFound,
    /// No collision-free, reachable grasp could be planned.
    Unreachable,
    /// The cell failed before the grasp (a sensor or vision error).
    Error,
}

/// One episode's result: a row of `episodes.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Episode index in its batch.
    pub episode: usize,
    /// The episode's seed (derived from the batch seed and the index).
    pub seed: u64,
    /// World name.
    pub world: String,
    /// The task, e.g. `pick rounded_square`.
    pub task: String,
    /// The part asked for.
    pub target: String,
    /// Whether the episode succeeded.
    pub success: bool,
    /// How it ended.
    pub outcome: Outcome,
    /// Why it failed, in words (`None` on success).
    pub failure_reason: Option<String>,
    /// Robot contacts with the table or with parts other than the grasped one (fingers on the
    /// intended part are the grasp, not a collision).
    pub collisions: usize,
    /// The distinct bodies the robot collided with.
    pub collision_pairs: Vec<String>,
    /// The part that ended up in the gripper, if any.
    pub picked: Option<String>,
    /// Class recognition gave the chosen object.
    pub recognized: Option<String>,
    /// Fuzzy ARTMAP confidence of the chosen object, [0, 1].
    pub recognition_confidence: Option<f64>,
    /// Objects the camera segmented.
    pub objects_seen: usize,
    /// Distance between the planned grasp point and the true one, metres.
    pub grasp_position_error_m: Option<f64>,
    /// The same error per axis of the robot base frame (planned − true), metres.
    pub grasp_error_xyz_m: Option<[f64; 3]>,
    /// Height the intended part was lifted above its start, metres.
    pub lift_height_m: f64,
    /// Time the intended part stayed lifted at least 10 cm, seconds.
    pub held_s: f64,
    /// Simulated duration, seconds.
    pub sim_time_s: f64,
    /// Wall-clock duration, seconds (with `wall_profile`, the only fields that are not a
    /// function of the seed).
    pub wall_time_s: f64,
    /// Where the wall time went.
    #[serde(default)]
    pub wall_profile: WallProfile,
}

/// Wall-clock seconds an episode spent per stage. Measurement, not result: it varies from run
/// to run and is zeroed by [`EpisodeRecord::deterministic`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WallProfile {
    /// Building the world and laying out the parts.
    pub setup_s: f64,
    /// Rendering the stereo pair (rasterising, shading, shadows, sensor noise).
    pub render_s: f64,
    /// Recognition: stereo matching, segmentation, descriptors, Fuzzy ARTMAP.
    pub perception_s: f64,
    /// Grasp choice, IK and trajectory planning.
    pub planning_s: f64,
    /// Physics steps with the servo commands and contact bookkeeping.
    pub physics_s: f64,
    /// Observer hooks (snapshots for a recorder).
    pub observe_s: f64,
}

impl WallProfile {
    /// The stages as (name, seconds), in episode order.
    pub fn stages(&self) -> [(&'static str, f64); 6] {
        [
            ("setup", self.setup_s),
            ("render", self.render_s),
            ("perception", self.perception_s),
            ("planning", self.planning_s),
            ("physics", self.physics_s),
            ("observe", self.observe_s),
        ]
    }

    /// The sum of two profiles.
    pub fn add(&self, other: &WallProfile) -> WallProfile {
        WallProfile {
            setup_s: self.setup_s + other.setup_s,
            render_s: self.render_s + other.render_s,
            perception_s: self.perception_s + other.perception_s,
            planning_s: self.planning_s + other.planning_s,
            physics_s: self.physics_s + other.physics_s,
            observe_s: self.observe_s + other.observe_s,
        }
    }
}

impl EpisodeRecord {
    /// The record without its wall time: what must be identical between two runs of a seed.
    pub fn deterministic(&self) -> EpisodeRecord {
        EpisodeRecord { wall_time_s: 0.0, wall_profile: WallProfile::default(), ..self.clone() }
    }
}

/// A batch summary: `summary.json` and the table printed at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// World name.
    pub world: String,
    /// Batch seed.
    pub seed: u64,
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
    /// Mean grasp position error over episodes that planned a grasp, metres.
    pub mean_grasp_position_error_m: Option<f64>,
    /// Mean recognition confidence.
    pub mean_recognition_confidence: Option<f64>,
    /// Total simulated time, seconds.
    pub sim_time_s: f64,
    /// Total wall time of the episodes, seconds.
    pub wall_time_s: f64,
    /// Total wall time per stage, seconds.
    #[serde(default)]
    pub wall_profile: WallProfile,
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

impl Summary {
    /// Summarises `records` (any order).
    pub fn of(world: &str, seed: u64, records: &[EpisodeRecord]) -> Self {
        let n = records.len();
        let successes = records.iter().filter(|r| r.success).count();
        let (lo, hi) = wilson_95(successes, n);
        let mut outcomes = BTreeMap::new();
        let mut failure_reasons = BTreeMap::new();
        for r in records {
            *outcomes.entry(serde_json::to_value(r.outcome).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()).or_insert(0) += 1;
            if let Some(reason) = &r.failure_reason {
                *failure_reasons.entry(reason.clone()).or_insert(0) += 1;
            }
        }
        Summary {
            world: world.to_string(),
            seed,
            episodes: n,
            successes,
            success_rate: if n > 0 { successes as f64 / n as f64 } else { 0.0 },
            success_rate_95ci: [lo, hi],
            outcomes,
            failure_reasons,
            episodes_with_collisions: records.iter().filter(|r| r.collisions > 0).count(),
            collisions: records.iter().map(|r| r.collisions).sum(),
            mean_grasp_position_error_m: mean(records.iter().filter_map(|r| r.grasp_position_error_m)),
            mean_recognition_confidence: mean(records.iter().filter_map(|r| r.recognition_confidence)),
            sim_time_s: records.iter().map(|r| r.sim_time_s).sum(),
            wall_time_s: records.iter().map(|r| r.wall_time_s).sum(),
            wall_profile: records.iter().fold(WallProfile::default(), |acc, r| acc.add(&r.wall_profile)),
        }
    }

    /// The summary as a text table.
    pub fn table(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write as _;
        let _ = writeln!(s, "world        {}", self.world);
        let _ = writeln!(s, "episodes     {} (seed {})", self.episodes, self.seed);
        let _ = writeln!(
            s,
            "success      {}/{} = {:.1} % (95 % CI {:.1}–{:.1} %)",
            self.successes,
            self.episodes,
            100.0 * self.success_rate,
            100.0 * self.success_rate_95ci[0],
            100.0 * self.success_rate_95ci[1]
        );
        let _ = writeln!(s, "collisions   {} in {} episodes", self.collisions, self.episodes_with_collisions);
        if let Some(e) = self.mean_grasp_position_error_m {
            let _ = writeln!(s, "grasp error  {:.1} mm mean", e * 1000.0);
        }
        if let Some(c) = self.mean_recognition_confidence {
            let _ = writeln!(s, "confidence   {c:.3} mean");
        }
        let _ = writeln!(s, "outcomes     {}", self.outcomes.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", "));
        for (reason, count) in &self.failure_reasons {
            let _ = writeln!(s, "  {count} × {reason}");
        }
        if self.wall_time_s > 0.0 {
            let _ = writeln!(s, "time         {:.1} s simulated in {:.2} s of episode wall time ({:.0}× real time)", self.sim_time_s, self.wall_time_s, self.sim_time_s / self.wall_time_s);
            let stages: Vec<String> = self.wall_profile.stages().iter().map(|(name, t)| format!("{name} {:.0} %", 100.0 * t / self.wall_time_s)).collect();
            let _ = writeln!(s, "  wall time  {}", stages.join(", "));
        }
        s
    }
}
