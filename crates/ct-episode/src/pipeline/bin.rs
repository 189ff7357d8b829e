//! The bin-picking cell's tunables: the whole perception stack (DFD, ISEF segmentation and
//! edge linking, plane fit, topmost test, matching) and the pick (suction approach, press,
//! clearances, retries).

use ct_vision_bin::pipeline::BinPipelineConfig;
use serde::{Deserialize, Serialize};

use super::check_range;

/// Every tunable of the bin-picking cell.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BinPipeline {
    /// Perception: `ct_vision_bin::pipeline::BinPipelineConfig` (its tables `dfd`,
    /// `segmentation`, `plane`, `topmost`, `matching`).
    pub perception: BinPipelineConfig,
    /// The pick.
    pub pick: BinPick,
}

/// Pick settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BinPick {
    /// The cup's lip must fit inside the face with this much to spare, metres.
    pub lip_margin_m: f64,
    /// Steepest face normal the cup is sent to, degrees from vertical.
    pub max_tilt_deg: f64,
    /// Approach point above the face along its normal, metres.
    pub approach_m: f64,
    /// How far the cup is pressed past the recognised face, metres.
    pub press_m: f64,
    /// Least clearance of the arm and tool, on every planned path, from the cell's fixtures
    /// and the other recognised parts, metres.
    pub bin_clearance_m: f64,
    /// Least clearance of the carried part, from the lift to the release, from the fixtures
    /// and the other recognised parts (once it has left what it lay on), metres.
    pub payload_clearance_m: f64,
    /// After a failure, surfaces this near are not tried again until a pick succeeds, metres.
    pub retry_elsewhere_m: f64,
    /// Failed attempts in a row after which the cell gives up.
    pub max_failures_in_a_row: usize,
    /// Attempts allowed per part in the heap.
    pub attempts_per_part: f64,
}

impl Default for BinPick {
    fn default() -> Self {
        Self { lip_margin_m: 0.0005, max_tilt_deg: 35.0, approach_m: 0.10, press_m: 0.004, bin_clearance_m: 0.004, payload_clearance_m: 0.006, retry_elsewhere_m: 0.02, max_failures_in_a_row: 4, attempts_per_part: 2.0 }
    }
}

impl BinPipeline {
    /// Range checks: `Err((field, message))`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        self.perception.validate().map_err(|e| ("perception".to_string(), e.to_string()))?;
        let p = &self.pick;
        check_range("pick.lip_margin_m", p.lip_margin_m, -0.005, 0.02)?;
        check_range("pick.max_tilt_deg", p.max_tilt_deg, 0.0, 80.0)?;
        check_range("pick.approach_m", p.approach_m, 0.02, 0.3)?;
        check_range("pick.press_m", p.press_m, 0.0, 0.02)?;
        check_range("pick.bin_clearance_m", p.bin_clearance_m, 0.0, 0.05)?;
        check_range("pick.payload_clearance_m", p.payload_clearance_m, 0.0, 0.05)?;
        check_range("pick.retry_elsewhere_m", p.retry_elsewhere_m, 0.0, 0.2)?;
        check_range("pick.max_failures_in_a_row", p.max_failures_in_a_row as f64, 1.0, 100.0)?;
        check_range("pick.attempts_per_part", p.attempts_per_part, 1.0, 10.0)
    }
}
