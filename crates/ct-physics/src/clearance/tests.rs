use std::sync::Arc;

use ct_types::{Iso3, PartKind, Point3, Shape, Vec3, iso_from_xyz_rpy};

use super::{BodyFilter, LinkFilter};
use crate::PhysicsError;
use crate::test_worlds::{TABLE_TOP, gantry_q, gantry_world};
use crate::world::SimWorld;

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn a_cup_above_a_table_is_as_far_as_its_face_is_high() {
    let mut w = gantry_world(0.0, 15.0, "");
    for (x, y, gap) in [(0.0, 0.0, 0.03), (0.3, -0.2, 0.1234), (-0.5, 0.6, 0.002)] {
        w.set_robot_positions("gantry", &gantry_q(x, y, TABLE_TOP + gap))
            .expect("teleport");
        let c = w
            .min_distance(
                "gantry",
                &LinkFilter::Named(names(&["suction_cup"])),
                &BodyFilter::Named(names(&["table"])),
            )
            .expect("query")
            .expect("a pair");
        assert!((c.distance_m - gap).abs() < 2e-6, "{c:?}");
        assert_eq!(
            (c.link.as_str(), c.body_name.as_str()),
            ("suction_cup", "table")
        );
        assert!(
            (c.point_on_link[2] - (TABLE_TOP + gap)).abs() < 2e-6
                && (c.point_on_body[2] - TABLE_TOP).abs() < 2e-6,
            "{c:?}"
        );
        // Whole robot against every fixture: still the cup over the table.
        let all = w
            .min_distance("gantry", &LinkFilter::All, &BodyFilter::Fixtures)
            .expect("query")
            .expect("a pair");
        assert!(
            (all.distance_m - gap).abs() < 2e-6 && all.link == "suction_cup",
            "{all:?}"
        );
    }
}

#[test]
fn free_shapes_measure_exact_distances_to_the_fixtures() {
    let w = gantry_world(0.0, 15.0, "");
    // The table top spans ±0.7 m at z ∈ [0.36, 0.40]: a ball off its corner is nearest the
    // corner, along a diagonal no axis-aligned test would get right.
    let ball = Shape::Sphere { radius: 0.01 };
    let c = w
        .distance_to_fixtures(&ball, &Iso3::translation(0.75, 0.75, 0.45))
        .expect("query")
        .expect("a pair");
    let expected = (3.0f64 * 0.05 * 0.05).sqrt() - 0.01;
    assert!(
        (c.distance_m - expected).abs() < 2e-6,
        "{c:?} vs {expected}"
    );
    assert!(
        (Vec3::from(c.point_on_body) - Vec3::new(0.7, 0.7, 0.4)).norm() < 1e-5,
        "{c:?}"
    );
    // Penetrating by 1 cm: negative.
    let big = Shape::Sphere { radius: 0.02 };
    let c = w
        .distance_to_fixtures(&big, &Iso3::translation(0.1, -0.2, TABLE_TOP + 0.01))
        .expect("query")
        .expect("a pair");
    assert!((c.distance_m + 0.01).abs() < 2e-6, "{c:?}");
    // A part's hull (5 cm square prism) tilted 30° about x and 20° about z: its lowest vertex
    // decides, at the centimetre scale where parry's GJK ray casts fail.
    let model = PartKind::SquarePrism.model();
    let pose = iso_from_xyz_rpy(
        [0.1, 0.2, TABLE_TOP + 0.05],
        [30f64.to_radians(), 0.0, 20f64.to_radians()],
    );
    let lowest = model
        .mesh
        .positions
        .iter()
        .map(|p| (pose * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).z)
        .fold(f64::INFINITY, f64::min);
    let c = w
        .distance_to_fixtures(&Shape::Mesh(Arc::new(model.mesh.clone())), &pose)
        .expect("query")
        .expect("a pair");
    assert!(
        (c.distance_m - (lowest - TABLE_TOP)).abs() < 2e-6,
        "{c:?} vs {}",
        lowest - TABLE_TOP
    );
    // A box rotated 45° about x: its lowest edge is h_y·√½ + h_z·√½ below the centre.
    let cuboid = Shape::Cuboid {
        half_extents: [0.03, 0.01, 0.02],
    };
    let pose = iso_from_xyz_rpy(
        [-0.2, 0.1, TABLE_TOP + 0.08],
        [45f64.to_radians(), 0.0, 0.0],
    );
    let c = w
        .shape_clearance(&cuboid, &pose, &BodyFilter::Named(names(&["table"])))
        .expect("query")
        .expect("a pair");
    let expected = 0.08 - (0.01 + 0.02) * 0.5f64.sqrt();
    assert!(
        (c.distance_m - expected).abs() < 2e-6,
        "{c:?} vs {expected}"
    );
}

#[test]
fn a_planned_posture_measures_what_the_robot_would_measure_there() {
    let mut w = gantry_world(
        0.0,
        15.0,
        "[[parts]]\nname = \"p\"\nkind = \"cube\"\non = \"table\"\nxy_m = [0.2, 0.1]\n",
    );
    w.step();
    let q = gantry_q(0.21, 0.1, TABLE_TOP + 0.07);
    let planned = w
        .min_distance_at("gantry", &q, &LinkFilter::All, &BodyFilter::Parts)
        .expect("query")
        .expect("a pair");
    w.set_robot_positions("gantry", &q).expect("teleport");
    let there = w
        .min_distance("gantry", &LinkFilter::All, &BodyFilter::Parts)
        .expect("query")
        .expect("a pair");
    assert!(
        (planned.distance_m - there.distance_m).abs() < 1e-6,
        "{planned:?} vs {there:?}"
    );
    // The cup face is 7 cm above the table, the cube's top 4 cm above its base.
    let cube = w.parts()[0].2.translation.vector.z + 0.04;
    assert!(
        (there.distance_m - (TABLE_TOP + 0.07 - cube)).abs() < 2e-6,
        "{there:?}"
    );
    assert_eq!(there.body_name, "p");
}

