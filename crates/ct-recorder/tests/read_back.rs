//! A written `.rrd` file reads back with the entities the recorder logged.

use std::collections::BTreeSet;
use std::sync::Arc;

use ct_recorder::{Recorder, write_rrd};
use ct_types::{BodyClass, BodyView, CameraIntrinsics, GrayImage, InstanceId, Iso3, Material, PartKind, Point3, SceneSnapshot, Shape, Visual};

/// Entity paths of every chunk in an `.rrd` file, and the number of recordings.
fn entities(path: &std::path::Path) -> (BTreeSet<String>, usize) {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("the recording exists"));
    let mut paths = BTreeSet::new();
    let mut stores = BTreeSet::new();
    for msg in re_log_encoding::DecoderApp::decode_eager(file).expect("a valid rrd") {
        let msg = msg.expect("a valid message");
        stores.insert(format!("{:?}", msg.store_id()));
        if let re_log_types::LogMsg::ArrowMsg(_, arrow) = &msg {
            let chunk = re_chunk::Chunk::from_arrow_msg(arrow).expect("a chunk");
            paths.insert(chunk.entity_path().to_string());
        }
    }
    (paths, stores.len())
}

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
fn recordings_read_back_with_their_entities() {
    let dir = std::env::temp_dir().join(format!("ct-recorder-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut storages = Vec::new();
    for episode in 0..2 {
        let mut rec = Recorder::in_memory("celltwin-test", &format!("episode{episode}")).expect("recorder");
        let snap = snapshot();
        for k in 0..3 {
            rec.set_time(k as f64 * 0.1);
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
    let (paths, recordings) = entities(&path);
    for expected in ["world/bodies/table", "world/bodies/kr16/link_1", "world/bodies/rsq/visual_0", "world/sensors/bb2/left", "world/sensors/bb2/left/image", "world/plan/tool_path", "scores/success", "log"] {
        assert!(paths.iter().any(|p| p.trim_start_matches('/') == expected), "{expected} missing from {paths:?}");
    }
    assert_eq!(recordings, 2, "one recording per episode");
    let _ = std::fs::remove_dir_all(&dir);
}
