//! Setting up the Meka conveyor cell before its episodes, as the real cell would be set up:
//! calibrate the SR4000 to the robot (the arm shows the white sphere on the back of its palm to
//! the camera at a dozen poses), and train the fusion stage's MLP on labelled frames of objects
//! on the belt with the hand among them (labels from the scene the frames were made of, as an
//! engineer labels exported frames; never inside an episode).

use std::sync::Arc;

use ct_control::ArmModel;
use ct_physics::SimWorld;
use ct_render::{Renderer, SensorOutput};
use ct_scene::{ConveyorSpec, RobotModel, WorldSpec};
use ct_types::sensor::{SensorConfig, SensorModel};
use ct_types::{BodyClass, Iso3, PartKind, Point3, UnitQuat, Vec3, na, stream_rng};
use ct_vision_tof::classifier::TargetClassifier;
use ct_vision_tof::mlp::TrainConfig;
use ct_vision_tof::training::{InstanceLabel, LabelledFrame, RegionLabel, TrainingLabels, train_classifier};
use ct_vision_tof::marker::locate_marker;
use ct_vision_tof::{TofCalibration, TofFrame, TofPipeline};

use crate::pipeline::MekaPipeline;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::episode::MekaEpisodeConfig;
use super::self_body::SelfBody;
use crate::calibration::fit_rigid_robust;
use crate::error::EpisodeError;

/// The ToF camera's calibration sphere on the palm.
pub const MARKER_LINK: &str = "calib_marker";
/// Its radius, metres.
pub const MARKER_RADIUS_M: f64 = 0.03;
/// The link the arm's subtree starts at (for clearance queries).
pub const ARM_ROOT_LINK: &str = "shoulderupper_RIGHT";
/// The hand's tool point.
pub const TCP_LINK: &str = "hand_tcp";

/// How the Meka cell was prepared, for reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MekaPreparation {
    /// ToF-to-robot fit: RMS residual of the sphere centres, metres.
    pub calibration_rms_m: f64,
    /// Largest residual, metres.
    pub calibration_max_m: f64,
    /// Views kept in the fit.
    pub calibration_views: usize,
    /// Error of the estimated camera position against the truth, metres (scored, not used).
    pub calibration_position_error_m: f64,
    /// Error of the estimated camera rotation, degrees (scored, not used).
    pub calibration_rotation_error_deg: f64,
    /// Labelled training frames rendered.
    pub training_frames: usize,
    /// Region samples the MLP was trained on (targets, non-targets).
    pub training_samples: [usize; 2],
    /// The training's final mean squared error and epochs.
    pub training_mse: f64,
    /// Epochs run.
    pub training_epochs: usize,
}

/// What preparing the Meka cell measured and trained: the seconds-long part of its
/// preparation, kept apart so that it can be stored and a cell assembled from it again
/// ([`crate::measured`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MekaMeasured {
    /// Estimated pose of the camera in the robot base frame (ToF-to-robot calibration).
    pub base_from_camera: Iso3,
    /// The fusion stage's trained classifier.
    pub classifier: TargetClassifier,
    /// How preparation went.
    pub report: MekaPreparation,
}

/// What the cell takes from its world and pipeline before measuring anything, checked.
struct Layout {
    sensor: SensorConfig,
    calibration: TofCalibration,
    arm: ArmModel,
    self_body: SelfBody,
    belt: ConveyorSpec,
}

impl Layout {
    fn of(world: &WorldSpec, settings: &MekaPipeline) -> Result<Self, EpisodeError> {
        let fail = |m: &str| EpisodeError::World { world: world.name.clone(), message: m.to_string() };
        let robot = world.robots.first().ok_or_else(|| fail("no robot"))?;
        let sensor = world.sensors.iter().find(|s| matches!(s.model, SensorModel::Tof(_))).cloned().ok_or_else(|| fail("no time-of-flight sensor"))?;
        let SensorModel::Tof(tof) = &sensor.model else { return Err(fail("no time-of-flight sensor")) };
        let belt = world.conveyors.first().cloned().ok_or_else(|| fail("no conveyor"))?;
        let calibration = TofCalibration { intrinsics: tof.intrinsics(), ambiguity_range_m: tof.ambiguity_range_m() };
        // The perception settings are checked here, before anything is measured.
        TofPipeline::new(&calibration, &settings.perception, None).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        let arm = arm_model(&robot.model, &robot.initial_positions)?;
        let self_body = arm_body(&robot.model).map_err(|m| fail(&m))?;
        Ok(Self { sensor, calibration, arm, self_body, belt })
    }
}

