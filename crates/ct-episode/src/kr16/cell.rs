//! Setting up the KR16 cell before its episodes, as the real cell would be set up: calibrate
//! the light for shape from shading (a white sphere on the table), calibrate the camera to the
//! robot (hand–eye: the robot shows its marker ball to the camera at several poses), and
//! train the Fuzzy ARTMAP on three views of each workpiece at random places.
//!
//! Episodes then use the estimated camera pose and the trained network, never the true ones.

use std::sync::Arc;

use ct_control::{Chain, Kr16Ik};
use ct_physics::SimWorld;
use ct_render::{Renderer, SensorOutput, StereoImages};
use ct_scene::WorldSpec;
use ct_types::sensor::{SensorConfig, SensorModel};
use ct_types::{Iso3, PartKind, Point3, Section, Top, UnitQuat, Vec3, stream_rng};
use ct_vision::artmap::FuzzyArtmapConfig;
use ct_vision::depth::DepthBinning;
use ct_vision::descriptor::{FeatureSet, Kr16Descriptor, PairConfig, describe_pair};
use ct_vision::factored::FactoredClassifier;
use ct_vision::voting::VotingArtmap;
use ct_vision::sfs::LightCalibration;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::episode::Kr16EpisodeConfig;
use crate::calibration::{BoundedFit, CalibrationBounds, fit_bounded};
use crate::error::EpisodeError;
use crate::pipeline::{Kr16Classifier, Kr16Pipeline, Kr16Recognition};
use crate::placement::{PartSet, place};

/// Robot links the episode needs.
pub const BASE_LINK: &str = "base_link";
/// The tool centre point between the gripper pads.
pub const TCP_LINK: &str = "tcp";
/// The calibration marker ball.
pub const MARKER_LINK: &str = "calib_marker";
/// The gripper's driven finger joint.
pub const FINGER_JOINT: &str = "gripper_finger_left";

/// How the cell was prepared, for reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PreparationReport {
    /// Hand–eye fit: RMS and largest residual of the marker points, metres.
    pub hand_eye_rms_m: f64,
    /// Residual of each marker view kept in the fit, metres.
    pub hand_eye_residuals_m: Vec<f64>,
    /// Largest marker residual, metres.
    pub hand_eye_max_m: f64,
    /// Marker views kept in the fit.
    pub hand_eye_views: usize,
    /// Poses tried until the fit met the calibration bounds (unreachable ones and those whose
    /// marker was not found included).
    #[serde(default)]
    pub hand_eye_poses: usize,
    /// Views the marker was found in (those not kept were dropped as mislocated).
    #[serde(default)]
    pub hand_eye_views_found: usize,
    /// Smallest principal standard deviation of the kept marker points, metres.
    #[serde(default)]
    pub hand_eye_spread_m: f64,
    /// Jackknife standard error of the fit at the table's centre, metres: what the cell can
    /// know of its calibration's error without the truth (optimistic: the views stop at the
    /// first fit within bounds, and the leave-one-out fits do not repeat the dropping).
    #[serde(default)]
    pub hand_eye_table_error_m: f64,
    /// Error of the estimate at the table's centre against the truth, metres (scored, not
    /// used): where a point of the table the camera sees lands in the base frame.
    #[serde(default)]
    pub hand_eye_table_true_error_m: f64,
    /// Error of the estimated camera position against the truth, metres (scored, not used).
    pub hand_eye_position_error_m: f64,
    /// Error of the estimated camera rotation against the truth, degrees (scored, not used).
    pub hand_eye_rotation_error_deg: f64,
    /// Light direction found from the calibration sphere, camera frame.
    pub light_direction_in_camera: [f64; 3],
    /// Training samples (views) used.
    pub training_samples: usize,
    /// Fuzzy ARTMAP categories after training: of the section and of the top network (the
    /// first voter of each).
    pub categories: Vec<usize>,
}

