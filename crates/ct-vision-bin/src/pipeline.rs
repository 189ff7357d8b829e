//! One capture, end to end: depth → segmentation image → ISEF → linking → regions → per
//! region: plane, alignment, features → topmost test → match → PCA angle.
//!
//! **Ports.** [`perceive`] takes the near- and far-focused images, the segmentation image
//! (see the seam below), the sensor's [`BinModels`] and a [`BinPipelineConfig`]; it returns a
//! [`BinScene`]: every intermediate stage, a [`SurfaceResult`] per region and the
//! [`RecognisedPart`]s, nearest to the camera first. The back half alone is
//! [`interpret_regions`] (a depth map and a region map in, surfaces and parts out).
//!
//! **Refusal, not a guess.** A region becomes a part only if every step succeeds: it is big
//! enough and does not touch the image border, its plane fits, it fits the mask window, it
//! passes the topmost test (as in the paper, only surfaces that pass it are matched), its
//! nearest model face is within the rejection distance and not ambiguous, and its face has an
//! eigenspace. Every other region's [`SurfaceStatus`] says
//! where it stopped.
//!
//! **Pose.** [`RecognisedPart::camera_from_face`] is the face's frame in the camera frame:
//! origin at the face's centroid, `+z` into the part (along `−N̂`), `+x`/`+y` those of the
//! face's training view at angle 0 rotated by the z angle. A cell turns it into a part pose
//! with the transform from the face's training view to the part frame (known when it renders
//! the training views), and must treat the z angle as defined modulo `2π/symmetry_order`.
//!
//! **Determinism.** Regions are processed in parallel (rayon) and collected in label order;
//! nothing depends on the thread count.

use ct_types::{CameraIntrinsics, GrayImage, Iso3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::crop::check_sizes;
use crate::database::{Match, ModelDatabase};
use crate::dfd::{DfdCalibration, DfdConfig, depth_from_defocus};
use crate::features::{MacroFeatures, macro_features};
use crate::plane::{AlignedSurface, PlaneConfig, PlaneFit, fit_region, rasterise};
use crate::pose::{AngleEstimate, Eigenspace};
use crate::segmentation::{Segmentation, SegmentationConfig, segment};
use crate::topmost::{Occlusion, TopmostConfig, occlusion_checked};
use crate::{BinVisionError, DepthMap, EdgeMap, Region, RegionMap, Result};

/// Version of the models file.
pub const MODELS_FORMAT: u32 = 1;

/// Which regions are matched, and how strictly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MatchConfig {
    /// Regions with fewer pixels are not considered.
    pub min_region_px: usize,
    /// Regions touching the image border are not considered (not closed by edges there).
    pub skip_border_regions: bool,
    /// Overrides the database's rejection distance (z units).
    pub max_distance: Option<f64>,
    /// Ambiguous matches are refused.
    pub refuse_ambiguous: bool,
}

impl Default for MatchConfig {
    fn default() -> Self {
        Self { min_region_px: 150, skip_border_regions: true, max_distance: None, refuse_ambiguous: true }
    }
}

impl MatchConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.max_distance
            && !(d.is_finite() && d > 0.0)
        {
            return Err(BinVisionError::Config { field: "matching.max_distance", value: d.to_string(), expected: "a finite number > 0" });
        }
        Ok(())
    }
}

/// Every tunable of one capture's perception.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BinPipelineConfig {
    /// Depth from defocus.
    pub dfd: DfdConfig,
    /// Segmentation: the stripe-free intensity image, ISEF edges, edge linking, closed
    /// regions.
    pub segmentation: SegmentationConfig,
    /// Plane fit and aligned mask.
    pub plane: PlaneConfig,
    /// Topmost test.
    pub topmost: TopmostConfig,
    /// Matching.
    pub matching: MatchConfig,
}

impl BinPipelineConfig {
    /// Checks the back half's parameters (the front half's are checked by its stages).
    pub fn validate(&self) -> Result<()> {
        self.segmentation.intensity.validate()?;
        self.segmentation.link.validate()?;
        self.plane.validate()?;
        self.topmost.validate()?;
        self.matching.validate()
    }

    /// A configuration from JSON; unknown fields are errors, missing ones take defaults.
    pub fn from_json(json: &str) -> Result<Self> {
        let c: Self =
            serde_json::from_str(json).map_err(|e| BinVisionError::Json { what: "pipeline configuration", message: e.to_string() })?;
        c.validate()?;
        Ok(c)
    }
}

/// The recognition models: the feature database and the eigenspaces of the faces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecognitionModels {
    /// Macro features of every face of every part.
    pub database: ModelDatabase,
    /// One eigenspace per `(class, face)` whose z-rotation can be estimated.
    pub eigenspaces: Vec<Eigenspace>,
}

