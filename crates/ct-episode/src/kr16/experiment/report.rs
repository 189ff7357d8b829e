//! The experiment's report: recognition rates per condition, workpiece and feature set, the
//! paper's figures beside them, and its tables as text and CSV.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::conditions::TimeOfDay;

/// Format tag of [`ExperimentReport`].
pub const REPORT_FORMAT: &str = "celltwin-kr16-recognition/1";

/// Correct out of total.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// Views recognised as the right workpiece.
    pub correct: usize,
    /// Views tested.
    pub total: usize,
    /// `100 · correct / total` (0 when nothing was tested).
    pub percent: f64,
}

impl Rate {
    /// The rate of `correct` out of `total`.
    pub fn of(correct: usize, total: usize) -> Self {
        let percent = if total == 0 { 0.0 } else { 100.0 * correct as f64 / total as f64 };
        Self { correct, total, percent }
    }
}

/// A test condition: the paper's base set (lighting, location, orientation), a table slope,
/// or a camera moved closer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Condition {
    /// The training set-up: installed lighting, level table, installed camera (a control,
    /// not in the paper).
    Control,
    /// Level table, installed camera, the days' lightings.
    Base,
    /// The table top tilted by `deg` about its x axis.
    Slope {
        /// Tilt, degrees.
        deg: f64,
    },
    /// The camera moved `closer` (a fraction of its distance) toward the table along its axis.
    Scale {
        /// Fraction, 0.4 = 40 % closer.
        closer: f64,
    },
}

impl Condition {
    /// "base", "slope 25°", "scale 40 %".
    pub fn label(&self) -> String {
        match self {
            Condition::Control => "control".to_string(),
            Condition::Base => "base".to_string(),
            Condition::Slope { deg } => format!("slope {deg}°"),
            Condition::Scale { closer } => format!("scale {} %", (closer * 100.0).round()),
        }
    }
}

/// One lighting condition of the test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightingCondition {
    /// Day, 1-based (0 for the installed lighting of the control row).
    pub day: usize,
    /// Time of day.
    pub time: TimeOfDay,
    /// Clock time it stands for.
    pub clock: String,
    /// The lighting the world was given.
    pub lighting: ct_types::Lighting,
    /// Factor on the set-up exposure that recognition's camera used under it (1 unless
    /// recalibrated per lighting).
    #[serde(default)]
    pub exposure_factor: f64,
    /// The light direction recognition assumed under it, camera frame.
    #[serde(default)]
    pub light_direction_in_camera: [f64; 3],
}

/// One feature set's rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeatureRate {
    /// Feature set.
    pub features: String,
    /// Its rate.
    pub rate: Rate,
}

/// The base set's rates at one time of day (all days).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeRow {
    /// Time of day.
    pub time: TimeOfDay,
    /// Per feature set.
    pub features: Vec<FeatureRate>,
}

/// A workpiece's rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkpieceRate {
    /// Short name (RSq, PSq, ...).
    pub workpiece: String,
    /// Our rate.
    pub rate: Rate,
    /// The paper's figure for the same cell of its table, percent, when it has one.
    pub paper_percent: Option<f64>,
}

/// One feature set's results under one condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeatureResult {
    /// "BOF", "SFS", "Depth", "BOF+SFS", "BOF+Depth" or "BOF+SFS+Depth".
    pub features: String,
    /// All views of the condition.
    pub overall: Rate,
    /// Per workpiece, in the catalogue's order.
    pub by_workpiece: Vec<WorkpieceRate>,
}

/// The results under one condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionResult {
    /// The condition.
    pub condition: Condition,
    /// Its label.
    pub label: String,
    /// Views tested (every feature set scores every view).
    pub views: usize,
    /// Views where nothing was segmented, or that could not be rendered (counted wrong).
    pub no_object: usize,
    /// Views whose object had no descriptor (e.g. too few disparities; counted wrong).
    pub no_descriptor: usize,
    /// Largest distance a part moved while it settled, metres (ground truth).
    pub max_settled_moved_m: f64,
    /// Per feature set, in the order of Fig. 14.
    pub features: Vec<FeatureResult>,
}

/// One row of Fig. 14.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig14Row {
    /// Feature set.
    pub features: String,
    /// Our rate on the base set.
    pub rate: Rate,
    /// The paper's figure, percent.
    pub paper_percent: f64,
}

