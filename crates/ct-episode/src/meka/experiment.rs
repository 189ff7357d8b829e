//! The Meka paper's recognition figure (Fig. 3) run on the twin, from evaluation seeds:
//! [`run_experiment`] → [`MekaRecognitionReport`].
//!
//! For each evaluation seed the cell is prepared afresh ([`MekaCell::prepare`]: the ToF
//! calibration and the fusion MLP trained on that seed's labelled frames), then SR4000 frames
//! are rendered of one object — cylinder, block, bottle or cup — at a random place and turn on
//! the still belt, **without the hand in view** (the arm parked beside the trunk, no pixel of
//! it in the frame) and **with the hand in view** (the hand a few centimetres above or beside
//! the object, at least [`HAND_MIN_PX`] pixels of the arm in the frame). Each frame is
//! perceived twice: by the **depth stage alone** (reach threshold, normals, belt, RANSAC
//! cylinder; no classifier) and by the **whole pipeline with fusion** (the MLP on grey-level
//! regions when RANSAC finds nothing), the cell's own.
//!
//! Scoring (the cylinder is the cell's target, the others look-alikes): in a cylinder frame
//! the target is **detected** when perception reports it within [`DETECTED_M`] of the true
//! cylinder's centre (cylinders the camera sees fewer than [`VISIBLE_PX`] pixels of are counted
//! apart); a **false target** is any target reported elsewhere — in a look-alike's frame,
//! any target at all. The paper's Fig. 3 shows each object as the target in turn; this cell's
//! target is the cylinder only, so for the block, bottle and cup the figure is the rejection.
//! Perception alone is scored in the first two columns; the third, **the cell's**, adds the
//! episode's rule that a target within 5 cm of the arm's own model (measured joints, through
//! the calibrated camera pose) is the hand and is dropped — no ground truth, what the cell
//! acts on.

use std::sync::Arc;

use ct_physics::SimWorld;
use ct_render::Renderer;
use ct_scene::WorldSpec;
use ct_types::{BodyClass, Fnv64, Iso3, PartKind, Point3, UnitQuat, Vec3, na, stream_rng};
use ct_vision_tof::{TargetSource, TofPipeline, TofScene};
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::cell::{MekaCell, MekaPreparation, hand_at, quiet, tof_frame};
use super::episode::HAND_EXCLUSION_M;
use crate::batch::run_batch;
use crate::stats::{RateCi, SeedUse};
use crate::clock::Lap;
use crate::error::EpisodeError;

/// Format tag of [`MekaRecognitionReport`].
pub const REPORT_FORMAT: &str = "celltwin-meka-recognition/1";
/// The Meka cell's development seeds (never reported).
pub const DEVELOPMENT_SEEDS: [u64; 3] = [3, 99, 20261218];
/// Seeds of earlier reports.
pub const EARLIER_REPORT_SEEDS: [u64; 3] = [52001, 52002, 52003];
/// The evaluation seeds reported by default.
pub const EVALUATION_SEEDS: [u64; 3] = [54001, 54002, 54003];

/// A detection within this of the true cylinder's centre is the target, metres (as in the
/// episodes).
pub const DETECTED_M: f64 = 0.03;
/// A cylinder the camera sees fewer pixels of is not counted as visible (as in the episodes).
pub const VISIBLE_PX: u64 = 60;
/// Pixels of the arm a frame "with the hand in view" shows at least.
pub const HAND_MIN_PX: u64 = 100;

/// The objects of Fig. 3.
pub const CLASSES: [PartKind; 4] = [PartKind::Cylinder, PartKind::Block, PartKind::Bottle, PartKind::Cup];

/// What the experiment runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MekaRecognitionConfig {
    /// Evaluation seeds: each prepares its own cell and draws its own frames.
    pub seeds: Vec<u64>,
    /// Frames per object and hand condition per seed.
    pub frames: usize,
}

