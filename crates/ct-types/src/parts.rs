//! The part catalog: every object the three cells handle, and its generated geometry.
//!
//! - **KR16 workpieces** (KR16 paper §7, Fig. 10): four cross-sections (square, triangle,
//!   cross, star), each with a *rounded* top (a smooth dome) and a *pyramidal* top (planar
//!   facets rising from every contour edge to an apex over the centroid). The two members of
//!   a pair share the same contour, so their silhouettes are identical from above.
//! - **Bin parts** (bin-picking paper §8): five textureless polyhedra, the same as the peer
//!   benchmark `pybullet_bin.py` uses (2 cm thick prisms and a 4 cm cube, 50 g each).
//! - **Conveyor objects** (Meka paper §4): the cylinder target of known radius, and cube,
//!   bottle and cup look-alikes.
//!
//! A part's frame has its origin on the support plane under the centroid of its footprint,
//! `+z` up: a part resting upright on a table at height `h` has `z = h`.
//! Colliders are convex pieces computed from the construction (an exact convex partition of
//! the cross-section), not a generic decomposition, so they are exact for convex tops and
//! close (within the groove of a concave top) otherwise.

use std::f64::consts::{FRAC_PI_2, TAU};
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::mesh::TriMesh;
use crate::shape::Material;

/// Cross-section of a KR16 workpiece or bin prism.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Section {
    /// Square.
    Square,
    /// Equilateral triangle.
    Triangle,
    /// Plus-shaped cross.
    Cross,
    /// Five-pointed star.
    Star,
}

/// Top surface of a workpiece.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Top {
    /// A smooth dome.
    Rounded,
    /// Planar facets from each contour edge up to an apex.
    Pyramidal,
    /// Flat (bin prisms).
    Flat,
}

/// Which cell a part belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartFamily {
    /// KR16 stereo cell workpieces.
    Workpiece,
    /// Bin-picking polyhedra.
    BinPart,
    /// Conveyor objects of the Meka cell.
    ConveyorObject,
    /// Calibration artefacts.
    Calibration,
}

/// Every part celltwin knows. The string form (`"rounded_square"`) is what world files use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartKind {
    /// Rounded square (RSq).
    RoundedSquare,
    /// Pyramidal square (PSq).
    PyramidalSquare,
    /// Rounded triangle (RT).
    RoundedTriangle,
    /// Pyramidal triangle (PT).
    PyramidalTriangle,
    /// Rounded cross (RC).
    RoundedCross,
    /// Pyramidal cross (PC).
    PyramidalCross,
    /// Rounded star (RSt).
    RoundedStar,
    /// Pyramidal star (PSt).
    PyramidalStar,
    /// 5 × 5 × 2 cm square prism.
    SquarePrism,
    /// 5 cm equilateral triangle prism, 2 cm thick.
    TrianglePrism,
    /// Cross of two 5 × 1.6 cm bars, 2 cm thick.
    CrossPrism,
    /// Five-point star, 6 cm tip to tip, 2 cm thick.
    StarPrism,
    /// 4 cm cube.
    Cube,
    /// The Meka cell's target: an upright cylinder of radius 3 cm, 12 cm tall.
    Cylinder,
    /// A 6 cm cube look-alike on the belt.
    Block,
    /// A bottle look-alike.
    Bottle,
    /// A cup look-alike (open top).
    Cup,
    /// A matte white 8 cm ball: the calibration artefact that fixes the light direction for
    /// shape from shading.
    CalibrationSphere,
}

impl PartKind {
    /// Every kind, in catalog order.
    pub const ALL: [PartKind; 18] = [
        PartKind::RoundedSquare,
        PartKind::PyramidalSquare,
        PartKind::RoundedTriangle,
        PartKind::PyramidalTriangle,
        PartKind::RoundedCross,
        PartKind::PyramidalCross,
        PartKind::RoundedStar,
        PartKind::PyramidalStar,
        PartKind::SquarePrism,
        PartKind::TrianglePrism,
        PartKind::CrossPrism,
        PartKind::StarPrism,
        PartKind::Cube,
        PartKind::Cylinder,
        PartKind::Block,
        PartKind::Bottle,
        PartKind::Cup,
        PartKind::CalibrationSphere,
    ];

