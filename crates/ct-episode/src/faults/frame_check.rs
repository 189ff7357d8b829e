//! Whether a sensor frame is fit to act on: the plausibility checks a cell runs on every frame
//! (whatever the faults), so that a black, dark or unusually noisy frame is refused rather
//! than recognised.

use ct_types::Image;

/// A grey image's brightness and noise.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrayStats {
    /// Mean grey level.
    pub mean: f64,
    /// Noise, grey levels: Immerkær's estimate per 16 × 16 block, the lower quartile over the
    /// blocks (the flat ones: edges inflate a block's estimate).
    pub noise: f64,
}

/// A frame darker than this fraction of the installed mean is refused (lights off).
pub const DARK_BELOW: f64 = 0.35;
/// A frame noisier than this multiple of the installed noise is refused.
pub const NOISY_ABOVE: f64 = 2.5;

impl GrayStats {
    /// The statistics of `image`.
    pub fn of(image: &Image<u8>) -> Self {
        let (w, h) = (image.width(), image.height());
        let n = (w * h).max(1) as f64;
        let mean = image.as_slice().iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        const B: usize = 16;
        let mut blocks: Vec<f64> = Vec::new();
        let px = |x: usize, y: usize| f64::from(*image.get(x, y));
        for by in (1..h.saturating_sub(B)).step_by(B) {
            for bx in (1..w.saturating_sub(B)).step_by(B) {
                let mut sum = 0.0;
                for y in by..by + B {
                    for x in bx..bx + B {
                        let l = px(x - 1, y - 1) - 2.0 * px(x, y - 1) + px(x + 1, y - 1) - 2.0 * px(x - 1, y) + 4.0 * px(x, y) - 2.0 * px(x + 1, y) + px(x - 1, y + 1) - 2.0 * px(x, y + 1) + px(x + 1, y + 1);
                        sum += l.abs();
                    }
                }
                blocks.push((std::f64::consts::PI / 2.0).sqrt() * sum / (6.0 * (B * B) as f64));
            }
        }
        blocks.sort_by(f64::total_cmp);
        let noise = blocks.get(blocks.len() / 4).copied().unwrap_or(0.0);
        Self { mean, noise }
    }

    /// `Err(reason)` if a frame with these statistics is not fit to act on, against the
    /// installed frame's `reference`.
    pub fn check(&self, reference: &GrayStats, what: &str) -> Result<(), String> {
        if self.mean < 0.5 {
            return Err(format!("the {what} is black (mean grey level {:.2})", self.mean));
        }
        if self.mean < DARK_BELOW * reference.mean {
            return Err(format!("the {what} is too dark to recognise anything (mean grey {:.1}, installed {:.1}): lights off?", self.mean, reference.mean));
        }
        if self.noise > NOISY_ABOVE * reference.noise.max(0.1) {
            return Err(format!("the {what} is too noisy (noise {:.2} grey levels, {:.1}× the installed {:.2})", self.noise, self.noise / reference.noise.max(0.1), reference.noise));
        }
        Ok(())
    }
}

/// Whether a time-of-flight frame carries a measurement: at least 5 % of its pixels with an
/// amplitude.
pub fn tof_has_signal(amplitude: &Image<f32>) -> bool {
    let lit = amplitude.as_slice().iter().filter(|a| **a > 0.0 && a.is_finite()).count();
    lit * 20 >= amplitude.as_slice().len().max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noisy(sigma: f64, mean: f64) -> Image<u8> {
        let mut rng = ct_types::stream_rng(1, "test");
        use rand::RngExt;
        Image::from_fn(160, 120, |x, _| {
            let n: f64 = (0..12).map(|_| rng.random_range(-0.5..0.5)).sum::<f64>();
            (mean + if x > 80 { 60.0 } else { 0.0 } + sigma * n).round().clamp(0.0, 255.0) as u8
        })
    }

    #[test]
    fn noise_and_brightness_are_measured_and_checked() {
        let a = GrayStats::of(&noisy(2.0, 80.0));
        assert!((a.noise - 2.0).abs() < 0.4, "{a:?}");
        let b = GrayStats::of(&noisy(6.0, 80.0));
        assert!(b.noise / a.noise > 2.6, "{a:?} {b:?}");
        assert!(a.check(&a, "image").is_ok());
        assert!(b.check(&a, "image").expect_err("noisy").contains("noisy"));
        assert!(GrayStats::of(&noisy(2.0, 0.0)).check(&a, "image").expect_err("dark").contains("dark"));
        assert!(GrayStats::of(&Image::filled(160, 120, 0)).check(&a, "image").expect_err("black").contains("black"));
        assert!(!tof_has_signal(&Image::filled(10, 10, 0.0)) && tof_has_signal(&Image::filled(10, 10, 1.0)));
    }
}
