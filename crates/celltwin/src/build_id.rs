//! Which build of celltwin ran a shard: the crate version, the git commit it was built from
//! (informative, `unknown` outside a checkout; see `build.rs`) and the BLAKE3 digest of the
//! running binary's own bytes, which decides: two different binaries are two builds, even
//! from the same commit (another toolchain, another profile, local edits).

use std::io::Read as _;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

/// A build of the `celltwin` binary.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BuildId {
    /// The crate version.
    pub version: String,
    /// The git commit it was built from, or `unknown`.
    pub commit: String,
    /// BLAKE3 of the binary file, hex.
    pub binary_blake3: String,
}

impl BuildId {
    /// The build of the running binary (reads the executable once, about 0.2 s for 250 MB).
    pub fn current() -> Result<Self> {
        let exe = std::env::current_exe().context("cannot find the running binary, to identify the build")?;
        let binary_blake3 = file_blake3(&exe).with_context(|| format!("{}: cannot read the running binary, to identify the build", exe.display()))?;
        Ok(Self { version: env!("CARGO_PKG_VERSION").to_string(), commit: env!("CELLTWIN_GIT_COMMIT").to_string(), binary_blake3 })
    }
}

impl std::fmt::Display for BuildId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let short = |s: &str| s.chars().take(12).collect::<String>();
        write!(f, "celltwin {} (commit {}, binary blake3 {})", self.version, short(&self.commit), short(&self.binary_blake3))
    }
}

/// BLAKE3 of a file's bytes, hex.
pub fn file_blake3(path: &std::path::Path) -> std::io::Result<String> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = blake3::Hasher::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher.finalize().to_hex().to_string())
}
