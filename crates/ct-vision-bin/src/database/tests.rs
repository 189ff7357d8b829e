use super::*;
use crate::features::macro_features;
use crate::synth::polygon_mask;
use crate::testutil::outline;
use ct_types::PartKind;

const S: f64 = 0.5e-3;

fn rect(w: f64, h: f64) -> Vec<[f64; 2]> {
    vec![[-w / 2.0, -h / 2.0], [w / 2.0, -h / 2.0], [w / 2.0, h / 2.0], [-w / 2.0, h / 2.0]]
}

/// Every face of the five bin parts lying flat: `(class, face, outline)`.
pub(crate) fn bin_faces() -> Vec<(&'static str, &'static str, Vec<[f64; 2]>)> {
    let star_edge = (0.030f64.powi(2) + 0.012f64.powi(2) - 2.0 * 0.030 * 0.012 * (std::f64::consts::PI / 5.0).cos()).sqrt();
    vec![
        ("square_prism", "top", outline(PartKind::SquarePrism)),
        ("square_prism", "side", rect(0.05, 0.02)),
        ("triangle_prism", "top", outline(PartKind::TrianglePrism)),
        ("triangle_prism", "side", rect(0.05, 0.02)),
        ("cross_prism", "top", outline(PartKind::CrossPrism)),
        ("cross_prism", "end", rect(0.016, 0.02)),
        ("star_prism", "top", outline(PartKind::StarPrism)),
        ("star_prism", "side", rect(star_edge, 0.02)),
        ("cube", "face", outline(PartKind::Cube)),
    ]
}

fn features(poly: &[[f64; 2]], angle: f64) -> MacroFeatures {
    macro_features(&polygon_mask(poly, angle, 192, S), S).expect("features")
}

/// 24 views (15° steps) of every face.
pub(crate) fn bin_database(config: &DatabaseConfig) -> ModelDatabase {
    let mut b = DatabaseBuilder::new();
    for (class, face, poly) in bin_faces() {
        for k in 0..24 {
            b.add(class, face, features(&poly, f64::to_radians(15.0 * k as f64))).expect("add");
        }
    }
    b.finalise(config).expect("finalise")
}

#[test]
fn each_face_is_recognised_at_unseen_rotations() {
    let db = bin_database(&DatabaseConfig::default());
    println!(
        "MEASURE database: {} entries, within-face spread {:.3}, reject distance {:.3}, confusable: {:?}",
        db.entries().len(),
        db.within_face_spread(),
        db.reject_distance(),
        db.confusable().iter().map(|p| format!("{}/{}~{}/{} {:.2}", p.a.0, p.a.1, p.b.0, p.b.1, p.distance)).collect::<Vec<_>>()
    );
    // The closest distinct faces of different parts.
    let faces = bin_faces();
    let mut closest = Vec::new();
    for (i, a) in faces.iter().enumerate() {
        for b in &faces[i + 1..] {
            if a.0 != b.0 {
                let (ma, mb) = (db.face_mean(a.0, a.1).expect("face"), db.face_mean(b.0, b.1).expect("face"));
                let d = db.normalise(&ma).iter().zip(db.normalise(&mb)).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
                closest.push((d, format!("{}/{}~{}/{}", a.0, a.1, b.0, b.1)));
            }
        }
    }
    closest.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("MEASURE closest face pairs: {:?}", &closest[..6]);
    for (class, face, poly) in bin_faces() {
        let confusable = db.confusable().iter().any(|p| p.a == (class.into(), face.into()) || p.b == (class.into(), face.into()));
        for angle_deg in [7.0, 52.0, 188.0] {
            let m = db.match_features(&features(&poly, f64::to_radians(angle_deg))).expect("match");
            if confusable {
                // Either class, but never a confident answer.
                assert!(m.ambiguous, "{class}/{face} at {angle_deg}°: {m:?}");
            } else {
                assert_eq!((m.class.as_str(), m.face.as_str()), (class, face), "{class}/{face} at {angle_deg}°: {m:?}");
                assert!(!m.ambiguous, "{class}/{face} at {angle_deg}°: {m:?}");
            }
            assert!(m.accepted, "{class}/{face}: distance {} > {}", m.distance, db.reject_distance());
        }
    }
}

