//! The fusion stage: an MLP trained on labelled regions of rendered frames recognises the
//! target when the hand hides too much of it for RANSAC.

use ct_types::PartKind;
use ct_vision_tof::classifier::{LabelledFeatures, TargetClassifier};
use ct_vision_tof::mlp::TrainConfig;
use ct_vision_tof::pipeline::{RegionClass, TargetSource, TofPipeline, TofPipelineConfig};
use ct_vision_tof::training::training_samples;

use super::scene::*;

/// Rendered layouts the classifier is trained on.
const TRAIN_FRAMES: u64 = 60;

/// Labelled regions of the random layouts `seeds` (every frame segmented).
fn samples(seeds: std::ops::Range<u64>, cfg: &TofPipelineConfig) -> Vec<LabelledFeatures> {
    let mut out = Vec::new();
    for seed in seeds {
        let c = random_cell(seed);
        let (f, calib, sf) = render(&c, seed);
        let p = TofPipeline::new(&calib, cfg, None).expect("pipeline");
        out.extend(
            training_samples(&p, &f, &[], &labels_of(&c, &sf))
                .expect("samples")
                .into_iter()
                .map(|s| s.sample),
        );
    }
    out
}

fn trained(cfg: &TofPipelineConfig) -> TargetClassifier {
    let train = samples(0..TRAIN_FRAMES, cfg);
    let (c, report) =
        TargetClassifier::train(&train, cfg.features, &TrainConfig::paper(7)).expect("train");
    let right = train
        .iter()
        .filter(|s| (c.score(&s.features).expect("score") > c.threshold) == s.target)
        .count();
    println!(
        "ACCEPT MLP {}-{}-1 trained on {} regions ({} target) of {TRAIN_FRAMES} frames: {} epochs, MSE {:.4} (converged: {}), training accuracy {right}/{}",
        c.mlp.inputs,
        c.mlp.hidden,
        train.len(),
        train.iter().filter(|s| s.target).count(),
        report.epochs,
        report.mse,
        report.converged,
        train.len()
    );
    c
}

#[test]
fn the_mlp_recognises_the_target_when_the_hand_defeats_ransac() {
    let cfg = TofPipelineConfig::meka_conveyor();
    let classifier = trained(&cfg);
    // Held-out regions of other layouts.
    let test = samples(100..110, &cfg);
    let (mut tp, mut tn, mut fp, mut fneg) = (0, 0, 0, 0);
    for s in &test {
        match (
            classifier.score(&s.features).expect("score") > classifier.threshold,
            s.target,
        ) {
            (true, true) => tp += 1,
            (false, false) => tn += 1,
            (true, false) => fp += 1,
            (false, true) => fneg += 1,
        }
    }
    println!(
        "ACCEPT held-out regions of 10 layouts: {tp} targets and {tn} non-targets right, {fp} non-targets taken for the target, {fneg} targets missed"
    );
    assert!(
        (tp + tn) * 100 >= 85 * test.len(),
        "held-out accuracy {}/{}",
        tp + tn,
        test.len()
    );

    // The palm hides the cylinder's lowest 9.5 cm: RANSAC rejects what is left, the fusion
    // stage finds it.
    let (mut found, mut ransac, mut errors) = (0, 0, Vec::new());
    let n = 8;
    for seed in 0..n {
        use rand::RngExt;
        let mut rng = ct_types::stream_rng(seed, "test/occluded");
        let o = Object {
            kind: PartKind::Cylinder,
            xy: [
                BELT_X_M + rng.random_range(-0.05..0.05),
                rng.random_range(-0.15..0.15),
            ],
            yaw: 0.0,
        };
        let others = [
            Object {
                kind: PartKind::Bottle,
                xy: [BELT_X_M, o.xy[1] - 0.17],
                yaw: 0.0,
            },
            Object {
                kind: PartKind::Cup,
                xy: [BELT_X_M + 0.03, o.xy[1] + 0.17],
                yaw: 0.0,
            },
        ];
        let hand = Hand::occluding(o.xy, 0.035, 0.095, rng.random_range(0.03..0.08), 0.0);
        let c = cell(&[o, others[0], others[1]], Some(hand), None);
        let (f, calib, sf) = render(&c, 50 + seed);
        let p = TofPipeline::new(&calib, &cfg, Some(&classifier)).expect("pipeline");
        let scene = p.perceive(&f).expect("perceive");
        let Some(t) = &scene.target else {
            println!(
                "seed {seed}: no target; regions {:?}",
                scene
                    .regions
                    .iter()
                    .map(|r| (
                        r.pixels,
                        r.score,
                        r.features
                            .iter()
                            .map(|v| (v * 1000.0).round() / 1000.0)
                            .collect::<Vec<_>>()
                    ))
                    .collect::<Vec<_>>()
            );
            continue;
        };
        if t.source == TargetSource::Ransac {
            ransac += 1;
        }
        let e = dist(t.centre, cylinder_centre_in_camera(&sf, &o));
        if e < 0.02 {
            found += 1;
            errors.push(e);
        } else {
            println!(
                "seed {seed}: {:?} target {e:.3} m from the cylinder: {t:?}, rejected {:?}",
                t.source, scene.cylinder_rejections
            );
        }
        if let Some(k) = t.region {
            assert_eq!(scene.regions[k].class, Some(RegionClass::Target));
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
    println!(
        "ACCEPT cylinder with its lowest 9.5 cm behind the palm: located in {found}/{n} frames ({ransac} by RANSAC, the rest by fusion), centre error mean {:.1} mm",
        1e3 * mean
    );
    assert!(found * 4 >= n * 3, "found {found}/{n}");
    assert!(ransac < n, "the occlusion should defeat RANSAC");
}
