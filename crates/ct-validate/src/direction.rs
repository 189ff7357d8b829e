//! Which way is better for each metric: the one table the gate reads.
//!
//! A metric's direction is decided by its name, by the first rule that matches, in this
//! order:
//!
//! 1. [`SIGNED`]: signed components (`grasp_error_x_m`...) are informational: their sign is a
//!    direction in space, not a quality, so neither side of zero is "worse".
//! 2. [`LOWER_IS_BETTER`]: errors, RMS and maxima, collisions and contacts, time in the
//!    obstacle box, false targets, misses, joint-limit hits, parts left, attempts per part,
//!    time to acquire.
//! 3. [`HIGHER_IS_BETTER`]: clearance, confidence, detection and success rates, parts
//!    cleared, targets acquired.
//! 4. Anything else is informational: reported, never a regression.
//!
//! Rules match substrings of the name, so `reference_error_rms_m` is lower-is-better and
//! `attempt_success_rate` higher-is-better.

use serde::Serialize;

/// Name fragments of signed components: informational whatever else the name says.
pub const SIGNED: &[&str] = &["error_x_", "error_y_", "error_z_"];

/// Name fragments of metrics where less is better.
pub const LOWER_IS_BETTER: &[&str] = &[
    "error",
    "rms",
    "max_m",
    "collisions",
    "contacts",
    "time_inside_box",
    "false_target",
    "missed",
    "joint_limit_hits",
    "parts_left",
    "attempts_per_part",
    "time_to_acquire",
];

/// Name fragments of metrics where more is better.
pub const HIGHER_IS_BETTER: &[&str] = &["clearance", "confidence", "detection_rate", "success_rate", "parts_cleared", "acquired"];

/// Which way a metric improves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Smaller values are better (errors, collisions...).
    LowerIsBetter,
    /// Larger values are better (clearance, confidence...).
    HigherIsBetter,
    /// Neither: reported, never gated.
    Informational,
}

impl Direction {
    /// Short label for tables (which way is better): `lower`, `higher`, `info`.
    pub fn label(self) -> &'static str {
        match self {
            Direction::LowerIsBetter => "lower",
            Direction::HigherIsBetter => "higher",
            Direction::Informational => "info",
        }
    }

    /// `+1` when an increase is worse, `-1` when a decrease is worse, `0` for informational
    /// metrics.
    pub fn worse_sign(self) -> f64 {
        match self {
            Direction::LowerIsBetter => 1.0,
            Direction::HigherIsBetter => -1.0,
            Direction::Informational => 0.0,
        }
    }
}

/// The direction of the metric called `name` (see the module documentation for the rules).
pub fn direction(name: &str) -> Direction {
    let has = |fragments: &[&str]| fragments.iter().any(|f| name.contains(f));
    if has(SIGNED) {
        Direction::Informational
    } else if has(LOWER_IS_BETTER) {
        Direction::LowerIsBetter
    } else if has(HIGHER_IS_BETTER) {
        Direction::HigherIsBetter
    } else {
        Direction::Informational
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(name: &str, expected: Direction) {
        assert_eq!(direction(name), expected, "{name}");
    }

    #[test]
    fn the_cells_metrics_have_the_expected_directions() {
        use Direction::*;
        // KR16.
        check("grasp_position_error_m", LowerIsBetter);
        check("grasp_error_x_m", Informational);
        check("grasp_error_z_m", Informational);
        check("recognition_confidence", HigherIsBetter);
        check("lift_height_m", Informational);
        check("held_s", Informational);
        check("objects_seen", Informational);
        check("collisions", LowerIsBetter);
        // Bin picking.
        check("parts_cleared", HigherIsBetter);
        check("parts_left_in_bin", LowerIsBetter);
        check("attempts_per_part", LowerIsBetter);
        check("attempt_success_rate", HigherIsBetter);
        check("min_clearance_m", HigherIsBetter);
        check("sim_time_per_part_s", Informational);
        // Meka.
        check("tracking_rms_m", LowerIsBetter);
        check("tracking_max_m", LowerIsBetter);
        check("control_error_rms_m", LowerIsBetter);
        check("time_inside_box_s", LowerIsBetter);
        check("false_target_frames", LowerIsBetter);
        check("targets_missed", LowerIsBetter);
        check("targets_acquired", HigherIsBetter);
        check("mean_time_to_acquire_s", LowerIsBetter);
        check("belt_contacts", LowerIsBetter);
        check("joint_limit_hits", LowerIsBetter);
        check("detection_rate", HigherIsBetter);
        check("targets_in_reach", Informational);
    }
}
