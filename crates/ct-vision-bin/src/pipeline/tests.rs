use super::*;
use crate::synth::{self, SynthFace, SynthOptions};
use crate::testutil::{camera, outline, part_pose, thickness};
use crate::training::{ModelTrainer, TrainingConfig, training_surface};
use ct_types::na::{Translation3, UnitQuaternion};
use ct_types::{PartKind, Point3, UnitQuat, Vec3};
use std::f64::consts::TAU;
use std::sync::OnceLock;

const KINDS: [PartKind; 5] = [PartKind::SquarePrism, PartKind::TrianglePrism, PartKind::CrossPrism, PartKind::StarPrism, PartKind::Cube];

/// The faces trained per kind: `(face name, outline edge index or None for the top, views)`.
fn trained_faces(kind: PartKind) -> Vec<(&'static str, Option<usize>, usize)> {
    match kind {
        PartKind::Cube => vec![("face", None, 24)],
        PartKind::CrossPrism => vec![("top", None, 24), ("end", Some(0), 8), ("arm", Some(1), 8)],
        _ => vec![("top", None, 24), ("side", Some(0), 8)],
    }
}

/// `camera_from_part` that shows face `edge` (a side; `None`: the top) with its centre at
/// `centre`, turned by `theta` about the camera axis.
fn showing(kind: PartKind, edge: Option<usize>, centre: [f64; 3], theta: f64) -> ct_types::Iso3 {
    let Some(i) = edge else { return part_pose(centre, 0.0, 0.0, theta) };
    let o = outline(kind);
    let (a, b) = (o[i], o[(i + 1) % o.len()]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    let n = Vec3::new(dy / len, -dx / len, 0.0);
    let r0 = UnitQuaternion::rotation_between(&n, &-Vec3::z()).unwrap_or_else(UnitQuat::identity);
    let r = UnitQuat::from_axis_angle(&Vec3::z_axis(), theta) * r0;
    let face_centre = Vec3::new((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, thickness(kind) / 2.0);
    let t = Vec3::from(centre) - r * face_centre;
    ct_types::Iso3::from_parts(Translation3::from(t), r)
}

/// The face id of face `edge` of a prism whose faces start at `first_id`.
fn face_id(first_id: u32, edge: Option<usize>) -> u32 {
    edge.map_or(first_id, |i| first_id + 2 + i as u32)
}

/// Models trained from synthetic captures of every face alone (the dark table gives no
/// depth), through the same alignment as the scenes.
fn models() -> &'static RecognitionModels {
    static MODELS: OnceLock<RecognitionModels> = OnceLock::new();
    MODELS.get_or_init(|| {
        let k = camera();
        let plane = PlaneConfig::default();
        let mut trainer = ModelTrainer::new();
        for kind in KINDS {
            for (face, edge, n) in trained_faces(kind) {
                for v in 0..n {
                    let theta = TAU * v as f64 / n as f64;
                    let faces = synth::prism_faces(&outline(kind), thickness(kind), &showing(kind, edge, [0.0, 0.0, 0.84], theta), 1);
                    let cap = synth::render(&k, &faces, &SynthOptions::default());
                    let s = training_surface(&cap.depth, &cap.regions, &k, &plane).expect("training surface");
                    trainer.add_view(kind.name(), face, &s, Some(theta)).expect("view");
                }
            }
        }
        trainer.finish(&TrainingConfig::default()).expect("models")
    })
}

/// A heap: `(kind, camera_from_part)`; part `i`'s faces get ids from `100 * (i + 1)`.
fn heap() -> Vec<(PartKind, ct_types::Iso3)> {
    vec![
        // 0: flat square.
        (PartKind::SquarePrism, part_pose([-0.09, -0.05, 0.84], 0.0, 0.0, 0.3)),
        // 1: star tilted 20° (resting on something below).
        (PartKind::StarPrism, part_pose([0.05, -0.06, 0.83], 0.3, -0.15, 1.1)),
        // 2: triangle with 3: a cube lying across one of its corners.
        (PartKind::TrianglePrism, part_pose([-0.01, 0.07, 0.84], 0.0, 0.0, 0.2)),
        (PartKind::Cube, part_pose([0.015, 0.075, 0.80], 0.0, 0.0, 0.4)),
        // 4: cross leaning 15°.
        (PartKind::CrossPrism, part_pose([0.12, 0.06, 0.835], -0.2, 0.12, 2.0)),
        // 5: a square prism standing on a side: its top is a 5 × 2 cm rectangle, like the
        // triangle prism's sides.
        (PartKind::SquarePrism, showing(PartKind::SquarePrism, Some(1), [-0.13, 0.08, 0.81], 0.7)),
        // 6: a cube flat, far from everything.
        (PartKind::Cube, part_pose([-0.03, -0.12, 0.82], 0.0, 0.0, 0.9)),
    ]
}

fn render_heap(options: &SynthOptions) -> synth::SynthCapture {
    let mut faces: Vec<SynthFace> = vec![synth::floor_face(0.86, 1.0, 1)];
    for (i, (kind, pose)) in heap().iter().enumerate() {
        faces.extend(synth::prism_faces(&outline(*kind), thickness(*kind), pose, 100 * (i as u32 + 1)));
    }
    synth::render(&camera(), &faces, options)
}

/// The part index and face id behind a region (the id of most of its pixels).
fn truth_of(cap: &synth::SynthCapture, label: u32) -> Option<(usize, u32)> {
    let mut counts: std::collections::BTreeMap<u32, usize> = std::collections::BTreeMap::new();
    for (l, id) in cap.regions.labels.as_slice().iter().zip(cap.face_ids.as_slice()) {
        if *l == label {
            *counts.entry(*id).or_default() += 1;
        }
    }
    let (&id, _) = counts.iter().max_by_key(|(_, c)| **c)?;
    (id >= 100).then(|| ((id / 100 - 1) as usize, id))
}

#[test]
fn a_heap_is_recognised_and_refused_where_it_should_be() {
    let options = SynthOptions { depth_noise_m: 0.002, depth_blur_px: 2, edge_band: true, seed: 5 };
    let cap = render_heap(&options);
    let k = camera();
    let out = interpret_regions(&cap.depth, &cap.regions, &k, models(), &BinPipelineConfig::default()).expect("interpret");
    let heap = heap();
    // The face each part shows the camera: the top, but the side of the square on its side.
    let shown = |part: usize| face_id(100 * (part as u32 + 1), if part == 5 { Some(1) } else { None });
    // Status of the largest region of each part's shown face.
    let mut seen: Vec<Option<(usize, SurfaceStatus)>> = vec![None; heap.len()];
    for s in &out.surfaces {
        if let Some((part, id)) = truth_of(&cap, s.region.label)
            && id == shown(part)
            && seen[part].as_ref().is_none_or(|(area, _)| s.region.area_px > *area)
        {
            seen[part] = Some((s.region.area_px, s.status.clone()));
        }
    }
    let seen: Vec<Option<SurfaceStatus>> = seen.into_iter().map(|x| x.map(|(_, s)| s)).collect();
    println!("MEASURE heap statuses of the parts' shown faces: {seen:?}");
    let mut report = String::new();
    for p in &out.parts {
        let (part, id) = truth_of(&cap, p.region_label).expect("a part's region");
        let (kind, pose) = heap[part];
        assert_eq!(p.class, kind.name(), "region {} is part {part} ({}), face id {id}: {p:?}", p.region_label, kind.name());
        assert_eq!(id, shown(part), "only the shown faces are recognisable here: {p:?}");
        let order = p.symmetry_order;
        let err = (0..order)
            .map(|j| {
                p.camera_from_face
                    .rotation
                    .angle_to(&(pose.rotation * UnitQuat::from_axis_angle(&Vec3::z_axis(), TAU * f64::from(j) / f64::from(order))))
            })
            .fold(f64::MAX, f64::min)
            .to_degrees();
        let pos_err = (Point3::from(p.centroid_in_camera) - pose * Point3::origin()).norm();
        report.push_str(&format!(
            " {} rotation {err:.2}° centroid {:.1} mm occluded {:.2} area ratio {:.3};",
            p.class,
            pos_err * 1e3,
            p.occluded_fraction,
            p.area_ratio
        ));
        assert!(err < 3.0, "{}: rotation error {err}°", p.class);
        assert!(pos_err < 0.003, "{}: centroid error {pos_err} m", p.class);
    }
    println!("MEASURE heap parts (nearest first):{report}");
    let recognised = |i: usize| out.parts.iter().any(|p| truth_of(&cap, p.region_label).is_some_and(|t| t.0 == i));
    for (i, what) in [(0, "flat square"), (1, "tilted star"), (3, "cube on the triangle"), (4, "leaning cross"), (6, "flat cube")] {
        assert!(recognised(i), "{what} (part {i}) not recognised: {seen:?}");
    }
    assert!(!recognised(2), "the triangle under the cube is occluded");
    assert!(matches!(seen[2], Some(SurfaceStatus::Occluded)), "triangle: {:?}", seen[2]);
    assert!(!recognised(5), "a 5 x 2 cm side is ambiguous");
    assert!(matches!(seen[5], Some(SurfaceStatus::Ambiguous)), "square on its side: {:?}", seen[5]);
    assert!(out.parts.windows(2).all(|w| w[0].centroid_in_camera[2] <= w[1].centroid_in_camera[2]), "nearest first");
    // The floor touches the border.
    assert!(out.surfaces.iter().any(|s| s.status == SurfaceStatus::TouchesBorder));
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let cap = render_heap(&SynthOptions { depth_noise_m: 0.002, depth_blur_px: 1, edge_band: true, seed: 9 });
    let k = camera();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| interpret_regions(&cap.depth, &cap.regions, &k, models(), &BinPipelineConfig::default()).expect("interpret"))
    };
    let (a, b, c) = (run(1), run(2), run(2));
    assert_eq!(a, b);
    assert_eq!(b, c);
    assert_eq!(serde_json::to_string(&a.parts).expect("json"), serde_json::to_string(&b.parts).expect("json"));
    assert!(!a.parts.is_empty());
}

