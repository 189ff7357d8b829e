//! The 2-D infinite symmetric exponential filter, applied separably as first-order
//! recursive passes (fact sheet §3d).
//!
//! Along one axis, with `0 < b < 1`: causal `y⁺[n] = (1−b)·x[n] + b·y⁺[n−1]`, anticausal
//! `y⁻[n] = (1−b)·x[n] + b·y⁻[n+1]`, and `y = (y⁺ + y⁻ − (1−b)·x)/(1+b)`, which is the
//! convolution with `h[n] = ((1−b)/(1+b))·b^|n|` (unit sum). The passes start from the
//! edge pixel's value (the steady state of a constant extension), so a flat image stays
//! flat up to its borders.
//!
//! The vertical passes run over column strips in parallel, each strip row by row (the loop
//! over a strip's row vectorises); the horizontal passes run along each row, several rows
//! interleaved so that their recursions overlap, bands of rows in parallel. The arithmetic
//! of a pixel does not depend on the split.

use rayon::prelude::*;

/// Columns per strip of the vertical passes.
const STRIP: usize = 64;
/// Rows per band of the horizontal passes.
const BAND_ROWS: usize = 16;
/// Rows whose horizontal recursions are interleaved.
const LANES: usize = 8;

/// Smooths the 8-bit image `x` (`w × h`, row-major) with the ISEF of parameter `b` into
/// `out`; `strips` is scratch space.
pub(crate) fn isef_2d(
    x: &[u8],
    w: usize,
    h: usize,
    b: f32,
    strips: &mut Vec<Vec<f32>>,
    out: &mut Vec<f32>,
) {
    vertical(x, w, h, b, strips);
    out.resize(w * h, 0.0);
    horizontal(strips, w, h, b, out);
}

/// The vertical passes; strip `s` holds columns `s·STRIP..` row by row.
fn vertical(x: &[u8], w: usize, h: usize, b: f32, strips: &mut Vec<Vec<f32>>) {
    let a = 1.0 - b;
    let k = 1.0 / (1.0 + b);
    strips.resize_with(w.div_ceil(STRIP), Vec::new);
    strips.truncate(w.div_ceil(STRIP));
    strips.par_iter_mut().enumerate().for_each(|(s, out)| {
        let (x0, x1) = (s * STRIP, ((s + 1) * STRIP).min(w));
        let n = x1 - x0;
        let row = |y: usize| &x[y * w + x0..y * w + x1];
        out.resize(n * h, 0.0);
        let mut p: Vec<f32> = row(0).iter().map(|&v| f32::from(v)).collect();
        for (y, o) in out.chunks_mut(n).enumerate() {
            for ((pi, oi), &xi) in p.iter_mut().zip(o.iter_mut()).zip(row(y)) {
                *pi = a * f32::from(xi) + b * *pi;
                *oi = *pi;
            }
        }
        let mut q: Vec<f32> = row(h - 1).iter().map(|&v| f32::from(v)).collect();
        for (y, o) in out.chunks_mut(n).enumerate().rev() {
            for ((qi, oi), &xi) in q.iter_mut().zip(o.iter_mut()).zip(row(y)) {
                let xf = f32::from(xi);
                *qi = a * xf + b * *qi;
                *oi = (*oi + *qi - a * xf) * k;
            }
        }
    });
}

/// The horizontal passes over the strips' rows, into the row-major image `out`.
fn horizontal(strips: &[Vec<f32>], w: usize, h: usize, b: f32, out: &mut [f32]) {
    let a = 1.0 - b;
    let k = 1.0 / (1.0 + b);
    let _ = h;
    out.par_chunks_mut(BAND_ROWS * w)
        .enumerate()
        .for_each(|(band, rows_out)| {
            let y_first = band * BAND_ROWS;
            // Gather the band's rows from the strips.
            for (i, row) in rows_out.chunks_mut(w).enumerate() {
                let y = y_first + i;
                for (s, strip) in strips.iter().enumerate() {
                    let (x0, x1) = (s * STRIP, ((s + 1) * STRIP).min(w));
                    let n = x1 - x0;
                    row[x0..x1].copy_from_slice(&strip[y * n..(y + 1) * n]);
                }
            }
            let mut fwd = vec![0f32; LANES * w];
            for rows in rows_out.chunks_mut(LANES * w) {
                if rows.len() == LANES * w {
                    interleaved(rows, &mut fwd, w, a, b, k);
                } else {
                    for row in rows.chunks_mut(w) {
                        one_row(row, &mut fwd[..w], a, b, k);
                    }
                }
            }
        });
}

