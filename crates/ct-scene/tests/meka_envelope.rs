//! Our Meka arm and hand collision shapes against the real links' meshes in
//! `../shared/reference/meka/meka_description` (skipped, with a message, where that directory
//! is absent): every vertex of the real arm and hand, all joints at zero, lies inside our
//! shapes, and our shapes reach little beyond the real meshes' convex hulls. Prints, per link,
//! how far our shapes reach beyond the real mesh's bounding box and beyond its hull.
//!
//! Our links and the real ones share their kinematics from `upper` to `palm` (a scenario test
//! checks that). The real H2 hand's fingers have no counterpart one to one: our two fingers,
//! closed (opening 0), stand for the index, ring and pinky fingers held straight, the ring
//! finger cut at the palm's y = 0 plane between them, and our palm for the real palm and the
//! straight thumb.

use std::path::{Path, PathBuf};

use ct_scene::{FsSource, RobotModel, embedded, load_robot};
use ct_types::{Iso3, Shape, Vec3, na};

fn shared_or_skip(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("CELLTWIN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    if dir.join("reference").is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipping {test}: ../shared (or $CELLTWIN_SHARED) with the reference data is not present"
        );
        None
    }
}

/// Which side of the real palm's y = 0 plane a real link's vertices count on.
#[derive(Clone, Copy)]
enum Side {
    All,
    PlusY,
    MinusY,
}

/// Our links and the real links (with the part of each) they stand for. Several rows for one
/// of our links are fitted separately (the palm and the thumb).
const UNITS: &[(&str, &[(&str, Side)])] = &[
    ("shoulderupper_RIGHT", &[("shoulderupper_RIGHT", Side::All)]),
    ("shoulderpitch_RIGHT", &[("shoulderpitch_RIGHT", Side::All)]),
    ("bicep_RIGHT", &[("bicep_RIGHT", Side::All)]),
    ("elbowclevis_RIGHT", &[("elbowclevis_RIGHT", Side::All)]),
    ("wrist_RIGHT", &[("wrist_RIGHT", Side::All)]),
    ("handmount_RIGHT", &[("handmount_RIGHT", Side::All)]),
    ("palm", &[("palm", Side::All)]),
    (
        "palm",
        &[
            ("thumb0", Side::All),
            ("thumb1", Side::All),
            ("thumb2", Side::All),
        ],
    ),
    (
        "hand_finger_left",
        &[
            ("index0", Side::All),
            ("index1", Side::All),
            ("index2", Side::All),
            ("ring0", Side::PlusY),
            ("ring1", Side::PlusY),
            ("ring2", Side::PlusY),
        ],
    ),
    (
        "hand_finger_right",
        &[
            ("pinky0", Side::All),
            ("pinky1", Side::All),
            ("pinky2", Side::All),
            ("ring0", Side::MinusY),
            ("ring1", Side::MinusY),
            ("ring2", Side::MinusY),
        ],
    ),
];

/// A convex shape of ours in `upper`'s frame: its support function and a containment test.
struct Convex {
    upper_from_shape: Iso3,
    shape: Shape,
}

impl Convex {
    fn local(&self, p: &Vec3) -> Vec3 {
        self.upper_from_shape
            .inverse_transform_point(&na::Point3::from(*p))
            .coords
    }

