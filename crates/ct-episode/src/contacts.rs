//! Collision bookkeeping shared by the cells: contacts of a robot's links with other bodies,
//! counted as events when they start, with the pairs named.

use std::collections::BTreeSet;

use ct_physics::SimWorld;
use ct_types::{BodyClass, InstanceId};

/// Bodies closer than this are touching, metres (Rapier keeps speculative contacts a few
/// millimetres apart).
pub const TOUCH_M: f64 = 1e-3;

/// Collision events of one robot over an episode.
#[derive(Clone, Debug)]
pub struct Collisions {
    robot: String,
    active: BTreeSet<(InstanceId, InstanceId)>,
    /// Contacts that started (a contact that lasts counts once).
    pub events: usize,
    /// `robot/link - body` names of every pair that collided.
    pub names: BTreeSet<String>,
}

impl Collisions {
    /// Bookkeeping for robot `robot`.
    pub fn new(robot: &str) -> Self {
        Self { robot: robot.to_string(), active: BTreeSet::new(), events: 0, names: BTreeSet::new() }
    }

    /// Reads the world's contacts now. A contact of link `link` with body `other` is not a
    /// collision when `allowed(link, other)` says so (the gripper on the part it grasps).
    pub fn update(&mut self, world: &SimWorld, allowed: impl Fn(&str, InstanceId) -> bool) {
        let mut now = BTreeSet::new();
        for c in world.contacts() {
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
            if c.distance_m > TOUCH_M || allowed(&link, other_id) {
                continue;
            }
            let key = if c.a < c.b { (c.a, c.b) } else { (c.b, c.a) };
            now.insert(key);
            if !self.active.contains(&key) {
                self.events += 1;
                self.names.insert(format!("{}/{link} - {other_name}", self.robot));
            }
        }
        self.active = now;
    }

    /// The pairs that collided, sorted.
    pub fn pairs(&self) -> Vec<String> {
        self.names.iter().cloned().collect()
    }
}
