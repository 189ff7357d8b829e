//! Perturbed conditions: what a cell is tested under, drawn per episode from its seed.
//!
//! A cell is calibrated and trained once per batch under the world as installed; each
//! episode then runs in a copy of the world changed by a draw from a [`ConditionSet`]:
//! lighting (the KR16 paper's days and times of day, or dimmer and ambient changes), the table
//! tilted, the camera moved along its axis (re-measured: the cell's camera estimate moves
//! with it, so this tests recognition at another scale, not calibration), an error in the
//! cell's hand–eye estimate, joint encoder offsets (the joints sit off what the controller
//! believes), surface albedo, sensor noise, belt speed, part-size and part-albedo tolerances
//! (every part of the episode made larger or smaller and lighter or darker), the right
//! stereo camera's residual rotation after rectification. The cell is never told: its
//! calibration and training stay the installed ones. One condition is an error in what the
//! cell was told rather than in the world: the intrinsics error (focal length and principal
//! point of the calibration perception is given differ from the true camera's). Each record
//! carries the set's name and every value drawn ([`Drawn`]).
//!
//! Named sets: `nominal` (nothing changes), `paper-table-3` (the KR16 paper's test plan:
//! 3 days × 3 times of day, and either the table sloped 10–25° or the camera 10–40 % closer,
//! as its Table 3), `shop-floor` (every cell: what a production floor does to a cell that was
//! installed under ideal conditions). A TOML file defines others (see [`ConditionSet`]).

mod apply;

use std::collections::BTreeMap;
use std::path::Path;

use std::sync::Arc;

use ct_scene::WorldSpec;
use ct_types::sensor::SensorConfig;
use ct_types::{Iso3, stream_rng};
use rand::RngExt;
use serde::{Deserialize, Serialize};

pub use apply::Perturbed;
pub(crate) use apply::scale_noise;

use crate::record::{CellKind, EpisodeDetail, EpisodeRecord, Outcome};

/// A range `[lo, hi]` drawn uniformly (`lo == hi`: fixed).
pub type Range = [f64; 2];

/// How the lighting changes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightingChange {
    /// As installed (only `light_scale` and `ambient_scale` apply).
    #[default]
    Installed,
    /// The KR16 paper's days and times of day (09:00, 13:00, 18:00), drawn per episode.
    TimesOfDay,
}

/// The ranges episodes are drawn from. Every field defaults to "no change".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConditionSet {
    /// Name, written in every record.
    pub name: String,
    /// Lighting: installed, or the paper's times of day.
    pub lighting: LightingChange,
    /// Factor on every light's intensity.
    pub light_scale: Range,
    /// Factor on the ambient light.
    pub ambient_scale: Range,
    /// Table slope about its x axis, degrees (KR16 and bin cells: the table under the parts).
    pub table_slope_deg: Range,
    /// The camera moved this fraction of its distance closer along its axis (negative:
    /// farther), re-measured.
    pub camera_closer: Range,
    /// Probability that an episode is a "slope" episode rather than a "scale" one when both
    /// ranges are set (the paper varied one at a time); 0.5 by default.
    pub slope_or_scale: f64,
    /// Standard deviation of the hand–eye estimate's position error, metres (per axis).
    pub hand_eye_error_m: f64,
    /// Standard deviation of the hand–eye estimate's rotation error, degrees (per axis).
    pub hand_eye_error_deg: f64,
    /// Each arm joint's encoder offset, drawn in ±this, degrees.
    pub joint_offset_deg: f64,
    /// Factor on the albedo of tables, bins and the belt.
    pub albedo_scale: Range,
    /// Factor on the sensor's noise.
    pub noise_scale: Range,
    /// Factor on the belt speed (Meka cell).
    pub belt_speed_scale: Range,
    /// Factor on every part's size about its origin (a manufacturing tolerance; mass scales
    /// with volume).
    pub part_scale: Range,
    /// Factor on every part's albedo.
    pub part_albedo_scale: Range,
    /// Relative error of the focal length (fx and fy alike) in the calibration perception is
    /// given, drawn in ±this.
    pub focal_error: f64,
    /// Error of each coordinate of the principal point in that calibration, pixels, drawn in
    /// ±this.
    pub principal_point_error_px: f64,
    /// Stereo pair (KR16): the right camera's residual rotation after rectification, each
    /// axis drawn in ±this, degrees; perception assumes a perfectly rectified pair.
    pub rectification_error_deg: f64,
}

