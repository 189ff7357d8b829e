//! The focus operator tuned to the projected stripes and the local accumulation of its
//! response.
//!
//! **Operator.** A complex Gabor filter whose carrier runs across the stripes at their
//! frequency `ω = 2π/P` and whose envelope is a `n_across × n_along` box: at pixel `p`,
//! `G(p) = (2/N)·Σ_{q ∈ window(p)} I(q)·e^{−iω·x_q}` (`x_q` the coordinate across the
//! stripes, `N = n_across·n_along`). It is the least-squares amplitude of the stripe
//! fundamental over the window: the projector is coaxial, so the stripes keep their phase in
//! image coordinates whatever the depth, and the sum is coherent over the window (the
//! "energy" `|G|²` is accumulated before the magnitude is taken, which keeps the noise bias
//! of `|G|²` at `2σ²·2/N` instead of that of a one-period operator). When `n_across` is a
//! whole number of periods of an integer period, the carrier sums to zero over the window,
//! so the operator rejects the image's mean level (albedo, ambient light) exactly and its
//! magnitude is the same at every stripe phase.
//!
//! **Arithmetic.** The carrier is quantised to 11-bit integers and every sum is an exact
//! `i32` running sum, so results do not depend on how rows are split between threads.
//!
//! **Borders.** Windows are moved inward at the image border so that every window lies
//! whole inside the image (a border pixel gets the measure of the nearest full window).

use rayon::prelude::*;

/// Scale of the integer carrier: `round(CARRIER_ONE·cos(ωx))`.
const CARRIER_ONE: f64 = 2048.0;
/// Rows per parallel band (fixed, so the split does not depend on the thread count).
const BAND_ROWS: usize = 48;

/// Geometry of the operator, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Operator {
    /// Stripe period, pixels.
    pub period_px: f64,
    /// Whether the stripes run along image rows (carrier along `y`).
    pub horizontal_stripes: bool,
    /// Window length across the stripes, pixels.
    pub n_across: usize,
    /// Window length along the stripes, pixels.
    pub n_along: usize,
    /// Grey level at or above which a pixel counts as saturated.
    pub saturation_level: u8,
}

impl Operator {
    /// Window width and height in image axes.
    pub fn window_wh(&self) -> (usize, usize) {
        if self.horizontal_stripes {
            (self.n_along, self.n_across)
        } else {
            (self.n_across, self.n_along)
        }
    }
}

/// The focus measures of one row, handed to a consumer.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowMeasures<'a> {
    /// Normalised ratio `q = (g_n − g_f)/(g_n + g_f)` of the two energies (`0` where both
    /// are zero).
    pub ratio: &'a [f32],
    /// `(g_n + g_f)/2`: the squared stripe amplitude, grey levels².
    pub energy: &'a [f32],
    /// Fraction of the window's pixels saturated in either image.
    pub saturated: &'a [f32],
}

/// The focus measures of a near/far pair, per pixel.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FocusMeasures {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Normalised ratio, see [`Measure::ratio`].
    pub ratio: Vec<f32>,
    /// Stripe amplitude, grey levels.
    pub amplitude: Vec<f32>,
    /// Saturated fraction of the window.
    pub saturated: Vec<f32>,
}

/// Integer carrier `(cos, sin)` at each coordinate across the stripes.
fn carrier(len: usize, period_px: f64) -> (Vec<i32>, Vec<i32>) {
    let w = std::f64::consts::TAU / period_px;
    let c = (0..len)
        .map(|i| (CARRIER_ONE * (w * i as f64).cos()).round() as i32)
        .collect();
    let s = (0..len)
        .map(|i| (CARRIER_ONE * (w * i as f64).sin()).round() as i32)
        .collect();
    (c, s)
}

/// Start of the window of length `n` around `i` in `0..len`, moved inside.
#[inline]
fn window_start(i: usize, n: usize, len: usize) -> usize {
    i.saturating_sub(n / 2).min(len - n)
}

/// Row-major transpose.
fn transpose<T: Copy + Default>(v: &[T], width: usize, height: usize) -> Vec<T> {
    let mut out = vec![T::default(); v.len()];
    for y in 0..height {
        for x in 0..width {
            out[x * height + y] = v[y * width + x];
        }
    }
    out
}

