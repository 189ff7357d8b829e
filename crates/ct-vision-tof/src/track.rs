//! Keeping the target through its own tracker's occlusion (not in the paper).
//!
//! While the arm follows the target its hand hovers over it: from the trunk camera the hand
//! hides the cylinder's top and part of its side, and its edges give mixed pixels beside it.
//! The cylinder search then still finds a cylinder of the known radius standing upright where
//! the target was a frame ago, but the tests that tell it from a look-alike fail on what the
//! hand hides: the free-radius fit on the arc left, the height to a top the hand covers or
//! extends. A cell that saw the target in the previous frame does not need them again while
//! its arm is there to spoil them: a candidate RANSAC rejected for one of those reasons whose
//! foot on the belt is within [`TrackConfig::gate_m`] of the previous target's foot, with a
//! free radius within [`TrackConfig::radius_tolerance_m`] of the known one, and with the
//! robot's own body (its spheres, as perception is told them) within
//! [`TrackConfig::arm_near_m`] of where a hand that spoils it would be — on its axis from its
//! foot to [`HOVER_M`] above its top (the previous target's height), or on the line of sight
//! from its top toward the camera for [`HOVER_M`] — is the same cylinder, moved on by the
//! belt (a few millimetres per frame; the objects on the belt are at least two radii apart). It is reported with source
//! [`crate::TargetSource::Tracked`], standing on the belt with the previous target's height.
//!
//! Without the arm near, the tests are trusted: a look-alike the search once took for the
//! target (a bottle entering the view with its neck beyond the border) is dropped at the next
//! frame, before the arm can come over it, instead of being followed on its 34 mm body.
//!
//! The candidate must also have passed the roundness test (its surface fraction at least
//! [`crate::cylinder::CylinderConfig::min_surface_fraction`]), which the search runs only
//! after the radius and height tests: a box's edge is no cylinder under the hand either.
//!
//! The previous target is the caller's memory, passed to
//! [`crate::TofPipeline::perceive_tracking`]: the Meka loop passes the last target the cylinder
//! search accepted or continued, once the search accepted it in two frames in a row, for up to
//! three frames after (0.3 s, in which the belt moves it half the gate). A fusion-stage target
//! neither starts nor continues a track. A look-alike the search accepted twice in a row
//! would start one; the arm-near rule then drops it unless the arm is over it. The track is
//! tried only when the search accepted no cylinder anywhere in the frame.

use serde::{Deserialize, Serialize};

use crate::belt::BeltBox;
use crate::cylinder::{CylinderConfig, RejectedCandidate, Rejection};
use crate::error::{Result, check_range};
use crate::geom::{add_scaled, dot, norm, sub, unit};
use crate::pipeline::{Target, TargetSource};
use crate::self_filter::BodySphere;

/// Settings of the track through occlusion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackConfig {
    /// Largest distance on the belt between a candidate's foot and the previous target's,
    /// metres; 0 = never track.
    pub gate_m: f64,
    /// Largest difference between a tracked candidate's free-radius fit and the known radius,
    /// metres.
    pub radius_tolerance_m: f64,
    /// The robot's own body within this of the candidate (see the module docs) may have
    /// spoilt its tests, metres.
    pub arm_near_m: f64,
}

impl Default for TrackConfig {
    /// The Meka cell's settings (`gate_m = 0` switches the track off).
    fn default() -> Self {
        Self {
            gate_m: 0.03,
            radius_tolerance_m: 0.008,
            arm_near_m: 0.03,
        }
    }
}

impl TrackConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range("track.gate_m", self.gate_m, 0.0..=0.5, "0 (off) to 50 cm")?;
        check_range(
            "track.radius_tolerance_m",
            self.radius_tolerance_m,
            0.0..=0.1,
            "0 to 10 cm",
        )?;
        check_range("track.arm_near_m", self.arm_near_m, 0.0..=0.5, "0 to 50 cm")
    }
}

/// Whether a rejection is one the hand hovering over the target can cause.
fn hidden_by_the_hand(r: Rejection) -> bool {
    matches!(
        r,
        Rejection::WrongRadius
            | Rejection::TooTall
            | Rejection::TooShort
            | Rejection::ContinuesAbove
            | Rejection::NarrowArc
            | Rejection::AtBorder
    )
}

/// Where the line through `point` along `axis` meets the belt plane (`None` if parallel).
fn foot(belt: &BeltBox, point: [f64; 3], axis: [f64; 3]) -> Option<[f64; 3]> {
    let denom = dot(belt.plane.normal, axis);
    (denom.abs() > 1e-6).then(|| add_scaled(point, -belt.plane.distance(point) / denom, axis))
}

/// Distance from `p` to the segment `a`–`b`.
fn to_segment(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm(sub(p, add_scaled(a, t, ab)))
}

/// How far above a candidate's top, and toward the camera from it, the arm counts as near,
/// metres: the hand hovers at its stand-off (10 cm in the Meka cell) above the target. Not
/// the whole line of sight: the arm crosses those of every object on the belt's far side
/// while it follows one on the near side, and a look-alike there would keep a track alive.
pub const HOVER_M: f64 = 0.15;

