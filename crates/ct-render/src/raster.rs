//! Triangle setup and rasterization into a visibility buffer (nearest `1/z` and triangle id
//! per pixel).
//!
//! - **Setup** moves each mesh into the camera frame, culls bodies outside the view by their
//!   bounding spheres, culls back faces, clips against the near plane and a guard band, and
//!   snaps vertices to 1/256 px. Each triangle gets integer edge functions and two planes:
//!   `1/z` over pixel coordinates (for the depth test), and `1/z` and `n/z` over normalised
//!   image coordinates (for perspective-correct depth and normals at any ray).
//! - **Rasterization** covers a pixel when its centre is inside all three integer edge
//!   functions, with a tie rule that gives a pixel on a shared edge to exactly one triangle.
//!   The image is cut into bands of [`BAND_ROWS`] rows that are rasterized independently (in
//!   parallel with rayon), each into a small buffer that stays in cache and is resolved
//!   before the next band ([`Scratch::rasterize_bands`]); every pixel sees the same triangles
//!   in the same order whatever the number of threads, so the result is identical to one
//!   thread bit for bit. Distorted cameras, whose rays wander across rows, rasterize into one
//!   whole buffer instead.

use ct_types::Iso3;
use rayon::prelude::*;

use crate::camera::Pinhole;
use crate::scene::PreparedScene;
use crate::shading::Samples;

/// Rows per independently rasterized band.
pub(crate) const BAND_ROWS: usize = 16;

/// Fixed-point steps per pixel of snapped vertex coordinates.
const SUBPIXEL: f64 = 256.0;

/// No triangle.
pub(crate) const NO_TRIANGLE: u32 = u32::MAX;

/// What triangles to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RasterOptions {
    /// Drop triangles that face away from the camera.
    pub cull_back_faces: bool,
    /// Near clipping distance along `+z`, metres.
    pub near_m: f64,
}

/// Per-triangle data of the rasterizer.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RasterTri {
    /// Edge functions `e = a·x + b·y + c` at pixel centre `(x, y)`; inside iff all `e ≥ 0`
    /// (the tie rule is folded into `c`).
    a: [i64; 3],
    b: [i64; 3],
    c: [i64; 3],
    /// `1 / a` for the span estimate.
    inv_a: [f64; 3],
    /// Inclusive pixel bounding box `[x0, y0, x1, y1]`, clamped to the image.
    bbox: [i32; 4],
    /// `1/z = z[0]·x + z[1]·y + z[2]` over pixel coordinates.
    z: [f32; 3],
}

/// Per-triangle data of the resolve stage.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShadeTri {
    /// `1/z = iz[0]·x + iz[1]·y + iz[2]` over normalised image coordinates `(x/z, y/z)`.
    pub iz: [f32; 3],
    /// Unit face normal, camera frame.
    pub face_normal: [f32; 3],
    /// `n/z` planes of the three normal components over normalised coordinates, for
    /// smoothly shaded triangles.
    pub smooth: Option<[[f32; 3]; 3]>,
    /// Instance id.
    pub instance: u32,
    /// Material index.
    pub material: u32,
}

impl RasterTri {
    /// Whether continuous raster coordinates `(u, v)` lie inside the triangle.
    #[inline]
    pub fn contains(&self, u: f64, v: f64) -> bool {
        (0..3).all(|k| self.a[k] as f64 * u + self.b[k] as f64 * v + self.c[k] as f64 >= 0.0)
    }
}

impl ShadeTri {
    /// Unit shading normal along ray `(x, y, 1)`, camera frame.
    #[inline]
    pub fn normal_at(&self, x: f32, y: f32) -> [f32; 3] {
        match &self.smooth {
            None => self.face_normal,
            Some(p) => {
                let n = [p[0][0] * x + p[0][1] * y + p[0][2], p[1][0] * x + p[1][1] * y + p[1][2], p[2][0] * x + p[2][1] * y + p[2][2]];
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                if len > 0.0 { [n[0] / len, n[1] / len, n[2] / len] } else { self.face_normal }
            }
        }
    }
}