/// A prepared KR16 cell: what every episode of a batch shares.
#[derive(Clone, Debug)]
pub struct Kr16Cell {
    /// The world (its parts are replaced by each episode's placement).
    pub world: Arc<WorldSpec>,
    /// Name of the robot.
    pub robot: String,
    /// The stereo sensor.
    pub sensor: SensorConfig,
    /// The robot's chain from base to TCP, and its closed-form IK.
    pub ik: Kr16Ik,
    /// Estimated pose of the (left) camera in the robot base frame.
    pub base_from_camera: Iso3,
    /// World pose of the robot base (from the cell layout).
    pub world_from_base: Iso3,
    /// Light calibration for shape from shading.
    pub light: LightCalibration,
    /// The trained classifier: the pipeline's choice ([`Kr16Model`]).
    pub classifier: Kr16Model,
    /// Class index → part kind.
    pub classes: Vec<PartKind>,
    /// Recognition settings.
    pub pair_config: PairConfig,
    /// The robot's start posture.
    pub home: Vec<f64>,
    /// How preparation went.
    pub report: PreparationReport,
    /// What the batch's episodes do (parts laid out, part asked for).
    pub episode: Kr16EpisodeConfig,
    /// The pipeline's settings.
    pub pipeline: Kr16Pipeline,
    /// The pipeline's name, written in every record.
    pub pipeline_name: String,
    /// The conditions episodes are drawn under (nominal unless a batch says otherwise).
    pub conditions: crate::conditions::ConditionSet,
    /// The error of the intrinsics perception is given in this episode (none as installed).
    pub intrinsics_error: crate::conditions::IntrinsicsError,
    /// The faults episodes run under (none unless a batch says otherwise).
    pub faults: crate::faults::FaultSet,
    /// Brightness and noise of the installed left image (the light calibration's view): what
    /// every episode's frame is checked against.
    pub frame_reference: crate::faults::GrayStats,
    /// The table top as installed, in the robot base frame (the support check's plane).
    pub table_top_in_base: Iso3,
}

/// The classifier a KR16 pipeline trains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Kr16Model {
    /// Ours: the section from the BOF, the top from the depth histogram.
    Factored(FactoredClassifier),
    /// The paper's: one voting Fuzzy ARTMAP on a feature vector.
    Single {
        /// The voting networks.
        net: VotingArtmap,
        /// The features of its input vector.
        features: FeatureSet,
    },
}

impl Kr16Model {
    /// The class of `d` and its confidence, or `None` when no class matches.
    pub fn predict(&self, d: &Kr16Descriptor) -> Result<Option<(usize, f32)>, ct_vision::VisionError> {
        match self {
            Kr16Model::Factored(f) => f.predict(d),
            Kr16Model::Single { net, features } => Ok(net.predict(&d.vector(*features))?.map(|v| (v.class, v.confidence))),
        }
    }

    /// Categories of the first voter of each network.
    pub fn categories(&self) -> Vec<usize> {
        match self {
            Kr16Model::Factored(f) => f.categories(),
            Kr16Model::Single { net, .. } => net.categories(),
        }
    }
}

/// What preparing the KR16 cell measured and trained: the seconds-long part of its
/// preparation, kept apart so that it can be stored and a cell assembled from it again
/// ([`crate::measured`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Kr16Measured {
    /// Estimated pose of the (left) camera in the robot base frame (hand–eye calibration).
    pub base_from_camera: Iso3,
    /// Light calibration for shape from shading.
    pub light: LightCalibration,
    /// Brightness and noise of the installed left image.
    pub frame_reference: crate::faults::GrayStats,
    /// The trained classifier.
    pub classifier: Kr16Model,
    /// How preparation went.
    pub report: PreparationReport,
}

/// What the cell takes from its world before measuring anything, checked.
struct Layout {
    sensor: SensorConfig,
    chain: Chain,
    ik: Kr16Ik,
}

impl Layout {
    fn of(world: &WorldSpec) -> Result<Self, EpisodeError> {
        let fail = |m: &str| EpisodeError::World { world: world.name.clone(), message: m.to_string() };
        let robot = world.robots.first().ok_or_else(|| fail("no robot"))?;
        let sensor = world.sensors.iter().find(|s| matches!(s.model, SensorModel::Stereo(_))).cloned().ok_or_else(|| fail("no stereo sensor"))?;
        if world.tables.is_empty() {
            return Err(fail("no table"));
        }
        let chain = Chain::new(&robot.model, BASE_LINK, TCP_LINK)?;
        let ik = Kr16Ik::new(&chain)?;
        Ok(Self { sensor, chain, ik })
    }
}