impl Default for ConditionSet {
    fn default() -> Self {
        Self {
            name: "nominal".into(),
            lighting: LightingChange::Installed,
            light_scale: [1.0, 1.0],
            ambient_scale: [1.0, 1.0],
            table_slope_deg: [0.0, 0.0],
            camera_closer: [0.0, 0.0],
            slope_or_scale: 0.5,
            hand_eye_error_m: 0.0,
            hand_eye_error_deg: 0.0,
            joint_offset_deg: 0.0,
            albedo_scale: [1.0, 1.0],
            noise_scale: [1.0, 1.0],
            belt_speed_scale: [1.0, 1.0],
            part_scale: [1.0, 1.0],
            part_albedo_scale: [1.0, 1.0],
            focal_error: 0.0,
            principal_point_error_px: 0.0,
            rectification_error_deg: 0.0,
        }
    }
}

/// The named sets.
pub const NAMED: [&str; 3] = ["nominal", "paper-table-3", "shop-floor"];

impl ConditionSet {
    /// The named set `name`.
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "nominal" => Some(Self::default()),
            "paper-table-3" => Some(Self {
                name: name.into(),
                lighting: LightingChange::TimesOfDay,
                table_slope_deg: [10.0, 25.0],
                camera_closer: [0.10, 0.40],
                ..Self::default()
            }),
            "shop-floor" => Some(Self {
                name: name.into(),
                light_scale: [0.7, 1.3],
                ambient_scale: [0.5, 2.0],
                table_slope_deg: [0.0, 2.0],
                camera_closer: [-0.02, 0.02],
                slope_or_scale: 1.0,
                hand_eye_error_m: 0.001,
                hand_eye_error_deg: 0.1,
                joint_offset_deg: 0.05,
                albedo_scale: [0.85, 1.15],
                noise_scale: [1.0, 2.0],
                belt_speed_scale: [0.9, 1.1],
                part_scale: [0.99, 1.01],
                part_albedo_scale: [0.9, 1.1],
                focal_error: 0.005,
                principal_point_error_px: 2.0,
                rectification_error_deg: 0.03,
                ..Self::default()
            }),
            _ => None,
        }
    }

    /// A named set, or a TOML file defining one.
    pub fn resolve(which: &str) -> Result<Self, String> {
        if let Some(s) = Self::named(which) {
            return Ok(s);
        }
        let path = Path::new(which);
        if !path.is_file() {
            return Err(format!("{which}: not a named condition set ({}) nor a file", NAMED.join(", ")));
        }
        let text = std::fs::read_to_string(path).map_err(|e| format!("{which}: cannot read: {e}"))?;
        Self::parse(which, &text)
    }

    /// A condition set from TOML `text` (from `file`, for messages).
    pub fn parse(file: &str, text: &str) -> Result<Self, String> {
        let de = toml::Deserializer::parse(text).map_err(|e| format!("{file}: {}", e.message().trim()))?;
        let set: Self = serde_path_to_error::deserialize(de).map_err(|e| format!("{file}: field `{}`: {}", e.path(), e.inner().message().trim()))?;
        set.validate().map_err(|(field, m)| format!("{file}: field `{field}`: {m}"))?;
        Ok(set)
    }

    /// Range checks: `Err((field, message))`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let name_ok = !self.name.is_empty() && self.name.len() <= 64 && self.name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.+".contains(c));
        if !name_ok {
            return Err(("name".into(), format!("{:?}: 1-64 characters of A-Z a-z 0-9 - _ . +", self.name)));
        }
        let range = |field: &str, r: Range, lo: f64, hi: f64| {
            if r.iter().all(|v| v.is_finite() && *v >= lo && *v <= hi) && r[0] <= r[1] { Ok(()) } else { Err((field.to_string(), format!("{r:?}: [low, high] within [{lo}, {hi}]"))) }
        };
        range("light_scale", self.light_scale, 0.0, 10.0)?;
        range("ambient_scale", self.ambient_scale, 0.0, 10.0)?;
        range("table_slope_deg", self.table_slope_deg, 0.0, 30.0)?;
        range("camera_closer", self.camera_closer, -0.5, 0.6)?;
        range("albedo_scale", self.albedo_scale, 0.0, 2.0)?;
        range("noise_scale", self.noise_scale, 0.0, 20.0)?;
        range("belt_speed_scale", self.belt_speed_scale, 0.0, 3.0)?;
        range("part_scale", self.part_scale, 0.5, 2.0)?;
        range("part_albedo_scale", self.part_albedo_scale, 0.0, 2.0)?;
        let scalar = |field: &str, v: f64, hi: f64| if v.is_finite() && (0.0..=hi).contains(&v) { Ok(()) } else { Err((field.to_string(), format!("{v}: in [0, {hi}]"))) };
        scalar("slope_or_scale", self.slope_or_scale, 1.0)?;
        scalar("hand_eye_error_m", self.hand_eye_error_m, 0.05)?;
        scalar("hand_eye_error_deg", self.hand_eye_error_deg, 5.0)?;
        scalar("joint_offset_deg", self.joint_offset_deg, 5.0)?;
        scalar("focal_error", self.focal_error, 0.2)?;
        scalar("principal_point_error_px", self.principal_point_error_px, 50.0)?;
        scalar("rectification_error_deg", self.rectification_error_deg, 2.0)
    }

    /// Whether nothing changes.
    pub fn is_nominal(&self) -> bool {
        ConditionSet { name: self.name.clone(), ..Self::default() } == *self
    }

    /// The conditions of the episode seeded `episode_seed`.
    pub fn draw(&self, episode_seed: u64) -> Drawn {
        let mut rng = stream_rng(episode_seed, "conditions");
        let mut u = |r: Range| if r[0] == r[1] { r[0] } else { rng.random_range(r[0]..=r[1]) };
        let light_scale = u(self.light_scale);
        let ambient_scale = u(self.ambient_scale);
        let slope = u(self.table_slope_deg);
        let closer = u(self.camera_closer);
        let albedo_scale = u(self.albedo_scale);
        let noise_scale = u(self.noise_scale);
        let belt_speed_scale = u(self.belt_speed_scale);
        let both = self.table_slope_deg != [0.0, 0.0] && self.camera_closer != [0.0, 0.0];
        let mut rng = stream_rng(episode_seed, "conditions/choice");
        let (slope, closer) = if both && self.slope_or_scale < 1.0 {
            if rng.random_bool(self.slope_or_scale) { (slope, 0.0) } else { (0.0, closer) }
        } else {
            (slope, closer)
        };
        let (day, time) = match self.lighting {
            LightingChange::Installed => (None, None),
            LightingChange::TimesOfDay => (Some(rng.random_range(0..3usize)), Some(rng.random_range(0..3usize))),
        };
        let mut normal = |sigma: f64| {
            // Box–Muller from the stream: three independent normals.
            [0; 3].map(|_| {
                let a: f64 = rng.random_range(f64::EPSILON..1.0);
                let b: f64 = rng.random_range(0.0..1.0);
                sigma * (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
            })
        };
        let hand_eye_m = normal(self.hand_eye_error_m);
        let hand_eye_deg = normal(self.hand_eye_error_deg);
        let mut rng = stream_rng(episode_seed, "conditions/joints");
        let joint_offsets_deg: Vec<f64> = (0..16).map(|_| if self.joint_offset_deg > 0.0 { rng.random_range(-self.joint_offset_deg..=self.joint_offset_deg) } else { 0.0 }).collect();
        // Streams of their own, so the draws above stay what they were before these existed.
        let mut rng = stream_rng(episode_seed, "conditions/tolerances");
        let mut u = |r: Range| if r[0] == r[1] { r[0] } else { rng.random_range(r[0]..=r[1]) };
        let part_scale = u(self.part_scale);
        let part_albedo_scale = u(self.part_albedo_scale);
        let mut rng = stream_rng(episode_seed, "conditions/intrinsics");
        let mut pm = |h: f64| if h > 0.0 { rng.random_range(-h..=h) } else { 0.0 };
        let focal_error = pm(self.focal_error);
        let principal_point_px = [pm(self.principal_point_error_px), pm(self.principal_point_error_px)];
        let rectification_deg = [0; 3].map(|_| pm(self.rectification_error_deg));
        Drawn {
            set: self.name.clone(),
            day,
            time,
            light_scale,
            ambient_scale,
            slope_deg: slope,
            camera_closer: closer,
            hand_eye_m,
            hand_eye_deg,
            joint_offsets_deg,
            albedo_scale,
            noise_scale,
            belt_speed_scale,
            part_scale,
            part_albedo_scale,
            intrinsics: IntrinsicsError { focal: focal_error, principal_point_px },
            rectification_deg,
        }
    }
}

