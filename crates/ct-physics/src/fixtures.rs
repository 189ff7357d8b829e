//! Static furniture: floor, tables, bins, conveyors. Each is one fixed body with one collider
//! and one visual per box.

use std::sync::Arc;

use ct_scene::{BinSpec, ConveyorSpec, TableSpec};
use ct_types::{Iso3, Material, Shape, Visual};
use rapier3d::prelude::*;

use crate::convert::to_pose;

/// One box of a fixture, in the fixture's body frame.
pub(crate) struct FixtureBox {
    pub body_from_box: Iso3,
    pub half_extents: [f64; 3],
    pub material: Material,
    /// Whether it collides (visual-only trim has `false`).
    pub collides: bool,
}

/// A fixture ready to insert.
pub(crate) struct Fixture {
    pub name: String,
    pub kind: &'static str,
    pub world_from_body: Iso3,
    pub boxes: Vec<FixtureBox>,
    pub extra_visuals: Vec<Visual>,
    pub friction: f64,
}

/// What inserting a fixture produced.
pub(crate) struct InsertedFixture {
    pub body: RigidBodyHandle,
    pub colliders: Vec<ColliderHandle>,
    pub visuals: Arc<Vec<Visual>>,
}

impl Fixture {
    pub(crate) fn insert(&self, bodies: &mut RigidBodySet, colliders: &mut ColliderSet) -> InsertedFixture {
        let body = bodies.insert(RigidBodyBuilder::fixed().pose(to_pose(&self.world_from_body)).build());
        let mut handles = Vec::new();
        let mut visuals = Vec::with_capacity(self.boxes.len() + self.extra_visuals.len());
        for b in &self.boxes {
            let h = b.half_extents;
            if b.collides {
                let c = ColliderBuilder::cuboid(h[0] as f32, h[1] as f32, h[2] as f32)
                    .position(to_pose(&b.body_from_box))
                    .friction(self.friction as f32)
                    .build();
                handles.push(colliders.insert_with_parent(c, body, bodies));
            }
            visuals.push(Visual { body_from_shape: b.body_from_box, shape: Shape::Cuboid { half_extents: h }, material: b.material });
        }
        visuals.extend(self.extra_visuals.iter().cloned());
        InsertedFixture { body, colliders: handles, visuals: Arc::new(visuals) }
    }
}

fn at(x: f64, y: f64, z: f64) -> Iso3 {
    Iso3::translation(x, y, z)
}

/// The floor: a 4 × 4 m slab around the world origin whose top is z = 0.
pub(crate) fn floor(albedo: f64) -> Fixture {
    Fixture {
        name: "floor".into(),
        kind: "floor",
        world_from_body: Iso3::identity(),
        boxes: vec![FixtureBox { body_from_box: at(0.0, 0.0, -0.05), half_extents: [2.0, 2.0, 0.05], material: Material::matte(albedo).with_rgb([90, 90, 96]).with_texture(0.25, 0.01), collides: true }],
        extra_visuals: vec![],
        friction: 0.8,
    }
}

/// A table: the (possibly tilted) top slab and a pedestal down to the floor.
pub(crate) fn table(t: &TableSpec) -> Fixture {
    // A wooden or laminate top: grain and wear marks, ±30 % at 4 mm.
    let top = Material::matte(t.albedo).with_rgb([60, 50, 45]).with_texture(0.3, 0.004);
    let mut boxes = vec![FixtureBox {
        body_from_box: at(0.0, 0.0, -t.thickness_m / 2.0),
        half_extents: [t.size_m[0] / 2.0, t.size_m[1] / 2.0, t.thickness_m / 2.0],
        material: top,
        collides: true,
    }];
    let level = t.world_from_level_top;
    let top_z = level.translation.vector.z;
    // The pedestal stops short of the top's underside by what the slope lowers it.
    let drop = (t.slope_deg.to_radians().sin() * t.size_m[1] / 2.0).max(0.0);
    let length = top_z - t.thickness_m - drop - 0.005;
    if length > 0.02 {
        let world_from_pedestal = level * at(0.0, 0.0, -(top_z - length / 2.0));
        boxes.push(FixtureBox {
            body_from_box: t.world_from_top.inverse() * world_from_pedestal,
            half_extents: [0.06, 0.06, length / 2.0],
            material: Material::matte(0.3).with_rgb([70, 70, 75]),
            collides: true,
        });
    }
    Fixture { name: t.name.clone(), kind: "table", world_from_body: t.world_from_top, boxes, extra_visuals: vec![], friction: t.friction }
}

