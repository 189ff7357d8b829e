//! The paper's 531-element descriptor (§8): BOF (180) + SFS (175) + Depth (176), any subset.
//!
//! # Scaling into [0, 1] (for Fuzzy ARTMAP's complement coding)
//! - **BOF**: distances divided by their maximum (paper §3.2), so in `[0, 1]` with at least
//!   one 1.
//! - **SFS**: per class of Table 2, the fraction of the region's analysed pixels in it
//!   (planar pixels are in none), each value repeated 25 times.
//! - **Depth**: per bin, the fraction of the region's valid disparities in it, each value
//!   repeated 11 times.
//! - Both histograms are then divided by their largest bin ([`HistogramScaling::Peak`], the
//!   default), exactly as the BOF is divided by its largest distance, so that all three
//!   parts span `[0, 1]` and weigh alike in ARTMAP's L1 matching; with plain fractions
//!   ([`HistogramScaling::Fraction`]) the BOF's pose noise swamped the histograms on the
//!   synthetic experiment (87.5 % vs 79 % for all three, 100 % vs 79 % for BOF+Depth).
//!
//! The repetitions (×25, ×11) are the paper's: they weight the short histograms against the
//! 180 BOF samples.

use ct_types::{GrayImage, StereoCalibration};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::artmap::{ClassId, FuzzyArtmap, Prediction};
use crate::bof::{BOF_LEN, CrossingRule, bof_with};
use crate::depth::{DEPTH_LEN, DepthConfig, ObjectDepth, depth_vector, disparity_histogram, object_depth};
use crate::error::{Result, VisionError, check_nonempty, check_size};
use crate::segment::{Blob, SegmentConfig, segment_objects};
use crate::sfs::{LightCalibration, SFS_LEN, SfsConfig, analyse_blob};
use crate::stereo::{DisparityMap, StereoMatchConfig, block_match};
use crate::support::{SupportConfig, segment_with_support};

/// Full descriptor length.
pub const DESCRIPTOR_LEN: usize = BOF_LEN + SFS_LEN + DEPTH_LEN;

/// Which parts of the descriptor to use (the paper's four experiments and the pairs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FeatureSet {
    /// Boundary object function, 180 values.
    pub bof: bool,
    /// Shape-index histogram, 175 values.
    pub sfs: bool,
    /// Disparity histogram, 176 values.
    pub depth: bool,
}

impl FeatureSet {
    /// BOF only.
    pub const BOF: Self = Self { bof: true, sfs: false, depth: false };
    /// SFS only.
    pub const SFS: Self = Self { bof: false, sfs: true, depth: false };
    /// Depth only.
    pub const DEPTH: Self = Self { bof: false, sfs: false, depth: true };
    /// BOF + SFS + Depth.
    pub const ALL: Self = Self { bof: true, sfs: true, depth: true };
    /// The combinations of the paper's Fig. 14: BOF, SFS, Depth, BOF+SFS, BOF+Depth, all.
    pub const PAPER: [Self; 6] = [
        Self::BOF,
        Self::SFS,
        Self::DEPTH,
        Self { bof: true, sfs: true, depth: false },
        Self { bof: true, sfs: false, depth: true },
        Self::ALL,
    ];

    /// Vector length of this selection.
    pub fn len(&self) -> usize {
        usize::from(self.bof) * BOF_LEN + usize::from(self.sfs) * SFS_LEN + usize::from(self.depth) * DEPTH_LEN
    }

    /// Whether nothing is selected.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// "BOF+SFS+Depth"-style name.
    pub fn name(&self) -> String {
        let parts: Vec<&str> = [(self.bof, "BOF"), (self.sfs, "SFS"), (self.depth, "Depth")]
            .iter()
            .filter_map(|&(on, n)| on.then_some(n))
            .collect();
        if parts.is_empty() { "none".to_string() } else { parts.join("+") }
    }
}

impl std::ops::BitOr for FeatureSet {
    type Output = Self;
    fn bitor(self, o: Self) -> Self {
        Self { bof: self.bof || o.bof, sfs: self.sfs || o.sfs, depth: self.depth || o.depth }
    }
}

/// The three parts of one object's descriptor, each already in `[0, 1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Kr16Descriptor {
    /// 180 BOF samples.
    pub bof: Vec<f32>,
    /// 175 SFS values (7 × 25).
    pub sfs: Vec<f32>,
    /// 176 depth values (16 × 11).
    pub depth: Vec<f32>,
}

impl Kr16Descriptor {
    /// The concatenation of the selected parts, in the order BOF, SFS, Depth.
    pub fn vector(&self, features: FeatureSet) -> Vec<f32> {
        let mut v = Vec::with_capacity(features.len());
        if features.bof {
            v.extend_from_slice(&self.bof);
        }
        if features.sfs {
            v.extend_from_slice(&self.sfs);
        }
        if features.depth {
            v.extend_from_slice(&self.depth);
        }
        v
    }
}

