mod peer_data;
use ct_vision::stereo::*;
#[test]
fn tune() {
    let Some((left, right, truth)) = peer_data::peer_pair() else { return };
    let base = StereoMatchConfig::peer_default();
    let mut cfgs = vec![];
    for bs in [5u32, 7, 9, 11, 13] {
        for u in [5u32, 10, 15, 25] {
            cfgs.push(StereoMatchConfig { block_size: bs, uniqueness_percent: u, ..base });
        }
    }
    cfgs.push(StereoMatchConfig { prefilter: Prefilter::XSobel{cap:31}, ..base });
    cfgs.push(StereoMatchConfig { subpixel: Subpixel::Parabola, ..base });
    cfgs.push(StereoMatchConfig { left_right_max_diff: Some(0), ..base });
    for c in cfgs {
        let mut best = f64::MAX;
        let mut map = None;
        for _ in 0..5 {
            let t0 = std::time::Instant::now();
            map = Some(block_match(&left, &right, &c).unwrap());
            best = best.min(t0.elapsed().as_secs_f64() * 1e3);
        }
        let s = score(map.as_ref().unwrap(), &truth).unwrap();
        println!("bs {} u {} pf {:?} sp {:?} lr {:?}: dens {:.4} bad1 {:.4} bad2 {:.4} mae {:.4} min {best:.2} ms", c.block_size, c.uniqueness_percent, c.prefilter, c.subpixel, c.left_right_max_diff, s.density, s.bad1, s.bad2, s.mae_px);
    }
}
#[test]
fn prof() {
    let Some((left, right, _truth)) = peer_data::peer_pair() else { return };
    let c = StereoMatchConfig { parallel: std::env::var("PAR").is_ok(), ..StereoMatchConfig::peer_default() };
    let mut best = f64::MAX;
    for _ in 0..30 {
        let t0 = std::time::Instant::now();
        let m = block_match(&left, &right, &c).unwrap();
        std::hint::black_box(m);
        best = best.min(t0.elapsed().as_secs_f64() * 1e3);
    }
    println!("prof par={} best {best:.2} ms", c.parallel);
}
