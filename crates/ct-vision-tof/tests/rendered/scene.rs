//! Hand-built snapshots of the Meka conveyor cell (no physics): the belt of
//! `worlds/meka_conveyor.toml` (top 0.85 m above the floor, 0.55 m in front of the robot,
//! 0.30 m wide, 1.6 m long along world `y`, belt albedo 0.15 on a frame of 0.45), objects
//! standing on it, optionally a box standing in for the Meka's palm (its URDF box, 7 × 10.7 ×
//! 12.2 cm, silver ≈ albedo 0.75), and the SR4000 where `robots/meka/meka.urdf` puts it with the
//! torso joints at zero. Shared by the tests and the benches.

#![allow(dead_code)]

use std::sync::Arc;

use ct_render::SensorFrame;
use ct_render::fixtures::{self, SceneBuilder};
use ct_types::{
    BodyClass, InstanceId, Iso3, Material, PartKind, Point3, SceneSnapshot, SensorModel, TofConfig,
    Visual, iso_from_xyz_rpy,
};
use ct_vision_tof::{TofCalibration, TofFrame};

/// Belt top above the floor, metres.
pub const BELT_TOP_M: f64 = 0.85;
/// Belt centre, world `x`, metres.
pub const BELT_X_M: f64 = 0.55;

/// `world_from_sr4000_optical` of the URDF with the torso joints at zero.
pub fn camera_pose() -> Iso3 {
    // base_joint (0 0 1), m3joint_mt3_j0 (0 0 0.1678), m3joint_slave_mt3_j2 (0 0 0.1397),
    // upper-sr4000 (0.115 0 0.25, pitch 0.959931), sr4000-optical (0.034 0 0, rpy −π/2 0 −π/2).
    let upper = iso_from_xyz_rpy([0.0, 0.0, 1.0 + 0.1678 + 0.1397], [0.0; 3]);
    let link = upper * iso_from_xyz_rpy([0.115, 0.0, 0.25], [0.0, 0.959931, 0.0]);
    link * iso_from_xyz_rpy(
        [0.034, 0.0, 0.0],
        [
            -std::f64::consts::FRAC_PI_2,
            0.0,
            -std::f64::consts::FRAC_PI_2,
        ],
    )
}

/// An object on the belt.
#[derive(Clone, Copy, Debug)]
pub struct Object {
    /// What it is.
    pub kind: PartKind,
    /// Where it stands, world `(x, y)` on the belt.
    pub xy: [f64; 2],
    /// Yaw, radians.
    pub yaw: f64,
}

/// A box standing in for the hand: centre (world) and half extents.
#[derive(Clone, Copy, Debug)]
pub struct Hand {
    /// Centre in the world, metres.
    pub centre: [f64; 3],
    /// Half extents, metres.
    pub half: [f64; 3],
}

impl Hand {
    /// The palm box of the URDF, upright, at `centre`.
    pub fn palm(centre: [f64; 3]) -> Self {
        Self {
            centre,
            half: [0.035, 0.0535, 0.061],
        }
    }
}

/// A built snapshot and the instance ids of what is in it.
pub struct Cell {
    /// The snapshot (sensor pose included).
    pub snapshot: SceneSnapshot,
    /// Instance id of each object, in the order given.
    pub objects: Vec<(InstanceId, Object)>,
    /// Instance id of the hand, if any.
    pub hand: Option<InstanceId>,
    /// Instance id of the marker sphere, if any.
    pub marker: Option<(InstanceId, [f64; 3])>,
}

