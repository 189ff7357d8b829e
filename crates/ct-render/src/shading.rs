//! Lighting: ambient plus point and spot lights and pattern projectors, Lambertian diffuse
//! with per-part albedo and optional Blinn–Phong specular, shadows from shadow maps.
//!
//! **Units.** A light's `intensity` is the irradiance it gives a surface 1 m away facing it,
//! and the ambient term is an irradiance too. The shaded value of a pixel is
//! `albedo · E + specular · S`, with `E = ambient + Σ I·cos θ / d² · spot · visibility` and `S`
//! the Blinn–Phong lobe `Σ I / d² · (n·h)^shininess · spot · visibility`. A white matte
//! surface under unit irradiance therefore shades to `1`; the sensors multiply by their
//! exposure to get grey levels.

use ct_types::sensor::StripeProjector;
use ct_types::{Iso3, Light, LightKind, Lighting};

use crate::camera::Pinhole;
use crate::error::{RenderError, check_range};
use crate::scene::{PreparedScene, ShadeMaterial};
use crate::shadow::{MAX_SPOT_MAP_HALF_ANGLE_DEG, ShadowMap};

type V3 = [f32; 3];

#[inline]
fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A rigid transform as a row-major 3×4 matrix in `f32`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Affine {
    m: [[f32; 4]; 3],
}

impl Affine {
    pub fn of(iso: &Iso3) -> Self {
        let r = iso.rotation.to_rotation_matrix().into_inner();
        let t = iso.translation.vector;
        Self { m: [0, 1, 2].map(|i| [r[(i, 0)] as f32, r[(i, 1)] as f32, r[(i, 2)] as f32, t[i] as f32]) }
    }

    #[inline]
    pub fn point(&self, p: V3) -> V3 {
        let m = &self.m;
        [m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2] + m[0][3], m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2] + m[1][3], m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2] + m[2][3]]
    }

    #[inline]
    pub fn vector(&self, v: V3) -> V3 {
        let m = &self.m;
        [m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2], m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2], m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]]
    }
}

/// Which shadow maps to draw and how large.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ShadowOptions {
    /// Whether to draw shadows at all.
    pub enabled: bool,
    /// Texels per side of each map.
    pub size: usize,
    /// Near distance of the maps, metres.
    pub near_m: f64,
}

/// Checks the numbers of every light.
pub(crate) fn validate_lighting(lighting: &Lighting) -> Result<(), RenderError> {
    check_range("lighting.ambient", lighting.ambient, 0.0..=1e6, "a finite irradiance >= 0")?;
    for (i, l) in lighting.lights.iter().enumerate() {
        let field = |f: &str| format!("lights[{i}] ({:?}).{f}", l.name);
        check_range(&field("intensity"), l.intensity, 0.0..=1e9, "a finite intensity >= 0")?;
        check_range(&field("dimmer"), l.dimmer, 0.0..=1.0, "a dimmer setting in [0, 1]")?;
        for (k, v) in l.position.iter().enumerate() {
            check_range(&field(&format!("position[{k}]")), *v, -1e6..=1e6, "a finite coordinate")?;
        }
        if let LightKind::Spot { target, cone_half_angle_deg, penumbra_deg } = &l.kind {
            check_range(&field("cone_half_angle_deg"), *cone_half_angle_deg, 0.01..=89.9, "a half angle in (0°, 90°)")?;
            check_range(&field("penumbra_deg"), *penumbra_deg, 0.0..=90.0, "a soft edge in [0°, 90°]")?;
            let axis = [target[0] - l.position[0], target[1] - l.position[1], target[2] - l.position[2]];
            let len = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
            check_range(&field("target distance"), len, 1e-6..=1e9, "a target away from the light")?;
        }
    }
    Ok(())
}

/// The shadow map of every light that casts shadows (`None` for the others), in light order.
pub(crate) fn light_shadow_maps(scene: &PreparedScene, lighting: &Lighting, options: ShadowOptions) -> Vec<Option<ShadowMap>> {
    lighting
        .lights
        .iter()
        .map(|l| {
            if !options.enabled || !l.shadows || l.intensity * l.dimmer <= 0.0 || scene.items.is_empty() {
                return None;
            }
            Some(match &l.kind {
                LightKind::Spot { target, cone_half_angle_deg, penumbra_deg } if cone_half_angle_deg + penumbra_deg <= MAX_SPOT_MAP_HALF_ANGLE_DEG => {
                    let half = (cone_half_angle_deg + penumbra_deg + 1.0).to_radians();
                    ShadowMap::perspective(scene, l.position, *target, half, options.size, options.near_m)
                }
                _ => ShadowMap::cube(scene, l.position, options.size / 2, options.near_m),
            })
        })
        .collect()
}

