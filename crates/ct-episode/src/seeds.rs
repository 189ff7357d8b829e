//! Seeds for tuning and seeds for judging.
//!
//! A figure reported on a seed that was looked at while a method or a constant was chosen is
//! in-sample. The twin keeps the two apart by range: **development** seeds are below 50 000
//! (the worlds' own seeds among them) or among [`DEVELOPMENT_SEEDS`] (seeds outside that
//! range that were looked at while tuning); **evaluation** seeds are 50 000–999 999 and not in
//! that list. Every batch summary says which its seed is, `celltwin run --evaluation` refuses
//! a development seed, and the regression baselines in `tests/baselines/` use evaluation
//! seeds only. Seeds at or above 1 000 000 are development seeds too (free for anyone's
//! experiments, never for reports).

use serde::{Deserialize, Serialize};

/// Smallest evaluation seed.
pub const EVALUATION_MIN: u64 = 50_000;
/// Largest evaluation seed.
pub const EVALUATION_MAX: u64 = 999_999;

/// Seeds in the evaluation range that were looked at while tuning, so are development seeds
/// (most tuning used the worlds' seeds, small seeds, and seeds such as 20261217): 64103, the
/// Meka batch whose episodes chose the target memory's confirmation and arm-near rules.
pub const DEVELOPMENT_SEEDS: &[u64] = &[64103];

/// What a seed may be used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedRole {
    /// For tuning and debugging; figures on it are in-sample.
    Development,
    /// For reports and regression gates.
    Evaluation,
}

impl SeedRole {
    /// The role's name.
    pub fn name(self) -> &'static str {
        match self {
            SeedRole::Development => "development",
            SeedRole::Evaluation => "evaluation",
        }
    }
}

impl std::fmt::Display for SeedRole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The role of batch seed `seed`.
pub fn seed_role(seed: u64) -> SeedRole {
    if (EVALUATION_MIN..=EVALUATION_MAX).contains(&seed) && !DEVELOPMENT_SEEDS.contains(&seed) { SeedRole::Evaluation } else { SeedRole::Development }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worlds_seeds_are_development_seeds() {
        for world in ["kr16_stereo.toml", "bin_picking.toml", "meka_conveyor.toml"] {
            let path = format!("{}/../../worlds/{world}", env!("CARGO_MANIFEST_DIR"));
            let spec = ct_scene::load_world(&ct_scene::FsSource, std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(seed_role(spec.seed), SeedRole::Development, "{world}");
        }
        assert_eq!(seed_role(20261217), SeedRole::Development);
        assert_eq!(seed_role(61001), SeedRole::Evaluation);
        assert_eq!(seed_role(64103), SeedRole::Development);
    }
}
