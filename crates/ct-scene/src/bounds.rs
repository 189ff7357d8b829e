//! Plausible ranges for the physical numbers of world files and URDFs.
//!
//! "A finite number" is not enough: `1e308` is finite, but a table at `x = 1e308` has an
//! infinite corner, `thickness_m = 1e39` overflows the single precision Rapier works in, and
//! gravity of `1e30` m/s² makes the solver produce NaN. Every physical input is bounded to a
//! range no real grasping cell leaves, so what reaches the physics and the renderer is a
//! number they can compute with. The ranges are generous on purpose: they refuse nonsense,
//! not unusual cells.

/// Largest coordinate of anything placed in a world or a robot, metres: a cell is metres
/// across, never kilometres.
pub const MAX_COORDINATE_M: f64 = 100.0;
/// Largest size (length, width, thickness, radius) of a fixture or a link's shape, metres.
pub const MAX_LENGTH_M: f64 = 100.0;
/// Largest angle in a pose, degrees (ten turns: anything more is a unit mistake).
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// Largest magnitude of a gravity component, m/s² (ten times the Earth's).
pub const MAX_GRAVITY_MPS2: f64 = 100.0;
/// Largest link mass, kg.
pub const MAX_MASS_KG: f64 = 1.0e5;
/// Largest magnitude of an inertia tensor entry, kg·m².
pub const MAX_INERTIA_KGM2: f64 = 1.0e5;
/// Largest magnitude of any other number (efforts, damping, gains, intensities): far beyond
/// what a cell uses, far below what overflows once multiplied by another such number.
pub const MAX_MAGNITUDE: f64 = 1.0e9;

/// Largest scene file (world, URDF, manifest, mesh) read, bytes: everything read is bounded
/// by the files' sizes, so this bounds what a file can make the twin allocate while reading.
pub const MAX_FILE_BYTES: u64 = 256 << 20;
/// Most triangles in one mesh file (vendor meshes of a whole link have a few 100 000).
pub const MAX_MESH_TRIANGLES: usize = 2_000_000;
/// Most triangles over every mesh of one robot (each `<mesh>` is loaded where it is named).
pub const MAX_ROBOT_TRIANGLES: usize = 8_000_000;
/// Most links of one robot (and so joints: a tree of n links has n − 1).
pub const MAX_LINKS: usize = 1000;
/// Deepest element nesting of a URDF (a real one nests 5 deep: robot, link, visual,
/// geometry, mesh); deeper documents are refused before the URDF parser, which recurses.
pub const MAX_XML_DEPTH: usize = 64;
/// Most entries of each list of a world file but its parts (robots, tables, regions, bins,
/// conveyors, lights, sensors): a cell has a handful of each; every light renders a shadow
/// map and every sensor its images, so their counts multiply memory.
pub const MAX_WORLD_ITEMS: usize = 64;
/// Most parts a world places (`[[parts]]`; a heap has at most 500).
pub const MAX_PARTS: usize = 1000;
/// Most pixels a sensor of a world renders per image (ToF: pixels × supersample²), 16 Mpx:
/// the renderer keeps several buffers of that many pixels.
pub const MAX_SENSOR_PIXELS: u64 = 4096 * 4096;
/// Most objects a spawner keeps on its belt at once.
pub const MAX_SPAWNED: usize = 1000;

/// `v` for a message: plain for everyday magnitudes, in scientific notation for huge or tiny
/// ones (`1e308`, not three hundred digits).
pub fn show(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") }
}

/// `v` as a coordinate in metres: finite and within ±[`MAX_COORDINATE_M`].
pub fn coordinate(v: f64) -> Result<f64, String> {
    if v.is_finite() && v.abs() <= MAX_COORDINATE_M {
        Ok(v)
    } else {
        Err(format!("must be a coordinate within ±{MAX_COORDINATE_M} m, got {}", show(v)))
    }
}

/// `v` as a size in metres: `> 0` and at most [`MAX_LENGTH_M`].
pub fn length(v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 && v <= MAX_LENGTH_M {
        Ok(v)
    } else {
        Err(format!("must be a length in (0, {MAX_LENGTH_M}] m, got {}", show(v)))
    }
}

/// `v` as a pose angle in degrees: finite and within ±[`MAX_ANGLE_DEG`].
pub fn angle_deg(v: f64) -> Result<f64, String> {
    if v.is_finite() && v.abs() <= MAX_ANGLE_DEG {
        Ok(v)
    } else {
        Err(format!("must be an angle within ±{MAX_ANGLE_DEG}°, got {}", show(v)))
    }
}

/// `v`: finite and of magnitude at most [`MAX_MAGNITUDE`].
pub fn magnitude(v: f64) -> Result<f64, String> {
    if v.is_finite() && v.abs() <= MAX_MAGNITUDE {
        Ok(v)
    } else {
        Err(format!("must be a finite number of magnitude at most {MAX_MAGNITUDE:e}, got {}", show(v)))
    }
}

/// `v` within `[lo, hi]` (finite), with `what` naming the unit in the message.
pub fn within(v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(format!("must be in [{lo}, {hi}]{unit}, got {}", show(v)))
    }
}

/// A translation and roll–pitch–yaw (radians): the translation within ±[`MAX_COORDINATE_M`],
/// the angles within ±[`MAX_ANGLE_DEG`].
pub fn xyz_rpy_rad(xyz: [f64; 3], rpy: [f64; 3]) -> Result<(), String> {
    for (k, v) in xyz.iter().enumerate() {
        coordinate(*v).map_err(|m| format!("xyz[{k}] {m}"))?;
    }
    for (k, v) in rpy.iter().enumerate() {
        angle_deg(v.to_degrees()).map_err(|_| format!("rpy[{k}] must be an angle within ±{:.1} rad, got {}", MAX_ANGLE_DEG.to_radians(), show(*v)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_finite_numbers_are_refused_and_cell_sized_ones_pass() {
        assert_eq!(coordinate(1.3), Ok(1.3));
        assert!(coordinate(1e308).unwrap_err().contains("within ±100 m, got 1e308"));
        assert!(coordinate(f64::NAN).is_err());
        assert_eq!(length(0.04), Ok(0.04));
        assert!(length(1e39).is_err() && length(0.0).is_err() && length(-1.0).is_err());
        assert!(angle_deg(180.0).is_ok() && angle_deg(1e20).is_err());
        assert!(magnitude(-2.5e8).is_ok() && magnitude(1e30).is_err() && magnitude(f64::INFINITY).is_err());
        assert!(within(9.81, -100.0, 100.0, " m/s²").is_ok());
        assert!(within(1e30, -100.0, 100.0, " m/s²").unwrap_err().contains("[-100, 100] m/s², got 1e30"));
        assert!(xyz_rpy_rad([0.0, 0.0, 0.675], [0.0, 1.57, 0.0]).is_ok());
        assert!(xyz_rpy_rad([0.0, 0.0, 1e308], [0.0; 3]).unwrap_err().starts_with("xyz[2] "));
        assert!(xyz_rpy_rad([0.0; 3], [0.0, -1e308, 0.0]).unwrap_err().starts_with("rpy[1] "));
    }
}
