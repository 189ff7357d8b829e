//! The KR16 paper's recognition experiment (§8.1, Table 3, Fig. 14, Tables 4 and 5) run on
//! the twin, deterministically from a seed: [`run_experiment`] → [`ExperimentReport`].
//!
//! # Set-up and training
//! As the cell does it ([`super::Kr16Cell::prepare`]), with two set-up steps an operator
//! would add for recognition ([`settings`]):
//! - **Exposure**: the camera's exposure is scaled so that the white calibration sphere's
//!   brightest pixels read [`ExperimentConfig::sphere_grey`] (200) under the installed
//!   lighting. At the world's own exposure the sphere and the workpieces clip at 255 (most
//!   of a workpiece's top does), which leaves shape from shading nothing to read.
//! - **Light**: the light direction comes from the sphere's image
//!   ([`ct_vision::light::estimate_from_sphere`]), once, as in the cell.
//! - **Training**: three views of each workpiece, alone at a random place and yaw in a
//!   random region, under the installed lighting, level table and installed camera (the
//!   cell's own training views). One Fuzzy ARTMAP network ([`FuzzyArtmapConfig::paper`]) is
//!   trained per feature set of Fig. 14 ([`FeatureSet::PAPER`]), all on the same views.
//!
//! # Test conditions (Table 3)
//! Every test view holds one workpiece, as the paper's tests did. Each is built afresh:
//! the world with the condition applied, the part put at its place, 0.2 s of physics to
//! settle, one stereo pair rendered.
//! - **Days × times of day**: nine lighting conditions ([`conditions::time_of_day_lighting`])
//!   made from the cell's four dimmable reflectors and its ambient light. Morning (9:00):
//!   daylight from the +y side — that side's reflectors at 95 %, lowered to 3/4 of their
//!   height and moved out, the other side's at 25 %, bright ambient light. Noon (13:00):
//!   every reflector at full, as installed, strong ambient. Evening (18:00): dim — the −y
//!   reflectors at 60 % lowered to half height and moved out (a low side light), the others
//!   at 10 %, little ambient. Each of the three days varies dimmers (±0.08), positions
//!   (±8 cm), aim points (±5 cm) and ambient (×0.8–1.25) at random, seeded per day. By
//!   default the light calibration and exposure are not redone: recognition keeps what was
//!   set up, as the cell does between calibrations;
//!   [`ExperimentConfig::recalibrate_per_lighting`] redoes both from the sphere under each
//!   lighting (an operator starting each session), training staying as it was.
//! - **Locations**: the world's workspace regions (r1..r6); the part goes to a random place
//!   in the region (3 cm from its edges) with a random yaw.
//! - **Scale**: the camera moved 10, 20, 30, 40 % of its distance closer to the table along
//!   its optical axis ([`conditions::closer_sensor`]). Places are pulled toward the axis by
//!   the same factor, so each region is seen where it was from the installed camera (from
//!   40 % closer the outer regions would otherwise be out of view).
//! - **Slope**: the table top tilted 5, 10, 15, 20, 25° about its x axis
//!   ([`conditions::sloped_table`]), the parts lying on the tilted top (friction 0.6 holds
//!   them at 25°).
//! - **Control** (not in the paper): the training set-up itself — installed lighting, level
//!   table, installed camera — at new places, to separate what the lighting costs from what
//!   recognition costs.
//!
//! The base set (Fig. 14) is every lighting × location × workpiece on the level table with
//! the installed camera: 9 × 6 × 8 = 432 views, also reported per time of day. The slope and scale rows (Tables 4 and 5)
//! use [`ExperimentConfig::robustness_lightings`] of the nine lightings (by default three:
//! day 1 morning, day 2 noon, day 3 evening) × locations × workpieces: 144 views per row.
//! With the control's 48 that is 1776 test views.
//!
//! # Recognition and scoring
//! Recognition gets the rendered pair, its calibration and the light calibration, nothing
//! else: the left image is binarised at a level chosen from the image itself
//! ([`settings::ThresholdRule`]: the table's median grey plus twice its spread by default;
//! Otsu's level, the paper's, splits the table instead when a part covers under 1 % of the
//! view and the light comes from one side); the pixels that rise above the table in the
//! disparity map join the bright ones ([`ExperimentConfig::support`],
//! [`ct_vision::support`]), so a part's unlit flanks, as dark as the table under a low side
//! light, stay in its silhouette; the depth histogram bins the height above the plane
//! around the part ([`ExperimentConfig::depth_binning`]), the same on a sloped table;
//! [`describe_pair`] observes every object, and the largest one is classified (each view
//! holds one part) by each feature set's network and by the factored classifier
//! ([`FACTORED`]: the section from the BOF, the top from the depth histogram; not in the
//! paper). A view counts as correct when
//! the predicted class is the workpiece laid out; a view where nothing was segmented, the
//! object had no descriptor or no category matched counts as wrong, and the report says
//! how many there were.
//!
//! The stereo search covers depths from [`ExperimentConfig::near_m`] to
//! [`ExperimentConfig::far_m`] (0.40–1.2 m by default, training and test alike), so that
//! the parts' tops under the camera 40 % closer (≈ 0.44 m away) are in range; the cell's
//! own [`super::cell::pair_config`] stops at 0.45 m.
//!
//! Views run in parallel with [`run_batch`]; each view's seed is a hash of the batch seed
//! and the view's identity (condition, lighting, location, workpiece), so the results do not
//! depend on the number of threads nor on which other views are run.

pub mod conditions;
pub mod report;
pub mod settings;

use std::collections::BTreeMap;
use std::sync::Arc;

