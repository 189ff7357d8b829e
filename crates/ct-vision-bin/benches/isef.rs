//! ISEF edge detection on a 640 × 480 image of the kind the peer benchmark's Canny runs on
//! (`shared/peers/skimage_features.py`: 30 random filled convex polygons, Gaussian blur
//! σ = 1, noise σ = 3).

use criterion::{Criterion, criterion_group, criterion_main};
use ct_vision_bin::isef::{IsefConfig, IsefThresholds, isef_detect, isef_edges};

#[allow(dead_code)]
#[path = "../src/synth_image.rs"]
mod synth_image;

fn bench(c: &mut Criterion) {
    let img = synth_image::peer_like_image(640, 480, 0);
    let cfg = IsefConfig::default();
    let threads = rayon::current_num_threads();
    c.bench_function(
        &format!("isef_edges 640x480 peer-like polygons, automatic thresholds ({threads} threads)"),
        |b| b.iter(|| isef_edges(std::hint::black_box(&img), &cfg).expect("edges")),
    );
    // Fixed thresholds, as the peer's cv2.Canny(50, 150): the automatic scheme's choice on
    // this image, given.
    let (low, high) = isef_detect(&img, &cfg)
        .expect("edges")
        .thresholds
        .expect("thresholds");
    let fixed = IsefConfig {
        thresholds: IsefThresholds::Fixed { low, high },
        ..cfg.clone()
    };
    c.bench_function(
        &format!("isef_edges 640x480 peer-like polygons, fixed thresholds ({threads} threads)"),
        |b| b.iter(|| isef_edges(std::hint::black_box(&img), &fixed).expect("edges")),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(60).measurement_time(std::time::Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