/// A prepared Meka cell.
#[derive(Clone, Debug)]
pub struct MekaCell {
    /// The world.
    pub world: Arc<WorldSpec>,
    /// Robot name.
    pub robot: String,
    /// Its model.
    pub model: Arc<RobotModel>,
    /// The ToF camera.
    pub sensor: SensorConfig,
    /// Its calibration as the vision stack is given it.
    pub calibration: TofCalibration,
    /// The perception pipeline with the trained classifier.
    pub pipeline: TofPipeline,
    /// The trained classifier.
    pub classifier: TargetClassifier,
    /// Estimated pose of the camera in the robot base frame.
    pub base_from_camera: Iso3,
    /// World pose of the robot base (the cell layout).
    pub world_from_base: Iso3,
    /// The arm as the controller sees it.
    pub arm: ArmModel,
    /// The arm's links as perception's self-filter is told them.
    pub self_body: SelfBody,
    /// The conveyor (cell layout; scoring uses it for the true box).
    pub belt: ConveyorSpec,
    /// The robot's start posture (URDF joint order).
    pub home: Vec<f64>,
    /// How preparation went.
    pub report: MekaPreparation,
    /// What the batch's episodes do.
    pub episode: MekaEpisodeConfig,
    /// The pipeline's name, written in every record.
    pub pipeline_name: String,
    /// The conditions episodes are drawn under (nominal unless a batch says otherwise).
    pub conditions: crate::conditions::ConditionSet,
    /// The faults episodes run under (none unless a batch says otherwise).
    pub faults: crate::faults::FaultSet,
}

/// A ToF frame of `sensor` in `world` now, and its ground truth.
pub(crate) fn tof_frame(renderer: &mut Renderer, world: &SimWorld, sensor: &SensorConfig, seed: u64, frame: u64) -> Result<(ct_render::SensorFrame, TofFrame), EpisodeError> {
    let f = renderer.render_sensor(&world.snapshot(), sensor, seed, frame).map_err(|e| EpisodeError::Render(e.to_string()))?;
    match &f.output {
        SensorOutput::Tof(t) => {
            let frame = TofFrame { distance: t.distance.clone(), amplitude: t.amplitude.clone(), confidence: t.confidence.clone() };
            Ok((f, frame))
        }
        other => Err(EpisodeError::Render(format!("sensor {:?} is a {} sensor, not time of flight", sensor.name, other.kind_name()))),
    }
}

/// The first joint of the tracking arm: the links it moves are the arm's own body.
pub const FIRST_ARM_JOINT: &str = "m3joint_ma10_j0";

/// The world without its spawner: what calibration and training start from.
pub(crate) fn quiet(world: &WorldSpec) -> WorldSpec {
    let mut w = world.clone();
    w.spawner = None;
    w.parts.clear();
    w
}

/// The arm model the controller drives: the right arm from `upper` to the hand's tool point,
/// the torso held at the start posture, spheres on the links and on the calibration marker.
pub fn arm_model(model: &RobotModel, home: &[f64]) -> Result<ArmModel, EpisodeError> {
    let mut points = ct_control::meka_arm_points();
    points.push(ct_control::ArmPoint::new(MARKER_LINK, [0.0, 0.0, 0.0], MARKER_RADIUS_M + 0.005));
    Ok(ArmModel::new(model, "upper", TCP_LINK, home, points)?)
}

impl MekaCell {
    /// The arm's own body as perception is told it, camera frame: [`SelfBody`]'s spheres at
    /// the joint readings `q_full` (URDF order), through the *estimated* camera-to-robot
    /// transform.
    pub fn own_body(&self, q_full: &[f64]) -> Vec<ct_vision_tof::self_filter::BodySphere> {
        self.self_body.in_camera(&self.model, q_full, &self.base_from_camera)
    }

    /// Prepares the cell of `world` with the default pipeline, drawing from `seed`.
    pub fn prepare(world: Arc<WorldSpec>, seed: u64) -> Result<Self, EpisodeError> {
        Self::prepare_with(world, seed, &MekaPipeline::default(), "default")
    }

