//! Typed sensor entries of a world: where a sensor is mounted and the parameters of its model.
//!
//! Defaults are the real devices' figures (reference fact sheet §3): the Bumblebee2
//! BB2-03S2C-38 stereo head, the active depth-from-defocus sensor of the bin-picking cell, and
//! the MESA SR4000 time-of-flight camera. Every sensor frame follows the OpenCV convention
//! (`+z` along the optical axis, `+x` right, `+y` down the image).

use serde::{Deserialize, Serialize};

use crate::camera::{CameraIntrinsics, Distortion, StereoCalibration};
use crate::math::{Iso3, iso_from_xyz_rpy};

/// A pose as world files write it: translation in metres and fixed-axis roll, pitch, yaw in
/// degrees (the URDF convention, `Rz(yaw)·Ry(pitch)·Rx(roll)`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation, metres.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw in degrees.
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

impl PoseSpec {
    /// The transform this pose describes.
    pub fn iso(&self) -> Iso3 {
        iso_from_xyz_rpy(self.xyz, self.rpy_deg.map(f64::to_radians))
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.xyz.iter().chain(self.rpy_deg.iter()).all(|v| v.is_finite())
    }
}

/// What a sensor is fixed to.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Mount {
    /// The world (a fixed rig).
    #[default]
    World,
    /// A robot link: the sensor moves with it.
    Link {
        /// Robot name in the world file.
        robot: String,
        /// Link name in the robot's URDF.
        link: String,
    },
}

/// A sensor of the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorConfig {
    /// Unique name.
    pub name: String,
    /// What it is fixed to.
    pub mount: Mount,
    /// Pose of the sensor frame in the mount frame.
    pub mount_from_sensor: Iso3,
    /// The sensor model and its parameters.
    pub model: SensorModel,
}

/// The three sensor models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorModel {
    /// A rectified stereo pair (Bumblebee2).
    Stereo(StereoConfig),
    /// Active depth from defocus: two focus settings and a stripe projector.
    Defocus(DefocusConfig),
    /// Amplitude-modulated continuous-wave time of flight (SR4000).
    Tof(TofConfig),
}

impl SensorModel {
    /// "stereo", "defocus" or "tof".
    pub fn kind_name(&self) -> &'static str {
        match self {
            SensorModel::Stereo(_) => "stereo",
            SensorModel::Defocus(_) => "defocus",
            SensorModel::Tof(_) => "tof",
        }
    }
}

/// Image-sensor noise: photon shot noise from the collected electrons, read noise,
/// quantisation. A pixel that would collect `full_well_e` electrons reads full scale.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraNoise {
    /// Electrons at full scale.
    #[serde(default = "d_full_well")]
    pub full_well_e: f64,
    /// Read noise, electrons RMS.
    #[serde(default = "d_read_noise")]
    pub read_noise_e: f64,
    /// ADC resolution of the output image, bits (8 for the 8-bit grey images the cells use).
    #[serde(default = "d_adc_bits")]
    pub adc_bits: u32,
    /// Whether noise is applied at all (`false` gives the noise-free image, quantised).
    #[serde(default = "d_true")]
    pub enabled: bool,
}

impl Default for CameraNoise {
    fn default() -> Self {
        Self { full_well_e: d_full_well(), read_noise_e: d_read_noise(), adc_bits: d_adc_bits(), enabled: true }
    }
}

