//! Indexed triangle meshes, in metres, counter-clockwise seen from outside.

use serde::{Deserialize, Serialize};

use crate::math::{Iso3, Point3};

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Minimum corner.
    pub min: [f64; 3],
    /// Maximum corner.
    pub max: [f64; 3],
}

impl Aabb {
    /// The empty box (grows from nothing).
    pub fn empty() -> Self {
        Self { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] }
    }

    /// Grows the box to hold `p`.
    pub fn grow(&mut self, p: [f64; 3]) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    /// Edge lengths.
    pub fn size(&self) -> [f64; 3] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1], self.max[2] - self.min[2]]
    }

    /// Whether `p` lies inside (inclusive), with margin `eps`.
    pub fn contains(&self, p: [f64; 3], eps: f64) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] - eps && p[k] <= self.max[k] + eps)
    }
}

/// An indexed triangle mesh. Triangles wind counter-clockwise seen from outside.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TriMesh {
    /// Vertex positions, metres.
    pub positions: Vec<[f32; 3]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Whether indices are in range and positions finite; the first problem as text.
    pub fn check(&self) -> Result<(), String> {
        if let Some(i) = self.positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(format!("vertex {i} is not finite: {:?}", self.positions[i]));
        }
        let n = self.positions.len() as u32;
        if let Some(t) = self.triangles.iter().position(|t| t.iter().any(|&i| i >= n)) {
            return Err(format!("triangle {t} indexes past the {n} vertices: {:?}", self.triangles[t]));
        }
        Ok(())
    }

    /// Bounding box in the mesh frame.
    pub fn aabb(&self) -> Aabb {
        let mut b = Aabb::empty();
        for p in &self.positions {
            b.grow([f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]);
        }
        b
    }

    /// Appends `other`, re-indexing its triangles.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(other.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }

    /// This mesh with every vertex mapped by `a_from_mesh`.
    pub fn transformed(&self, a_from_mesh: &Iso3) -> TriMesh {
        TriMesh {
            positions: self
                .positions
                .iter()
                .map(|p| {
                    let q = a_from_mesh * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
                    [q.x as f32, q.y as f32, q.z as f32]
                })
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// This mesh scaled per axis.
    pub fn scaled(&self, scale: [f64; 3]) -> TriMesh {
        let flip = scale[0] * scale[1] * scale[2] < 0.0;
        TriMesh {
            positions: self
                .positions
                .iter()
                .map(|p| [(f64::from(p[0]) * scale[0]) as f32, (f64::from(p[1]) * scale[1]) as f32, (f64::from(p[2]) * scale[2]) as f32])
                .collect(),
            triangles: if flip { self.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect() } else { self.triangles.clone() },
        }
    }

    /// Signed volume (positive for a closed, outward-wound mesh), m³.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.point(i));
                a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
            })
            .sum()
    }

    /// Vertex `i` as an `f64` point.
    pub fn point(&self, i: u32) -> Point3 {
        let p = self.positions[i as usize];
        Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
    }

    /// A box with the given half extents, centred on the origin.
    pub fn cuboid(half_extents: [f64; 3]) -> TriMesh {
        let [hx, hy, hz] = half_extents.map(|h| h as f32);
        let positions = vec![
            [-hx, -hy, -hz], [hx, -hy, -hz], [hx, hy, -hz], [-hx, hy, -hz],
            [-hx, -hy, hz], [hx, -hy, hz], [hx, hy, hz], [-hx, hy, hz],
        ];
        let triangles = vec![
            [0, 2, 1], [0, 3, 2], // -z
            [4, 5, 6], [4, 6, 7], // +z
            [0, 1, 5], [0, 5, 4], // -y
            [2, 3, 7], [2, 7, 6], // +y
            [1, 2, 6], [1, 6, 5], // +x
            [3, 0, 4], [3, 4, 7], // -x
        ];
        TriMesh { positions, triangles }
    }

    /// A right prism: the counter-clockwise `polygon` (x, y) extruded from `z0` to `z1`.
    /// The polygon must be simple; caps are triangulated by ear clipping.
    pub fn prism(polygon: &[[f64; 2]], z0: f64, z1: f64) -> TriMesh {
        let n = polygon.len() as u32;
        let mut positions = Vec::with_capacity(2 * polygon.len());
        for &z in &[z0, z1] {
            positions.extend(polygon.iter().map(|p| [p[0] as f32, p[1] as f32, z as f32]));
        }
        let mut triangles = Vec::new();
        for t in triangulate_polygon(polygon) {
            triangles.push([t[0] + n, t[1] + n, t[2] + n]); // top, CCW from +z
            triangles.push([t[0], t[2], t[1]]); // bottom, CCW from -z
        }
        for i in 0..n {
            let j = (i + 1) % n;
            triangles.push([i, j, j + n]);
            triangles.push([i, j + n, i + n]);
        }
        TriMesh { positions, triangles }
    }

    /// A cylinder about `z` with `segments` sides, from `-half_length` to `+half_length`.
    pub fn cylinder(radius: f64, half_length: f64, segments: usize) -> TriMesh {
        let polygon: Vec<[f64; 2]> = (0..segments)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / segments as f64;
                [radius * a.cos(), radius * a.sin()]
            })
            .collect();
        TriMesh::prism(&polygon, -half_length, half_length)
    }

    /// A UV sphere.
    pub fn sphere(radius: f64, rings: usize, segments: usize) -> TriMesh {
        TriMesh::capsule(radius, 0.0, rings, segments)
    }

    /// A capsule about `z`: a cylinder of `half_length` capped by hemispheres of `radius`.
    pub fn capsule(radius: f64, half_length: f64, rings: usize, segments: usize) -> TriMesh {
        let rings = rings.max(2) | 1; // odd ring count keeps the equator split symmetric
        let mut positions = Vec::new();
        for r in 0..=rings {
            let phi = std::f64::consts::PI * r as f64 / rings as f64; // 0 at +z pole
            let z_off = if r <= rings / 2 { half_length } else { -half_length };
            for s in 0..segments {
                let theta = std::f64::consts::TAU * s as f64 / segments as f64;
                positions.push([
                    (radius * phi.sin() * theta.cos()) as f32,
                    (radius * phi.sin() * theta.sin()) as f32,
                    (radius * phi.cos() + z_off) as f32,
                ]);
            }
        }
        let mut triangles = Vec::new();
        let seg = segments as u32;
        for r in 0..rings as u32 {
            for s in 0..seg {
                let a = r * seg + s;
                let b = r * seg + (s + 1) % seg;
                let c = (r + 1) * seg + s;
                let d = (r + 1) * seg + (s + 1) % seg;
                triangles.push([a, c, d]);
                triangles.push([a, d, b]);
            }
        }
        TriMesh { positions, triangles }.without_degenerate_triangles()
    }

    /// Drops triangles with a repeated vertex position (sphere poles).
    pub fn without_degenerate_triangles(mut self) -> TriMesh {
        let pos = &self.positions;
        self.triangles.retain(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            a != b && b != c && a != c
        });
        self
    }
}

