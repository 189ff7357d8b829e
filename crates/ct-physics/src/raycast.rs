//! Exact ray casts against collider shapes.
//!
//! parry casts rays on convex polyhedra and cylinders with GJK, whose termination tolerances
//! are absolute: at the centimetre scale of our parts it misses faces it starts right above
//! and returns normals tens of degrees off (a 50 × 16 × 20 mm hull: 5 of 12 vertical rays onto
//! its top face missed, the others reported normals up to 22° from `+z`; the same hull scaled
//! ×10 was exact). Here a hull is clipped against its face planes (Cyrus–Beck) and a cylinder
//! is intersected analytically; boxes, balls and capsules keep parry's analytic casts.

use rapier3d::parry::query::Ray;
use rapier3d::parry::shape::{ConvexPolyhedron, Cylinder, Shape};
use rapier3d::prelude::*;

/// Parallelism threshold of a ray and a plane (cosine), and of a ray and an axis.
const PARALLEL: f32 = 1e-9;

/// The first hit of `ray` (world frame, unit direction) on `shape` at `pose` within
/// `max_toi`: `(time of impact, outward unit normal)`. A ray that starts inside the shape hits
/// at 0 with a zero normal.
pub(crate) fn cast(
    shape: &dyn Shape,
    pose: &Pose,
    ray: &Ray,
    max_toi: f32,
) -> Option<(f32, Vector)> {
    let local = Ray::new(
        pose.inverse_transform_point(ray.origin),
        pose.rotation.inverse() * ray.dir,
    );
    let hit = if let Some(hull) = shape.as_convex_polyhedron() {
        cast_hull(hull, &local, max_toi)
    } else if let Some(cylinder) = shape.as_cylinder() {
        cast_cylinder(cylinder, &local, max_toi)
    } else {
        shape
            .cast_local_ray_and_get_normal(&local, max_toi, true)
            .map(|h| (h.time_of_impact, h.normal))
    };
    hit.map(|(t, n)| (t, pose.rotation * n))
}

/// Cyrus–Beck clipping of the ray against every face plane of a convex hull.
fn cast_hull(hull: &ConvexPolyhedron, ray: &Ray, max_toi: f32) -> Option<(f32, Vector)> {
    let (points, adjacent) = (hull.points(), hull.vertices_adj_to_face());
    let (mut enter, mut exit, mut normal) = (0.0f32, max_toi, Vector::ZERO);
    for face in hull.faces() {
        let on_plane = points[adjacent[face.first_vertex_or_edge as usize] as usize];
        // Inside the face's half-space: n·(x − p) ≤ 0.
        let along = face.normal.dot(ray.dir);
        let inside = face.normal.dot(on_plane - ray.origin);
        if along.abs() < PARALLEL {
            if inside < 0.0 {
                return None;
            }
            continue;
        }
        let t = inside / along;
        if along < 0.0 {
            if t > enter {
                (enter, normal) = (t, face.normal);
            }
        } else if t < exit {
            exit = t;
        }
        if enter > exit {
            return None;
        }
    }
    Some((enter, normal))
}