impl MekaRecognitionConfig {
    /// The reported run: three evaluation seeds, 40 frames per object and hand condition each.
    pub fn paper() -> Self {
        Self { seeds: EVALUATION_SEEDS.to_vec(), frames: 40 }
    }

    /// A first look: one seed, 3 frames per condition.
    pub fn quick() -> Self {
        Self { seeds: vec![EVALUATION_SEEDS[0]], frames: 3 }
    }
}

/// What one stage made of one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// No target reported.
    Nothing,
    /// The cylinder, where it is.
    Detected,
    /// A target somewhere else (or any target in a look-alike's frame).
    FalseTarget,
}

/// One frame, perceived by both stages.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameResult {
    /// The seed.
    pub seed: u64,
    /// The object.
    pub class: PartKind,
    /// Whether the hand is in view.
    pub hand_in_view: bool,
    /// Frame index in its condition.
    pub frame: usize,
    /// Pixels of the object in the frame.
    pub object_px: u64,
    /// Pixels of the arm in the frame.
    pub arm_px: u64,
    /// The depth stage alone.
    pub depth_stage: Verdict,
    /// The whole pipeline.
    pub fusion: Verdict,
    /// The whole pipeline with the cell's rule that a target at its own hand is the hand.
    pub cell: Verdict,
    /// Which stage of the whole pipeline found its target.
    pub fusion_source: Option<TargetSource>,
}

/// One stage's rates for one object and hand condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageRates {
    /// Cylinder frames with the cylinder visible: detected (the true-positive rate).
    pub detected: RateCi,
    /// Frames with a false target (the false-positive rate).
    pub false_target: RateCi,
}

/// One row of Fig. 3: an object, with or without the hand.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig3Row {
    /// The object.
    pub class: PartKind,
    /// Hand in view.
    pub hand_in_view: bool,
    /// Frames.
    pub frames: usize,
    /// Cylinder frames where the cylinder was hidden (fewer than [`VISIBLE_PX`] pixels).
    pub hidden: usize,
    /// The depth stage alone.
    pub depth_stage: StageRates,
    /// With fusion.
    pub fusion: StageRates,
    /// With fusion and the cell's hand rule.
    pub cell: StageRates,
    /// Of fusion's detections, the ones the MLP stage made.
    pub fusion_stage_detections: usize,
}

/// One seed's preparation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedPreparation {
    /// The seed.
    pub seed: u64,
    /// How the cell was prepared.
    pub preparation: MekaPreparation,
    /// Wall seconds preparing and running the frames (reported, never used).
    pub wall_s: [f64; 2],
}

/// A rate for each stage, without and with the hand in view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ByStage {
    /// The depth stage alone: `[without the hand, with the hand]`.
    pub depth_stage: [RateCi; 2],
    /// With fusion: `[without the hand, with the hand]`.
    pub fusion: [RateCi; 2],
    /// With fusion and the cell's hand rule: `[without the hand, with the hand]`.
    pub cell: [RateCi; 2],
}

/// The report (the JSON file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MekaRecognitionReport {
    /// [`REPORT_FORMAT`].
    pub format: String,
    /// Which seeds are which.
    pub seeds: SeedUse,
    /// What was run.
    pub config: MekaRecognitionConfig,
    /// Fig. 3: every object with and without the hand.
    pub fig3: Vec<Fig3Row>,
    /// Cylinder frames (cylinder visible) where it was detected: the true-positive rate.
    pub cylinder_detection_rate: ByStage,
    /// Cylinder frames with a target elsewhere.
    pub cylinder_false_target_rate: ByStage,
    /// Look-alike frames (block, bottle, cup) with any target: the false-positive rate.
    pub lookalike_false_target_rate: ByStage,
    /// Preparation per seed.
    pub preparation: Vec<SeedPreparation>,
    /// Every frame (in the CSV, not the JSON).
    #[serde(skip)]
    pub frames: Vec<FrameResult>,
}

