//! Active depth from defocus (paper §3; fact sheet §3c).
//!
//! The sensor projects evenly spaced stripes along its own optical path and captures a
//! near-focused and a far-focused image. Blur attenuates the stripes' fundamental more in
//! the image whose focal plane is farther from the surface, so the normalised ratio of the
//! two focus measures, `q = (g_n − g_f)/(g_n + g_f)`, is a monotone function of depth between
//! the focal planes that does not depend on albedo or light level. Here:
//!
//! 1. **Focus operator** (module `focus`): a complex Gabor filter tuned to the stripes — carrier
//!    across them at `2π/P`, a box envelope of `window_periods` whole periods across and
//!    `window_along_px` along — whose squared magnitude `g` is the locally accumulated
//!    stripe energy (coherently: the stripes' phase is fixed in the image).
//! 2. **Ratio** `q` per pixel.
//! 3. **Depth** through a calibration made the way a real sensor is calibrated
//!    ([`DfdCalibration::from_plates`]): a flat plate perpendicular to the optical axis,
//!    lit by the projector, imaged at known distances; the median `q` of each view is one
//!    knot, and a monotone cubic through the knots `(q, 1/z)` maps any `q` inside their range
//!    to depth. Nothing here knows the lens: no blur formula is used.
//!
//! # Calibration procedure (what the cell must provide)
//! - Plate views at **at least 2, better 10–15 distances**, spanning a little more than the
//!   depths to be measured (for the bin cell: 0.62–0.90 m every 2 cm covers the heap,
//!   0.66–0.86 m, with margin). Ratios outside the calibrated range give no depth, and
//!   between the plates the curve is interpolated, so closer plates give a smaller
//!   interpolation error.
//! - Each view: a matte plate filling the field of view, perpendicular to the optical axis,
//!   the projector on, at the sensor's normal exposure, **not saturated** (a mid-grey plate,
//!   albedo about 0.4–0.5, stays below full scale at the bin's exposure). No image without
//!   the projector is needed: the ratio cancels albedo and ambient light.
//! - The calibration is only valid for the same operator settings (period, orientation,
//!   window); [`depth_from_defocus`] checks them.
//! - The optics must be telecentric (or the two images registered): both images are read
//!   in the near image's pixel grid.
//!
//! # Confidence
//! `confidence = ramp(amplitude; min_amplitude → full_amplitude) · (1 − saturated/max)`
//! (at least 0.001 where there is a depth),
//! where `amplitude = √((g_n + g_f)/2)` is the stripe amplitude in grey levels and
//! `saturated` the fraction of the window's pixels at the saturation level in either image.
//! Depth is `0` (and confidence `0`) where the amplitude is below `min_amplitude` (dark or
//! shadowed surfaces, no surface), where more than `max_saturated_fraction` of the window is
//! saturated (clipping flattens the sharper image's stripes and biases `q`), where `q`
//! lies outside the calibrated range, and within `border_px` of the image edge.

mod curve;
mod focus;

use ct_types::{GrayImage, Image};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{BinVisionError, check_not_empty};
use crate::{DepthMap, Result};
use curve::{DenseCurve, Monotone};
use focus::{FocusMeasures, Operator};

/// Largest window area, pixels (keeps the integer sums of the operator inside `i32`).
pub const MAX_WINDOW_AREA_PX: usize = 4096;

/// Focus operator and ratio settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DfdConfig {
    /// Period of the projected stripes on the sensor, pixels (at least 3). An integer
    /// period makes the operator exactly blind to the mean level and to the stripe phase.
    pub stripe_period_px: f64,
    /// Whether the stripes run along the image rows (the renderer's
    /// `StripeProjector::horizontal`); `false` for vertical stripes.
    #[serde(default)]
    pub horizontal_stripes: bool,
    /// Window across the stripes, in stripe periods (its length in pixels is
    /// `round(window_periods · stripe_period_px)`).
    #[serde(default = "d_window_periods")]
    pub window_periods: usize,
    /// Window along the stripes, pixels.
    #[serde(default = "d_window_along")]
    pub window_along_px: usize,
    /// Stripe amplitude (grey levels) below which a pixel gets no depth.
    #[serde(default = "d_min_amplitude")]
    pub min_amplitude: f64,
    /// Stripe amplitude (grey levels) at and above which the amplitude term of the
    /// confidence is 1.
    #[serde(default = "d_full_amplitude")]
    pub full_amplitude: f64,
    /// Grey level at or above which a pixel is saturated.
    #[serde(default = "d_saturation_level")]
    pub saturation_level: u8,
    /// Largest fraction of saturated pixels in a window that still gives depth.
    #[serde(default = "d_max_saturated")]
    pub max_saturated_fraction: f64,
    /// Pixels this close to the image edge get no depth: their windows, moved inward, still
    /// see blur circles cut by the edge of the field (in rendered images the light from
    /// beyond the field is missing). Measured on plates: errors up to 4 % within 7 px of
    /// the edge, none beyond 8 px.
    #[serde(default = "d_border")]
    pub border_px: usize,
}

