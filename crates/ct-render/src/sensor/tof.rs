//! SR4000 amplitude-modulated continuous-wave time of flight (fact sheet §3b).
//!
//! **Geometry.** 176×144 pixels over 43.6° × 34.6° (`fx ≈ 220`, `fy ≈ 231` px, from
//! [`TofConfig::intrinsics`]). Each pixel is rasterized `supersample`² times; its sub-samples
//! see the surfaces inside its footprint.
//!
//! **Signal.** The LEDs sit at the optical centre. A sub-sample on a surface of albedo `ρ` at
//! radial distance `d`, tilted by `θ` from its ray, returns the amplitude
//! `a = A_ref · (ρ/ρ_ref) · cos θ · (d_ref/d)² · (t_int/t_ref) / supersample²` with phase
//! `φ = 2π d / L`, `L = c / (2 f_mod)` (4.997 m at 30 MHz). A pixel measures the phasor sum
//! of its sub-samples, so a pixel straddling a depth edge reads a distance between the two
//! surfaces weighted by their amplitudes (a "flying" pixel). Pixels whose sub-samples all lie
//! on one surface within [`PURE_PIXEL_DEPTH_SPREAD_M`] are evaluated once at their centre.
//!
//! **Noise.** Four-phase sampling `A_k = B + A·cos(φ − kπ/2)` with shot noise gives
//! `I = A₀ − A₂ = 2A cos φ + n_I`, `Q = A₁ − A₃ = 2A sin φ + n_Q` with `n_I, n_Q ~ N(0, 2B)`, so
//! `σ_φ = √B / (√2·A)` and `σ_d = L/(2π)·σ_φ`. The offset is `B = B_bg + A_dc`: a background
//! `B_bg = background_rel · A_ref · t_int/t_ref` plus the received light's own DC (the sum of
//! the sub-sample amplitudes). The electron scale `A_ref` is fixed so that the reference wall
//! of [`ct_types::sensor::TofNoiseReference`] (albedo 0.9 at 1.30 m, 8.5 ms, 30 MHz) gives exactly its measured
//! σ = 4.0 mm: `A_ref = (1 + background_rel) / (2 σ_φ,ref²)`. Noise comes from the stream
//! `"<sensor>/iq/<frame>"`, two words per pixel.
//!
//! **Outputs.** Distance `atan2(Q, I)·L/(2π)` wrapped into `[0, L)`; amplitude
//! `√(I² + Q²)/2` relative to `A_ref`; confidence `σ_c² / (σ_c² + σ̂_d²)` with
//! `σ_c` = [`CONFIDENCE_SIGMA_M`] and `σ̂_d` the noise the camera predicts from its own
//! amplitude. A pixel whose true amplitude exceeds `saturation_rel · A_ref` is saturated
//! (distance 0, confidence 0); one whose measured amplitude is below
//! [`DETECTION_SNR`] times the noise is not detected (distance 0, confidence 0).
//!
//! **Multipath** (`multipath > 0`): every visible surface patch (a grid of about
//! [`MULTIPATH_PATCHES`] patches of the image) lit by the LEDs re-emits diffusely; the light
//! a pixel receives from each patch arrives with the longer path `d_patch + r + d`, adding a
//! phasor that biases distances long, most in concave corners. Visibility between patch and
//! pixel is not tested.
//!
//! **Not modelled:** lens scattering (Jamtsho & Lichti), temperature drift, the systematic
//! "wiggling" error, motion blur between the four samples.

use std::f64::consts::PI;

use ct_types::{Iso3, TofConfig};
use rand::Rng;
use rayon::prelude::*;

use crate::camera::{Camera, Pinhole, RayGrid};
use crate::error::{RenderError, check_range};
use crate::noise::{normal_from_word, row_rng};
use crate::raster::{BAND_ROWS, ShadeTri, VisBand};
use crate::renderer::Frame;
use crate::scene::ShadeMaterial;
use crate::sensor::{GroundTruth, SensorOutput, TofImages};
use crate::view::image_of;

/// Sub-samples of one instance that lie within this distance of the plane of the pixel's
/// centre triangle make a pure pixel, evaluated once at its centre.
pub const PURE_PIXEL_DEPTH_SPREAD_M: f32 = 0.01;