use ct_physics::SimWorld;
use ct_render::{Renderer, StereoImages};
use ct_scene::WorldSpec;
use ct_types::sensor::{SensorConfig, SensorModel};
use ct_types::{Fnv64, GrayImage, PartKind, StereoCalibration, stream_rng};
use ct_vision::artmap::FuzzyArtmapConfig;
use ct_vision::depth::DepthBinning;
use ct_vision::descriptor::{FeatureSet, Kr16Descriptor, PairConfig, describe_pair};
use ct_vision::factored::FactoredClassifier;
use ct_vision::sfs::LightCalibration;
use ct_vision::support::SupportConfig;
use ct_vision::voting::VotingArtmap;
use serde::{Deserialize, Serialize};

use self::conditions::{
    TimeOfDay, axis_point_on_top, closer_sensor, place_in_region, sloped_table,
    time_of_day_lighting,
};
use self::report::{
    Condition, ConditionResult, FeatureRate, FeatureResult, Fig14Row, LightingCondition, Rate,
    TableRow, TimeRow, TrainingSummary, ViewResult, WorkpieceRate, paper,
};
use self::settings::ThresholdRule;
use super::cell::{calibrate_light, empty_world, render_pair, sphere_pair, training_pairs};
use crate::batch::run_batch;
use crate::error::EpisodeError;

pub use self::report::{ExperimentReport, REPORT_FORMAT};

/// What the experiment runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentConfig {
    /// Seed of everything drawn (lighting variation, places, noise).
    pub seed: u64,
    /// Test days (each has the three times of day).
    pub days: usize,
    /// Locations tested: the first `locations` of the world's regions, spread evenly.
    pub locations: usize,
    /// Table slopes of Table 4, degrees.
    pub slopes_deg: Vec<f64>,
    /// Camera approaches of Table 5, fractions of the distance (0.4 = 40 % closer).
    pub closer: Vec<f64>,
    /// Lightings used for each slope and scale row (of the `3 · days`, taken one per day and
    /// time of day first).
    pub robustness_lightings: usize,
    /// Nearest depth of the stereo search, metres.
    pub near_m: f64,
    /// Farthest depth of the stereo search, metres.
    pub far_m: f64,
    /// Physics time for a dropped part to settle before the picture, seconds.
    pub settle_s: f64,
    /// How the left image is binarised (per image, from the image alone).
    pub threshold: ThresholdRule,
    /// Camera exposure set at set-up so that the calibration sphere's brightest pixels read
    /// this grey under the installed lighting; `None` keeps the world's exposure.
    pub sphere_grey: Option<f64>,
    /// Redo the set-up calibrations (exposure and light from the sphere) under each test
    /// lighting, as an operator starting each session would; `false` keeps the installed
    /// set-up's, as the cell does between calibrations. Training is always the installed one.
    #[serde(default)]
    pub recalibrate_per_lighting: bool,
    /// Join the pixels that rise above the table in the disparity map to the grey level's
    /// objects ([`ct_vision::support`]), so unlit flanks stay in the silhouette; `None`:
    /// the grey level alone, as the paper.
    #[serde(default)]
    pub support: Option<SupportConfig>,
    /// What the depth histogram's bins span (the paper does not say; see
    /// [`ct_vision::depth::DepthBinning`]).
    #[serde(default = "height_above_local_plane")]
    pub depth_binning: DepthBinning,
    /// The Fuzzy ARTMAP networks' parameters (one network per feature set, all alike).
    #[serde(default = "FuzzyArtmapConfig::paper")]
    pub artmap: FuzzyArtmapConfig,
    /// Networks per classifier, trained on shuffled orders of the training views and voting
    /// ([`VotingArtmap`]); 1 = the paper's single network.
    #[serde(default = "default_voters")]
    pub voters: usize,
}

/// Five voters, as in Carpenter et al.'s (1992) simulations.
fn default_voters() -> usize {
    5
}

/// The cell's binning, [`super::cell::DEPTH_BINNING`] (serde's default needs a function).
fn height_above_local_plane() -> DepthBinning {
    super::cell::DEPTH_BINNING
}

impl ExperimentConfig {
    /// The paper's Table 3: 3 days × 3 times, 6 locations, slopes 5–25°, scales 10–40 %.
    pub fn paper(seed: u64) -> Self {
        Self {
            seed,
            days: 3,
            locations: 6,
            slopes_deg: vec![5.0, 10.0, 15.0, 20.0, 25.0],
            closer: vec![0.1, 0.2, 0.3, 0.4],
            robustness_lightings: 3,
            near_m: 0.40,
            far_m: 1.2,
            settle_s: 0.2,
            threshold: ThresholdRule::AboveBackground { spread: 2.0 },
            sphere_grey: Some(200.0),
            recalibrate_per_lighting: false,
            support: Some(SupportConfig::default()),
            depth_binning: height_above_local_plane(),
            artmap: FuzzyArtmapConfig::paper(),
            voters: default_voters(),
        }
    }

    /// A small run for a first look: one day, three locations, one lighting per slope and
    /// scale row (312 test views, about a sixth of [`Self::paper`]).
    pub fn quick(seed: u64) -> Self {
        Self {
            days: 1,
            locations: 3,
            robustness_lightings: 1,
            ..Self::paper(seed)
        }
    }

    /// How a pair is matched, segmented and described for a rig: the stereo search over
    /// `near_m..far_m`, the support segmentation and the depth binning of this experiment
    /// (the binarisation level is chosen per image by [`Self::threshold`]).
    pub fn pair_config(&self, calibration: &StereoCalibration) -> PairConfig {
        let mut c = PairConfig {
            support: self.support,
            ..PairConfig::for_rig(calibration, self.near_m, self.far_m)
        };
        c.descriptor.depth.binning = self.depth_binning;
        c
    }

