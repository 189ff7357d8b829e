//! The bin-picking experiment's report: every figure pooled over the evaluation seeds with
//! its 95 % interval (Wilson for rates, Student's t for means, a seeded bootstrap for RMS),
//! the paper's figure beside it, as JSON, text tables and CSV.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::heaps::{AxObservation, PartObservation};
use super::{BinExperimentConfig, DEVELOPMENT_SEEDS, EARLIER_REPORT_SEEDS, SeedRun, StageTimes};
pub use crate::stats::{RateCi, SeedUse};
use crate::stats::{mean_t_95, rms_bootstrap_95};

/// Format tag of [`BinExperimentReport`].
pub const REPORT_FORMAT: &str = "celltwin-bin-picking/1";

/// The paper's figures (bin-picking paper §8).
pub mod paper {
    /// DFD relative accuracy at 86 cm, bright non-specular targets, percent.
    pub const DFD_RELATIVE_ACCURACY_PCT: f64 = 3.4;
    /// The aim for it, percent (Nayar et al. reached 0.2–0.3 % with a tuned operator).
    pub const DFD_AIM_PCT: f64 = 1.0;
    /// Rotation about z measured within this for tilts below 25°, degrees.
    pub const Z_ROTATION_ERROR_DEG: f64 = 2.1;
    /// Parts identified when less than this share is occluded.
    pub const IDENTIFIED_BELOW_OCCLUSION: f64 = 0.20;
}

/// A sample's mean with its 95 % t interval, and its RMS (bootstrap interval) and maximum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanCi {
    /// Values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// 95 % t interval of the mean.
    pub ci95: [f64; 2],
    /// Root mean square.
    pub rms: f64,
    /// 95 % bootstrap interval of the RMS.
    pub rms_ci95: [f64; 2],
    /// Largest value.
    pub max: f64,
    /// Median.
    pub median: f64,
}

impl MeanCi {
    /// Of `values`; the bootstrap draws from a stream of `seed` named `name`.
    pub fn of(values: &[f64], seed: u64, name: &str) -> Self {
        let (mean, lo, hi) = mean_t_95(values);
        let (rms, rlo, rhi) = rms_bootstrap_95(values, 1000, &mut ct_types::stream_rng(seed, name));
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let median = match sorted.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => sorted[n / 2],
            n => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
        };
        Self { n: values.len(), mean, ci95: [lo, hi], rms, rms_ci95: [rlo, rhi], max: values.iter().copied().fold(f64::NAN, f64::max), median }
    }

    fn text(&self, unit: &str) -> String {
        if self.n == 0 {
            return "— (none)".into();
        }
        let f = |v: f64| ct_types::human::fixed(v, 2);
        format!("mean {}{unit} ({} to {}), median {}{unit}, RMS {}{unit}, max {}{unit}, n = {}", f(self.mean), f(self.ci95[0]), f(self.ci95[1]), f(self.median), f(self.rms), f(self.max), self.n)
    }
}

/// The DFD test at one distance and albedo, pooled over seeds and captures. Errors are
/// relative to the distance, percent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DfdRow {
    /// Plate distance, metres.
    pub distance_m: f64,
    /// Albedo.
    pub albedo: f64,
    /// Whether the calibration has a plate knot at this distance.
    pub on_calibration_knot: bool,
    /// Captures pooled.
    pub captures: usize,
    /// Share of the window's pixels with a depth, percent.
    pub valid_percent: f64,
    /// The paper's figure: the largest `|z − d| / d` over every pixel of every capture.
    pub max_relative_error_pct: f64,
    /// The largest per-capture 99th percentile of `|z − d| / d`.
    pub p99_relative_error_pct: f64,
    /// RMS of `(z − d) / d` over every pixel.
    pub rms_relative_error_pct: f64,
    /// Mean of `(z − d) / d` over every pixel (the bias).
    pub bias_pct: f64,
    /// The largest error of a capture's mean depth over the plate.
    pub plate_mean_max_error_pct: f64,
    /// [`Self::max_relative_error_pct`] per seed.
    pub max_relative_error_pct_by_seed: Vec<f64>,
}

/// Identification of the parts of one occlusion bin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IdentificationRow {
    /// Parts identified (class and face) out of the parts in the bin.
    pub identified: RateCi,
    /// Parts recognised as another class or face.
    pub misidentified: usize,
}

