//! Running many episodes: in parallel on a rayon pool of a chosen size, with results that do
//! not depend on the number of threads (episode `k` is a function of the batch seed and `k`),
//! reported to the caller as each one ends.

use std::sync::mpsc;

use ct_types::Fnv64;

/// The seed of episode `index` of a batch seeded with `seed`.
pub fn episode_seed(seed: u64, index: usize) -> u64 {
    let mut h = Fnv64::new();
    h.write(b"celltwin-episode");
    h.write_u64(seed);
    h.write_u64(index as u64);
    h.finish()
}

/// Runs `run(k)` for `k` in `0..episodes` on `threads` threads. `on_done(k, &result)` is called
/// on the calling thread as each episode ends (in completion order); the returned results are
/// in episode order.
pub fn run_batch<R: Send>(episodes: usize, threads: usize, run: impl Fn(usize) -> R + Sync, mut on_done: impl FnMut(usize, &R)) -> Result<Vec<R>, String> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build().map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
    let (tx, rx) = mpsc::channel::<(usize, R)>();
    let mut results: Vec<Option<R>> = (0..episodes).map(|_| None).collect();
    std::thread::scope(|scope| {
        let run = &run;
        let pool = &pool;
        scope.spawn(move || {
            pool.install(|| {
                use rayon::prelude::*;
                (0..episodes).into_par_iter().for_each_with(tx, |tx, k| {
                    let r = run(k);
                    // The receiver outlives the workers; a send can only fail if it panicked.
                    let _ = tx.send((k, r));
                });
            });
        });
        for (k, r) in rx {
            on_done(k, &r);
            results[k] = Some(r);
        }
    });
    results.into_iter().enumerate().map(|(k, r)| r.ok_or_else(|| format!("episode {k} did not finish"))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_are_in_order_and_independent_of_threads() {
        let work = |k: usize| episode_seed(7, k).wrapping_mul(3);
        let mut seen = Vec::new();
        let one = run_batch(20, 1, work, |k, _| seen.push(k)).expect("runs");
        let two = run_batch(20, 2, work, |_, _| {}).expect("runs");
        assert_eq!(one, two);
        assert_eq!(seen.len(), 20);
        assert_ne!(episode_seed(7, 0), episode_seed(7, 1));
        assert_ne!(episode_seed(7, 0), episode_seed(8, 0));
    }
}
