//! The `celltwin vision` commands for the bin-picking and Meka cells, run as a user runs them:
//! the twin exports real-format files, the perception commands read only the images and the
//! calibration and model files, and their JSON is checked against the export's ground truth.
//! Bad input must end with exit status 2 and a message naming the file.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ct_types::{Iso3, PartKind, UnitQuat, Vec3, na};
use serde_json::Value;

mod common;
use common::{celltwin, json, refused, s};

/// Runs `args` and returns stdout; panics with stderr unless it succeeded.
fn ok(args: &[&str]) -> String {
    let out = celltwin(args);
    assert!(out.status.success(), "celltwin {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    common::scratch_dir("vision-cli", name)
}

fn v3(v: &Value) -> Vec3 {
    Vec3::new(v[0].as_f64().expect("x"), v[1].as_f64().expect("y"), v[2].as_f64().expect("z"))
}

fn pose(v: &Value) -> Iso3 {
    let t = v3(&v["translation_m"]);
    let q = &v["rotation_xyzw"];
    let q = UnitQuat::from_quaternion(na::Quaternion::new(q[3].as_f64().expect("w"), q[0].as_f64().expect("x"), q[1].as_f64().expect("y"), q[2].as_f64().expect("z")));
    Iso3::from_parts(t.into(), q)
}

fn write_png8(p: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> u8) {
    image::GrayImage::from_fn(w, h, |x, y| image::Luma([f(x, y)])).save(p).expect("png8");
}

fn write_png16(p: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> u16) {
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(w, h, |x, y| image::Luma([f(x, y)])).save(p).expect("png16");
}

// ---------------------------------------------------------------------------------------------
// Bin picking: export-dfd, dfd.

/// One export shared by the DFD tests: the bin cell prepared for square prisms only (to keep the
/// preparation short), one settled heap of five.
fn dfd_export() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tmp("dfd-export");
        ok(&["vision", "export-dfd", "--out", s(&dir), "--kinds", "square_prism", "--heaps", "1", "--heap-parts", "5"]);
        dir
    })
}

/// The rotations that map `kind`'s model onto itself about its vertices' centre, as part-frame
/// transforms (its symmetries: a prism's top and bottom are one face of the database).
fn symmetries(kind: PartKind) -> Vec<Iso3> {
    let mesh = kind.model().mesh;
    let pts: Vec<Vec3> = mesh.positions.iter().map(|p| Vec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).collect();
    let c = pts.iter().sum::<Vec3>() / pts.len() as f64;
    let mut candidates = Vec::new();
    for n in [1u32, 2, 3, 4, 5, 6, 8] {
        for k in 0..n {
            let rz = UnitQuat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::TAU * f64::from(k) / f64::from(n));
            for flip in [UnitQuat::identity(), UnitQuat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI), UnitQuat::from_axis_angle(&Vec3::y_axis(), std::f64::consts::PI)] {
                candidates.push(rz * flip);
            }
        }
    }
    // The cube's 24 rotations.
    for a in [Vec3::x_axis(), Vec3::y_axis(), Vec3::z_axis()] {
        for k in 1..4 {
            candidates.push(UnitQuat::from_axis_angle(&a, std::f64::consts::FRAC_PI_2 * f64::from(k)));
        }
    }
    let n = candidates.len();
    for i in 0..n {
        for j in 0..n {
            candidates.push(candidates[i] * candidates[j]);
        }
    }
    candidates
        .into_iter()
        .filter(|r| pts.iter().all(|p| {
            let q = c + r * (p - c);
            pts.iter().any(|u| (u - q).norm() < 1e-5)
        }))
        .map(|r| Iso3::translation(c.x, c.y, c.z) * Iso3::from_parts(na::Translation3::identity(), r) * Iso3::translation(-c.x, -c.y, -c.z))
        .collect()
}

/// Position (m) and rotation (degrees) error of `est` against `truth`, the least over the
/// part's symmetries.
fn pose_error(kind: PartKind, est: &Iso3, truth: &Iso3) -> (f64, f64) {
    symmetries(kind)
        .iter()
        .map(|sym| {
            let t = truth * sym;
            ((est.translation.vector - t.translation.vector).norm(), est.rotation.angle_to(&t.rotation).to_degrees())
        })
        .fold((f64::INFINITY, f64::INFINITY), |a, b| if b.0 + b.1 * 1e-3 < a.0 + a.1 * 1e-3 { b } else { a })
}