    /// Prepares the cell of `world` with `pipeline` (named `name`), drawing from `seed`:
    /// [`Self::measure`], then [`Self::assemble`].
    pub fn prepare_with(world: Arc<WorldSpec>, seed: u64, settings: &MekaPipeline, name: &str) -> Result<Self, EpisodeError> {
        let measured = Self::measure(&world, seed, settings)?;
        Self::assemble(world, settings, name, measured)
    }

    /// What preparing the cell of `world` measures and trains, drawing from `seed`: the
    /// ToF-to-robot estimate and the fusion stage's MLP.
    pub fn measure(world: &Arc<WorldSpec>, seed: u64, settings: &MekaPipeline) -> Result<MekaMeasured, EpisodeError> {
        let layout = Layout::of(world, settings)?;
        let fail = |m: &str| EpisodeError::World { world: world.name.clone(), message: m.to_string() };
        let robot = &world.robots[0];
        let bare = TofPipeline::new(&layout.calibration, &settings.perception, None).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        let mut renderer = Renderer::new();
        let quiet = Arc::new(quiet(world));
        let (fit, views) = calibrate(&quiet, &robot.name, &robot.model, &layout.sensor, &layout.calibration, &mut renderer, seed)?;
        let (classifier, frames, counts, mse, epochs) = train(&quiet, &layout.sensor, &bare, &mut renderer, seed, &fit.a_from_b)?;
        // Scored only: the true camera pose in the base frame at the start posture.
        let w = SimWorld::build(quiet.clone(), seed)?;
        let world_from_camera = w.sensor_pose(&layout.sensor).ok_or_else(|| fail("the ToF camera's mount is missing"))?;
        let true_base_from_camera = robot.world_from_base.inverse() * world_from_camera;
        let report = MekaPreparation {
            calibration_rms_m: fit.rms_m,
            calibration_max_m: fit.max_m,
            calibration_views: views,
            calibration_position_error_m: (fit.a_from_b.translation.vector - true_base_from_camera.translation.vector).norm(),
            calibration_rotation_error_deg: fit.a_from_b.rotation.angle_to(&true_base_from_camera.rotation).to_degrees(),
            training_frames: frames,
            training_samples: counts,
            training_mse: mse,
            training_epochs: epochs,
        };
        Ok(MekaMeasured { base_from_camera: fit.a_from_b, classifier, report })
    }

    /// The cell of `world` with `settings` (named `name`) from what [`Self::measure`]
    /// measured for them: everything else is rebuilt from the world and the pipeline, in
    /// milliseconds.
    pub fn assemble(world: Arc<WorldSpec>, settings: &MekaPipeline, name: &str, measured: MekaMeasured) -> Result<Self, EpisodeError> {
        let layout = Layout::of(&world, settings)?;
        let robot = &world.robots[0];
        let MekaMeasured { base_from_camera, classifier, report } = measured;
        let pipeline = TofPipeline::new(&layout.calibration, &settings.perception, Some(&classifier)).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        Ok(Self {
            robot: robot.name.clone(),
            model: robot.model.clone(),
            sensor: layout.sensor,
            calibration: layout.calibration,
            pipeline,
            classifier,
            base_from_camera,
            world_from_base: robot.world_from_base,
            arm: layout.arm,
            self_body: layout.self_body,
            belt: layout.belt,
            home: robot.initial_positions.clone(),
            report,
            episode: MekaEpisodeConfig::from_pipeline(settings),
            pipeline_name: name.to_string(),
            conditions: crate::conditions::ConditionSet::default(),
            faults: crate::faults::FaultSet::default(),
            world,
        })
    }
}

/// The arm's joints (URDF order, the torso at its start posture) that put the hand's tool
/// point at `tcp` (world), the rest of the arm as near the start posture as the redundancy
/// allows (the hand's orientation follows); `yaw` is unused by the position-only solve;
/// `None` if out of reach.
pub fn hand_at(model: &RobotModel, world_from_base: &Iso3, home: &[f64], tcp: &Point3, yaw: f64) -> Option<Vec<f64>> {
    let chain = ct_control::Chain::new(model, "upper", TCP_LINK).ok()?;
    let upper = model.link_index("upper")?;
    let base_from_upper = model.forward_kinematics(home)[upper];
    let target_in_base = Iso3::from_parts((world_from_base.inverse() * tcp).coords.into(), UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw));
    let target = base_from_upper.inverse() * target_in_base;
    let start = chain.from_full(home);
    let cfg = ct_control::DlsConfig { max_iterations: 400, ..ct_control::DlsConfig::default() };
    let sol = ct_control::solve_dls(&chain, &target, &start, Some(&start), true, &cfg).ok()?;
    if sol.position_error_m > 0.002 {
        return None;
    }
    let mut q = home.to_vec();
    chain.into_full(&sol.q, &mut q);
    Some(q)
}