/// A spot light's beam in the camera frame.
#[derive(Clone, Copy, Debug)]
struct Beam {
    axis: V3,
    cos_inner: f32,
    cos_outer: f32,
}

#[derive(Clone, Debug)]
struct CameraLight<'a> {
    position: V3,
    intensity: f32,
    beam: Option<Beam>,
    shadow: Option<(&'a ShadowMap, Affine)>,
}

/// The stripe pattern of a projector, in its own pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StripePattern {
    period_px: f64,
    duty: f64,
    horizontal: bool,
}

impl StripePattern {
    /// The pattern of `p`, after checking its numbers.
    pub fn of(p: &StripeProjector, field: &str) -> Result<Self, RenderError> {
        check_range(&format!("{field}.period_px"), p.period_px, 1.0..=1e5, "a stripe period of at least 1 px")?;
        check_range(&format!("{field}.duty"), p.duty, 0.0..=1.0, "a bright fraction in [0, 1]")?;
        check_range(&format!("{field}.irradiance"), p.irradiance, 0.0..=1e6, "a finite irradiance >= 0")?;
        Ok(Self { period_px: p.period_px, duty: p.duty, horizontal: p.horizontal })
    }

    /// Bright length of the pattern from coordinate 0 to `c` (stripes are bright on
    /// `[k·period, (k + duty)·period)`).
    fn bright_up_to(&self, c: f64) -> f64 {
        let periods = (c / self.period_px).floor();
        let rest = c - periods * self.period_px;
        periods * self.duty * self.period_px + rest.min(self.duty * self.period_px)
    }

    /// Fraction of the one-pixel footprint centred on `(u, v)` that is bright.
    pub fn coverage(&self, u: f64, v: f64) -> f32 {
        let c = if self.horizontal { v } else { u };
        (self.bright_up_to(c + 0.5) - self.bright_up_to(c - 0.5)) as f32
    }
}

/// A stripe projector placed anywhere in the world (structured light), for
/// [`crate::Renderer::render_view_projected`]. Its pattern lives on the pixel grid of
/// `intrinsics` (distortion ignored), and it casts shadows through a shadow map when
/// `shadows` is set and the renderer draws shadows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternProjector {
    /// Pose of the projector (OpenCV axes: it projects along `+z`).
    pub world_from_projector: Iso3,
    /// Its pinhole: field and pattern coordinates.
    pub intrinsics: ct_types::CameraIntrinsics,
    /// The stripes and their irradiance at 1 m.
    pub stripes: StripeProjector,
    /// Whether it casts shadows.
    pub shadows: bool,
}

/// A pattern projector as a shader uses it.
#[derive(Clone, Debug)]
pub(crate) struct Projector<'a> {
    /// Irradiance of a bright stripe 1 m away, facing the projector.
    pub irradiance: f32,
    /// The pattern.
    pub pattern: StripePattern,
    /// The projector's pinhole (pattern coordinates).
    pub pinhole: Pinhole,
    /// Where it sits relative to the camera.
    pub mount: ProjectorMount<'a>,
}

/// How a projector sits relative to the camera being shaded.
#[derive(Clone, Debug)]
pub(crate) enum ProjectorMount<'a> {
    /// On the camera's optical path (a beam splitter): same centre and axis, so every
    /// surface the camera sees is lit and no shadow map is needed.
    Coaxial,
    /// Anywhere else: `projector_from_camera` and the projector's shadow map.
    Posed {
        /// `projector_from_camera`.
        projector_from_camera: Affine,
        /// Position of the projector in the camera frame.
        position: V3,
        /// Its shadow map, if it casts shadows.
        shadow: Option<&'a ShadowMap>,
    },
}

/// A stretch of one output row: `len` pixels from column `col`, either all background or
/// all surface samples (taken in order from [`Samples`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Run {
    /// First column.
    pub col: u32,
    /// Number of pixels.
    pub len: u32,
    /// Whether the pixels show a surface.
    pub surface: bool,
}

