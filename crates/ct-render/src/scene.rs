//! The scene as the rasterizer sees it: every visual of every body tessellated once into
//! triangles with per-corner normals, cached by the `Arc` the snapshot shares between frames.
//!
//! Flat regions are re-triangulated from their outlines first (see `simplify`). Normals are
//! then generated with a crease angle ([`CREASE_ANGLE_DEG`]): corners whose adjacent
//! faces meet at a smaller angle share an averaged normal (domes, cylinders look smooth),
//! sharper edges keep their face normals (prisms and boxes stay faceted). Vertices are welded
//! by position first, so meshes stored as unshared triangles (STL) smooth the same way.

use std::collections::BTreeMap;
use std::sync::{Arc, Weak};

use ct_types::{Iso3, Material, SceneSnapshot, TriMesh, Visual};

use crate::error::{RenderError, check_pose};

/// Faces meeting at less than this angle are shaded as one smooth surface.
pub const CREASE_ANGLE_DEG: f64 = 35.0;

/// Surface reflectance as the shaders use it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ShadeMaterial {
    /// Lambertian albedo.
    pub albedo: f32,
    /// Blinn–Phong specular reflectance.
    pub specular: f32,
    /// Blinn–Phong exponent.
    pub shininess: f32,
    /// Relative albedo variation of the surface texture (0 = uniform).
    pub texture: f32,
    /// `1 / feature size` of the texture, 1/m.
    pub texture_inv_scale: f32,
}

impl ShadeMaterial {
    fn of(m: &Material) -> Self {
        let texture = if m.texture.is_finite() && m.texture > 0.0 && m.texture_scale_m > 0.0 { m.texture.min(1.0) as f32 } else { 0.0 };
        Self { albedo: m.albedo as f32, specular: m.specular as f32, shininess: m.shininess as f32, texture, texture_inv_scale: (1.0 / m.texture_scale_m.max(1e-6)) as f32 }
    }

    /// A uniform material.
    #[cfg(test)]
    pub fn plain(albedo: f32, specular: f32, shininess: f32) -> Self {
        Self { albedo, specular, shininess, texture: 0.0, texture_inv_scale: 1.0 }
    }
}

/// One visual, tessellated, in the body frame.
#[derive(Debug)]
pub(crate) struct PreparedMesh {
    /// Vertex positions in the body frame, metres.
    pub positions: Vec<[f32; 3]>,
    /// Vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Unit face normal of each triangle, body frame.
    pub face_normals: Vec<[f32; 3]>,
    /// Unit normals at the three corners of each triangle, body frame; `None` where the
    /// triangle is flat (all three equal its face normal).
    pub corner_normals: Vec<Option<[[f32; 3]; 3]>>,
    /// The visual's material.
    pub material: ShadeMaterial,
    /// Centre of a sphere holding the mesh, body frame.
    pub bound_centre: [f32; 3],
    /// Its radius, metres.
    pub bound_radius: f32,
}

/// All visuals of one body.
#[derive(Debug)]
pub(crate) struct PreparedBody {
    /// One mesh per visual.
    pub meshes: Vec<PreparedMesh>,
}

/// One body of a frame: its id, pose and (cached) meshes.
#[derive(Debug)]
pub(crate) struct SceneItem {
    /// Instance id written into instance masks.
    pub instance: u32,
    /// Pose of the body in the world.
    pub world_from_body: Iso3,
    /// Its meshes.
    pub body: Arc<PreparedBody>,
    /// Index of its first mesh's material in [`PreparedScene::materials`].
    pub material_base: u32,
}

/// A snapshot made ready to rasterize from any view.
#[derive(Debug)]
pub(crate) struct PreparedScene {
    /// Bodies in snapshot order.
    pub items: Vec<SceneItem>,
    /// Materials, indexed by `material_base + mesh index`.
    pub materials: Vec<ShadeMaterial>,
    /// Index in [`PreparedScene::items`] of the body each material belongs to.
    pub material_items: Vec<usize>,
}

/// Tessellated bodies, keyed by the address of the `Arc<Vec<Visual>>` the snapshot shares.
///
/// A running world hands out the same `Arc` for a body in every snapshot, so each body is
/// tessellated once. Entries hold a `Weak` to the visuals, so a freed and reused address
/// never returns a stale mesh, and entries whose visuals are gone are dropped.
#[derive(Debug, Default)]
pub(crate) struct MeshCache {
    entries: BTreeMap<usize, (Weak<Vec<Visual>>, Arc<PreparedBody>)>,
}

