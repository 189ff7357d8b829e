//! Faults: something that goes wrong at a seeded moment *during* an episode, after the cell
//! was calibrated and trained, without the cell being told — a sensor frame dropped or black,
//! the lights off, the sensor three times as noisy, the camera bumped, a joint encoder jumping,
//! the grip's force lost mid-lift, the belt's speed stepping, the part pulled out of the grasp.
//! The point is to show that the cell notices and reacts safely: it refuses, reports a
//! detected drop, or stops; it never grasps a wrong part and never collides.
//!
//! A [`FaultSet`] (named, or a TOML file given to `celltwin run --faults`, as `--conditions`)
//! lists faults with ranges; each episode draws its [`FaultPlan`] from its own seed on the
//! stream `"faults"`, and the cell's loop consults the plan where the fault acts (the frame,
//! the camera pose, the encoders, the gripper, the belt). What fired, and when, goes into the
//! record ([`FaultEvent`]).

mod frame_check;
mod plan;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use frame_check::{GrayStats, tof_has_signal};
pub use plan::{EncoderMonitor, FaultEvent, FaultPlan, PlannedFault};

use crate::conditions::Range;

/// What goes wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Sensor frames are not delivered (for `duration_s`).
    DroppedFrames,
    /// Sensor frames arrive black: every pixel zero (for `duration_s`).
    BlackFrames,
    /// The cell's lights go off (the ambient light stays); a time-of-flight camera brings its
    /// own light, so it does not see this.
    LightsOff,
    /// The sensor's noise is multiplied by `scale` (default 3).
    Noise,
    /// The camera is knocked `offset_m` (default 2 cm) and `offset_deg` (default 2°) in a
    /// seeded direction after calibration: the true camera moves, the cell's estimate does not.
    CameraBumped,
    /// One arm joint's encoder jumps by `offset_deg` (default 2°): the controller reads the
    /// joint that much off where it is.
    EncoderOffset,
    /// The grip's force (KR16 jaws, bin vacuum) falls to `scale` (default 0.01: a leak) of
    /// its value, `at_s` after the part is gripped.
    GripLoss,
    /// The belt's speed is multiplied by `scale` (default 2) in a step.
    BeltSpeedStep,
    /// The part is pulled out of the grasp `at_s` after it is gripped: a downward pull of
    /// `scale` (default 10) times its weight for 0.1 s.
    Slip,
}

impl FaultKind {
    /// Every kind, in order.
    pub const ALL: [FaultKind; 9] =
        [FaultKind::DroppedFrames, FaultKind::BlackFrames, FaultKind::LightsOff, FaultKind::Noise, FaultKind::CameraBumped, FaultKind::EncoderOffset, FaultKind::GripLoss, FaultKind::BeltSpeedStep, FaultKind::Slip];

    /// The name in files and records.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::DroppedFrames => "dropped_frames",
            FaultKind::BlackFrames => "black_frames",
            FaultKind::LightsOff => "lights_off",
            FaultKind::Noise => "noise",
            FaultKind::CameraBumped => "camera_bumped",
            FaultKind::EncoderOffset => "encoder_offset",
            FaultKind::GripLoss => "grip_loss",
            FaultKind::BeltSpeedStep => "belt_speed_step",
            FaultKind::Slip => "slip",
        }
    }

    /// Whether `at_s` counts from the moment the part is gripped (else from the episode's start).
    pub fn after_grip(self) -> bool {
        matches!(self, FaultKind::GripLoss | FaultKind::Slip)
    }

    fn default_scale(self) -> f64 {
        match self {
            FaultKind::Noise => 3.0,
            FaultKind::BeltSpeedStep => 2.0,
            FaultKind::Slip => 10.0,
            FaultKind::GripLoss => 0.01,
            _ => 0.0,
        }
    }
}