fn d_window_periods() -> usize {
    2
}
fn d_window_along() -> usize {
    12
}
fn d_min_amplitude() -> f64 {
    4.0
}
fn d_full_amplitude() -> f64 {
    16.0
}
fn d_saturation_level() -> u8 {
    255
}
fn d_max_saturated() -> f64 {
    0.05
}
fn d_border() -> usize {
    8
}

impl Default for DfdConfig {
    fn default() -> Self {
        Self {
            stripe_period_px: 6.0,
            horizontal_stripes: false,
            window_periods: d_window_periods(),
            window_along_px: d_window_along(),
            min_amplitude: d_min_amplitude(),
            full_amplitude: d_full_amplitude(),
            saturation_level: d_saturation_level(),
            max_saturated_fraction: d_max_saturated(),
            border_px: d_border(),
        }
    }
}

fn config_error(
    field: &'static str,
    value: impl ToString,
    expected: &'static str,
) -> BinVisionError {
    BinVisionError::Config {
        field,
        value: value.to_string(),
        expected,
    }
}

impl DfdConfig {
    /// Window length across the stripes, pixels.
    pub fn window_across_px(&self) -> usize {
        (self.window_periods as f64 * self.stripe_period_px).round() as usize
    }

    /// `Err(Config)` naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        let p = self.stripe_period_px;
        if !(p.is_finite() && (3.0..=1000.0).contains(&p)) {
            return Err(config_error(
                "stripe_period_px",
                p,
                "a stripe period of 3 to 1000 px",
            ));
        }
        if !(1..=256).contains(&self.window_periods) {
            return Err(config_error(
                "window_periods",
                self.window_periods,
                "1 to 256 periods",
            ));
        }
        if self.window_along_px == 0 {
            return Err(config_error("window_along_px", 0, "at least 1 px"));
        }
        if self.window_across_px() * self.window_along_px > MAX_WINDOW_AREA_PX {
            return Err(config_error(
                "window_along_px",
                self.window_along_px,
                "a window of at most 4096 px (window_periods · stripe_period_px · window_along_px)",
            ));
        }
        if !(self.min_amplitude.is_finite() && self.min_amplitude >= 0.0) {
            return Err(config_error(
                "min_amplitude",
                self.min_amplitude,
                "a finite amplitude >= 0 grey levels",
            ));
        }
        if !(self.full_amplitude.is_finite() && self.full_amplitude > self.min_amplitude) {
            return Err(config_error(
                "full_amplitude",
                self.full_amplitude,
                "a finite amplitude above min_amplitude",
            ));
        }
        if self.saturation_level == 0 {
            return Err(config_error(
                "saturation_level",
                0,
                "a grey level of 1 to 255",
            ));
        }
        if !(0.0..=1.0).contains(&self.max_saturated_fraction) {
            return Err(config_error(
                "max_saturated_fraction",
                self.max_saturated_fraction,
                "a fraction in [0, 1]",
            ));
        }
        if self.border_px > 1000 {
            return Err(config_error("border_px", self.border_px, "at most 1000 px"));
        }
        Ok(())
    }

    fn operator(&self) -> Operator {
        Operator {
            period_px: self.stripe_period_px,
            horizontal_stripes: self.horizontal_stripes,
            n_across: self.window_across_px(),
            n_along: self.window_along_px,
            saturation_level: self.saturation_level,
        }
    }

    fn settings(&self) -> OperatorSettings {
        OperatorSettings {
            stripe_period_px: self.stripe_period_px,
            horizontal_stripes: self.horizontal_stripes,
            window_across_px: self.window_across_px(),
            window_along_px: self.window_along_px,
        }
    }
}

/// One calibration capture: the near- and far-focused images of a flat plate perpendicular
/// to the optical axis at a known distance.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateView {
    /// Near-focused image.
    pub near: GrayImage,
    /// Far-focused image.
    pub far: GrayImage,
    /// Distance of the plate along the optical axis, metres.
    pub distance_m: f64,
}

