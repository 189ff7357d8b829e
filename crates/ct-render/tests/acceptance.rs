//! Acceptance tests: "realistic" turned into numbers, on hand-made scenes (no physics).
//!
//! Each test prints its measured figure on a line starting with `ACCEPT` (see them with
//! `cargo test --release -p ct-render --test acceptance -- --nocapture`).

use ct_render::fixtures::{self, SceneBuilder};
use ct_render::{Camera, RenderError, RenderOptions, Renderer, SensorFrame, SensorOutput, export};
use ct_types::na::Translation3;
use ct_types::sensor::{CameraNoise, StripeProjector};
use ct_types::{
    BodyClass, CameraIntrinsics, DefocusConfig, Distortion, Image, InstanceId, Iso3, Material, Point3, SceneSnapshot, SensorConfig, SensorModel, Shape, StereoConfig, TofConfig,
    UnitQuat, Vec3, Visual,
};

/// A plate whose near face (body `z = 0`) passes through the body origin, facing `−z`.
fn plate(b: &mut SceneBuilder, name: &str, world_from_body: Iso3, half: [f64; 2], albedo: f64) -> InstanceId {
    let visuals = vec![Visual { body_from_shape: Iso3::translation(0.0, 0.0, 0.005), shape: Shape::Cuboid { half_extents: [half[0], half[1], 0.005] }, material: Material::matte(albedo) }];
    b.add_body(name, BodyClass::Fixture { fixture: name.into() }, world_from_body, std::sync::Arc::new(visuals))
}

fn at(x: f64, y: f64, z: f64) -> Iso3 {
    Iso3::translation(x, y, z)
}

fn posed(xyz: [f64; 3], rpy: [f64; 3]) -> Iso3 {
    Iso3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuat::from_euler_angles(rpy[0], rpy[1], rpy[2]))
}

fn render(snapshot: &SceneSnapshot, name: &str, model: SensorModel, seed: u64) -> SensorFrame {
    Renderer::new().render_sensor(snapshot, &fixtures::sensor(name, model), seed, 0).expect("renders")
}

fn quiet() -> CameraNoise {
    CameraNoise { enabled: false, ..CameraNoise::default() }
}

#[test]
fn noise_free_depth_of_a_plane_is_within_half_a_millimetre() {
    let k = CameraIntrinsics::ideal(640, 480, 514.0);
    let mut worst: f64 = 0.0;
    for (distance, tilt_deg) in [(0.5, 0.0), (1.3, 0.0), (2.7, 0.0), (1.0, 35.0), (0.8, -50.0)] {
        let mut b = SceneBuilder::new().ambient(1.0);
        let pose = posed([0.0, 0.0, distance], [0.0, f64::to_radians(tilt_deg), 0.0]);
        let id = plate(&mut b, "plate", pose, [3.0, 3.0], 0.8);
        let snapshot = b.build();
        let view = Renderer::new().render_view(&snapshot, &Camera::new("cam", k, Iso3::identity()).expect("camera")).expect("view");
        // The plane n·(p − t) = 0 meets ray (x, y, 1) at z = n·t / n·(x, y, 1).
        let n = pose.rotation * Vec3::z();
        let t = pose.translation.vector;
        let mut covered = 0;
        for v in 0..480 {
            for u in 0..640 {
                if *view.instance.get(u, v) != id.0 {
                    continue;
                }
                covered += 1;
                let r = Vec3::new((u as f64 - k.cx) / k.fx, (v as f64 - k.cy) / k.fy, 1.0);
                let z = n.dot(&t) / n.dot(&r);
                let err = (f64::from(*view.depth.get(u, v)) - z).abs();
                worst = worst.max(err);
                assert!(err < 0.5e-3, "plane at {distance} m tilted {tilt_deg}°: pixel ({u}, {v}) depth {} vs {z}", view.depth.get(u, v));
            }
        }
        assert!(covered > 200_000, "the plane should fill the view, covered {covered}");
    }
    println!("ACCEPT plane depth: worst error {:.2e} m over 5 planes (limit 5e-4 m)", worst);
}

/// Centroid of the pixels above `threshold`.
fn centroid(img: &Image<u8>, threshold: u8) -> (f64, f64, usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for v in 0..img.height() {
        for u in 0..img.width() {
            if *img.get(u, v) > threshold {
                sx += u as f64;
                sy += v as f64;
                n += 1;
            }
        }
    }
    (sx / n as f64, sy / n as f64, n)
}