/// One row of Table 4 or 5: the full vector at one slope or scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// All workpieces.
    pub overall: Rate,
    /// The paper's average, percent, when it has the row.
    pub paper_average_percent: Option<f64>,
    /// Per workpiece.
    pub by_workpiece: Vec<WorkpieceRate>,
}

/// One test view, for the record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewResult {
    /// Condition label.
    pub condition: String,
    /// Index into [`ExperimentReport::lightings`].
    pub lighting: usize,
    /// Region name.
    pub location: String,
    /// The workpiece laid out (ground truth, for scoring).
    pub truth: String,
    /// Objects segmented in the left image.
    pub objects_seen: usize,
    /// Why the view could not be recognised at all, if so.
    pub failure: Option<String>,
    /// Prediction per feature set (order of [`ExperimentReport::feature_sets`]); `None` when
    /// there was no descriptor or no category matched.
    pub predicted: Vec<Option<String>>,
    /// How far the part moved (slid) between being put down and the picture, metres
    /// (ground truth, reported to show the slopes hold the parts).
    pub settled_moved_m: f64,
}

/// How the networks were trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingSummary {
    /// Training views rendered.
    pub views: usize,
    /// Views that gave a descriptor (the training samples).
    pub samples: usize,
    /// Light direction found from the calibration sphere, camera frame.
    pub light_direction_in_camera: [f64; 3],
    /// Fuzzy ARTMAP categories per feature set, then of the factored classifier's section
    /// and top networks.
    pub categories: Vec<usize>,
    /// The camera exposure used (grey of a white surface under unit irradiance).
    pub exposure: f64,
    /// The calibration sphere's brightest grey at the world's installed exposure, when the
    /// exposure was set up from it.
    pub sphere_grey_at_installed_exposure: Option<f64>,
}

/// Everything the experiment measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentReport {
    /// [`REPORT_FORMAT`].
    pub format: String,
    /// World name.
    pub world: String,
    /// The configuration run.
    pub config: super::ExperimentConfig,
    /// Workpieces (class order), short names.
    pub workpieces: Vec<String>,
    /// Feature sets, in the order of Fig. 14.
    pub feature_sets: Vec<String>,
    /// Training.
    pub training: TrainingSummary,
    /// The lighting conditions.
    pub lightings: Vec<LightingCondition>,
    /// Per condition.
    pub conditions: Vec<ConditionResult>,
    /// Fig. 14: every feature set on the base set.
    pub fig14: Vec<Fig14Row>,
    /// The base set split by time of day.
    pub base_by_time: Vec<TimeRow>,
    /// Table 4: the full vector per slope, keyed by whole degrees.
    pub full_vector_by_slope: BTreeMap<u32, TableRow>,
    /// Table 5: the full vector per scale, keyed by whole percent closer.
    pub full_vector_by_scale: BTreeMap<u32, TableRow>,
    /// Table 4 for the factored classifier (section by BOF, top by depth; not in the paper).
    #[serde(default)]
    pub factored_by_slope: BTreeMap<u32, TableRow>,
    /// Table 5 for the factored classifier.
    #[serde(default)]
    pub factored_by_scale: BTreeMap<u32, TableRow>,
    /// Every test view.
    pub views: Vec<ViewResult>,
}

/// The paper's figures (§8.1).
pub mod paper {
    /// Fig. 14, percent, in the order of [`ct_vision::descriptor::FeatureSet::PAPER`].
    pub const FIG14: [f64; 6] = [99.8, 98.21, 97.62, 99.4, 98.61, 100.0];
    /// Table 4: slope in degrees, the eight workpieces (RSq PSq RT PT RC PC RSt PSt), average.
    pub const TABLE4: [(u32, [f64; 8], f64); 5] = [
        (5, [100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0], 100.0),
        (10, [100.0, 91.6, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0], 98.95),
        (15, [100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 91.6, 100.0], 98.95),
        (20, [100.0, 100.0, 100.0, 91.6, 75.0, 100.0, 83.3, 100.0], 93.73),
        (25, [100.0, 100.0, 100.0, 91.6, 83.3, 100.0, 75.0, 100.0], 93.73),
    ];
    /// Table 5: percent closer, the eight workpieces, average.
    pub const TABLE5: [(u32, [f64; 8], f64); 4] = [
        (10, [100.0; 8], 100.0),
        (20, [100.0; 8], 100.0),
        (30, [100.0, 100.0, 100.0, 100.0, 85.7, 100.0, 100.0, 85.7], 96.4),
        (40, [100.0, 100.0, 100.0, 100.0, 85.7, 100.0, 85.7, 100.0], 96.4),
    ];

