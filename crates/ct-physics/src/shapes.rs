//! Our shapes as Rapier collider shapes.

use ct_types::{PartModel, Shape};
use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::SharedShape;

use crate::convert::to_pose;

/// The collider shape of `shape` and its offset from the shape frame (Rapier's cylinders
/// run along y, ours along z).
pub fn collider_shape(shape: &Shape) -> Result<(SharedShape, Pose), String> {
    Ok(match shape {
        Shape::Cuboid { half_extents: h } => (SharedShape::cuboid(h[0] as f32, h[1] as f32, h[2] as f32), Pose::IDENTITY),
        Shape::Cylinder { radius, half_length } => {
            (SharedShape::cylinder(*half_length as f32, *radius as f32), Pose::rotation(Vector::X * std::f32::consts::FRAC_PI_2))
        }
        Shape::Sphere { radius } => (SharedShape::ball(*radius as f32), Pose::IDENTITY),
        Shape::Capsule { radius, half_length } => (SharedShape::capsule_z(*half_length as f32, *radius as f32), Pose::IDENTITY),
        Shape::Mesh(mesh) => {
            let points: Vec<Vector> = mesh.positions.iter().map(|p| Vector::new(p[0], p[1], p[2])).collect();
            let hull = SharedShape::convex_hull(&points).ok_or_else(|| format!("the convex hull of a {}-vertex mesh is degenerate", points.len()))?;
            (hull, Pose::IDENTITY)
        }
    })
}

/// The collider pieces of a part as `(offset, shape)` pairs in the part frame: its
/// primitives if it has any, its convex pieces otherwise.
pub fn part_shapes(model: &PartModel) -> Result<Vec<(Pose, SharedShape)>, String> {
    if !model.primitives.is_empty() {
        return model
            .primitives
            .iter()
            .map(|(pose, shape)| collider_shape(shape).map(|(s, offset)| (to_pose(pose) * offset, s)))
            .collect();
    }
    model
        .convex_pieces
        .iter()
        .enumerate()
        .map(|(i, piece)| {
            let points: Vec<Vector> = piece.iter().map(|p| Vector::new(p[0] as f32, p[1] as f32, p[2] as f32)).collect();
            SharedShape::convex_hull(&points)
                .map(|s| (to_pose(&ct_types::Iso3::identity()), s))
                .ok_or_else(|| format!("{}: convex piece {i} is degenerate", model.kind))
        })
        .collect()
}