#[test]
fn rendered_disparity_of_a_plane_equals_f_b_over_z() {
    let cfg = StereoConfig { noise: quiet(), exposure: 200.0, ..StereoConfig::default() };
    let k = cfg.intrinsics();
    let fb = cfg.calibration().focal_baseline_px_m();
    for z in [0.6, 1.0, 1.6] {
        // A frontal plate turned in its own plane, so that its silhouette's centroid is
        // sub-pixel accurate, centred between the two cameras.
        let mut b = SceneBuilder::new().ambient(1.0);
        let id = plate(&mut b, "plate", posed([cfg.baseline_m / 2.0, 0.02, z], [0.0, 0.0, 0.5]), [0.07, 0.05], 0.8);
        let snapshot = b.sensor("bb2", Iso3::identity()).build();
        let frame = render(&snapshot, "bb2", SensorModel::Stereo(cfg), 1);
        let SensorOutput::Stereo(pair) = &frame.output else { panic!("stereo") };
        let (ul, vl, nl) = centroid(&pair.left, 100);
        let (ur, vr, nr) = centroid(&pair.right, 100);
        let expect = fb / z;
        let measured = ul - ur;
        println!("ACCEPT stereo z = {z} m: centroid disparity {measured:.4} px vs f·b/z = {expect:.4} px (error {:.4} px)", measured - expect);
        assert!((measured - expect).abs() < 0.05, "z = {z}: disparity {measured} vs {expect}");
        assert!((vl - vr).abs() < 0.02 && nl.abs_diff(nr) < nl / 100, "rectified rows: {vl} vs {vr}, {nl} vs {nr} px");
        let expect_ul = k.fx * (cfg.baseline_m / 2.0) / z + k.cx;
        assert!((ul - expect_ul).abs() < 0.05, "left centroid {ul} vs {expect_ul}");
        // Ground truth disparity is f·b/z of the ground-truth depth, pixel by pixel.
        let d = frame.ground_truth.disparity_px.as_ref().expect("disparity");
        for (i, (&disp, &depth)) in d.as_slice().iter().zip(frame.ground_truth.depth.as_slice()).enumerate() {
            if frame.ground_truth.instance.as_slice()[i] == id.0 {
                assert!((f64::from(disp) - fb / z).abs() < 1e-3 && (f64::from(depth) - z).abs() < 1e-5);
            }
        }
    }
}

/// Blur diameter (px) of the step edge in the middle row: `4·√(var − 1/12)` of the line
/// spread (the pixel-integrated disc has variance `b²/16 + 1/12` along one axis).
fn measured_blur_diameter(img: &Image<u8>) -> f64 {
    let v = img.height() / 2;
    let row: Vec<f64> = (0..img.width()).map(|u| f64::from(*img.get(u, v))).collect();
    let (lo, hi) = (row[0], row[row.len() - 1]);
    let e: Vec<f64> = row.iter().map(|x| (x - lo) / (hi - lo)).collect();
    let lsf: Vec<f64> = e.windows(2).map(|w| w[1] - w[0]).collect();
    let total: f64 = lsf.iter().sum();
    let mean: f64 = lsf.iter().enumerate().map(|(i, l)| (i as f64 + 0.5) * l).sum::<f64>() / total;
    let var: f64 = lsf.iter().enumerate().map(|(i, l)| (i as f64 + 0.5 - mean).powi(2) * l).sum::<f64>() / total;
    4.0 * (var - 1.0 / 12.0).max(0.0).sqrt()
}

