//! One-off check of [`shape_index_of_height`] against `skimage.feature.shape_index`.
//!
//! Make the inputs with the peer venv (the same smooth 640×480 image as
//! `shared/peers/skimage_features.py`):
//! ```text
//! /tmp/peers-venv/bin/python - <<'PY'
//! import numpy as np, cv2
//! from skimage.feature import shape_index
//! rng = np.random.default_rng(0)
//! depth = cv2.GaussianBlur(rng.normal(0, 1, (480, 640)), (0, 0), 8).astype(np.float64)
//! depth.astype(np.float32).tofile("/tmp/si_depth.f32")
//! shape_index(depth, sigma=1).astype(np.float32).tofile("/tmp/si_skimage.f32")
//! PY
//! cargo run --release -p ct-vision --example skimage_compare -- /tmp/si_depth.f32 /tmp/si_skimage.f32
//! ```

use ct_types::Image;
use ct_vision::shape_index::{ShapeClass, shape_index_of_height};

fn read_f32(path: &str) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (depth_path, sk_path) = (args.get(1).map_or("/tmp/si_depth.f32", String::as_str), args.get(2).map_or("/tmp/si_skimage.f32", String::as_str));
    let depth = Image::from_vec(640, 480, read_f32(depth_path)).expect("640x480 float32");
    let theirs = read_f32(sk_path);
    let (ours, _) = shape_index_of_height(&depth, 1.0);
    let pairs: Vec<(f64, f64)> = ours
        .as_slice()
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (f64::from(a), f64::from(b)))
        .collect();
    let n = pairs.len() as f64;
    let (ma, mb) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
    let cov = pairs.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum::<f64>();
    let (va, vb) = (pairs.iter().map(|p| (p.0 - ma).powi(2)).sum::<f64>(), pairs.iter().map(|p| (p.1 - mb).powi(2)).sum::<f64>());
    let mad = pairs.iter().map(|p| (p.0 - p.1).abs()).sum::<f64>() / n;
    let max = pairs.iter().map(|p| (p.0 - p.1).abs()).fold(0.0, f64::max);
    let within = pairs.iter().filter(|p| (p.0 - p.1).abs() < 1e-3).count() as f64 / n;
    let same_class = pairs.iter().filter(|p| ShapeClass::of(p.0 as f32) == ShapeClass::of(p.1 as f32)).count() as f64 / n;
    println!(
        "pixels compared {} of {}; correlation {:.6}; mean |diff| {:.2e}; max |diff| {:.2e}; within 1e-3: {:.4}; same Table-2 class: {:.4}",
        pairs.len(),
        theirs.len(),
        cov / (va * vb).sqrt(),
        mad,
        max,
        within,
        same_class
    );
    let mut times: Vec<f64> = (0..11)
        .map(|_| {
            let t0 = std::time::Instant::now();
            std::hint::black_box(shape_index_of_height(&depth, 1.0));
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!("shape_index_of_height 640x480 sigma=1: median {:.2} ms (min {:.2}, max {:.2}) over 11 runs", times[5], times[0], times[10]);
}
