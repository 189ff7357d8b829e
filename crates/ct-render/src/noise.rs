//! Seeded sensor noise.
//!
//! Every image draws from one stream, `ct_types::stream_rng(seed, "<sensor>/<image>/<frame>")`.
//! Each row consumes a fixed number of 32-bit words, so a row can seek straight to its place
//! in the stream (`set_word_pos`) and rows can be processed in parallel with bytes identical
//! to one thread. Normal deviates come from one word each through the inverse normal CDF
//! (Acklam's rational approximation, relative error below 1.2·10⁻⁹).

use ct_types::sensor::CameraNoise;
use ct_types::{GrayImage, Image, SimRng, stream_rng};
use rand::Rng;
use rayon::prelude::*;

use crate::error::{RenderError, check_range};

/// The stream name of image `image` of sensor `sensor` in frame `frame`.
pub fn stream_name(sensor: &str, image: &str, frame: u64) -> String {
    format!("{sensor}/{image}/{frame}")
}

/// A generator positioned at word `row · words_per_row` of the stream `name`.
pub(crate) fn row_rng(seed: u64, name: &str, row: usize, words_per_row: usize) -> SimRng {
    let mut rng = stream_rng(seed, name);
    rng.set_word_pos((row as u128) * (words_per_row as u128));
    rng
}

/// A standard normal deviate from one uniform 32-bit word: `Φ⁻¹((word + ½)/2³²)`, the
/// tails cut at about ±6.2σ.
#[inline(always)]
pub(crate) fn normal_from_word(word: u32) -> f32 {
    inverse_normal_cdf((f64::from(word) + 0.5) * (1.0 / 4_294_967_296.0)) as f32
}

/// The standard normal quantile (Acklam 2003), `p` in `(0, 1)`.
#[inline(always)]
#[expect(clippy::excessive_precision, reason = "Acklam's published coefficients, kept as printed")]
pub(crate) fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [-3.969_683_028_665_376e1, 2.209_460_984_245_205e2, -2.759_285_104_469_687e2, 1.383_577_518_672_690e2, -3.066_479_806_614_716e1, 2.506_628_277_459_239];
    const B: [f64; 5] = [-5.447_609_879_822_406e1, 1.615_858_368_580_409e2, -1.556_989_798_598_866e2, 6.680_131_188_771_972e1, -1.328_068_155_288_572e1];
    const C: [f64; 6] = [-7.784_894_002_430_293e-3, -3.223_964_580_411_365e-1, -2.400_758_277_161_838, -2.549_732_539_343_734, 4.374_664_141_464_968, 2.938_163_982_698_783];
    const D: [f64; 4] = [7.784_695_709_041_462e-3, 3.224_671_290_700_398e-1, 2.445_134_137_142_996, 3.754_408_661_907_416];
    const P_LOW: f64 = 0.024_25;
    let tail = |q: f64| (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0);
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

/// Checks a camera noise model.
pub(crate) fn validate_camera_noise(noise: &CameraNoise, field: &str) -> Result<(), RenderError> {
    check_range(&format!("{field}.full_well_e"), noise.full_well_e, 1.0..=1e9, "a full well of at least one electron")?;
    check_range(&format!("{field}.read_noise_e"), noise.read_noise_e, 0.0..=1e6, "a finite read noise >= 0")?;
    check_range(&format!("{field}.adc_bits"), f64::from(noise.adc_bits), 1.0..=16.0, "1 to 16 bits")?;
    Ok(())
}

/// Turns an ideal image of grey levels (0–255 scale, unclipped) into the 8-bit output of a
/// camera: photon shot noise (Gaussian with variance equal to the electron count), read
/// noise, clipping at the full well, quantisation by the ADC, then scaling to 8 bits.
///
/// Pixel `(x, y)` uses word `y · width + x` of the stream `name`.
pub(crate) fn camera_image(ideal: &Image<f32>, noise: &CameraNoise, seed: u64, name: &str) -> GrayImage {
    let (w, h) = (ideal.width(), ideal.height());
    let electrons_per_grey = (noise.full_well_e / 255.0) as f32;
    let full_well = noise.full_well_e as f32;
    let levels = ((1u32 << noise.adc_bits) - 1) as f32;
    let read_var = (noise.read_noise_e * noise.read_noise_e) as f32;
    let mut out = vec![0u8; w * h];
    out.par_chunks_mut(w.max(1)).enumerate().for_each(|(y, row)| {
        let mut rng = noise.enabled.then(|| row_rng(seed, name, y, w));
        for (x, px) in row.iter_mut().enumerate() {
            let mut e = ideal.get(x, y).max(0.0) * electrons_per_grey;
            if let Some(rng) = rng.as_mut() {
                e += (e + read_var).sqrt() * normal_from_word(rng.next_u32());
            }
            // Round half up by truncation (both are non-negative): no libm call per pixel.
            let dn = (e.clamp(0.0, full_well) / full_well * levels + 0.5) as u32 as f32;
            *px = (dn / levels * 255.0 + 0.5) as u8;
        }
    });
    Image::from_vec(w, h, out).unwrap_or_else(|| Image::filled(w, h, 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_deviates_have_unit_moments() {
        let mut rng = stream_rng(3, "test/normal/0");
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| f64::from(normal_from_word(rng.next_u32()))).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        let kurt = xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64 / (var * var);
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.01 && (kurt - 3.0).abs() < 0.05, "{mean} {var} {kurt}");
        assert!((inverse_normal_cdf(0.975) - 1.959_964).abs() < 1e-6);
        assert!((inverse_normal_cdf(0.001) + 3.090_232).abs() < 1e-5);
        // The deviate is monotonic in the word, across the switch between centre and tails.
        let mut last = f32::NEG_INFINITY;
        for k in 0..=65536u64 {
            let v = normal_from_word((k * 65535) as u32);
            assert!(v >= last, "not monotonic at {k}");
            last = v;
        }
    }

    #[test]
    fn rows_seek_to_the_same_words_as_a_sequential_read() {
        let mut seq = stream_rng(9, "s/i/0");
        let words: Vec<u32> = (0..30).map(|_| seq.next_u32()).collect();
        let mut r = row_rng(9, "s/i/0", 2, 10);
        assert_eq!((0..10).map(|_| r.next_u32()).collect::<Vec<_>>(), words[20..30]);
    }

    #[test]
    fn shot_noise_variance_follows_the_signal() {
        let noise = CameraNoise { full_well_e: 12_000.0, read_noise_e: 0.0, adc_bits: 16, enabled: true };
        for grey in [20.0f32, 120.0] {
            let img = Image::filled(200, 200, grey);
            let out = camera_image(&img, &noise, 1, "t/a/0");
            let xs: Vec<f64> = out.as_slice().iter().map(|&v| f64::from(v)).collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / xs.len() as f64;
            // σ² in grey levels = N_e / (e/grey)² = grey / (e/grey), plus 1/12 of rounding.
            let expect = f64::from(grey) / (12_000.0 / 255.0) + 1.0 / 12.0;
            assert!((mean - f64::from(grey)).abs() < 0.1, "{mean}");
            assert!((var / expect - 1.0).abs() < 0.1, "grey {grey}: var {var} vs {expect}");
        }
    }
}
