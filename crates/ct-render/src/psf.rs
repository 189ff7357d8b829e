//! Depth-dependent defocus blur: a disc point-spread function per source pixel, applied as a
//! normalised gather with an occlusion rule.
//!
//! **PSF.** A scene point whose blur circle on the sensor has diameter `b` pixels spreads its
//! light uniformly over that disc (geometric optics of a thin lens). Each source pixel `q`
//! gives a receiving pixel `p` at distance `ρ` the weight `clamp(b_q/2 + 0.5 − ρ, 0, 1)`, an
//! approximation of the area of pixel `p` inside the disc, divided by the sum of those
//! weights over the whole disc so that every source spreads exactly its own light. The disc
//! integrated over a pixel has, along one axis, the variance `b²/16 + 1/12` px².
//!
//! **Occlusion.** A source farther than the receiving pixel's own surface (by more than
//! [`occlusion_tolerance_m`]) does not reach it: the nearer surface blocks that light. So a
//! blurred background never bleeds over a sharper foreground, while a blurred foreground
//! spreads over the background behind it, as partial occlusion does in a real lens. Each
//! pixel is normalised by the weight it actually gathered.
//!
//! **Limits.** Blur diameters are capped at `2·`[`MAX_RADIUS_PX`] pixels; pixels with no
//! surface count as infinitely far.

use std::sync::OnceLock;

use rayon::prelude::*;

/// Largest blur radius applied, pixels.
pub const MAX_RADIUS_PX: f32 = 32.0;

/// Radius steps per pixel of the normalisation table.
const STEPS_PER_PX: f32 = 64.0;

/// Side of the tiles used to bound the search window.
const TILE: usize = 16;

/// Sources this much farther than the receiving surface are hidden by it.
pub fn occlusion_tolerance_m(depth_m: f32) -> f32 {
    (0.005 * depth_m).max(0.002)
}

/// Weight a source of blur radius `r` (px) gives a pixel at distance `rho` (px).
#[inline]
fn coverage(r: f32, rho: f32) -> f32 {
    (r + 0.5 - rho).clamp(0.0, 1.0)
}

/// `1 / Σ coverage(r, |d|)` over the integer lattice, tabulated over `r`.
fn inverse_norms() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let reach = MAX_RADIUS_PX as i32 + 2;
        let mut rhos: Vec<f32> = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                rhos.push(((dx * dx + dy * dy) as f32).sqrt());
            }
        }
        rhos.sort_by(f32::total_cmp);
        let n = (MAX_RADIUS_PX * STEPS_PER_PX) as usize + 2;
        (0..n)
            .map(|i| {
                let r = i as f32 / STEPS_PER_PX;
                let sum: f64 = rhos.iter().take_while(|&&rho| rho < r + 0.5).map(|&rho| f64::from(coverage(r, rho))).sum();
                (1.0 / sum) as f32
            })
            .collect()
    })
}

#[inline]
fn inverse_norm(table: &[f32], r: f32) -> f32 {
    let t = r * STEPS_PER_PX;
    let i = (t as usize).min(table.len() - 2);
    let f = t - i as f32;
    table[i] * (1.0 - f) + table[i + 1] * f
}

