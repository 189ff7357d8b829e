//! The Meka conveyor cell's tunables: the ToF perception stack (threshold, normals, RANSAC
//! belt and cylinder, region growing, features), the tracking loop (frame rate, latency,
//! stand-off, margin, reach) and the MPC's horizon and weights.

use ct_control::MpcConfig;
use ct_vision_tof::TofPipelineConfig;
use serde::{Deserialize, Serialize};

use super::check_range;

/// Every tunable of the Meka cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MekaPipeline {
    /// Perception: `ct_vision_tof::TofPipelineConfig` (`max_range_m`, `min_confidence`, and
    /// the tables `normals`, `belt`, `cylinder`, `segment`, `features`).
    pub perception: TofPipelineConfig,
    /// The tracking loop.
    pub tracking: MekaTracking,
    /// The MPC (controller `mpc`).
    pub mpc: MpcTuning,
}

impl Default for MekaPipeline {
    fn default() -> Self {
        Self { perception: TofPipelineConfig::meka_conveyor(), tracking: MekaTracking::default(), mpc: MpcTuning::default() }
    }
}

/// The tracking loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MekaTracking {
    /// `mpc`, or `ik` (the baseline that knows no obstacle).
    pub controller: String,
    /// SR4000 frame rate, Hz.
    pub frame_hz: f64,
    /// A frame's result is used this long after it was taken, seconds.
    pub latency_s: f64,
    /// The hand's stand-off above the cylinder's top, metres.
    pub standoff_m: f64,
    /// Safety margin the recognised belt box is inflated by, metres.
    pub margin_m: f64,
    /// Farthest stand-off point from the shoulder the cell tracks, metres.
    pub reach_m: f64,
    /// Keep the arm out of the boxes of the objects perception sees on the belt (all but the
    /// followed target's), inflated by `margin_m`, as well as the belt's (not in the paper; off
    /// by default: on a crowded belt it cost tracking and did not prevent every contact, see
    /// the README).
    pub avoid_objects: bool,
}

impl Default for MekaTracking {
    fn default() -> Self {
        Self { controller: "mpc".into(), frame_hz: 10.0, latency_s: 0.1, standoff_m: 0.10, margin_m: 0.03, reach_m: 0.70, avoid_objects: false }
    }
}

/// The MPC's horizon and weights (the rest of `ct_control::MpcConfig` keeps its defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcTuning {
    /// Control period, seconds.
    pub period_s: f64,
    /// Horizon, periods.
    pub horizon: usize,
    /// Weight of the squared tool-point error per step, 1/m².
    pub tracking_weight: f64,
    /// Weight of the squared tool-point error at the last step, 1/m².
    pub terminal_weight: f64,
    /// Weight of squared joint velocities, s²/rad².
    pub velocity_weight: f64,
    /// Weight of squared joint accelerations.
    pub acceleration_weight: f64,
    /// Fraction of the URDF velocity limits commanded.
    pub velocity_scale: f64,
    /// Fraction of the URDF acceleration limits commanded.
    pub acceleration_scale: f64,
}

impl Default for MpcTuning {
    fn default() -> Self {
        let c = MpcConfig::default();
        Self {
            period_s: c.period_s,
            horizon: c.horizon,
            tracking_weight: c.tracking_weight,
            terminal_weight: c.terminal_weight,
            velocity_weight: c.velocity_weight,
            acceleration_weight: c.acceleration_weight,
            velocity_scale: c.velocity_scale,
            acceleration_scale: c.acceleration_scale,
        }
    }
}

impl MpcTuning {
    /// The MPC configuration with these settings and the belt margin `margin_m`.
    pub fn config(&self, margin_m: f64) -> MpcConfig {
        MpcConfig {
            period_s: self.period_s,
            horizon: self.horizon,
            tracking_weight: self.tracking_weight,
            terminal_weight: self.terminal_weight,
            velocity_weight: self.velocity_weight,
            acceleration_weight: self.acceleration_weight,
            velocity_scale: self.velocity_scale,
            acceleration_scale: self.acceleration_scale,
            margin_m,
            ..MpcConfig::default()
        }
    }
}

impl MekaPipeline {
    /// Range checks: `Err((field, message))`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let t = &self.tracking;
        t.controller.parse::<ct_control::TrackerKind>().map_err(|e| ("tracking.controller".to_string(), e.to_string()))?;
        check_range("tracking.frame_hz", t.frame_hz, 0.5, 100.0)?;
        check_range("tracking.latency_s", t.latency_s, 0.0, 2.0)?;
        check_range("tracking.standoff_m", t.standoff_m, 0.0, 0.5)?;
        check_range("tracking.margin_m", t.margin_m, 0.0, 0.2)?;
        check_range("tracking.reach_m", t.reach_m, 0.2, 1.5)?;
        let m = &self.mpc;
        check_range("mpc.period_s", m.period_s, 0.005, 0.5)?;
        check_range("mpc.horizon", m.horizon as f64, 1.0, 100.0)?;
        for (f, v) in [("mpc.tracking_weight", m.tracking_weight), ("mpc.terminal_weight", m.terminal_weight), ("mpc.velocity_weight", m.velocity_weight), ("mpc.acceleration_weight", m.acceleration_weight)] {
            check_range(f, v, 0.0, 1e9)?;
        }
        check_range("mpc.velocity_scale", m.velocity_scale, 0.01, 1.0)?;
        check_range("mpc.acceleration_scale", m.acceleration_scale, 0.01, 1.0)?;
        self.perception.validate().map_err(|e| ("perception".to_string(), e.to_string()))
    }
}
