//! URDF loading and checking.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ct_types::{Iso3, Material, Shape, Vec3, Visual, iso_from_xyz_rpy};

use super::limits;
use super::{CollisionModel, InertialModel, JointKind, JointLimits, JointModel, LinkModel, Mimic, RobotModel};
use crate::bounds;
use crate::error::{SceneError, SceneWarning};
use crate::mesh_file::parse_stl;
use crate::source::{Source, inside, normalize};

/// Reads, parses and checks the URDF at `path`.
pub fn load_robot(source: &dyn Source, path: &Path) -> Result<RobotModel, SceneError> {
    let file = path.display().to_string();
    if !path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("urdf")) {
        return Err(SceneError::file(&file, "not a URDF file name (expected a name ending in .urdf)"));
    }
    // The URDF itself must lie in its package, links resolved: a link in a package that
    // points out of it is not followed.
    let package = Package::find(source, path).map_err(|m| SceneError::file(&file, m))?;
    let (real, real_root) = (source.resolved(path), source.resolved(&package.root));
    if !inside(&real_root, &real) {
        return Err(SceneError::file(&file, format!("resolves to {} outside its package {}; refusing to read it", real.display(), real_root.display())));
    }
    let bytes = source.read(path).map_err(|e| SceneError::file(&file, e))?;
    let text = String::from_utf8(bytes).map_err(|_| SceneError::file(&file, "not UTF-8 text (expected a URDF XML file)"))?;
    parse_robot(source, path, &text)
}