    /// Checks the ranges.
    pub fn validate(&self, regions: usize) -> Result<(), String> {
        if self.days == 0 {
            return Err("days must be at least 1".into());
        }
        if self.voters == 0 || self.voters > 100 {
            return Err(format!("voters must be 1..=100, got {}", self.voters));
        }
        if self.locations == 0 || self.locations > regions {
            return Err(format!(
                "locations must be 1..={regions} (the world's regions), got {}",
                self.locations
            ));
        }
        if self.robustness_lightings == 0 || self.robustness_lightings > 3 * self.days {
            return Err(format!(
                "robustness_lightings must be 1..={} (3 per day), got {}",
                3 * self.days,
                self.robustness_lightings
            ));
        }
        if let Some(s) = self
            .slopes_deg
            .iter()
            .find(|s| !(s.is_finite() && (0.0..45.0).contains(*s)))
        {
            return Err(format!("slopes must be in [0, 45) degrees, got {s}"));
        }
        if let Some(c) = self
            .closer
            .iter()
            .find(|c| !(c.is_finite() && (0.0..0.9).contains(*c)))
        {
            return Err(format!("the camera can move 0 to 90 % closer, got {c}"));
        }
        let distinct =
            |v: &[u32]| v.iter().collect::<std::collections::BTreeSet<_>>().len() == v.len();
        if !distinct(
            &self
                .slopes_deg
                .iter()
                .map(|s| s.round() as u32)
                .collect::<Vec<_>>(),
        ) || !distinct(
            &self
                .closer
                .iter()
                .map(|c| (c * 100.0).round() as u32)
                .collect::<Vec<_>>(),
        ) {
            return Err(
                "slopes (whole degrees) and scales (whole percent) must be distinct".into(),
            );
        }
        if !(self.near_m.is_finite()
            && self.far_m.is_finite()
            && 0.05 < self.near_m
            && self.near_m < self.far_m)
        {
            return Err(format!(
                "the stereo depth range {}..{} m is not a range",
                self.near_m, self.far_m
            ));
        }
        if !(self.settle_s.is_finite() && (0.0..=5.0).contains(&self.settle_s)) {
            return Err(format!(
                "settle_s must be in [0, 5] s, got {}",
                self.settle_s
            ));
        }
        Ok(())
    }

    /// The lightings, day-major (index `3 · day + time`).
    fn lighting_ids(&self) -> Vec<(usize, TimeOfDay)> {
        (0..self.days)
            .flat_map(|d| TimeOfDay::ALL.map(|t| (d, t)))
            .collect()
    }

    /// The lightings of the slope and scale rows: one per day and time first (day `d` at
    /// time `(d + shift) mod 3`), as indices into [`Self::lighting_ids`].
    fn robustness_ids(&self) -> Vec<usize> {
        let mut out = Vec::new();
        for shift in 0..3 {
            for day in 0..self.days {
                out.push(3 * day + (day + shift) % 3);
            }
        }
        out.truncate(self.robustness_lightings);
        out
    }
}

/// One test view to run.
#[derive(Clone, Debug, PartialEq)]
struct TestView {
    /// Index into the plan's conditions.
    condition: usize,
    /// Index into the lightings.
    lighting: usize,
    /// Index into the world's regions.
    region: usize,
    /// Class index of the workpiece laid out.
    class: usize,
}

/// A condition's world, ready to build: the empty world with the table and camera changed.
struct ConditionWorld {
    condition: Condition,
    world: Arc<WorldSpec>,
    sensor: SensorConfig,
    /// The optical axis on the table top (x, y), and how far places are pulled toward it.
    axis_xy: [f64; 2],
    closer: f64,
}

/// What the experiment set up before its test views.
struct Setup {
    conditions: Vec<ConditionWorld>,
    lightings: Vec<LightingCondition>,
    views: Vec<TestView>,
    classes: Vec<PartKind>,
    pair_config: PairConfig,
    light: LightCalibration,
    settle_s: f64,
    /// Per lighting: the exposure factor and the light calibration recognition uses.
    sessions: Vec<Session>,
}

/// What recognition uses under one lighting.
#[derive(Clone, Debug)]
struct Session {
    /// Factor on the set-up exposure.
    exposure_factor: f64,
    /// The light calibration.
    light: LightCalibration,
}

fn fail(world: &WorldSpec, message: impl Into<String>) -> EpisodeError {
    EpisodeError::World {
        world: world.name.clone(),
        message: message.into(),
    }
}

/// The stereo sensor of `world`.
fn stereo_sensor(world: &WorldSpec) -> Result<SensorConfig, EpisodeError> {
    world
        .sensors
        .iter()
        .find(|s| matches!(s.model, SensorModel::Stereo(_)))
        .cloned()
        .ok_or_else(|| fail(world, "no stereo sensor"))
}