    /// The eight KR16 workpieces in the paper's table order (RSq, PSq, RT, PT, RC, PC, RSt, PSt).
    pub const WORKPIECES: [PartKind; 8] = [
        PartKind::RoundedSquare,
        PartKind::PyramidalSquare,
        PartKind::RoundedTriangle,
        PartKind::PyramidalTriangle,
        PartKind::RoundedCross,
        PartKind::PyramidalCross,
        PartKind::RoundedStar,
        PartKind::PyramidalStar,
    ];

    /// The snake_case name used in world files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            PartKind::RoundedSquare => "rounded_square",
            PartKind::PyramidalSquare => "pyramidal_square",
            PartKind::RoundedTriangle => "rounded_triangle",
            PartKind::PyramidalTriangle => "pyramidal_triangle",
            PartKind::RoundedCross => "rounded_cross",
            PartKind::PyramidalCross => "pyramidal_cross",
            PartKind::RoundedStar => "rounded_star",
            PartKind::PyramidalStar => "pyramidal_star",
            PartKind::SquarePrism => "square_prism",
            PartKind::TrianglePrism => "triangle_prism",
            PartKind::CrossPrism => "cross_prism",
            PartKind::StarPrism => "star_prism",
            PartKind::Cube => "cube",
            PartKind::Cylinder => "cylinder",
            PartKind::Block => "block",
            PartKind::Bottle => "bottle",
            PartKind::Cup => "cup",
            PartKind::CalibrationSphere => "calibration_sphere",
        }
    }

    /// The paper's abbreviation for workpieces (RSq, PSq, ...); the name otherwise.
    pub fn short_name(self) -> &'static str {
        match self {
            PartKind::RoundedSquare => "RSq",
            PartKind::PyramidalSquare => "PSq",
            PartKind::RoundedTriangle => "RT",
            PartKind::PyramidalTriangle => "PT",
            PartKind::RoundedCross => "RC",
            PartKind::PyramidalCross => "PC",
            PartKind::RoundedStar => "RSt",
            PartKind::PyramidalStar => "PSt",
            other => other.name(),
        }
    }

    /// Which cell the part belongs to.
    pub fn family(self) -> PartFamily {
        match self {
            PartKind::RoundedSquare
            | PartKind::PyramidalSquare
            | PartKind::RoundedTriangle
            | PartKind::PyramidalTriangle
            | PartKind::RoundedCross
            | PartKind::PyramidalCross
            | PartKind::RoundedStar
            | PartKind::PyramidalStar => PartFamily::Workpiece,
            PartKind::SquarePrism | PartKind::TrianglePrism | PartKind::CrossPrism | PartKind::StarPrism | PartKind::Cube => {
                PartFamily::BinPart
            }
            PartKind::Cylinder | PartKind::Block | PartKind::Bottle | PartKind::Cup => PartFamily::ConveyorObject,
            PartKind::CalibrationSphere => PartFamily::Calibration,
        }
    }

    /// Section and top of a workpiece or prism.
    pub fn section_and_top(self) -> Option<(Section, Top)> {
        Some(match self {
            PartKind::RoundedSquare => (Section::Square, Top::Rounded),
            PartKind::PyramidalSquare => (Section::Square, Top::Pyramidal),
            PartKind::RoundedTriangle => (Section::Triangle, Top::Rounded),
            PartKind::PyramidalTriangle => (Section::Triangle, Top::Pyramidal),
            PartKind::RoundedCross => (Section::Cross, Top::Rounded),
            PartKind::PyramidalCross => (Section::Cross, Top::Pyramidal),
            PartKind::RoundedStar => (Section::Star, Top::Rounded),
            PartKind::PyramidalStar => (Section::Star, Top::Pyramidal),
            PartKind::SquarePrism => (Section::Square, Top::Flat),
            PartKind::TrianglePrism => (Section::Triangle, Top::Flat),
            PartKind::CrossPrism => (Section::Cross, Top::Flat),
            PartKind::StarPrism => (Section::Star, Top::Flat),
            _ => return None,
        })
    }

    /// The catalog entry: geometry, mass, material.
    pub fn model(self) -> PartModel {
        build_model(self)
    }
}

