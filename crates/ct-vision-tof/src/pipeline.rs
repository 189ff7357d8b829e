//! The whole frame (paper Fig. 1): depth stage, then the fusion stage when RANSAC finds no
//! cylinder.
//!
//! 1. Points measured within `max_range_m` along their rays (the arm's reach) with a
//!    confidence of at least `min_confidence`.
//! 2. Normals from the k nearest neighbours.
//! 3. The belt (RANSAC plane with consistent normals), its box, and the points inside it
//!    removed.
//! 4. RANSAC cylinder of the known radius on what is left. Found: the target, source
//!    [`TargetSource::Ransac`]; the fusion stage is skipped unless `always_segment` is set.
//! 5. Otherwise the grey image with the removed points zeroed, region growing from seeds in
//!    the depth clusters, features per region and, with a classifier, its score. The region
//!    scored highest above the classifier's threshold is the target, source
//!    [`TargetSource::Fusion`]: a circle of the known radius fitted to its points across the
//!    belt normal, standing on the belt, up to its highest point.
//!
//! Between steps 4 and 5, with a previous target from the caller
//! ([`TofPipeline::perceive_tracking`]) and no cylinder accepted: a rejected candidate where
//! that target stood, rejected only for what the hovering hand hides, with the arm near it,
//! continues it, source [`TargetSource::Tracked`] (see [`crate::track`]); the fusion stage is
//! then skipped.
//!
//! **Bad input.** A frame of the wrong size, non-finite values or a distance beyond the
//! calibration's ambiguity range is an error. An empty or saturated frame (no pixel measured,
//! all confidence 0) is not: it gives a scene with no points, no belt, no target and no
//! regions.

use serde::{Deserialize, Serialize};

use crate::belt::{BeltBox, BeltConfig, find_belt, outside_box};
use crate::classifier::TargetClassifier;
use crate::cloud::PointCloud;
use crate::cylinder::{CylinderConfig, RejectedCandidate, ransac_cylinder};
use crate::error::{Result, TofVisionError, check_range};
use crate::features::{FeatureConfig, RsdConfig, region_features};
use crate::frame::{Rays, TofCalibration, TofFrame};
use crate::geom::{add_scaled, basis, circle_known_radius, dot, unit};
use crate::normals::{NeighbourSearch, NormalConfig, Normals, estimate_normals};
use crate::objects::{BeltObject, ObjectConfig, objects_on_belt};
use crate::plane::PlaneConfig;
use crate::segment::{Region, SegmentConfig, grey_image, grow_regions};
use crate::self_filter::{BodySphere, outside_body};
use crate::track::{TrackConfig, continue_track};

/// Every setting of the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TofPipelineConfig {
    /// The global threshold: the arm's reach along each ray from the camera, metres.
    pub max_range_m: f64,
    /// Pixels below this confidence are dropped with the unreachable ones.
    pub min_confidence: f64,
    /// Normal estimation.
    pub normals: NormalConfig,
    /// The belt and its box.
    pub belt: BeltConfig,
    /// The RANSAC cylinder (the target's radius).
    pub cylinder: CylinderConfig,
    /// Grey image and region growing.
    pub segment: SegmentConfig,
    /// Region features when no classifier is given (a classifier brings its own).
    pub features: FeatureConfig,
    /// Run the fusion stage even when RANSAC found the target (to report every region).
    pub always_segment: bool,
    /// Points within this of the robot's own body spheres (given per frame, see
    /// [`crate::self_filter`]) are removed before anything else; below zero, none are.
    pub self_filter_margin_m: f64,
    /// The objects on the belt, boxed for the controller (see [`crate::objects`]).
    #[serde(default)]
    pub objects: ObjectConfig,
    /// The target kept through the hand's occlusion (see [`crate::track`]).
    #[serde(default)]
    pub track: TrackConfig,
}

