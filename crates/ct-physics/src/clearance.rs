//! Exact clearance queries: the smallest distance between a robot's collision shapes (or any
//! shape at a pose) and chosen bodies of the world, with the closest points, from parry's
//! GJK/EPA. Negative distances are penetration depths.
//!
//! Pairs are visited in order of their bounding-box distance and skipped once that lower
//! bound reaches the best distance so far, so a query costs a few exact pair tests however
//! many bodies the filter admits. Shapes are read where Rapier has them now (fixtures never
//! move), or, for the robot in [`SimWorld::min_distance_at`], where forward kinematics puts
//! its links at given joint positions.

use ct_types::{BodyClass, InstanceId, Iso3, Shape};
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::query;
use rapier3d::prelude::*;

use crate::convert::{to_array, to_pose};
use crate::error::PhysicsError;
use crate::shapes::collider_shape;
use crate::world::SimWorld;

/// Which links of a robot a query measures from.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkFilter {
    /// Every link with a collision shape.
    All,
    /// These links.
    Named(Vec<String>),
    /// This link and every link below it in the tree (`"shoulderupper_RIGHT"`: the Meka's
    /// right arm and hand).
    Subtree(String),
}

/// Which bodies a query measures to.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyFilter {
    /// Every fixture: floor, tables, bins, conveyors.
    Fixtures,
    /// Every part.
    Parts,
    /// These bodies, by name (fixtures by their world-file name, like `"belt"`; parts by
    /// theirs; robot links as `"robot/link"`).
    Named(Vec<String>),
    /// These bodies, by id.
    Ids(Vec<InstanceId>),
    /// Everything that is not the queried robot (for a free shape: everything).
    AllOthers,
}

/// The smallest distance between a robot's links and other bodies. Plain data, world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    /// Distance, metres: > 0 apart, 0 touching, < 0 penetrating by that depth.
    pub distance_m: f64,
    /// The robot link.
    pub link: String,
    /// The other body.
    pub body: InstanceId,
    /// Its name.
    pub body_name: String,
    /// Closest point on the link (deepest point when penetrating).
    pub point_on_link: [f64; 3],
    /// Closest point on the body.
    pub point_on_body: [f64; 3],
}

/// The smallest distance between a free shape and bodies of the world. Plain data, world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeClearance {
    /// Distance, metres: > 0 apart, 0 touching, < 0 penetrating by that depth.
    pub distance_m: f64,
    /// The body.
    pub body: InstanceId,
    /// Its name.
    pub body_name: String,
    /// Closest point on the shape.
    pub point_on_shape: [f64; 3],
    /// Closest point on the body.
    pub point_on_body: [f64; 3],
}

/// A shape placed in the world: who it belongs to (link index or 0), its pose and the shape.
struct Placed<'a> {
    owner: usize,
    pose: Pose,
    shape: &'a dyn rapier3d::parry::shape::Shape,
    aabb: Aabb,
}

/// The best pair found: distance, query owner, target record, points.
struct Best {
    distance: f32,
    owner: usize,
    record: usize,
    point_query: Vector,
    point_target: Vector,
}

/// Distance between two boxes (0 when they overlap): a lower bound of the shapes' distance.
fn aabb_distance(a: &Aabb, b: &Aabb) -> f32 {
    let gap = (a.mins - b.maxs).max(b.mins - a.maxs).max(Vector::ZERO);
    gap.length()
}

/// Above any distance in a cell: the prediction of the first exact pair test.
const FAR_M: f32 = 1.0e4;

fn closest(queries: &[Placed], targets: &[(usize, Placed)]) -> Option<Best> {
    let mut pairs: Vec<(f32, usize, usize)> = Vec::with_capacity(queries.len() * targets.len());
    for (i, q) in queries.iter().enumerate() {
        for (k, (_, t)) in targets.iter().enumerate() {
            pairs.push((aabb_distance(&q.aabb, &t.aabb), i, k));
        }
    }
    // Stable: equal bounds keep query-then-target order, so results are deterministic.
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<Best> = None;
    for (bound, i, k) in pairs {
        let limit = best.as_ref().map_or(FAR_M, |b| b.distance);
        // Pairs further apart than their boxes cannot beat the best; pairs whose boxes overlap
        // may still penetrate deeper than a penetrating best.
        if bound > 0.0 && bound >= limit {
            break;
        }
        let (q, (record, t)) = (&queries[i], &targets[k]);
        let Ok(Some(c)) = query::contact(&q.pose, q.shape, &t.pose, t.shape, limit.max(0.0)) else {
            continue;
        };
        if best.as_ref().is_none_or(|b| c.dist < b.distance) {
            best = Some(Best {
                distance: c.dist,
                owner: q.owner,
                record: *record,
                point_query: c.point1,
                point_target: c.point2,
            });
        }
    }
    best
}