/// The parts on the plate at one tilt (both signs), pooled over seeds and kinds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlateRow {
    /// The plate's tilt, degrees (unsigned).
    pub plate_tilt_deg: f64,
    /// Placements.
    pub placements: usize,
    /// Of those, parts that slid (not scored).
    pub slid: usize,
    /// Parts identified (class and face).
    pub identified: RateCi,
    /// Mean `|A_x|` of the true normals of the planar regions on the parts, degrees.
    pub ax_true_abs_mean_deg: f64,
    /// Mean `|A_x|` of the fitted planes, degrees.
    pub ax_est_abs_mean_deg: f64,
    /// `|A_x error|`, degrees.
    pub ax_error_deg: MeanCi,
    /// z-rotation error of the identified parts, degrees.
    pub z_error_deg: MeanCi,
}

/// Picking at one heap size, pooled over seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickingRow {
    /// Parts asked for.
    pub heap_parts: usize,
    /// Episodes.
    pub episodes: usize,
    /// Attempts that placed the intended part, of the attempts made.
    pub success_per_attempt: RateCi,
    /// Parts cleared per episode.
    pub parts_cleared_per_episode: MeanCi,
    /// Parts cleared of the parts at the start, pooled.
    pub parts_cleared: RateCi,
    /// Episodes that emptied the bin.
    pub bins_emptied: RateCi,
    /// Failed attempts by outcome.
    pub failures: BTreeMap<String, usize>,
    /// Robot collisions.
    pub collisions: usize,
    /// Mean simulated seconds per episode.
    pub mean_sim_time_s: f64,
    /// Mean wall seconds per episode (one thread each).
    pub mean_wall_time_s: f64,
}

/// One seed's headline figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedSummary {
    /// The seed.
    pub seed: u64,
    /// Hand–eye camera position error, millimetres (scored).
    pub hand_eye_position_error_mm: f64,
    /// DFD headline figure at this seed, percent.
    pub dfd_max_relative_error_pct: f64,
    /// Topmost parts identified.
    pub topmost_identified: RateCi,
    /// Mean z-rotation error for tilts below 25°, degrees.
    pub z_rotation_error_deg_under_25: f64,
    /// Pick success per attempt (all heap sizes).
    pub success_per_attempt: RateCi,
    /// Wall time by stage.
    pub wall: StageTimes,
}

/// The experiment's report (the JSON file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BinExperimentReport {
    /// [`REPORT_FORMAT`].
    pub format: String,
    /// Which seeds are which.
    pub seeds: SeedUse,
    /// What was run.
    pub config: BinExperimentConfig,
    /// The DFD sensor's relative accuracy at the paper's distance, bright non-specular
    /// target: the largest `|z − d| / d` over every pixel of every capture, percent.
    pub dfd_relative_accuracy_pct: f64,
    /// Its RMS counterpart, percent.
    pub dfd_rms_error_pct: f64,
    /// Every distance and albedo.
    pub dfd: Vec<DfdRow>,
    /// Parts identified by occlusion bin (`0-10`, `10-20`, `20-30`, `30+` percent).
    pub identification_by_occlusion: BTreeMap<String, IdentificationRow>,
    /// Topmost parts (at most 2 % covered) identified.
    pub identification_topmost: RateCi,
    /// Topmost parts whose upward face is tilted less than 25°, identified.
    pub identification_topmost_tilt_under_25: RateCi,
    /// Topmost parts lying on a large face (their `top` face up, tilted less than 25°),
    /// identified.
    pub identification_topmost_large_face_up: RateCi,
    /// Why the topmost parts not identified were not (where perception stopped).
    pub topmost_not_identified_because: BTreeMap<String, usize>,
    /// Recognised parts: in all, on no part, on a part but the wrong class or face.
    pub recognitions: [usize; 3],
    /// z-rotation error of identified parts (heaps and tilted plate) by the face's true tilt
    /// (`0-10`, `10-20`, `20-25`, `25+`, and `under_25`), degrees.
    pub z_rotation_error_deg_by_tilt: BTreeMap<String, MeanCi>,
    /// z-rotation error for tilts below 25° by the face seen: `top` (the large faces) and
    /// `sides`, degrees.
    pub z_rotation_error_deg_under_25_by_face: BTreeMap<String, MeanCi>,
    /// `|A_x|` error of every planar region on one face (heaps and tilted plate) by the true
    /// `|A_x|` (`0-10`, `10-20`, `20-30`, `30+`, `all`), degrees (Fig. 6).
    pub ax_error_deg_by_ax: BTreeMap<String, MeanCi>,
    /// Fig. 6: the tilted plate, by tilt.
    pub fig6_ax_by_plate_tilt: Vec<PlateRow>,
    /// `|A_x|` error of the planar regions recognised as parts, degrees.
    pub ax_error_deg_recognised: MeanCi,
    /// Signed `A_x` error over all planar regions, degrees (the bias).
    pub ax_bias_deg: MeanCi,
    /// `|A_y|` error over all planar regions, degrees.
    pub ay_error_deg: MeanCi,
    /// Normal error over all planar regions, degrees.
    pub normal_error_deg: MeanCi,
    /// Picking per heap size.
    pub picking: Vec<PickingRow>,
    /// Per seed.
    pub per_seed: Vec<SeedSummary>,
    /// The raw observations (in the CSV files, not the JSON).
    #[serde(skip)]
    pub runs: Vec<SeedRun>,
}

