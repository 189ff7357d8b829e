//! Merging coplanar triangles: a flat face tessellated into many triangles (the fan of a
//! prism's cap, the strips of its walls) becomes the fewest triangles of its outline.
//!
//! Generated meshes often subdivide flat faces (the part catalog resamples every contour at
//! 2 mm so that domes can follow it). The rasterizer pays per triangle and per covered row,
//! so re-triangulating flat regions makes views of faceted parts several times cheaper
//! without changing the surface.
//!
//! A region is a set of edge-connected triangles in one plane whose boundary is a single
//! simple loop; anything else (holes, non-manifold edges) is left as it was. Loop vertices in
//! the middle of a straight edge are dropped only where exactly two regions meet and the
//! mesh is closed around them, so that no vertex of a neighbouring region is left in the
//! middle of an edge (a T-junction, which can crack by a pixel).

use std::collections::BTreeMap;

use ct_types::TriMesh;
use ct_types::mesh::triangulate_polygon;

type D3 = [f64; 3];

fn sub(a: D3, b: D3) -> D3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: D3, b: D3) -> D3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: D3, b: D3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: D3) -> f64 {
    dot(a, a).sqrt()
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        parent[i as usize] = parent[parent[i as usize] as usize];
        i = parent[i as usize];
    }
    i
}

/// The mesh welded by exact position, without degenerate triangles, with every flat region
/// re-triangulated from its outline.
pub(crate) fn merge_coplanar(mesh: &TriMesh) -> TriMesh {
    // Weld by exact position.
    let mut index: BTreeMap<[u32; 3], u32> = BTreeMap::new();
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let remap: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            *index.entry(p.map(f32::to_bits)).or_insert_with(|| {
                positions.push(*p);
                positions.len() as u32 - 1
            })
        })
        .collect();
    let point = |i: u32| positions[i as usize].map(f64::from);
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(mesh.triangles.len());
    let mut planes: Vec<(D3, f64, f64)> = Vec::with_capacity(mesh.triangles.len());
    for t in &mesh.triangles {
        let t = t.map(|i| remap[i as usize]);
        let c = cross(sub(point(t[1]), point(t[0])), sub(point(t[2]), point(t[0])));
        let area2 = norm(c);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || area2 <= 1e-20 {
            continue;
        }
        let n = c.map(|v| v / area2);
        planes.push((n, dot(n, point(t[0])), area2 / 2.0));
        tris.push(t);
    }
    // Undirected edges with the faces that use them.
    let mut edges: Vec<((u32, u32), u32)> = Vec::with_capacity(3 * tris.len());
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.push(((a.min(b), a.max(b)), f as u32));
        }
    }
    edges.sort_unstable();
    let mut parent: Vec<u32> = (0..tris.len() as u32).collect();
    let mut border_vertex = vec![false; positions.len()];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && edges[j].0 == edges[i].0 {
            j += 1;
        }
        let (a, b) = edges[i].0;
        if j - i == 2 {
            let (f, g) = (edges[i].1 as usize, edges[i + 1].1 as usize);
            let ((nf, df, _), (ng, dg, _)) = (planes[f], planes[g]);
            if dot(nf, ng) > 1.0 - 1e-9 && (df - dg).abs() < 1e-6 {
                let (rf, rg) = (find(&mut parent, f as u32), find(&mut parent, g as u32));
                parent[rf.max(rg) as usize] = rf.min(rg);
            }
        } else {
            // An open or non-manifold edge: its vertices stay.
            border_vertex[a as usize] = true;
            border_vertex[b as usize] = true;
        }
        i = j;
    }
    let region: Vec<u32> = (0..tris.len() as u32).map(|f| find(&mut parent, f)).collect();
    // Regions around each vertex (a vertex in exactly two may leave an outline).
    let mut regions_at: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            if !regions_at[v as usize].contains(&region[f]) {
                regions_at[v as usize].push(region[f]);
            }
        }
    }
    let edge_faces = |a: u32, b: u32| -> &[((u32, u32), u32)] {
        let key = (a.min(b), a.max(b));
        let lo = edges.partition_point(|e| e.0 < key);
        let hi = edges.partition_point(|e| e.0 <= key);
        &edges[lo..hi]
    };
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); tris.len()];
    for (f, &r) in region.iter().enumerate() {
        faces_of[r as usize].push(f as u32);
    }
    let mut out = Vec::with_capacity(tris.len());
    for (r, faces) in faces_of.iter().enumerate() {
        if faces.is_empty() {
            continue;
        }
        let original = || faces.iter().map(|&f| tris[f as usize]);
        if faces.len() == 1 {
            out.extend(original());
            continue;
        }
        match outline(faces, &tris, &region, r as u32, &edge_faces)
            .map(|lp| lp.into_iter().filter(|&v| regions_at[v as usize].len() != 2 || border_vertex[v as usize] || !collinear_in(v, faces, &tris, &point)).collect::<Vec<u32>>())
            .and_then(|lp| triangulate_loop(&lp, planes[faces[0] as usize].0, faces.iter().map(|&f| planes[f as usize].2).sum(), &point))
        {
            Some(new) => out.extend(new),
            None => out.extend(original()),
        }
    }
    TriMesh { positions, triangles: out }
}