    /// How far `p` lies outside (≤ 0 inside).
    fn outside(&self, p: &Vec3) -> f64 {
        let l = self.local(p);
        match self.shape {
            Shape::Cuboid { half_extents: h } => {
                (0..3).map(|k| l[k].abs() - h[k]).fold(f64::MIN, f64::max)
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => (l.xy().norm() - radius).max(l.z.abs() - half_length),
            Shape::Sphere { radius } => l.norm() - radius,
            _ => f64::INFINITY,
        }
    }

    /// max over the shape of u·x.
    fn support(&self, u: &Vec3) -> f64 {
        let c = self.upper_from_shape.translation.vector;
        let lu = self.upper_from_shape.rotation.inverse() * u;
        u.dot(&c)
            + match self.shape {
                Shape::Cuboid { half_extents: h } => (0..3).map(|k| lu[k].abs() * h[k]).sum(),
                Shape::Cylinder {
                    radius,
                    half_length,
                } => half_length * lu.z.abs() + radius * lu.xy().norm(),
                Shape::Sphere { radius } => radius,
                _ => f64::INFINITY,
            }
    }

    /// Corners of the shape's bounding box in `upper`'s frame (min, max).
    fn aabb(&self) -> (Vec3, Vec3) {
        let e = |k: usize| {
            let mut u = Vec3::zeros();
            u[k] = 1.0;
            (-self.support(&-u), self.support(&u))
        };
        let (x, y, z) = (e(0), e(1), e(2));
        (Vec3::new(x.0, y.0, z.0), Vec3::new(x.1, y.1, z.1))
    }
}

/// Link poses relative to `upper`, all joints at zero.
struct UpperFrames<'a> {
    model: &'a RobotModel,
    fk: Vec<Iso3>,
    upper_inv: Iso3,
}

impl<'a> UpperFrames<'a> {
    fn new(model: &'a RobotModel) -> Self {
        let fk = model.forward_kinematics(&[]);
        let upper_inv = fk[model.link_index("upper").expect("upper")].inverse();
        Self {
            model,
            fk,
            upper_inv,
        }
    }

    fn pose(&self, link: &str) -> Iso3 {
        let i = self
            .model
            .link_index(link)
            .unwrap_or_else(|| panic!("{}: no link {link}", self.model.file));
        self.upper_inv * self.fk[i]
    }
}

fn directions(n: usize) -> Vec<Vec3> {
    let ga = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            Vec3::new(r * (ga * i as f64).cos(), r * (ga * i as f64).sin(), z)
        })
        .collect()
}