impl fmt::Display for PartKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error of [`PartKind::from_str`]: names the unknown part and lists the known ones.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown part {name:?} (expected one of: {known})")]
pub struct UnknownPart {
    /// The name that was given.
    pub name: String,
    /// The known names, comma separated.
    pub known: String,
}

impl FromStr for PartKind {
    type Err = UnknownPart;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PartKind::ALL.iter().copied().find(|k| k.name() == s || k.short_name() == s).ok_or_else(|| UnknownPart {
            name: s.to_string(),
            known: PartKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>().join(", "),
        })
    }
}

/// A part's catalog entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartModel {
    /// Which part.
    pub kind: PartKind,
    /// The visual surface, in the part frame (origin on the support plane under the centroid).
    pub mesh: TriMesh,
    /// Convex pieces whose hulls together form the collider, in the part frame.
    pub convex_pieces: Vec<Vec<[f64; 3]>>,
    /// Primitive collider shapes (pose in the part frame) that replace the hulls where a
    /// part is a solid of revolution: a round cylinder rolls and rides a belt smoothly, a
    /// 48-sided hull does not.
    pub primitives: Vec<(crate::math::Iso3, crate::shape::Shape)>,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Surface material.
    pub material: Material,
    /// Coulomb friction coefficient of the part's surface.
    pub friction: f64,
    /// Height of the highest point above the support plane, metres.
    pub height_m: f64,
    /// Largest extent of the footprint, metres.
    pub footprint_m: f64,
}

/// Height of the straight wall of a KR16 workpiece, metres.
pub const WORKPIECE_WALL_M: f64 = 0.020;
/// Rise of a KR16 workpiece's rounded or pyramidal top above its wall, metres.
pub const WORKPIECE_TOP_M: f64 = 0.015;
/// Thickness of the bin prisms, metres.
pub const PRISM_THICKNESS_M: f64 = 0.020;

/// The contour of a section (counter-clockwise, centroid at the origin) and its exact convex
/// partition, at the workpiece size (`bin = false`, about 5 cm across) or the bin-prism size of
/// the peer benchmark (`bin = true`).
pub fn section_polygon(section: Section, bin: bool) -> (Vec<[f64; 2]>, Vec<Vec<[f64; 2]>>) {
    match section {
        Section::Square => {
            let h = if bin { 0.025 } else { 0.024 };
            let p = vec![[-h, -h], [h, -h], [h, h], [-h, h]];
            (p.clone(), vec![p])
        }
        Section::Triangle => {
            let side = if bin { 0.05 } else { 0.056 };
            let r = side / 3f64.sqrt();
            let p: Vec<[f64; 2]> = [90f64, 210.0, 330.0].iter().map(|a| polar(r, a.to_radians())).collect();
            (p.clone(), vec![p])
        }
        Section::Cross => {
            // Half length l and half width w of the two bars.
            let (l, w) = if bin { (0.025, 0.008) } else { (0.026, 0.009) };
            let p = vec![
                [l, -w], [l, w], [w, w], [w, l], [-w, l], [-w, w],
                [-l, w], [-l, -w], [-w, -w], [-w, -l], [w, -l], [w, -w],
            ];
            let pieces = vec![
                vec![[-l, -w], [l, -w], [l, w], [-l, w]],
                vec![[-w, w], [w, w], [w, l], [-w, l]],
                vec![[-w, -l], [w, -l], [w, -w], [-w, -w]],
            ];
            (p, pieces)
        }
        Section::Star => {
            let (outer, inner) = if bin { (0.030, 0.012) } else { (0.030, 0.013) };
            let step = TAU / 5.0;
            let mut p = Vec::with_capacity(10);
            let mut pieces = Vec::with_capacity(5);
            for k in 0..5 {
                let a = FRAC_PI_2 + step * k as f64;
                p.push(polar(outer, a));
                p.push(polar(inner, a + step / 2.0));
                pieces.push(vec![[0.0, 0.0], polar(inner, a - step / 2.0), polar(outer, a), polar(inner, a + step / 2.0)]);
            }
            (p, pieces)
        }
    }
}

