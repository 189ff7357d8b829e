//! The checked world: [`WorldSpec`] and the validation that builds it from the file.

use std::collections::BTreeSet;
use std::path::Path;
use std::sync::Arc;

use ct_types::light::{Light, LightKind, Lighting};
use ct_types::sensor::{Mount, SensorConfig, SensorModel};
use ct_types::{Iso3, PartKind, PoseSpec, UnitQuat, Vec3, na};

use super::file::{self, WorldFile};
use super::names;
use super::suction::{self, SuctionSpec};
use crate::bounds;
use crate::error::SceneError;
use crate::source::{Source, normalize};
use crate::urdf::{JointKind, RobotModel, load_robot};

/// Longest settling of a heap, seconds of simulated time.
const MAX_SETTLE_S: f64 = 600.0;

/// Simulation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsSettings {
    /// Physics time step, seconds.
    pub timestep_s: f64,
    /// Rapier solver iterations per step.
    pub solver_iterations: usize,
    /// Typical size of the bodies, metres: Rapier's contact tolerances (allowed penetration
    /// 0.5 %, speculative margin 2 % of it) scale with it.
    pub length_unit_m: f64,
    /// Gravity, m/s², world frame.
    pub gravity: [f64; 3],
    /// Whether friction also acts while Rapier corrects penetrations. On, a part squeezed in
    /// a gripper stays where friction holds it; off, conveyor belts reach their speed (Rapier
    /// does not apply a belt's tangent velocity in that pass).
    pub friction_in_position_correction: bool,
}

/// Joint-servo tuning of a robot's drives (every joint is position-controlled by a PID
/// servo whose gains scale with the joint's inertia).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoGains {
    /// Closed-loop bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Integral time constant, seconds (0 disables integral action).
    pub integral_time_s: f64,
    /// Acceleration limit as a multiple of the velocity limit (1/s), for joints whose URDF
    /// gives no `acceleration`.
    pub acceleration_per_velocity: f64,
}

/// A robot in the world.
#[derive(Clone, Debug)]
pub struct RobotSpec {
    /// Unique name.
    pub name: String,
    /// Its checked URDF.
    pub model: Arc<RobotModel>,
    /// Pose of its root link in the world.
    pub world_from_base: Iso3,
    /// Initial position of every joint (URDF joint order; mimics resolved).
    pub initial_positions: Vec<f64>,
    /// Drive tuning.
    pub servo: ServoGains,
    /// The vacuum suction cup, if the robot carries one (`[robots.suction]`).
    pub suction: Option<SuctionSpec>,
}

/// A table: a top slab on four legs, optionally tilted.
#[derive(Clone, Debug, PartialEq)]
pub struct TableSpec {
    /// Unique name.
    pub name: String,
    /// Frame at the centre of the top surface, `z` normal to it (tilted by the slope).
    pub world_from_top: Iso3,
    /// The same frame before tilting (legs stand on it).
    pub world_from_level_top: Iso3,
    /// Top size along its x and y, metres.
    pub size_m: [f64; 2],
    /// Slab thickness, metres.
    pub thickness_m: f64,
    /// Tilt of the top about its x axis, degrees.
    pub slope_deg: f64,
    /// Albedo of the top.
    pub albedo: f64,
    /// Friction coefficient.
    pub friction: f64,
}

/// One of the KR16 cell's workspace regions, on a table.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionSpec {
    /// Unique name.
    pub name: String,
    /// Index of its table.
    pub table: usize,
    /// Centre in the table-top frame, metres.
    pub centre_xy_m: [f64; 2],
    /// Size in the table-top frame, metres.
    pub size_xy_m: [f64; 2],
}

/// A bin: floor and four walls.
#[derive(Clone, Debug, PartialEq)]
pub struct BinSpec {
    /// Unique name.
    pub name: String,
    /// Frame at the centre of the inner floor surface, `z` up.
    pub world_from_floor: Iso3,
    /// Inner size (x, y, wall height), metres.
    pub inner_size_m: [f64; 3],
    /// Wall and floor thickness, metres.
    pub wall_thickness_m: f64,
    /// Albedo.
    pub albedo: f64,
    /// Friction coefficient.
    pub friction: f64,
}

/// A conveyor: a belt on a frame, moving what rests on it along its `+x`.
#[derive(Clone, Debug, PartialEq)]
pub struct ConveyorSpec {
    /// Unique name.
    pub name: String,
    /// Frame at the centre of the belt's top surface; `+x` is the direction of travel.
    pub world_from_belt: Iso3,
    /// Belt length along x, metres.
    pub length_m: f64,
    /// Belt width along y, metres.
    pub width_m: f64,
    /// Belt speed, m/s (negative runs backwards).
    pub belt_speed_mps: f64,
    /// Belt albedo.
    pub albedo: f64,
    /// Frame albedo.
    pub frame_albedo: f64,
    /// Belt friction coefficient.
    pub friction: f64,
}

impl ConveyorSpec {
    /// Height of the belt top above the world floor (z = 0), metres.
    pub fn belt_height_m(&self) -> f64 {
        self.world_from_belt.translation.vector.z
    }
}