/// The seed of frame `k` of `(class, hand)` at evaluation seed `seed`.
fn frame_seed(seed: u64, class: PartKind, hand: bool, k: usize) -> u64 {
    let mut h = Fnv64::new();
    h.write(b"celltwin-meka-recognition");
    h.write_u64(seed);
    h.write(class.name().as_bytes());
    h.write_u64(u64::from(hand));
    h.write_u64(k as u64);
    h.finish()
}

/// The arm parked down beside the trunk, out of the camera's view: the start posture with
/// the right arm's joints at zero.
fn parked(cell: &MekaCell) -> Vec<f64> {
    let mut q = cell.home.clone();
    let zero = vec![0.0; cell.arm.chain.joints.len()];
    cell.arm.chain.into_full(&zero, &mut q);
    q
}

/// Renders and perceives frame `k` of `(class, hand)`.
#[expect(clippy::too_many_arguments, reason = "one frame's identity: cell, world, pipelines, seed, condition, index, renderer")]
fn one_frame(cell: &MekaCell, world: &Arc<WorldSpec>, depth_only: &TofPipeline, seed: u64, class: PartKind, hand: bool, k: usize, renderer: &mut Renderer) -> Result<FrameResult, EpisodeError> {
    let fs = frame_seed(seed, class, hand, k);
    let mut rng = stream_rng(fs, "meka-recognition");
    let belt = &cell.belt;
    let park = parked(cell);
    for attempt in 0..20u64 {
        let mut w = SimWorld::build(world.clone(), fs ^ attempt)?;
        let along = rng.random_range(-0.30..0.30);
        let across = rng.random_range(-0.08..0.08);
        let yaw = rng.random_range(0.0..std::f64::consts::TAU);
        let pose = belt.world_from_belt * Iso3::from_parts(na::Translation3::new(along, across, 0.0005), UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw));
        let id = w.add_part(class, &pose, &format!("{}_test", class.short_name()))?;
        let q = if hand {
            let top = pose * Point3::new(0.0, 0.0, class.model().height_m);
            let p = top + Vec3::new(rng.random_range(-0.06..0.06), rng.random_range(-0.06..0.06), rng.random_range(0.04..0.15));
            match hand_at(&cell.model, &cell.world_from_base, &cell.home, &p, 0.0) {
                Some(q) => q,
                None => continue,
            }
        } else {
            park.clone()
        };
        w.set_robot_positions(&cell.robot, &q)?;
        w.command_positions(&cell.robot, &q)?;
        w.step_for(0.1);
        let (f, frame) = tof_frame(renderer, &w, &cell.sensor, fs, attempt)?;
        // Ground truth, for scoring only.
        let gt = &f.ground_truth;
        let arm_px: u64 = gt.instances.iter().filter(|b| matches!(b.class, BodyClass::RobotLink { .. })).map(|b| b.visible_pixels).sum();
        if hand != (arm_px >= HAND_MIN_PX) || (!hand && arm_px > 0) {
            if !hand {
                return Err(EpisodeError::Vision(format!("the parked arm shows {arm_px} pixels in the ToF frame")));
            }
            continue;
        }
        let object = gt.instances.iter().find(|b| b.id == id);
        let object_px = object.map_or(0, |b| b.visible_pixels);
        let camera_from_world = gt.world_from_camera.inverse();
        let centre = object.map(|b| camera_from_world * (b.world_from_body * Point3::new(0.0, 0.0, 0.06)));
        let verdict = |scene: &TofScene| match &scene.target {
            None => Verdict::Nothing,
            Some(t) if class == PartKind::Cylinder && object_px >= VISIBLE_PX && centre.is_some_and(|c| (c - Point3::from(t.centre)).norm() < DETECTED_M) => Verdict::Detected,
            Some(_) => Verdict::FalseTarget,
        };
        let d = depth_only.perceive(&frame).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        let full = cell.pipeline.perceive(&frame).map_err(|e| EpisodeError::Vision(e.to_string()))?;
        // The cell's rule: the robot knows where its own arm is.
        let (q_measured, _) = w.joint_state(&cell.robot)?;
        let arm = cell.arm.kinematics(&cell.arm.chain.from_full(&q_measured));
        let at_hand = full.target.as_ref().is_some_and(|t| {
            let c = (cell.base_from_camera * Point3::from(t.centre)).coords;
            arm.points.iter().chain(std::iter::once(&arm.tcp)).any(|p| (p - c).norm() <= HAND_EXCLUSION_M)
        });
        let fusion = verdict(&full);
        let in_cell = if at_hand { Verdict::Nothing } else { fusion };
        return Ok(FrameResult { seed, class, hand_in_view: hand, frame: k, object_px, arm_px, depth_stage: verdict(&d), fusion, cell: in_cell, fusion_source: full.target.as_ref().map(|t| t.source) });
    }
    Err(EpisodeError::Vision(format!("no hand pose near the {class} shows the hand in 20 tries (frame {k})")))
}

