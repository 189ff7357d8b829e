//! Vacuum suction cups as forces: every step the vacuum is on, ray casts from the cup's lip
//! test whether it seals on one part; a sealed cup pulls that part towards itself with
//! `ΔP·π·r²` (and itself, through its link, with the opposite force), and contact with the
//! cup's collision shape holds the part there. Nothing is welded, jointed or teleported: a
//! part that tilts or slides off the lip breaks the seal and falls.
//!
//! The cup frame is the cup link's frame (see [`ct_scene::SuctionSpec`]): the lip centred on
//! its origin, the cup axis its `+z`, pointing out of the face.
//!
//! The seal test casts a ray along the axis from the lip's centre and from each rim point,
//! starting a centimetre behind the lip (inside the cup's own shape, which the rays ignore
//! like every other shape of the robot): the cup seals when every ray hits the same part
//! within the seal distance of the lip and every surface normal there is within the seal
//! angle of the axis. Rays are cast exactly (`raycast`), on candidates from Rapier's broad
//! phase.
//!
//! The vacuum pulls at the centre ray's hit point along `-axis`; the reaction acts on the cup
//! link at the lip's centre (Rapier's multibodies take external forces on their links into
//! their generalized forces, so the arm's drives feel the part's weight and inertia, not the
//! vacuum). Under the 19 N pull a held 50 g part sinks about 4.3 mm into the cup's collision
//! shape (the world's 120 Hz contacts are that soft under a 39 g load) and stays square to it
//! (tilt < 0.1°) with [`HELD_PART_PGS_ITERATIONS`]; read the sink as the bellows contracting
//! under vacuum. [`SuctionState::max_gap_m`] reports it (≈ −0.0043).

use ct_scene::SuctionSpec;
use ct_types::{BodyClass, InstanceId};
use rapier3d::prelude::*;

use crate::convert::to_array;
use crate::error::PhysicsError;
use crate::raycast;
use crate::world::SimWorld;

/// How far behind the lip the seal rays start, metres: inside the cup's own shape (which the
/// rays ignore), so that a part pressed into the lip (about 4 mm under the vacuum's pull) is
/// still in front of them.
const RAY_BACKOFF_M: f32 = 0.010;

/// Extra solver (PGS) iterations per substep for the island of a held part. The vacuum's
/// pull (19 N on a 50 g part, 39 g) against the lip contact is a stiff pair of forces; with the
/// world's 4 iterations the part rocks on the lip (measured: up to 15°, and a cube was
/// shaken off), with 8 more it sits square (tilt < 0.1°). Only the held part's island (the part and the robot) pays for them.
const HELD_PART_PGS_ITERATIONS: usize = 8;

/// Why a cup holds, or does not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seal {
    /// The vacuum is off.
    Off,
    /// Every lip ray found the same part, close enough and square enough: the cup pulls it.
    Sealed,
    /// At least one lip ray found no surface within the seal distance (an edge, a notch, a
    /// part too far away).
    Gap,
    /// The lip rays found more than one body (straddling two parts).
    Straddles,
    /// The lip is on something that is not a part (a bin floor, a table, another robot).
    NotAPart,
    /// The surface under the lip is tilted beyond the seal angle somewhere.
    Tilted,
}

/// What a robot's suction cup is doing: the seal tested at the start of the last step and the
/// force applied during it. Plain data.
#[derive(Clone, Debug, PartialEq)]
pub struct SuctionState {
    /// Whether the vacuum is on.
    pub on: bool,
    /// Whether the cup sealed (then `body` is the part it pulls).
    pub sealed: bool,
    /// The part the cup holds.
    pub body: Option<InstanceId>,
    /// Vacuum pull on the part, N (0 unless sealed).
    pub force_n: f64,
    /// The seal test's verdict.
    pub seal: Seal,
    /// Lip rays (centre and rim) that found a surface within the seal distance.
    pub rays_hit: usize,
    /// Lip rays cast.
    pub rays: usize,
    /// Largest lip-to-surface gap along the axis over the rays, metres, when every ray found a
    /// surface (negative: the surface is pressed into the lip).
    pub max_gap_m: Option<f64>,
    /// Largest angle between a surface normal and the cup axis over the rays, degrees, when
    /// every ray found a surface.
    pub max_tilt_deg: Option<f64>,
    /// Where the vacuum pulls the part (the centre ray's hit), world frame, when sealed.
    pub seal_point: Option<[f64; 3]>,
}

impl SuctionState {
    fn off() -> Self {
        Self {
            on: false,
            sealed: false,
            body: None,
            force_n: 0.0,
            seal: Seal::Off,
            rays_hit: 0,
            rays: 0,
            max_gap_m: None,
            max_tilt_deg: None,
            seal_point: None,
        }
    }
}

