//! No hash-ordered collection feeds a result: a `HashMap` or `HashSet` iterates in an order
//! that changes from run to run (std's hasher is randomly seeded), so anything built by
//! iterating one — a mesh, a list, a file — is not a function of the seed. Every source file
//! of the workspace is scanned; the hash-ordered types may appear only at the sites listed in
//! [`ALLOWED`], each a lookup table whose entries are never iterated (checked here too).
//! Anywhere else use `BTreeMap`/`BTreeSet`, or sort before use.

use std::path::{Path, PathBuf};

use celltwin_scenarios::repo_root;

/// Words that name a hash-ordered collection or hasher.
const HASHED: [&str; 5] = ["HashMap", "HashSet", "RandomState", "DefaultHasher", "hash_map::"];

/// `(file, field or variable, why it is a hash map)`: lookups only, never iterated.
const ALLOWED: [(&str, &str, &str); 2] = [
    ("crates/ct-physics/src/world.rs", "record_of_body", "Rapier body handle → our body record, looked up per contact and per suction ray; Rapier's handles are not Ord"),
    ("crates/ct-physics/src/conveyor.rs", "belts", "belt collider → surface velocity, looked up in the contact hook; Rapier's handles are not Ord"),
];

/// Ways a collection is iterated, with `{}` for its name.
const ITERATIONS: [&str; 10] = ["{}.iter(", "{}.iter_mut(", "{}.keys(", "{}.values(", "{}.values_mut(", "{}.into_iter(", "{}.drain(", "{}.retain(", "in &{}", "in {}"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                rust_files(&p, out);
            }
        } else if name.ends_with(".rs") {
            out.push(p);
        }
    }
}

/// `(line number, line)` of code that names a hash-ordered type (comments skipped).
fn hashed_lines(text: &str) -> Vec<(usize, String)> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let code = l.split("//").next().unwrap_or_default();
            HASHED.iter().any(|w| code.contains(w))
        })
        .map(|(n, l)| (n + 1, l.trim().to_string()))
        .collect()
}

/// Lines of `text` that iterate `name`.
fn iterations_of(text: &str, name: &str) -> Vec<(usize, String)> {
    let patterns: Vec<String> = ITERATIONS.iter().map(|p| p.replace("{}", name)).collect();
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let code = l.split("//").next().unwrap_or_default();
            patterns.iter().any(|p| code.match_indices(p.as_str()).any(|(at, _)| !code[at + p.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_')))
        })
        .map(|(n, l)| (n + 1, l.trim().to_string()))
        .collect()
}

#[test]
fn the_detector_finds_hash_maps_and_their_iteration() {
    assert_eq!(hashed_lines("use std::collections::HashMap;\n// a HashMap in a comment\nlet s: HashSet<u8> = x;").len(), 2);
    assert!(hashed_lines("let m: BTreeMap<u8, u8> = BTreeMap::new();").is_empty());
    assert_eq!(iterations_of("for (k, v) in &belts {\nself.belts.get(&c)\nlet v: Vec<_> = self.belts.values().collect();\nbelts_x.iter()", "belts").len(), 2);
}

#[test]
fn no_hash_ordered_collection_outside_the_documented_lookups() {
    let root = repo_root();
    let mut files = Vec::new();
    for dir in ["crates", "tests", "fuzz"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 100, "only {} Rust files found under {}", files.len(), root.display());
    let this = Path::new(file!()).file_name().expect("this file");
    let mut offences = Vec::new();
    for path in &files {
        if path.file_name() == Some(this) {
            continue;
        }
        let rel = path.strip_prefix(&root).unwrap_or(path).to_string_lossy().replace('\\', "/");
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let allowed: Vec<&str> = ALLOWED.iter().filter(|(f, _, _)| *f == rel).map(|(_, name, _)| *name).collect();
        for (n, line) in hashed_lines(&text) {
            // In an allowed file: the `use` that brings the type in, and the lines that declare
            // or build the named field or variable.
            let ok = !allowed.is_empty() && (line.starts_with("use ") || allowed.iter().any(|name| line.contains(name)));
            if !ok {
                offences.push(format!("{rel}:{n}: {line}"));
            }
        }
        for name in &allowed {
            offences.extend(iterations_of(&text, name).into_iter().map(|(n, l)| format!("{rel}:{n}: iterates the hash map {name}: {l}")));
        }
    }
    for (file, name, _) in ALLOWED {
        let text = std::fs::read_to_string(root.join(file)).unwrap_or_else(|e| panic!("{file}: {e} (an ALLOWED entry names a file that is gone: remove the entry)"));
        assert!(text.contains(name), "{file}: no {name} any more: remove its ALLOWED entry");
    }
    assert!(
        offences.is_empty(),
        "hash-ordered collections outside the documented lookups (their order changes from run to run; use BTreeMap/BTreeSet or sort, or, for a lookup never iterated, add it to ALLOWED in {} with the reason):\n  {}",
        file!(),
        offences.join("\n  ")
    );
}