/// Runs the frames of one seed on a prepared cell.
pub fn run_seed(cell: &MekaCell, seed: u64, config: &MekaRecognitionConfig, threads: usize) -> Result<Vec<FrameResult>, EpisodeError> {
    let world = Arc::new(quiet(&cell.world));
    let depth_only = TofPipeline::new(&cell.calibration, cell.pipeline.config(), None).map_err(|e| EpisodeError::Vision(e.to_string()))?;
    let jobs: Vec<(PartKind, bool, usize)> = CLASSES.iter().flat_map(|&c| [false, true].into_iter().flat_map(move |h| (0..config.frames).map(move |k| (c, h, k)))).collect();
    run_batch(
        jobs.len(),
        threads,
        |j| {
            let (c, h, k) = jobs[j];
            one_frame(cell, &world, &depth_only, seed, c, h, k, &mut Renderer::new())
        },
        |_, _| {},
    )
    .map_err(EpisodeError::Options)?
    .into_iter()
    .collect()
}

/// Runs the experiment on `world`: for each seed, prepares the cell and runs its frames.
pub fn run_experiment(world: &Arc<WorldSpec>, config: &MekaRecognitionConfig, threads: usize, mut progress: impl FnMut(&str)) -> Result<MekaRecognitionReport, EpisodeError> {
    if config.seeds.is_empty() || config.frames == 0 {
        return Err(EpisodeError::Options("the experiment needs at least one seed and one frame".into()));
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build().map_err(|e| EpisodeError::Options(format!("cannot start {threads} worker threads: {e}")))?;
    let mut frames = Vec::new();
    let mut preparation = Vec::new();
    for &seed in &config.seeds {
        progress(&format!("seed {seed}: preparing the cell (ToF calibration, MLP training)"));
        let mut lap = Lap::start();
        let cell = pool.install(|| MekaCell::prepare(world.clone(), seed))?;
        let prepare_s = lap.lap();
        progress(&format!("seed {seed}: {} frames", CLASSES.len() * 2 * config.frames));
        frames.extend(run_seed(&cell, seed, config, threads)?);
        preparation.push(SeedPreparation { seed, preparation: cell.report.clone(), wall_s: [prepare_s, lap.lap()] });
    }
    Ok(MekaRecognitionReport::new(config, frames, preparation))
}

fn rates(frames: &[&FrameResult], stage: impl Fn(&FrameResult) -> Verdict) -> StageRates {
    let visible: Vec<_> = frames.iter().filter(|f| f.class == PartKind::Cylinder && f.object_px >= VISIBLE_PX).collect();
    StageRates {
        detected: RateCi::of(visible.iter().filter(|f| stage(f) == Verdict::Detected).count(), visible.len()),
        false_target: RateCi::of(frames.iter().filter(|f| stage(f) == Verdict::FalseTarget).count(), frames.len()),
    }
}

/// `pick` of each stage's rates over `frames_of(hand)`, without and with the hand.
fn by_stage<'a>(frames_of: &dyn Fn(bool) -> Vec<&'a FrameResult>, pick: fn(&StageRates) -> RateCi) -> ByStage {
    let at = |hand: bool, stage: fn(&FrameResult) -> Verdict| pick(&rates(&frames_of(hand), stage));
    ByStage {
        depth_stage: [at(false, |f| f.depth_stage), at(true, |f| f.depth_stage)],
        fusion: [at(false, |f| f.fusion), at(true, |f| f.fusion)],
        cell: [at(false, |f| f.cell), at(true, |f| f.cell)],
    }
}

