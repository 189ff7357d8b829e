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
//! of [`TofNoiseReference`] (albedo 0.9 at 1.30 m, 8.5 ms, 30 MHz) gives exactly its measured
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

use crate::camera::{Camera, Pinhole, ViewPlan, plan_supersampled};
use crate::error::{RenderError, check_range};
use crate::gbuffer::{self, GBuffer, Keep};
use crate::noise::{normal_from_word, row_rng};
use crate::raster::{Geometry, NO_TRIANGLE, VisBuffer};
use crate::renderer::Frame;
use crate::scene::ShadeMaterial;
use crate::sensor::{GroundTruth, SensorOutput, TofImages, instance_poses};
use crate::view::image_of;

/// Sub-samples of one surface whose depths differ less than this are treated as one pure
/// pixel evaluated at its centre.
pub const PURE_PIXEL_DEPTH_SPREAD_M: f32 = 0.01;

/// Predicted distance noise at which confidence falls to one half, metres.
pub const CONFIDENCE_SIGMA_M: f64 = 0.02;

/// Measured amplitude, in units of the amplitude noise, below which nothing is detected.
pub const DETECTION_SNR: f64 = 3.0;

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
        2.0 * PI * d / self.range_m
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

/// What the per-pixel stages read.
struct Pixels<'a> {
    /// Sub-samples per pixel side.
    s: usize,
    /// The supersampled raster.
    vis: &'a VisBuffer,
    /// Its triangles.
    geometry: &'a Geometry,
    /// Native-resolution surfaces at the pixel centres.
    g: &'a GBuffer,
    /// The supersampled pinhole.
    sub: Pinhole,
    /// Signal constants.
    signal: Signal,
    /// Scene materials.
    materials: &'a [ShadeMaterial],
}

impl Pixels<'_> {
    /// The light received by native pixel `(px, py)`, whose centre ray is `ray`.
    fn receive(&self, px: usize, py: usize, ray: [f32; 2]) -> Received {
        let (s, vis, g) = (self.s, self.vis, self.g);
        let rw = vis.width;
        let base = py * s * rw + px * s;
        let mut first = u32::MAX;
        let mut pure = true;
        let (mut z_lo, mut z_hi) = (f32::INFINITY, 0f32);
        for sy in 0..s {
            for sx in 0..s {
                let i = base + sy * rw + sx;
                let t = vis.tri[i];
                if t == NO_TRIANGLE {
                    pure = false;
                    continue;
                }
                let inst = self.geometry.shade[t as usize].instance;
                if first == u32::MAX {
                    first = inst;
                } else if inst != first {
                    pure = false;
                }
                let z = 1.0 / vis.inv_z[i];
                z_lo = z_lo.min(z);
                z_hi = z_hi.max(z);
            }
        }
        if first == u32::MAX {
            return Received::default();
        }
        let centre = py * g.width + px;
        if pure && z_hi - z_lo < PURE_PIXEL_DEPTH_SPREAD_M && let Some(m) = g.material_at(centre) {
            let (d, cos) = radial(ray[0], ray[1], g.depth[centre], g.normal[centre]);
            let a = self.signal.amplitude(self.materials[m].albedo, cos, d);
            return Received { re: a, im: 0.0, dc: a, pure_phase: Some(self.signal.phase(f64::from(d))) };
        }
        // A mixed pixel: the phasor sum of its sub-samples.
        let per_sub = 1.0 / (s * s) as f64;
        let mut r = Received::default();
        for sy in 0..s {
            for sx in 0..s {
                let i = base + sy * rw + sx;
                let t = vis.tri[i];
                if t == NO_TRIANGLE {
                    continue;
                }
                let tri = &self.geometry.shade[t as usize];
                let [ux, uy] = self.sub.normalized((px * s + sx) as f64, (py * s + sy) as f64).map(|c| c as f32);
                let z = 1.0 / vis.inv_z[i];
                let (d, cos) = radial(ux, uy, z, tri.normal_at(ux, uy));
                let a = self.signal.amplitude(self.materials[tri.material as usize].albedo, cos, d) * per_sub;
                let (sin, cos_phi) = self.signal.phase(f64::from(d)).sin_cos();
                r.re += a * cos_phi;
                r.im += a * sin;
                r.dc += a;
            }
        }
        r
    }
}

