//! Synthetic range data for tests and benchmarks: planar polygons (the faces of the bin
//! prisms) seen by a pinhole camera, rendered into the [`DepthMap`] and [`RegionMap`] an ideal
//! front half would deliver, and orthographic polygon masks.
//!
//! Nothing in the algorithms uses this module; it exists so that the back half can be tested
//! and benchmarked without the depth-from-defocus and edge stages. The data are made from
//! known geometry (ground truth by construction), with optional depth noise, depth smoothing
//! across discontinuities (the range sensor's low resolution there) and a one-pixel edge band
//! between regions (where the edge detector marks the boundary).

use ct_types::{CameraIntrinsics, Image, Iso3, Point3, Vec3};

use crate::{DepthMap, Region, RegionMap};

/// One planar polygon of a synthetic scene, in the camera frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthFace {
    /// Its vertices in order (a simple polygon, convex or not), camera frame, metres.
    pub vertices_in_camera: Vec<Point3>,
    /// Outward normal, camera frame (faces turned away from the camera are not drawn).
    pub normal_in_camera: Vec3,
    /// Face id written into [`SynthCapture::face_ids`] (from 1).
    pub id: u32,
}

/// The faces of a prism with the given outline (part `x`, `y`, counter-clockwise, metres) and
/// thickness: its top face lies in the part's `z = 0` plane with outward normal `−z` (towards
/// a camera whose `camera_from_part` is a pure translation), the body extends to
/// `z = thickness_m`. Ids are `first_id` (top), `first_id + 1` (bottom), then the sides in
/// outline order.
pub fn prism_faces(outline: &[[f64; 2]], thickness_m: f64, camera_from_part: &Iso3, first_id: u32) -> Vec<SynthFace> {
    let to_cam = |x: f64, y: f64, z: f64| camera_from_part * Point3::new(x, y, z);
    let rot = |v: Vec3| camera_from_part.rotation * v;
    let mut faces = Vec::with_capacity(outline.len() + 2);
    faces.push(SynthFace {
        vertices_in_camera: outline.iter().map(|p| to_cam(p[0], p[1], 0.0)).collect(),
        normal_in_camera: rot(-Vec3::z()),
        id: first_id,
    });
    faces.push(SynthFace {
        vertices_in_camera: outline.iter().rev().map(|p| to_cam(p[0], p[1], thickness_m)).collect(),
        normal_in_camera: rot(Vec3::z()),
        id: first_id + 1,
    });
    for i in 0..outline.len() {
        let (a, b) = (outline[i], outline[(i + 1) % outline.len()]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy).max(1e-12);
        faces.push(SynthFace {
            vertices_in_camera: vec![
                to_cam(a[0], a[1], 0.0),
                to_cam(b[0], b[1], 0.0),
                to_cam(b[0], b[1], thickness_m),
                to_cam(a[0], a[1], thickness_m),
            ],
            normal_in_camera: rot(Vec3::new(dy / len, -dx / len, 0.0)),
            id: first_id + 2 + i as u32,
        });
    }
    faces
}

/// A square floor of half size `half_m` perpendicular to the optical axis at `depth_m`.
pub fn floor_face(depth_m: f64, half_m: f64, id: u32) -> SynthFace {
    let h = half_m;
    SynthFace {
        vertices_in_camera: vec![
            Point3::new(-h, -h, depth_m),
            Point3::new(h, -h, depth_m),
            Point3::new(h, h, depth_m),
            Point3::new(-h, h, depth_m),
        ],
        normal_in_camera: -Vec3::z(),
        id,
    }
}

/// How the synthetic capture is degraded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynthOptions {
    /// Standard deviation of Gaussian depth noise, metres.
    pub depth_noise_m: f64,
    /// Radius of a box filter applied to the depth (mixing depths across discontinuities),
    /// pixels; 0 for none.
    pub depth_blur_px: usize,
    /// Whether a one-pixel band (label 0) separates regions of different faces.
    pub edge_band: bool,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SynthOptions {
    fn default() -> Self {
        Self { depth_noise_m: 0.0, depth_blur_px: 0, edge_band: true, seed: 1 }
    }
}

