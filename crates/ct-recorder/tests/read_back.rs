//! A written `.rrd` file reads back with the entities the recorder logged.

use std::sync::Arc;

use ct_recorder::{Recorder, read_rrd, write_rrd};
use ct_types::{BodyClass, BodyView, CameraIntrinsics, GrayImage, InstanceId, Iso3, Material, PartKind, Point3, SceneSnapshot, Shape, Visual};

fn snapshot() -> SceneSnapshot {
    let part = PartKind::RoundedSquare.model();
    let body = |id: u32, name: &str, class: BodyClass, shape: Shape, pose: Iso3| BodyView {
        id: InstanceId(id),
        name: name.to_string(),
        class,
        world_from_body: pose,
        linear_velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
        visuals: Arc::new(vec![Visual { body_from_shape: Iso3::identity(), shape, material: Material::matte(0.5) }]),
    };
    SceneSnapshot {
        time_s: 0.0,
        bodies: vec![
            body(1, "table", BodyClass::Fixture { fixture: "table".into() }, Shape::Cuboid { half_extents: [0.4, 0.5, 0.02] }, Iso3::translation(1.2, 0.0, 0.53)),
            body(2, "kr16/link_1", BodyClass::RobotLink { robot: "kr16".into(), link: "link_1".into() }, Shape::Cuboid { half_extents: [0.3, 0.2, 0.2] }, Iso3::translation(0.0, 0.0, 0.6)),
            body(3, "rsq", BodyClass::Part { kind: PartKind::RoundedSquare }, Shape::Mesh(Arc::new(part.mesh)), Iso3::translation(1.1, 0.0, 0.55)),
        ],
        robots: vec![],
        sensors: vec![],
        lighting: Default::default(),
    }
}

#[test]
fn a_file_that_is_not_a_recording_is_an_error_naming_it() {
    let path = std::env::temp_dir().join(format!("ct-recorder-not-rrd-{}.rrd", std::process::id()));
    std::fs::write(&path, b"this is not a recording").expect("written");
    let err = read_rrd(&path).expect_err("not an rrd");
    assert!(err.to_string().contains(&path.display().to_string()), "{err}");
    let _ = std::fs::remove_file(&path);
    let missing = read_rrd(std::path::Path::new("/nonexistent/x.rrd")).expect_err("missing");
    assert!(missing.to_string().contains("/nonexistent/x.rrd"), "{missing}");
}

