//! One build serves both README commands: every dependency `cargo run --release` compiles
//! (the default member, normal and build dependencies) is compiled with the same features by
//! `cargo test --release --workspace` (every member, dev-dependencies too), so the second
//! command reuses it and compiles only our test targets and the test-only crates.
//!
//! A dev-dependency or a member that turns on another feature of a shared crate (say
//! `serde_json/arbitrary_precision` in one crate's `[dev-dependencies]`) makes cargo build that
//! crate and everything above it twice; this fails naming the crate and both feature sets.
//! Cargo's feature resolution is read from `cargo tree`, which resolves as the build does
//! (dev-dependencies only when dev edges are asked for).

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// `package version` → the feature sets it is built with, from `cargo tree -f '{p} {f}'`
/// lines (`serde_json v1.0.157 default,std`; a trailing `(*)` marks a repeat).
fn feature_sets(tree: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut sets: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in tree.lines() {
        let line = line.trim_end().trim_end_matches("(*)").trim_end();
        let mut words = line.split(' ');
        let (Some(name), Some(version)) = (words.next(), words.next()) else { continue };
        if name.is_empty() {
            continue;
        }
        // `{p}` of a path package is `name version (path)`: the features come last.
        let features = words.filter(|w| !w.starts_with('(')).collect::<Vec<_>>().join(" ");
        sets.entry(format!("{name} {version}")).or_default().insert(features);
    }
    sets
}

/// The packages whose `run` build has a feature set the `test` build does not have (so the
/// test build compiles them again), each with both builds' feature sets.
fn split_packages(run: &str, test: &str) -> Vec<String> {
    let (run, test) = (feature_sets(run), feature_sets(test));
    let mut split = Vec::new();
    for (package, sets) in &run {
        let in_test = test.get(package).cloned().unwrap_or_default();
        for features in sets.difference(&in_test) {
            split.push(format!("{package}: `cargo run` builds it with [{features}], `cargo test --workspace` only with {:?}", in_test));
        }
    }
    split
}

fn cargo_tree(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO"))
        .current_dir(celltwin_scenarios::repo_root())
        .args(["tree", "--offline", "--prefix", "none", "-f", "{p} {f}"])
        .args(args)
        .output()
        .expect("cargo tree runs");
    assert!(out.status.success(), "cargo tree {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("cargo tree prints UTF-8")
}

#[test]
fn cargo_test_reuses_every_dependency_cargo_run_built() {
    // As `cargo run --release` resolves: the default member, no dev-dependencies.
    let run = cargo_tree(&["-e", "normal,build"]);
    // As `cargo test --release --workspace` resolves.
    let test = cargo_tree(&["--workspace", "-e", "normal,build,dev"]);
    assert!(feature_sets(&run).len() > 100, "cargo tree listed too few packages:\n{run}");
    let split = split_packages(&run, &test);
    assert!(split.is_empty(), "features differ between the README's two commands, so the second recompiles these and all that depends on them:\n{}", split.join("\n"));
}

#[test]
fn a_feature_only_the_tests_turn_on_is_a_split() {
    let run = "celltwin v0.0.0 (/w/crates/celltwin) \nserde_json v1.0.157 default,std\nserde v1.0.228 default,derive\nserde v1.0.228 default,derive (*)\n";
    let same = "serde_json v1.0.157 default,std\nserde v1.0.228 default,derive\ncelltwin v0.0.0 (/w/crates/celltwin) \ncriterion v0.8.2 cargo_bench_support\n";
    assert_eq!(split_packages(run, same), Vec::<String>::new());
    let more = "serde_json v1.0.157 arbitrary_precision,default,std\nserde v1.0.228 default,derive\ncelltwin v0.0.0 (/w/crates/celltwin) \n";
    let split = split_packages(run, more);
    assert_eq!(split.len(), 1, "{split:?}");
    assert!(split[0].starts_with("serde_json v1.0.157: `cargo run` builds it with [default,std]"), "{split:?}");
    // A package built twice by the run (host and target) must be built both ways by the tests.
    let twice = "serde_json v1.0.157 default,std\nserde_json v1.0.157 default,std,unbounded_depth\n";
    assert_eq!(split_packages(twice, "serde_json v1.0.157 default,std\n").len(), 1);
}
