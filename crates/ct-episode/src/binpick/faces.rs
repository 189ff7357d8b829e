//! The planar faces of a bin part's model, and the poses that lay a part on a table with a
//! chosen face up: what the bin cell's model database and pose eigenspaces are trained on
//! ("views of every face of every part lying flat on a dark table", bin-picking paper §8).
//!
//! Faces with the same shape (the top and bottom of a prism, the four sides of a square
//! prism) are one face of the database; they are told apart by area and by the lengths of
//! their edges.

use ct_types::{Iso3, PartKind, Point3, UnitQuat, Vec3, na};

/// One planar face of a part's model, in the part's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// Name: `top` for the largest faces (a prism's top and bottom, a cube's faces), `side`
    /// for the others, with a number when a part has several side shapes.
    pub name: String,
    /// Outward unit normal, part frame.
    pub normal: Vec3,
    /// Centroid of the face, part frame.
    pub centroid: Point3,
    /// Area, square metres.
    pub area_m2: f64,
    /// How many faces of the part have this shape.
    pub multiplicity: usize,
    /// The outward unit normals of all of them (part frame), [`Self::normal`] first.
    pub normals: Vec<Vec3>,
}

/// A face found among the triangles: normal, plane offset, area, area-weighted centroid, and
/// the squared lengths of its boundary edges (its shape signature).
struct Patch {
    normal: Vec3,
    offset: f64,
    area: f64,
    centroid: Vec3,
    triangles: Vec<[u32; 3]>,
}

/// Every planar patch of `kind`'s model (coplanar triangles merged).
fn patches_of(mesh: &ct_types::TriMesh) -> Vec<Patch> {
    let mut patches: Vec<Patch> = Vec::new();
    for t in &mesh.triangles {
        let [a, b, c] = [mesh.point(t[0]).coords, mesh.point(t[1]).coords, mesh.point(t[2]).coords];
        let cross = (b - a).cross(&(c - a));
        let area = cross.norm() / 2.0;
        if area < 1e-12 {
            continue;
        }
        let n = cross / (2.0 * area);
        let offset = n.dot(&a);
        let centroid = (a + b + c) / 3.0;
        match patches.iter_mut().find(|p| p.normal.dot(&n) > 1.0 - 1e-6 && (p.offset - offset).abs() < 1e-6) {
            Some(p) => {
                p.centroid = (p.centroid * p.area + centroid * area) / (p.area + area);
                p.area += area;
                p.triangles.push(*t);
            }
            None => patches.push(Patch { normal: n, offset, area, centroid, triangles: vec![*t] }),
        }
    }
    patches
}