#[test]
fn defocus_blur_of_a_step_edge_matches_the_thin_lens_within_five_percent() {
    // Projector off, uniform light: a black/white step on one frontal plane.
    let projector = StripeProjector { irradiance: 0.0, ..StripeProjector::default() };
    let cfg = DefocusConfig { width: 320, height: 240, exposure: 250.0, projector, noise: quiet(), ..DefocusConfig::default() };
    let (s_near, s_far) = (cfg.sensor_distance_near_m(), cfg.sensor_distance_far_m());
    for (u, image) in [(0.75, "near"), (0.86, "near"), (1.0, "near"), (0.86, "far"), (0.62, "far")] {
        let mut b = SceneBuilder::new().ambient(1.0);
        plate(&mut b, "dark", at(-0.5, 0.0, u), [0.5, 0.5], 0.0);
        plate(&mut b, "bright", at(0.5, 0.0, u), [0.5, 0.5], 1.0);
        let snapshot = b.sensor("dfd", Iso3::identity()).build();
        let frame = render(&snapshot, "dfd", SensorModel::Defocus(cfg), 1);
        let SensorOutput::Defocus(d) = &frame.output else { panic!("defocus") };
        let (img, s) = if image == "near" { (&d.near, s_near) } else { (&d.far, s_far) };
        let expect = cfg.blur_diameter_m(u, s) / cfg.pixel_pitch_m;
        let got = measured_blur_diameter(img);
        let err = (got - expect) / expect;
        println!("ACCEPT defocus {image} image, u = {u} m: blur {got:.3} px vs thin lens {expect:.3} px ({:+.1} %)", 100.0 * err);
        assert!(err.abs() < 0.05, "{image}, u = {u}: {got} vs {expect}");
        let gt = &frame.ground_truth.blur_diameter_px.as_ref().expect("blur")[usize::from(image == "far")];
        assert!((f64::from(*gt.get(160, 120)) - expect).abs() < 1e-3);
    }
    // The bin floor 0.86 m below the sensor lies between the focal planes.
    assert!(cfg.focus_near_m < 0.86 && 0.86 < cfg.focus_far_m);
}

/// Standard deviation of (measured − true range) over the central `half·2` square.
fn tof_sigma(frame: &SensorFrame, half: usize) -> f64 {
    let SensorOutput::Tof(t) = &frame.output else { panic!("tof") };
    let range = frame.ground_truth.range_m.as_ref().expect("range");
    let (cx, cy) = (t.distance.width() / 2, t.distance.height() / 2);
    let mut errs = Vec::new();
    for v in cy - half..cy + half {
        for u in cx - half..cx + half {
            errs.push(f64::from(*t.distance.get(u, v)) - f64::from(*range.get(u, v)));
        }
    }
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (errs.len() - 1) as f64).sqrt()
}

fn wall(distance: f64, albedo: f64) -> SceneSnapshot {
    let mut b = SceneBuilder::new();
    plate(&mut b, "wall", at(0.0, 0.0, distance), [4.0, 4.0], albedo);
    b.sensor("sr4000", Iso3::identity()).build()
}

#[test]
fn tof_noise_on_a_white_wall_at_1_3_m_is_4_mm_and_rises_as_albedo_falls() {
    let cfg = TofConfig::default();
    let sigmas: Vec<f64> = [0.9, 0.45, 0.2].iter().map(|&albedo| tof_sigma(&render(&wall(1.3, albedo), "sr4000", SensorModel::Tof(cfg), 7), 20)).collect();
    println!("ACCEPT tof σ at 1.3 m: albedo 0.9 → {:.2} mm, 0.45 → {:.2} mm, 0.2 → {:.2} mm (1600 px each)", 1e3 * sigmas[0], 1e3 * sigmas[1], 1e3 * sigmas[2]);
    assert!((0.003..=0.005).contains(&sigmas[0]), "σ on the white wall {} m, expected 4 mm ± 25 %", sigmas[0]);
    assert!(sigmas[1] > 1.3 * sigmas[0] && sigmas[2] > 1.3 * sigmas[1], "σ must rise as albedo falls: {sigmas:?}");
    // Farther and darker is noisier too; closer is quieter.
    let near = tof_sigma(&render(&wall(0.8, 0.9), "sr4000", SensorModel::Tof(cfg), 7), 20);
    assert!(near < sigmas[0], "{near} vs {}", sigmas[0]);
}

#[test]
fn tof_phase_wraps_at_the_ambiguity_range() {
    let cfg = TofConfig { noise_enabled: false, ..TofConfig::default() };
    let l = cfg.ambiguity_range_m();
    assert!((l - 4.9965).abs() < 1e-3);
    for (z, expect) in [(4.5, 4.5), (6.0, 6.0 - l), (7.2, 7.2 - l)] {
        let frame = render(&wall(z, 0.9), "sr4000", SensorModel::Tof(cfg), 1);
        let SensorOutput::Tof(t) = &frame.output else { panic!("tof") };
        // The centre pixels (an even image: four around the axis) look almost straight.
        let (u, v) = (88, 72);
        let range = f64::from(*frame.ground_truth.range_m.as_ref().expect("range").get(u, v));
        let expect = expect + (range - z);
        let got = f64::from(*t.distance.get(u, v));
        println!("ACCEPT tof wall at {z} m reads {got:.4} m (expected {expect:.4} m, ambiguity {l:.4} m)");
        assert!((got - expect).abs() < 1e-3, "wall at {z}: {got} vs {expect}");
    }
}

