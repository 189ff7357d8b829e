//! Wall-clock laps for the per-stage profile of an episode (measurement only: nothing that
//! affects results reads it).

use std::time::Instant;

/// A stopwatch that restarts at every lap.
#[derive(Debug)]
pub struct Lap(Instant);

impl Lap {
    /// Starts now.
    pub fn start() -> Self {
        Self(Instant::now())
    }

    /// Seconds since the last lap (or the start); restarts.
    pub fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let s = (now - self.0).as_secs_f64();
        self.0 = now;
        s
    }
}