#[test]
fn models_and_configuration_json() {
    let m = models();
    let back = RecognitionModels::from_json(&m.to_json()).expect("round trip");
    assert_eq!(back.eigenspaces.len(), m.eigenspaces.len());
    assert_eq!(back.database.entries().len(), m.database.entries().len());
    let cap = render_heap(&SynthOptions::default());
    let k = camera();
    let config = BinPipelineConfig::default();
    let (a, b) = (
        interpret_regions(&cap.depth, &cap.regions, &k, m, &config).expect("a"),
        interpret_regions(&cap.depth, &cap.regions, &k, &back, &config).expect("b"),
    );
    let summary =
        |i: &Interpretation| i.parts.iter().map(|p| (p.region_label, p.class.clone(), (p.z_angle_rad * 1e6).round())).collect::<Vec<_>>();
    assert_eq!(summary(&a), summary(&b));

    // The whole sensor model file.
    let dfd = crate::testutil::synthetic_dfd_calibration(640, 480);
    let models = BinModels::new(k, dfd, m.clone()).expect("models");
    let json = models.to_json();
    let loaded = BinModels::from_json(&json).expect("load");
    assert_eq!(loaded.intrinsics, k);
    assert!(matches!(BinModels::from_json(&json[..json.len() / 2]), Err(BinVisionError::Json { .. })));
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    v["format"] = serde_json::json!(7);
    assert!(BinModels::from_json(&v.to_string()).is_err());
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    v["intrinsics"]["fx"] = serde_json::json!(-3.0);
    assert!(matches!(BinModels::from_json(&v.to_string()), Err(BinVisionError::Calibration(_))));
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let first = v["recognition"]["eigenspaces"][0].clone();
    v["recognition"]["eigenspaces"].as_array_mut().expect("array").push(first);
    assert!(matches!(BinModels::from_json(&v.to_string()), Err(BinVisionError::Model(m)) if m.contains("two eigenspaces")));
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    v["recognition"]["eigenspaces"][0]["face"] = serde_json::json!("lid");
    assert!(matches!(BinModels::from_json(&v.to_string()), Err(BinVisionError::Model(m)) if m.contains("no face in the database")));

    // Configuration: defaults for what is missing, unknown fields refused, ranges checked.
    assert_eq!(BinPipelineConfig::from_json("{}").expect("defaults"), BinPipelineConfig::default());
    let c = BinPipelineConfig::from_json(r#"{"plane": {"metres_per_cell": 0.001}, "matching": {"max_distance": 0.5}}"#).expect("partial");
    assert_eq!((c.plane.metres_per_cell, c.plane.mask_cells, c.matching.max_distance), (0.001, 192, Some(0.5)));
    assert!(matches!(BinPipelineConfig::from_json(r#"{"plane": {"cell": 1}}"#), Err(BinVisionError::Json { .. })));
    assert!(matches!(BinPipelineConfig::from_json(r#"{"topmost": {"max_occluded_fraction": 2.0}}"#), Err(BinVisionError::Config { .. })));
    let round = serde_json::to_string(&BinPipelineConfig::default()).expect("json");
    assert_eq!(BinPipelineConfig::from_json(&round).expect("round trip"), BinPipelineConfig::default());
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let cap = render_heap(&SynthOptions::default());
    let k = camera();
    let config = BinPipelineConfig::default();
    let small = ct_types::Image::filled(320, 240, 0u32);
    let regions = RegionMap { labels: small, regions: vec![] };
    assert!(matches!(interpret_regions(&cap.depth, &regions, &k, models(), &config), Err(BinVisionError::SizeMismatch { .. })));
    let bad = BinPipelineConfig { plane: PlaneConfig { mask_cells: 2, ..PlaneConfig::default() }, ..BinPipelineConfig::default() };
    assert!(matches!(interpret_regions(&cap.depth, &cap.regions, &k, models(), &bad), Err(BinVisionError::Config { .. })));
    // A region whose bounding box lies about is that region's failure, not the capture's.
    let mut lying = cap.regions.clone();
    if let Some(r) = lying.regions.iter_mut().find(|r| !r.touches_border && r.area_px > 500) {
        r.bbox = [0, 0, 5, 5];
    }
    let out = interpret_regions(&cap.depth, &lying, &k, models(), &config).expect("interpret");
    assert!(out.surfaces.iter().any(|s| matches!(s.status, SurfaceStatus::Unaligned(_))));
    // perceive checks the images before any stage runs.
    let models = BinModels::new(k, crate::testutil::synthetic_dfd_calibration(640, 480), models().clone()).expect("models");
    let img = ct_types::GrayImage::filled(640, 480, 0);
    let wrong = ct_types::GrayImage::filled(640, 479, 0);
    assert!(matches!(perceive(&img, &wrong, &models, &config), Err(BinVisionError::SizeMismatch { what: "far image", .. })));
    assert!(matches!(perceive(&img, &ct_types::GrayImage::filled(0, 0, 0), &models, &config), Err(BinVisionError::EmptyImage { .. })));
}

/// Random heaps: parts of random kinds dropped in layers, tilted up to 30°.
fn random_heap(seed: u64, n: usize) -> Vec<(PartKind, ct_types::Iso3)> {
    let mut rng = synth::SplitMix64(seed);
    let mut placed: Vec<(PartKind, ct_types::Iso3, [f64; 2])> = Vec::new();
    for _ in 0..n {
        let kind = KINDS[(rng.next_u64() % 5) as usize];
        let xy = [-0.16 + 0.32 * rng.unit(), -0.11 + 0.22 * rng.unit()];
        let below = placed.iter().filter(|(_, _, c)| (c[0] - xy[0]).hypot(c[1] - xy[1]) < 0.055).count();
        let top = 0.86 - thickness(kind) - 0.022 * below as f64;
        let tilt = if rng.unit() < 0.4 { 0.0 } else { f64::to_radians(30.0) * rng.unit() };
        let dir = TAU * rng.unit();
        let pose = part_pose([xy[0], xy[1], top], tilt * dir.cos(), tilt * dir.sin(), TAU * rng.unit());
        placed.push((kind, pose, xy));
    }
    placed.into_iter().map(|(k, p, _)| (k, p)).collect()
}

#[test]
fn recognition_rates_on_random_heaps() {
    let k = camera();
    let config = BinPipelineConfig::default();
    let options = SynthOptions { depth_noise_m: 0.002, depth_blur_px: 2, edge_band: true, seed: 0 };
    let (mut should, mut got_should, mut wrong, mut recognised, mut occluded_recognised, mut occluded_parts) = (0, 0, 0, 0, 0, 0);
    let mut rot_errs = Vec::new();
    let mut side_faces = Vec::new();
    let mut max_distance: f64 = 0.0;
    for seed in 0..6u64 {
        let parts = random_heap(seed + 100, 12);
        let mut faces: Vec<SynthFace> = vec![synth::floor_face(0.86, 1.0, 1)];
        for (i, (kind, pose)) in parts.iter().enumerate() {
            faces.extend(synth::prism_faces(&outline(*kind), thickness(*kind), pose, 100 * (i as u32 + 1)));
        }
        let cap = synth::render(&k, &faces, &SynthOptions { seed, ..options });
        let out = interpret_regions(&cap.depth, &cap.regions, &k, models(), &config).expect("interpret");
        // Visible share of each part's top face: its pixels in the heap over its pixels alone.
        let visible: Vec<f64> = parts
            .iter()
            .enumerate()
            .map(|(i, (kind, pose))| {
                let id = 100 * (i as u32 + 1);
                let alone = synth::render(
                    &k,
                    &synth::prism_faces(&outline(*kind), thickness(*kind), pose, id),
                    &SynthOptions { edge_band: false, ..SynthOptions::default() },
                );
                let full = alone.face_ids.as_slice().iter().filter(|&&f| f == id).count();
                let seen = cap.face_ids.as_slice().iter().filter(|&&f| f == id).count();
                if full == 0 { 0.0 } else { seen as f64 / full as f64 }
            })
            .collect();
        for (i, v) in visible.iter().enumerate() {
            let hit = out.parts.iter().find(|p| truth_of(&cap, p.region_label).is_some_and(|t| t.0 == i));
            if *v >= 0.98 {
                should += 1;
                got_should += usize::from(hit.is_some());
            } else if *v > 0.3 {
                occluded_parts += 1;
                occluded_recognised += usize::from(hit.is_some());
            }
        }
        for p in &out.parts {
            recognised += 1;
            let (part, id) = truth_of(&cap, p.region_label).expect("a part");
            let (kind, pose) = parts[part];
            if id != 100 * (part as u32 + 1) {
                // A side face (the cube's are all "face"): its frame is not the top's.
                side_faces.push(format!("{} as {}/{} (face id {})", kind.name(), p.class, p.face, id % 100));
                if p.class != kind.name() {
                    wrong += 1;
                }
                continue;
            }
            if p.class != kind.name() {
                wrong += 1;
                println!(
                    "WRONG seed {seed}: region {} is part {part} ({}), recognised as {} at {:.2} (visible {:.2})",
                    p.region_label,
                    kind.name(),
                    p.class,
                    p.distance,
                    visible[part]
                );
                continue;
            }
            let order = p.symmetry_order;
            let err = (0..order)
                .map(|j| {
                    p.camera_from_face
                        .rotation
                        .angle_to(&(pose.rotation * UnitQuat::from_axis_angle(&Vec3::z_axis(), TAU * f64::from(j) / f64::from(order))))
                })
                .fold(f64::MAX, f64::min)
                .to_degrees();
            rot_errs.push(err);
            max_distance = max_distance.max(p.distance);
        }
    }
    rot_errs.sort_by(f64::total_cmp);
    let median = rot_errs.get(rot_errs.len() / 2).copied().unwrap_or(f64::NAN);
    let worst = rot_errs.last().copied().unwrap_or(f64::NAN);
    println!(
        "MEASURE random heaps (6 x 12 parts, tilt <= 30°, 2 mm noise): unoccluded top faces recognised {got_should}/{should}; partly hidden (30-98 % visible) recognised {occluded_recognised}/{occluded_parts}; recognised {recognised} (side faces: {side_faces:?}), wrong class {wrong}; largest match distance of a recognised top face {max_distance:.3}; top-face rotation error median {median:.2}°, worst {worst:.2}°"
    );
    assert_eq!(wrong, 0, "confidently wrong classes");
    assert!(got_should * 10 >= should * 7, "fewer than 70 % of the unoccluded top faces recognised: {got_should}/{should}");
    assert!(worst < 5.0, "worst rotation error {worst}°");
}