/// Predicted distance noise at which confidence falls to one half, metres.
pub const CONFIDENCE_SIGMA_M: f64 = 0.02;

/// Measured amplitude, in units of the amplitude noise, below which nothing is detected.
/// Noise alone exceeds it with probability `exp(−SNR²/2)` ≈ 4·10⁻⁶ per pixel (one false
/// return in about ten frames of empty space); the reference wall has an SNR near 200.
pub const DETECTION_SNR: f64 = 5.0;

/// Approximate number of secondary-reflector patches of the multipath model.
pub const MULTIPATH_PATCHES: usize = 144;

fn validate(cfg: &TofConfig, name: &str) -> Result<(), RenderError> {
    let field = |f: &str| format!("{name}.{f}");
    check_range(&field("modulation_hz"), cfg.modulation_hz, 1e5..=1e10, "a modulation frequency between 100 kHz and 10 GHz")?;
    check_range(&field("integration_time_s"), cfg.integration_time_s, 1e-6..=1.0, "an integration time between 1 µs and 1 s")?;
    check_range(&field("hfov_deg"), cfg.hfov_deg, 0.1..=170.0, "a field of view between 0.1° and 170°")?;
    check_range(&field("vfov_deg"), cfg.vfov_deg, 0.1..=170.0, "a field of view between 0.1° and 170°")?;
    check_range(&field("supersample"), f64::from(cfg.supersample), 1.0..=8.0, "1 to 8 sub-samples per pixel side")?;
    check_range(&field("saturation_rel"), cfg.saturation_rel, 1e-3..=1e6, "a saturation level > 0")?;
    check_range(&field("background_rel"), cfg.background_rel, 0.0..=1e6, "a finite background >= 0")?;
    check_range(&field("multipath"), cfg.multipath, 0.0..=10.0, "a multipath strength in [0, 10]")?;
    let r = &cfg.noise_reference;
    check_range(&field("noise_reference.distance_m"), r.distance_m, 1e-3..=1e4, "a distance > 0")?;
    check_range(&field("noise_reference.albedo"), r.albedo, 1e-4..=1.0, "an albedo in (0, 1]")?;
    check_range(&field("noise_reference.integration_time_s"), r.integration_time_s, 1e-6..=1.0, "an integration time > 0")?;
    check_range(&field("noise_reference.sigma_m"), r.sigma_m, 1e-7..=10.0, "a σ > 0")?;
    check_range(&field("noise_reference.modulation_hz"), r.modulation_hz, 1e5..=1e10, "a modulation frequency > 0")?;
    Ok(())
}

/// The signal and noise constants of a configuration.
#[derive(Clone, Copy, Debug)]
struct Signal {
    /// Ambiguity range, metres.
    range_m: f64,
    /// Amplitude of the reference wall at the reference integration time, electrons.
    a_ref: f64,
    /// `a = k · albedo · cos θ / d²` for one whole pixel at this integration time.
    k: f64,
    /// Background of the samples, electrons.
    background: f64,
    /// Amplitude at which a pixel saturates, electrons.
    saturation: f64,
    /// `2π / L`.
    radians_per_metre: f64,
}

impl Signal {
    fn of(cfg: &TofConfig) -> Self {
        let r = &cfg.noise_reference;
        let l_ref = TofConfig::SPEED_OF_LIGHT_M_S / (2.0 * r.modulation_hz);
        let sigma_phi = r.sigma_m * 2.0 * PI / l_ref;
        let a_ref = (1.0 + cfg.background_rel) / (2.0 * sigma_phi * sigma_phi);
        let t = cfg.integration_time_s / r.integration_time_s;
        Self {
            range_m: cfg.ambiguity_range_m(),
            a_ref,
            k: a_ref * r.distance_m * r.distance_m / r.albedo * t,
            background: cfg.background_rel * a_ref * t,
            saturation: cfg.saturation_rel * a_ref,
            radians_per_metre: 2.0 * PI / cfg.ambiguity_range_m(),
        }
    }