/// Parses and checks URDF `text` that was read from `path` (meshes are resolved relative
/// to it, inside its package).
pub fn parse_robot(source: &dyn Source, path: &Path, text: &str) -> Result<RobotModel, SceneError> {
    let file = path.display().to_string();
    let err = |field: String, msg: String| SceneError::field(&file, field, msg);

    // Well-formedness first: roxmltree reports line and column.
    let doc = roxmltree::Document::parse(text).map_err(|e| SceneError::file(&file, format!("malformed XML: {e}")))?;
    limits::check_document(&doc).map_err(|m| SceneError::file(&file, m))?;
    let lines = ElementLines::new(&doc);
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(SceneError::file(&file, format!("root element is <{}>, expected <robot>", root.tag_name().name())));
    }
    let friction_by_link = gazebo_friction(&doc, &file)?;
    let accelerations = limit_accelerations(&doc, &file)?;
    let mut warnings = ignored_elements(&doc, &file);
    let (cleaned, duplicates) = drop_duplicate_singletons(&doc, text, &file);
    warnings.extend(duplicates);

    let urdf = urdf_rs::read_from_string(&cleaned).map_err(|e| SceneError::file(&file, format!("not a valid URDF: {e}")))?;

    // Names.
    let mut link_index: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, l) in urdf.links.iter().enumerate() {
        if l.name.is_empty() {
            return Err(SceneError::file(&file, format!("link #{i} has an empty name")));
        }
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(err(format!("link {:?}", l.name), "defined twice (link names must be unique)".into()).at_line(lines.link(&l.name)));
        }
    }
    if urdf.links.is_empty() {
        return Err(SceneError::file(&file, "the robot has no <link>"));
    }
    let mut joint_index: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, j) in urdf.joints.iter().enumerate() {
        if joint_index.insert(j.name.as_str(), i).is_some() {
            return Err(err(format!("joint {:?}", j.name), "defined twice (joint names must be unique)".into()).at_line(lines.joint(&j.name)));
        }
    }

    let package = Package::find(source, path).map_err(|m| SceneError::file(&file, m))?;

    // Links.
    let mut triangles = limits::TriangleBudget::default();
    let mut links = Vec::with_capacity(urdf.links.len());
    for l in &urdf.links {
        let at = lines.link(&l.name);
        let field = |what: &str| format!("link {:?}: {what}", l.name);
        let inertial = {
            let i = &l.inertial;
            let values = [i.mass.value, i.inertia.ixx, i.inertia.ixy, i.inertia.ixz, i.inertia.iyy, i.inertia.iyz, i.inertia.izz];
            if values.iter().any(|v| !v.is_finite()) {
                return Err(err(field("<inertial>"), "mass and inertia must be finite numbers".into()).at_line(at));
            }
            if i.mass.value > bounds::MAX_MASS_KG {
                return Err(err(field("<inertial><mass>"), format!("must be at most {} kg, got {}", bounds::MAX_MASS_KG, bounds::show(i.mass.value))).at_line(at));
            }
            if let Some(v) = values[1..].iter().find(|v| v.abs() > bounds::MAX_INERTIA_KGM2) {
                return Err(err(field("<inertia>"), format!("entries must be of magnitude at most {} kg·m², got {}", bounds::MAX_INERTIA_KGM2, bounds::show(*v))).at_line(at));
            }
            if i.mass.value < 0.0 {
                return Err(err(field("<inertial><mass>"), format!("must be >= 0, got {}", i.mass.value)).at_line(at));
            }
            if i.mass.value > 0.0 {
                let link_from_com = pose(&i.origin).map_err(|m| err(field("<inertial><origin>"), m).at_line(at))?;
                if i.inertia.ixx < 0.0 || i.inertia.iyy < 0.0 || i.inertia.izz < 0.0 {
                    return Err(err(field("<inertia>"), "principal moments must be >= 0".into()).at_line(at));
                }
                Some(InertialModel {
                    mass_kg: i.mass.value,
                    link_from_com,
                    inertia: [i.inertia.ixx, i.inertia.ixy, i.inertia.ixz, i.inertia.iyy, i.inertia.iyz, i.inertia.izz],
                })
            } else {
                None
            }
        };
        let material_of = |name: &Option<urdf_rs::Material>| -> Material {
            let rgba = name.as_ref().and_then(|m| {
                m.color.as_ref().map(|c| c.rgba.0).or_else(|| urdf.materials.iter().find(|g| g.name == m.name).and_then(|g| g.color.as_ref().map(|c| c.rgba.0)))
            });
            match rgba {
                Some([r, g, b, _]) => {
                    let albedo = (0.2126 * r + 0.7152 * g + 0.0722 * b).clamp(0.02, 0.98);
                    Material::matte(albedo).with_rgb([r, g, b].map(|c| (c.clamp(0.0, 1.0) * 255.0) as u8))
                }
                None => Material::matte(0.5),
            }
        };
        let mut visuals = Vec::new();
        for (k, v) in l.visual.iter().enumerate() {
            let f = field(&format!("<visual> #{k}"));
            let body_from_shape = pose(&v.origin).map_err(|m| err(f.clone(), format!("<origin>: {m}")).at_line(at))?;
            match geometry(source, &package, path, &v.geometry, &mut triangles).map_err(|m| err(f.clone(), m).at_line(at))? {
                Geom::Shape(shape) => visuals.push(Visual { body_from_shape, shape, material: material_of(&v.material) }),
                Geom::Skip(why) => warnings.push(SceneWarning { file: file.clone(), field: f, message: format!("{why}; visual skipped") }),
            }
        }
        let mut collisions = Vec::new();
        for (k, c) in l.collision.iter().enumerate() {
            let f = field(&format!("<collision> #{k}"));
            let link_from_shape = pose(&c.origin).map_err(|m| err(f.clone(), format!("<origin>: {m}")).at_line(at))?;
            match geometry(source, &package, path, &c.geometry, &mut triangles).map_err(|m| err(f.clone(), m).at_line(at))? {
                Geom::Shape(shape) => collisions.push(CollisionModel { name: c.name.clone(), link_from_shape, shape }),
                Geom::Skip(why) => {
                    return Err(err(f, format!("{why} (collision geometry is needed for physics; use STL or a primitive)")).at_line(at));
                }
            }
        }
        if visuals.is_empty() && !l.visual.is_empty() && !collisions.is_empty() {
            // Every visual was skipped: draw the collision geometry instead of nothing, so a
            // robot never silently vanishes from the images.
            visuals = collisions.iter().map(|c| Visual { body_from_shape: c.link_from_shape, shape: c.shape.clone(), material: material_of(&l.visual[0].material) }).collect();
            warnings.push(SceneWarning { file: file.clone(), field: field("<visual>"), message: "no visual geometry could be loaded; the link is drawn with its collision geometry".into() });
        }
        links.push(LinkModel { name: l.name.clone(), inertial, visuals, collisions, friction: friction_by_link.get(&l.name).copied() });
    }
    for (link, _) in friction_by_link.iter() {
        if !link_index.contains_key(link.as_str()) {
            return Err(err(format!("<gazebo reference={link:?}>"), "refers to a link that does not exist".into()));
        }
    }

    // Joints.
    let mut joints = Vec::with_capacity(urdf.joints.len());
    let mut parent_of: Vec<Option<usize>> = vec![None; links.len()];
    for (ji, j) in urdf.joints.iter().enumerate() {
        let at = lines.joint(&j.name);
        let field = |what: &str| if what.is_empty() { format!("joint {:?}", j.name) } else { format!("joint {:?}: {what}", j.name) };
        let parent = *link_index
            .get(j.parent.link.as_str())
            .ok_or_else(|| err(field("<parent>"), format!("names link {:?}, which does not exist", j.parent.link)).at_line(at))?;
        let child = *link_index
            .get(j.child.link.as_str())
            .ok_or_else(|| err(field("<child>"), format!("names link {:?}, which does not exist", j.child.link)).at_line(at))?;
        if parent == child {
            return Err(err(field(""), "parent and child are the same link".into()).at_line(at));
        }
        if let Some(other) = parent_of[child] {
            return Err(err(field("<child>"), format!("link {:?} already has parent joint {:?} (a link has one parent)", j.child.link, urdf.joints[other].name)).at_line(at));
        }
        parent_of[child] = Some(ji);
        let kind = match &j.joint_type {
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            other => {
                return Err(err(field("type"), format!("{other:?} joints are not supported (expected fixed, revolute, continuous or prismatic)")).at_line(at));
            }
        };
        let parent_from_joint = pose(&j.origin).map_err(|m| err(field("<origin>"), m).at_line(at))?;
        let axis_raw = Vec3::from(j.axis.xyz.0);
        let axis = if kind.is_moving() {
            if !axis_raw.iter().all(|v| v.is_finite()) || axis_raw.norm() < 1e-9 {
                return Err(err(field("<axis>"), format!("must be a non-zero finite vector, got {:?}", j.axis.xyz.0)).at_line(at));
            }
            axis_raw.normalize()
        } else {
            Vec3::zeros()
        };
        let limits = if kind.is_moving() {
            let l = &j.limit;
            if [l.lower, l.upper, l.velocity, l.effort].iter().any(|v| v.is_nan()) {
                return Err(err(field("<limit>"), "limits must be numbers".into()).at_line(at));
            }
            if !(l.velocity.is_finite() && l.velocity > 0.0) {
                return Err(err(field("<limit>"), format!("velocity must be > 0, got {} (a moving joint needs <limit velocity=…>)", l.velocity)).at_line(at));
            }
            if l.effort < 0.0 {
                return Err(err(field("<limit>"), format!("effort must be >= 0, got {}", l.effort)).at_line(at));
            }
            for (name, v, hi) in [("velocity", l.velocity, MAX_JOINT_VELOCITY), ("effort", l.effort, bounds::MAX_MAGNITUDE)] {
                if v.is_finite() && v > hi {
                    return Err(err(field("<limit>"), format!("{name} must be of magnitude at most {hi}, got {}", bounds::show(v))).at_line(at));
                }
            }
            let (lower, upper) = match kind {
                JointKind::Continuous => {
                    if l.lower < l.upper {
                        warnings.push(SceneWarning {
                            file: file.clone(),
                            field: field("<limit>"),
                            message: format!("continuous joint carries position limits [{}, {}]; ignored as the URDF spec says", l.lower, l.upper),
                        });
                    }
                    (f64::NEG_INFINITY, f64::INFINITY)
                }
                _ => {
                    if !(l.lower.is_finite() && l.upper.is_finite()) {
                        return Err(err(field("<limit>"), "lower and upper must be finite for a revolute or prismatic joint".into()).at_line(at));
                    }
                    if l.lower > l.upper {
                        return Err(err(field("<limit>"), format!("lower ({}) > upper ({})", l.lower, l.upper)).at_line(at));
                    }
                    if l.lower.abs().max(l.upper.abs()) > MAX_JOINT_POSITION {
                        return Err(err(field("<limit>"), format!("lower and upper must be within ±{MAX_JOINT_POSITION}, got [{}, {}]", l.lower, l.upper)).at_line(at));
                    }
                    (l.lower, l.upper)
                }
            };
            Some(JointLimits {
                lower,
                upper,
                velocity: l.velocity,
                effort: (l.effort > 0.0 && l.effort.is_finite()).then_some(l.effort),
                acceleration: accelerations.get(&j.name).copied(),
            })
        } else {
            None
        };
        let (damping, friction) = j.dynamics.as_ref().map(|d| (d.damping, d.friction)).unwrap_or((0.0, 0.0));
        if !(damping.is_finite() && damping >= 0.0 && friction.is_finite() && friction >= 0.0) {
            return Err(err(field("<dynamics>"), "damping and friction must be finite and >= 0".into()).at_line(at));
        }
        if damping > bounds::MAX_MAGNITUDE || friction > bounds::MAX_MAGNITUDE {
            return Err(err(field("<dynamics>"), format!("damping and friction must be at most {:e}, got {damping} and {friction}", bounds::MAX_MAGNITUDE)).at_line(at));
        }
        joints.push(JointModel { name: j.name.clone(), kind, parent, child, parent_from_joint, axis, limits, mimic: None, damping, friction });
    }
    // Mimics, once every joint is known.
    for (ji, j) in urdf.joints.iter().enumerate() {
        if let Some(m) = &j.mimic {
            let at = lines.joint(&j.name);
            let leader = *joint_index
                .get(m.joint.as_str())
                .ok_or_else(|| err(format!("joint {:?}: <mimic>", j.name), format!("names joint {:?}, which does not exist", m.joint)).at_line(at))?;
            if leader == ji || !joints[leader].kind.is_moving() || !joints[ji].kind.is_moving() {
                return Err(err(format!("joint {:?}: <mimic>", j.name), "a mimic joint must follow another moving joint".into()).at_line(at));
            }
            let multiplier = m.multiplier.unwrap_or(1.0);
            let offset = m.offset.unwrap_or(0.0);
            if !(multiplier.is_finite() && offset.is_finite()) {
                return Err(err(format!("joint {:?}: <mimic>", j.name), "multiplier and offset must be finite".into()).at_line(at));
            }
            if multiplier.abs() > 100.0 || offset.abs() > MAX_JOINT_POSITION {
                return Err(err(format!("joint {:?}: <mimic>", j.name), format!("multiplier must be within ±100 and offset within ±{MAX_JOINT_POSITION}, got {multiplier} and {offset}")).at_line(at));
            }
            joints[ji].mimic = Some(Mimic { joint: leader, multiplier, offset });
        }
    }
    for j in 0..joints.len() {
        if let Some(m) = joints[j].mimic
            && joints[m.joint].mimic.is_some()
        {
            return Err(err(format!("joint {:?}: <mimic>", joints[j].name), format!("follows {:?}, which is itself a mimic (chains are not supported)", joints[m.joint].name)));
        }
    }

    // Tree: exactly one root, every link reachable.
    let roots: Vec<usize> = (0..links.len()).filter(|&l| parent_of[l].is_none()).collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots.iter().map(|&l| links[l].name.as_str()).collect();
        return Err(SceneError::file(&file, format!("the links must form one tree with one root, found {} roots: {}", roots.len(), names.join(", "))));
    }
    let root = roots[0];
    let mut joint_order = Vec::with_capacity(joints.len());
    let mut stack = vec![root];
    let mut seen = vec![false; links.len()];
    while let Some(l) = stack.pop() {
        if seen[l] {
            continue;
        }
        seen[l] = true;
        for (ji, j) in joints.iter().enumerate() {
            if j.parent == l {
                joint_order.push(ji);
                stack.push(j.child);
            }
        }
    }
    if let Some(l) = seen.iter().position(|s| !s) {
        return Err(SceneError::field(&file, format!("link {:?}", links[l].name), "is not connected to the root (the joints form a loop)"));
    }

    Ok(RobotModel {
        name: urdf.name.clone(),
        file,
        package_root: package.root,
        links,
        joints,
        root,
        joint_order,
        urdf,
        warnings,
    })
}

