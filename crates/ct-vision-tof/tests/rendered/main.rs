//! Tests on frames rendered by ct-render from hand-built cell snapshots.

mod scene;

use ct_types::PartKind;
use ct_vision_tof::belt::*;
use ct_vision_tof::cloud::PointCloud;
use ct_vision_tof::cylinder::*;
use ct_vision_tof::frame::Rays;
use ct_vision_tof::normals::*;
use ct_vision_tof::plane::*;
use scene::*;

#[test]
fn explore() {
    let objs = [Object { kind: PartKind::Cylinder, xy: [0.55, 0.05], yaw: 0.0 }, Object { kind: PartKind::Bottle, xy: [0.52, -0.15], yaw: 0.0 }, Object { kind: PartKind::Cup, xy: [0.58, 0.2], yaw: 0.0 }, Object { kind: PartKind::Block, xy: [0.55, -0.3], yaw: 0.3 }];
    for (hand, objs) in [(Some(Hand::palm([0.45, 0.02, 1.0])), objs.to_vec()), (None, objs.to_vec()), (Some(Hand::palm([0.5, 0.12, 0.92])), vec![objs[0]])] {
    println!("---- hand {hand:?}");
    let c = cell(&objs, hand, None);
    let (f, calib, sf) = render(&c, 1);
    for (n, bytes) in ct_render::export::export_frame(&sf).expect("export") {
        std::fs::write(format!("/tmp/tofx_{n}"), bytes).expect("write");
    }
    let rays = Rays::new(&calib);
    let d = f.distance.as_slice();
    let mut ds: Vec<f32> = d.iter().copied().filter(|v| *v > 0.0).collect();
    ds.sort_by(f32::total_cmp);
    println!("distances: n {} min {} p50 {} max {}", ds.len(), ds[0], ds[ds.len()/2], ds[ds.len()-1]);
    for (id, o) in &c.objects { println!("{:?} id {} centre cam {:?}", o.kind, id.0, cylinder_centre_in_camera(&sf, o)); }
    let t0 = std::time::Instant::now();
    let cloud = PointCloud::from_frame(&f, &rays, 1.1, 0.0);
    let t1 = t0.elapsed();
    println!("cloud {} points in {:?}", cloud.len(), t1);
    for k in [10, 16, 24] {
        for search in [NeighbourSearch::Grid { half_window: 3 }, NeighbourSearch::Grid { half_window: 4 }, NeighbourSearch::Tree] {
            let t0 = std::time::Instant::now();
            let n = estimate_normals(&cloud, &NormalConfig { k, search }).expect("n");
            let el = t0.elapsed();
            // error vs GT normals
            let gt = &sf.ground_truth.normal;
            let inst = &sf.ground_truth.instance;
            let mut errs = Vec::new(); let mut errs_belt = Vec::new(); let mut errs_cyl = Vec::new();
            for i in 0..cloud.len() { let px = cloud.pixel[i] as usize; let g = gt.as_slice()[px]; let a = n.at(i);
                let cos = (g[0]*a[0]+g[1]*a[1]+g[2]*a[2]).clamp(-1.0,1.0); let e = cos.acos().to_degrees(); errs.push(e);
                if inst.as_slice()[px] == 2 { errs_belt.push(e) } if inst.as_slice()[px] == c.objects[0].0.0 { errs_cyl.push(e) } }
            let med = |v: &mut Vec<f32>| { v.sort_by(f32::total_cmp); v[v.len()/2] };
            println!("k {k} {search:?}: {el:?} median err all {:.1} belt {:.1} cyl {:.1}", med(&mut errs), med(&mut errs_belt), med(&mut errs_cyl));
        }
    }
    let normals = estimate_normals(&cloud, &NormalConfig { k: 16, search: NeighbourSearch::Grid { half_window: 3 } }).expect("n");
    let bc = BeltConfig { plane: PlaneConfig { distance_m: 0.02, normal_angle_deg: 25.0, max_iterations: 500, probability: 0.999, min_inliers: 200, seed: 1 }, footprint_margin_m: 0.03, clearance_above_m: 0.015, min_depth_m: 0.03, max_depth_m: 1.0, removal_tolerance_m: 0.01 };
    let t0 = std::time::Instant::now();
    let belt = find_belt(&cloud, &normals, &bc).expect("ok").expect("belt");
    println!("belt {:?} in {:?}", belt, t0.elapsed());
    println!("belt centre world {:?}", sf.ground_truth.world_from_camera * ct_types::Point3::from(belt.bbox.centre));
    let keep = outside_box(&cloud, &belt, 0.01);
    let rest = cloud.subset(&keep);
    let rn = normals.subset(&keep);
    println!("rest {} points", rest.len());
    let cc = CylinderConfig { radius_m: 0.03, inlier_band_m: 0.005, normal_angle_deg: 30.0, centre_agreement_m: 0.01, pair_window_px: 6, max_iterations: 500, probability: 0.999, min_inliers: 40, min_height_m: 0.08, radius_tolerance_m: 0.003, max_axis_tilt_deg: 15.0, min_surface_fraction: 0.6, upright_on_belt: true, max_candidates: 4, seed: 3 };
    let t0 = std::time::Instant::now();
    let s = ransac_cylinder(&rest, &rn, Some(&belt.plane), &cc).expect("ok");
    println!("cyl in {:?}: rejected {:?} iterations {}", t0.elapsed(), s.rejected, s.iterations);
    if let Some(fit) = &s.found { println!("found frac {} centre {:?} r {} h {} vis {} inl {}  err {}", fit.surface_fraction, fit.centre, fit.fitted_radius_m, fit.height_m, fit.visible_height_m, fit.inliers.len(), dist(fit.centre, cylinder_centre_in_camera(&sf, &objs[0]))); }
}
}
