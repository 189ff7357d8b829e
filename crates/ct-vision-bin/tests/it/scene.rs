//! End to end on a rendered bin scene: the five bin part kinds (and a second, tilted cube)
//! lying at different heights and tilts on a dark floor, seen by the cell's DFD sensor
//! 0.86 m above the floor. Checks the depth on every top face and that every top face
//! becomes its own closed region.

use std::sync::Arc;

use ct_render::fixtures::{self, SceneBuilder};
use ct_types::na::Translation3;
use ct_types::{
    BodyClass, Image, InstanceId, Iso3, Material, PartKind, SceneSnapshot, Shape, UnitQuat, Vec3,
    Visual,
};
use ct_vision_bin::dfd::{DfdConfig, depth_from_defocus};
use ct_vision_bin::segmentation::{EdgeSource, SegmentationConfig, segment};

use crate::common::*;

/// Parts: name, kind, position of the part frame (origin under the centroid on its support
/// plane), roll-pitch-yaw in degrees.
const PARTS: [(&str, PartKind, [f64; 3], [f64; 3]); 6] = [
    (
        "square prism on the floor",
        PartKind::SquarePrism,
        [-0.13, 0.07, 0.0],
        [0.0, 0.0, 20.0],
    ),
    (
        "triangle prism on a 10 cm block",
        PartKind::TrianglePrism,
        [0.0, 0.08, 0.10],
        [0.0, 0.0, 10.0],
    ),
    (
        "cross prism tilted 15°",
        PartKind::CrossPrism,
        [0.13, 0.06, 0.05],
        [15.0, 0.0, 30.0],
    ),
    (
        "star prism on an 18 cm block",
        PartKind::StarPrism,
        [-0.12, -0.08, 0.18],
        [0.0, 0.0, 0.0],
    ),
    (
        "cube on the floor",
        PartKind::Cube,
        [0.06, -0.08, 0.0],
        [0.0, 0.0, 35.0],
    ),
    (
        "cube tilted 20°",
        PartKind::Cube,
        [0.16, -0.09, 0.02],
        [0.0, 20.0, 0.0],
    ),
];

/// The scene, the parts' ids and poses, and the camera pose.
fn scene() -> (SceneSnapshot, Vec<(InstanceId, Iso3)>, Iso3) {
    let mut b = SceneBuilder::new().ambient(AMBIENT);
    b.add_box(
        "floor",
        [0.0, 0.0, -0.005],
        [1.0, 1.0, 0.005],
        Material::matte(0.3),
    );
    b.add_box(
        "block_a",
        [0.0, 0.08, 0.05],
        [0.03, 0.03, 0.05],
        Material::matte(0.3),
    );
    b.add_box(
        "block_b",
        [-0.12, -0.08, 0.09],
        [0.03, 0.03, 0.09],
        Material::matte(0.3),
    );
    let parts = PARTS
        .iter()
        .map(|&(name, kind, xyz, rpy)| {
            let visuals = Arc::new(vec![Visual {
                body_from_shape: Iso3::identity(),
                shape: Shape::Mesh(Arc::new(kind.model().mesh)),
                material: Material::matte(0.78),
            }]);
            let pose = Iso3::from_parts(
                Translation3::new(xyz[0], xyz[1], xyz[2]),
                UnitQuat::from_euler_angles(
                    rpy[0].to_radians(),
                    rpy[1].to_radians(),
                    rpy[2].to_radians(),
                ),
            );
            (
                b.add_body(name, BodyClass::Part { kind }, pose, visuals),
                pose,
            )
        })
        .collect();
    let camera = fixtures::looking_at([0.0, 0.0, 0.86], [0.0, 0.0, 0.0]);
    (b.sensor("dfd", camera).build(), parts, camera)
}

/// Per part, its top face's pixels (ground truth: the part's pixels whose normal is its
/// up axis).
fn top_faces(
    frame: &ct_render::SensorFrame,
    parts: &[(InstanceId, Iso3)],
    camera: &Iso3,
) -> Vec<Image<bool>> {
    let gt = &frame.ground_truth;
    parts
        .iter()
        .map(|(id, pose)| {
            let up = camera.inverse().rotation * (pose.rotation * Vec3::z());
            Image::from_fn(640, 480, |x, y| {
                let n = gt.normal.get(x, y);
                *gt.instance.get(x, y) == id.0
                    && f64::from(n[0]) * up.x + f64::from(n[1]) * up.y + f64::from(n[2]) * up.z
                        > 0.995
            })
        })
        .collect()
}

/// `mask` eroded by a square of radius `r`.
fn eroded(mask: &Image<bool>, r: isize) -> Image<bool> {
    Image::from_fn(mask.width(), mask.height(), |x, y| {
        (-r..=r).all(|dy| {
            (-r..=r).all(|dx| {
                mask.try_get(x as isize + dx, y as isize + dy)
                    .copied()
                    .unwrap_or(false)
            })
        })
    })
}