/// The condition worlds, lightings and test views of `config` on `world` (light calibration
/// and pair configuration still to fill in).
fn plan(
    world: &WorldSpec,
    config: &ExperimentConfig,
) -> Result<(Vec<ConditionWorld>, Vec<LightingCondition>, Vec<TestView>), EpisodeError> {
    let table = world
        .tables
        .first()
        .ok_or_else(|| fail(world, "no table"))?
        .clone();
    let regions: Vec<usize> = (0..world.regions.len())
        .filter(|&r| world.regions[r].table == 0)
        .collect();
    config
        .validate(regions.len())
        .map_err(|m| fail(world, format!("experiment: {m}")))?;
    let sensor = stereo_sensor(world)?;
    let sensor_index = world
        .sensors
        .iter()
        .position(|s| s.name == sensor.name)
        .ok_or_else(|| fail(world, "no stereo sensor"))?;
    let base = empty_world(world);
    let centre = table.world_from_top.translation.vector;
    let axis_xy = axis_point_on_top(&sensor, &table).ok_or_else(|| {
        fail(
            world,
            format!(
                "the optical axis of {:?} does not meet the table",
                sensor.name
            ),
        )
    })?;

    let level = |condition| ConditionWorld {
        condition,
        world: Arc::new(base.clone()),
        sensor: sensor.clone(),
        axis_xy,
        closer: 0.0,
    };
    let mut conditions = vec![level(Condition::Control), level(Condition::Base)];
    for &deg in &config.slopes_deg {
        let mut w = base.clone();
        w.tables[0] = sloped_table(&table, deg);
        let axis = axis_point_on_top(&sensor, &w.tables[0]).ok_or_else(|| {
            fail(
                world,
                format!("at a {deg}° slope the optical axis does not meet the table"),
            )
        })?;
        conditions.push(ConditionWorld {
            condition: Condition::Slope { deg },
            world: Arc::new(w),
            sensor: sensor.clone(),
            axis_xy: axis,
            closer: 0.0,
        });
    }
    for &closer in &config.closer {
        let moved = closer_sensor(&sensor, &table, closer).map_err(|m| fail(world, m))?;
        let mut w = base.clone();
        w.sensors[sensor_index] = moved.clone();
        conditions.push(ConditionWorld {
            condition: Condition::Scale { closer },
            world: Arc::new(w),
            sensor: moved,
            axis_xy,
            closer,
        });
    }

    let mut lightings: Vec<LightingCondition> = config
        .lighting_ids()
        .into_iter()
        .map(|(day, time)| LightingCondition {
            day: day + 1,
            time,
            clock: time.clock().to_string(),
            lighting: time_of_day_lighting(
                &world.lighting,
                [centre.x, centre.y, centre.z],
                day,
                time,
                config.seed,
            ),
            exposure_factor: 1.0,
            light_direction_in_camera: [0.0; 3],
        })
        .collect();
    // The control row's: as installed, last.
    let installed = lightings.len();
    lightings.push(LightingCondition {
        day: 0,
        time: TimeOfDay::Installed,
        clock: TimeOfDay::Installed.clock().to_string(),
        lighting: world.lighting.clone(),
        exposure_factor: 1.0,
        light_direction_in_camera: [0.0; 3],
    });
    let robustness = config.robustness_ids();
    // Locations spread evenly over the regions.
    let locations: Vec<usize> = (0..config.locations)
        .map(|i| regions[i * regions.len() / config.locations])
        .collect();
    let classes = PartKind::WORKPIECES.len();
    let mut views = Vec::new();
    for (c, cond) in conditions.iter().enumerate() {
        let lights: Vec<usize> = match cond.condition {
            Condition::Control => vec![installed],
            Condition::Base => (0..installed).collect(),
            _ => robustness.clone(),
        };
        for &lighting in &lights {
            for &region in &locations {
                for class in 0..classes {
                    views.push(TestView {
                        condition: c,
                        lighting,
                        region,
                        class,
                    });
                }
            }
        }
    }
    Ok((conditions, lightings, views))
}

/// The seed of a test view: a hash of the batch seed and the view's identity.
fn view_seed(seed: u64, condition: &Condition, view: &TestView) -> u64 {
    let mut h = Fnv64::new();
    h.write(b"kr16-recognition-view");
    h.write_u64(seed);
    h.write(condition.label().as_bytes());
    h.write_u64(view.lighting as u64);
    h.write_u64(view.region as u64);
    h.write_u64(view.class as u64);
    h.finish()
}

/// The workpiece of `view` laid out under its condition and lighting, rendered; with how far
/// the part moved while it settled (ground truth, for the report only), metres.
fn render_view(
    setup: &Setup,
    view: &TestView,
    seed: u64,
) -> Result<(StereoImages, f64), EpisodeError> {
    let cond = &setup.conditions[view.condition];
    let seed = view_seed(seed, &cond.condition, view);
    let mut world = SimWorld::build(cond.world.clone(), seed)?;
    world.set_lighting(setup.lightings[view.lighting].lighting.clone());
    let table = &cond.world.tables[0];
    let region = &cond.world.regions[view.region];
    let mut rng = stream_rng(seed, "kr16-recognition/place");
    let pose = place_in_region(table, region, cond.axis_xy, cond.closer, &mut rng);
    let kind = setup.classes[view.class];
    let id = world.add_part(kind, &pose, &format!("test_{}", kind.name()))?;
    world.step_for(setup.settle_s);
    let moved = world
        .parts()
        .into_iter()
        .find(|p| p.0 == id)
        .map(|p| (p.2.translation.vector - pose.translation.vector).norm())
        .unwrap_or(f64::NAN);
    let mut renderer = Renderer::new();
    let mut sensor = cond.sensor.clone();
    if let SensorModel::Stereo(s) = &mut sensor.model {
        s.exposure *= setup.sessions[view.lighting].exposure_factor;
    }
    let (_, pair) = render_pair(&mut renderer, &world, &sensor, seed, 3_000_000)?;
    Ok((pair, moved))
}

/// Recognition of one pair, from the images and calibrations only: the pair is matched and
/// segmented (the grey level chosen from the left image by the experiment's rule) and the
/// largest object described. Returns the number of objects seen and the descriptor, or why
/// there was none.
fn recognise(
    pair: &StereoImages,
    light: &LightCalibration,
    pair_config: &PairConfig,
    rule: &ThresholdRule,
) -> (usize, Result<Kr16Descriptor, String>) {
    let config = PairConfig {
        segment: rule.segment_config(&pair.left, &pair_config.segment),
        ..*pair_config
    };
    let observations =
        match describe_pair(&pair.left, &pair.right, &pair.calibration, light, &config) {
            Ok((_, o)) => o,
            Err(e) => return (0, Err(format!("recognition: {e}"))),
        };
    let Some(obs) = observations.iter().max_by_key(|o| o.blob.area_px) else {
        return (0, Err("no object segmented".into()));
    };
    (
        observations.len(),
        obs.descriptor
            .clone()
            .map_err(|e| format!("descriptor: {e}")),
    )
}