impl SimWorld {
    /// Where collider `co` is now: its body's pose times its offset. (Rapier moves colliders
    /// with their bodies only when it steps, so after a teleport `Collider::position` lags.)
    pub(crate) fn collider_pose(&self, co: &Collider) -> Pose {
        let body = co
            .parent()
            .and_then(|b| self.bodies.get(b))
            .map(|rb| *rb.position());
        match (body, co.position_wrt_parent()) {
            (Some(body), Some(offset)) => body * *offset,
            _ => *co.position(),
        }
    }

    /// The smallest distance between the collision shapes of `links` of robot `robot`, as it
    /// stands now, and the bodies `others` admits (never the robot's own links). `None` when
    /// there is no pair to measure (no link with a shape, or no body).
    pub fn min_distance(
        &self,
        robot: &str,
        links: &LinkFilter,
        others: &BodyFilter,
    ) -> Result<Option<Clearance>, PhysicsError> {
        let r = self.robot(robot)?;
        let poses: Vec<Option<Pose>> = r
            .body_poses_in(&self.bodies)
            .iter()
            .map(|p| p.as_ref().map(to_pose))
            .collect();
        self.robot_clearance(robot, &poses, links, others)
    }

    /// Like [`Self::min_distance`] with robot `robot` at joint positions `positions` (one per
    /// URDF joint, as [`Self::command_positions`] takes them) instead of where it stands:
    /// for checking a plan against the world. Other bodies are where they are now.
    pub fn min_distance_at(
        &self,
        robot: &str,
        positions: &[f64],
        links: &LinkFilter,
        others: &BodyFilter,
    ) -> Result<Option<Clearance>, PhysicsError> {
        let r = self.robot(robot)?;
        if positions.len() != r.model.joints.len() || positions.iter().any(|q| !q.is_finite()) {
            return Err(PhysicsError::Joint {
                robot: robot.to_string(),
                message: format!(
                    "expected {} finite joint positions, got {:?}",
                    r.model.joints.len(),
                    positions
                ),
            });
        }
        let poses: Vec<Option<Pose>> = r
            .model
            .forward_kinematics(positions)
            .iter()
            .map(|p| Some(to_pose(&(r.world_from_base * p))))
            .collect();
        self.robot_clearance(robot, &poses, links, others)
    }

    /// The smallest distance between `shape` at `world_from_shape` and the bodies `others`
    /// admits.
    pub fn shape_clearance(
        &self,
        shape: &Shape,
        world_from_shape: &Iso3,
        others: &BodyFilter,
    ) -> Result<Option<ShapeClearance>, PhysicsError> {
        let (parry_shape, offset) =
            collider_shape(shape).map_err(|message| PhysicsError::Shape {
                body: "query shape".into(),
                message,
            })?;
        if !(world_from_shape
            .translation
            .vector
            .iter()
            .all(|x| x.is_finite())
            && world_from_shape
                .rotation
                .coords
                .iter()
                .all(|x| x.is_finite()))
        {
            return Err(PhysicsError::Shape {
                body: "query shape".into(),
                message: "its pose is not finite".into(),
            });
        }
        let pose = to_pose(world_from_shape) * offset;
        let aabb = parry_shape.compute_aabb(&pose);
        let queries = [Placed {
            owner: 0,
            pose,
            shape: parry_shape.as_ref(),
            aabb,
        }];
        let targets = self.targets(None, others)?;
        Ok(closest(&queries, &targets).map(|b| ShapeClearance {
            distance_m: f64::from(b.distance),
            body: self.records[b.record].id,
            body_name: self.records[b.record].name.clone(),
            point_on_shape: to_array(b.point_query),
            point_on_body: to_array(b.point_target),
        }))
    }

    /// The smallest distance between `shape` at `world_from_shape` and the fixtures (floor,
    /// tables, bins, conveyors): the static geometry a plan must clear.
    pub fn distance_to_fixtures(
        &self,
        shape: &Shape,
        world_from_shape: &Iso3,
    ) -> Result<Option<ShapeClearance>, PhysicsError> {
        self.shape_clearance(shape, world_from_shape, &BodyFilter::Fixtures)
    }