/// The surface samples of one output row, packed (background pixels take no room), as a
/// structure of arrays, plus the runs that place them in the row.
#[derive(Debug, Default)]
pub(crate) struct Samples {
    /// Number of surface samples.
    pub len: usize,
    /// The row as runs, left to right.
    pub runs: Vec<Run>,
    /// Normalised ray `x/z`.
    pub x: Vec<f32>,
    /// Normalised ray `y/z`.
    pub y: Vec<f32>,
    /// `1/z` once gathered, depth after [`Samples::invert_depth`].
    pub z: Vec<f32>,
    /// Unit normal, camera frame.
    pub nx: Vec<f32>,
    /// Unit normal, camera frame.
    pub ny: Vec<f32>,
    /// Unit normal, camera frame.
    pub nz: Vec<f32>,
    /// Albedo.
    pub albedo: Vec<f32>,
    /// Texture factor on the albedo (1 = none), filled by [`Shader::shade_row`].
    tex: Vec<f32>,
    /// Material index plus one.
    pub material: Vec<u32>,
    /// Instance id.
    pub instance: Vec<u32>,
    /// Irradiance scratch.
    e: Vec<f32>,
    /// Shaded values.
    pub shaded: Vec<f32>,
}

impl Samples {
    /// Empties the row, keeping the memory.
    pub fn reset(&mut self) {
        self.len = 0;
        self.runs.clear();
    }

    /// Grows every array to hold `len` samples.
    fn grow(&mut self, len: usize) {
        if self.x.len() < len {
            for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.nx, &mut self.ny, &mut self.nz, &mut self.albedo, &mut self.tex, &mut self.e, &mut self.shaded] {
                v.resize(len, 0.0);
            }
            for v in [&mut self.material, &mut self.instance] {
                v.resize(len, 0);
            }
        }
    }

    /// Appends `len` background pixels from column `col`.
    #[inline]
    pub fn background(&mut self, col: usize, len: usize) {
        match self.runs.last_mut() {
            Some(r) if !r.surface && (r.col + r.len) as usize == col => r.len += len as u32,
            _ => self.runs.push(Run { col: col as u32, len: len as u32, surface: false }),
        }
    }

    /// Appends `len` surface pixels from column `col` on triangle `tri`, along rays
    /// `x = x0 + i·dx` (pixel `i` of the run) and `y`, with `inv_z` the rasterized `1/z` of
    /// each pixel (the fallback for rays grazing the triangle's plane).
    #[inline]
    #[expect(clippy::too_many_arguments, reason = "one run of one row, unpacked for speed")]
    pub fn surface_run(&mut self, col: usize, tri: &crate::raster::ShadeTri, materials: &[ShadeMaterial], x0: f32, dx: f32, y: f32, inv_z: &[f32]) {
        let len = inv_z.len();
        let range = self.len..self.len + len;
        self.grow(range.end);
        let [a, b, c] = tri.iz;
        let row_c = b * y + c;
        for (k, ((xs, zs), &iz_r)) in (0i32..).zip(self.x[range.clone()].iter_mut().zip(&mut self.z[range.clone()]).zip(inv_z)) {
            let x = x0 + k as f32 * dx;
            *xs = x;
            let iz = a * x + row_c;
            *zs = if iz > 0.0 && iz < f32::INFINITY { iz } else { iz_r };
        }
        self.y[range.clone()].fill(y);
        self.fill_attributes(range, tri, materials);
        self.push_run(col, len);
    }

    /// Appends one surface pixel at column `col` on triangle `tri` along ray `(x, y)`.
    #[inline]
    pub fn surface_at(&mut self, col: usize, tri: &crate::raster::ShadeTri, materials: &[ShadeMaterial], x: f32, y: f32, inv_z: f32) {
        let i = self.len;
        self.grow(i + 1);
        let iz = tri.iz[0] * x + tri.iz[1] * y + tri.iz[2];
        self.x[i] = x;
        self.y[i] = y;
        self.z[i] = if iz > 0.0 && iz < f32::INFINITY { iz } else { inv_z };
        self.fill_attributes(i..i + 1, tri, materials);
        self.push_run(col, 1);
    }

    fn push_run(&mut self, col: usize, len: usize) {
        self.len += len;
        match self.runs.last_mut() {
            Some(r) if r.surface && (r.col + r.len) as usize == col => r.len += len as u32,
            _ => self.runs.push(Run { col: col as u32, len: len as u32, surface: true }),
        }
    }

    #[inline]
    fn fill_attributes(&mut self, range: std::ops::Range<usize>, tri: &crate::raster::ShadeTri, materials: &[ShadeMaterial]) {
        match tri.smooth {
            None => {
                self.nx[range.clone()].fill(tri.face_normal[0]);
                self.ny[range.clone()].fill(tri.face_normal[1]);
                self.nz[range.clone()].fill(tri.face_normal[2]);
            }
            Some(_) => {
                for i in range.clone() {
                    [self.nx[i], self.ny[i], self.nz[i]] = tri.normal_at(self.x[i], self.y[i]);
                }
            }
        }
        self.albedo[range.clone()].fill(materials[tri.material as usize].albedo);
        self.material[range.clone()].fill(tri.material + 1);
        self.instance[range].fill(tri.instance);
    }

    /// Turns the gathered `1/z` into depth.
    pub fn invert_depth(&mut self) {
        for z in &mut self.z[..self.len] {
            *z = 1.0 / *z;
        }
    }
}