/// The spheres covering the arm of `model` from its first joint on.
fn arm_body(model: &RobotModel) -> Result<SelfBody, String> {
    SelfBody::of_arm(model, FIRST_ARM_JOINT).ok_or_else(|| format!("the robot has no joint {FIRST_ARM_JOINT:?} (the arm's first)"))
}

/// A random hand pose over the belt in the camera's view (world frame).
fn random_hand(model: &RobotModel, world_from_base: &Iso3, home: &[f64], belt: &ConveyorSpec, rng: &mut ct_types::SimRng, yaw: std::ops::Range<f64>) -> Option<Vec<f64>> {
    for _ in 0..20 {
        let p = belt.world_from_belt * Point3::new(rng.random_range(-0.30..0.10), rng.random_range(-0.10..0.12), rng.random_range(0.13..0.27));
        if let Some(q) = hand_at(model, world_from_base, home, &p, rng.random_range(yaw.clone())) {
            return Some(q);
        }
    }
    None
}

/// The ToF-to-robot calibration of [`MekaCell::prepare`] on its own, for exports: the palm's
/// sphere shown to `sensor` at a dozen poses in `world` (its spawner and parts left out);
/// returns the fit (`a_from_b` is the camera's pose in the robot base frame) and the views
/// kept.
pub fn calibrate_to_robot(world: &WorldSpec, sensor: &SensorConfig, renderer: &mut Renderer, seed: u64) -> Result<(crate::calibration::RigidFit, usize), EpisodeError> {
    let robot = world.robots.first().ok_or_else(|| EpisodeError::Calibration("no robot".into()))?;
    let SensorModel::Tof(tof) = &sensor.model else { return Err(EpisodeError::Calibration(format!("sensor {:?} is not a time-of-flight camera", sensor.name))) };
    let calibration = TofCalibration { intrinsics: tof.intrinsics(), ambiguity_range_m: tof.ambiguity_range_m() };
    calibrate(&Arc::new(quiet(world)), &robot.name, &robot.model, sensor, &calibration, renderer, seed)
}

/// ToF-to-robot calibration: the palm's sphere shown at poses around the start posture; the
/// sphere located in each frame against its position from the measured joints.
fn calibrate(world: &Arc<WorldSpec>, robot: &str, model: &RobotModel, sensor: &SensorConfig, calibration: &TofCalibration, renderer: &mut Renderer, seed: u64) -> Result<(crate::calibration::RigidFit, usize), EpisodeError> {
    const VIEWS: usize = 12;
    let mut w = SimWorld::build(world.clone(), seed)?;
    let marker = model.link_index(MARKER_LINK).ok_or_else(|| EpisodeError::Calibration(format!("robot {robot:?} has no {MARKER_LINK} link")))?;
    let home = world.robots[0].initial_positions.clone();
    let world_from_base = world.robots[0].world_from_base;
    let belt = world.conveyors.first().cloned().ok_or_else(|| EpisodeError::Calibration("no conveyor".into()))?;
    let mut rng = stream_rng(seed, "tof-calibration");
    let (mut in_base, mut in_camera) = (Vec::new(), Vec::new());
    for view in 0..VIEWS * 4 {
        if in_base.len() >= VIEWS {
            break;
        }
        // The back of the palm, and its sphere, turned toward the trunk camera.
        let Some(q) = random_hand(model, &world_from_base, &home, &belt, &mut rng, 2.4..3.9) else { continue };
        w.set_robot_positions(robot, &q)?;
        w.command_positions(robot, &q)?;
        w.step_for(0.05);
        let (q_measured, _) = w.joint_state(robot)?;
        let point = model.forward_kinematics(&q_measured)[marker].translation.vector;
        let (_, frame) = tof_frame(renderer, &w, sensor, seed, 6_000_000 + view as u64)?;
        let Ok(Some(c)) = locate_marker(&frame, calibration, MARKER_RADIUS_M) else { continue };
        in_base.push(Point3::from(point));
        in_camera.push(Point3::new(c[0], c[1], c[2]));
    }
    let n = in_base.len();
    if n < 6 {
        return Err(EpisodeError::Calibration(format!("the palm's sphere was found in only {n} views (need 6)")));
    }
    let (fit, kept) = fit_rigid_robust(&in_base, &in_camera).ok_or_else(|| EpisodeError::Calibration("the sphere positions are degenerate".into()))?;
    Ok((fit, kept.len()))
}

