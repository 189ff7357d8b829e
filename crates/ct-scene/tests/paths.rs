//! Files read through a URDF stay inside the robot's package, with symbolic links resolved:
//! a link inside a package that points out of it is refused, while a package reached
//! through a linked directory loads (the root and the file are resolved the same way).
#![cfg(unix)]

use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};

use ct_scene::{FsSource, load_robot, load_world};

/// A one-triangle ASCII STL.
const STL: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n";

fn urdf(mesh: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"t\">\n  <link name=\"base\">\n    <inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>\n    <collision><geometry><mesh filename=\"{mesh}\"/></geometry></collision>\n  </link>\n</robot>\n"
    )
}

/// A fresh directory for one test: `<tmp>/celltwin-paths-<pid>-<name>`, with a package
/// `pkg/` (package.xml, robot.urdf naming `meshes/part.stl`, the mesh) and a file outside it.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("celltwin-paths-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("pkg/meshes")).expect("scratch dir");
    std::fs::write(dir.join("pkg/package.xml"), "<package><name>pkg</name></package>\n").expect("write");
    std::fs::write(dir.join("pkg/robot.urdf"), urdf("package://pkg/meshes/part.stl")).expect("write");
    std::fs::write(dir.join("pkg/meshes/part.stl"), STL).expect("write");
    std::fs::create_dir_all(dir.join("outside")).expect("write");
    std::fs::write(dir.join("outside/secret.stl"), STL).expect("write");
    std::fs::write(dir.join("outside/robot.urdf"), urdf("meshes/part.stl")).expect("write");
    dir
}

#[test]
fn a_package_as_written_loads() {
    let dir = scratch("plain");
    let model = load_robot(&FsSource, &dir.join("pkg/robot.urdf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.links[0].collisions.len(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_mesh_link_pointing_out_of_the_package_is_refused() {
    let dir = scratch("mesh-link");
    std::fs::remove_file(dir.join("pkg/meshes/part.stl")).expect("rm");
    symlink(dir.join("outside/secret.stl"), dir.join("pkg/meshes/part.stl")).expect("symlink");
    let e = load_robot(&FsSource, &dir.join("pkg/robot.urdf")).expect_err("the link leaves the package").to_string();
    assert!(e.contains("outside the package") && e.contains("outside/secret.stl"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_urdf_link_pointing_out_of_the_package_is_refused_before_it_is_read() {
    let dir = scratch("urdf-link");
    std::fs::remove_file(dir.join("pkg/robot.urdf")).expect("rm");
    symlink(dir.join("outside/robot.urdf"), dir.join("pkg/robot.urdf")).expect("symlink");
    let e = load_robot(&FsSource, &dir.join("pkg/robot.urdf")).expect_err("the URDF lies outside").to_string();
    assert!(e.contains("outside its package") && e.contains("refusing to read it"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_manifest_link_pointing_out_of_the_package_is_refused() {
    let dir = scratch("manifest-link");
    std::fs::write(dir.join("outside/package.xml"), "<package><name>pkg</name></package>\n").expect("write");
    std::fs::remove_file(dir.join("pkg/package.xml")).expect("rm");
    symlink(dir.join("outside/package.xml"), dir.join("pkg/package.xml")).expect("symlink");
    let e = load_robot(&FsSource, &dir.join("pkg/robot.urdf")).expect_err("the manifest lies outside").to_string();
    assert!(e.contains("package.xml resolves to") && e.contains("refusing to read it"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_package_reached_through_a_linked_directory_loads_and_reports_missing_meshes_as_missing() {
    let dir = scratch("linked-dir");
    symlink(dir.join("pkg"), dir.join("linked")).expect("symlink");
    let model = load_robot(&FsSource, &dir.join("linked/robot.urdf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.links[0].collisions.len(), 1);
    // A relative path through the link resolves like an absolute one.
    let relative = pathdiff(&dir.join("linked/robot.urdf"));
    if let Some(rel) = relative {
        load_robot(&FsSource, &rel).unwrap_or_else(|e| panic!("{e}"));
    }
    std::fs::remove_file(dir.join("pkg/meshes/part.stl")).expect("rm");
    let e = load_robot(&FsSource, &dir.join("linked/robot.urdf")).expect_err("the mesh is gone").to_string();
    assert!(e.contains("file not found") && !e.contains("outside"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_world_names_only_urdf_files_and_reads_its_robot_through_a_linked_directory() {
    let dir = scratch("world");
    symlink(dir.join("pkg"), dir.join("robots")).expect("symlink");
    std::fs::write(dir.join("w.toml"), "[world]\nname = \"w\"\n[[robots]]\nname = \"r\"\nurdf = \"robots/robot.urdf\"\n").expect("write");
    let w = load_world(&FsSource, &dir.join("w.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.robots[0].model.links.len(), 1);
    std::fs::write(dir.join("bad.toml"), "[world]\nname = \"w\"\n[[robots]]\nname = \"r\"\nurdf = \"outside/secret.stl\"\n").expect("write");
    let e = load_world(&FsSource, &dir.join("bad.toml")).expect_err("not a URDF").to_string();
    assert!(e.contains("not a URDF file name"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `path` relative to the current directory, when both share a prefix.
fn pathdiff(path: &Path) -> Option<PathBuf> {
    let cwd = std::env::current_dir().ok()?;
    let common = cwd.ancestors().find(|a| path.starts_with(a))?;
    let up = cwd.strip_prefix(common).ok()?.components().count();
    let mut out = PathBuf::new();
    for _ in 0..up {
        out.push("..");
    }
    Some(out.join(path.strip_prefix(common).ok()?))
}