/// Both horizontal passes on `LANES` rows at once, in place. Lane `l`'s causal output at
/// column `i` is kept in `fwd[i·LANES + l]`.
fn interleaved(rows: &mut [f32], fwd: &mut [f32], w: usize, a: f32, b: f32, k: f32) {
    let mut p: [f32; LANES] = std::array::from_fn(|l| rows[l * w]);
    for i in 0..w {
        for l in 0..LANES {
            p[l] = a * rows[l * w + i] + b * p[l];
        }
        fwd[i * LANES..(i + 1) * LANES].copy_from_slice(&p);
    }
    let mut q: [f32; LANES] = std::array::from_fn(|l| rows[l * w + w - 1]);
    for i in (0..w).rev() {
        for l in 0..LANES {
            let xi = rows[l * w + i];
            q[l] = a * xi + b * q[l];
            rows[l * w + i] = (fwd[i * LANES + l] + q[l] - a * xi) * k;
        }
    }
}

/// Both horizontal passes on one row (the same arithmetic as one lane of [`interleaved`]).
fn one_row(row: &mut [f32], fwd: &mut [f32], a: f32, b: f32, k: f32) {
    let w = row.len();
    let mut p = row[0];
    for i in 0..w {
        p = a * row[i] + b * p;
        fwd[i] = p;
    }
    let mut q = row[w - 1];
    for i in (0..w).rev() {
        let xi = row[i];
        q = a * xi + b * q;
        row[i] = (fwd[i] + q - a * xi) * k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct convolution with `((1−b)/(1+b))·b^|n|` in both axes, constant extension.
    fn direct(x: &[u8], w: usize, h: usize, b: f64) -> Vec<f64> {
        let c = (1.0 - b) / (1.0 + b);
        let reach = 60i64;
        let at = |xx: i64, yy: i64| {
            f64::from(
                x[(yy.clamp(0, h as i64 - 1) as usize) * w + xx.clamp(0, w as i64 - 1) as usize],
            )
        };
        let mut out = vec![0.0; w * h];
        for y in 0..h as i64 {
            for xx in 0..w as i64 {
                let mut s = 0.0;
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        s += c * c * b.powi((dx.abs() + dy.abs()) as i32) * at(xx + dx, y + dy);
                    }
                }
                out[(y as usize) * w + xx as usize] = s;
            }
        }
        out
    }

    #[test]
    fn equals_the_direct_convolution_with_the_exponential_kernel() {
        // Odd sizes: partial strips and bands, rows outside the interleaved groups.
        let (w, h) = (70, 23);
        let x: Vec<u8> = (0..w * h)
            .map(|i| ((i * 37 + (i / w) * 11) % 251) as u8)
            .collect();
        let b = 0.55;
        let mut got = Vec::new();
        isef_2d(&x, w, h, b as f32, &mut Vec::new(), &mut got);
        let want = direct(&x, w, h, b);
        for i in 0..w * h {
            assert!(
                (f64::from(got[i]) - want[i]).abs() < 2e-3,
                "pixel {i}: {} vs {}",
                got[i],
                want[i]
            );
        }
    }

    #[test]
    fn a_flat_image_stays_flat() {
        let x = vec![77u8; 50 * 40];
        let mut s = Vec::new();
        isef_2d(&x, 50, 40, 0.9, &mut Vec::new(), &mut s);
        assert!(s.iter().all(|&v| (v - 77.0).abs() < 1e-3));
    }
}
