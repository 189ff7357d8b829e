//! A small version of the paper's §8 experiment on synthetic pairs: the eight KR16
//! workpieces (four sections × rounded/pyramidal tops) at random poses on a table, seen from
//! 0.5 m by a Bumblebee2-like rig. Fuzzy ARTMAP (α = 0.1, ρab = 0.95, β = 1, 3 epochs) is
//! trained on 3 scenes and tested on 3 others, for each descriptor subset.
//!
//! Ground truth (which part is where) is used only here, to label training samples and score
//! predictions, by matching blob centroids to the projected part centres.

use ct_types::{CameraIntrinsics, PartKind, StereoCalibration};
use ct_vision::artmap::{FuzzyArtmap, FuzzyArtmapConfig};
use ct_vision::descriptor::{FeatureSet, Kr16Descriptor, PairConfig, describe_pair};
use ct_vision::segment::{Polarity, SegmentConfig, Threshold};
use ct_vision::sfs::LightCalibration;
use ct_vision::stereo::StereoMatchConfig;
use ct_vision::synth::{SplitMix64, TablePart, table_scene};

const CAMERA_HEIGHT_M: f64 = 0.5;
const LIGHT: [f64; 3] = [0.3, -0.2, -0.93];

fn rig() -> StereoCalibration {
    StereoCalibration { intrinsics: CameraIntrinsics::from_lens(640, 480, 3.8e-3, 7.4e-6), baseline_m: 0.12 }
}

/// One scene: all eight workpieces on a jittered 4 × 2 grid; returns (class, descriptor).
fn scene(seed: u64) -> Vec<(usize, Kr16Descriptor)> {
    let cal = rig();
    let mut rng = SplitMix64(seed);
    let mut order: Vec<usize> = (0..8).collect();
    for i in (1..8).rev() {
        order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    let parts: Vec<(usize, TablePart)> = order
        .iter()
        .enumerate()
        .map(|(slot, &class)| {
            let (col, row) = ((slot % 4) as f64, (slot / 4) as f64);
            let centre = [-0.18 + 0.12 * col + 0.02 * (rng.unit() - 0.5), -0.06 + 0.12 * row + 0.02 * (rng.unit() - 0.5)];
            let yaw = std::f64::consts::TAU * rng.unit();
            (class, TablePart::workpiece(PartKind::WORKPIECES[class], centre, yaw).expect("workpiece"))
        })
        .collect();
    let only: Vec<TablePart> = parts.iter().map(|p| p.1.clone()).collect();
    let (left, right) = table_scene(&cal, CAMERA_HEIGHT_M, &only, LIGHT, seed);
    let light = LightCalibration { direction_in_camera: LIGHT, albedo_grey: Some(220.0), ambient_grey: 20.0 };
    // The table is grey 35 ± 12 and the parts at least 70 (see `table_scene`): a fixed
    // threshold keeps the parts' unlit flanks, which Otsu's level would cut off.
    let segment = SegmentConfig { threshold: Threshold::Fixed(58), polarity: Polarity::Bright, ..SegmentConfig::default() };
    let config = PairConfig { segment, stereo: StereoMatchConfig::for_depth_range(&cal, 0.42, 0.55), ..PairConfig::default() };
    let (_, observations) = describe_pair(&left, &right, &cal, &light, &config).expect("pair");
    let cam = cal.intrinsics;
    observations
        .into_iter()
        .filter_map(|o| {
            let c = o.blob.centroid_px;
            let (class, _) = parts.iter().min_by(|a, b| {
                let d = |p: &TablePart| {
                    let u = cam.cx + cam.fx * p.centre_m[0] / CAMERA_HEIGHT_M;
                    let v = cam.cy + cam.fy * p.centre_m[1] / CAMERA_HEIGHT_M;
                    (u - c[0]).powi(2) + (v - c[1]).powi(2)
                };
                d(&a.1).total_cmp(&d(&b.1))
            })?;
            match o.descriptor {
                Ok(d) => Some((*class, d)),
                Err(e) => panic!("part {} not described: {e}", PartKind::WORKPIECES[*class]),
            }
        })
        .collect()
}

#[test]
fn eight_workpieces_are_told_apart() {
    let train: Vec<(usize, Kr16Descriptor)> = (1..=3).flat_map(scene).collect();
    let test: Vec<(usize, Kr16Descriptor)> = (11..=13).flat_map(scene).collect();
    assert_eq!(train.len(), 24);
    assert_eq!(test.len(), 24);
    let mut rates = Vec::new();
    for features in FeatureSet::PAPER {
        let samples: Vec<(Vec<f32>, usize)> = train.iter().map(|(c, d)| (d.vector(features), *c)).collect();
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), features.len()).expect("net");
        net.train(&samples).expect("train");
        let mut ok = 0;
        let mut confusions = Vec::new();
        for (c, d) in &test {
            match net.predict(&d.vector(features)).expect("predict").map(|p| p.class) {
                Some(p) if p == *c => ok += 1,
                p => confusions.push(format!("{}→{}", PartKind::WORKPIECES[*c].short_name(), p.map_or("none", |p| PartKind::WORKPIECES[p].short_name()))),
            }
        }
        let rate = ok as f64 / test.len() as f64;
        println!("{:>14}: {ok}/{} = {:.1} % ({} categories) errors: {}", features.name(), test.len(), 100.0 * rate, net.categories(), confusions.join(" "));
        rates.push((features, rate));
    }
    let rate = |f: FeatureSet| rates.iter().find(|r| r.0 == f).map_or(0.0, |r| r.1);
    let all = rate(FeatureSet::ALL);
    let best_single = rate(FeatureSet::BOF).max(rate(FeatureSet::SFS)).max(rate(FeatureSet::DEPTH));
    // Measured when written: BOF 54 %, SFS 42 %, Depth 42 %, BOF+SFS 71 %, BOF+Depth 100 %,
    // all three 87.5 %. BOF alone cannot tell a rounded part from the pyramidal one with the
    // same section (every BOF error is such a pair); depth alone gets the top right but
    // confuses sections; together they separate all eight, as in the paper (whose real-cell
    // rates are 99.8 % for BOF and 100 % for all three). SFS is the weakest cue here: the
    // parts carry a light texture for the stereo matcher, which the SFS reads as shape.
    assert!(all >= 0.85, "BOF+SFS+Depth recognises {:.1} %", 100.0 * all);
    assert!(rate(FeatureSet::PAPER[4]) >= 0.95, "BOF+Depth recognises {:.1} %", 100.0 * rate(FeatureSet::PAPER[4]));
    assert!(all > best_single + 0.15, "the combination ({all}) must beat every single descriptor ({best_single})");
}