/// The report's name of the factored classifier's row (not in the paper; see
/// [`FactoredClassifier`]).
pub const FACTORED: &str = "BOF/Depth";

/// Renders and recognises one test view with every network; the truth is used only to name
/// the view in the result.
fn run_view(
    setup: &Setup,
    nets: &[VotingArtmap],
    factored: &FactoredClassifier,
    view: &TestView,
    config: &ExperimentConfig,
) -> ViewResult {
    let cond = &setup.conditions[view.condition];
    let mut result = ViewResult {
        condition: cond.condition.label(),
        lighting: view.lighting,
        location: setup.conditions[0].world.regions[view.region].name.clone(),
        truth: setup.classes[view.class].short_name().to_string(),
        objects_seen: 0,
        failure: None,
        predicted: vec![None; nets.len() + 1],
        settled_moved_m: 0.0,
    };
    let pair = match render_view(setup, view, config.seed) {
        Ok((p, moved)) => {
            result.settled_moved_m = moved;
            p
        }
        Err(e) => {
            result.failure = Some(format!("render: {e}"));
            return result;
        }
    };
    // Perception: the images and the calibrations only.
    let (seen, descriptor) = recognise(
        &pair,
        &setup.sessions[view.lighting].light,
        &setup.pair_config,
        &config.threshold,
    );
    result.objects_seen = seen;
    match descriptor {
        Ok(d) => {
            let name = |class: usize| setup.classes.get(class).map(|c| c.short_name().to_string());
            for (k, (net, features)) in nets.iter().zip(FeatureSet::PAPER).enumerate() {
                result.predicted[k] = net
                    .predict(&d.vector(features))
                    .ok()
                    .flatten()
                    .and_then(|p| name(p.class));
            }
            result.predicted[nets.len()] = factored.predict(&d).ok().flatten().and_then(|(c, _)| name(c));
        }
        Err(e) => result.failure = Some(e),
    }
    result
}

/// What set-up measured and trained.
struct Prepared {
    light: LightCalibration,
    pair_config: PairConfig,
    /// Training pairs (class, pair) and their descriptors, if any.
    training: Vec<(usize, StereoImages, Option<Kr16Descriptor>)>,
    nets: Vec<VotingArtmap>,
    factored: FactoredClassifier,
}

/// Calibration and training on the installed cell (level table, installed camera and
/// lighting): the light from the sphere, the training views and one network per feature set.
fn prepare(
    world: &WorldSpec,
    config: &ExperimentConfig,
    base: &Arc<WorldSpec>,
    sensor: &SensorConfig,
) -> Result<Prepared, EpisodeError> {
    let calibration = stereo_calibration(sensor)?;
    let pair_config = config.pair_config(&calibration);
    let mut renderer = Renderer::new();
    let light = calibrate_light(base, sensor, &mut renderer, config.seed)?;
    let classes = PartKind::WORKPIECES.to_vec();
    let training: Vec<(usize, StereoImages, Option<Kr16Descriptor>)> =
        training_pairs(base, sensor, &mut renderer, &classes, config.seed)?
            .into_iter()
            .map(|(class, pair)| {
                let d = recognise(&pair, &light, &pair_config, &config.threshold)
                    .1
                    .ok();
                (class, pair, d)
            })
            .collect();
    let described = training.iter().filter(|t| t.2.is_some()).count();
    if described < classes.len() {
        return Err(fail(
            world,
            format!("only {described} training views gave a descriptor"),
        ));
    }
    let mut nets = Vec::new();
    for features in FeatureSet::PAPER {
        let samples: Vec<(Vec<f32>, usize)> = training
            .iter()
            .filter_map(|(c, _, d)| d.as_ref().map(|d| (d.vector(features), *c)))
            .collect();
        let net = VotingArtmap::train(
            config.artmap,
            features.len(),
            &samples,
            config.voters,
            config.seed,
        )
        .map_err(|e| EpisodeError::Vision(e.to_string()))?;
        nets.push(net);
    }
    let described: Vec<(&Kr16Descriptor, usize)> = training
        .iter()
        .filter_map(|(c, _, d)| d.as_ref().map(|d| (d, *c)))
        .collect();
    let factored = super::cell::train_factored(config.artmap, config.voters, &classes, &described, config.seed)?;
    Ok(Prepared {
        light,
        pair_config,
        training,
        nets,
        factored,
    })
}

fn stereo_calibration(sensor: &SensorConfig) -> Result<StereoCalibration, EpisodeError> {
    match &sensor.model {
        SensorModel::Stereo(s) => Ok(s.calibration()),
        other => Err(EpisodeError::Render(format!(
            "sensor {:?} is a {} sensor, not stereo",
            sensor.name,
            other.kind_name()
        ))),
    }
}