fn polar(r: f64, a: f64) -> [f64; 2] {
    [r * a.cos(), r * a.sin()]
}

/// The gauge of a polygon that is star-shaped about the origin: `|p| / R(θ)`, where `R(θ)` is
/// the distance from the origin to the contour in the direction of `p`. It is 0 at the
/// origin, 1 on the contour.
pub fn gauge(polygon: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    if r < 1e-12 {
        return 0.0;
    }
    let d = [p[0] / r, p[1] / r];
    let mut best = f64::INFINITY;
    for i in 0..polygon.len() {
        let a = polygon[i];
        let b = polygon[(i + 1) % polygon.len()];
        // Solve t·d = a + u·(b − a), t > 0, u ∈ [0, 1].
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = d[0] * (-e[1]) - d[1] * (-e[0]);
        if den.abs() < 1e-15 {
            continue;
        }
        let t = (a[0] * (-e[1]) - a[1] * (-e[0])) / den;
        let u = (d[0] * a[1] - d[1] * a[0]) / den;
        if t > 1e-12 && (-1e-9..=1.0 + 1e-9).contains(&u) {
            best = best.min(t);
        }
    }
    if best.is_finite() { r / best } else { 0.0 }
}

/// Height profile of a top: `z = wall + rise · profile(s)` at gauge `s`.
fn top_profile(top: Top, s: f64) -> f64 {
    match top {
        Top::Rounded => (1.0 - s * s).max(0.0).sqrt(),
        Top::Pyramidal => 1.0 - s,
        Top::Flat => 0.0,
    }
}