/// What running under conditions needs of a prepared cell: its world, its sensor and its
/// camera estimate, to be replaced in a per-episode copy.
pub(crate) trait UnderConditions: Clone {
    /// Which cell it is.
    fn cell_kind(&self) -> CellKind;
    /// The name of the pipeline it was prepared with.
    fn pipeline_name(&self) -> &str;
    /// The world, the sensor and the estimated camera pose in the robot base frame.
    fn parts_mut(&mut self) -> (&mut Arc<WorldSpec>, &mut SensorConfig, &mut Iso3);
    /// Gives perception the intrinsics it believes under `error` (the true camera unchanged).
    fn believe_intrinsics(&mut self, error: &IntrinsicsError) -> Result<(), String>;
}

/// Runs episode `index` of `cell` under a draw from `set`: `run` gets the cell as it is in
/// that episode; the record is given the pipeline's name, the set's name and what was drawn.
pub(crate) fn run_under<C: UnderConditions>(cell: &C, set: &ConditionSet, index: usize, batch_seed: u64, run: impl FnOnce(&C) -> EpisodeRecord) -> EpisodeRecord {
    let seed = crate::batch::episode_seed(batch_seed, index);
    let mut record = if set.is_nominal() {
        run(cell)
    } else {
        let drawn = set.draw(seed);
        let mut copy = cell.clone();
        let (world, sensor, estimate) = copy.parts_mut();
        match drawn.apply(cell.cell_kind(), world, sensor, estimate, seed) {
            Ok(p) => {
                let name = p.world.name.clone();
                *world = p.world;
                *sensor = p.sensor;
                *estimate = p.base_from_camera;
                match copy.believe_intrinsics(&p.applied.intrinsics) {
                    Ok(()) => {
                        let mut r = run(&copy);
                        r.conditions = p.applied.to_map();
                        r
                    }
                    Err(e) => failed(cell.cell_kind(), index, seed, &name, &set.name, &e),
                }
            }
            Err(e) => failed(cell.cell_kind(), index, seed, &world.name, &set.name, &e),
        }
    };
    record.pipeline = cell.pipeline_name().to_string();
    record.condition_set = set.name.clone();
    record
}