/// The cell with `objects` on the belt, an optional hand box and an optional bright marker
/// sphere of radius `r` at world `centre`.
pub fn cell(objects: &[Object], hand: Option<Hand>, marker: Option<([f64; 3], f64)>) -> Cell {
    let mut b = SceneBuilder::new().ambient(0.2);
    b.add_box(
        "floor",
        [0.5, 0.0, -0.005],
        [2.0, 2.0, 0.005],
        Material::matte(0.3),
    );
    // Belt slab 3 cm thick, frame below it to the floor (as ct-physics builds a conveyor).
    let (l, w, t) = (1.6, 0.30, 0.03);
    b.add_box(
        "belt",
        [BELT_X_M, 0.0, BELT_TOP_M - t / 2.0],
        [w / 2.0, l / 2.0, t / 2.0],
        Material::matte(0.15),
    );
    let frame_h = BELT_TOP_M - t;
    b.add_box(
        "frame",
        [BELT_X_M, 0.0, frame_h / 2.0],
        [w / 2.0 + 0.02, l / 2.0 - 0.02, frame_h / 2.0],
        Material::matte(0.45),
    );
    let mut ids = Vec::new();
    for (k, o) in objects.iter().enumerate() {
        let m = o.kind.model();
        let visuals = Arc::new(vec![Visual {
            body_from_shape: Iso3::identity(),
            shape: ct_types::Shape::Mesh(Arc::new(m.mesh)),
            material: m.material,
        }]);
        let pose = iso_from_xyz_rpy([o.xy[0], o.xy[1], BELT_TOP_M], [0.0, 0.0, o.yaw]);
        ids.push((
            b.add_body(
                &format!("object_{k}"),
                BodyClass::Part { kind: o.kind },
                pose,
                visuals,
            ),
            *o,
        ));
    }
    let hand_id = hand.map(|h| {
        let visuals = Arc::new(vec![Visual {
            body_from_shape: Iso3::identity(),
            shape: ct_types::Shape::Cuboid {
                half_extents: h.half,
            },
            material: Material::matte(0.75),
        }]);
        b.add_body(
            "palm",
            BodyClass::RobotLink {
                robot: "meka".into(),
                link: "palm".into(),
            },
            Iso3::translation(h.centre[0], h.centre[1], h.centre[2]),
            visuals,
        )
    });
    let marker_id = marker.map(|(c, r)| {
        let visuals = Arc::new(vec![Visual {
            body_from_shape: Iso3::identity(),
            shape: ct_types::Shape::Sphere { radius: r },
            material: Material::matte(0.95),
        }]);
        (
            b.add_body(
                "marker",
                BodyClass::RobotLink {
                    robot: "meka".into(),
                    link: "marker".into(),
                },
                Iso3::translation(c[0], c[1], c[2]),
                visuals,
            ),
            c,
        )
    });
    Cell {
        snapshot: b.sensor("sr4000", camera_pose()).build(),
        objects: ids,
        hand: hand_id,
        marker: marker_id,
    }
}

/// The SR4000 of the cell.
pub fn tof_config() -> TofConfig {
    TofConfig::default()
}

/// Renders the SR4000 frame of `cell` at `seed`: what perception gets, and the renderer's frame
/// (with its ground truth) for the test's scoring.
pub fn render(cell: &Cell, seed: u64) -> (TofFrame, TofCalibration, SensorFrame) {
    let cfg = tof_config();
    let sensor = fixtures::sensor("sr4000", SensorModel::Tof(cfg));
    let frame = ct_render::render_sensor(&cell.snapshot, &sensor, seed, 0).expect("renders");
    let ct_render::SensorOutput::Tof(t) = &frame.output else {
        panic!("a tof frame")
    };
    let calib = TofCalibration {
        intrinsics: cfg.intrinsics(),
        ambiguity_range_m: t.ambiguity_range_m,
    };
    let tof = TofFrame {
        distance: t.distance.clone(),
        amplitude: t.amplitude.clone(),
        confidence: t.confidence.clone(),
    };
    (tof, calib, frame)
}

/// A world point in the camera frame of `frame`.
pub fn in_camera(frame: &SensorFrame, p_world: [f64; 3]) -> [f64; 3] {
    let p = frame.ground_truth.world_from_camera.inverse()
        * Point3::new(p_world[0], p_world[1], p_world[2]);
    [p.x, p.y, p.z]
}

/// The cylinder's centre of gravity (6 cm above its base) of object `o` in the camera frame.
pub fn cylinder_centre_in_camera(frame: &SensorFrame, o: &Object) -> [f64; 3] {
    in_camera(frame, [o.xy[0], o.xy[1], BELT_TOP_M + 0.06])
}

