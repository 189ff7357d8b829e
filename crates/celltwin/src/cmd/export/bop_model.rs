//! The object models of a BOP export: each catalog part's visual mesh (the one the renderer
//! draws) as an ASCII PLY in millimetres with angle-weighted vertex normals, its origin moved
//! to the centre of its bounding box as the BOP format asks, and `models_info.json`.

use std::fmt::Write as _;

use ct_types::{Iso3, PartKind, TriMesh};

/// One object of the dataset.
#[derive(Clone, Debug)]
pub struct BopModel {
    /// Which part.
    pub kind: PartKind,
    /// BOP object id: the part's place in the catalog (`PartKind::ALL`) plus one, the same in
    /// every cell's export.
    pub obj_id: u32,
    /// The model frame in the part's body frame: a translation to its bounding box's centre.
    pub body_from_model: Iso3,
    /// Vertices in the model frame, millimetres.
    pub vertices_mm: Vec<[f64; 3]>,
    /// Triangles (counter-clockwise seen from outside).
    pub triangles: Vec<[u32; 3]>,
    /// Its symmetries for the BOP toolkit's pose errors: `p ↦ R p + t` (R row-major, t in
    /// mm, model frame) mapping it onto itself, the identity left out.
    pub symmetries: Vec<([f64; 9], [f64; 3])>,
    /// Whether it is a solid of revolution about `z` (`symmetries_continuous`).
    pub continuous_z: bool,
}

/// The BOP object id of `kind`.
pub fn obj_id(kind: PartKind) -> u32 {
    PartKind::ALL.iter().position(|k| *k == kind).map_or(0, |i| i as u32 + 1)
}

impl BopModel {
    /// The model of `kind` from its catalog mesh.
    pub fn of(kind: PartKind) -> Self {
        let mesh: TriMesh = kind.model().mesh;
        let b = mesh.aabb();
        let c = [(b.min[0] + b.max[0]) / 2.0, (b.min[1] + b.max[1]) / 2.0, (b.min[2] + b.max[2]) / 2.0];
        let vertices_mm = mesh.positions.iter().map(|p| [0, 1, 2].map(|i| (f64::from(p[i]) - c[i]) * 1000.0)).collect();
        // Discrete symmetries of the polyhedra (the bin parts: the cell's own symmetry groups,
        // rotations about the surface's area-weighted centroid), a continuous one for the
        // cylinder; the KR16 workpieces' curved tops and the other conveyor objects are left
        // without.
        let continuous_z = kind == PartKind::Cylinder;
        let symmetries = if kind.family() == ct_types::PartFamily::BinPart {
            // The centre the rotations are about, in the model frame (mm).
            let (mut sum, mut area) = ([0.0f64; 3], 0.0f64);
            for t in &mesh.triangles {
                let p = t.map(|i| mesh.positions[i as usize].map(f64::from));
                let (u, v) = ([0, 1, 2].map(|k| p[1][k] - p[0][k]), [0, 1, 2].map(|k| p[2][k] - p[0][k]));
                let a = 0.5 * ((u[1] * v[2] - u[2] * v[1]).powi(2) + (u[2] * v[0] - u[0] * v[2]).powi(2) + (u[0] * v[1] - u[1] * v[0]).powi(2)).sqrt();
                for k in 0..3 {
                    sum[k] += a * (p[0][k] + p[1][k] + p[2][k]) / 3.0;
                }
                area += a;
            }
            let centre = [0, 1, 2].map(|k| (sum[k] / area.max(1e-300) - c[k]) * 1000.0);
            ct_episode::binpick::faces::symmetry_rotations(kind)
                .iter()
                .skip(1)
                .map(|q| {
                    let m = q.to_rotation_matrix();
                    let mut r = [0.0; 9];
                    for (k, v) in r.iter_mut().enumerate() {
                        *v = m[(k / 3, k % 3)];
                    }
                    // p ↦ R (p − centre) + centre.
                    let t = [0, 1, 2].map(|i| centre[i] - (0..3).map(|j| r[3 * i + j] * centre[j]).sum::<f64>());
                    (r, t)
                })
                .collect()
        } else {
            Vec::new()
        };
        Self { kind, obj_id: obj_id(kind), body_from_model: Iso3::translation(c[0], c[1], c[2]), vertices_mm, triangles: mesh.triangles, symmetries, continuous_z }
    }