/// Everything needed to shade the pixels of one camera view.
#[derive(Clone, Debug)]
pub(crate) struct Shader<'a> {
    ambient: f32,
    lights: Vec<CameraLight<'a>>,
    projector: Option<Projector<'a>>,
    /// The scene's materials.
    pub materials: &'a [ShadeMaterial],
    /// Whether any material has a specular lobe.
    any_specular: bool,
    /// For each textured material, the frame its texture is fixed to (`body_from_camera`).
    textures: Vec<Option<Affine>>,
}

/// Hash of a lattice point to `[-1, 1]`.
#[inline(always)]
fn lattice(x: i32, y: i32, z: i32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ (z as u32).wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h >> 8) as f32 * (2.0 / 16_777_216.0) - 1.0
}

/// `floor` as an integer, without the libm call.
#[inline(always)]
fn floor_i(v: f32) -> i32 {
    let i = v as i32;
    i - i32::from(v < i as f32)
}

/// Value noise in `[-1, 1]` on the integer lattice, smoothly interpolated.
#[inline]
fn value_noise(p: V3) -> f32 {
    let (x, y, z) = (floor_i(p[0]), floor_i(p[1]), floor_i(p[2]));
    let s = |u: f32| u * u * (3.0 - 2.0 * u);
    let (tx, ty, tz) = (s(p[0] - x as f32), s(p[1] - y as f32), s(p[2] - z as f32));
    let lerp = |a: f32, b: f32, u: f32| a + (b - a) * u;
    let x00 = lerp(lattice(x, y, z), lattice(x + 1, y, z), tx);
    let x10 = lerp(lattice(x, y + 1, z), lattice(x + 1, y + 1, z), tx);
    let x01 = lerp(lattice(x, y, z + 1), lattice(x + 1, y, z + 1), tx);
    let x11 = lerp(lattice(x, y + 1, z + 1), lattice(x + 1, y + 1, z + 1), tx);
    lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz)
}

/// The surface texture at body-frame point `p`: two octaves of value noise at feature size
/// `1 / inv_scale`, in `[-1, 1]`.
pub(crate) fn texture_noise(p: V3, inv_scale: f32) -> f32 {
    let q = [p[0] * inv_scale, p[1] * inv_scale, p[2] * inv_scale];
    let r = [q[0] * 2.7 + 17.3, q[1] * 2.7 + 5.1, q[2] * 2.7 + 11.9];
    (0.65 * value_noise(q) + 0.35 * value_noise(r)).clamp(-1.0, 1.0)
}

/// The frames textured materials are fixed to, for a camera at `world_from_camera`.
pub(crate) fn texture_frames(scene: &crate::scene::PreparedScene, world_from_camera: &Iso3) -> Vec<Option<Affine>> {
    scene
        .materials
        .iter()
        .zip(&scene.material_items)
        .map(|(m, &item)| (m.texture > 0.0).then(|| Affine::of(&(scene.items[item].world_from_body.inverse() * world_from_camera))))
        .collect()
}