/// Fills the two images of `out` (`width × height`, row-major) row by row:
/// `emit(measures, row_a, row_b)` gets the measures of one row of the pair. Bands of rows
/// run in parallel.
fn measure_vertical<T: Send, U: Send>(
    near: &[u8],
    far: &[u8],
    width: usize,
    height: usize,
    op: &Operator,
    out: (&mut [T], &mut [U]),
    emit: &(impl Fn(RowMeasures<'_>, &mut [T], &mut [U]) + Sync),
) {
    let (ww, wh) = (op.n_across, op.n_along);
    let (cos, sin) = carrier(width, op.period_px);
    let n = (ww * wh) as f32;
    let norm = 2.0 / (n * CARRIER_ONE as f32);
    let inv_n = 1.0 / n;
    let sat = op.saturation_level;
    let (out_a, out_b) = out;
    out_a
        .par_chunks_mut(BAND_ROWS * width)
        .zip(out_b.par_chunks_mut(BAND_ROWS * width))
        .enumerate()
        .for_each(|(band, (band_a, band_b))| {
            let y_first = band * BAND_ROWS;
            let y_last = (y_first + BAND_ROWS).min(height) - 1;
            let row = |r: usize| {
                (
                    &near[r * width..(r + 1) * width],
                    &far[r * width..(r + 1) * width],
                )
            };
            // Column sums over the window rows: near, far, saturated count.
            let (mut sn, mut sf, mut ss) =
                (vec![0i32; width], vec![0i32; width], vec![0i32; width]);
            let mut start = window_start(y_first, wh, height);
            for r in start..start + wh {
                let (a, b) = row(r);
                for x in 0..width {
                    sn[x] += i32::from(a[x]);
                    sf[x] += i32::from(b[x]);
                    ss[x] += i32::from(a[x] >= sat) | i32::from(b[x] >= sat);
                }
            }
            // Prefix sums across: near·cos, near·sin, far·cos, far·sin, saturated.
            let mut p: [Vec<i32>; 5] = std::array::from_fn(|_| vec![0i32; width + 1]);
            let (mut ratio, mut energy, mut satf) =
                (vec![0f32; width], vec![0f32; width], vec![0f32; width]);
            for ((y, row_a), row_b) in (y_first..=y_last)
                .zip(band_a.chunks_mut(width))
                .zip(band_b.chunks_mut(width))
            {
                let y0 = window_start(y, wh, height);
                while start < y0 {
                    let ((ai, bi), (ao, bo)) = (row(start + wh), row(start));
                    for x in 0..width {
                        sn[x] += i32::from(ai[x]) - i32::from(ao[x]);
                        sf[x] += i32::from(bi[x]) - i32::from(bo[x]);
                        ss[x] += (i32::from(ai[x] >= sat) | i32::from(bi[x] >= sat))
                            - (i32::from(ao[x] >= sat) | i32::from(bo[x] >= sat));
                    }
                    start += 1;
                }
                let (mut a0, mut a1, mut a2, mut a3, mut a4) = (0i32, 0i32, 0i32, 0i32, 0i32);
                for x in 0..width {
                    // Wrapping: only window differences are used, and they fit in i32.
                    a0 = a0.wrapping_add(sn[x].wrapping_mul(cos[x]));
                    a1 = a1.wrapping_add(sn[x].wrapping_mul(sin[x]));
                    a2 = a2.wrapping_add(sf[x].wrapping_mul(cos[x]));
                    a3 = a3.wrapping_add(sf[x].wrapping_mul(sin[x]));
                    a4 += ss[x];
                    p[0][x + 1] = a0;
                    p[1][x + 1] = a1;
                    p[2][x + 1] = a2;
                    p[3][x + 1] = a3;
                    p[4][x + 1] = a4;
                }
                // Window sums: p[x0 + ww] − p[x0], with x0 = x − ww/2 inside, clamped at the
                // borders; the interior is one straight loop over shifted slices.
                let lo = ww / 2;
                let x_end = width - ww + lo + 1;
                let finish = |x0: usize,
                              len: usize,
                              ratio: &mut [f32],
                              energy: &mut [f32],
                              satf: &mut [f32]| {
                    let d = |k: usize| (&p[k][x0 + ww..x0 + ww + len], &p[k][x0..x0 + len]);
                    let ((h0, l0), (h1, l1), (h2, l2), (h3, l3), (h4, l4)) =
                        (d(0), d(1), d(2), d(3), d(4));
                    for i in 0..len {
                        let nc = h0[i].wrapping_sub(l0[i]) as f32 * norm;
                        let ns = h1[i].wrapping_sub(l1[i]) as f32 * norm;
                        let fc = h2[i].wrapping_sub(l2[i]) as f32 * norm;
                        let fs = h3[i].wrapping_sub(l3[i]) as f32 * norm;
                        let gn = nc * nc + ns * ns;
                        let gf = fc * fc + fs * fs;
                        let sum = gn + gf;
                        // `sum` is 0 only where both images are flat: q = 0 there.
                        ratio[i] = (gn - gf) / sum.max(f32::MIN_POSITIVE);
                        energy[i] = 0.5 * sum;
                        satf[i] = (h4[i] - l4[i]) as f32 * inv_n;
                    }
                };
                for x in (0..lo).chain(x_end..width) {
                    let x0 = window_start(x, ww, width);
                    finish(
                        x0,
                        1,
                        &mut ratio[x..x + 1],
                        &mut energy[x..x + 1],
                        &mut satf[x..x + 1],
                    );
                }
                finish(
                    0,
                    x_end - lo,
                    &mut ratio[lo..x_end],
                    &mut energy[lo..x_end],
                    &mut satf[lo..x_end],
                );
                emit(
                    RowMeasures {
                        ratio: &ratio,
                        energy: &energy,
                        saturated: &satf,
                    },
                    row_a,
                    row_b,
                );
            }
        });
}

/// Maps every pixel's measures through `emit(measures_of_a_row, row_a, row_b)` into two
/// `width × height` images. Stripes along the rows are handled on the transposed images (so
/// `emit` then sees columns), and the results are transposed back.
#[allow(clippy::type_complexity)]
pub(crate) fn map_measures<T: Send + Copy + Default, U: Send + Copy + Default>(
    near: &[u8],
    far: &[u8],
    width: usize,
    height: usize,
    op: &Operator,
    emit: &(impl Fn(RowMeasures<'_>, &mut [T], &mut [U]) + Sync),
) -> (Vec<T>, Vec<U>) {
    let mut a = vec![T::default(); width * height];
    let mut b = vec![U::default(); width * height];
    if op.horizontal_stripes {
        let (tn, tf) = (
            transpose(near, width, height),
            transpose(far, width, height),
        );
        measure_vertical(&tn, &tf, height, width, op, (&mut a, &mut b), emit);
        (transpose(&a, height, width), transpose(&b, height, width))
    } else {
        measure_vertical(near, far, width, height, op, (&mut a, &mut b), emit);
        (a, b)
    }
}

/// The focus measures of `near` and `far` as images.
pub(crate) fn measure(
    near: &[u8],
    far: &[u8],
    width: usize,
    height: usize,
    op: &Operator,
) -> FocusMeasures {
    let (all, _): (Vec<[f32; 3]>, Vec<u8>) = map_measures(
        near,
        far,
        width,
        height,
        op,
        &|m: RowMeasures<'_>, o: &mut [[f32; 3]], _: &mut [u8]| {
            for (i, o) in o.iter_mut().enumerate() {
                *o = [m.ratio[i], m.energy[i].sqrt(), m.saturated[i]];
            }
        },
    );
    FocusMeasures {
        width,
        height,
        ratio: all.iter().map(|m| m[0]).collect(),
        amplitude: all.iter().map(|m| m[1]).collect(),
        saturated: all.iter().map(|m| m[2]).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn op(n_across: usize, n_along: usize) -> Operator {
        Operator {
            period_px: 6.0,
            horizontal_stripes: false,
            n_across,
            n_along,
            saturation_level: 255,
        }
    }

    /// Vertical stripes `dc + amp·cos(2πx/6 + phase)`.
    fn stripes(w: usize, h: usize, dc: f64, amp: f64, phase: f64) -> Vec<u8> {
        (0..w * h)
            .map(|i| {
                (dc + amp * (std::f64::consts::TAU * (i % w) as f64 / 6.0 + phase).cos()).round()
                    as u8
            })
            .collect()
    }

    #[test]
    fn measures_the_stripe_amplitude_whatever_the_phase_and_mean_level() {
        let (w, h) = (60, 30);
        for (dc, phase) in [(128.0, 0.0), (160.0, 1.0), (90.0, 2.5)] {
            let near = stripes(w, h, dc, 80.0, phase);
            let far = stripes(w, h, dc, 40.0, phase);
            let m = measure(&near, &far, w, h, &op(12, 9));
            // Energies 6400 and 1600: q = 0.6, amplitude √4000 (rounding to 8 bits moves
            // them a little: the same six phases repeat, so rounding does not average out).
            for i in 0..w * h {
                assert!(
                    (m.ratio[i] - 0.6).abs() < 0.008,
                    "q {} at {i}, mean level {dc}",
                    m.ratio[i]
                );
                assert!(
                    (m.amplitude[i] - 4000f32.sqrt()).abs() < 0.4,
                    "amplitude {} at {i}",
                    m.amplitude[i]
                );
                assert_eq!(m.saturated[i], 0.0);
            }
        }
    }

    #[test]
    fn horizontal_stripes_are_measured_along_columns() {
        let (w, h) = (30, 60);
        let transpose =
            |v: &[u8]| -> Vec<u8> { (0..w * h).map(|i| v[(i % w) * h + i / w]).collect() };
        let near = transpose(&stripes(h, w, 120.0, 30.0, 0.4));
        let far = transpose(&stripes(h, w, 120.0, 30.0, 0.4));
        let m = measure(
            &near,
            &far,
            w,
            h,
            &Operator {
                horizontal_stripes: true,
                ..op(12, 9)
            },
        );
        assert!(m.ratio.iter().all(|q| q.abs() < 0.01));
        assert!(
            m.amplitude.iter().all(|a| (a - 30.0).abs() < 0.5),
            "{:?}",
            &m.amplitude[..5]
        );
        // Read across the wrong axis, the same images carry no stripes.
        let wrong = measure(&near, &far, w, h, &op(12, 9));
        assert!(wrong.amplitude.iter().all(|&a| a < 1.0));
    }

    #[test]
    fn counts_saturated_pixels_in_the_window() {
        let (w, h) = (24, 12);
        let near = stripes(w, h, 200.0, 80.0, 0.0);
        let far = stripes(w, h, 100.0, 10.0, 0.0);
        let m = measure(&near, &far, w, h, &op(12, 12));
        // 200 + 80·cos reaches 255 at phase 0 only: one pixel in six.
        assert!(
            m.saturated.iter().all(|&s| (s - 1.0 / 6.0).abs() < 1e-6),
            "{:?}",
            &m.saturated[..4]
        );
    }

    #[test]
    fn bands_and_rows_do_not_change_the_result() {
        // A taller image than one band, with a depth-like gradient of the far amplitude.
        let (w, h) = (40, 100);
        let near = stripes(w, h, 120.0, 30.0, 0.0);
        let far: Vec<u8> = (0..w * h)
            .map(|i| {
                (120.0
                    + (10.0 + 0.2 * (i / w) as f64)
                        * (std::f64::consts::TAU * (i % w) as f64 / 6.0).cos())
                .round() as u8
            })
            .collect();
        let m = measure(&near, &far, w, h, &op(12, 7));
        // Direct sums at a few pixels.
        for &(x, y) in &[(0usize, 0usize), (20, 31), (20, 32), (39, 99), (5, 64)] {
            let (x0, y0) = (window_start(x, 12, w), window_start(y, 7, h));
            let (cos, sin) = carrier(w, 6.0);
            let mut s = [0i64; 4];
            for yy in y0..y0 + 7 {
                for xx in x0..x0 + 12 {
                    let (a, b) = (i64::from(near[yy * w + xx]), i64::from(far[yy * w + xx]));
                    s[0] += a * i64::from(cos[xx]);
                    s[1] += a * i64::from(sin[xx]);
                    s[2] += b * i64::from(cos[xx]);
                    s[3] += b * i64::from(sin[xx]);
                }
            }
            let gn = (s[0] * s[0] + s[1] * s[1]) as f64;
            let gf = (s[2] * s[2] + s[3] * s[3]) as f64;
            let q = (gn - gf) / (gn + gf);
            assert!(
                (f64::from(m.ratio[y * w + x]) - q).abs() < 1e-5,
                "({x}, {y}): {} vs {q}",
                m.ratio[y * w + x]
            );
        }
    }
}