impl MeshCache {
    /// Number of bodies held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    fn body(&mut self, name: &str, visuals: &Arc<Vec<Visual>>) -> Result<Arc<PreparedBody>, RenderError> {
        let key = Arc::as_ptr(visuals) as usize;
        if let Some((weak, body)) = self.entries.get(&key)
            && weak.upgrade().is_some_and(|v| Arc::ptr_eq(&v, visuals))
        {
            return Ok(body.clone());
        }
        let body = Arc::new(prepare_body(name, visuals)?);
        self.entries.insert(key, (Arc::downgrade(visuals), body.clone()));
        Ok(body)
    }

    /// Prepares a snapshot: validates poses and meshes and looks every body up.
    pub(crate) fn prepare(&mut self, snapshot: &SceneSnapshot) -> Result<PreparedScene, RenderError> {
        self.entries.retain(|_, (weak, _)| weak.strong_count() > 0);
        let mut items = Vec::with_capacity(snapshot.bodies.len());
        let mut materials = Vec::new();
        let mut material_items = Vec::new();
        for b in &snapshot.bodies {
            check_pose(|| format!("body {:?}", b.name), &b.world_from_body)?;
            let body = self.body(&b.name, &b.visuals)?;
            let material_base = materials.len() as u32;
            materials.extend(body.meshes.iter().map(|m| m.material));
            material_items.extend(std::iter::repeat_n(items.len(), body.meshes.len()));
            items.push(SceneItem { instance: b.id.0, world_from_body: b.world_from_body, body, material_base });
        }
        Ok(PreparedScene { items, materials, material_items })
    }
}

fn prepare_body(name: &str, visuals: &[Visual]) -> Result<PreparedBody, RenderError> {
    let mut meshes = Vec::with_capacity(visuals.len());
    for (i, v) in visuals.iter().enumerate() {
        check_pose(|| format!("body {name:?}, visual {i}"), &v.body_from_shape)?;
        let mesh = v.shape.to_trimesh();
        mesh.check().map_err(|problem| RenderError::BadMesh { body: name.to_string(), visual: i, problem })?;
        meshes.push(prepare_mesh(&mesh.transformed(&v.body_from_shape), ShadeMaterial::of(&v.material)));
    }
    Ok(PreparedBody { meshes })
}