fn read_png16(p: &Path) -> Vec<u16> {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).into_luma16().into_raw()
}

#[test]
fn dfd_on_an_exported_heap_finds_its_parts_where_they_lie() {
    let dir = dfd_export();
    let out = dir.join("heap_00");
    let args = |out: &Path| {
        vec![
            "vision".to_string(), "dfd".into(), "--near".into(), s(&dir.join("heap_00_near.png")).into(), "--far".into(), s(&dir.join("heap_00_far.png")).into(),
            "--calib".into(), s(&dir.join("dfd.json")).into(), "--models".into(), s(&dir.join("models.json")).into(), "--faces".into(), s(&dir.join("faces.json")).into(),
            "--out".into(), s(out).into(),
        ]
    };
    let a = args(&out);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let parts = json(&out.join("parts.json"));
    let truth = json(&dir.join("truth/heap_00.json"));
    assert_eq!(parts["format"], "celltwin-dfd-parts/1");
    let recognised = parts["parts"].as_array().expect("parts");
    assert!(recognised.len() >= 2, "too few parts recognised: {parts:#}");
    for p in recognised {
        let c = v3(&p["centroid_in_camera_m"]);
        // The true face (of any part, turned toward the camera) nearest to the recognised
        // face's centre.
        let (t, face) = truth["parts"]
            .as_array()
            .expect("truth parts")
            .iter()
            .flat_map(|t| t["faces_toward_camera"].as_array().into_iter().flatten().map(move |f| (t, f)))
            .min_by(|a, b| (v3(&a.1["centroid_in_camera_m"]) - c).norm().total_cmp(&(v3(&b.1["centroid_in_camera_m"]) - c).norm()))
            .expect("a true face");
        let kind: PartKind = t["class"].as_str().expect("class").parse().expect("a part kind");
        assert_eq!(p["class"], t["class"], "{p:#}");
        let face_error = (v3(&face["centroid_in_camera_m"]) - c).norm();
        let normal_error = v3(&face["normal_in_camera"]).angle(&v3(&p["normal_in_camera"])).to_degrees();
        let (position_error, rotation_error) = pose_error(kind, &pose(&p["camera_from_part"]), &pose(&t["camera_from_part"]));
        println!(
            "{} {}/{}: face centre {:.2} mm, normal {:.2} deg; part pose {:.2} mm, {:.2} deg (z rotation {:.1} deg, match distance {:.2})",
            t["name"].as_str().unwrap_or("?"),
            p["class"].as_str().unwrap_or("?"),
            p["face"].as_str().unwrap_or("?"),
            face_error * 1e3,
            normal_error,
            position_error * 1e3,
            rotation_error,
            p["z_rotation_deg"].as_f64().unwrap_or(f64::NAN),
            p["match_distance"].as_f64().unwrap_or(f64::NAN)
        );
        assert!(face_error < 0.003, "{}: face centre off by {:.1} mm", t["name"], face_error * 1e3);
        assert!(normal_error < 6.0, "{}: normal off by {normal_error:.1} deg", t["name"]);
        assert!(position_error < 0.004 && rotation_error < 6.0, "{}: part pose off by {:.1} mm, {rotation_error:.1} deg", t["name"], position_error * 1e3);
    }
    for r in parts["refused"].as_array().expect("refused") {
        assert!(r["reason"].is_string() && !r["detail"].as_str().unwrap_or("").is_empty(), "{r:#}");
    }
    // The depth map against the true depth, where both have one.
    let (est, gt) = (read_png16(&out.join("depth_mm.png")), read_png16(&dir.join("truth/heap_00_depth_mm.png")));
    let mut err: Vec<i32> = est.iter().zip(&gt).filter(|(e, g)| **e > 0 && **g > 0).map(|(e, g)| (i32::from(*e) - i32::from(*g)).abs()).collect();
    err.sort_unstable();
    assert!(err.len() > est.len() / 2, "depth on only {} of {} pixels", err.len(), est.len());
    println!("depth_mm.png: median error {} mm over {} pixels", err[err.len() / 2], err.len());
    assert!(err[err.len() / 2] <= 3, "median depth error {} mm", err[err.len() / 2]);
    for f in ["confidence.png", "intensity.png", "edges.png", "regions.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // The same bytes on a second run.
    let again = dir.join("heap_00_again");
    let a = args(&again);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    for f in ["parts.json", "depth_mm.png", "regions.png"] {
        assert_eq!(std::fs::read(out.join(f)).expect("first"), std::fs::read(again.join(f)).expect("second"), "{f} differs between runs");
    }
}

/// A pair of small grey images with a stripe-like texture and valid (but not matching) files.
fn dfd_args<'a>(near: &'a Path, far: &'a Path, calib: &'a Path, models: &'a Path, out: &'a Path) -> Vec<&'a str> {
    vec!["vision", "dfd", "--near", s(near), "--far", s(far), "--calib", s(calib), "--models", s(models), "--out", s(out)]
}