fn bin_label(edges: &[f64], v: f64) -> String {
    for w in edges.windows(2) {
        if v < w[1] {
            return format!("{}-{}", w[0], w[1]);
        }
    }
    format!("{}+", edges[edges.len() - 1])
}

const OCCLUSION_EDGES: [f64; 4] = [0.0, 10.0, 20.0, 30.0];
const TILT_EDGES: [f64; 4] = [0.0, 10.0, 20.0, 25.0];
const AX_EDGES: [f64; 4] = [0.0, 10.0, 20.0, 30.0];

impl BinExperimentReport {
    /// The report of `runs`.
    pub fn new(config: &BinExperimentConfig, runs: Vec<SeedRun>) -> Self {
        let seed0 = config.seeds.first().copied().unwrap_or(0);
        let parts: Vec<&PartObservation> = runs.iter().flat_map(|r| r.heaps.iter().flat_map(|h| &h.observations)).collect();
        let on_plate: Vec<&PartObservation> = runs.iter().flat_map(|r| r.plate.iter().filter_map(|t| t.part.as_ref())).collect();
        let ax: Vec<&AxObservation> = runs.iter().flat_map(|r| r.heaps.iter().flat_map(|h| &h.ax).chain(r.plate.iter().flat_map(|t| &t.ax))).collect();
        // DFD.
        let dfd: Vec<DfdRow> = config.dfd_conditions().into_iter().map(|(d, a)| dfd_row(&runs, d, a)).collect();
        let headline = dfd.first();
        // Identification.
        let mut identification_by_occlusion = BTreeMap::new();
        for label in ["0-10", "10-20", "20-30", "30+"] {
            let these: Vec<_> = parts.iter().filter(|p| bin_label(&OCCLUSION_EDGES, 100.0 * p.occlusion) == label).collect();
            identification_by_occlusion.insert(
                label.to_string(),
                IdentificationRow { identified: RateCi::of(these.iter().filter(|p| p.identified).count(), these.len()), misidentified: these.iter().filter(|p| p.misidentified_as.is_some() && !p.identified).count() },
            );
        }
        let topmost: Vec<_> = parts.iter().filter(|p| p.topmost).collect();
        let flat: Vec<_> = topmost.iter().filter(|p| p.upward_tilt_deg < 25.0).collect();
        let large: Vec<_> = flat.iter().filter(|p| p.upward_face == "top").collect();
        let mut because = BTreeMap::new();
        for p in topmost.iter().filter(|p| !p.identified) {
            let why = if p.misidentified_as.is_some() { "misidentified".to_string() } else { p.status.clone() };
            *because.entry(why).or_insert(0) += 1;
        }
        let recognitions = [
            runs.iter().flat_map(|r| &r.heaps).map(|h| h.recognitions).sum(),
            runs.iter().flat_map(|r| &r.heaps).map(|h| h.recognitions_off_parts).sum(),
            parts.iter().filter(|p| p.misidentified_as.is_some() && !p.identified).count(),
        ];
        // z rotation by tilt.
        let mut z_rotation_error_deg_by_tilt = BTreeMap::new();
        let z: Vec<(f64, f64)> = parts.iter().chain(&on_plate).filter_map(|p| Some((p.face_tilt_deg?, p.z_error_deg?))).collect();
        let mut z_rotation_error_deg_under_25_by_face = BTreeMap::new();
        for (label, top) in [("top", true), ("sides", false)] {
            let v: Vec<f64> = parts.iter().chain(&on_plate).filter(|p| p.face_tilt_deg.is_some_and(|t| t < 25.0) && (p.face.as_deref() == Some("top")) == top).filter_map(|p| p.z_error_deg).collect();
            z_rotation_error_deg_under_25_by_face.insert(label.to_string(), MeanCi::of(&v, seed0, &format!("z-face-{label}")));
        }
        for label in ["0-10", "10-20", "20-25", "25+"] {
            let v: Vec<f64> = z.iter().filter(|(t, _)| bin_label(&TILT_EDGES, *t) == label).map(|x| x.1).collect();
            z_rotation_error_deg_by_tilt.insert(label.to_string(), MeanCi::of(&v, seed0, &format!("z-tilt-{label}")));
        }
        let under: Vec<f64> = z.iter().filter(|(t, _)| *t < 25.0).map(|x| x.1).collect();
        z_rotation_error_deg_by_tilt.insert("under_25".into(), MeanCi::of(&under, seed0, "z-tilt-under-25"));
        // A_x.
        let mut ax_error_deg_by_ax = BTreeMap::new();
        for label in ["0-10", "10-20", "20-30", "30+"] {
            let v: Vec<f64> = ax.iter().filter(|a| bin_label(&AX_EDGES, a.ax_true_deg.abs()) == label).map(|a| (a.ax_est_deg - a.ax_true_deg).abs()).collect();
            ax_error_deg_by_ax.insert(label.to_string(), MeanCi::of(&v, seed0, &format!("ax-{label}")));
        }
        let all: Vec<f64> = ax.iter().map(|a| (a.ax_est_deg - a.ax_true_deg).abs()).collect();
        ax_error_deg_by_ax.insert("all".into(), MeanCi::of(&all, seed0, "ax-all"));
        let recognised: Vec<f64> = ax.iter().filter(|a| a.recognised).map(|a| (a.ax_est_deg - a.ax_true_deg).abs()).collect();
        let signed: Vec<f64> = ax.iter().map(|a| a.ax_est_deg - a.ax_true_deg).collect();
        let ay: Vec<f64> = ax.iter().map(|a| (a.ay_est_deg - a.ay_true_deg).abs()).collect();
        let normal: Vec<f64> = ax.iter().map(|a| a.normal_error_deg).collect();
        // The tilted plate.
        let fig6_ax_by_plate_tilt = config.plate_tilts_deg.iter().map(|&t| plate_row(&runs, t, seed0)).collect();
        // Picking.
        let picking = config.episodes.iter().map(|set| picking_row(&runs, set.parts, seed0)).collect();
        let per_seed = runs.iter().map(|r| seed_summary(r, config)).collect();
        Self {
            format: REPORT_FORMAT.into(),
            seeds: SeedUse::of(&config.seeds, &DEVELOPMENT_SEEDS, &EARLIER_REPORT_SEEDS),
            config: config.clone(),
            dfd_relative_accuracy_pct: headline.map_or(f64::NAN, |r| r.max_relative_error_pct),
            dfd_rms_error_pct: headline.map_or(f64::NAN, |r| r.rms_relative_error_pct),
            dfd,
            identification_by_occlusion,
            identification_topmost: RateCi::of(topmost.iter().filter(|p| p.identified).count(), topmost.len()),
            identification_topmost_tilt_under_25: RateCi::of(flat.iter().filter(|p| p.identified).count(), flat.len()),
            identification_topmost_large_face_up: RateCi::of(large.iter().filter(|p| p.identified).count(), large.len()),
            topmost_not_identified_because: because,
            recognitions,
            z_rotation_error_deg_by_tilt,
            z_rotation_error_deg_under_25_by_face,
            ax_error_deg_by_ax,
            fig6_ax_by_plate_tilt,
            ax_error_deg_recognised: MeanCi::of(&recognised, seed0, "ax-recognised"),
            ax_bias_deg: MeanCi::of(&signed, seed0, "ax-signed"),
            ay_error_deg: MeanCi::of(&ay, seed0, "ay"),
            normal_error_deg: MeanCi::of(&normal, seed0, "normal"),
            picking,
            per_seed,
            runs,
        }
    }

