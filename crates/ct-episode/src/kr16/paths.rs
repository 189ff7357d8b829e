//! The KR16 stereo cell's grasp, planned and checked before it runs. Candidates: the jaws
//! closing across the object's narrowest width, then across it at right angles when they open
//! wide enough, each on both IK branches (the nearer first). Each candidate's approach (a
//! joint move from where the arm is), descent (fingers open) and lift (fingers closed, the
//! object carried) are checked with [`crate::path_check`] against what the cell knows: the
//! table of its world file and every object it perceived — the convex hull of the rays of
//! its outline between the table plane and the plane at its stereo height, which holds the
//! object whatever its shape — never the parts' true poses. The first clear candidate runs;
//! none: the pick is `unreachable`, naming what each candidate would strike.

use ct_control::Kr16Ik;
use ct_scene::WorldSpec;
use ct_types::{CameraIntrinsics, Iso3, Point3, Shape, TriMesh, Vec3};
use ct_vision::descriptor::Observation;

use super::cell::{FINGER_JOINT, Kr16Cell};
use crate::pipeline::Kr16Grasp;
use super::grasp::top_down_grasp;
use crate::known_scene::KnownScene;
use crate::path_check::{Checker, PathClearance, Payload};

/// The mimic finger, set with the leader for the checks.
const MIMIC_FINGER_JOINT: &str = "gripper_finger_right";
/// The widest the jaws open (each finger from the centre), metres.
pub(crate) const MAX_OPENING_M: f64 = 0.05;
/// How far each finger opens beyond the object's half width, metres.
pub(crate) const OPENING_BEYOND_M: f64 = 0.015;
/// Height assumed for an object whose height stereo did not measure, metres (the tallest
/// workpiece is 3 cm).
const UNKNOWN_HEIGHT_M: f64 = 0.04;
/// Outline points kept per object for its hull.
const HULL_POINTS: usize = 48;

/// What the plan needs of the cell: its world, its arm, its estimated camera pose and its
/// grasp settings.
pub(crate) struct CellGeometry<'a> {
    pub world: &'a WorldSpec,
    pub robot: &'a str,
    pub ik: &'a Kr16Ik,
    /// The hand–eye estimate.
    pub base_from_camera: Iso3,
    pub world_from_base: Iso3,
    /// The table top as installed, base frame.
    pub table_top_in_base: Iso3,
    pub grasp: &'a Kr16Grasp,
}

impl<'a> CellGeometry<'a> {
    /// The prepared cell's.
    pub fn of(cell: &'a Kr16Cell) -> Self {
        Self { world: &cell.world, robot: &cell.robot, ik: &cell.ik, base_from_camera: cell.base_from_camera, world_from_base: cell.world_from_base, table_top_in_base: cell.table_top_in_base, grasp: &cell.pipeline.grasp }
    }
}

/// A checked grasp, ready to execute.
#[derive(Clone, Debug)]
pub(crate) struct PlannedGrasp {
    /// The tool at the grasp, base frame.
    pub grasp: Iso3,
    /// The chain's joints above it.
    pub q_above: [f64; 6],
    /// Finger opening for the descent, metres per finger.
    pub opening: f64,
    /// The least clearances the check measured along its paths.
    pub clearance: PathClearance,
    /// Candidates refused before it.
    pub refused: usize,
}

/// The convex hull (as its points, world frame) that holds object `obs`: the rays of its
/// outline pixels cut by the table plane and by the plane at its stereo height above it.
/// `None` for an outline of fewer than three pixels or rays that miss the table.
pub(crate) fn object_hull(obs: &Observation, intrinsics: &CameraIntrinsics, cell: &CellGeometry<'_>) -> Option<Vec<[f64; 3]>> {
    let boundary = &obs.blob.boundary;
    if boundary.len() < 3 {
        return None;
    }
    let height = obs.depth.as_ref().and_then(|d| d.height_m).unwrap_or(UNKNOWN_HEIGHT_M).clamp(0.005, 0.10);
    let table = &cell.table_top_in_base;
    let normal = table.rotation * Vec3::z();
    let origin = Point3::from(cell.base_from_camera.translation.vector);
    let step = boundary.len().div_ceil(HULL_POINTS).max(1);
    let mut points = Vec::new();
    for b in boundary.iter().step_by(step) {
        let through = cell.base_from_camera * intrinsics.unproject(f64::from(b[0]), f64::from(b[1]), 1.0);
        let dir = through - origin;
        let along = dir.dot(&normal);
        if along.abs() < 1e-9 {
            return None;
        }
        for h in [0.0, height] {
            let s = (Point3::from(table.translation.vector) + normal * h - origin).dot(&normal) / along;
            if s <= 0.0 {
                return None;
            }
            let p = cell.world_from_base * (origin + dir * s);
            points.push([p.x, p.y, p.z]);
        }
    }
    Some(points)
}

