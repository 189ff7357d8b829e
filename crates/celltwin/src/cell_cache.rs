//! The prepared-cell cache of `celltwin run`: what preparing a cell measured and trained
//! ([`ct_episode::Measured`]: calibrations, classifiers, seconds of work) kept on disk, so
//! that the next run of the same world, pipeline, seed and build assembles its cell in
//! milliseconds. The cell assembled from an entry is the one preparing gives: an entry is
//! written only when its JSON reads back as the same value and the same text.
//!
//! **Where.** `--cache-dir DIR`, else `$XDG_CACHE_HOME/celltwin`, else `~/.cache/celltwin`;
//! `--no-cache` (or `CELLTWIN_NO_CACHE=1`) turns it off. One file per entry,
//! `<cell>-<key>.json`; the [`MAX_ENTRIES`] most recently used are kept.
//!
//! **Key.** BLAKE3 over a format tag, the digest of every file the world was read from (the
//! world file, its URDFs and meshes: [`crate::input::load_world_with_digest`]), the
//! pipeline's settings, the preparation seed and the build (version, commit and the digest
//! of the binary's bytes: [`BuildId`]), so a new binary never reads an old entry. Episode
//! options (`--parts`, `--conditions`, `--faults`, ...) are applied after preparation and
//! are not in it.
//!
//! **Safety.** An entry is written to a temporary file beside it and renamed into place, so
//! an interrupted run or runs side by side (job-array tasks on one node) never leave or read
//! a part of one. An entry holds its key and the BLAKE3 of its body; one that cannot be read,
//! has another key or digest, or does not parse is reported with a warning and rebuilt,
//! never trusted and never fatal, and so is a cache directory that cannot be written.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result};
use ct_episode::{Cell, CellKind, CellOptions, Measured, Pipeline};
use ct_scene::WorldSpec;
use serde::{Deserialize, Serialize};

use crate::build_id::BuildId;

/// What an entry's first line says it is.
pub const FORMAT: &str = "celltwin-prepared-cell/1";
/// Entries kept: after a write, the least recently used beyond these are removed.
pub const MAX_ENTRIES: usize = 32;
/// The environment variable that turns the cache off (any value but empty or `0`).
pub const NO_CACHE_VAR: &str = "CELLTWIN_NO_CACHE";

/// Where the cache is, from `--no-cache`, `--cache-dir` and the environment `env` gives;
/// `Ok(None)` when it is off. `Err` says why there is no default location.
pub fn location(no_cache: bool, cache_dir: Option<&Path>, env: &dyn Fn(&str) -> Option<String>) -> Result<Option<PathBuf>, String> {
    if no_cache {
        return Ok(None);
    }
    if let Some(dir) = cache_dir {
        return Ok(Some(dir.to_path_buf()));
    }
    if env(NO_CACHE_VAR).is_some_and(|v| !v.is_empty() && v != "0") {
        return Ok(None);
    }
    // The XDG base directory rule: a relative $XDG_CACHE_HOME is ignored.
    if let Some(xdg) = env("XDG_CACHE_HOME").filter(|v| Path::new(v).is_absolute()) {
        return Ok(Some(Path::new(&xdg).join("celltwin")));
    }
    match env("HOME").filter(|v| Path::new(v).is_absolute()) {
        Some(home) => Ok(Some(Path::new(&home).join(".cache").join("celltwin"))),
        None => Err("neither $XDG_CACHE_HOME nor $HOME is set to an absolute path".into()),
    }
}

/// An entry's key: the fields it is made of and their BLAKE3.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CacheKey {
    /// BLAKE3 of the fields, hex (64 digits).
    pub blake3: String,
    /// The fields, by name, as hashed.
    pub fields: Vec<(String, String)>,
}