/// How the SFS and depth histograms are scaled into `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum HistogramScaling {
    /// Fraction of the region's pixels per bin (sums to ≤ 1).
    Fraction,
    /// Divided by the largest bin, as the BOF is by its largest distance (peak = 1), which
    /// gives the histograms the same dynamic range as the BOF in Fuzzy ARTMAP's L1 matching.
    #[default]
    Peak,
}

impl HistogramScaling {
    fn apply(self, v: &mut [f32]) {
        if self == HistogramScaling::Peak {
            let max = v.iter().copied().fold(0.0f32, f32::max);
            if max > 0.0 {
                v.iter_mut().for_each(|x| *x /= max);
            }
        }
    }
}

/// Parameters of the descriptor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DescriptorConfig {
    /// Scaling of the SFS and depth histograms.
    pub histogram_scaling: HistogramScaling,
    /// BOF crossing rule on concave contours.
    pub bof_rule: CrossingRule,
    /// Shape from shading.
    pub sfs: SfsConfig,
    /// Depth histogram and 3-D facts.
    pub depth: DepthConfig,
}

/// Where the depth comes from.
#[derive(Clone, Copy, Debug)]
pub enum StereoInput<'a> {
    /// The right image of the rectified pair: matched with these settings.
    Right(&'a GrayImage, &'a StereoMatchConfig),
    /// A left-referenced disparity map computed beforehand.
    Disparity(&'a DisparityMap),
}

fn check_pair_inputs(left: &GrayImage, calibration: &StereoCalibration, light: &LightCalibration) -> Result<()> {
    calibration.validate()?;
    light.validate()?;
    check_nonempty("left image", left)?;
    let (w, h) = (calibration.intrinsics.width as usize, calibration.intrinsics.height as usize);
    check_size("left image", left, "the calibration", w, h)
}

/// Describes `blob` (segmented in `left`, the reference image of the rectified pair).
pub fn describe(
    blob: &Blob,
    left: &GrayImage,
    stereo: StereoInput<'_>,
    calibration: &StereoCalibration,
    light: &LightCalibration,
    config: &DescriptorConfig,
) -> Result<Kr16Descriptor> {
    check_pair_inputs(left, calibration, light)?;
    let computed;
    let disparity = match stereo {
        StereoInput::Disparity(d) => d,
        StereoInput::Right(right, cfg) => {
            check_size("right image", right, "the left image", left.width(), left.height())?;
            computed = block_match(left, right, cfg)?;
            &computed
        }
    };
    describe_with_disparity(blob, left, disparity, calibration, light, config).map(|(d, _)| d)
}

fn describe_with_disparity(
    blob: &Blob,
    left: &GrayImage,
    disparity: &DisparityMap,
    calibration: &StereoCalibration,
    light: &LightCalibration,
    config: &DescriptorConfig,
) -> Result<(Kr16Descriptor, ObjectDepth)> {
    if blob.bbox.x1 >= left.width() || blob.bbox.y1 >= left.height() {
        return Err(VisionError::Config { field: "blob.bbox", value: format!("{:?}", blob.bbox), expected: "inside the image" });
    }
    let bof = bof_with(blob, config.bof_rule)?.to_vec();
    let mut sfs = analyse_blob(left, blob, light, &config.sfs)?.vector().to_vec();
    config.histogram_scaling.apply(&mut sfs);
    let hist = disparity_histogram(blob, disparity, calibration, &config.depth)?;
    let mut depth = depth_vector(&hist).to_vec();
    config.histogram_scaling.apply(&mut depth);
    let facts = object_depth(blob, disparity, calibration, &config.depth)?;
    Ok((Kr16Descriptor { bof, sfs, depth }, facts))
}

/// Everything the cell needs about one object of a pair.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// The segmented object (paper order is `blob.index`).
    pub blob: Blob,
    /// Its descriptor, or why it could not be computed (e.g. too few valid disparities).
    pub descriptor: std::result::Result<Kr16Descriptor, VisionError>,
    /// Its 3-D facts, if the disparity allowed.
    pub depth: Option<ObjectDepth>,
}

/// Parameters of [`describe_pair`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairConfig {
    /// Segmentation of the left image.
    pub segment: SegmentConfig,
    /// Block matching.
    pub stereo: StereoMatchConfig,
    /// Descriptor.
    pub descriptor: DescriptorConfig,
    /// Join the pixels that rise above the support (from the disparity map) to the grey
    /// level's objects ([`crate::support::segment_with_support`]); `None`: grey level only.
    #[serde(default)]
    pub support: Option<SupportConfig>,
}