/// A ray against parry's cylinder (axis `y`, `|y| ≤ half_height`, radius `radius`).
fn cast_cylinder(c: &Cylinder, ray: &Ray, max_toi: f32) -> Option<(f32, Vector)> {
    let (o, d) = (ray.origin, ray.dir);
    let (h, r) = (c.half_height, c.radius);
    // The slab |y| ≤ h.
    let (slab_in, slab_out, slab_normal) = if d.y.abs() < PARALLEL {
        if o.y.abs() > h {
            return None;
        }
        (f32::NEG_INFINITY, f32::INFINITY, Vector::ZERO)
    } else {
        let (ta, tb) = ((-h - o.y) / d.y, (h - o.y) / d.y);
        (ta.min(tb), ta.max(tb), Vector::new(0.0, -d.y.signum(), 0.0))
    };
    // The infinite cylinder x² + z² ≤ r².
    let a = d.x * d.x + d.z * d.z;
    let b = 2.0 * (o.x * d.x + o.z * d.z);
    let k = o.x * o.x + o.z * o.z - r * r;
    let (tube_in, tube_out) = if a < PARALLEL {
        if k > 0.0 {
            return None;
        }
        (f32::NEG_INFINITY, f32::INFINITY)
    } else {
        let disc = b * b - 4.0 * a * k;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        ((-b - s) / (2.0 * a), (-b + s) / (2.0 * a))
    };
    let exit = slab_out.min(tube_out).min(max_toi);
    let enter = slab_in.max(tube_in);
    if enter.max(0.0) > exit {
        return None;
    }
    if enter <= 0.0 {
        return Some((0.0, Vector::ZERO));
    }
    let normal = if slab_in >= tube_in {
        slab_normal
    } else {
        let p = o + d * enter;
        Vector::new(p.x, 0.0, p.z) / r
    };
    Some((enter, normal))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar() -> SharedShape {
        let (l, w, h) = (0.025f32, 0.008f32, 0.02f32);
        let mut pts = Vec::new();
        for z in [0.0, h] {
            for (x, y) in [(-l, -w), (l, -w), (l, w), (-l, w)] {
                pts.push(Vector::new(x, y, z));
            }
        }
        SharedShape::convex_hull(&pts).expect("hull")
    }

    #[test]
    fn rays_onto_a_centimetre_hull_hit_its_faces_exactly() {
        let hull = bar();
        let pose = Pose::from_parts(Vector::new(1.1, -0.3, 0.4), Rotation::from_rotation_z(0.3));
        for k in 0..24 {
            let a = std::f32::consts::TAU * k as f32 / 24.0;
            let local = Vector::new(0.02 * a.cos(), 0.007 * a.sin(), 0.027);
            let ray = Ray::new(pose.transform_point(local), -Vector::Z);
            let (t, n) = cast(hull.as_ref(), &pose, &ray, 0.009)
                .expect("a ray straight above the top face hits it");
            assert!((t - 0.007).abs() < 1e-5, "ray {k}: {t}");
            assert!((n - Vector::Z).length() < 1e-5, "ray {k}: {n:?}");
        }
        // Beside the bar, short of its end, and from inside.
        let miss = Ray::new(
            pose.transform_point(Vector::new(0.0, 0.009, 0.027)),
            -Vector::Z,
        );
        assert!(cast(hull.as_ref(), &pose, &miss, 0.05).is_none());
        let short = Ray::new(
            pose.transform_point(Vector::new(0.0, 0.0, 0.027)),
            -Vector::Z,
        );
        assert!(cast(hull.as_ref(), &pose, &short, 0.006).is_none());
        let inside = Ray::new(
            pose.transform_point(Vector::new(0.0, 0.0, 0.01)),
            -Vector::Z,
        );
        assert_eq!(
            cast(hull.as_ref(), &pose, &inside, 0.05),
            Some((0.0, Vector::ZERO))
        );
        // A slanted ray enters through the side face.
        let dir = Vector::new(0.0, -1.0, -1.0).normalize();
        let side = Ray::new(Vector::new(0.0, 0.018, 0.02), dir);
        let (t, n) = cast(hull.as_ref(), &Pose::IDENTITY, &side, 1.0).expect("hits the side");
        assert!(
            (t - 0.01 * 2f32.sqrt()).abs() < 1e-6 && (n - Vector::Y).length() < 1e-6,
            "{t} {n:?}"
        );
    }

    #[test]
    fn rays_onto_a_cylinder_hit_its_cap_and_its_side_exactly() {
        let c = SharedShape::cylinder(0.01, 0.02);
        let cap = Ray::new(Vector::new(0.005, 0.03, -0.01), -Vector::Y);
        assert_eq!(
            cast(c.as_ref(), &Pose::IDENTITY, &cap, 1.0),
            Some((0.02, Vector::Y))
        );
        let side = Ray::new(Vector::new(0.05, 0.0, 0.0), -Vector::X);
        let (t, n) = cast(c.as_ref(), &Pose::IDENTITY, &side, 1.0).expect("hits the side");
        assert!(
            (t - 0.03).abs() < 1e-6 && (n - Vector::X).length() < 1e-6,
            "{t} {n:?}"
        );
        let past = Ray::new(Vector::new(0.05, 0.0, 0.021), -Vector::X);
        assert!(cast(c.as_ref(), &Pose::IDENTITY, &past, 1.0).is_none());
    }
}