impl CacheKey {
    /// The key of the cell prepared from the world whose files digest to `world_blake3`, with
    /// `pipeline`, from `seed`, by `build`.
    pub fn new(world_blake3: &str, pipeline: &Pipeline, seed: u64, build: &BuildId) -> Self {
        let settings = serde_json::to_string(&pipeline.settings).unwrap_or_default();
        let fields: Vec<(String, String)> = [
            ("format", FORMAT.to_string()),
            ("world_files_blake3", world_blake3.to_string()),
            ("cell", pipeline.cell().name().to_string()),
            ("pipeline_settings", settings),
            ("seed", seed.to_string()),
            ("build_version", build.version.clone()),
            ("build_commit", build.commit.clone()),
            ("build_binary_blake3", build.binary_blake3.clone()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        let mut hasher = blake3::Hasher::new();
        for (k, v) in &fields {
            // Length-prefixed: no two lists of fields hash the same bytes.
            for part in [k.as_bytes(), v.as_bytes()] {
                hasher.update(&(part.len() as u64).to_le_bytes());
                hasher.update(part);
            }
        }
        Self { blake3: hasher.finalize().to_hex().to_string(), fields }
    }

    /// The first 16 hex digits, for messages.
    pub fn short(&self) -> &str {
        &self.blake3[..16]
    }
}

/// An entry's first line.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: String,
    key: CacheKey,
    /// The world's name and the pipeline's, for a person looking at the file.
    world: String,
    pipeline: String,
    /// BLAKE3 of the rest of the file (the [`Measured`] JSON), hex.
    body_blake3: String,
}

/// The file of `key`'s entry for a `kind` cell in `dir`.
pub fn entry_path(dir: &Path, kind: CellKind, key: &CacheKey) -> PathBuf {
    dir.join(format!("{}-{}.json", kind.name(), key.blake3))
}

/// The entry at `path` for `key`: `Ok(None)` when there is none, `Err` (the reason) when
/// there is one that cannot be used.
pub fn read_entry(path: &Path, key: &CacheKey, kind: CellKind) -> Result<Option<Measured>, String> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read it: {e}")),
    };
    let text = std::str::from_utf8(&bytes).map_err(|_| "not UTF-8 text".to_string())?;
    let (first, body) = text.split_once('\n').ok_or("no header line")?;
    let header: Header = serde_json::from_str(first).map_err(|e| format!("a bad header: {e}"))?;
    if header.format != FORMAT {
        return Err(format!("format {:?}, this celltwin reads {FORMAT:?}", header.format));
    }
    if header.key != *key {
        return Err("another key than its name says".into());
    }
    if blake3::hash(body.as_bytes()).to_hex().as_str() != header.body_blake3 {
        return Err("its body is not the one its header was written with (cut off or changed)".into());
    }
    let measured = Measured::from_json(body).map_err(|e| format!("its body does not parse: {e}"))?;
    if measured.cell() != kind {
        return Err(format!("it is of the {} cell, not the {kind} cell", measured.cell()));
    }
    Ok(Some(measured))
}

/// Writes the entry for `key` at `path` (atomically), holding `json`, the text of a
/// [`Measured`] that round-trips; returns the bytes written.
pub fn write_entry(path: &Path, key: &CacheKey, world: &str, pipeline: &str, json: &str) -> Result<usize> {
    let header = Header { format: FORMAT.to_string(), key: key.clone(), world: world.to_string(), pipeline: pipeline.to_string(), body_blake3: blake3::hash(json.as_bytes()).to_hex().to_string() };
    let mut text = serde_json::to_string(&header)?;
    text.push('\n');
    text.push_str(json);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the cache directory", dir.display()))?;
    }
    crate::batch_files::write_atomic(path, text.as_bytes())?;
    Ok(text.len())
}

/// Marks the entry at `path` used now (its modification time), for [`prune`].
fn touch(path: &Path) {
    if let Ok(f) = std::fs::File::options().append(true).open(path) {
        let _ = f.set_modified(std::time::SystemTime::now());
    }
}

/// Removes the least recently used entries of `dir` beyond the `keep` newest (by
/// modification time, then name); returns how many were removed. Only files named as
/// entries are touched; one another process removes first is skipped.
pub fn prune(dir: &Path, keep: usize) -> usize {
    let Ok(listing) = std::fs::read_dir(dir) else { return 0 };
    let mut entries: Vec<(std::time::SystemTime, PathBuf)> = listing
        .filter_map(|e| e.ok())
        .filter(|e| is_entry_name(&e.file_name().to_string_lossy()))
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .collect();
    entries.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    entries.iter().skip(keep).filter(|(_, p)| std::fs::remove_file(p).is_ok()).count()
}

/// Whether `name` is an entry's file name: `<cell>-<64 hex digits>.json`.
fn is_entry_name(name: &str) -> bool {
    let Some(stem) = name.strip_suffix(".json") else { return false };
    let Some((cell, hex)) = stem.rsplit_once('-') else { return false };
    [CellKind::Kr16Stereo, CellKind::BinPicking, CellKind::MekaConveyor].iter().any(|k| k.name() == cell) && hex.len() == 64 && hex.bytes().all(|b| b.is_ascii_hexdigit())
}

/// What [`prepare`] is given.
pub struct Request<'a> {
    /// The cache directory.
    pub dir: &'a Path,
    /// The entry's key.
    pub key: &'a CacheKey,
    /// The world.
    pub world: Arc<WorldSpec>,
    /// The preparation seed.
    pub seed: u64,
    /// The batch's episode options.
    pub options: &'a CellOptions,
    /// The pipeline.
    pub pipeline: &'a Pipeline,
}

