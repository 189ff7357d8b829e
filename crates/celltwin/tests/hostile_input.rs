//! The `celltwin` binary on hostile input, as a new user might give it: physics out of range,
//! huge finite numbers, names that are paths, options that are wrong, recordings that are
//! not recordings, images without a calibration sphere. Each ends with exit status 2 and a
//! message naming what and where — before any cell is prepared — or with correct behaviour.

use std::path::{Path, PathBuf};

mod common;
use common::{celltwin, s};

/// Runs `args`, which must fail with status 2 and say `expected`, before preparing a cell,
/// without a panic and without Rust-internal names; returns stderr.
fn refused(args: &[&str], expected: &str) -> String {
    let err = common::refused(args);
    assert!(err.contains(expected), "celltwin {}: expected {expected:?} in {err:?}", args.join(" "));
    assert!(!err.contains("preparing") && !err.contains("panicked"), "{err}");
    for internal in ["SquarePair", "AllEight", "Some(", "PartKind", "Err("] {
        assert!(!err.contains(internal), "a Rust-internal name {internal:?} in {err:?}");
    }
    err
}

fn tmp(name: &str) -> PathBuf {
    common::scratch_dir("hostile", name)
}

/// The repository's root.
fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The repository's world `name` with `edit` applied (robots found in the repository), as
/// `dir/file`.
fn world(dir: &Path, file: &str, name: &str, edit: &dyn Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("worlds").join(name)).expect("world");
    let robots = repo().join("robots");
    let text = edit(text.replace("\"../robots", &format!("\"{}", robots.display())));
    let path = dir.join(file);
    std::fs::write(&path, text).expect("write world");
    path
}

/// Replaces exactly one occurrence of `from`.
fn once(text: String, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} must occur once");
    text.replace(from, to)
}

