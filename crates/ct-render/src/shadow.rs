//! Shadow maps: the depth of the nearest surface as a light (or projector) sees it.
//!
//! A spot light or projector gets one perspective map covering its beam; a point light (or a
//! spot wider than [`MAX_SPOT_MAP_HALF_ANGLE_DEG`]) gets a cube of six 90° maps. Maps are
//! drawn with the same rasterizer as the cameras, without back-face culling. Lookups offset
//! the receiver along its normal and compare with a slope-free depth bias, both proportional
//! to the size of a map texel at the receiver, and filter 2×2 texels bilinearly (PCF).

use ct_types::math::look_at_opencv;
use ct_types::{Iso3, Point3, Vec3};

use crate::camera::Pinhole;
use crate::raster::{self, RasterOptions};
use crate::scene::PreparedScene;

/// Spots wider than this (cone plus penumbra) use a cube map.
pub const MAX_SPOT_MAP_HALF_ANGLE_DEG: f64 = 70.0;

/// Receiver offset along its normal, in map texels.
const NORMAL_OFFSET_TEXELS: f32 = 1.5;
/// Depth bias, in map texels (converted to metres at the receiver).
const DEPTH_BIAS_TEXELS: f32 = 1.0;

/// One perspective depth map.
#[derive(Debug, Clone)]
struct Face {
    /// `face_from_light` rotation, row-major.
    rotation: [[f32; 3]; 3],
    /// Its pinhole.
    pinhole: Pinhole,
    /// Depth along the face's `+z`, metres; infinite where nothing was drawn.
    depth: Vec<f32>,
}

/// The shadow map of one light or projector.
#[derive(Debug, Clone)]
pub(crate) struct ShadowMap {
    /// `world_from_light`: the light's frame (its position; axes world-aligned for a cube).
    pub world_from_light: Iso3,
    faces: Vec<Face>,
    cube: bool,
}

fn matrix_rows(iso: &Iso3) -> [[f32; 3]; 3] {
    let r = iso.rotation.to_rotation_matrix().into_inner();
    [0, 1, 2].map(|i| [r[(i, 0)] as f32, r[(i, 1)] as f32, r[(i, 2)] as f32])
}

fn draw_face(scene: &PreparedScene, world_from_face: &Iso3, pinhole: Pinhole, near_m: f64) -> Vec<f32> {
    let options = RasterOptions { cull_back_faces: false, near_m };
    let face_from_world = world_from_face.inverse();
    let mut scratch = raster::Scratch::default();
    scratch.setup(scene, &pinhole, &face_from_world, options);
    scratch.rasterize(&pinhole);
    scratch.vis.inv_z.iter().map(|&iz| if iz > 0.0 { 1.0 / iz } else { f32::INFINITY }).collect()
}