impl MekaRecognitionReport {
    /// The report of `frames`.
    pub fn new(config: &MekaRecognitionConfig, frames: Vec<FrameResult>, preparation: Vec<SeedPreparation>) -> Self {
        let of = |class: Option<PartKind>, hand: bool| -> Vec<&FrameResult> { frames.iter().filter(|f| f.hand_in_view == hand && class.is_none_or(|c| f.class == c)).collect() };
        let mut fig3 = Vec::new();
        for class in CLASSES {
            for hand in [false, true] {
                let these = of(Some(class), hand);
                fig3.push(Fig3Row {
                    class,
                    hand_in_view: hand,
                    frames: these.len(),
                    hidden: these.iter().filter(|f| class == PartKind::Cylinder && f.object_px < VISIBLE_PX).count(),
                    depth_stage: rates(&these, |f| f.depth_stage),
                    fusion: rates(&these, |f| f.fusion),
                    cell: rates(&these, |f| f.cell),
                    fusion_stage_detections: these.iter().filter(|f| f.fusion == Verdict::Detected && f.fusion_source == Some(TargetSource::Fusion)).count(),
                });
            }
        }
        let cylinders = |hand: bool| of(Some(PartKind::Cylinder), hand);
        let lookalikes = |hand: bool| -> Vec<&FrameResult> { of(None, hand).into_iter().filter(|f| f.class != PartKind::Cylinder).collect() };
        Self {
            format: REPORT_FORMAT.into(),
            seeds: SeedUse::of(&config.seeds, &DEVELOPMENT_SEEDS, &EARLIER_REPORT_SEEDS),
            config: config.clone(),
            fig3,
            cylinder_detection_rate: by_stage(&cylinders, |r| r.detected),
            cylinder_false_target_rate: by_stage(&cylinders, |r| r.false_target),
            lookalike_false_target_rate: by_stage(&lookalikes, |r| r.false_target),
            preparation,
            frames,
        }
    }
}