/// The focus-operator settings a calibration was made with (they must match at use).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorSettings {
    /// Stripe period, pixels.
    pub stripe_period_px: f64,
    /// Stripes along the rows.
    pub horizontal_stripes: bool,
    /// Window across the stripes, pixels.
    pub window_across_px: usize,
    /// Window along the stripes, pixels.
    pub window_along_px: usize,
}

/// What one plate view gave.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateKnot {
    /// Plate distance along the optical axis, metres.
    pub distance_m: f64,
    /// Median focus ratio `q` over the valid pixels.
    pub ratio: f64,
    /// Robust spread of `q` over the plate (1.4826 · median absolute deviation).
    pub ratio_spread: f64,
    /// Median stripe amplitude, grey levels.
    pub amplitude: f64,
    /// Fraction of the view's pixels that were valid.
    pub valid_fraction: f64,
}

/// The map from the normalised focus ratio to depth, made from plate views (as JSON,
/// [`DfdCalibration::to_json`], the `dfd` field of the `dfd.json` that `celltwin vision dfd
/// --calib` reads).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DfdCalibration {
    /// Image width the calibration was made for, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// The operator it was made with.
    pub operator: OperatorSettings,
    /// One knot per plate, by increasing distance.
    pub plates: Vec<PlateKnot>,
}

/// Confidence of the weakest pixel that still has a depth.
const MIN_CONFIDENCE: f32 = 1e-3;

/// Least fraction of a plate view's pixels that must carry unsaturated stripes.
const MIN_VALID_FRACTION: f64 = 0.25;

impl DfdCalibration {
    /// Builds the calibration from plate views at two or more distances (see the module
    /// doc for what the views must show). Errors: fewer than 2 views, empty or mismatched
    /// images, bad or repeated distances, a view with too few pixels carrying unsaturated
    /// stripes, ratios that are not strictly monotonic in distance.
    pub fn from_plates(views: &[PlateView], config: &DfdConfig) -> Result<Self> {
        config.validate()?;
        if views.len() < 2 {
            return Err(BinVisionError::Calibration(format!(
                "needs plate views at 2 or more distances, got {}",
                views.len()
            )));
        }
        let (width, height) = (views[0].near.width(), views[0].near.height());
        for v in views {
            check_pair(
                &v.near,
                &v.far,
                "plate view near image",
                "plate view far image",
            )?;
            if v.near.width() != width || v.near.height() != height {
                return Err(BinVisionError::SizeMismatch {
                    what: "plate view",
                    got_width: v.near.width(),
                    got_height: v.near.height(),
                    expected_from: "the first plate view",
                    expected_width: width,
                    expected_height: height,
                });
            }
            if !(v.distance_m.is_finite() && v.distance_m > 0.0) {
                return Err(BinVisionError::Calibration(format!(
                    "plate distance {} m is not a finite distance > 0",
                    v.distance_m
                )));
            }
        }
        check_window_fits(config, width, height)?;
        let op = config.operator();
        let mut plates: Vec<PlateKnot> = views
            .par_iter()
            .map(|v| plate_knot(v, &op, config))
            .collect::<Result<_>>()?;
        plates.sort_by(|a, b| a.distance_m.total_cmp(&b.distance_m));
        let calibration = Self {
            width,
            height,
            operator: config.settings(),
            plates,
        };
        calibration.validate()?;
        Ok(calibration)
    }

    /// `Err(Calibration)` unless the calibration is usable: a size, at least two plates at
    /// strictly increasing finite distances with finite ratios in `[-1, 1]` that are
    /// strictly monotonic in distance.
    pub fn validate(&self) -> Result<()> {
        check_not_empty("calibration", self.width, self.height)?;
        if self.plates.len() < 2 {
            return Err(BinVisionError::Calibration(format!(
                "needs plates at 2 or more distances, has {}",
                self.plates.len()
            )));
        }
        for p in &self.plates {
            if !(p.distance_m.is_finite()
                && p.distance_m > 0.0
                && p.ratio.is_finite()
                && (-1.0..=1.0).contains(&p.ratio))
            {
                return Err(BinVisionError::Calibration(format!(
                    "plate at {} m has ratio {}: expected a finite distance > 0 and a ratio in [-1, 1]",
                    p.distance_m, p.ratio
                )));
            }
        }
        let mut sign = 0.0;
        for w in self.plates.windows(2) {
            if w[1].distance_m <= w[0].distance_m {
                return Err(BinVisionError::Calibration(format!(
                    "plate distances must be distinct and increasing: {} m then {} m",
                    w[0].distance_m, w[1].distance_m
                )));
            }
            let d = (w[1].ratio - w[0].ratio).signum();
            if w[1].ratio == w[0].ratio || (sign != 0.0 && d != sign) {
                return Err(BinVisionError::Calibration(format!(
                    "focus ratio is not strictly monotonic in distance: {:.4} at {} m, {:.4} at {} m (are the plates between the focal planes and lit by the projector?)",
                    w[0].ratio, w[0].distance_m, w[1].ratio, w[1].distance_m
                )));
            }
            sign = d;
        }
        Ok(())
    }

