//! The planned paths of a KR16 pick checked before it is executed, for both cells that pick
//! with the KR16: the arm and tool on the way to the grasp, then — from the lift on — the arm
//! and the part it carries, against what the cell knows ([`KnownScene`]: the fixtures and the
//! other objects perceived, at their perceived poses; the carried part is what perception
//! made of it). The bin cell checks over the bin, down the normal, up out of the bin, over the
//! tray and down to the release; the KR16 stereo cell the approach, the descent with the
//! fingers open, and the lift.
//!
//! Paths are sampled at most [`STEP_M`] of tool travel apart (joint moves: of the farthest
//! point of the carried part or the arm, bounded by the reach), and the exact distance is
//! taken at every sample, so a path cleared at every sample by more than half a step is clear
//! all along. A body the carried part touches where it lies (closer than the payload
//! clearance at the grasp: the floor, a neighbour, a wall it leans on) is its support: the lift
//! may not bring it closer, and must leave it by the payload clearance before the lift ends.

use ct_control::Kr16Ik;
use ct_physics::LinkFilter;
use ct_types::{InstanceId, Iso3, Shape};

use crate::known_scene::KnownScene;

/// Greatest tool travel between two samples of a path, metres.
pub(crate) const STEP_M: f64 = 0.005;
/// Farthest any point of the arm or the carried part gets from the base, metres (the KR16's
/// reach plus the lance and a part), for the joint moves' sampling.
const REACH_M: f64 = 1.9;
/// The first link of the arm the checks measure from (the base stands on the floor).
pub(crate) const ARM_ROOT: &str = "link_1";

/// The carried part: its convex pieces and its pose in the tool frame.
#[derive(Clone, Debug)]
pub(crate) struct Payload {
    /// Convex pieces in the part frame.
    pub pieces: Vec<(Iso3, Shape)>,
    /// The part in the tool frame (the recognised pose, seen from the cup at the grasp).
    pub tool_from_part: Iso3,
    /// What the cell takes it for (`class/face`).
    pub label: String,
}

/// What a path check found so far: the least clearances and what they were measured to.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PathClearance {
    /// Least distance of the arm and tool to a known body but the target, metres.
    pub arm_m: f64,
    /// Least distance of the carried part to a known body it does not lie on, metres.
    pub payload_m: f64,
}

impl Default for PathClearance {
    fn default() -> Self {
        Self { arm_m: f64::INFINITY, payload_m: f64::INFINITY }
    }
}

impl PathClearance {
    /// The least of both, metres.
    pub fn min_m(&self) -> f64 {
        self.arm_m.min(self.payload_m)
    }
}

/// A check of one candidate plan.
pub(crate) struct Checker<'a> {
    pub ik: &'a Kr16Ik,
    pub known: &'a KnownScene,
    /// The robot's joint positions the chain's are written into (the other joints as now).
    pub q_full: &'a [f64],
    /// World pose of the robot base.
    pub world_from_base: Iso3,
    /// The target part's stand-in (never measured to: it is what the cup goes to and carries).
    pub target: Option<InstanceId>,
    /// Least clearance of the arm, metres.
    pub arm_margin_m: f64,
    /// Least clearance of the carried part, metres.
    pub payload_margin_m: f64,
}

/// The state of a payload check: supports not yet left, with their distance at the grasp.
#[derive(Clone, Debug, Default)]
pub(crate) struct Supports {
    pub near: Vec<(InstanceId, f64)>,
}