#[test]
fn tof_mixes_phasors_at_depth_edges_into_flying_pixels() {
    let mut b = SceneBuilder::new();
    // The edge at x = 1 cm falls inside a pixel (not between two).
    plate(&mut b, "front", at(-0.49, 0.0, 1.0), [0.5, 1.0], 0.8);
    plate(&mut b, "back", at(0.0, 0.0, 2.0), [3.0, 3.0], 0.8);
    let snapshot = b.sensor("sr4000", Iso3::identity()).build();
    // Pixels more than 5 cm off the surface at their centre.
    let flying = |supersample| {
        let cfg = TofConfig { noise_enabled: false, supersample, ..TofConfig::default() };
        let frame = render(&snapshot, "sr4000", SensorModel::Tof(cfg), 1);
        let SensorOutput::Tof(t) = &frame.output else { panic!("tof") };
        let range = frame.ground_truth.range_m.expect("range");
        t.distance.as_slice().iter().zip(range.as_slice()).filter(|(d, r)| (*d - *r).abs() > 0.05).count()
    };
    let (one, three) = (flying(1), flying(3));
    println!("ACCEPT tof flying pixels along a 1 m / 2 m edge: {three} with 3×3 sub-samples, {one} with 1");
    assert_eq!(one, 0);
    assert!(three >= 100, "a 144-row edge should leave flying pixels, found {three}");
}

#[test]
fn tof_multipath_biases_distances_long_where_surfaces_face_each_other() {
    // A back wall at z = 2 and a side wall at x = 0.6 meeting in a concave corner.
    let mut b = SceneBuilder::new();
    plate(&mut b, "back", at(0.0, 0.0, 2.0), [3.0, 3.0], 0.8);
    plate(&mut b, "side", posed([0.6, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]), [3.0, 3.0], 0.8);
    let corner = b.sensor("sr4000", Iso3::identity()).build();
    // Mean error over the back wall in row 72, columns 20..150 (x from −0.6 to 0.57 m).
    let bias = |snapshot: &SceneSnapshot, multipath| {
        let cfg = TofConfig { noise_enabled: false, multipath, ..TofConfig::default() };
        let frame = render(snapshot, "sr4000", SensorModel::Tof(cfg), 1);
        let SensorOutput::Tof(t) = &frame.output else { panic!("tof") };
        let range = frame.ground_truth.range_m.expect("range");
        let e: Vec<f64> = (20..150).map(|u| f64::from(*t.distance.get(u, 72)) - f64::from(*range.get(u, 72))).collect();
        e.iter().sum::<f64>() / e.len() as f64
    };
    let (off, one, two) = (bias(&corner, 0.0), bias(&corner, 1.0), bias(&corner, 2.0));
    let lone = bias(&wall(2.0, 0.8), 1.0);
    println!("ACCEPT tof multipath on the back wall of a corner: {:.2} mm at strength 1, {:.2} mm at 2, {:.3} mm off; a lone wall {:.3} mm", 1e3 * one, 1e3 * two, 1e3 * off, 1e3 * lone);
    assert!(off.abs() < 1e-4 && lone.abs() < 1e-4, "no facing surface, no bias: {off} {lone}");
    assert!(one > 1e-3, "multipath must bias long: {one}");
    assert!((two / one - 2.0).abs() < 0.6, "bias should grow with strength: {one} → {two}");
}

#[test]
fn tof_saturates_up_close() {
    let cfg = TofConfig::default();
    let frame = render(&wall(0.15, 1.0), "sr4000", SensorModel::Tof(cfg), 1);
    let SensorOutput::Tof(t) = &frame.output else { panic!("tof") };
    assert_eq!(*t.confidence.get(88, 72), 0.0);
    assert_eq!(*t.distance.get(88, 72), 0.0);
    assert!((f64::from(*t.amplitude.get(88, 72)) - cfg.saturation_rel).abs() < 1e-3);
    let ok = render(&wall(1.3, 0.9), "sr4000", SensorModel::Tof(cfg), 1);
    let SensorOutput::Tof(t) = &ok.output else { panic!("tof") };
    let c = *t.confidence.get(88, 72);
    assert!(c > 0.9, "the reference wall is measured confidently: {c}");
}