impl PairConfig {
    /// Defaults with the disparity range of a rig seeing the parts between `near_m` and
    /// `far_m` (e.g. 0.42–0.55 m for a camera 0.5 m above the table). Segmentation is
    /// Otsu's: if the parts' unlit flanks come out darker than Otsu's level (a dark table
    /// helps), set `segment.threshold` to a fixed level between table and flank greys.
    pub fn for_rig(calibration: &StereoCalibration, near_m: f64, far_m: f64) -> Self {
        Self { stereo: StereoMatchConfig::for_depth_range(calibration, near_m, far_m), ..Self::default() }
    }
}

impl Default for PairConfig {
    fn default() -> Self {
        Self { segment: SegmentConfig::default(), stereo: StereoMatchConfig::peer_default(), descriptor: DescriptorConfig::default(), support: None }
    }
}

/// The disparity map and the observations of every object in a rectified pair, objects in
/// the paper's order. A failure on one object does not stop the others: it is recorded in
/// its [`Observation::descriptor`].
pub fn describe_pair(
    left: &GrayImage,
    right: &GrayImage,
    calibration: &StereoCalibration,
    light: &LightCalibration,
    config: &PairConfig,
) -> Result<(DisparityMap, Vec<Observation>)> {
    check_pair_inputs(left, calibration, light)?;
    check_size("right image", right, "the left image", left.width(), left.height())?;
    let disparity = block_match(left, right, &config.stereo)?;
    let blobs = match &config.support {
        Some(support) => segment_with_support(left, &disparity, &config.segment, support)?.0,
        None => segment_objects(left, &config.segment)?,
    };
    // Objects are independent: described in parallel, collected in the paper's order.
    let observations = blobs
        .into_par_iter()
        .map(|blob| {
            let res = describe_with_disparity(&blob, left, &disparity, calibration, light, &config.descriptor);
            let depth = object_depth(&blob, &disparity, calibration, &config.descriptor.depth).ok();
            Observation { descriptor: res.map(|(d, _)| d), depth, blob }
        })
        .collect();
    Ok((disparity, observations))
}

/// Classifies every described observation with `net` on `features`; `None` for objects
/// without a descriptor (or that nothing in the network matches).
pub fn classify(observations: &[Observation], net: &FuzzyArtmap, features: FeatureSet) -> Result<Vec<Option<Prediction>>> {
    observations
        .iter()
        .map(|o| match &o.descriptor {
            Ok(d) => net.predict(&d.vector(features)),
            Err(_) => Ok(None),
        })
        .collect()
}