/// Euclidean distance.
pub fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The SR4000's optical centre in the world (the URDF's, torso at zero).
pub fn camera_position() -> [f64; 3] {
    let t = camera_pose().translation.vector;
    [t.x, t.y, t.z]
}

impl Hand {
    /// The palm lying flat (12.2 × 10.7 × 7 cm) `gap_m` in front of the object at `xy` (toward
    /// the camera), its top edge on the camera's line of sight to the object's front surface
    /// `hidden_m` above the belt: it hides the object's lowest `hidden_m`. `lateral_m` shifts
    /// it sideways along the belt.
    pub fn occluding(
        xy: [f64; 2],
        object_radius_m: f64,
        hidden_m: f64,
        gap_m: f64,
        lateral_m: f64,
    ) -> Self {
        let cam = camera_position();
        let half = [0.061, 0.0535, 0.035];
        let front_x = xy[0] - object_radius_m;
        let x = front_x - gap_m - half[0];
        let s = (x + half[0] - cam[0]) / (front_x - cam[0]);
        let z_top = cam[2] + (BELT_TOP_M + hidden_m - cam[2]) * s;
        Self {
            centre: [x, xy[1] + lateral_m, z_top - half[2]],
            half,
        }
    }
}

/// A seeded random layout: the cylinder and the three look-alikes at separate places along
/// the visible belt, in random order, and with probability 5/6 the palm hiding the lowest
/// 4–11 cm of one of them (the cylinder 3/5 of those times, then 7–11 cm: enough to defeat
/// RANSAC often).
pub fn random_cell(seed: u64) -> Cell {
    use rand::RngExt;
    let mut rng = ct_types::stream_rng(seed, "test/layout");
    let mut kinds = [
        PartKind::Cylinder,
        PartKind::Block,
        PartKind::Bottle,
        PartKind::Cup,
    ];
    for i in (1..kinds.len()).rev() {
        let j = rng.random_range(0..=i);
        kinds.swap(i, j);
    }
    let slots = [-0.24, -0.08, 0.08, 0.24];
    let objects: Vec<Object> = kinds
        .iter()
        .zip(slots)
        .map(|(&kind, y)| Object {
            kind,
            xy: [
                BELT_X_M + rng.random_range(-0.06..0.06),
                y + rng.random_range(-0.03..0.03),
            ],
            yaw: rng.random_range(0.0..std::f64::consts::TAU),
        })
        .collect();
    let hand = match rng.random_range(0..6) {
        0 => None,
        k => {
            let victim = if k < 4 {
                kinds
                    .iter()
                    .position(|&p| p == PartKind::Cylinder)
                    .unwrap_or(0)
            } else {
                rng.random_range(0..4)
            };
            let o = objects[victim];
            let hidden = if o.kind == PartKind::Cylinder {
                rng.random_range(0.07..0.11)
            } else {
                rng.random_range(0.04..0.11)
            };
            Some(Hand::occluding(
                o.xy,
                0.035,
                hidden,
                rng.random_range(0.03..0.10),
                rng.random_range(-0.03..0.03),
            ))
        }
    };
    cell(&objects, hand, None)
}

/// The training labels of a rendered frame from its ground truth: the cylinder is the
/// target, the look-alikes and the hand are not.
pub fn labels_of(cell: &Cell, frame: &SensorFrame) -> ct_vision_tof::training::TrainingLabels {
    use ct_vision_tof::training::{InstanceLabel, RegionLabel, TrainingLabels};
    let mut labels: Vec<InstanceLabel> = cell
        .objects
        .iter()
        .map(|(id, o)| InstanceLabel {
            instance: id.0,
            label: if o.kind == PartKind::Cylinder {
                RegionLabel::Target
            } else {
                RegionLabel::NonTarget
            },
        })
        .collect();
    if let Some(h) = cell.hand {
        labels.push(InstanceLabel {
            instance: h.0,
            label: RegionLabel::NonTarget,
        });
    }
    TrainingLabels {
        instance: frame.ground_truth.instance.clone(),
        labels,
        min_purity: 0.8,
    }
}
