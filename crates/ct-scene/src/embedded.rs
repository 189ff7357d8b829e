//! The repository's worlds and robots, compiled into the binary so that `celltwin` runs its
//! default cell from any directory. Paths are the repository-relative ones
//! (`worlds/kr16_stereo.toml`, `robots/kr16/kr16.urdf`), so world files resolve their robots
//! exactly as they do on disk.

use crate::source::MemorySource;

/// Repository-relative path and contents of every embedded file.
pub const FILES: &[(&str, &str)] = &[
    ("worlds/kr16_stereo.toml", include_str!("../../../worlds/kr16_stereo.toml")),
    ("worlds/bin_picking.toml", include_str!("../../../worlds/bin_picking.toml")),
    ("worlds/meka_conveyor.toml", include_str!("../../../worlds/meka_conveyor.toml")),
    ("robots/kr16/kr16.urdf", include_str!("../../../robots/kr16/kr16.urdf")),
    ("robots/kr16/kr16_suction.urdf", include_str!("../../../robots/kr16/kr16_suction.urdf")),
    ("robots/kr16/package.xml", include_str!("../../../robots/kr16/package.xml")),
    ("robots/meka/meka.urdf", include_str!("../../../robots/meka/meka.urdf")),
    ("robots/meka/package.xml", include_str!("../../../robots/meka/package.xml")),
];

/// The world `celltwin` runs when none is given.
pub const DEFAULT_WORLD: &str = "worlds/kr16_stereo.toml";

/// The embedded files as a [`crate::Source`].
pub fn source() -> MemorySource {
    let mut m = MemorySource::new();
    for (path, text) in FILES {
        m.insert(path, text.as_bytes().to_vec());
    }
    m
}

/// Names of the embedded worlds.
pub fn worlds() -> impl Iterator<Item = &'static str> {
    FILES.iter().map(|(p, _)| *p).filter(|p| p.starts_with("worlds/"))
}