    /// Range of focus ratios the calibration covers, `(min, max)`.
    pub fn ratio_range(&self) -> (f64, f64) {
        let r = self.plates.iter().map(|p| p.ratio);
        (
            r.clone().fold(f64::INFINITY, f64::min),
            r.fold(f64::NEG_INFINITY, f64::max),
        )
    }

    /// Depth range covered, metres, `(nearest, farthest plate)`.
    pub fn depth_range_m(&self) -> (f64, f64) {
        (
            self.plates[0].distance_m,
            self.plates[self.plates.len() - 1].distance_m,
        )
    }

    /// The calibration as pretty JSON (a sensor's `dfd.json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Reads and validates a calibration from JSON.
    pub fn from_json(json: &str) -> Result<Self> {
        let c: Self = serde_json::from_str(json).map_err(|e| {
            BinVisionError::Calibration(format!("malformed dfd calibration JSON: {e}"))
        })?;
        c.validate()?;
        Ok(c)
    }

    /// Depth (metres) for a focus ratio `q`, or `None` outside the calibrated range.
    pub fn depth_of_ratio(&self, q: f64) -> Option<f64> {
        let (lo, hi) = self.ratio_range();
        (q >= lo && q <= hi).then(|| 1.0 / self.inverse_depth_curve().eval(q))
    }

    fn inverse_depth_curve(&self) -> Monotone {
        let mut knots: Vec<(f64, f64)> = self
            .plates
            .iter()
            .map(|p| (p.ratio, 1.0 / p.distance_m))
            .collect();
        knots.sort_by(|a, b| a.0.total_cmp(&b.0));
        Monotone::new(
            knots.iter().map(|k| k.0).collect(),
            knots.iter().map(|k| k.1).collect(),
        )
    }
}

fn check_pair(
    near: &GrayImage,
    far: &GrayImage,
    what_near: &'static str,
    what_far: &'static str,
) -> Result<()> {
    check_not_empty(what_near, near.width(), near.height())?;
    check_not_empty(what_far, far.width(), far.height())?;
    if !near.same_size(far) {
        return Err(BinVisionError::SizeMismatch {
            what: what_far,
            got_width: far.width(),
            got_height: far.height(),
            expected_from: what_near,
            expected_width: near.width(),
            expected_height: near.height(),
        });
    }
    Ok(())
}

fn check_window_fits(config: &DfdConfig, width: usize, height: usize) -> Result<()> {
    let (ww, wh) = config.operator().window_wh();
    if width < ww || height < wh {
        return Err(BinVisionError::ImageTooSmall {
            what: "dfd images",
            width,
            height,
            min_width: ww,
            min_height: wh,
        });
    }
    Ok(())
}

/// Median of `v` (non-empty), reordering it.
fn median(v: &mut [f32]) -> f64 {
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f32::total_cmp);
    f64::from(*m)
}

fn valid(m: &FocusMeasures, i: usize, config: &DfdConfig) -> bool {
    f64::from(m.amplitude[i]) >= config.min_amplitude
        && f64::from(m.saturated[i]) <= config.max_saturated_fraction
}

fn plate_knot(view: &PlateView, op: &Operator, config: &DfdConfig) -> Result<PlateKnot> {
    let (w, h) = (view.near.width(), view.near.height());
    let m = focus::measure(view.near.as_slice(), view.far.as_slice(), w, h, op);
    let b = config.border_px;
    let inside = |i: usize| {
        (b..w.saturating_sub(b)).contains(&(i % w)) && (b..h.saturating_sub(b)).contains(&(i / w))
    };
    let idx: Vec<usize> = (0..w * h)
        .filter(|&i| inside(i) && valid(&m, i, config))
        .collect();
    let valid_fraction = idx.len() as f64 / (w * h) as f64;
    if valid_fraction < MIN_VALID_FRACTION {
        return Err(BinVisionError::Calibration(format!(
            "plate view at {} m: only {:.1} % of pixels carry unsaturated stripes (amplitude >= {} grey levels, at most {} saturated); the plate must fill the view, lit by the projector, below full scale",
            view.distance_m,
            100.0 * valid_fraction,
            config.min_amplitude,
            config.max_saturated_fraction
        )));
    }
    let mut q: Vec<f32> = idx.iter().map(|&i| m.ratio[i]).collect();
    let ratio = median(&mut q);
    let mut dev: Vec<f32> = q
        .iter()
        .map(|&v| (f64::from(v) - ratio).abs() as f32)
        .collect();
    let ratio_spread = 1.4826 * median(&mut dev);
    let mut a: Vec<f32> = idx.iter().map(|&i| m.amplitude[i]).collect();
    Ok(PlateKnot {
        distance_m: view.distance_m,
        ratio,
        ratio_spread,
        amplitude: median(&mut a),
        valid_fraction,
    })
}

