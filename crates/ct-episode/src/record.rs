//! What one episode reports: the [`EpisodeRecord`], one row of `episodes.jsonl`, the same
//! type for every cell.
//!
//! A record has the fields every cell shares (task, outcome, collisions, times), every number
//! the episode measured under a name in [`EpisodeRecord::metrics`] (what batch summaries and
//! comparisons read, whatever the cell), and the cell's own structured account in
//! [`EpisodeRecord::detail`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The three cells of the twin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellKind {
    /// The KR16 stereo recognition cell: pick the asked-for look-alike part.
    Kr16Stereo,
    /// The bin-picking cell: empty a heap through active depth from defocus.
    BinPicking,
    /// The Meka conveyor cell: track a cylinder on a belt without touching the belt.
    MekaConveyor,
}

impl CellKind {
    /// The cell's name as written in records and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CellKind::Kr16Stereo => "kr16_stereo",
            CellKind::BinPicking => "bin_picking",
            CellKind::MekaConveyor => "meka_conveyor",
        }
    }
}

impl std::fmt::Display for CellKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How an episode (or one pick attempt of a bin-picking episode) ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The cell's task was done: the intended part lifted and held (KR16), the bin emptied
    /// (bin picking), every target tracked without touching the belt (Meka).
    Success,
    /// Another part was picked.
    WrongPart,
    /// The gripper closed on nothing, or the part was not lifted.
    Missed,
    /// The part was lifted, then slipped out.
    Dropped,
    /// Recognition did not find the requested part.
    NotFound,
    /// No collision-free, reachable grasp could be planned.
    Unreachable,
    /// The cell refused to act (nothing recognised well enough to pick).
    Refused,
    /// The robot (or its payload) struck something it must not touch.
    Collision,
    /// The task was not finished: parts left in the bin after the attempts allowed.
    Incomplete,
    /// A tracking target was not followed closely enough.
    Lost,
    /// The cell stopped the robot where it was on something it detected (an implausible
    /// encoder reading, no sensor frames): a safe stop, not a success.
    Stopped,
    /// The cell failed before it could act (a sensor or vision error).
    Error,
}

impl Outcome {
    /// The outcome's name as written in records.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::WrongPart => "wrong_part",
            Outcome::Missed => "missed",
            Outcome::Dropped => "dropped",
            Outcome::NotFound => "not_found",
            Outcome::Unreachable => "unreachable",
            Outcome::Refused => "refused",
            Outcome::Collision => "collision",
            Outcome::Incomplete => "incomplete",
            Outcome::Lost => "lost",
            Outcome::Stopped => "stopped",
            Outcome::Error => "error",
        }
    }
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
    /// Which cell ran it.
    pub cell: CellKind,
    /// The pipeline (the cell's tunables) it ran with: the pipeline's name.
    #[serde(default = "default_pipeline")]
    pub pipeline: String,
    /// The named set of perturbed conditions its world was drawn under.
    #[serde(default = "default_condition_set")]
    pub condition_set: String,
    /// The values its conditions drew, by name (empty under `nominal`).
    #[serde(default)]
    pub conditions: BTreeMap<String, f64>,
    /// The task, e.g. `pick rounded_square`.
    pub task: String,
    /// Whether the episode succeeded.
    pub success: bool,
    /// How it ended.
    pub outcome: Outcome,
    /// Why it failed, in words (`None` on success).
    pub failure_reason: Option<String>,
    /// Collision events of the robot with what it must not touch (contacts that start; the
    /// gripper on the part it grasps is the grasp, not a collision).
    pub collisions: usize,
    /// The distinct `robot/link - body` pairs that collided.
    pub collision_pairs: Vec<String>,
    /// Every number the episode measured, by name (SI units, the unit in the name's suffix).
    /// Summaries and comparisons read these, whatever the cell.
    pub metrics: BTreeMap<String, f64>,
    /// The cell's own account of the episode.
    pub detail: EpisodeDetail,
    /// Simulated duration, seconds.
    pub sim_time_s: f64,
    /// Wall-clock duration, seconds (with `wall_profile`, the only fields that are not a
    /// function of the seed).
    pub wall_time_s: f64,
    /// Where the wall time went.
    #[serde(default)]
    pub wall_profile: WallProfile,
    /// The fault set the episode ran under (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_set: Option<String>,
    /// The faults that fired, when, and what they did (absent: none fired).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<crate::faults::FaultEvent>,
}

