//! The KR16 cell's side of faults: the look (lights, the true camera, a dropped or black
//! frame, the frame's plausibility check) and the support check that notices a camera moved
//! since calibration. The checks run in every episode; they only refuse what a fault (or
//! something as bad) makes of a frame.

use ct_physics::SimWorld;
use ct_render::{Renderer, SensorFrame, StereoImages};
use ct_types::{Iso3, Point3};

use super::cell::{Kr16Cell, render_pair};
use crate::faults::{FaultKind, FaultPlan, GrayStats};

/// A support point stereo measures farther than this from the installed table's plane (through
/// the hand–eye estimate) means the camera is not where it was calibrated, metres.
pub const SUPPORT_TOLERANCE_M: f64 = 0.010;

/// The episode's stereo pair: `Ok(Err(reason))` when there is none fit to act on (no frame, a
/// black, dark or noisy one), `Err` for a render failure.
pub(crate) fn look(renderer: &mut Renderer, world: &mut SimWorld, cell: &Kr16Cell, faults: &mut FaultPlan, seed: u64) -> Result<Result<(SensorFrame, StereoImages), String>, String> {
    let t = world.time_s();
    let sensor = if faults.is_none() {
        cell.sensor.clone()
    } else {
        if let Some(l) = faults.lighting(&world.lighting().clone(), t) {
            world.set_lighting(l);
        }
        let s = faults.sensor(&cell.sensor, t);
        // The true camera is where the fault put it (the cell's estimate stays).
        world.set_sensor_mount(&s.name, s.mount_from_sensor).map_err(|e| e.to_string())?;
        s
    };
    let fault = faults.frame_fault(t);
    if fault == Some(FaultKind::DroppedFrames) {
        return Ok(Err("no frame arrived from the stereo camera".into()));
    }
    let (frame, mut pair) = render_pair(renderer, world, &sensor, seed, 0).map_err(|e| e.to_string())?;
    if fault == Some(FaultKind::BlackFrames) {
        pair.left.as_mut_slice().fill(0);
        pair.right.as_mut_slice().fill(0);
    }
    for (image, what) in [(&pair.left, "left image"), (&pair.right, "right image")] {
        if let Err(reason) = GrayStats::of(image).check(&cell.frame_reference, what) {
            return Ok(Err(reason));
        }
    }
    Ok(Ok((frame, pair)))
}

/// `Err(reason)` when `support` (a point of the table beside the part, base frame, through the
/// hand–eye estimate) is not on the table as installed.
pub(crate) fn check_support(table_top_in_base: &Iso3, support: &Point3) -> Result<(), String> {
    let d = (table_top_in_base.inverse() * support).z;
    if d.abs() > SUPPORT_TOLERANCE_M {
        return Err(format!("stereo puts the table {:.0} mm {} where it was installed: the camera has moved since calibration", d.abs() * 1000.0, if d > 0.0 { "above" } else { "below" }));
    }
    Ok(())
}
