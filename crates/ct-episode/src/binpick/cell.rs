//! Setting up the bin-picking cell before its episodes, as the real cell would be set up:
//! calibrate the DFD range sensor on a flat plate at known distances, calibrate the sensor to
//! the robot (hand–eye: the robot shows the marker disc on its lance at a dozen poses over the
//! empty bin), and train the recognition models on views of every face of every part lying on
//! a dark table. Episodes then use the estimates, never the true poses.

use std::collections::BTreeMap;
use std::sync::Arc;

use ct_control::{Chain, Kr16Ik};
use ct_physics::SimWorld;
use ct_render::Renderer;
use ct_scene::{BinSpec, SuctionSpec, WorldSpec};
use ct_types::sensor::{Mount, SensorConfig, SensorModel};
use ct_types::{CameraIntrinsics, Iso3, PartKind, Point3, UnitQuat, Vec3, stream_rng};
use ct_vision_bin::dfd::depth_from_defocus;
use ct_vision_bin::marker::{DiscMarker, locate_disc};
use ct_vision_bin::pipeline::{BinModels, BinPipelineConfig};
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::episode::BinEpisodeConfig;
use super::scenes::empty_bin_world;
use super::training::{FaceModel, calibrate_dfd, capture, train_models};
use crate::calibration::fit_rigid_robust;
use crate::error::EpisodeError;
use crate::kr16::grasp::top_down_grasp;

/// Robot links the cell needs.
pub const BASE_LINK: &str = "base_link";
/// The tool centre point: the centre of the cup's lip, `+z` out of the cup.
pub const TCP_LINK: &str = "tcp";
/// The hand–eye calibration disc.
pub const MARKER_LINK: &str = "calib_marker";

/// How the bin cell was prepared, for reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BinPreparation {
    /// Plate distances of the DFD calibration, metres.
    pub dfd_plate_distances_m: Vec<f64>,
    /// Hand–eye fit: RMS residual of the marker points, metres.
    pub hand_eye_rms_m: f64,
    /// Largest residual, metres.
    pub hand_eye_max_m: f64,
    /// Marker views kept in the fit.
    pub hand_eye_views: usize,
    /// Error of the estimated camera position against the truth, metres (scored, not used).
    pub hand_eye_position_error_m: f64,
    /// Error of the estimated camera rotation, degrees (scored, not used).
    pub hand_eye_rotation_error_deg: f64,
    /// Faces trained (`kind/face`) and their training views.
    pub faces: BTreeMap<String, usize>,
    /// Database entries.
    pub database_entries: usize,
}

/// A prepared bin-picking cell: what every episode of a batch shares.
#[derive(Clone, Debug)]
pub struct BinCell {
    /// The world (its heap is dropped anew by each episode).
    pub world: Arc<WorldSpec>,
    /// Name of the robot.
    pub robot: String,
    /// The DFD sensor.
    pub sensor: SensorConfig,
    /// Its intrinsics (the near image's; the optics are telecentric).
    pub intrinsics: CameraIntrinsics,
    /// The arm's IK (base to the cup's lip).
    pub ik: Kr16Ik,
    /// Estimated pose of the sensor in the robot base frame.
    pub base_from_camera: Iso3,
    /// World pose of the robot base (the cell layout).
    pub world_from_base: Iso3,
    /// The vision stack's models: DFD calibration, feature database, eigenspaces.
    pub models: BinModels,
    /// The vision stack's settings.
    pub config: BinPipelineConfig,
    /// The cell's knowledge of each trained face (`kind/face`).
    pub faces: BTreeMap<String, FaceModel>,
    /// The vacuum cup.
    pub suction: SuctionSpec,
    /// The bin the heap lies in.
    pub bin: BinSpec,
    /// The out-tray.
    pub tray: BinSpec,
    /// The robot's parking posture (out of the sensor's view).
    pub home: Vec<f64>,
    /// How preparation went.
    pub report: BinPreparation,
    /// What the batch's episodes do.
    pub episode: BinEpisodeConfig,
}