/// Labelled frames the cell's MLP is trained on.
pub const TRAINING_FRAMES: usize = 192;

/// Least share of a region's pixels its majority instance must have for the region to be a
/// training sample.
pub const LABEL_MIN_PURITY: f64 = 0.8;

/// The hand's tool point over a followed cylinder's base in the hovering training frames,
/// metres: the cylinder's height and the default pipeline's stand-off (10 cm).
const HOVER_TCP_M: f64 = 0.12 + 0.10;

/// Labelled frames for the MLP, as an engineer would make them: one to three objects on the
/// still belt of `world` (its spawner and parts left out) at random places, the hand at a
/// random pose among them (often hiding the lower part of a cylinder) or, in every fourth
/// frame, hovering over the cylinder as the tracker holds it (the hand's tool point within a few
/// centimetres of its stand-off above the cylinder's top, hiding its top); each frame with
/// its ground truth (instances, poses) and its labels — cylinders are targets, the other
/// objects and the robot's links are not. With `base_from_camera` (the ToF-to-robot estimate)
/// each frame also carries the arm's own body where the robot puts it (joint readings through
/// the estimate), removed before regions are grown as the cell removes it in the loop. Frame
/// `k` is the same whatever `frames` is.
pub fn labelled_frames(world: &WorldSpec, sensor: &SensorConfig, renderer: &mut Renderer, seed: u64, frames: usize, base_from_camera: Option<&Iso3>) -> Result<Vec<(ct_render::SensorFrame, LabelledFrame)>, EpisodeError> {
    let world = Arc::new(quiet(world));
    let robot = world.robots.first().ok_or_else(|| EpisodeError::Vision("no robot".into()))?.name.clone();
    let belt = world.conveyors.first().cloned().ok_or_else(|| EpisodeError::Vision("no conveyor".into()))?;
    let model = world.robots[0].model.clone();
    // The arm's spheres and the camera estimate they are placed through, when given.
    let own = base_from_camera.map(|bc| arm_body(&model).map(|sb| (sb, bc))).transpose().map_err(EpisodeError::Vision)?;
    let home = world.robots[0].initial_positions.clone();
    let world_from_base = world.robots[0].world_from_base;
    let mut rng = stream_rng(seed, "tof-training");
    let mut out = Vec::with_capacity(frames);
    let kinds = [PartKind::Cylinder, PartKind::Block, PartKind::Bottle, PartKind::Cup];
    for k in 0..frames {
        let mut w = SimWorld::build(world.clone(), seed ^ (k as u64 + 1))?;
        let n = rng.random_range(1..=3usize);
        let mut first = None;
        for i in 0..n {
            let kind = if i == 0 && k % 2 == 0 { PartKind::Cylinder } else { kinds[rng.random_range(0..kinds.len())] };
            let along = rng.random_range(-0.35..0.35) + 0.22 * i as f64 - 0.22;
            let across = rng.random_range(-0.08..0.08);
            let yaw = rng.random_range(0.0..std::f64::consts::TAU);
            let pose = belt.world_from_belt * Iso3::from_parts(na::Translation3::new(along, across, 0.0005), UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw));
            w.add_part(kind, &pose, &format!("{}_{i}", kind.short_name()))?;
            first.get_or_insert((along, across));
        }
        let hover = first.filter(|_| k % 4 == 0).and_then(|(along, across)| {
            let p = belt.world_from_belt * Point3::new(along + rng.random_range(-0.03..0.03), across + rng.random_range(-0.03..0.03), HOVER_TCP_M + rng.random_range(-0.04..0.04));
            hand_at(&model, &world_from_base, &home, &p, 0.0)
        });
        let q = match hover {
            Some(q) => q,
            None => random_hand(&model, &world_from_base, &home, &belt, &mut rng, -3.1..3.1).unwrap_or_else(|| home.clone()),
        };
        w.set_robot_positions(&robot, &q)?;
        w.command_positions(&robot, &q)?;
        w.step_for(0.1);
        let (f, frame) = tof_frame(renderer, &w, sensor, seed, 7_000_000 + k as u64)?;
        let body = match &own {
            Some((sb, bc)) => sb.in_camera(&model, &w.joint_state(&robot)?.0, bc),
            None => Vec::new(),
        };
        let labels: Vec<InstanceLabel> = f
            .ground_truth
            .instances
            .iter()
            .filter_map(|b| match &b.class {
                BodyClass::Part { kind } => Some(InstanceLabel { instance: b.id.0, label: if *kind == PartKind::Cylinder { RegionLabel::Target } else { RegionLabel::NonTarget } }),
                BodyClass::RobotLink { .. } => Some(InstanceLabel { instance: b.id.0, label: RegionLabel::NonTarget }),
                _ => None,
            })
            .collect();
        let labels = TrainingLabels { instance: f.ground_truth.instance.clone(), labels, min_purity: LABEL_MIN_PURITY };
        out.push((f, LabelledFrame { frame, body, labels }));
    }
    Ok(out)
}