/// One robot's cup in the world.
#[derive(Debug)]
pub(crate) struct SuctionCup {
    /// Index of the robot in `SimWorld::robots`.
    pub robot: usize,
    pub spec: SuctionSpec,
    /// The cup link's body.
    pub cup_body: RigidBodyHandle,
    /// Every body of the robot (sorted): the seal rays ignore them.
    pub robot_bodies: Vec<RigidBodyHandle>,
    pub on: bool,
    pub state: SuctionState,
    /// Bodies carrying the vacuum forces applied last step (part, cup), to clear next step.
    pub applied: Option<(RigidBodyHandle, RigidBodyHandle)>,
    /// Factor on the pull (1 as specified; a vacuum loss lowers it).
    pub force_scale: f64,
}

impl SuctionCup {
    pub(crate) fn new(
        robot: usize,
        spec: SuctionSpec,
        link_bodies: &[Option<RigidBodyHandle>],
        robot_name: &str,
    ) -> Result<Self, PhysicsError> {
        let cup_body = link_bodies
            .get(spec.link_index)
            .copied()
            .flatten()
            .ok_or_else(|| PhysicsError::Joint {
                robot: robot_name.to_string(),
                message: format!("suction link {:?} has no body in the multibody", spec.link),
            })?;
        let mut robot_bodies: Vec<RigidBodyHandle> =
            link_bodies.iter().flatten().copied().collect();
        robot_bodies.sort_by_key(|h| h.into_raw_parts());
        Ok(Self {
            robot,
            spec,
            cup_body,
            robot_bodies,
            on: false,
            state: SuctionState::off(),
            applied: None,
            force_scale: 1.0,
        })
    }
}

/// The lip sample points in the cup frame: the centre, then `n` points on the rim.
fn lip_points(radius: f32, n: usize) -> Vec<Vector> {
    let mut points = Vec::with_capacity(n + 1);
    points.push(Vector::ZERO);
    for k in 0..n {
        let a = std::f32::consts::TAU * k as f32 / n as f32;
        points.push(Vector::new(radius * a.cos(), radius * a.sin(), 0.0));
    }
    points
}

impl SimWorld {
    /// Switches robot `robot`'s vacuum on or off. Takes effect at the next step; off releases
    /// at once (no blow-off delay is modelled).
    pub fn set_suction(&mut self, robot: &str, on: bool) -> Result<(), PhysicsError> {
        let cup = self.cup_index(robot)?;
        self.suction[cup].on = on;
        Ok(())
    }

    /// Scales robot `robot`'s vacuum pull by `factor` from the next step on (1: as specified;
    /// a vacuum loss, a leak). The seal test is unchanged: a cup that seals but pulls too
    /// weakly lets its part go by physics, not by decree.
    pub fn set_suction_force_scale(&mut self, robot: &str, factor: f64) -> Result<(), PhysicsError> {
        let cup = self.cup_index(robot)?;
        self.suction[cup].force_scale = factor.clamp(0.0, 1.0);
        Ok(())
    }

    /// What robot `robot`'s suction cup did in the last step.
    pub fn suction_state(&self, robot: &str) -> Result<SuctionState, PhysicsError> {
        Ok(self.suction[self.cup_index(robot)?].state.clone())
    }

    fn cup_index(&self, robot: &str) -> Result<usize, PhysicsError> {
        let r = self
            .robots
            .iter()
            .position(|r| r.name == robot)
            .ok_or_else(|| PhysicsError::UnknownRobot(robot.to_string()))?;
        self.suction
            .iter()
            .position(|c| c.robot == r)
            .ok_or_else(|| PhysicsError::NoSuction(robot.to_string()))
    }

    /// Tests every cup's seal on the current state and sets this step's vacuum forces.
    pub(crate) fn update_suction(&mut self) {
        for c in 0..self.suction.len() {
            if let Some((part, cup)) = self.suction[c].applied.take() {
                for h in [part, cup] {
                    if let Some(rb) = self.bodies.get_mut(h) {
                        rb.reset_forces(false);
                        rb.reset_torques(false);
                        rb.set_additional_pgs_iterations(0);
                    }
                }
            }
            let state = if self.suction[c].on {
                self.test_seal(&self.suction[c])
            } else {
                SuctionState::off()
            };
            if let (true, Some(id), Some(point)) = (state.sealed, state.body, state.seal_point) {
                let cup = &self.suction[c];
                let (cup_body, force) = (cup.cup_body, (cup.spec.holding_force_n() * cup.force_scale) as f32);
                let part = self.records.iter().find(|r| r.id == id).map(|r| r.handle);
                let cup_pose = self.bodies.get(cup_body).map(|rb| *rb.position());
                if let (Some(part), Some(cup_pose)) = (part, cup_pose) {
                    let axis = cup_pose.rotation * Vector::Z;
                    if let Some(rb) = self.bodies.get_mut(part) {
                        rb.set_additional_pgs_iterations(HELD_PART_PGS_ITERATIONS);
                        rb.add_force_at_point(
                            -axis * force,
                            Vector::new(point[0] as f32, point[1] as f32, point[2] as f32),
                            true,
                        );
                    }
                    // The reaction on the cup link: Rapier's multibodies take external forces
                    // on their links into their generalized forces.
                    if let Some(rb) = self.bodies.get_mut(cup_body) {
                        rb.add_force_at_point(axis * force, cup_pose.translation, true);
                    }
                    self.suction[c].applied = Some((part, cup_body));
                }
            }
            self.suction[c].state = state;
        }
    }

