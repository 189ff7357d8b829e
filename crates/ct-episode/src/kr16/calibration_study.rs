//! The KR16 cell's hand–eye calibration over many preparation seeds, and what it does to the
//! episodes: each seed prepares the cell (the calibration gathers marker views until its fit
//! meets the pipeline's `[calibration]` bounds, or the cell refuses to run), then runs the
//! same episodes. The estimate's error against the true camera pose is scored here, beside
//! what the cell itself knows of it (residuals, spread, jackknife error at the table centre).

use std::collections::BTreeMap;
use std::sync::Arc;

use ct_scene::WorldSpec;
use ct_types::human::fixed;
use serde::{Deserialize, Serialize};

use crate::cell::Cell;
use crate::error::EpisodeError;
use crate::kr16::Kr16Cell;
use crate::observer::NoObserver;
use crate::pipeline::Kr16Pipeline;
use crate::seeds::{SeedRole, seed_role};
use crate::stats::RateCi;

/// What the study runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationStudyConfig {
    /// Preparation seeds (each also the batch seed of its episodes).
    pub seeds: Vec<u64>,
    /// Episodes per seed (the cell's default task: the square pair).
    pub episodes: usize,
}

impl CalibrationStudyConfig {
    /// The report's default: evaluation seeds 70001–70024, 10 episodes each.
    pub fn evaluation() -> Self {
        Self { seeds: (70_001..=70_024).collect(), episodes: 10 }
    }
}

/// What one seed's calibration reached.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedCalibration {
    /// Poses tried, views the marker was found in, views kept.
    pub poses: usize,
    /// See `poses`.
    pub views_found: usize,
    /// See `poses`.
    pub views_kept: usize,
    /// RMS and largest residual of the views kept, metres.
    pub rms_m: f64,
    /// See `rms_m`.
    pub max_m: f64,
    /// Smallest principal spread of the kept marker points, metres.
    pub spread_m: f64,
    /// The cell's jackknife standard error at the table centre, metres.
    pub working_error_m: f64,
    /// Scored: the estimate's error at the table centre against the truth, metres.
    pub table_error_m: f64,
    /// Scored: the estimated camera position's error, metres, and rotation's, degrees.
    pub position_error_m: f64,
    /// See `position_error_m`, degrees.
    pub rotation_error_deg: f64,
}

/// One preparation seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRow {
    /// The seed.
    pub seed: u64,
    /// Development or evaluation.
    pub role: SeedRole,
    /// Why the cell refused to run (its hand–eye calibration missed a bound), if it did.
    pub refused: Option<String>,
    /// What the calibration reached (none when refused).
    pub calibration: Option<SeedCalibration>,
    /// Episodes run, successes, episodes with a collision.
    pub episodes: usize,
    /// See `episodes`.
    pub successes: usize,
    /// See `episodes`.
    pub episodes_with_collisions: usize,
    /// Episodes per outcome.
    pub outcomes: BTreeMap<String, usize>,
}

/// The study's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationStudy {
    /// What ran.
    pub config: CalibrationStudyConfig,
    /// The calibration bounds the pipeline set.
    pub bounds: crate::calibration::CalibrationBounds,
    /// One row per seed, in the order given.
    pub rows: Vec<SeedRow>,
    /// Seeds whose cell refused to run.
    pub refused: usize,
    /// Successes and collision episodes over every episode run.
    pub success: RateCi,
    /// See `success`.
    pub collision_episodes: RateCi,
    /// The true error at the table centre over the prepared seeds: median, 90th percentile,
    /// largest, metres.
    pub table_error_m: [f64; 3],
    /// The true camera position error: median, 90th percentile, largest, metres.
    pub position_error_m: [f64; 3],
    /// Largest true rotation error, degrees (0 when no seed was prepared).
    pub rotation_error_max_deg: f64,
    /// Prepared seeds whose true error at the table centre is within three of the cell's own
    /// standard errors there.
    pub within_three_se: RateCi,
}

/// Runs the study on `threads` threads (a seed per thread; results do not depend on it).
pub fn run_study(world: &Arc<WorldSpec>, pipeline: &Kr16Pipeline, name: &str, config: &CalibrationStudyConfig, threads: usize, mut progress: impl FnMut(&SeedRow)) -> Result<CalibrationStudy, EpisodeError> {
    let rows = crate::batch::run_batch(config.seeds.len(), threads, |k| seed_row(world, pipeline, name, config.seeds[k], config.episodes), |_, r| if let Ok(row) = r { progress(row) })
        .map_err(EpisodeError::Options)?
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(config, &pipeline.calibration, rows))
}

