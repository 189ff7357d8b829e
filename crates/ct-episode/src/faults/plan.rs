//! One episode's faults, drawn from its seed: when each fires, how much, in which direction;
//! what the cell's loop asks of it (is a frame dropped or black now, the true sensor and
//! lighting now, the encoders' offsets now, is the grip lost now); and the log of what fired.

use ct_types::Lighting;
use ct_types::sensor::SensorConfig;
use ct_types::{Iso3, UnitQuat, Vec3, na, stream_rng};
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::{FaultKind, FaultSet};

/// A fault as drawn for one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedFault {
    /// What goes wrong.
    pub kind: FaultKind,
    /// When it fires, seconds (from the start, or from the grip for `after_grip` kinds).
    pub at_s: f64,
    /// How long it lasts, seconds (infinite: to the end).
    pub duration_s: f64,
    /// The factor.
    pub scale: f64,
    /// Camera bumped: the true camera's move, in its own frame.
    pub bump: Iso3,
    /// Encoder offset: which joint of the arm's chain (drawn), and by how much, radians.
    pub joint: usize,
    /// Encoder offset, radians (signed).
    pub offset_rad: f64,
}

/// What fired, when, in a record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultEvent {
    /// Which fault.
    pub kind: FaultKind,
    /// Simulated time it fired, seconds.
    pub at_s: f64,
    /// What it did, in words.
    pub note: String,
}

/// One episode's faults and their log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultPlan {
    /// The faults drawn.
    pub faults: Vec<PlannedFault>,
    /// When the part was gripped (the origin of `after_grip` faults).
    gripped_at: Option<f64>,
    /// What fired so far.
    pub events: Vec<FaultEvent>,
}

impl FaultPlan {
    /// The plan of the episode seeded `seed` under `set` (nothing for an empty set).
    pub fn draw(set: &FaultSet, seed: u64) -> Self {
        let mut rng = stream_rng(seed, "faults");
        let faults = set
            .faults
            .iter()
            .map(|f| {
                let at_s = if f.at_s[0] == f.at_s[1] { f.at_s[0] } else { rng.random_range(f.at_s[0]..=f.at_s[1]) };
                let mut unit = || {
                    // A direction uniform on the sphere.
                    let z: f64 = rng.random_range(-1.0..=1.0);
                    let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    Vec3::new(r * a.cos(), r * a.sin(), z)
                };
                let (t, axis) = (unit(), unit());
                let bump = Iso3::from_parts(na::Translation3::from(t * f.offset_m.unwrap_or(0.02)), UnitQuat::from_scaled_axis(axis * f.offset_deg.unwrap_or(2.0).to_radians()));
                let joint = rng.random_range(0..3usize);
                let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                PlannedFault {
                    kind: f.kind,
                    at_s,
                    duration_s: if f.duration_s > 0.0 { f.duration_s } else { f64::INFINITY },
                    scale: f.scale(),
                    bump,
                    joint,
                    offset_rad: sign * f.offset_deg.unwrap_or(2.0).to_radians(),
                }
            })
            .collect();
        Self { faults, gripped_at: None, events: Vec::new() }
    }

    /// Whether nothing can go wrong.
    pub fn is_none(&self) -> bool {
        self.faults.is_empty()
    }

    /// Tells the plan the part is gripped now (`after_grip` faults count from here), or
    /// released (`None`).
    pub fn gripped(&mut self, t: Option<f64>) {
        self.gripped_at = t;
    }

    /// The fault of `kind` active at time `t`, logging it the first time (with `note`).
    pub fn active(&mut self, kind: FaultKind, t: f64, note: impl FnOnce(&PlannedFault) -> String) -> Option<PlannedFault> {
        let origin = if kind.after_grip() { self.gripped_at? } else { 0.0 };
        let f = self.faults.iter().find(|f| f.kind == kind && t >= origin + f.at_s && t < origin + f.at_s + f.duration_s)?.clone();
        if !self.events.iter().any(|e| e.kind == kind) {
            self.events.push(FaultEvent { kind, at_s: t, note: note(&f) });
        }
        Some(f)
    }

    /// Whether the fault of `kind` has fired (it may be over).
    pub fn fired(&self, kind: FaultKind) -> bool {
        self.events.iter().any(|e| e.kind == kind)
    }