/// The object to pick when the robot is asked for `class`: among the observations predicted
/// as `class`, the one with the highest confidence (ties: first in the paper's order).
/// Returns its index in `observations` and the prediction.
pub fn find_part(observations: &[Observation], net: &FuzzyArtmap, features: FeatureSet, class: ClassId) -> Result<Option<(usize, Prediction)>> {
    let predictions = classify(observations, net, features)?;
    Ok(predictions
        .into_iter()
        .enumerate()
        .filter_map(|(i, p)| p.filter(|p| p.class == class).map(|p| (i, p)))
        .fold(None, |best: Option<(usize, Prediction)>, cur| match best {
            Some(b) if b.1.confidence >= cur.1.confidence => Some(b),
            _ => Some(cur),
        }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth;
    use ct_types::{CameraIntrinsics, Image};

    #[test]
    fn feature_sets_select_parts() {
        assert_eq!(DESCRIPTOR_LEN, 531);
        assert_eq!(FeatureSet::ALL.len(), 531);
        assert_eq!((FeatureSet::BOF | FeatureSet::DEPTH).len(), 356);
        assert_eq!(FeatureSet::PAPER[3].name(), "BOF+SFS");
        let d = Kr16Descriptor { bof: vec![0.1; 180], sfs: vec![0.2; 175], depth: vec![0.3; 176] };
        let v = d.vector(FeatureSet::SFS | FeatureSet::DEPTH);
        assert_eq!(v.len(), 351);
        assert_eq!((v[0], v[175]), (0.2, 0.3));
    }

    /// A textured, shaded disc (a dome) on a textured table, as a rectified pair.
    pub(crate) fn dome_pair() -> (GrayImage, GrayImage, StereoCalibration) {
        let cal = StereoCalibration { intrinsics: CameraIntrinsics::ideal(200, 160, 500.0), baseline_m: 0.1 };
        let (d_table, d_top) = (50.0, 53.0);
        let tex = synth::Texture::new(400, 160, 7, 10.0);
        let surf = synth::sphere(0.0, 0.0, 40.0);
        let render = |shift: f64| {
            Image::from_fn(200, 160, |x, y| {
                let xf = x as f64;
                // Where the dome would be in this view: centre at 100 in the left image.
                let (dx, dy) = (xf + shift * d_top - 100.0, y as f64 - 80.0);
                match surf(dx, dy) {
                    Some((_, hx, hy)) => {
                        let e = 1.0 / (hx * hx + hy * hy + 1.0).sqrt();
                        (40.0 + 180.0 * e + 0.2 * (tex.sample(xf + shift * d_top, y as f64) - 128.0)).round().clamp(0.0, 255.0) as u8
                    }
                    None => (0.3 * (tex.sample(xf + shift * d_table, y as f64) - 128.0) + 20.0).round().clamp(0.0, 255.0) as u8,
                }
            })
        };
        (render(0.0), render(1.0), cal)
    }

    #[test]
    fn describes_every_object_of_a_pair() {
        let (left, right, cal) = dome_pair();
        let cfg = PairConfig { stereo: StereoMatchConfig { num_disparities: 64, ..StereoMatchConfig::peer_default() }, ..PairConfig::default() };
        let (disp, obs) = describe_pair(&left, &right, &cal, &LightCalibration::from_camera(), &cfg).expect("pair");
        assert!(disp.density() > 0.5, "density {}", disp.density());
        assert_eq!(obs.len(), 1);
        let d = obs[0].descriptor.as_ref().expect("descriptor");
        let v = d.vector(FeatureSet::ALL);
        assert_eq!(v.len(), 531);
        assert!(v.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)));
        // BOF of a disc is flat.
        assert!(d.bof.iter().all(|&b| b > 0.9));
        // SFS: mostly dome.
        assert!(d.sfs[6 * 25] > 0.5, "dome fraction {}", d.sfs[150]);
        let depth = obs[0].depth.expect("depth");
        // Table at fb/50 = 1 m; the dome top at fb/53.
        assert!((depth.surround_depth_m.expect("surround") - 1.0).abs() < 0.01, "{depth:?}");
        assert!(depth.height_m.expect("height") > 0.03, "{depth:?}");
    }

    #[test]
    fn describe_pair_is_deterministic_and_parallel_equals_serial() {
        let (left, right, cal) = dome_pair();
        let light = LightCalibration::from_camera();
        let par = PairConfig { stereo: StereoMatchConfig { num_disparities: 64, ..StereoMatchConfig::peer_default() }, ..PairConfig::default() };
        let ser = PairConfig { stereo: StereoMatchConfig { parallel: false, ..par.stereo }, ..par };
        let (d1, o1) = describe_pair(&left, &right, &cal, &light, &par).expect("pair");
        let (d2, o2) = describe_pair(&left, &right, &cal, &light, &ser).expect("pair");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(d1.disparity.as_slice()), bits(d2.disparity.as_slice()));
        let (a, b) = (o1[0].descriptor.as_ref().expect("d"), o2[0].descriptor.as_ref().expect("d"));
        assert_eq!(bits(&a.vector(FeatureSet::ALL)), bits(&b.vector(FeatureSet::ALL)));
    }

    #[test]
    fn find_part_picks_the_requested_class() {
        let (left, right, cal) = dome_pair();
        let cfg = PairConfig { stereo: StereoMatchConfig { num_disparities: 64, ..StereoMatchConfig::peer_default() }, ..PairConfig::default() };
        let (_, mut obs) = describe_pair(&left, &right, &cal, &LightCalibration::from_camera(), &cfg).expect("pair");
        let d = obs[0].descriptor.clone().expect("descriptor");
        let mut net = FuzzyArtmap::new(crate::artmap::FuzzyArtmapConfig::paper(), 531).expect("net");
        net.train(&[(d.vector(FeatureSet::ALL), 3)]).expect("train");
        // A second, undescribable object is skipped.
        let mut second = obs[0].clone();
        second.descriptor = Err(VisionError::TooFewPixels { what: "test", got: 0, need: 1 });
        obs.push(second);
        let found = find_part(&obs, &net, FeatureSet::ALL, 3).expect("ok").expect("found");
        assert_eq!(found.0, 0);
        assert!((found.1.confidence - 1.0).abs() < 1e-4, "{:?}", found.1);
        assert_eq!(find_part(&obs, &net, FeatureSet::ALL, 2).expect("ok"), None);
        assert_eq!(classify(&obs, &net, FeatureSet::ALL).expect("ok")[1], None);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let (left, right, cal) = dome_pair();
        let small = GrayImage::filled(100, 80, 0);
        let light = LightCalibration::from_camera();
        assert!(matches!(describe_pair(&small, &small, &cal, &light, &PairConfig::default()), Err(VisionError::SizeMismatch { .. })));
        assert!(matches!(describe_pair(&left, &small, &cal, &light, &PairConfig::default()), Err(VisionError::SizeMismatch { .. })));
        let mut bad = cal;
        bad.baseline_m = f64::NAN;
        assert!(matches!(describe_pair(&left, &right, &bad, &light, &PairConfig::default()), Err(VisionError::Calibration(_))));
    }
}
