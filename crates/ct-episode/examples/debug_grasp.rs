//! Scratch: a grasp at the true pose, in physics.
use std::sync::Arc;
use ct_physics::JointCommand;
fn main() {
    let mut spec = ct_scene::load_world(&ct_scene::FsSource, "worlds/kr16_stereo.toml".as_ref()).unwrap();
    let which: usize = std::env::var("PART").ok().and_then(|v| v.parse().ok()).unwrap_or(0); let keep = spec.parts.remove(which); spec.parts = vec![keep]; if let Ok(k) = std::env::var("KIND") { spec.parts[0].kind = k.parse().unwrap(); }
    let spec = Arc::new(spec);
    let mut w = ct_physics::SimWorld::build(spec.clone(), 1).unwrap();
    w.step_for(0.3);
    let (id, kind, pose, _) = w.parts()[0];
    let model = w.robot("kr16").unwrap().model.clone();
    let chain = ct_control::Chain::new(&model, "base_link", "tcp").unwrap();
    let ik = ct_control::Kr16Ik::new(&chain).unwrap();
    let yaw = pose.rotation.euler_angles().2;
    let top = pose.translation.vector.z + kind.model().height_m;
    let dz: f64 = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(0.016);
    let p = ct_types::Point3::new(pose.translation.vector.x, pose.translation.vector.y, top - dz);
    let closing = ct_types::UnitQuat::from_axis_angle(&ct_types::Vec3::z_axis(), yaw) * ct_types::Vec3::x();
    let grasp = ct_episode::kr16::grasp::top_down_grasp(&p, &closing);
    let home = spec.robots[0].initial_positions.clone();
    let above = ct_types::Iso3::translation(0.0, 0.0, 0.1) * grasp;
    let q_above = ik.solve_nearest(&above, &chain.from_full(&home)).unwrap();
    let q_grasp = ik.solve_nearest(&grasp, &q_above).unwrap();
    let mut full = home.clone(); chain.into_full(&q_above, &mut full);
    let fj = model.joint_index("gripper_finger_left").unwrap();
    full[fj] = 0.04;
    w.set_robot_positions("kr16", &full).unwrap(); w.command_positions("kr16", &full).unwrap();
    w.step_for(0.5);
    chain.into_full(&q_grasp, &mut full);
    w.command_positions("kr16", &full).unwrap();
    w.step_for(1.5);
    let names = |w: &ct_physics::SimWorld| w.contacts().iter().map(|c| format!("{}-{} d {:.4} J {:.4}", w.body_info(c.a).unwrap().0, w.body_info(c.b).unwrap().0, c.distance_m, c.normal_impulse)).collect::<Vec<_>>();
    let tcp = w.link_poses("kr16").unwrap()[model.link_index("tcp").unwrap()];
    let fl = w.link_poses("kr16").unwrap()[model.link_index("finger_left").unwrap()];
    println!("at grasp: tcp z {:.4} finger_left frame z {:.4} (table 0.45, part top {top:.4}) contacts {:?}", tcp.translation.vector.z, fl.translation.vector.z, names(&w));
    w.command_joint("kr16", "gripper_finger_left", JointCommand::Push { velocity: -0.05, effort: std::env::var("EFFORT").ok().and_then(|v| v.parse().ok()).unwrap_or(10.0) }).unwrap();
    let fr = model.joint_index("gripper_finger_right").unwrap();
    for _ in 0..10 { w.step_for(0.1); let (q, v) = w.joint_state("kr16").unwrap(); println!("  closing: left {:.4} right {:.4} v {:.4} part {:?}", q[fj], q[fr], v[fj], w.parts()[0].2.translation.vector.as_slice()); }
    let (q, _) = w.joint_state("kr16").unwrap();
    println!("closed: finger {:.4} contacts {:?}", q[fj], names(&w));
    let mut up = full.clone(); chain.into_full(&q_above, &mut up); up[fj] = q[fj];
    let amj: Vec<usize> = chain.joints.iter().map(|j| j.urdf_index).collect();
    for j in amj { w.command_joint("kr16", &model.joints[j].name, JointCommand::Position(up[j])).unwrap(); }
    for _ in 0..6 { w.step_for(0.05); let (q, _) = w.joint_state("kr16").unwrap(); println!("  lifting: finger {:.4} part z {:.4} {:?}", q[fj], w.parts()[0].2.translation.vector.z, names(&w)); }
    w.step_for(1.2);
    let z = w.parts().into_iter().find(|p| p.0 == id).unwrap().2.translation.vector.z;
    let tcp = w.link_poses("kr16").unwrap()[model.link_index("tcp").unwrap()];
    let (q, _) = w.joint_state("kr16").unwrap();
    println!("lifted part z {:.4} (from {:.4}); tcp z {:.4}; finger {:.4}; contacts {:?}", z, pose.translation.vector.z, tcp.translation.vector.z, q[fj], names(&w));
}