/// A bin: floor slab and four walls around the inner volume.
pub(crate) fn bin(b: &BinSpec) -> Fixture {
    let [x, y, h] = b.inner_size_m;
    let w = b.wall_thickness_m;
    let m = Material::matte(b.albedo).with_rgb([120, 125, 135]);
    let wall = |body_from_box: Iso3, half_extents: [f64; 3]| FixtureBox { body_from_box, half_extents, material: m, collides: true };
    Fixture {
        name: b.name.clone(),
        kind: "bin",
        world_from_body: b.world_from_floor,
        boxes: vec![
            wall(at(0.0, 0.0, -w / 2.0), [x / 2.0 + w, y / 2.0 + w, w / 2.0]),
            wall(at(x / 2.0 + w / 2.0, 0.0, h / 2.0), [w / 2.0, y / 2.0 + w, h / 2.0]),
            wall(at(-x / 2.0 - w / 2.0, 0.0, h / 2.0), [w / 2.0, y / 2.0 + w, h / 2.0]),
            wall(at(0.0, y / 2.0 + w / 2.0, h / 2.0), [x / 2.0, w / 2.0, h / 2.0]),
            wall(at(0.0, -y / 2.0 - w / 2.0, h / 2.0), [x / 2.0, w / 2.0, h / 2.0]),
        ],
        extra_visuals: vec![],
        friction: b.friction,
    }
}

/// Thickness of a conveyor belt slab, metres.
pub(crate) const BELT_THICKNESS_M: f64 = 0.03;

/// A conveyor: the belt slab (box 0, the one the contact hook drives), the frame below it and
/// end rollers (visual).
pub(crate) fn conveyor(c: &ConveyorSpec) -> Fixture {
    let (l, w) = (c.length_m, c.width_m);
    let belt = Material::matte(c.albedo).with_rgb([40, 40, 44]);
    let frame = Material::matte(c.frame_albedo).with_rgb([150, 155, 160]);
    let mut boxes = vec![FixtureBox { body_from_box: at(0.0, 0.0, -BELT_THICKNESS_M / 2.0), half_extents: [l / 2.0, w / 2.0, BELT_THICKNESS_M / 2.0], material: belt, collides: true }];
    let height = c.belt_height_m() - BELT_THICKNESS_M;
    if height > 0.02 {
        boxes.push(FixtureBox {
            body_from_box: at(0.0, 0.0, -BELT_THICKNESS_M - height / 2.0),
            half_extents: [l / 2.0 - 0.02, w / 2.0 + 0.02, height / 2.0],
            material: frame,
            collides: true,
        });
    }
    let roller = |x: f64| Visual {
        body_from_shape: Iso3::from_parts(
            ct_types::na::Translation3::new(x, 0.0, -BELT_THICKNESS_M / 2.0),
            ct_types::UnitQuat::from_axis_angle(&ct_types::Vec3::x_axis(), std::f64::consts::FRAC_PI_2),
        ),
        shape: Shape::Cylinder { radius: BELT_THICKNESS_M / 2.0 + 0.002, half_length: w / 2.0 + 0.01 },
        material: frame,
    };
    Fixture { name: c.name.clone(), kind: "conveyor", world_from_body: c.world_from_belt, boxes, extra_visuals: vec![roller(l / 2.0), roller(-l / 2.0)], friction: c.friction }
}