/// Blurs `radiance` (row-major `w × h`) where source pixel `q` has blur-circle diameter
/// `diameter_px[q]` and depth `depth_m[q]` (`0` = no surface). Rows run in parallel.
pub(crate) fn defocus(radiance: &[f32], depth_m: &[f32], diameter_px: &[f32], w: usize, h: usize) -> Vec<f32> {
    let table = inverse_norms();
    // Per source: radius + 0.5, normalisation, depth (∞ for none), radiance.
    let src: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            let r = (diameter_px[i] / 2.0).clamp(0.0, MAX_RADIUS_PX);
            let z = if depth_m[i] > 0.0 { depth_m[i] } else { f32::INFINITY };
            [r + 0.5, inverse_norm(table, r), z, radiance[i]]
        })
        .collect();
    // Largest radius per tile, then the largest that can reach each tile.
    let (tw, th) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let mut tile_max = vec![0f32; tw * th];
    for y in 0..h {
        for x in 0..w {
            let t = &mut tile_max[(y / TILE) * tw + x / TILE];
            *t = t.max(src[y * w + x][0]);
        }
    }
    let reach_tiles = ((MAX_RADIUS_PX + 1.0) as usize).div_ceil(TILE) as isize;
    let mut window = vec![0usize; tw * th];
    for ty in 0..th as isize {
        for tx in 0..tw as isize {
            let mut r = 0.5f32;
            for sy in (ty - reach_tiles).max(0)..=(ty + reach_tiles).min(th as isize - 1) {
                for sx in (tx - reach_tiles).max(0)..=(tx + reach_tiles).min(tw as isize - 1) {
                    let m = tile_max[sy as usize * tw + sx as usize];
                    // Gap between the tiles, in pixels, along each axis.
                    let gap = |a: isize, b: isize| ((a - b).abs() - 1).max(0) as f32 * TILE as f32;
                    let g = gap(sx, tx).hypot(gap(sy, ty));
                    if g <= m {
                        r = r.max(m);
                    }
                }
            }
            window[ty as usize * tw + tx as usize] = r.ceil() as usize;
        }
    }
    let mut out = vec![0f32; w * h];
    out.par_chunks_mut(w.max(1)).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let zp = src[y * w + x][2];
            let z_limit = zp + occlusion_tolerance_m(zp);
            let r = window[(y / TILE) * tw + x / TILE] as isize;
            let (mut sum_w, mut sum_wi) = (0f32, 0f32);
            for dy in -r..=r {
                let qy = y as isize + dy;
                if qy < 0 || qy >= h as isize {
                    continue;
                }
                let row_q = &src[qy as usize * w..(qy as usize + 1) * w];
                let dy2 = (dy * dy) as f32;
                let x0 = (x as isize - r).max(0) as usize;
                let x1 = (x as isize + r).min(w as isize - 1) as usize;
                for (qx, q) in row_q.iter().enumerate().take(x1 + 1).skip(x0) {
                    let dx = qx as f32 - x as f32;
                    let rho = (dx * dx + dy2).sqrt();
                    if rho >= q[0] || q[2] > z_limit {
                        continue;
                    }
                    let wq = (q[0] - rho).min(1.0) * q[1];
                    sum_w += wq;
                    sum_wi += wq * q[3];
                }
            }
            *px = if sum_w > 0.0 { sum_wi / sum_w } else { src[y * w + x][3] };
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_blur_preserves_a_flat_field_and_spreads_a_point_over_its_disc() {
        let (w, h) = (41, 41);
        let depth = vec![1.0f32; w * h];
        let mut img = vec![0f32; w * h];
        img[20 * w + 20] = 1.0;
        let d = vec![9.0f32; w * h];
        let out = defocus(&img, &depth, &d, w, h);
        let total: f32 = out.iter().sum();
        assert!((total - 1.0).abs() < 1e-4, "energy {total}");
        assert!(out[20 * w + 24] > 0.0 && out[20 * w + 25] == 0.0, "radius 4.5 reaches 4 px, not 5");
        let flat = defocus(&vec![0.7f32; w * h], &depth, &d, w, h);
        assert!(flat.iter().all(|v| (v - 0.7).abs() < 1e-5));
    }

    #[test]
    fn a_far_blurred_background_does_not_bleed_over_a_sharp_foreground() {
        // Left half: bright background at 2 m, blur 12 px. Right half: dark foreground at
        // 1 m, sharp.
        let (w, h) = (60, 8);
        let mut img = vec![0f32; w * h];
        let mut depth = vec![0f32; w * h];
        let mut d = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let bg = x < 30;
                img[y * w + x] = if bg { 1.0 } else { 0.0 };
                depth[y * w + x] = if bg { 2.0 } else { 1.0 };
                d[y * w + x] = if bg { 12.0 } else { 0.0 };
            }
        }
        let out = defocus(&img, &depth, &d, w, h);
        assert!(out[4 * w + 30..4 * w + w].iter().all(|&v| v == 0.0), "background leaked: {:?}", &out[4 * w + 28..4 * w + 36]);
        // And a blurred foreground does spread over the background behind it.
        let (img2, d2): (Vec<f32>, Vec<f32>) = (0..w * h).map(|i| if i % w >= 30 { (1.0, 12.0) } else { (0.0, 0.0) }).unzip();
        let depth2: Vec<f32> = (0..w * h).map(|i| if i % w >= 30 { 1.0 } else { 2.0 }).collect();
        let out2 = defocus(&img2, &depth2, &d2, w, h);
        assert!(out2[4 * w + 27] > 0.0, "foreground blur should reach the background");
    }
}
