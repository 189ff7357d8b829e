//! What the fuzz targets share: one input holding several files, a scratch folder to write
//! them into (so the commands read them by path, exactly as a user's files), a scene source
//! that lays fuzzed files over the repository's embedded worlds and robots, and the call of
//! the `celltwin` command line.
//!
//! # One input, several files
//! A target that reads several files (a URDF and its mesh, a stereo pair and its calibration)
//! takes them from one input, separated by [`SEPARATOR`] (`fuzz/make_corpus.sh` packs the
//! seeds so). Missing files are empty.

use std::collections::BTreeMap;
use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ct_scene::{MemorySource, Source};

/// Separates the files of one input.
pub const SEPARATOR: &[u8] = b"\n--celltwin-fuzz-next-file--\n";

/// The first `n` files of `data` (split at [`SEPARATOR`]; the last one keeps any further
/// separators), empty ones for those missing.
pub fn files(data: &[u8], n: usize) -> Vec<&[u8]> {
    let mut out = Vec::with_capacity(n);
    let mut rest = data;
    while out.len() + 1 < n {
        match find(rest, SEPARATOR) {
            Some(at) => {
                out.push(&rest[..at]);
                rest = &rest[at + SEPARATOR.len()..];
            }
            None => break,
        }
    }
    out.push(rest);
    while out.len() < n {
        out.push(&[]);
    }
    out
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// A folder of this process for the files of one input, emptied before each.
pub struct Scratch {
    dir: PathBuf,
}

impl Scratch {
    /// The process's scratch folder for `target` (under the system's temporary folder).
    pub fn new(target: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("celltwin-fuzz-{target}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch folder");
        Self { dir }
    }

    /// Empties the folder.
    pub fn reset(&self) {
        let _ = std::fs::remove_dir_all(&self.dir);
        std::fs::create_dir_all(&self.dir).expect("scratch folder");
    }

    /// Writes `bytes` to `name` (folders created) and returns its path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).expect("scratch subfolder");
        }
        std::fs::write(&path, bytes).expect("scratch file");
        path
    }

    /// The path of `name` in the folder (not written).
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}

/// Runs the `celltwin` command line `args` (without the program name). Bad input must come
/// back as an error (the binary's exit status 2); a panic is what the fuzzer looks for.
pub fn celltwin(args: &[&OsStr]) {
    let argv: Vec<OsString> = std::iter::once(OsString::from("celltwin")).chain(args.iter().map(|a| a.to_os_string())).collect();
    let _ = celltwin::run_args(argv);
}

/// `path` as an argument.
pub fn arg(path: &Path) -> &OsStr {
    path.as_os_str()
}

/// The repository's worlds and robots as embedded in the binary, built once.
pub fn embedded() -> &'static MemorySource {
    static EMBEDDED: OnceLock<MemorySource> = OnceLock::new();
    EMBEDDED.get_or_init(ct_scene::embedded::source)
}

/// A scene source: some files given in memory, the rest from the embedded repository.
pub struct Overlay<'a> {
    files: BTreeMap<PathBuf, &'a [u8]>,
}

impl<'a> Overlay<'a> {
    /// The embedded repository with `files` (repository-relative paths) laid over it.
    pub fn new(files: &[(&str, &'a [u8])]) -> Self {
        Self { files: files.iter().map(|(p, b)| (ct_scene::source::normalize(Path::new(p)), *b)).collect() }
    }
}

impl Source for Overlay<'_> {
    fn read(&self, path: &Path) -> Result<Vec<u8>, String> {
        match self.files.get(&ct_scene::source::normalize(path)) {
            Some(b) => Ok(b.to_vec()),
            None => embedded().read(path),
        }
    }

    fn exists(&self, path: &Path) -> bool {
        self.files.contains_key(&ct_scene::source::normalize(path)) || embedded().exists(path)
    }
}
