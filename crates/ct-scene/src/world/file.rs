//! The world file as written: TOML tables that mirror `worlds/README.md` field by field.
//! Every table denies unknown fields, so a misspelt key is an error, not a silent default.

use std::collections::BTreeMap;

use ct_types::sensor::{DefocusConfig, StereoConfig, TofConfig};
use ct_types::PoseSpec;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct WorldFile {
    pub world: WorldSection,
    #[serde(default)]
    pub robots: Vec<RobotEntry>,
    #[serde(default)]
    pub tables: Vec<TableEntry>,
    #[serde(default)]
    pub regions: Vec<RegionEntry>,
    #[serde(default)]
    pub bins: Vec<BinEntry>,
    #[serde(default)]
    pub conveyors: Vec<ConveyorEntry>,
    #[serde(default)]
    pub parts: Vec<PartEntry>,
    pub heap: Option<HeapEntry>,
    pub spawner: Option<SpawnerEntry>,
    #[serde(default)]
    pub lighting: LightingEntry,
    #[serde(default)]
    pub sensors: Vec<SensorEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct WorldSection {
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub seed: u64,
    #[serde(default = "d_physics_hz")]
    pub physics_hz: f64,
    #[serde(default = "d_solver_iterations")]
    pub solver_iterations: usize,
    #[serde(default = "d_length_unit")]
    pub length_unit_m: f64,
    #[serde(default = "d_true")]
    pub friction_in_position_correction: bool,
    #[serde(default = "d_gravity")]
    pub gravity: [f64; 3],
    #[serde(default = "d_true")]
    pub floor: bool,
    #[serde(default = "d_floor_albedo")]
    pub floor_albedo: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotEntry {
    pub name: String,
    pub urdf: String,
    #[serde(default)]
    pub pose: PoseSpec,
    #[serde(default)]
    pub initial_positions_deg: BTreeMap<String, f64>,
    #[serde(default)]
    pub initial_positions_m: BTreeMap<String, f64>,
    #[serde(default)]
    pub servo: ServoEntry,
    pub suction: Option<SuctionEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SuctionEntry {
    pub link: String,
    #[serde(default = "d_cup_radius")]
    pub cup_radius_m: f64,
    #[serde(default = "d_vacuum_kpa")]
    pub vacuum_kpa: f64,
    #[serde(default = "d_seal_distance")]
    pub seal_distance_m: f64,
    #[serde(default = "d_seal_angle")]
    pub seal_angle_deg: f64,
    #[serde(default = "d_rim_points")]
    pub rim_points: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ServoEntry {
    #[serde(default = "d_bandwidth")]
    pub bandwidth_hz: f64,
    #[serde(default = "d_one")]
    pub damping_ratio: f64,
    #[serde(default = "d_integral_time")]
    pub integral_time_s: f64,
    #[serde(default = "d_accel_ratio")]
    pub acceleration_per_velocity: f64,
}

impl Default for ServoEntry {
    fn default() -> Self {
        Self { bandwidth_hz: d_bandwidth(), damping_ratio: d_one(), integral_time_s: d_integral_time(), acceleration_per_velocity: d_accel_ratio() }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TableEntry {
    pub name: String,
    pub pose: PoseSpec,
    pub size_m: [f64; 2],
    #[serde(default = "d_table_thickness")]
    pub thickness_m: f64,
    #[serde(default)]
    pub slope_deg: f64,
    #[serde(default = "d_table_albedo")]
    pub albedo: f64,
    #[serde(default = "d_table_friction")]
    pub friction: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RegionEntry {
    pub name: String,
    pub table: String,
    pub centre_xy_m: [f64; 2],
    pub size_xy_m: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BinEntry {
    pub name: String,
    pub pose: PoseSpec,
    pub inner_size_m: [f64; 3],
    #[serde(default = "d_wall")]
    pub wall_thickness_m: f64,
    #[serde(default = "d_bin_albedo")]
    pub albedo: f64,
    #[serde(default = "d_bin_friction")]
    pub friction: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ConveyorEntry {
    pub name: String,
    pub pose: PoseSpec,
    pub length_m: f64,
    pub width_m: f64,
    pub belt_speed_mps: f64,
    #[serde(default = "d_belt_albedo")]
    pub albedo: f64,
    #[serde(default = "d_frame_albedo")]
    pub frame_albedo: f64,
    #[serde(default = "d_belt_friction")]
    pub friction: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PartEntry {
    pub name: Option<String>,
    pub kind: String,
    pub pose: Option<PoseSpec>,
    pub on: Option<String>,
    pub region: Option<String>,
    pub xy_m: Option<[f64; 2]>,
    #[serde(default)]
    pub yaw_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct HeapEntry {
    pub bin: String,
    pub count: usize,
    pub kinds: Vec<String>,
    #[serde(default = "d_drop_height")]
    pub drop_height_m: f64,
    #[serde(default = "d_layer_spacing")]
    pub layer_spacing_m: f64,
    #[serde(default = "d_settle_max")]
    pub settle_max_s: f64,
    #[serde(default = "d_settle_speed")]
    pub settle_speed_mps: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SpawnerEntry {
    pub conveyor: String,
    pub kinds: Vec<String>,
    #[serde(default)]
    pub weights: Vec<f64>,
    #[serde(default = "d_first_at")]
    pub first_at_s: f64,
    #[serde(default = "d_interval")]
    pub interval_s: [f64; 2],
    #[serde(default = "d_lateral")]
    pub lateral_m: f64,
    #[serde(default = "d_start_offset")]
    pub start_offset_m: f64,
    #[serde(default = "d_max_objects")]
    pub max_objects: usize,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LightingEntry {
    #[serde(default)]
    pub ambient: f64,
    #[serde(default)]
    pub lights: Vec<LightEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LightEntry {
    pub name: String,
    pub position: [f64; 3],
    pub intensity: f64,
    #[serde(default = "d_one")]
    pub dimmer: f64,
    #[serde(default = "d_true")]
    pub shadows: bool,
    pub spot: Option<SpotEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SpotEntry {
    pub target: [f64; 3],
    pub cone_half_angle_deg: f64,
    #[serde(default = "d_penumbra")]
    pub penumbra_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SensorEntry {
    pub name: String,
    #[serde(default = "d_world")]
    pub mount: String,
    pub pose: PoseSpec,
    pub stereo: Option<StereoConfig>,
    pub defocus: Option<DefocusConfig>,
    pub tof: Option<TofConfig>,
}

fn d_true() -> bool {
    true
}
fn d_one() -> f64 {
    1.0
}
fn d_world() -> String {
    "world".to_string()
}
fn d_physics_hz() -> f64 {
    240.0
}
fn d_solver_iterations() -> usize {
    4
}
fn d_length_unit() -> f64 {
    0.1
}
fn d_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}
fn d_floor_albedo() -> f64 {
    0.25
}
fn d_bandwidth() -> f64 {
    8.0
}
fn d_integral_time() -> f64 {
    0.15
}
fn d_accel_ratio() -> f64 {
    3.0
}
fn d_table_thickness() -> f64 {
    0.04
}
fn d_table_albedo() -> f64 {
    0.12
}
fn d_table_friction() -> f64 {
    0.6
}
fn d_wall() -> f64 {
    0.05
}
fn d_bin_albedo() -> f64 {
    0.35
}
fn d_bin_friction() -> f64 {
    0.5
}
fn d_belt_albedo() -> f64 {
    0.15
}
fn d_frame_albedo() -> f64 {
    0.45
}
fn d_belt_friction() -> f64 {
    0.9
}
fn d_drop_height() -> f64 {
    0.30
}
fn d_layer_spacing() -> f64 {
    0.08
}
fn d_settle_max() -> f64 {
    3.0
}
fn d_settle_speed() -> f64 {
    0.01
}
fn d_first_at() -> f64 {
    0.5
}
fn d_interval() -> [f64; 2] {
    [3.0, 5.0]
}
fn d_lateral() -> f64 {
    0.05
}
fn d_start_offset() -> f64 {
    0.1
}
fn d_max_objects() -> usize {
    6
}
fn d_penumbra() -> f64 {
    10.0
}
fn d_cup_radius() -> f64 {
    0.010
}
fn d_vacuum_kpa() -> f64 {
    60.0
}
fn d_seal_distance() -> f64 {
    0.004
}
fn d_seal_angle() -> f64 {
    15.0
}
fn d_rim_points() -> usize {
    12
}