/// Exposure set-up: the camera's exposure scaled so that the calibration sphere's
/// brightest pixels read `target` grey under the installed lighting (halved first while
/// they are clipped). Returns the world with that exposure, the exposure and the sphere's
/// grey at the installed exposure.
fn set_exposure(
    world: &WorldSpec,
    target: f64,
    seed: u64,
) -> Result<(WorldSpec, f64, f64), EpisodeError> {
    let sensor = stereo_sensor(world)?;
    let index = world
        .sensors
        .iter()
        .position(|s| s.name == sensor.name)
        .ok_or_else(|| fail(world, "no stereo sensor"))?;
    let with = |exposure: f64| {
        let mut w = empty_world(world);
        if let SensorModel::Stereo(s) = &mut w.sensors[index].model {
            s.exposure = exposure;
        }
        w
    };
    let installed = match &sensor.model {
        SensorModel::Stereo(s) => s.exposure,
        _ => return Err(fail(world, "no stereo sensor")),
    };
    let mut exposure = installed;
    let mut renderer = Renderer::new();
    let mut first = None;
    for _ in 0..8 {
        let w = Arc::new(with(exposure));
        let pair = sphere_pair(&w, &w.sensors[index], &mut renderer, seed)?;
        let grey = settings::sphere_grey(&pair.left).ok_or_else(|| {
            EpisodeError::Calibration("exposure: the calibration sphere was not segmented".into())
        })?;
        first.get_or_insert(grey);
        if grey < 250.0 {
            exposure *= target / grey.max(1.0);
            let mut out = world.clone();
            if let SensorModel::Stereo(s) = &mut out.sensors[index].model {
                s.exposure = exposure;
            }
            return Ok((out, exposure, first.unwrap_or(grey)));
        }
        exposure /= 2.0;
    }
    Err(EpisodeError::Calibration(
        "exposure: the calibration sphere stays clipped at 1/256 of the exposure".into(),
    ))
}

/// The world the experiment runs on: the exposure set up if asked, and that exposure and the
/// sphere's grey at the installed one.
fn set_up_world(
    world: &WorldSpec,
    config: &ExperimentConfig,
) -> Result<(WorldSpec, Option<(f64, f64)>), EpisodeError> {
    match config.sphere_grey {
        Some(target) => {
            let (w, e, g) = set_exposure(world, target, config.seed)?;
            Ok((w, Some((e, g))))
        }
        None => Ok((world.clone(), None)),
    }
}

/// The session of each lighting: the installed set-up's exposure and light, or (with
/// [`ExperimentConfig::recalibrate_per_lighting`]) both measured again from the sphere under
/// that lighting.
fn sessions(
    base: &WorldSpec,
    lightings: &[LightingCondition],
    light: LightCalibration,
    config: &ExperimentConfig,
    threads: usize,
) -> Result<Vec<Session>, EpisodeError> {
    if !config.recalibrate_per_lighting {
        return Ok(vec![
            Session {
                exposure_factor: 1.0,
                light
            };
            lightings.len()
        ]);
    }
    let exposure_of = |w: &WorldSpec| match stereo_sensor(w).map(|s| s.model) {
        Ok(SensorModel::Stereo(s)) => Ok(s.exposure),
        _ => Err(fail(w, "no stereo sensor")),
    };
    let installed = exposure_of(base)?;
    let one = |k: usize| -> Result<Session, EpisodeError> {
        let mut w = base.clone();
        w.lighting = lightings[k].lighting.clone();
        let w = match config.sphere_grey {
            Some(target) => set_exposure(&w, target, config.seed)?.0,
            None => w,
        };
        let sensor = stereo_sensor(&w)?;
        let light = calibrate_light(
            &Arc::new(w.clone()),
            &sensor,
            &mut Renderer::new(),
            config.seed,
        )?;
        Ok(Session {
            exposure_factor: exposure_of(&w)? / installed,
            light,
        })
    };
    run_batch(lightings.len(), threads, one, |_, _| {})
        .map_err(|m| fail(base, m))?
        .into_iter()
        .collect()
}

/// Runs the experiment of `config` on `world` with `threads` worker threads, calling
/// `progress(done, total)` as test views end.
pub fn run_experiment(
    world: &WorldSpec,
    config: &ExperimentConfig,
    threads: usize,
    mut progress: impl FnMut(usize, usize),
) -> Result<ExperimentReport, EpisodeError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| fail(world, format!("cannot start {threads} threads: {e}")))?;
    let (world, exposure) = pool.install(|| set_up_world(world, config))?;
    let world = &world;
    let (conditions, lightings, views) = plan(world, config)?;
    let base = conditions[0].world.clone();
    let sensor = conditions[0].sensor.clone();
    let prepared = pool.install(|| prepare(world, config, &base, &sensor))?;
    let sessions = sessions(&base, &lightings, prepared.light, config, threads)?;
    let setup = Setup {
        conditions,
        lightings,
        views,
        classes: PartKind::WORKPIECES.to_vec(),
        pair_config: prepared.pair_config,
        light: prepared.light,
        settle_s: config.settle_s,
        sessions,
    };
    let nets = &prepared.nets;
    let total = setup.views.len();
    let mut done = 0;
    let results = run_batch(
        total,
        threads,
        |k| run_view(&setup, nets, &prepared.factored, &setup.views[k], config),
        |_, _| {
            done += 1;
            progress(done, total);
        },
    )
    .map_err(|m| fail(world, m))?;
    let training = TrainingSummary {
        views: prepared.training.len(),
        samples: prepared.training.iter().filter(|t| t.2.is_some()).count(),
        light_direction_in_camera: setup.light.direction_in_camera,
        categories: nets
            .iter()
            .map(|n| n.categories()[0])
            .chain(prepared.factored.categories())
            .collect(),
        exposure: match &sensor.model {
            SensorModel::Stereo(s) => s.exposure,
            _ => 0.0,
        },
        sphere_grey_at_installed_exposure: exposure.map(|e| e.1),
    };
    Ok(aggregate(world, config, &setup, training, results))
}