/// Bumblebee2 BB2-03S2C-38: 640×480, 3.8 mm lenses, 7.4 µm pixels (f ≈ 513.5 px), 12 cm
/// baseline, rectified 8-bit grey output.
///
/// The sensor frame is the **left** camera's optical frame, the reference of the rectified
/// pair; the right camera sits `baseline_m` along its `+x`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StereoConfig {
    /// Image width, pixels.
    #[serde(default = "d_640")]
    pub width: u32,
    /// Image height, pixels.
    #[serde(default = "d_480")]
    pub height: u32,
    /// Lens focal length, metres.
    #[serde(default = "d_bb2_focal")]
    pub focal_length_m: f64,
    /// Pixel pitch, metres.
    #[serde(default = "d_bb2_pitch")]
    pub pixel_pitch_m: f64,
    /// Distance between the optical centres, metres.
    #[serde(default = "d_bb2_baseline")]
    pub baseline_m: f64,
    /// Grey level (0–255 scale) of a white Lambertian surface (albedo 1) under unit
    /// irradiance; the camera's gain × shutter.
    #[serde(default = "d_exposure")]
    pub exposure: f64,
    /// Sensor noise.
    #[serde(default)]
    pub noise: CameraNoise,
    /// The right camera's residual rotation after rectification (roll, pitch, yaw about the
    /// left camera's axes), degrees: zero for a perfectly rectified pair, which is what the
    /// vision stack assumes. Perturbed conditions set it; world files may too.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub rectification_error_rpy_deg: [f64; 3],
}

fn is_zero3(v: &[f64; 3]) -> bool {
    *v == [0.0; 3]
}

impl StereoConfig {
    /// Intrinsics of each rectified image.
    pub fn intrinsics(&self) -> CameraIntrinsics {
        CameraIntrinsics::from_lens(self.width, self.height, self.focal_length_m, self.pixel_pitch_m)
    }

    /// The calibration a vision stack is given.
    pub fn calibration(&self) -> StereoCalibration {
        StereoCalibration { intrinsics: self.intrinsics(), baseline_m: self.baseline_m }
    }

    /// `left_from_right`: the right camera `baseline_m` along `+x`, turned by the
    /// rectification error if there is one.
    pub fn left_from_right(&self) -> Iso3 {
        iso_from_xyz_rpy([self.baseline_m, 0.0, 0.0], self.rectification_error_rpy_deg.map(f64::to_radians))
    }
}

impl Default for StereoConfig {
    fn default() -> Self {
        Self {
            width: d_640(),
            height: d_480(),
            focal_length_m: d_bb2_focal(),
            pixel_pitch_m: d_bb2_pitch(),
            baseline_m: d_bb2_baseline(),
            exposure: d_exposure(),
            noise: CameraNoise::default(),
            rectification_error_rpy_deg: [0.0; 3],
        }
    }
}

/// The stripe projector of the active DFD sensor: evenly spaced opaque and transparent
/// stripes projected through the imaging optics, so the pattern is fixed in image
/// coordinates and blurred by the same lens.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StripeProjector {
    /// Stripe period on the sensor, pixels.
    #[serde(default = "d_stripe_period")]
    pub period_px: f64,
    /// Fraction of a period that is bright.
    #[serde(default = "d_half")]
    pub duty: f64,
    /// Irradiance of a bright stripe at 1 m, in lighting units.
    #[serde(default = "d_projector_irradiance")]
    pub irradiance: f64,
    /// Orientation of the stripes: `false` = vertical stripes (varying along x).
    #[serde(default)]
    pub horizontal: bool,
}

impl Default for StripeProjector {
    fn default() -> Self {
        Self { period_px: d_stripe_period(), duty: d_half(), irradiance: d_projector_irradiance(), horizontal: false }
    }
}

/// Active depth from defocus (bin-picking paper §3; reference §3c): a thin lens of focal
/// length `f` and aperture diameter `D`, two sensor planes at distances `s` behind the lens
/// focused at `focus_near_m` and `focus_far_m`, and the blur-circle diameter
/// `b(u) = D·s·|1/f − 1/u − 1/s|` for a point at distance `u`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DefocusConfig {
    /// Image width, pixels.
    #[serde(default = "d_640")]
    pub width: u32,
    /// Image height, pixels.
    #[serde(default = "d_480")]
    pub height: u32,
    /// Pixel pitch, metres.
    #[serde(default = "d_dfd_pitch")]
    pub pixel_pitch_m: f64,
    /// Lens focal length, metres.
    #[serde(default = "d_dfd_focal")]
    pub focal_length_m: f64,
    /// Aperture diameter, metres.
    #[serde(default = "d_dfd_aperture")]
    pub aperture_m: f64,
    /// Object distance in focus on the near-focused sensor, metres.
    #[serde(default = "d_focus_near")]
    pub focus_near_m: f64,
    /// Object distance in focus on the far-focused sensor, metres.
    #[serde(default = "d_focus_far")]
    pub focus_far_m: f64,
    /// Telecentric optics (an extra aperture at the front focal plane): magnification does
    /// not change with defocus, as in Nayar's and Ghita's sensors.
    #[serde(default = "d_true")]
    pub telecentric: bool,
    /// Grey level of a white surface under unit irradiance. The default keeps a white part
    /// under a bright stripe at the bin's 0.86 m (projector irradiance 1.35) plus a little
    /// ambient light below full scale.
    #[serde(default = "d_dfd_exposure")]
    pub exposure: f64,
    /// The stripe projector.
    #[serde(default)]
    pub projector: StripeProjector,
    /// Sensor noise.
    #[serde(default)]
    pub noise: CameraNoise,
}