impl RecognitionModels {
    /// Checks the models: the database, every eigenspace, no `(class, face)` twice, and every
    /// eigenspace's face in the database.
    pub fn new(database: ModelDatabase, eigenspaces: Vec<Eigenspace>) -> Result<Self> {
        let m = Self { database, eigenspaces };
        m.check_eigenspaces()?;
        Ok(m)
    }

    fn check_eigenspaces(&self) -> Result<()> {
        for (i, e) in self.eigenspaces.iter().enumerate() {
            e.validate()?;
            if self.eigenspaces[..i].iter().any(|o| o.class() == e.class() && o.face() == e.face()) {
                return Err(BinVisionError::Model(format!("two eigenspaces for {}/{}", e.class(), e.face())));
            }
            if self.database.face_mean(e.class(), e.face()).is_none() {
                return Err(BinVisionError::Model(format!("eigenspace {}/{} has no face in the database", e.class(), e.face())));
            }
        }
        Ok(())
    }

    /// The eigenspace of `class`'s face `face`.
    pub fn eigenspace(&self, class: &str, face: &str) -> Option<&Eigenspace> {
        self.eigenspaces.iter().find(|e| e.class() == class && e.face() == face)
    }

    /// The models as JSON.
    pub fn to_json(&self) -> String {
        // Plain numbers and strings: serialising cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Models from [`Self::to_json`] output, checked as [`Self::new`] does.
    pub fn from_json(json: &str) -> Result<Self> {
        let m: Self =
            serde_json::from_str(json).map_err(|e| BinVisionError::Json { what: "recognition models", message: e.to_string() })?;
        m.validated()
    }

    /// Validates after deserialisation.
    fn validated(mut self) -> Result<Self> {
        self.database = self.database.validated()?;
        self.check_eigenspaces()?;
        Ok(self)
    }
}

/// Everything a bin-picking sensor's perception needs: what a real sensor's model file holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BinModels {
    /// [`MODELS_FORMAT`].
    pub format: u32,
    /// The camera of the near-focused image (depth, edges and regions share its grid).
    pub intrinsics: CameraIntrinsics,
    /// The depth-from-defocus calibration.
    pub dfd: DfdCalibration,
    /// Database and eigenspaces.
    pub recognition: RecognitionModels,
}

impl BinModels {
    /// Checked models.
    pub fn new(intrinsics: CameraIntrinsics, dfd: DfdCalibration, recognition: RecognitionModels) -> Result<Self> {
        intrinsics.validate().map_err(|e| BinVisionError::Calibration(format!("intrinsics: {e}")))?;
        Ok(Self { format: MODELS_FORMAT, intrinsics, dfd, recognition })
    }

    /// The models as JSON.
    pub fn to_json(&self) -> String {
        // Plain numbers and strings: serialising cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Models from [`Self::to_json`] output, checked (format, intrinsics, database,
    /// eigenspaces).
    pub fn from_json(json: &str) -> Result<Self> {
        let m: Self =
            serde_json::from_str(json).map_err(|e| BinVisionError::Json { what: "bin-picking models", message: e.to_string() })?;
        m.validated()
    }

    /// Checks models deserialised by other means than [`Self::from_json`] (inside another
    /// file) as it does, and rebuilds what serialising leaves out (the database's normalised
    /// entries): models are used only after this.
    pub fn validated(self) -> Result<Self> {
        if self.format != MODELS_FORMAT {
            return Err(BinVisionError::Model(format!("models format {} (this build reads {MODELS_FORMAT})", self.format)));
        }
        self.intrinsics.validate().map_err(|e| BinVisionError::Calibration(format!("intrinsics: {e}")))?;
        self.dfd.validate()?;
        if (self.dfd.width, self.dfd.height) != (self.intrinsics.width as usize, self.intrinsics.height as usize) {
            return Err(BinVisionError::Calibration(format!(
                "the DFD calibration is for {}x{} images, the intrinsics for {}x{}",
                self.dfd.width, self.dfd.height, self.intrinsics.width, self.intrinsics.height
            )));
        }
        Ok(Self { recognition: self.recognition.validated()?, ..self })
    }
}

/// Where a region's processing stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceStatus {
    /// A part: in [`BinScene::parts`].
    Recognised,
    /// Fewer pixels than [`MatchConfig::min_region_px`].
    TooSmall,
    /// Touches the image border.
    TouchesBorder,
    /// No plane or alignment (the reason).
    Unaligned(String),
    /// Larger than the mask window: not a part's face.
    TooLarge,
    /// No features (the reason).
    NoFeatures(String),
    /// Fails the topmost test.
    Occluded,
    /// The nearest model face is too far.
    Rejected,
    /// The match is ambiguous.
    Ambiguous,
    /// The matched face has no eigenspace.
    NoEigenspace,
    /// The angle cannot be estimated (the reason).
    NoAngle(String),
}