/// The world with no parts: what calibration and training start from.
pub(crate) fn empty_world(world: &WorldSpec) -> WorldSpec {
    let mut w = world.clone();
    w.parts.clear();
    w.heap = None;
    w.spawner = None;
    w
}

/// The stereo pair of `sensor` rendered from `world` now.
pub(crate) fn render_pair(renderer: &mut Renderer, world: &SimWorld, sensor: &SensorConfig, seed: u64, frame: u64) -> Result<(ct_render::SensorFrame, StereoImages), EpisodeError> {
    let snapshot = world.snapshot();
    let f = renderer.render_sensor(&snapshot, sensor, seed, frame).map_err(|e| EpisodeError::Render(e.to_string()))?;
    match &f.output {
        SensorOutput::Stereo(pair) => {
            let pair = pair.clone();
            Ok((f, pair))
        }
        other => Err(EpisodeError::Render(format!("sensor {:?} is a {} sensor, not stereo", sensor.name, other.kind_name()))),
    }
}

impl Kr16Cell {
    /// Prepares the cell of `world` (calibrations and training) with the default pipeline,
    /// drawing from `seed`.
    pub fn prepare(world: Arc<WorldSpec>, seed: u64) -> Result<Self, EpisodeError> {
        Self::prepare_with(world, seed, &Kr16Pipeline::default(), "default")
    }

    /// Prepares the cell of `world` with `pipeline` (named `name`), drawing from `seed`:
    /// [`Self::measure`], then [`Self::assemble`].
    pub fn prepare_with(world: Arc<WorldSpec>, seed: u64, pipeline: &Kr16Pipeline, name: &str) -> Result<Self, EpisodeError> {
        let measured = Self::measure(&world, seed, pipeline)?;
        Self::assemble(world, pipeline, name, measured)
    }

    /// What preparing the cell of `world` measures and trains, drawing from `seed`: the
    /// light, the installed frame's statistics, the hand–eye estimate and the classifier.
    pub fn measure(world: &Arc<WorldSpec>, seed: u64, pipeline: &Kr16Pipeline) -> Result<Kr16Measured, EpisodeError> {
        let layout = Layout::of(world)?;
        let fail = |m: &str| EpisodeError::World { world: world.name.clone(), message: m.to_string() };
        let robot = &world.robots[0];
        let empty = Arc::new(empty_world(world));
        let mut renderer = Renderer::new();
        let light = calibrate_light(&empty, &layout.sensor, &mut renderer, seed)?;
        let frame_reference = crate::faults::GrayStats::of(&sphere_pair(&empty, &layout.sensor, &mut renderer, seed)?.left);
        let hand_eye = calibrate_hand_eye(&empty, &robot.name, &layout.chain, &layout.ik, &layout.sensor, &mut renderer, &pipeline.calibration, seed)?;
        let fit = &hand_eye.fit.fit;
        let classes: Vec<PartKind> = PartKind::WORKPIECES.to_vec();
        let pair_config = pair_config(&layout.sensor, &pipeline.recognition);
        let (classifier, samples) = train(&empty, &layout.sensor, &mut renderer, &light, &pair_config, &pipeline.recognition, &classes, seed)?;
        // Scored only: how far the estimate is from the truth.
        let world_from_camera = match &layout.sensor.mount {
            ct_types::sensor::Mount::World => layout.sensor.mount_from_sensor,
            _ => return Err(fail("the stereo camera must be mounted on the world for eye-to-hand calibration")),
        };
        let true_base_from_camera = robot.world_from_base.inverse() * world_from_camera;
        let report = PreparationReport {
            hand_eye_rms_m: fit.rms_m,
            hand_eye_residuals_m: fit.residuals_m.clone(),
            hand_eye_max_m: fit.max_m,
            hand_eye_views: hand_eye.fit.kept.len(),
            hand_eye_poses: hand_eye.poses,
            hand_eye_views_found: hand_eye.found,
            hand_eye_spread_m: hand_eye.fit.spread_m,
            hand_eye_table_error_m: hand_eye.fit.probe_error_m,
            hand_eye_table_true_error_m: (fit.a_from_b * (true_base_from_camera.inverse() * hand_eye.probe) - hand_eye.probe).norm(),
            hand_eye_position_error_m: (fit.a_from_b.translation.vector - true_base_from_camera.translation.vector).norm(),
            hand_eye_rotation_error_deg: fit.a_from_b.rotation.angle_to(&true_base_from_camera.rotation).to_degrees(),
            light_direction_in_camera: light.direction_in_camera,
            training_samples: samples,
            categories: classifier.categories(),
        };
        Ok(Kr16Measured { base_from_camera: fit.a_from_b, light, frame_reference, classifier, report })
    }