/// The distinct planar faces of `kind` larger than `min_area_m2`, largest first.
pub fn distinct_faces(kind: PartKind, min_area_m2: f64) -> Vec<Face> {
    let model = kind.model();
    let mesh = &model.mesh;
    let mut patches = patches_of(mesh);
    patches.retain(|p| p.area >= min_area_m2);
    // Group patches of the same shape: the same area and the same sorted boundary edge lengths.
    let signature = |p: &Patch| -> Vec<i64> {
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for t in &p.triangles {
            for k in 0..3 {
                let (i, j) = (t[k], t[(k + 1) % 3]);
                edges.push((i.min(j), i.max(j)));
            }
        }
        edges.sort_unstable();
        // Boundary edges appear once; interior edges twice (shared by two triangles). Points
        // are compared by position, since meshes may repeat vertices per face.
        let key = |i: u32| {
            let q = mesh.point(i);
            [(q.x * 1e6).round() as i64, (q.y * 1e6).round() as i64, (q.z * 1e6).round() as i64]
        };
        let mut keyed: Vec<([i64; 3], [i64; 3])> = edges.iter().map(|&(i, j)| {
            let (a, b) = (key(i), key(j));
            if a <= b { (a, b) } else { (b, a) }
        }).collect();
        keyed.sort_unstable();
        let mut lengths: Vec<i64> = Vec::new();
        let mut k = 0;
        while k < keyed.len() {
            let mut m = k + 1;
            while m < keyed.len() && keyed[m] == keyed[k] {
                m += 1;
            }
            if m - k == 1 {
                let (a, b) = keyed[k];
                let d = ((a[0] - b[0]).pow(2) + (a[1] - b[1]).pow(2) + (a[2] - b[2]).pow(2)) as f64;
                lengths.push((d.sqrt() / 100.0).round() as i64); // 0.1 mm
            }
            k = m;
        }
        lengths.sort_unstable();
        let mut sig = vec![(p.area * 1e8).round() as i64]; // 0.01 mm²
        sig.extend(lengths);
        sig
    };
    let mut groups: Vec<(Vec<i64>, Vec<usize>)> = Vec::new();
    for (i, p) in patches.iter().enumerate() {
        let s = signature(p);
        match groups.iter_mut().find(|g| g.0 == s) {
            Some(g) => g.1.push(i),
            None => groups.push((s, vec![i])),
        }
    }
    groups.sort_by(|a, b| patches[b.1[0]].area.total_cmp(&patches[a.1[0]].area).then(a.0.cmp(&b.0)));
    let largest = groups.first().map(|g| patches[g.1[0]].area).unwrap_or(0.0);
    let mut sides = 0;
    groups
        .iter()
        .map(|(_, members)| {
            let p = &patches[members[0]];
            let name = if (p.area - largest).abs() < 1e-9 {
                "top".to_string()
            } else {
                sides += 1;
                format!("side{sides}")
            };
            let normals = members.iter().map(|&m| patches[m].normal).collect();
            Face { name, normal: p.normal, centroid: Point3::from(p.centroid), area_m2: p.area, multiplicity: members.len(), normals }
        })
        .collect()
}

/// The pose that lays `kind` on a table top at `world_from_top` with `face` up, turned by
/// `yaw` about the table's normal, centred at `xy` (table-top frame), resting on the table.
pub fn face_up_pose(kind: PartKind, face: &Face, world_from_top: &Iso3, xy: [f64; 2], yaw: f64) -> Iso3 {
    // Rotate the face's outward normal onto +z.
    let tilt = UnitQuat::rotation_between(&face.normal, &Vec3::z()).unwrap_or_else(|| UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI));
    let turn = UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw);
    let rotation = turn * tilt;
    // Lowest point of the rotated model on the table, the face's centroid over `xy`.
    let mesh = &kind.model().mesh;
    let lowest = mesh.positions.iter().map(|p| (rotation * Vec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).z).fold(f64::INFINITY, f64::min);
    let c = rotation * face.centroid.coords;
    let top_from_part = Iso3::from_parts(na::Translation3::new(xy[0] - c.x, xy[1] - c.y, -lowest + 0.0005), rotation);
    world_from_top * top_from_part
}