impl DefocusConfig {
    /// Sensor distance (lens to sensor plane) that focuses distance `u`: `s = f·u/(u − f)`.
    pub fn sensor_distance_for(&self, focus_m: f64) -> f64 {
        self.focal_length_m * focus_m / (focus_m - self.focal_length_m)
    }

    /// Sensor distance of the near-focused image, metres.
    pub fn sensor_distance_near_m(&self) -> f64 {
        self.sensor_distance_for(self.focus_near_m)
    }

    /// Sensor distance of the far-focused image, metres.
    pub fn sensor_distance_far_m(&self) -> f64 {
        self.sensor_distance_for(self.focus_far_m)
    }

    /// Blur-circle diameter on the sensor, metres, of a point at distance `u` with the sensor
    /// at distance `s`: `D·s·|1/f − 1/u − 1/s|`.
    pub fn blur_diameter_m(&self, u: f64, s: f64) -> f64 {
        self.aperture_m * s * (1.0 / self.focal_length_m - 1.0 / u - 1.0 / s).abs()
    }

    /// Intrinsics of the (telecentric or near) image; the focal length in pixels is `s/pitch`
    /// for the near sensor distance.
    pub fn intrinsics(&self) -> CameraIntrinsics {
        CameraIntrinsics::ideal(self.width, self.height, self.sensor_distance_near_m() / self.pixel_pitch_m)
    }
}

impl Default for DefocusConfig {
    fn default() -> Self {
        Self {
            width: d_640(),
            height: d_480(),
            pixel_pitch_m: d_dfd_pitch(),
            focal_length_m: d_dfd_focal(),
            aperture_m: d_dfd_aperture(),
            focus_near_m: d_focus_near(),
            focus_far_m: d_focus_far(),
            telecentric: true,
            exposure: d_dfd_exposure(),
            projector: StripeProjector::default(),
            noise: CameraNoise::default(),
        }
    }
}

/// The reference measurement that fixes the ToF noise constant: Chiabrando et al. (2009)
/// measured a mean per-pixel σ of 4.0 mm on a white wall at about 1.30 m with 8.5 ms
/// integration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TofNoiseReference {
    /// Distance of the reference wall, metres.
    #[serde(default = "d_tof_ref_distance")]
    pub distance_m: f64,
    /// Albedo of the reference wall at 850 nm.
    #[serde(default = "d_tof_ref_albedo")]
    pub albedo: f64,
    /// Integration time of the reference measurement, seconds.
    #[serde(default = "d_tof_ref_integration")]
    pub integration_time_s: f64,
    /// Measured distance σ, metres.
    #[serde(default = "d_tof_ref_sigma")]
    pub sigma_m: f64,
    /// Modulation frequency of the reference measurement, Hz (the SR4000's default 30 MHz):
    /// the phase noise it implies scales to other frequencies as `σ_d = L/(2π)·σ_φ`.
    #[serde(default = "d_tof_fmod")]
    pub modulation_hz: f64,
}

impl Default for TofNoiseReference {
    fn default() -> Self {
        Self {
            distance_m: d_tof_ref_distance(),
            albedo: d_tof_ref_albedo(),
            integration_time_s: d_tof_ref_integration(),
            sigma_m: d_tof_ref_sigma(),
            modulation_hz: d_tof_fmod(),
        }
    }
}

