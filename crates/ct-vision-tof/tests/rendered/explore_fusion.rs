use super::scene::*;
use ct_vision_tof::classifier::{LabelledFeatures, TargetClassifier};
use ct_vision_tof::mlp::{TrainConfig, TrainMode};
use ct_vision_tof::pipeline::*;
use ct_vision_tof::training::training_samples;

#[test]
fn explore_fusion() {
    let mut cfg = TofPipelineConfig::meka_conveyor();
    let k: usize = std::env::var("K").ok().and_then(|v| v.parse().ok()).unwrap_or(16);
    cfg.normals.k = k; if let Ok(t) = std::env::var("T") { cfg.segment.grey_threshold = t.parse().expect("T"); } if let Ok(r) = std::env::var("R") { cfg.features.rsd.radius_m = r.parse().expect("R"); cfg.features.rsd.window_px = (cfg.features.rsd.radius_m / 0.003) as usize; } cfg.normals.search = ct_vision_tof::normals::NeighbourSearch::Grid { half_window: if k > 40 { 5 } else if k > 24 { 4 } else { 3 } };
    let mut samples: Vec<LabelledFeatures> = Vec::new();
    let t0 = std::time::Instant::now();
    let mut ransac_found = 0;
    for seed in 0..40u64 {
        let c = random_cell(seed);
        let (f, calib, sf) = render(&c, seed);
        let p = TofPipeline::new(&calib, &cfg, None).expect("p");
        let s = training_samples(&p, &f, &labels_of(&c, &sf)).expect("samples");
        let scene = p.perceive(&f).expect("perceive");
        let cyl = c.objects.iter().find(|(_, o)| o.kind == ct_types::PartKind::Cylinder).map(|(_, o)| *o).expect("cyl");
        let gt = cylinder_centre_in_camera(&sf, &cyl);
        if let Some(t) = &scene.target { if t.source == TargetSource::Ransac { ransac_found += 1; } if seed > 100 { println!("seed {seed} hand {:?} target err {:.4} h {:.3}", c.hand.is_some(), dist(t.centre, gt), t.height_m);} } else { println!("seed {seed} none {:?}", scene.cylinder_rejections); }
        for x in &s { if seed < 1 { println!("seed {seed} inst {} target {} purity {:.2} f {:?}", x.instance, x.sample.target, x.purity, x.sample.features.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>()); } }
        samples.extend(s.into_iter().map(|s| s.sample));
    }
    println!("{} samples ({} targets) in {:?}; ransac found target in {ransac_found}/40", samples.len(), samples.iter().filter(|s| s.target).count(), t0.elapsed());
    for mode in [TrainMode::Online, TrainMode::Batch] {
        for lr in [0.1, 0.5, 2.0] {
            let tc = TrainConfig { learning_rate: lr, max_epochs: 1000, target_mse: 0.01, mode, seed: 1 };
            let (c, r) = TargetClassifier::train(&samples, cfg.features, &tc).expect("train");
            let correct = samples.iter().filter(|s| (c.score(&s.features).expect("s") > 0.5) == s.target).count();
            println!("{mode:?} lr {lr}: {r:?} train acc {correct}/{}", samples.len());
        }
    }
}

#[test]
fn explore_occlusion() {
    let o = Object { kind: ct_types::PartKind::Cylinder, xy: [0.55, 0.0], yaw: 0.0 };
    for hidden in [0.06, 0.09] {
        let c = cell(&[o], Some(Hand::occluding(o.xy, 0.035, hidden, 0.05, 0.0)), None);
        let (f, calib, sf) = render(&c, 1);
        for (n, bytes) in ct_render::export::export_frame(&sf).expect("export") {
            std::fs::write(format!("/tmp/occ{}_{n}", (hidden * 100.0) as u32), bytes).expect("write");
        }
        let cfg = TofPipelineConfig::meka_conveyor();
        let scene = perceive(&f, &calib, None, &cfg).expect("p");
        println!("hidden {hidden}: target {:?} rej {:?} regions {}", scene.target, scene.cylinder_rejections, scene.regions.len());
    }
}
