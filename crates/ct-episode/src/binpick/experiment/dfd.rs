//! The DFD sensor's relative accuracy (bin-picking paper §8, first paragraph): a flat plate
//! perpendicular to the optical axis at a known distance, captured again and again with fresh
//! sensor noise, every pixel's depth against the truth.
//!
//! The paper's figure is "the maximum error between the real and estimated depth values" over
//! successive measurements, "normalised in agreement with the distance from the sensor": here
//! a measurement is one pixel's depth (what the sensor outputs), so the figure is the largest
//! `|z − d| / d` over every pixel of the central window of every capture. The RMS, the 99th
//! percentile and the error of the plate's mean depth are reported beside it.
//!
//! The cell's DFD calibration has a plate knot at every centimetre from 0.64 to 0.90 m,
//! 0.86 m among them (taken with other noise): the distances between knots
//! ([`super::DfdTestConfig::distances_m`]) show what interpolation adds.

use std::sync::Arc;

use ct_physics::SimWorld;
use ct_render::Renderer;
use ct_vision_bin::dfd::depth_from_defocus;
use serde::{Deserialize, Serialize};

use super::super::cell::BinCell;
use super::super::scenes::plate_world_of_albedo;
use super::super::training::capture;
use crate::error::EpisodeError;

/// One capture of the plate: the error statistics of its central window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DfdMeasurement {
    /// The plate's distance from the sensor, metres.
    pub distance_m: f64,
    /// Its albedo.
    pub albedo: f64,
    /// Index of the capture among the successive ones.
    pub capture: usize,
    /// Pixels of the central window.
    pub pixels: usize,
    /// Of those, pixels with a depth estimate.
    pub valid: usize,
    /// Largest `|z − d|` over the valid pixels, metres.
    pub max_abs_error_m: f64,
    /// 99th percentile of `|z − d|`, metres.
    pub p99_abs_error_m: f64,
    /// Sum of `z − d`, metres (for the bias).
    pub sum_error_m: f64,
    /// Sum of `(z − d)²`, square metres (for the RMS).
    pub sum_sq_error_m2: f64,
}

impl DfdMeasurement {
    /// RMS error of the capture's valid pixels, metres.
    pub fn rms_m(&self) -> f64 {
        if self.valid == 0 { f64::NAN } else { (self.sum_sq_error_m2 / self.valid as f64).sqrt() }
    }

    /// Error of the mean depth of the valid pixels, metres.
    pub fn mean_error_m(&self) -> f64 {
        if self.valid == 0 { f64::NAN } else { self.sum_error_m / self.valid as f64 }
    }
}

/// Captures the plate of `albedo` at `distance_m` from `cell`'s sensor (frame `frame` of the
/// noise streams of `seed`) and measures the depth error in the window `border_px` inside the
/// image border.
#[expect(clippy::too_many_arguments, reason = "one capture's identity: cell, renderer, plate, capture and noise stream")]
pub(crate) fn measure_plate(cell: &BinCell, renderer: &mut Renderer, distance_m: f64, albedo: f64, capture_index: usize, border_px: usize, seed: u64, frame: u64) -> Result<DfdMeasurement, EpisodeError> {
    let world = SimWorld::build(Arc::new(plate_world_of_albedo(&cell.world, &cell.sensor, distance_m, albedo)), seed)?;
    let (f, images) = capture(renderer, &world, &cell.sensor, seed, frame)?;
    let depth = depth_from_defocus(&images.near, &images.far, &cell.models.dfd, &cell.config.dfd).map_err(|e| EpisodeError::Vision(format!("plate at {distance_m} m: {e}")))?;
    let truth = &f.ground_truth.depth;
    let (w, h) = (depth.depth_m.width(), depth.depth_m.height());
    let mut errors: Vec<f64> = Vec::new();
    let mut pixels = 0;
    for y in border_px..h.saturating_sub(border_px) {
        for x in border_px..w.saturating_sub(border_px) {
            pixels += 1;
            let z = f64::from(*depth.depth_m.get(x, y));
            let d = f64::from(*truth.get(x, y));
            if z > 0.0 && z.is_finite() && d > 0.0 {
                errors.push(z - d);
            }
        }
    }
    let mut abs: Vec<f64> = errors.iter().map(|e| e.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let p99 = abs.get(((abs.len() as f64 * 0.99) as usize).min(abs.len().saturating_sub(1))).copied().unwrap_or(f64::NAN);
    Ok(DfdMeasurement {
        distance_m,
        albedo,
        capture: capture_index,
        pixels,
        valid: errors.len(),
        max_abs_error_m: abs.last().copied().unwrap_or(f64::NAN),
        p99_abs_error_m: p99,
        sum_error_m: errors.iter().sum(),
        sum_sq_error_m2: errors.iter().map(|e| e * e).sum(),
    })
}