/// The triangles of one view, set up.
#[derive(Debug, Default)]
pub(crate) struct Geometry {
    raster: Vec<RasterTri>,
    /// Resolve data, same indices as the rasterizer's triangle ids.
    pub shade: Vec<ShadeTri>,
}

impl Geometry {
    /// The rasterizer's data of triangle `t`.
    #[inline]
    pub fn raster_tri(&self, t: u32) -> &RasterTri {
        &self.raster[t as usize]
    }

    /// Number of triangles set up.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.raster.len()
    }
}

/// Nearest surface per pixel. Kept between frames by the renderer to avoid reallocating.
#[derive(Debug, Default)]
pub(crate) struct VisBuffer {
    /// `1/z` of the nearest surface, `0` where none.
    pub inv_z: Vec<f32>,
    /// Triangle id of the nearest surface, [`NO_TRIANGLE`] where none.
    pub tri: Vec<u32>,
}

/// A vertex after clipping: camera-frame position and normal.
#[derive(Clone, Copy, Debug)]
struct ClipVert {
    p: [f64; 3],
    n: [f64; 3],
}

/// The frustum planes `f(p) ≥ 0` of the guard band plus the near plane.
struct Frustum {
    near: f64,
    x_lo: f64,
    x_hi: f64,
    y_lo: f64,
    y_hi: f64,
}

impl Frustum {
    fn planes(&self, p: &[f64; 3]) -> [f64; 5] {
        [p[2] - self.near, p[0] - self.x_lo * p[2], self.x_hi * p[2] - p[0], p[1] - self.y_lo * p[2], self.y_hi * p[2] - p[1]]
    }
}

struct Setup<'a> {
    view: &'a Pinhole,
    options: RasterOptions,
    guard: Frustum,
    out: Geometry,
}

/// `x` rounded to the nearest integer, half away from zero (a cast, where `f64::round` would
/// be a library call on baseline x86-64).
#[inline]
fn round_to_i64(x: f64) -> i64 {
    (x + if x >= 0.0 { 0.5 } else { -0.5 }) as i64
}

