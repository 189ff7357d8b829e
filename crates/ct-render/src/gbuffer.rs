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

impl GBuffer {
    /// The material index of pixel `i`, if it shows a surface.
    #[inline]
    pub fn material_at(&self, i: usize) -> Option<usize> {
        self.material[i].checked_sub(1).map(|m| m as usize)
    }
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
    /// Finishes the row starting at band pixel `j0`: writes every output pixel of the row
    /// (zeros where there is no surface), with depth from `1/z`, and shades it.
    fn finish_row(&mut self, samples: &mut Samples, j0: usize, shader: Option<&Shader<'_>>, keep: Keep) {
        samples.invert_depth();
        let n = samples.len;
        let r = j0..j0 + n;
        let m = &samples.material[..n];
        for ((d, &z), &m) in self.depth[r.clone()].iter_mut().zip(&samples.z[..n]).zip(m) {
            *d = if m != 0 { z } else { 0.0 };
        }
        self.instance[r.clone()].copy_from_slice(&samples.instance[..n]);
        if keep.normal {
            for (k, (o, &m)) in self.normal[r.clone()].iter_mut().zip(m).enumerate() {
                *o = if m != 0 { [samples.nx[k], samples.ny[k], samples.nz[k]] } else { [0.0; 3] };
            }
        }
        if keep.material {
            self.material[r.clone()].copy_from_slice(m);
        }
        if let Some(shader) = shader {
            shader.shade_row(samples, &mut self.intensity[r]);
        }
    }
}

/// A vector of `n` items, reusing `v`'s allocation; its contents are unspecified (every
/// item is overwritten by the resolve).
fn sized_like<T: Copy + Default>(mut v: Vec<T>, n: usize) -> Vec<T> {
    if v.len() != n {
        v.clear();
        v.resize(n, T::default());
    }
    v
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
                    samples.reset(width);
                    // Runs of one triangle (or of background) are gathered together.
                    let id = |x: usize| if izs[x] > 0.0 { ids[x] } else { NO_TRIANGLE };
                    let mut x = 0;
                    while x < width {
                        let t = id(x);
                        let mut end = x + 1;
                        while end < width && id(end) == t {
                            end += 1;
                        }
                        if t == NO_TRIANGLE {
                            samples.background(x..end);
                        } else {
                            samples.surface_run(x..end, &shade_tris[t as usize], materials, x as f32 * inv_fx + x_off, inv_fx, ry, &izs[x..end]);
                        }
                        x = end;
                    }
                    out.finish_row(samples, r * width, shader, keep);
                }
            });
            scratch.geometry.shade = shade_tris;
        }
        PixelMap::Table { source, ray } => {
            scratch.rasterize(&raster);
            let (vis, geometry) = (&scratch.vis, &scratch.geometry);
            outs.into_par_iter().for_each(|mut out| {
                let mut samples = Samples::default();
                for r in 0..out.depth.len() / width.max(1) {
                    samples.reset(width);
                    for x in 0..width {
                        let i = out.y0 * width + r * width + x;
                        let src = source[i];
                        if src == u32::MAX || vis.tri[src as usize] == NO_TRIANGLE {
                            samples.background(x..x + 1);
                            continue;
                        }
                        let tri = &geometry.shade[vis.tri[src as usize] as usize];
                        samples.surface_at(x, tri, materials, ray[i][0], ray[i][1], vis.inv_z[src as usize]);
                    }
                    out.finish_row(&mut samples, r * width, shader, keep);
                }
            });
        }
    }
    GBuffer { width, height, depth, normal, instance, material, intensity }
}
