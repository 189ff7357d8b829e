//! Finding and loading world files: a path on disk, or one of the worlds embedded in the
//! binary (`worlds/kr16_stereo.toml`, ...), which is also what runs when no world is given.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result, bail};
use ct_scene::{FsSource, Source, WorldSpec, embedded};

/// Loads `world` (a file on disk, else an embedded world by its repository path), or the
/// embedded default when `None`. Returns the spec and a description of where it came from.
pub fn load_world(world: Option<&Path>) -> Result<(WorldSpec, String)> {
    load_world_with_digest(world).map(|(spec, origin, _)| (spec, origin))
}

/// [`load_world`], and the BLAKE3 digest of every file the world was read from (the world
/// file, the URDFs and meshes it names), whatever their paths: the same bytes on disk or
/// embedded give the same digest, and a changed URDF changes it.
pub fn load_world_with_digest(world: Option<&Path>) -> Result<(WorldSpec, String, String)> {
    let embedded_source = embedded::source();
    let (source, path, origin): (&dyn Source, PathBuf, String) = match world {
        None => (&embedded_source, PathBuf::from(embedded::DEFAULT_WORLD), format!("{} (embedded default)", embedded::DEFAULT_WORLD)),
        Some(path) if path.exists() => (&FsSource, path.to_path_buf(), path.display().to_string()),
        Some(path) => {
            let normalized = ct_scene::source::normalize(path);
            if !embedded::worlds().any(|w| Path::new(w) == normalized) {
                let known: Vec<&str> = embedded::worlds().collect();
                bail!("{}: world file not found (embedded worlds: {})", path.display(), known.join(", "));
            }
            let origin = format!("{} (embedded)", normalized.display());
            (&embedded_source, normalized, origin)
        }
    };
    let digesting = Digesting { inner: source, files: Mutex::new(Vec::new()) };
    let spec = ct_scene::load_world(&digesting, &path);
    let spec = if world.is_none() { spec.context("the embedded default world is invalid")? } else { spec? };
    let mut files = digesting.files.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    files.sort_unstable();
    files.dedup();
    let mut hasher = blake3::Hasher::new();
    for f in &files {
        hasher.update(f);
    }
    Ok((spec, origin, hasher.finalize().to_hex().to_string()))
}

/// A source that remembers the digest of every file read through it.
struct Digesting<'a> {
    inner: &'a dyn Source,
    files: Mutex<Vec<[u8; 32]>>,
}

impl Source for Digesting<'_> {
    fn read(&self, path: &Path) -> Result<Vec<u8>, String> {
        let bytes = self.inner.read(path)?;
        self.files.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(*blake3::hash(&bytes).as_bytes());
        Ok(bytes)
    }

    fn exists(&self, path: &Path) -> bool {
        self.inner.exists(path)
    }

    fn resolved(&self, path: &Path) -> PathBuf {
        self.inner.resolved(path)
    }
}

/// An output directory, created if needed, that can be written to.
pub fn output_dir(dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output directory", dir.display()))?;
    let probe = dir.join(".celltwin-write-test");
    std::fs::write(&probe, b"").with_context(|| format!("{}: the output directory is not writable", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(dir.to_path_buf())
}

/// A file the command will write at `path` (`--rrd`, `--out FILE`), checked before any work:
/// its directory is created if needed and must be writable, and `path` must not be a
/// directory. `what` names the option in the message.
pub fn output_file(path: &Path, what: &str) -> Result<PathBuf> {
    if path.as_os_str().is_empty() || path.is_dir() {
        bail!("{what} {}: expected a file name, not a directory", path.display());
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(parent).with_context(|| format!("{what} {}: cannot create its directory {}", path.display(), parent.display()))?;
    let probe = parent.join(format!(".celltwin-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"").with_context(|| format!("{what} {}: its directory {} is not writable", path.display(), parent.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(path.to_path_buf())
}

/// `dir/name` for a file the command writes into its output directory, refusing a `name` that
/// is not one plain file name (`../x.rrd`, `a/b`): nothing is written outside `dir`.
pub fn file_in(dir: &Path, name: &str) -> Result<PathBuf> {
    let mut components = Path::new(name).components();
    match (components.next(), components.next()) {
        (Some(std::path::Component::Normal(n)), None) if n == std::ffi::OsStr::new(name) && !name.starts_with('.') => Ok(dir.join(name)),
        _ => bail!("{name:?}: not a plain file name; refusing to write outside {}", dir.display()),
    }
}

/// Most worker threads a command starts: far more than any machine celltwin runs on has
/// cores, few enough that a typo (`--threads 100000`) is refused instead of exhausting memory.
pub const MAX_THREADS: usize = 256;

/// `--threads`, or every core: at least 1 and at most [`MAX_THREADS`].
pub fn threads(arg: Option<usize>) -> anyhow::Result<usize> {
    let threads = arg.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(MAX_THREADS));
    if threads == 0 {
        anyhow::bail!("--threads must be at least 1");
    }
    if threads > MAX_THREADS {
        anyhow::bail!("--threads {threads}: at most {MAX_THREADS}");
    }
    Ok(threads)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_file_names_join_the_output_directory() {
        let dir = Path::new("out");
        assert_eq!(file_in(dir, "kr16_stereo.rrd").expect("plain"), PathBuf::from("out/kr16_stereo.rrd"));
        for bad in ["../x.rrd", "a/b c.rrd", "/etc/x", "..", ".", "", "./x"] {
            let e = file_in(dir, bad).expect_err(bad).to_string();
            assert!(e.contains("not a plain file name"), "{bad}: {e}");
        }
    }

    #[test]
    fn an_output_file_in_a_directory_that_cannot_be_made_is_refused() {
        let e = output_file(Path::new("/proc/x/a.rrd"), "--rrd").expect_err("/proc is not writable");
        assert!(format!("{e:#}").starts_with("--rrd /proc/x/a.rrd: cannot create its directory /proc/x"), "{e:#}");
        let dir = std::env::temp_dir();
        let e = output_file(&dir, "--rrd").expect_err("a directory");
        assert!(e.to_string().contains("expected a file name, not a directory"), "{e}");
    }
}