/// A rendered synthetic capture.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthCapture {
    /// Depth (confidence 1 where a face was hit).
    pub depth: DepthMap,
    /// Regions: 4-connected pieces of each visible face, edge band excluded.
    pub regions: RegionMap,
    /// Visible face id per pixel (0 where nothing was hit).
    pub face_ids: Image<u32>,
}

/// Renders `faces` (z-buffered) as seen through `intrinsics`.
pub fn render(intrinsics: &CameraIntrinsics, faces: &[SynthFace], options: &SynthOptions) -> SynthCapture {
    let (w, h) = (intrinsics.width as usize, intrinsics.height as usize);
    let mut depth = Image::filled(w, h, 0.0f64);
    let mut ids = Image::filled(w, h, 0u32);
    for face in faces.iter().filter(|_| w > 0 && h > 0) {
        let Some(v0) = face.vertices_in_camera.first() else { continue };
        if face.normal_in_camera.dot(&v0.coords) >= 0.0 || face.vertices_in_camera.iter().any(|p| p.z <= 1e-6) {
            continue;
        }
        let poly: Vec<[f64; 2]> = face.vertices_in_camera.iter().filter_map(|p| intrinsics.project(p)).collect();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in &poly {
            (x0, y0, x1, y1) = (x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1]));
        }
        let n = face.normal_in_camera;
        let d = n.dot(&v0.coords);
        let (ux0, ux1) = (x0.floor().max(0.0) as usize, (x1.ceil().max(0.0) as usize).min(w.saturating_sub(1)));
        let (vy0, vy1) = (y0.floor().max(0.0) as usize, (y1.ceil().max(0.0) as usize).min(h.saturating_sub(1)));
        for v in vy0..=vy1 {
            for u in ux0..=ux1 {
                if !point_in_polygon(&poly, [u as f64, v as f64]) {
                    continue;
                }
                let r = intrinsics.unproject(u as f64, v as f64, 1.0).coords;
                let denom = n.dot(&r);
                if denom.abs() < 1e-12 {
                    continue;
                }
                let z = d / denom;
                let cur = *depth.get(u, v);
                if z > 0.0 && (cur == 0.0 || z < cur) {
                    depth.set(u, v, z);
                    ids.set(u, v, face.id);
                }
            }
        }
    }
    let depth = blur_depth(&depth, options.depth_blur_px);
    let mut rng = SplitMix64(options.seed ^ 0x5eed_d00d);
    let depth_m = depth.map(|&z| if z > 0.0 { (z + options.depth_noise_m * rng.normal()) as f32 } else { 0.0 });
    let confidence = depth_m.map(|&z| if z > 0.0 { 1.0f32 } else { 0.0 });
    let regions = region_map_from_ids(&ids, options.edge_band);
    SynthCapture { depth: DepthMap { depth_m, confidence }, regions, face_ids: ids }
}

/// Mean of the valid depths in a `(2r+1)²` window (no-op for `r = 0`); separable sums of
/// depths and of valid counts.
fn blur_depth(depth: &Image<f64>, r: usize) -> Image<f64> {
    if r == 0 {
        return depth.clone();
    }
    let (w, h) = (depth.width(), depth.height());
    let valid = depth.map(|&z| if z > 0.0 { 1.0 } else { 0.0 });
    let horizontal =
        |img: &Image<f64>| Image::from_fn(w, h, |x, y| img.row(y)[x.saturating_sub(r)..=(x + r).min(w - 1)].iter().sum::<f64>());
    let vertical =
        |img: &Image<f64>| Image::from_fn(w, h, |x, y| (y.saturating_sub(r)..=(y + r).min(h - 1)).map(|yy| *img.get(x, yy)).sum::<f64>());
    let sum = vertical(&horizontal(depth));
    let count = vertical(&horizontal(&valid));
    Image::from_fn(w, h, |x, y| if *depth.get(x, y) > 0.0 { sum.get(x, y) / count.get(x, y) } else { 0.0 })
}