impl<'a> Shader<'a> {
    /// The shader of a camera at `world_from_camera`, given the scene lighting (already
    /// validated), its shadow maps (from [`light_shadow_maps`]) and an optional projector.
    pub fn new(lighting: &'a Lighting, world_from_camera: &Iso3, shadows: &'a [Option<ShadowMap>], materials: &'a [ShadeMaterial], projector: Option<Projector<'a>>) -> Self {
        let camera_from_world = world_from_camera.inverse();
        let to_camera = Affine::of(&camera_from_world);
        let lights = lighting
            .lights
            .iter()
            .enumerate()
            .filter(|(_, l)| l.intensity * l.dimmer > 0.0)
            .map(|(i, l): (usize, &Light)| {
                let position = to_camera.point(l.position.map(|c| c as f32));
                let beam = match &l.kind {
                    LightKind::Point => None,
                    LightKind::Spot { target, cone_half_angle_deg, penumbra_deg } => {
                        let t = to_camera.point(target.map(|c| c as f32));
                        let a = [t[0] - position[0], t[1] - position[1], t[2] - position[2]];
                        let len = dot(a, a).sqrt();
                        Some(Beam {
                            axis: a.map(|c| c / len),
                            cos_inner: cone_half_angle_deg.to_radians().cos() as f32,
                            cos_outer: (cone_half_angle_deg + penumbra_deg).min(179.0).to_radians().cos() as f32,
                        })
                    }
                };
                let shadow = shadows.get(i).and_then(|s| s.as_ref()).map(|m| (m, Affine::of(&(m.world_from_light.inverse() * world_from_camera))));
                CameraLight { position, intensity: (l.intensity * l.dimmer) as f32, beam, shadow }
            })
            .collect();
        let any_specular = materials.iter().any(|m| m.specular > 0.0);
        Self { ambient: lighting.ambient as f32, lights, projector, materials, any_specular, textures: Vec::new() }
    }

    /// The same shader with surface textures fixed to the frames of [`texture_frames`].
    pub fn with_textures(mut self, textures: Vec<Option<Affine>>) -> Self {
        self.textures = if textures.iter().any(Option::is_some) { textures } else { Vec::new() };
        self
    }

    /// The shaded value of a surface point `p` (camera frame) with unit normal `n` seen along
    /// normalised ray `ray`.
    #[cfg(test)]
    pub fn shade(&self, p: V3, n: V3, material: &ShadeMaterial, ray: [f32; 2]) -> f32 {
        let (e, s) = self.parts(p, n, material, ray, true);
        material.albedo * (self.ambient + e) + material.specular * s
    }

    /// Whether some pixels need [`Shader::parts`] after [`Shader::shade_row`]: shadowed
    /// lights, a projector, or (per material) a specular lobe.
    fn needs_per_pixel(&self) -> bool {
        self.projector.is_some() || self.lights.iter().any(|l| l.shadow.is_some())
    }

    /// Shades the samples of one row into `r.shaded`.
    ///
    /// Ambient light and the diffuse light of unshadowed lights are computed for the whole
    /// row at once in a loop the compiler vectorizes; shadowed lights, projectors and
    /// specular lobes then go pixel by pixel.
    pub fn shade_row(&self, r: &mut Samples) {
        let n = r.len;
        let out = &mut r.shaded[..n];
        let (xs, ys, zs) = (&r.x[..n], &r.y[..n], &r.z[..n]);
        let (nx, ny, nz) = (&r.nx[..n], &r.ny[..n], &r.nz[..n]);
        let e = &mut r.e[..n];
        e.fill(self.ambient);
        for l in self.lights.iter().filter(|l| l.shadow.is_none()) {
            let [lx, ly, lz] = l.position;
            let intensity = l.intensity;
            let (ax, ay, az, inner, outer) = match &l.beam {
                Some(b) => (b.axis[0], b.axis[1], b.axis[2], b.cos_inner, b.cos_outer),
                None => (0.0, 0.0, 0.0, -2.0, -3.0),
            };
            let inv_band = 1.0 / (inner - outer);
            for i in 0..n {
                let z = zs[i];
                let (dx, dy, dz) = (lx - xs[i] * z, ly - ys[i] * z, lz - z);
                let q = dx * dx + dy * dy + dz * dz;
                let s = q.sqrt();
                // I·cos θ / d² = I·(n·d) / |d|³.
                let inv = 1.0 / (q * s);
                let cos = (nx[i] * dx + ny[i] * dy + nz[i] * dz).max(0.0);
                // Spot: cosine to the axis is −(d·a)/|d| = −(d·a)·q·inv.
                let c = -(dx * ax + dy * ay + dz * az) * q * inv;
                let t = ((c - outer) * inv_band).clamp(0.0, 1.0);
                e[i] += intensity * cos * inv * (t * t * (3.0 - 2.0 * t));
            }
        }
        let tex = &mut r.tex[..n];
        tex.fill(1.0);
        if !self.textures.is_empty() {
            for i in 0..n {
                let k = r.material[i] as usize - 1;
                if let Some(Some(frame)) = self.textures.get(k) {
                    let m = &self.materials[k];
                    let z = zs[i];
                    tex[i] = 1.0 + m.texture * texture_noise(frame.point([xs[i] * z, ys[i] * z, z]), m.texture_inv_scale);
                }
            }
        }
        for (((o, &a), &e), &t) in out.iter_mut().zip(&r.albedo[..n]).zip(e.iter()).zip(tex.iter()) {
            *o = a * t * e;
        }
        let per_pixel = self.needs_per_pixel();
        if !per_pixel && !self.any_specular {
            return;
        }
        for i in 0..n {
            let m = &self.materials[r.material[i] as usize - 1];
            if per_pixel || m.specular > 0.0 {
                let z = zs[i];
                let (pe, ps) = self.parts([xs[i] * z, ys[i] * z, z], [nx[i], ny[i], nz[i]], m, [xs[i], ys[i]], false);
                out[i] += m.albedo * tex[i] * pe + m.specular * ps;
            }
        }
    }

