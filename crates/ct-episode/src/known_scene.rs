//! What a cell knows of its workspace when it checks a plan: the static geometry of its world
//! file (floor, tables, bins, belts: the fixtures, which never move) and the parts its
//! perception recognised, placed at their *recognised* poses — never the parts' true poses.
//!
//! It is a [`SimWorld`] built from the installed world without its parts, heap and spawner,
//! into which recognised parts are added as stand-ins; it is never stepped. Distances come
//! from ct-physics' exact clearance queries (parry's GJK/EPA): the robot's links at planned
//! joint positions, and the carried part's convex pieces at planned poses, each against every
//! known body separately (so a path check can tell which body it would strike).

use std::sync::Arc;

use ct_physics::{BodyFilter, LinkFilter, SimWorld};
use ct_scene::WorldSpec;
use ct_types::{BodyClass, InstanceId, Iso3, PartKind, Shape, TriMesh};

/// One known body: its id in the known world and its name.
#[derive(Clone, Debug, PartialEq)]
pub struct KnownBody {
    /// Id in the known world.
    pub id: InstanceId,
    /// Fixture name, or the recognised part's label.
    pub name: String,
}

/// The cell's known workspace (see the module documentation).
pub struct KnownScene {
    world: SimWorld,
    robot: String,
    fixtures: Vec<KnownBody>,
    parts: Vec<KnownBody>,
}

impl std::fmt::Debug for KnownScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KnownScene").field("fixtures", &self.fixtures).field("parts", &self.parts).finish()
    }
}

/// The convex pieces of part `kind` in its frame, as query shapes (its primitives if it has
/// any, else the hulls of its convex partition): the shape of a carried part.
pub fn part_pieces(kind: PartKind) -> Vec<(Iso3, Shape)> {
    let model = kind.model();
    if !model.primitives.is_empty() {
        return model.primitives.clone();
    }
    model
        .convex_pieces
        .iter()
        .map(|piece| {
            let positions: Vec<[f32; 3]> = piece.iter().map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]).collect();
            let mesh = TriMesh { positions, triangles: Vec::new() };
            (Iso3::identity(), Shape::Mesh(Arc::new(mesh)))
        })
        .collect()
}

impl KnownScene {
    /// The static geometry of `spec` with robot `robot` in it, no parts.
    pub fn new(spec: &WorldSpec, robot: &str) -> Result<Self, String> {
        let mut empty = spec.clone();
        empty.parts.clear();
        empty.heap = None;
        empty.spawner = None;
        let world = SimWorld::build(Arc::new(empty), spec.seed).map_err(|e| format!("the cell's known geometry: {e}"))?;
        world.robot(robot).map_err(|e| e.to_string())?;
        let fixtures = world
            .snapshot()
            .bodies
            .iter()
            .filter(|b| matches!(b.class, BodyClass::Fixture { .. }))
            .map(|b| KnownBody { id: b.id, name: b.name.clone() })
            .collect();
        Ok(Self { world, robot: robot.to_string(), fixtures, parts: Vec::new() })
    }

    /// Adds a recognised part of kind `kind` at `world_from_part` (its recognised pose),
    /// named `label`; returns its id here.
    pub fn add_part(&mut self, kind: PartKind, world_from_part: &Iso3, label: &str) -> Result<InstanceId, String> {
        let id = self.world.add_part(kind, world_from_part, &format!("known_{}", self.parts.len())).map_err(|e| format!("recognised {label}: {e}"))?;
        self.parts.push(KnownBody { id, name: label.to_string() });
        Ok(id)
    }

    /// Adds an object perceived but not modelled as a part: the convex hull of `points`
    /// (world frame), named `label`; returns its id here.
    pub fn add_obstacle(&mut self, points: &[[f64; 3]], label: &str) -> Result<InstanceId, String> {
        let id = self.world.add_obstacle(&format!("known_{}", self.parts.len()), points).map_err(|e| format!("perceived {label}: {e}"))?;
        self.parts.push(KnownBody { id, name: label.to_string() });
        Ok(id)
    }