/// Sets up every visible triangle of `scene` for the pinhole `view` at `camera_from_world`.
pub(crate) fn setup(scene: &PreparedScene, view: &Pinhole, camera_from_world: &Iso3, options: RasterOptions, out: &mut Geometry) {
    let mut geometry = std::mem::take(out);
    geometry.raster.clear();
    geometry.shade.clear();
    // Guard band: two image sizes beyond each border keeps snapped coordinates well inside
    // i64 edge arithmetic while making clipping rare.
    let g = 2.0 * view.width.max(view.height) as f64 + 64.0;
    let guard = Frustum {
        near: options.near_m,
        x_lo: (-g - view.cx) / view.fx,
        x_hi: (view.width as f64 + g - view.cx) / view.fx,
        y_lo: (-g - view.cy) / view.fy,
        y_hi: (view.height as f64 + g - view.cy) / view.fy,
    };
    // The image frustum (half a pixel beyond the outer pixel centres) for sphere culling.
    let image = Frustum {
        near: options.near_m,
        x_lo: (-0.5 - view.cx) / view.fx,
        x_hi: (view.width as f64 - 0.5 - view.cx) / view.fx,
        y_lo: (-0.5 - view.cy) / view.fy,
        y_hi: (view.height as f64 - 0.5 - view.cy) / view.fy,
    };
    let plane_norms = [1.0, (1.0 + image.x_lo * image.x_lo).sqrt(), (1.0 + image.x_hi * image.x_hi).sqrt(), (1.0 + image.y_lo * image.y_lo).sqrt(), (1.0 + image.y_hi * image.y_hi).sqrt()];
    let mut s = Setup { view, options, guard, out: geometry };
    let mut cam: Vec<[f32; 3]> = Vec::new();
    let mut snapped: Vec<Option<[i64; 2]>> = Vec::new();
    for item in &scene.items {
        let camera_from_body = camera_from_world * item.world_from_body;
        let r = camera_from_body.rotation.to_rotation_matrix().into_inner();
        let t = camera_from_body.translation.vector;
        let rf: [[f32; 3]; 3] = [[r[(0, 0)] as f32, r[(0, 1)] as f32, r[(0, 2)] as f32], [r[(1, 0)] as f32, r[(1, 1)] as f32, r[(1, 2)] as f32], [r[(2, 0)] as f32, r[(2, 1)] as f32, r[(2, 2)] as f32]];
        let tf = [t.x as f32, t.y as f32, t.z as f32];
        let rot = |v: &[f32; 3]| -> [f32; 3] {
            [rf[0][0] * v[0] + rf[0][1] * v[1] + rf[0][2] * v[2], rf[1][0] * v[0] + rf[1][1] * v[1] + rf[1][2] * v[2], rf[2][0] * v[0] + rf[2][1] * v[1] + rf[2][2] * v[2]]
        };
        for (m_index, mesh) in item.body.meshes.iter().enumerate() {
            let c = camera_from_body * ct_types::Point3::from(mesh.bound_centre.map(f64::from));
            let radius = f64::from(mesh.bound_radius);
            let d = image.planes(&[c.x, c.y, c.z]);
            if d.iter().zip(plane_norms).any(|(d, n)| *d / n < -radius) {
                continue;
            }
            cam.clear();
            snapped.clear();
            for p in &mesh.positions {
                let q = rot(p);
                let q = [q[0] + tf[0], q[1] + tf[1], q[2] + tf[2]];
                cam.push(q);
                let qd = q.map(f64::from);
                snapped.push(if s.guard.planes(&qd).iter().all(|&f| f >= 0.0) { Some(s.snap(&qd)) } else { None });
            }
            let material = item.material_base + m_index as u32;
            for (f, tri) in mesh.triangles.iter().enumerate() {
                let [i0, i1, i2] = tri.map(|i| i as usize);
                let face_normal = rot(&mesh.face_normals[f]);
                let smooth = mesh.corner_normals[f].map(|c| [rot(&c[0]), rot(&c[1]), rot(&c[2])]);
                let ids = (item.instance, material);
                match (snapped[i0], snapped[i1], snapped[i2]) {
                    (Some(a), Some(b), Some(c)) => {
                        let pts = [cam[i0], cam[i1], cam[i2]].map(|p| p.map(f64::from));
                        s.triangle([a, b, c], pts, face_normal, smooth, ids);
                    }
                    _ => {
                        let normals = smooth.unwrap_or([face_normal; 3]);
                        let verts: Vec<ClipVert> = [i0, i1, i2].into_iter().zip(normals).map(|(i, n)| ClipVert { p: cam[i].map(f64::from), n: n.map(f64::from) }).collect();
                        s.clipped(&verts, face_normal, smooth.is_some(), ids);
                    }
                }
            }
        }
    }
    *out = s.out;
}