/// Largest joint position or limit (radians or metres) and mimic offset.
const MAX_JOINT_POSITION: f64 = 1000.0;
/// Largest joint velocity limit (rad/s or m/s).
const MAX_JOINT_VELOCITY: f64 = 1000.0;
/// Largest magnitude of a mesh scale factor.
const MAX_MESH_SCALE: f64 = 1000.0;

/// An `<origin>`: finite, and within the plausible ranges of [`bounds`].
fn pose(p: &urdf_rs::Pose) -> Result<Iso3, String> {
    if !p.xyz.0.iter().chain(p.rpy.0.iter()).all(|v| v.is_finite()) {
        return Err(format!("must be finite, got xyz {:?} rpy {:?}", p.xyz.0, p.rpy.0));
    }
    bounds::xyz_rpy_rad(p.xyz.0, p.rpy.0)?;
    Ok(iso_from_xyz_rpy(p.xyz.0, p.rpy.0))
}

enum Geom {
    Shape(Shape),
    Skip(String),
}

fn positive(name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 && v <= bounds::MAX_LENGTH_M { Ok(v) } else { Err(format!("{name} must be a positive length of at most {} m, got {}", bounds::MAX_LENGTH_M, bounds::show(v))) }
}

/// The shape of `g`; a mesh's triangles are counted against the robot's `triangles`.
fn geometry(source: &dyn Source, package: &Package, urdf_path: &Path, g: &urdf_rs::Geometry, triangles: &mut limits::TriangleBudget) -> Result<Geom, String> {
    Ok(Geom::Shape(match g {
        urdf_rs::Geometry::Box { size } => {
            let [x, y, z] = size.0;
            Shape::Cuboid { half_extents: [positive("box size x", x)? / 2.0, positive("box size y", y)? / 2.0, positive("box size z", z)? / 2.0] }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            Shape::Cylinder { radius: positive("cylinder radius", *radius)?, half_length: positive("cylinder length", *length)? / 2.0 }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            Shape::Capsule { radius: positive("capsule radius", *radius)?, half_length: positive("capsule length", *length)? / 2.0 }
        }
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: positive("sphere radius", *radius)? },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
            if !scale.iter().all(|s| s.is_finite() && *s != 0.0 && s.abs() <= MAX_MESH_SCALE) {
                return Err(format!("<mesh scale> must be finite, non-zero and of magnitude at most {MAX_MESH_SCALE}, got {scale:?}"));
            }
            let resolved = package.resolve(urdf_path, filename)?;
            // Links could still lead outside: check the resolved target as well.
            let real = source.resolved(&resolved);
            let real_root = source.resolved(&package.root);
            if !inside(&real_root, &real) {
                return Err(format!("mesh {filename:?} resolves to {} outside the package {}", real.display(), real_root.display()));
            }
            let ext = resolved.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
            if ext != "stl" {
                return Ok(Geom::Skip(format!("mesh {filename:?}: .{ext} meshes are not supported (only STL)")));
            }
            let bytes = match source.read(&resolved) {
                Ok(b) => b,
                Err(e) => return Err(format!("mesh {filename:?} ({}): {e}", resolved.display())),
            };
            let mesh = parse_stl(&bytes).map_err(|e| format!("mesh {filename:?} ({}): {e}", resolved.display()))?.scaled(scale);
            triangles.add(mesh.triangles.len()).map_err(|m| format!("mesh {filename:?} ({}): {m}", resolved.display()))?;
            let far = mesh.positions.iter().flatten().map(|v| f64::from(v.abs())).fold(0.0, f64::max);
            if !(far <= bounds::MAX_COORDINATE_M) {
                return Err(format!("mesh {filename:?} ({}): a vertex lies {} m from the link's origin (at most {} m)", resolved.display(), bounds::show(far), bounds::MAX_COORDINATE_M));
            }
            Shape::Mesh(Arc::new(mesh))
        }
    }))
}

