//! Our URDFs against the real third-party ones in `../shared/reference/` (skipped, with a
//! message, where that directory is absent): the reference files load, and our kinematics
//! equal theirs.

use celltwin_scenarios::{pose_error, robot, shared_or_skip};
use ct_scene::{FsSource, JointKind, RobotModel, load_robot};
use ct_types::{Shape, stream_rng};
use rand::RngExt;

fn reference(path: &str) -> Option<RobotModel> {
    let shared = shared_or_skip(path)?;
    Some(load_robot(&FsSource, &shared.join("reference").join(path)).unwrap_or_else(|e| panic!("{e}")))
}

/// Random joint vectors within the limits of `model`'s moving joints (continuous: ±π).
fn random_positions(model: &RobotModel, rng: &mut ct_types::SimRng) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| match (j.kind, j.limits) {
            (JointKind::Fixed, _) | (_, None) => 0.0,
            (JointKind::Continuous, _) => rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            (_, Some(l)) => rng.random_range(l.lower..=l.upper),
        })
        .collect()
}

#[test]
fn the_reference_urdfs_load_with_their_gazebo_and_transmission_elements() {
    let Some(kr16) = reference("kuka_kr16/urdf/kr16_2.urdf") else { return };
    assert_eq!(kr16.actuated_joints().len(), 6);
    // The seven collision STLs are read; the .dae visuals are skipped with a warning each.
    let meshes = kr16.links.iter().flat_map(|l| &l.collisions).filter(|c| matches!(c.shape, Shape::Mesh(_))).count();
    assert_eq!(meshes, 7);
    assert_eq!(kr16.warnings.iter().filter(|w| w.message.contains(".dae")).count(), 7);

    let Some(uta) = reference("meka/meka_description/robots/uta.urdf") else { return };
    assert_eq!(uta.links.len(), 32);
    assert!(uta.warnings.iter().any(|w| w.field == "<transmission>"), "{:?}", uta.warnings);
    assert!(uta.warnings.iter().any(|w| w.field.contains("m3joint_ma10_j5") && w.field.contains("<dynamics>")), "the repeated <dynamics> is reported");
    let collision_meshes = uta.links.iter().flat_map(|l| &l.collisions).filter(|c| matches!(c.shape, Shape::Mesh(_))).count();
    assert_eq!(collision_meshes, 27);
}

