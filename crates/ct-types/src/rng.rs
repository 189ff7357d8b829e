//! Seeded random streams.
//!
//! Every random draw in celltwin comes from a [`SimRng`] made by [`stream_rng`] from the
//! run's seed and a stream name ("heap", "stereo/left", "episode/3"...). Streams with
//! different names are independent, so adding draws to one stage never shifts another's
//! numbers, and a run is a function of its world file and seed alone.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::digest::Fnv64;

/// The one random-number generator type of the simulation.
pub type SimRng = ChaCha8Rng;

/// The stream `name` of the run seeded with `seed`.
pub fn stream_rng(seed: u64, name: &str) -> SimRng {
    let mut rng = SimRng::seed_from_u64(seed);
    rng.set_stream(Fnv64::of(name.as_bytes()));
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn draws(seed: u64, name: &str) -> Vec<u32> {
        let mut rng = stream_rng(seed, name);
        (0..4).map(|_| rng.random()).collect()
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        assert_eq!(draws(7, "heap"), draws(7, "heap"));
        assert_ne!(draws(7, "heap"), draws(7, "noise"));
        assert_ne!(draws(7, "heap"), draws(8, "heap"));
    }
}