/// A part placed by the world file.
#[derive(Clone, Debug, PartialEq)]
pub struct PartPlacement {
    /// Unique name.
    pub name: String,
    /// Which part.
    pub kind: PartKind,
    /// Its pose (origin under the centroid, on the support).
    pub world_from_part: Iso3,
}

/// A heap of parts dropped into a bin and settled.
#[derive(Clone, Debug, PartialEq)]
pub struct HeapSpec {
    /// Index of the bin.
    pub bin: usize,
    /// Number of parts.
    pub count: usize,
    /// Kinds, cycled.
    pub kinds: Vec<PartKind>,
    /// Height of the lowest drop layer above the bin floor, metres.
    pub drop_height_m: f64,
    /// Vertical spacing of drop layers, metres.
    pub layer_spacing_m: f64,
    /// Longest settling time, seconds.
    pub settle_max_s: f64,
    /// A part has settled below this speed, m/s.
    pub settle_speed_mps: f64,
}

/// Objects spawned onto a conveyor at seeded times and positions.
#[derive(Clone, Debug, PartialEq)]
pub struct SpawnerSpec {
    /// Index of the conveyor.
    pub conveyor: usize,
    /// Kinds to draw from.
    pub kinds: Vec<PartKind>,
    /// Relative draw weights (same length as `kinds`).
    pub weights: Vec<f64>,
    /// Time of the first spawn, seconds.
    pub first_at_s: f64,
    /// Range of the interval between spawns, seconds.
    pub interval_s: [f64; 2],
    /// Half-range of the lateral spawn position about the belt centre line, metres.
    pub lateral_m: f64,
    /// Distance of the spawn point from the belt's upstream end, metres.
    pub start_offset_m: f64,
    /// Most objects on the belt at once.
    pub max_objects: usize,
}

/// A checked cell description.
#[derive(Clone, Debug)]
pub struct WorldSpec {
    /// The world file as given.
    pub file: String,
    /// World name.
    pub name: String,
    /// What the cell is.
    pub description: String,
    /// Default seed of runs of this world.
    pub seed: u64,
    /// Simulation settings.
    pub physics: PhysicsSettings,
    /// Albedo of the floor plane at z = 0, if there is one.
    pub floor_albedo: Option<f64>,
    /// Robots.
    pub robots: Vec<RobotSpec>,
    /// Tables.
    pub tables: Vec<TableSpec>,
    /// Workspace regions.
    pub regions: Vec<RegionSpec>,
    /// Bins.
    pub bins: Vec<BinSpec>,
    /// Conveyors.
    pub conveyors: Vec<ConveyorSpec>,
    /// Parts placed by name.
    pub parts: Vec<PartPlacement>,
    /// A heap to drop.
    pub heap: Option<HeapSpec>,
    /// A conveyor spawner.
    pub spawner: Option<SpawnerSpec>,
    /// Lights.
    pub lighting: Lighting,
    /// Sensors.
    pub sensors: Vec<SensorConfig>,
    /// Factor on every part's size about its origin (1 in a world file): the part-size
    /// tolerance perturbed conditions draw (`ct_episode::conditions`). Mass scales with volume.
    pub part_scale: f64,
    /// Factor on every part's albedo (1 in a world file), as `part_scale`.
    pub part_albedo_scale: f64,
}

impl WorldSpec {
    /// The robot named `name`.
    pub fn robot(&self, name: &str) -> Option<&RobotSpec> {
        self.robots.iter().find(|r| r.name == name)
    }

    /// The sensor named `name`.
    pub fn sensor(&self, name: &str) -> Option<&SensorConfig> {
        self.sensors.iter().find(|s| s.name == name)
    }
}

/// Reads and checks the world file at `path` and the robots it names.
pub fn load_world(source: &dyn Source, path: &Path) -> Result<WorldSpec, SceneError> {
    let file = path.display().to_string();
    let bytes = source.read(path).map_err(|e| SceneError::file(&file, e))?;
    let text = String::from_utf8(bytes).map_err(|_| SceneError::file(&file, "not UTF-8 text (expected a TOML world file)"))?;
    parse_world(source, path, &text)
}

/// Checks world-file `text` read from `path` (robot paths are relative to its directory).
pub fn parse_world(source: &dyn Source, path: &Path, text: &str) -> Result<WorldSpec, SceneError> {
    let file = path.display().to_string();
    let raw = deserialize(&file, text)?;
    Checker { source, path, file: file.clone() }.check(raw)
}

fn deserialize(file: &str, text: &str) -> Result<WorldFile, SceneError> {
    let de = toml::Deserializer::parse(text).map_err(|e| toml_error(file, text, None, &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        toml_error(file, text, Some(path), &inner)
    })
}

fn toml_error(file: &str, text: &str, path: Option<String>, e: &toml::de::Error) -> SceneError {
    let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() as u32 + 1);
    let field = path.filter(|p| !p.is_empty() && p != ".");
    SceneError { file: file.to_string(), line, field, message: e.message().trim().to_string() }
}

struct Checker<'a> {
    source: &'a dyn Source,
    path: &'a Path,
    file: String,
}