    /// The seal test of `cup` on the current state: candidates from the broad phase (its boxes
    /// as of the last step, loosened by Rapier's prediction margin), exact ray casts on their
    /// shapes where their bodies are now.
    fn test_seal(&self, cup: &SuctionCup) -> SuctionState {
        let spec = &cup.spec;
        let Some(cup_pose) = self.bodies.get(cup.cup_body).map(|rb| *rb.position()) else {
            return SuctionState::off();
        };
        let axis = cup_pose.rotation * Vector::Z;
        let own = |_: ColliderHandle, co: &Collider| {
            co.parent().is_none_or(|b| {
                cup.robot_bodies
                    .binary_search_by_key(&b.into_raw_parts(), |h| h.into_raw_parts())
                    .is_err()
            })
        };
        let filter = QueryFilter::default().predicate(&own);
        let query = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            filter,
        );
        let reach = RAY_BACKOFF_M + spec.seal_distance_m as f32;
        let points = lip_points(spec.cup_radius_m as f32, spec.rim_points);
        let rays: Vec<Ray> = points
            .iter()
            .map(|p| Ray::new(cup_pose.transform_point(*p) - axis * RAY_BACKOFF_M, axis))
            .collect();
        // Candidates from the broad phase, then exact casts (see `raycast`).
        let span = Aabb::from_points(rays.iter().flat_map(|r| [r.origin, r.point_at(reach)]));
        let candidates: Vec<(ColliderHandle, &Collider, Pose)> = query
            .intersect_aabb_conservative(span)
            .map(|(h, co)| (h, co, self.collider_pose(co)))
            .collect();
        let (mut hit, mut first_body, mut straddles, mut not_part) = (0usize, None, false, false);
        let (mut max_gap, mut max_tilt, mut centre) = (f64::NEG_INFINITY, 0.0f64, None);
        for (k, ray) in rays.iter().enumerate() {
            let nearest = candidates
                .iter()
                .filter_map(|(h, co, pose)| {
                    raycast::cast(co.shape(), pose, ray, reach).map(|(t, n)| (t, n, *h))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let Some((toi, normal, collider)) = nearest else {
                continue;
            };
            hit += 1;
            let body = self.colliders.get(collider).and_then(|c| c.parent());
            match (first_body, body) {
                (None, Some(b)) => first_body = Some(b),
                (Some(a), Some(b)) if a != b => straddles = true,
                (_, None) => not_part = true,
                _ => {}
            }
            let is_part = body
                .and_then(|b| self.record_of_body.get(&b))
                .is_some_and(|&i| matches!(self.records[i].class, BodyClass::Part { .. }));
            not_part |= !is_part;
            max_gap = max_gap.max(f64::from(toi - RAY_BACKOFF_M));
            // A ray that starts inside the surface has no normal: count it as fully tilted.
            let cos = f64::from(-normal.dot(axis));
            let tilt = if normal.length_squared() > 0.5 {
                cos.clamp(-1.0, 1.0).acos().to_degrees()
            } else {
                90.0
            };
            max_tilt = max_tilt.max(tilt);
            if k == 0 {
                centre = Some(to_array(ray.point_at(toi)));
            }
        }
        let all = hit == points.len();
        let seal = if !all {
            Seal::Gap
        } else if straddles {
            Seal::Straddles
        } else if not_part {
            Seal::NotAPart
        } else if max_tilt > spec.seal_angle_deg {
            Seal::Tilted
        } else {
            Seal::Sealed
        };
        let sealed = seal == Seal::Sealed;
        let body = if sealed {
            first_body
                .and_then(|b| self.record_of_body.get(&b))
                .map(|&i| self.records[i].id)
        } else {
            None
        };
        SuctionState {
            on: true,
            sealed,
            body,
            force_n: if sealed { spec.holding_force_n() } else { 0.0 },
            seal,
            rays_hit: hit,
            rays: points.len(),
            max_gap_m: all.then_some(max_gap),
            max_tilt_deg: all.then_some(max_tilt),
            seal_point: if sealed { centre } else { None },
        }
    }
}

#[cfg(test)]
mod tests;