fn default_pipeline() -> String {
    "default".to_string()
}

fn default_condition_set() -> String {
    "nominal".to_string()
}

impl EpisodeRecord {
    /// A record of episode `episode` that has not run yet: outcome `error`, no metrics.
    pub fn new(episode: usize, seed: u64, world: &str, cell: CellKind, detail: EpisodeDetail) -> Self {
        Self {
            episode,
            seed,
            world: world.to_string(),
            cell,
            pipeline: default_pipeline(),
            condition_set: default_condition_set(),
            conditions: BTreeMap::new(),
            task: String::new(),
            success: false,
            outcome: Outcome::Error,
            failure_reason: None,
            collisions: 0,
            collision_pairs: Vec::new(),
            metrics: BTreeMap::new(),
            detail,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            wall_profile: WallProfile::default(),
            fault_set: None,
            faults: Vec::new(),
        }
    }

    /// The record without its wall time: what must be identical between two runs of a seed.
    pub fn deterministic(&self) -> EpisodeRecord {
        EpisodeRecord { wall_time_s: 0.0, wall_profile: WallProfile::default(), ..self.clone() }
    }

    /// The metric `name`, if the episode measured it.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics.get(name).copied()
    }

    /// Sets the metric `name` (non-finite values are not recorded: JSON has no NaN).
    pub fn set_metric(&mut self, name: &str, value: f64) {
        if value.is_finite() {
            self.metrics.insert(name.to_string(), value);
        }
    }

    /// Ends the record with `outcome` and its reason; `success` follows the outcome.
    pub fn finish(&mut self, outcome: Outcome, reason: Option<String>) {
        self.outcome = outcome;
        self.success = outcome == Outcome::Success;
        self.failure_reason = reason;
    }

    /// Scores the physics itself at the episode's end: `parts_through_geometry` counts the
    /// parts `world` holds inside a fixture or below them all. Any makes the episode an
    /// `error` (its score would count a part that physics lost), naming them.
    pub fn check_parts_lost(&mut self, world: &ct_physics::SimWorld) {
        let lost = world.parts_through_geometry();
        self.set_metric("parts_through_geometry", lost.len() as f64);
        if !lost.is_empty() {
            let what: Vec<String> = lost.iter().map(|l| format!("{} {} (centre {:.3}, {:.3}, {:.3})", l.name, l.place, l.centre[0], l.centre[1], l.centre[2])).collect();
            let was = format!("{:?}{}", self.outcome, self.failure_reason.as_deref().map(|r| format!(": {r}")).unwrap_or_default());
            self.finish(Outcome::Error, Some(format!("the physics lost {} parts through geometry: {}; the episode would have scored {was}", lost.len(), what.join("; "))));
        }
    }
}

/// The cell-specific part of a record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EpisodeDetail {
    /// A single pick (KR16 cell).
    Pick(PickDetail),
    /// A sequence of picks that empties a bin.
    Bin(BinDetail),
    /// Tracking of targets on a conveyor.
    Tracking(TrackingDetail),
}

/// What a single pick was about.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PickDetail {
    /// The part asked for.
    pub target: String,
    /// The part that ended up in the gripper, if any.
    pub picked: Option<String>,
    /// Class recognition gave the chosen object.
    pub recognized: Option<String>,
}

