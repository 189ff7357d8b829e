//! Acceptance of the best hypothesis: the tests that tell the target from look-alikes.

use super::{CylinderFit, Model, RejectedCandidate, Rejection, Search};
use crate::geom::{add_scaled, basis, circle_free_radius, dot, norm, sub};

/// The trimmed extent `[lo, hi]` of `t` (1 % at each end).
fn extent(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    let k = (t.len() as f64 * 0.01) as usize;
    (t[k], t[t.len() - 1 - k])
}

/// The radius of a free-radius circle through the points near the model's surface in the
/// middle 60 % of its height (away from a bottle's shoulder or a cup's base): first
/// those within a wide band of the known radius (so that a surface a few millimetres off is
/// not cut in half by the inlier band), then those within the inlier band of that fit.
fn free_radius(s: &Search<'_>, m: &Model, axis: [f64; 3], (lo, hi): (f64, f64)) -> f64 {
    let cfg = s.cfg;
    let (b1, b2) = basis(axis);
    let c0 = [dot(m.origin, b1), dot(m.origin, b2)];
    let near = |r: f64, band: f64, c: [f64; 2]| -> Vec<[f64; 2]> {
        (0..s.cloud.len())
            .filter_map(|i| {
                let (p, n) = (s.p(i), s.n(i));
                let t = dot(sub(p, m.origin), axis);
                if t < lo + 0.2 * (hi - lo) || t > hi - 0.2 * (hi - lo) {
                    return None;
                }
                let q = [dot(p, b1), dot(p, b2)];
                let (dx, dy) = (q[0] - c[0], q[1] - c[1]);
                let rho = dx.hypot(dy);
                let radial = [dx / rho, dy / rho];
                let ok = (rho - r).abs() < band
                    && radial[0] * dot(n, b1) + radial[1] * dot(n, b2) >= s.cos_min;
                ok.then_some(q)
            })
            .collect()
    };
    let wide = near(cfg.radius_m, (3.0 * cfg.inlier_band_m).max(0.012), c0);
    let Some((c1, r1)) = circle_free_radius(&wide, c0, cfg.radius_m) else {
        return 0.0;
    };
    let close = near(r1, cfg.inlier_band_m, c1);
    circle_free_radius(&close, c1, r1).map_or(r1, |(_, r)| r)
}

/// The arc (degrees) the inliers cover around the axis: 360° less the largest gap between
/// their angles.
fn arc_deg(s: &Search<'_>, m: &Model, axis: [f64; 3], inl: &[u32]) -> f64 {
    let (b1, b2) = basis(axis);
    let mut angles: Vec<f64> = inl
        .iter()
        .map(|&i| {
            let v = sub(s.p(i as usize), m.origin);
            dot(v, b2).atan2(dot(v, b1))
        })
        .collect();
    if angles.len() < 2 {
        return 0.0;
    }
    angles.sort_by(f64::total_cmp);
    let mut gap = angles[0] + std::f64::consts::TAU - angles[angles.len() - 1];
    for w in angles.windows(2) {
        gap = gap.max(w[1] - w[0]);
    }
    (std::f64::consts::TAU - gap).to_degrees()
}

/// The bands at the top and the bottom of the inliers that give the axis's direction in the
/// image and tell whether the border cuts the top, metres.
const END_BAND_M: f64 = 0.01;

/// Least arc around the axis of a candidate cut at the side by the image border, degrees (the
/// near half of a cylinder seen whole covers about 150–200° in the SR4000's noise).
const BORDER_MIN_ARC_DEG: f64 = 130.0;

/// Whether the image border (within `border_px`) cuts the candidate so that its centre is
/// not seen. The border may cut the cylinder's side (the circle fit of the known radius still
/// finds the axis from the arc that is seen, and the full height is seen), provided at least
/// [`BORDER_MIN_ARC_DEG`] of its surface shows (with less, its axis and the neck a bottle
/// would have above it may lie beyond the border); but not its top, which fixes the height
/// and so the centre: cut when an inlier of the top centimetre touches a border that the axis
/// runs into in the image (from the mean pixel of the bottom centimetre's inliers to the
/// top's, within 45° of the border's outward normal). `ts` are the inliers' positions along
/// the axis, `(lo, hi)` their extent.
fn cut_by_border(s: &Search<'_>, inl: &[u32], ts: &[f64], (lo, hi): (f64, f64), arc: f64) -> bool {
    let (w, h) = (s.cloud.width() as f64, s.cloud.height() as f64);
    let b = s.cfg.border_px as f64;
    let pixel = |i: u32| {
        let px = s.cloud.pixel[i as usize] as usize;
        [(px % s.cloud.width()) as f64, (px / s.cloud.width()) as f64]
    };
    // The outward normals of the borders pixel `i` touches.
    let borders = |i: u32| {
        let [u, v] = pixel(i);
        [
            (u < b, [-1.0, 0.0]),
            (u + b >= w, [1.0, 0.0]),
            (v < b, [0.0, -1.0]),
            (v + b >= h, [0.0, 1.0]),
        ]
        .into_iter()
        .filter(|(touched, _)| *touched)
        .map(|(_, outward)| outward)
    };
    if !inl.iter().any(|&i| borders(i).next().is_some()) {
        return false;
    }
    if arc < BORDER_MIN_ARC_DEG {
        return true;
    }
    let band = |keep: &dyn Fn(f64) -> bool| -> Vec<u32> {
        inl.iter()
            .zip(ts)
            .filter(|(_, t)| keep(**t))
            .map(|(&i, _)| i)
            .collect()
    };
    let top = band(&|t| t > hi - END_BAND_M);
    let mean = |v: &[u32]| {
        let sum = v.iter().fold([0.0, 0.0], |a, &i| {
            let p = pixel(i);
            [a[0] + p[0], a[1] + p[1]]
        });
        sum.map(|c| c / v.len().max(1) as f64)
    };
    let (mt, mb) = (mean(&top), mean(&band(&|t| t < lo + END_BAND_M)));
    let d = [mt[0] - mb[0], mt[1] - mb[1]];
    let dn = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
    let runs_into = |outward: [f64; 2]| (d[0] * outward[0] + d[1] * outward[1]) / dn > 0.7;
    top.iter().any(|&i| borders(i).any(runs_into))
}