/// Adds one diffuse bounce between visible patches (see the module docs).
fn add_multipath(received: &mut [Received], pixels: &Pixels<'_>, plan: &ViewPlan, strength: f64, fx: f64, fy: f64) {
    let (g, signal, materials) = (pixels.g, &pixels.signal, pixels.materials);
    let rays = |x: usize, y: usize| plan.ray(x, y);
    let (w, h) = (g.width, g.height);
    let stride = ((w * h) as f64 / MULTIPATH_PATCHES as f64).sqrt().round().max(1.0) as usize;
    // Patches: position, normal, flux factor Φ_j / π (albedo · solid angle of the patch).
    let mut patches: Vec<([f32; 3], [f32; 3], f64, f64)> = Vec::new();
    for py in (stride / 2..h).step_by(stride) {
        for px in (stride / 2..w).step_by(stride) {
            let i = py * w + px;
            let Some(m) = g.material_at(i) else { continue };
            let [x, y] = rays(px, py);
            let z = g.depth[i];
            let len2 = f64::from(x * x + y * y + 1.0);
            let solid_angle = (stride * stride) as f64 / (fx * fy) / len2.powf(1.5);
            let flux = f64::from(materials[m].albedo) * solid_angle / PI;
            patches.push(([x * z, y * z, z], g.normal[i], flux, f64::from(z) * len2.sqrt()));
        }
    }
    received.par_chunks_mut(w).enumerate().for_each(|(py, row)| {
        for (px, r) in row.iter_mut().enumerate() {
            let i = py * w + px;
            let Some(m) = g.material_at(i) else { continue };
            let [x, y] = rays(px, py);
            let z = g.depth[i];
            let p = [x * z, y * z, z];
            let n = g.normal[i];
            let d_p = f64::from(z) * f64::from(x * x + y * y + 1.0).sqrt();
            let albedo = f64::from(materials[m].albedo);
            if let Some(phi) = r.pure_phase.take() {
                let (s0, c0) = phi.sin_cos();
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
                let phase = PI * (d_q + rr + d_p) / signal.range_m;
                let (sin, cos) = phase.sin_cos();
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
    let plan = plan_supersampled(&k, s);
    frame.scratch.setup(&frame.scene, &plan.raster, &camera.camera_from_world(), frame.options.raster());
    let g = gbuffer::draw(frame.scratch, &plan, &frame.scene.materials, None, Keep { normal: true, material: true }, GBuffer::empty());
    let (vis, geometry) = (&frame.scratch.vis, &frame.scratch.geometry);
    let signal = Signal::of(cfg);
    let materials = &frame.scene.materials;
    let (w, h) = (g.width, g.height);
    let pixels = Pixels { s, vis, geometry, g: &g, sub: plan.raster, signal, materials };
    let mut received = vec![Received::default(); w * h];
    received.par_chunks_mut(w).enumerate().for_each(|(py, row)| {
        for (px, r) in row.iter_mut().enumerate() {
            *r = pixels.receive(px, py, plan.ray(px, py));
        }
    });
    if cfg.multipath > 0.0 {
        add_multipath(&mut received, &pixels, &plan, cfg.multipath, k.fx, k.fy);
    }
    // Measurement: noise on I and Q, phase, amplitude, confidence.
    let l = signal.range_m;
    let stream = frame.stream("iq");
    let mut distance = vec![0f32; w * h];
    let mut amplitude = vec![0f32; w * h];
    let mut confidence = vec![0f32; w * h];
    distance
        .par_chunks_mut(w)
        .zip(amplitude.par_chunks_mut(w))
        .zip(confidence.par_chunks_mut(w))
        .enumerate()
        .for_each(|(py, ((d_row, a_row), c_row))| {
            let mut rng = cfg.noise_enabled.then(|| row_rng(frame.seed, &stream, py, 2 * w));
            for px in 0..w {
                let r = &received[py * w + px];
                let (a_true, phase) = match r.pure_phase {
                    Some(phi) => (r.re, phi),
                    None => (r.re.hypot(r.im), r.im.atan2(r.re)),
                };
                let b = signal.background + r.dc;
                // I/Q in the frame rotated to the true phase: the noise is isotropic.
                let (mut i, mut q) = (2.0 * a_true, 0.0);
                if let Some(rng) = rng.as_mut() {
                    let sigma = (2.0 * b).sqrt();
                    i += sigma * f64::from(normal_from_word(rng.next_u32()));
                    q += sigma * f64::from(normal_from_word(rng.next_u32()));
                }
                let a_meas = i.hypot(q) / 2.0;
                a_row[px] = (a_meas / signal.a_ref) as f32;
                if a_true > signal.saturation {
                    a_row[px] = (signal.saturation / signal.a_ref) as f32;
                    continue;
                }
                let noise_floor = if cfg.noise_enabled { (2.0 * b).sqrt() / 2.0 } else { 1e-9 * signal.a_ref };
                if a_meas <= DETECTION_SNR * noise_floor || a_meas <= 0.0 {
                    continue;
                }
                let phi = (phase + q.atan2(i)).rem_euclid(2.0 * PI);
                d_row[px] = ((phi / (2.0 * PI) * l) as f32).min(l as f32 * (1.0 - f32::EPSILON));
                let sigma_pred = l / (2.0 * PI) * (signal.background + a_meas).sqrt() / (2f64.sqrt() * a_meas);
                let sc2 = CONFIDENCE_SIGMA_M * CONFIDENCE_SIGMA_M;
                c_row[px] = (sc2 / (sc2 + sigma_pred * sigma_pred)) as f32;
            }
        });
    let range: Vec<f32> = (0..w * h)
        .map(|i| {
            let z = g.depth[i];
            if z > 0.0 {
                let [x, y] = plan.ray(i % w, i / w);
                z * (x * x + y * y + 1.0).sqrt()
            } else {
                0.0
            }
        })
        .collect();
    let (depth, instance, normal) = g.into_images();
    let instances = instance_poses(frame.snapshot, world_from_sensor, &instance);
    let ground_truth = GroundTruth {
        intrinsics: k,
        world_from_camera: *world_from_sensor,
        depth,
        instance,
        normal,
        instances,
        disparity_px: None,
        blur_diameter_px: None,
        range_m: Some(image_of(w, h, range)),
    };
    let images = TofImages {
        distance: image_of(w, h, distance),
        amplitude: image_of(w, h, amplitude),
        confidence: image_of(w, h, confidence),
        ambiguity_range_m: l,
    };
    Ok((SensorOutput::Tof(images), ground_truth))
}