    /// The frame at `t` is dropped (no frame) or black; `None`: delivered as rendered.
    pub fn frame_fault(&mut self, t: f64) -> Option<FaultKind> {
        if self.active(FaultKind::DroppedFrames, t, |_| "frames not delivered".into()).is_some() {
            return Some(FaultKind::DroppedFrames);
        }
        self.active(FaultKind::BlackFrames, t, |_| "frames arrive black (all pixels zero)".into()).map(|_| FaultKind::BlackFrames)
    }

    /// The true sensor at `t`: `installed` bumped and made noisier by the faults active then.
    pub fn sensor(&mut self, installed: &SensorConfig, t: f64) -> SensorConfig {
        let mut s = installed.clone();
        if let Some(f) = self.active(FaultKind::CameraBumped, t, |f| format!("camera knocked {:.1} mm, {:.2}°", f.bump.translation.vector.norm() * 1000.0, f.bump.rotation.angle().to_degrees())) {
            s.mount_from_sensor *= f.bump;
        }
        if let Some(f) = self.active(FaultKind::Noise, t, |f| format!("sensor noise ×{}", f.scale)) {
            crate::conditions::scale_noise(&mut s, f.scale);
        }
        s
    }

    /// The lighting at `t`: `installed` with its lights off if that fault is active.
    pub fn lighting(&mut self, installed: &Lighting, t: f64) -> Option<Lighting> {
        self.active(FaultKind::LightsOff, t, |_| "lights off (ambient light only)".into())?;
        let mut l = installed.clone();
        for light in &mut l.lights {
            light.intensity = 0.0;
        }
        Some(l)
    }

    /// What each of `n` chain joints' encoders reads above the truth at `t`, radians.
    pub fn encoder_offsets(&mut self, t: f64, n: usize) -> Option<Vec<f64>> {
        let f = self.active(FaultKind::EncoderOffset, t, |f| format!("encoder of arm joint {} off by {:.2}°", f.joint + 1, f.offset_rad.to_degrees()))?;
        let mut v = vec![0.0; n];
        if let Some(o) = v.get_mut(f.joint.min(n.saturating_sub(1))) {
            *o = f.offset_rad;
        }
        Some(v)
    }

    /// The grip's force factor at `t`, if its loss is active.
    pub fn grip_loss(&mut self, t: f64) -> Option<f64> {
        self.active(FaultKind::GripLoss, t, |f| format!("grip force falls to {:.0} %", f.scale * 100.0)).map(|f| f.scale)
    }

    /// The slip pull at `t` (weights), while it acts (0.1 s).
    pub fn slip(&mut self, t: f64) -> Option<f64> {
        let g = self.gripped_at?;
        let f = self.faults.iter().find(|f| f.kind == FaultKind::Slip)?;
        if t >= g + f.at_s + 0.1 {
            return None;
        }
        self.active(FaultKind::Slip, t, |f| format!("part pulled out of the grasp with {} times its weight", f.scale)).map(|f| f.scale)
    }

    /// The belt speed factor at `t`, if the step has happened.
    pub fn belt_speed(&mut self, t: f64) -> Option<f64> {
        self.active(FaultKind::BeltSpeedStep, t, |f| format!("belt speed ×{}", f.scale)).map(|f| f.scale)
    }
}

/// The controller's encoder plausibility check: between two readings a joint moves by its
/// velocity times the time between them, to within `tolerance_rad` (accelerations and the
/// solver's substeps); a reading that jumps further is a fault, whatever its cause.
#[derive(Clone, Debug)]
pub struct EncoderMonitor {
    tolerance_rad: f64,
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// The largest residual seen so far, radians.
    pub max_residual_rad: f64,
}

/// Largest jump a plausible reading makes beyond velocity × time, radians (1°; the residual
/// of episodes whose arm moved as commanded is in the README's fault section, metric
/// `encoder_residual_max_deg`). It was 0.5° until a nominal bin heap (63002, episode 9) was
/// stopped at 0.50°: the cup pressing on a part kicked the wrist in one step. The encoder
/// fault's jump is 2°.
pub const ENCODER_TOLERANCE_RAD: f64 = 1.0 * std::f64::consts::PI / 180.0;

impl Default for EncoderMonitor {
    fn default() -> Self {
        Self { tolerance_rad: ENCODER_TOLERANCE_RAD, last: None, max_residual_rad: 0.0 }
    }
}