/// The prepared cell of `request`: assembled from its cache entry when there is a good one,
/// else prepared and its entry written. Says on stderr which it did.
pub fn prepare(request: Request<'_>) -> Result<Box<dyn Cell>, ct_episode::EpisodeError> {
    let Request { dir, key, world, seed, options, pipeline } = request;
    let kind = ct_episode::cell_kind(&world)?;
    let path = entry_path(dir, kind, key);
    match read_entry(&path, key, kind) {
        Ok(Some(measured)) => match ct_episode::assemble(world.clone(), options, Some(pipeline), measured) {
            Ok(cell) => {
                touch(&path);
                eprintln!("celltwin: prepared cell from cache {} (key {})", path.display(), key.short());
                return Ok(cell);
            }
            Err(e) => eprintln!("celltwin: warning: cache entry {}: cannot assemble the cell from it ({e}); preparing the cell anew", path.display()),
        },
        Ok(None) => {}
        Err(reason) => eprintln!("celltwin: warning: cache entry {}: {reason}; ignored, preparing the cell anew", path.display()),
    }
    ct_episode::check_options(&world, options)?;
    let measured = ct_episode::measure(&world, seed, Some(pipeline))?;
    match measured.round_trips() {
        Ok(json) => match write_entry(&path, key, &world.name, &pipeline.name, &json) {
            Ok(bytes) => {
                eprintln!("celltwin: prepared cell written to cache {} (key {}, {} kB)", path.display(), key.short(), bytes.div_ceil(1000));
                prune(dir, MAX_ENTRIES);
            }
            Err(e) => eprintln!("celltwin: warning: cannot write the cache entry {} ({e:#}); the next run prepares the cell again", path.display()),
        },
        Err(e) => eprintln!("celltwin: warning: the prepared cell is not cached: its JSON {e}"),
    }
    ct_episode::assemble(world, options, Some(pipeline), measured)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| vars.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
    }

    #[test]
    fn the_location_follows_the_options_then_xdg_then_home() {
        let home = [("HOME", "/home/u")];
        assert_eq!(location(false, None, &env(&home)), Ok(Some(PathBuf::from("/home/u/.cache/celltwin"))));
        let xdg = [("HOME", "/home/u"), ("XDG_CACHE_HOME", "/var/c")];
        assert_eq!(location(false, None, &env(&xdg)), Ok(Some(PathBuf::from("/var/c/celltwin"))));
        let relative = [("HOME", "/home/u"), ("XDG_CACHE_HOME", "c")];
        assert_eq!(location(false, None, &env(&relative)), Ok(Some(PathBuf::from("/home/u/.cache/celltwin"))));
        assert_eq!(location(false, Some(Path::new("d")), &env(&xdg)), Ok(Some(PathBuf::from("d"))));
        assert_eq!(location(true, Some(Path::new("d")), &env(&xdg)), Ok(None));
        assert_eq!(location(false, None, &env(&[("HOME", "/home/u"), (NO_CACHE_VAR, "1")])), Ok(None));
        assert_eq!(location(false, None, &env(&[("HOME", "/home/u"), (NO_CACHE_VAR, "0")])), Ok(Some(PathBuf::from("/home/u/.cache/celltwin"))));
        assert!(location(false, None, &env(&[])).is_err());
    }

    fn build(binary: &str) -> BuildId {
        BuildId { version: "1".into(), commit: "c".into(), binary_blake3: binary.into() }
    }

    #[test]
    fn the_key_changes_with_each_of_its_fields() {
        let p = ct_episode::default_pipeline(CellKind::Kr16Stereo);
        let base = CacheKey::new("w", &p, 1, &build("b"));
        assert_eq!(base, CacheKey::new("w", &p, 1, &build("b")));
        let mut other = p.clone();
        let ct_episode::pipeline::PipelineSettings::Kr16Stereo(k) = &mut other.settings else { panic!("a KR16 pipeline") };
        k.recognition.voters += 1;
        let renamed = Pipeline { name: "another name".into(), ..p.clone() };
        for (what, k) in [
            ("world", CacheKey::new("w2", &p, 1, &build("b"))),
            ("seed", CacheKey::new("w", &p, 2, &build("b"))),
            ("build", CacheKey::new("w", &p, 1, &build("b2"))),
            ("pipeline settings", CacheKey::new("w", &other, 1, &build("b"))),
            ("cell", CacheKey::new("w", &ct_episode::default_pipeline(CellKind::MekaConveyor), 1, &build("b"))),
        ] {
            assert_ne!(k.blake3, base.blake3, "{what}");
        }
        // The name is written in records, not used by preparation.
        assert_eq!(CacheKey::new("w", &renamed, 1, &build("b")).blake3, base.blake3);
        assert_eq!(base.blake3.len(), 64);
    }

    #[test]
    fn a_change_to_the_world_file_or_a_urdf_it_names_changes_the_key() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let dir = std::env::temp_dir().join(format!("celltwin-cache-world-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for (from, to) in [("worlds/kr16_stereo.toml", "worlds/kr16_stereo.toml"), ("robots/kr16/kr16.urdf", "robots/kr16/kr16.urdf"), ("robots/kr16/package.xml", "robots/kr16/package.xml")] {
            std::fs::create_dir_all(dir.join(to).parent().expect("a parent")).expect("dirs");
            std::fs::copy(root.join(from), dir.join(to)).expect("copies");
        }
        let world = dir.join("worlds/kr16_stereo.toml");
        let p = ct_episode::default_pipeline(CellKind::Kr16Stereo);
        let key = || {
            let (spec, _, digest) = crate::input::load_world_with_digest(Some(&world)).expect("loads");
            (CacheKey::new(&digest, &p, spec.seed, &build("b")), digest)
        };
        let (original, digest) = key();
        // The copy is the repository's world, byte for byte: the same key.
        let (_, _, repo_digest) = crate::input::load_world_with_digest(Some(&root.join("worlds/kr16_stereo.toml"))).expect("loads");
        assert_eq!(digest, repo_digest);
        let text = std::fs::read_to_string(&world).expect("reads");
        std::fs::write(&world, format!("{text}\n# a comment is a change to the file\n")).expect("writes");
        let (commented, _) = key();
        assert_ne!(commented, original, "the world file changed");
        let urdf = dir.join("robots/kr16/kr16.urdf");
        let text = std::fs::read_to_string(&urdf).expect("reads");
        std::fs::write(&urdf, format!("{text}\n<!-- changed -->\n")).expect("writes");
        let (urdf_changed, _) = key();
        assert_ne!(urdf_changed, commented, "the URDF changed");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn entries_that_cannot_be_used_are_refused_with_a_reason() {
        let dir = std::env::temp_dir().join(format!("celltwin-cache-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let p = ct_episode::default_pipeline(CellKind::Kr16Stereo);
        let key = CacheKey::new("w", &p, 1, &build("b"));
        let path = entry_path(&dir, CellKind::Kr16Stereo, &key);
        assert_eq!(read_entry(&path, &key, CellKind::Kr16Stereo), Ok(None), "no entry");
        // A real body is heavy to make here; a body that is not a Measured must be refused
        // after the header and digest checks pass.
        write_entry(&path, &key, "w", "default", "{\"kr16_stereo\":{}}").expect("writes");
        let e = read_entry(&path, &key, CellKind::Kr16Stereo).expect_err("not a Measured");
        assert!(e.starts_with("its body does not parse"), "{e}");
        let other = CacheKey::new("w", &p, 2, &build("b"));
        assert_eq!(read_entry(&path, &other, CellKind::Kr16Stereo).expect_err("another key"), "another key than its name says");
        let text = std::fs::read_to_string(&path).expect("reads");
        std::fs::write(&path, &text[..text.len() - 3]).expect("cuts");
        assert!(read_entry(&path, &key, CellKind::Kr16Stereo).expect_err("cut").contains("cut off or changed"));
        std::fs::write(&path, b"\xff\xfe").expect("writes");
        assert_eq!(read_entry(&path, &key, CellKind::Kr16Stereo).expect_err("binary"), "not UTF-8 text");
        std::fs::write(&path, "").expect("writes");
        assert_eq!(read_entry(&path, &key, CellKind::Kr16Stereo).expect_err("empty"), "no header line");
        let names: Vec<String> = std::fs::read_dir(&dir).expect("lists").filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names.len(), 1, "no temporary left: {names:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn pruning_keeps_the_most_recently_used_entries_and_nothing_else_is_touched() {
        let dir = std::env::temp_dir().join(format!("celltwin-cache-prune-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let t0 = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_000_000);
        let mut names = Vec::new();
        for i in 0..4u64 {
            let name = format!("meka_conveyor-{:064x}.json", i);
            let f = std::fs::File::create(dir.join(&name)).expect("creates");
            f.set_modified(t0 + std::time::Duration::from_secs(i)).expect("sets the time");
            names.push(name);
        }
        std::fs::write(dir.join("notes.json"), "x").expect("writes");
        assert_eq!(prune(&dir, 2), 2);
        let mut left: Vec<String> = std::fs::read_dir(&dir).expect("lists").filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        left.sort();
        assert_eq!(left, [names[2].clone(), names[3].clone(), "notes.json".to_string()]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