/// The package a URDF belongs to: the nearest directory above it holding a `package.xml`
/// (or rosbuild `manifest.xml`), else the URDF's own directory.
struct Package {
    name: Option<String>,
    root: PathBuf,
}

impl Package {
    fn find(source: &dyn Source, urdf_path: &Path) -> Result<Self, String> {
        let dir = normalize(urdf_path.parent().unwrap_or(Path::new("")));
        let mut candidate = Some(dir.as_path());
        for _ in 0..4 {
            let Some(c) = candidate else { break };
            for manifest in ["package.xml", "manifest.xml"] {
                let p = c.join(manifest);
                if source.exists(&p) {
                    let (real, real_dir) = (source.resolved(&p), source.resolved(c));
                    if !inside(&real_dir, &real) {
                        return Err(format!("{} resolves to {} outside its package {}; refusing to read it", p.display(), real.display(), real_dir.display()));
                    }
                    let name = if manifest == "package.xml" {
                        let bytes = source.read(&p)?;
                        let text = String::from_utf8_lossy(&bytes).into_owned();
                        roxmltree::Document::parse(&text)
                            .ok()
                            .and_then(|d| d.descendants().find(|n| n.has_tag_name("name")).and_then(|n| n.text()).map(|t| t.trim().to_string()))
                    } else {
                        c.file_name().and_then(|n| n.to_str()).map(str::to_string)
                    };
                    return Ok(Self { name, root: c.to_path_buf() });
                }
            }
            candidate = c.parent();
        }
        Ok(Self { name: dir.file_name().and_then(|n| n.to_str()).map(str::to_string), root: dir })
    }