/// The rotations that map `kind`'s model onto itself (about the centroid of its vertices),
/// the identity first: its proper symmetry group (24 for a cube, 2n for a prism on a regular
/// n-gon or n-pointed section). A pose estimate is right up to one of them; scoring compares
/// an estimate with the truth through the nearest.
pub fn symmetry_rotations(kind: PartKind) -> Vec<UnitQuat> {
    // A rotation is a symmetry when it maps every planar patch (its normal, its area-weighted
    // centroid about the part's centre, its area) onto a patch: independent of how the faces
    // are triangulated.
    let mesh = kind.model().mesh;
    let patches = patches_of(&mesh);
    let total: f64 = patches.iter().map(|p| p.area).sum();
    if patches.is_empty() || total <= 0.0 {
        return vec![UnitQuat::identity()];
    }
    let centre = patches.iter().map(|p| p.centroid * p.area).sum::<Vec3>() / total;
    let normals: Vec<Vec3> = patches.iter().map(|p| p.normal).collect();
    let largest = patches.iter().enumerate().max_by(|a, b| a.1.area.total_cmp(&b.1.area)).map_or(0, |x| x.0);
    let n1 = normals[largest];
    let Some(&n2) = normals.iter().find(|n| n1.dot(n).abs() < 0.99) else { return vec![UnitQuat::identity()] };
    let frame = |a: &Vec3, b: &Vec3| {
        let y = (b - a * a.dot(b)).normalize();
        na::Matrix3::from_columns(&[*a, y, a.cross(&y)])
    };
    let from = frame(&n1, &n2).transpose();
    let cos = n1.dot(&n2);
    let maps = |r: &na::Matrix3<f64>| {
        patches.iter().all(|p| {
            let n = r * p.normal;
            let c = r * (p.centroid - centre);
            patches.iter().any(|q| q.normal.dot(&n) > 1.0 - 1e-6 && (q.centroid - centre - c).norm() < 1e-5 && (q.area - p.area).abs() < 1e-4 * total)
        })
    };
    let mut out = vec![UnitQuat::identity()];
    for m1 in &normals {
        for m2 in &normals {
            if (m1.dot(m2) - cos).abs() > 1e-6 {
                continue;
            }
            let r = frame(m1, m2) * from;
            // Closed form: the iterative `from_matrix` stalls on half turns from the identity.
            let q = UnitQuat::from_rotation_matrix(&na::Rotation3::from_matrix_unchecked(r));
            if !out.iter().any(|o| o.angle_to(&q) < 1e-6) && maps(&r) {
                out.push(q);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prisms_have_one_top_shape_and_their_side_shapes() {
        let square = distinct_faces(PartKind::SquarePrism, 1e-5);
        assert_eq!(square.len(), 2, "{square:?}");
        assert_eq!((square[0].name.as_str(), square[0].multiplicity), ("top", 2));
        assert!((square[0].area_m2 - 0.05 * 0.05).abs() < 1e-6, "{}", square[0].area_m2);
        assert_eq!(square[1].multiplicity, 4);
        assert!((square[1].area_m2 - 0.05 * 0.02).abs() < 1e-6);
        let cube = distinct_faces(PartKind::Cube, 1e-5);
        assert_eq!(cube.len(), 1);
        assert_eq!(cube[0].multiplicity, 6);
        // The cross has end faces (1.6 × 2 cm) and inner sides (1.7 × 2 cm) besides its tops.
        let cross = distinct_faces(PartKind::CrossPrism, 1e-5);
        assert_eq!(cross[0].name, "top");
        assert!(cross.len() >= 3, "{cross:?}");
    }

    #[test]
    fn a_face_up_pose_puts_the_face_on_top_and_the_part_on_the_table() {
        let table = Iso3::translation(1.0, 0.0, 0.4);
        for kind in [PartKind::SquarePrism, PartKind::TrianglePrism, PartKind::CrossPrism, PartKind::StarPrism, PartKind::Cube] {
            for face in distinct_faces(kind, 1e-5) {
                let pose = face_up_pose(kind, &face, &table, [0.05, -0.02], 0.7);
                let n = pose.rotation * face.normal;
                assert!((n - Vec3::z()).norm() < 1e-9, "{kind} {}: normal {n:?}", face.name);
                let mesh = kind.model().mesh;
                let low = mesh.positions.iter().map(|p| (pose * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).z).fold(f64::INFINITY, f64::min);
                assert!((low - 0.4005).abs() < 1e-6, "{kind} {}: lowest point {low}", face.name);
                let c = pose * face.centroid;
                assert!((c.x - 1.05).abs() < 1e-9 && (c.y + 0.02).abs() < 1e-9, "{c:?}");
            }
        }
    }

    #[test]
    fn symmetry_groups_have_their_orders() {
        for (kind, order) in [(PartKind::Cube, 24), (PartKind::SquarePrism, 8), (PartKind::TrianglePrism, 6), (PartKind::CrossPrism, 8), (PartKind::StarPrism, 10)] {
            let g = symmetry_rotations(kind);
            assert_eq!(g.len(), order, "{kind}");
            assert!(g[0].angle() < 1e-12);
            // A group: closed under composition, each element once.
            for a in &g {
                assert!(a.angle() < 1e-9 || a.angle() > 1e-3, "{kind}: a near-identity element {a:?}");
                for b in &g {
                    assert!(g.iter().any(|c| c.angle_to(&(a * b)) < 1e-5), "{kind}: not closed");
                }
            }
        }
    }
}