impl TofPipelineConfig {
    /// Settings for the Meka conveyor cell: the SR4000 on the trunk about 0.8 m from the belt,
    /// the 3 cm target cylinder. See the crate docs for how they were chosen.
    pub fn meka_conveyor() -> Self {
        Self {
            max_range_m: 1.1,
            min_confidence: 0.2,
            normals: NormalConfig {
                k: 16,
                search: NeighbourSearch::Grid { half_window: 2 },
            },
            belt: BeltConfig {
                plane: PlaneConfig {
                    distance_m: 0.02,
                    normal_angle_deg: 25.0,
                    max_iterations: 300,
                    probability: 0.999,
                    min_inliers: 300,
                    score_stride: 1,
                    score_with_normals: false,
                    seed: 1,
                },
                footprint_margin_m: 0.03,
                clearance_above_m: 0.015,
                min_depth_m: 0.03,
                max_depth_m: 1.0,
                removal_tolerance_m: 0.01,
            },
            cylinder: CylinderConfig {
                radius_m: 0.03,
                inlier_band_m: 0.005,
                normal_angle_deg: 30.0,
                centre_agreement_m: 0.01,
                pair_window_px: 6,
                max_iterations: 400,
                probability: 0.999,
                min_inliers: 60,
                min_height_m: 0.08,
                max_height_m: 0.135,
                radius_tolerance_m: 0.0025,
                max_axis_tilt_deg: 15.0,
                min_surface_fraction: 0.6,
                max_points_above: 0.1,
                min_arc_deg: 80.0,
                border_px: 2,
                upright_on_belt: true,
                max_candidates: 4,
                seed: 2,
            },
            segment: SegmentConfig {
                grey_full_scale: 2.0,
                grey_threshold: 100,
                cluster_jump_m: 0.02,
                min_region_pixels: 30,
            },
            features: FeatureConfig {
                rsd: RsdConfig {
                    radius_m: 0.03,
                    subdivisions: 5,
                    plane_radius_m: 0.2,
                    window_px: 10,
                },
                rsd_points: 8,
                glcm_levels: 16,
            },
            always_segment: false,
            self_filter_margin_m: 0.015,
            objects: ObjectConfig::default(),
            track: TrackConfig::default(),
        }
    }

    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "max_range_m",
            self.max_range_m,
            0.01..=100.0,
            "a reach between 1 cm and 100 m",
        )?;
        check_range(
            "min_confidence",
            self.min_confidence,
            0.0..=1.0,
            "a confidence in [0, 1]",
        )?;
        check_range(
            "self_filter_margin_m",
            self.self_filter_margin_m,
            -1.0..=0.2,
            "a margin up to 20 cm (below zero: no self-filtering)",
        )?;
        self.normals.validate()?;
        self.belt.validate()?;
        self.cylinder.validate()?;
        self.segment.validate()?;
        self.objects.validate()?;
        self.track.validate()?;
        self.features.validate()
    }
}

/// How many points each step kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CloudStats {
    /// Pixels with a measurement (distance > 0).
    pub measured_pixels: usize,
    /// Points within reach and confident enough (the robot's own body removed).
    pub within_reach: usize,
    /// Points within reach removed as the robot's own body.
    #[serde(default)]
    pub own_body: usize,
    /// Of those, points with a normal.
    pub oriented: usize,
    /// Points left after the belt box was removed.
    pub after_belt: usize,
}

/// Which stage found the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetSource {
    /// The RANSAC cylinder on the depth data.
    Ransac,
    /// A region classified as the target by the feature-fusion MLP.
    Fusion,
    /// A RANSAC candidate where the caller's previous target stood, rejected only for what
    /// the hand hovering over it hides (see [`crate::track`]).
    Tracked,
}

/// The located target, in the camera frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Centre of gravity, metres.
    pub centre: [f64; 3],
    /// Unit axis (up, away from the belt).
    pub axis: [f64; 3],
    /// Radius, metres (the known one).
    pub radius_m: f64,
    /// Height, metres (from the belt to the highest point).
    pub height_m: f64,
    /// Which stage found it.
    pub source: TargetSource,
    /// Points it was fitted to (RANSAC inliers or the region's points).
    pub points: usize,
    /// Fusion: the classifier's score.
    pub score: Option<f64>,
    /// Fusion: index of the region in [`TofScene::regions`].
    pub region: Option<usize>,
}

/// What a region was classified as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegionClass {
    /// The target (TG).
    Target,
    /// Anything else: the hand or arm, a look-alike (NTG).
    NonTarget,
}