/// How far `shape` reaches beyond the convex hull of `points`: max over directions u of
/// h_shape(u) − h_hull(u) (sampled, then refined by local search around the best).
fn reach_beyond_hull(shape: &Convex, points: &[Vec3], dirs: &[Vec3]) -> f64 {
    let gap =
        |u: &Vec3| shape.support(u) - points.iter().map(|p| u.dot(p)).fold(f64::MIN, f64::max);
    let (mut best_u, mut best) = dirs
        .iter()
        .map(|u| (*u, gap(u)))
        .fold((Vec3::z(), f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    let mut step = 0.05;
    while step > 1e-4 {
        let mut improved = false;
        for d in [
            Vec3::x(),
            -Vec3::x(),
            Vec3::y(),
            -Vec3::y(),
            Vec3::z(),
            -Vec3::z(),
        ] {
            let u = (best_u + d * step).normalize();
            let g = gap(&u);
            if g > best {
                (best_u, best, improved) = (u, g, true);
            }
        }
        if !improved {
            step /= 2.0;
        }
    }
    best
}

#[test]
fn our_meka_arm_and_hand_shapes_envelope_the_real_links() {
    let Some(shared) = shared_or_skip("our_meka_arm_and_hand_shapes_envelope_the_real_links")
    else {
        return;
    };
    let theirs = load_robot(
        &FsSource,
        &shared.join("reference/meka/meka_description/robots/uta.urdf"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let ours = load_robot(&embedded::source(), "robots/meka/meka.urdf".as_ref())
        .unwrap_or_else(|e| panic!("{e}"));
    let (their_fk, our_fk) = (UpperFrames::new(&theirs), UpperFrames::new(&ours));
    let their_pose = |link: &str| their_fk.pose(link);
    let our_pose = |link: &str| our_fk.pose(link);
    let palm_from_upper = their_pose("palm").inverse();
    // The real vertices of (link, side), in upper's frame.
    let real = |link: &str, side: Side| -> Vec<Vec3> {
        let l = &theirs.links[theirs.link_index(link).expect("real link")];
        let mut out = Vec::new();
        for c in &l.collisions {
            let Shape::Mesh(mesh) = &c.shape else {
                continue;
            };
            for p in &mesh.positions {
                let x = their_pose(link)
                    * c.link_from_shape
                    * na::Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
                let y_palm = (palm_from_upper * x).y;
                let keep = match side {
                    Side::All => true,
                    Side::PlusY => y_palm >= 0.0,
                    Side::MinusY => y_palm <= 0.0,
                };
                if keep {
                    out.push(x.coords);
                }
            }
        }
        assert!(!out.is_empty(), "{link}: no mesh vertices");
        out
    };
    let shapes_of = |link: &str| -> Vec<Convex> {
        ours.links[ours.link_index(link).expect("our link")]
            .collisions
            .iter()
            .map(|c| Convex {
                upper_from_shape: our_pose(link) * c.link_from_shape,
                shape: c.shape.clone(),
            })
            .collect()
    };
    let dirs = directions(2000);
    let mut worst_outside = (0.0f64, String::new());
    // Per unit: its real points and their bounding box.
    let units: Vec<(&str, Vec<Vec3>, Vec3, Vec3)> = UNITS
        .iter()
        .map(|&(link, parts)| {
            let points: Vec<Vec3> = parts.iter().flat_map(|&(l, s)| real(l, s)).collect();
            let (lo, hi) = points.iter().fold(
                (Vec3::repeat(f64::MAX), Vec3::repeat(f64::MIN)),
                |(lo, hi), p| (lo.inf(p), hi.sup(p)),
            );
            (link, points, lo, hi)
        })
        .collect();
    for (link, points, _, _) in &units {
        let shapes = shapes_of(link);
        for p in points {
            let out = shapes
                .iter()
                .map(|s| s.outside(p))
                .fold(f64::INFINITY, f64::min);
            if out > worst_outside.0 {
                worst_outside = (
                    out,
                    format!(
                        "{link}: a real vertex lies {:.2} mm outside our shapes",
                        out * 1e3
                    ),
                );
            }
        }
    }
    // Per our link: (worst reach beyond the real bounding box, beyond the real hull, shapes).
    // Each shape counts against the unit (of its link) it is tightest around.
    let mut report: Vec<(&str, f64, f64, usize)> = Vec::new();
    for &(link, _) in UNITS {
        if report.iter().any(|r| r.0 == link) {
            continue;
        }
        let shapes = shapes_of(link);
        let (mut bbox_worst, mut hull_worst) = (f64::MIN, f64::MIN);
        for s in &shapes {
            let (a, b) = s.aabb();
            let (hull, bbox) = units
                .iter()
                .filter(|u| u.0 == link)
                .map(|(_, points, lo, hi)| {
                    (
                        reach_beyond_hull(s, points, &dirs),
                        (0..3)
                            .map(|k| (lo[k] - a[k]).max(b[k] - hi[k]))
                            .fold(f64::MIN, f64::max),
                    )
                })
                .fold((f64::INFINITY, f64::INFINITY), |best, x| {
                    if x.0 < best.0 { x } else { best }
                });
            bbox_worst = bbox_worst.max(bbox);
            hull_worst = hull_worst.max(hull);
        }
        report.push((link, bbox_worst, hull_worst, shapes.len()));
    }
    for (link, bbox, hull, n) in &report {
        println!(
            "{link:20} {n:2} shapes: reach beyond the real bounding box {:5.1} mm, beyond the real convex hull {:5.1} mm",
            bbox * 1e3,
            hull * 1e3
        );
    }
    assert!(worst_outside.0 <= 1e-9, "{}", worst_outside.1);
    // The boxes we had (each link's bounding box + 5 mm) reached 45-53 mm beyond the hulls of
    // the shoulder links; ours should stay within 20 mm everywhere.
    for (link, _, hull, n) in &report {
        assert!(
            *n > 0 && *hull <= 0.020,
            "{link}: our {n} shapes reach {:.1} mm beyond the real hull",
            hull * 1e3
        );
    }
}