    /// The paper's row of `table` for `key`, if it has one.
    pub fn row(table: &[(u32, [f64; 8], f64)], key: u32) -> Option<([f64; 8], f64)> {
        table.iter().find(|r| r.0 == key).map(|r| (r.1, r.2))
    }
}

impl ExperimentReport {
    /// The result of the condition labelled `label`.
    pub fn condition(&self, label: &str) -> Option<&ConditionResult> {
        self.conditions.iter().find(|c| c.label == label)
    }

    /// Fig. 14 and Tables 4 and 5 as text, ours beside the paper's.
    pub fn tables(&self) -> String {
        let mut s = String::new();
        let base = self.condition("base");
        let _ = writeln!(s, "Figure 14: recognition rate on the base set (level table, installed camera)");
        if let Some(b) = base {
            let _ = writeln!(s, "  {} views ({} lightings x locations x 8 workpieces); {} without an object, {} without a descriptor", b.views, self.lightings.iter().filter(|l| l.day > 0).count(), b.no_object, b.no_descriptor);
        }
        let _ = writeln!(s, "  {:<15} {:>14} {:>8}", "features", "ours", "paper");
        for r in &self.fig14 {
            let _ = writeln!(s, "  {:<15} {:>6.2} % {:>3}/{:<3} {:>6.2} %", r.features, r.rate.percent, r.rate.correct, r.rate.total, r.paper_percent);
        }
        // The factored classifier (section from BOF, top from depth): ours only.
        if let Some(b) = base {
            for f in b.features.iter().skip(self.fig14.len()) {
                let _ = writeln!(s, "  {:<15} {:>6.2} % {:>3}/{:<3}   (section by BOF, top by Depth; not in the paper)", f.features, f.overall.percent, f.overall.correct, f.overall.total);
            }
        }
        if !self.base_by_time.is_empty() {
            let _ = write!(s, "  by time of day:");
            for f in &self.feature_sets {
                let _ = write!(s, " {:>13}", f);
            }
            let _ = writeln!(s);
            for row in &self.base_by_time {
                let _ = write!(s, "  {:<15}", format!("{} ({})", row.time.name(), row.time.clock()));
                for f in &row.features {
                    let _ = write!(s, " {:>13.2}", f.rate.percent);
                }
                let _ = writeln!(s);
            }
        }
        let table = |s: &mut String, title: &str, what: &str, unit: &str, rows: &BTreeMap<u32, TableRow>| {
            if rows.is_empty() {
                return;
            }
            let _ = writeln!(s, "\n{title} ({what}; ours / paper, percent)");
            let _ = write!(s, "  {:>6}", unit);
            for w in &self.workpieces {
                let _ = write!(s, " {:>11}", w);
            }
            let _ = writeln!(s, " {:>13}", "average");
            for (key, row) in rows {
                let _ = write!(s, "  {:>6}", key);
                for w in &row.by_workpiece {
                    let paper = w.paper_percent.map(|p| format!("{p:.1}")).unwrap_or_else(|| "-".into());
                    let _ = write!(s, " {:>5.1}/{:<5}", w.rate.percent, paper);
                }
                let paper = row.paper_average_percent.map(|p| format!("{p:.2}")).unwrap_or_else(|| "-".into());
                let _ = writeln!(s, " {:>6.2}/{:<6}", row.overall.percent, paper);
            }
            if let Some(n) = rows.values().next().and_then(|r| r.by_workpiece.first()) {
                let _ = writeln!(s, "  ({} views per workpiece and row)", n.rate.total);
            }
        };
        let (full, factored) = ("full vector BOF+SFS+Depth", "factored classifier: section by BOF, top by Depth");
        table(&mut s, "Table 4: recognition rate at different slopes", full, "slope", &self.full_vector_by_slope);
        table(&mut s, "Table 4: recognition rate at different slopes", factored, "slope", &self.factored_by_slope);
        table(&mut s, "Table 5: recognition rate with the camera closer", full, "closer", &self.full_vector_by_scale);
        table(&mut s, "Table 5: recognition rate with the camera closer", factored, "closer", &self.factored_by_scale);
        let _ = writeln!(s, "\nEvery feature set under every condition (percent):");
        let _ = write!(s, "  {:<12}", "condition");
        for f in &self.feature_sets {
            let _ = write!(s, " {:>13}", f);
        }
        let _ = writeln!(s, "  {:>5} {:>5}  {}", "views", "lost", "parts slid at most");
        for c in &self.conditions {
            let _ = write!(s, "  {:<12}", c.label);
            for f in &c.features {
                let _ = write!(s, " {:>13.2}", f.overall.percent);
            }
            let _ = writeln!(s, "  {:>5} {:>5}  {:.1} mm", c.views, c.no_object + c.no_descriptor, c.max_settled_moved_m * 1000.0);
        }
        s
    }