/// One grown region and its features.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionResult {
    /// Pixel count.
    pub pixels: usize,
    /// Seed pixel `(u, v)`.
    pub seed: [u32; 2],
    /// Pixel bounding box `[u_min, v_min, u_max, v_max]`.
    pub bbox_px: [u32; 4],
    /// Centroid of its points, camera frame, metres.
    pub centroid: [f64; 3],
    /// Raw features: size, entropy, minimum radii.
    pub features: Vec<f64>,
    /// Class, when a classifier was given.
    pub class: Option<RegionClass>,
    /// Classifier output, when a classifier was given.
    pub score: Option<f64>,
}

/// Everything perception says about one frame (serialisable; no timings).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TofScene {
    /// Points kept by each step.
    pub cloud: CloudStats,
    /// The conveyor belt and its box (the obstacle).
    pub belt: Option<BeltBox>,
    /// The target.
    pub target: Option<Target>,
    /// Cylinder candidates RANSAC rejected (look-alikes, the hand).
    pub cylinder_rejections: Vec<RejectedCandidate>,
    /// Regions of the fusion stage (empty when RANSAC found the target, unless
    /// `always_segment`).
    pub regions: Vec<RegionResult>,
    /// The objects standing on the belt, the target's among them (empty without a belt).
    #[serde(default)]
    pub objects: Vec<BeltObject>,
}

/// The outputs of the depth stage, kept for the fusion stage and for training.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthStage {
    /// Points within reach.
    pub cloud: PointCloud,
    /// Their normals.
    pub normals: Normals,
    /// The belt.
    pub belt: Option<BeltBox>,
    /// Points left after the belt box.
    pub rest: PointCloud,
    /// Their normals.
    pub rest_normals: Normals,
    /// Pixels measured at all.
    pub measured_pixels: usize,
    /// Points within reach removed as the robot's own body.
    pub own_body: usize,
}

/// A pipeline for one camera: the calibration's rays computed once.
#[derive(Clone, Debug)]
pub struct TofPipeline {
    calib: TofCalibration,
    rays: Rays,
    cfg: TofPipelineConfig,
    classifier: Option<TargetClassifier>,
}