/// What became of one region.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceResult {
    /// The region.
    pub region: Region,
    /// Where it stopped.
    pub status: SurfaceStatus,
    /// The fitted plane.
    pub plane: Option<PlaneFit>,
    /// The aligned surface (topmost surfaces only).
    pub surface: Option<AlignedSurface>,
    /// Its macro features.
    pub features: Option<MacroFeatures>,
    /// The topmost test.
    pub occlusion: Option<Occlusion>,
    /// The database's answer (topmost surfaces only).
    pub matched: Option<Match>,
    /// The z-rotation.
    pub angle: Option<AngleEstimate>,
}

/// A recognised part, in the camera frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecognisedPart {
    /// The region it was seen as.
    pub region_label: u32,
    /// Its class.
    pub class: String,
    /// The face seen.
    pub face: String,
    /// Match distance, z units.
    pub distance: f64,
    /// Distance margin to the nearest other class (`None` with one class).
    pub margin: Option<f64>,
    /// That other class.
    pub second_class: Option<String>,
    /// The face's centroid, camera frame, metres.
    pub centroid_in_camera: [f64; 3],
    /// Its unit normal towards the camera.
    pub normal_in_camera: [f64; 3],
    /// The paper's `A_x`, radians.
    pub ax_rad: f64,
    /// The paper's `A_y`, radians.
    pub ay_rad: f64,
    /// Rotation about the normal, radians in `[0, 2π/symmetry_order)`.
    pub z_angle_rad: f64,
    /// The face's rotational symmetry order.
    pub symmetry_order: u32,
    /// The face's frame (module doc).
    pub camera_from_face: Iso3,
    /// Share of the border ring above the face's plane (the topmost test).
    pub occluded_fraction: f64,
    /// Measured area over the model face's mean area (below 1: part of it hidden or cut off).
    pub area_ratio: f64,
    /// Distance of the projection to the nearest pose sample.
    pub pose_distance: f64,
}

/// One capture, perceived.
#[derive(Clone, Debug, PartialEq)]
pub struct BinScene {
    /// Depth from defocus.
    pub depth: DepthMap,
    /// The stripe-free intensity image the edges were found in.
    pub image: GrayImage,
    /// ISEF edges.
    pub edges: EdgeMap,
    /// Linked edges.
    pub linked: EdgeMap,
    /// Closed regions.
    pub regions: RegionMap,
    /// One result per region, in label order.
    pub surfaces: Vec<SurfaceResult>,
    /// The recognised parts, nearest to the camera first.
    pub parts: Vec<RecognisedPart>,
}

/// The back half's output.
#[derive(Clone, Debug, PartialEq)]
pub struct Interpretation {
    /// One result per region, in label order.
    pub surfaces: Vec<SurfaceResult>,
    /// The recognised parts, nearest to the camera first.
    pub parts: Vec<RecognisedPart>,
}

/// Perceives one capture: depth from the two images, the segmentation of their stripe-free
/// intensity image ([`crate::segmentation::segment`]), then every region through the back
/// half ([`interpret_regions`]).
pub fn perceive(near: &GrayImage, far: &GrayImage, models: &BinModels, config: &BinPipelineConfig) -> Result<BinScene> {
    config.validate()?;
    let k = &models.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    for (what, img) in [("near image", near), ("far image", far)] {
        crate::error::check_not_empty(what, img.width(), img.height())?;
        if (img.width(), img.height()) != (w, h) {
            return Err(BinVisionError::SizeMismatch {
                what,
                got_width: img.width(),
                got_height: img.height(),
                expected_from: "the models' intrinsics",
                expected_width: w,
                expected_height: h,
            });
        }
    }
    let depth = depth_from_defocus(near, far, &models.dfd, &config.dfd)?;
    let Segmentation { image, edges, linked, regions } = segment(near, far, &depth, &config.segmentation)?;
    let Interpretation { surfaces, parts } = interpret_regions(&depth, &regions, k, &models.recognition, config)?;
    Ok(BinScene { depth, image, edges, linked, regions, surfaces, parts })
}

/// The back half: every region of `regions` through alignment, features, the topmost test,
/// matching and the PCA angle.
pub fn interpret_regions(
    depth: &DepthMap,
    regions: &RegionMap,
    intrinsics: &CameraIntrinsics,
    models: &RecognitionModels,
    config: &BinPipelineConfig,
) -> Result<Interpretation> {
    config.validate()?;
    check_sizes(depth, regions, intrinsics)?;
    let surfaces: Vec<SurfaceResult> =
        regions.regions.par_iter().map(|r| interpret_one(depth, regions, r, intrinsics, models, config)).collect();
    let mut parts: Vec<RecognisedPart> = surfaces.iter().filter_map(|s| recognised_part(s, models)).collect();
    parts.sort_by(|a, b| a.centroid_in_camera[2].total_cmp(&b.centroid_in_camera[2]).then(a.region_label.cmp(&b.region_label)));
    Ok(Interpretation { surfaces, parts })
}

