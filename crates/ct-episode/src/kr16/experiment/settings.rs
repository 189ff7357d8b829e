//! The camera and recognition settings of the experiment, chosen at set-up from images as an
//! operator would: the exposure from the calibration sphere, and the grey level that
//! separates the parts from the table, per image.

use ct_types::GrayImage;
use ct_vision::segment::{Polarity, SegmentConfig, Threshold, segment_objects};
use serde::{Deserialize, Serialize};

/// How the left image is binarised into parts and table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum ThresholdRule {
    /// Otsu's level over the whole image (the paper's, and `ct-vision`'s default). A part
    /// covers under 1 % of the view, so where the table's grey spreads (a light from one
    /// side, texture) Otsu splits the table instead.
    Otsu,
    /// Bright objects above the table: the level is the image's median grey (the table,
    /// which fills most of the view) plus `spread` times the distance from its median to its
    /// 99th percentile (the table's own brightest texture and light falloff).
    AboveBackground {
        /// Multiple of the table's spread, ≥ 1.
        spread: f64,
    },
}

impl ThresholdRule {
    /// The segmentation of `left` under this rule, from `base` (its other settings).
    pub fn segment_config(&self, left: &GrayImage, base: &SegmentConfig) -> SegmentConfig {
        match *self {
            ThresholdRule::Otsu => SegmentConfig { threshold: Threshold::Otsu, ..*base },
            ThresholdRule::AboveBackground { spread } => {
                let (p50, p99) = (percentile(left, 0.5), percentile(left, 0.99));
                let level = (p50 + spread * (p99 - p50).max(2.0)).round().clamp(1.0, 254.0) as u8;
                SegmentConfig { threshold: Threshold::Fixed(level), polarity: Polarity::Bright, ..*base }
            }
        }
    }
}

/// The `q`-quantile of an image's grey levels.
pub fn percentile(image: &GrayImage, q: f64) -> f64 {
    let mut hist = [0u64; 256];
    for &p in image.as_slice() {
        hist[usize::from(p)] += 1;
    }
    let n = image.as_slice().len() as u64;
    let target = (q.clamp(0.0, 1.0) * n.saturating_sub(1) as f64).round() as u64;
    let mut seen = 0;
    for (g, &c) in hist.iter().enumerate() {
        seen += c;
        if seen > target {
            return g as f64;
        }
    }
    255.0
}

/// The grey level of the calibration sphere's brightest pixels (99th percentile of the
/// largest bright object of `left`), or `None` when nothing was segmented. The sphere is
/// found above the table's spread or, when it covers more than 1 % of the view (a camera
/// close to the table: the 99th percentile is then the sphere's own), by Otsu's level.
pub fn sphere_grey(left: &GrayImage) -> Option<f64> {
    let segment = |rule: ThresholdRule| segment_objects(left, &rule.segment_config(left, &SegmentConfig::default())).ok().filter(|b| !b.is_empty());
    let blobs = segment(ThresholdRule::AboveBackground { spread: 3.0 }).or_else(|| segment(ThresholdRule::Otsu))?;
    let sphere = blobs.iter().max_by_key(|b| b.area_px)?;
    let mut greys: Vec<u8> = sphere.pixels().map(|(x, y)| *left.get(x, y)).collect();
    greys.sort_unstable();
    let k = ((greys.len().saturating_sub(1)) as f64 * 0.99).round() as usize;
    greys.get(k).map(|&g| f64::from(g))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::Image;

    #[test]
    fn the_level_sits_above_the_table_and_below_the_part() {
        // A table of greys 40..60 with a lit side at 70..90, and a part at 200 covering
        // 0.4 % of the view.
        let img = Image::from_fn(400, 250, |x, y| {
            if (80..100).contains(&x) && (40..60).contains(&y) {
                200
            } else {
                (40 + (x * 7 + y * 13) % 21 + if x > 300 { 30 } else { 0 }) as u8
            }
        });
        assert_eq!(percentile(&img, 0.0), 40.0);
        assert_eq!(percentile(&img, 1.0), 200.0);
        let cfg = ThresholdRule::AboveBackground { spread: 1.5 }.segment_config(&img, &SegmentConfig::default());
        let Threshold::Fixed(level) = cfg.threshold else { panic!("fixed level expected, got {:?}", cfg.threshold) };
        assert!(level > 90 && level < 200, "{level}");
        let blobs = segment_objects(&img, &cfg).expect("segments");
        assert_eq!(blobs.len(), 1);
        assert_eq!(blobs[0].area_px, 400);
        assert_eq!(sphere_grey(&img), Some(200.0));
    }

    #[test]
    fn a_sphere_filling_more_than_a_percent_of_the_view_is_still_found() {
        // A disc of radius 40 px (5 % of the view) with greys 150..230 on a table at 40..60:
        // the 99th percentile is inside the disc, so the level above the table finds nothing.
        let img = Image::from_fn(400, 250, |x, y| {
            let r2 = (x as f64 - 200.0).powi(2) + (y as f64 - 125.0).powi(2);
            if r2 < 1600.0 { (230.0 - 80.0 * r2 / 1600.0) as u8 } else { (40 + (x * 7 + y * 13) % 21) as u8 }
        });
        let above = ThresholdRule::AboveBackground { spread: 3.0 }.segment_config(&img, &SegmentConfig::default());
        assert!(segment_objects(&img, &above).expect("segments").is_empty());
        let grey = sphere_grey(&img).expect("found by Otsu's level");
        assert!((228.0..=230.0).contains(&grey), "{grey}");
    }
}