    /// Amplitude (electrons) of a whole pixel on a surface.
    #[inline]
    fn amplitude(&self, albedo: f32, cos: f32, d: f32) -> f64 {
        self.k * f64::from(albedo) * f64::from(cos.max(0.0)) / f64::from(d * d)
    }

    /// Phase of a round trip to radial distance `d`.
    #[inline]
    fn phase(&self, d: f64) -> f64 {
        d * self.radians_per_metre
    }
}

/// What a pixel receives before noise.
#[derive(Clone, Copy, Debug, Default)]
struct Received {
    /// Phasor (electrons).
    re: f64,
    im: f64,
    /// Sum of the contributing amplitudes (the DC of the received light).
    dc: f64,
    /// Phase when the pixel is pure (one surface); otherwise `None` and the phasor holds it.
    pure_phase: Option<f64>,
}

/// Radial distance and cosine of incidence along normalised ray `(x, y)` at depth `z`.
#[inline]
fn radial(x: f32, y: f32, z: f32, n: [f32; 3]) -> (f32, f32) {
    let len = (x * x + y * y + 1.0).sqrt();
    let cos = -(n[0] * x + n[1] * y + n[2]) / len;
    (z * len, cos)
}

/// `(sin x, cos x)` to about 1e-15 for any finite `x` (a polynomial after reduction to
/// `[−π/4, π/4]`, several times faster than the library call).
#[inline]
fn sin_cos(x: f64) -> (f64, f64) {
    // Adding and removing 1.5·2⁵² rounds to the nearest integer without a library call.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let q = (x * (2.0 / PI) + ROUND) - ROUND;
    let r = x - q * (PI / 2.0);
    let r2 = r * r;
    let s = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0 + r2 * (-1.0 / 39_916_800.0 + r2 * (1.0 / 6_227_020_800.0 + r2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0 + r2 * (-1.0 / 3_628_800.0 + r2 * (1.0 / 479_001_600.0 + r2 * (-1.0 / 87_178_291_200.0 + r2 * (1.0 / 20_922_789_888_000.0))))))));
    match (q as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `atan2(q, i)`, by its series where `|q| ≤ i/4` (error below 1e-9) and the library
/// otherwise.
#[inline]
fn atan2(q: f64, i: f64) -> f64 {
    if i > 0.0 && q.abs() <= 0.25 * i {
        let t = q / i;
        let t2 = t * t;
        t * (1.0 + t2 * (-1.0 / 3.0 + t2 * (1.0 / 5.0 + t2 * (-1.0 / 7.0 + t2 * (1.0 / 9.0 + t2 * (-1.0 / 11.0 + t2 * (1.0 / 13.0)))))))
    } else {
        q.atan2(i)
    }
}

/// `phi` wrapped into `[0, 2π)` (with a cast where `rem_euclid` would call `fmod`).
#[inline]
fn wrap_phase(phi: f64) -> f64 {
    let turns = phi * (0.5 / PI);
    let whole = turns as i64 as f64;
    let whole = if whole > turns { whole - 1.0 } else { whole };
    ((turns - whole) * 2.0 * PI).clamp(0.0, 2.0 * PI)
}

/// The measurement stage: noise on I and Q, phase, amplitude, confidence.
struct Measure<'a> {
    signal: Signal,
    noise: bool,
    seed: u64,
    stream: &'a str,
    width: usize,
}

/// Per-row arrays of the measurement, kept between rows.
#[derive(Debug, Default)]
struct MeasureScratch {
    words: Vec<u32>,
    n1: Vec<f32>,
    n2: Vec<f32>,
    amplitude: Vec<f64>,
    phase: Vec<f64>,
    sigma: Vec<f64>,
    i: Vec<f64>,
    q: Vec<f64>,
}