impl EncoderMonitor {
    /// Checks readings `q` with velocities `v`, `dt` seconds after the last: the first joint
    /// whose reading jumped implausibly, and by how much (radians beyond its motion).
    pub fn check(&mut self, q: &[f64], v: &[f64], dt: f64) -> Option<(usize, f64)> {
        self.max_residual_rad = self.max_residual_rad.max(self.residual(q, v, dt));
        let jump = self.last.as_ref().and_then(|(q0, v0)| {
            q.iter().zip(q0).zip(v.iter().zip(v0)).enumerate().find_map(|(j, ((a, b), (va, vb)))| {
                let r = (a - b - 0.5 * (va + vb) * dt).abs();
                (r > self.tolerance_rad).then_some((j, r))
            })
        });
        self.last = Some((q.to_vec(), v.to_vec()));
        jump
    }

    /// The largest residual of `q`, `v` against the last readings, radians (for measuring).
    pub fn residual(&self, q: &[f64], v: &[f64], dt: f64) -> f64 {
        self.last.as_ref().map(|(q0, v0)| q.iter().zip(q0).zip(v.iter().zip(v0)).map(|((a, b), (va, vb))| (a - b - 0.5 * (va + vb) * dt).abs()).fold(0.0, f64::max)).unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::FaultSpec;

    #[test]
    fn a_plan_is_a_function_of_the_seed_and_fires_once_in_its_window() {
        let set = FaultSet { name: "d".into(), faults: vec![FaultSpec { at_s: [1.0, 2.0], duration_s: 0.5, ..FaultSpec::of(FaultKind::DroppedFrames) }] };
        assert_eq!(FaultPlan::draw(&set, 3), FaultPlan::draw(&set, 3));
        let mut p = FaultPlan::draw(&set, 3);
        let at = p.faults[0].at_s;
        assert!((1.0..=2.0).contains(&at));
        assert_eq!(p.frame_fault(at - 0.01), None);
        assert_eq!(p.frame_fault(at + 0.1), Some(FaultKind::DroppedFrames));
        assert_eq!(p.frame_fault(at + 0.2), Some(FaultKind::DroppedFrames));
        assert_eq!(p.frame_fault(at + 0.6), None);
        assert_eq!(p.events.len(), 1);
        assert!((p.events[0].at_s - at - 0.1).abs() < 1e-12);
        assert!(FaultPlan::draw(&FaultSet::default(), 3).is_none());
    }

    #[test]
    fn grip_faults_count_from_the_grip() {
        let set = FaultSet::named("grip-loss").expect("set");
        let mut p = FaultPlan::draw(&set, 9);
        assert_eq!(p.grip_loss(100.0), None, "not gripped, nothing to lose");
        p.gripped(Some(10.0));
        let at = 10.0 + p.faults[0].at_s;
        assert_eq!(p.grip_loss(at - 0.01), None);
        assert_eq!(p.grip_loss(at), Some(0.01));
    }

    #[test]
    fn the_camera_bump_is_two_centimetres_and_two_degrees() {
        let mut p = FaultPlan::draw(&FaultSet::named("camera-bumped").expect("set"), 4);
        let b = p.faults[0].bump;
        assert!((b.translation.vector.norm() - 0.02).abs() < 1e-12 && (b.rotation.angle().to_degrees() - 2.0).abs() < 1e-9);
        let s = SensorConfig { name: "t".into(), mount: ct_types::sensor::Mount::World, mount_from_sensor: Iso3::translation(0.0, 0.0, 1.0), model: ct_types::sensor::SensorModel::Tof(Default::default()) };
        assert_eq!(p.sensor(&s, 0.0).mount_from_sensor, s.mount_from_sensor * b);
    }

    #[test]
    fn the_encoder_monitor_passes_motion_and_catches_a_jump() {
        let mut m = EncoderMonitor::default();
        let dt = 1.0 / 120.0;
        let mut q = 0.0;
        for k in 0..100 {
            let v = 2.0 * (k as f64 * dt).sin();
            q += v * dt;
            assert_eq!(m.check(&[q], &[v], dt), None, "step {k}");
        }
        assert_eq!(m.check(&[q + 2f64.to_radians()], &[0.0], dt).map(|j| j.0), Some(0));
    }
}