#[test]
fn our_kr16_forward_kinematics_equal_kr16_2_urdf() {
    let Some(theirs) = reference("kuka_kr16/urdf/kr16_2.urdf") else { return };
    let ours = robot("robots/kr16/kr16.urdf");
    let names = ["joint_a1", "joint_a2", "joint_a3", "joint_a4", "joint_a5", "joint_a6"];
    let links = ["link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "tool0"];
    let mut rng = stream_rng(1, "kr16-fk");
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..100 {
        let q_theirs = random_positions(&theirs, &mut rng);
        let named: Vec<(&str, f64)> = names.iter().map(|n| (*n, q_theirs[theirs.joint_index(n).expect("joint")])).collect();
        let q_ours = ours.positions_from_names(named.iter().copied()).expect("our joints");
        let q_theirs = theirs.positions_from_names(named.iter().copied()).expect("their joints");
        let (fk_ours, fk_theirs) = (ours.forward_kinematics(&q_ours), theirs.forward_kinematics(&q_theirs));
        for l in links {
            let a = fk_ours[ours.link_index(l).expect("our link")];
            let b = fk_theirs[theirs.link_index(l).expect("their link")];
            let (dt, dr) = pose_error(&a, &b);
            worst = (worst.0.max(dt), worst.1.max(dr));
        }
    }
    assert!(worst.0 < 1e-6 && worst.1 < 1e-6, "worst translation {} m, rotation {} rad", worst.0, worst.1);
}

#[test]
fn our_meka_arm_from_upper_to_palm_equals_uta_urdf() {
    let Some(theirs) = reference("meka/meka_description/robots/uta.urdf") else { return };
    let ours = robot("robots/meka/meka.urdf");
    let arm: Vec<String> = (0..7).map(|i| format!("m3joint_ma10_j{i}")).collect();
    let links = ["shoulderupper_RIGHT", "shoulderpitch_RIGHT", "bicep_RIGHT", "elbowclevis_RIGHT", "wrist_RIGHT", "w_differential_RIGHT", "handmount_RIGHT", "palm"];
    let mut rng = stream_rng(1, "meka-fk");
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..100 {
        let q = random_positions(&ours, &mut rng);
        let named: Vec<(&str, f64)> = arm.iter().map(|n| (n.as_str(), q[ours.joint_index(n).expect("joint")])).collect();
        let fk_ours = ours.forward_kinematics(&ours.positions_from_names(named.iter().copied()).expect("ours"));
        let fk_theirs = theirs.forward_kinematics(&theirs.positions_from_names(named.iter().copied()).expect("theirs"));
        let upper = |m: &RobotModel, fk: &[ct_types::Iso3]| fk[m.link_index("upper").expect("upper")];
        for l in links {
            let a = upper(&ours, &fk_ours).inverse() * fk_ours[ours.link_index(l).expect("our link")];
            let b = upper(&theirs, &fk_theirs).inverse() * fk_theirs[theirs.link_index(l).expect("their link")];
            let (dt, dr) = pose_error(&a, &b);
            worst = (worst.0.max(dt), worst.1.max(dr));
        }
    }
    assert!(worst.0 < 1e-6 && worst.1 < 1e-6, "worst translation {} m, rotation {} rad", worst.0, worst.1);
}

#[test]
fn our_meka_torso_follows_uta_with_the_slave_joint() {
    let Some(theirs) = reference("meka/meka_description/robots/uta.urdf") else { return };
    let ours = robot("robots/meka/meka.urdf");
    for j1 in [-0.2, 0.0, 0.4, 0.9] {
        let q_ours = ours.positions_from_names([("m3joint_mt3_j0", 0.3), ("m3joint_mt3_j1", j1)]).expect("ours");
        // uta.urdf has no <mimic>: set the slave by hand.
        let q_theirs = theirs.positions_from_names([("m3joint_mt3_j0", 0.3), ("m3joint_mt3_j1", j1), ("m3joint_slave_mt3_j2", j1)]).expect("theirs");
        let a = ours.forward_kinematics(&q_ours)[ours.link_index("upper").expect("upper")];
        let b = theirs.forward_kinematics(&q_theirs)[theirs.link_index("upper").expect("upper")];
        // Ours stands on a 1 m pedestal from the floor; uta.urdf puts the pan plate 1 m above its world link.
        let (dt, dr) = pose_error(&a, &b);
        assert!(dt < 1e-9 && dr < 1e-9, "j1 = {j1}: {dt} m, {dr} rad");
    }
}

#[test]
fn our_kr16_collision_boxes_envelope_the_real_links() {
    let Some(theirs) = reference("kuka_kr16/urdf/kr16_2.urdf") else { return };
    let ours = robot("robots/kr16/kr16.urdf");
    for name in ["base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6"] {
        let aabb_of = |m: &RobotModel| {
            let mut b = ct_types::Aabb::empty();
            for c in &m.links[m.link_index(name).expect("link")].collisions {
                let mesh = c.shape.to_trimesh().transformed(&c.link_from_shape);
                let a = mesh.aabb();
                b.grow(a.min);
                b.grow(a.max);
            }
            b
        };
        let (mine, real) = (aabb_of(&ours), aabb_of(&theirs));
        for k in 0..3 {
            assert!(mine.min[k] <= real.min[k] + 1e-4 && mine.max[k] >= real.max[k] - 1e-4, "{name} axis {k}: ours {mine:?} does not hold the real link {real:?}");
        }
    }
}