    /// Resolves a mesh reference (`package://name/…`, `file://…` or a relative path) inside
    /// the package, refusing anything that leaves it.
    fn resolve(&self, urdf_path: &Path, filename: &str) -> Result<PathBuf, String> {
        let urdf_dir = normalize(urdf_path.parent().unwrap_or(Path::new("")));
        let (base, rel) = if let Some(rest) = filename.strip_prefix("package://") {
            let (pkg, rel) = rest.split_once('/').ok_or_else(|| format!("mesh {filename:?}: expected package://<package>/<path>"))?;
            let dir_name = self.root.file_name().and_then(|n| n.to_str());
            if self.name.as_deref() != Some(pkg) && dir_name != Some(pkg) {
                return Err(format!(
                    "mesh {filename:?} names package {pkg:?}, but this robot's package is {:?} at {} (meshes must come from the robot's own package)",
                    self.name.as_deref().unwrap_or("?"),
                    self.root.display()
                ));
            }
            (self.root.clone(), PathBuf::from(rel))
        } else if let Some(abs) = filename.strip_prefix("file://") {
            (PathBuf::new(), PathBuf::from(abs))
        } else {
            (urdf_dir, PathBuf::from(filename))
        };
        let joined = if rel.is_absolute() { normalize(&rel) } else { normalize(&base.join(&rel)) };
        if !inside(&normalize(&self.root), &joined) {
            return Err(format!("mesh {filename:?} resolves to {} outside the robot's package {}", joined.display(), self.root.display()));
        }
        Ok(joined)
    }
}