/// MESA SR4000 (reference §3b): 176×144, 43.6° × 34.6° field of view, AMCW at 30 MHz
/// (non-ambiguity range c/2f ≈ 4.997 m), distance, amplitude and confidence outputs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TofConfig {
    /// Image width, pixels.
    #[serde(default = "d_176")]
    pub width: u32,
    /// Image height, pixels.
    #[serde(default = "d_144")]
    pub height: u32,
    /// Horizontal field of view, degrees (the datasheet figure; a pinhole with 40 µm pixels
    /// and f = 10 mm would give 38.8°, see the fact sheet).
    #[serde(default = "d_tof_hfov")]
    pub hfov_deg: f64,
    /// Vertical field of view, degrees.
    #[serde(default = "d_tof_vfov")]
    pub vfov_deg: f64,
    /// Modulation frequency, Hz (the SR4000 accepts 29, 30 or 31 MHz).
    #[serde(default = "d_tof_fmod")]
    pub modulation_hz: f64,
    /// Integration time, seconds (0.3 ms + N·0.1 ms, N = 0…255).
    #[serde(default = "d_tof_ref_integration")]
    pub integration_time_s: f64,
    /// The measurement that calibrates the shot-noise constant.
    #[serde(default)]
    pub noise_reference: TofNoiseReference,
    /// Amplitude at which a pixel saturates, as a multiple of the reference wall's amplitude.
    #[serde(default = "d_tof_saturation")]
    pub saturation_rel: f64,
    /// Background of the 4-phase samples that does not come from the received modulated
    /// light (ambient light through the filter, dark signal), as a multiple of the reference
    /// wall's amplitude at the reference integration time. The offset `B` of the shot-noise
    /// model is this background plus the received light's own DC, so with a large value the
    /// distance noise falls as `1/amplitude`, with zero as `1/√amplitude`.
    #[serde(default = "d_tof_background")]
    pub background_rel: f64,
    /// Strength of the multipath bias (0 = off; 1 = a single diffuse bounce at full albedo).
    #[serde(default)]
    pub multipath: f64,
    /// Sub-samples per pixel side used to mix phasors at depth edges ("flying pixels").
    #[serde(default = "d_tof_supersample")]
    pub supersample: u32,
    /// Whether noise is applied.
    #[serde(default = "d_true")]
    pub noise_enabled: bool,
}

impl TofConfig {
    /// Speed of light in vacuum, m/s.
    pub const SPEED_OF_LIGHT_M_S: f64 = 299_792_458.0;

    /// Non-ambiguity range `c / (2 f_mod)`, metres.
    pub fn ambiguity_range_m(&self) -> f64 {
        Self::SPEED_OF_LIGHT_M_S / (2.0 * self.modulation_hz)
    }

    /// Intrinsics matching the field of view.
    pub fn intrinsics(&self) -> CameraIntrinsics {
        let fx = f64::from(self.width) / 2.0 / (self.hfov_deg.to_radians() / 2.0).tan();
        let fy = f64::from(self.height) / 2.0 / (self.vfov_deg.to_radians() / 2.0).tan();
        CameraIntrinsics {
            width: self.width,
            height: self.height,
            fx,
            fy,
            cx: (f64::from(self.width) - 1.0) / 2.0,
            cy: (f64::from(self.height) - 1.0) / 2.0,
            distortion: Distortion::default(),
        }
    }
}

impl Default for TofConfig {
    fn default() -> Self {
        Self {
            width: d_176(),
            height: d_144(),
            hfov_deg: d_tof_hfov(),
            vfov_deg: d_tof_vfov(),
            modulation_hz: d_tof_fmod(),
            integration_time_s: d_tof_ref_integration(),
            noise_reference: TofNoiseReference::default(),
            saturation_rel: d_tof_saturation(),
            background_rel: d_tof_background(),
            multipath: 0.0,
            supersample: d_tof_supersample(),
            noise_enabled: true,
        }
    }
}