/// The region map of a face-id image: each 4-connected piece of one nonzero id is a region;
/// with `edge_band`, a pixel whose right or lower neighbour has another id is an edge
/// (label 0), so regions of different faces are one pixel apart.
pub fn region_map_from_ids(ids: &Image<u32>, edge_band: bool) -> RegionMap {
    let (w, h) = (ids.width(), ids.height());
    let usable = |x: usize, y: usize| -> bool {
        let id = *ids.get(x, y);
        if id == 0 {
            return false;
        }
        !(edge_band && ((x + 1 < w && *ids.get(x + 1, y) != id) || (y + 1 < h && *ids.get(x, y + 1) != id)))
    };
    let mut labels = Image::filled(w, h, 0u32);
    let mut regions = Vec::new();
    let mut stack = Vec::new();
    for y0 in 0..h {
        for x0 in 0..w {
            if *labels.get(x0, y0) != 0 || !usable(x0, y0) {
                continue;
            }
            let id = *ids.get(x0, y0);
            let label = regions.len() as u32 + 1;
            let (mut area, mut sx, mut sy) = (0usize, 0.0, 0.0);
            let mut bbox = [x0, y0, x0, y0];
            let mut border = false;
            labels.set(x0, y0, label);
            stack.push((x0, y0));
            while let Some((x, y)) = stack.pop() {
                area += 1;
                sx += x as f64;
                sy += y as f64;
                bbox = [bbox[0].min(x), bbox[1].min(y), bbox[2].max(x), bbox[3].max(y)];
                border |= x == 0 || y == 0 || x + 1 == w || y + 1 == h;
                let mut visit = |xx: usize, yy: usize| {
                    if *labels.get(xx, yy) == 0 && *ids.get(xx, yy) == id && usable(xx, yy) {
                        labels.set(xx, yy, label);
                        stack.push((xx, yy));
                    }
                };
                if x > 0 {
                    visit(x - 1, y);
                }
                if x + 1 < w {
                    visit(x + 1, y);
                }
                if y > 0 {
                    visit(x, y - 1);
                }
                if y + 1 < h {
                    visit(x, y + 1);
                }
            }
            regions.push(Region { label, area_px: area, centroid_px: [sx / area as f64, sy / area as f64], bbox, touches_border: border });
        }
    }
    RegionMap { labels, regions }
}

/// The orthographic mask of `polygon` (vertices in order, metres, in the mask's `x` right /
/// `y` down coordinates) rotated by `angle_rad` (`(x, y) → (x cos θ − y sin θ, x sin θ + y cos θ)`)
/// on a `cells × cells` grid of `metres_per_cell`, the origin at the grid centre.
pub fn polygon_mask(polygon: &[[f64; 2]], angle_rad: f64, cells: usize, metres_per_cell: f64) -> Image<bool> {
    let (s, c) = angle_rad.sin_cos();
    let half = (cells as f64 - 1.0) / 2.0;
    Image::from_fn(cells, cells, |i, j| {
        let (x, y) = ((i as f64 - half) * metres_per_cell, (j as f64 - half) * metres_per_cell);
        // Rotate the cell back into the polygon's frame.
        point_in_polygon(polygon, [c * x + s * y, -s * x + c * y])
    })
}

/// Even-odd point-in-polygon test.
pub fn point_in_polygon(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// SplitMix64 with a Box–Muller normal, for reproducible synthetic noise (and the
/// deterministic triples of the robust plane fit).
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fronto_parallel_square_covers_its_projected_area() {
        let k = CameraIntrinsics::ideal(640, 480, 1227.0);
        let sq = [[-0.025, -0.025], [0.025, -0.025], [0.025, 0.025], [-0.025, 0.025]];
        let faces = prism_faces(&sq, 0.02, &Iso3::translation(0.0, 0.0, 0.8), 1);
        let cap = render(&k, &faces, &SynthOptions { edge_band: false, ..SynthOptions::default() });
        let top: usize = cap.face_ids.as_slice().iter().filter(|&&i| i == 1).count();
        let side = 0.05 * 1227.0 / 0.8;
        assert!((top as f64 - side * side).abs() < 2.0 * 2.0 * side, "top face {top} px, expected {:.0}", side * side);
        // Only the top face is visible from straight above.
        assert!(cap.face_ids.as_slice().iter().all(|&i| i == 0 || i == 1));
        assert_eq!(cap.regions.regions.len(), 1);
        assert!((f64::from(*cap.depth.depth_m.get(320, 240)) - 0.8).abs() < 1e-6);
    }
}