#[test]
fn alike_faces_of_different_parts_are_ambiguous() {
    let db = bin_database(&DatabaseConfig::default());
    let pair =
        db.confusable().iter().find(|p| p.a == ("square_prism".into(), "side".into()) && p.b == ("triangle_prism".into(), "side".into()));
    assert!(pair.is_some(), "the two 5 x 2 cm sides should be confusable: {:?}", db.confusable());
    let m = db.match_features(&features(&rect(0.05, 0.02), 0.3)).expect("match");
    assert!(m.accepted && m.ambiguous && !m.is_confident(), "{m:?}");
    assert!(m.margin.is_some_and(|x| x < 0.25), "{m:?}");
    // The big faces are not confusable with anything.
    for (class, face) in
        [("square_prism", "top"), ("triangle_prism", "top"), ("cross_prism", "top"), ("star_prism", "top"), ("cube", "face")]
    {
        let m = db
            .match_features(&features(&bin_faces().into_iter().find(|f| f.0 == class && f.1 == face).expect("face").2, 0.4))
            .expect("match");
        assert!(m.is_confident(), "{class}/{face}: {m:?}");
        assert!(m.second.is_some() && m.margin.is_some_and(|x| x > 0.5), "{class}/{face}: {m:?}");
    }
}

#[test]
fn unknown_shapes_are_rejected() {
    let db = bin_database(&DatabaseConfig::default());
    let hexagon: Vec<[f64; 2]> = (0..6).map(|k| f64::to_radians(60.0 * k as f64)).map(|a| [0.03 * a.cos(), 0.03 * a.sin()]).collect();
    for (name, poly) in [("hexagon r=30 mm", hexagon), ("rectangle 70x30 mm", rect(0.07, 0.03)), ("square 30 mm", rect(0.03, 0.03))] {
        let m = db.match_features(&features(&poly, 0.2)).expect("match");
        println!("MEASURE unknown {name}: nearest {}/{} at {:.2} (reject {:.2})", m.class, m.face, m.distance, db.reject_distance());
        assert!(!m.accepted, "{name} accepted as {}/{} at {}", m.class, m.face, m.distance);
    }
}

#[test]
fn partly_occluded_big_faces() {
    // A band along one side of the face hidden (the paper recognises surfaces with less than
    // 20 % occlusion).
    let db = bin_database(&DatabaseConfig::default());
    let mut line = String::new();
    let mut results = Vec::new();
    for (class, face, poly) in bin_faces().into_iter().filter(|f| f.1 == "top" || f.1 == "face") {
        let full = polygon_mask(&poly, 0.35, 192, S);
        let total = full.as_slice().iter().filter(|&&b| b).count();
        for target in [0.1, 0.2] {
            // Hide the rows from the bottom up until `target` of the area is gone.
            let mut mask = full.clone();
            let mut hidden = 0;
            'rows: for j in (0..192).rev() {
                for i in 0..192 {
                    if *mask.get(i, j) {
                        mask.set(i, j, false);
                        hidden += 1;
                    }
                }
                if hidden as f64 >= target * total as f64 {
                    break 'rows;
                }
            }
            let m = db.match_features(&macro_features(&mask, S).expect("features")).expect("match");
            let ok = m.class == class && m.is_confident();
            line.push_str(&format!(
                " {class} {:.0}%: {} {:.2}{};",
                target * 100.0,
                m.class,
                m.distance,
                if ok { "" } else { " (refused or wrong)" }
            ));
            results.push((class, face, target, m));
        }
    }
    println!("MEASURE occluded tops (nearest class, distance):{line}");
    // The macro features are not made for occlusion (the minimum radius shrinks fast), which
    // is why only topmost surfaces are matched; what must hold is that an occluded face is
    // refused rather than taken for another part.
    for (class, face, target, m) in results {
        assert!(!(m.is_confident() && m.class != class), "{class}/{face} with {target} hidden: confidently {m:?}");
    }
}

