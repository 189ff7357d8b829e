//! A robot's vacuum suction cup: which link it is and how it seals, read from the world
//! file's `[robots.suction]` table and checked against the robot's URDF.

use super::file::SuctionEntry;
use crate::error::SceneError;
use crate::urdf::RobotModel;

/// Atmospheric pressure, Pa: no vacuum can pull harder than this.
const ATMOSPHERE_PA: f64 = 101_325.0;

/// A vacuum suction cup on a robot link.
///
/// Convention: the cup's face (the sealing lip) is centred on the link origin and the cup
/// axis is the link's `+z`, pointing out of the face towards what the cup picks. A part is
/// held when the lip seals on it (see `ct_physics` for the seal test); the vacuum then pulls
/// it along `-z` with [`Self::holding_force_n`].
#[derive(Clone, Debug, PartialEq)]
pub struct SuctionSpec {
    /// Name of the cup link.
    pub link: String,
    /// Index of the cup link in the robot model.
    pub link_index: usize,
    /// Radius of the sealing lip, metres.
    pub cup_radius_m: f64,
    /// Vacuum: pressure below atmospheric inside a sealed cup, Pa.
    pub vacuum_pa: f64,
    /// Largest gap between the lip and the surface, along the axis, at which the cup still
    /// seals (the compliance of the bellows), metres.
    pub seal_distance_m: f64,
    /// Largest angle between the surface normal and the cup axis at which the lip seals,
    /// degrees.
    pub seal_angle_deg: f64,
    /// Number of sample points on the lip (the seal is tested at the centre and at these).
    pub rim_points: usize,
}

impl SuctionSpec {
    /// The pull of a sealed cup, N: vacuum × lip area, `ΔP·π·r²`.
    pub fn holding_force_n(&self) -> f64 {
        self.vacuum_pa * std::f64::consts::PI * self.cup_radius_m * self.cup_radius_m
    }
}

/// Checks the `suction` table of robot entry `field` (`robots[0].suction`) against `model`.
pub(crate) fn check(
    file: &str,
    field: &str,
    e: &SuctionEntry,
    model: &RobotModel,
) -> Result<SuctionSpec, SceneError> {
    let err = |name: &str, msg: String| SceneError::field(file, format!("{field}.{name}"), msg);
    let link_index = model
        .link_index(&e.link)
        .ok_or_else(|| err("link", format!("no link {:?} in {}", e.link, model.file)))?;
    let link = &model.links[link_index];
    if link.collisions.is_empty() || link.inertial.is_none() {
        return Err(err(
            "link",
            format!(
                "link {:?} needs an <inertial> and a <collision> (the cup is a body that holds the part against its shape)",
                e.link
            ),
        ));
    }
    let within = |name: &str, v: f64, lo: f64, hi: f64, unit: &str| {
        if v.is_finite() && v > lo && v <= hi {
            Ok(v)
        } else {
            Err(err(
                name,
                format!("must be in ({lo}, {hi}] {unit}, got {v}"),
            ))
        }
    };
    let cup_radius_m = within("cup_radius_m", e.cup_radius_m, 0.0, 0.1, "m")?;
    if cup_radius_m < 0.001 {
        return Err(err(
            "cup_radius_m",
            format!("must be at least 1 mm, got {cup_radius_m}"),
        ));
    }
    let vacuum_pa = within(
        "vacuum_kpa",
        e.vacuum_kpa,
        0.0,
        ATMOSPHERE_PA / 1000.0,
        "kPa (no vacuum exceeds one atmosphere)",
    )? * 1000.0;
    let seal_distance_m = within("seal_distance_m", e.seal_distance_m, 0.0, 0.05, "m")?;
    let seal_angle_deg = within("seal_angle_deg", e.seal_angle_deg, 0.0, 89.0, "degrees")?;
    if !(3..=64).contains(&e.rim_points) {
        return Err(err(
            "rim_points",
            format!("must be between 3 and 64, got {}", e.rim_points),
        ));
    }
    Ok(SuctionSpec {
        link: e.link.clone(),
        link_index,
        cup_radius_m,
        vacuum_pa,
        seal_distance_m,
        seal_angle_deg,
        rim_points: e.rim_points,
    })
}