    /// Irradiance (without ambient) and specular sums at a point; with `simple_diffuse`
    /// false, the diffuse light of unshadowed lights (already counted by
    /// [`Shader::shade_row`]) is left out.
    fn parts(&self, p: V3, n: V3, material: &ShadeMaterial, ray: [f32; 2], simple_diffuse: bool) -> (f32, f32) {
        let mut e = 0.0f32;
        let mut s = 0.0f32;
        let inv_p = 1.0 / dot(p, p).sqrt();
        let view = [-p[0] * inv_p, -p[1] * inv_p, -p[2] * inv_p];
        let add = |to_light: V3, k: f32, diffuse: bool, e: &mut f32, s: &mut f32| {
            if diffuse {
                *e += k * dot(n, to_light);
            }
            if material.specular > 0.0 {
                let h = [to_light[0] + view[0], to_light[1] + view[1], to_light[2] + view[2]];
                let hl = dot(h, h).sqrt();
                if hl > 0.0 {
                    let nh = (dot(n, h) / hl).max(0.0);
                    *s += k * nh.powf(material.shininess);
                }
            }
        };
        for l in &self.lights {
            let d = [l.position[0] - p[0], l.position[1] - p[1], l.position[2] - p[2]];
            let d2 = dot(d, d);
            let inv = 1.0 / d2.sqrt();
            let to_light = [d[0] * inv, d[1] * inv, d[2] * inv];
            if dot(n, to_light) <= 0.0 {
                continue;
            }
            let mut k = l.intensity / d2;
            if let Some(b) = &l.beam {
                let c = -dot(to_light, b.axis);
                if c <= b.cos_outer {
                    continue;
                }
                if c < b.cos_inner {
                    let t = (c - b.cos_outer) / (b.cos_inner - b.cos_outer);
                    k *= t * t * (3.0 - 2.0 * t);
                }
            }
            if let Some((map, light_from_camera)) = &l.shadow {
                let v = map.visibility(light_from_camera.point(p), light_from_camera.vector(n));
                if v <= 0.0 {
                    continue;
                }
                k *= v;
            }
            add(to_light, k, simple_diffuse || l.shadow.is_some(), &mut e, &mut s);
        }
        if let Some(pr) = &self.projector {
            let lit = match &pr.mount {
                ProjectorMount::Coaxial => {
                    let [u, v] = pr.pinhole.pixel(f64::from(ray[0]), f64::from(ray[1]));
                    Some((view, inv_p * inv_p, pr.pattern.coverage(u, v), 1.0))
                }
                ProjectorMount::Posed { projector_from_camera, position, shadow } => {
                    let q = projector_from_camera.point(p);
                    if q[2] > 0.0 {
                        let [u, v] = pr.pinhole.pixel(f64::from(q[0] / q[2]), f64::from(q[1] / q[2]));
                        let inside = u > -0.5 && v > -0.5 && u < pr.pinhole.width as f64 - 0.5 && v < pr.pinhole.height as f64 - 0.5;
                        let d = [position[0] - p[0], position[1] - p[1], position[2] - p[2]];
                        let d2 = dot(d, d);
                        let to_proj = d.map(|c| c / d2.sqrt());
                        let vis = shadow.map_or(1.0, |m| m.visibility(q, projector_from_camera.vector(n)));
                        inside.then(|| (to_proj, 1.0 / d2, pr.pattern.coverage(u, v), vis))
                    } else {
                        None
                    }
                }
            };
            if let Some((to_proj, inv_d2, pattern, vis)) = lit
                && dot(n, to_proj) > 0.0
                && pattern * vis > 0.0
            {
                add(to_proj, pr.irradiance * inv_d2 * pattern * vis, true, &mut e, &mut s);
            }
        }
        (e, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::{Light, LightKind, Lighting};

    #[test]
    fn row_shading_matches_the_per_pixel_reference() {
        let lighting = Lighting {
            ambient: 0.15,
            lights: vec![
                Light { name: "bulb".into(), position: [0.3, -0.2, 0.9], kind: LightKind::Point, intensity: 1.3, dimmer: 0.7, shadows: false },
                Light {
                    name: "spot".into(),
                    position: [-0.5, 0.4, 1.2],
                    kind: LightKind::Spot { target: [0.0, 0.0, 0.0], cone_half_angle_deg: 20.0, penumbra_deg: 15.0 },
                    intensity: 2.0,
                    dimmer: 1.0,
                    shadows: false,
                },
            ],
        };
        let materials = [ShadeMaterial::plain(0.7, 0.0, 20.0), ShadeMaterial::plain(0.4, 0.3, 12.0)];
        // A camera 1.5 m above the origin looking down.
        let world_from_camera = ct_types::math::look_at_opencv(ct_types::Point3::new(0.0, 0.0, 1.5), ct_types::Point3::origin(), ct_types::Vec3::y());
        let shader = Shader::new(&lighting, &world_from_camera, &[], &materials, None);
        let mut r = Samples::default();
        r.reset();
        let n = 500;
        r.grow(n);
        r.len = n;
        r.runs.push(Run { col: 0, len: n as u32, surface: true });
        let mut rng = ct_types::stream_rng(1, "test/shade");
        let mut uniform = || f64::from(rand::Rng::next_u32(&mut rng)) as f32 / 4_294_967_296.0;
        for i in 0..n {
            (r.x[i], r.y[i], r.z[i]) = (uniform() - 0.5, uniform() - 0.5, 1.0 + uniform());
            let nrm = [uniform() - 0.5, uniform() - 0.5, -1.0];
            let len = dot(nrm, nrm).sqrt();
            (r.nx[i], r.ny[i], r.nz[i]) = (nrm[0] / len, nrm[1] / len, nrm[2] / len);
            r.material[i] = 1 + (i % 2) as u32;
            r.albedo[i] = materials[i % 2].albedo;
        }
        shader.shade_row(&mut r);
        for i in 0..n {
            let z = r.z[i];
            let reference = shader.shade([r.x[i] * z, r.y[i] * z, z], [r.nx[i], r.ny[i], r.nz[i]], &materials[i % 2], [r.x[i], r.y[i]]);
            assert!((r.shaded[i] - reference).abs() <= 1e-5 * reference.abs().max(1e-3), "sample {i}: {} vs {reference}", r.shaded[i]);
        }
        assert!(r.shaded[..n].iter().any(|&v| v > 0.5) && r.shaded[..n].iter().all(|&v| v >= 0.0));
    }

    #[test]
    fn stripe_coverage_integrates_the_square_wave() {
        let p = StripePattern { period_px: 6.0, duty: 0.5, horizontal: false };
        let c: Vec<f32> = (0..6).map(|u| p.coverage(f64::from(u), 0.0)).collect();
        // Pixel 0 covers [-0.5, 0.5): half dark (end of the previous period), half bright.
        assert_eq!(c, vec![0.5, 1.0, 1.0, 0.5, 0.0, 0.0]);
        let q = StripePattern { period_px: 4.5, duty: 0.3, horizontal: true };
        let mean: f32 = (0..900).map(|v| q.coverage(0.0, f64::from(v))).sum::<f32>() / 900.0;
        assert!((mean - 0.3).abs() < 1e-4, "{mean}");
    }
}
