//! The KR16 stereo cell's tunables: recognition (classifier, feature set, voters, ARTMAP,
//! stereo depth range, segmentation), the grasp (heights, speeds, grip force) and the bounds
//! the hand–eye calibration must meet.

use ct_vision::artmap::FuzzyArtmapConfig;
use ct_vision::descriptor::FeatureSet;
use serde::{Deserialize, Serialize};

use super::check_range;

/// Every tunable of the KR16 cell.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kr16Pipeline {
    /// What recognises the parts.
    pub recognition: Kr16Recognition,
    /// How the gripper takes the part.
    pub grasp: Kr16Grasp,
    /// What the hand–eye calibration must reach before the cell runs.
    pub calibration: crate::calibration::CalibrationBounds,
}

/// Which classifier decides a part's class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kr16Classifier {
    /// Ours: one voting Fuzzy ARTMAP learns the section from the BOF, one the top from the
    /// depth histogram; the class is the workpiece with both.
    Factored,
    /// The paper's: one voting Fuzzy ARTMAP on the feature vector `features`.
    Single,
}

/// Recognition settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kr16Recognition {
    /// `factored` (ours) or `single` (the paper's, on `features`).
    pub classifier: Kr16Classifier,
    /// The single network's features: `bof`, `sfs`, `depth` joined by `+`.
    pub features: String,
    /// Networks voting over shuffled training orders (per attribute when factored).
    pub voters: usize,
    /// Fuzzy ARTMAP parameters.
    pub artmap: FuzzyArtmapConfig,
    /// Stereo search range: nearest and farthest depth, metres.
    pub near_m: f64,
    /// See `near_m`.
    pub far_m: f64,
    /// Join what rises above the table in the disparity map to the grey level's objects.
    pub support: bool,
    /// Objects of fewer pixels are noise.
    pub min_area_px: usize,
}

impl Default for Kr16Recognition {
    fn default() -> Self {
        Self { classifier: Kr16Classifier::Factored, features: "bof+sfs+depth".into(), voters: 5, artmap: FuzzyArtmapConfig::paper(), near_m: 0.45, far_m: 1.2, support: true, min_area_px: 50 }
    }
}

impl Kr16Recognition {
    /// The single network's feature set.
    pub fn feature_set(&self) -> Result<FeatureSet, String> {
        parse_features(&self.features)
    }
}

/// `bof`, `sfs`, `depth` joined by `+` (any case), or `all`.
pub fn parse_features(s: &str) -> Result<FeatureSet, String> {
    if s.eq_ignore_ascii_case("all") {
        return Ok(FeatureSet::ALL);
    }
    let mut f = FeatureSet { bof: false, sfs: false, depth: false };
    for part in s.split('+') {
        match part.trim().to_ascii_lowercase().as_str() {
            "bof" => f.bof = true,
            "sfs" => f.sfs = true,
            "depth" => f.depth = true,
            other => return Err(format!("unknown feature {other:?} in {s:?}: bof, sfs, depth joined by +, or all")),
        }
    }
    Ok(f)
}

/// Grasp settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kr16Grasp {
    /// Push of the finger drive while closing, newtons (the URDF's effort limit is 80 N; at
    /// 40 N crosses and triangles slip during the lift).
    pub grip_force_n: f64,
    /// Finger closing speed, m/s.
    pub close_speed_mps: f64,
    /// Height of the approach point above the grasp, metres.
    pub approach_m: f64,
    /// Lift after the grasp, metres.
    pub lift_m: f64,
    /// Tool speed of straight moves, m/s.
    pub line_speed_mps: f64,
    /// Tool acceleration of straight moves, m/s².
    pub line_accel_mps2: f64,
    /// Least distance the planned paths must keep between the arm and gripper (fingers open)
    /// and what the cell knows: the table, and every object it perceived, metres. The finger
    /// tips stop 5 mm above the support at the grasp.
    pub clearance_m: f64,
    /// Least distance the part carried by the planned lift must keep from the other objects
    /// perceived (and must gain from the table it lies on before the lift ends), metres.
    pub payload_clearance_m: f64,
}

impl Default for Kr16Grasp {
    fn default() -> Self {
        Self { grip_force_n: 70.0, close_speed_mps: 0.05, approach_m: 0.12, lift_m: 0.15, line_speed_mps: 0.15, line_accel_mps2: 0.6, clearance_m: 0.002, payload_clearance_m: 0.004 }
    }
}

impl Kr16Pipeline {
    /// Range checks: `Err((field, message))`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let r = &self.recognition;
        r.feature_set().map_err(|e| ("recognition.features".to_string(), e))?;
        if !(1..=64).contains(&r.voters) {
            return Err(("recognition.voters".into(), format!("{}: between 1 and 64", r.voters)));
        }
        r.artmap.validate().map_err(|e| ("recognition.artmap".to_string(), e.to_string()))?;
        check_range("recognition.near_m", r.near_m, 0.05, 5.0)?;
        check_range("recognition.far_m", r.far_m, r.near_m + 0.01, 10.0)?;
        check_range("recognition.min_area_px", r.min_area_px as f64, 1.0, 1e6)?;
        let g = &self.grasp;
        check_range("grasp.grip_force_n", g.grip_force_n, 0.0, 80.0)?;
        check_range("grasp.close_speed_mps", g.close_speed_mps, 0.001, 0.5)?;
        check_range("grasp.approach_m", g.approach_m, 0.02, 0.5)?;
        check_range("grasp.lift_m", g.lift_m, 0.10, 0.5)?;
        check_range("grasp.line_speed_mps", g.line_speed_mps, 0.01, 2.0)?;
        check_range("grasp.line_accel_mps2", g.line_accel_mps2, 0.05, 10.0)?;
        check_range("grasp.clearance_m", g.clearance_m, 0.0, 0.004)?;
        check_range("grasp.payload_clearance_m", g.payload_clearance_m, 0.0, 0.05)?;
        self.calibration.validate("calibration")
    }
}