impl Measure<'_> {
    /// Measures native row `py` from what its pixels `received`.
    ///
    /// The work runs in stages over the whole row (words, deviates, true phasors, noisy
    /// I/Q, outputs) so that the long arithmetic chains of neighbouring pixels overlap
    /// instead of waiting on each other.
    fn row(&self, py: usize, received: &[Received], distance: &mut [f32], amplitude: &mut [f32], confidence: &mut [f32], t: &mut MeasureScratch) {
        let signal = &self.signal;
        let n = received.len();
        for v in [&mut t.n1, &mut t.n2] {
            v.clear();
            v.resize(n, 0.0);
        }
        for v in [&mut t.amplitude, &mut t.phase, &mut t.sigma, &mut t.i, &mut t.q] {
            v.clear();
            v.resize(n, 0.0);
        }
        if self.noise {
            // Two words per pixel, in pixel order: rows keep their places in the stream.
            let mut rng = row_rng(self.seed, self.stream, py, 2 * self.width);
            t.words.clear();
            t.words.extend((0..2 * n).map(|_| rng.next_u32()));
            for (k, (a, b)) in t.n1.iter_mut().zip(t.n2.iter_mut()).enumerate() {
                *a = normal_from_word(t.words[2 * k]);
                *b = normal_from_word(t.words[2 * k + 1]);
            }
        }
        for (k, r) in received.iter().enumerate() {
            (t.amplitude[k], t.phase[k]) = match r.pure_phase {
                Some(phi) => (r.re, phi),
                None => ((r.re * r.re + r.im * r.im).sqrt(), r.im.atan2(r.re)),
            };
        }
        // I/Q in the frame rotated to the true phase, where the noise is isotropic with
        // variance 2B per component.
        for (k, r) in received.iter().enumerate() {
            let sigma = (2.0 * (signal.background + r.dc)).sqrt();
            t.sigma[k] = sigma;
            t.i[k] = 2.0 * t.amplitude[k] + sigma * f64::from(t.n1[k]);
            t.q[k] = sigma * f64::from(t.n2[k]);
        }
        let l = signal.range_m;
        let inv_a_ref = 1.0 / signal.a_ref;
        let metres_per_radian = l / (2.0 * PI);
        let m2 = metres_per_radian * metres_per_radian;
        let sc2 = CONFIDENCE_SIGMA_M * CONFIDENCE_SIGMA_M;
        let l_below = l as f32 * (1.0 - f32::EPSILON);
        let saturated = (signal.saturation * inv_a_ref) as f32;
        for k in 0..n {
            let (ii, q) = (t.i[k], t.q[k]);
            let a_meas = (ii * ii + q * q).sqrt() * 0.5;
            if t.amplitude[k] > signal.saturation {
                (distance[k], amplitude[k], confidence[k]) = (0.0, saturated, 0.0);
                continue;
            }
            amplitude[k] = (a_meas * inv_a_ref) as f32;
            let noise_floor = if self.noise { 0.5 * t.sigma[k] } else { 1e-9 * signal.a_ref };
            if a_meas <= DETECTION_SNR * noise_floor || a_meas <= 0.0 {
                (distance[k], confidence[k]) = (0.0, 0.0);
                continue;
            }
            distance[k] = ((wrap_phase(t.phase[k] + atan2(q, ii)) * metres_per_radian) as f32).min(l_below);
            // The camera's own prediction σ̂² = (L/2π)²·(B_bg + Â)/(2Â²) gives
            // σ_c²/(σ_c² + σ̂²) in one division.
            let two_a2 = 2.0 * a_meas * a_meas;
            confidence[k] = (sc2 * two_a2 / (sc2 * two_a2 + m2 * (signal.background + a_meas))) as f32;
        }
    }
}

/// The outputs of one band of native rows.
struct NativeBand<'a> {
    y0: usize,
    depth: &'a mut [f32],
    instance: &'a mut [u32],
    normal: &'a mut [[f32; 3]],
    material: &'a mut [u32],
    range: &'a mut [f32],
    received: &'a mut [Received],
    distance: &'a mut [f32],
    amplitude: &'a mut [f32],
    confidence: &'a mut [f32],
}

/// What the per-pixel stages read.
struct Pixels<'a> {
    /// Sub-samples per pixel side.
    s: usize,
    /// Native width.
    width: usize,
    /// Centre rays of the native pixels.
    native_rays: RayGrid,
    /// Rays of the sub-samples.
    sub_rays: RayGrid,
    /// Triangles of the supersampled view.
    shade: &'a [ShadeTri],
    /// Signal constants.
    signal: Signal,
    /// Scene materials.
    materials: &'a [ShadeMaterial],
}

