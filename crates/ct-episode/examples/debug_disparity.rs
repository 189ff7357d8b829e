//! Scratch: disparity on the parts vs ground truth.
use std::sync::Arc;
fn main() {
    let spec = Arc::new(ct_scene::load_world(&ct_scene::FsSource, "worlds/kr16_stereo.toml".as_ref()).unwrap());
    let mut w = ct_physics::SimWorld::build(spec.clone(), 1).unwrap();
    w.step_for(0.3);
    let mut r = ct_render::Renderer::new();
    let f = r.render_sensor(&w.snapshot(), &spec.sensors[0], 1, 0).unwrap();
    let ct_render::SensorOutput::Stereo(p) = &f.output else { return };
    for (name, bytes) in ct_render::export::export_frame(&f).unwrap() { std::fs::write(format!("/tmp/dbg_{name}"), bytes).unwrap(); }
    let cfg = ct_episode::kr16::cell::pair_config(&spec.sensors[0]);
    let d = ct_vision::stereo::block_match(&p.left, &p.right, &cfg.stereo).unwrap();
    let gt = f.ground_truth.disparity_px.as_ref().unwrap();
    for body in w.snapshot().parts() {
        let id = body.0.id.0;
        let (mut gmax, mut emax, mut n, mut valid, mut errsum) = (0f32, 0f32, 0, 0, 0f32);
        let mut list = Vec::new();
        for y in 0..480 { for x in 0..640 { if *f.ground_truth.instance.get(x, y) == id { n += 1; let g = *gt.get(x, y); gmax = gmax.max(g); if let Some(e) = d.get(x, y) { valid += 1; emax = emax.max(e); errsum += (e - g).abs(); list.push((g, e)); } } } }
        list.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!("{}: {n} px, valid {valid}, gt max {gmax:.2}, est max {emax:.2}, mean |err| {:.3}; top gt/est {:?}", body.0.name, errsum / valid.max(1) as f32, &list[..list.len().min(6)]);
    }
}
