//! The resolve stage: from the visibility buffer to per-pixel depth, normal, instance and
//! material, evaluated exactly along each output pixel's ray (perspective-correct), and
//! shaded in the same pass when a shader is given.

use rayon::prelude::*;

use crate::camera::{PixelMap, ViewPlan};
use crate::raster::{BAND_ROWS, NO_TRIANGLE, Scratch};
use crate::scene::ShadeMaterial;
use crate::shading::{Samples, Shader};

/// Per-pixel surface attributes of one view, row-major.
#[derive(Debug, Clone)]
pub(crate) struct GBuffer {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Depth along `+z`, metres; `0` where no surface.
    pub depth: Vec<f32>,
    /// Unit shading normal, camera frame; zero where no surface.
    pub normal: Vec<[f32; 3]>,
    /// Instance id; `0` where no surface.
    pub instance: Vec<u32>,
    /// Material index plus one; `0` where no surface.
    pub material: Vec<u32>,
    /// Shaded value (see [`crate::shading`]) when a shader was given, else empty.
    pub intensity: Vec<f32>,
}

/// Which optional per-pixel attributes to keep (depth and instance always are).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Keep {
    /// Normals.
    pub normal: bool,
    /// Material indices.
    pub material: bool,
}

/// `v` cut into `count` chunks of `chunk` items, or `count` empty slices if `v` is empty.
fn bands<T>(v: &mut [T], chunk: usize, count: usize) -> Vec<&mut [T]> {
    if v.is_empty() {
        let mut empty = Vec::with_capacity(count);
        empty.resize_with(count, || &mut [][..]);
        empty
    } else {
        v.chunks_mut(chunk).collect()
    }
}

/// The output rows of one band.
struct BandOut<'a> {
    y0: usize,
    depth: &'a mut [f32],
    instance: &'a mut [u32],
    normal: &'a mut [[f32; 3]],
    material: &'a mut [u32],
    intensity: &'a mut [f32],
}

impl BandOut<'_> {
    /// Finishes the row starting at band pixel `j0`: shades its samples and writes every
    /// output pixel of the row (zeros where there is no surface).
    fn finish_row(&mut self, samples: &mut Samples, j0: usize, shader: Option<&Shader<'_>>, keep: Keep) {
        samples.invert_depth();
        if let Some(shader) = shader {
            shader.shade_row(samples);
        }
        let mut k = 0;
        for run in &samples.runs {
            let (col, len) = (j0 + run.col as usize, run.len as usize);
            let (out, src) = (col..col + len, k..k + len);
            if run.surface {
                self.depth[out.clone()].copy_from_slice(&samples.z[src.clone()]);
                self.instance[out.clone()].copy_from_slice(&samples.instance[src.clone()]);
                if keep.normal {
                    for (o, i) in self.normal[out.clone()].iter_mut().zip(src.clone()) {
                        *o = [samples.nx[i], samples.ny[i], samples.nz[i]];
                    }
                }
                if keep.material {
                    self.material[out.clone()].copy_from_slice(&samples.material[src.clone()]);
                }
                if shader.is_some() {
                    self.intensity[out].copy_from_slice(&samples.shaded[src]);
                }
                k += len;
            } else {
                self.depth[out.clone()].fill(0.0);
                self.instance[out.clone()].fill(0);
                if keep.normal {
                    self.normal[out.clone()].fill([0.0; 3]);
                }
                if keep.material {
                    self.material[out.clone()].fill(0);
                }
                if shader.is_some() {
                    self.intensity[out].fill(0.0);
                }
            }
        }
    }
}

/// A vector of `n` items, reusing `v`'s allocation when it has the right size; its contents
/// are unspecified (every item is overwritten by the resolve). A fresh vector comes from
/// the allocator's zeroed pages rather than a fill.
fn sized_like<T: Copy + Default>(v: Vec<T>, n: usize) -> Vec<T> {
    if v.len() == n { v } else { vec![T::default(); n] }
}

/// The end of the run of pixels from `x` that show triangle `t` (`Some`) or no surface
/// (`None`), comparing eight pixels at a time.
#[inline]
fn run_end(ids: &[u32], izs: &[f32], mut x: usize, t: Option<u32>) -> usize {
    let n = ids.len();
    let same = |i: u32, z: f32| match t {
        Some(t) => i == t && z > 0.0,
        None => z <= 0.0,
    };
    while x + 8 <= n && ids[x..x + 8].iter().zip(&izs[x..x + 8]).fold(true, |all, (&i, &z)| all & same(i, z)) {
        x += 8;
    }
    while x < n && same(ids[x], izs[x]) {
        x += 1;
    }
    x
}

impl GBuffer {
    /// An empty buffer to recycle nothing.
    pub fn empty() -> Self {
        Self { width: 0, height: 0, depth: Vec::new(), normal: Vec::new(), instance: Vec::new(), material: Vec::new(), intensity: Vec::new() }
    }
}