/// The contour resampled so that no edge is longer than `max_edge_m` (corners kept).
fn resample(polygon: &[[f64; 2]], max_edge_m: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for i in 0..polygon.len() {
        let a = polygon[i];
        let b = polygon[(i + 1) % polygon.len()];
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len / max_edge_m).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = k as f64 / n as f64;
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

/// A solid over a star-shaped contour: straight wall to `wall_m`, then the top rising by
/// `rise_m`.
fn extruded_solid(polygon: &[[f64; 2]], top: Top, wall_m: f64, rise_m: f64) -> TriMesh {
    let boundary = resample(polygon, 0.002);
    let n = boundary.len() as u32;
    let rings: Vec<f64> = match top {
        Top::Rounded => (0..=12).map(|j| (FRAC_PI_2 * j as f64 / 12.0).sin()).collect(),
        Top::Pyramidal => (0..=4).map(|j| j as f64 / 4.0).collect(),
        Top::Flat => vec![0.0, 1.0],
    };
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut triangles = Vec::new();
    let push = |positions: &mut Vec<[f32; 3]>, x: f64, y: f64, z: f64| {
        positions.push([x as f32, y as f32, z as f32]);
        positions.len() as u32 - 1
    };
    // Bottom: centre fan, wound clockwise seen from above (outward is -z).
    let bottom_centre = push(&mut positions, 0.0, 0.0, 0.0);
    let bottom0 = positions.len() as u32;
    for b in &boundary {
        push(&mut positions, b[0], b[1], 0.0);
    }
    for i in 0..n {
        triangles.push([bottom_centre, bottom0 + (i + 1) % n, bottom0 + i]);
    }
    // Rings from the contour (s = 1, top of the wall) inward; ring 0 is the wall top.
    let mut ring_starts = Vec::new();
    for &s in rings.iter().rev().filter(|&&s| s > 0.0) {
        ring_starts.push(positions.len() as u32);
        let z = wall_m + rise_m * top_profile(top, s);
        for b in &boundary {
            push(&mut positions, s * b[0], s * b[1], z);
        }
    }
    // Wall.
    let wall_top = ring_starts[0];
    for i in 0..n {
        let j = (i + 1) % n;
        triangles.push([bottom0 + i, bottom0 + j, wall_top + j]);
        triangles.push([bottom0 + i, wall_top + j, wall_top + i]);
    }
    // Top bands between rings, then the apex fan.
    for w in ring_starts.windows(2) {
        let (outer, inner) = (w[0], w[1]);
        for i in 0..n {
            let j = (i + 1) % n;
            triangles.push([outer + i, outer + j, inner + j]);
            triangles.push([outer + i, inner + j, inner + i]);
        }
    }
    let apex = push(&mut positions, 0.0, 0.0, wall_m + rise_m * top_profile(top, 0.0));
    let last = *ring_starts.last().unwrap_or(&wall_top);
    for i in 0..n {
        triangles.push([last + i, last + (i + 1) % n, apex]);
    }
    TriMesh { positions, triangles }
}

/// Convex pieces of an extruded solid: each piece of the section's convex partition, from the
/// floor up to the top surface above it.
fn extruded_pieces(polygon: &[[f64; 2]], pieces: &[Vec<[f64; 2]>], top: Top, wall_m: f64, rise_m: f64, mesh: &TriMesh) -> Vec<Vec<[f64; 3]>> {
    pieces
        .iter()
        .map(|piece| {
            let mut pts = Vec::new();
            for v in piece {
                pts.push([v[0], v[1], 0.0]);
                pts.push([v[0], v[1], wall_m + rise_m * top_profile(top, gauge(polygon, *v))]);
            }
            // Top-surface samples over the piece keep the dome's curvature in the hull.
            if top != Top::Flat {
                for p in &mesh.positions {
                    let (x, y, z) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
                    if z > wall_m + 1e-6 && inside_convex(piece, [x, y], 1e-9) {
                        pts.push([x, y, z]);
                    }
                }
            }
            pts
        })
        .collect()
}

fn inside_convex(poly: &[[f64; 2]], p: [f64; 2], eps: f64) -> bool {
    (0..poly.len()).all(|i| {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -eps
    })
}

/// A solid of revolution about `z` of the profile `(radius, z)`, which starts and ends on the
/// axis (radius 0).
pub fn lathe(profile: &[[f64; 2]], segments: usize) -> TriMesh {
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut rows: Vec<Option<u32>> = Vec::new(); // start index of each ring, None for a pole
    let mut poles: Vec<u32> = Vec::new();
    for &[r, z] in profile {
        if r <= 1e-12 {
            poles.push(positions.len() as u32);
            rows.push(None);
            positions.push([0.0, 0.0, z as f32]);
        } else {
            rows.push(Some(positions.len() as u32));
            poles.push(u32::MAX);
            for s in 0..segments {
                let a = TAU * s as f64 / segments as f64;
                positions.push([(r * a.cos()) as f32, (r * a.sin()) as f32, z as f32]);
            }
        }
    }
    let seg = segments as u32;
    let mut triangles = Vec::new();
    for k in 0..profile.len() - 1 {
        match (rows[k], rows[k + 1]) {
            (Some(a), Some(b)) => {
                for s in 0..seg {
                    let t = (s + 1) % seg;
                    triangles.push([a + s, a + t, b + t]);
                    triangles.push([a + s, b + t, b + s]);
                }
            }
            (None, Some(b)) => {
                for s in 0..seg {
                    triangles.push([poles[k], b + (s + 1) % seg, b + s]);
                }
            }
            (Some(a), None) => {
                for s in 0..seg {
                    triangles.push([a + s, a + (s + 1) % seg, poles[k + 1]]);
                }
            }
            (None, None) => {}
        }
    }
    let mut mesh = TriMesh { positions, triangles };
    if mesh.volume() < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
    }
    mesh
}

fn all_points(mesh: &TriMesh) -> Vec<Vec<[f64; 3]>> {
    vec![mesh.positions.iter().map(|p| [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]).collect()]
}