impl Setup<'_> {
    fn snap(&self, p: &[f64; 3]) -> [i64; 2] {
        let u = self.view.fx * p[0] / p[2] + self.view.cx;
        let v = self.view.fy * p[1] / p[2] + self.view.cy;
        [round_to_i64(u * SUBPIXEL), round_to_i64(v * SUBPIXEL)]
    }

    /// Clips a triangle that leaves the guard band or crosses the near plane, then sets up
    /// the fan of the clipped polygon.
    fn clipped(&mut self, verts: &[ClipVert], face_normal: [f32; 3], smooth: bool, ids: (u32, u32)) {
        let mut poly: Vec<ClipVert> = verts.to_vec();
        for k in 0..5 {
            if poly.is_empty() {
                return;
            }
            let mut next = Vec::with_capacity(poly.len() + 2);
            for i in 0..poly.len() {
                let a = poly[i];
                let b = poly[(i + 1) % poly.len()];
                let fa = self.guard.planes(&a.p)[k];
                let fb = self.guard.planes(&b.p)[k];
                if fa >= 0.0 {
                    next.push(a);
                }
                if (fa >= 0.0) != (fb >= 0.0) {
                    let t = fa / (fa - fb);
                    let lerp = |x: [f64; 3], y: [f64; 3]| [x[0] + t * (y[0] - x[0]), x[1] + t * (y[1] - x[1]), x[2] + t * (y[2] - x[2])];
                    next.push(ClipVert { p: lerp(a.p, b.p), n: lerp(a.n, b.n) });
                }
            }
            poly = next;
        }
        if poly.len() < 3 {
            return;
        }
        let snapped: Vec<[i64; 2]> = poly.iter().map(|v| self.snap(&v.p)).collect();
        for i in 1..poly.len() - 1 {
            let idx = [0, i, i + 1];
            let normals = smooth.then(|| idx.map(|j| poly[j].n.map(|c| c as f32)));
            self.triangle(idx.map(|j| snapped[j]), idx.map(|j| poly[j].p), face_normal, normals, ids);
        }
    }

    /// Sets up one triangle with snapped screen vertices `q`, camera-frame points `p`.
    fn triangle(&mut self, q: [[i64; 2]; 3], p: [[f64; 3]; 3], face_normal: [f32; 3], smooth: Option<[[f32; 3]; 3]>, ids: (u32, u32)) {
        let area2 = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
        // With x right and y down, a triangle facing the camera winds negatively on screen.
        if area2 == 0 || (self.options.cull_back_faces && area2 > 0) {
            return;
        }
        let (q, p, smooth) = if area2 < 0 { ([q[0], q[2], q[1]], [p[0], p[2], p[1]], smooth.map(|n| [n[0], n[2], n[1]])) } else { (q, p, smooth) };
        let (w, h) = (self.view.width as i64, self.view.height as i64);
        let x_min = q.iter().map(|v| v[0]).min().unwrap_or(0);
        let x_max = q.iter().map(|v| v[0]).max().unwrap_or(0);
        let y_min = q.iter().map(|v| v[1]).min().unwrap_or(0);
        let y_max = q.iter().map(|v| v[1]).max().unwrap_or(0);
        // Pixel centres sit on multiples of SUBPIXEL: ceil for the low side, floor for the high.
        let bbox = [((x_min + 255) >> 8).max(0), ((y_min + 255) >> 8).max(0), (x_max >> 8).min(w - 1), (y_max >> 8).min(h - 1)];
        if bbox[0] > bbox[2] || bbox[1] > bbox[3] {
            return;
        }
        let mut a = [0i64; 3];
        let mut b = [0i64; 3];
        let mut c = [0i64; 3];
        let mut inv_a = [0f64; 3];
        for k in 0..3 {
            let (va, vb) = (q[k], q[(k + 1) % 3]);
            let ea = va[1] - vb[1];
            let eb = vb[0] - va[0];
            let ec = (vb[1] - va[1]) * va[0] - (vb[0] - va[0]) * va[1];
            // A pixel exactly on an edge belongs to the triangle for which the edge is a
            // "left" or "top" edge; the neighbour across sees the negated coefficients.
            let owner = ea > 0 || (ea == 0 && eb > 0);
            a[k] = ea * 256;
            b[k] = eb * 256;
            c[k] = ec - i64::from(!owner);
            inv_a[k] = if a[k] != 0 { 1.0 / a[k] as f64 } else { 0.0 };
        }
        // The triangle's plane n·X = d gives 1/z = n·(x, y, 1)/d along ray (x, y, 1).
        let n = face_normal.map(f64::from);
        let d = n[0] * p[0][0] + n[1] * p[0][1] + n[2] * p[0][2];
        if d.abs() < 1e-12 {
            return;
        }
        let iz = [n[0] / d, n[1] / d, n[2] / d];
        let v = self.view;
        let z = [(iz[0] / v.fx) as f32, (iz[1] / v.fy) as f32, (iz[2] - iz[0] * v.cx / v.fx - iz[1] * v.cy / v.fy) as f32];
        let smooth = smooth.and_then(|normals| normal_planes(&p, &normals));
        self.out.raster.push(RasterTri { a, b, c, inv_a, bbox: bbox.map(|v| v as i32), z });
        self.out.shade.push(ShadeTri { iz: iz.map(|v| v as f32), face_normal, smooth, instance: ids.0, material: ids.1 });
    }
}

