//! The bin-picking cell's KR16 with its suction lance: it reaches the bin and the out-tray with
//! the cup pointing down and clear of the bin walls, starts out of the DFD camera's view, and
//! picks a part lying in the bin.

use std::sync::Arc;

use ct_control::{Chain, Kr16Ik};
use ct_physics::{BodyFilter, LinkFilter, Seal, SimWorld};
use ct_scene::WorldSpec;
use ct_types::{Iso3, Shape, TriMesh, UnitQuat, Vec3, na};

fn spec() -> WorldSpec {
    ct_scene::load_world(
        &ct_scene::embedded::source(),
        "worlds/bin_picking.toml".as_ref(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The tcp at `p` (world) with the cup pointing straight down, turned `yaw` about the vertical.
fn cup_down(p: Vec3, yaw: f64) -> Iso3 {
    let down = UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI);
    Iso3::from_parts(
        na::Translation3::from(p),
        UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw) * down,
    )
}

/// The best clearance from the fixtures over every IK solution (and eight yaws of the cup) that
/// puts the tcp at `p` pointing down, and that solution (URDF joint order).
fn best_reach(w: &SimWorld, ik: &Kr16Ik, p: Vec3) -> Option<(f64, Vec<f64>)> {
    let robot = w.robot("kr16").expect("kr16");
    let base_from_world = robot.world_from_base.inverse();
    let mut best: Option<(f64, Vec<f64>)> = None;
    for k in 0..8 {
        let yaw = std::f64::consts::FRAC_PI_4 * f64::from(k);
        for q in ik.solve_all(&(base_from_world * cup_down(p, yaw))) {
            let mut full = vec![0.0; robot.model.joints.len()];
            ik.chain().into_full(&q, &mut full);
            // The arm and tool, not the base (which stands on the floor).
            let c = w
                .min_distance_at(
                    "kr16",
                    &full,
                    &LinkFilter::Subtree("link_1".into()),
                    &BodyFilter::Fixtures,
                )
                .expect("query")
                .expect("a pair");
            if best.as_ref().is_none_or(|b| c.distance_m > b.0) {
                best = Some((c.distance_m, full));
            }
        }
    }
    best
}

#[test]
fn the_suction_kr16_reaches_the_bin_floor_and_the_tray_with_the_cup_down_and_clear_of_the_walls() {
    let spec = spec();
    let w = SimWorld::build(Arc::new(spec.clone()), 1).expect("builds");
    let model = &spec.robots[0].model;
    let ik =
        Kr16Ik::new(&Chain::new(model, "base_link", "tcp").expect("chain")).expect("a KR16 arm");
    let (bin, tray) = (&spec.bins[0], &spec.bins[1]);
    let mut targets = Vec::new();
    // The bin floor's centre and corners (5 cm in from the walls), 3 cm above the floor.
    let [x, y, _] = bin.inner_size_m;
    for (u, v) in [
        (0.0, 0.0),
        (1.0, 1.0),
        (1.0, -1.0),
        (-1.0, 1.0),
        (-1.0, -1.0),
    ] {
        targets.push((
            "bin",
            bin.world_from_floor
                * na::Point3::new(u * (x / 2.0 - 0.05), v * (y / 2.0 - 0.05), 0.03),
        ));
    }
    let [x, y, _] = tray.inner_size_m;
    for (u, v) in [(0.0, 0.0), (1.0, 1.0), (-1.0, -1.0)] {
        targets.push((
            "tray",
            tray.world_from_floor
                * na::Point3::new(u * (x / 2.0 - 0.05), v * (y / 2.0 - 0.05), 0.03),
        ));
    }
    for (what, p) in targets {
        let (clearance, q) = best_reach(&w, &ik, p.coords)
            .unwrap_or_else(|| panic!("no IK solution puts the cup down at {what} {p:?}"));
        // The cup's own 3 cm above the floor is the closest any part of the arm comes to a
        // fixture: the lance keeps the wrist and the flange adapter above the walls.
        assert!(
            clearance > 0.03 - 1e-4,
            "{what} {p:?}: the arm comes within {clearance:.4} m of a fixture"
        );
        let tcp = model.forward_kinematics(&q)[model.link_index("tcp").expect("tcp")];
        assert!(
            (tcp.translation.vector - p.coords).norm() < 1e-6
                && (tcp.rotation * Vec3::z()).z < -0.999999,
            "{what}: {tcp:?}"
        );
    }
}

#[test]
fn the_suction_kr16_starts_out_of_the_dfd_cameras_view() {
    let spec = spec();
    let w = SimWorld::build(Arc::new(spec.clone()), 1).expect("builds");
    let sensor = spec.sensor("dfd").expect("dfd");
    let ct_types::sensor::SensorModel::Defocus(d) = &sensor.model else {
        panic!("the bin cell's sensor is a DFD sensor")
    };
    let cam = d.intrinsics();
    // The view pyramid down to 1.3 m from the lens (the floor is 1.26 m below it), as a hull.
    let world_from_sensor = w.sensor_pose(sensor).expect("pose");
    let far = 1.3;
    let (wd, ht) = (f64::from(cam.width) - 0.5, f64::from(cam.height) - 0.5);
    let mut positions = vec![[0.0f32; 3]];
    for (u, v) in [(-0.5, -0.5), (wd, -0.5), (wd, ht), (-0.5, ht)] {
        let p = cam.unproject(u, v, far);
        positions.push([p.x as f32, p.y as f32, p.z as f32]);
    }
    let view = Shape::Mesh(Arc::new(TriMesh {
        positions,
        triangles: vec![
            [0, 1, 2],
            [0, 2, 3],
            [0, 3, 4],
            [0, 4, 1],
            [1, 3, 2],
            [1, 4, 3],
        ],
    }));
    let robot = w.robot("kr16").expect("kr16");
    let links: Vec<String> = robot
        .model
        .links
        .iter()
        .filter(|l| !l.collisions.is_empty())
        .map(|l| format!("kr16/{}", l.name))
        .collect();
    let c = w
        .shape_clearance(&view, &world_from_sensor, &BodyFilter::Named(links))
        .expect("query")
        .expect("a pair");
    assert!(
        c.distance_m > 0.05,
        "the parked arm is {:.3} m from the camera's view ({})",
        c.distance_m,
        c.body_name
    );
    // And the view does reach the bin (the test can fail): the heap's bin is in it.
    let bin = w
        .shape_clearance(
            &view,
            &world_from_sensor,
            &BodyFilter::Named(vec!["bin".into()]),
        )
        .expect("query")
        .expect("a pair");
    assert!(bin.distance_m < 0.0, "{bin:?}");
}

#[test]
fn the_suction_kr16_picks_a_prism_from_the_bin_floor() {
    let mut spec = spec();
    spec.heap = None;
    let bin = spec.bins[0].clone();
    let mut w = SimWorld::build(Arc::new(spec.clone()), 1).expect("builds");
    let at = bin.world_from_floor * Iso3::translation(0.08, -0.05, 0.0005);
    let id = w
        .add_part(ct_types::PartKind::TrianglePrism, &at, "prism")
        .expect("adds");
    w.step_for(0.3);
    let top = bin.world_from_floor.translation.vector.z + ct_types::parts::PRISM_THICKNESS_M;
    let centre = w.parts()[0].2.translation.vector;
    let ik = Kr16Ik::new(&Chain::new(&spec.robots[0].model, "base_link", "tcp").expect("chain"))
        .expect("a KR16 arm");
    let chain = ik.chain().clone();
    let (q0, _) = w.joint_state("kr16").expect("kr16");
    let solve = |z: f64, from: &[f64]| -> Vec<f64> {
        let q = ik
            .solve_nearest(
                &cup_down(Vec3::new(centre.x, centre.y, z), 0.0),
                &chain.from_full(from),
            )
            .expect("reachable");
        let mut full = from.to_vec();
        chain.into_full(&q, &mut full);
        full
    };
    // 5 cm above the part, then down to 2 mm above its top with the vacuum on, then up.
    let above = solve(top + 0.05, &q0);
    w.set_robot_positions("kr16", &above).expect("teleport");
    w.command_positions("kr16", &above).expect("hold");
    w.set_suction("kr16", true).expect("cup");
    w.step_for(0.3);
    assert_eq!(w.suction_state("kr16").expect("cup").seal, Seal::Gap);
    let down = solve(top + 0.002, &above);
    w.command_positions("kr16", &down).expect("down");
    w.step_for(1.0);
    let s = w.suction_state("kr16").expect("cup");
    assert!(s.sealed && s.body == Some(id), "{s:?}");
    w.command_positions("kr16", &above).expect("up");
    w.step_for(1.5);
    let s = w.suction_state("kr16").expect("cup");
    let z = w.parts()[0].2.translation.vector.z;
    assert!(
        s.sealed && z > bin.world_from_floor.translation.vector.z + 0.045,
        "the prism is at z = {z}: {s:?}"
    );
    assert_eq!(w.check_finite(), Ok(()));
}