impl std::fmt::Display for FaultKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One fault of a set: what, when (a range drawn per episode), for how long, how much.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// What goes wrong.
    pub kind: FaultKind,
    /// When it fires, seconds: after the episode starts, or for `grip_loss` and `slip` after
    /// the part is gripped; drawn uniformly per episode.
    #[serde(default)]
    pub at_s: Range,
    /// How long it lasts, seconds (0: to the end of the episode).
    #[serde(default)]
    pub duration_s: f64,
    /// Factor: on the noise, on the belt speed, on the grip force, the pull in weights.
    #[serde(default)]
    pub scale: Option<f64>,
    /// Displacement, metres (camera bumped; default 0.02).
    #[serde(default)]
    pub offset_m: Option<f64>,
    /// Angle, degrees (camera bumped, encoder offset; default 2).
    #[serde(default)]
    pub offset_deg: Option<f64>,
}

impl FaultSpec {
    /// A fault of `kind` at time zero with the defaults.
    pub fn of(kind: FaultKind) -> Self {
        Self { kind, at_s: [0.0, 0.0], duration_s: 0.0, scale: None, offset_m: None, offset_deg: None }
    }

    /// The factor, with the kind's default.
    pub fn scale(&self) -> f64 {
        self.scale.unwrap_or(self.kind.default_scale())
    }
}

/// A set of faults, drawn per episode. TOML:
///
/// ```toml
/// name = "grip-loss"
/// [[faults]]
/// kind = "grip_loss"       # dropped_frames | black_frames | lights_off | noise | camera_bumped
///                          # | encoder_offset | grip_loss | belt_speed_step | slip
/// at_s = [0.3, 0.8]        # when, drawn per episode
/// duration_s = 0.0         # 0: to the end
/// scale = 0.01             # the factor (noise 3, belt 2, grip 0.01, slip 10 weights)
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSet {
    /// Name, written in every record.
    pub name: String,
    /// The faults.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
}

impl Default for FaultSet {
    fn default() -> Self {
        Self { name: "none".into(), faults: Vec::new() }
    }
}

/// The named sets: `none`, and one per kind (`dropped-frames`, `black-frames`, `lights-off`,
/// `noise-x3`, `camera-bumped`, `encoder-offset`, `grip-loss`, `belt-speed-step`, `slip`).
pub const NAMED: [&str; 10] = ["none", "dropped-frames", "black-frames", "lights-off", "noise-x3", "camera-bumped", "encoder-offset", "grip-loss", "belt-speed-step", "slip"];

impl FaultSet {
    /// Whether nothing goes wrong.
    pub fn is_none(&self) -> bool {
        self.faults.is_empty()
    }

    /// The named set `name`.
    pub fn named(name: &str) -> Option<Self> {
        let one = |spec: FaultSpec| Some(Self { name: name.into(), faults: vec![spec] });
        match name {
            "none" => Some(Self::default()),
            // Frames stop or go black from the start (the KR16 and bin cells look at 0.25 s and
            // after the heap settled); a file gives a window (`at_s`, `duration_s`).
            "dropped-frames" => one(FaultSpec::of(FaultKind::DroppedFrames)),
            "black-frames" => one(FaultSpec::of(FaultKind::BlackFrames)),
            "lights-off" => one(FaultSpec::of(FaultKind::LightsOff)),
            "noise-x3" => one(FaultSpec::of(FaultKind::Noise)),
            "camera-bumped" => one(FaultSpec::of(FaultKind::CameraBumped)),
            "encoder-offset" => one(FaultSpec { at_s: [0.5, 1.5], ..FaultSpec::of(FaultKind::EncoderOffset) }),
            "grip-loss" => one(FaultSpec { at_s: [0.3, 0.8], ..FaultSpec::of(FaultKind::GripLoss) }),
            "belt-speed-step" => one(FaultSpec { at_s: [3.0, 6.0], ..FaultSpec::of(FaultKind::BeltSpeedStep) }),
            "slip" => one(FaultSpec { at_s: [0.3, 0.8], ..FaultSpec::of(FaultKind::Slip) }),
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
            return Err(format!("{which}: not a named fault set ({}) nor a file", NAMED.join(", ")));
        }
        let text = std::fs::read_to_string(path).map_err(|e| format!("{which}: cannot read: {e}"))?;
        Self::parse(which, &text)
    }