pub(super) fn judge(
    s: &Search<'_>,
    m: &Model,
    inl: &[u32],
) -> std::result::Result<CylinderFit, RejectedCandidate> {
    let cfg = s.cfg;
    let mut axis = m.axis;
    let tilt_deg = s.belt.map_or(0.0, |b| {
        dot(axis, b.normal)
            .abs()
            .clamp(0.0, 1.0)
            .acos()
            .to_degrees()
    });
    if let Some(b) = s.belt {
        if dot(axis, b.normal) < 0.0 {
            axis = axis.map(|x| -x);
        }
    } else if axis[1] > 0.0 {
        axis = axis.map(|x| -x);
    }
    let mut points_above = 0;
    let arc = arc_deg(s, m, axis, inl);
    let reject = |reason, visible_height_m, fitted_radius_m, surface_fraction, points_above| {
        RejectedCandidate {
            reason,
            inliers: inl.len(),
            visible_height_m,
            fitted_radius_m,
            tilt_deg,
            surface_fraction,
            points_above,
            arc_deg: arc,
            axis_point: m.origin,
            axis,
        }
    };
    if inl.len() < cfg.min_inliers {
        return Err(reject(Rejection::TooFewInliers, 0.0, 0.0, 0.0, 0));
    }
    let ts: Vec<f64> = inl
        .iter()
        .map(|&i| dot(sub(s.p(i as usize), m.origin), axis))
        .collect();
    let (lo, hi) = extent(ts.clone());
    let visible = hi - lo;
    let fitted = free_radius(s, m, axis, (lo, hi));
    let near = (0..s.cloud.len())
        .filter(|&i| {
            let v = sub(s.p(i), m.origin);
            let t = dot(v, axis);
            let rho = norm(add_scaled(v, -t, axis));
            t >= lo
                && t <= hi
                && rho > cfg.radius_m - 2.0 * cfg.inlier_band_m
                && rho < cfg.radius_m + 0.03
        })
        .count();
    let fraction = inl.len() as f64 / near.max(1) as f64;
    for i in 0..s.cloud.len() {
        let v = sub(s.p(i), m.origin);
        let t = dot(v, axis);
        if t > hi + 0.01 && t < hi + 0.10 && norm(add_scaled(v, -t, axis)) < cfg.radius_m {
            points_above += 1;
        }
    }
    if s.belt.is_some() && tilt_deg > cfg.max_axis_tilt_deg {
        return Err(reject(
            Rejection::Tilted,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    if visible < cfg.min_height_m {
        return Err(reject(
            Rejection::TooShort,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    if (fitted - cfg.radius_m).abs() > cfg.radius_tolerance_m {
        return Err(reject(
            Rejection::WrongRadius,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    if fraction < cfg.min_surface_fraction {
        return Err(reject(
            Rejection::NotRound,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    if cfg.border_px > 0 && cut_by_border(s, inl, &ts, (lo, hi), arc) {
        return Err(reject(
            Rejection::AtBorder,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    if arc < cfg.min_arc_deg {
        return Err(reject(
            Rejection::NarrowArc,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    if points_above as f64 > cfg.max_points_above * inl.len() as f64 {
        return Err(reject(
            Rejection::ContinuesAbove,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    // Bottom on the belt when there is one.
    let bottom = match s.belt {
        Some(b) => {
            let denom = dot(b.normal, axis);
            if denom.abs() > 1e-6 {
                (-b.distance(m.origin) / denom).min(lo)
            } else {
                lo
            }
        }
        None => lo,
    };
    if hi - bottom > cfg.max_height_m {
        return Err(reject(
            Rejection::TooTall,
            visible,
            fitted,
            fraction,
            points_above,
        ));
    }
    let centre = add_scaled(m.origin, 0.5 * (bottom + hi), axis);
    Ok(CylinderFit {
        centre,
        axis,
        radius_m: cfg.radius_m,
        fitted_radius_m: fitted,
        height_m: hi - bottom,
        visible_height_m: visible,
        surface_fraction: fraction,
        arc_deg: arc,
        inliers: inl.to_vec(),
        iterations: 0,
    })
}
