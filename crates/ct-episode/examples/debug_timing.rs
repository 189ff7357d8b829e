//! Scratch: where an episode's time goes.
use std::sync::Arc;
use std::time::Instant;
fn main() {
    let spec = Arc::new(ct_scene::load_world(&ct_scene::FsSource, "worlds/kr16_stereo.toml".as_ref()).unwrap());
    let cell = ct_episode::kr16::Kr16Cell::prepare(spec.clone(), 16).unwrap();
    let mut w = ct_physics::SimWorld::build(spec.clone(), 1).unwrap();
    let t = Instant::now(); w.step_for(0.25); println!("physics 60 steps: {:?}", t.elapsed() / 60);
    let t = Instant::now(); for _ in 0..60 { let _ = w.contacts(); } println!("contacts: {:?}", t.elapsed() / 60);
    let t = Instant::now(); for _ in 0..60 { let _ = w.snapshot(); } println!("snapshot: {:?}", t.elapsed() / 60);
    let t = Instant::now(); for _ in 0..60 { let _ = w.parts(); } println!("parts: {:?}", t.elapsed() / 60);
    let mut r = ct_render::Renderer::new();
    let snap = w.snapshot();
    let _ = r.render_sensor(&snap, &cell.sensor, 1, 0).unwrap();
    let t = Instant::now(); let f = r.render_sensor(&snap, &cell.sensor, 1, 1).unwrap(); println!("render pair: {:?}", t.elapsed());
    let ct_render::SensorOutput::Stereo(p) = &f.output else { return };
    let t = Instant::now(); let _ = ct_vision::descriptor::describe_pair(&p.left, &p.right, &p.calibration, &cell.light, &cell.pair_config).unwrap(); println!("describe pair: {:?}", t.elapsed());
    let t = Instant::now(); let rec = ct_episode::kr16::run_episode(&cell, &Default::default(), 0, 5, &mut ct_episode::NoObserver); println!("episode: {:?} for {:.2} s sim", t.elapsed(), rec.sim_time_s);
}