    /// Largest distance between two vertices, millimetres.
    pub fn diameter_mm(&self) -> f64 {
        let v = &self.vertices_mm;
        let mut d2 = 0.0f64;
        for (i, a) in v.iter().enumerate() {
            for b in &v[i + 1..] {
                d2 = d2.max((0..3).map(|k| (a[k] - b[k]).powi(2)).sum());
            }
        }
        d2.sqrt()
    }

    /// Angle-weighted vertex normals (unit; zero for a vertex of no triangle).
    fn normals(&self) -> Vec<[f64; 3]> {
        let v = &self.vertices_mm;
        let mut n = vec![[0.0f64; 3]; v.len()];
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let cross = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let unit = |a: [f64; 3]| {
            let l = dot(a, a).sqrt();
            if l > 0.0 { a.map(|x| x / l) } else { [0.0; 3] }
        };
        for t in &self.triangles {
            let p = t.map(|i| v[i as usize]);
            let face = unit(cross(sub(p[1], p[0]), sub(p[2], p[0])));
            for k in 0..3 {
                let (a, b) = (unit(sub(p[(k + 1) % 3], p[k])), unit(sub(p[(k + 2) % 3], p[k])));
                let angle = dot(a, b).clamp(-1.0, 1.0).acos();
                for (acc, f) in n[t[k] as usize].iter_mut().zip(face) {
                    *acc += angle * f;
                }
            }
        }
        n.into_iter().map(unit).collect()
    }

    /// The ASCII PLY file.
    pub fn ply(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "ply\nformat ascii 1.0\ncomment celltwin part {}: millimetres, origin at the centre of its bounding box\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            self.kind.name(),
            self.vertices_mm.len(),
            self.triangles.len()
        );
        for (p, n) in self.vertices_mm.iter().zip(self.normals()) {
            let _ = writeln!(s, "{:.4} {:.4} {:.4} {:.5} {:.5} {:.5}", p[0], p[1], p[2], n[0], n[1], n[2]);
        }
        for t in &self.triangles {
            let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
        }
        s
    }

    /// Its `models_info.json` entry: diameter and 3D bounding box, millimetres.
    pub fn info(&self) -> serde_json::Value {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &self.vertices_mm {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let r = |x: f64| (x * 1e4).round() / 1e4;
        let mut info = serde_json::json!({
            "diameter": r(self.diameter_mm()),
            "min_x": r(lo[0]), "min_y": r(lo[1]), "min_z": r(lo[2]),
            "size_x": r(hi[0] - lo[0]), "size_y": r(hi[1] - lo[1]), "size_z": r(hi[2] - lo[2]),
        });
        if !self.symmetries.is_empty() {
            // BOP: 4×4 row-major, translation in mm.
            let m: Vec<Vec<f64>> = self.symmetries.iter().map(|(s, t)| vec![s[0], s[1], s[2], t[0], s[3], s[4], s[5], t[1], s[6], s[7], s[8], t[2], 0.0, 0.0, 0.0, 1.0].into_iter().map(|v| (v * 1e9).round() / 1e9 + 0.0).collect()).collect();
            info["symmetries_discrete"] = serde_json::json!(m);
        }
        if self.continuous_z {
            info["symmetries_continuous"] = serde_json::json!([{"axis": [0, 0, 1], "offset": [0, 0, 0]}]);
        }
        info
    }
}

