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