/// The object's width along `dir` (a unit image direction), pixels.
fn width_along(obs: &Observation, dir: [f64; 2]) -> f64 {
    let proj = obs.blob.boundary.iter().map(|b| f64::from(b[0]) * dir[0] + f64::from(b[1]) * dir[1]);
    let (lo, hi) = proj.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
    (hi - lo).max(0.0)
}

/// What [`plan_grasp`] needs of the episode.
pub(crate) struct GraspRequest<'a> {
    pub cell: CellGeometry<'a>,
    /// Every object perceived in the frame, and which one is to be picked.
    pub observations: &'a [Observation],
    pub chosen: usize,
    pub intrinsics: &'a CameraIntrinsics,
    /// The grasp point, base frame.
    pub grasp_point: Point3,
    /// Across the narrowest width: its direction in the image and the width in pixels.
    pub narrow_dir_px: [f64; 2],
    /// Pixels to metres at the object's depth.
    pub metres_per_px: f64,
    /// The robot's joints now (every URDF joint) and the chain's.
    pub q_full: &'a [f64],
    pub start: &'a [f64],
}

/// Plans the pick of `req.chosen` (see the module documentation): the first clear
/// candidate, or why none is.
pub(crate) fn plan_grasp(req: &GraspRequest<'_>) -> Result<Result<PlannedGrasp, String>, String> {
    let cell = &req.cell;
    let model = &cell.world.robots.iter().find(|r| r.name == cell.robot).ok_or("no robot")?.model;
    let mut known = KnownScene::new(cell.world, cell.robot)?;
    let mut target = None;
    let mut target_hull = Vec::new();
    for (i, obs) in req.observations.iter().enumerate() {
        let Some(hull) = object_hull(obs, req.intrinsics, cell) else { continue };
        let label = format!("object {} seen at ({:.0}, {:.0}) px", obs.blob.index, obs.blob.centroid_px[0], obs.blob.centroid_px[1]);
        let id = known.add_obstacle(&hull, &label)?;
        if i == req.chosen {
            target = Some(id);
            target_hull = hull;
        }
    }
    let fingers = [FINGER_JOINT, MIMIC_FINGER_JOINT].map(|n| model.joint_index(n));
    let with_fingers = |opening: f64| {
        let mut q = req.q_full.to_vec();
        for j in fingers.iter().flatten() {
            q[*j] = opening;
        }
        q
    };
    let start: [f64; 6] = req.start.try_into().map_err(|_| "a chain of six joints")?;
    let g = cell.grasp;
    let narrow = req.narrow_dir_px;
    let across = [-narrow[1], narrow[0]];
    let mut reasons = Vec::new();
    let mut refused = 0;
    for dir_px in [narrow, across] {
        let obs = &req.observations[req.chosen];
        let half_width = width_along(obs, dir_px) * req.metres_per_px / 2.0;
        let opening = half_width + OPENING_BEYOND_M;
        if opening > MAX_OPENING_M {
            reasons.push(format!("across ({:.2}, {:.2}) px the object is {:.0} mm wide, wider than the jaws open", dir_px[0], dir_px[1], half_width * 2e3));
            continue;
        }
        let closing = cell.base_from_camera.rotation * Vec3::new(dir_px[0], dir_px[1], 0.0);
        // Both IK branches, the nearer first.
        let mut branches: Vec<(Iso3, [f64; 6], f64)> = Vec::new();
        for sign in [1.0, -1.0] {
            let grasp = top_down_grasp(&req.grasp_point, &(closing * sign));
            let above = Iso3::translation(0.0, 0.0, g.approach_m) * grasp;
            if let Ok(q) = cell.ik.solve_nearest(&above, &start) {
                let cost: f64 = q.iter().zip(&start).map(|(a, b)| (a - b).powi(2)).sum();
                branches.push((grasp, q, cost));
            }
        }
        branches.sort_by(|a, b| a.2.total_cmp(&b.2));
        if branches.is_empty() {
            reasons.push("no IK solution above the part".to_string());
        }
        let open = with_fingers(opening);
        let closed = with_fingers(half_width.max(0.0));
        for (grasp, q_above, _) in branches {
            let mut found = PathClearance::default();
            let approach = Checker { ik: &cell.ik, known: &known, q_full: &open, world_from_base: cell.world_from_base, target: None, arm_margin_m: g.clearance_m, payload_margin_m: g.payload_clearance_m };
            let lift = Checker { q_full: &closed, target, ..approach };
            let above = Iso3::translation(0.0, 0.0, g.approach_m) * grasp;
            let lifted = Iso3::translation(0.0, 0.0, g.lift_m) * grasp;
            let payload = Payload { pieces: vec![(Iso3::identity(), Shape::Mesh(std::sync::Arc::new(TriMesh { positions: target_hull.iter().map(|p| p.map(|v| v as f32)).collect(), triangles: Vec::new() })))], tool_from_part: grasp.inverse() * cell.world_from_base.inverse(), label: "object".into() };
            let checked = (|| {
                approach.joint_move(&start, &q_above, None, &mut found, "the approach")?;
                let q_grasp = approach.line(&above, &grasp, &q_above, None, None, &mut found, "the descent with the fingers open")?;
                if target_hull.is_empty() {
                    lift.line(&grasp, &lifted, &q_grasp, None, None, &mut found, "the lift")?;
                } else {
                    let mut supports = lift.supports(&grasp, &payload)?;
                    lift.line(&grasp, &lifted, &q_grasp, Some(&payload), Some(&mut supports), &mut found, "the lift")?;
                    lift.left_supports(&supports, &payload, "the lift")?;
                }
                Ok::<(), String>(())
            })();
            match checked {
                Ok(()) => return Ok(Ok(PlannedGrasp { grasp, q_above, opening, clearance: found, refused })),
                Err(why) => {
                    refused += 1;
                    reasons.push(why);
                }
            }
        }
    }
    Ok(Err(format!("no collision-free, reachable grasp could be planned ({} candidates): {}", refused, reasons.join("; "))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kr16::cell::{BASE_LINK, TCP_LINK};
    use crate::kr16::grasp::min_width;
    use ct_control::Chain;
    use ct_types::Image;
    use ct_types::sensor::SensorModel;
    use ct_vision::segment::{BBox, Blob};

    struct Setup {
        spec: WorldSpec,
        ik: Kr16Ik,
        intrinsics: CameraIntrinsics,
        world_from_camera: Iso3,
        grasp: Kr16Grasp,
    }

    fn setup() -> Setup {
        let spec = ct_scene::load_world(&ct_scene::embedded::source(), "worlds/kr16_stereo.toml".as_ref()).expect("kr16 world");
        let chain = Chain::new(&spec.robots[0].model, BASE_LINK, TCP_LINK).expect("chain");
        let ik = Kr16Ik::new(&chain).expect("ik");
        let sensor = spec.sensors.iter().find(|s| matches!(s.model, SensorModel::Stereo(_))).expect("stereo").clone();
        let SensorModel::Stereo(stereo) = &sensor.model else { unreachable!() };
        Setup { intrinsics: stereo.intrinsics(), world_from_camera: sensor.mount_from_sensor, spec, ik, grasp: Kr16Grasp::default() }
    }

    /// What the camera sees of a box `size` (x, y, height) centred at table point `(x, y)`:
    /// the outline of its projected corners, as segmentation gives it (one pixel apart).
    fn seen_box(s: &Setup, index: usize, x: f64, y: f64, size: [f64; 3]) -> Observation {
        let top = s.spec.tables[0].world_from_top;
        let camera_from_world = s.world_from_camera.inverse();
        let mut corners = Vec::new();
        for (dx, dy, z) in [(-1.0, -1.0, 0.0), (1.0, -1.0, 0.0), (1.0, 1.0, 0.0), (-1.0, 1.0, 0.0)].iter().flat_map(|&(a, b, _)| [(a, b, 0.0), (a, b, size[2])]) {
            let p = camera_from_world * top * Point3::new(x + dx * size[0] / 2.0, y + dy * size[1] / 2.0, z);
            corners.push(s.intrinsics.project(&p).expect("in front of the camera"));
        }
        // The outline: the corners' hull, walked one pixel at a time.
        let hull = hull_of(&corners);
        let mut boundary = Vec::new();
        for k in 0..hull.len() {
            let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
            let n = ((b[0] - a[0]).hypot(b[1] - a[1]).ceil() as usize).max(1);
            for i in 0..n {
                let t = i as f64 / n as f64;
                boundary.push([(a[0] + (b[0] - a[0]) * t).round() as u32, (a[1] + (b[1] - a[1]) * t).round() as u32]);
            }
        }
        let c = s.intrinsics.project(&(camera_from_world * top * Point3::new(x, y, size[2]))).expect("centre");
        let blob = Blob { index, area_px: 0, centroid_px: c, bbox: BBox { x0: 0, y0: 0, x1: 0, y1: 0 }, perimeter_px: boundary.len(), perimeter_length_px: boundary.len() as f64, boundary, mask: Image::filled(1, 1, false) };
        let depth = ct_vision::depth::ObjectDepth { valid_fraction: 1.0, mean_depth_m: 0.0, median_depth_m: 0.0, highest_point_in_camera: [0.0; 3], centroid_in_camera: [0.0; 3], surround_depth_m: None, height_m: Some(size[2]) };
        Observation { blob, descriptor: Err(ct_vision::VisionError::EmptyImage { what: "test", width: 0, height: 0 }), depth: Some(depth) }
    }

    fn hull_of(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let mut p = points.to_vec();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
        let mut h: Vec<[f64; 2]> = Vec::new();
        for pass in [p.clone(), p.into_iter().rev().collect()] {
            let start = h.len();
            for q in pass {
                while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                    h.pop();
                }
                h.push(q);
            }
            h.pop();
        }
        h
    }

    /// Plans the pick of observation 0 among `seen`, the grasp at its centre (the table frame
    /// point `(x, y)`), 15 mm above the table.
    fn plan(s: &Setup, seen: &[Observation], x: f64, y: f64) -> Result<PlannedGrasp, String> {
        let robot = &s.spec.robots[0];
        let world_from_base = robot.world_from_base;
        let cell = CellGeometry { world: &s.spec, robot: &robot.name, ik: &s.ik, base_from_camera: world_from_base.inverse() * s.world_from_camera, world_from_base, table_top_in_base: world_from_base.inverse() * s.spec.tables[0].world_from_top, grasp: &s.grasp };
        let grasp_point = world_from_base.inverse() * s.spec.tables[0].world_from_top * Point3::new(x, y, 0.015);
        let boundary: Vec<[f64; 2]> = seen[0].blob.boundary.iter().map(|b| [f64::from(b[0]), f64::from(b[1])]).collect();
        let (_, dir) = min_width(&boundary).expect("an outline");
        let depth = (s.world_from_camera.inverse() * s.spec.tables[0].world_from_top * Point3::new(x, y, 0.0)).z;
        let q_full = robot.initial_positions.clone();
        let start = s.ik.chain().from_full(&q_full);
        let req = GraspRequest { cell, observations: seen, chosen: 0, intrinsics: &s.intrinsics, grasp_point, narrow_dir_px: dir, metres_per_px: depth / s.intrinsics.fx, q_full: &q_full, start: &start };
        plan_grasp(&req).expect("the plan runs")
    }

    #[test]
    fn a_neighbour_in_the_jaws_way_turns_the_grasp_and_neighbours_all_round_refuse_it() {
        let s = setup();
        // A 4 × 2.4 cm block, 2 cm high: the jaws close across its 2.4 cm (along table y),
        // each finger opening 1.2 + 1.5 cm from its centre.
        let (x, y) = (-0.12, 0.0);
        let part = [0.04, 0.024, 0.02];
        let alone = plan(&s, &[seen_box(&s, 0, x, y, part)], x, y).expect("a lone block is clear");
        assert_eq!(alone.refused, 0);
        assert!(alone.clearance.arm_m > 0.002 && alone.clearance.arm_m < 0.008, "the finger tips 5 mm over the table: {:?}", alone.clearance);
        // A tall box 2.2 cm beyond the block's side along y: inside the open finger's path.
        let blocker = seen_box(&s, 1, x, y + 0.012 + 0.022 + 0.01, [0.03, 0.02, 0.05]);
        let turned = plan(&s, &[seen_box(&s, 0, x, y, part), blocker.clone()], x, y).expect("the jaws turn to close along x");
        assert!(turned.refused >= 1, "{turned:?}");
        let closing = turned.grasp.rotation * Vec3::y();
        let closing_world = (s.spec.robots[0].world_from_base.rotation * closing).normalize();
        let along_x = (s.spec.tables[0].world_from_top.rotation * Vec3::x()).dot(&closing_world).abs();
        assert!(along_x > 0.95, "the jaws close along the block's length now: {along_x}");
        // Boxes on all four sides: no grasp, and the reason names what would be struck.
        let around = [
            seen_box(&s, 0, x, y, part),
            blocker,
            seen_box(&s, 2, x, y - 0.044, [0.03, 0.02, 0.05]),
            seen_box(&s, 3, x + 0.02 + 0.012 + 0.01, y, [0.02, 0.03, 0.05]),
            seen_box(&s, 4, x - 0.042, y, [0.02, 0.03, 0.05]),
        ];
        let why = plan(&s, &around, x, y).expect_err("no way in");
        assert!(why.starts_with("no collision-free, reachable grasp could be planned"), "{why}");
        assert!(why.contains("object "), "{why}");
    }
}