    /// Forgets the recognised parts (before the next capture's).
    pub fn clear_parts(&mut self) {
        for p in std::mem::take(&mut self.parts) {
            self.world.remove_part(p.id);
        }
    }

    /// Every known body: fixtures first, then recognised parts in the order added.
    pub fn bodies(&self) -> impl Iterator<Item = &KnownBody> {
        self.fixtures.iter().chain(&self.parts)
    }

    /// The name of known body `id`.
    pub fn name_of(&self, id: InstanceId) -> String {
        self.bodies().find(|b| b.id == id).map(|b| b.name.clone()).unwrap_or_else(|| format!("body {}", id.0))
    }

    /// The least distance from the robot's `links` at joint positions `positions` (one per
    /// URDF joint) to the known bodies but `skip`, with the body and the link; `None` when
    /// nothing is left to measure to.
    pub fn robot_clearance(&self, positions: &[f64], links: &LinkFilter, skip: &[InstanceId]) -> Result<Option<(f64, InstanceId, String)>, String> {
        let ids: Vec<InstanceId> = self.bodies().map(|b| b.id).filter(|id| !skip.contains(id)).collect();
        if ids.is_empty() {
            return Ok(None);
        }
        let c = self.world.min_distance_at(&self.robot, positions, links, &BodyFilter::Ids(ids)).map_err(|e| e.to_string())?;
        Ok(c.map(|c| (c.distance_m, c.body, c.link)))
    }

    /// The distance from a carried part (`pieces` in its frame, at `world_from_part`) to each
    /// known body but `skip`, in [`Self::bodies`] order.
    pub fn part_distances(&self, pieces: &[(Iso3, Shape)], world_from_part: &Iso3, skip: &[InstanceId]) -> Result<Vec<(InstanceId, f64)>, String> {
        let mut out = Vec::new();
        for b in self.bodies().filter(|b| !skip.contains(&b.id)) {
            let mut least = f64::INFINITY;
            for (offset, shape) in pieces {
                let pose = world_from_part * offset;
                if let Some(c) = self.world.shape_clearance(shape, &pose, &BodyFilter::Ids(vec![b.id])).map_err(|e| e.to_string())? {
                    least = least.min(c.distance_m);
                }
            }
            out.push((b.id, least));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bin_world() -> WorldSpec {
        ct_scene::load_world(&ct_scene::embedded::source(), "worlds/bin_picking.toml".as_ref()).expect("bin world")
    }

    #[test]
    fn the_known_scene_holds_the_fixtures_and_only_the_parts_added() {
        let spec = bin_world();
        let mut known = KnownScene::new(&spec, "kr16").expect("known scene");
        let names: Vec<String> = known.bodies().map(|b| b.name.clone()).collect();
        assert!(names.contains(&"bin".to_string()) && names.contains(&"out_tray".to_string()), "{names:?}");
        assert!(known.parts.is_empty(), "the heap is not known");
        let id = known.add_part(PartKind::Cube, &Iso3::translation(1.1, 0.0, 0.6), "cube/top").expect("add");
        assert_eq!(known.name_of(id), "cube/top");
        known.clear_parts();
        assert!(known.bodies().all(|b| b.id != id));
    }

    #[test]
    fn a_part_inside_a_bin_wall_is_measured_as_penetrating_the_bin() {
        let spec = bin_world();
        let known = KnownScene::new(&spec, "kr16").expect("known scene");
        let pieces = part_pieces(PartKind::Cube);
        let bin = known.bodies().find(|b| b.name == "bin").expect("bin").id;
        // The bin's inner floor is at z 0.40, its walls at y ±0.20 (5 cm thick).
        let free = known.part_distances(&pieces, &Iso3::translation(1.1, 0.0, 0.50), &[]).expect("query");
        let in_wall = known.part_distances(&pieces, &Iso3::translation(1.1, 0.21, 0.45), &[]).expect("query");
        let d = |v: &[(InstanceId, f64)]| v.iter().find(|(id, _)| *id == bin).map(|x| x.1).expect("bin measured");
        assert!(d(&free) > 0.05, "{}", d(&free));
        assert!(d(&in_wall) < 0.0, "{}", d(&in_wall));
    }
}