/// Counts the views into the report.
fn aggregate(
    world: &WorldSpec,
    config: &ExperimentConfig,
    setup: &Setup,
    training: TrainingSummary,
    views: Vec<ViewResult>,
) -> ExperimentReport {
    let names: Vec<String> = setup
        .classes
        .iter()
        .map(|c| c.short_name().to_string())
        .collect();
    let feature_sets: Vec<String> = FeatureSet::PAPER
        .iter()
        .map(FeatureSet::name)
        .chain([FACTORED.to_string()])
        .collect();
    let conditions: Vec<ConditionResult> = setup
        .conditions
        .iter()
        .map(|cond| {
            let label = cond.condition.label();
            let mine: Vec<&ViewResult> = views.iter().filter(|v| v.condition == label).collect();
            let features = (0..feature_sets.len())
                .map(|f| {
                    let rate_of = |vs: &mut dyn Iterator<Item = &&ViewResult>| {
                        let (mut c, mut n) = (0, 0);
                        for v in vs {
                            n += 1;
                            c += usize::from(v.predicted[f].as_deref() == Some(v.truth.as_str()));
                        }
                        Rate::of(c, n)
                    };
                    FeatureResult {
                        features: feature_sets[f].clone(),
                        overall: rate_of(&mut mine.iter()),
                        by_workpiece: names
                            .iter()
                            .map(|w| WorkpieceRate {
                                workpiece: w.clone(),
                                rate: rate_of(&mut mine.iter().filter(|v| &v.truth == w)),
                                paper_percent: None,
                            })
                            .collect(),
                    }
                })
                .collect();
            ConditionResult {
                condition: cond.condition,
                label,
                views: mine.len(),
                no_object: mine
                    .iter()
                    .filter(|v| {
                        v.failure
                            .as_deref()
                            .is_some_and(|f| !f.starts_with("descriptor"))
                    })
                    .count(),
                no_descriptor: mine
                    .iter()
                    .filter(|v| {
                        v.failure
                            .as_deref()
                            .is_some_and(|f| f.starts_with("descriptor"))
                    })
                    .count(),
                max_settled_moved_m: mine.iter().map(|v| v.settled_moved_m).fold(0.0, f64::max),
                features,
            }
        })
        .collect();
    let full = FeatureSet::PAPER.len() - 1;
    let fig14 = conditions
        .iter()
        .find(|c| c.condition == Condition::Base)
        .map(|b| {
            b.features
                .iter()
                .zip(paper::FIG14)
                .map(|(f, p)| Fig14Row {
                    features: f.features.clone(),
                    rate: f.overall,
                    paper_percent: p,
                })
                .collect()
        })
        .unwrap_or_default();
    let factored = feature_sets.len() - 1;
    let table_row = |c: &ConditionResult, f: usize, paper_row: Option<([f64; 8], f64)>| TableRow {
        overall: c.features[f].overall,
        paper_average_percent: paper_row.map(|r| r.1),
        by_workpiece: c.features[f]
            .by_workpiece
            .iter()
            .enumerate()
            .map(|(i, w)| WorkpieceRate {
                paper_percent: paper_row.map(|r| r.0[i]),
                ..w.clone()
            })
            .collect(),
    };
    let (mut by_slope, mut by_scale) = (BTreeMap::new(), BTreeMap::new());
    let (mut factored_by_slope, mut factored_by_scale) = (BTreeMap::new(), BTreeMap::new());
    for c in &conditions {
        match c.condition {
            Condition::Slope { deg } => {
                let key = deg.round() as u32;
                by_slope.insert(key, table_row(c, full, paper::row(&paper::TABLE4, key)));
                factored_by_slope
                    .insert(key, table_row(c, factored, paper::row(&paper::TABLE4, key)));
            }
            Condition::Scale { closer } => {
                let key = (closer * 100.0).round() as u32;
                by_scale.insert(key, table_row(c, full, paper::row(&paper::TABLE5, key)));
                factored_by_scale
                    .insert(key, table_row(c, factored, paper::row(&paper::TABLE5, key)));
            }
            Condition::Base | Condition::Control => {}
        }
    }
    let base_views: Vec<&ViewResult> = views
        .iter()
        .filter(|v| v.condition == Condition::Base.label())
        .collect();
    let base_by_time = TimeOfDay::ALL
        .iter()
        .map(|&time| {
            let at: Vec<&&ViewResult> = base_views
                .iter()
                .filter(|v| {
                    setup
                        .lightings
                        .get(v.lighting)
                        .is_some_and(|l| l.time == time)
                })
                .collect();
            let features = feature_sets
                .iter()
                .enumerate()
                .map(|(f, name)| FeatureRate {
                    features: name.clone(),
                    rate: Rate::of(
                        at.iter()
                            .filter(|v| v.predicted[f].as_deref() == Some(v.truth.as_str()))
                            .count(),
                        at.len(),
                    ),
                })
                .collect();
            TimeRow { time, features }
        })
        .filter(|r: &TimeRow| r.features.first().is_some_and(|f| f.rate.total > 0))
        .collect();
    let lightings = setup
        .lightings
        .iter()
        .zip(&setup.sessions)
        .map(|(l, s)| LightingCondition {
            exposure_factor: s.exposure_factor,
            light_direction_in_camera: s.light.direction_in_camera,
            ..l.clone()
        })
        .collect();
    ExperimentReport {
        format: REPORT_FORMAT.to_string(),
        world: world.name.clone(),
        config: config.clone(),
        workpieces: names,
        feature_sets,
        training,
        lightings,
        conditions,
        fig14,
        base_by_time,
        full_vector_by_slope: by_slope,
        full_vector_by_scale: by_scale,
        factored_by_slope,
        factored_by_scale,
        views,
    }
}

/// A labelled stereo pair exported from the twin.
#[derive(Clone, Debug)]
pub struct LabelledPair {
    /// The workpiece shown.
    pub kind: PartKind,
    /// A file-name stem unique within the export.
    pub name: String,
    /// The rectified pair.
    pub pair: StereoImages,
}

