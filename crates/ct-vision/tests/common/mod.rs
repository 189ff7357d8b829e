//! Loading the peer benchmark's stereo pair (`shared/peers/data/stereo/`), shared by the
//! peer test and the benchmarks.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use ct_types::{GrayImage, Image};

/// The peers' stereo folder, if present: `$CT_SHARED/peers/data/stereo`, `/work/shared/...`,
/// or `../shared/...` next to the repository.
pub fn stereo_dir() -> Option<PathBuf> {
    let mut candidates = Vec::new();
    if let Ok(s) = std::env::var("CT_SHARED") {
        candidates.push(PathBuf::from(s));
    }
    candidates.push(PathBuf::from("/work/shared"));
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    if let Some(root) = manifest.parent().and_then(Path::parent) {
        candidates.push(root.join("../shared"));
    }
    candidates.into_iter().map(|c| c.join("peers/data/stereo")).find(|d| d.join("left.png").is_file() && d.join("disp_gt.png").is_file())
}

/// An 8-bit grey PNG.
pub fn load_gray(path: &Path) -> GrayImage {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).into_luma8();
    let (w, h) = img.dimensions();
    Image::from_vec(w as usize, h as usize, img.into_raw()).expect("size")
}

/// A uint16 disparity×256 PNG as disparities in pixels, `NaN` where 0.
pub fn load_disparity(path: &Path) -> Image<f32> {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).into_luma16();
    let (w, h) = img.dimensions();
    let data = img.into_raw().into_iter().map(|v| if v == 0 { f32::NAN } else { f32::from(v) / 256.0 }).collect();
    Image::from_vec(w as usize, h as usize, data).expect("size")
}

/// `(left, right, ground truth)` of the peer pair, or `None` (with a message) when absent.
pub fn peer_pair() -> Option<(GrayImage, GrayImage, Image<f32>)> {
    let Some(dir) = stereo_dir() else {
        println!("skipping: the peer stereo pair (shared/peers/data/stereo) is not present");
        return None;
    };
    Some((load_gray(&dir.join("left.png")), load_gray(&dir.join("right.png")), load_disparity(&dir.join("disp_gt.png"))))
}