#[test]
fn physics_out_of_range_is_refused_naming_the_field() {
    let dir = tmp("physics");
    let out = dir.join("out");
    let cases: [(&str, &str, &dyn Fn(String) -> String, &str); 5] = [
        ("gravity.toml", "kr16_stereo.toml", &|t| once(t, "floor = true\n", "floor = true\ngravity = [0, 0, 1e30]\n"), "world.gravity[2]: must be in [-100, 100] m/s²"),
        ("far_table.toml", "kr16_stereo.toml", &|t| once(t, "pose = { xyz = [1.3, 0.0, 0.45] }", "pose = { xyz = [1e308, 0.0, 0.45] }"), "tables[0].pose.xyz[0]: must be a coordinate within ±100 m, got 1e308"),
        ("thick.toml", "kr16_stereo.toml", &|t| once(t, "thickness_m = 0.04", "thickness_m = 1e39"), "tables[0].thickness_m: must be a length in (0, 100] m"),
        ("far_sensor.toml", "kr16_stereo.toml", &|t| once(t, "xyz = [1.3, -0.06, 1.25]", "xyz = [1e39, -0.06, 1.25]"), "sensors[0].pose.xyz[0]: must be a coordinate within ±100 m"),
        // The bin placed where the robot stands: refused before the first step, both named.
        ("bin_over_robot.toml", "bin_picking.toml", &|t| once(t, "pose = { xyz = [1.1, 0.0, 0.40] }", "pose = { xyz = [0.0, 0.0, 0.40] }"), "starts inside \"bin\""),
    ];
    for (file, base, edit, expected) in cases {
        let w = world(&dir, file, base, edit);
        refused(&["world", s(&w)], expected);
        refused(&["run", s(&w), "--no-record", "--episodes", "1", "--out", s(&out)], expected);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn huge_numbers_in_a_urdf_are_refused_naming_file_and_line() {
    let dir = tmp("urdf");
    let urdf = std::fs::read_to_string(repo().join("robots/kr16/kr16.urdf")).expect("urdf");
    let package = std::fs::read_to_string(repo().join("robots/kr16/package.xml")).expect("package");
    let cases = [
        ("origin", once(urdf.clone(), "<origin xyz=\"0 0 0.675\" rpy=\"0 0 0\"/>", "<origin xyz=\"0 0 1e308\" rpy=\"0 0 0\"/>"), "joint \"joint_a1\": <origin>: xyz[2] must be a coordinate within ±100 m"),
        ("inertia", once(urdf.clone(), "ixx=\"2.78259\"", "ixx=\"-1e308\""), "<inertia>: entries must be of magnitude at most 100000"),
    ];
    for (name, text, expected) in cases {
        let pkg = dir.join(name);
        std::fs::create_dir_all(&pkg).expect("dir");
        std::fs::write(pkg.join("package.xml"), &package).expect("write");
        std::fs::write(pkg.join("kr16.urdf"), text).expect("write");
        let w = world(&dir, &format!("{name}.toml"), "kr16_stereo.toml", &|t| t.replace(&format!("{}/kr16/kr16.urdf", repo().join("robots").display()), &format!("{name}/kr16.urdf")));
        let err = refused(&["world", s(&w)], expected);
        assert!(err.contains(&format!("{name}/kr16.urdf:")), "names the file and line: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn names_that_are_paths_are_refused_and_nothing_is_written_outside_out() {
    let dir = tmp("names");
    let out = dir.join("out");
    let escaped = world(&dir, "sensor.toml", "kr16_stereo.toml", &|t| once(t, "name = \"bumblebee2\"", "name = \"../escaped\""));
    refused(&["render", s(&escaped), "--out", s(&out)], "sensors[0].name: \"../escaped\" is not a valid name");
    let up = world(&dir, "world_up.toml", "kr16_stereo.toml", &|t| once(t, "name = \"kr16_stereo\"", "name = \"../x\""));
    refused(&["run", s(&up), "--episodes", "1", "--out", s(&out)], "world.name: \"../x\" is not a valid name");
    let spaced = world(&dir, "world_spaced.toml", "kr16_stereo.toml", &|t| once(t, "name = \"kr16_stereo\"", "name = \"a/b c\""));
    refused(&["world", s(&spaced)], "world.name: \"a/b c\" is not a valid name");
    let written: Vec<String> = std::fs::read_dir(&dir).expect("dir").filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| !n.ends_with(".toml") && n != "out").collect();
    assert!(written.is_empty(), "written outside --out: {written:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_options_are_refused_before_preparing() {
    let dir = tmp("options");
    let out = dir.join("out");
    let o = s(&out);
    refused(&["run", "--rrd", "/proc/x/a.rrd", "--out", o], "--rrd /proc/x/a.rrd: cannot create its directory /proc/x");
    refused(&["run", "--target", "cube", "--no-record", "--out", o], "--target cube: not among the parts --parts square-pair lays out (rounded_square, pyramidal_square)");
    refused(&["run", "--target", "kube", "--no-record", "--out", o], "--target");
    refused(&["run", "worlds/bin_picking.toml", "--target", "cube", "--no-record", "--out", o], "--target applies to the KR16 cell only");
    refused(&["run", "--heap-parts", "3", "--no-record", "--out", o], "--heap-parts applies to the bin-picking cell only");
    refused(&["run", "worlds/meka_conveyor.toml", "--controller", "pid", "--no-record", "--out", o], "--controller");
    refused(&["vision", "export", "--out", o, "--test-views", "100000"], "100000 test views asked for, but the experiment's base set holds");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_fault_sets_are_refused_naming_file_and_field() {
    let dir = tmp("faults");
    let out = dir.join("out");
    let o = s(&out);
    refused(&["run", "--faults", "gremlins", "--no-record", "--out", o], "--faults gremlins: not a named fault set");
    let file = dir.join("f.toml");
    std::fs::write(&file, "name = \"x\"\n[[faults]]\nkind = \"noise\"\nscale = 1e9\n").expect("write");
    refused(&["run", "--faults", s(&file), "--no-record", "--out", o], "field `faults[0].scale`");
    std::fs::write(&file, "name = \"x\"\n[[faults]]\nkind = \"gremlins\"\n").expect("write");
    refused(&["run", "--faults", s(&file), "--no-record", "--out", o], "f.toml");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn connect_needs_a_viewer_url_and_a_viewer_and_says_so_at_once() {
    let dir = tmp("connect");
    let out = dir.join("out");
    refused(&["run", "--connect", "notaurl", "--out", s(&out)], "--connect notaurl: not a Rerun URL");
    // A port that was free a moment ago: nothing listens there.
    let port = std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).expect("a free port").port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let started = std::time::Instant::now();
    refused(&["run", "--connect", &url, "--out", s(&out)], &format!("no viewer is listening at 127.0.0.1:{port}"));
    assert!(started.elapsed() < std::time::Duration::from_secs(20), "took {:?}", started.elapsed());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn inspect_refuses_files_that_hold_no_recording() {
    let dir = tmp("inspect");
    let empty = dir.join("empty.rrd");
    std::fs::write(&empty, b"").expect("write");
    refused(&["inspect", s(&empty)], "the file is empty");
    let ten = dir.join("ten.rrd");
    std::fs::write(&ten, b"RRF2\0\0\0\0\0\0").expect("write");
    refused(&["inspect", s(&ten)], "ten.rrd: cannot read the recording");
    refused(&["inspect", s(&dir.join("missing.rrd"))], "missing.rrd: cannot read the recording");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vision_light_refuses_an_image_without_a_sphere() {
    let dir = tmp("light");
    // A bright square shaded left to right: segmented as one blob, Lambertian-looking, no disc.
    let png = dir.join("square.png");
    image::GrayImage::from_fn(200, 200, |x, y| image::Luma([if (40..160).contains(&x) && (40..160).contains(&y) { 60 + x as u8 } else { 5 }])).save(&png).expect("png");
    refused(&["vision", "light", "--image", s(&png)], "no calibration sphere in the image");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_draws_a_robot_whose_visual_meshes_cannot_be_loaded_and_says_so() {
    let dir = tmp("render");
    let pkg = dir.join("gantry");
    std::fs::create_dir_all(&pkg).expect("dir");
    std::fs::write(pkg.join("package.xml"), "<package><name>gantry</name></package>\n").expect("write");
    // One link, an OBJ visual (not supported) and a box collision.
    std::fs::write(
        pkg.join("gantry.urdf"),
        "<robot name=\"gantry\"><link name=\"base\"><inertial><mass value=\"5\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>\
         <visual><geometry><mesh filename=\"base.obj\"/></geometry></visual>\
         <collision><origin xyz=\"0 0 0.05\"/><geometry><box size=\"0.15 0.15 0.1\"/></geometry></collision></link></robot>\n",
    )
    .expect("write");
    let w = world(&dir, "w.toml", "kr16_stereo.toml", &|t| {
        let start = t.find("[[robots]]").expect("robot entry");
        let end = t.find("[[tables]]").expect("tables");
        format!("{}[[robots]]\nname = \"gantry\"\nurdf = \"gantry/gantry.urdf\"\npose = {{ xyz = [1.3, 0.3, 0.45] }}\n\n{}", &t[..start], &t[end..])
    });
    let out = dir.join("out");
    let run = celltwin(&["render", s(&w), "--out", s(&out)]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(err.contains("robot \"gantry\"") && err.contains("drawn with its collision geometry"), "{err}");
    // Drawn: the ground truth sees the link (standing on the table, in the camera's view).
    let info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("bumblebee2_camera.json")).expect("camera json")).expect("json");
    let base = info["instances"].as_array().expect("instances").iter().find(|i| i["name"] == "gantry/base").cloned().unwrap_or_default();
    assert!(base["visible_pixels"].as_u64().unwrap_or(0) > 100, "the gantry is not in the image: {base}");
    let _ = std::fs::remove_dir_all(&dir);
}