type V3 = [f32; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize(a: V3) -> Option<V3> {
    let n = dot(a, a).sqrt();
    (n > 1e-20 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Tessellation products of one mesh: face normals, crease-angle corner normals, bounds.
pub(crate) fn prepare_mesh(mesh: &TriMesh, material: ShadeMaterial) -> PreparedMesh {
    let mesh = crate::simplify::merge_coplanar(mesh);
    let pos = &mesh.positions;
    // Drop degenerate triangles; they cover no pixels and have no normal.
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    let mut face_normals = Vec::with_capacity(mesh.triangles.len());
    let mut corner_angles = Vec::with_capacity(mesh.triangles.len());
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        if let Some(n) = normalize(cross(sub(b, a), sub(c, a))) {
            triangles.push(*t);
            face_normals.push(n);
            let angle = |p: V3, q: V3, r: V3| match (normalize(sub(q, p)), normalize(sub(r, p))) {
                (Some(u), Some(v)) => dot(u, v).clamp(-1.0, 1.0).acos(),
                _ => 0.0,
            };
            corner_angles.push([angle(a, b, c), angle(b, c, a), angle(c, a, b)]);
        }
    }
    // Weld vertices by exact position so unshared (STL-style) meshes smooth too.
    let mut weld: BTreeMap<[u32; 3], u32> = BTreeMap::new();
    let welded: Vec<u32> = pos
        .iter()
        .map(|p| {
            let n = weld.len() as u32;
            *weld.entry(p.map(f32::to_bits)).or_insert(n)
        })
        .collect();
    let mut faces_at: Vec<Vec<u32>> = vec![Vec::new(); weld.len()];
    for (f, t) in triangles.iter().enumerate() {
        for &i in t {
            faces_at[welded[i as usize] as usize].push(f as u32);
        }
    }
    let cos_crease = (CREASE_ANGLE_DEG.to_radians().cos()) as f32;
    let corner_normals = triangles
        .iter()
        .enumerate()
        .map(|(f, t)| {
            let nf = face_normals[f];
            let mut corners = [nf; 3];
            let mut flat = true;
            for (k, &i) in t.iter().enumerate() {
                let mut acc = [0.0f32; 3];
                for &g in &faces_at[welded[i as usize] as usize] {
                    let ng = face_normals[g as usize];
                    if dot(ng, nf) >= cos_crease {
                        let corner = triangles[g as usize].iter().position(|&j| welded[j as usize] == welded[i as usize]).unwrap_or(0);
                        let w = corner_angles[g as usize][corner];
                        acc = [acc[0] + w * ng[0], acc[1] + w * ng[1], acc[2] + w * ng[2]];
                    }
                }
                let n = normalize(acc).unwrap_or(nf);
                if dot(n, nf) < 1.0 - 1e-6 {
                    flat = false;
                }
                corners[k] = n;
            }
            (!flat).then_some(corners)
        })
        .collect();
    let (bound_centre, bound_radius) = bounding_sphere(pos);
    PreparedMesh { positions: pos.clone(), triangles, face_normals, corner_normals, material, bound_centre, bound_radius }
}

/// A sphere around the box of the points (not minimal, but cheap and safe).
fn bounding_sphere(pos: &[[f32; 3]]) -> ([f32; 3], f32) {
    if pos.is_empty() {
        return ([0.0; 3], 0.0);
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
    let r = pos.iter().map(|p| dot(sub(*p, c), sub(*p, c))).fold(0.0f32, f32::max).sqrt();
    (c, r * 1.0001 + 1e-6)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::{BodyClass, BodyView, InstanceId, Lighting, Shape};

    fn check_flat_count(mesh: &TriMesh, expect_flat: bool) {
        let m = prepare_mesh(mesh, ShadeMaterial { albedo: 0.5, specular: 0.0, shininess: 1.0, texture: 0.0, texture_inv_scale: 1.0 });
        let flat = m.corner_normals.iter().filter(|c| c.is_none()).count();
        if expect_flat {
            assert_eq!(flat, m.triangles.len(), "every triangle should be flat");
        } else {
            assert!(flat < m.triangles.len() / 4, "{flat} of {} flat", m.triangles.len());
        }
    }

    #[test]
    fn boxes_stay_faceted_and_spheres_are_smooth() {
        check_flat_count(&TriMesh::cuboid([0.1, 0.2, 0.3]), true);
        check_flat_count(&TriMesh::sphere(0.1, 17, 32), false);
        // An STL-style sphere (no shared vertices) smooths the same way after welding.
        let s = TriMesh::sphere(0.1, 17, 32);
        let mut unshared = TriMesh::default();
        for t in &s.triangles {
            let base = unshared.positions.len() as u32;
            unshared.positions.extend(t.iter().map(|&i| s.positions[i as usize]));
            unshared.triangles.push([base, base + 1, base + 2]);
        }
        check_flat_count(&unshared, false);
    }

    #[test]
    fn smooth_normals_point_outward() {
        let m = prepare_mesh(&TriMesh::sphere(1.0, 17, 32), ShadeMaterial { albedo: 0.5, specular: 0.0, shininess: 1.0, texture: 0.0, texture_inv_scale: 1.0 });
        for (t, c) in m.triangles.iter().zip(&m.corner_normals) {
            let c = c.expect("smooth");
            for k in 0..3 {
                let p = m.positions[t[k] as usize];
                assert!(dot(c[k], p) > 0.95, "corner normal {:?} at {:?}", c[k], p);
            }
        }
    }

    fn snapshot(visuals: Arc<Vec<Visual>>) -> SceneSnapshot {
        SceneSnapshot {
            time_s: 0.0,
            bodies: vec![BodyView {
                id: InstanceId(1),
                name: "box".into(),
                class: BodyClass::Fixture { fixture: "box".into() },
                world_from_body: Iso3::identity(),
                linear_velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
                visuals,
            }],
            robots: vec![],
            sensors: vec![],
            lighting: Lighting::default(),
        }
    }

    #[test]
    fn cache_reuses_shared_visuals_and_forgets_dropped_ones() {
        let visuals = Arc::new(vec![Visual {
            body_from_shape: Iso3::identity(),
            shape: Shape::Cuboid { half_extents: [0.1; 3] },
            material: Material::matte(0.5),
        }]);
        let mut cache = MeshCache::default();
        let a = cache.prepare(&snapshot(visuals.clone())).expect("prepare");
        let b = cache.prepare(&snapshot(visuals.clone())).expect("prepare");
        assert!(Arc::ptr_eq(&a.items[0].body, &b.items[0].body));
        assert_eq!(cache.len(), 1);
        drop((a, b, visuals));
        let other = Arc::new(vec![]);
        cache.prepare(&snapshot(other)).expect("prepare");
        assert_eq!(cache.len(), 1, "the dropped body's entry is gone, the new one is in");
    }

    #[test]
    fn nan_pose_and_bad_mesh_are_errors_naming_the_body() {
        let visuals = Arc::new(vec![Visual {
            body_from_shape: Iso3::identity(),
            shape: Shape::Mesh(Arc::new(TriMesh { positions: vec![[0.0; 3]], triangles: vec![[0, 1, 2]] })),
            material: Material::matte(0.5),
        }]);
        let err = MeshCache::default().prepare(&snapshot(visuals)).expect_err("bad mesh");
        assert!(err.to_string().contains("\"box\""), "{err}");
        let mut s = snapshot(Arc::new(vec![]));
        s.bodies[0].world_from_body.translation.vector.x = f64::NAN;
        let err = MeshCache::default().prepare(&s).expect_err("nan pose");
        assert!(matches!(err, RenderError::NonFinitePose { .. }) && err.to_string().contains("box"), "{err}");
    }
}