impl Checker<'_> {
    fn err(&self, field: impl Into<String>, msg: impl Into<String>) -> SceneError {
        SceneError::field(&self.file, field, msg)
    }

    /// A finite number of plausible magnitude (`1e308` is finite, and overflows downstream).
    fn finite(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        bounds::magnitude(v).map_err(|m| self.err(field, m))
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        if !(v.is_finite() && v > 0.0) {
            return Err(self.err(field, format!("must be > 0, got {}", bounds::show(v))));
        }
        self.finite(field, v)
    }

    /// A size in metres, bounded (see [`bounds::length`]).
    fn length(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        if !(v.is_finite() && v > 0.0) {
            return Err(self.err(field, format!("must be > 0, got {}", bounds::show(v))));
        }
        bounds::length(v).map_err(|m| self.err(field, m))
    }

    /// A coordinate in metres, bounded (see [`bounds::coordinate`]).
    fn coordinate(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        bounds::coordinate(v).map_err(|m| self.err(field, m))
    }

    fn fraction(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        if (0.0..=1.0).contains(&v) { Ok(v) } else { Err(self.err(field, format!("must be in [0, 1], got {v}"))) }
    }

    fn pose(&self, field: &str, p: &PoseSpec) -> Result<Iso3, SceneError> {
        if !p.is_finite() {
            return Err(self.err(field, format!("must hold finite numbers, got xyz {:?} rpy_deg {:?}", p.xyz, p.rpy_deg)));
        }
        for (k, v) in p.xyz.iter().enumerate() {
            self.coordinate(&format!("{field}.xyz[{k}]"), *v)?;
        }
        for (k, v) in p.rpy_deg.iter().enumerate() {
            bounds::angle_deg(*v).map_err(|m| self.err(format!("{field}.rpy_deg[{k}]"), m))?;
        }
        Ok(p.iso())
    }

    fn kind(&self, field: &str, name: &str) -> Result<PartKind, SceneError> {
        name.parse::<PartKind>().map_err(|e| self.err(field, e.to_string()))
    }

    fn unique<'n>(&self, what: &str, names: impl IntoIterator<Item = &'n str>) -> Result<(), SceneError> {
        let mut seen = BTreeSet::new();
        for (i, n) in names.into_iter().enumerate() {
            if n.is_empty() {
                return Err(self.err(format!("{what}[{i}].name"), "must not be empty"));
            }
            if !names::is_valid(n) {
                return Err(self.err(format!("{what}[{i}].name"), names::rule(n)));
            }
            if !seen.insert(n) {
                return Err(self.err(format!("{what}[{i}].name"), format!("{n:?} is used twice (names must be unique)")));
            }
        }
        Ok(())
    }

    fn check(&self, raw: WorldFile) -> Result<WorldSpec, SceneError> {
        let w = &raw.world;
        let hz = self.positive("world.physics_hz", w.physics_hz)?;
        if !(30.0..=10_000.0).contains(&hz) {
            return Err(self.err("world.physics_hz", format!("must be between 30 and 10000 Hz, got {hz}")));
        }
        if !(1..=64).contains(&w.solver_iterations) {
            return Err(self.err("world.solver_iterations", format!("must be between 1 and 64, got {}", w.solver_iterations)));
        }
        if !names::is_valid(&w.name) {
            return Err(self.err("world.name", names::rule(&w.name)));
        }
        for (k, g) in w.gravity.iter().enumerate() {
            bounds::within(*g, -bounds::MAX_GRAVITY_MPS2, bounds::MAX_GRAVITY_MPS2, " m/s²").map_err(|m| self.err(format!("world.gravity[{k}]"), m))?;
        }
        let length_unit_m = self.positive("world.length_unit_m", w.length_unit_m)?;
        if !(0.001..=10.0).contains(&length_unit_m) {
            return Err(self.err("world.length_unit_m", format!("must be between 1 mm and 10 m, got {length_unit_m}")));
        }
        let physics = PhysicsSettings { timestep_s: 1.0 / hz, solver_iterations: w.solver_iterations, gravity: w.gravity, length_unit_m, friction_in_position_correction: w.friction_in_position_correction };
        let floor_albedo = if w.floor { Some(self.fraction("world.floor_albedo", w.floor_albedo)?) } else { None };

        let counts = [
            ("robots", raw.robots.len(), bounds::MAX_WORLD_ITEMS),
            ("tables", raw.tables.len(), bounds::MAX_WORLD_ITEMS),
            ("regions", raw.regions.len(), bounds::MAX_WORLD_ITEMS),
            ("bins", raw.bins.len(), bounds::MAX_WORLD_ITEMS),
            ("conveyors", raw.conveyors.len(), bounds::MAX_WORLD_ITEMS),
            ("lighting.lights", raw.lighting.lights.len(), bounds::MAX_WORLD_ITEMS),
            ("sensors", raw.sensors.len(), bounds::MAX_WORLD_ITEMS),
            ("parts", raw.parts.len(), bounds::MAX_PARTS),
        ];
        for (list, n, max) in counts {
            if n > max {
                return Err(self.err(list, format!("{n} entries, more than the {max} a world may have")));
            }
        }
        self.unique("robots", raw.robots.iter().map(|r| r.name.as_str()))?;
        self.unique("tables", raw.tables.iter().map(|r| r.name.as_str()))?;
        self.unique("regions", raw.regions.iter().map(|r| r.name.as_str()))?;
        self.unique("bins", raw.bins.iter().map(|r| r.name.as_str()))?;
        self.unique("conveyors", raw.conveyors.iter().map(|r| r.name.as_str()))?;
        self.unique("sensors", raw.sensors.iter().map(|r| r.name.as_str()))?;
        self.unique("lighting.lights", raw.lighting.lights.iter().map(|r| r.name.as_str()))?;

        let robots = raw.robots.iter().enumerate().map(|(i, r)| self.robot(i, r, hz)).collect::<Result<Vec<_>, _>>()?;
        let tables = raw.tables.iter().enumerate().map(|(i, t)| self.table(i, t)).collect::<Result<Vec<_>, _>>()?;
        let regions = raw.regions.iter().enumerate().map(|(i, r)| self.region(i, r, &tables)).collect::<Result<Vec<_>, _>>()?;
        let bins = raw.bins.iter().enumerate().map(|(i, b)| self.bin(i, b)).collect::<Result<Vec<_>, _>>()?;
        let conveyors = raw.conveyors.iter().enumerate().map(|(i, c)| self.conveyor(i, c)).collect::<Result<Vec<_>, _>>()?;
        let mut parts = Vec::with_capacity(raw.parts.len());
        for (i, p) in raw.parts.iter().enumerate() {
            parts.push(self.part(i, p, &tables, &regions)?);
        }
        self.unique("parts", parts.iter().map(|p| p.name.as_str()))?;
        let heap = raw.heap.as_ref().map(|h| self.heap(h, &bins)).transpose()?;
        let spawner = raw.spawner.as_ref().map(|s| self.spawner(s, &conveyors)).transpose()?;
        let lighting = self.lighting(&raw.lighting)?;
        let sensors = raw.sensors.iter().enumerate().map(|(i, s)| self.sensor(i, s, &robots)).collect::<Result<Vec<_>, _>>()?;

        Ok(WorldSpec {
            file: self.file.clone(),
            name: w.name.clone(),
            description: w.description.clone(),
            seed: w.seed,
            physics,
            floor_albedo,
            robots,
            tables,
            regions,
            bins,
            conveyors,
            parts,
            heap,
            spawner,
            lighting,
            sensors,
            part_scale: 1.0,
            part_albedo_scale: 1.0,
        })
    }

    fn robot(&self, i: usize, r: &file::RobotEntry, hz: f64) -> Result<RobotSpec, SceneError> {
        let f = |s: &str| format!("robots[{i}].{s}");
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let urdf_path = normalize(&dir.join(&r.urdf));
        if !self.source.exists(&urdf_path) {
            return Err(self.err(f("urdf"), format!("{} not found (paths are relative to the world file)", urdf_path.display())));
        }
        let model = load_robot(self.source, &urdf_path)?;
        let world_from_base = self.pose(&f("pose"), &r.pose)?;
        let mut q = vec![0.0; model.joints.len()];
        for (unit, map, want) in [("deg", &r.initial_positions_deg, true), ("m", &r.initial_positions_m, false)] {
            for (name, value) in map {
                let field = f(&format!("initial_positions_{unit}.{name}"));
                let j = model.joint_index(name).ok_or_else(|| {
                    let names: Vec<&str> = model.actuated_joints().iter().map(|&j| model.joints[j].name.as_str()).collect();
                    self.err(&field, format!("no such joint in {} (actuated joints: {})", model.file, names.join(", ")))
                })?;
                let joint = &model.joints[j];
                let angular = matches!(joint.kind, JointKind::Revolute | JointKind::Continuous);
                if !joint.kind.is_moving() || angular != want || joint.mimic.is_some() {
                    return Err(self.err(&field, format!("joint {name:?} is {:?}{}; revolute joints go in initial_positions_deg, prismatic ones in initial_positions_m", joint.kind, if joint.mimic.is_some() { " and follows a mimic" } else { "" })));
                }
                let v = self.finite(&field, *value)?;
                let v = if want { v.to_radians() } else { v };
                if let Some(l) = joint.limits
                    && (v < l.lower - 1e-9 || v > l.upper + 1e-9)
                {
                    return Err(self.err(&field, format!("{value} is outside the joint's limits [{:.3}, {:.3}]", if want { l.lower.to_degrees() } else { l.lower }, if want { l.upper.to_degrees() } else { l.upper })));
                }
                q[j] = v;
            }
        }
        let s = &r.servo;
        let within = |field: &str, v: f64, hi: f64, unit: &str| {
            self.positive(&f(field), v).and_then(|v| bounds::within(v, 0.0, hi, unit).map_err(|m| self.err(f(field), m)))
        };
        let servo = ServoGains {
            // Gains grow with the square of the bandwidth: beyond a fraction of the step rate
            // the discrete servo is unstable and the robot diverges.
            bandwidth_hz: within("servo.bandwidth_hz", s.bandwidth_hz, hz / 8.0, " Hz (an eighth of world.physics_hz)")?,
            damping_ratio: within("servo.damping_ratio", s.damping_ratio, 10.0, "")?,
            integral_time_s: {
                let v = self.finite(&f("servo.integral_time_s"), s.integral_time_s)?;
                if v < 0.0 {
                    return Err(self.err(f("servo.integral_time_s"), format!("must be >= 0 (0 = no integral action), got {v}")));
                }
                v
            },
            acceleration_per_velocity: within("servo.acceleration_per_velocity", s.acceleration_per_velocity, 1000.0, " 1/s")?,
        };
        let initial_positions = model.complete_positions(&q);
        let suction = r.suction.as_ref().map(|e| suction::check(&self.file, &f("suction"), e, &model)).transpose()?;
        Ok(RobotSpec { name: r.name.clone(), model: Arc::new(model), world_from_base, initial_positions, servo, suction })
    }

    fn table(&self, i: usize, t: &file::TableEntry) -> Result<TableSpec, SceneError> {
        let f = |s: &str| format!("tables[{i}].{s}");
        let level = self.pose(&f("pose"), &t.pose)?;
        let size_m = [self.length(&f("size_m[0]"), t.size_m[0])?, self.length(&f("size_m[1]"), t.size_m[1])?];
        let thickness_m = self.length(&f("thickness_m"), t.thickness_m)?;
        let slope = self.finite(&f("slope_deg"), t.slope_deg)?;
        if !(0.0..45.0).contains(&slope) {
            return Err(self.err(f("slope_deg"), format!("must be in [0, 45) degrees, got {slope}")));
        }
        let tilt = Iso3::from_parts(na::Translation3::identity(), UnitQuat::from_axis_angle(&Vec3::x_axis(), slope.to_radians()));
        Ok(TableSpec {
            name: t.name.clone(),
            world_from_top: level * tilt,
            world_from_level_top: level,
            size_m,
            thickness_m,
            slope_deg: slope,
            albedo: self.fraction(&f("albedo"), t.albedo)?,
            friction: self.friction(&f("friction"), t.friction)?,
        })
    }

    fn friction(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() && (0.0..=5.0).contains(&v) { Ok(v) } else { Err(self.err(field, format!("must be a friction coefficient in [0, 5], got {v}"))) }
    }

    fn region(&self, i: usize, r: &file::RegionEntry, tables: &[TableSpec]) -> Result<RegionSpec, SceneError> {
        let f = |s: &str| format!("regions[{i}].{s}");
        let table = tables.iter().position(|t| t.name == r.table).ok_or_else(|| self.err(f("table"), format!("no table named {:?}", r.table)))?;
        let size = [self.length(&f("size_xy_m[0]"), r.size_xy_m[0])?, self.length(&f("size_xy_m[1]"), r.size_xy_m[1])?];
        let c = [self.coordinate(&f("centre_xy_m[0]"), r.centre_xy_m[0])?, self.coordinate(&f("centre_xy_m[1]"), r.centre_xy_m[1])?];
        let t = &tables[table];
        for k in 0..2 {
            if (c[k].abs() + size[k] / 2.0) > t.size_m[k] / 2.0 + 1e-9 {
                return Err(self.err(f("centre_xy_m"), format!("the region does not fit on table {:?} ({} × {} m)", t.name, t.size_m[0], t.size_m[1])));
            }
        }
        Ok(RegionSpec { name: r.name.clone(), table, centre_xy_m: c, size_xy_m: size })
    }

    fn bin(&self, i: usize, b: &file::BinEntry) -> Result<BinSpec, SceneError> {
        let f = |s: &str| format!("bins[{i}].{s}");
        let mut inner = [0.0; 3];
        for k in 0..3 {
            inner[k] = self.length(&f(&format!("inner_size_m[{k}]")), b.inner_size_m[k])?;
        }
        let wall = self.length(&f("wall_thickness_m"), b.wall_thickness_m)?;
        if wall < 0.005 {
            return Err(self.err(f("wall_thickness_m"), format!("{wall} m is too thin: parts tunnel through walls under 5 mm at the usual time steps")));
        }
        Ok(BinSpec {
            name: b.name.clone(),
            world_from_floor: self.pose(&f("pose"), &b.pose)?,
            inner_size_m: inner,
            wall_thickness_m: wall,
            albedo: self.fraction(&f("albedo"), b.albedo)?,
            friction: self.friction(&f("friction"), b.friction)?,
        })
    }

    fn conveyor(&self, i: usize, c: &file::ConveyorEntry) -> Result<ConveyorSpec, SceneError> {
        let f = |s: &str| format!("conveyors[{i}].{s}");
        let speed = self.finite(&f("belt_speed_mps"), c.belt_speed_mps)?;
        if speed.abs() > 3.0 {
            return Err(self.err(f("belt_speed_mps"), format!("|speed| must be at most 3 m/s, got {speed}")));
        }
        let world_from_belt = self.pose(&f("pose"), &c.pose)?;
        if world_from_belt.translation.vector.z <= 0.0 {
            return Err(self.err(f("pose"), "the belt top must be above the floor (z > 0)"));
        }
        Ok(ConveyorSpec {
            name: c.name.clone(),
            world_from_belt,
            length_m: self.length(&f("length_m"), c.length_m)?,
            width_m: self.length(&f("width_m"), c.width_m)?,
            belt_speed_mps: speed,
            albedo: self.fraction(&f("albedo"), c.albedo)?,
            frame_albedo: self.fraction(&f("frame_albedo"), c.frame_albedo)?,
            friction: self.friction(&f("friction"), c.friction)?,
        })
    }

    fn part(&self, i: usize, p: &file::PartEntry, tables: &[TableSpec], regions: &[RegionSpec]) -> Result<PartPlacement, SceneError> {
        let f = |s: &str| format!("parts[{i}].{s}");
        let kind = self.kind(&f("kind"), &p.kind)?;
        let name = p.name.clone().unwrap_or_else(|| format!("part_{i:02}"));
        let yaw = bounds::angle_deg(p.yaw_deg).map_err(|m| self.err(f("yaw_deg"), m))?.to_radians();
        let world_from_part = match (&p.pose, &p.on) {
            (Some(pose), None) => {
                if p.region.is_some() || p.xy_m.is_some() {
                    return Err(self.err(f("pose"), "give either `pose`, or `on` with `region`/`xy_m`, not both"));
                }
                self.pose(&f("pose"), pose)?
            }
            (None, Some(on)) => {
                let t = tables.iter().position(|t| &t.name == on).ok_or_else(|| self.err(f("on"), format!("no table named {on:?}")))?;
                let mut xy = match &p.xy_m {
                    Some(xy) => [self.coordinate(&f("xy_m[0]"), xy[0])?, self.coordinate(&f("xy_m[1]"), xy[1])?],
                    None => [0.0, 0.0],
                };
                if let Some(region) = &p.region {
                    let r = regions.iter().find(|r| &r.name == region && r.table == t).ok_or_else(|| self.err(f("region"), format!("no region {region:?} on table {on:?}")))?;
                    for k in 0..2 {
                        if xy[k].abs() > r.size_xy_m[k] / 2.0 {
                            return Err(self.err(f("xy_m"), format!("the offset {:?} leaves region {region:?}", xy)));
                        }
                        xy[k] += r.centre_xy_m[k];
                    }
                }
                let table = &tables[t];
                for k in 0..2 {
                    if xy[k].abs() > table.size_m[k] / 2.0 {
                        return Err(self.err(f("xy_m"), format!("{:?} is off table {on:?}", xy)));
                    }
                }
                // Half a millimetre of clearance: the part drops onto the table at the first step.
                table.world_from_top
                    * Iso3::from_parts(na::Translation3::new(xy[0], xy[1], 0.0005), UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw))
            }
            _ => return Err(self.err(f("pose"), "a part needs exactly one of `pose` or `on` (a table name)")),
        };
        Ok(PartPlacement { name, kind, world_from_part })
    }

    fn heap(&self, h: &file::HeapEntry, bins: &[BinSpec]) -> Result<HeapSpec, SceneError> {
        let bin = bins.iter().position(|b| b.name == h.bin).ok_or_else(|| self.err("heap.bin", format!("no bin named {:?}", h.bin)))?;
        if h.count == 0 || h.count > 500 {
            return Err(self.err("heap.count", format!("must be between 1 and 500, got {}", h.count)));
        }
        if h.kinds.is_empty() {
            return Err(self.err("heap.kinds", "must list at least one part kind"));
        }
        let kinds = h.kinds.iter().enumerate().map(|(k, n)| self.kind(&format!("heap.kinds[{k}]"), n)).collect::<Result<Vec<_>, _>>()?;
        Ok(HeapSpec {
            bin,
            count: h.count,
            kinds,
            drop_height_m: self.length("heap.drop_height_m", h.drop_height_m)?,
            layer_spacing_m: self.length("heap.layer_spacing_m", h.layer_spacing_m)?,
            // A heap settles until it rests or this time is up: bounded, or settling could hang.
            settle_max_s: match self.positive("heap.settle_max_s", h.settle_max_s)? {
                v if v > MAX_SETTLE_S => return Err(self.err("heap.settle_max_s", format!("must be at most {MAX_SETTLE_S} s, got {v}"))),
                v => v,
            },
            settle_speed_mps: self.positive("heap.settle_speed_mps", h.settle_speed_mps)?,
        })
    }

    fn spawner(&self, s: &file::SpawnerEntry, conveyors: &[ConveyorSpec]) -> Result<SpawnerSpec, SceneError> {
        let conveyor = conveyors.iter().position(|c| c.name == s.conveyor).ok_or_else(|| self.err("spawner.conveyor", format!("no conveyor named {:?}", s.conveyor)))?;
        if s.kinds.is_empty() {
            return Err(self.err("spawner.kinds", "must list at least one part kind"));
        }
        let kinds = s.kinds.iter().enumerate().map(|(k, n)| self.kind(&format!("spawner.kinds[{k}]"), n)).collect::<Result<Vec<_>, _>>()?;
        let weights = if s.weights.is_empty() { vec![1.0; kinds.len()] } else { s.weights.clone() };
        if weights.len() != kinds.len() {
            return Err(self.err("spawner.weights", format!("has {} entries for {} kinds", weights.len(), kinds.len())));
        }
        if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || weights.iter().sum::<f64>() <= 0.0 {
            return Err(self.err("spawner.weights", "must be finite, >= 0, and not all zero"));
        }
        let [a, b] = s.interval_s;
        if !(a.is_finite() && b.is_finite() && a > 0.0 && a <= b) {
            return Err(self.err("spawner.interval_s", format!("must be [min, max] with 0 < min <= max, got [{a}, {b}]")));
        }
        let c = &conveyors[conveyor];
        let lateral = self.finite("spawner.lateral_m", s.lateral_m)?;
        if lateral < 0.0 || lateral > c.width_m / 2.0 {
            return Err(self.err("spawner.lateral_m", format!("must be in [0, {}] (half the belt width), got {lateral}", c.width_m / 2.0)));
        }
        let start = self.finite("spawner.start_offset_m", s.start_offset_m)?;
        if start < 0.0 || start > c.length_m {
            return Err(self.err("spawner.start_offset_m", format!("must be within the belt length [0, {}], got {start}", c.length_m)));
        }
        if s.max_objects == 0 || s.max_objects > bounds::MAX_SPAWNED {
            return Err(self.err("spawner.max_objects", format!("must be between 1 and {}, got {}", bounds::MAX_SPAWNED, s.max_objects)));
        }
        let first = self.finite("spawner.first_at_s", s.first_at_s)?;
        if first < 0.0 {
            return Err(self.err("spawner.first_at_s", format!("must be >= 0, got {first}")));
        }
        Ok(SpawnerSpec { conveyor, kinds, weights, first_at_s: first, interval_s: [a, b], lateral_m: lateral, start_offset_m: start, max_objects: s.max_objects })
    }

    fn lighting(&self, l: &file::LightingEntry) -> Result<Lighting, SceneError> {
        let ambient = self.finite("lighting.ambient", l.ambient)?;
        if ambient < 0.0 {
            return Err(self.err("lighting.ambient", format!("must be >= 0, got {ambient}")));
        }
        let mut lights = Vec::new();
        for (i, e) in l.lights.iter().enumerate() {
            let f = |s: &str| format!("lighting.lights[{i}].{s}");
            for k in 0..3 {
                self.coordinate(&f(&format!("position[{k}]")), e.position[k])?;
            }
            let intensity = self.finite(&f("intensity"), e.intensity)?;
            if intensity < 0.0 {
                return Err(self.err(f("intensity"), format!("must be >= 0, got {intensity}")));
            }
            let kind = match &e.spot {
                None => LightKind::Point,
                Some(s) => {
                    for k in 0..3 {
                        self.coordinate(&f(&format!("spot.target[{k}]")), s.target[k])?;
                    }
                    if (Vec3::from(s.target) - Vec3::from(e.position)).norm() < 1e-6 {
                        return Err(self.err(f("spot.target"), "must differ from the light's position"));
                    }
                    let cone = self.positive(&f("spot.cone_half_angle_deg"), s.cone_half_angle_deg)?;
                    if cone >= 90.0 {
                        return Err(self.err(f("spot.cone_half_angle_deg"), format!("must be below 90°, got {cone}")));
                    }
                    let pen = self.finite(&f("spot.penumbra_deg"), s.penumbra_deg)?;
                    if pen < 0.0 {
                        return Err(self.err(f("spot.penumbra_deg"), format!("must be >= 0, got {pen}")));
                    }
                    LightKind::Spot { target: s.target, cone_half_angle_deg: cone, penumbra_deg: pen }
                }
            };
            lights.push(Light {
                name: e.name.clone(),
                position: e.position,
                kind,
                intensity,
                dimmer: self.fraction(&f("dimmer"), e.dimmer)?,
                shadows: e.shadows,
            });
        }
        Ok(Lighting { ambient, lights })
    }

    fn sensor(&self, i: usize, s: &file::SensorEntry, robots: &[RobotSpec]) -> Result<SensorConfig, SceneError> {
        let f = |x: &str| format!("sensors[{i}].{x}");
        let mount = if s.mount == "world" {
            Mount::World
        } else {
            let (robot, link) = s.mount.split_once('/').ok_or_else(|| self.err(f("mount"), format!("expected \"world\" or \"<robot>/<link>\", got {:?}", s.mount)))?;
            let r = robots.iter().find(|r| r.name == robot).ok_or_else(|| self.err(f("mount"), format!("no robot named {robot:?}")))?;
            if r.model.link_index(link).is_none() {
                return Err(self.err(f("mount"), format!("robot {robot:?} has no link {link:?}")));
            }
            Mount::Link { robot: robot.to_string(), link: link.to_string() }
        };
        let mount_from_sensor = self.pose(&f("pose"), &s.pose)?;
        let models = [s.stereo.is_some(), s.defocus.is_some(), s.tof.is_some()].iter().filter(|x| **x).count();
        if models != 1 {
            return Err(self.err(f("stereo"), format!("a sensor needs exactly one model table ([sensors.stereo], [sensors.defocus] or [sensors.tof]), found {models}")));
        }
        // Pixels rendered per image: the ToF model rasterises supersample² sub-pixels each.
        let (fld, w, h, sub) = match (&s.stereo, &s.defocus, &s.tof) {
            (Some(st), _, _) => (f("stereo"), st.width, st.height, 1),
            (_, Some(d), _) => (f("defocus"), d.width, d.height, 1),
            (_, _, Some(t)) => (f("tof"), t.width, t.height, u64::from(t.supersample).pow(2)),
            _ => unreachable!("exactly one model was checked above"),
        };
        let pixels = u64::from(w) * u64::from(h) * sub;
        if pixels > bounds::MAX_SENSOR_PIXELS {
            let what = if sub > 1 { format!("{w}x{h} pixels of {sub} sub-samples each") } else { format!("{w}x{h} pixels") };
            return Err(self.err(fld, format!("renders {what}, more than the {} Mpx a sensor may render per image", bounds::MAX_SENSOR_PIXELS >> 20)));
        }
        let model = if let Some(st) = s.stereo {
            let fld = f("stereo");
            self.positive(&format!("{fld}.baseline_m"), st.baseline_m)?;
            self.positive(&format!("{fld}.exposure"), st.exposure)?;
            self.camera_noise(&fld, &st.noise)?;
            st.intrinsics().validate().map_err(|e| self.err(&fld, e.to_string()))?;
            st.calibration().validate().map_err(|e| self.err(&fld, e.to_string()))?;
            SensorModel::Stereo(st)
        } else if let Some(d) = s.defocus {
            let fld = f("defocus");
            let focal = self.positive(&format!("{fld}.focal_length_m"), d.focal_length_m)?;
            self.positive(&format!("{fld}.aperture_m"), d.aperture_m)?;
            self.positive(&format!("{fld}.pixel_pitch_m"), d.pixel_pitch_m)?;
            self.positive(&format!("{fld}.exposure"), d.exposure)?;
            if !(d.focus_near_m > focal * 1.5 && d.focus_near_m < d.focus_far_m && d.focus_far_m.is_finite()) {
                return Err(self.err(format!("{fld}.focus_near_m"), format!("need focal length × 1.5 < focus_near_m < focus_far_m, got f = {focal}, near = {}, far = {}", d.focus_near_m, d.focus_far_m)));
            }
            let p = d.projector;
            self.positive(&format!("{fld}.projector.period_px"), p.period_px)?;
            if !(p.duty > 0.0 && p.duty < 1.0) {
                return Err(self.err(format!("{fld}.projector.duty"), format!("must be in (0, 1), got {}", p.duty)));
            }
            self.finite(&format!("{fld}.projector.irradiance"), p.irradiance)?;
            self.camera_noise(&fld, &d.noise)?;
            d.intrinsics().validate().map_err(|e| self.err(&fld, e.to_string()))?;
            SensorModel::Defocus(d)
        } else if let Some(t) = s.tof {
            let fld = f("tof");
            for (name, v) in [("hfov_deg", t.hfov_deg), ("vfov_deg", t.vfov_deg)] {
                if !(v.is_finite() && v > 1.0 && v < 170.0) {
                    return Err(self.err(format!("{fld}.{name}"), format!("must be a field of view between 1° and 170°, got {v}")));
                }
            }
            if !(1e6..=200e6).contains(&t.modulation_hz) {
                return Err(self.err(format!("{fld}.modulation_hz"), format!("must be between 1 and 200 MHz, got {}", t.modulation_hz)));
            }
            if !(1e-4..=0.1).contains(&t.integration_time_s) {
                return Err(self.err(format!("{fld}.integration_time_s"), format!("must be between 0.1 ms and 100 ms, got {}", t.integration_time_s)));
            }
            let r = t.noise_reference;
            for (name, v) in [("distance_m", r.distance_m), ("albedo", r.albedo), ("integration_time_s", r.integration_time_s), ("sigma_m", r.sigma_m)] {
                self.positive(&format!("{fld}.noise_reference.{name}"), v)?;
            }
            if !(t.saturation_rel.is_finite() && t.saturation_rel > 1.0) {
                return Err(self.err(format!("{fld}.saturation_rel"), format!("must be > 1, got {}", t.saturation_rel)));
            }
            if !(t.multipath.is_finite() && (0.0..=1.0).contains(&t.multipath)) {
                return Err(self.err(format!("{fld}.multipath"), format!("must be in [0, 1], got {}", t.multipath)));
            }
            if !(1..=8).contains(&t.supersample) {
                return Err(self.err(format!("{fld}.supersample"), format!("must be between 1 and 8, got {}", t.supersample)));
            }
            t.intrinsics().validate().map_err(|e| self.err(&fld, e.to_string()))?;
            SensorModel::Tof(t)
        } else {
            unreachable!("exactly one model was checked above")
        };
        Ok(SensorConfig { name: s.name.clone(), mount, mount_from_sensor, model })
    }

    fn camera_noise(&self, fld: &str, n: &ct_types::sensor::CameraNoise) -> Result<(), SceneError> {
        self.positive(&format!("{fld}.noise.full_well_e"), n.full_well_e)?;
        let r = self.finite(&format!("{fld}.noise.read_noise_e"), n.read_noise_e)?;
        if r < 0.0 {
            return Err(self.err(format!("{fld}.noise.read_noise_e"), format!("must be >= 0, got {r}")));
        }
        if !(1..=16).contains(&n.adc_bits) {
            return Err(self.err(format!("{fld}.noise.adc_bits"), format!("must be between 1 and 16, got {}", n.adc_bits)));
        }
        Ok(())
    }
}