#[test]
fn dfd_refuses_images_of_different_sizes_and_empty_images() {
    let dir = tmp("dfd-bad-images");
    let (near, far, small, black) = (dir.join("near.png"), dir.join("far.png"), dir.join("small.png"), dir.join("black.png"));
    write_png8(&near, 64, 48, |x, _| if x % 6 < 3 { 200 } else { 40 });
    write_png8(&far, 64, 48, |x, _| if x % 6 < 3 { 150 } else { 90 });
    write_png8(&small, 32, 24, |x, _| x as u8);
    write_png8(&black, 64, 48, |_, _| 0);
    let (calib, models, out) = (dir.join("dfd.json"), dir.join("models.json"), dir.join("out"));
    let err = refused(&dfd_args(&near, &small, &calib, &models, &out));
    assert!(err.contains("small.png") && err.contains("32x24") && err.contains("64x48"), "{err}");
    let err = refused(&dfd_args(&black, &far, &calib, &models, &out));
    assert!(err.contains("black.png") && err.contains("empty image"), "{err}");
    std::fs::write(dir.join("junk.png"), b"not a png").expect("write");
    let err = refused(&dfd_args(&dir.join("junk.png"), &far, &calib, &models, &out));
    assert!(err.contains("junk.png") && err.contains("not a readable PNG"), "{err}");
}

#[test]
fn dfd_refuses_calibrations_and_models_that_do_not_parse() {
    let dir = tmp("dfd-bad-calib");
    let (near, far) = (dir.join("near.png"), dir.join("far.png"));
    write_png8(&near, 64, 48, |x, _| if x % 6 < 3 { 200 } else { 40 });
    write_png8(&far, 64, 48, |x, _| if x % 6 < 3 { 150 } else { 90 });
    let (calib, models, out) = (dir.join("dfd.json"), dir.join("models.json"), dir.join("out"));
    std::fs::write(&calib, "{\"format\": \"celltwin-dfd-calibration/1\", \"intrinsics\": 3}").expect("write");
    let err = refused(&dfd_args(&near, &far, &calib, &models, &out));
    assert!(err.contains("dfd.json") && err.contains("not a valid DFD calibration") && err.contains("line 1"), "{err}");
    // A valid calibration for these images, and models that do not parse.
    let dfd = serde_json::json!({
        "format": "celltwin-dfd-calibration/1",
        "intrinsics": {"width": 64, "height": 48, "fx": 100.0, "fy": 100.0, "cx": 31.5, "cy": 23.5, "distortion": {"k1": 0.0, "k2": 0.0, "p1": 0.0, "p2": 0.0, "k3": 0.0}},
        "dfd": {"width": 64, "height": 48, "operator": {"stripe_period_px": 6.0, "horizontal_stripes": false, "window_across_px": 12, "window_along_px": 12},
                "plates": [{"distance_m": 0.7, "ratio": 0.5, "ratio_spread": 0.01, "amplitude": 30.0, "valid_fraction": 0.9}, {"distance_m": 0.8, "ratio": 0.1, "ratio_spread": 0.01, "amplitude": 30.0, "valid_fraction": 0.9}]}
    });
    std::fs::write(&calib, dfd.to_string()).expect("write");
    std::fs::write(&models, "{\"database\": []}").expect("write");
    let err = refused(&dfd_args(&near, &far, &calib, &models, &out));
    assert!(err.contains("models.json") && err.contains("malformed JSON"), "{err}");
    // Plates that are not monotonic.
    let mut bad = dfd.clone();
    bad["dfd"]["plates"][1]["ratio"] = serde_json::json!(0.5);
    std::fs::write(&calib, bad.to_string()).expect("write");
    let err = refused(&dfd_args(&near, &far, &calib, &models, &out));
    assert!(err.contains("dfd.json") && err.contains("monotonic"), "{err}");
}