/// The MLP trained on [`TRAINING_FRAMES`] labelled frames ([`labelled_frames`], then
/// `ct_vision_tof::training::train_classifier`, the path `celltwin vision train-tof` takes
/// with frames read from files).
fn train(world: &WorldSpec, sensor: &SensorConfig, pipeline: &TofPipeline, renderer: &mut Renderer, seed: u64, base_from_camera: &Iso3) -> Result<(TargetClassifier, usize, [usize; 2], f64, usize), EpisodeError> {
    let frames: Vec<LabelledFrame> = labelled_frames(world, sensor, renderer, seed, TRAINING_FRAMES, Some(base_from_camera))?.into_iter().map(|(_, f)| f).collect();
    let t = train_classifier(pipeline, &frames, &TrainConfig::paper(seed)).map_err(|e| EpisodeError::Vision(format!("training the MLP: {e}")))?;
    Ok((t.classifier, frames.len(), t.samples, t.report.mse, t.report.epochs))
}

impl crate::cell::Cell for MekaCell {
    fn kind(&self) -> crate::record::CellKind {
        crate::record::CellKind::MekaConveyor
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
            "pipeline {}; ToF-to-robot calibration from {} views of the palm's sphere: RMS {:.2} mm; MLP trained on {} target and {} other regions from {} frames (MSE {:.3} after {} epochs); controller {}",
            self.pipeline_name,
            r.calibration_views,
            r.calibration_rms_m * 1000.0,
            r.training_samples[0],
            r.training_samples[1],
            r.training_frames,
            r.training_mse,
            r.training_epochs,
            self.episode.controller
        )
    }

    fn run_episode(&self, index: usize, batch_seed: u64, observer: &mut dyn crate::observer::Observer) -> crate::record::EpisodeRecord {
        crate::conditions::run_under(self, &self.conditions, index, batch_seed, |cell| super::episode::run_episode(cell, &cell.episode, index, batch_seed, observer))
    }
}

impl crate::conditions::UnderConditions for MekaCell {
    fn cell_kind(&self) -> crate::record::CellKind {
        crate::record::CellKind::MekaConveyor
    }

    fn pipeline_name(&self) -> &str {
        &self.pipeline_name
    }

    fn parts_mut(&mut self) -> (&mut Arc<WorldSpec>, &mut SensorConfig, &mut Iso3) {
        (&mut self.world, &mut self.sensor, &mut self.base_from_camera)
    }

    fn believe_intrinsics(&mut self, error: &crate::conditions::IntrinsicsError) -> Result<(), String> {
        if error.is_none() {
            return Ok(());
        }
        self.calibration.intrinsics = error.believed(&self.calibration.intrinsics);
        self.pipeline = TofPipeline::new(&self.calibration, self.pipeline.config(), Some(&self.classifier)).map_err(|e| format!("the ToF pipeline with the believed intrinsics: {e}"))?;
        Ok(())
    }
}
