//! Finding and loading world files: a path on disk, or one of the worlds embedded in the
//! binary (`worlds/kr16_stereo.toml`, ...), which is also what runs when no world is given.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ct_scene::{FsSource, WorldSpec, embedded};

/// Loads `world` (a file on disk, else an embedded world by its repository path), or the
/// embedded default when `None`. Returns the spec and a description of where it came from.
pub fn load_world(world: Option<&Path>) -> Result<(WorldSpec, String)> {
    let Some(path) = world else {
        let spec = ct_scene::load_world(&embedded::source(), Path::new(embedded::DEFAULT_WORLD)).context("the embedded default world is invalid")?;
        return Ok((spec, format!("{} (embedded default)", embedded::DEFAULT_WORLD)));
    };
    if path.exists() {
        let spec = ct_scene::load_world(&FsSource, path)?;
        return Ok((spec, path.display().to_string()));
    }
    let normalized = ct_scene::source::normalize(path);
    if embedded::worlds().any(|w| Path::new(w) == normalized) {
        let spec = ct_scene::load_world(&embedded::source(), &normalized)?;
        return Ok((spec, format!("{} (embedded)", normalized.display())));
    }
    let known: Vec<&str> = embedded::worlds().collect();
    bail!("{}: world file not found (embedded worlds: {})", path.display(), known.join(", "))
}

/// An output directory, created if needed, that can be written to.
pub fn output_dir(dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output directory", dir.display()))?;
    let probe = dir.join(".celltwin-write-test");
    std::fs::write(&probe, b"").with_context(|| format!("{}: the output directory is not writable", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(dir.to_path_buf())
}