/// The boundary loop of a region (vertex ids in order, counter-clockwise about its normal),
/// or `None` if its boundary is not one simple loop.
fn outline<'e>(faces: &[u32], tris: &[[u32; 3]], region: &[u32], r: u32, edge_faces: &dyn Fn(u32, u32) -> &'e [((u32, u32), u32)]) -> Option<Vec<u32>> {
    let mut next: BTreeMap<u32, u32> = BTreeMap::new();
    for &f in faces {
        let t = tris[f as usize];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let inner = edge_faces(a, b).iter().filter(|e| region[e.1 as usize] == r).count();
            if inner == 1 && next.insert(a, b).is_some() {
                return None;
            }
        }
    }
    let &start = next.keys().next()?;
    let mut lp = vec![start];
    let mut v = start;
    loop {
        v = *next.get(&v)?;
        if v == start {
            break;
        }
        if lp.len() > next.len() {
            return None;
        }
        lp.push(v);
    }
    (lp.len() == next.len()).then_some(lp)
}

/// Whether `v` lies on a straight stretch of its region's outline: every edge of the region's
/// faces at `v` that is on the outline points along one line.
fn collinear_in(v: u32, faces: &[u32], tris: &[[u32; 3]], point: &dyn Fn(u32) -> D3) -> bool {
    // The outline neighbours of v are the other ends of its region edges used once.
    let mut count: BTreeMap<u32, u32> = BTreeMap::new();
    for &f in faces {
        let t = tris[f as usize];
        if let Some(k) = t.iter().position(|&x| x == v) {
            for w in [t[(k + 1) % 3], t[(k + 2) % 3]] {
                *count.entry(w).or_insert(0) += 1;
            }
        }
    }
    let ends: Vec<u32> = count.iter().filter(|(_, c)| **c == 1).map(|(w, _)| *w).collect();
    let [a, b] = ends[..] else { return false };
    let (pa, pv, pb) = (point(a), point(v), point(b));
    let (u, w) = (sub(pv, pa), sub(pb, pv));
    let c = norm(cross(u, w));
    c <= 1e-5 * norm(u) * norm(w) && dot(u, w) > 0.0
}

/// Triangles of a planar loop with normal `n`, if ear clipping covers exactly `area`.
fn triangulate_loop(lp: &[u32], n: D3, area: f64, point: &dyn Fn(u32) -> D3) -> Option<Vec<[u32; 3]>> {
    if lp.len() < 3 {
        return None;
    }
    // An orthonormal basis (u, w) of the plane with u × w = n.
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let u = cross(helper, n);
    let u = u.map(|c| c / norm(u));
    let w = cross(n, u);
    let o = point(lp[0]);
    let poly: Vec<[f64; 2]> = lp.iter().map(|&v| sub(point(v), o)).map(|d| [dot(d, u), dot(d, w)]).collect();
    let tri = triangulate_polygon(&poly);
    if tri.len() != lp.len() - 2 {
        return None;
    }
    let mut covered = 0.0;
    for t in &tri {
        let [a, b, c] = t.map(|i| poly[i as usize]);
        let a2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if a2 <= 0.0 {
            return None;
        }
        covered += a2 / 2.0;
    }
    ((covered - area).abs() <= 1e-6 * area.max(1e-12)).then(|| tri.iter().map(|t| t.map(|i| lp[i as usize])).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::PartKind;

    #[test]
    fn flat_parts_shrink_to_their_outlines_with_the_same_volume() {
        for kind in [PartKind::SquarePrism, PartKind::TrianglePrism, PartKind::CrossPrism, PartKind::StarPrism, PartKind::Cube] {
            let m = kind.model().mesh;
            let s = merge_coplanar(&m);
            assert!((s.volume() - m.volume()).abs() < 1e-9, "{kind}: {} vs {}", s.volume(), m.volume());
            let sides = match kind {
                PartKind::SquarePrism | PartKind::Cube => 4,
                PartKind::TrianglePrism => 3,
                PartKind::CrossPrism => 12,
                _ => 10,
            };
            // Two caps of (sides − 2) triangles and two per side wall.
            assert_eq!(s.triangles.len(), 2 * (sides - 2) + 2 * sides, "{kind}: {} triangles (from {})", s.triangles.len(), m.triangles.len());
            s.check().expect("well formed");
        }
    }

    #[test]
    fn curved_surfaces_are_left_alone() {
        let m = TriMesh::sphere(0.1, 17, 32);
        assert_eq!(merge_coplanar(&m).triangles.len(), m.triangles.len());
        let dome = PartKind::RoundedStar.model().mesh;
        let s = merge_coplanar(&dome);
        assert!((s.volume() - dome.volume()).abs() < 1e-9);
        assert!(s.triangles.len() < dome.triangles.len(), "the flat bottom and walls still merge");
    }
}