fn interpret_one(
    depth: &DepthMap,
    regions: &RegionMap,
    region: &Region,
    k: &CameraIntrinsics,
    models: &RecognitionModels,
    config: &BinPipelineConfig,
) -> SurfaceResult {
    let mut out = SurfaceResult {
        region: region.clone(),
        status: SurfaceStatus::Recognised,
        plane: None,
        surface: None,
        features: None,
        occlusion: None,
        matched: None,
        angle: None,
    };
    let stop = |mut out: SurfaceResult, status: SurfaceStatus| {
        out.status = status;
        out
    };
    if region.area_px < config.matching.min_region_px {
        return stop(out, SurfaceStatus::TooSmall);
    }
    if region.touches_border && config.matching.skip_border_regions {
        return stop(out, SurfaceStatus::TouchesBorder);
    }
    let fitted = match fit_region(depth, regions, region, k, &config.plane) {
        Ok(f) => f,
        Err(e) => return stop(out, SurfaceStatus::Unaligned(e.to_string())),
    };
    out.plane = Some(fitted.fit);
    // The paper matches only the surfaces that pass the 3-D selection; it needs the plane only.
    match occlusion_checked(depth, regions, region, &fitted.fit.plane, k, &config.topmost) {
        Ok(o) => {
            out.occlusion = Some(o);
            if !o.topmost {
                return stop(out, SurfaceStatus::Occluded);
            }
        }
        Err(e) => return stop(out, SurfaceStatus::Unaligned(e.to_string())),
    }
    let surface = match rasterise(&fitted, k, &config.plane) {
        Ok(s) => s,
        Err(e) => return stop(out, SurfaceStatus::Unaligned(e.to_string())),
    };
    if surface.clipped {
        out.surface = Some(surface);
        return stop(out, SurfaceStatus::TooLarge);
    }
    let features = match macro_features(&surface.mask, surface.metres_per_cell) {
        Ok(f) => f,
        Err(e) => {
            out.surface = Some(surface);
            return stop(out, SurfaceStatus::NoFeatures(e.to_string()));
        }
    };
    out.features = Some(features);
    let m = match models.database.match_features(&features) {
        Ok(m) => m,
        Err(e) => {
            out.surface = Some(surface);
            return stop(out, SurfaceStatus::NoFeatures(e.to_string()));
        }
    };
    out.matched = Some(m.clone());
    let status = if m.distance > config.matching.max_distance.unwrap_or(models.database.reject_distance()) {
        Some(SurfaceStatus::Rejected)
    } else if m.ambiguous && config.matching.refuse_ambiguous {
        Some(SurfaceStatus::Ambiguous)
    } else {
        None
    };
    if let Some(status) = status {
        out.surface = Some(surface);
        return stop(out, status);
    }
    let Some(space) = models.eigenspace(&m.class, &m.face) else {
        out.surface = Some(surface);
        return stop(out, SurfaceStatus::NoEigenspace);
    };
    match space.estimate(&surface.mask, surface.metres_per_cell) {
        Ok(a) => out.angle = Some(a),
        Err(e) => {
            out.surface = Some(surface);
            return stop(out, SurfaceStatus::NoAngle(e.to_string()));
        }
    }
    out.surface = Some(surface);
    out
}

fn recognised_part(s: &SurfaceResult, models: &RecognitionModels) -> Option<RecognisedPart> {
    if s.status != SurfaceStatus::Recognised {
        return None;
    }
    let (surface, m, angle, occlusion, features) = (s.surface.as_ref()?, s.matched.as_ref()?, s.angle?, s.occlusion?, s.features?);
    let model_area = models.database.face_mean(&m.class, &m.face).map_or(f64::NAN, |f| f.area_m2);
    Some(RecognisedPart {
        region_label: s.region.label,
        class: m.class.clone(),
        face: m.face.clone(),
        distance: m.distance,
        margin: m.margin,
        second_class: m.second.as_ref().map(|x| x.0.clone()),
        centroid_in_camera: surface.centroid_in_camera,
        normal_in_camera: surface.normal_in_camera,
        ax_rad: surface.ax_rad,
        ay_rad: surface.ay_rad,
        z_angle_rad: angle.angle_rad,
        symmetry_order: angle.symmetry_order,
        camera_from_face: surface.camera_from_face(angle.angle_rad),
        occluded_fraction: occlusion.occluded_fraction,
        area_ratio: features.area_m2 / model_area,
        pose_distance: angle.distance,
    })
}

#[cfg(test)]
mod tests;
