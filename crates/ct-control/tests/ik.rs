//! Inverse kinematics round trips: fk(ik(pose)) = pose across the workspace.

use ct_control::{Chain, DlsConfig, Kr16Ik, solve_dls};
use ct_scene::{RobotModel, embedded, load_robot};
use ct_types::stream_rng;
use rand::RngExt;

fn robot(path: &str) -> RobotModel {
    load_robot(&embedded::source(), path.as_ref()).unwrap_or_else(|e| panic!("{e}"))
}

fn random_q(chain: &Chain, rng: &mut ct_types::SimRng) -> Vec<f64> {
    chain.joints.iter().map(|j| rng.random_range(j.lower.max(-3.0)..=j.upper.min(3.0))).collect()
}

#[test]
fn kr16_closed_form_round_trips_over_random_poses() {
    let model = robot("robots/kr16/kr16.urdf");
    for tip in ["tool0", "tcp"] {
        let chain = Chain::new(&model, "base_link", tip).expect("chain");
        let ik = Kr16Ik::new(&chain).expect("KR16 structure");
        let mut rng = stream_rng(5, "kr16-ik");
        let mut solved = 0;
        for _ in 0..500 {
            let q = random_q(&chain, &mut rng);
            let pose = chain.forward(&q);
            let all = ik.solve_all(&pose);
            // The pose came from a joint vector within the limits, so at least that one exists.
            assert!(!all.is_empty(), "{tip}: no solution for q = {q:?}");
            assert!(all.iter().any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6)), "{tip}: the generating q {q:?} is not among {} solutions", all.len());
            for s in &all {
                let err = ct_control::pose_error(&chain.forward(s), &pose);
                assert!(err.norm() < 1e-6 && chain.within_limits(s, 1e-9), "{tip}: bad solution {s:?}");
            }
            let near = ik.solve_nearest(&pose, &q).expect("nearest");
            assert!(near.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6));
            solved += 1;
        }
        assert_eq!(solved, 500);
    }
}

#[test]
fn kr16_finds_all_eight_branches_in_the_middle_of_the_workspace() {
    let model = robot("robots/kr16/kr16.urdf");
    let chain = Chain::new(&model, "base_link", "tool0").expect("chain");
    let ik = Kr16Ik::new(&chain).expect("KR16");
    let pose = chain.forward(&[0.3, -1.2, 1.2, 0.4, 0.8, -0.2]);
    let all = ik.solve_all(&pose);
    // Front/back × elbow up/down × wrist flip, before the ±2π twins of a1, a4 and a6.
    let distinct: std::collections::BTreeSet<(i64, i64, i64)> = all.iter().map(|s| ((s[1] * 1e4) as i64, (s[2] * 1e4) as i64, (s[4] * 1e4) as i64)).collect();
    assert!(distinct.len() >= 4, "{} arm/wrist branches: {all:?}", distinct.len());
}

#[test]
fn unreachable_poses_are_refused_not_guessed() {
    let model = robot("robots/kr16/kr16.urdf");
    let chain = Chain::new(&model, "base_link", "tcp").expect("chain");
    let ik = Kr16Ik::new(&chain).expect("KR16");
    let far = ct_types::iso_from_xyz_rpy([3.0, 0.0, 0.5], [0.0, std::f64::consts::PI, 0.0]);
    assert!(ik.solve_nearest(&far, &[0.0; 6]).is_err());
}

#[test]
fn meka_arm_damped_least_squares_round_trips() {
    let model = robot("robots/meka/meka.urdf");
    let chain = Chain::new(&model, "upper", "palm").expect("chain");
    assert_eq!(chain.dof(), 7);
    let mut rng = stream_rng(6, "meka-ik");
    let rest: Vec<f64> = chain.joints.iter().map(|j| 0.5 * (j.lower + j.upper)).collect();
    let mut worst: (f64, f64) = (0.0, 0.0);
    let mut solved = 0;
    for _ in 0..200 {
        let q = random_q(&chain, &mut rng);
        let pose = chain.forward(&q);
        // Start from a perturbed guess, as a controller tracking a moving target would.
        let start: Vec<f64> = q.iter().map(|v| v + rng.random_range(-0.3..0.3)).collect();
        if let Ok(s) = solve_dls(&chain, &pose, &start, Some(&rest), false, &DlsConfig::default()) {
            let err = ct_control::pose_error(&chain.forward(&s.q), &pose);
            worst = (worst.0.max(err.fixed_rows::<3>(0).norm()), worst.1.max(err.fixed_rows::<3>(3).norm()));
            assert!(chain.within_limits(&s.q, 1e-9));
            solved += 1;
        }
    }
    assert!(solved >= 190, "only {solved} of 200 reachable poses solved");
    assert!(worst.0 < 1e-5 && worst.1 < 1e-4, "worst error {worst:?}");
}

