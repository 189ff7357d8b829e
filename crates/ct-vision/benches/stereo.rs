//! Block matching on the peer benchmark's pair (shared/peers/data/stereo), beside OpenCV's
//! StereoBM / StereoSGBM from `opencv_stereo.py`: time per pair, and bad-1 / bad-2 /
//! density / MAE against the ground truth, printed once. Skips when the pair is absent.

use criterion::{Criterion, criterion_group, criterion_main};
use ct_vision::stereo::{StereoMatchConfig, block_match, score};

#[path = "../tests/common/mod.rs"]
mod common;

fn stereo(c: &mut Criterion) {
    let Some((left, right, truth)) = common::peer_pair() else { return };
    let configs = [
        ("ct-vision 5x5 parallel", StereoMatchConfig::peer_default()),
        ("ct-vision 5x5 serial", StereoMatchConfig { parallel: false, ..StereoMatchConfig::peer_default() }),
        ("ct-vision 9x9 u10 parallel", StereoMatchConfig { block_size: 9, uniqueness_percent: 10, ..StereoMatchConfig::peer_default() }),
    ];
    for (name, cfg) in &configs {
        let map = block_match(&left, &right, cfg).expect("match");
        let s = score(&map, &truth).expect("score");
        println!(
            "{name}: density {:.4} bad1 {:.4} bad2 {:.4} mae {:.4} px",
            s.density, s.bad1, s.bad2, s.mae_px
        );
    }
    let mut group = c.benchmark_group("stereo_peer_640x480_64d");
    for (name, cfg) in &configs {
        group.bench_function(*name, |b| b.iter(|| block_match(&left, &right, cfg).expect("match")));
    }
    group.finish();
}

criterion_group!(benches, stereo);
criterion_main!(benches);