    /// The cell of `world` with `pipeline` (named `name`) from what [`Self::measure`] measured
    /// for them: everything else is rebuilt from the world and the pipeline, in microseconds.
    pub fn assemble(world: Arc<WorldSpec>, pipeline: &Kr16Pipeline, name: &str, measured: Kr16Measured) -> Result<Self, EpisodeError> {
        let layout = Layout::of(&world)?;
        let robot = &world.robots[0];
        let Kr16Measured { base_from_camera, light, frame_reference, classifier, report } = measured;
        Ok(Self {
            robot: robot.name.clone(),
            ik: layout.ik,
            base_from_camera,
            world_from_base: robot.world_from_base,
            light,
            classifier,
            classes: PartKind::WORKPIECES.to_vec(),
            pair_config: pair_config(&layout.sensor, &pipeline.recognition),
            home: robot.initial_positions.clone(),
            report,
            sensor: layout.sensor,
            table_top_in_base: robot.world_from_base.inverse() * world.tables[0].world_from_top,
            world,
            episode: Kr16EpisodeConfig::default(),
            pipeline: pipeline.clone(),
            pipeline_name: name.to_string(),
            conditions: crate::conditions::ConditionSet::default(),
            intrinsics_error: crate::conditions::IntrinsicsError::default(),
            faults: crate::faults::FaultSet::default(),
            frame_reference,
        })
    }

    /// The class index of `kind`.
    pub fn class_of(&self, kind: PartKind) -> Option<usize> {
        self.classes.iter().position(|k| *k == kind)
    }
}

impl crate::cell::Cell for Kr16Cell {
    fn kind(&self) -> crate::record::CellKind {
        crate::record::CellKind::Kr16Stereo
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
            "pipeline {}; hand-eye from {} of {} marker views ({} poses): RMS {:.2} mm, largest {:.2} mm, spread {:.0} mm, error at the table centre ±{:.2} mm (jackknife); classifier ({}): {:?} categories from {} views",
            self.pipeline_name,
            r.hand_eye_views,
            r.hand_eye_views_found,
            r.hand_eye_poses,
            r.hand_eye_rms_m * 1000.0,
            r.hand_eye_max_m * 1000.0,
            r.hand_eye_spread_m * 1000.0,
            r.hand_eye_table_error_m * 1000.0,
            match &self.classifier {
                Kr16Model::Factored(_) => "section by BOF, top by depth".to_string(),
                Kr16Model::Single { .. } => format!("one network on {}", self.pipeline.recognition.features),
            },
            r.categories,
            r.training_samples
        )
    }

    fn run_episode(&self, index: usize, batch_seed: u64, observer: &mut dyn crate::observer::Observer) -> crate::record::EpisodeRecord {
        crate::conditions::run_under(self, &self.conditions, index, batch_seed, |cell| super::episode::run_episode(cell, &cell.episode, index, batch_seed, observer))
    }
}

/// What the cell's depth histograms bin: the height above the plane around the part, up to
/// 4 cm (the workpieces are 3.5 cm tall), the same for a part on a level or a sloped table
/// and at any camera distance. The recognition experiment's default too.
pub const DEPTH_BINNING: DepthBinning = DepthBinning::HeightAboveLocalPlane { max_height_m: 0.04 };