/// The planes of `n/z` over normalised image coordinates through three vertices.
fn normal_planes(p: &[[f64; 3]; 3], normals: &[[f32; 3]; 3]) -> Option<[[f32; 3]; 3]> {
    let xy = p.map(|v| [v[0] / v[2], v[1] / v[2]]);
    let det = (xy[1][0] - xy[0][0]) * (xy[2][1] - xy[0][1]) - (xy[2][0] - xy[0][0]) * (xy[1][1] - xy[0][1]);
    if det.abs() < 1e-18 {
        return None;
    }
    let mut planes = [[0f32; 3]; 3];
    for (k, plane) in planes.iter_mut().enumerate() {
        let f = [0, 1, 2].map(|i| f64::from(normals[i][k]) / p[i][2]);
        let alpha = ((f[1] - f[0]) * (xy[2][1] - xy[0][1]) - (f[2] - f[0]) * (xy[1][1] - xy[0][1])) / det;
        let beta = ((xy[1][0] - xy[0][0]) * (f[2] - f[0]) - (xy[2][0] - xy[0][0]) * (f[1] - f[0])) / det;
        let gamma = f[0] - alpha * xy[0][0] - beta * xy[0][1];
        *plane = [alpha as f32, beta as f32, gamma as f32];
    }
    Some(planes)
}

/// Rasterizes `geometry` into `vis`, resized to `view` and cleared first.
pub(crate) fn rasterize(geometry: &Geometry, view: &Pinhole, vis: &mut VisBuffer) {
    let (width, height) = (view.width, view.height);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); height.div_ceil(BAND_ROWS)];
    for (t, tri) in geometry.raster.iter().enumerate() {
        let (b0, b1) = (tri.bbox[1] as usize / BAND_ROWS, tri.bbox[3] as usize / BAND_ROWS);
        for bin in &mut bins[b0..=b1] {
            bin.push(t as u32);
        }
    }
    vis.inv_z.clear();
    vis.inv_z.resize(width * height, 0.0);
    vis.tri.clear();
    vis.tri.resize(width * height, NO_TRIANGLE);
    vis.inv_z
        .par_chunks_mut(width * BAND_ROWS)
        .zip(vis.tri.par_chunks_mut(width * BAND_ROWS))
        .zip(bins.par_iter())
        .enumerate()
        .for_each(|(band, ((z_band, id_band), bin))| {
            let y_band = (band * BAND_ROWS) as i32;
            let rows = (z_band.len() / width) as i32;
            for &t in bin {
                raster_triangle(&geometry.raster[t as usize], t, y_band, rows, width, z_band, id_band);
            }
        });
}

/// Rows `y0 .. y0 + rows` of a rasterized view, row-major.
#[derive(Debug)]
pub(crate) struct VisBand<'a> {
    /// First row.
    pub y0: usize,
    /// `1/z` of the nearest surface, `0` where none.
    pub inv_z: &'a [f32],
    /// Its triangle id, meaningful only where `inv_z > 0`.
    pub tri: &'a [u32],
}

/// Per-band buffers, kept between frames.
#[derive(Debug, Default)]
pub(crate) struct BandScratch {
    z: Vec<f32>,
    ids: Vec<u32>,
    /// Row samples for the shading of the band.
    pub samples: Samples,
}

/// Buffers the pipeline reuses from view to view and frame to frame, so that a steady
/// stream of frames allocates only its outputs.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    /// The triangles of the current view.
    pub geometry: Geometry,
    /// A whole-view visibility buffer, for views that need random access.
    pub vis: VisBuffer,
    bins: Vec<Vec<u32>>,
    bands: Vec<BandScratch>,
}

impl Scratch {
    /// Sets up the triangles of `scene` for `view`.
    pub fn setup(&mut self, scene: &PreparedScene, view: &Pinhole, camera_from_world: &Iso3, options: RasterOptions) {
        setup(scene, view, camera_from_world, options, &mut self.geometry);
    }

    /// Rasterizes the set-up triangles into [`Scratch::vis`].
    pub fn rasterize(&mut self, view: &Pinhole) {
        rasterize(&self.geometry, view, &mut self.vis);
    }

