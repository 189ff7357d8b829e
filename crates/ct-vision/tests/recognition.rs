//! A small version of the paper's §8 experiment on synthetic pairs: the eight KR16
//! workpieces (four sections × rounded/pyramidal tops) at random poses on a table, seen from
//! 0.5 m by a Bumblebee2-like rig. Fuzzy ARTMAP (α = 0.1, ρab = 0.95, β = 1, 3 epochs) is
//! trained on 3 scenes and tested on 3 others, for each descriptor subset and for both
//! depth binnings.
//!
//! Ground truth (which part is where) is used only here, to label training samples and score
//! predictions, by matching blob centroids to the projected part centres.

use ct_types::{CameraIntrinsics, GrayImage, PartKind, StereoCalibration};
use ct_vision::artmap::{FuzzyArtmap, FuzzyArtmapConfig};
use ct_vision::depth::DepthBinning;
use ct_vision::descriptor::{FeatureSet, Kr16Descriptor, PairConfig, describe_pair};
use ct_vision::segment::{Polarity, SegmentConfig, Threshold};
use ct_vision::sfs::LightCalibration;
use ct_vision::synth::{SplitMix64, TablePart, table_scene};

const CAMERA_HEIGHT_M: f64 = 0.5;
const LIGHT: [f64; 3] = [0.3, -0.2, -0.93];

fn rig() -> StereoCalibration {
    StereoCalibration { intrinsics: CameraIntrinsics::from_lens(640, 480, 3.8e-3, 7.4e-6), baseline_m: 0.12 }
}

/// One scene: all eight workpieces on a jittered 4 × 2 grid, with their classes.
fn scene(seed: u64) -> (GrayImage, GrayImage, Vec<(usize, TablePart)>) {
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
    let (left, right) = table_scene(&rig(), CAMERA_HEIGHT_M, &only, LIGHT, seed);
    (left, right, parts)
}

/// `(class, descriptor)` of every object of a scene.
fn describe(left: &GrayImage, right: &GrayImage, parts: &[(usize, TablePart)], binning: DepthBinning) -> Vec<(usize, Kr16Descriptor)> {
    let cal = rig();
    let light = LightCalibration { direction_in_camera: LIGHT, albedo_grey: Some(220.0), ambient_grey: 20.0 };
    // The table is grey 35 ± 12 and the parts at least 70 (see `table_scene`): a fixed
    // threshold keeps the parts' unlit flanks, which Otsu's level would cut off.
    let segment = SegmentConfig { threshold: Threshold::Fixed(58), polarity: Polarity::Bright, ..SegmentConfig::default() };
    let mut config = PairConfig { segment, ..PairConfig::for_rig(&cal, 0.42, 0.55) };
    config.descriptor.depth.binning = binning;
    let (_, observations) = describe_pair(left, right, &cal, &light, &config).expect("pair");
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

/// Recognition rate per feature subset.
fn rates(train: &[(usize, Kr16Descriptor)], test: &[(usize, Kr16Descriptor)], label: &str) -> Vec<(FeatureSet, f64)> {
    let mut rates = Vec::new();
    for features in FeatureSet::PAPER {
        let samples: Vec<(Vec<f32>, usize)> = train.iter().map(|(c, d)| (d.vector(features), *c)).collect();
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), features.len()).expect("net");
        net.train(&samples).expect("train");
        let mut ok = 0;
        let mut confusions = Vec::new();
        for (c, d) in test {
            match net.predict(&d.vector(features)).expect("predict").map(|p| p.class) {
                Some(p) if p == *c => ok += 1,
                p => confusions.push(format!("{}→{}", PartKind::WORKPIECES[*c].short_name(), p.map_or("none", |p| PartKind::WORKPIECES[p].short_name()))),
            }
        }
        let rate = ok as f64 / test.len() as f64;
        println!("{label} {:>14}: {ok}/{} = {:.1} % ({} categories) errors: {}", features.name(), test.len(), 100.0 * rate, net.categories(), confusions.join(" "));
        rates.push((features, rate));
    }
    rates
}

#[test]
fn eight_workpieces_are_told_apart() {
    // About 5 s in release, 45 s unoptimised: debug builds run it only on request.
    if cfg!(debug_assertions) && std::env::var_os("RUN_SLOW_TESTS").is_none() {
        println!("skipping in a debug build (set RUN_SLOW_TESTS=1, or test with --release)");
        return;
    }
    let train_scenes: Vec<_> = (1..=3).map(scene).collect();
    let test_scenes: Vec<_> = (11..=13).map(scene).collect();
    let run = |binning: DepthBinning, label: &str| {
        let train: Vec<_> = train_scenes.iter().flat_map(|(l, r, p)| describe(l, r, p, binning)).collect();
        let test: Vec<_> = test_scenes.iter().flat_map(|(l, r, p)| describe(l, r, p, binning)).collect();
        assert_eq!((train.len(), test.len()), (24, 24));
        rates(&train, &test, label)
    };
    let rate = |rates: &[(FeatureSet, f64)], f: FeatureSet| rates.iter().find(|r| r.0 == f).map_or(0.0, |r| r.1);
    // Measured when written. BOF alone cannot tell a rounded part from the pyramidal one
    // with the same section (every BOF error is such a pair); depth alone gets the top right
    // but confuses sections; together they separate them, as in the paper (whose real-cell
    // rates are 99.8 % for BOF and 100 % for all three). SFS is the weakest cue here: the
    // parts carry a light texture for the stereo matcher, which SFS reads as shape.
    //
    // Default binning (depth below the object's top): BOF 54 %, SFS 42 %, Depth 50 %,
    // BOF+SFS 71 %, BOF+Depth 92 %, all three 92 %.
    let below = run(DepthBinning::DepthBelowTop { range_m: 0.04 }, "below-top");
    let best_single = |r: &[(FeatureSet, f64)]| rate(r, FeatureSet::BOF).max(rate(r, FeatureSet::SFS)).max(rate(r, FeatureSet::DEPTH));
    assert!(rate(&below, FeatureSet::ALL) >= 0.875, "{below:?}");
    assert!(rate(&below, FeatureSet::ALL) > best_single(&below) + 0.15, "{below:?}");
    // Height above the (textured) table: BOF+Depth 100 %, all three 87.5 %.
    let above = run(DepthBinning::HeightAboveSurround { max_height_m: 0.05 }, "above-table");
    assert!(rate(&above, FeatureSet::PAPER[4]) >= 0.95, "{above:?}");
    assert!(rate(&above, FeatureSet::ALL) >= 0.85, "{above:?}");
}