#[test]
fn dfd_refuses_a_calibration_that_does_not_cover_the_measured_ratios() {
    let dir = dfd_export();
    let mut calib = json(&dir.join("dfd.json"));
    // Keep the three nearest plates (0.64-0.66 m): the heap lies 0.78-0.86 m away.
    let plates: Vec<Value> = calib["dfd"]["plates"].as_array().expect("plates")[..3].to_vec();
    calib["dfd"]["plates"] = Value::Array(plates);
    let narrow = tmp("dfd-narrow").join("narrow.json");
    std::fs::write(&narrow, calib.to_string()).expect("write");
    let out = narrow.with_file_name("out");
    let err = refused(&dfd_args(&dir.join("heap_00_near.png"), &dir.join("heap_00_far.png"), &narrow, &dir.join("models.json"), &out));
    assert!(err.contains("narrow.json") && err.contains("does not cover"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Meka: export-tof, train-tof, tof.

/// One export shared by the ToF tests: 12 labelled frames and the classifier trained on them.
fn tof_export() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tmp("tof-export");
        ok(&["vision", "export-tof", "--out", s(&dir), "--frames", "12"]);
        let trained = ok(&["vision", "train-tof", s(&dir), "--out", s(&dir.join("mlp.json")), "--seed", "3"]);
        assert!(trained.contains("trained the target classifier"), "{trained}");
        dir
    })
}