/// The record of an episode whose conditions could not be applied.
fn failed(kind: CellKind, index: usize, seed: u64, world: &str, set: &str, e: &str) -> EpisodeRecord {
    let detail = match kind {
        CellKind::Kr16Stereo => EpisodeDetail::Pick(Default::default()),
        CellKind::BinPicking => EpisodeDetail::Bin(Default::default()),
        CellKind::MekaConveyor => EpisodeDetail::Tracking(Default::default()),
    };
    let mut r = EpisodeRecord::new(index, seed, world, kind, detail);
    r.finish(Outcome::Error, Some(format!("conditions {set:?}: {e}")));
    r
}

/// The conditions one episode drew.
#[derive(Clone, Debug, PartialEq)]
pub struct Drawn {
    /// The set's name.
    pub set: String,
    /// Test day (0–2) of the paper's lighting, if drawn.
    pub day: Option<usize>,
    /// Time of day (0 = 09:00, 1 = 13:00, 2 = 18:00), if drawn.
    pub time: Option<usize>,
    /// Factor on the lights.
    pub light_scale: f64,
    /// Factor on the ambient light.
    pub ambient_scale: f64,
    /// Table slope, degrees.
    pub slope_deg: f64,
    /// Camera moved this fraction closer.
    pub camera_closer: f64,
    /// Hand–eye position error, metres (camera frame axes).
    pub hand_eye_m: [f64; 3],
    /// Hand–eye rotation error, degrees (about the camera's axes).
    pub hand_eye_deg: [f64; 3],
    /// Encoder offset of the arm's moving joints in chain order, degrees.
    pub joint_offsets_deg: Vec<f64>,
    /// Factor on surface albedo.
    pub albedo_scale: f64,
    /// Factor on sensor noise.
    pub noise_scale: f64,
    /// Factor on belt speed.
    pub belt_speed_scale: f64,
    /// Factor on part size.
    pub part_scale: f64,
    /// Factor on part albedo.
    pub part_albedo_scale: f64,
    /// The error of the calibration perception is given.
    pub intrinsics: IntrinsicsError,
    /// The right stereo camera's rotation after rectification (roll, pitch, yaw), degrees.
    pub rectification_deg: [f64; 3],
}

/// An error in the intrinsics perception is given: the calibrated focal length is
/// `(1 + focal)` times the true one, the principal point `principal_point_px` off.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IntrinsicsError {
    /// Relative focal length error.
    pub focal: f64,
    /// Principal point error (x, y), pixels.
    pub principal_point_px: [f64; 2],
}

impl IntrinsicsError {
    /// Whether there is none.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }

    /// The intrinsics `k` as they are believed with this error.
    pub fn believed(&self, k: &ct_types::CameraIntrinsics) -> ct_types::CameraIntrinsics {
        let mut b = *k;
        b.fx *= 1.0 + self.focal;
        b.fy *= 1.0 + self.focal;
        b.cx += self.principal_point_px[0];
        b.cy += self.principal_point_px[1];
        b
    }
}