/// Line numbers of `<link name>` and `<joint name>` elements.
struct ElementLines {
    links: BTreeMap<String, u32>,
    joints: BTreeMap<String, u32>,
}

impl ElementLines {
    fn new(doc: &roxmltree::Document) -> Self {
        let mut links = BTreeMap::new();
        let mut joints = BTreeMap::new();
        for n in doc.root_element().children().filter(|n| n.is_element()) {
            let Some(name) = n.attribute("name") else { continue };
            let line = doc.text_pos_at(n.range().start).row;
            match n.tag_name().name() {
                "link" => {
                    links.entry(name.to_string()).or_insert(line);
                }
                "joint" => {
                    joints.entry(name.to_string()).or_insert(line);
                }
                _ => {}
            }
        }
        Self { links, joints }
    }

    fn link(&self, name: &str) -> Option<u32> {
        self.links.get(name).copied()
    }

    fn joint(&self, name: &str) -> Option<u32> {
        self.joints.get(name).copied()
    }
}

/// `<gazebo reference="link"><mu1>…</mu1></gazebo>`: the link's Coulomb friction.
fn gazebo_friction(doc: &roxmltree::Document, file: &str) -> Result<BTreeMap<String, f64>, SceneError> {
    let mut out = BTreeMap::new();
    for g in doc.root_element().children().filter(|n| n.has_tag_name("gazebo")) {
        let Some(link) = g.attribute("reference") else { continue };
        if let Some(mu) = g.children().find(|n| n.has_tag_name("mu1")) {
            let line = doc.text_pos_at(mu.range().start).row;
            let text = mu.text().unwrap_or("").trim();
            let value: f64 = text
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| SceneError::field(file, format!("<gazebo reference={link:?}><mu1>"), format!("must be a friction coefficient >= 0, got {text:?}")).at_line(Some(line)))?;
            out.insert(link.to_string(), value);
        }
    }
    Ok(out)
}