impl Pixels<'_> {
    /// Whether every sub-sample of the pixel at raster offset `base` lies on one surface:
    /// all on the centre's triangle `t`, or all on its instance within
    /// [`PURE_PIXEL_DEPTH_SPREAD_M`] of the centre triangle's plane.
    #[inline]
    fn is_pure(&self, band: &VisBand<'_>, base: usize, rw: usize, t: u32, x: usize, y: usize) -> bool {
        let s = self.s;
        let mut one_triangle = true;
        for sy in 0..s {
            for sx in 0..s {
                let i = base + sy * rw + sx;
                if band.inv_z[i] <= 0.0 {
                    return false;
                }
                one_triangle &= band.tri[i] == t;
            }
        }
        if one_triangle {
            return true;
        }
        let centre = &self.shade[t as usize];
        for sy in 0..s {
            for sx in 0..s {
                let i = base + sy * rw + sx;
                let tri = &self.shade[band.tri[i] as usize];
                if tri.instance != centre.instance {
                    return false;
                }
                let [ux, uy] = self.sub_rays.at(x * s + sx, y * s + sy);
                let z_plane = 1.0 / (centre.iz[0] * ux + centre.iz[1] * uy + centre.iz[2]);
                if (1.0 / band.inv_z[i] - z_plane).abs() > PURE_PIXEL_DEPTH_SPREAD_M {
                    return false;
                }
            }
        }
        true
    }

    /// Fills the native rows of one raster band: ground truth at each pixel centre and the
    /// light each pixel receives from its sub-samples.
    fn band(&self, band: &VisBand<'_>, out: NativeBand<'_>, measure: Option<&Measure<'_>>) {
        let (s, w) = (self.s, self.width);
        let rw = w * s;
        let centre = s / 2;
        let rows = out.depth.len() / w.max(1);
        let mut scratch = MeasureScratch::default();
        for r in 0..rows {
            let y = out.y0 + r;
            for x in 0..w {
                let j = r * w + x;
                let base = (r * s) * rw + x * s;
                let c = base + centre * rw + centre;
                let pure = band.inv_z[c] > 0.0 && self.is_pure(band, base, rw, band.tri[c], x, out.y0 + r);
                let [rx, ry] = self.native_rays.at(x, y);
                let centre_hit = band.inv_z[c] > 0.0;
                if centre_hit {
                    let tri = &self.shade[band.tri[c] as usize];
                    let iz = tri.iz[0] * rx + tri.iz[1] * ry + tri.iz[2];
                    let z = 1.0 / if iz > 0.0 && iz < f32::INFINITY { iz } else { band.inv_z[c] };
                    let n = tri.normal_at(rx, ry);
                    out.depth[j] = z;
                    out.instance[j] = tri.instance;
                    out.normal[j] = n;
                    out.material[j] = tri.material + 1;
                    let (d, cos) = radial(rx, ry, z, n);
                    out.range[j] = d;
                    if pure {
                        let a = self.signal.amplitude(self.materials[tri.material as usize].albedo, cos, d);
                        out.received[j] = Received { re: a, im: 0.0, dc: a, pure_phase: Some(self.signal.phase(f64::from(d))) };
                        continue;
                    }
                } else {
                    out.depth[j] = 0.0;
                    out.instance[j] = 0;
                    out.normal[j] = [0.0; 3];
                    out.material[j] = 0;
                    out.range[j] = 0.0;
                }
                // A mixed pixel: the phasor sum of its sub-samples.
                let per_sub = 1.0 / (s * s) as f64;
                let mut rec = Received::default();
                for sy in 0..s {
                    for sx in 0..s {
                        let i = base + sy * rw + sx;
                        if band.inv_z[i] <= 0.0 {
                            continue;
                        }
                        let tri = &self.shade[band.tri[i] as usize];
                        let [ux, uy] = self.sub_rays.at(x * s + sx, (out.y0 + r) * s + sy);
                        let (d, cos) = radial(ux, uy, 1.0 / band.inv_z[i], tri.normal_at(ux, uy));
                        let a = self.signal.amplitude(self.materials[tri.material as usize].albedo, cos, d) * per_sub;
                        let (sin, cos_phi) = sin_cos(self.signal.phase(f64::from(d)));
                        rec.re += a * cos_phi;
                        rec.im += a * sin;
                        rec.dc += a;
                    }
                }
                out.received[j] = rec;
            }
            if let Some(m) = measure {
                let row = r * w..(r + 1) * w;
                m.row(out.y0 + r, &out.received[row.clone()], &mut out.distance[row.clone()], &mut out.amplitude[row.clone()], &mut out.confidence[row], &mut scratch);
            }
        }
    }
}