    /// Rasterizes the set-up triangles band by band (`band_rows` rows each) into buffers
    /// that stay in cache, handing each band to `consume` with its band scratch and its item
    /// of `outputs` (one per band). Bands run in parallel.
    pub fn rasterize_bands<O, F>(&mut self, view: &Pinhole, band_rows: usize, outputs: Vec<O>, consume: F)
    where
        O: Send,
        F: Fn(&VisBand<'_>, &mut Samples, O) + Sync,
    {
        let (width, height) = (view.width, view.height);
        let count = height.div_ceil(band_rows);
        for b in &mut self.bins {
            b.clear();
        }
        self.bins.resize_with(count, Vec::new);
        for (t, tri) in self.geometry.raster.iter().enumerate() {
            let (b0, b1) = (tri.bbox[1] as usize / band_rows, tri.bbox[3] as usize / band_rows);
            for bin in &mut self.bins[b0..=b1] {
                bin.push(t as u32);
            }
        }
        if self.bands.len() < count {
            self.bands.resize_with(count, BandScratch::default);
        }
        let geometry = &self.geometry;
        self.bins[..count].par_iter().zip(&mut self.bands[..count]).zip(outputs).enumerate().for_each(|(band, ((bin, scratch), out))| {
            let y0 = band * band_rows;
            let rows = band_rows.min(height - y0);
            scratch.z.clear();
            scratch.z.resize(rows * width, 0f32);
            // Ids are only read where a surface was drawn, so they need no clearing.
            scratch.ids.resize(rows * width, NO_TRIANGLE);
            for &t in bin {
                raster_triangle(&geometry.raster[t as usize], t, y0 as i32, rows as i32, width, &mut scratch.z, &mut scratch.ids);
            }
            consume(&VisBand { y0, inv_z: &scratch.z, tri: &scratch.ids }, &mut scratch.samples, out);
        });
    }
}

/// Draws one triangle into the band of `rows` rows starting at image row `y_band`.
#[inline]
fn raster_triangle(rt: &RasterTri, id: u32, y_band: i32, rows: i32, width: usize, z_band: &mut [f32], id_band: &mut [u32]) {
    let y0 = rt.bbox[1].max(y_band);
    let y1 = rt.bbox[3].min(y_band + rows - 1);
    for y in y0..=y1 {
        let Some((lo, hi)) = span(rt, i64::from(y)) else { continue };
        let row = (y - y_band) as usize * width;
        let z_row = rt.z[1] * y as f32 + rt.z[2];
        let zs = &mut z_band[row + lo as usize..=row + hi as usize];
        let ids = &mut id_band[row + lo as usize..=row + hi as usize];
        // Branch-free so that the loop vectorizes.
        // An i32 counter converts to f32 in packed instructions (a usize would not).
        let x0 = lo as i32;
        for (k, (zp, ip)) in (0i32..).zip(zs.iter_mut().zip(ids.iter_mut())) {
            let z = rt.z[0] * (x0 + k) as f32 + z_row;
            let nearer = z > *zp;
            *zp = if nearer { z } else { *zp };
            *ip = if nearer { id } else { *ip };
        }
    }
}

/// The covered pixel span `[lo, hi]` of row `y`, exactly by the integer edge functions.
#[inline]
fn span(rt: &RasterTri, y: i64) -> Option<(i64, i64)> {
    let (x0, x1) = (i64::from(rt.bbox[0]), i64::from(rt.bbox[2]));
    let (mut lo, mut hi) = (x0, x1);
    for k in 0..3 {
        let a = rt.a[k];
        let r = rt.b[k] * y + rt.c[k];
        let inside = |x: i64| a * x + r >= 0;
        if a > 0 {
            // x ≥ −r/a: estimate in floating point, then settle on the exact boundary.
            // Truncation is within one of the boundary; the exact settling follows.
            let est = -(r as f64) * rt.inv_a[k];
            let mut x = if est.is_finite() { (est as i64).clamp(x0, x1 + 1) } else { x0 };
            while x <= x1 && !inside(x) {
                x += 1;
            }
            while x > x0 && inside(x - 1) {
                x -= 1;
            }
            lo = lo.max(x);
        } else if a < 0 {
            // x ≤ r/(−a).
            let est = -(r as f64) * rt.inv_a[k];
            let mut x = if est.is_finite() { (est as i64).clamp(x0 - 1, x1) } else { x1 };
            while x >= x0 && !inside(x) {
                x -= 1;
            }
            while x < x1 && inside(x + 1) {
                x += 1;
            }
            hi = hi.min(x);
        } else if r < 0 {
            return None;
        }
        if lo > hi {
            return None;
        }
    }
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(q: [[i64; 2]; 3], w: usize, h: usize, cull: bool) -> Geometry {
        let view = Pinhole { width: w, height: h, fx: 100.0, fy: 100.0, cx: w as f64 / 2.0, cy: h as f64 / 2.0 };
        let mut s = Setup {
            view: &view,
            options: RasterOptions { cull_back_faces: cull, near_m: 0.01 },
            guard: Frustum { near: 0.01, x_lo: -1e9, x_hi: 1e9, y_lo: -1e9, y_hi: 1e9 },
            out: Geometry::default(),
        };
        // A plane at z = 1 facing the camera.
        let p = q.map(|v| [(v[0] as f64 / 256.0 - view.cx) / view.fx, (v[1] as f64 / 256.0 - view.cy) / view.fy, 1.0]);
        s.triangle(q, p, [0.0, 0.0, -1.0], None, (1, 0));
        s.out
    }

    fn coverage(g: &Geometry, w: usize, h: usize) -> Vec<u32> {
        let view = Pinhole { width: w, height: h, fx: 100.0, fy: 100.0, cx: w as f64 / 2.0, cy: h as f64 / 2.0 };
        let mut count = vec![0u32; w * h];
        for (t, rt) in g.raster.iter().enumerate() {
            let mut z = vec![0f32; w * h];
            let mut id = vec![NO_TRIANGLE; w * h];
            raster_triangle(rt, t as u32, 0, h as i32, w, &mut z, &mut id);
            for (c, i) in count.iter_mut().zip(&id) {
                *c += u32::from(*i != NO_TRIANGLE);
            }
        }
        let _ = view;
        count
    }

    #[test]
    fn shared_edges_cover_each_pixel_exactly_once() {
        // A square split along its diagonal, with corners on pixel centres and off them, in
        // both windings of the shared edge.
        let (w, h) = (24, 20);
        for (o, s) in [(256 * 3, 256 * 12), (256 * 3 + 77, 256 * 12 + 131)] {
            let (a, b, c, d) = ([o, o], [o + s, o], [o + s, o + s], [o, o + s]);
            // Screen-space negative area (facing the camera) for both halves.
            let mut g = tri([a, c, b], w, h, true);
            let g2 = tri([a, d, c], w, h, true);
            g.raster.extend(g2.raster);
            assert_eq!(g.raster.len(), 2, "both halves face the camera");
            let count = coverage(&g, w, h);
            assert!(count.iter().all(|&c| c <= 1), "a pixel was drawn twice");
            let covered: u32 = count.iter().sum();
            // The square holds every centre with o <= x < o + s (on the left/top edges, not
            // on the right/bottom ones).
            let lo = (o + 255) / 256;
            let hi = (o + s - 1) / 256;
            let expect = ((hi - lo + 1) * (hi - lo + 1)) as u32;
            assert_eq!(covered, expect);
        }
    }

    #[test]
    fn back_faces_are_culled_only_when_asked() {
        let q = [[256 * 2, 256 * 2], [256 * 10, 256 * 2], [256 * 2, 256 * 10]];
        // Positive screen area = facing away.
        assert_eq!(tri(q, 16, 16, true).len(), 0);
        assert_eq!(tri(q, 16, 16, false).len(), 1);
    }

    #[test]
    fn span_matches_brute_force_edge_tests() {
        let q = [[256 * 2 + 17, 256 + 200], [256 * 30 + 3, 256 * 9 + 99], [256 * 5 + 128, 256 * 25 + 1]];
        let g = tri([q[0], q[2], q[1]], 40, 30, true);
        let rt = &g.raster[0];
        for y in 0..30i64 {
            let brute: Vec<i64> = (0..40).filter(|&x| (0..3).all(|k| rt.a[k] * x + rt.b[k] * y + rt.c[k] >= 0)).collect();
            let s = span(rt, y);
            match (brute.first(), brute.last(), s) {
                (Some(&a), Some(&b), Some((lo, hi))) => assert_eq!((a, b), (lo, hi), "row {y}"),
                (None, None, None) => {}
                other => panic!("row {y}: {other:?}"),
            }
        }
    }
}