impl BinCell {
    /// Prepares the cell of `world` (calibrations and training), drawing from `seed`.
    pub fn prepare(world: Arc<WorldSpec>, seed: u64) -> Result<Self, EpisodeError> {
        let fail = |m: &str| EpisodeError::World { world: world.name.clone(), message: m.to_string() };
        let robot = world.robots.first().ok_or_else(|| fail("no robot"))?;
        let suction = robot.suction.clone().ok_or_else(|| fail("the robot has no [robots.suction] cup: the bin cell picks by vacuum"))?;
        let sensor = world.sensors.iter().find(|s| matches!(s.model, SensorModel::Defocus(_))).cloned().ok_or_else(|| fail("no depth-from-defocus sensor"))?;
        let SensorModel::Defocus(dfd) = &sensor.model else { return Err(fail("no depth-from-defocus sensor")) };
        if !matches!(sensor.mount, Mount::World) {
            return Err(fail("the DFD sensor must be mounted on the world (eye-to-hand calibration)"));
        }
        let heap = world.heap.as_ref().ok_or_else(|| fail("no [heap]: nothing to pick"))?;
        let bin = world.bins.get(heap.bin).cloned().ok_or_else(|| fail("the heap's bin is missing"))?;
        let tray = world.bins.iter().find(|b| b.name == "out_tray").cloned().ok_or_else(|| fail("no bin named \"out_tray\" to place the picked parts in"))?;
        let intrinsics = dfd.intrinsics();
        let chain = Chain::new(&robot.model, BASE_LINK, TCP_LINK)?;
        let ik = Kr16Ik::new(&chain)?;
        let config = BinPipelineConfig::default();
        let mut renderer = Renderer::new();
        let calibration = calibrate_dfd(&world, &sensor, &config, &mut renderer, seed)?;
        let (fit, views) = calibrate_hand_eye(&world, &robot.name, &chain, &ik, &sensor, &intrinsics, &calibration, &config, &mut renderer, seed)?;
        let world_from_camera_est = robot.world_from_base * fit.a_from_b;
        let kinds = heap.kinds.clone();
        let (recognition, faces) = train_models(&world, &sensor, &intrinsics, &calibration, &config, &kinds, &world_from_camera_est, &mut renderer, seed)?;
        let database_entries = recognition.database.entries().len();
        let models = BinModels::new(intrinsics, calibration, recognition).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        let true_base_from_camera = robot.world_from_base.inverse() * sensor.mount_from_sensor;
        let report = BinPreparation {
            dfd_plate_distances_m: super::training::plate_distances_m(),
            hand_eye_rms_m: fit.rms_m,
            hand_eye_max_m: fit.max_m,
            hand_eye_views: views,
            hand_eye_position_error_m: (fit.a_from_b.translation.vector - true_base_from_camera.translation.vector).norm(),
            hand_eye_rotation_error_deg: fit.a_from_b.rotation.angle_to(&true_base_from_camera.rotation).to_degrees(),
            faces: faces.iter().map(|(k, f)| (k.clone(), f.views)).collect(),
            database_entries,
        };
        Ok(Self {
            robot: robot.name.clone(),
            intrinsics,
            ik,
            base_from_camera: fit.a_from_b,
            world_from_base: robot.world_from_base,
            models,
            config,
            faces,
            suction,
            bin,
            tray,
            home: robot.initial_positions.clone(),
            report,
            episode: BinEpisodeConfig::default(),
            sensor,
            world,
        })
    }

    /// The estimated pose of the sensor in the world (the layout's robot base and the
    /// hand–eye estimate).
    pub fn world_from_camera(&self) -> Iso3 {
        self.world_from_base * self.base_from_camera
    }

    /// The part kinds of the heap.
    pub fn kinds(&self) -> Vec<PartKind> {
        self.world.heap.as_ref().map(|h| h.kinds.clone()).unwrap_or_default()
    }
}