/// Rasterizes the triangles set up in `scratch` for `plan` and resolves (and shades, when
/// `shader` is given) every output pixel, keeping the attributes `keep` asks for. The
/// buffers of `recycle` are reused.
///
/// An undistorted plan is rasterized and resolved band by band in cache; a distorted one is
/// rasterized whole into `scratch.vis` first, since its rays wander across rows.
pub(crate) fn draw(scratch: &mut Scratch, plan: &ViewPlan, materials: &[ShadeMaterial], shader: Option<&Shader<'_>>, keep: Keep, recycle: GBuffer) -> GBuffer {
    let (width, height) = (plan.width, plan.height);
    let n = width * height;
    let sized = |on: bool| if on { n } else { 0 };
    let mut depth = sized_like(recycle.depth, n);
    let mut instance = sized_like(recycle.instance, n);
    let mut normal = sized_like(recycle.normal, sized(keep.normal));
    let mut material = sized_like(recycle.material, sized(keep.material));
    let mut intensity = sized_like(recycle.intensity, sized(shader.is_some()));
    let chunk = (width * BAND_ROWS).max(1);
    let count = n.div_ceil(chunk);
    let outs: Vec<BandOut<'_>> = depth
        .chunks_mut(chunk)
        .zip(instance.chunks_mut(chunk))
        .zip(bands(&mut normal, chunk, count))
        .zip(bands(&mut material, chunk, count))
        .zip(bands(&mut intensity, chunk, count))
        .enumerate()
        .map(|(b, ((((depth, instance), normal), material), intensity))| BandOut { y0: b * BAND_ROWS, depth, instance, normal, material, intensity })
        .collect();
    let raster = plan.raster;
    let (inv_fx, inv_fy) = (1.0 / raster.fx as f32, 1.0 / raster.fy as f32);
    let (x_off, y_off) = (-raster.cx as f32 * inv_fx, -raster.cy as f32 * inv_fy);
    match &plan.map {
        PixelMap::Identity => {
            let shade_tris = std::mem::take(&mut scratch.geometry.shade);
            scratch.rasterize_bands(&raster, BAND_ROWS, outs, |band, samples, mut out| {
                for (r, (ids, izs)) in band.tri.chunks(width).zip(band.inv_z.chunks(width)).enumerate() {
                    let ry = (band.y0 + r) as f32 * inv_fy + y_off;
                    samples.reset();
                    // Runs of one triangle (or of background) are gathered together.
                    let mut x = 0;
                    while x < width {
                        if izs[x] <= 0.0 {
                            let end = run_end(ids, izs, x + 1, None);
                            samples.background(x, end - x);
                            x = end;
                        } else {
                            let t = ids[x];
                            let end = run_end(ids, izs, x + 1, Some(t));
                            samples.surface_run(x, &shade_tris[t as usize], materials, x as f32 * inv_fx + x_off, inv_fx, ry, &izs[x..end]);
                            x = end;
                        }
                    }
                    out.finish_row(samples, r * width, shader, keep);
                }
            });
            scratch.geometry.shade = shade_tris;
        }
        PixelMap::Table { position, ray } => {
            scratch.rasterize(&raster);
            let (vis, geometry) = (&scratch.vis, &scratch.geometry);
            let rw = raster.width;
            outs.into_par_iter().for_each(|mut out| {
                let mut samples = Samples::default();
                for r in 0..out.depth.len() / width.max(1) {
                    samples.reset();
                    for x in 0..width {
                        let i = out.y0 * width + r * width + x;
                        let [u, v] = position[i];
                        let [rx, ry] = ray[i];
                        // Of the triangles drawn around the ray's crossing, the nearest that
                        // contains it. If none does, the crossing is background when some
                        // neighbour is, else (a sliver between samples) the nearest sample's.
                        let mut best: Option<(u32, f32)> = None;
                        let mut background_near = false;
                        if u >= 0.0 {
                            let (u0, v0) = (u as usize, v as usize);
                            for src in [v0 * rw + u0, v0 * rw + u0 + 1, (v0 + 1) * rw + u0, (v0 + 1) * rw + u0 + 1] {
                                let t = vis.tri[src];
                                background_near |= t == NO_TRIANGLE;
                                if t == NO_TRIANGLE || best.is_some_and(|b| b.0 == t) || !geometry.raster_tri(t).contains(f64::from(u), f64::from(v)) {
                                    continue;
                                }
                                let p = geometry.shade[t as usize].iz;
                                let iz = p[0] * rx + p[1] * ry + p[2];
                                if best.is_none_or(|b| iz > b.1) {
                                    best = Some((t, iz));
                                }
                            }
                            if best.is_none() && !background_near {
                                let src = (v.round() as usize) * rw + u.round() as usize;
                                if vis.tri[src] != NO_TRIANGLE {
                                    best = Some((vis.tri[src], vis.inv_z[src]));
                                }
                            }
                        }
                        let Some((t, iz)) = best else {
                            samples.background(x, 1);
                            continue;
                        };
                        samples.surface_at(x, &geometry.shade[t as usize], materials, rx, ry, iz);
                    }
                    out.finish_row(&mut samples, r * width, shader, keep);
                }
            });
        }
    }
    GBuffer { width, height, depth, normal, instance, material, intensity }
}