/// Recognition settings for this camera: block matching over the depth range of the table,
/// segmentation joined by what rises above the table ([`ct_vision::support`]), and depth
/// histograms binned by [`DEPTH_BINNING`] (as the recognition experiment).
pub fn pair_config(sensor: &SensorConfig, recognition: &Kr16Recognition) -> PairConfig {
    let mut config = PairConfig { support: recognition.support.then(ct_vision::support::SupportConfig::default), ..PairConfig::default() };
    config.segment.min_area_px = recognition.min_area_px;
    config.descriptor.depth.binning = DEPTH_BINNING;
    if let SensorModel::Stereo(s) = &sensor.model {
        config.stereo = ct_vision::stereo::StereoMatchConfig::for_depth_range(&s.calibration(), recognition.near_m, recognition.far_m);
    }
    config
}

/// The light direction from an image of the calibration sphere at the table centre.
pub(crate) fn calibrate_light(empty: &Arc<WorldSpec>, sensor: &SensorConfig, renderer: &mut Renderer, seed: u64) -> Result<LightCalibration, EpisodeError> {
    let pair = sphere_pair(empty, sensor, renderer, seed)?;
    ct_vision::light::estimate_from_sphere(&pair.left, &ct_vision::segment::SegmentConfig::default()).map_err(|e| EpisodeError::Calibration(format!("light from the calibration sphere: {e}")))
}

/// The stereo pair of the calibration sphere at the table centre.
pub(crate) fn sphere_pair(empty: &Arc<WorldSpec>, sensor: &SensorConfig, renderer: &mut Renderer, seed: u64) -> Result<StereoImages, EpisodeError> {
    let mut world = SimWorld::build(empty.clone(), seed)?;
    let table = &empty.tables[0];
    world.add_part(PartKind::CalibrationSphere, &(table.world_from_top * Iso3::translation(0.0, 0.0, 0.0005)), "calibration_sphere")?;
    world.step_for(0.2);
    let (_, pair) = render_pair(renderer, &world, sensor, seed, 1_000_000)?;
    Ok(pair)
}

/// A hand–eye calibration that met its bounds, and what it took.
pub(crate) struct HandEye {
    /// The fit of the views kept.
    pub fit: BoundedFit,
    /// Poses tried (those the arm could not reach and those whose marker was not found too).
    pub poses: usize,
    /// Views the marker was found in.
    pub found: usize,
    /// The working point whose error the fit estimates (the table's centre), base frame.
    pub probe: Point3,
}

