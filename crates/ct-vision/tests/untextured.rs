//! Untextured parts on an untextured table, as celltwin's renderer draws them (uniform
//! Lambertian albedos, sensor noise only): the matcher finds disparities on the parts'
//! shading and edges but hardly any on the table, so the support's height is unknown, and
//! the default depth binning (below the object's top) and the highest point still work.

use ct_types::{CameraIntrinsics, PartKind, StereoCalibration};
use ct_vision::descriptor::{PairConfig, describe_pair};
use ct_vision::segment::{Polarity, SegmentConfig, Threshold};
use ct_vision::sfs::LightCalibration;
use ct_vision::synth::{TablePart, table_scene_textured};

#[test]
fn every_part_is_described_and_its_top_located() {
    let cal = StereoCalibration { intrinsics: CameraIntrinsics::from_lens(640, 480, 3.8e-3, 7.4e-6), baseline_m: 0.12 };
    let parts: Vec<TablePart> = (0..8)
        .map(|k| TablePart::workpiece(PartKind::WORKPIECES[k], [-0.18 + 0.12 * (k % 4) as f64, -0.06 + 0.12 * (k / 4) as f64], 0.3).expect("part"))
        .collect();
    let light_dir = [0.3, -0.2, -0.93];
    let (left, right) = table_scene_textured(&cal, 0.5, &parts, light_dir, 1, 0.0, 0.0);
    let light = LightCalibration { direction_in_camera: light_dir, albedo_grey: Some(220.0), ambient_grey: 20.0 };
    let segment = SegmentConfig { threshold: Threshold::Fixed(58), polarity: Polarity::Bright, ..SegmentConfig::default() };
    let config = PairConfig { segment, ..PairConfig::for_rig(&cal, 0.42, 0.55) };
    let (disparity, observations) = describe_pair(&left, &right, &cal, &light, &config).expect("pair");
    // Measured when written: 6 % of the image has a disparity (the parts), 28–77 % of each
    // part after the neighbour-support filter, tops within 5 mm of the truth (0.465 m).
    assert!(disparity.density() < 0.2, "density {}", disparity.density());
    assert_eq!(observations.len(), 8);
    for o in &observations {
        assert!(o.descriptor.is_ok(), "object {}: {:?}", o.blob.index, o.descriptor);
        let depth = o.depth.expect("depth");
        let top_z = depth.highest_point_in_camera[2];
        println!("object {}: valid {:.2}, top z {top_z:.4} m, surround {:?}", o.blob.index, depth.valid_fraction, depth.surround_depth_m);
        assert!((top_z - 0.465).abs() < 0.006, "object {}: top at {top_z} m", o.blob.index);
        assert!(depth.valid_fraction > 0.2);
    }
    // The untextured table is not matched: no support, no height.
    assert!(observations.iter().filter(|o| o.depth.is_some_and(|d| d.height_m.is_none())).count() >= 6);
}