impl Drawn {
    /// The values drawn, by name, for the record (only those that differ from "no change").
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        let mut m = BTreeMap::new();
        let mut put = |k: &str, v: f64, none: f64| {
            if v != none {
                m.insert(k.to_string(), v);
            }
        };
        put("light_scale", self.light_scale, 1.0);
        put("ambient_scale", self.ambient_scale, 1.0);
        put("table_slope_deg", self.slope_deg, 0.0);
        put("camera_closer", self.camera_closer, 0.0);
        put("albedo_scale", self.albedo_scale, 1.0);
        put("noise_scale", self.noise_scale, 1.0);
        put("belt_speed_scale", self.belt_speed_scale, 1.0);
        put("part_scale", self.part_scale, 1.0);
        put("part_albedo_scale", self.part_albedo_scale, 1.0);
        put("focal_error", self.intrinsics.focal, 0.0);
        put("principal_point_error_x_px", self.intrinsics.principal_point_px[0], 0.0);
        put("principal_point_error_y_px", self.intrinsics.principal_point_px[1], 0.0);
        put("rectification_error_deg", self.rectification_deg.iter().map(|v| v * v).sum::<f64>().sqrt(), 0.0);
        put("hand_eye_error_m", self.hand_eye_m.iter().map(|v| v * v).sum::<f64>().sqrt(), 0.0);
        put("hand_eye_error_deg", self.hand_eye_deg.iter().map(|v| v * v).sum::<f64>().sqrt(), 0.0);
        put("joint_offset_max_deg", self.joint_offsets_deg.iter().fold(0.0f64, |a, v| a.max(v.abs())), 0.0);
        if let (Some(d), Some(t)) = (self.day, self.time) {
            m.insert("day".into(), d as f64);
            m.insert("time_of_day".into(), t as f64);
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_sets_are_valid_and_nominal_draws_nothing() {
        for n in NAMED {
            let s = ConditionSet::named(n).expect("named");
            s.validate().unwrap_or_else(|e| panic!("{n}: {e:?}"));
            assert_eq!(s.name, n);
        }
        let nominal = ConditionSet::named("nominal").expect("nominal");
        assert!(nominal.is_nominal());
        assert!(nominal.draw(7).to_map().is_empty());
        assert!(!ConditionSet::named("shop-floor").expect("set").is_nominal());
    }

    #[test]
    fn draws_are_a_function_of_the_seed() {
        let s = ConditionSet::named("shop-floor").expect("set");
        assert_eq!(s.draw(11), s.draw(11));
        assert_ne!(s.draw(11), s.draw(12));
        let d = s.draw(11);
        assert!((0.7..=1.3).contains(&d.light_scale));
        assert!(d.joint_offsets_deg.iter().all(|v| v.abs() <= 0.05));
    }

    #[test]
    fn paper_table_3_varies_slope_or_scale_one_at_a_time() {
        let s = ConditionSet::named("paper-table-3").expect("set");
        let draws: Vec<Drawn> = (0..200).map(|k| s.draw(k)).collect();
        assert!(draws.iter().all(|d| (d.slope_deg == 0.0) != (d.camera_closer == 0.0)));
        assert!(draws.iter().any(|d| d.slope_deg > 0.0) && draws.iter().any(|d| d.camera_closer > 0.0));
        assert!(draws.iter().all(|d| d.day.is_some() && d.time.is_some()));
    }

    #[test]
    fn the_shop_floor_file_is_the_named_set() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../conditions/shop-floor.toml");
        let text = std::fs::read_to_string(path).expect("conditions/shop-floor.toml");
        assert_eq!(ConditionSet::parse(path, &text).expect("parses"), ConditionSet::named("shop-floor").expect("set"));
    }

    #[test]
    fn files_are_checked() {
        let ok = ConditionSet::parse("c.toml", "name = \"dim\"\nlight_scale = [0.3, 0.5]\n").expect("parses");
        assert_eq!(ok.light_scale, [0.3, 0.5]);
        assert_eq!(ok.noise_scale, [1.0, 1.0]);
        for (text, field) in [("name = \"x\"\nlight_scal = [1, 2]\n", "light_scal"), ("name = \"x\"\nlight_scale = [2, 1]\n", "light_scale"), ("name = \"../x\"\n", "name"), ("name = \"x\"\njoint_offset_deg = 1e9\n", "joint_offset_deg")] {
            let e = ConditionSet::parse("c.toml", text).expect_err(text);
            assert!(e.starts_with("c.toml") && e.contains(field), "{e}");
        }
    }
}