/// One pick attempt of a bin-picking episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Attempt index in the episode.
    pub attempt: usize,
    /// How it ended.
    pub outcome: Outcome,
    /// Why it failed, if it did.
    pub failure_reason: Option<String>,
    /// The class recognition gave the chosen surface.
    pub recognized: Option<String>,
    /// The part (body name) the cell meant to pick, by ground truth (the body under the
    /// planned grasp point), if any.
    pub intended: Option<String>,
    /// The part that left the bin, if any.
    pub picked: Option<String>,
    /// Numbers of this attempt (grasp error, rotation error, clearance...).
    pub metrics: BTreeMap<String, f64>,
    /// Simulated time at the end of the attempt, seconds.
    pub end_time_s: f64,
}

/// A bin-picking episode: its attempts.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BinDetail {
    /// Parts in the bin at the start.
    pub parts_at_start: usize,
    /// Parts placed in the out-tray.
    pub parts_cleared: usize,
    /// Every attempt in order.
    pub attempts: Vec<Attempt>,
    /// The parts left in the bin at the end, with the tilt of their base's normal from the
    /// vertical (a prism standing on its side is at 90°).
    #[serde(default)]
    pub left_in_bin: Vec<String>,
    /// Grips the cup's vacuum sensor saw lost while carrying (each attempt is `dropped`; the
    /// cell let go, backed off and looked again).
    #[serde(default)]
    pub drops_detected: usize,
}

/// A tracking episode: what was tracked.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackingDetail {
    /// Controller name (`mpc` or `ik`).
    pub controller: String,
    /// Objects that arrived on the belt, by kind, in order.
    pub arrivals: Vec<String>,
    /// The belt and frame bodies the arm must not touch.
    pub obstacles: Vec<String>,
    /// Every cylinder that came within reach, in the order it arrived.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub targets: Vec<TargetInReach>,
}

/// One cylinder that came within the arm's reach during a tracking episode (ground truth).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TargetInReach {
    /// Its place in `arrivals`.
    pub arrival: usize,
    /// When its stand-off point first came within reach, seconds.
    pub entered_s: f64,
    /// How long its stand-off point was within reach, seconds.
    pub in_reach_s: f64,
    /// ... of which the cell was tracking no other cylinder, seconds.
    pub free_in_reach_s: f64,
    /// How long the cell's reference followed it, seconds.
    pub tracked_s: f64,
    /// Seconds from entering reach to the hand within 2 cm of its stand-off point (`None`:
    /// never).
    pub acquired_after_s: Option<f64>,
}

/// Wall-clock seconds an episode spent per stage. Measurement, not result: it varies from run
/// to run and is zeroed by [`EpisodeRecord::deterministic`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WallProfile {
    /// Building the world and laying out the parts.
    pub setup_s: f64,
    /// Rendering sensor frames (rasterising, shading, shadows, sensor noise).
    pub render_s: f64,
    /// Recognition.
    pub perception_s: f64,
    /// Grasp choice, IK, trajectory planning, control solves.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_round_trips_through_json_with_its_detail() {
        let mut r = EpisodeRecord::new(3, 42, "kr16_stereo", CellKind::Kr16Stereo, EpisodeDetail::Pick(PickDetail { target: "cube".into(), ..Default::default() }));
        r.set_metric("grasp_position_error_m", 0.002);
        r.set_metric("nan_is_dropped", f64::NAN);
        r.finish(Outcome::Success, None);
        let line = serde_json::to_string(&r).expect("serialises");
        assert!(line.contains("\"kind\":\"pick\"") && line.contains("\"cell\":\"kr16_stereo\""), "{line}");
        let back: EpisodeRecord = serde_json::from_str(&line).expect("parses");
        assert_eq!(back, r);
        assert!(back.success);
        assert_eq!(back.metric("nan_is_dropped"), None);
    }

    #[test]
    fn outcome_names_match_their_serialisation() {
        for o in [Outcome::Success, Outcome::WrongPart, Outcome::Missed, Outcome::Dropped, Outcome::NotFound, Outcome::Unreachable, Outcome::Refused, Outcome::Collision, Outcome::Incomplete, Outcome::Lost, Outcome::Stopped, Outcome::Error] {
            assert_eq!(serde_json::to_value(o).expect("serialises"), serde_json::Value::String(o.name().to_string()));
        }
    }
}
