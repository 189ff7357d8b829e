use super::scene::*;
use ct_vision_tof::cloud::PointCloud;
use ct_vision_tof::frame::Rays;
use ct_vision_tof::plane::Plane;

#[test]
fn diag_belt() {
    let c = cell(&[], None, None);
    let (f, calib, sf) = render(&c, 1);
    let rays = Rays::new(&calib);
    let up = sf.ground_truth.world_from_camera.inverse_transform_vector(&ct_types::Vec3::z());
    let inst = sf.ground_truth.instance.as_slice();
    let belt_id = c.snapshot.bodies.iter().find(|b| b.name == "belt").expect("belt").id.0;
    let gt = sf.ground_truth.range_m.as_ref().expect("range").as_slice();
    let d = f.distance.as_slice();
    for (name, src) in [("measured", d), ("truth", gt)] {
        for maxr in [0.85f32, 0.95, 1.1] {
            let cloud = PointCloud::from_pixels(176, 144, (0..176 * 144).filter(|&i| inst[i] == belt_id && src[i] > 0.0 && src[i] < maxr).map(|i| { let r = rays.at(i); (i, [r[0] * src[i], r[1] * src[i], r[2] * src[i]]) }));
            let ids: Vec<u32> = (0..cloud.len() as u32).collect();
            let p = Plane::fit(&cloud, &ids).expect("fit");
            let n = p.normal;
            let angle = (n[0] * up.x + n[1] * up.y + n[2] * up.z).clamp(-1.0, 1.0).acos().to_degrees();
            println!("{name} max {maxr}: {} pts angle {angle:.2}", cloud.len());
        }
    }
}

#[test]
fn diag_belt_pipeline() {
    use ct_vision_tof::pipeline::*;
    for n_obj in [0usize, 1, 4] {
        let objs = [Object { kind: ct_types::PartKind::Cylinder, xy: [0.55, 0.0], yaw: 0.0 }, Object { kind: ct_types::PartKind::Block, xy: [0.55, 0.15], yaw: 0.0 }, Object { kind: ct_types::PartKind::Bottle, xy: [0.55, -0.15], yaw: 0.0 }, Object { kind: ct_types::PartKind::Cup, xy: [0.55, 0.25], yaw: 0.0 }];
        let c = cell(&objs[..n_obj], None, None);
        let (f, calib, sf) = render(&c, 1);
        let up = sf.ground_truth.world_from_camera.inverse_transform_vector(&ct_types::Vec3::z());
        let p = TofPipeline::new(&calib, &TofPipelineConfig::meka_conveyor(), None).expect("p");
        let d = p.depth_stage(&f).expect("d");
        let b = d.belt.expect("belt");
        let n = b.plane.normal;
        let angle = (n[0] * up.x + n[1] * up.y + n[2] * up.z).clamp(-1.0, 1.0).acos().to_degrees();
        let inst = sf.ground_truth.instance.as_slice();
        let inl = ct_vision_tof::plane::inliers(&d.cloud, None, &b.plane, 0.02, 90.0);
        let mut hist = std::collections::BTreeMap::new();
        for &i in &inl { *hist.entry(inst[d.cloud.pixel[i as usize] as usize]).or_insert(0) += 1; }
        println!("{n_obj} objects: angle {angle:.2} inliers by instance {hist:?}; cloud {}", d.cloud.len());
    }
}
