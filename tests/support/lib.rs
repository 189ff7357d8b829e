//! Helpers shared by the scenario tests in `tests/scenarios/`: where the repository and the
//! shared reference data are, and loading the repository's worlds.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shared reference data (`../shared` beside the repository, or `$CELLTWIN_SHARED`), if
/// present. Tests that need it print why they skip when it is absent.
pub fn shared_dir() -> Option<PathBuf> {
    let candidate = std::env::var_os("CELLTWIN_SHARED").map(PathBuf::from).unwrap_or_else(|| repo_root().join("../shared"));
    candidate.join("reference").is_dir().then_some(candidate)
}

/// `shared_dir()`, or a printed skip notice naming `test`.
pub fn shared_or_skip(test: &str) -> Option<PathBuf> {
    let dir = shared_dir();
    if dir.is_none() {
        eprintln!("skipping {test}: ../shared (or $CELLTWIN_SHARED) with the reference data is not present");
    }
    dir
}

/// A repository world, checked.
pub fn world(name: &str) -> ct_scene::WorldSpec {
    let path = repo_root().join("worlds").join(name);
    ct_scene::load_world(&ct_scene::FsSource, &path).unwrap_or_else(|e| panic!("{e}"))
}

/// A repository robot, checked.
pub fn robot(relative: &str) -> ct_scene::RobotModel {
    ct_scene::load_robot(&ct_scene::FsSource, &repo_root().join(relative)).unwrap_or_else(|e| panic!("{e}"))
}

/// Largest translation difference and rotation angle between two poses.
pub fn pose_error(a: &ct_types::Iso3, b: &ct_types::Iso3) -> (f64, f64) {
    ((a.translation.vector - b.translation.vector).norm(), a.rotation.angle_to(&b.rotation))
}

/// Whether `path` exists (for tests that read optional files).
pub fn exists(path: &Path) -> bool {
    path.exists()
}
