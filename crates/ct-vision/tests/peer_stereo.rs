//! Our block matcher on the peer benchmark's pair, scored like `opencv_stereo.py`.
//! Skips (passing, with a message) when the shared folder is absent.

mod common;
use common as peer_data;

use ct_vision::stereo::{StereoMatchConfig, block_match, score};

#[test]
fn peer_pair_bad_pixels() {
    let Some((left, right, truth)) = peer_data::peer_pair() else { return };
    let t0 = std::time::Instant::now();
    let map = block_match(&left, &right, &StereoMatchConfig::peer_default()).expect("match");
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let s = score(&map, &truth).expect("score");
    println!(
        "peer pair: density {:.4} bad1 {:.4} bad2 {:.4} mae {:.4} px ({ms:.1} ms, one run, test build)",
        s.density, s.bad1, s.bad2, s.mae_px
    );
    // OpenCV on the same pair (peers/README.md): StereoBM bad-2 0.53 % at density 0.898,
    // StereoSGBM bad-2 0.58 % at density 0.955.
    assert!(s.bad2 <= 0.0058, "bad-2 {:.4} worse than SGBM's 0.0058", s.bad2);
    assert!(s.density >= 0.85, "density {:.4}", s.density);
}