impl MekaRecognitionReport {
    /// The printed report: Fig. 3 beside the paper's.
    pub fn tables(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let seeds = |v: &[u64]| v.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
        let _ = writeln!(s, "Meka paper Fig. 3 on the twin — evaluation seeds {} (development seeds {} and earlier-report seeds {} not used)", seeds(&self.seeds.evaluation), seeds(&self.seeds.development), seeds(&self.seeds.earlier_reports));
        for w in &self.seeds.warnings {
            let _ = writeln!(s, "WARNING: {w}");
        }
        let _ = writeln!(s, "{} frames per object and hand condition per seed; the cylinder is the target, block, bottle and cup look-alikes", self.config.frames);
        let _ = writeln!(s, "\n{:<9} {:<5} {:>6}  {:<34} {:<30}  {:<34} {:<30}  {:<34} {:<30}  paper (Fig. 3: each object the target)", "object", "hand", "frames", "depth stage: detected", "depth stage: false target", "with fusion: detected", "with fusion: false target", "cell (hand rule): detected", "cell (hand rule): false target");
        for r in &self.fig3 {
            let cylinder = r.class == PartKind::Cylinder;
            let det = |x: &RateCi| if cylinder { x.text() } else { "—".to_string() };
            let paper = if r.hand_in_view { "depth: false detection; fusion: true detection" } else { "depth: true detection" };
            let _ = writeln!(
                s,
                "{:<9} {:<5} {:>6}  {:<34} {:<30}  {:<34} {:<30}  {:<34} {:<30}  {paper}",
                r.class.name(),
                if r.hand_in_view { "yes" } else { "no" },
                r.frames,
                det(&r.depth_stage.detected),
                r.depth_stage.false_target.text(),
                det(&r.fusion.detected),
                r.fusion.false_target.text(),
                det(&r.cell.detected),
                r.cell.false_target.text(),
            );
        }
        let _ = writeln!(s);
        for (what, x) in [("cylinder detected (true-positive rate)", &self.cylinder_detection_rate), ("cylinder frames with a target elsewhere", &self.cylinder_false_target_rate), ("look-alike frames with a target (false-positive rate)", &self.lookalike_false_target_rate)] {
            let _ = writeln!(s, "{what}:");
            let _ = writeln!(s, "  depth stage alone   without the hand {:<34} with the hand {}", x.depth_stage[0].text(), x.depth_stage[1].text());
            let _ = writeln!(s, "  with fusion         without the hand {:<34} with the hand {}", x.fusion[0].text(), x.fusion[1].text());
            let _ = writeln!(s, "  cell (hand rule)    without the hand {:<34} with the hand {}", x.cell[0].text(), x.cell[1].text());
        }
        let hidden: usize = self.fig3.iter().map(|r| r.hidden).sum();
        let by_mlp: usize = self.fig3.iter().map(|r| r.fusion_stage_detections).sum();
        let _ = writeln!(s, "cylinders hidden by the hand (fewer than {VISIBLE_PX} px, not counted): {hidden}; fusion detections made by the MLP stage: {by_mlp}");
        for p in &self.preparation {
            let r = &p.preparation;
            let _ = writeln!(s, "seed {}: calibration RMS {:.2} mm, MLP on {} target / {} other regions (MSE {:.3}, {} epochs); {:.0} s preparing, {:.0} s of frames", p.seed, 1000.0 * r.calibration_rms_m, r.training_samples[0], r.training_samples[1], r.training_mse, r.training_epochs, p.wall_s[0], p.wall_s[1]);
        }
        s
    }

    /// One row per frame.
    pub fn frames_csv(&self) -> String {
        use std::fmt::Write as _;
        let name = |v: Verdict| serde_json::to_value(v).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
        let mut s = String::from("seed,class,hand_in_view,frame,object_px,arm_px,depth_stage,fusion,cell,fusion_source\n");
        for f in &self.frames {
            let source = f.fusion_source.and_then(|x| serde_json::to_value(x).ok()).and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
            let _ = writeln!(s, "{},{},{},{},{},{},{},{},{},{}", f.seed, f.class.name(), f.hand_in_view, f.frame, f.object_px, f.arm_px, name(f.depth_stage), name(f.fusion), name(f.cell), source);
        }
        s
    }

    /// Fig. 3 as CSV.
    pub fn fig3_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::from("class,hand_in_view,frames,hidden,depth_detected,depth_detected_of,depth_false,fusion_detected,fusion_detected_of,fusion_false,cell_detected,cell_detected_of,cell_false\n");
        for r in &self.fig3 {
            let _ = writeln!(s, "{},{},{},{},{},{},{},{},{},{},{},{},{}", r.class.name(), r.hand_in_view, r.frames, r.hidden, r.depth_stage.detected.k, r.depth_stage.detected.n, r.depth_stage.false_target.k, r.fusion.detected.k, r.fusion.detected.n, r.fusion.false_target.k, r.cell.detected.k, r.cell.detected.n, r.cell.false_target.k);
        }
        s
    }
}
