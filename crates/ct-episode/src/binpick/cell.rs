//! Setting up the bin-picking cell before its episodes, as the real cell would be set up:
//! calibrate the DFD range sensor on a flat plate at known distances, calibrate the sensor to
//! the robot (hand–eye: the robot shows the marker disc on its lance at a dozen poses over the
//! empty bin), and train the recognition models on views of every face of every part lying on
//! a dark table. Episodes then use the estimates, never the true poses.

use std::collections::BTreeMap;
use std::sync::Arc;

use ct_control::{Chain, Kr16Ik};
use ct_render::Renderer;
use ct_scene::{BinSpec, SuctionSpec, WorldSpec};
use ct_types::sensor::{Mount, SensorConfig, SensorModel};
use ct_types::{CameraIntrinsics, Iso3, PartKind};
use ct_vision_bin::pipeline::{BinModels, BinPipelineConfig};
use serde::{Deserialize, Serialize};

use super::episode::BinEpisodeConfig;
use super::training::{FaceModel, calibrate_dfd, train_models};
use crate::error::EpisodeError;
use crate::pipeline::{BinPick, BinPipeline};

/// Robot links the cell needs.
pub const BASE_LINK: &str = "base_link";
/// The tool centre point: the centre of the cup's lip, `+z` out of the cup.
pub const TCP_LINK: &str = "tcp";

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

/// What preparing the bin-picking cell measured and trained: the seconds-long part of its
/// preparation, kept apart so that it can be stored and a cell assembled from it again
/// ([`crate::measured`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BinMeasured {
    /// Estimated pose of the sensor in the robot base frame (hand–eye calibration).
    pub base_from_camera: Iso3,
    /// The vision stack's models: DFD calibration, feature database, eigenspaces. Read back
    /// through [`Self::validated`], which rebuilds what the database does not store.
    pub models: BinModels,
    /// The cell's knowledge of each trained face (`kind/face`).
    pub faces: BTreeMap<String, FaceModel>,
    /// How preparation went.
    pub report: BinPreparation,
}

impl BinMeasured {
    /// Checks what was read back and rebuilds what serialising leaves out (the database's
    /// normalised entries), as [`BinModels::from_json`] does.
    pub fn validated(self) -> Result<Self, EpisodeError> {
        let models = self.models.validated().map_err(|e| EpisodeError::Vision(e.to_string()))?;
        Ok(Self { models, ..self })
    }
}

/// What the cell takes from its world before measuring anything, checked.
struct Layout {
    sensor: SensorConfig,
    intrinsics: CameraIntrinsics,
    ik: Kr16Ik,
    suction: SuctionSpec,
    bin: BinSpec,
    tray: BinSpec,
    kinds: Vec<PartKind>,
}

impl Layout {
    fn of(world: &WorldSpec) -> Result<Self, EpisodeError> {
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
        Ok(Self { intrinsics, ik, suction, bin, tray, kinds: heap.kinds.clone(), sensor })
    }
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
    /// The pipeline's pick settings.
    pub pick: BinPick,
    /// The pipeline's name, written in every record.
    pub pipeline_name: String,
    /// The conditions episodes are drawn under (nominal unless a batch says otherwise).
    pub conditions: crate::conditions::ConditionSet,
    /// The faults episodes run under (none unless a batch says otherwise).
    pub faults: crate::faults::FaultSet,
}

impl BinCell {
    /// Prepares the cell of `world` (calibrations and training) with the default pipeline,
    /// drawing from `seed`.
    pub fn prepare(world: Arc<WorldSpec>, seed: u64) -> Result<Self, EpisodeError> {
        Self::prepare_with(world, seed, &BinPipeline::default(), "default")
    }

    /// Prepares the cell of `world` with `pipeline` (named `name`), drawing from `seed`:
    /// [`Self::measure`], then [`Self::assemble`].
    pub fn prepare_with(world: Arc<WorldSpec>, seed: u64, pipeline: &BinPipeline, name: &str) -> Result<Self, EpisodeError> {
        let measured = Self::measure(&world, seed, pipeline)?;
        Self::assemble(world, pipeline, name, measured)
    }

