//! Building the recognition models from training captures (paper §6 and §8): every face of
//! every part lying flat on a dark table, seen by the sensor.
//!
//! **What the cell supplies.** For each part and each face that can face the camera when the
//! part rests on the table: captures of the face alone on the dark table, turned to known
//! angles about the camera axis — the paper's 24 views at 15° steps (at most 45° apart, the
//! whole turn; the angle convention is [`crate::pose`]'s). Each capture goes through the same
//! front half as a scene (depth, edges, regions); [`training_surface`] picks the face's region
//! and aligns it with the scene's [`PlaneConfig`], and [`ModelTrainer::add_view`] takes the
//! aligned surface and its angle. Every view's macro features enter the database; views with
//! an angle also train the face's eigenspace. The angle-0 view defines the face's frame (the
//! pose a [`crate::pipeline::RecognisedPart`] reports), so the cell should record, per face,
//! the transform from that view's face frame to the part's frame.

use std::collections::BTreeMap;

use ct_types::CameraIntrinsics;
use serde::{Deserialize, Serialize};

use crate::database::{DatabaseBuilder, DatabaseConfig};
use crate::features::{MacroFeatures, macro_features};
use crate::pipeline::RecognitionModels;
use crate::plane::{AlignedSurface, PlaneConfig, align_region};
use crate::pose::{Eigenspace, EigenspaceConfig, Symmetry, TrainingView};
use crate::{BinVisionError, DepthMap, RegionMap, Result};

/// How the models are trained.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    /// The database.
    pub database: DatabaseConfig,
    /// The eigenspaces (the symmetry given per face with [`ModelTrainer::set_symmetry`]
    /// overrides [`EigenspaceConfig::symmetry`]).
    pub pose: EigenspaceConfig,
}

/// The face in a training capture: the largest region that does not touch the image border
/// (the table around the part does), aligned.
pub fn training_surface(
    depth: &DepthMap,
    regions: &RegionMap,
    intrinsics: &CameraIntrinsics,
    config: &PlaneConfig,
) -> Result<AlignedSurface> {
    let region = regions
        .regions
        .iter()
        .filter(|r| !r.touches_border)
        .max_by(|a, b| a.area_px.cmp(&b.area_px).then(b.label.cmp(&a.label)))
        .ok_or_else(|| BinVisionError::Model("training capture: no region inside the image".into()))?;
    align_region(depth, regions, region, intrinsics, config)
}

/// Collects training views and builds the [`RecognitionModels`].
#[derive(Clone, Debug, Default)]
pub struct ModelTrainer {
    database: DatabaseBuilder,
    views: BTreeMap<(String, String), Vec<TrainingView>>,
    symmetry: BTreeMap<(String, String), u32>,
}

impl ModelTrainer {
    /// An empty trainer.
    pub fn new() -> Self {
        Self::default()
    }

    /// One training view of face `face` of `class`: its features go into the database and,
    /// with `angle_rad`, the view trains the face's eigenspace. Returns the features.
    pub fn add_view(&mut self, class: &str, face: &str, surface: &AlignedSurface, angle_rad: Option<f64>) -> Result<MacroFeatures> {
        if surface.clipped {
            return Err(BinVisionError::Model(format!("training view of {class}/{face}: the surface is larger than the mask window")));
        }
        let features = macro_features(&surface.mask, surface.metres_per_cell)?;
        self.database.add(class, face, features)?;
        if let Some(a) = angle_rad {
            if !a.is_finite() {
                return Err(BinVisionError::Model(format!("training view of {class}/{face}: angle {a} is not finite")));
            }
            self.views.entry((class.to_string(), face.to_string())).or_default().push(TrainingView {
                mask: surface.mask.clone(),
                metres_per_cell: surface.metres_per_cell,
                angle_rad: a,
            });
        }
        Ok(features)
    }

    /// States the rotational symmetry of a face instead of detecting it.
    pub fn set_symmetry(&mut self, class: &str, face: &str, order: u32) {
        self.symmetry.insert((class.to_string(), face.to_string()), order);
    }

    /// The database and one eigenspace per face with angled views.
    pub fn finish(self, config: &TrainingConfig) -> Result<RecognitionModels> {
        let database = self.database.finalise(&config.database)?;
        let mut eigenspaces = Vec::with_capacity(self.views.len());
        for ((class, face), views) in &self.views {
            let mut pose = config.pose.clone();
            if let Some(&k) = self.symmetry.get(&(class.clone(), face.clone())) {
                pose.symmetry = Symmetry::Order(k);
            }
            eigenspaces.push(Eigenspace::train(class, face, views, &pose)?);
        }
        RecognitionModels::new(database, eigenspaces)
    }
}