    fn robot_clearance(
        &self,
        robot: &str,
        link_poses: &[Option<Pose>],
        links: &LinkFilter,
        others: &BodyFilter,
    ) -> Result<Option<Clearance>, PhysicsError> {
        let r = self.robot(robot)?;
        let model = &r.model;
        let index = |name: &str| {
            model.link_index(name).ok_or_else(|| PhysicsError::Unknown {
                what: format!("link of robot {robot:?}"),
                name: name.to_string(),
            })
        };
        let chosen: Vec<usize> = match links {
            LinkFilter::All => (0..model.links.len()).collect(),
            LinkFilter::Named(names) => names.iter().map(|n| index(n)).collect::<Result<_, _>>()?,
            LinkFilter::Subtree(root) => {
                let root = index(root)?;
                let mut inside = vec![false; model.links.len()];
                inside[root] = true;
                for &j in &model.joint_order {
                    let joint = &model.joints[j];
                    inside[joint.child] |= inside[joint.parent];
                }
                (0..model.links.len()).filter(|&l| inside[l]).collect()
            }
        };
        let mut queries = Vec::new();
        for l in chosen {
            let (Some(body), Some(link_pose)) =
                (r.link_bodies[l], link_poses.get(l).copied().flatten())
            else {
                continue;
            };
            let Some(rb) = self.bodies.get(body) else {
                continue;
            };
            for &c in rb.colliders() {
                let Some(co) = self.colliders.get(c) else {
                    continue;
                };
                let pose = link_pose * co.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
                queries.push(Placed {
                    owner: l,
                    pose,
                    shape: co.shape(),
                    aabb: co.shape().compute_aabb(&pose),
                });
            }
        }
        let targets = self.targets(Some(robot), others)?;
        Ok(closest(&queries, &targets).map(|b| Clearance {
            distance_m: f64::from(b.distance),
            link: model.links[b.owner].name.clone(),
            body: self.records[b.record].id,
            body_name: self.records[b.record].name.clone(),
            point_on_link: to_array(b.point_query),
            point_on_body: to_array(b.point_target),
        }))
    }

    /// The colliders of the bodies `filter` admits, with their record index, excluding robot
    /// `exclude`'s links.
    fn targets(
        &self,
        exclude: Option<&str>,
        filter: &BodyFilter,
    ) -> Result<Vec<(usize, Placed<'_>)>, PhysicsError> {
        let own = |class: &BodyClass| matches!(class, BodyClass::RobotLink { robot, .. } if Some(robot.as_str()) == exclude);
        let admitted: Vec<usize> = match filter {
            BodyFilter::Fixtures => (0..self.records.len())
                .filter(|&i| matches!(self.records[i].class, BodyClass::Fixture { .. }))
                .collect(),
            BodyFilter::Parts => (0..self.records.len())
                .filter(|&i| matches!(self.records[i].class, BodyClass::Part { .. }))
                .collect(),
            BodyFilter::AllOthers => (0..self.records.len())
                .filter(|&i| !own(&self.records[i].class))
                .collect(),
            BodyFilter::Named(names) => names
                .iter()
                .map(|n| {
                    self.records
                        .iter()
                        .position(|r| &r.name == n)
                        .ok_or_else(|| PhysicsError::Unknown {
                            what: "body".into(),
                            name: n.clone(),
                        })
                })
                .collect::<Result<_, _>>()?,
            BodyFilter::Ids(ids) => ids
                .iter()
                .map(|id| {
                    self.records
                        .iter()
                        .position(|r| r.id == *id)
                        .ok_or_else(|| PhysicsError::Unknown {
                            what: "body".into(),
                            name: format!("{id:?}"),
                        })
                })
                .collect::<Result<_, _>>()?,
        };
        let mut out = Vec::new();
        for i in admitted {
            if own(&self.records[i].class) {
                continue;
            }
            let Some(rb) = self.bodies.get(self.records[i].handle) else {
                continue;
            };
            for &c in rb.colliders() {
                let Some(co) = self.colliders.get(c) else {
                    continue;
                };
                if !co.is_enabled() {
                    continue;
                }
                let pose = self.collider_pose(co);
                out.push((
                    i,
                    Placed {
                        owner: 0,
                        pose,
                        shape: co.shape(),
                        aabb: co.shape().compute_aabb(&pose),
                    },
                ));
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests;
