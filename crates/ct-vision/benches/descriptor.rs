//! Descriptor extraction for one 640×480 pair: block matching, segmentation and the
//! 531-element descriptor of every object, on a synthetic table scene with the eight KR16
//! workpieces seen from 0.5 m; and the parts separately (one object's SFS, BOF, depth).

use criterion::{Criterion, criterion_group, criterion_main};
use ct_types::{CameraIntrinsics, PartKind, StereoCalibration};
use ct_vision::descriptor::{PairConfig, describe_pair};
use ct_vision::segment::{Polarity, SegmentConfig, Threshold, segment_objects};
use ct_vision::sfs::{LightCalibration, SfsConfig, analyse_blob};
use ct_vision::stereo::{StereoMatchConfig, block_match};
use ct_vision::synth::{TablePart, table_scene};

fn descriptor(c: &mut Criterion) {
    let cal = StereoCalibration { intrinsics: CameraIntrinsics::from_lens(640, 480, 3.8e-3, 7.4e-6), baseline_m: 0.12 };
    let parts: Vec<TablePart> = (0..8)
        .map(|k| TablePart::workpiece(PartKind::WORKPIECES[k], [-0.18 + 0.12 * (k % 4) as f64, -0.06 + 0.12 * (k / 4) as f64], 0.4 * k as f64).expect("part"))
        .collect();
    let light_dir = [0.3, -0.2, -0.93];
    let (left, right) = table_scene(&cal, 0.5, &parts, light_dir, 1);
    let light = LightCalibration { direction_in_camera: light_dir, albedo_grey: Some(220.0), ambient_grey: 20.0 };
    let segment = SegmentConfig { threshold: Threshold::Fixed(58), polarity: Polarity::Bright, ..SegmentConfig::default() };
    let config = PairConfig { segment, stereo: StereoMatchConfig::for_depth_range(&cal, 0.42, 0.55), ..PairConfig::default() };
    let (_, obs) = describe_pair(&left, &right, &cal, &light, &config).expect("pair");
    println!("{} objects, {} described", obs.len(), obs.iter().filter(|o| o.descriptor.is_ok()).count());
    let blobs = segment_objects(&left, &segment).expect("segments");
    let mut group = c.benchmark_group("descriptor_640x480");
    group.sample_size(20);
    group.bench_function("describe_pair (8 objects)", |b| b.iter(|| describe_pair(&left, &right, &cal, &light, &config).expect("pair")));
    group.bench_function("block_match 48 disparities", |b| b.iter(|| block_match(&left, &right, &config.stereo).expect("match")));
    group.bench_function("segment_objects", |b| b.iter(|| segment_objects(&left, &segment).expect("segments")));
    group.bench_function("bof (one object)", |b| b.iter(|| ct_vision::bof::bof(&blobs[0]).expect("bof")));
    group.bench_function("sfs (one object)", |b| b.iter(|| analyse_blob(&left, &blobs[0], &light, &SfsConfig::default()).expect("sfs")));
    group.finish();
}

criterion_group!(benches, descriptor);
criterion_main!(benches);