/// Views of the experiment as a real cell's operator would collect them: the calibration,
/// the sphere image, the training pairs and some test pairs.
#[derive(Clone, Debug)]
pub struct ViewExport {
    /// The rig's calibration.
    pub calibration: StereoCalibration,
    /// The light measured from the sphere image.
    pub light: LightCalibration,
    /// Left image of the calibration sphere.
    pub sphere_left: GrayImage,
    /// The training views.
    pub training: Vec<LabelledPair>,
    /// Test views of the base set, spread over lightings, locations and workpieces.
    pub test: Vec<LabelledPair>,
}

/// Renders the training views and `test_views` base-set test views of `config`'s experiment
/// on `world` (the same images the experiment sees), for the `vision` commands.
pub fn export_views(
    world: &WorldSpec,
    config: &ExperimentConfig,
    test_views: usize,
    threads: usize,
) -> Result<ViewExport, EpisodeError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| fail(world, format!("cannot start {threads} threads: {e}")))?;
    // How many test views there are is known before anything is rendered: refuse more.
    let (planned_conditions, _, planned) = plan(world, config)?;
    let available = planned.iter().filter(|v| planned_conditions[v.condition].condition == Condition::Base).count();
    if test_views > available {
        return Err(fail(world, format!("{test_views} test views asked for, but the experiment's base set holds {available} (--test-views at most {available})")));
    }
    let (world, _) = pool.install(|| set_up_world(world, config))?;
    let world = &world;
    let (conditions, lightings, views) = plan(world, config)?;
    let base = conditions[0].world.clone();
    let sensor = conditions[0].sensor.clone();
    let prepared = pool.install(|| prepare(world, config, &base, &sensor))?;
    let sphere = pool.install(|| sphere_pair(&base, &sensor, &mut Renderer::new(), config.seed))?;
    let sessions = sessions(&base, &lightings, prepared.light, config, threads)?;
    let setup = Setup {
        conditions,
        lightings,
        views,
        classes: PartKind::WORKPIECES.to_vec(),
        pair_config: prepared.pair_config,
        light: prepared.light,
        settle_s: config.settle_s,
        sessions,
    };
    let base_views: Vec<&TestView> = setup
        .views
        .iter()
        .filter(|v| setup.conditions[v.condition].condition == Condition::Base)
        .collect();
    let n = test_views.min(base_views.len());
    // Consecutive base views cycle through the workpieces; stride over lightings and places.
    let picked: Vec<&TestView> = (0..n)
        .map(|i| base_views[(i * base_views.len() / n.max(1) + i) % base_views.len()])
        .collect();
    let rendered = run_batch(
        picked.len(),
        threads,
        |k| render_view(&setup, picked[k], config.seed),
        |_, _| {},
    )
    .map_err(|m| fail(world, m))?;
    let mut test = Vec::new();
    for (k, (view, pair)) in picked.iter().zip(rendered).enumerate() {
        let kind = setup.classes[view.class];
        let l = &setup.lightings[view.lighting];
        test.push(LabelledPair {
            kind,
            name: format!(
                "test{k:03}_day{}_{}_{}",
                l.day,
                l.time.name(),
                setup.conditions[0].world.regions[view.region].name
            ),
            pair: pair?.0,
        });
    }
    let mut count = BTreeMap::new();
    let training = prepared
        .training
        .into_iter()
        .map(|(class, pair, _)| {
            let kind = setup.classes[class];
            let k = count.entry(class).or_insert(0);
            *k += 1;
            LabelledPair {
                kind,
                name: format!("train{k}"),
                pair,
            }
        })
        .collect();
    Ok(ViewExport {
        calibration: stereo_calibration(&sensor)?,
        light: setup.light,
        sphere_left: sphere.left,
        training,
        test,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_plan_has_the_papers_counts() {
        let c = ExperimentConfig::paper(1);
        assert_eq!(c.lighting_ids().len(), 9);
        // One lighting per day and per time of day first.
        assert_eq!(c.robustness_ids(), vec![0, 4, 8]);
        let all = ExperimentConfig {
            robustness_lightings: 9,
            ..c.clone()
        };
        let mut ids = all.robustness_ids();
        ids.sort_unstable();
        assert_eq!(ids, (0..9).collect::<Vec<_>>());
        assert!(c.validate(6).is_ok());
        assert!(c.validate(5).is_err());
        assert!(
            ExperimentConfig {
                slopes_deg: vec![45.0],
                ..c.clone()
            }
            .validate(6)
            .is_err()
        );
        assert!(
            ExperimentConfig {
                closer: vec![0.1, 0.104],
                ..c.clone()
            }
            .validate(6)
            .is_err()
        );
        assert!(
            ExperimentConfig {
                robustness_lightings: 10,
                ..c
            }
            .validate(6)
            .is_err()
        );
    }

    #[test]
    fn view_seeds_depend_on_the_view_only() {
        let v = TestView {
            condition: 3,
            lighting: 2,
            region: 1,
            class: 5,
        };
        let other_index = TestView {
            condition: 7,
            ..v.clone()
        };
        let a = view_seed(9, &Condition::Slope { deg: 10.0 }, &v);
        // The condition counts by what it is, not by where it is in the list.
        assert_eq!(
            a,
            view_seed(9, &Condition::Slope { deg: 10.0 }, &other_index)
        );
        assert_ne!(a, view_seed(9, &Condition::Slope { deg: 15.0 }, &v));
        assert_ne!(a, view_seed(10, &Condition::Slope { deg: 10.0 }, &v));
        assert_ne!(
            a,
            view_seed(
                9,
                &Condition::Slope { deg: 10.0 },
                &TestView { class: 4, ..v }
            )
        );
    }
}