#[test]
fn depth_on_the_top_faces_and_one_closed_region_per_top_face() {
    let (snapshot, parts, camera) = scene();
    let (near, far, frame) = render(&snapshot, SAFE_EXPOSURE, 5);
    let depth =
        depth_from_defocus(&near, &far, safe_calibration(), &DfdConfig::default()).expect("depth");
    let faces = top_faces(&frame, &parts, &camera);
    // Depth, 8 px inside each top face (the DFD window mixes surfaces across a boundary).
    for ((name, ..), face) in PARTS.iter().zip(&faces) {
        let inner = eroded(face, 8);
        let (e, missing) = errors(&depth, &frame.ground_truth.depth, |x, y| *inner.get(x, y));
        let (mean, rms, max) = summary(&e);
        println!(
            "ACCEPT bin scene (exposure 120), {name}: {} px, depth mean {mean:+.3} %, RMS {rms:.3} %, max {max:.3} %, {missing} without depth",
            e.len()
        );
        assert!(
            e.len() > 300 && missing == 0,
            "{name}: {} px with depth, {missing} without",
            e.len()
        );
        assert!(max <= 1.0, "{name}: max error {max:.3} %");
    }
    // Segmentation: each top face is covered by one region that holds little else, and no
    // two faces share a region; over three noise seeds, both edge sources.
    for seed in [5, 9, 11] {
        let (near, far, depth) = if seed == 5 {
            (near.clone(), far.clone(), depth.clone())
        } else {
            let (n, f, _) = render(&snapshot, SAFE_EXPOSURE, seed);
            let d = depth_from_defocus(&n, &f, safe_calibration(), &DfdConfig::default())
                .expect("depth");
            (n, f, d)
        };
        for source in [EdgeSource::Intensity, EdgeSource::IntensityAndDepth] {
            let seg = segment(
                &near,
                &far,
                &depth,
                &SegmentationConfig {
                    edges: source,
                    ..SegmentationConfig::default()
                },
            )
            .expect("segmentation");
            let mut used = Vec::new();
            let mut closed = 0;
            for ((name, ..), face) in PARTS.iter().zip(&faces) {
                let face_px = face.as_slice().iter().filter(|&&b| b).count();
                let mut overlap = std::collections::BTreeMap::new();
                for (&f, &l) in face.as_slice().iter().zip(seg.regions.labels.as_slice()) {
                    if f && l != 0 {
                        *overlap.entry(l).or_insert(0usize) += 1;
                    }
                }
                let (label, ov) = overlap
                    .iter()
                    .max_by_key(|(_, n)| **n)
                    .map(|(l, n)| (*l, *n))
                    .unwrap_or((0, 0));
                let region_px = if label > 0 {
                    seg.regions.regions[label as usize - 1].area_px
                } else {
                    0
                };
                let (covered, purity) = (
                    ov as f64 / face_px as f64,
                    ov as f64 / region_px.max(1) as f64,
                );
                if seed == 5 {
                    println!(
                        "ACCEPT bin scene segmentation ({source:?}), {name}: region {label} covers {:.1} % of the face, {:.1} % of the region is the face",
                        100.0 * covered,
                        100.0 * purity
                    );
                }
                if covered >= 0.9 && purity >= 0.9 && !used.contains(&label) {
                    closed += 1;
                }
                used.push(label);
            }
            println!(
                "ACCEPT bin scene segmentation ({source:?}, noise seed {seed}): {closed} of {} top faces closed as their own region, {} regions",
                PARTS.len(),
                seg.regions.regions.len()
            );
            if source == SegmentationConfig::default().edges {
                assert_eq!(closed, PARTS.len(), "seed {seed}");
            }
        }
    }
}

#[test]
fn at_the_worlds_exposure_the_nearer_white_faces_saturate() {
    // Reported for the cell: at exposure 200 the faces nearer than about 0.8 m clip and get
    // no depth; the others are as accurate as at 120.
    let (snapshot, parts, camera) = scene();
    let (near, far, frame) = render(&snapshot, CELL_EXPOSURE, 5);
    let mut cal = cell_calibration().clone();
    cal.plates = calibrate(CELL_EXPOSURE, 0.64, 0.78, 0.01)
        .plates
        .into_iter()
        .chain(cell_calibration().plates.iter().copied().skip(1))
        .collect();
    let depth = depth_from_defocus(&near, &far, &cal, &DfdConfig::default()).expect("depth");
    let faces = top_faces(&frame, &parts, &camera);
    for ((name, ..), face) in PARTS.iter().zip(&faces) {
        let inner = eroded(face, 8);
        let (e, missing) = errors(&depth, &frame.ground_truth.depth, |x, y| *inner.get(x, y));
        let (mean, rms, max) = summary(&e);
        println!(
            "ACCEPT bin scene (exposure 200), {name}: {} px with depth (mean {mean:+.3} %, RMS {rms:.3} %, max {max:.3} %), {missing} without",
            e.len()
        );
        assert!(
            max <= 1.0,
            "{name}: a saturated face must get no depth, not a wrong one ({max:.3} %)"
        );
    }
}
