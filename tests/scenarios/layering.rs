//! The crate graph enforces the architecture: a crate that gains a forbidden dependency
//! fails here with the path that brought it in.
//!
//! See ARCHITECTURE.md ("Architecture invariants").

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// `(crate, crates it must never reach, directly or transitively)`.
const FORBIDDEN: &[(&str, &[&str])] = &[
    // Perception sees images and calibration only: nothing that holds the world's state.
    ("ct-vision", &["ct-scene", "ct-physics", "ct-render", "rapier3d", "parry3d", "rapier3d-urdf", "rerun"]),
    ("ct-vision-bin", &["ct-scene", "ct-physics", "ct-render", "ct-episode", "rapier3d", "parry3d", "rapier3d-urdf", "rerun"]),
    ("ct-vision-tof", &["ct-scene", "ct-physics", "ct-render", "ct-episode", "rapier3d", "parry3d", "rapier3d-urdf", "rerun"]),
    // The renderer draws whatever snapshot it is handed; it never steps physics.
    ("ct-render", &["ct-physics", "rapier3d", "parry3d", "rapier3d-urdf", "rerun"]),
    // The vocabulary depends on nothing of ours.
    ("ct-types", &["ct-scene", "ct-physics", "ct-render", "ct-vision", "rapier3d", "rerun", "urdf-rs"]),
    // Scene description is plain data: no physics engine.
    ("ct-scene", &["ct-physics", "ct-render", "ct-vision", "rapier3d", "rerun"]),
    // Physics knows nothing of rendering, vision or recording.
    ("ct-physics", &["ct-render", "ct-vision", "rerun"]),
    // Control plans from models and measurements, never from the simulator's bodies.
    ("ct-control", &["ct-physics", "ct-render", "ct-vision", "rapier3d", "parry3d", "rerun"]),
    // Validation reads records; it neither records nor draws with system libraries.
    ("ct-validate", &["ct-recorder", "rerun", "font-kit", "freetype-sys", "yeslogic-fontconfig-sys"]),
];

/// Normal (non-dev) dependency edges of every package in the workspace's resolve graph.
fn dependency_graph() -> BTreeMap<String, BTreeSet<String>> {
    // Only the host's dependencies: the packages of other targets (wasm) are never fetched.
    let rustc = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into())).arg("-vV").output().expect("rustc -vV runs");
    let host = String::from_utf8_lossy(&rustc.stdout).lines().find_map(|l| l.strip_prefix("host: ").map(str::to_string)).expect("rustc names its host");
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--offline", "--filter-platform", &host, "--manifest-path"])
        .arg(celltwin_scenarios::repo_root().join("Cargo.toml"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata failed: {}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON");
    let name_of: BTreeMap<String, String> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| (p["id"].as_str().unwrap_or_default().to_string(), p["name"].as_str().unwrap_or_default().to_string()))
        .collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for node in meta["resolve"]["nodes"].as_array().expect("resolve nodes") {
        let from = name_of[node["id"].as_str().unwrap_or_default()].clone();
        let entry = graph.entry(from).or_default();
        for dep in node["deps"].as_array().into_iter().flatten() {
            let normal = dep["dep_kinds"].as_array().into_iter().flatten().any(|k| k["kind"].is_null());
            if normal {
                entry.insert(name_of[dep["pkg"].as_str().unwrap_or_default()].clone());
            }
        }
    }
    graph
}

/// The dependency path from `from` to `to`, if any (breadth first, so the shortest).
fn path(graph: &BTreeMap<String, BTreeSet<String>>, from: &str, to: &str) -> Option<Vec<String>> {
    let mut prev: BTreeMap<String, String> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::from([from.to_string()]);
    let mut seen = BTreeSet::from([from.to_string()]);
    while let Some(n) = queue.pop_front() {
        if n == to {
            let mut p = vec![n.clone()];
            let mut cur = n;
            while let Some(q) = prev.get(&cur) {
                p.push(q.clone());
                cur = q.clone();
            }
            p.reverse();
            return Some(p);
        }
        for d in graph.get(&n).into_iter().flatten() {
            if seen.insert(d.clone()) {
                prev.insert(d.clone(), n.clone());
                queue.push_back(d.clone());
            }
        }
    }
    None
}

#[test]
fn no_crate_reaches_what_the_architecture_forbids() {
    let graph = dependency_graph();
    let mut violations = Vec::new();
    for (krate, forbidden) in FORBIDDEN {
        assert!(graph.contains_key(*krate), "{krate} is missing from the workspace");
        for f in *forbidden {
            if let Some(p) = path(&graph, krate, f) {
                violations.push(format!("{} ({krate} may not depend on {f})", p.join(" -> ")));
            }
        }
    }
    assert!(violations.is_empty(), "forbidden dependencies:\n{}", violations.join("\n"));
}

#[test]
fn the_checker_sees_real_edges() {
    // Guards the test above against a graph that is silently empty.
    let graph = dependency_graph();
    assert!(path(&graph, "ct-physics", "rapier3d").is_some());
    assert!(path(&graph, "ct-scene", "ct-types").is_some());
}
