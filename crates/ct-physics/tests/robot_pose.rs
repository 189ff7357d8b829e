//! A robot stands where its world file puts it: its links' bodies in physics agree with the
//! forward kinematics through its base pose (which planning, clearance checks and the start
//! overlap check use). Until this was fixed the multibody's root stayed at the origin
//! whatever the pose, so physics and planning disagreed, and a world that raised the robot
//! over its bin (found by the `world_build` fuzz target) passed the start check and then
//! exploded inside Rapier.

use std::sync::Arc;

use ct_physics::{BodyFilter, LinkFilter, SimWorld};

/// `worlds/bin_picking.toml` with its robot's pose replaced by `pose`.
fn bin_world_with_robot_at(pose: &str) -> ct_scene::WorldSpec {
    let mut source = ct_scene::embedded::source();
    let text = String::from_utf8(ct_scene::Source::read(&source, "worlds/bin_picking.toml".as_ref()).expect("embedded")).expect("utf-8");
    let text = text.replacen("pose = { xyz = [0.0, 0.0, 0.0] }", pose, 1);
    source.insert("worlds/moved.toml", text.into_bytes());
    ct_scene::load_world(&source, "worlds/moved.toml".as_ref()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_links_stand_where_the_base_pose_and_the_joints_put_them() {
    let spec = bin_world_with_robot_at("pose = { xyz = [-0.3, 0.2, 0.15], rpy_deg = [0.0, 0.0, 30.0] }");
    let world = SimWorld::build(Arc::new(spec), 7).unwrap_or_else(|e| panic!("{e}"));
    let fk = world.link_poses("kr16").expect("robot");
    let snapshot = world.snapshot();
    let mut compared = 0;
    for (link, pose) in world.robot("kr16").expect("robot").model.links.iter().zip(&fk) {
        let Some(body) = snapshot.body_named(&format!("kr16/{}", link.name)) else { continue };
        let offset = (body.world_from_body.translation.vector - pose.translation.vector).norm();
        assert!(offset < 1e-4, "{}: the body is {offset} m from where the kinematics put it", link.name);
        assert!(body.world_from_body.rotation.angle_to(&pose.rotation) < 1e-4, "{}", link.name);
        compared += 1;
    }
    assert!(compared >= 7, "only {compared} links compared");
    // And the clearance the planner measures at the initial joints is what physics has.
    let initial = world.spec().robots[0].initial_positions.clone();
    let planned = world.min_distance_at("kr16", &initial, &LinkFilter::All, &BodyFilter::Fixtures).expect("query").expect("pair");
    let physical = world.min_distance("kr16", &LinkFilter::All, &BodyFilter::Fixtures).expect("query").expect("pair");
    assert!((planned.distance_m - physical.distance_m).abs() < 1e-4, "{planned:?} vs {physical:?}");
}

#[test]
fn a_robot_raised_into_its_cell_is_refused_or_steps_without_diverging() {
    // The fuzz find: the robot 1 m up, the bin under it, the tray's stand raised to its arm.
    let text = include_str!("fuzz_found/robot_raised_over_bin.toml");
    let mut source = ct_scene::embedded::source();
    source.insert("worlds/found.toml", text.as_bytes().to_vec());
    let spec = ct_scene::load_world(&source, "worlds/found.toml".as_ref()).unwrap_or_else(|e| panic!("{e}"));
    match SimWorld::build(Arc::new(spec), 7) {
        Err(e) => assert!(e.to_string().contains("starts inside"), "{e}"),
        Ok(mut world) => {
            for _ in 0..240 {
                world.step();
            }
            world.check_finite().unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