    /// The printed report: the paper's figures beside ours, then the details.
    pub fn tables(&self) -> String {
        let mut s = String::new();
        let seeds = |v: &[u64]| v.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
        let _ = writeln!(s, "bin-picking paper §8 on the twin — evaluation seeds {} (development seeds {} and earlier-report seeds {} not used)", seeds(&self.seeds.evaluation), seeds(&self.seeds.development), seeds(&self.seeds.earlier_reports));
        for w in &self.seeds.warnings {
            let _ = writeln!(s, "WARNING: {w}");
        }
        let _ = writeln!(s, "\n{:<52} {:<22} twin (95 % CI)", "", "paper");
        let row = |s: &mut String, what: &str, paper: &str, ours: String| {
            let _ = writeln!(s, "{what:<52} {paper:<22} {ours}");
        };
        let h = self.dfd.first();
        row(&mut s, "DFD relative accuracy at 86 cm (max |z-d|/d)", "3.4 % (aim ≤ 1 %)", h.map_or("—".into(), |r| format!("{:.2} % (per seed {})", r.max_relative_error_pct, r.max_relative_error_pct_by_seed.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(", "))));
        row(&mut s, "DFD RMS error at 86 cm (/d)", "—", h.map_or("—".into(), |r| format!("{:.3} %, p99 {:.2} %, bias {} %", r.rms_relative_error_pct, r.p99_relative_error_pct, ct_types::human::signed(r.bias_pct, 3))));
        row(&mut s, "topmost parts identified (≤ 2 % covered)", "all", self.identification_topmost.text());
        row(&mut s, "  of them with the upward face tilted < 25°", "all", self.identification_topmost_tilt_under_25.text());
        row(&mut s, "  of them lying on a large face (< 25°)", "all", self.identification_topmost_large_face_up.text());
        for (label, paper) in [("0-10", "all (< 20 %)"), ("10-20", "all (< 20 %)"), ("20-30", "—"), ("30+", "—")] {
            if let Some(r) = self.identification_by_occlusion.get(label) {
                row(&mut s, &format!("parts identified, occlusion {label} %"), paper, format!("{}; {} misidentified", r.identified.text(), r.misidentified));
            }
        }
        if let Some(z) = self.z_rotation_error_deg_by_tilt.get("under_25") {
            row(&mut s, "z-rotation error, tilt < 25°", "2.1°", z.text("°"));
        }
        for (label, what) in [("top", "  large faces"), ("sides", "  side faces")] {
            if let Some(z) = self.z_rotation_error_deg_under_25_by_face.get(label) {
                row(&mut s, what, "", z.text("°"));
            }
        }
        if let Some(a) = self.ax_error_deg_by_ax.get("all") {
            row(&mut s, "A_x error (Fig. 6), planar regions", "plot only", a.text("°"));
        }
        row(&mut s, "  of them recognised as parts", "plot only", self.ax_error_deg_recognised.text("°"));
        for p in &self.picking {
            row(&mut s, &format!("pick success per attempt, {}-part heaps", p.heap_parts), "—", p.success_per_attempt.text());
            row(&mut s, &format!("parts cleared per episode, {}-part heaps", p.heap_parts), "—", format!("{:.2} ({:.2}–{:.2}) of {}; {} episodes", p.parts_cleared_per_episode.mean, p.parts_cleared_per_episode.ci95[0], p.parts_cleared_per_episode.ci95[1], p.heap_parts, p.episodes));
        }
        let _ = writeln!(s, "\nDFD: plate perpendicular to the axis, {} captures per row per seed, window {} px inside the border; errors relative to the distance", self.config.dfd.captures, self.config.dfd.border_px);
        let _ = writeln!(s, "{:>9} {:>7} {:>5} {:>8} {:>9} {:>9} {:>9} {:>9} {:>12}", "distance", "albedo", "knot", "valid %", "max %", "p99 %", "RMS %", "bias %", "plate mean %");
        for r in &self.dfd {
            let _ = writeln!(s, "{:>7.3} m {:>7.2} {:>5} {:>8.2} {:>9.3} {:>9.3} {:>9.3} {:>+9.3} {:>12.3}", r.distance_m, r.albedo, if r.on_calibration_knot { "yes" } else { "no" }, r.valid_percent, r.max_relative_error_pct, r.p99_relative_error_pct, r.rms_relative_error_pct, r.bias_pct, r.plate_mean_max_error_pct);
        }
        let heaps: usize = self.runs.iter().map(|r| r.heaps.len()).sum();
        let parts: usize = self.runs.iter().flat_map(|r| &r.heaps).map(|h| h.parts).sum();
        let _ = writeln!(s, "\nidentification: {heaps} heaps ({} parts each, cycled), {parts} parts; occlusion = 1 - visible / alone-in-the-bin pixels", self.config.heap_sizes.iter().map(usize::to_string).collect::<Vec<_>>().join("/"));
        let _ = writeln!(s, "  recognised parts {}, on no part {}, on a part with the wrong class or face {}", self.recognitions[0], self.recognitions[1], self.recognitions[2]);
        let _ = writeln!(s, "  topmost parts not identified, by where perception stopped: {}", self.topmost_not_identified_because.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", "));
        let _ = writeln!(s, "\nz-rotation error of identified parts (heaps and plate) by the face's true tilt (degrees):");
        for label in ["0-10", "10-20", "20-25", "25+", "under_25"] {
            if let Some(z) = self.z_rotation_error_deg_by_tilt.get(label) {
                let _ = writeln!(s, "  tilt {label:<9} {}", z.text("°"));
            }
        }
        let _ = writeln!(s, "\nFig. 6 on a tilted plate (each part alone, large face up, the plate tilted ± about the camera's x; degrees):");
        let _ = writeln!(s, "  {:>5} {:>10} {:>5} {:<28} {:>8} {:>8}  {:<52} z-rotation error", "tilt", "placements", "slid", "identified", "|A_x|", "|A_x| est", "|A_x error|");
        for r in &self.fig6_ax_by_plate_tilt {
            let _ = writeln!(s, "  {:>5.0} {:>10} {:>5} {:<28} {:>8.2} {:>8.2}  {:<52} {}", r.plate_tilt_deg, r.placements, r.slid, r.identified.text(), r.ax_true_abs_mean_deg, r.ax_est_abs_mean_deg, r.ax_error_deg.text("°"), r.z_error_deg.text("°"));
        }
        let _ = writeln!(s, "\nA_x estimation (Fig. 6), every planar region on one face (heaps and plate), |A_x error| by true |A_x| (degrees):");
        for label in ["0-10", "10-20", "20-30", "30+", "all"] {
            if let Some(a) = self.ax_error_deg_by_ax.get(label) {
                let _ = writeln!(s, "  |A_x| {label:<6} {}", a.text("°"));
            }
        }
        let _ = writeln!(s, "  regions recognised as parts {}", self.ax_error_deg_recognised.text("°"));
        let _ = writeln!(s, "  signed A_x error {}", self.ax_bias_deg.text("°"));
        let _ = writeln!(s, "  |A_y error| {}; normal error {}", self.ay_error_deg.text("°"), self.normal_error_deg.text("°"));
        let _ = writeln!(s, "\npicking (the episodes of `celltwin run worlds/bin_picking.toml --seed S --heap-parts N`):");
        for p in &self.picking {
            let _ = writeln!(
                s,
                "  {:>2} parts: {} episodes, attempts {}, cleared {}, bins emptied {}, failures {:?}, collisions {}, {:.0} s simulated / {:.1} s wall per episode",
                p.heap_parts,
                p.episodes,
                p.success_per_attempt.text(),
                p.parts_cleared.text(),
                p.bins_emptied.text(),
                p.failures,
                p.collisions,
                p.mean_sim_time_s,
                p.mean_wall_time_s
            );
        }
        let _ = writeln!(s, "\nper seed:");
        for r in &self.per_seed {
            let _ = writeln!(
                s,
                "  {}: hand-eye {:.2} mm; DFD max {:.2} %; topmost identified {}; z error < 25° {:.2}°; attempts {}; wall {:.0} s prepare, {:.0} s DFD, {:.0} s heaps, {:.0} s plate, {:.0} s episodes",
                r.seed,
                r.hand_eye_position_error_mm,
                r.dfd_max_relative_error_pct,
                r.topmost_identified.text(),
                r.z_rotation_error_deg_under_25,
                r.success_per_attempt.text(),
                r.wall.prepare_s,
                r.wall.dfd_s,
                r.wall.heaps_s,
                r.wall.plate_s,
                r.wall.episodes_s
            );
        }
        s
    }

    /// One row per plate capture.
    pub fn dfd_csv(&self) -> String {
        let mut s = String::from("seed,distance_m,albedo,capture,pixels,valid,max_rel_pct,p99_rel_pct,rms_rel_pct,mean_error_rel_pct\n");
        for r in &self.runs {
            for m in &r.dfd {
                let d = m.distance_m;
                let _ = writeln!(s, "{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4}", r.seed, d, m.albedo, m.capture, m.pixels, m.valid, 100.0 * m.max_abs_error_m / d, 100.0 * m.p99_abs_error_m / d, 100.0 * m.rms_m() / d, 100.0 * m.mean_error_m() / d);
            }
        }
        s
    }

    /// One row per part of every recognition heap.
    pub fn parts_csv(&self) -> String {
        let mut s = String::from("seed,heap,heap_parts,part,kind,visible_px,unoccluded_px,occlusion,topmost,upward_face,upward_tilt_deg,identified,misidentified_as,status,face,face_tilt_deg,z_error_deg,rotation_error_deg\n");
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.3}"));
        for r in &self.runs {
            for p in r.heaps.iter().flat_map(|h| &h.observations) {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{:.4},{},{},{:.2},{},{},{},{},{},{},{}",
                    r.seed,
                    p.heap,
                    p.heap_parts,
                    p.part,
                    p.kind,
                    p.visible_px,
                    p.unoccluded_px,
                    p.occlusion,
                    p.topmost,
                    p.upward_face,
                    p.upward_tilt_deg,
                    p.identified,
                    p.misidentified_as.clone().unwrap_or_default(),
                    p.status,
                    p.face.clone().unwrap_or_default(),
                    opt(p.face_tilt_deg),
                    opt(p.z_error_deg),
                    opt(p.rotation_error_deg)
                );
            }
        }
        s
    }

    /// Fig. 6's scatter: true and estimated `A_x` (and `A_y`) of every planar region.
    pub fn ax_csv(&self) -> String {
        let mut s = String::from("seed,source,heap_or_placement,plate_tilt_deg,kind,ax_true_deg,ax_est_deg,ay_true_deg,ay_est_deg,normal_error_deg,tilt_deg,pixels,recognised\n");
        for r in &self.runs {
            let heap = r.heaps.iter().flat_map(|h| &h.ax).map(|a| ("heap", String::new(), a));
            let plate = r.plate.iter().flat_map(|t| t.ax.iter().map(move |a| ("plate", format!("{}", t.plate_tilt_deg), a)));
            for (source, tilt, a) in heap.chain(plate) {
                let _ = writeln!(s, "{},{source},{},{tilt},{},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{},{}", r.seed, a.heap, a.kind, a.ax_true_deg, a.ax_est_deg, a.ay_true_deg, a.ay_est_deg, a.normal_error_deg, a.tilt_deg, a.pixels, a.recognised);
            }
        }
        s
    }

    /// One row per part on the tilted plate.
    pub fn plate_csv(&self) -> String {
        let mut s = String::from("seed,plate_tilt_deg,kind,placement,slid,identified,misidentified_as,status,face_tilt_deg,z_error_deg,rotation_error_deg\n");
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.3}"));
        for r in &self.runs {
            for t in &r.plate {
                let p = t.part.as_ref();
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{}",
                    r.seed,
                    t.plate_tilt_deg,
                    t.kind,
                    t.placement,
                    t.slid,
                    p.is_some_and(|p| p.identified),
                    p.and_then(|p| p.misidentified_as.clone()).unwrap_or_default(),
                    p.map(|p| p.status.clone()).unwrap_or_default(),
                    opt(p.and_then(|p| p.face_tilt_deg)),
                    opt(p.and_then(|p| p.z_error_deg)),
                    opt(p.and_then(|p| p.rotation_error_deg))
                );
            }
        }
        s
    }

    /// One row per picking episode.
    pub fn episodes_csv(&self) -> String {
        let mut s = String::from("seed,heap_parts,episode,episode_seed,outcome,parts_at_start,parts_cleared,attempts,attempts_succeeded,failures,collisions,sim_time_s,wall_time_s,failure_reason\n");
        for r in &self.runs {
            for e in &r.episodes {
                let failures = e.failures.iter().map(|(k, v)| format!("{k}:{v}")).collect::<Vec<_>>().join(" ");
                let outcome = serde_json::to_value(e.outcome).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
                let reason = e.failure_reason.clone().unwrap_or_default().replace('"', "'");
                let _ = writeln!(s, "{},{},{},{},{},{},{},{},{},{},{},{:.2},{:.2},\"{}\"", r.seed, e.heap_parts, e.episode, e.seed, outcome, e.parts_at_start, e.parts_cleared, e.attempts, e.attempts_succeeded, failures, e.collisions, e.sim_time_s, e.wall_time_s, reason);
            }
        }
        s
    }
}

