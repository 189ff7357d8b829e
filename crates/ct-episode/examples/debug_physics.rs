//! Scratch: physics step profile.
use std::sync::Arc;
fn main() {
    let spec = Arc::new(ct_scene::load_world(&ct_scene::FsSource, "worlds/kr16_stereo.toml".as_ref()).unwrap());
    let mut w = ct_physics::SimWorld::build(spec.clone(), 1).unwrap();
    let t = std::time::Instant::now(); w.step_for(20.0); println!("{:?} per step", t.elapsed() / 4800);
}