#[test]
fn unknown_names_and_bad_positions_are_errors() {
    let w = gantry_world(0.0, 15.0, "");
    let e = w
        .min_distance(
            "gantry",
            &LinkFilter::Named(names(&["elbow"])),
            &BodyFilter::Fixtures,
        )
        .expect_err("no such link");
    assert!(
        matches!(&e, PhysicsError::Unknown { name, .. } if name == "elbow"),
        "{e}"
    );
    let e = w
        .min_distance(
            "gantry",
            &LinkFilter::Subtree("wrist".into()),
            &BodyFilter::Fixtures,
        )
        .expect_err("no such link");
    assert!(e.to_string().contains("\"wrist\""), "{e}");
    let e = w
        .min_distance(
            "gantry",
            &LinkFilter::All,
            &BodyFilter::Named(names(&["conveyor"])),
        )
        .expect_err("no such body");
    assert_eq!(e.to_string(), "no body named \"conveyor\" in this world");
    assert!(
        w.min_distance("crane", &LinkFilter::All, &BodyFilter::Fixtures)
            .is_err()
    );
    assert!(
        w.min_distance_at(
            "gantry",
            &[0.0, f64::NAN, 0.0, 0.0],
            &LinkFilter::All,
            &BodyFilter::Fixtures
        )
        .is_err()
    );
    assert!(
        w.min_distance_at("gantry", &[0.0], &LinkFilter::All, &BodyFilter::Fixtures)
            .is_err()
    );
    assert!(
        w.distance_to_fixtures(
            &Shape::Sphere { radius: 0.01 },
            &Iso3::translation(f64::INFINITY, 0.0, 0.0)
        )
        .is_err()
    );
    // No part in the world: nothing to measure.
    assert_eq!(
        w.min_distance("gantry", &LinkFilter::All, &BodyFilter::Parts)
            .expect("query"),
        None
    );
}

/// Every (link collider, body collider) pair measured without pruning.
fn brute_force(w: &SimWorld, robot: &str, root: &str, body: &str) -> f64 {
    let r = w.robot(robot).expect("robot");
    let record = w.records.iter().find(|x| x.name == body).expect("body");
    let inside = {
        let root = r.model.link_index(root).expect("root");
        let mut v = vec![false; r.model.links.len()];
        v[root] = true;
        for &j in &r.model.joint_order {
            let joint = &r.model.joints[j];
            v[joint.child] |= v[joint.parent];
        }
        v
    };
    let mut best = f64::INFINITY;
    for (l, b) in r.link_bodies.iter().enumerate() {
        let Some(b) = b else { continue };
        if !inside[l] {
            continue;
        }
        for &c in w.bodies[*b].colliders() {
            for &t in w.bodies[record.handle].colliders() {
                let (a, o) = (&w.colliders[c], &w.colliders[t]);
                // The same pair query as the pruned search (parry's `contact`): the test is
                // about which pairs the search visits, not about GJK's tolerance on curved
                // shapes (`distance` and `contact` differ by tens of micrometres on cylinders).
                let c = rapier3d::parry::query::contact(&w.collider_pose(a), a.shape(), &w.collider_pose(o), o.shape(), 1.0e4)
                    .expect("supported")
                    .expect("within the prediction");
                best = best.min(f64::from(c.dist).max(0.0));
            }
        }
    }
    best
}

#[test]
fn the_meka_arm_clears_the_conveyor_by_what_every_pair_says() {
    let source = ct_scene::embedded::source();
    let mut spec =
        ct_scene::load_world(&source, "worlds/meka_conveyor.toml".as_ref()).expect("world");
    spec.spawner = None;
    let mut w = SimWorld::build(Arc::new(spec), 1).expect("builds");
    let model = w.robot("meka").expect("meka").model.clone();
    let arm = LinkFilter::Subtree("shoulderupper_RIGHT".into());
    let belt = BodyFilter::Named(names(&["belt"]));
    // The start posture (0.41 m above the belt), then three reaching a few centimetres from
    // the belt or its frame: (shoulder flex, elbow, torso pitch).
    for (j0, j3, torso) in [
        (30f64.to_radians(), 60f64.to_radians(), 0.0),
        (0.4, 0.2, 0.0),
        (1.2, 0.0, 0.6),
        (2.0, 1.8, 0.9),
    ] {
        let q = model
            .positions_from_names([
                ("m3joint_ma10_j0", j0),
                ("m3joint_ma10_j1", 0.17),
                ("m3joint_ma10_j3", j3),
                ("m3joint_mt3_j1", torso),
            ])
            .expect("joints");
        w.set_robot_positions("meka", &q).expect("teleport");
        let c = w
            .min_distance("meka", &arm, &belt)
            .expect("query")
            .expect("a pair");
        let brute = brute_force(&w, "meka", "shoulderupper_RIGHT", "belt");
        assert!(
            (c.distance_m.max(0.0) - brute).abs() < 1e-6,
            "posture {j0} {j3} {torso}: {c:?} vs brute force {brute}"
        );
        let gap = (Vec3::from(c.point_on_link) - Vec3::from(c.point_on_body)).norm();
        assert!(
            c.distance_m <= 0.0 || (gap - c.distance_m).abs() < 1e-5,
            "witness points {gap} apart for a distance {}",
            c.distance_m
        );
    }
}