fn d_true() -> bool {
    true
}
fn d_half() -> f64 {
    0.5
}
fn d_640() -> u32 {
    640
}
fn d_480() -> u32 {
    480
}
fn d_176() -> u32 {
    176
}
fn d_144() -> u32 {
    144
}
fn d_full_well() -> f64 {
    // Sony ICX424-class CCD.
    12_000.0
}
fn d_read_noise() -> f64 {
    12.0
}
fn d_adc_bits() -> u32 {
    8
}
fn d_exposure() -> f64 {
    220.0
}
fn d_dfd_exposure() -> f64 {
    120.0
}
fn d_bb2_focal() -> f64 {
    3.8e-3
}
fn d_bb2_pitch() -> f64 {
    7.4e-6
}
fn d_bb2_baseline() -> f64 {
    0.12
}
fn d_stripe_period() -> f64 {
    6.0
}
fn d_projector_irradiance() -> f64 {
    1.0
}
fn d_dfd_pitch() -> f64 {
    9.9e-6
}
fn d_dfd_focal() -> f64 {
    0.025
}
fn d_dfd_aperture() -> f64 {
    // f/2.
    0.0125
}
fn d_focus_near() -> f64 {
    0.70
}
fn d_focus_far() -> f64 {
    0.95
}
fn d_tof_ref_distance() -> f64 {
    1.30
}
fn d_tof_ref_albedo() -> f64 {
    0.9
}
fn d_tof_ref_integration() -> f64 {
    8.5e-3
}
fn d_tof_ref_sigma() -> f64 {
    0.004
}
fn d_tof_hfov() -> f64 {
    43.6
}
fn d_tof_vfov() -> f64 {
    34.6
}
fn d_tof_fmod() -> f64 {
    30e6
}
fn d_tof_saturation() -> f64 {
    40.0
}
fn d_tof_background() -> f64 {
    1.0
}
fn d_tof_supersample() -> u32 {
    3
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tof_ambiguity_range_and_fov() {
        let t = TofConfig::default();
        assert!((t.ambiguity_range_m() - 4.9965).abs() < 1e-3);
        let k = t.intrinsics();
        assert!((k.hfov_rad().to_degrees() - 43.6).abs() < 1e-9);
        assert!((k.fx - 220.0).abs() < 1.0 && (k.fy - 231.0).abs() < 1.0, "{k:?}");
    }

    #[test]
    fn defocus_focal_planes_bracket_the_bin() {
        let d = DefocusConfig::default();
        let (s_near, s_far) = (d.sensor_distance_near_m(), d.sensor_distance_far_m());
        assert!(s_near > s_far);
        // Sharp at the focal plane, blurred elsewhere; the blur curves cross between them.
        assert!(d.blur_diameter_m(d.focus_near_m, s_near) < 1e-12);
        assert!(d.blur_diameter_m(0.86, s_near) > 0.0 && d.blur_diameter_m(0.86, s_far) > 0.0);
        let f = |u: f64| d.blur_diameter_m(u, s_near) - d.blur_diameter_m(u, s_far);
        assert!(f(d.focus_near_m) < 0.0 && f(d.focus_far_m) > 0.0);
    }

    #[test]
    fn configs_without_the_newer_fields_still_parse() {
        let tof: TofConfig = serde_json::from_str(r#"{"integration_time_s": 0.005, "noise_reference": {"sigma_m": 0.004}}"#).expect("parses");
        assert_eq!(tof.background_rel, TofConfig::default().background_rel);
        assert_eq!(tof.noise_reference.modulation_hz, 30e6);
        let dfd: DefocusConfig = serde_json::from_str("{}").expect("parses");
        assert_eq!(dfd, DefocusConfig::default());
        assert!(serde_json::from_str::<TofConfig>(r#"{"background": 1.0}"#).is_err(), "unknown fields are still rejected");
    }

    #[test]
    fn bumblebee_defaults() {
        let s = StereoConfig::default();
        assert!((s.calibration().focal_baseline_px_m() - 61.62).abs() < 0.01);
    }
}
