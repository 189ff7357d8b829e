//! Collision bookkeeping shared by the cells: contacts of a robot's links with other bodies,
//! and of the part it carries (its payload) with anything but the gripper holding it, counted
//! as events when they start, with the pairs named.
//!
//! A payload is declared with [`Collisions::carry`] when the robot starts to lift it: the
//! contacts it has then are where it lies (the table, the bin floor, neighbours in a heap),
//! not strikes; they are let go once the part is more than [`RELEASE_M`] from them. Any other
//! contact of the payload while the gripper still touches it is a collision of the robot's
//! payload, named `robot/payload <part> - <body>`. A part that has left the gripper (dropped,
//! released) is no longer the robot's payload.

use std::collections::BTreeSet;

use ct_physics::SimWorld;
use ct_types::{BodyClass, InstanceId};

/// Bodies closer than this are touching, metres (Rapier keeps speculative contacts a few
/// millimetres apart).
pub const TOUCH_M: f64 = 1e-3;

/// A normal impulse above this between the payload and a body is a strike even when the
/// shapes are still a speculative step apart, N·s.
pub const STRIKE_IMPULSE_NS: f64 = 1e-6;

/// A payload's contact at the start of the lift is let go once the part is this far from the
/// body, metres (so a part leaving its support does not strike it on the way up).
pub const RELEASE_M: f64 = 5e-3;

/// Collision events of one robot over an episode.
#[derive(Clone, Debug)]
pub struct Collisions {
    robot: String,
    active: BTreeSet<(InstanceId, InstanceId)>,
    /// Contacts that started (a contact that lasts counts once).
    pub events: usize,
    /// `robot/link - body` names of every pair that collided (`robot/payload part - body`
    /// for the carried part).
    pub names: BTreeSet<String>,
    /// The part being carried, if any.
    payload: Option<InstanceId>,
    /// Bodies the payload touched when it was picked up and has not yet left.
    support: BTreeSet<InstanceId>,
    /// What the robot is doing now (set by the cell: `"lift"`, `"transfer"`...), written
    /// beside each event in [`Self::log`].
    pub phase: String,
    /// Every event in order: the phase it happened in and the pair.
    pub log: Vec<(String, String)>,
}

impl Collisions {
    /// Bookkeeping for robot `robot`.
    pub fn new(robot: &str) -> Self {
        Self { robot: robot.to_string(), active: BTreeSet::new(), events: 0, names: BTreeSet::new(), payload: None, support: BTreeSet::new(), phase: String::new(), log: Vec::new() }
    }

    /// The robot now carries `part` (`None`: nothing). Call it when the lift starts: what the
    /// part touches then is its support, not a collision.
    pub fn carry(&mut self, world: &SimWorld, part: Option<InstanceId>) {
        self.payload = part;
        self.support.clear();
        let Some(p) = part else { return };
        for c in world.contacts() {
            if c.distance_m <= TOUCH_M && (c.a == p || c.b == p) {
                let other = if c.a == p { c.b } else { c.a };
                if !self.is_own_link(world, other) {
                    self.support.insert(other);
                }
            }
        }
    }

    /// The bodies `part` touches now but the robot's links: what it lies on. A cell that
    /// takes hold of a part before the lift (a vacuum that pulls it off the floor) passes them
    /// to [`Self::add_supports`] when the lift starts.
    pub fn touching(&self, world: &SimWorld, part: InstanceId) -> BTreeSet<InstanceId> {
        world
            .contacts()
            .iter()
            .filter(|c| c.distance_m <= TOUCH_M && (c.a == part || c.b == part))
            .map(|c| if c.a == part { c.b } else { c.a })
            .filter(|other| !self.is_own_link(world, *other))
            .collect()
    }

    /// Counts `bodies` among the payload's supports too (let go, like the others, once the
    /// part is [`RELEASE_M`] from them).
    pub fn add_supports(&mut self, bodies: &BTreeSet<InstanceId>) {
        if self.payload.is_some() {
            self.support.extend(bodies.iter().copied());
        }
    }

    /// The part being carried.
    pub fn payload(&self) -> Option<InstanceId> {
        self.payload
    }

    fn is_own_link(&self, world: &SimWorld, id: InstanceId) -> bool {
        matches!(world.body_info(id), Some((_, BodyClass::RobotLink { robot, .. })) if *robot == self.robot)
    }

    /// Reads the world's contacts now. A contact of link `link` with body `other` is not a
    /// collision when `allowed(link, other)` says so (the gripper on the part it grasps).
    pub fn update(&mut self, world: &SimWorld, allowed: impl Fn(&str, InstanceId) -> bool) {
        let mut now = BTreeSet::new();
        let contacts = world.contacts();
        let mut held = false;
        for c in &contacts {
            let info = |id| world.body_info(id);
            let (Some((na, ca)), Some((nb, cb))) = (info(c.a), info(c.b)) else { continue };
            let link_of = |class: &BodyClass| match class {
                BodyClass::RobotLink { robot, link } if *robot == self.robot => Some(link.clone()),
                _ => None,
            };
            let (link, other_id, other_name) = match (link_of(ca), link_of(cb)) {
                (Some(l), None) => (l, c.b, nb),
                (None, Some(l)) => (l, c.a, na),
                _ => continue,
            };
            if c.distance_m > TOUCH_M {
                continue;
            }
            if allowed(&link, other_id) {
                held |= Some(other_id) == self.payload;
                continue;
            }
            let key = if c.a < c.b { (c.a, c.b) } else { (c.b, c.a) };
            now.insert(key);
            if !self.active.contains(&key) {
                self.events += 1;
                let pair = format!("{}/{link} - {other_name}", self.robot);
                self.log.push((self.phase.clone(), pair.clone()));
                self.names.insert(pair);
            }
        }
        if let Some(p) = self.payload {
            self.update_payload(world, &contacts, p, held, &mut now);
        }
        self.active = now;
    }

    /// The payload `p`'s contacts now (`held`: the gripper touches it) into `now`, counting
    /// those that start as collisions.
    fn update_payload(&mut self, world: &SimWorld, contacts: &[ct_physics::Contact], p: InstanceId, held: bool, now: &mut BTreeSet<(InstanceId, InstanceId)>) {
        let touching: Vec<(InstanceId, f64, f64)> = contacts
            .iter()
            .filter(|c| c.a == p || c.b == p)
            .map(|c| (if c.a == p { c.b } else { c.a }, c.distance_m, c.normal_impulse))
            .filter(|(other, _, _)| !self.is_own_link(world, *other))
            .collect();
        // Supports the part has moved away from are let go.
        self.support.retain(|s| touching.iter().any(|(o, d, _)| o == s && *d <= RELEASE_M));
        if !held {
            return;
        }
        for (other, d, impulse) in touching {
            // A carried part that pushes something stays a speculative step ahead of it (the
            // solver acts before the shapes meet): a normal impulse is a strike too.
            if (d > TOUCH_M && impulse <= STRIKE_IMPULSE_NS) || self.support.contains(&other) {
                continue;
            }
            let key = if p < other { (p, other) } else { (other, p) };
            now.insert(key);
            if !self.active.contains(&key) {
                self.events += 1;
                let name = |id| world.body_info(id).map(|(n, _)| n.to_string()).unwrap_or_else(|| format!("body {}", id.0));
                let pair = format!("{}/payload {} - {}", self.robot, name(p), name(other));
                self.log.push((self.phase.clone(), pair.clone()));
                self.names.insert(pair);
            }
        }
    }

    /// The pairs that collided, sorted.
    pub fn pairs(&self) -> Vec<String> {
        self.names.iter().cloned().collect()
    }
}