/// A JSON object keyed by integer ids in numeric order (`"0"`, `"1"`, … `"10"`), one entry
/// per line, as the BOP files are: a map would order the keys as text.
pub fn json_by_id(entries: &[(u64, serde_json::Value)]) -> String {
    let mut s = String::from("{\n");
    for (i, (id, v)) in entries.iter().enumerate() {
        let _ = writeln!(s, "  \"{id}\": {}{}", serde_json::to_string(v).unwrap_or_else(|_| "null".into()), if i + 1 < entries.len() { "," } else { "" });
    }
    s.push_str("}\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn models_are_centred_millimetres_with_outward_normals() {
        for kind in [PartKind::Cube, PartKind::Cylinder, PartKind::PyramidalSquare] {
            let m = BopModel::of(kind);
            assert_eq!(PartKind::ALL[m.obj_id as usize - 1], kind);
            let info = m.info();
            for (min, size) in [("min_x", "size_x"), ("min_y", "size_y"), ("min_z", "size_z")] {
                let (lo, sz) = (info[min].as_f64().expect("min"), info[size].as_f64().expect("size"));
                assert!((lo + sz / 2.0).abs() < 1e-3, "{kind}: {min} {lo} size {sz}: not centred");
                assert!(sz > 5.0 && sz < 300.0, "{kind}: {size} {sz} is not millimetres");
            }
            let d = info["diameter"].as_f64().expect("diameter");
            let sizes: f64 = ["size_x", "size_y", "size_z"].iter().map(|k| info[*k].as_f64().expect("size").powi(2)).sum::<f64>().sqrt();
            assert!(d <= sizes + 1e-3 && d >= sizes / 3f64.sqrt(), "{kind}: diameter {d}, box diagonal {sizes}");
            // Normals point away from the centre for these convex-ish solids, on average.
            let outward = m.vertices_mm.iter().zip(m.normals()).map(|(p, n)| p[0] * n[0] + p[1] * n[1] + p[2] * n[2]).filter(|d| *d > 0.0).count();
            assert!(outward * 10 >= m.vertices_mm.len() * 9, "{kind}: {outward} of {} normals outward", m.vertices_mm.len());
            let ply = m.ply();
            assert!(ply.starts_with("ply\nformat ascii 1.0\n"));
            assert_eq!(ply.lines().count(), 13 + m.vertices_mm.len() + m.triangles.len(), "13 header lines, one per vertex and face");
        }
    }

    #[test]
    fn symmetries_map_each_model_onto_itself() {
        for (kind, n) in [(PartKind::Cube, 23), (PartKind::SquarePrism, 7), (PartKind::TrianglePrism, 5), (PartKind::StarPrism, 9), (PartKind::Cylinder, 0), (PartKind::RoundedSquare, 0)] {
            let m = BopModel::of(kind);
            assert_eq!(m.symmetries.len(), n, "{kind}");
            assert_eq!(m.continuous_z, kind == PartKind::Cylinder);
            // Each vertex mapped lands on the model's surface (not necessarily on a vertex:
            // the tessellation need not share the symmetry).
            for (s, t) in &m.symmetries {
                for p in &m.vertices_mm {
                    let q = [0, 1, 2].map(|i| s[3 * i] * p[0] + s[3 * i + 1] * p[1] + s[3 * i + 2] * p[2] + t[i]);
                    let near = m.triangles.iter().map(|tr| point_triangle_distance(q, tr.map(|i| m.vertices_mm[i as usize]))).fold(f64::INFINITY, f64::min);
                    assert!(near < 1e-2, "{kind}: a symmetry moves a vertex {near} mm off the model's surface");
                }
            }
            let info = m.info();
            assert_eq!(info["symmetries_discrete"].as_array().map_or(0, Vec::len), n);
        }
    }

    #[test]
    fn ids_are_in_numeric_order() {
        let s = json_by_id(&[(2, serde_json::json!(1)), (10, serde_json::json!([1, 2]))]);
        assert_eq!(s, "{\n  \"2\": 1,\n  \"10\": [1,2]\n}\n");
        let v: serde_json::Value = serde_json::from_str(&s).expect("json");
        assert_eq!(v["10"][1], 2);
    }

    /// Distance from `p` to the triangle `t` (closest point by region, as in Ericson's
    /// "Real-Time Collision Detection", 5.1.5).
    fn point_triangle_distance(p: [f64; 3], t: [[f64; 3]; 3]) -> f64 {
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let at = |a: [f64; 3], u: [f64; 3], s: f64, v: [f64; 3], w: f64| [0, 1, 2].map(|k| a[k] + s * u[k] + w * v[k]);
        let [a, b, c] = t;
        let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
        let (d1, d2) = (dot(ab, ap), dot(ac, ap));
        let closest = if d1 <= 0.0 && d2 <= 0.0 {
            a
        } else {
            let bp = sub(p, b);
            let (d3, d4) = (dot(ab, bp), dot(ac, bp));
            let cp = sub(p, c);
            let (d5, d6) = (dot(ab, cp), dot(ac, cp));
            let (vc, vb, va) = (d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4);
            if d3 >= 0.0 && d4 <= d3 {
                b
            } else if d6 >= 0.0 && d5 <= d6 {
                c
            } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
                at(a, ab, d1 / (d1 - d3), ac, 0.0)
            } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
                at(a, ab, 0.0, ac, d2 / (d2 - d6))
            } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
                let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
                at(b, sub(c, b), w, ac, 0.0)
            } else {
                let denom = 1.0 / (va + vb + vc);
                at(a, ab, vb * denom, ac, vc * denom)
            }
        };
        dot(sub(p, closest), sub(p, closest)).sqrt()
    }
}