/// One seed: prepared, then its episodes; a calibration that missed its bounds is a row, any
/// other failure fails the study.
fn seed_row(world: &Arc<WorldSpec>, pipeline: &Kr16Pipeline, name: &str, seed: u64, episodes: usize) -> Result<SeedRow, EpisodeError> {
    let mut row = SeedRow { seed, role: seed_role(seed), refused: None, calibration: None, episodes: 0, successes: 0, episodes_with_collisions: 0, outcomes: BTreeMap::new() };
    let cell = match Kr16Cell::prepare_with(world.clone(), seed, pipeline, name) {
        Ok(cell) => cell,
        Err(EpisodeError::CalibrationBounds(why)) => {
            row.refused = Some(why);
            return Ok(row);
        }
        Err(e) => return Err(e),
    };
    let r = &cell.report;
    row.calibration = Some(SeedCalibration {
        poses: r.hand_eye_poses,
        views_found: r.hand_eye_views_found,
        views_kept: r.hand_eye_views,
        rms_m: r.hand_eye_rms_m,
        max_m: r.hand_eye_max_m,
        spread_m: r.hand_eye_spread_m,
        working_error_m: r.hand_eye_table_error_m,
        table_error_m: r.hand_eye_table_true_error_m,
        position_error_m: r.hand_eye_position_error_m,
        rotation_error_deg: r.hand_eye_rotation_error_deg,
    });
    for k in 0..episodes {
        let record = cell.run_episode(k, seed, &mut NoObserver);
        row.episodes += 1;
        row.successes += usize::from(record.success);
        row.episodes_with_collisions += usize::from(record.collisions > 0);
        *row.outcomes.entry(record.outcome.name().to_string()).or_default() += 1;
    }
    Ok(row)
}

/// Median, 90th percentile (nearest rank) and largest of `values` (zeros when empty).
fn spread_of(mut values: Vec<f64>) -> [f64; 3] {
    if values.is_empty() {
        return [0.0; 3];
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let median = if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) };
    let p90 = values[((0.9 * n as f64).ceil() as usize).clamp(1, n) - 1];
    [median, p90, values[n - 1]]
}

/// The pooled figures of `rows`.
fn summarise(config: &CalibrationStudyConfig, bounds: &crate::calibration::CalibrationBounds, rows: Vec<SeedRow>) -> CalibrationStudy {
    let prepared: Vec<&SeedCalibration> = rows.iter().filter_map(|r| r.calibration.as_ref()).collect();
    let (episodes, successes, collided) = rows.iter().fold((0, 0, 0), |(n, s, c), r| (n + r.episodes, s + r.successes, c + r.episodes_with_collisions));
    let within = prepared.iter().filter(|c| c.table_error_m <= 3.0 * c.working_error_m).count();
    CalibrationStudy {
        config: config.clone(),
        bounds: bounds.clone(),
        refused: rows.len() - prepared.len(),
        success: RateCi::of(successes, episodes),
        collision_episodes: RateCi::of(collided, episodes),
        table_error_m: spread_of(prepared.iter().map(|c| c.table_error_m).collect()),
        position_error_m: spread_of(prepared.iter().map(|c| c.position_error_m).collect()),
        rotation_error_max_deg: prepared.iter().map(|c| c.rotation_error_deg).fold(0.0, f64::max),
        within_three_se: RateCi::of(within, prepared.len()),
        rows,
    }
}

impl CalibrationStudy {
    /// The per-seed table and the pooled figures, for people.
    pub fn table(&self) -> String {
        let mm = |m: f64| fixed(m * 1000.0, 2);
        let mut s = String::from("seed    role         poses  found  kept  RMS mm  max mm  spread mm  ±SE mm  table mm  camera mm  camera °  success  collided  outcomes\n");
        for r in &self.rows {
            let Some(c) = &r.calibration else {
                s += &format!("{:<7} {:<12} refused: {}\n", r.seed, r.role.name(), r.refused.as_deref().unwrap_or("?"));
                continue;
            };
            let outcomes: Vec<String> = r.outcomes.iter().map(|(k, n)| format!("{k} {n}")).collect();
            s += &format!(
                "{:<7} {:<12} {:>5}  {:>5}  {:>4}  {:>6}  {:>6}  {:>9}  {:>6}  {:>8}  {:>9}  {:>8}  {:>4}/{:<3}  {:>8}  {}\n",
                r.seed,
                r.role.name(),
                c.poses,
                c.views_found,
                c.views_kept,
                mm(c.rms_m),
                mm(c.max_m),
                fixed(c.spread_m * 1000.0, 0),
                mm(c.working_error_m),
                mm(c.table_error_m),
                mm(c.position_error_m),
                fixed(c.rotation_error_deg, 3),
                r.successes,
                r.episodes,
                r.episodes_with_collisions,
                outcomes.join(", ")
            );
        }
        s += &format!(
            "\n{} seeds, {} refused; episodes: success {}, with a collision {}\ntrue error at the table centre: median {} mm, 90th percentile {} mm, largest {} mm\ntrue camera position error: median {} mm, 90th percentile {} mm, largest {} mm; rotation at most {}°\nthe true error at the table centre within 3 of the cell's own standard errors there: {}\n",
            self.rows.len(),
            self.refused,
            self.success.text(),
            self.collision_episodes.text(),
            mm(self.table_error_m[0]),
            mm(self.table_error_m[1]),
            mm(self.table_error_m[2]),
            mm(self.position_error_m[0]),
            mm(self.position_error_m[1]),
            mm(self.position_error_m[2]),
            fixed(self.rotation_error_max_deg, 3),
            self.within_three_se.text()
        );
        s
    }

