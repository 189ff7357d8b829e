//! Scratch: one episode with a printing observer.
use std::sync::Arc;
struct P { last: f64 }
impl ct_episode::Observer for P {
    fn time(&mut self, t: f64) { self.last = t; }
    fn plan(&mut self, path: &[ct_types::Point3], grasp: &ct_types::Iso3) { println!("plan grasp {:?}, path z {:.3}..{:.3}", grasp.translation.vector.as_slice(), path.iter().map(|p| p.z).fold(f64::INFINITY, f64::min), path.iter().map(|p| p.z).fold(0.0, f64::max)); }
    fn tool(&mut self, tcp: &ct_types::Iso3) { let t = tcp.translation.vector; if (self.last * 30.0).round() as i64 % 6 == 0 { println!("t {:.2} tcp {:.3} {:.3} {:.3}", self.last, t.x, t.y, t.z); } }
    fn note(&mut self, s: &str) { println!("note {s}"); }
}
fn main() {
    let spec = Arc::new(ct_scene::load_world(&ct_scene::FsSource, "worlds/kr16_stereo.toml".as_ref()).unwrap());
    let cell = ct_episode::kr16::Kr16Cell::prepare(spec, 16).unwrap();
    println!("{:?}", cell.report);
    let r = ct_episode::kr16::run_episode(&cell, &Default::default(), 3, 16, &mut P { last: 0.0 });
    println!("{r:?}");
}