fn dfd_row(runs: &[SeedRun], distance_m: f64, albedo: f64) -> DfdRow {
    let of = |r: &SeedRun| r.dfd.iter().filter(|m| (m.distance_m - distance_m).abs() < 1e-9 && (m.albedo - albedo).abs() < 1e-9).cloned().collect::<Vec<_>>();
    let all: Vec<_> = runs.iter().flat_map(of).collect();
    let valid: usize = all.iter().map(|m| m.valid).sum();
    let pixels: usize = all.iter().map(|m| m.pixels).sum();
    let rel = |v: f64| 100.0 * v / distance_m;
    let max = |ms: &[super::dfd::DfdMeasurement]| rel(ms.iter().map(|m| m.max_abs_error_m).fold(f64::NAN, f64::max));
    let knots = super::super::training::plate_distances_m();
    DfdRow {
        distance_m,
        albedo,
        on_calibration_knot: knots.iter().any(|k| (k - distance_m).abs() < 1e-6),
        captures: all.len(),
        valid_percent: if pixels == 0 { 0.0 } else { 100.0 * valid as f64 / pixels as f64 },
        max_relative_error_pct: max(&all),
        p99_relative_error_pct: rel(all.iter().map(|m| m.p99_abs_error_m).fold(f64::NAN, f64::max)),
        rms_relative_error_pct: rel((all.iter().map(|m| m.sum_sq_error_m2).sum::<f64>() / valid.max(1) as f64).sqrt()),
        bias_pct: rel(all.iter().map(|m| m.sum_error_m).sum::<f64>() / valid.max(1) as f64),
        plate_mean_max_error_pct: rel(all.iter().map(|m| m.mean_error_m().abs()).fold(f64::NAN, f64::max)),
        max_relative_error_pct_by_seed: runs.iter().map(|r| max(&of(r))).collect(),
    }
}

