//! Shared helpers of the unit tests: the bin cell's camera, part poses and synthetic captures.

use ct_types::na::{Rotation3, Translation3};
use ct_types::parts::section_polygon;
use ct_types::{CameraIntrinsics, DefocusConfig, Iso3, PartKind, Section, UnitQuat, Vec3};

use crate::Region;
use crate::synth::SynthCapture;

/// The bin cell's DFD camera (`worlds/bin_picking.toml`: 12 mm lens, 9.9 µm pixels, near focus
/// 0.70 m): 640 × 480, f ≈ 1233 px.
pub fn camera() -> CameraIntrinsics {
    DefocusConfig { focal_length_m: 0.012, ..DefocusConfig::default() }.intrinsics()
}

/// `camera_from_part` with the top face's centre at `(x, y, z)` and orientation
/// `R_x(−ax)·R_y(−ay)·R_z(theta)`: the alignment of its top face gives `A_x = ax`,
/// `A_y = ay`, and the aligned face is the flat face rotated by `theta`.
pub fn part_pose(xyz: [f64; 3], ax: f64, ay: f64, theta: f64) -> Iso3 {
    let r = Rotation3::from_axis_angle(&Vec3::x_axis(), -ax)
        * Rotation3::from_axis_angle(&Vec3::y_axis(), -ay)
        * Rotation3::from_axis_angle(&Vec3::z_axis(), theta);
    Iso3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuat::from_rotation_matrix(&r))
}

/// The outline of a bin part's big face (the cube's face for the cube), metres.
pub fn outline(kind: PartKind) -> Vec<[f64; 2]> {
    match kind {
        PartKind::SquarePrism => section_polygon(Section::Square, true).0,
        PartKind::TrianglePrism => section_polygon(Section::Triangle, true).0,
        PartKind::CrossPrism => section_polygon(Section::Cross, true).0,
        PartKind::StarPrism => section_polygon(Section::Star, true).0,
        _ => vec![[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]],
    }
}

/// Thickness of a bin part along its outline's normal, metres.
pub fn thickness(kind: PartKind) -> f64 {
    if kind == PartKind::Cube { 0.04 } else { 0.02 }
}

/// The largest region whose pixels belong to face `id`.
pub fn region_of_face(cap: &SynthCapture, id: u32) -> Option<Region> {
    cap.regions
        .regions
        .iter()
        .filter(|r| {
            let [x0, y0, x1, y1] = r.bbox;
            (y0..=y1).any(|y| (x0..=x1).any(|x| *cap.regions.labels.get(x, y) == r.label && *cap.face_ids.get(x, y) == id))
        })
        .max_by_key(|r| (r.area_px, std::cmp::Reverse(r.label)))
        .cloned()
}

/// A DFD calibration for `w × h` images from synthetic plate views (stripes whose near
/// amplitude falls and far amplitude rises with distance), for tests that need a valid one.
pub(crate) fn synthetic_dfd_calibration(w: usize, h: usize) -> crate::dfd::DfdCalibration {
    use crate::dfd::{DfdCalibration, DfdConfig, PlateView};
    let stripes = |a: f64| ct_types::GrayImage::from_fn(w, h, |x, _| (120.0 + a * (std::f64::consts::TAU * x as f64 / 6.0).cos()).round() as u8);
    let view = |d: f64| {
        let t = (d - 0.6) / 0.3;
        PlateView { near: stripes(60.0 - 40.0 * t), far: stripes(20.0 + 40.0 * t), distance_m: d }
    };
    DfdCalibration::from_plates(&[0.6, 0.7, 0.8, 0.9].map(view), &DfdConfig::default()).expect("synthetic calibration")
}