#[test]
fn recordings_read_back_with_their_entities() {
    let dir = std::env::temp_dir().join(format!("ct-recorder-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut storages = Vec::new();
    for episode in 0..2 {
        let mut rec = Recorder::in_memory("celltwin-test", &format!("episode{episode}")).expect("recorder");
        let snap = snapshot();
        for k in 0..3 {
            rec.set_time(k as f64 * 0.1);
            let mut snap = snap.clone();
            // The link moves; the table and the part rest.
            snap.bodies[1].world_from_body = Iso3::translation(0.0, 0.01 * k as f64, 0.6);
            rec.log_scene(&snap).expect("scene");
            rec.log_scalar("scores/success", k as f64).expect("scalar");
        }
        let k = CameraIntrinsics::ideal(64, 48, 50.0);
        rec.log_camera("world/sensors/bb2/left", &k, &Iso3::translation(1.2, 0.0, 1.25)).expect("camera");
        rec.log_gray("world/sensors/bb2/left/image", &GrayImage::filled(64, 48, 128)).expect("image");
        rec.log_path3d("world/plan/tool_path", &[Point3::new(1.0, 0.0, 1.0), Point3::new(1.1, 0.0, 0.7)], [1, 2, 3]).expect("path");
        rec.log_text("log", "pick rounded_square").expect("text");
        storages.push(rec.finish().expect("flush").expect("in memory"));
    }
    let path = dir.join("two.rrd");
    write_rrd(&path, &storages).expect("written");
    let contents = read_rrd(&path).expect("reads back");
    for expected in ["world/bodies/table", "world/bodies/kr16/link_1", "world/bodies/rsq/visual_0", "world/sensors/bb2/left", "world/sensors/bb2/left/image", "world/plan/tool_path", "scores/success", "log"] {
        assert!(contents.has_entity(expected), "{expected} missing from {:?}", contents.recordings.iter().map(|r| r.entities.keys().collect::<Vec<_>>()).collect::<Vec<_>>());
    }
    assert_eq!(contents.recordings.len(), 2, "one recording per episode");
    assert_eq!(contents.blueprints, 2, "each episode sends its viewer layout");
    for r in &contents.recordings {
        // Poses were logged at three times, 0.0 to 0.2 s of simulated time.
        assert_eq!(r.sim_time_s, Some((0.0, 0.2)), "{}", r.recording_id);
        // A body that does not move is logged once; one that moves at every sample.
        assert_eq!(r.entities["world/bodies/table"].rows, 1, "{:?}", r.entities["world/bodies/table"]);
        assert_eq!(r.entities["world/bodies/kr16/link_1"].rows, 3, "{:?}", r.entities["world/bodies/kr16/link_1"]);
        assert!(r.entities["scores/success"].components.iter().any(|c| c.contains("calar")), "{:?}", r.entities["scores/success"]);
        // Named, so that the viewer lists the episode by its id rather than `<unknown>`.
        assert!(r.entities.get("__properties").is_some_and(|e| e.components.iter().any(|c| c == "RecordingInfo:name")), "{:?}", r.entities.keys().collect::<Vec<_>>());
    }
    assert_ne!(contents.recordings[0].recording_id, contents.recordings[1].recording_id);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merged_files_hold_every_recording_in_the_given_order() {
    let dir = std::env::temp_dir().join(format!("ct-recorder-merge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    // Two "shards" of four episodes, strided as a batch's shards are: 0 and 2, then 1 and 3.
    let shard = |episodes: &[usize], name: &str| {
        let storages: Vec<_> = episodes
            .iter()
            .map(|k| {
                let mut rec = Recorder::in_memory("celltwin-test", &format!("w-seed1-episode{k:03}")).expect("recorder");
                rec.set_time(0.1 * *k as f64);
                rec.log_scalar("scores/episode", *k as f64).expect("scalar");
                rec.finish().expect("flush").expect("in memory")
            })
            .collect();
        let path = dir.join(name);
        write_rrd(&path, &storages).expect("written");
        path
    };
    let a = shard(&[0, 2], "a.rrd");
    let b = shard(&[1, 3], "b.rrd");
    let episode = |id: &str| id.rsplit("episode").next().and_then(|k| k.parse().ok()).unwrap_or(usize::MAX);
    let merged = dir.join("merged.rrd");
    std::fs::write(&merged, ct_recorder::merge_rrd(&[a.as_path(), b.as_path()], episode).expect("merges")).expect("written");
    let contents = read_rrd(&merged).expect("reads back");
    assert_eq!(contents.blueprints, 1, "the shards' four layouts are one in the merged file");
    let ids: Vec<&str> = contents.recordings.iter().map(|r| r.recording_id.as_str()).collect();
    assert_eq!(ids, ["w-seed1-episode000", "w-seed1-episode001", "w-seed1-episode002", "w-seed1-episode003"]);
    for (k, r) in contents.recordings.iter().enumerate() {
        assert_eq!(r.sim_time_s, Some((0.1 * k as f64, 0.1 * k as f64)), "{}", r.recording_id);
        assert!(r.entities.contains_key("scores/episode"), "{:?}", r.entities.keys().collect::<Vec<_>>());
    }
    let missing = ct_recorder::merge_rrd(&[a.as_path(), std::path::Path::new("/nonexistent/s.rrd")], episode).expect_err("missing input");
    assert!(missing.to_string().contains("/nonexistent/s.rrd"), "{missing}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn empty_short_and_truncated_files_are_errors_not_empty_listings() {
    let dir = std::env::temp_dir().join(format!("ct-recorder-truncated-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut rec = Recorder::in_memory("celltwin-test", "episode0").expect("recorder");
    for k in 0..5 {
        rec.set_time(k as f64 * 0.1);
        rec.log_scene(&snapshot()).expect("scene");
    }
    let bytes = ct_recorder::rrd_bytes(&[rec.finish().expect("flush").expect("in memory")]).expect("bytes");
    let whole = dir.join("whole.rrd");
    std::fs::write(&whole, &bytes).expect("written");
    assert_eq!(read_rrd(&whole).expect("reads").recordings.len(), 1);
    let cases: [(&str, Vec<u8>, &str); 4] = [
        ("empty", Vec::new(), "the file is empty"),
        ("ten", bytes[..10].to_vec(), "truncated or corrupt: only the first 0 of its 10 bytes"),
        ("half", bytes[..bytes.len() / 2].to_vec(), "truncated or corrupt"),
        ("short_by_one", bytes[..bytes.len() - 1].to_vec(), "truncated or corrupt"),
    ];
    for (name, cut, expected) in cases {
        let path = dir.join(format!("{name}.rrd"));
        std::fs::write(&path, &cut).expect("written");
        let e = read_rrd(&path).expect_err(name).to_string();
        assert!(e.contains(expected) && e.contains(&path.display().to_string()), "{name} ({} of {} bytes): {e}", cut.len(), bytes.len());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn recordings_the_fuzzer_found_are_errors_not_aborts_or_panics() {
    // `fuzz/` (target `rrd`): a message header claiming 7.3e18 bytes made the decoder abort on
    // allocation; a corrupt Arrow payload made the IPC reader panic slicing a buffer; an Arrow
    // IPC message declaring an 8.4e18-byte body made arrow-ipc abort on allocation.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_found");
    for (file, says) in [("huge_payload_length.rrd", "claims a payload of 7306087035213712205 bytes"), ("arrow_buffer_past_end.rrd", "Rerun's decoder failed on it"), ("arrow_body_length.rrd", "declares a body of")] {
        let e = ct_recorder::read_rrd(&dir.join(file)).expect_err(file).to_string();
        assert!(e.contains(says) && e.contains(file), "{file}: {e}");
    }
}

#[test]
fn depth_is_recorded_in_millimetres_and_a_long_tool_path_in_pieces() {
    use ct_episode::Observer;
    let dir = std::env::temp_dir().join(format!("ct-recorder-depth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let rec = Recorder::in_memory("celltwin-test", "episode0").expect("recorder");
    let mut obs = ct_recorder::EpisodeRecorder::new(rec);
    let mut depth = ct_types::Image::<f32>::filled(32, 24, 1.25);
    *depth.get_mut(3, 4) = 0.0;
    obs.camera("tof/camera", &CameraIntrinsics::ideal(32, 24, 30.0), &Iso3::identity());
    obs.image("tof/camera", "distance", ct_episode::ImageLayer::Depth(&depth));
    // 1000 samples 2 mm apart, then 100 that do not move.
    let steps = 1000;
    for k in 0..steps + 100 {
        obs.time(k as f64 * 0.01);
        obs.tool(&Iso3::translation(0.002 * k.min(steps - 1) as f64, 0.0, 1.0));
    }
    let (storage, errors) = obs.finish().expect("finish");
    assert_eq!(errors, 0);
    let path = dir.join("depth.rrd");
    write_rrd(&path, &[storage.expect("in memory")]).expect("written");
    let contents = read_rrd(&path).expect("reads back");
    let r = &contents.recordings[0];
    let d = &r.entities["world/sensors/tof/camera/distance"];
    assert!(d.components.iter().any(|c| c == "EncodedDepthImage:meter"), "{d:?}");
    let pieces: Vec<(&String, usize)> = r.entities.iter().filter(|(p, _)| p.starts_with("world/executed/tool_path/")).map(|(p, e)| (p, e.rows)).collect();
    // The first piece holds PIECE_POINTS points; each after it starts at the last point of
    // the one before and gains PIECE_POINTS - 1.
    let n = ct_recorder::PIECE_POINTS;
    assert_eq!(pieces.len(), 1 + (steps - n).div_ceil(n - 1), "{pieces:?}");
    let rows: usize = pieces.iter().map(|(_, n)| n).sum();
    assert_eq!(rows, steps, "one row per point gained; a tool at rest adds none");
    let _ = std::fs::remove_dir_all(&dir);
}