/// `<limit acceleration="…">` (URDF 1.2), which urdf-rs 0.9 does not read.
fn limit_accelerations(doc: &roxmltree::Document, file: &str) -> Result<BTreeMap<String, f64>, SceneError> {
    let mut out = BTreeMap::new();
    for joint in doc.root_element().children().filter(|n| n.has_tag_name("joint")) {
        let name = joint.attribute("name").unwrap_or_default();
        let Some(limit) = joint.children().find(|n| n.has_tag_name("limit")) else { continue };
        let Some(text) = limit.attribute("acceleration") else { continue };
        let value: f64 = text.trim().parse().ok().filter(|v: &f64| v.is_finite() && *v > 0.0).ok_or_else(|| {
            SceneError::field(file, format!("joint {name:?}: <limit acceleration>"), format!("must be a number > 0, got {text:?}")).at_line(Some(doc.text_pos_at(limit.range().start).row))
        })?;
        out.insert(name.to_string(), value);
    }
    Ok(out)
}

/// Real URDFs sometimes repeat an element that may appear once (uta.urdf gives joint
/// `m3joint_ma10_j5` two `<dynamics>`). Like urdfdom, keep the first and drop the rest, with
/// a warning each; returns the text without them.
fn drop_duplicate_singletons(doc: &roxmltree::Document, text: &str, file: &str) -> (String, Vec<SceneWarning>) {
    const SINGLETONS: [&str; 9] = ["origin", "axis", "limit", "dynamics", "mimic", "parent", "child", "calibration", "safety_controller"];
    let mut cut: Vec<std::ops::Range<usize>> = Vec::new();
    let mut warnings = Vec::new();
    for joint in doc.root_element().children().filter(|n| n.has_tag_name("joint")) {
        let mut seen = std::collections::BTreeSet::new();
        for child in joint.children().filter(|n| n.is_element()) {
            let tag = child.tag_name().name();
            if SINGLETONS.contains(&tag) && !seen.insert(tag) {
                cut.push(child.range());
                warnings.push(SceneWarning {
                    file: file.to_string(),
                    field: format!("joint {:?}: <{tag}>", joint.attribute("name").unwrap_or("?")),
                    message: format!("repeated at line {}; the first one is used", doc.text_pos_at(child.range().start).row),
                });
            }
        }
    }
    if cut.is_empty() {
        return (text.to_string(), warnings);
    }
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for r in cut {
        out.push_str(&text[at..r.start]);
        at = r.end;
    }
    out.push_str(&text[at..]);
    (out, warnings)
}

/// Top-level elements celltwin reads nothing from, reported once each.
fn ignored_elements(doc: &roxmltree::Document, file: &str) -> Vec<SceneWarning> {
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for n in doc.root_element().children().filter(|n| n.is_element()) {
        let tag = n.tag_name().name();
        let ignored = match tag {
            "link" | "joint" | "material" => false,
            // Friction is read from <gazebo reference><mu1>; the rest of <gazebo> is ignored.
            "gazebo" => n.attribute("reference").is_none() || n.children().any(|c| c.is_element() && !c.has_tag_name("mu1") && !c.has_tag_name("mu2")),
            _ => true,
        };
        if ignored {
            *counts.entry(tag.to_string()).or_default() += 1;
        }
    }
    counts
        .into_iter()
        .map(|(tag, n)| SceneWarning { file: file.to_string(), field: format!("<{tag}>"), message: format!("{n} element(s) ignored") })
        .collect()
}
