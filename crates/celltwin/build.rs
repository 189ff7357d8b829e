//! Records the git commit the binary is built from, as `CELLTWIN_GIT_COMMIT` (`unknown`
//! outside a git checkout). A build that has no `.git` (a container image, say) can pass it
//! in the environment variable of the same name. The commit is informative: shards are told
//! apart by the digest of the binary itself (`src/build_id.rs`).

use std::path::PathBuf;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-env-changed=CELLTWIN_GIT_COMMIT");
    let commit = std::env::var("CELLTWIN_GIT_COMMIT").ok().filter(|c| !c.trim().is_empty()).or_else(|| git(&["rev-parse", "HEAD"])).unwrap_or_else(|| "unknown".to_string());
    // Rebuild when HEAD moves: HEAD itself, the branch it points to, packed refs. Only paths
    // that exist are named (cargo reruns on every build for a missing one).
    let mut watched: Vec<String> = vec!["HEAD".into(), "packed-refs".into()];
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watched.push(branch);
    }
    for name in watched {
        if let Some(path) = git(&["rev-parse", "--git-path", &name]).map(PathBuf::from)
            && path.exists()
        {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
    println!("cargo:rustc-env=CELLTWIN_GIT_COMMIT={commit}");
}