fn plate_row(runs: &[SeedRun], tilt_deg: f64, seed: u64) -> PlateRow {
    let obs: Vec<_> = runs.iter().flat_map(|r| &r.plate).filter(|t| (t.plate_tilt_deg.abs() - tilt_deg).abs() < 1e-9).collect();
    let scored: Vec<_> = obs.iter().filter_map(|t| t.part.as_ref()).collect();
    let ax: Vec<_> = obs.iter().flat_map(|t| &t.ax).collect();
    let mean = |v: Vec<f64>| if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
    PlateRow {
        plate_tilt_deg: tilt_deg,
        placements: obs.len(),
        slid: obs.iter().filter(|t| t.slid).count(),
        identified: RateCi::of(scored.iter().filter(|p| p.identified).count(), scored.len()),
        ax_true_abs_mean_deg: mean(ax.iter().map(|a| a.ax_true_deg.abs()).collect()),
        ax_est_abs_mean_deg: mean(ax.iter().map(|a| a.ax_est_deg.abs()).collect()),
        ax_error_deg: MeanCi::of(&ax.iter().map(|a| (a.ax_est_deg - a.ax_true_deg).abs()).collect::<Vec<_>>(), seed, &format!("plate-ax-{tilt_deg}")),
        z_error_deg: MeanCi::of(&scored.iter().filter_map(|p| p.z_error_deg).collect::<Vec<_>>(), seed, &format!("plate-z-{tilt_deg}")),
    }
}