fn build_model(kind: PartKind) -> PartModel {
    let (mesh, pieces, mass_kg, material, friction) = match kind.family() {
        PartFamily::Workpiece => {
            let (section, top) = kind.section_and_top().unwrap_or((Section::Square, Top::Flat));
            let (polygon, partition) = section_polygon(section, false);
            let mesh = extruded_solid(&polygon, top, WORKPIECE_WALL_M, WORKPIECE_TOP_M);
            let pieces = extruded_pieces(&polygon, &partition, top, WORKPIECE_WALL_M, WORKPIECE_TOP_M, &mesh);
            // A turned-and-milled hardwood or POM part: about 800 kg/m³.
            let mass = mesh.volume() * 800.0;
            let rgb = match top {
                Top::Rounded => [214, 170, 96],
                _ => [120, 160, 210],
            };
            // Machined hardwood: a faint grain (±12 % albedo at 2 mm) that stereo can match on.
            let material = Material { albedo: 0.72, specular: 0.04, shininess: 30.0, display_rgb: rgb, texture: 0.12, texture_scale_m: 0.002 };
            (mesh, pieces, mass, material, 0.6)
        }
        PartFamily::BinPart => {
            if kind == PartKind::Cube {
                let mesh = TriMesh::cuboid([0.02; 3]).transformed(&crate::math::Iso3::translation(0.0, 0.0, 0.02));
                let pieces = all_points(&mesh);
                (mesh, pieces, 0.05, Material::matte(0.78).with_rgb([200, 200, 190]), 0.5)
            } else {
                let (section, _) = kind.section_and_top().unwrap_or((Section::Square, Top::Flat));
                let (polygon, partition) = section_polygon(section, true);
                let mesh = extruded_solid(&polygon, Top::Flat, PRISM_THICKNESS_M, 0.0);
                let pieces = extruded_pieces(&polygon, &partition, Top::Flat, PRISM_THICKNESS_M, 0.0, &mesh);
                (mesh, pieces, 0.05, Material::matte(0.78).with_rgb([200, 200, 190]), 0.5)
            }
        }
        PartFamily::Calibration => {
            let r = 0.04;
            let mesh = TriMesh::sphere(r, 33, 64).transformed(&crate::math::Iso3::translation(0.0, 0.0, r));
            let pieces = all_points(&mesh);
            (mesh, pieces, 0.2, Material::matte(0.9).with_rgb([245, 245, 245]), 0.6)
        }
        PartFamily::ConveyorObject => {
            let mesh = match kind {
                PartKind::Cylinder => lathe(&[[0.0, 0.0], [0.03, 0.0], [0.03, 0.12], [0.0, 0.12]], 48),
                PartKind::Block => TriMesh::cuboid([0.03; 3]).transformed(&crate::math::Iso3::translation(0.0, 0.0, 0.03)),
                PartKind::Bottle => lathe(
                    &[[0.0, 0.0], [0.032, 0.0], [0.034, 0.004], [0.034, 0.13], [0.026, 0.15], [0.013, 0.165], [0.013, 0.2], [0.0, 0.2]],
                    48,
                ),
                _ => lathe(
                    // Cup: tapered wall 3 mm thick, open top, 9 cm tall.
                    &[[0.0, 0.0], [0.028, 0.0], [0.04, 0.09], [0.037, 0.09], [0.026, 0.006], [0.0, 0.006]],
                    48,
                ),
            };
            let pieces = all_points(&mesh);
            let (mass, rgb) = match kind {
                PartKind::Cylinder => (0.2, [230, 90, 60]),
                PartKind::Block => (0.12, [90, 200, 90]),
                PartKind::Bottle => (0.25, [90, 140, 230]),
                _ => (0.15, [230, 230, 120]),
            };
            (mesh, pieces, mass, Material { albedo: 0.6, specular: 0.05, shininess: 20.0, display_rgb: rgb, texture: 0.0, texture_scale_m: 0.002 }, 0.7)
        }
    };
    let aabb = mesh.aabb();
    let size = aabb.size();
    let cylinder = |r: f64, z0: f64, z1: f64| (crate::math::Iso3::translation(0.0, 0.0, (z0 + z1) / 2.0), crate::shape::Shape::Cylinder { radius: r, half_length: (z1 - z0) / 2.0 });
    let primitives = match kind {
        PartKind::Cylinder => vec![cylinder(0.03, 0.0, 0.12)],
        PartKind::Bottle => vec![cylinder(0.034, 0.0, 0.14), cylinder(0.013, 0.14, 0.2)],
        PartKind::CalibrationSphere => vec![(crate::math::Iso3::translation(0.0, 0.0, 0.04), crate::shape::Shape::Sphere { radius: 0.04 })],
        _ => vec![],
    };
    PartModel {
        kind,
        convex_pieces: pieces,
        primitives,
        mass_kg,
        material,
        friction,
        height_m: aabb.max[2],
        footprint_m: size[0].max(size[1]),
        mesh,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_catalog() {
        for kind in PartKind::ALL {
            assert_eq!(kind.name().parse::<PartKind>(), Ok(kind));
            assert_eq!(kind.short_name().parse::<PartKind>(), Ok(kind));
        }
        let err = "rounded_hexagon".parse::<PartKind>().expect_err("unknown");
        assert!(err.to_string().contains("rounded_hexagon") && err.to_string().contains("pyramidal_star"), "{err}");
    }

    #[test]
    fn every_model_is_a_closed_positive_solid_of_plausible_size() {
        for kind in PartKind::ALL {
            let m = kind.model();
            m.mesh.check().expect("well-formed mesh");
            assert!(m.mesh.volume() > 0.0, "{kind}: volume {}", m.mesh.volume());
            assert!(m.mass_kg > 0.01 && m.mass_kg < 1.0, "{kind}: mass {}", m.mass_kg);
            assert!(!m.convex_pieces.is_empty() && m.convex_pieces.iter().all(|p| p.len() >= 4), "{kind}");
            let aabb = m.mesh.aabb();
            assert!(aabb.min[2].abs() < 1e-6, "{kind}: the part must rest on z = 0, min z {}", aabb.min[2]);
        }
    }

    #[test]
    fn workpieces_are_about_five_centimetres_and_pairs_share_a_contour() {
        for pair in PartKind::WORKPIECES.chunks(2) {
            let (a, b) = (pair[0].model(), pair[1].model());
            assert!((0.04..=0.06).contains(&a.footprint_m), "{}: {}", a.kind, a.footprint_m);
            let (sa, sb) = (a.mesh.aabb().size(), b.mesh.aabb().size());
            assert!((sa[0] - sb[0]).abs() < 1e-6 && (sa[1] - sb[1]).abs() < 1e-6, "{} vs {}", a.kind, b.kind);
            assert!((a.height_m - (WORKPIECE_WALL_M + WORKPIECE_TOP_M)).abs() < 1e-6);
        }
    }

    #[test]
    fn rounded_top_holds_more_volume_than_pyramidal() {
        for pair in PartKind::WORKPIECES.chunks(2) {
            assert!(pair[0].model().mesh.volume() > pair[1].model().mesh.volume(), "{}", pair[0]);
        }
    }

    #[test]
    fn extruded_volume_matches_section_area() {
        // Cross of two 5 × 1.6 cm bars: area 2·0.05·0.016 − 0.016² = 1.344e-3 m².
        let v = PartKind::CrossPrism.model().mesh.volume();
        assert!((v - 1.344e-3 * 0.02).abs() < 1e-9, "{v}");
    }

    #[test]
    fn gauge_is_zero_at_centre_and_one_on_the_contour() {
        let (star, _) = section_polygon(Section::Star, false);
        assert_eq!(gauge(&star, [0.0, 0.0]), 0.0);
        for v in &star {
            assert!((gauge(&star, *v) - 1.0).abs() < 1e-9);
            assert!((gauge(&star, [v[0] / 2.0, v[1] / 2.0]) - 0.5).abs() < 1e-9);
        }
    }

    #[test]
    fn cup_is_open_and_lighter_than_its_hull() {
        let m = PartKind::Cup.model();
        let hull_volume_upper_bound = std::f64::consts::PI * 0.04 * 0.04 * 0.09;
        assert!(m.mesh.volume() < 0.3 * hull_volume_upper_bound, "{}", m.mesh.volume());
    }
}
