//! Where scene files come from: the file system, or the copies embedded in the binary.
//!
//! Paths are handled lexically (`a/b/../c` is `a/c`) so that the same world file resolves
//! the same way from disk and from the embedded copy, and so that a reference can be
//! checked to stay inside its package before anything is read.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use crate::bounds::MAX_FILE_BYTES;

/// Reads scene files by path.
pub trait Source: Sync {
    /// The bytes of `path`, or a message saying why not (missing, unreadable).
    fn read(&self, path: &Path) -> Result<Vec<u8>, String>;

    /// Whether `path` exists.
    fn exists(&self, path: &Path) -> bool;

    /// `path` with symbolic links resolved, where the source has them; used to make sure a
    /// mesh reference does not leave its package through a link. Lexical sources return
    /// the normalised path.
    fn resolved(&self, path: &Path) -> PathBuf {
        normalize(path)
    }
}

/// The local file system.
#[derive(Clone, Copy, Debug, Default)]
pub struct FsSource;

impl Source for FsSource {
    /// The file's bytes; a file larger than [`MAX_FILE_BYTES`] is refused unread.
    fn read(&self, path: &Path) -> Result<Vec<u8>, String> {
        read_at_most(path, MAX_FILE_BYTES)
    }

    fn exists(&self, path: &Path) -> bool {
        path.exists()
    }

    /// Every symbolic link resolved: the longest leading part of `path` that exists is
    /// canonicalised and the rest (files not there yet) appended lexically, so a package root
    /// and a file in it resolve the same way whether or not the file exists.
    fn resolved(&self, path: &Path) -> PathBuf {
        let path = normalize(path);
        let mut existing = path.as_path();
        let mut rest: Vec<&std::ffi::OsStr> = Vec::new();
        loop {
            let here = if existing.as_os_str().is_empty() { Path::new(".") } else { existing };
            if let Ok(real) = std::fs::canonicalize(here) {
                return normalize(&rest.iter().rev().fold(real, |p, c| p.join(c)));
            }
            match (existing.parent(), existing.file_name()) {
                (Some(parent), Some(name)) => {
                    rest.push(name);
                    existing = parent;
                }
                _ => return path,
            }
        }
    }
}

/// The bytes of `path`, refused when there are more than `max` (at most one byte past it is
/// read, so a file that grows, or a device, is caught too).
fn read_at_most(path: &Path, max: u64) -> Result<Vec<u8>, String> {
    let failed = |e: std::io::Error| match e.kind() {
        std::io::ErrorKind::NotFound => "file not found".to_string(),
        _ => format!("cannot read: {e}"),
    };
    let file = std::fs::File::open(path).map_err(failed)?;
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut std::io::Read::take(file, max + 1), &mut bytes).map_err(failed)?;
    if bytes.len() as u64 > max {
        return Err(format!("larger than the {} a scene file may be", if max >= 1 << 20 { format!("{} MiB", max >> 20) } else { format!("{max} bytes") }));
    }
    Ok(bytes)
}

/// Files held in memory, keyed by normalised relative path (`worlds/kr16_stereo.toml`).
#[derive(Clone, Debug, Default)]
pub struct MemorySource {
    files: BTreeMap<PathBuf, Vec<u8>>,
}

impl MemorySource {
    /// An empty source.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file.
    pub fn insert(&mut self, path: impl AsRef<Path>, bytes: impl Into<Vec<u8>>) {
        self.files.insert(normalize(path.as_ref()), bytes.into());
    }

    /// The paths it holds, sorted.
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.files.keys().map(PathBuf::as_path)
    }
}

impl Source for MemorySource {
    fn read(&self, path: &Path) -> Result<Vec<u8>, String> {
        self.files.get(&normalize(path)).cloned().ok_or_else(|| "file not found (not among the embedded files)".to_string())
    }

    fn exists(&self, path: &Path) -> bool {
        self.files.contains_key(&normalize(path))
    }
}

/// Lexical normalisation: removes `.` and resolves `..` against preceding components.
/// A leading `..` that cannot be resolved is kept.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir) | Some(Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    out.iter().collect()
}

/// `base/relative`, normalised, if it stays inside `root` (both normalised); `None` when it
/// escapes.
pub fn join_inside(root: &Path, base: &Path, relative: &Path) -> Option<PathBuf> {
    let root = normalize(root);
    let joined = if relative.is_absolute() { normalize(relative) } else { normalize(&base.join(relative)) };
    inside(&root, &joined).then_some(joined)
}

/// Whether normalised `path` lies inside normalised `root`.
pub fn inside(root: &Path, path: &Path) -> bool {
    if root.as_os_str().is_empty() || root == Path::new(".") {
        // A relative root of "." holds every relative path that does not climb out.
        return !path.is_absolute() && !matches!(path.components().next(), Some(Component::ParentDir));
    }
    path.starts_with(root) && path != root
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_past_the_size_limit_are_refused() {
        let path = std::env::temp_dir().join(format!("ct-scene-source-limit-{}", std::process::id()));
        std::fs::write(&path, [7u8; 10]).expect("write");
        assert_eq!(read_at_most(&path, 10).expect("at the limit").len(), 10);
        assert_eq!(read_at_most(&path, 9).expect_err("over"), "larger than the 9 bytes a scene file may be");
        let _ = std::fs::remove_file(&path);
        assert_eq!(FsSource.read(&path).expect_err("gone"), "file not found");
    }

    #[test]
    fn normalises_lexically() {
        assert_eq!(normalize(Path::new("worlds/../robots/./kr16/kr16.urdf")), PathBuf::from("robots/kr16/kr16.urdf"));
        assert_eq!(normalize(Path::new("../a/b/../c")), PathBuf::from("../a/c"));
        assert_eq!(normalize(Path::new("/x/../../y")), PathBuf::from("/y"));
    }

    #[test]
    fn joins_stay_inside_their_root() {
        let root = Path::new("robots/kr16");
        assert_eq!(join_inside(root, root, Path::new("meshes/a.stl")), Some(PathBuf::from("robots/kr16/meshes/a.stl")));
        assert_eq!(join_inside(root, Path::new("robots/kr16/urdf"), Path::new("../meshes/a.stl")), Some(PathBuf::from("robots/kr16/meshes/a.stl")));
        assert_eq!(join_inside(root, root, Path::new("../meka/x.stl")), None);
        assert_eq!(join_inside(root, root, Path::new("/etc/passwd")), None);
        assert_eq!(join_inside(Path::new("."), Path::new("."), Path::new("../x")), None);
    }

    #[test]
    fn memory_source_reads_by_normalised_path() {
        let mut m = MemorySource::new();
        m.insert("worlds/a.toml", b"x".to_vec());
        assert_eq!(m.read(Path::new("robots/../worlds/a.toml")), Ok(b"x".to_vec()));
        assert!(m.read(Path::new("worlds/b.toml")).is_err());
    }
}