fn picking_row(runs: &[SeedRun], heap_parts: usize, seed: u64) -> PickingRow {
    let eps: Vec<_> = runs.iter().flat_map(|r| &r.episodes).filter(|e| e.heap_parts == heap_parts).collect();
    let mut failures = BTreeMap::new();
    for e in &eps {
        for (k, v) in &e.failures {
            *failures.entry(k.clone()).or_insert(0) += v;
        }
    }
    let n = eps.len().max(1) as f64;
    PickingRow {
        heap_parts,
        episodes: eps.len(),
        success_per_attempt: RateCi::of(eps.iter().map(|e| e.attempts_succeeded).sum(), eps.iter().map(|e| e.attempts).sum()),
        parts_cleared_per_episode: MeanCi::of(&eps.iter().map(|e| e.parts_cleared as f64).collect::<Vec<_>>(), seed, &format!("cleared-{heap_parts}")),
        parts_cleared: RateCi::of(eps.iter().map(|e| e.parts_cleared).sum(), eps.iter().map(|e| e.parts_at_start).sum()),
        bins_emptied: RateCi::of(eps.iter().filter(|e| e.parts_cleared >= e.parts_at_start).count(), eps.len()),
        failures,
        collisions: eps.iter().map(|e| e.collisions).sum(),
        mean_sim_time_s: eps.iter().map(|e| e.sim_time_s).sum::<f64>() / n,
        mean_wall_time_s: eps.iter().map(|e| e.wall_time_s).sum::<f64>() / n,
    }
}