/// Hand–eye calibration: the marker shown at poses over the table until the fit of the views
/// kept meets `bounds` (a view first fitted once `bounds.min_views` are found, then after each
/// new one); an error naming the bound missed when `bounds.max_poses` poses do not reach it.
#[allow(clippy::too_many_arguments)]
fn calibrate_hand_eye(empty: &Arc<WorldSpec>, robot: &str, chain: &Chain, ik: &Kr16Ik, sensor: &SensorConfig, renderer: &mut Renderer, bounds: &CalibrationBounds, seed: u64) -> Result<HandEye, EpisodeError> {
    let mut world = SimWorld::build(empty.clone(), seed)?;
    let model = world.robot(robot)?.model.clone();
    let marker = model.link_index(MARKER_LINK).ok_or_else(|| EpisodeError::Calibration(format!("robot {robot:?} has no {MARKER_LINK} link")))?;
    let calibration = match &sensor.model {
        SensorModel::Stereo(s) => s.calibration(),
        _ => return Err(EpisodeError::Calibration("not a stereo sensor".into())),
    };
    let table = empty.tables[0].clone();
    let world_from_base = empty.robots[0].world_from_base;
    // The working point whose error the fit estimates: the table's centre.
    let probe = Point3::from((world_from_base.inverse() * table.world_from_top).translation.vector);
    let mut rng = stream_rng(seed, "hand-eye");
    let (mut in_base, mut in_camera) = (Vec::new(), Vec::new());
    let home = empty.robots[0].initial_positions.clone();
    let mut last: Option<BoundedFit> = None;
    for view in 0..bounds.max_poses {
        // Nominal targets over the table, 4–20 cm above it, tool down, off the camera's
        // nadir, with the marker's bracket pointing back toward the nadir so that the wrist
        // does not hide it.
        let x = rng.random_range(-0.2..0.2);
        let side = if view % 2 == 0 { 1.0 } else { -1.0 };
        let y = side * rng.random_range(0.12..0.3);
        let h = rng.random_range(0.04..0.20);
        let yaw = rng.random_range(-0.4..0.4);
        let target_world = table.world_from_top * Iso3::translation(x, y, h);
        let closing = UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw) * (Vec3::y() * -side);
        let target = world_from_base.inverse() * crate::kr16::grasp::top_down_grasp(&Point3::from(target_world.translation.vector), &closing);
        let start = chain.from_full(&home);
        let Ok(q) = ik.solve_nearest(&target, &start) else { continue };
        let mut full = home.clone();
        chain.into_full(&q, &mut full);
        world.set_robot_positions(robot, &full)?;
        world.command_positions(robot, &full)?;
        world.step_for(0.05);
        let (q_measured, _) = world.joint_state(robot)?;
        let marker_in_base = model.forward_kinematics(&q_measured)[marker].translation.vector;
        let (_, pair) = render_pair(renderer, &world, sensor, seed, 1_000_100 + view as u64)?;
        let Some(point) = ct_vision::marker::locate_ball(&pair.left, &pair.right, &calibration, &ct_vision::marker::BallConfig::default()) else { continue };
        in_base.push(Point3::from(marker_in_base));
        in_camera.push(Point3::from(point));
        if in_base.len() < bounds.min_views {
            continue;
        }
        last = fit_bounded(&in_base, &in_camera, bounds, &probe);
        if let Some(fit) = last.take_if(|f| f.shortfall(bounds).is_none()) {
            return Ok(HandEye { fit, poses: view + 1, found: in_base.len(), probe });
        }
    }
    let found = in_base.len();
    let why = match &last {
        Some(fit) => fit.shortfall(bounds).unwrap_or_default(),
        None if found < bounds.min_views => format!("the marker was found in {found} views, need {}", bounds.min_views),
        None => "the marker positions are degenerate".to_string(),
    };
    Err(EpisodeError::CalibrationBounds(format!("hand-eye: {} poses did not reach the calibration bounds (marker found in {found}): {why}", bounds.max_poses)))
}

/// Trains the classifier on three views of each workpiece, alone, at random places.
#[allow(clippy::too_many_arguments)]
fn train(
    empty: &Arc<WorldSpec>,
    sensor: &SensorConfig,
    renderer: &mut Renderer,
    light: &LightCalibration,
    config: &PairConfig,
    recognition: &Kr16Recognition,
    classes: &[PartKind],
    seed: u64,
) -> Result<(Kr16Model, usize), EpisodeError> {
    let views = training_views(empty, sensor, renderer, light, config, classes, seed)?;
    if views.len() < classes.len() {
        return Err(EpisodeError::Vision(format!("only {} training views gave a descriptor", views.len())));
    }
    let samples: Vec<(&Kr16Descriptor, usize)> = views.iter().map(|v| (&v.descriptor, v.class)).collect();
    let classifier = match recognition.classifier {
        Kr16Classifier::Factored => Kr16Model::Factored(train_factored(recognition.artmap, recognition.voters, classes, &samples, seed)?),
        Kr16Classifier::Single => {
            let features = recognition.feature_set().map_err(EpisodeError::Options)?;
            let vectors: Vec<(Vec<f32>, usize)> = samples.iter().map(|(d, c)| (d.vector(features), *c)).collect();
            let len = vectors.first().map(|v| v.0.len()).unwrap_or(0);
            let net = VotingArtmap::train(recognition.artmap, len, &vectors, recognition.voters, seed).map_err(|e| EpisodeError::Vision(e.to_string()))?;
            Kr16Model::Single { net, features }
        }
    };
    Ok((classifier, samples.len()))
}


/// A factored classifier of `classes` (KR16 workpieces): the section from the BOF, the top
/// from the depth histogram, with each workpiece's section and top from the part catalog.
pub(crate) fn train_factored(
    config: FuzzyArtmapConfig,
    voters: usize,
    classes: &[PartKind],
    samples: &[(&Kr16Descriptor, usize)],
    seed: u64,
) -> Result<FactoredClassifier, EpisodeError> {
    let attrs: Vec<(Section, Top)> =
        classes.iter().map(|k| k.section_and_top().ok_or_else(|| EpisodeError::Vision(format!("{} has no section and top", k.name())))).collect::<Result<_, _>>()?;
    FactoredClassifier::train(config, &[FeatureSet::BOF, FeatureSet::DEPTH], &attribute_values(&attrs), samples, voters, seed).map_err(|e| EpisodeError::Vision(e.to_string()))
}

