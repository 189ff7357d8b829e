//! The calibration marker for the ToF-to-robot calibration: a bright sphere of known radius
//! held by the hand.
//!
//! Candidates are the 4-connected blobs of pixels whose grey value (`amplitude · d²`, the
//! apparent reflectance) is at least `min_grey`. For each blob the sphere of the known radius
//! is fitted to its points (Gauss–Newton, started one radius behind the blob's centroid along
//! its viewing ray), then refitted to every measured point within `1.5 r` of that centre whose
//! distance from it is within `band_m` of `r` (the sphere's darker rim included). The marker
//! is the blob whose fit has the smallest RMS residual, if that is below `max_rms_m` and the
//! fit holds at least `min_points` points. The hand's flat faces, even when as bright, fit a
//! sphere badly.

use serde::{Deserialize, Serialize};

use crate::error::{Result, check_count, check_range};
use crate::frame::{Rays, TofCalibration, TofFrame};
use crate::geom::{add_scaled, norm, sphere_known_radius, sub, unit};

/// Settings of the marker search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerConfig {
    /// The sphere's radius, metres.
    pub radius_m: f64,
    /// Least `amplitude · d²` of a marker pixel.
    pub min_grey: f64,
    /// Farthest marker distance, metres.
    pub max_range_m: f64,
    /// Band around the sphere of the refit's points, metres.
    pub band_m: f64,
    /// Least points of the fit.
    pub min_points: usize,
    /// Largest RMS residual of an accepted fit, metres.
    pub max_rms_m: f64,
}

impl MarkerConfig {
    /// A sphere of radius `radius_m` at albedo ≥ 0.9 (the renderer's amplitude units) within
    /// 1.5 m.
    pub fn bright_sphere(radius_m: f64) -> Self {
        Self {
            radius_m,
            min_grey: 1.3,
            max_range_m: 1.5,
            band_m: 0.008,
            min_points: 15,
            max_rms_m: 0.004,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range("marker.radius_m", self.radius_m, 1e-3..=1.0, "1 mm to 1 m")?;
        check_range(
            "marker.min_grey",
            self.min_grey,
            0.0..=1e9,
            "a grey level >= 0",
        )?;
        check_range(
            "marker.max_range_m",
            self.max_range_m,
            0.01..=100.0,
            "1 cm to 100 m",
        )?;
        check_range("marker.band_m", self.band_m, 1e-5..=1.0, "10 µm to 1 m")?;
        check_count(
            "marker.min_points",
            self.min_points,
            4..=1_000_000,
            "at least 4 points",
        )?;
        check_range(
            "marker.max_rms_m",
            self.max_rms_m,
            1e-6..=1.0,
            "1 µm to 1 m",
        )?;
        Ok(())
    }
}

/// The marker found: its centre and the fit's quality.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MarkerFit {
    /// Sphere centre, camera frame, metres.
    pub centre: [f64; 3],
    /// Points of the final fit.
    pub points: usize,
    /// RMS of `|p − c| − r` over them, metres.
    pub rms_m: f64,
}

/// The marker sphere's centre in the camera frame, or `None` if no blob fits.
pub fn locate_marker(
    frame: &TofFrame,
    calib: &TofCalibration,
    radius_m: f64,
) -> Result<Option<[f64; 3]>> {
    Ok(locate_marker_with(frame, calib, &MarkerConfig::bright_sphere(radius_m))?.map(|m| m.centre))
}

/// [`locate_marker`] with every setting.
pub fn locate_marker_with(
    frame: &TofFrame,
    calib: &TofCalibration,
    cfg: &MarkerConfig,
) -> Result<Option<MarkerFit>> {
    calib.validate()?;
    cfg.validate()?;
    frame.validate(calib)?;
    let (w, h) = calib.size();
    let rays = Rays::new(calib);
    let d = frame.distance.as_slice();
    let a = frame.amplitude.as_slice();
    let point = |i: usize| rays.at(i).map(|c| f64::from(c) * f64::from(d[i]));
    let valid = |i: usize| d[i] > 0.0 && f64::from(d[i]) <= cfg.max_range_m;
    let bright: Vec<bool> = (0..w * h)
        .map(|i| valid(i) && f64::from(a[i]) * f64::from(d[i]).powi(2) >= cfg.min_grey)
        .collect();
    let mut seen = vec![false; w * h];
    let mut best: Option<MarkerFit> = None;
    let r = cfg.radius_m;
    for start in 0..w * h {
        if !bright[start] || seen[start] {
            continue;
        }
        let mut blob = vec![start];
        seen[start] = true;
        let mut k = 0;
        while k < blob.len() {
            let px = blob[k];
            k += 1;
            let (u, v) = (px % w, px / w);
            for q in [
                (u > 0).then(|| px - 1),
                (u + 1 < w).then(|| px + 1),
                (v > 0).then(|| px - w),
                (v + 1 < h).then(|| px + w),
            ]
            .into_iter()
            .flatten()
            {
                if bright[q] && !seen[q] {
                    seen[q] = true;
                    blob.push(q);
                }
            }
        }
        if blob.len() < 4 {
            continue;
        }
        let pts: Vec<[f64; 3]> = blob.iter().map(|&i| point(i)).collect();
        let c0 = pts
            .iter()
            .fold([0.0; 3], |s, p| [s[0] + p[0], s[1] + p[1], s[2] + p[2]])
            .map(|v| v / pts.len() as f64);
        let Some(view) = unit(c0) else { continue };
        let Some(c1) = sphere_known_radius(&pts, r, add_scaled(c0, r, view)) else {
            continue;
        };
        // Refit on every point near the sphere, in a pixel window around the blob.
        let (us, vs): (Vec<usize>, Vec<usize>) = blob.iter().map(|&i| (i % w, i / w)).unzip();
        let pad = 3;
        let (u0, u1) = (
            us.iter().min().copied().unwrap_or(0).saturating_sub(pad),
            (us.iter().max().copied().unwrap_or(0) + pad).min(w - 1),
        );
        let (v0, v1) = (
            vs.iter().min().copied().unwrap_or(0).saturating_sub(pad),
            (vs.iter().max().copied().unwrap_or(0) + pad).min(h - 1),
        );
        let mut c = c1;
        let mut fit_pts = Vec::new();
        for _ in 0..3 {
            fit_pts = (v0..=v1)
                .flat_map(|v| (u0..=u1).map(move |u| v * w + u))
                .filter(|&i| valid(i))
                .map(point)
                .filter(|p| (norm(sub(*p, c)) - r).abs() < cfg.band_m)
                .collect();
            if fit_pts.len() < cfg.min_points {
                break;
            }
            match sphere_known_radius(&fit_pts, r, c) {
                Some(next) => c = next,
                None => break,
            }
        }
        if fit_pts.len() < cfg.min_points {
            continue;
        }
        let rms = (fit_pts
            .iter()
            .map(|p| (norm(sub(*p, c)) - r).powi(2))
            .sum::<f64>()
            / fit_pts.len() as f64)
            .sqrt();
        if rms <= cfg.max_rms_m && best.is_none_or(|b| rms < b.rms_m) {
            best = Some(MarkerFit {
                centre: c,
                points: fit_pts.len(),
                rms_m: rms,
            });
        }
    }
    Ok(best)
}