/// Hand–eye calibration over the empty bin: the marker disc shown at `MARKER_VIEWS` poses
/// 6–22 cm above the floor, located in the DFD capture (intensity blob at its DFD depth),
/// against the marker's position from the measured joints.
#[allow(clippy::too_many_arguments)]
fn calibrate_hand_eye(
    world: &WorldSpec,
    robot: &str,
    chain: &Chain,
    ik: &Kr16Ik,
    sensor: &SensorConfig,
    intrinsics: &CameraIntrinsics,
    calibration: &ct_vision_bin::dfd::DfdCalibration,
    config: &BinPipelineConfig,
    renderer: &mut Renderer,
    seed: u64,
) -> Result<(crate::calibration::RigidFit, usize), EpisodeError> {
    const MARKER_VIEWS: usize = 12;
    let spec = Arc::new(empty_bin_world(world));
    let mut w = SimWorld::build(spec.clone(), seed)?;
    let model = w.robot(robot)?.model.clone();
    let marker = model.link_index(MARKER_LINK).ok_or_else(|| EpisodeError::Calibration(format!("robot {robot:?} has no {MARKER_LINK} link")))?;
    let tcp = model.link_index(TCP_LINK).ok_or_else(|| EpisodeError::Calibration(format!("robot {robot:?} has no {TCP_LINK} link")))?;
    let home = spec.robots[0].initial_positions.clone();
    let fk = model.forward_kinematics(&home);
    let tcp_from_marker = fk[tcp].inverse() * fk[marker];
    let bin = spec.bins.first().ok_or_else(|| EpisodeError::Calibration("no bin".into()))?.clone();
    let world_from_base = spec.robots[0].world_from_base;
    let mut rng = stream_rng(seed, "bin-hand-eye");
    let (mut in_base, mut in_camera) = (Vec::new(), Vec::new());
    let [bx, by, _] = bin.inner_size_m;
    for view in 0..MARKER_VIEWS * 3 {
        if in_base.len() >= MARKER_VIEWS {
            break;
        }
        let x = rng.random_range(-0.3 * bx..0.3 * bx);
        let y = rng.random_range(-0.3 * by..0.3 * by);
        let h = rng.random_range(0.07..0.21);
        // The disc points away from the robot (its forearm would hide it otherwise).
        let yaw = rng.random_range(-0.9..0.9);
        let marker_world = bin.world_from_floor * Point3::new(x, y, h);
        let outward = bin.world_from_floor.translation.vector - world_from_base.translation.vector;
        let outward = Vec3::new(outward.x, outward.y, 0.0).normalize();
        let closing = UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw) * outward;
        let orientation = top_down_grasp(&Point3::origin(), &closing).rotation;
        let world_from_tcp = Iso3::from_parts((marker_world.coords - orientation * tcp_from_marker.translation.vector).into(), orientation);
        let target = world_from_base.inverse() * world_from_tcp;
        let start = chain.from_full(&home);
        let Ok(q) = ik.solve_nearest(&target, &start) else { continue };
        let mut full = home.clone();
        chain.into_full(&q, &mut full);
        w.set_robot_positions(robot, &full)?;
        w.command_positions(robot, &full)?;
        w.step_for(0.05);
        let (q_measured, _) = w.joint_state(robot)?;
        let marker_in_base = model.forward_kinematics(&q_measured)[marker].translation.vector;
        let (_, images) = capture(renderer, &w, sensor, seed, 5_000_000 + view as u64)?;
        let depth = depth_from_defocus(&images.near, &images.far, calibration, &config.dfd).map_err(|e| EpisodeError::Calibration(format!("hand-eye view {view}: {e}")))?;
        let intensity = ct_vision_bin::intensity::segmentation_image(&images.near, &images.far, &config.segmentation.intensity).map_err(|e| EpisodeError::Calibration(format!("hand-eye view {view}: {e}")))?;
        let Some(p) = locate_disc(&intensity, &depth, intrinsics, &DiscMarker::default()).map_err(|e| EpisodeError::Calibration(e.to_string()))? else { continue };
        in_base.push(Point3::from(marker_in_base));
        in_camera.push(Point3::new(p[0], p[1], p[2]));
    }
    let n = in_base.len();
    if n < 6 {
        return Err(EpisodeError::Calibration(format!("the marker was found in only {n} of the hand-eye views (need 6)")));
    }
    let (fit, kept) = fit_rigid_robust(&in_base, &in_camera).ok_or_else(|| EpisodeError::Calibration("the marker positions are degenerate".into()))?;
    Ok((fit, kept.len()))
}

impl crate::cell::Cell for BinCell {
    fn kind(&self) -> crate::record::CellKind {
        crate::record::CellKind::BinPicking
    }

    fn world(&self) -> &WorldSpec {
        &self.world
    }

    fn preparation(&self) -> serde_json::Value {
        serde_json::to_value(&self.report).unwrap_or(serde_json::Value::Null)
    }

    fn preparation_summary(&self) -> String {
        let r = &self.report;
        format!(
            "DFD calibrated on {} plate distances; hand-eye from {} marker views: RMS {:.2} mm; {} faces trained ({} database entries)",
            r.dfd_plate_distances_m.len(),
            r.hand_eye_views,
            r.hand_eye_rms_m * 1000.0,
            r.faces.len(),
            r.database_entries
        )
    }

    fn run_episode(&self, index: usize, batch_seed: u64, observer: &mut dyn crate::observer::Observer) -> crate::record::EpisodeRecord {
        super::episode::run_episode(self, &self.episode, index, batch_seed, observer)
    }
}