fn seed_summary(r: &SeedRun, config: &BinExperimentConfig) -> SeedSummary {
    let parts: Vec<_> = r.heaps.iter().flat_map(|h| &h.observations).collect();
    let topmost: Vec<_> = parts.iter().filter(|p| p.topmost).collect();
    let z: Vec<f64> = parts.iter().copied().chain(r.plate.iter().filter_map(|t| t.part.as_ref())).filter(|p| p.face_tilt_deg.is_some_and(|t| t < 25.0)).filter_map(|p| p.z_error_deg).collect();
    let (d, a) = (config.dfd.paper_distance_m, config.dfd.bright_albedo);
    let head: Vec<_> = r.dfd.iter().filter(|m| (m.distance_m - d).abs() < 1e-9 && (m.albedo - a).abs() < 1e-9).collect();
    SeedSummary {
        seed: r.seed,
        hand_eye_position_error_mm: 1000.0 * r.preparation.hand_eye_position_error_m,
        dfd_max_relative_error_pct: 100.0 * head.iter().map(|m| m.max_abs_error_m).fold(f64::NAN, f64::max) / d,
        topmost_identified: RateCi::of(topmost.iter().filter(|p| p.identified).count(), topmost.len()),
        z_rotation_error_deg_under_25: mean_t_95(&z).0,
        success_per_attempt: RateCi::of(r.episodes.iter().map(|e| e.attempts_succeeded).sum(), r.episodes.iter().map(|e| e.attempts).sum()),
        wall: r.wall.clone(),
    }
}