#[test]
fn tof_on_exported_frames_finds_the_belt_box_and_the_cylinder() {
    let dir = tof_export();
    let (mut belts, mut with_target, mut found, mut false_targets) = (0, 0, 0, 0);
    for k in 0..12 {
        let name = format!("frame_{k:03}");
        let out = dir.join(&name);
        let f = |suffix: &str| dir.join(format!("{name}_{suffix}"));
        ok(&["vision", "tof", "--distance", s(&f("distance.png")), "--amplitude", s(&f("amplitude.png")), "--confidence", s(&f("confidence.png")), "--calib", s(&dir.join("calib.json")), "--net", s(&dir.join("mlp.json")), "--out", s(&out)]);
        let scene = json(&out.join("tof.json"));
        assert_eq!(scene["format"], "celltwin-tof-scene/1");
        let labels = json(&f("labels.json"));
        // The belt: its box's top plane is the true belt surface.
        let camera_from_belt = pose(&labels["belt"]["camera_from_belt"]);
        let up = camera_from_belt.rotation * Vec3::z();
        let belt = &scene["belt"];
        let belt_error = belt.is_object().then(|| {
            let normal = v3(&belt["plane"]["normal"]);
            let offset = belt["plane"]["offset_m"].as_f64().expect("offset");
            (normal.angle(&up).to_degrees(), (normal.dot(&camera_from_belt.translation.vector) + offset).abs())
        });
        let belt_ok = belt_error.is_some_and(|(deg, m)| deg < 3.0 && m < 0.015);
        belts += usize::from(belt_ok);
        // The cylinder, when one is well in view.
        let cylinders: Vec<Vec3> = labels["instances"]
            .as_array()
            .expect("instances")
            .iter()
            .filter(|i| i["label"] == "target" && i["visible_pixels"].as_u64().unwrap_or(0) >= 300)
            .map(|i| v3(&i["centre_in_camera_m"]))
            .collect();
        let target = &scene["target"];
        let target_error = target.is_object().then(|| {
            let c = v3(&target["centre_m"]);
            cylinders.iter().map(|t| (t - c).norm()).fold(f64::INFINITY, f64::min)
        });
        if !target.is_object() {
            assert_eq!(target, "none");
        }
        if !cylinders.is_empty() {
            with_target += 1;
            found += usize::from(target_error.is_some_and(|e| e < 0.02));
        } else if target.is_object() {
            false_targets += 1;
        }
        println!(
            "{name}: belt {}; {} cylinder(s) well in view, target {}",
            belt_error.map_or("none".into(), |(deg, m)| format!("plane {deg:.1} deg, {:.1} mm off", m * 1e3)),
            cylinders.len(),
            match (target_error, target["source"].as_str()) {
                (Some(e), Some(src)) if e.is_finite() => format!("{src}, {:.1} mm from the true centre", e * 1e3),
                (Some(_), Some(src)) => format!("{src}, no cylinder there"),
                _ => "none".into(),
            }
        );
        for r in scene["regions"].as_array().expect("regions") {
            assert!(r["class"] == "target" || r["class"] == "non_target", "{r:#}");
        }
        // Frame 2 shows a cylinder standing clear of the hand: the depth stage's RANSAC finds it.
        if k == 2 {
            assert!(belt_error.is_some_and(|(deg, m)| deg < 1.0 && m < 0.005), "{name}: belt {belt_error:?}");
            assert_eq!(target["source"], "ransac", "{name}: {target:#}");
            assert!(target_error.is_some_and(|e| e < 0.005), "{name}: target {target_error:?} m off");
            assert!((target["radius_m"].as_f64().unwrap_or(0.0) - 0.03).abs() < 1e-9 && (target["height_m"].as_f64().unwrap_or(0.0) - 0.12).abs() < 0.01, "{target:#}");
        }
    }
    println!("belt found in {belts} of 12 frames; targets found in {found} of {with_target} frames with a cylinder well in view; {false_targets} targets where none was");
    // The training frames are hard ones (the hand anywhere in view, often over the objects):
    // the belt plane is lost in some, and the fusion stage's MLP, trained on these 12 frames
    // only, finds some targets and takes some look-alikes.
    assert!(belts * 4 >= 12 * 3, "the belt was found in only {belts} of 12 frames");
    assert!(with_target >= 3 && found * 2 >= with_target, "targets found in {found} of {with_target} frames");
}

/// The SR4000's calibration as JSON.
fn tof_calib() -> Value {
    serde_json::json!({
        "format": "celltwin-tof-calibration/1",
        "camera": {"intrinsics": {"width": 176, "height": 144, "fx": 220.0, "fy": 220.0, "cx": 87.5, "cy": 71.5, "distortion": {"k1": 0.0, "k2": 0.0, "p1": 0.0, "p2": 0.0, "k3": 0.0}}, "ambiguity_range_m": 4.997}
    })
}