/// Ear-clipping triangulation of a simple counter-clockwise polygon; indices into `polygon`.
pub fn triangulate_polygon(polygon: &[[f64; 2]]) -> Vec<[u32; 3]> {
    let mut idx: Vec<usize> = (0..polygon.len()).collect();
    let mut out = Vec::with_capacity(polygon.len().saturating_sub(2));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut guard = 0;
    while idx.len() > 3 && guard < 10_000 {
        guard += 1;
        let n = idx.len();
        let mut clipped = false;
        for i in 0..n {
            let (ia, ib, ic) = (idx[(i + n - 1) % n], idx[i], idx[(i + 1) % n]);
            let (a, b, c) = (polygon[ia], polygon[ib], polygon[ic]);
            if cross(a, b, c) <= 1e-15 {
                continue; // reflex or degenerate corner
            }
            let inside = idx.iter().any(|&j| {
                if j == ia || j == ib || j == ic {
                    return false;
                }
                let p = polygon[j];
                cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
            });
            if !inside {
                out.push([ia as u32, ib as u32, ic as u32]);
                idx.remove(i);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    if idx.len() == 3 {
        out.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuboid_volume_and_closure() {
        let m = TriMesh::cuboid([0.5, 1.0, 1.5]);
        assert!((m.volume() - 6.0).abs() < 1e-6);
        m.check().expect("well formed");
    }

    #[test]
    fn concave_prism_volume() {
        // An L shape of area 3 extruded by 2.
        let l = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
        let m = TriMesh::prism(&l, 0.0, 2.0);
        assert_eq!(m.triangles.len(), 2 * 4 + 2 * 6);
        assert!((m.volume() - 6.0).abs() < 1e-6, "{}", m.volume());
    }

    #[test]
    fn sphere_and_capsule_volumes_converge() {
        let s = TriMesh::sphere(1.0, 33, 64);
        let exact = 4.0 / 3.0 * std::f64::consts::PI;
        assert!((s.volume() - exact).abs() / exact < 0.01, "{}", s.volume());
        let c = TriMesh::capsule(0.5, 1.0, 33, 64);
        let exact = std::f64::consts::PI * 0.25 * 2.0 + 4.0 / 3.0 * std::f64::consts::PI * 0.125;
        assert!((c.volume() - exact).abs() / exact < 0.01, "{} vs {exact}", c.volume());
    }

    #[test]
    fn negative_scale_keeps_outward_winding() {
        let m = TriMesh::cuboid([1.0; 3]).scaled([-1.0, 1.0, 1.0]);
        assert!(m.volume() > 0.0);
    }
}
