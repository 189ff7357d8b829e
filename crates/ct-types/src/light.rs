//! Lights of a cell: ambient light plus point and spot lights (the KR16 cell's four dimmable
//! reflectors).

use serde::{Deserialize, Serialize};

/// How a light spreads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LightKind {
    /// Radiates equally in all directions.
    Point,
    /// A reflector: full intensity inside `cone_half_angle_deg` of the line to `target`,
    /// fading to zero over a further `penumbra_deg`.
    Spot {
        /// World point the reflector is aimed at, metres.
        target: [f64; 3],
        /// Half angle of the full-intensity cone, degrees.
        cone_half_angle_deg: f64,
        /// Width of the soft edge, degrees.
        #[serde(default = "default_penumbra")]
        penumbra_deg: f64,
    },
}

fn default_penumbra() -> f64 {
    10.0
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

/// One light. (World files spell it out field by field; see `ct-scene`.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Light {
    /// Name, unique in the world.
    pub name: String,
    /// Position in the world frame, metres.
    pub position: [f64; 3],
    /// Shape of the beam.
    #[serde(flatten)]
    pub kind: LightKind,
    /// Radiant intensity on the beam axis at full dimmer, in irradiance units at 1 m
    /// (a Lambertian white surface 1 m away, facing the light, receives `intensity`).
    pub intensity: f64,
    /// Dimmer setting in `[0, 1]`.
    #[serde(default = "one")]
    pub dimmer: f64,
    /// Whether the light casts shadows.
    #[serde(default = "yes")]
    pub shadows: bool,
}

/// All the light of a cell.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Lighting {
    /// Uniform ambient irradiance, in the same units as [`Light::intensity`].
    #[serde(default)]
    pub ambient: f64,
    /// The lights.
    #[serde(default)]
    pub lights: Vec<Light>,
}