impl Checker<'_> {
    fn skip(&self) -> Vec<InstanceId> {
        self.target.into_iter().collect()
    }

    /// The arm at chain joints `q`, and the payload with the tool at `tool` (base frame):
    /// `Err` names what would be struck.
    fn sample(&self, q: &[f64], tool: &Iso3, payload: Option<&Payload>, supports: Option<&mut Supports>, found: &mut PathClearance, phase: &str) -> Result<(), String> {
        let mut full = self.q_full.to_vec();
        self.ik.chain().into_full(q, &mut full);
        let skip = self.skip();
        if let Some((d, body, link)) = self.known.robot_clearance(&full, &LinkFilter::Subtree(ARM_ROOT.into()), &skip)? {
            found.arm_m = found.arm_m.min(d);
            if d < self.arm_margin_m {
                return Err(format!("{phase}: the arm's {link} would come within {:.1} mm of {} (needs {:.1} mm)", d * 1e3, self.known.name_of(body), self.arm_margin_m * 1e3));
            }
        }
        let Some(p) = payload else { return Ok(()) };
        let world_from_part = self.world_from_base * tool * p.tool_from_part;
        let mut supports = supports;
        for (body, d) in self.known.part_distances(&p.pieces, &world_from_part, &skip)? {
            if let Some(s) = supports.as_deref_mut() {
                if let Some(k) = s.near.iter().position(|(b, _)| *b == body) {
                    // A support: the lift may not press further into it, and leaves it once
                    // the part is the payload clearance away.
                    let start = s.near[k].1;
                    if d < start - 0.5 * STEP_M.min(self.payload_margin_m) {
                        return Err(format!("{phase}: the carried {} would press into {} it lies on ({:.1} mm, from {:.1} mm)", p.label, self.known.name_of(body), d * 1e3, start * 1e3));
                    }
                    if d >= self.payload_margin_m {
                        s.near.remove(k);
                    }
                    continue;
                }
            }
            found.payload_m = found.payload_m.min(d);
            if d < self.payload_margin_m {
                return Err(format!("{phase}: the carried {} would come within {:.1} mm of {} (needs {:.1} mm)", p.label, d * 1e3, self.known.name_of(body), self.payload_margin_m * 1e3));
            }
        }
        Ok(())
    }

    /// The supports of the payload with the tool at the grasp `tool`: known bodies nearer
    /// than the payload clearance.
    pub fn supports(&self, tool: &Iso3, payload: &Payload) -> Result<Supports, String> {
        let world_from_part = self.world_from_base * tool * payload.tool_from_part;
        let near = self.known.part_distances(&payload.pieces, &world_from_part, &self.skip())?.into_iter().filter(|(_, d)| *d < self.payload_margin_m).collect();
        Ok(Supports { near })
    }

    /// A straight tool line from `from` to `to` (base frame, IK from `q_from`): the chain's
    /// joints at its end, or what it would strike (or that it is out of reach).
    pub fn line(&self, from: &Iso3, to: &Iso3, q_from: &[f64; 6], payload: Option<&Payload>, mut supports: Option<&mut Supports>, found: &mut PathClearance, phase: &str) -> Result<[f64; 6], String> {
        let length = (to.translation.vector - from.translation.vector).norm();
        let n = ((length / STEP_M).ceil() as usize).max(1);
        let mut q = *q_from;
        for k in 0..=n {
            let s = k as f64 / n as f64;
            let pose = from.lerp_slerp(to, s);
            q = self.ik.solve_nearest(&pose, &q).map_err(|_| format!("{phase}: the straight move is out of reach"))?;
            self.sample(&q, &pose, payload, supports.as_deref_mut(), found, phase)?;
        }
        Ok(q)
    }

    /// A joint move from `q_from` to `q_to` (straight in joint space, as
    /// `ct_control::JointTrajectory` plans it).
    pub fn joint_move(&self, q_from: &[f64; 6], q_to: &[f64; 6], payload: Option<&Payload>, found: &mut PathClearance, phase: &str) -> Result<(), String> {
        let widest = q_from.iter().zip(q_to).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let n = ((widest * REACH_M / STEP_M).ceil() as usize).max(1);
        for k in 0..=n {
            let s = k as f64 / n as f64;
            let q: Vec<f64> = q_from.iter().zip(q_to).map(|(a, b)| a + (b - a) * s).collect();
            let tool = self.ik.chain().forward(&q);
            self.sample(&q, &tool, payload, None, found, phase)?;
        }
        Ok(())
    }

    /// After the lift: every support must have been left.
    pub fn left_supports(&self, supports: &Supports, payload: &Payload, phase: &str) -> Result<(), String> {
        match supports.near.first() {
            None => Ok(()),
            Some((body, _)) => Err(format!("{phase}: the carried {} would still be within {:.1} mm of {} at the end of the lift", payload.label, self.payload_margin_m * 1e3, self.known.name_of(*body))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::known_scene::part_pieces;
    use ct_control::Chain;
    use ct_types::{PartKind, Point3, UnitQuat, Vec3};

    /// The bin world's known scene, its arm's IK, its joints at rest, the base pose.
    fn setup() -> (KnownScene, Kr16Ik, Vec<f64>, Iso3) {
        let spec = ct_scene::load_world(&ct_scene::embedded::source(), "worlds/bin_picking.toml".as_ref()).expect("bin world");
        let robot = &spec.robots[0];
        let chain = Chain::new(&robot.model, crate::binpick::cell::BASE_LINK, crate::binpick::cell::TCP_LINK).expect("chain");
        let ik = Kr16Ik::new(&chain).expect("ik");
        let known = KnownScene::new(&spec, &robot.name).expect("known scene");
        (known, ik, vec![0.0; robot.model.joints.len()], robot.world_from_base)
    }

    /// The cup pointing down at `xyz` (world frame, the bin cell's base is the world origin).
    fn down_at(xyz: [f64; 3]) -> Iso3 {
        Iso3::from_parts(Point3::new(xyz[0], xyz[1], xyz[2]).coords.into(), UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI))
    }

    #[test]
    fn a_carried_part_moved_through_the_bin_wall_is_refused_and_lifted_clear_is_not() {
        let (known, ik, q_full, world_from_base) = setup();
        let checker = Checker { ik: &ik, known: &known, q_full: &q_full, world_from_base, target: None, arm_margin_m: 0.004, payload_margin_m: 0.006 };
        // A cube (5 cm) hanging from the cup, its top face at the cup's lip; the bin's inner
        // floor is at z 0.40, its walls at y ±0.20 and 0.20 m high.
        let payload = Payload { pieces: part_pieces(PartKind::Cube), tool_from_part: Iso3::from_parts(Vec3::new(0.0, 0.0, PartKind::Cube.model().height_m).into(), UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)), label: "cube/top".into() };
        let start = down_at([1.1, 0.12, 0.52]);
        let q0 = ik.solve_nearest(&start, &[0.0, -1.2, 1.4, 0.0, 1.2, 0.0]).expect("reachable");
        let mut found = PathClearance::default();
        // Sideways at this height drags the part through the wall at y = 0.20.
        let through = checker.line(&start, &down_at([1.1, 0.30, 0.52]), &q0, Some(&payload), None, &mut found, "the sideways move");
        let e = through.expect_err("a path through the wall must be refused");
        assert!(e.contains("carried cube/top") && e.contains("bin"), "{e}");
        // Straight up over the rim first, then sideways, is clear.
        let mut found = PathClearance::default();
        let up = down_at([1.1, 0.12, 0.75]);
        let q = checker.line(&start, &up, &q0, Some(&payload), None, &mut found, "up").expect("straight up is clear");
        checker.line(&up, &down_at([1.1, 0.30, 0.75]), &q, Some(&payload), None, &mut found, "over the wall").expect("over the wall is clear");
        assert!(found.payload_m >= 0.006 && found.payload_m < 0.10, "{found:?}");
    }

    #[test]
    fn a_lift_that_stays_against_a_wall_does_not_leave_its_support() {
        let (known, ik, q_full, world_from_base) = setup();
        let checker = Checker { ik: &ik, known: &known, q_full: &q_full, world_from_base, target: None, arm_margin_m: 0.004, payload_margin_m: 0.006 };
        let payload = Payload { pieces: part_pieces(PartKind::Cube), tool_from_part: Iso3::from_parts(Vec3::new(0.0, 0.0, PartKind::Cube.model().height_m).into(), UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)), label: "cube/top".into() };
        // A cube lying on the floor 2 mm from the wall at y = 0.20.
        let h = PartKind::Cube.model().height_m;
        let y = 0.2 - 0.002 - h / 2.0;
        let grasp = down_at([1.1, y, 0.40 + h]);
        let q0 = ik.solve_nearest(&grasp, &[0.0, -1.2, 1.4, 0.0, 1.2, 0.0]).expect("reachable");
        let supports = checker.supports(&grasp, &payload).expect("supports");
        assert_eq!(supports.near.len(), 1, "the bin (floor and wall) is its support: {supports:?}");
        let mut found = PathClearance::default();
        let mut s = supports.clone();
        let up = down_at([1.1, y, 0.40 + h + 0.06]);
        checker.line(&grasp, &up, &q0, Some(&payload), Some(&mut s), &mut found, "the lift").expect("straight up does not press into the wall");
        assert!(checker.left_supports(&s, &payload, "the lift").is_err(), "2 mm from the wall it has not left the bin");
        let mut s = supports;
        let away = down_at([1.1, y - 0.012, 0.40 + h + 0.06]);
        checker.line(&grasp, &away, &q0, Some(&payload), Some(&mut s), &mut found, "the lift").expect("up and away");
        checker.left_supports(&s, &payload, "the lift").expect("up and away leaves the wall");
    }
}