#[test]
fn json_round_trip_and_validation() {
    let db = bin_database(&DatabaseConfig::default());
    let json = db.to_json();
    let back = ModelDatabase::from_json(&json).expect("round trip");
    // serde_json parses floats to within an ulp, not always exactly.
    assert_eq!(back.entries().len(), db.entries().len());
    assert!(back.mean().iter().zip(db.mean()).all(|(a, b)| (a - b).abs() <= 1e-12 * b.abs()));
    assert_eq!(back.confusable().len(), db.confusable().len());
    for (class, face, poly) in bin_faces() {
        let f = features(&poly, 1.0);
        let (a, b) = (back.match_features(&f).expect("match"), db.match_features(&f).expect("match"));
        assert_eq!((a.class, a.face, a.accepted, a.ambiguous), (b.class, b.face, b.accepted, b.ambiguous), "{class}/{face}");
        assert!((a.distance - b.distance).abs() < 1e-9);
    }
    assert_eq!(ModelDatabase::from_json(&back.to_json()).expect("second round trip").to_json(), back.to_json());

    assert!(matches!(ModelDatabase::from_json("{ not json"), Err(BinVisionError::Json { .. })));
    assert!(matches!(ModelDatabase::from_json(&json.replacen("\"format\": 1", "\"format\": 9", 1)), Err(BinVisionError::Model(_))));
    assert!(matches!(
        ModelDatabase::from_json(&json.replacen("\"format\": 1", "\"format\": 1, \"extra\": 2", 1)),
        Err(BinVisionError::Json { .. })
    ));
    // Tampered statistics.
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    v["mean"][0] = serde_json::json!(0.5);
    assert!(matches!(ModelDatabase::from_json(&v.to_string()), Err(BinVisionError::Model(m)) if m.contains("area_m2")));
    // A negative area in an entry.
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    v["entries"][3]["features"]["area_m2"] = serde_json::json!(-1.0);
    assert!(matches!(ModelDatabase::from_json(&v.to_string()), Err(BinVisionError::Model(m)) if m.contains("entry 3")));
    // A bad rejection distance.
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    v["reject_distance"] = serde_json::json!(-2.0);
    assert!(ModelDatabase::from_json(&v.to_string()).is_err());
    // A confusable list that does not belong to the entries.
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    v["confusable"] = serde_json::json!([]);
    assert!(matches!(ModelDatabase::from_json(&v.to_string()), Err(BinVisionError::Model(m)) if m.contains("confusable")));
}

#[test]
fn bad_training_data_is_refused() {
    let f = features(&outline(PartKind::Cube), 0.0);
    let mut b = DatabaseBuilder::new();
    assert!(b.add("", "top", f).is_err());
    assert!(b.add("cube", " ", f).is_err());
    assert!(b.add("cube", "face", MacroFeatures { area_m2: f64::NAN, ..f }).is_err());
    assert!(b.add("cube", "face", MacroFeatures { min_radius_m: 1.0, ..f }).is_err());
    b.add("cube", "face", f).expect("add");
    assert!(b.clone().finalise(&DatabaseConfig::default()).is_err(), "one entry");
    b.add("cube", "face", f).expect("add");
    assert!(matches!(b.clone().finalise(&DatabaseConfig::default()), Err(BinVisionError::Model(m)) if m.contains("no spread")));
    b.add("square_prism", "top", features(&outline(PartKind::SquarePrism), 0.0)).expect("add");
    assert!(b.clone().finalise(&DatabaseConfig { reject_floor: f64::NAN, ..DatabaseConfig::default() }).is_err());
    assert!(
        b.clone().finalise(&DatabaseConfig { reject_floor: 0.0, ..DatabaseConfig::default() }).is_err(),
        "identical views and no floor"
    );
    let db = b.finalise(&DatabaseConfig::default()).expect("finalise");
    assert!((db.reject_distance() - 0.75).abs() < 1e-12, "identical views: the floor, got {}", db.reject_distance());
    assert!(db.match_features(&MacroFeatures { perimeter_m: 0.0, ..f }).is_err());
    assert!(db.clone().with_reject_distance(0.0).is_err());
}