impl ShadowMap {
    /// A perspective map from `position` toward `target` covering `half_angle_rad` about its
    /// axis, `size × size` texels.
    pub fn perspective(scene: &PreparedScene, position: [f64; 3], target: [f64; 3], half_angle_rad: f64, size: usize, near_m: f64) -> Self {
        let eye = Point3::from(position);
        let axis = Point3::from(target) - eye;
        let up = if axis.normalize().z.abs() > 0.9 { Vec3::y() } else { Vec3::z() };
        let world_from_light = look_at_opencv(eye, Point3::from(target), up);
        let f = size as f64 / 2.0 / half_angle_rad.tan();
        let pinhole = Pinhole { width: size, height: size, fx: f, fy: f, cx: (size as f64 - 1.0) / 2.0, cy: (size as f64 - 1.0) / 2.0 };
        let depth = draw_face(scene, &world_from_light, pinhole, near_m);
        Self { world_from_light, faces: vec![Face { rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], pinhole, depth }], cube: false }
    }

    /// A map with a projector's own pinhole and pose.
    pub fn from_view(scene: &PreparedScene, world_from_projector: Iso3, pinhole: Pinhole, near_m: f64) -> Self {
        let depth = draw_face(scene, &world_from_projector, pinhole, near_m);
        Self { world_from_light: world_from_projector, faces: vec![Face { rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], pinhole, depth }], cube: false }
    }

    /// A cube of six maps around `position`, world-aligned, `size × size` texels each.
    pub fn cube(scene: &PreparedScene, position: [f64; 3], size: usize, near_m: f64) -> Self {
        let world_from_light = Iso3::translation(position[0], position[1], position[2]);
        // Slightly wider than 90° so that the 2×2 filter never leaves a face.
        let f = size as f64 / 2.0 / 1.05;
        let pinhole = Pinhole { width: size, height: size, fx: f, fy: f, cx: (size as f64 - 1.0) / 2.0, cy: (size as f64 - 1.0) / 2.0 };
        let faces = CUBE_AXES
            .iter()
            .map(|(z, up)| {
                let light_from_face = look_at_opencv(Point3::origin(), Point3::from(*z), *up);
                let world_from_face = world_from_light * light_from_face;
                Face { rotation: matrix_rows(&light_from_face.inverse()), pinhole, depth: draw_face(scene, &world_from_face, pinhole, near_m) }
            })
            .collect();
        Self { world_from_light, faces, cube: true }
    }

    /// Fraction of light reaching a receiver at `point` (light frame) with unit normal
    /// `normal` (light frame): `1` lit, `0` in shadow.
    pub fn visibility(&self, point: [f32; 3], normal: [f32; 3]) -> f32 {
        let face = if self.cube {
            let a = point.map(f32::abs);
            let k = if a[0] >= a[1] && a[0] >= a[2] {
                usize::from(point[0] < 0.0)
            } else if a[1] >= a[2] {
                2 + usize::from(point[1] < 0.0)
            } else {
                4 + usize::from(point[2] < 0.0)
            };
            &self.faces[k]
        } else {
            &self.faces[0]
        };
        let (p, n) = if self.cube {
            let r = &face.rotation;
            let rot = |v: [f32; 3]| {
                [r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2], r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2], r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2]]
            };
            (rot(point), rot(normal))
        } else {
            // A single map's frame is the light's own.
            (point, normal)
        };
        if p[2] <= 0.0 {
            return 1.0;
        }
        let texel = p[2] / face.pinhole.fx as f32;
        let off = NORMAL_OFFSET_TEXELS * texel;
        let q = [p[0] + n[0] * off, p[1] + n[1] * off, p[2] + n[2] * off];
        if q[2] <= 0.0 {
            return 1.0;
        }
        let ph = &face.pinhole;
        let u = ph.fx as f32 * q[0] / q[2] + ph.cx as f32;
        let v = ph.fy as f32 * q[1] / q[2] + ph.cy as f32;
        let (w, h) = (ph.width as i64, ph.height as i64);
        if !(u > -1.0 && v > -1.0 && u < w as f32 && v < h as f32) {
            return 1.0;
        }
        // `floor` without the libm call (u, v > −1 here).
        let floor = |x: f32| {
            let i = x as i64;
            i - i64::from(x < i as f32)
        };
        let (u0, v0) = (floor(u), floor(v));
        let (fu, fv) = (u - u0 as f32, v - v0 as f32);
        let z = q[2] - DEPTH_BIAS_TEXELS * texel;
        let lit = |x: i64, y: i64| -> f32 {
            if x < 0 || y < 0 || x >= w || y >= h {
                return 1.0;
            }
            f32::from(u8::from(z <= face.depth[(y * w + x) as usize]))
        };
        let top = lit(u0, v0) * (1.0 - fu) + lit(u0 + 1, v0) * fu;
        let bottom = lit(u0, v0 + 1) * (1.0 - fu) + lit(u0 + 1, v0 + 1) * fu;
        top * (1.0 - fv) + bottom * fv
    }
}

/// Cube faces: view axis and up hint.
const CUBE_AXES: [([f64; 3], Vec3); 6] = [
    ([1.0, 0.0, 0.0], Vec3::new(0.0, 0.0, 1.0)),
    ([-1.0, 0.0, 0.0], Vec3::new(0.0, 0.0, 1.0)),
    ([0.0, 1.0, 0.0], Vec3::new(0.0, 0.0, 1.0)),
    ([0.0, -1.0, 0.0], Vec3::new(0.0, 0.0, 1.0)),
    ([0.0, 0.0, 1.0], Vec3::new(0.0, 1.0, 0.0)),
    ([0.0, 0.0, -1.0], Vec3::new(0.0, 1.0, 0.0)),
];