/// The native ground truth of a frame.
struct Native {
    width: usize,
    height: usize,
    depth: Vec<f32>,
    instance: Vec<u32>,
    normal: Vec<[f32; 3]>,
    material: Vec<u32>,
}

/// Adds one diffuse bounce between visible patches (see the module docs).
fn add_multipath(received: &mut [Received], g: &Native, native: &Pinhole, signal: &Signal, materials: &[ShadeMaterial], strength: f64) {
    let (w, h) = (g.width, g.height);
    let grid = native.rays();
    let rays = |x: usize, y: usize| grid.at(x, y);
    let material = |i: usize| g.material[i].checked_sub(1).map(|m| m as usize);
    let stride = ((w * h) as f64 / MULTIPATH_PATCHES as f64).sqrt().round().max(1.0) as usize;
    // Patches: position, normal, flux factor Φ_j / π (albedo · solid angle of the patch),
    // and radial distance.
    let mut patches: Vec<([f32; 3], [f32; 3], f64, f64)> = Vec::new();
    for py in (stride / 2..h).step_by(stride) {
        for px in (stride / 2..w).step_by(stride) {
            let i = py * w + px;
            let Some(m) = material(i) else { continue };
            let [x, y] = rays(px, py);
            let z = g.depth[i];
            let len2 = f64::from(x * x + y * y + 1.0);
            let solid_angle = (stride * stride) as f64 / (native.fx * native.fy) / len2.powf(1.5);
            let flux = f64::from(materials[m].albedo) * solid_angle / PI;
            patches.push(([x * z, y * z, z], g.normal[i], flux, f64::from(z) * len2.sqrt()));
        }
    }
    received.par_chunks_mut(w).enumerate().for_each(|(py, row)| {
        for (px, r) in row.iter_mut().enumerate() {
            let i = py * w + px;
            let Some(m) = material(i) else { continue };
            let [x, y] = rays(px, py);
            let z = g.depth[i];
            let p = [x * z, y * z, z];
            let n = g.normal[i];
            let d_p = f64::from(z) * f64::from(x * x + y * y + 1.0).sqrt();
            let albedo = f64::from(materials[m].albedo);
            if let Some(phi) = r.pure_phase.take() {
                let (s0, c0) = sin_cos(phi);
                let a0 = r.re;
                r.re = a0 * c0;
                r.im = a0 * s0;
            }
            for &(q, nq, flux, d_q) in &patches {
                let v = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let r2 = f64::from(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                if r2 < 1e-6 {
                    continue;
                }
                let rr = r2.sqrt();
                let cos_p = f64::from(n[0] * v[0] + n[1] * v[1] + n[2] * v[2]) / rr;
                let cos_q = -f64::from(nq[0] * v[0] + nq[1] * v[1] + nq[2] * v[2]) / rr;
                if cos_p <= 0.0 || cos_q <= 0.0 {
                    continue;
                }
                // The LEDs light the patch with k/d_q² · cos; the patch's footprint grows as
                // d_q²/cos, so its flux is independent of both.
                let a = strength * signal.k * albedo * flux * cos_q * cos_p / r2;
                let (sin, cos) = sin_cos(PI * (d_q + rr + d_p) / signal.range_m);
                r.re += a * cos;
                r.im += a * sin;
                r.dc += a;
            }
        }
    });
}

/// Renders a time-of-flight frame.
pub(crate) fn render(frame: &mut Frame<'_>, cfg: &TofConfig, world_from_sensor: &Iso3) -> Result<(SensorOutput, GroundTruth), RenderError> {
    let name = frame.name;
    validate(cfg, name)?;
    let k = cfg.intrinsics();
    let camera = Camera::new(name, k, *world_from_sensor)?;
    let s = cfg.supersample as usize;
    let native = Pinhole::of(&k);
    let sub = Pinhole::of(&k.scaled(s as f64));
    let (w, h) = (native.width, native.height);
    let n = w * h;
    frame.scratch.setup(&frame.scene, &sub, &camera.camera_from_world(), frame.options.raster());
    let signal = Signal::of(cfg);
    let materials = &frame.scene.materials;
    let mut g = Native { width: w, height: h, depth: vec![0.0; n], instance: vec![0; n], normal: vec![[0.0; 3]; n], material: vec![0; n] };
    let mut received = vec![Received::default(); n];
    let mut range = vec![0f32; n];
    let mut distance = vec![0f32; n];
    let mut amplitude = vec![0f32; n];
    let mut confidence = vec![0f32; n];
    let chunk = w * BAND_ROWS;
    let outs: Vec<NativeBand<'_>> = g
        .depth
        .chunks_mut(chunk)
        .zip(g.instance.chunks_mut(chunk))
        .zip(g.normal.chunks_mut(chunk))
        .zip(g.material.chunks_mut(chunk))
        .zip(range.chunks_mut(chunk))
        .zip(received.chunks_mut(chunk))
        .zip(distance.chunks_mut(chunk))
        .zip(amplitude.chunks_mut(chunk))
        .zip(confidence.chunks_mut(chunk))
        .enumerate()
        .map(|(b, ((((((((depth, instance), normal), material), range), received), distance), amplitude), confidence))| NativeBand {
            y0: b * BAND_ROWS,
            depth,
            instance,
            normal,
            material,
            range,
            received,
            distance,
            amplitude,
            confidence,
        })
        .collect();
    let stream = frame.stream("iq");
    let measure = Measure { signal, noise: cfg.noise_enabled, seed: frame.seed, stream: &stream, width: w };
    // Without multipath each band is measured as soon as it is rendered; multipath needs
    // every pixel's light first.
    let fused = cfg.multipath <= 0.0;
    let shade = std::mem::take(&mut frame.scratch.geometry.shade);
    let pixels = Pixels { s, width: w, native_rays: native.rays(), sub_rays: sub.rays(), shade: &shade, signal, materials };
    frame.scratch.rasterize_bands(&sub, BAND_ROWS * s, outs, |band, _, out| pixels.band(band, out, fused.then_some(&measure)));
    frame.scratch.geometry.shade = shade;
    if !fused {
        add_multipath(&mut received, &g, &native, &signal, materials, cfg.multipath);
        received
            .par_chunks(w)
            .zip(distance.par_chunks_mut(w))
            .zip(amplitude.par_chunks_mut(w))
            .zip(confidence.par_chunks_mut(w))
            .enumerate()
            .for_each_init(MeasureScratch::default, |scratch, (py, (((rec, d), a), c))| measure.row(py, rec, d, a, c, scratch));
    }
    let l = signal.range_m;
    let depth = image_of(w, h, g.depth);
    let instance = image_of(w, h, g.instance);
    let normal = image_of(w, h, g.normal);
    let ground_truth = GroundTruth { range_m: Some(image_of(w, h, range)), ..GroundTruth::of_view(frame.snapshot, k, world_from_sensor, depth, instance, normal) };
    let images = TofImages {
        distance: image_of(w, h, distance),
        amplitude: image_of(w, h, amplitude),
        confidence: image_of(w, h, confidence),
        ambiguity_range_m: l,
    };
    Ok((SensorOutput::Tof(images), ground_truth))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_sin_cos_and_atan2_match_the_library() {
        for k in -2000..2000 {
            let x = f64::from(k) * 0.0137;
            let (s, c) = sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-14 && (c - x.cos()).abs() < 1e-14, "{x}");
        }
        for k in -100..=100 {
            let q = f64::from(k) * 0.003;
            assert!((atan2(q, 1.3) - q.atan2(1.3)).abs() < 1e-9, "{q}");
            assert!((atan2(q, -0.2) - q.atan2(-0.2)).abs() < 1e-15);
        }
    }
}