    /// What preparing the cell of `world` measures and trains, drawing from `seed`: the DFD
    /// calibration, the hand–eye estimate and the recognition models.
    pub fn measure(world: &Arc<WorldSpec>, seed: u64, pipeline: &BinPipeline) -> Result<BinMeasured, EpisodeError> {
        let layout = Layout::of(world)?;
        let robot = &world.robots[0];
        let config = &pipeline.perception;
        let mut renderer = Renderer::new();
        let calibration = calibrate_dfd(world, &layout.sensor, config, &mut renderer, seed)?;
        let (fit, views) = super::handeye::calibrate(world, &robot.name, &layout.ik, &layout.sensor, &layout.intrinsics, &calibration, config, &mut renderer, seed)?;
        let world_from_camera_est = robot.world_from_base * fit.a_from_b;
        let (recognition, faces) = train_models(world, &layout.sensor, &layout.intrinsics, &calibration, config, &layout.kinds, &world_from_camera_est, &mut renderer, seed)?;
        let database_entries = recognition.database.entries().len();
        let models = BinModels::new(layout.intrinsics, calibration, recognition).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        let true_base_from_camera = robot.world_from_base.inverse() * layout.sensor.mount_from_sensor;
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
        Ok(BinMeasured { base_from_camera: fit.a_from_b, models, faces, report })
    }

    /// The cell of `world` with `pipeline` (named `name`) from what [`Self::measure`] measured
    /// for them: everything else is rebuilt from the world and the pipeline, in microseconds.
    pub fn assemble(world: Arc<WorldSpec>, pipeline: &BinPipeline, name: &str, measured: BinMeasured) -> Result<Self, EpisodeError> {
        let layout = Layout::of(&world)?;
        let robot = &world.robots[0];
        let BinMeasured { base_from_camera, models, faces, report } = measured;
        if models.intrinsics != layout.intrinsics {
            return Err(EpisodeError::Calibration(format!("the models were made for other intrinsics than those of the sensor {:?} of world {:?}", layout.sensor.name, world.name)));
        }
        Ok(Self {
            robot: robot.name.clone(),
            intrinsics: layout.intrinsics,
            ik: layout.ik,
            base_from_camera,
            world_from_base: robot.world_from_base,
            models,
            config: pipeline.perception.clone(),
            faces,
            suction: layout.suction,
            bin: layout.bin,
            tray: layout.tray,
            home: robot.initial_positions.clone(),
            report,
            episode: BinEpisodeConfig::default(),
            pick: pipeline.pick.clone(),
            pipeline_name: name.to_string(),
            conditions: crate::conditions::ConditionSet::default(),
            faults: crate::faults::FaultSet::default(),
            sensor: layout.sensor,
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
            "pipeline {}; DFD calibrated on {} plate distances; hand-eye from {} marker views: RMS {:.2} mm; {} faces trained ({} database entries)",
            self.pipeline_name,
            r.dfd_plate_distances_m.len(),
            r.hand_eye_views,
            r.hand_eye_rms_m * 1000.0,
            r.faces.len(),
            r.database_entries
        )
    }

    fn run_episode(&self, index: usize, batch_seed: u64, observer: &mut dyn crate::observer::Observer) -> crate::record::EpisodeRecord {
        crate::conditions::run_under(self, &self.conditions, index, batch_seed, |cell| super::episode::run_episode(cell, &cell.episode, index, batch_seed, observer))
    }
}

impl crate::conditions::UnderConditions for BinCell {
    fn cell_kind(&self) -> crate::record::CellKind {
        crate::record::CellKind::BinPicking
    }

    fn pipeline_name(&self) -> &str {
        &self.pipeline_name
    }

    fn parts_mut(&mut self) -> (&mut Arc<WorldSpec>, &mut SensorConfig, &mut Iso3) {
        (&mut self.world, &mut self.sensor, &mut self.base_from_camera)
    }

    fn believe_intrinsics(&mut self, error: &crate::conditions::IntrinsicsError) -> Result<(), String> {
        self.intrinsics = error.believed(&self.intrinsics);
        self.models.intrinsics = error.believed(&self.models.intrinsics);
        Ok(())
    }
}