    /// One CSV line per seed (empty calibration fields for a refused seed).
    pub fn csv(&self) -> String {
        let mut s = String::from("seed,role,refused,poses,views_found,views_kept,rms_m,max_m,spread_m,working_error_m,table_error_m,position_error_m,rotation_error_deg,episodes,successes,episodes_with_collisions\n");
        for r in &self.rows {
            let refused = r.refused.as_deref().map(|w| format!("\"{}\"", w.replace('"', "'"))).unwrap_or_default();
            let calibration = match &r.calibration {
                Some(c) => format!("{},{},{},{},{},{},{},{},{},{}", c.poses, c.views_found, c.views_kept, c.rms_m, c.max_m, c.spread_m, c.working_error_m, c.table_error_m, c.position_error_m, c.rotation_error_deg),
                None => ",,,,,,,,,".to_string(),
            };
            s += &format!("{},{},{refused},{calibration},{},{},{}\n", r.seed, r.role.name(), r.episodes, r.successes, r.episodes_with_collisions);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seed: u64, refused: bool, error_mm: f64, se_mm: f64, successes: usize) -> SeedRow {
        let calibration = SeedCalibration {
            poses: 20,
            views_found: 14,
            views_kept: 12,
            rms_m: 5e-4,
            max_m: 1e-3,
            spread_m: 0.04,
            working_error_m: se_mm / 1000.0,
            table_error_m: error_mm / 1000.0,
            position_error_m: 2.0 * error_mm / 1000.0,
            rotation_error_deg: 0.1,
        };
        SeedRow {
            seed,
            role: seed_role(seed),
            refused: refused.then(|| "hand-eye: 72 poses did not reach the calibration bounds".to_string()),
            calibration: (!refused).then_some(calibration),
            episodes: if refused { 0 } else { 10 },
            successes,
            episodes_with_collisions: usize::from(!refused && successes < 10),
            outcomes: BTreeMap::new(),
        }
    }

    #[test]
    fn refused_seeds_run_no_episodes_and_stay_out_of_the_error_figures() {
        let rows = vec![row(70001, false, 1.0, 0.5, 10), row(70002, true, 0.0, 0.0, 0), row(70003, false, 3.0, 0.5, 9), row(5, false, 0.5, 0.5, 10)];
        let s = summarise(&CalibrationStudyConfig { seeds: vec![70001, 70002, 70003, 5], episodes: 10 }, &Default::default(), rows);
        assert_eq!(s.refused, 1);
        assert_eq!((s.success.k, s.success.n), (29, 30));
        assert_eq!((s.collision_episodes.k, s.collision_episodes.n), (1, 30));
        assert!((s.table_error_m[0] - 1e-3).abs() < 1e-12 && (s.table_error_m[2] - 3e-3).abs() < 1e-12, "{:?}", s.table_error_m);
        assert!((s.position_error_m[1] - 6e-3).abs() < 1e-12, "{:?}", s.position_error_m);
        assert_eq!((s.within_three_se.k, s.within_three_se.n), (2, 3));
        assert_eq!(s.rows[3].role, SeedRole::Development);
        let table = s.table();
        assert!(table.contains("70002   evaluation   refused: hand-eye"), "{table}");
        assert_eq!(s.csv().lines().count(), 5);
        assert!(s.csv().lines().all(|l| l.split(',').count() == 16 || l.contains('"')), "{}", s.csv());
        // The report reads back as it was written (a refused seed holds no numbers).
        let back: CalibrationStudy = serde_json::from_str(&serde_json::to_string(&s).expect("json")).expect("reads back");
        assert_eq!(back, s);
    }
}