/// Whether a sphere of `body` comes within `near_m` of where a hand spoiling the candidate
/// standing from `foot` to `top` along `axis` would be (see the module docs).
fn arm_near(
    body: &[BodySphere],
    foot: [f64; 3],
    top: [f64; 3],
    axis: [f64; 3],
    near_m: f64,
) -> bool {
    let above = add_scaled(top, HOVER_M, axis);
    let toward_camera = match unit(top.map(|v| -v)) {
        Some(d) => add_scaled(top, HOVER_M, d),
        None => top,
    };
    body.iter().any(|s| {
        let reach = s.radius_m + near_m;
        to_segment(s.centre, foot, above) <= reach
            || to_segment(s.centre, top, toward_camera) <= reach
    })
}

/// The target continued from `previous` among the `rejected` candidates of this frame, the
/// robot's own `body` where perception is told it is (see the module docs); the nearest
/// within the gate.
pub fn continue_track(
    previous: &Target,
    rejected: &[RejectedCandidate],
    belt: &BeltBox,
    body: &[BodySphere],
    cylinder: &CylinderConfig,
    cfg: &TrackConfig,
) -> Option<Target> {
    let radius_m = cylinder.radius_m;
    if cfg.gate_m <= 0.0
        || !matches!(
            previous.source,
            TargetSource::Ransac | TargetSource::Tracked
        )
    {
        return None;
    }
    let was = foot(belt, previous.centre, previous.axis)?;
    rejected
        .iter()
        .filter(|r| {
            hidden_by_the_hand(r.reason) && r.surface_fraction >= cylinder.min_surface_fraction
        })
        .filter(|r| {
            r.fitted_radius_m > 0.0
                && (r.fitted_radius_m - radius_m).abs() <= cfg.radius_tolerance_m
        })
        .filter_map(|r| {
            let at = foot(belt, r.axis_point, r.axis)?;
            let d = norm(sub(at, was));
            let top = add_scaled(at, previous.height_m, r.axis);
            (d <= cfg.gate_m && arm_near(body, at, top, r.axis, cfg.arm_near_m))
                .then_some((d, r, at))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, r, at)| Target {
            centre: add_scaled(at, 0.5 * previous.height_m, r.axis),
            axis: r.axis,
            radius_m,
            height_m: previous.height_m,
            source: TargetSource::Tracked,
            points: r.inliers,
            score: None,
            region: None,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::belt::OrientedBox;
    use crate::plane::Plane;

    fn belt() -> BeltBox {
        // The belt plane y = 0.1 in the camera frame, normal toward the camera (−y).
        BeltBox {
            plane: Plane {
                normal: [0.0, -1.0, 0.0],
                offset: 0.1,
            },
            bbox: OrientedBox {
                centre: [0.0; 3],
                axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                half_extents: [0.5; 3],
            },
            surface_points: 1000,
            frame_points: 0,
            iterations: 1,
        }
    }

    fn previous(source: TargetSource) -> Target {
        Target {
            centre: [0.0, 0.04, 0.8],
            axis: [0.0, -1.0, 0.0],
            radius_m: 0.03,
            height_m: 0.12,
            source,
            points: 200,
            score: None,
            region: None,
        }
    }

    fn candidate(reason: Rejection, x: f64, fitted: f64) -> RejectedCandidate {
        RejectedCandidate {
            reason,
            inliers: 150,
            visible_height_m: 0.1,
            fitted_radius_m: fitted,
            tilt_deg: 1.0,
            surface_fraction: 0.9,
            points_above: 0,
            arc_deg: 140.0,
            axis_point: [x, 0.0, 0.8],
            axis: [0.0, -1.0, 0.0],
        }
    }

    fn cyl() -> CylinderConfig {
        crate::TofPipelineConfig::meka_conveyor().cylinder
    }

    const CFG: TrackConfig = TrackConfig {
        gate_m: 0.03,
        radius_tolerance_m: 0.008,
        arm_near_m: 0.03,
    };

    /// The hand hovering over the previous target, its sphere's surface 6 cm above the top
    /// (belt y = 0.1, top y = −0.02).
    const HAND: [BodySphere; 1] = [BodySphere {
        centre: [0.0, -0.12, 0.8],
        radius_m: 0.04,
    }];

    #[test]
    fn a_cylinder_the_hand_spoils_near_the_last_target_is_the_target_on_the_belt() {
        let rejected = [
            candidate(Rejection::WrongRadius, 0.10, 0.034),
            candidate(Rejection::TooTall, 0.008, 0.031),
        ];
        let t = continue_track(
            &previous(TargetSource::Ransac),
            &rejected,
            &belt(),
            &HAND,
            &cyl(),
            &CFG,
        )
        .expect("tracked");
        assert_eq!(t.source, TargetSource::Tracked);
        // Standing on the belt (y = 0.1) with the previous height: centre 6 cm above it.
        assert!(norm(sub(t.centre, [0.008, 0.04, 0.8])) < 1e-9, "{t:?}");
        assert_eq!(t.height_m, 0.12);
    }

    #[test]
    fn the_nearest_candidate_in_the_gate_wins_and_a_strip_of_a_box_is_not_one() {
        let b = belt();
        let prev = previous(TargetSource::Ransac);
        let rejected = [
            candidate(Rejection::TooShort, 0.02, 0.031),
            candidate(Rejection::AtBorder, -0.006, 0.03),
            candidate(Rejection::NarrowArc, 0.012, 0.03),
        ];
        let t = continue_track(&prev, &rejected, &b, &HAND, &cyl(), &CFG).expect("tracked");
        assert!((t.centre[0] + 0.006).abs() < 1e-9, "{t:?}");
        // Rejected on its radius before the roundness test, with a box's surface fraction.
        let mut edge = candidate(Rejection::WrongRadius, 0.0, 0.033);
        edge.surface_fraction = 0.4;
        assert!(continue_track(&prev, &[edge], &b, &HAND, &cyl(), &CFG).is_none());
        // An axis parallel to the belt has no foot on it.
        let mut lying = candidate(Rejection::ContinuesAbove, 0.0, 0.03);
        lying.axis = [1.0, 0.0, 0.0];
        assert!(continue_track(&prev, &[lying], &b, &HAND, &cyl(), &CFG).is_none());
    }

    #[test]
    fn settings_out_of_range_are_refused_by_name() {
        for bad in [
            TrackConfig {
                gate_m: -0.01,
                ..TrackConfig::default()
            },
            TrackConfig {
                radius_tolerance_m: f64::NAN,
                ..TrackConfig::default()
            },
            TrackConfig {
                arm_near_m: 2.0,
                ..TrackConfig::default()
            },
        ] {
            let e = bad.validate().expect_err("refused").to_string();
            assert!(e.contains("track."), "{e}");
        }
        assert!(TrackConfig::default().validate().is_ok());
    }

    #[test]
    fn without_the_arm_near_the_cylinder_tests_are_trusted() {
        let rejected = [candidate(Rejection::WrongRadius, 0.008, 0.034)];
        let prev = previous(TargetSource::Ransac);
        assert!(continue_track(&prev, &rejected, &belt(), &[], &cyl(), &CFG).is_none());
        // The hand 25 cm away, off the cylinder and off the lines of sight to it.
        let away = [BodySphere {
            centre: [0.25, -0.12, 0.8],
            radius_m: 0.04,
        }];
        assert!(continue_track(&prev, &rejected, &belt(), &away, &cyl(), &CFG).is_none());
        // The forearm crossing the line of sight to the top half way to the camera: not the
        // hand over the target; 10 cm in front of the top: it hides it.
        let far = [BodySphere {
            centre: [0.004, -0.01, 0.4],
            radius_m: 0.03,
        }];
        assert!(continue_track(&prev, &rejected, &belt(), &far, &cyl(), &CFG).is_none());
        let front = [BodySphere {
            centre: [0.007, -0.0175, 0.7],
            radius_m: 0.03,
        }];
        assert!(continue_track(&prev, &rejected, &belt(), &front, &cyl(), &CFG).is_some());
        assert!(continue_track(&prev, &rejected, &belt(), &HAND, &cyl(), &CFG).is_some());
    }

    #[test]
    fn no_track_beyond_the_gate_off_radius_for_a_look_alike_test_or_from_a_fusion_target() {
        let b = belt();
        let near = |reason, fitted| [candidate(reason, 0.01, fitted)];
        let prev = previous(TargetSource::Tracked);
        let h = &HAND;
        assert!(
            continue_track(
                &prev,
                &[candidate(Rejection::TooTall, 0.05, 0.03)],
                &b,
                h,
                &cyl(),
                &CFG
            )
            .is_none()
        );
        assert!(
            continue_track(
                &prev,
                &near(Rejection::WrongRadius, 0.045),
                &b,
                h,
                &cyl(),
                &CFG
            )
            .is_none()
        );
        assert!(
            continue_track(&prev, &near(Rejection::NotRound, 0.03), &b, h, &cyl(), &CFG).is_none()
        );
        assert!(
            continue_track(&prev, &near(Rejection::Tilted, 0.03), &b, h, &cyl(), &CFG).is_none()
        );
        assert!(
            continue_track(
                &previous(TargetSource::Fusion),
                &near(Rejection::TooTall, 0.03),
                &b,
                h,
                &cyl(),
                &CFG
            )
            .is_none()
        );
        let off = TrackConfig {
            gate_m: 0.0,
            ..TrackConfig::default()
        };
        assert!(
            continue_track(&prev, &near(Rejection::TooTall, 0.03), &b, h, &cyl(), &off).is_none()
        );
        assert!(
            continue_track(&prev, &near(Rejection::TooTall, 0.03), &b, h, &cyl(), &CFG).is_some()
        );
    }
}