/// Depth from the two images through `calibration` (see the module doc for the
/// confidence). Errors: empty images, images of different sizes or of another size than
/// the calibration's, a config out of range or with other operator settings than the
/// calibration's, an invalid calibration.
pub fn depth_from_defocus(
    near: &GrayImage,
    far: &GrayImage,
    calibration: &DfdCalibration,
    config: &DfdConfig,
) -> Result<DepthMap> {
    config.validate()?;
    calibration.validate()?;
    check_pair(near, far, "near image", "far image")?;
    if near.width() != calibration.width || near.height() != calibration.height {
        return Err(BinVisionError::SizeMismatch {
            what: "near image",
            got_width: near.width(),
            got_height: near.height(),
            expected_from: "the calibration",
            expected_width: calibration.width,
            expected_height: calibration.height,
        });
    }
    if config.settings() != calibration.operator {
        return Err(BinVisionError::Calibration(format!(
            "made with operator {:?} but the config asks for {:?}",
            calibration.operator,
            config.settings()
        )));
    }
    let (w, h) = (near.width(), near.height());
    check_window_fits(config, w, h)?;
    let curve = DenseCurve::of(&calibration.inverse_depth_curve());
    let (a0, a1) = (config.min_amplitude as f32, config.full_amplitude as f32);
    let max_sat = config.max_saturated_fraction as f32;
    let e0 = a0 * a0;
    let inv_ramp = 1.0 / (a1 - a0);
    let inv_sat = if max_sat > 0.0 { 1.0 / max_sat } else { 0.0 };
    let b = config.border_px;
    let (mut depth, mut confidence): (Vec<f32>, Vec<f32>) = focus::map_measures(
        near.as_slice(),
        far.as_slice(),
        w,
        h,
        &config.operator(),
        &|row: focus::RowMeasures<'_>, d_row: &mut [f32], c_row: &mut [f32]| {
            for (i, (d, c)) in d_row.iter_mut().zip(c_row.iter_mut()).enumerate() {
                let (e, sat) = (row.energy[i], row.saturated[i]);
                if e < e0 || sat > max_sat {
                    continue;
                }
                let Some(z) = curve.depth(row.ratio[i]) else {
                    continue;
                };
                let c_amp = ((e.sqrt() - a0) * inv_ramp).clamp(0.0, 1.0);
                *d = z;
                *c = (c_amp * (1.0 - sat * inv_sat)).max(MIN_CONFIDENCE);
            }
        },
    );
    for img in [&mut depth, &mut confidence] {
        for (y, row) in img.chunks_mut(w).enumerate() {
            if y < b || y + b >= h {
                row.fill(0.0);
            } else {
                row[..b.min(w)].fill(0.0);
                row[w.saturating_sub(b)..].fill(0.0);
            }
        }
    }
    let image = |v: Vec<f32>| {
        Image::from_vec(w, h, v)
            .ok_or_else(|| BinVisionError::Calibration("internal: depth buffer size".into()))
    };
    Ok(DepthMap {
        depth_m: image(depth)?,
        confidence: image(confidence)?,
    })
}

/// The per-pixel focus ratio `q` and stripe amplitude of a pair (for diagnostics and for
/// checking a calibration on new plate views).
pub fn focus_ratio(
    near: &GrayImage,
    far: &GrayImage,
    config: &DfdConfig,
) -> Result<(Image<f32>, Image<f32>)> {
    config.validate()?;
    check_pair(near, far, "near image", "far image")?;
    let (w, h) = (near.width(), near.height());
    check_window_fits(config, w, h)?;
    let m = focus::measure(near.as_slice(), far.as_slice(), w, h, &config.operator());
    let image = |v: Vec<f32>| {
        Image::from_vec(w, h, v)
            .ok_or_else(|| BinVisionError::Calibration("internal: ratio buffer size".into()))
    };
    Ok((image(m.ratio)?, image(m.amplitude)?))
}
