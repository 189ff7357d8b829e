//! Manufacturing tolerances of parts: a part made a factor larger or smaller about its
//! origin (on its support plane, so a part resting on a table still rests on it), its mass
//! scaled with its volume, and its surface lighter or darker. Perturbed conditions draw the
//! factors ([`ct_scene::WorldSpec::part_scale`], [`ct_scene::WorldSpec::part_albedo_scale`]).

use ct_types::{PartModel, Shape};

/// `model` scaled by `scale` about its origin, its albedo multiplied by `albedo` (kept in
/// `[0, 1]`). Factors of 1 return it unchanged.
pub(crate) fn toleranced(mut model: PartModel, scale: f64, albedo: f64) -> PartModel {
    if scale != 1.0 {
        model.mesh = model.mesh.scaled([scale; 3]);
        for piece in &mut model.convex_pieces {
            for p in piece.iter_mut() {
                *p = p.map(|v| v * scale);
            }
        }
        for (pose, shape) in &mut model.primitives {
            pose.translation.vector *= scale;
            *shape = match shape.clone() {
                Shape::Cuboid { half_extents } => Shape::Cuboid { half_extents: half_extents.map(|v| v * scale) },
                Shape::Cylinder { radius, half_length } => Shape::Cylinder { radius: radius * scale, half_length: half_length * scale },
                Shape::Sphere { radius } => Shape::Sphere { radius: radius * scale },
                Shape::Capsule { radius, half_length } => Shape::Capsule { radius: radius * scale, half_length: half_length * scale },
                Shape::Mesh(m) => Shape::Mesh(std::sync::Arc::new(m.scaled([scale; 3]))),
            };
        }
        model.mass_kg *= scale.powi(3);
        model.height_m *= scale;
        model.footprint_m *= scale;
    }
    if albedo != 1.0 {
        model.material.albedo = (model.material.albedo * albedo).clamp(0.0, 1.0);
    }
    model
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::PartKind;

    #[test]
    fn a_scaled_part_is_larger_heavier_and_as_dense_and_only_that() {
        for kind in [PartKind::Cube, PartKind::Cylinder, PartKind::RoundedSquare] {
            let m = kind.model();
            assert_eq!(toleranced(m.clone(), 1.0, 1.0), m);
            let s = toleranced(m.clone(), 1.01, 1.0);
            let (a, b) = (m.mesh.aabb().size(), s.mesh.aabb().size());
            for k in 0..3 {
                assert!((b[k] / a[k] - 1.01).abs() < 1e-5, "{kind}: axis {k} {} → {}", a[k], b[k]);
            }
            assert!((s.mass_kg / m.mass_kg - 1.01f64.powi(3)).abs() < 1e-9);
            assert!((s.mesh.volume() / m.mesh.volume() - 1.01f64.powi(3)).abs() < 1e-4);
            assert_eq!(s.material, m.material, "size leaves the surface alone");
            let d = toleranced(m.clone(), 1.0, 0.9);
            assert!((d.material.albedo - 0.9 * m.material.albedo).abs() < 1e-12);
            assert_eq!((d.mesh, d.mass_kg), (m.mesh.clone(), m.mass_kg), "albedo leaves the geometry alone");
        }
    }
}