fn all_sensors() -> (SceneSnapshot, Vec<SensorConfig>) {
    let mut snapshot = fixtures::bin_scene(8, 3);
    for name in ["dfd", "sr4000"] {
        snapshot.sensors.push(ct_types::snapshot::SensorPose { name: name.into(), world_from_sensor: fixtures::looking_at([0.0, 0.0, 0.86], [0.0, 0.0, 0.0]) });
    }
    let dfd = DefocusConfig { width: 160, height: 120, ..DefocusConfig::default() };
    let sensors = vec![
        fixtures::sensor("top", SensorModel::Stereo(StereoConfig::default())),
        fixtures::sensor("dfd", SensorModel::Defocus(dfd)),
        fixtures::sensor("sr4000", SensorModel::Tof(TofConfig::default())),
    ];
    (snapshot, sensors)
}

fn files(snapshot: &SceneSnapshot, sensor: &SensorConfig, seed: u64) -> Vec<(String, Vec<u8>)> {
    export::export_frame(&Renderer::new().render_sensor(snapshot, sensor, seed, 0).expect("renders")).expect("exports")
}

#[test]
fn same_seed_same_bytes_other_seed_other_noise_any_thread_count() {
    let (snapshot, sensors) = all_sensors();
    for sensor in &sensors {
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool").install(|| files(&snapshot, sensor, 5));
        let many = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("pool").install(|| files(&snapshot, sensor, 5));
        assert_eq!(one, many, "{}: threads changed the bytes", sensor.name);
        let again = files(&snapshot, sensor, 5);
        assert_eq!(one, again, "{}: same seed, other bytes", sensor.name);
        let other = files(&snapshot, sensor, 6);
        // Noisy images differ; ground truth does not.
        let differs = |suffix: &str| {
            let a = one.iter().find(|(n, _)| n.ends_with(suffix)).expect("file");
            let b = other.iter().find(|(n, _)| n.ends_with(suffix)).expect("file");
            a.1 != b.1
        };
        let noisy = match sensor.model {
            SensorModel::Stereo(_) => "_left.png",
            SensorModel::Defocus(_) => "_near.png",
            SensorModel::Tof(_) => "_distance.png",
        };
        assert!(differs(noisy), "{}: another seed gave the same noise", sensor.name);
        assert!(!differs("_depth.png") && !differs("_instance.png"), "{}: ground truth depends on the seed", sensor.name);
    }
    println!("ACCEPT determinism: stereo, defocus and tof exports identical for 1 and 3 threads and across runs; seed 6 differs from 5");
}