    /// A fault set from TOML `text` (from `file`, for messages).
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
        if self.faults.len() > 16 {
            return Err(("faults".into(), format!("{} faults: at most 16", self.faults.len())));
        }
        for (k, f) in self.faults.iter().enumerate() {
            let at = |field: &str| format!("faults[{k}].{field}");
            if !(f.at_s.iter().all(|v| v.is_finite() && (0.0..=3600.0).contains(v)) && f.at_s[0] <= f.at_s[1]) {
                return Err((at("at_s"), format!("{:?}: [low, high] seconds within [0, 3600]", f.at_s)));
            }
            if !(f.duration_s.is_finite() && (0.0..=3600.0).contains(&f.duration_s)) {
                return Err((at("duration_s"), format!("{}: seconds in [0, 3600]", f.duration_s)));
            }
            let (lo, hi) = match f.kind {
                FaultKind::Noise => (0.0, 20.0),
                FaultKind::BeltSpeedStep => (0.0, 5.0),
                FaultKind::GripLoss => (0.0, 1.0),
                FaultKind::Slip => (0.0, 100.0),
                _ => (0.0, 0.0),
            };
            if let Some(s) = f.scale
                && !(s.is_finite() && s >= lo && s <= hi && hi > 0.0)
            {
                return Err((at("scale"), if hi > 0.0 { format!("{s}: in [{lo}, {hi}] for {}", f.kind) } else { format!("{} takes no scale", f.kind) }));
            }
            if let Some(m) = f.offset_m
                && !(f.kind == FaultKind::CameraBumped && m.is_finite() && (0.0..=0.2).contains(&m))
            {
                return Err((at("offset_m"), format!("{m}: metres in [0, 0.2], for camera_bumped only")));
            }
            if let Some(d) = f.offset_deg
                && !(matches!(f.kind, FaultKind::CameraBumped | FaultKind::EncoderOffset) && d.is_finite() && (0.0..=30.0).contains(&d))
            {
                return Err((at("offset_deg"), format!("{d}: degrees in [0, 30], for camera_bumped and encoder_offset only")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_sets_are_valid_and_one_per_kind() {
        for n in NAMED {
            let s = FaultSet::named(n).expect("named");
            s.validate().unwrap_or_else(|e| panic!("{n}: {e:?}"));
            assert_eq!(s.name, n);
        }
        assert!(FaultSet::named("none").expect("none").is_none());
        let kinds: Vec<FaultKind> = NAMED[1..].iter().map(|n| FaultSet::named(n).expect("set").faults[0].kind).collect();
        assert_eq!(kinds, FaultKind::ALL.to_vec());
    }

    #[test]
    fn files_are_checked_naming_the_field() {
        let ok = FaultSet::parse("f.toml", "name = \"g\"\n[[faults]]\nkind = \"grip_loss\"\nat_s = [0.2, 0.4]\nscale = 0.1\n").expect("parses");
        assert_eq!(ok.faults[0].scale(), 0.1);
        assert_eq!(ok.faults[0].at_s, [0.2, 0.4]);
        for (text, field) in [
            ("name = \"x\"\n[[faults]]\nkind = \"gremlins\"\n", "kind"),
            ("name = \"x\"\n[[faults]]\nkind = \"noise\"\nat_s = [2, 1]\n", "at_s"),
            ("name = \"x\"\n[[faults]]\nkind = \"noise\"\nscale = -1\n", "scale"),
            ("name = \"x\"\n[[faults]]\nkind = \"lights_off\"\nscale = 2\n", "scale"),
            ("name = \"x\"\n[[faults]]\nkind = \"noise\"\noffset_m = 0.1\n", "offset_m"),
            ("name = \"x\"\n[[faults]]\nkind = \"noise\"\nwhen = 1\n", "when"),
            ("name = \"../x\"\n", "name"),
        ] {
            let e = FaultSet::parse("f.toml", text).expect_err(text);
            assert!(e.starts_with("f.toml") && e.contains(field), "{e}");
        }
        assert!(FaultSet::resolve("no-such-set").expect_err("unknown").contains("not a named fault set"));
    }
}