/// Each class's (section, top) as indices into the sorted distinct sections and tops.
pub fn attribute_values(attrs: &[(Section, Top)]) -> Vec<Vec<usize>> {
    let mut sections: Vec<Section> = attrs.iter().map(|a| a.0).collect();
    sections.sort();
    sections.dedup();
    let mut tops: Vec<Top> = attrs.iter().map(|a| a.1).collect();
    tops.sort();
    tops.dedup();
    attrs.iter().map(|(s, t)| vec![sections.binary_search(s).unwrap_or(0), tops.binary_search(t).unwrap_or(0)]).collect()
}

/// Training views per workpiece.
pub(crate) const VIEWS_PER_PART: usize = 3;

/// One training view: the descriptor of its largest object.
pub(crate) struct TrainingView {
    /// Class index.
    pub class: usize,
    /// The descriptor of the view's largest object.
    pub descriptor: ct_vision::descriptor::Kr16Descriptor,
}

/// The training views: [`VIEWS_PER_PART`] of each workpiece, alone, at random places; views
/// whose largest object has no descriptor are left out.
pub(crate) fn training_views(
    empty: &Arc<WorldSpec>,
    sensor: &SensorConfig,
    renderer: &mut Renderer,
    light: &LightCalibration,
    config: &PairConfig,
    classes: &[PartKind],
    seed: u64,
) -> Result<Vec<TrainingView>, EpisodeError> {
    let mut views = Vec::new();
    for (class, pair) in training_pairs(empty, sensor, renderer, classes, seed)? {
        let (_, observations) = describe_pair(&pair.left, &pair.right, &pair.calibration, light, config).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        // The training view holds one part: take the largest object.
        let Some(obs) = observations.iter().max_by_key(|o| o.blob.area_px) else { continue };
        if let Ok(d) = &obs.descriptor {
            views.push(TrainingView { class, descriptor: d.clone() });
        }
    }
    Ok(views)
}

/// The rendered training pairs (class index, pair): [`VIEWS_PER_PART`] of each workpiece,
/// alone, at random places.
pub(crate) fn training_pairs(empty: &Arc<WorldSpec>, sensor: &SensorConfig, renderer: &mut Renderer, classes: &[PartKind], seed: u64) -> Result<Vec<(usize, StereoImages)>, EpisodeError> {
    let mut pairs = Vec::new();
    for (class, kind) in classes.iter().enumerate() {
        for view in 0..VIEWS_PER_PART {
            let view_seed = crate::batch::episode_seed(seed ^ 0x7472_6169_6e00, class * VIEWS_PER_PART + view);
            let mut world = SimWorld::build(empty.clone(), view_seed)?;
            // One part at a random place: the first placement of a square-pair layout.
            let spot = place(empty, PartSet::SquarePair, view_seed).map_err(|m| EpisodeError::World { world: empty.name.clone(), message: m })?;
            world.add_part(*kind, &spot[0].world_from_part, &format!("train_{}", kind.name()))?;
            world.step_for(0.2);
            let (_, pair) = render_pair(renderer, &world, sensor, view_seed, 2_000_000 + (class * VIEWS_PER_PART + view) as u64)?;
            pairs.push((class, pair));
        }
    }
    Ok(pairs)
}

impl crate::conditions::UnderConditions for Kr16Cell {
    fn cell_kind(&self) -> crate::record::CellKind {
        crate::record::CellKind::Kr16Stereo
    }

    fn pipeline_name(&self) -> &str {
        &self.pipeline_name
    }

    fn parts_mut(&mut self) -> (&mut Arc<WorldSpec>, &mut SensorConfig, &mut Iso3) {
        (&mut self.world, &mut self.sensor, &mut self.base_from_camera)
    }

    fn believe_intrinsics(&mut self, error: &crate::conditions::IntrinsicsError) -> Result<(), String> {
        self.intrinsics_error = *error;
        Ok(())
    }
}