/// Whether the ray `r` from the origin hits the box `half` at `world_from_box`.
fn ray_hits_box(r: Vec3, world_from_box: &Iso3, half: f64) -> bool {
    let o = world_from_box.inverse() * Point3::origin();
    let d = world_from_box.inverse_transform_vector(&r);
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        let (a, b) = ((-half - o[k]) / d[k], (half - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    t0 <= t1
}

#[test]
fn silhouette_of_a_cube_matches_its_analytic_projection() {
    let half = 0.05;
    let pose = posed([0.04, -0.03, 0.7], [0.3, 0.5, 0.7]);
    let mut b = SceneBuilder::new().ambient(1.0);
    let visuals = vec![Visual { body_from_shape: Iso3::identity(), shape: Shape::Cuboid { half_extents: [half; 3] }, material: Material::matte(0.5) }];
    let id = b.add_body("cube", BodyClass::Fixture { fixture: "cube".into() }, pose, std::sync::Arc::new(visuals));
    let snapshot = b.build();
    let mut k = CameraIntrinsics::ideal(640, 480, 514.0);
    for distorted in [false, true] {
        if distorted {
            k.distortion = Distortion { k1: -0.22, k2: 0.06, p1: 0.001, p2: -0.0008, k3: 0.0 };
        }
        let view = Renderer::new().render_view(&snapshot, &Camera::new("cam", k, Iso3::identity()).expect("camera")).expect("view");
        let (mut both, mut only_render, mut only_truth) = (0, 0, 0);
        for v in 0..480 {
            for u in 0..640 {
                let truth = ray_hits_box(k.ray(u as f64, v as f64), &pose, half);
                let drawn = *view.instance.get(u, v) == id.0;
                match (drawn, truth) {
                    (true, true) => both += 1,
                    (true, false) => only_render += 1,
                    (false, true) => only_truth += 1,
                    _ => {}
                }
            }
        }
        let iou = f64::from(both) / f64::from(both + only_render + only_truth);
        println!("ACCEPT cube silhouette ({}): {both} px agree, {only_render} drawn outside, {only_truth} missed, IoU {iou:.5}", if distorted { "distorted" } else { "pinhole" });
        assert!(both > 5_000);
        // Pixel centres within the 1/256 px snapping of an edge may go either way.
        assert!(only_render + only_truth <= 3, "{only_render} + {only_truth} pixels disagree with the analytic silhouette");
    }
}

#[test]
fn bad_input_is_an_error_naming_what_is_wrong() {
    let (snapshot, sensors) = all_sensors();
    let missing = fixtures::sensor("nowhere", SensorModel::Tof(TofConfig::default()));
    let err = Renderer::new().render_sensor(&snapshot, &missing, 1, 0).expect_err("missing sensor");
    assert!(matches!(err, RenderError::SensorNotInSnapshot { .. }) && err.to_string().contains("nowhere") && err.to_string().contains("top"), "{err}");
    let mut nan = snapshot.clone();
    nan.bodies[3].world_from_body.translation.vector.y = f64::NAN;
    let err = Renderer::new().render_sensor(&nan, &sensors[0], 1, 0).expect_err("nan pose");
    assert!(err.to_string().contains(&snapshot.bodies[3].name), "{err}");
    let mut nan_sensor = snapshot.clone();
    nan_sensor.sensors[0].world_from_sensor.translation.vector.x = f64::INFINITY;
    assert!(matches!(Renderer::new().render_sensor(&nan_sensor, &sensors[0], 1, 0), Err(RenderError::NonFinitePose { .. })));
    let bad_stereo = fixtures::sensor("top", SensorModel::Stereo(StereoConfig { width: 0, ..StereoConfig::default() }));
    let err = Renderer::new().render_sensor(&snapshot, &bad_stereo, 1, 0).expect_err("zero width");
    assert!(matches!(err, RenderError::Camera { .. }) && err.to_string().contains("top"), "{err}");
    let bad_tof = fixtures::sensor("sr4000", SensorModel::Tof(TofConfig { modulation_hz: 0.0, ..TofConfig::default() }));
    let err = Renderer::new().render_sensor(&snapshot, &bad_tof, 1, 0).expect_err("no modulation");
    assert!(err.to_string().contains("sr4000.modulation_hz"), "{err}");
    let bad_dfd = fixtures::sensor("dfd", SensorModel::Defocus(DefocusConfig { focus_far_m: 0.5, ..DefocusConfig::default() }));
    let err = Renderer::new().render_sensor(&snapshot, &bad_dfd, 1, 0).expect_err("far before near");
    assert!(err.to_string().contains("focus_far_m"), "{err}");
    let mut dark = snapshot.clone();
    dark.lighting.lights[0].dimmer = 2.0;
    let err = Renderer::new().render_sensor(&dark, &sensors[0], 1, 0).expect_err("dimmer");
    assert!(err.to_string().contains("dimmer"), "{err}");
    let mut options = RenderOptions::default();
    options.near_m = -1.0;
    let err = Renderer::with_options(options).render_sensor(&snapshot, &sensors[0], 1, 0).expect_err("near");
    assert!(err.to_string().contains("near_m"), "{err}");
}

#[test]
fn export_writes_pngs_in_millimetres_and_camera_json() {
    let (snapshot, sensors) = all_sensors();
    for sensor in &sensors {
        let frame = Renderer::new().render_sensor(&snapshot, sensor, 2, 4).expect("renders");
        let files = export::export_frame(&frame).expect("exports");
        let get = |suffix: &str| &files.iter().find(|(n, _)| *n == format!("{}_{suffix}", sensor.name)).unwrap_or_else(|| panic!("{suffix} missing")).1;
        let info: export::CameraInfo = serde_json::from_slice(get("camera.json")).expect("json");
        assert_eq!(info.intrinsics, frame.ground_truth.intrinsics);
        assert_eq!((info.frame_index, info.seed, info.sensor.as_str()), (4, 2, sensor.name.as_str()));
        assert_eq!(info.instances.len(), snapshot.bodies.len());
        for entry in &info.images {
            assert!(files.iter().any(|(n, _)| *n == entry.file), "listed {} not exported", entry.file);
        }
        let depth = image::load_from_memory(get("depth.png")).expect("png").into_luma16();
        let scale = info.images.iter().find(|e| e.file.ends_with("_depth.png")).and_then(|e| e.scale).expect("scale");
        assert_eq!(scale, 0.001);
        let (w, h) = (frame.ground_truth.depth.width(), frame.ground_truth.depth.height());
        let (u, v) = (w as u32 / 2, h as u32 / 2);
        let mm = f64::from(depth.get_pixel(u, v).0[0]);
        let z = f64::from(*frame.ground_truth.depth.get(u as usize, v as usize));
        assert!((mm * scale - z).abs() <= 0.0005 + 1e-9, "{}: {mm} mm vs {z} m", sensor.name);
    }
}

/// Whether the segment from `p` to `q` passes through the box `half` at `world_from_box`.
fn segment_hits_box(p: Point3, q: Point3, world_from_box: &Iso3, half: [f64; 3]) -> bool {
    let o = world_from_box.inverse() * p;
    let d = world_from_box.inverse_transform_vector(&(q - p));
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        let (a, b) = ((-half[k] - o[k]) / d[k], (half[k] - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    t0 <= t1
}

/// A floor at z = 0 seen from 1.2 m above, with a 10 cm box standing on it.
fn floor_and_box() -> (SceneBuilder, Iso3, [f64; 3], Camera) {
    let mut b = SceneBuilder::new().ambient(0.2);
    plate(&mut b, "floor", posed([0.0, 0.0, 0.0], [std::f64::consts::PI, 0.0, 0.0]), [2.0, 2.0], 0.7);
    let half = [0.05, 0.05, 0.05];
    let box_pose = posed([0.0, 0.0, 0.05], [0.0, 0.0, 0.4]);
    let visuals = vec![Visual { body_from_shape: Iso3::identity(), shape: Shape::Cuboid { half_extents: half }, material: Material::matte(0.7) }];
    b.add_body("box", BodyClass::Fixture { fixture: "box".into() }, box_pose, std::sync::Arc::new(visuals));
    let camera = Camera::new("cam", CameraIntrinsics::ideal(320, 240, 300.0), fixtures::looking_at([0.0, -0.3, 1.2], [0.0, 0.0, 0.0])).expect("camera");
    (b, box_pose, half, camera)
}

/// Counts floor pixels (a) surely in the shadow of the box from `source` and at the ambient
/// level in `shadowed`, (b) surely lit and equal in `shadowed` and `lit`.
fn shadow_check(shadowed: &ct_render::View, lit: &ct_render::View, source: Point3, box_pose: &Iso3, half: [f64; 3], floor_id: u32, unlit_level: f32) -> (usize, usize, usize, usize) {
    let (mut dark_ok, mut dark_bad, mut lit_ok, mut lit_bad) = (0, 0, 0, 0);
    let k = shadowed.camera.intrinsics;
    for v in 0..k.height as usize {
        for u in 0..k.width as usize {
            if *shadowed.instance.get(u, v) != floor_id {
                continue;
            }
            let z = f64::from(*shadowed.depth.get(u, v));
            let p = shadowed.camera.world_from_camera * k.unproject(u as f64, v as f64, z);
            // Surely in shadow or surely lit: the same for points 1 cm around.
            let verdicts: Vec<bool> = [[0.0, 0.0], [0.01, 0.0], [-0.01, 0.0], [0.0, 0.01], [0.0, -0.01]]
                .iter()
                .map(|d| segment_hits_box(Point3::new(p.x + d[0], p.y + d[1], p.z + 1e-4), source, box_pose, half))
                .collect();
            let (s, l) = (*shadowed.intensity.get(u, v), *lit.intensity.get(u, v));
            if verdicts.iter().all(|&h| h) {
                if (s - unlit_level).abs() < 1e-3 * unlit_level.max(1e-3) { dark_ok += 1 } else { dark_bad += 1 }
            } else if verdicts.iter().all(|&h| !h) {
                if (s - l).abs() <= 1e-5 * l.max(1e-6) { lit_ok += 1 } else { lit_bad += 1 }
            }
        }
    }
    (dark_ok, dark_bad, lit_ok, lit_bad)
}

#[test]
fn lights_and_projectors_cast_shadows_without_acne() {
    let (b, box_pose, half, camera) = floor_and_box();
    let spot = [0.5, 0.3, 0.9];
    let spot_light = ct_types::Light {
        name: "reflector".into(),
        position: spot,
        kind: ct_types::LightKind::Spot { target: [0.0, 0.0, 0.0], cone_half_angle_deg: 40.0, penumbra_deg: 10.0 },
        intensity: 1.5,
        dimmer: 0.8,
        shadows: true,
    };
    let point_light = ct_types::Light { name: "bulb".into(), position: [-0.4, 0.2, 0.7], kind: ct_types::LightKind::Point, intensity: 1.0, dimmer: 1.0, shadows: true };
    for light in [spot_light, point_light] {
        let source = Point3::from(light.position);
        let snapshot = b.clone().light(light.clone()).build();
        let floor_id = snapshot.body_named("floor").expect("floor").id.0;
        let shadowed = Renderer::new().render_view(&snapshot, &camera).expect("view");
        let lit = Renderer::with_options(RenderOptions::default().without_shadows()).render_view(&snapshot, &camera).expect("view");
        let (dark_ok, dark_bad, lit_ok, lit_bad) = shadow_check(&shadowed, &lit, source, &box_pose, half, floor_id, 0.2 * 0.7);
        println!("ACCEPT shadow of {}: {dark_ok} shadowed floor px at ambient ({dark_bad} not), {lit_ok} lit px unchanged ({lit_bad} changed)", light.name);
        assert!(dark_ok > 300 && dark_bad == 0, "{}: {dark_ok} / {dark_bad}", light.name);
        assert!(lit_ok > 10_000 && lit_bad * 1000 <= lit_ok, "{}: acne on {lit_bad} of {lit_ok} lit pixels", light.name);
    }
    // A stripe projector (all bright) beside the camera: the box's shadow on the floor gets
    // only the ambient light.
    let snapshot = b.build();
    let floor_id = snapshot.body_named("floor").expect("floor").id.0;
    let projector = ct_render::shading::PatternProjector {
        world_from_projector: fixtures::looking_at([0.35, -0.2, 1.0], [0.0, 0.0, 0.0]),
        intrinsics: CameraIntrinsics::ideal(400, 400, 300.0),
        stripes: StripeProjector { period_px: 8.0, duty: 1.0, irradiance: 1.0, horizontal: false },
        shadows: true,
    };
    let shadowed = Renderer::new().render_view_projected(&snapshot, &camera, Some(&projector)).expect("view");
    let mut no_shadow = projector;
    no_shadow.shadows = false;
    let lit = Renderer::new().render_view_projected(&snapshot, &camera, Some(&no_shadow)).expect("view");
    let source = Point3::from(projector.world_from_projector.translation.vector);
    let (dark_ok, dark_bad, lit_ok, lit_bad) = shadow_check(&shadowed, &lit, source, &box_pose, half, floor_id, 0.2 * 0.7);
    println!("ACCEPT projector shadow: {dark_ok} shadowed floor px at ambient ({dark_bad} not), {lit_ok} lit px unchanged ({lit_bad} changed)");
    assert!(dark_ok > 100 && dark_bad == 0 && lit_ok > 10_000 && lit_bad * 1000 <= lit_ok);
}

#[test]
fn an_empty_scene_renders_empty_images() {
    let snapshot = SceneBuilder::new().sensor("s", Iso3::identity()).build();
    let dfd = DefocusConfig { width: 64, height: 48, ..DefocusConfig::default() };
    for model in [SensorModel::Stereo(StereoConfig::default()), SensorModel::Defocus(dfd), SensorModel::Tof(TofConfig::default())] {
        let frame = render(&snapshot, "s", model, 3);
        assert!(frame.ground_truth.depth.as_slice().iter().all(|&z| z == 0.0));
        assert!(frame.ground_truth.instance.as_slice().iter().all(|&i| i == 0));
        if let SensorOutput::Tof(t) = &frame.output {
            // Noise alone passes the detection threshold about once in ten frames.
            let false_returns = t.distance.as_slice().iter().filter(|&&d| d != 0.0).count();
            assert!(false_returns <= 2, "{false_returns} false returns from empty space");
        }
        export::export_frame(&frame).expect("exports");
    }
}