impl TofPipeline {
    /// Validates the calibration, the settings and the classifier.
    pub fn new(
        calib: &TofCalibration,
        cfg: &TofPipelineConfig,
        classifier: Option<&TargetClassifier>,
    ) -> Result<Self> {
        calib.validate()?;
        cfg.validate()?;
        if let Some(c) = classifier {
            c.validate()?;
        }
        Ok(Self {
            calib: *calib,
            rays: Rays::new(calib),
            cfg: *cfg,
            classifier: classifier.cloned(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &TofPipelineConfig {
        &self.cfg
    }

    /// The calibration's rays, one per pixel.
    pub fn rays(&self) -> &Rays {
        &self.rays
    }

    /// The features the fusion stage computes: the classifier's, else the settings'.
    pub fn feature_config(&self) -> FeatureConfig {
        self.classifier
            .as_ref()
            .map_or(self.cfg.features, |c| c.features)
    }

    /// Steps 1–3: cloud within reach, normals, belt and its removal.
    pub fn depth_stage(&self, frame: &TofFrame) -> Result<DepthStage> {
        self.depth_stage_excluding(frame, &[])
    }

    /// [`TofPipeline::depth_stage`] with the robot's own `body` (camera frame) removed from the
    /// cloud first.
    pub fn depth_stage_excluding(
        &self,
        frame: &TofFrame,
        body: &[BodySphere],
    ) -> Result<DepthStage> {
        frame.validate(&self.calib)?;
        let cfg = &self.cfg;
        let measured_pixels = frame
            .distance
            .as_slice()
            .iter()
            .filter(|d| **d > 0.0)
            .count();
        let cloud = PointCloud::from_frame(
            frame,
            &self.rays,
            cfg.max_range_m as f32,
            cfg.min_confidence as f32,
        );
        let keep = outside_body(&cloud, body, cfg.self_filter_margin_m);
        let own_body = keep.iter().filter(|k| !**k).count();
        let cloud = if own_body > 0 {
            cloud.subset(&keep)
        } else {
            cloud
        };
        let normals = estimate_normals(&cloud, &cfg.normals)?;
        let belt = find_belt(&cloud, &normals, &cfg.belt)?;
        let (rest, rest_normals) = match &belt {
            Some(b) => {
                let keep = outside_box(&cloud, b, cfg.belt.removal_tolerance_m);
                (cloud.subset(&keep), normals.subset(&keep))
            }
            None => (cloud.clone(), normals.clone()),
        };
        Ok(DepthStage {
            cloud,
            normals,
            belt,
            rest,
            rest_normals,
            measured_pixels,
            own_body,
        })
    }

    /// Step 5 without the classifier: the grey image, the regions and their features.
    pub fn regions(
        &self,
        frame: &TofFrame,
        depth: &DepthStage,
    ) -> (ct_types::Image<u8>, Vec<Region>, Vec<Vec<f64>>) {
        let grey = grey_image(frame, &depth.rest, &self.cfg.segment);
        let regions = grow_regions(&grey, &depth.rest, &self.cfg.segment);
        let fc = self.feature_config();
        let features = regions
            .iter()
            .map(|r| region_features(&grey, &depth.rest, &depth.rest_normals, r, &fc))
            .collect();
        (grey, regions, features)
    }

    /// The whole frame.
    pub fn perceive(&self, frame: &TofFrame) -> Result<TofScene> {
        self.perceive_excluding(frame, &[])
    }

    /// The whole frame with the robot's own `body` (spheres in the camera frame, from its
    /// joint readings and the camera-to-robot calibration) removed from the cloud first.
    pub fn perceive_excluding(&self, frame: &TofFrame, body: &[BodySphere]) -> Result<TofScene> {
        self.perceive_tracking(frame, body, None)
    }

    /// [`TofPipeline::perceive_excluding`] with a `previous` target (the caller's memory),
    /// which a candidate the hand spoils may continue (between steps 4 and 5).
    pub fn perceive_tracking(
        &self,
        frame: &TofFrame,
        body: &[BodySphere],
        previous: Option<&Target>,
    ) -> Result<TofScene> {
        let depth = self.depth_stage_excluding(frame, body)?;
        let cfg = &self.cfg;
        let plane = depth.belt.as_ref().map(|b| b.plane);
        let search = ransac_cylinder(
            &depth.rest,
            &depth.rest_normals,
            plane.as_ref(),
            &cfg.cylinder,
        )?;
        let mut target = search.found.as_ref().map(|f| Target {
            centre: f.centre,
            axis: f.axis,
            radius_m: f.radius_m,
            height_m: f.height_m,
            source: TargetSource::Ransac,
            points: f.inliers.len(),
            score: None,
            region: None,
        });
        if target.is_none()
            && let (Some(prev), Some(belt)) = (previous, &depth.belt)
        {
            target = continue_track(
                prev,
                &search.rejected,
                belt,
                body,
                &cfg.cylinder,
                &cfg.track,
            );
        }
        let objects = match &depth.belt {
            Some(b) => objects_on_belt(&depth.rest, b, &cfg.objects)?,
            None => Vec::new(),
        };
        let mut regions = Vec::new();
        if target.is_none() || cfg.always_segment {
            let (_, grown, features) = self.regions(frame, &depth);
            let w = depth.rest.width();
            let mut best: Option<(f64, usize)> = None;
            for (k, (r, f)) in grown.iter().zip(features).enumerate() {
                let score = self.classifier.as_ref().map(|c| c.score(&f)).transpose()?;
                let class = self.classifier.as_ref().zip(score).map(|(c, s)| {
                    if s > c.threshold {
                        RegionClass::Target
                    } else {
                        RegionClass::NonTarget
                    }
                });
                if class == Some(RegionClass::Target)
                    && best.is_none_or(|(s, _)| score.unwrap_or(0.0) > s)
                {
                    best = Some((score.unwrap_or(0.0), k));
                }
                let ids = r
                    .pixels
                    .iter()
                    .map(|&p| depth.rest.index_of_pixel()[p as usize] as usize);
                let centroid = depth.rest.centroid(ids).unwrap_or([0.0; 3]);
                let (us, vs) = (
                    r.pixels.iter().map(|&p| p % w as u32),
                    r.pixels.iter().map(|&p| p / w as u32),
                );
                let bbox_px = [
                    us.clone().min().unwrap_or(0),
                    vs.clone().min().unwrap_or(0),
                    us.max().unwrap_or(0),
                    vs.max().unwrap_or(0),
                ];
                regions.push(RegionResult {
                    pixels: r.pixels.len(),
                    seed: [r.seed % w as u32, r.seed / w as u32],
                    bbox_px,
                    centroid,
                    features: f,
                    class,
                    score,
                });
            }
            if target.is_none()
                && let Some((score, k)) = best
            {
                target = fusion_target(&depth, &grown[k], cfg.cylinder.radius_m).map(|mut t| {
                    t.score = Some(score);
                    t.region = Some(k);
                    t
                });
            }
        }
        Ok(TofScene {
            cloud: CloudStats {
                measured_pixels: depth.measured_pixels,
                within_reach: depth.cloud.len(),
                own_body: depth.own_body,
                oriented: (0..depth.normals.x.len())
                    .filter(|&i| depth.normals.is_valid(i))
                    .count(),
                after_belt: depth.rest.len(),
            },
            belt: depth.belt,
            target,
            cylinder_rejections: search.rejected,
            regions,
            objects,
        })
    }
}

/// The target located from a region's points: across the belt normal (or the camera's image
/// up without a belt) a circle of the known radius, started behind the points along the mean
/// viewing ray; standing on the belt up to the highest point.
fn fusion_target(depth: &DepthStage, region: &Region, radius_m: f64) -> Option<Target> {
    let pts: Vec<[f64; 3]> = region
        .pixels
        .iter()
        .map(|&p| depth.rest.index_of_pixel()[p as usize])
        .map(|i| depth.rest.point(i as usize).map(f64::from))
        .collect();
    let centroid = {
        let s = pts
            .iter()
            .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
        s.map(|v| v / pts.len().max(1) as f64)
    };
    let axis = depth
        .belt
        .as_ref()
        .map_or([0.0, -1.0, 0.0], |b| b.plane.normal);
    let (b1, b2) = basis(axis);
    let view = unit(centroid)?;
    let start3 = add_scaled(centroid, radius_m, view);
    let q: Vec<[f64; 2]> = pts.iter().map(|p| [dot(*p, b1), dot(*p, b2)]).collect();
    let c = circle_known_radius(&q, radius_m, [dot(start3, b1), dot(start3, b2)])?;
    let ts: Vec<f64> = pts.iter().map(|p| dot(*p, axis)).collect();
    let top = ts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let low = ts.iter().copied().fold(f64::INFINITY, f64::min);
    let t_mid = dot(centroid, axis);
    let origin = [0, 1, 2].map(|k| c[0] * b1[k] + c[1] * b2[k] + t_mid * axis[k]);
    let bottom = match &depth.belt {
        Some(b) => {
            let denom = dot(b.plane.normal, axis);
            (t_mid - b.plane.distance(origin) / denom).min(low)
        }
        None => low,
    };
    let centre = add_scaled(origin, 0.5 * (bottom + top) - t_mid, axis);
    Some(Target {
        centre,
        axis,
        radius_m,
        height_m: top - bottom,
        source: TargetSource::Fusion,
        points: pts.len(),
        score: None,
        region: None,
    })
}

/// The whole frame (see the module docs): `perceive(frame, calib, classifier, cfg)` is
/// `TofPipeline::new(calib, cfg, classifier)?.perceive(frame)`; build a [`TofPipeline`] once
/// to reuse the rays of a distorted calibration.
pub fn perceive(
    frame: &TofFrame,
    calib: &TofCalibration,
    classifier: Option<&TargetClassifier>,
    cfg: &TofPipelineConfig,
) -> Result<TofScene> {
    TofPipeline::new(calib, cfg, classifier)?.perceive(frame)
}

impl TofScene {
    /// The scene as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses a scene written by [`TofScene::to_json`].
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| TofVisionError::Json {
            what: "tof scene",
            message: e.to_string(),
        })
    }
}