#[test]
fn tof_refuses_empty_saturated_and_wrongly_sized_frames_and_broken_calibrations() {
    let dir = tmp("tof-bad");
    let calib = dir.join("calib.json");
    std::fs::write(&calib, tof_calib().to_string()).expect("write");
    let out = dir.join("out");
    let run = |d: &Path, a: &Path, c: &Path| refused(&["vision", "tof", "--distance", s(d), "--amplitude", s(a), "--calib", s(c), "--out", s(&out)]);
    let (d, a) = (dir.join("d.png"), dir.join("a.png"));
    write_png16(&d, 176, 144, |x, y| 800 + (x + y) as u16);
    write_png16(&a, 176, 144, |_, _| 600);
    // Wrong size.
    let small = dir.join("small_d.png");
    write_png16(&small, 100, 80, |_, _| 800);
    let err = run(&small, &a, &calib);
    assert!(err.contains("small_d.png") && err.contains("100x80") && err.contains("176x144"), "{err}");
    // Empty: nothing measured.
    let zero = dir.join("zero_d.png");
    write_png16(&zero, 176, 144, |_, _| 0);
    let dark = dir.join("dark_a.png");
    write_png16(&dark, 176, 144, |_, _| 0);
    let err = run(&zero, &dark, &calib);
    assert!(err.contains("dark_a.png") && err.contains("empty frame"), "{err}");
    let err = run(&zero, &a, &calib);
    assert!(err.contains("zero_d.png") && (err.contains("empty frame") || err.contains("saturated")), "{err}");
    // Saturated: no distances, every amplitude at the top.
    let bright = dir.join("bright_a.png");
    write_png16(&bright, 176, 144, |x, _| if x < 170 { 40000 } else { 500 });
    let err = run(&zero, &bright, &calib);
    assert!(err.contains("zero_d.png") && err.contains("saturated frame"), "{err}");
    // An 8-bit distance image cannot hold millimetres.
    let d8 = dir.join("d8.png");
    write_png8(&d8, 176, 144, |_, _| 80);
    let err = run(&d8, &a, &calib);
    assert!(err.contains("d8.png") && err.contains("16-bit"), "{err}");
    // Distances beyond the ambiguity range.
    let far = dir.join("far_d.png");
    write_png16(&far, 176, 144, |_, _| 6000);
    let err = run(&far, &a, &calib);
    assert!(err.contains("far_d.png") && err.contains("does not cover"), "{err}");
    // Calibrations that do not parse, or are impossible.
    let broken = dir.join("broken.json");
    std::fs::write(&broken, "{\"format\": \"celltwin-tof-calibration/1\", \"camera\": ").expect("write");
    let err = run(&d, &a, &broken);
    assert!(err.contains("broken.json") && err.contains("not a valid ToF calibration") && err.contains("line 1"), "{err}");
    let mut c = tof_calib();
    c["camera"]["ambiguity_range_m"] = serde_json::json!(-1.0);
    std::fs::write(&broken, c.to_string()).expect("write");
    let err = run(&d, &a, &broken);
    assert!(err.contains("broken.json") && err.contains("ambiguity_range_m"), "{err}");
    // A network file that does not parse.
    std::fs::write(dir.join("mlp.json"), "[]").expect("write");
    let err = refused(&["vision", "tof", "--distance", s(&d), "--amplitude", s(&a), "--calib", s(&calib), "--net", s(&dir.join("mlp.json")), "--out", s(&out)]);
    assert!(err.contains("mlp.json") && err.contains("malformed JSON"), "{err}");
}

#[test]
fn train_tof_refuses_a_folder_without_labelled_frames() {
    let dir = tmp("tof-train-empty");
    std::fs::write(dir.join("calib.json"), tof_calib().to_string()).expect("write");
    let err = refused(&["vision", "train-tof", s(&dir), "--out", s(&dir.join("mlp.json"))]);
    assert!(err.contains("no labelled frames"), "{err}");
}

#[test]
fn exported_frames_carry_the_arms_body_and_train_tof_refuses_a_broken_sphere() {
    let dir = tof_export();
    // Every exported frame says where the robot put its own arm (spheres, camera frame).
    let labels = json(&dir.join("frame_000_labels.json"));
    let body = labels["body"].as_array().expect("a body array");
    assert!(body.len() > 10, "{body:?}");
    assert!(body.iter().all(|b| b["radius_m"].as_f64().is_some_and(|r| r > 0.0) && b["centre"].as_array().is_some_and(|c| c.len() == 3)), "{body:?}");
    // A copy of one frame whose first sphere has a negative radius is refused, by file.
    let broken = tmp("tof-train-broken-body");
    for suffix in ["distance.png", "amplitude.png", "confidence.png", "instance.png"] {
        std::fs::copy(dir.join(format!("frame_000_{suffix}")), broken.join(format!("frame_000_{suffix}"))).expect("copy");
    }
    std::fs::copy(dir.join("calib.json"), broken.join("calib.json")).expect("copy");
    let mut labels = labels.clone();
    labels["body"][0]["radius_m"] = serde_json::json!(-0.01);
    std::fs::write(broken.join("frame_000_labels.json"), labels.to_string()).expect("write");
    let err = refused(&["vision", "train-tof", s(&broken), "--out", s(&broken.join("mlp.json"))]);
    assert!(err.contains("frame_000_labels.json") && err.contains("body sphere 0"), "{err}");
}