    /// Fig. 14 as CSV: `features,correct,total,percent,paper_percent`.
    pub fn fig14_csv(&self) -> String {
        let mut s = String::from("features,correct,total,percent,paper_percent\n");
        for r in &self.fig14 {
            let _ = writeln!(s, "{},{},{},{:.4},{}", r.features, r.rate.correct, r.rate.total, r.rate.percent, r.paper_percent);
        }
        s
    }

    /// Table 4 or 5 as CSV, one line per row and workpiece (and `average`):
    /// `<key>,workpiece,correct,total,percent,paper_percent`.
    pub fn table_csv(key: &str, rows: &BTreeMap<u32, TableRow>) -> String {
        let mut s = format!("{key},workpiece,correct,total,percent,paper_percent\n");
        let opt = |p: Option<f64>| p.map(|p| p.to_string()).unwrap_or_default();
        for (k, row) in rows {
            for w in &row.by_workpiece {
                let _ = writeln!(s, "{k},{},{},{},{:.4},{}", w.workpiece, w.rate.correct, w.rate.total, w.rate.percent, opt(w.paper_percent));
            }
            let _ = writeln!(s, "{k},average,{},{},{:.4},{}", row.overall.correct, row.overall.total, row.overall.percent, opt(row.paper_average_percent));
        }
        s
    }

    /// Every condition × feature set × workpiece as CSV:
    /// `condition,features,workpiece,correct,total,percent`.
    pub fn conditions_csv(&self) -> String {
        let mut s = String::from("condition,features,workpiece,correct,total,percent\n");
        for c in &self.conditions {
            for f in &c.features {
                for w in &f.by_workpiece {
                    let _ = writeln!(s, "{},{},{},{},{},{:.4}", c.label, f.features, w.workpiece, w.rate.correct, w.rate.total, w.rate.percent);
                }
                let _ = writeln!(s, "{},{},all,{},{},{:.4}", c.label, f.features, f.overall.correct, f.overall.total, f.overall.percent);
            }
        }
        s
    }

    /// Every view as CSV: condition, lighting (day, time), location, truth, objects seen,
    /// failure, and one prediction column per feature set.
    pub fn views_csv(&self) -> String {
        let mut s = String::from("condition,day,time,location,truth,objects_seen,settled_moved_m,failure");
        for f in &self.feature_sets {
            let _ = write!(s, ",{f}");
        }
        s.push('\n');
        for v in &self.views {
            let (day, time) = self.lightings.get(v.lighting).map(|l| (l.day, l.time.name())).unwrap_or((0, "?"));
            let failure = v.failure.as_deref().unwrap_or("").replace([',', '\n'], ";");
            let _ = write!(s, "{},{day},{time},{},{},{},{:.4},{failure}", v.condition, v.location, v.truth, v.objects_seen, v.settled_moved_m);
            for p in &v.predicted {
                let _ = write!(s, ",{}", p.as_deref().unwrap_or(""));
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_and_labels() {
        assert_eq!(Rate::of(11, 12).percent, 100.0 * 11.0 / 12.0);
        assert_eq!(Rate::of(0, 0).percent, 0.0);
        assert_eq!(Condition::Slope { deg: 25.0 }.label(), "slope 25°");
        assert_eq!(Condition::Scale { closer: 0.4 }.label(), "scale 40 %");
        assert_eq!(paper::row(&paper::TABLE4, 20).map(|r| r.1), Some(93.73));
        assert_eq!(paper::row(&paper::TABLE5, 50), None);
        // The paper's averages are the means of its rows (to its rounding).
        for (_, row, avg) in paper::TABLE4.iter().chain(paper::TABLE5.iter()) {
            let mean = row.iter().sum::<f64>() / 8.0;
            assert!((mean - avg).abs() < 0.1, "{row:?}: {mean} vs {avg}");
        }
    }
}
